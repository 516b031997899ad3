//! DSP primitives for the audio path: a portable FFT (complex and real input) and FFT convolution.
//!
//! We own the FFT instead of using rustfft because observations must be bit-identical natively
//! and in wasm32: rustfft picks SIMD code paths per target, which reorder floating-point work.
//! Here every butterfly is plain scalar `f32` arithmetic in a fixed order (Rust never fuses
//! multiply-adds on its own, and vectorising independent butterflies does not change their
//! results), and twiddles come from `libm` in `f64`, rounded once to `f32`.

use core::ops::{Add, Mul, Sub};
use thiserror::Error;

/// A complex number in `f32`, laid out as `(re, im)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct Complex32 {
    pub re: f32,
    pub im: f32,
}

impl Complex32 {
    pub const ZERO: Complex32 = Complex32 { re: 0.0, im: 0.0 };

    pub const fn new(re: f32, im: f32) -> Self {
        Complex32 { re, im }
    }

    #[inline(always)]
    pub fn conj(self) -> Self {
        Complex32 { re: self.re, im: -self.im }
    }

    #[inline(always)]
    pub fn scale(self, k: f32) -> Self {
        Complex32 { re: self.re * k, im: self.im * k }
    }

    /// `|z|`. Plain `sqrt(re² + im²)`: magnitudes here never come near overflow. `f32::sqrt` is
    /// correctly rounded by IEEE 754 on every target (wasm `f32.sqrt` too) and, unlike the
    /// `libm` call, lets the magnitude loop vectorise.
    #[inline(always)]
    pub fn norm(self) -> f32 {
        self.norm_sqr().sqrt()
    }

    /// `re² + im²`, the value [`Complex32::norm`] takes the root of.
    #[inline(always)]
    pub fn norm_sqr(self) -> f32 {
        self.re * self.re + self.im * self.im
    }

    /// `e^{iθ}` rounded to `f32` from an `f64` evaluation, so twiddles are as exact as `f32` allows.
    fn from_angle_rad(theta_rad: f64) -> Self {
        Complex32 { re: libm::cos(theta_rad) as f32, im: libm::sin(theta_rad) as f32 }
    }
}

impl Add for Complex32 {
    type Output = Complex32;
    #[inline(always)]
    fn add(self, o: Complex32) -> Complex32 {
        Complex32 { re: self.re + o.re, im: self.im + o.im }
    }
}

impl Sub for Complex32 {
    type Output = Complex32;
    #[inline(always)]
    fn sub(self, o: Complex32) -> Complex32 {
        Complex32 { re: self.re - o.re, im: self.im - o.im }
    }
}

impl Mul for Complex32 {
    type Output = Complex32;
    #[inline(always)]
    fn mul(self, o: Complex32) -> Complex32 {
        Complex32 { re: self.re * o.re - self.im * o.im, im: self.re * o.im + self.im * o.re }
    }
}

#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum DspError {
    #[error("FFT size {len} is not a power of two (complex FFTs need ≥ 1, real FFTs ≥ 2)")]
    NotPowerOfTwo { len: usize },
    #[error("FFT size {len} is too large (at most 2^30)")]
    TooLarge { len: usize },
}

const MAX_FFT_LEN: usize = 1 << 30;

/// A complex FFT of one power-of-two size: iterative radix-2 decimation in time.
///
/// The plan holds the bit-reversal permutation and one contiguous twiddle run per stage (so the
/// inner loop reads twiddles sequentially). It is immutable, so one plan can serve many buffers.
///
/// The butterflies run on split real/imaginary arrays ([`FftScratch`]): the bit-reversed
/// gather fills them (fused with the first two stages, whose twiddles are 1 and ∓i), the later
/// stages vectorise without shuffles, and the result is written back interleaved. Every
/// butterfly is the same scalar arithmetic on the same operands as the in-place interleaved
/// form, so the results are the same bits; only the memory layout differs.
#[derive(Clone, Debug)]
pub struct FftPlan {
    len: usize,
    /// For each group of four outputs of the fused first two stages, `bitrev(4q)`: the group
    /// reads inputs `r`, `r + N/2`, `r + N/4`, `r + 3N/4` (for `N ≥ 4`).
    quad_sources: Vec<u32>,
    /// Stage with half-size `h` uses entries `h - 1 .. 2h - 1`, entry `j` = `e^{-iπj/h}`, split
    /// into real parts, imaginary parts and the negated imaginary parts (the inverse's conjugate).
    twiddle_re: Vec<f32>,
    twiddle_im: Vec<f32>,
    twiddle_im_conj: Vec<f32>,
}

/// Split real/imaginary work arrays for [`FftPlan`]; reused across calls so transforms do not
/// allocate.
#[derive(Clone, Debug, Default)]
pub struct FftScratch {
    re: Vec<f32>,
    im: Vec<f32>,
}

impl FftPlan {
    pub fn new(len: usize) -> Result<Self, DspError> {
        if len == 0 || !len.is_power_of_two() {
            return Err(DspError::NotPowerOfTwo { len });
        }
        if len > MAX_FFT_LEN {
            return Err(DspError::TooLarge { len });
        }
        let bits = len.trailing_zeros();
        let quad_sources = if len >= 4 {
            (0..len / 4).map(|q| ((4 * q) as u32).reverse_bits() >> (32 - bits)).collect()
        } else {
            Vec::new()
        };
        let mut twiddle_re = Vec::with_capacity(len.saturating_sub(1));
        let mut twiddle_im = Vec::with_capacity(len.saturating_sub(1));
        let mut half = 1;
        while half < len {
            for j in 0..half {
                let w = Complex32::from_angle_rad(-core::f64::consts::PI * j as f64 / half as f64);
                twiddle_re.push(w.re);
                twiddle_im.push(w.im);
            }
            half *= 2;
        }
        let twiddle_im_conj = twiddle_im.iter().map(|&v| -v).collect();
        Ok(FftPlan { len, quad_sources, twiddle_re, twiddle_im, twiddle_im_conj })
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// In-place forward transform `X[k] = Σ x[n] e^{-2πikn/N}` (unnormalised).
    ///
    /// # Panics
    /// If `data.len()` differs from the plan's size (a bug in the caller).
    pub fn forward(&self, data: &mut [Complex32]) {
        self.forward_with(data, &mut FftScratch::default());
    }

    /// [`FftPlan::forward`] with caller-owned work arrays (no allocation once they have grown).
    pub fn forward_with(&self, data: &mut [Complex32], scratch: &mut FftScratch) {
        assert_eq!(data.len(), self.len, "FFT buffer length must equal the plan size");
        self.transform::<false>(|i| data[i], scratch);
        store_interleaved(scratch, data);
    }

    /// In-place inverse transform, normalised by `1/N` so `inverse(forward(x)) == x`.
    ///
    /// # Panics
    /// If `data.len()` differs from the plan's size.
    pub fn inverse(&self, data: &mut [Complex32]) {
        assert_eq!(data.len(), self.len, "FFT buffer length must equal the plan size");
        let mut scratch = FftScratch::default();
        self.transform::<true>(|i| data[i], &mut scratch);
        store_interleaved(&scratch, data);
        let scale = 1.0 / self.len as f32;
        for z in data.iter_mut() {
            *z = z.scale(scale);
        }
    }

    /// The transform of the sequence `input(0), …, input(N−1)`, left in natural order in
    /// `scratch` (`re`, `im`, each `N` long). Forward uses `e^{-…}` twiddles, `INVERSE` their
    /// conjugates; neither scales.
    fn transform<const INVERSE: bool>(&self, input: impl Fn(usize) -> Complex32, scratch: &mut FftScratch) {
        let n = self.len;
        let FftScratch { re, im } = scratch;
        re.clear();
        im.clear();
        re.resize(n, 0.0);
        im.resize(n, 0.0);
        // Bit-reversed gather fused with stages h = 1 and h = 2 (twiddles 1 and ∓i: no multiplies).
        match n {
            1 => {
                let a = input(0);
                (re[0], im[0]) = (a.re, a.im);
                return;
            }
            2 => {
                let (a, b) = (input(0), input(1));
                let (s, d) = (a + b, a - b);
                (re[0], im[0], re[1], im[1]) = (s.re, s.im, d.re, d.im);
                return;
            }
            _ => {
                let (quarter, half) = (n / 4, n / 2);
                for ((&r, qr), qi) in self.quad_sources.iter().zip(re.chunks_exact_mut(4)).zip(im.chunks_exact_mut(4)) {
                    let r = r as usize;
                    let (q0, q1, q2, q3) = (input(r), input(r + half), input(r + quarter), input(r + half + quarter));
                    let (a0, a1) = (q0 + q1, q0 - q1);
                    let (b0, b1) = (q2 + q3, q2 - q3);
                    // b1 · (−i) forward, b1 · (+i) inverse.
                    let t1 = if INVERSE { Complex32::new(-b1.im, b1.re) } else { Complex32::new(b1.im, -b1.re) };
                    let (o0, o2, o1, o3) = (a0 + b0, a0 - b0, a1 + t1, a1 - t1);
                    qr.copy_from_slice(&[o0.re, o1.re, o2.re, o3.re]);
                    qi.copy_from_slice(&[o0.im, o1.im, o2.im, o3.im]);
                }
            }
        }
        let twiddle_im = if INVERSE { &self.twiddle_im_conj } else { &self.twiddle_im };
        let mut half = 4;
        while half < n {
            let tw_re = &self.twiddle_re[half - 1..2 * half - 1];
            let tw_im = &twiddle_im[half - 1..2 * half - 1];
            for (block_re, block_im) in re.chunks_exact_mut(2 * half).zip(im.chunks_exact_mut(2 * half)) {
                let (a_re, b_re) = block_re.split_at_mut(half);
                let (a_im, b_im) = block_im.split_at_mut(half);
                butterflies(a_re, a_im, b_re, b_im, tw_re, tw_im);
            }
            half *= 2;
        }
    }
}

/// One radix-2 stage's butterflies over a block: `t = b·w`, `b ← a − t`, `a ← a + t`, in the
/// operand order of [`Complex32`]'s `Mul`, `Sub` and `Add`.
#[inline(always)]
fn butterflies(a_re: &mut [f32], a_im: &mut [f32], b_re: &mut [f32], b_im: &mut [f32], w_re: &[f32], w_im: &[f32]) {
    let h = a_re.len();
    let (a_im, b_re, b_im, w_re, w_im) = (&mut a_im[..h], &mut b_re[..h], &mut b_im[..h], &w_re[..h], &w_im[..h]);
    for k in 0..h {
        let (br, bi, wr, wi) = (b_re[k], b_im[k], w_re[k], w_im[k]);
        let tr = br * wr - bi * wi;
        let ti = br * wi + bi * wr;
        let (ar, ai) = (a_re[k], a_im[k]);
        b_re[k] = ar - tr;
        b_im[k] = ai - ti;
        a_re[k] = ar + tr;
        a_im[k] = ai + ti;
    }
}

fn store_interleaved(scratch: &FftScratch, data: &mut [Complex32]) {
    for ((z, &r), &i) in data.iter_mut().zip(&scratch.re).zip(&scratch.im) {
        *z = Complex32::new(r, i);
    }
}

/// A real-input FFT of power-of-two size `N ≥ 2`, computed as an `N/2`-point complex FFT of the
/// samples packed as `x[2n] + i·x[2n+1]`, then untangled. Half the work of a complex FFT.
#[derive(Clone, Debug)]
pub struct RealFftPlan {
    len: usize,
    half: FftPlan,
    /// `e^{-2πik/N}` for `k` in `0..=N/4`: the untangling twiddles.
    twiddles: Vec<Complex32>,
    scratch: FftScratch,
}

impl RealFftPlan {
    pub fn new(len: usize) -> Result<Self, DspError> {
        if len < 2 || !len.is_power_of_two() {
            return Err(DspError::NotPowerOfTwo { len });
        }
        let half = FftPlan::new(len / 2)?;
        let twiddles = (0..=len / 4)
            .map(|k| Complex32::from_angle_rad(-2.0 * core::f64::consts::PI * k as f64 / len as f64))
            .collect();
        Ok(RealFftPlan { len, half, twiddles, scratch: FftScratch::default() })
    }

    /// The number of real samples `N`.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The number of spectrum bins, `N/2 + 1` (DC to Nyquist).
    pub fn spectrum_len(&self) -> usize {
        self.len / 2 + 1
    }

    /// Forward transform of `input` (length `N`) into `spectrum` (length `N/2 + 1`), unnormalised;
    /// bins `0` and `N/2` have zero imaginary part.
    ///
    /// # Panics
    /// If the buffer lengths do not match the plan.
    pub fn forward(&mut self, input: &[f32], spectrum: &mut [Complex32]) {
        assert_eq!(input.len(), self.len, "real FFT input length must equal the plan size");
        assert_eq!(spectrum.len(), self.spectrum_len(), "real FFT spectrum length must be N/2 + 1");
        self.half.transform::<false>(|j| Complex32::new(input[2 * j], input[2 * j + 1]), &mut self.scratch);
        self.untangle(spectrum);
    }

    /// [`RealFftPlan::forward`] of `input` followed by zeros up to `N` samples (`input.len() ≤ N`),
    /// without copying it into a padded buffer first.
    ///
    /// # Panics
    /// If `input` is longer than `N` or `spectrum` is not `N/2 + 1` long.
    pub fn forward_zero_padded(&mut self, input: &[f32], spectrum: &mut [Complex32]) {
        assert!(input.len() <= self.len, "real FFT input longer than the plan size");
        assert_eq!(spectrum.len(), self.spectrum_len(), "real FFT spectrum length must be N/2 + 1");
        let x = |i: usize| input.get(i).copied().unwrap_or(0.0);
        self.half.transform::<false>(|j| Complex32::new(x(2 * j), x(2 * j + 1)), &mut self.scratch);
        self.untangle(spectrum);
    }

    /// Like [`RealFftPlan::forward`] but the caller has already packed `x[2n] + i·x[2n+1]` into
    /// `spectrum[..N/2]` (saves a copy when the caller builds its input on the fly).
    pub fn forward_packed(&mut self, spectrum: &mut [Complex32]) {
        assert_eq!(spectrum.len(), self.spectrum_len(), "real FFT spectrum length must be N/2 + 1");
        self.half.transform::<false>(|j| spectrum[j], &mut self.scratch);
        self.untangle(spectrum);
    }

    /// `|X[k]|` for the `N/2 + 1` bins of the real signal whose packed samples
    /// `x[2j] + i·x[2j+1]` are `packed(j)`, `j < N/2`: the magnitudes of [`RealFftPlan::forward`]'s
    /// spectrum, bit for bit, without storing the spectrum.
    ///
    /// # Panics
    /// If `magnitudes` is not `N/2 + 1` long.
    pub fn magnitudes_packed(&mut self, packed: impl Fn(usize) -> Complex32, magnitudes: &mut [f32]) {
        assert_eq!(magnitudes.len(), self.spectrum_len(), "magnitudes length must be N/2 + 1");
        self.half.transform::<false>(packed, &mut self.scratch);
        let m = self.len / 2;
        let (re, im) = (&self.scratch.re[..m], &self.scratch.im[..m]);
        // The untangle stores |X[k]|² and one pass takes the square roots afterwards, so the
        // roots vectorise instead of stalling the untangle (the same value `norm` rounds).
        magnitudes[0] = Complex32::new(re[0] + im[0], 0.0).norm_sqr();
        magnitudes[m] = Complex32::new(re[0] - im[0], 0.0).norm_sqr();
        if m >= 2 {
            self.untangle_norm_sqrs(magnitudes);
        }
        for v in magnitudes.iter_mut() {
            *v = v.sqrt();
        }
    }

    /// Bins `1..N/2` of `magnitudes` as `|X[k]|²`, from `Z` in the scratch (`N ≥ 4`).
    fn untangle_norm_sqrs(&self, magnitudes: &mut [f32]) {
        let m = self.len / 2;
        let (re, im) = (&self.scratch.re[..m], &self.scratch.im[..m]);
        let half = m / 2;
        let (re_lo, re_hi) = re.split_at(half);
        let (im_lo, im_hi) = im.split_at(half);
        let (lo, hi) = magnitudes[..m].split_at_mut(half);
        let twiddles = &self.twiddles[..=half];
        for k in 1..half {
            // Bin k and its partner M − k (at `half − k` in the upper halves).
            let j = half - k;
            let (x, partner) =
                untangle_pair(Complex32::new(re_lo[k], im_lo[k]), Complex32::new(re_hi[j], im_hi[j]), twiddles[k]);
            lo[k] = x.norm_sqr();
            hi[j] = partner.norm_sqr();
        }
        // Bin M/2 is its own partner; of its two values the partner's is the one kept.
        let z = Complex32::new(re_hi[0], im_hi[0]);
        hi[0] = untangle_pair(z, z, twiddles[half]).1.norm_sqr();
    }

    /// The real spectrum from `Z`, the half-size transform of the packed samples in the scratch.
    fn untangle(&self, spectrum: &mut [Complex32]) {
        let m = self.len / 2;
        let (re, im) = (&self.scratch.re[..m], &self.scratch.im[..m]);
        spectrum[0] = Complex32::new(re[0] + im[0], 0.0);
        spectrum[m] = Complex32::new(re[0] - im[0], 0.0);
        if m < 2 {
            return;
        }
        let half = m / 2;
        let (re_lo, re_hi) = re.split_at(half);
        let (im_lo, im_hi) = im.split_at(half);
        let (lo, hi) = spectrum[..m].split_at_mut(half);
        let twiddles = &self.twiddles[..=half];
        for k in 1..half {
            let j = half - k;
            (lo[k], hi[j]) =
                untangle_pair(Complex32::new(re_lo[k], im_lo[k]), Complex32::new(re_hi[j], im_hi[j]), twiddles[k]);
        }
        let z = Complex32::new(re_hi[0], im_hi[0]);
        hi[0] = untangle_pair(z, z, twiddles[half]).1;
    }

    /// Inverse transform, normalised by `1/N`: `spectrum` (length `N/2 + 1`, treated as the
    /// spectrum of a real signal and clobbered as scratch) into `output` (length `N`).
    ///
    /// # Panics
    /// If the buffer lengths do not match the plan.
    pub fn inverse(&mut self, spectrum: &mut [Complex32], output: &mut [f32]) {
        assert_eq!(output.len(), self.len, "real FFT output length must equal the plan size");
        self.inverse_truncated(spectrum, output);
    }

    /// [`RealFftPlan::inverse`] keeping only the first `output.len()` (at most `N`) samples.
    ///
    /// # Panics
    /// If the spectrum is not `N/2 + 1` long or `output` is longer than `N`.
    pub fn inverse_truncated(&mut self, spectrum: &mut [Complex32], output: &mut [f32]) {
        assert_eq!(spectrum.len(), self.spectrum_len(), "real FFT spectrum length must be N/2 + 1");
        assert!(output.len() <= self.len, "real FFT output longer than the plan size");
        let m = self.len / 2;
        // Re-tangle: Fe[k] = (X[k] + conj X[M−k])/2, Fo[k] = (X[k] − conj X[M−k])·conj(W^k)/2,
        // Z[k] = Fe[k] + i·Fo[k], Z[M−k] = conj Fe[k] + i·conj Fo[k].
        let x0 = spectrum[0].re;
        let xm = spectrum[m].re;
        let z0 = Complex32::new(0.5 * (x0 + xm), 0.5 * (x0 - xm));
        if m >= 2 {
            let half = m / 2;
            let (lo, hi) = spectrum[..m].split_at_mut(half);
            let twiddles = &self.twiddles[..=half];
            for k in 1..half {
                // Bin k and its partner M − k (at `half − k` in the upper half).
                let j = half - k;
                (lo[k], hi[j]) = retangle_pair(lo[k], hi[j], twiddles[k]);
            }
            // Bin M/2 is its own partner; of its two values the partner's is the one kept.
            let x = hi[0];
            hi[0] = retangle_pair(x, x, twiddles[half]).1;
        }
        spectrum[0] = z0;
        self.half.transform::<true>(|j| spectrum[j], &mut self.scratch);
        // The half-size inverse is unscaled (factor M) and the re-tangle halved already: 1/M left.
        let scale = 1.0 / m as f32;
        let (re, im) = (&self.scratch.re, &self.scratch.im);
        let odd_last = output.len() / 2;
        let mut pairs = output.chunks_exact_mut(2);
        for ((pair, &r), &i) in pairs.by_ref().zip(re).zip(im) {
            pair[0] = r * scale;
            pair[1] = i * scale;
        }
        if let [last] = pairs.into_remainder() {
            *last = re[odd_last] * scale;
        }
    }
}

/// Bins `k` and `M − k` of a real spectrum from bins `Z[k]`, `Z[M−k]` of the half-size transform
/// of its packed samples: `Z = Fe + i·Fo`, `X[k] = Fe[k] + W^k·Fo[k]`,
/// `X[M−k] = conj(Fe[k] − W^k·Fo[k])`.
#[inline(always)]
fn untangle_pair(zk: Complex32, zmk: Complex32, w: Complex32) -> (Complex32, Complex32) {
    let fe = (zk + zmk.conj()).scale(0.5);
    let d = zk - zmk.conj();
    let fo = Complex32::new(d.im * 0.5, -d.re * 0.5); // d · (−i/2)
    let t = w * fo;
    (fe + t, (fe - t).conj())
}

/// The inverse of [`untangle_pair`] (halved): `Fe[k] = (X[k] + conj X[M−k])/2`,
/// `Fo[k] = (X[k] − conj X[M−k])·conj(W^k)/2`, giving `Z[k] = Fe[k] + i·Fo[k]` and
/// `Z[M−k] = conj Fe[k] + i·conj Fo[k]`.
#[inline(always)]
fn retangle_pair(xk: Complex32, xmk: Complex32, w: Complex32) -> (Complex32, Complex32) {
    let fe = (xk + xmk.conj()).scale(0.5);
    let fo = ((xk - xmk.conj()) * w.conj()).scale(0.5);
    let ifo = Complex32::new(-fo.im, fo.re);
    let ifo_conj = Complex32::new(fo.im, fo.re); // i · conj(fo)
    (fe + ifo, fe.conj() + ifo_conj)
}

/// Real FFT plans by size, built on first use, so repeated convolutions don't recompute twiddles.
#[derive(Clone, Debug, Default)]
pub struct FftPlanCache {
    /// Indexed by `log2(N)`.
    real: Vec<Option<RealFftPlan>>,
}

impl FftPlanCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// The real FFT plan of size `len` (a power of two ≥ 2).
    pub fn real(&mut self, len: usize) -> Result<&mut RealFftPlan, DspError> {
        if len < 2 || !len.is_power_of_two() {
            return Err(DspError::NotPowerOfTwo { len });
        }
        let log2 = len.trailing_zeros() as usize;
        if self.real.len() <= log2 {
            self.real.resize(log2 + 1, None);
        }
        let slot = &mut self.real[log2];
        if slot.is_none() {
            *slot = Some(RealFftPlan::new(len)?);
        }
        Ok(slot.as_mut().expect("slot was just filled"))
    }
}

/// FFT convolution with cached plans and reused scratch buffers.
#[derive(Clone, Debug, Default)]
pub struct Convolver {
    plans: FftPlanCache,
    spec_a: Vec<Complex32>,
    spec_b: Vec<Complex32>,
    spec_c: Vec<Complex32>,
    /// The last binaural source and its spectrum: an episode convolves the same clip at every
    /// step, so its transform (one FFT in five) is computed once per clip, not once per step.
    source: SourceSpectrum,
}

#[derive(Clone, Debug, Default)]
struct SourceSpectrum {
    /// The (cut) source samples the spectrum belongs to.
    samples: Vec<f32>,
    /// FFT size it was computed at (0: nothing cached).
    fft_len: usize,
    spectrum: Vec<Complex32>,
}

impl SourceSpectrum {
    /// Whether `samples` at `fft_len` is what is cached, bit for bit (`==` on `f32` would match
    /// `-0.0` with `0.0`, whose spectra can differ in the sign of zeros).
    fn holds(&self, samples: &[f32], fft_len: usize) -> bool {
        self.fft_len == fft_len
            && self.samples.len() == samples.len()
            && self.samples.iter().zip(samples).all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// The FFT size for the first `out_len` samples of `signal * kernel`. Only the first `out_len`
/// samples of either input can reach those outputs, so longer inputs are cut first; the result is
/// the same as SoundSpaces' "full convolution, keep the first `out_len`" in exact arithmetic.
fn conv_fft_len(signal_len: usize, kernel_len: usize, out_len: usize) -> (usize, usize, usize) {
    let s = signal_len.min(out_len);
    let k = kernel_len.min(out_len);
    let full = s + k - 1;
    (s, k, full.next_power_of_two().max(2))
}

impl Convolver {
    pub fn new() -> Self {
        Self::default()
    }

    /// The first `out_len` samples of the full linear convolution `signal * kernel` (zeros past
    /// the end of the full convolution). This is SoundSpaces' per-step waveform (spec §2.2
    /// step 3) with `out_len` = the sample rate.
    pub fn convolve_truncated(&mut self, signal: &[f32], kernel: &[f32], out_len: usize) -> Vec<f32> {
        let mut out = vec![0.0; out_len];
        self.convolve_truncated_into(signal, kernel, &mut out);
        out
    }

    /// [`Convolver::convolve_truncated`] into a caller-owned buffer; `out.len()` is `out_len`.
    pub fn convolve_truncated_into(&mut self, signal: &[f32], kernel: &[f32], out: &mut [f32]) {
        out.fill(0.0);
        if signal.is_empty() || kernel.is_empty() || out.is_empty() {
            return;
        }
        let (s, k, n) = conv_fft_len(signal.len(), kernel.len(), out.len());
        let Ok(plan) = self.plans.real(n) else {
            // Only for sizes beyond 2^30 samples; fall back rather than fail.
            direct_convolve_into(signal, kernel, out);
            return;
        };
        spectrum_of(plan, &signal[..s], &mut self.spec_a);
        spectrum_of(plan, &kernel[..k], &mut self.spec_b);
        multiply_and_invert(plan, &self.spec_a, &self.spec_b, &mut self.spec_c, out);
    }

    /// Convolves one source with a binaural kernel pair, transforming the source only once (five
    /// FFTs instead of six, four when the source is the previous call's). Returns `[left, right]`,
    /// each `out_len` samples.
    pub fn convolve_binaural_truncated(
        &mut self,
        signal: &[f32],
        kernel_left: &[f32],
        kernel_right: &[f32],
        out_len: usize,
    ) -> [Vec<f32>; 2] {
        let mut left = vec![0.0; out_len];
        let mut right = vec![0.0; out_len];
        let kernel_len = kernel_left.len().max(kernel_right.len());
        if signal.is_empty() || kernel_len == 0 || out_len == 0 {
            return [left, right];
        }
        let (s, _, n) = conv_fft_len(signal.len(), kernel_len, out_len);
        let Ok(plan) = self.plans.real(n) else {
            direct_convolve_into(signal, kernel_left, &mut left);
            direct_convolve_into(signal, kernel_right, &mut right);
            return [left, right];
        };
        let source = &mut self.source;
        if !source.holds(&signal[..s], n) {
            spectrum_of(plan, &signal[..s], &mut source.spectrum);
            source.samples.clear();
            source.samples.extend_from_slice(&signal[..s]);
            source.fft_len = n;
        }
        for (kernel, out) in [(kernel_left, &mut left), (kernel_right, &mut right)] {
            if kernel.is_empty() {
                continue;
            }
            let k = kernel.len().min(out_len);
            spectrum_of(plan, &kernel[..k], &mut self.spec_b);
            multiply_and_invert(plan, &source.spectrum, &self.spec_b, &mut self.spec_c, out);
        }
        [left, right]
    }
}

/// The spectrum of `samples` zero-padded to the plan's size. The forward transform writes every
/// bin, so `spectrum` is only resized, never cleared.
fn spectrum_of(plan: &mut RealFftPlan, samples: &[f32], spectrum: &mut Vec<Complex32>) {
    spectrum.resize(plan.spectrum_len(), Complex32::ZERO);
    plan.forward_zero_padded(samples, spectrum);
}

fn multiply_and_invert(
    plan: &mut RealFftPlan,
    a: &[Complex32],
    b: &[Complex32],
    product: &mut Vec<Complex32>,
    out: &mut [f32],
) {
    product.clear();
    product.extend(a.iter().zip(b).map(|(&x, &y)| x * y));
    let n = out.len().min(plan.len());
    plan.inverse_truncated(product, &mut out[..n]);
}

/// One-shot [`Convolver::convolve_truncated`] (builds a plan; keep a [`Convolver`] for loops).
pub fn fft_convolve_truncated(signal: &[f32], kernel: &[f32], out_len: usize) -> Vec<f32> {
    Convolver::new().convolve_truncated(signal, kernel, out_len)
}

/// The first `out_len` samples of `signal * kernel` by the textbook sum, accumulated in `f64`.
/// O(out_len · kernel_len): a reference for tests, not for the step loop.
pub fn direct_convolve_truncated(signal: &[f32], kernel: &[f32], out_len: usize) -> Vec<f32> {
    let mut out = vec![0.0; out_len];
    direct_convolve_into(signal, kernel, &mut out);
    out
}

fn direct_convolve_into(signal: &[f32], kernel: &[f32], out: &mut [f32]) {
    for (n, y) in out.iter_mut().enumerate() {
        let j_lo = n.saturating_sub(kernel.len().saturating_sub(1));
        let j_hi = n.min(signal.len().saturating_sub(1));
        let mut acc = 0.0f64;
        if !signal.is_empty() && !kernel.is_empty() && j_lo <= j_hi {
            for j in j_lo..=j_hi {
                acc += f64::from(signal[j]) * f64::from(kernel[n - j]);
            }
        }
        *y = acc as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    fn random_signal(rng: &mut Pcg32, len: usize) -> Vec<f32> {
        (0..len).map(|_| rng.range_f32(-1.0, 1.0)).collect()
    }

    /// The DFT by definition in `f64`.
    fn naive_dft(x: &[(f64, f64)], inverse: bool) -> Vec<(f64, f64)> {
        let n = x.len();
        let sign = if inverse { 1.0 } else { -1.0 };
        (0..n)
            .map(|k| {
                let mut acc = (0.0, 0.0);
                for (j, &(re, im)) in x.iter().enumerate() {
                    let theta = sign * 2.0 * core::f64::consts::PI * ((k * j) % n) as f64 / n as f64;
                    let (s, c) = (theta.sin(), theta.cos());
                    acc.0 += re * c - im * s;
                    acc.1 += re * s + im * c;
                }
                acc
            })
            .collect()
    }

    /// Max abs error relative to the largest reference magnitude.
    fn rel_err(got: &[Complex32], want: &[(f64, f64)]) -> f64 {
        let peak = want.iter().map(|&(r, i)| (r * r + i * i).sqrt()).fold(0.0, f64::max).max(1e-30);
        let err = got
            .iter()
            .zip(want)
            .map(|(g, &(r, i))| ((f64::from(g.re) - r).powi(2) + (f64::from(g.im) - i).powi(2)).sqrt())
            .fold(0.0, f64::max);
        err / peak
    }

    #[test]
    fn complex_fft_matches_naive_dft() {
        let mut rng = Pcg32::new(7, 1);
        for log2 in 0..=10 {
            let n = 1usize << log2;
            let plan = FftPlan::new(n).unwrap();
            let x: Vec<Complex32> =
                (0..n).map(|_| Complex32::new(rng.range_f32(-1.0, 1.0), rng.range_f32(-1.0, 1.0))).collect();
            let x64: Vec<(f64, f64)> = x.iter().map(|z| (f64::from(z.re), f64::from(z.im))).collect();
            let mut got = x.clone();
            plan.forward(&mut got);
            let err = rel_err(&got, &naive_dft(&x64, false));
            assert!(err < 2e-6, "n = {n}: forward relative error {err}");
            plan.inverse(&mut got);
            let err = rel_err(&got, &x64);
            assert!(err < 2e-6, "n = {n}: round-trip relative error {err}");
        }
    }

    #[test]
    fn inverse_matches_naive_inverse_dft() {
        let mut rng = Pcg32::new(8, 1);
        let n = 64;
        let plan = FftPlan::new(n).unwrap();
        let x: Vec<Complex32> =
            (0..n).map(|_| Complex32::new(rng.range_f32(-1.0, 1.0), rng.range_f32(-1.0, 1.0))).collect();
        let x64: Vec<(f64, f64)> = x.iter().map(|z| (f64::from(z.re), f64::from(z.im))).collect();
        let want: Vec<(f64, f64)> = naive_dft(&x64, true).into_iter().map(|(r, i)| (r / 64.0, i / 64.0)).collect();
        let mut got = x;
        plan.inverse(&mut got);
        assert!(rel_err(&got, &want) < 2e-6);
    }

    #[test]
    fn real_fft_matches_naive_dft_and_round_trips() {
        let mut rng = Pcg32::new(9, 1);
        for log2 in 1..=10 {
            let n = 1usize << log2;
            let mut plan = RealFftPlan::new(n).unwrap();
            let x = random_signal(&mut rng, n);
            let x64: Vec<(f64, f64)> = x.iter().map(|&v| (f64::from(v), 0.0)).collect();
            let want = naive_dft(&x64, false);
            let mut spectrum = vec![Complex32::ZERO; plan.spectrum_len()];
            plan.forward(&x, &mut spectrum);
            let err = rel_err(&spectrum, &want[..=n / 2]);
            assert!(err < 2e-6, "n = {n}: real forward relative error {err}");
            let mut back = vec![0.0; n];
            plan.inverse(&mut spectrum, &mut back);
            let err = x.iter().zip(&back).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
            assert!(err < 2e-6, "n = {n}: real round-trip error {err}");
        }
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert_eq!(FftPlan::new(0).unwrap_err(), DspError::NotPowerOfTwo { len: 0 });
        assert!(FftPlan::new(12).is_err());
        assert!(RealFftPlan::new(1).is_err());
        assert!(FftPlanCache::new().real(3).is_err());
    }

    fn assert_close_relative(got: &[f32], want: &[f32], tol: f32) {
        assert_eq!(got.len(), want.len());
        let peak = want.iter().map(|v| v.abs()).fold(0.0, f32::max).max(1e-30);
        let err = got.iter().zip(want).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert!(err / peak < tol, "relative error {} (peak {peak})", err / peak);
    }

    #[test]
    fn fft_convolution_matches_direct() {
        let mut rng = Pcg32::new(10, 1);
        let mut conv = Convolver::new();
        // (signal, kernel, out_len): the SoundSpaces case (out = signal), short/long kernels, out
        // past the full length, and a kernel longer than the output.
        for &(s, k, out) in
            &[(1600, 800, 1600), (1000, 1, 1000), (1, 1000, 1000), (300, 200, 600), (500, 3000, 700), (2, 3, 4)]
        {
            let signal = random_signal(&mut rng, s);
            let kernel = random_signal(&mut rng, k);
            let want = direct_convolve_truncated(&signal, &kernel, out);
            let got = conv.convolve_truncated(&signal, &kernel, out);
            assert_close_relative(&got, &want, 1e-4);
            assert_eq!(got, fft_convolve_truncated(&signal, &kernel, out), "cached plans change nothing");
        }
    }

    #[test]
    fn one_second_convolution_matches_direct() {
        let mut rng = Pcg32::new(11, 1);
        let signal = random_signal(&mut rng, 16_000);
        // A decaying "RIR" of 0.5 s.
        let kernel: Vec<f32> =
            (0..8_000).map(|i| rng.range_f32(-1.0, 1.0) * libm::expf(-(i as f32) / 1500.0)).collect();
        let want = direct_convolve_truncated(&signal, &kernel, 16_000);
        let got = fft_convolve_truncated(&signal, &kernel, 16_000);
        assert_close_relative(&got, &want, 1e-4);
    }

    #[test]
    fn binaural_convolution_equals_two_mono_ones() {
        let mut rng = Pcg32::new(12, 1);
        let signal = random_signal(&mut rng, 900);
        let kl = random_signal(&mut rng, 300);
        let kr = random_signal(&mut rng, 200);
        let mut conv = Convolver::new();
        let [l, r] = conv.convolve_binaural_truncated(&signal, &kl, &kr, 900);
        assert_eq!(l, conv.convolve_truncated(&signal, &kl, 900));
        // The right kernel is shorter, so its FFT size may differ: compare numerically.
        assert_close_relative(&r, &direct_convolve_truncated(&signal, &kr, 900), 1e-4);
        let [l0, r0] = conv.convolve_binaural_truncated(&signal, &[], &kr, 900);
        assert!(l0.iter().all(|&v| v == 0.0));
        assert_eq!(r0, r);
    }

    #[test]
    fn reused_source_spectrum_gives_the_bits_of_a_fresh_convolver() {
        let bits = |[l, r]: [Vec<f32>; 2]| -> Vec<u32> { l.iter().chain(&r).map(|v| v.to_bits()).collect() };
        let mut rng = Pcg32::new(31, 2);
        let source = random_signal(&mut rng, 1_600);
        let mut other = source.clone();
        other[700] = -other[700];
        let mut zero = vec![0.0f32; 1_600];
        let mut negative_zero = zero.clone();
        negative_zero[5] = -0.0;
        zero[6] = 1.0;
        negative_zero[6] = 1.0;
        let kernels: Vec<[Vec<f32>; 2]> =
            (0..3).map(|_| [random_signal(&mut rng, 1_200), random_signal(&mut rng, 1_200)]).collect();
        let mut reused = Convolver::new();
        // Same source with new kernels (the cached case), then sources that differ in one
        // sample, in one length, or only in the sign of a zero: each must match a fresh convolver.
        for (signal, [kl, kr]) in [
            (&source[..], &kernels[0]),
            (&source[..], &kernels[1]),
            (&other[..], &kernels[1]),
            (&other[..1_500], &kernels[2]),
            (&zero[..], &kernels[2]),
            (&negative_zero[..], &kernels[2]),
        ] {
            let want = Convolver::new().convolve_binaural_truncated(signal, kl, kr, 1_600);
            assert_eq!(bits(reused.convolve_binaural_truncated(signal, kl, kr, 1_600)), bits(want));
        }
    }

    #[test]
    fn empty_inputs_give_zeros() {
        assert_eq!(fft_convolve_truncated(&[], &[1.0], 3), vec![0.0; 3]);
        assert_eq!(fft_convolve_truncated(&[1.0], &[], 3), vec![0.0; 3]);
        assert!(fft_convolve_truncated(&[1.0], &[1.0], 0).is_empty());
        assert_eq!(direct_convolve_truncated(&[1.0, 2.0], &[1.0, 1.0], 4), vec![1.0, 3.0, 2.0, 0.0]);
    }
}

//! The simulator's one FFT: radix-2 decimation in time on split real/imaginary `f32` arrays,
//! used by the hearing path (the convolution and the spectrogram: [`FftPlan`], [`RealFftPlan`])
//! and by the acoustic renderer (its early windows and band noise: [`Fft`]).
//!
//! We own the FFT instead of using rustfft because observations must be bit-identical natively
//! and in wasm32: rustfft picks SIMD code paths per target, which reorder floating-point work.
//! Here every butterfly is plain scalar `f32` arithmetic in a fixed order (Rust never fuses
//! multiply-adds on its own, and vectorising independent butterflies does not change their
//! results), and twiddles come from `libm` in `f64`, rounded once to `f32`.
//!
//! Both plans share the twiddle table and the radix-2 stage loop. They differ in their first two
//! stages, and that difference is kept on purpose: [`FftPlan`] rotates the second stage's odd
//! half by exactly `∓i`, while [`Fft`] multiplies it by the rounded twiddle (`cos(π/2)` rounds
//! to 6.1e-17, not 0), so the two give different last bits, and the golden digests pin both (the
//! hearing path's observations and the renderer's impulse responses).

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
pub enum FftError {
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
    twiddles: Twiddles,
}

/// Split real/imaginary work arrays for [`FftPlan`]; reused across calls so transforms do not
/// allocate.
#[derive(Clone, Debug, Default)]
pub struct FftScratch {
    re: Vec<f32>,
    im: Vec<f32>,
}

impl FftPlan {
    pub fn new(len: usize) -> Result<Self, FftError> {
        if len == 0 || !len.is_power_of_two() {
            return Err(FftError::NotPowerOfTwo { len });
        }
        if len > MAX_FFT_LEN {
            return Err(FftError::TooLarge { len });
        }
        let bits = len.trailing_zeros();
        let quad_sources = if len >= 4 {
            (0..len / 4).map(|q| ((4 * q) as u32).reverse_bits() >> (32 - bits)).collect()
        } else {
            Vec::new()
        };
        Ok(FftPlan { len, quad_sources, twiddles: Twiddles::new(len) })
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
        radix2_stages(re, im, &self.twiddles, 4, INVERSE);
    }
}

/// The twiddles of every radix-2 stage below `len`: the stage of half-size `h` (1, 2, 4, …,
/// `len/2`) uses entries `h − 1 .. 2h − 1`, entry `j` = `e^{−iπj/h}`, so the inner loop reads them
/// in order and a table built for `len` serves every smaller power of two as its prefix. Stored
/// split: real parts, imaginary parts, and the negated imaginary parts (the inverse's conjugate).
#[derive(Clone, Debug)]
struct Twiddles {
    re: Vec<f32>,
    im: Vec<f32>,
    im_conj: Vec<f32>,
}

impl Twiddles {
    fn new(len: usize) -> Twiddles {
        let mut re = Vec::with_capacity(len.saturating_sub(1));
        let mut im = Vec::with_capacity(len.saturating_sub(1));
        let mut half = 1;
        while half < len {
            for j in 0..half {
                let w = Complex32::from_angle_rad(-core::f64::consts::PI * j as f64 / half as f64);
                re.push(w.re);
                im.push(w.im);
            }
            half *= 2;
        }
        let im_conj = im.iter().map(|&v| -v).collect();
        Twiddles { re, im, im_conj }
    }

    /// The stage of half-size `half`: real and imaginary parts of `e^{∓iπj/half}` (`−` forward).
    fn stage(&self, half: usize, inverse: bool) -> (&[f32], &[f32]) {
        let im = if inverse { &self.im_conj } else { &self.im };
        (&self.re[half - 1..2 * half - 1], &im[half - 1..2 * half - 1])
    }
}

/// The radix-2 stages of half-size `first_half`, `2·first_half`, … `< re.len()` over data already
/// in bit-reversed order with the earlier stages done.
#[inline(always)]
fn radix2_stages(re: &mut [f32], im: &mut [f32], twiddles: &Twiddles, first_half: usize, inverse: bool) {
    let n = re.len();
    let mut half = first_half;
    while half < n {
        let (tw_re, tw_im) = twiddles.stage(half, inverse);
        for (block_re, block_im) in re.chunks_exact_mut(2 * half).zip(im.chunks_exact_mut(2 * half)) {
            let (a_re, b_re) = block_re.split_at_mut(half);
            let (a_im, b_im) = block_im.split_at_mut(half);
            butterflies(a_re, a_im, b_re, b_im, tw_re, tw_im);
        }
        half *= 2;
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

/// A complex FFT for every power-of-two size up to a maximum, in place on split real/imaginary
/// arrays: the acoustic renderer's (its early windows and band noise come in several sizes, and
/// one twiddle table serves them all as its prefixes).
///
/// Its first stage only adds and subtracts; every later stage, the second included, multiplies
/// by the table's twiddles, where [`FftPlan`] rotates the second stage exactly. The renderer's
/// impulse responses, and so the golden digests, are these bits.
#[derive(Clone, Debug)]
pub struct Fft {
    max_len: u32,
    twiddles: Twiddles,
}

impl Fft {
    /// A plan for sizes up to `max_len` (rounded up to a power of two, at least 2).
    pub fn new(max_len: u32) -> Fft {
        let max_len = max_len.max(2).next_power_of_two();
        Fft { max_len, twiddles: Twiddles::new(max_len as usize) }
    }

    pub fn max_len(&self) -> u32 {
        self.max_len
    }

    /// In-place forward transform `X[k] = Σ x[n]·e^{−2πikn/N}`; `re.len()` must be a power of two
    /// no larger than [`Fft::max_len`].
    pub fn forward(&self, re: &mut [f32], im: &mut [f32]) {
        self.transform(re, im, false);
    }

    /// In-place inverse transform without the `1/N` factor: `x[n] = Σ X[k]·e^{+2πikn/N}`.
    pub fn inverse_unscaled(&self, re: &mut [f32], im: &mut [f32]) {
        self.transform(re, im, true);
    }

    fn transform(&self, re: &mut [f32], im: &mut [f32], inverse: bool) {
        let n = re.len();
        assert!(n == im.len() && n.is_power_of_two() && n as u32 <= self.max_len, "bad FFT size {n}");
        if n < 2 {
            return;
        }
        bit_reverse_permute(re, im);
        // First stage (twiddle 1) on its own: no multiplications.
        for (r, i) in re.chunks_exact_mut(2).zip(im.chunks_exact_mut(2)) {
            let (ar, ai, br, bi) = (r[0], i[0], r[1], i[1]);
            r[0] = ar + br;
            i[0] = ai + bi;
            r[1] = ar - br;
            i[1] = ai - bi;
        }
        radix2_stages(re, im, &self.twiddles, 2, inverse);
    }
}

fn bit_reverse_permute(re: &mut [f32], im: &mut [f32]) {
    let n = re.len();
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = ((i as u32).reverse_bits() >> (32 - bits)) as usize;
        if j > i {
            re.swap(i, j);
            im.swap(i, j);
        }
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
    pub fn new(len: usize) -> Result<Self, FftError> {
        if len < 2 || !len.is_power_of_two() {
            return Err(FftError::NotPowerOfTwo { len });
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
        assert_eq!(FftPlan::new(0).unwrap_err(), FftError::NotPowerOfTwo { len: 0 });
        assert!(FftPlan::new(12).is_err());
        assert!(RealFftPlan::new(1).is_err());
    }

    #[test]
    fn the_renderers_fft_matches_a_naive_dft_and_inverts() {
        let n = 16;
        let fft = Fft::new(64);
        let x: Vec<f32> = (0..n).map(|i| libm::sinf(i as f32 * 0.7) + 0.1 * i as f32).collect();
        let mut re = x.clone();
        let mut im = vec![0.0; n];
        fft.forward(&mut re, &mut im);
        let x64: Vec<(f64, f64)> = x.iter().map(|&v| (f64::from(v), 0.0)).collect();
        let got: Vec<Complex32> = re.iter().zip(&im).map(|(&r, &i)| Complex32::new(r, i)).collect();
        assert!(rel_err(&got, &naive_dft(&x64, false)) < 2e-6);
        fft.inverse_unscaled(&mut re, &mut im);
        for (t, &v) in x.iter().enumerate() {
            assert!((re[t] / n as f32 - v).abs() < 1e-5);
        }
    }

    /// The renderer's FFT had its own table, `cos(πk/h)` and `sin(πk/h)` with the sign applied
    /// in the butterfly (`±1 · sin`, which is `±sin` exactly); the shared table stores
    /// `e^{−iπk/h}` and its conjugate. They are the same bits because `libm`'s cos is even and
    /// its sin odd, which this checks over every stage the renderer can use: its plan is at most
    /// 2^19 long (`max_rir_s` ≤ 4 s at 96 kHz, the config's limits).
    #[test]
    fn the_shared_twiddles_are_the_renderers_former_ones_bit_for_bit() {
        let len = 1usize << 19;
        let table = Twiddles::new(len);
        let mut half = 1;
        while half < len {
            let (fwd_re, fwd_im) = table.stage(half, false);
            let (inv_re, inv_im) = table.stage(half, true);
            for k in 0..half {
                let phase = core::f64::consts::PI * k as f64 / half as f64;
                let (c, s) = (libm::cos(phase) as f32, libm::sin(phase) as f32);
                assert_eq!(fwd_re[k].to_bits(), c.to_bits(), "h = {half}, k = {k}");
                assert_eq!(inv_re[k].to_bits(), c.to_bits(), "h = {half}, k = {k}");
                assert_eq!(fwd_im[k].to_bits(), (-s).to_bits(), "h = {half}, k = {k}");
                assert_eq!(inv_im[k].to_bits(), s.to_bits(), "h = {half}, k = {k}");
            }
            half *= 2;
        }
    }

    /// The two plans keep different second stages (exact `∓i` against the rounded twiddle), so
    /// on some inputs they differ in the last bits; both are pinned by golden digests.
    #[test]
    fn both_plans_compute_the_same_transform_to_rounding() {
        let mut rng = Pcg32::new(13, 1);
        let n = 256;
        let x: Vec<Complex32> =
            (0..n).map(|_| Complex32::new(rng.range_f32(-1.0, 1.0), rng.range_f32(-1.0, 1.0))).collect();
        let mut a = x.clone();
        FftPlan::new(n).unwrap().forward(&mut a);
        let (mut re, mut im): (Vec<f32>, Vec<f32>) = x.iter().map(|z| (z.re, z.im)).unzip();
        Fft::new(n as u32).forward(&mut re, &mut im);
        let b: Vec<(f64, f64)> = re.iter().zip(&im).map(|(&r, &i)| (f64::from(r), f64::from(i))).collect();
        assert!(rel_err(&a, &b) < 1e-6);
    }
}

//! Convolution for the audio path: FFT convolution with cached plans ([`Convolver`], the hearing
//! pipeline's clip ⊛ RIR) and the direct sum as its reference. The FFT itself is [`crate::fft`].

use crate::fft::{Complex32, FftError, RealFftPlan};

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
    pub fn real(&mut self, len: usize) -> Result<&mut RealFftPlan, FftError> {
        if len < 2 || !len.is_power_of_two() {
            return Err(FftError::NotPowerOfTwo { len });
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

    #[test]
    fn bad_sizes_are_errors() {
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

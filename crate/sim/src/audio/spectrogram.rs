//! The `spectrogram` observation, exactly as SoundSpaces computes it (spec §2.3).
//!
//! Per channel: `|STFT|` (n_fft 512, hop 160, a 400-sample periodic Hann window zero-padded
//! centred to 512, `center=True` frames), then 4×4 mean pooling over (freq, time) with the
//! array zero-padded up to multiples of 4 (skimage `block_reduce(…, np.mean)`: the padding zeros
//! are averaged in), then `log1p`; channels are stacked last. Magnitude, not power; no other
//! normalisation. The recipe does not depend on the sample rate — only the number of samples
//! does — so 1 s at 16 kHz gives `(65, 26, 2)` and 1 s at 44.1 kHz gives `(65, 69, 2)`.
//!
//! `center=True` pads `n_fft/2` samples on both sides. librosa ≥ 0.10 pads with zeros
//! ([`PadMode::Constant`], our default); the older librosa the SoundSpaces code was written
//! against reflected the signal ([`PadMode::Reflect`]). The two differ only in the STFT frames
//! whose window reaches the padding (the first two and the last one to three) and so only in the
//! pooled time columns holding them (for 1 s at 16 kHz: columns 0, 24 and 25).
//!
//! Everything is scalar `f32` in a fixed order with `libm` maths, so the output is bit-identical
//! natively and in wasm32. The values are checked against librosa + skimage by
//! `tests/reference/spectrogram_reference.py` and `crate/sim/tests/spectrogram.rs`.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::fft::{Complex32, RealFftPlan};

/// FFT size of each STFT frame.
pub const N_FFT: usize = 512;
/// Samples between successive frame starts.
pub const HOP_SAMPLES: usize = 160;
/// Length of the Hann window before it is zero-padded (centred) to [`N_FFT`].
pub const WIN_SAMPLES: usize = 400;
/// Side of the square mean-pooling block over (freq, time).
pub const POOL_BLOCK: usize = 4;
/// One-sided STFT bins, `N_FFT/2 + 1`.
pub const STFT_BINS: usize = N_FFT / 2 + 1;

/// How `center=True` extends the signal by `N_FFT/2` on each side.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PadMode {
    /// Zeros: librosa ≥ 0.10's default.
    #[default]
    Constant,
    /// Mirror without repeating the edge sample (numpy `pad(mode="reflect")`): librosa < 0.10's
    /// default, which the SoundSpaces code of its time used. Signals shorter than the padding are
    /// reflected repeatedly, as numpy does.
    Reflect,
}

/// Shape of a spectrogram observation, `H × W × C` = (freq_bins, frames, channels).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SpectrogramShape {
    /// Pooled frequency rows (65 for n_fft 512).
    pub freq_bins: usize,
    /// Pooled time columns.
    pub frames: usize,
    pub channels: usize,
}

impl SpectrogramShape {
    /// The shape for `num_samples` per channel.
    pub fn for_samples(num_samples: usize, channels: usize) -> Self {
        SpectrogramShape {
            freq_bins: STFT_BINS.div_ceil(POOL_BLOCK),
            frames: stft_frames(num_samples).div_ceil(POOL_BLOCK),
            channels,
        }
    }

    /// The binaural shape for the one-second clips SoundSpaces renders at `sample_rate_hz`.
    pub fn binaural_one_second(sample_rate_hz: u32) -> Self {
        Self::for_samples(sample_rate_hz as usize, 2)
    }

    /// `[H, W, C]`, the order of the flat data.
    pub fn dims(&self) -> [usize; 3] {
        [self.freq_bins, self.frames, self.channels]
    }

    /// Number of values, `H·W·C`.
    pub fn len(&self) -> usize {
        self.freq_bins * self.frames * self.channels
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of `(freq_bin, frame, channel)` in the row-major `H × W × C` data.
    pub fn index(&self, freq_bin: usize, frame: usize, channel: usize) -> usize {
        (freq_bin * self.frames + frame) * self.channels + channel
    }
}

/// STFT frames with `center=True`: `1 + num_samples / hop` (librosa's count).
pub fn stft_frames(num_samples: usize) -> usize {
    1 + num_samples / HOP_SAMPLES
}

#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum SpectrogramError {
    #[error("channel {channel} has {got} samples but channel 0 has {expected}")]
    ChannelLengthMismatch { channel: usize, expected: usize, got: usize },
    #[error("a spectrogram needs at least one channel")]
    NoChannels,
}

/// Precomputed window and FFT plan plus scratch buffers: build once, call
/// [`SpectrogramPlan::compute_into`] every step without allocating.
#[derive(Clone, Debug)]
pub struct SpectrogramPlan {
    pad_mode: PadMode,
    fft: RealFftPlan,
    /// The 400-sample periodic Hann window, stored without its zero padding; it sits at offset
    /// [`WINDOW_OFFSET`] inside each 512-sample frame.
    window: Vec<f32>,
    /// The channel with `N_FFT/2` padding on both sides.
    padded: Vec<f32>,
    /// The current frame, windowed and packed as `x[2n] + i·x[2n+1]` (`N_FFT/2` values; the
    /// window's zero-padded ends stay 0).
    frame: Vec<Complex32>,
    /// `|STFT|` of the current frame.
    magnitudes: Vec<f32>,
    /// Pooled sums for one channel, `freq_bins × frames`.
    pooled: Vec<f32>,
}

/// Where the window starts inside a frame: librosa's `pad_center` puts `(512 − 400) / 2` zeros
/// before it.
pub const WINDOW_OFFSET: usize = (N_FFT - WIN_SAMPLES) / 2;

impl Default for SpectrogramPlan {
    fn default() -> Self {
        Self::new(PadMode::default())
    }
}

impl SpectrogramPlan {
    pub fn new(pad_mode: PadMode) -> Self {
        // scipy `get_window("hann", 400, fftbins=True)`: periodic, w[n] = 0.5 − 0.5·cos(2πn/400).
        let window = (0..WIN_SAMPLES)
            .map(|n| (0.5 - 0.5 * libm::cos(2.0 * core::f64::consts::PI * n as f64 / WIN_SAMPLES as f64)) as f32)
            .collect();
        SpectrogramPlan {
            pad_mode,
            fft: RealFftPlan::new(N_FFT).expect("N_FFT is a power of two"),
            window,
            padded: Vec::new(),
            frame: vec![Complex32::ZERO; N_FFT / 2],
            magnitudes: vec![0.0; STFT_BINS],
            pooled: Vec::new(),
        }
    }

    pub fn pad_mode(&self) -> PadMode {
        self.pad_mode
    }

    /// The binaural spectrogram as flat `H × W × 2` data (see [`SpectrogramShape`]).
    pub fn compute(&mut self, left: &[f32], right: &[f32]) -> Result<Vec<f32>, SpectrogramError> {
        let mut out = Vec::new();
        self.compute_into(left, right, &mut out)?;
        Ok(out)
    }

    /// [`SpectrogramPlan::compute`] into a reused buffer (resized to fit); returns the shape.
    pub fn compute_into(
        &mut self,
        left: &[f32],
        right: &[f32],
        out: &mut Vec<f32>,
    ) -> Result<SpectrogramShape, SpectrogramError> {
        self.compute_channels_into(&[left, right], out)
    }

    /// Any number of equally long channels, stacked last in the given order.
    pub fn compute_channels_into(
        &mut self,
        channels: &[&[f32]],
        out: &mut Vec<f32>,
    ) -> Result<SpectrogramShape, SpectrogramError> {
        let first = channels.first().ok_or(SpectrogramError::NoChannels)?;
        let num_samples = first.len();
        if let Some((channel, c)) = channels.iter().enumerate().find(|(_, c)| c.len() != num_samples) {
            return Err(SpectrogramError::ChannelLengthMismatch { channel, expected: num_samples, got: c.len() });
        }
        let shape = SpectrogramShape::for_samples(num_samples, channels.len());
        out.clear();
        out.resize(shape.len(), 0.0);
        for (c, samples) in channels.iter().enumerate() {
            self.pooled_sums(samples, shape);
            // Every block averages 16 cells, padding zeros included (skimage semantics).
            let inv_block = 1.0 / (POOL_BLOCK * POOL_BLOCK) as f32;
            for (cell, &sum) in self.pooled.iter().enumerate() {
                out[cell * shape.channels + c] = libm::log1pf(sum * inv_block);
            }
        }
        Ok(shape)
    }

    /// Fills `self.pooled` (`freq_bins × frames`, row-major) with the 4×4 block sums of `|STFT|`.
    fn pooled_sums(&mut self, samples: &[f32], shape: SpectrogramShape) {
        pad_centered(samples, self.pad_mode, &mut self.padded);
        self.pooled.clear();
        self.pooled.resize(shape.freq_bins * shape.frames, 0.0);
        for t in 0..stft_frames(samples.len()) {
            let windowed = &self.padded[t * HOP_SAMPLES + WINDOW_OFFSET..t * HOP_SAMPLES + WINDOW_OFFSET + WIN_SAMPLES];
            // Pack the windowed frame as x[2n] + i·x[2n+1]; the zero-padded window ends stay 0.
            let frame = &mut self.frame[..N_FFT / 2];
            let pairs = windowed.chunks_exact(2).zip(self.window.chunks_exact(2));
            for (z, (x, w)) in frame[WINDOW_OFFSET / 2..(WINDOW_OFFSET + WIN_SAMPLES) / 2].iter_mut().zip(pairs) {
                *z = Complex32::new(x[0] * w[0], x[1] * w[1]);
            }
            // The FFT reads the frame in bit-reversed order: from this buffer rather than through a
            // window test per sample, whose branches that order makes unpredictable.
            self.fft.magnitudes_packed(|j| frame[j], &mut self.magnitudes);
            // Frame t adds its 4-bin group sums to pooled column t / 4.
            let column = t / POOL_BLOCK;
            for (row, group) in self.magnitudes.chunks(POOL_BLOCK).enumerate() {
                self.pooled[row * shape.frames + column] += group.iter().sum::<f32>();
            }
        }
    }
}

/// `samples` with `N_FFT/2` samples of padding on each side, into `padded`.
fn pad_centered(samples: &[f32], mode: PadMode, padded: &mut Vec<f32>) {
    let pad = N_FFT / 2;
    let n = samples.len();
    padded.clear();
    padded.resize(n + 2 * pad, 0.0);
    padded[pad..pad + n].copy_from_slice(samples);
    if mode == PadMode::Reflect && n > 0 {
        for i in 0..pad {
            // Padded index `i` is signal index `i − pad` (left) and `n + i` (right).
            padded[pad - 1 - i] = samples[reflect_index(-(i as i64) - 1, n)];
            padded[pad + n + i] = samples[reflect_index((n + i) as i64, n)];
        }
    }
}

/// numpy `reflect` extension: period `2(n − 1)`, mirror at both ends without repeating them.
fn reflect_index(i: i64, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as i64 - 1);
    let r = i.rem_euclid(period);
    if r < n as i64 {
        r as usize
    } else {
        (period - r) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_match_soundspaces() {
        assert_eq!(SpectrogramShape::binaural_one_second(16_000).dims(), [65, 26, 2]);
        assert_eq!(SpectrogramShape::binaural_one_second(44_100).dims(), [65, 69, 2]);
        assert_eq!(stft_frames(16_000), 101);
        assert_eq!(stft_frames(44_100), 276);
    }

    #[test]
    fn reflect_index_follows_numpy() {
        // np.pad([0, 1, 2, 3], 7, mode="reflect") = [1 0 1 2 3 2 1 | 0 1 2 3 | 2 1 0 1 2 3 2]
        let left: Vec<usize> = (1..=7).rev().map(|k| reflect_index(-k, 4)).collect();
        let right: Vec<usize> = (4..11).map(|k| reflect_index(k, 4)).collect();
        assert_eq!(left, [1, 0, 1, 2, 3, 2, 1]);
        assert_eq!(right, [2, 1, 0, 1, 2, 3, 2]);
        assert_eq!(reflect_index(-5, 1), 0);
    }

    #[test]
    fn silence_is_zero_and_errors_are_reported() {
        let mut plan = SpectrogramPlan::default();
        let zeros = vec![0.0; 16_000];
        let out = plan.compute(&zeros, &zeros).unwrap();
        assert_eq!(out.len(), 65 * 26 * 2);
        assert!(out.iter().all(|&v| v == 0.0));
        assert_eq!(
            plan.compute(&zeros, &zeros[1..]).unwrap_err(),
            SpectrogramError::ChannelLengthMismatch { channel: 1, expected: 16_000, got: 15_999 }
        );
        assert_eq!(plan.compute_channels_into(&[], &mut Vec::new()).unwrap_err(), SpectrogramError::NoChannels);
        // Empty and tiny inputs still give one frame, in both pad modes.
        for mode in [PadMode::Constant, PadMode::Reflect] {
            let mut plan = SpectrogramPlan::new(mode);
            assert_eq!(plan.compute(&[], &[]).unwrap().len(), 65 * 2);
            assert_eq!(plan.compute(&[0.5], &[0.25]).unwrap().len(), 65 * 2);
        }
    }

    #[test]
    fn channels_are_independent_and_interleaved_last() {
        let tone: Vec<f32> = (0..4_000).map(|n| libm::sinf(0.3 * n as f32)).collect();
        let zeros = vec![0.0; 4_000];
        let mut plan = SpectrogramPlan::default();
        let both = plan.compute(&tone, &zeros).unwrap();
        let swapped = plan.compute(&zeros, &tone).unwrap();
        for cell in 0..both.len() / 2 {
            assert_eq!(both[2 * cell], swapped[2 * cell + 1]);
            assert_eq!(both[2 * cell + 1], 0.0);
        }
        assert!(both.iter().any(|&v| v > 1.0));
    }

    #[test]
    fn reuse_gives_identical_results() {
        let a: Vec<f32> = (0..16_000).map(|n| libm::sinf(0.01 * n as f32)).collect();
        let b: Vec<f32> = (0..16_000).map(|n| libm::cosf(0.2 * n as f32)).collect();
        let mut plan = SpectrogramPlan::new(PadMode::Reflect);
        let first = plan.compute(&a, &b).unwrap();
        let _ = plan.compute(&b[..5_000], &a[..5_000]).unwrap();
        assert_eq!(plan.compute(&a, &b).unwrap(), first);
    }
}

//! SoundSpaces' `intensity` sensor (spec §4.2, `avwan_sensors.py` Intensity), which AV-WaN's
//! acoustic map records at every visited pose: the loudness of the direct sound's onset.
//!
//! On the binaural one-second waveform, the onset is the first sample (earliest over the two
//! channels) whose value exceeds [`ONSET_FRACTION`] × the waveform's global maximum; the
//! intensity is the mean square (not its root) of the [`WINDOW_SAMPLES`] samples of both channels
//! from there. numpy's `argmax` of an all-false row is 0, so a channel that never crosses the
//! threshold (e.g. silence) counts as onset 0, as in the reference.

/// Samples per channel that the intensity averages over.
pub const WINDOW_SAMPLES: usize = 150;
/// The onset is where the waveform first exceeds this fraction of its maximum.
pub const ONSET_FRACTION: f32 = 0.1;

/// Mean square of the onset window of a binaural waveform; 0 for an empty one.
pub fn onset_intensity(left: &[f32], right: &[f32]) -> f32 {
    let peak = left.iter().chain(right).copied().fold(f32::NEG_INFINITY, f32::max);
    if !peak.is_finite() {
        return 0.0;
    }
    let threshold = ONSET_FRACTION * peak;
    let first_above = |channel: &[f32]| channel.iter().position(|&v| v > threshold).unwrap_or(0);
    let onset = first_above(left).min(first_above(right));
    let mut sum_of_squares = 0.0f64;
    let mut count = 0u32;
    for channel in [left, right] {
        let window = channel.get(onset..).unwrap_or(&[]);
        for &v in window.iter().take(WINDOW_SAMPLES) {
            sum_of_squares += f64::from(v) * f64::from(v);
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        (sum_of_squares / f64::from(count)) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intensity_is_the_mean_square_of_150_samples_from_the_earliest_onset() {
        // Left crosses 0.1 × peak at 10, right at 5: the window starts at 5 on both channels.
        let mut left = vec![0.0f32; 400];
        let mut right = vec![0.0f32; 400];
        left[10] = 1.0;
        right[5] = 0.5;
        right[200] = 0.7; // outside the window [5, 155)
        let want = ((1.0f64 + 0.25) / 300.0) as f32;
        assert_eq!(onset_intensity(&left, &right), want);
    }

    #[test]
    fn silence_and_empty_waveforms_have_zero_intensity() {
        assert_eq!(onset_intensity(&[0.0; 64], &[0.0; 64]), 0.0);
        assert_eq!(onset_intensity(&[], &[]), 0.0);
    }

    #[test]
    fn a_window_near_the_end_averages_only_the_samples_left() {
        let mut left = vec![0.0f32; 100];
        let mut right = vec![0.0f32; 100];
        left[90] = 2.0;
        right[95] = 1.0;
        // Window [90, 100): 10 samples per channel, 20 in all.
        assert_eq!(onset_intensity(&left, &right), 5.0 / 20.0);
        // A channel that never crosses the threshold has its onset at 0 (numpy's argmax of an
        // all-false row), so the window starts at the beginning: [0, 150) ∩ [0, 100).
        assert_eq!(onset_intensity(&left, &[0.0; 100]), (4.0f64 / 200.0) as f32);
    }
}

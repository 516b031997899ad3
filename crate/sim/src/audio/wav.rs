//! The one WAV encoder (its reader is [`super::decode`]): interleaved IEEE float or 16-bit PCM,
//! as bytes. Callers write them (the simulator touches no file system), so `sasavan listen`,
//! `sasavan rir` and the sound pack's clips all share one header layout.

use thiserror::Error;

/// How samples are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WavSamples {
    /// IEEE float (format 3, with the `fact` chunk): exact.
    Float32,
    /// 16-bit PCM, each sample clamped to ±1 first (the sound pack's clips).
    Pcm16Clamped,
    /// 16-bit PCM, scaled down to a 0.99 peak when any sample would clip (what a listener gets).
    Pcm16Normalized,
}

#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum WavError {
    #[error("a WAV file holds 1 to 65,535 channels, not {channels}")]
    Channels { channels: usize },
    #[error("{frames} frames of {channels} channels at {sample_rate_hz} Hz do not fit in a WAV file (4 GiB)")]
    TooLarge { frames: usize, channels: usize, sample_rate_hz: u32 },
}

/// `channels` (the longest sets the length; shorter ones are padded with silence) at
/// `sample_rate_hz`, as a complete WAV file.
pub fn encode(channels: &[&[f32]], sample_rate_hz: u32, samples: WavSamples) -> Result<Vec<u8>, WavError> {
    let n_channels =
        u16::try_from(channels.len()).ok().filter(|&n| n > 0).ok_or(WavError::Channels { channels: channels.len() })?;
    let frames = channels.iter().map(|c| c.len()).max().unwrap_or(0);
    let float = samples == WavSamples::Float32;
    let bytes_per_sample: u16 = if float { 4 } else { 2 };
    let too_large = WavError::TooLarge { frames, channels: channels.len(), sample_rate_hz };
    let block_align = n_channels.checked_mul(bytes_per_sample).ok_or_else(|| too_large.clone())?;
    let byte_rate = sample_rate_hz.checked_mul(u32::from(block_align)).ok_or_else(|| too_large.clone())?;
    let (fmt_len, fact_len): (u32, u32) = if float { (18, 12) } else { (16, 0) };
    let data_len = u32::try_from(frames as u64 * u64::from(block_align))
        .ok()
        .filter(|&d| d <= u32::MAX - (4 + 8 + fmt_len + fact_len + 8))
        .ok_or_else(|| too_large.clone())?;
    let frames_u32 = u32::try_from(frames).map_err(|_| too_large)?;

    let mut out = Vec::with_capacity(data_len as usize + 64);
    out.extend_from_slice(b"RIFF");
    out.extend_from_slice(&(4 + 8 + fmt_len + fact_len + 8 + data_len).to_le_bytes());
    out.extend_from_slice(b"WAVEfmt ");
    out.extend_from_slice(&fmt_len.to_le_bytes());
    out.extend_from_slice(&(if float { 3u16 } else { 1u16 }).to_le_bytes());
    out.extend_from_slice(&n_channels.to_le_bytes());
    out.extend_from_slice(&sample_rate_hz.to_le_bytes());
    out.extend_from_slice(&byte_rate.to_le_bytes());
    out.extend_from_slice(&block_align.to_le_bytes());
    out.extend_from_slice(&(bytes_per_sample * 8).to_le_bytes());
    if float {
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(b"fact");
        out.extend_from_slice(&4u32.to_le_bytes());
        out.extend_from_slice(&frames_u32.to_le_bytes());
    }
    out.extend_from_slice(b"data");
    out.extend_from_slice(&data_len.to_le_bytes());
    let peak = channels.iter().flat_map(|c| c.iter()).fold(0.0f32, |m, v| m.max(v.abs()));
    let scale = if peak > 0.99 { 0.99 / peak } else { 1.0 };
    for i in 0..frames {
        for c in channels {
            let v = c.get(i).copied().unwrap_or(0.0);
            match samples {
                WavSamples::Float32 => out.extend_from_slice(&v.to_le_bytes()),
                WavSamples::Pcm16Clamped => {
                    out.extend_from_slice(&((v.clamp(-1.0, 1.0) * 32767.0).round() as i16).to_le_bytes());
                }
                WavSamples::Pcm16Normalized => {
                    let s = (v * scale * 32767.0).round().clamp(-32768.0, 32767.0) as i16;
                    out.extend_from_slice(&s.to_le_bytes());
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::audio::decode::decode_mono;

    #[test]
    fn a_mono_pcm16_clip_has_the_canonical_44_byte_header() {
        let bytes = encode(&[&[0.5, -2.0, 0.0]], 16_000, WavSamples::Pcm16Clamped).unwrap();
        let mut want = Vec::new();
        want.extend_from_slice(b"RIFF");
        want.extend_from_slice(&(36u32 + 6).to_le_bytes());
        want.extend_from_slice(b"WAVEfmt ");
        want.extend_from_slice(&16u32.to_le_bytes());
        for v in [1u16, 1] {
            want.extend_from_slice(&v.to_le_bytes());
        }
        for v in [16_000u32, 32_000] {
            want.extend_from_slice(&v.to_le_bytes());
        }
        for v in [2u16, 16] {
            want.extend_from_slice(&v.to_le_bytes());
        }
        want.extend_from_slice(b"data");
        want.extend_from_slice(&6u32.to_le_bytes());
        for s in [16384i16, -32767, 0] {
            want.extend_from_slice(&s.to_le_bytes());
        }
        assert_eq!(bytes, want, "clamped, not normalised: -2.0 becomes -32767");
    }

    #[test]
    fn encoded_files_decode_back_to_their_samples() {
        let left: Vec<f32> = (0..160).map(|i| (i as f32 * 0.1).sin() * 0.5).collect();
        let right: Vec<f32> = left.iter().map(|v| -v).collect();
        for samples in [WavSamples::Float32, WavSamples::Pcm16Clamped, WavSamples::Pcm16Normalized] {
            let bytes = encode(&[&left, &right], 16_000, samples).unwrap();
            let (mono, rate) = decode_mono(&bytes, "t.wav").unwrap_or_else(|e| panic!("{samples:?}: {e:?}"));
            assert_eq!((rate, mono.len()), (16_000, 160), "{samples:?}");
            // Left and right cancel in the downmix, whatever the format.
            assert!(mono.iter().all(|v| v.abs() < 1e-4), "{samples:?}");
        }
        let loud = encode(&[&[2.0, -1.0]], 8_000, WavSamples::Pcm16Normalized).unwrap();
        let (mono, _) = decode_mono(&loud, "loud.wav").unwrap();
        assert!((mono[0] - 0.99).abs() < 1e-3 && (mono[1] + 0.495).abs() < 1e-3, "scaled to a 0.99 peak: {mono:?}");
    }

    #[test]
    fn impossible_files_are_errors() {
        assert_eq!(encode(&[], 16_000, WavSamples::Float32), Err(WavError::Channels { channels: 0 }));
        assert!(matches!(encode(&[&[0.0]], u32::MAX, WavSamples::Float32), Err(WavError::TooLarge { .. })));
    }
}

//! openal-soft's `.mhr` HRTF files (`MinPHR02`), converted into `sasavan-hrtf/1`.
//!
//! `MinPHR02` (openal-soft 1.19, `Alc/hrtf.c`): magic, u32 sample rate, u8 sample type (0 = s16,
//! 1 = s24), u8 channel type (0 = left ear only, 1 = both), u8 taps, u8 field count; per field a
//! u16 distance (mm), u8 elevation count and one u8 azimuth count per elevation (elevations
//! evenly spaced from −90° to +90°, azimuth `i` at `360·i/count` degrees clockwise from the
//! front); then the taps of every response (little-endian, interleaved by ear for both-ear files)
//! and one u8 delay in samples per response (and ear). A left-only file is mirrored: the right
//! ear at azimuth `i` is the left ear at `count − i`. Only the nearest field is kept.
//!
//! Delays are re-referenced to the head centre: the front direction (elevation 0, azimuth 0) is
//! subtracted, so a source straight ahead reaches both ears at 0 s, like the spherical head.

use sasavan_sim::acoustics::hrtf_measured::encode;

/// Converts `.mhr` bytes (`file` names it in errors) into `sasavan-hrtf/1` bytes.
pub fn mhr_to_sasavan(bytes: &[u8], file: &str) -> Result<Vec<u8>, String> {
    let fail = |reason: &str| format!("{file}: {reason}");
    if bytes.get(..8) != Some(b"MinPHR02") {
        let magic = String::from_utf8_lossy(bytes.get(..8).unwrap_or(bytes)).to_string();
        return Err(fail(&format!("unsupported HRTF format {magic:?} (only MinPHR02 is read)")));
    }
    let at = |i: usize| bytes.get(i).copied().ok_or_else(|| fail("truncated header"));
    let rate =
        u32::from_le_bytes(bytes.get(8..12).ok_or_else(|| fail("truncated header"))?.try_into().unwrap_or([0; 4]));
    let (sample_type, channel_type, taps, fields) = (at(12)?, at(13)?, at(14)? as usize, at(15)?);
    let sample_bytes = match sample_type {
        0 => 2,
        1 => 3,
        t => return Err(fail(&format!("unknown sample type {t}"))),
    };
    let ears = match channel_type {
        0 => 1,
        1 => 2,
        t => return Err(fail(&format!("unknown channel type {t}"))),
    };
    if fields == 0 || taps == 0 {
        return Err(fail("no fields or no taps"));
    }
    let mut pos = 16;
    let mut field_layouts = Vec::new();
    for _ in 0..fields {
        let distance_mm = u16::from_le_bytes([at(pos)?, at(pos + 1)?]);
        let elevations = at(pos + 2)? as usize;
        let counts: Vec<u32> = (0..elevations).map(|e| at(pos + 3 + e).map(u32::from)).collect::<Result<_, _>>()?;
        if elevations < 2 || counts.contains(&0) {
            return Err(fail("a field with fewer than two elevations or an empty ring"));
        }
        pos += 3 + elevations;
        field_layouts.push((distance_mm, counts));
    }
    let total: usize = field_layouts.iter().map(|(_, c)| c.iter().sum::<u32>() as usize).sum();
    let expected = pos + total * taps * ears * sample_bytes + total * ears;
    if bytes.len() != expected {
        return Err(fail(&format!("{} bytes, the header announces {expected}", bytes.len())));
    }
    let coefficients = pos;
    let delays_at = coefficients + total * taps * ears * sample_bytes;
    let sample = |response: usize, tap: usize, ear: usize| -> f32 {
        let i = coefficients + ((response * taps + tap) * ears + ear) * sample_bytes;
        if sample_bytes == 2 {
            f32::from(i16::from_le_bytes([bytes[i], bytes[i + 1]])) / 32768.0
        } else {
            let v = i32::from_le_bytes([0, bytes[i], bytes[i + 1], bytes[i + 2]]) >> 8;
            v as f32 / 8_388_608.0
        }
    };
    let delay = |response: usize, ear: usize| f32::from(bytes[delays_at + response * ears + ear]) / rate as f32;
    // The nearest field: openal-soft stores fields farthest first, so pick the smallest distance.
    let (nearest, _) = field_layouts.iter().enumerate().min_by_key(|(_, (d, _))| *d).ok_or_else(|| fail("no field"))?;
    let first_response: usize = field_layouts[..nearest].iter().map(|(_, c)| c.iter().sum::<u32>() as usize).sum();
    let counts = &field_layouts[nearest].1;
    let n_el = counts.len();
    let rings: Vec<(f32, u32)> =
        counts.iter().enumerate().map(|(e, &c)| (-90.0 + 180.0 * e as f32 / (n_el - 1) as f32, c)).collect();
    let mut ring_start = Vec::with_capacity(n_el);
    let mut s = first_response;
    for &c in counts {
        ring_start.push(s);
        s += c as usize;
    }
    // (left response, right response, right ear index within it) of ring e, azimuth i.
    let ears_of = |e: usize, i: usize| -> [(usize, usize); 2] {
        let c = counts[e] as usize;
        if ears == 2 {
            [(ring_start[e] + i, 0), (ring_start[e] + i, 1)]
        } else {
            [(ring_start[e] + i, 0), (ring_start[e] + (c - i) % c, 0)]
        }
    };
    let front_ring = rings.iter().position(|r| r.0.abs() < 1e-3).ok_or_else(|| fail("no elevation-0 ring"))?;
    let [fl, fr] = ears_of(front_ring, 0);
    let reference = 0.5 * (delay(fl.0, fl.1) + delay(fr.0, fr.1));
    let mut directions = Vec::with_capacity(counts.iter().sum::<u32>() as usize);
    for (e, &c) in counts.iter().enumerate() {
        for i in 0..c as usize {
            let [(l, le), (r, re)] = ears_of(e, i);
            directions.push((
                delay(l, le) - reference,
                delay(r, re) - reference,
                (0..taps).map(|t| sample(l, t, le)).collect(),
                (0..taps).map(|t| sample(r, t, re)).collect(),
            ));
        }
    }
    encode(rate, &rings, &directions).map_err(|e| fail(&e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sasavan_sim::acoustics::{Ear, MeasuredHrtfData, Vec3};

    /// A left-only s16 file: 3 elevations (−90, 0, 90) with 1, 4, 1 azimuths, 2 taps; the left
    /// ear's delay is 10 samples for a source on the right (azimuth 1), 0 on the left.
    fn tiny_mhr() -> Vec<u8> {
        let mut v = b"MinPHR02".to_vec();
        v.extend_from_slice(&44_100u32.to_le_bytes());
        v.extend_from_slice(&[0, 0, 2, 1]);
        v.extend_from_slice(&1400u16.to_le_bytes());
        v.extend_from_slice(&[3, 1, 4, 1]);
        let gains = [0.5f32, 0.5, 0.2, 0.5, 0.9, 0.5];
        for g in gains {
            v.extend_from_slice(&((g * 32767.0) as i16).to_le_bytes());
            v.extend_from_slice(&0i16.to_le_bytes());
        }
        v.extend_from_slice(&[5, 5, 10, 5, 0, 5]);
        v
    }

    #[test]
    fn left_only_files_are_mirrored_and_delays_referenced_to_the_front() {
        let bytes = mhr_to_sasavan(&tiny_mhr(), "tiny.mhr").unwrap();
        let h = MeasuredHrtfData::from_bytes(&bytes, "tiny").unwrap();
        assert_eq!(h.direction_count(), 6);
        let fs = 44_100.0;
        // Source on the right: left ear late (10 − 5 samples), right ear early (mirror: 0 − 5).
        assert!((h.delay_s(Vec3::X, Ear::Left) - 5.0 / fs).abs() < 1e-7);
        assert!((h.delay_s(Vec3::X, Ear::Right) + 5.0 / fs).abs() < 1e-7);
        assert!(h.delay_s(Vec3::NEG_Z, Ear::Left).abs() < 1e-9);
        let right = h.ear_response(Vec3::X, Ear::Right).magnitude_at(0.0);
        let left = h.ear_response(Vec3::X, Ear::Left).magnitude_at(0.0);
        assert!(right > 0.85 && left < 0.25, "right {right} left {left}");
    }

    #[test]
    fn wrong_sizes_and_formats_are_refused() {
        let mut b = tiny_mhr();
        b.pop();
        assert!(mhr_to_sasavan(&b, "t.mhr").unwrap_err().contains("header announces"));
        assert!(mhr_to_sasavan(b"MinPHR03xxxxxxxx", "t.mhr").unwrap_err().contains("MinPHR03"));
    }
}

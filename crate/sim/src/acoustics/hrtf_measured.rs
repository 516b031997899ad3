//! A measured HRTF (e.g. MIT KEMAR), read from bytes in the `sasavan-hrtf/1` format.
//!
//! The sim never reads files: `sasavan sounds fetch` converts openal-soft's `default-44100.mhr`
//! (MIT KEMAR, minimum-phase, 828 directions) into this format in the sound cache, and the host
//! hands the bytes to [`MeasuredHrtf::from_bytes`].
//!
//! **Format `sasavan-hrtf/1`** (all little-endian):
//!
//! | field | type |
//! | --- | --- |
//! | magic `SASHRTF1` | 8 bytes |
//! | sample rate (Hz) | u32 |
//! | taps per impulse response | u32 |
//! | number of elevation rings | u32 |
//! | per ring, lowest first: elevation (degrees), azimuth count | f32, u32 |
//! | per direction, ring by ring, azimuth `i` at `360·i/count` degrees clockwise from straight ahead (towards the right ear): left delay (s), right delay (s), left taps, right taps | f32, f32, f32 × taps, f32 × taps |
//!
//! Delays are relative to the head centre (a source straight ahead reaches both ears at 0), the
//! taps are the (minimum-phase) responses after that delay.
//!
//! **How the renderer uses it.** Each arrival gets, per ear, the measured magnitude response
//! (interpolated bilinearly between the four nearest measured directions, and linearly over
//! frequency between the `taps + 1` DFT bins of the zero-padded response) and the measured delay
//! (interpolated the same way), as a zero-phase filter plus a pure delay. The minimum-phase part
//! of the measured phase (a few tens of µs of frequency-dependent group delay) is dropped; the
//! ITD, the ILD spectrum and the pinna's spectral shape are kept.

use super::hrtf::Ear;
use glam::Vec3;
use std::sync::Arc;

const MAGIC: &[u8; 8] = b"SASHRTF1";

/// Why HRTF bytes could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("measured HRTF {name}: {reason}")]
pub struct HrtfDataError {
    pub name: String,
    pub reason: String,
}

/// One elevation ring of measured directions.
#[derive(Clone, Debug, PartialEq)]
struct Ring {
    elevation_rad: f32,
    azimuths: u32,
    /// Index of the ring's first direction.
    first: u32,
}

/// The decoded table: per direction and ear, a delay and a magnitude spectrum.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredHrtfData {
    sample_rate_hz: u32,
    taps: u32,
    rings: Vec<Ring>,
    /// `[direction][ear]` delay in seconds.
    delays_s: Vec<[f32; 2]>,
    /// `[direction][ear]` magnitudes at `k·fs/(2·taps)`, `k = 0..=taps`, flattened.
    magnitudes: Vec<f32>,
}

/// One ear's measured response to one direction (interpolated).
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredEarResponse {
    pub delay_s: f32,
    /// Magnitudes at `k·bin_hz`, `k = 0..magnitudes.len()`.
    pub magnitudes: Vec<f32>,
    pub bin_hz: f32,
}

impl MeasuredEarResponse {
    /// The magnitude at `frequency_hz`, linear between bins, the last bin's above them.
    pub fn magnitude_at(&self, frequency_hz: f32) -> f32 {
        magnitude_at(&self.magnitudes, self.bin_hz, frequency_hz)
    }
}

pub(crate) fn magnitude_at(magnitudes: &[f32], bin_hz: f32, frequency_hz: f32) -> f32 {
    let last = magnitudes.len().saturating_sub(1);
    let pos = (frequency_hz / bin_hz).max(0.0);
    let j = pos as usize;
    if j >= last {
        return magnitudes.get(last).copied().unwrap_or(1.0);
    }
    let w = pos - j as f32;
    magnitudes[j] + w * (magnitudes[j + 1] - magnitudes[j])
}

impl MeasuredHrtfData {
    /// Parses `sasavan-hrtf/1` bytes; `name` is used in errors.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<MeasuredHrtfData, HrtfDataError> {
        let fail = |reason: String| HrtfDataError { name: name.to_string(), reason };
        let mut r = Reader { bytes, at: 0 };
        if r.take(8).map_err(fail)? != MAGIC {
            return Err(fail("not a sasavan-hrtf/1 file (bad magic)".into()));
        }
        let sample_rate_hz = r.u32().map_err(fail)?;
        let taps = r.u32().map_err(fail)?;
        let ring_count = r.u32().map_err(fail)?;
        if !(8_000..=192_000).contains(&sample_rate_hz) {
            return Err(fail(format!("sample rate {sample_rate_hz} Hz out of range")));
        }
        if !(1..=1024).contains(&taps) || !(1..=360).contains(&ring_count) {
            return Err(fail(format!("implausible size: {taps} taps, {ring_count} rings")));
        }
        let mut rings = Vec::with_capacity(ring_count as usize);
        let mut first = 0u32;
        let mut previous = f32::NEG_INFINITY;
        for i in 0..ring_count {
            let elevation_deg = r.f32().map_err(fail)?;
            let azimuths = r.u32().map_err(fail)?;
            if !(elevation_deg.is_finite() && (-90.0..=90.0).contains(&elevation_deg) && elevation_deg > previous) {
                return Err(fail(format!("ring {i}: elevation {elevation_deg}° not increasing within [-90, 90]")));
            }
            if !(1..=3600).contains(&azimuths) {
                return Err(fail(format!("ring {i}: {azimuths} azimuths")));
            }
            previous = elevation_deg;
            rings.push(Ring { elevation_rad: elevation_deg.to_radians(), azimuths, first });
            first += azimuths;
        }
        let directions = first as usize;
        let n = taps as usize;
        let bins = n + 1;
        let mut delays_s = Vec::with_capacity(directions);
        let mut magnitudes = Vec::with_capacity(directions * 2 * bins);
        let mut ir = vec![0.0f32; n];
        for d in 0..directions {
            let delays = [r.f32().map_err(fail)?, r.f32().map_err(fail)?];
            if delays.iter().any(|x| !x.is_finite() || x.abs() > 0.01) {
                return Err(fail(format!("direction {d}: delay {delays:?} s is not within ±10 ms")));
            }
            delays_s.push(delays);
            for _ear in 0..2 {
                for t in ir.iter_mut() {
                    *t = r.f32().map_err(fail)?;
                    if !t.is_finite() {
                        return Err(fail(format!("direction {d}: non-finite tap")));
                    }
                }
                // |DFT| of the response zero-padded to 2·taps, bins 0..=taps.
                for k in 0..bins {
                    let (mut re, mut im) = (0.0f64, 0.0f64);
                    for (t, &h) in ir.iter().enumerate() {
                        let phase = -core::f64::consts::PI * (k * t) as f64 / n as f64;
                        re += f64::from(h) * libm::cos(phase);
                        im += f64::from(h) * libm::sin(phase);
                    }
                    magnitudes.push(libm::sqrt(re * re + im * im) as f32);
                }
            }
        }
        if r.at != bytes.len() {
            return Err(fail(format!("{} trailing bytes", bytes.len() - r.at)));
        }
        Ok(MeasuredHrtfData { sample_rate_hz, taps, rings, delays_s, magnitudes })
    }

    pub fn sample_rate_hz(&self) -> u32 {
        self.sample_rate_hz
    }

    pub fn direction_count(&self) -> u32 {
        self.delays_s.len() as u32
    }

    /// Spacing of the magnitude bins.
    pub fn bin_hz(&self) -> f32 {
        self.sample_rate_hz as f32 / (2 * self.taps) as f32
    }

    /// The four nearest measured directions of `direction_in_head` with bilinear weights
    /// (elevation between the two bracketing rings, azimuth between two neighbours on each).
    fn neighbours(&self, direction_in_head: Vec3) -> [(u32, f32); 4] {
        let d = direction_in_head.normalize_or(Vec3::NEG_Z);
        let elevation = libm::asinf(d.y.clamp(-1.0, 1.0));
        // Clockwise from straight ahead (−z) towards the right ear (+x).
        let mut azimuth = libm::atan2f(d.x, -d.z);
        if azimuth < 0.0 {
            azimuth += 2.0 * core::f32::consts::PI;
        }
        let upper = self.rings.iter().position(|r| r.elevation_rad >= elevation).unwrap_or(self.rings.len() - 1);
        let lower = upper.saturating_sub(1);
        let (lo, hi) = (&self.rings[lower], &self.rings[upper]);
        let w_hi = if upper == lower || hi.elevation_rad <= lo.elevation_rad {
            1.0
        } else {
            ((elevation - lo.elevation_rad) / (hi.elevation_rad - lo.elevation_rad)).clamp(0.0, 1.0)
        };
        let on_ring = |ring: &Ring, w: f32| -> [(u32, f32); 2] {
            let pos = azimuth / (2.0 * core::f32::consts::PI) * ring.azimuths as f32;
            let i0 = (pos as u32).min(ring.azimuths - 1);
            let frac = (pos - i0 as f32).clamp(0.0, 1.0);
            let i1 = (i0 + 1) % ring.azimuths;
            [(ring.first + i0, w * (1.0 - frac)), (ring.first + i1, w * frac)]
        };
        let [a, b] = on_ring(lo, 1.0 - w_hi);
        let [c, e] = on_ring(hi, w_hi);
        [a, b, c, e]
    }

    /// The interpolated delay of `ear` for a source in `direction_in_head` (head frame: x right,
    /// y up, −z forward).
    pub fn delay_s(&self, direction_in_head: Vec3, ear: Ear) -> f32 {
        let e = ear_index(ear);
        self.neighbours(direction_in_head).iter().map(|&(d, w)| w * self.delays_s[d as usize][e]).sum()
    }

    /// The interpolated response of `ear` (delay and magnitude spectrum).
    pub fn ear_response(&self, direction_in_head: Vec3, ear: Ear) -> MeasuredEarResponse {
        let mut magnitudes = vec![0.0f32; self.taps as usize + 1];
        let delay_s = self.response_into(direction_in_head, ear, &mut magnitudes);
        MeasuredEarResponse { delay_s, magnitudes, bin_hz: self.bin_hz() }
    }

    /// Like [`MeasuredHrtfData::ear_response`], writing the magnitudes into `out`
    /// (`taps + 1` long) and returning the delay.
    pub fn response_into(&self, direction_in_head: Vec3, ear: Ear, out: &mut [f32]) -> f32 {
        let e = ear_index(ear);
        let bins = self.taps as usize + 1;
        out.fill(0.0);
        let mut delay = 0.0;
        for (d, w) in self.neighbours(direction_in_head) {
            if w == 0.0 {
                continue;
            }
            delay += w * self.delays_s[d as usize][e];
            let base = (d as usize * 2 + e) * bins;
            for (o, &m) in out.iter_mut().zip(&self.magnitudes[base..base + bins]) {
                *o += w * m;
            }
        }
        delay
    }

    /// Number of magnitude bins per response.
    pub fn bins(&self) -> u32 {
        self.taps + 1
    }
}

fn ear_index(ear: Ear) -> usize {
    match ear {
        Ear::Left => 0,
        Ear::Right => 1,
    }
}

/// Writes a table in `sasavan-hrtf/1` (used by the converter, and by tests to build tables).
/// `directions` is ring by ring: `(left delay, right delay, left taps, right taps)`.
pub fn encode(
    sample_rate_hz: u32,
    rings: &[(f32, u32)],
    directions: &[(f32, f32, Vec<f32>, Vec<f32>)],
) -> Result<Vec<u8>, String> {
    let taps = directions.first().map_or(0, |d| d.2.len());
    let expected: u32 = rings.iter().map(|r| r.1).sum();
    if directions.len() != expected as usize {
        return Err(format!("{} directions for rings holding {expected}", directions.len()));
    }
    let mut out = Vec::with_capacity(20 + rings.len() * 8 + directions.len() * (8 + 8 * taps));
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&sample_rate_hz.to_le_bytes());
    out.extend_from_slice(&(taps as u32).to_le_bytes());
    out.extend_from_slice(&(rings.len() as u32).to_le_bytes());
    for &(elevation, count) in rings {
        out.extend_from_slice(&elevation.to_le_bytes());
        out.extend_from_slice(&count.to_le_bytes());
    }
    for (i, (dl, dr, left, right)) in directions.iter().enumerate() {
        if left.len() != taps || right.len() != taps {
            return Err(format!("direction {i}: tap counts differ"));
        }
        out.extend_from_slice(&dl.to_le_bytes());
        out.extend_from_slice(&dr.to_le_bytes());
        for t in left.iter().chain(right) {
            out.extend_from_slice(&t.to_le_bytes());
        }
    }
    Ok(out)
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len()).ok_or_else(|| {
            format!("truncated: needed {n} bytes at offset {}, the file has {}", self.at, self.bytes.len())
        })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32()?))
    }
}

/// A measured HRTF as it sits in a config: a name (what config files store) and, once a host
/// attached it, the data. A config that names a measured HRTF whose data was not attached is
/// refused by the renderer with a message saying how to get it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(from = "MeasuredHrtfName", into = "MeasuredHrtfName")]
pub struct MeasuredHrtf {
    pub name: String,
    pub data: Option<Arc<MeasuredHrtfData>>,
}

impl MeasuredHrtf {
    pub fn new(name: &str, data: Arc<MeasuredHrtfData>) -> MeasuredHrtf {
        MeasuredHrtf { name: name.to_string(), data: Some(data) }
    }
}

/// What a config file stores of a measured HRTF.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MeasuredHrtfName {
    name: String,
}

impl From<MeasuredHrtfName> for MeasuredHrtf {
    fn from(n: MeasuredHrtfName) -> Self {
        MeasuredHrtf { name: n.name, data: None }
    }
}

impl From<MeasuredHrtf> for MeasuredHrtfName {
    fn from(m: MeasuredHrtf) -> Self {
        MeasuredHrtfName { name: m.name }
    }
}

impl PartialEq for MeasuredHrtf {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && match (&self.data, &other.data) {
                (Some(a), Some(b)) => Arc::ptr_eq(a, b) || a == b,
                (None, None) => true,
                _ => false,
            }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy table: two rings, the right ear's response louder and earlier for sources on the right.
    fn toy() -> MeasuredHrtfData {
        let rings = [(-10.0, 4), (10.0, 4)];
        let mut dirs = Vec::new();
        for _ring in 0..2 {
            for i in 0..4 {
                let x = libm::sinf(i as f32 * core::f32::consts::FRAC_PI_2);
                let (dl, dr) = (3e-4 * x, -3e-4 * x);
                let gain_r = 1.0 + 0.5 * x;
                let gain_l = 1.0 - 0.5 * x;
                dirs.push((dl, dr, vec![gain_l, 0.0, 0.0, 0.0], vec![gain_r, 0.0, 0.0, 0.0]));
            }
        }
        let bytes = encode(44_100, &rings, &dirs).unwrap();
        MeasuredHrtfData::from_bytes(&bytes, "toy").unwrap()
    }

    #[test]
    fn lookup_interpolates_between_directions() {
        let h = toy();
        let right = h.ear_response(Vec3::X, Ear::Right);
        assert!((right.delay_s + 3e-4).abs() < 1e-7, "{}", right.delay_s);
        assert!((right.magnitude_at(1000.0) - 1.5).abs() < 1e-5);
        // Half way between front (gain 1) and right (1.5).
        let diag = Vec3::new(1.0, 0.0, -1.0).normalize();
        let r = h.ear_response(diag, Ear::Right);
        assert!((r.magnitude_at(5000.0) - 1.25).abs() < 1e-4, "{:?}", r.magnitudes);
        assert!(h.delay_s(Vec3::NEG_X, Ear::Left) < 0.0);
    }

    #[test]
    fn configs_name_a_measured_hrtf_and_renderers_need_its_data() {
        use crate::acoustics::{golden_scene, AcousticConfig, AcousticRenderer, Hrtf};
        let config: AcousticConfig =
            serde_json::from_str(r#"{"hrtf": {"model": "measured", "name": "kemar-openal-44100"}}"#).unwrap();
        let Hrtf::Measured(m) = &config.hrtf else { panic!("{:?}", config.hrtf) };
        assert_eq!(m.name, "kemar-openal-44100");
        let err = AcousticRenderer::new(&golden_scene(), config.clone()).unwrap_err().to_string();
        assert!(err.contains("hrtf") && err.contains("sasavan sounds fetch"), "{err}");
        let json = serde_json::to_string(&config.hrtf).unwrap();
        assert_eq!(json, r#"{"model":"measured","name":"kemar-openal-44100"}"#);

        // With data attached it renders, and the right ear hears a source on the right first
        // and louder.
        let attached = AcousticConfig {
            hrtf: Hrtf::Measured(MeasuredHrtf::new("toy", Arc::new(toy()))),
            ..AcousticConfig::free_field(16_000)
        };
        let renderer = AcousticRenderer::new(&golden_scene(), attached).unwrap();
        let receiver = Vec3::new(2.5, 1.5, 2.0);
        let rir = renderer.render_at(receiver + Vec3::X * 2.0, receiver, crate::agent::Rotation::from_quarter_turns(0));
        let energy = |x: &[f32]| x.iter().map(|v| v * v).sum::<f32>();
        let onset = |x: &[f32]| {
            let peak = x.iter().fold(0.0f32, |a, v| a.max(v.abs()));
            x.iter().position(|v| v.abs() > 0.5 * peak).unwrap_or(0)
        };
        assert!(energy(&rir.right) > 2.0 * energy(&rir.left));
        assert!(onset(&rir.right) < onset(&rir.left), "{} {}", onset(&rir.right), onset(&rir.left));
    }

    #[test]
    fn malformed_bytes_are_refused_with_a_reason() {
        let err = MeasuredHrtfData::from_bytes(b"SASHRTF1\x44\xac", "x.hrtf").unwrap_err();
        assert!(err.to_string().contains("x.hrtf") && err.to_string().contains("truncated"), "{err}");
        assert!(MeasuredHrtfData::from_bytes(b"nope", "y").unwrap_err().reason.contains("truncated"));
        let mut bytes = encode(44_100, &[(0.0, 1)], &[(0.0, 0.0, vec![1.0], vec![1.0])]).unwrap();
        bytes.push(0);
        assert!(MeasuredHrtfData::from_bytes(&bytes, "z").unwrap_err().reason.contains("trailing"));
    }
}

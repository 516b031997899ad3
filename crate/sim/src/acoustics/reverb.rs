//! Late reverberation: a diffuse-field energy model per room, coupled through apertures, rendered
//! as band-filtered, exponentially shaped noise.
//!
//! **Energy model.** Each room `i` is a diffuse field with energy density `wᵢ(t)` (Cremer &
//! Müller / Kuttruff's coupled rooms, generalised to N rooms):
//!
//! `Vᵢ·dwᵢ/dt = −(c/4)·(Aᵢ + Σⱼ Cᵢⱼ)·wᵢ + (c/4)·Σⱼ Cᵢⱼ·wⱼ`,
//!
//! with `Aᵢ` the room's equivalent absorption area (surfaces, openings to the outside and air,
//! `4mV`) and `Cᵢⱼ` the coupling area to room `j`: the aperture area plus the shared wall area
//! times its energy transmission coefficient `10^(−TL/10)`. With the Eyring formula the surface
//! absorption is scaled by `−ln(1−ᾱ)/ᾱ`; apertures always exchange energy at the Sabine rate so
//! the exchange conserves energy.
//!
//! **Sabine is the default.** The specular image-source method (our early part, and the
//! pyroomacoustics / rir-generator references) decays *slower* than Eyring predicts in a shoebox:
//! axial paths meet fewer walls per metre than the mean free path assumes. In the validation room
//! (6 × 4 × 3 m, α = 0.2) a complete image-source response has T30 = 0.61 s, Sabine 0.54 s,
//! Eyring 0.48 s; Sabine keeps the late tail continuous with the early reflections. Eyring is
//! there for rooms meant to be strongly diffusing. The system is solved exactly on a 2 ms grid with the
//! matrix exponential (computed once per scene and band); a unit impulse in the source room starts
//! with `w = 4π/V` (the units in which the direct sound at distance r has energy 1/r²), so the
//! received energy rate `c·w(t) = (4πc/V)·e^{−t/τ}` is exactly the image-source arrival density of
//! that room — which is what makes the late tail energy-consistent with the early reflections.
//!
//! **Receiver.** A receiver hears `c·w` of its own room, plus, through each aperture of its room,
//! `c·wⱼ·Ω/4π` of the neighbour's field (Ω = solid angle of the aperture seen from the receiver;
//! half the neighbour's field when standing in the doorway).
//!
//! **Early/late crossover.** In the source room the tail supplies only the arrival density the
//! explicit image sources do not: with `N_stat(t) = 4π(ct)³/3V` the expected number of images
//! arriving before `t` and `N_early(t)` the number of lattice images of order ≤ the rendered order
//! that do, the tail weight on each grid step is the growth of `max(N_stat − N_early)` divided by
//! the growth of `N_stat`. In other rooms it fades in over the source room's mixing time after the
//! first arrival.
//!
//! **Signal.** Per band, seeded Gaussian noise is band-filtered once per renderer (the same
//! raised-cosine band weights as the early part, so equal envelopes give white noise); a RIR reads
//! it at a position derived from its source and receiver and multiplies each band by
//! `√(energy rate/fs)`. Left and right use partially coherent noise: the diffuse-field coherence
//! `sinc(k·d)` between two points `d = 2.2·a` apart (1 for the omni head).

use super::bands::{self, Bands};
use super::geometry::{AcousticGeometry, OUTSIDE};
use crate::fft::Fft;
use crate::material::{NUM_BANDS, OCTAVE_BANDS_HZ};
use crate::rng::Pcg32;
use serde::{Deserialize, Serialize};

/// Grid step of the energy model, seconds.
pub(crate) const ENVELOPE_STEP_S: f32 = 0.002;

/// How a room's absorption becomes a decay rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReverbFormula {
    /// `T60 = 0.161·V/(Σ S·α + 4mV)` (the default).
    Sabine,
    /// `T60 = 0.161·V/(−S·ln(1−ᾱ) + 4mV)`; more accurate than Sabine in absorbent rooms.
    Eyring,
}

/// Reverberation figures of one room, uncoupled (apertures counted as open windows).
#[derive(Clone, Debug, PartialEq)]
pub struct RoomAcoustics {
    /// The scene's name for the room.
    pub name: String,
    pub volume_m3: f32,
    pub surface_m2: f32,
    /// Mean absorption coefficient per band (apertures count as α = 1).
    pub mean_absorption: Bands,
    /// Reverberation time per band, seconds.
    pub rt60_s: Bands,
    /// Area of all openings in the room's boundary, m².
    pub aperture_m2: f32,
}

/// Scene-dependent part of the late model.
#[derive(Clone, Debug)]
pub(crate) struct LateModel {
    pub rooms: Vec<RoomAcoustics>,
    n_rooms: u32,
    pub n_steps: u32,
    /// Energy density `w[source room][receiver room][band][step]` for a unit impulse.
    density: Vec<f32>,
    /// Time at which the image sources of the rendered order stop being complete, per room.
    pub mixing_time_s: Vec<f32>,
}

impl LateModel {
    pub fn new(
        geometry: &AcousticGeometry,
        formula: ReverbFormula,
        air_absorption: bool,
        max_order: u32,
        max_rir_s: f32,
    ) -> LateModel {
        let c = geometry.speed_of_sound_m_s;
        let n = geometry.rooms.len();
        let air_m = if air_absorption { bands::air_energy_coefficient_per_m() } else { [0.0; NUM_BANDS] };

        // Coupling areas per band, symmetric.
        let mut coupling = vec![[0.0f32; NUM_BANDS]; n * n];
        for a in &geometry.apertures {
            if a.rooms[1] != OUTSIDE {
                let (i, j) = (a.rooms[0] as usize, a.rooms[1] as usize);
                for index in [i * n + j, j * n + i] {
                    for c in &mut coupling[index] {
                        *c += a.area_m2();
                    }
                }
            }
        }
        for (i, ri) in geometry.rooms.iter().enumerate() {
            for (k, pieces) in ri.sides.iter().enumerate() {
                for (j, rj) in geometry.rooms.iter().enumerate() {
                    if j <= i {
                        continue;
                    }
                    let Some(span) = shared_span(ri, rj, k) else { continue };
                    for p in pieces {
                        let len = (p.along1.min(span.1) - p.along0.max(span.0)).max(0.0);
                        let h = (p.y1.min(geometry.ceiling_m) - p.y0.max(0.0)).max(0.0);
                        for (b, t) in p.transmission.iter().enumerate() {
                            // Energy transmission coefficient = amplitude factor squared.
                            let area = len * h * t * t;
                            coupling[i * n + j][b] += area;
                            coupling[j * n + i][b] += area;
                        }
                    }
                }
            }
        }

        let mut rooms = Vec::with_capacity(n);
        // Own loss area per room and band (surfaces with the formula's correction, outside
        // openings, air).
        let mut own_loss = vec![[0.0f64; NUM_BANDS]; n];
        for (i, r) in geometry.rooms.iter().enumerate() {
            let aperture_m2: f32 = r.apertures.iter().map(|&a| geometry.apertures[a as usize].area_m2()).sum();
            let mut mean_absorption = [0.0; NUM_BANDS];
            let mut rt60_s = [0.0; NUM_BANDS];
            for b in 0..NUM_BANDS {
                let couple: f32 = (0..n).map(|j| coupling[i * n + j][b]).sum();
                let sabine_area = r.absorption_area_m2[b] + r.outside_opening_m2;
                let alpha_mean = ((sabine_area + couple) / r.surface_m2).clamp(1e-4, 0.999);
                let correction = match formula {
                    ReverbFormula::Sabine => 1.0,
                    ReverbFormula::Eyring => -libm::logf(1.0 - alpha_mean) / alpha_mean,
                };
                let air_area = 4.0 * air_m[b] * r.volume_m3;
                own_loss[i][b] = f64::from(sabine_area * correction + air_area);
                mean_absorption[b] = alpha_mean;
                let total = own_loss[i][b] as f32 + couple;
                rt60_s[b] = 24.0 * core::f32::consts::LN_10 * r.volume_m3 / (c * total.max(1e-6));
            }
            rooms.push(RoomAcoustics {
                name: String::new(),
                volume_m3: r.volume_m3,
                surface_m2: r.surface_m2,
                mean_absorption,
                rt60_s,
                aperture_m2,
            });
        }

        let n_steps = (libm::ceilf(max_rir_s / ENVELOPE_STEP_S) as u32) + 2;
        let mut density = vec![0.0f32; n * n * NUM_BANDS * n_steps as usize];
        for b in 0..NUM_BANDS {
            // M·w with M[i][i] = −c/(4Vᵢ)·(Aᵢ + Σ Cᵢⱼ), M[i][j] = c·Cᵢⱼ/(4Vᵢ).
            let mut m = vec![0.0f64; n * n];
            for i in 0..n {
                let v = f64::from(geometry.rooms[i].volume_m3);
                let mut diag = own_loss[i][b];
                for j in 0..n {
                    if j != i {
                        let cij = f64::from(coupling[i * n + j][b]);
                        diag += cij;
                        m[i * n + j] = f64::from(c) * cij / (4.0 * v);
                    }
                }
                m[i * n + i] = -f64::from(c) * diag / (4.0 * v);
            }
            for v in &mut m {
                *v *= f64::from(ENVELOPE_STEP_S);
            }
            let step = expm(&m, n);
            for s in 0..n {
                let mut w = vec![0.0f64; n];
                w[s] = 4.0 * core::f64::consts::PI / f64::from(geometry.rooms[s].volume_m3);
                for k in 0..n_steps as usize {
                    for (r, &wr) in w.iter().enumerate() {
                        density[((s * n + r) * NUM_BANDS + b) * n_steps as usize + k] = wr as f32;
                    }
                    let mut next = vec![0.0f64; n];
                    for (i, out) in next.iter_mut().enumerate() {
                        let row = &step[i * n..(i + 1) * n];
                        *out = row.iter().zip(&w).map(|(a, b)| a * b).sum();
                    }
                    w = next;
                }
            }
        }

        let images = image_count(max_order) as f32;
        let mixing_time_s = geometry
            .rooms
            .iter()
            .map(|r| libm::cbrtf(3.0 * r.volume_m3 * images / (4.0 * core::f32::consts::PI)) / c)
            .collect();
        LateModel { rooms, n_rooms: n as u32, n_steps, density, mixing_time_s }
    }

    /// Energy density of `receiver_room` at grid step `step` after an impulse in `source_room`.
    pub fn density(&self, source_room: u32, receiver_room: u32, band: usize, step: u32) -> f32 {
        let n = self.n_rooms as usize;
        let k = step.min(self.n_steps - 1) as usize;
        self.density
            [((source_room as usize * n + receiver_room as usize) * NUM_BANDS + band) * self.n_steps as usize + k]
    }
}

/// The span two rooms share along side `k` of the first, if the second's opposite side lies on
/// the same line.
fn shared_span(a: &super::geometry::AcousticRoom, b: &super::geometry::AcousticRoom, k: usize) -> Option<(f32, f32)> {
    let (line_a, line_b, span_a, span_b) = match k {
        0 => (a.rect_min.x, b.rect_max.x, (a.rect_min.y, a.rect_max.y), (b.rect_min.y, b.rect_max.y)),
        1 => (a.rect_max.x, b.rect_min.x, (a.rect_min.y, a.rect_max.y), (b.rect_min.y, b.rect_max.y)),
        2 => (a.rect_min.y, b.rect_max.y, (a.rect_min.x, a.rect_max.x), (b.rect_min.x, b.rect_max.x)),
        _ => (a.rect_max.y, b.rect_min.y, (a.rect_min.x, a.rect_max.x), (b.rect_min.x, b.rect_max.x)),
    };
    if (line_a - line_b).abs() > 0.05 {
        return None;
    }
    let span = (span_a.0.max(span_b.0), span_a.1.min(span_b.1));
    (span.1 - span.0 > 0.01).then_some(span)
}

/// Number of lattice images of order 1..=`order` of a shoebox (4n² + 2 of order n), plus the
/// direct sound.
pub(crate) fn image_count(order: u32) -> u32 {
    1 + (1..=order).map(|k| 4 * k * k + 2).sum::<u32>()
}

/// `exp(A)` for a small dense matrix by scaling and squaring with a Taylor series (f64, plain
/// arithmetic only, so it is bit-identical everywhere).
fn expm(a: &[f64], n: usize) -> Vec<f64> {
    let norm = (0..n).map(|i| a[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.25 {
        scale *= 0.5;
        squarings += 1;
    }
    let scaled: Vec<f64> = a.iter().map(|v| v * scale).collect();
    let mut result = identity(n);
    let mut term = identity(n);
    for k in 1..=14 {
        term = matmul(&term, &scaled, n);
        let inv = 1.0 / f64::from(k);
        for v in &mut term {
            *v *= inv;
        }
        for (r, t) in result.iter_mut().zip(&term) {
            *r += t;
        }
    }
    for _ in 0..squarings {
        result = matmul(&result, &result, n);
    }
    result
}

fn identity(n: usize) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = 1.0;
    }
    m
}

fn matmul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            for j in 0..n {
                out[i * n + j] += aik * b[k * n + j];
            }
        }
    }
    out
}

/// Band-filtered noise for both ears, circular, generated once per sample rate and seed.
#[derive(Clone, Debug)]
pub(crate) struct NoiseBank {
    pub len: u32,
    /// `noise[ear][band]`, each `len` samples; ear 0 = left.
    pub noise: [[Vec<f32>; NUM_BANDS]; 2],
}

impl NoiseBank {
    pub fn new(fft: &Fft, sample_rate_hz: u32, len: u32, seed: u64, coherence: Bands) -> NoiseBank {
        let len = len.next_power_of_two().max(1024);
        let n = len as usize;
        let spectrum = |stream: u64| -> (Vec<f32>, Vec<f32>) {
            let mut rng = Pcg32::new(seed, stream);
            let mut re: Vec<f32> = (0..n).map(|_| rng.gaussian()).collect();
            let mut im = vec![0.0f32; n];
            fft.forward(&mut re, &mut im);
            (re, im)
        };
        let a = spectrum(0x7265_7662_0001);
        let b = spectrum(0x7265_7662_0002);
        let band_noise = |spec: &(Vec<f32>, Vec<f32>), band: usize| -> Vec<f32> {
            let mut re = spec.0.clone();
            let mut im = spec.1.clone();
            for k in 0..n {
                let kk = k.min(n - k);
                let f = kk as f32 * sample_rate_hz as f32 / n as f32;
                let w = bands::band_weight(band, f) / n as f32;
                re[k] *= w;
                im[k] *= w;
            }
            fft.inverse_unscaled(&mut re, &mut im);
            re
        };
        let left: [Vec<f32>; NUM_BANDS] = std::array::from_fn(|band| band_noise(&a, band));
        let right: [Vec<f32>; NUM_BANDS] = std::array::from_fn(|band| {
            let g = coherence[band].clamp(-1.0, 1.0);
            let h = libm::sqrtf((1.0 - g * g).max(0.0));
            let other = band_noise(&b, band);
            left[band].iter().zip(&other).map(|(l, o)| g * l + h * o).collect()
        });
        NoiseBank { len, noise: [left, right] }
    }
}

/// Diffuse-field interaural coherence per band for a head of radius `a` (two points 2.2·a apart).
pub(crate) fn diffuse_coherence(head_radius_m: Option<f32>, c: f32) -> Bands {
    match head_radius_m {
        None => [1.0; NUM_BANDS],
        Some(a) => std::array::from_fn(|b| {
            let kd = 2.0 * core::f32::consts::PI * OCTAVE_BANDS_HZ[b] * 2.2 * a / c;
            libm::sinf(kd) / kd
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_diagonal_is_exponential() {
        let a = [-2.0, 0.0, 0.0, -0.5];
        let e = expm(&a, 2);
        assert!((e[0] - libm::exp(-2.0)).abs() < 1e-12 && (e[3] - libm::exp(-0.5)).abs() < 1e-12);
        assert!(e[1].abs() < 1e-15);
    }

    #[test]
    fn image_counts() {
        assert_eq!(image_count(0), 1);
        assert_eq!(image_count(1), 7);
        assert_eq!(image_count(2), 25);
        assert_eq!(image_count(3), 63);
    }
}

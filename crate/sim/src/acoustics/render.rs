//! Turning paths into binaural impulse responses.
//!
//! **Early part (frequency domain).** Each arrival contributes, per ear, the spectrum
//! `G(f)·H_ear(f)·e^{−2πif(τ + T_ear)}`: `G` is its six band gains interpolated over frequency
//! (see [`super::bands`]), `H_ear = P + α·Q` the head-shadow shelf and `T_ear` the ear's extra
//! delay. Because `H` is linear in `α`, arrivals are summed into two spectra per ear (`Σ G·z` and
//! `Σ α·G·z`) and the shelf is applied once at the end. Delays are exact (no rounding to
//! samples): the direct sound at distance r peaks at sample `round(r/c·fs)`. The spectrum is
//! synthesised over a window a power of two long, `margin` samples ahead of time zero so that the
//! symmetric ringing of fractional delays and band shaping neither wraps around nor spills into
//! the start; what would fall before t = 0 is dropped (RIRs are causal, as in SoundSpaces). A
//! raised-cosine roll-off over the top 1/8 of the band keeps the band-limited impulses compact.
//! One complex inverse FFT yields both ears of one heading.
//!
//! **Late part (time domain).** The band envelopes of [`super::reverb`] times the pre-filtered
//! noise bank, identical for the four headings (the late field is diffuse).
//!
//! **Headings.** The paths, band spectra and the late tail are computed once per source and
//! listening point; only the per-ear accumulation and the inverse FFT are repeated per heading.

use super::bands::{self, BinWeight};
use super::geometry::AcousticGeometry;
use super::hrtf::{shadow_parts, Ear, Hrtf};
use super::paths::{Arrival, PathSettings, Propagation};
use super::reverb::{diffuse_coherence, LateModel, NoiseBank, RoomAcoustics, ENVELOPE_STEP_S};
use super::{AcousticConfig, AcousticError, BinauralRir};
use crate::agent::{Rotation, EAR_HEIGHT_M};
use crate::digest::Fnv1a;
use crate::fft::Fft;
use crate::material::NUM_BANDS;
use crate::nav::NodeId;
use crate::scene::Scene;
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// Smallest early-synthesis window.
const MIN_EARLY_LEN: u32 = 256;
/// Spectral bins are processed in blocks of this many (the phasor recurrence steps per block).
const BLOCK: usize = 8;

/// Renders binaural RIRs for one scene. Immutable after construction, so one renderer can serve
/// many environments; the scene-independent tables (FFT, band tables, noise) sit behind an `Arc`
/// and are shared by [`AcousticRenderer::for_scene`].
#[derive(Clone, Debug)]
pub struct AcousticRenderer {
    config: AcousticConfig,
    geometry: AcousticGeometry,
    late: LateModel,
    node_positions: Vec<Vec2>,
    shared: Arc<Shared>,
}

/// What every heading at one listening point shares: the sound paths, the RIR length and the
/// late tail (diffuse, so the same for all headings). Made once per node by
/// [`AcousticRenderer::listening_point`]; [`AcousticRenderer::render_heading`] then synthesises
/// only the headings asked for.
#[derive(Clone, Debug)]
pub struct ListeningPoint {
    prop: Propagation,
    len: usize,
    tails: Option<[Vec<f32>; 2]>,
}

/// Everything that depends on the configuration but not on the scene.
#[derive(Debug)]
struct Shared {
    fft: Fft,
    /// Tables for the early windows 256, 512, …, `max_early_len`, by `log2(len) − 8`.
    tables: Vec<SpectralTable>,
    noise: Option<NoiseBank>,
    margin_samples: u32,
    max_rir_samples: u32,
}

/// Per-window-size constants of the early synthesis.
#[derive(Debug)]
struct SpectralTable {
    len: u32,
    /// `len/2 + 1` rounded up to a multiple of [`BLOCK`].
    padded_bins: u32,
    /// Head-shadow parts `P`, `Q` with the roll-off and the `1/len` of the inverse FFT folded in.
    p_re: Vec<f32>,
    p_im: Vec<f32>,
    q_re: Vec<f32>,
    q_im: Vec<f32>,
    /// Band interpolation: weight per bin and, per band pair `(b, b+1)`, its bin range.
    weight: Vec<f32>,
    runs: [(u32, u32); NUM_BANDS - 1],
}

impl AcousticRenderer {
    pub fn new(scene: &Scene, config: AcousticConfig) -> Result<AcousticRenderer, AcousticError> {
        config.validate()?;
        let fs = config.sample_rate_hz;
        let max_rir_samples = libm::ceilf(config.max_rir_s * fs as f32) as u32;
        let margin_samples = libm::ceilf(0.010 * fs as f32) as u32;
        let max_early_len = (max_rir_samples + 2 * margin_samples + 64).next_power_of_two().max(MIN_EARLY_LEN);
        let noise_len = max_rir_samples.next_power_of_two().max(1024);
        let fft = Fft::new(max_early_len.max(noise_len));
        let corner = config.hrtf.shadow_corner_rad_s();
        let mut tables = Vec::new();
        let mut len = MIN_EARLY_LEN;
        while len <= max_early_len {
            tables.push(SpectralTable::new(len, fs, corner));
            len *= 2;
        }
        let head_radius = match config.hrtf {
            Hrtf::SphericalHead { head_radius_m } => Some(head_radius_m),
            Hrtf::Measured(_) => Some(super::hrtf::DEFAULT_HEAD_RADIUS_M),
            Hrtf::Omni => None,
        };
        let noise = config.late_reverb.then(|| {
            NoiseBank::new(
                &fft,
                fs,
                noise_len,
                config.noise_seed,
                diffuse_coherence(head_radius, config.speed_of_sound_m_s),
            )
        });
        let shared = Arc::new(Shared { fft, tables, noise, margin_samples, max_rir_samples });
        Ok(AcousticRenderer::with_shared(scene, config, shared))
    }

    /// A renderer for another scene with the same configuration, reusing the FFT, band tables
    /// and noise bank (the expensive, scene-independent part of [`AcousticRenderer::new`]).
    pub fn for_scene(&self, scene: &Scene) -> AcousticRenderer {
        AcousticRenderer::with_shared(scene, self.config.clone(), Arc::clone(&self.shared))
    }

    fn with_shared(scene: &Scene, config: AcousticConfig, shared: Arc<Shared>) -> AcousticRenderer {
        let geometry = AcousticGeometry::new(scene, config.speed_of_sound_m_s);
        let late = LateModel::new(
            &geometry,
            config.reverb_formula,
            config.air_absorption,
            config.max_reflection_order,
            config.max_rir_s,
        );
        let mut late = late;
        for (room, spec) in late.rooms.iter_mut().zip(&scene.rooms) {
            room.name.clone_from(&spec.name);
        }
        let node_positions = scene.nav.nodes().iter().map(|n| n.position).collect();
        AcousticRenderer { config, geometry, late, node_positions, shared }
    }

    pub fn config(&self) -> &AcousticConfig {
        &self.config
    }

    /// Reverberation figures per room, in the scene's room order.
    pub fn room_acoustics(&self) -> &[RoomAcoustics] {
        &self.late.rooms
    }

    /// Index of the room `point` is in (the nearest room if it is in none), as acoustics sees it.
    pub fn room_of(&self, point: Vec3) -> u32 {
        self.geometry.room_of(Vec2::new(point.x, point.z))
    }

    /// Head-centre position of a listener standing on `node`, `None` if the node does not exist.
    pub fn receiver_position(&self, node: NodeId) -> Option<Vec3> {
        self.node_positions.get(node.index()).map(|p| Vec3::new(p.x, EAR_HEIGHT_M, p.y))
    }

    /// The sound paths from `source` to a head centred at `receiver`.
    pub fn arrivals(&self, source: Vec3, receiver: Vec3) -> Vec<Arrival> {
        self.propagate(source, receiver).arrivals
    }

    /// The binaural RIR at `receiver_node` facing `rotation`. Panics if the node is not in the
    /// scene's graph (a caller bug; see [`AcousticRenderer::receiver_position`]).
    pub fn render(&self, source: Vec3, receiver_node: NodeId, rotation: Rotation) -> BinauralRir {
        let receiver = self.receiver_position(receiver_node).expect("receiver node outside the navigation graph");
        self.render_at(source, receiver, rotation)
    }

    /// The RIRs for all four headings at `receiver_node`, indexed by [`Rotation::index`]; much
    /// cheaper than four calls to [`AcousticRenderer::render`].
    pub fn render_all_headings(&self, source: Vec3, receiver_node: NodeId) -> [BinauralRir; 4] {
        let receiver = self.receiver_position(receiver_node).expect("receiver node outside the navigation graph");
        self.render_all_headings_at(source, receiver)
    }

    /// The RIR for a head centred at an arbitrary point.
    pub fn render_at(&self, source: Vec3, receiver: Vec3, rotation: Rotation) -> BinauralRir {
        let mut out = self.render_headings(source, receiver, &[rotation]);
        out.pop().unwrap_or_else(|| BinauralRir::silent(self.config.sample_rate_hz, 1))
    }

    /// All four headings for a head centred at an arbitrary point.
    pub fn render_all_headings_at(&self, source: Vec3, receiver: Vec3) -> [BinauralRir; 4] {
        let mut rirs = self.render_headings(source, receiver, &Rotation::ALL).into_iter();
        std::array::from_fn(|_| rirs.next().unwrap_or_else(|| BinauralRir::silent(self.config.sample_rate_hz, 1)))
    }

    fn propagate(&self, source: Vec3, receiver: Vec3) -> Propagation {
        let settings = PathSettings {
            max_order: self.config.max_reflection_order,
            door_diffraction: self.config.door_diffraction,
            wall_transmission: self.config.wall_transmission,
            air_absorption: self.config.air_absorption,
            min_distance_m: self.config.min_distance_m,
        };
        self.geometry.propagate(source, receiver, &settings)
    }

    /// What the four headings at `receiver_node` share (paths, length, late tail), for
    /// [`AcousticRenderer::render_heading`]. Panics if the node is not in the scene's graph.
    pub fn listening_point(&self, source: Vec3, receiver_node: NodeId) -> ListeningPoint {
        let receiver = self.receiver_position(receiver_node).expect("receiver node outside the navigation graph");
        self.listening_point_at(source, receiver)
    }

    /// The RIR facing `rotation` at a [`ListeningPoint`]: the same bits as that heading of
    /// [`AcousticRenderer::render_all_headings`], for a quarter of its per-heading work.
    pub fn render_heading(&self, point: &ListeningPoint, rotation: Rotation) -> BinauralRir {
        let early = self.early(&point.prop, &[rotation], point.len).pop();
        let tail = point.tails.clone();
        match early {
            Some(early) => self.with_tail(tail, early, point.len),
            None => BinauralRir::silent(self.config.sample_rate_hz, 1),
        }
    }

    fn listening_point_at(&self, source: Vec3, receiver: Vec3) -> ListeningPoint {
        let fs = self.config.sample_rate_hz;
        let prop = self.propagate(source, receiver);
        let late = self.late_envelope(&prop);
        let max_delay_s = prop.arrivals.iter().map(|a| a.delay_s).fold(0.0, f32::max);
        let early_needed = libm::ceilf((max_delay_s + 0.001) * fs as f32) as u32;
        let len = late.as_ref().map_or(early_needed, |l| l.len_samples.max(early_needed));
        let len = len.clamp(1, self.shared.max_rir_samples) as usize;
        let tails = late.as_ref().map(|l| self.late_tail(l, source, receiver, len));
        ListeningPoint { prop, len, tails }
    }

    fn render_headings(&self, source: Vec3, receiver: Vec3, headings: &[Rotation]) -> Vec<BinauralRir> {
        let mut point = self.listening_point_at(source, receiver);
        let early = self.early(&point.prop, headings, point.len);
        let count = early.len();
        let mut out = Vec::with_capacity(count);
        for (h, early) in early.into_iter().enumerate() {
            // The late tail is the same for every heading: copy it, and move it into the last.
            let tail = match point.tails.as_mut() {
                Some(t) if h + 1 == count => Some([std::mem::take(&mut t[0]), std::mem::take(&mut t[1])]),
                Some(t) => Some([t[0].clone(), t[1].clone()]),
                None => None,
            };
            out.push(self.with_tail(tail, early, point.len));
        }
        out
    }

    /// One heading's RIR: its early part added onto the late tail (zeros without one).
    fn with_tail(
        &self,
        tail: Option<[Vec<f32>; 2]>,
        [early_left, early_right]: [Vec<f32>; 2],
        len: usize,
    ) -> BinauralRir {
        let [mut left, mut right] = tail.unwrap_or_else(|| [vec![0.0; len], vec![0.0; len]]);
        for (o, e) in left.iter_mut().zip(&early_left) {
            *o += e;
        }
        for (o, e) in right.iter_mut().zip(&early_right) {
            *o += e;
        }
        BinauralRir { sample_rate_hz: self.config.sample_rate_hz, left, right }
    }

    /// Early part for each heading, `[left, right]`, at most `len` samples.
    fn early(&self, prop: &Propagation, headings: &[Rotation], len: usize) -> Vec<[Vec<f32>; 2]> {
        let fs = self.config.sample_rate_hz;
        let margin = self.shared.margin_samples;
        // Arrivals that land after the end of the RIR are not synthesised.
        let horizon_s = len as f32 / fs as f32;
        let arrivals: Vec<&Arrival> = prop.arrivals.iter().filter(|a| a.delay_s < horizon_s).collect();
        let max_delay_s = arrivals.iter().map(|a| a.delay_s).fold(0.0, f32::max);
        let needed = libm::ceilf((max_delay_s + 0.001) * fs as f32) as u32 + 2 * margin + 16;
        let window = needed.next_power_of_two().max(MIN_EARLY_LEN);
        let Some(table) = self.shared.tables.iter().find(|t| t.len == window) else {
            return headings.iter().map(|_| [vec![0.0; len], vec![0.0; len]]).collect();
        };
        let bins = table.padded_bins as usize;
        let combos = headings.len() * 2;
        // u (Σ G·z) and v (Σ α·G·z) per (heading, ear), re and im.
        let mut acc = vec![0.0f32; combos * 4 * bins];
        let mut gains = vec![0.0f32; bins];
        let measured = match &self.config.hrtf {
            Hrtf::Measured(m) => m.data.as_deref(),
            _ => None,
        };
        // Measured HRTF: the arrival's gains times the ear's magnitude response, α = 1.
        let mut ear_gains = vec![0.0f32; if measured.is_some() { bins } else { 0 }];
        let mut magnitudes = vec![0.0f32; measured.map_or(0, |m| m.bins() as usize)];
        let bin_ratio = fs as f32 / window as f32 / measured.map_or(1.0, |m| m.bin_hz());
        for arrival in arrivals {
            table.band_spectrum(&arrival.band_gains, &mut gains);
            for (h, rotation) in headings.iter().enumerate() {
                let dir = head_from_world(arrival.direction, *rotation);
                for (e, ear) in Ear::BOTH.iter().enumerate() {
                    let (delay_s, alpha, spectrum) = match measured {
                        Some(m) => {
                            let delay_s = m.response_into(dir, *ear, &mut magnitudes);
                            apply_magnitudes(&gains, &magnitudes, bin_ratio, &mut ear_gains);
                            (delay_s, 1.0, &ear_gains)
                        }
                        None => {
                            let response = self.config.hrtf.ear_response(dir, *ear);
                            (response.delay_s, response.shadow_alpha, &gains)
                        }
                    };
                    let delay = f64::from(arrival.delay_s + delay_s) * f64::from(fs) + f64::from(margin);
                    let base = (h * 2 + e) * 4 * bins;
                    let (u_re, rest) = acc[base..base + 4 * bins].split_at_mut(bins);
                    let (u_im, rest) = rest.split_at_mut(bins);
                    let (v_re, v_im) = rest.split_at_mut(bins);
                    accumulate(u_re, u_im, v_re, v_im, spectrum, delay, window, alpha);
                }
            }
        }

        let n = window as usize;
        let half = n / 2;
        let keep = (n - margin as usize).min(len);
        let mut re = vec![0.0f32; n];
        let mut im = vec![0.0f32; n];
        let mut out = Vec::with_capacity(headings.len());
        for h in 0..headings.len() {
            // X = P·u + Q·v per ear; both ears in one complex IFFT: y = IFFT(X_L + i·X_R).
            let ear = |e: usize, k: usize| -> (f32, f32) {
                let base = (h * 2 + e) * 4 * bins;
                let (ur, ui, vr, vi) =
                    (acc[base + k], acc[base + bins + k], acc[base + 2 * bins + k], acc[base + 3 * bins + k]);
                let (pr, pi, qr, qi) = (table.p_re[k], table.p_im[k], table.q_re[k], table.q_im[k]);
                (pr * ur - pi * ui + qr * vr - qi * vi, pr * ui + pi * ur + qr * vi + qi * vr)
            };
            for k in 0..=half {
                let (a, b) = ear(0, k);
                let (c, d) = ear(1, k);
                re[k] = a - d;
                im[k] = b + c;
                if k > 0 && k < half {
                    re[n - k] = a + d;
                    im[n - k] = c - b;
                }
            }
            self.shared.fft.inverse_unscaled(&mut re, &mut im);
            let m = margin as usize;
            out.push([re[m..m + keep].to_vec(), im[m..m + keep].to_vec()]);
        }
        out
    }

    /// Band envelopes of the late tail on the energy grid, already weighted for the early/late
    /// crossover; `None` when late reverberation is off.
    fn late_envelope(&self, prop: &Propagation) -> Option<LateEnvelope> {
        if !self.config.late_reverb {
            return None;
        }
        let c = self.config.speed_of_sound_m_s;
        let fs = self.config.sample_rate_hz as f32;
        let steps = self.late.n_steps;
        let (s, r) = (prop.source_room, prop.receiver_room);
        let start_s = prop.first_arrival_s;
        let fade = self.crossover_weights(prop);
        let mut amplitude = vec![[0.0f32; NUM_BANDS]; steps as usize];
        let mut peak = 0.0f32;
        let mut energy = vec![0.0f32; steps as usize];
        for k in 0..steps {
            let mut total = 0.0;
            for (b, a) in amplitude[k as usize].iter_mut().enumerate() {
                let mut w = self.late.density(s, r, b, k);
                for &(room, weight) in &prop.aperture_views {
                    w += weight * self.late.density(s, room, b, k);
                }
                let e = c * w * fade[k as usize];
                *a = libm::sqrtf(e.max(0.0) / fs);
                total = f32::max(total, e);
            }
            energy[k as usize] = total;
            peak = peak.max(total);
        }
        let last = energy.iter().rposition(|&e| e > peak * 1e-6).unwrap_or(0) as u32;
        let len_samples = libm::ceilf((last + 1) as f32 * ENVELOPE_STEP_S * fs) as u32;
        Some(LateEnvelope { amplitude, start_s, len_samples })
    }

    /// The late tail's weight on each grid step (see the crossover rule in [`super::reverb`]).
    fn crossover_weights(&self, prop: &Propagation) -> Vec<f32> {
        let steps = self.late.n_steps as usize;
        let c = self.config.speed_of_sound_m_s;
        let start = prop.first_arrival_s;
        let mut fade = vec![0.0f32; steps];
        if prop.source_room == prop.receiver_room {
            let volume = self.late.rooms[prop.source_room as usize].volume_m3;
            let expected =
                |t: f32| -> f32 { 4.0 * core::f32::consts::PI * (c * t) * (c * t) * (c * t) / (3.0 * volume) };
            let mut delays = prop.image_delays_s.clone();
            delays.sort_by(f32::total_cmp);
            let mut idx = 0;
            let mut missing_max = 0.0f32;
            let mut previous = (0.0f32, 0.0f32); // (expected, missing_max) at the step start
            for (k, f) in fade.iter_mut().enumerate() {
                let t = (k as f32 + 0.5) * ENVELOPE_STEP_S;
                while idx < delays.len() && delays[idx] <= t {
                    idx += 1;
                }
                let n_stat = expected(t);
                missing_max = missing_max.max(n_stat - idx as f32);
                let grow = n_stat - previous.0;
                *f = if grow > 0.0 { ((missing_max - previous.1) / grow).clamp(0.0, 1.0) } else { 0.0 };
                previous = (n_stat, missing_max);
            }
        } else {
            let mixing = self.late.mixing_time_s[prop.source_room as usize].max(0.005);
            for (k, f) in fade.iter_mut().enumerate() {
                let x = ((k as f32 * ENVELOPE_STEP_S - start) / mixing).clamp(0.0, 1.0);
                *f = x * x * (3.0 - 2.0 * x);
            }
        }
        for (k, f) in fade.iter_mut().enumerate() {
            if (k as f32 + 1.0) * ENVELOPE_STEP_S < start {
                *f = 0.0;
            }
        }
        fade
    }

    /// The late tail for both ears, `len` samples.
    fn late_tail(&self, env: &LateEnvelope, source: Vec3, receiver: Vec3, len: usize) -> [Vec<f32>; 2] {
        let Some(bank) = self.shared.noise.as_ref() else { return [vec![0.0; len], vec![0.0; len]] };
        let fs = f64::from(self.config.sample_rate_hz);
        let mask = (bank.len - 1) as usize;
        let mut hash = Fnv1a::default();
        for v in [source.x, source.y, source.z, receiver.x, receiver.y, receiver.z] {
            hash.f32(v);
        }
        let offset = (hash.finish() & mask as u64) as usize;
        let start = libm::floor(f64::from(env.start_s) * fs).max(0.0) as usize;
        let step_samples = f64::from(ENVELOPE_STEP_S) * fs;
        let mut out = [vec![0.0f32; len], vec![0.0f32; len]];
        let ramp: Vec<f32> = (0..libm::ceil(step_samples) as u32 + 1).map(|i| i as f32).collect();
        // Chunks between grid points: [n0, n1) with the envelope interpolated from step k to k+1.
        for k in 0..env.amplitude.len().saturating_sub(1) {
            let n0 = libm::floor(k as f64 * step_samples) as usize;
            let n1 = (libm::floor((k + 1) as f64 * step_samples) as usize).min(len);
            let from = start.max(n0);
            if n1 <= from {
                if n1 >= len {
                    break;
                }
                continue;
            }
            let inv_span = 1.0 / (n1.max(n0 + 1) - n0) as f32;
            let (a0, a1) = (&env.amplitude[k], &env.amplitude[k + 1]);
            // The noise is circular: split the chunk where its read position wraps.
            let mut piece_start = from;
            while piece_start < n1 {
                let read = (piece_start + offset) & mask;
                let piece_end = n1.min(piece_start + (mask + 1 - read));
                let count = piece_end - piece_start;
                for (ear, buffer) in out.iter_mut().enumerate() {
                    let target = &mut buffer[piece_start..piece_end];
                    for b in 0..NUM_BANDS {
                        if a0[b] == 0.0 && a1[b] == 0.0 {
                            continue;
                        }
                        let slope = (a1[b] - a0[b]) * inv_span;
                        let first = a0[b] + slope * (piece_start - n0) as f32;
                        let noise = &bank.noise[ear][b][read..read + count];
                        for ((o, &x), &i) in target.iter_mut().zip(noise).zip(&ramp[..count]) {
                            *o += (first + slope * i) * x;
                        }
                    }
                }
                piece_start = piece_end;
            }
            if n1 >= len {
                break;
            }
        }
        out
    }
}

struct LateEnvelope {
    /// Per grid step and band: `√(energy rate / fs)`, crossover weight included.
    amplitude: Vec<[f32; NUM_BANDS]>,
    start_s: f32,
    /// Where the loudest band has decayed by 60 dB.
    len_samples: u32,
}

impl SpectralTable {
    fn new(len: u32, fs: u32, shadow_corner_rad_s: f32) -> SpectralTable {
        let bins = (len / 2 + 1) as usize;
        let padded = bins.div_ceil(BLOCK) * BLOCK;
        let nyquist = fs as f32 / 2.0;
        let mut table = SpectralTable {
            len,
            padded_bins: padded as u32,
            p_re: vec![0.0; padded],
            p_im: vec![0.0; padded],
            q_re: vec![0.0; padded],
            q_im: vec![0.0; padded],
            weight: vec![0.0; padded],
            runs: [(0, 0); NUM_BANDS - 1],
        };
        let mut run_of: Vec<u8> = Vec::with_capacity(bins);
        for k in 0..bins {
            let f = k as f32 * fs as f32 / len as f32;
            let x = 2.0 * core::f32::consts::PI * f / (2.0 * shadow_corner_rad_s);
            let ((pr, pi), (qr, qi)) = shadow_parts(x);
            let roll_off = if f <= 0.875 * nyquist {
                1.0
            } else {
                0.5 + 0.5 * libm::cosf(core::f32::consts::PI * (f - 0.875 * nyquist) / (0.125 * nyquist))
            };
            let s = roll_off / len as f32;
            table.p_re[k] = pr * s;
            table.p_im[k] = pi * s;
            table.q_re[k] = qr * s;
            table.q_im[k] = qi * s;
            let BinWeight { band, w } = bands::bin_weight(f);
            table.weight[k] = w;
            run_of.push(band);
        }
        for b in 0..NUM_BANDS - 1 {
            let start = run_of.iter().position(|&r| r as usize == b).unwrap_or(bins);
            let end = run_of.iter().rposition(|&r| r as usize == b).map_or(start, |e| e + 1);
            table.runs[b] = (start as u32, end as u32);
        }
        table
    }

    /// The interpolated band-gain spectrum (zero in the padding).
    fn band_spectrum(&self, gains: &[f32; NUM_BANDS], out: &mut [f32]) {
        out.fill(0.0);
        for (b, &(start, end)) in self.runs.iter().enumerate() {
            let (g0, dg) = (gains[b], gains[b + 1] - gains[b]);
            for (o, &w) in out[start as usize..end as usize].iter_mut().zip(&self.weight[start as usize..end as usize])
            {
                *o = g0 + w * dg;
            }
        }
    }
}

/// Adds one arrival, delayed by `delay_samples`, to an ear's two spectra: `u += G·z`,
/// `v += α·G·z` with `z_k = e^{−2πik·delay/len}`. The phasor advances block by block in `f64` and
/// within a block by precomputed powers, which keeps it exact to ~1e-7 and lets the inner loop
/// vectorise.
#[allow(clippy::too_many_arguments)]
fn accumulate(
    u_re: &mut [f32],
    u_im: &mut [f32],
    v_re: &mut [f32],
    v_im: &mut [f32],
    gains: &[f32],
    delay_samples: f64,
    len: u32,
    alpha: f32,
) {
    let cycles = delay_samples / f64::from(len);
    let theta = -2.0 * core::f64::consts::PI * (cycles - libm::floor(cycles));
    let (step_re, step_im) = (libm::cos(theta), libm::sin(theta));
    let mut w_re = [0.0f32; BLOCK];
    let mut w_im = [0.0f32; BLOCK];
    let (mut pr, mut pi) = (1.0f64, 0.0f64);
    for r in 0..BLOCK {
        w_re[r] = pr as f32;
        w_im[r] = pi as f32;
        (pr, pi) = (pr * step_re - pi * step_im, pr * step_im + pi * step_re);
    }
    let (block_re, block_im) = (pr, pi);
    let (mut z_re, mut z_im) = (1.0f64, 0.0f64);
    // Fixed-size blocks, so the block loop compiles to vector arithmetic (same ops per lane).
    let chunks = u_re
        .as_chunks_mut::<BLOCK>()
        .0
        .iter_mut()
        .zip(u_im.as_chunks_mut::<BLOCK>().0)
        .zip(v_re.as_chunks_mut::<BLOCK>().0)
        .zip(v_im.as_chunks_mut::<BLOCK>().0)
        .zip(gains.as_chunks::<BLOCK>().0);
    for ((((ur, ui), vr), vi), g) in chunks {
        let (zr, zi) = (z_re as f32, z_im as f32);
        for r in 0..BLOCK {
            let cr = zr * w_re[r] - zi * w_im[r];
            let ci = zr * w_im[r] + zi * w_re[r];
            let tr = g[r] * cr;
            let ti = g[r] * ci;
            ur[r] += tr;
            ui[r] += ti;
            vr[r] += alpha * tr;
            vi[r] += alpha * ti;
        }
        (z_re, z_im) = (z_re * block_re - z_im * block_im, z_re * block_im + z_im * block_re);
    }
}

/// `out[k] = gains[k] · |H|(k·bin_ratio)`: a measured magnitude response (bins of its own spacing,
/// linear between them) resampled onto the synthesis window's bins.
fn apply_magnitudes(gains: &[f32], magnitudes: &[f32], bin_ratio: f32, out: &mut [f32]) {
    let last = magnitudes.len().saturating_sub(1);
    for (k, (o, &g)) in out.iter_mut().zip(gains).enumerate() {
        let pos = k as f32 * bin_ratio;
        let j = pos as usize;
        let m = if j >= last {
            magnitudes[last]
        } else {
            let w = pos - j as f32;
            magnitudes[j] + w * (magnitudes[j + 1] - magnitudes[j])
        };
        *o = g * m;
    }
}

/// A world direction in the head frame of `rotation` (x right, y up, −z forward). Exact: the
/// four headings need no trigonometry.
pub fn head_from_world(direction_in_world: Vec3, rotation: Rotation) -> Vec3 {
    let d = Vec2::new(direction_in_world.x, direction_in_world.z);
    Vec3::new(d.dot(rotation.right_xz()), direction_in_world.y, -d.dot(rotation.forward_xz()))
}

impl AcousticConfig {
    fn validate(&self) -> Result<(), AcousticError> {
        let bad = |field: &str, reason: String| Err(AcousticError::Config { field: field.into(), reason });
        if !(8000..=96000).contains(&self.sample_rate_hz) {
            return bad("sample_rate_hz", format!("must be in [8000, 96000] Hz, got {}", self.sample_rate_hz));
        }
        if self.max_reflection_order > super::paths::MAX_ORDER {
            return bad(
                "max_reflection_order",
                format!("at most {} is supported, got {}", super::paths::MAX_ORDER, self.max_reflection_order),
            );
        }
        if !(self.max_rir_s.is_finite() && self.max_rir_s >= 0.05 && self.max_rir_s <= 4.0) {
            return bad("max_rir_s", format!("must be in [0.05, 4] s, got {}", self.max_rir_s));
        }
        if !(self.speed_of_sound_m_s.is_finite() && (300.0..=400.0).contains(&self.speed_of_sound_m_s)) {
            return bad("speed_of_sound_m_s", format!("must be in [300, 400] m/s, got {}", self.speed_of_sound_m_s));
        }
        if !(self.min_distance_m.is_finite() && self.min_distance_m > 0.0 && self.min_distance_m <= 1.0) {
            return bad("min_distance_m", format!("must be in (0, 1] m, got {}", self.min_distance_m));
        }
        self.hrtf.validate().or_else(|reason| bad("hrtf", reason))
    }
}

//! Acoustics: physically grounded binaural room impulse responses, rendered in milliseconds.
//!
//! SoundSpaces ships 867 GB of pre-rendered RIRs; sasavan computes them on demand, natively and in
//! wasm32 with identical bits. A [`BinauralRir`] for a source point and a listener (node + ear
//! height + heading) is the sum of
//!
//! * the **direct sound** (`1/r`, exact fractional delay `r/c`), occluded by walls (then only a
//!   strongly low-passed **transmission** through them remains) and shadowed by furniture,
//! * **door paths** around the edges of openings into other rooms, with a per-band
//!   edge-diffraction loss that grows with the bending (Fresnel number),
//! * **early reflections** by the image-source method in the source room's shoebox (and in the
//!   listener's room for sound that came through a door), with per-material absorption and
//!   visibility checks,
//! * **late reverberation**: band-filtered noise following a coupled-room diffuse energy model
//!   (Eyring or Sabine decay per room and band, energy exchange through apertures),
//!
//! each arrival rendered through an analytic spherical-head HRTF ([`Hrtf`]). See the submodules
//! for the models: [`paths`] (geometry of sound paths), [`reverb`] (late energy), [`render`]
//! (synthesis), [`hrtf`], [`bands`] (octave bands, air absorption, diffraction loss).
//!
//! Conventions: the RIR of a unit point source has the direct sound at sample
//! `round(r/c·fs)` with amplitude `1/r` (no `1/4π`, no global delay — rir-generator's timing and
//! pyroomacoustics' amplitude, see `sound-pool.md` §6). Both channels have the same length, at
//! most `max_rir_s`, otherwise until the late tail has decayed by 60 dB.

pub mod analysis;
pub mod bands;
mod cache;
mod geometry;
pub mod hrtf;
pub mod hrtf_measured;
pub mod paths;
pub mod render;
pub mod reverb;

pub use cache::{RirCache, RirKey};
/// Re-exported so callers (the CLI, the web app) need not depend on glam themselves.
pub use glam::{Vec2, Vec3};
pub use hrtf::{Ear, EarResponse, Hrtf};
pub use hrtf_measured::{MeasuredHrtf, MeasuredHrtfData};
pub use paths::{Arrival, ArrivalKind};
pub use render::{head_from_world, AcousticRenderer, ListeningPoint};
pub use reverb::{ReverbFormula, RoomAcoustics};

use crate::digest::Fnv1a;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// Renderer settings. Every field has a default, so `{}` is a valid configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AcousticConfig {
    /// 16 000 (SoundSpaces MP3D) or 44 100 (Replica); anything in 8–96 kHz works.
    pub sample_rate_hz: u32,
    /// Highest image-source order (0 = no early reflections; at most 8).
    pub max_reflection_order: u32,
    /// Longest RIR, seconds.
    pub max_rir_s: f32,
    pub speed_of_sound_m_s: f32,
    pub hrtf: Hrtf,
    pub reverb_formula: ReverbFormula,
    /// Render the late tail (off: early paths only).
    pub late_reverb: bool,
    /// Sound bent around door edges into other rooms.
    pub door_diffraction: bool,
    /// Sound through walls.
    pub wall_transmission: bool,
    pub air_absorption: bool,
    /// Distances below this count as this (a source on the listener's node stays finite).
    pub min_distance_m: f32,
    /// Seed of the reverberation noise.
    pub noise_seed: u64,
}

impl Default for AcousticConfig {
    fn default() -> Self {
        AcousticConfig {
            sample_rate_hz: 16_000,
            max_reflection_order: 2,
            max_rir_s: 1.0,
            speed_of_sound_m_s: 343.0,
            hrtf: Hrtf::default(),
            reverb_formula: ReverbFormula::Sabine,
            late_reverb: true,
            door_diffraction: true,
            wall_transmission: true,
            air_absorption: true,
            min_distance_m: 0.2,
            noise_seed: 0x5a5a_0001,
        }
    }
}

impl AcousticConfig {
    /// Only the direct path through free space: no reflections, no reverberation, no air.
    pub fn free_field(sample_rate_hz: u32) -> AcousticConfig {
        AcousticConfig {
            sample_rate_hz,
            max_reflection_order: 0,
            late_reverb: false,
            air_absorption: false,
            ..AcousticConfig::default()
        }
    }
}

/// Why a renderer could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AcousticError {
    #[error("acoustic config: {field}: {reason}")]
    Config { field: String, reason: String },
}

/// A two-channel room impulse response.
#[derive(Clone, Debug, PartialEq)]
pub struct BinauralRir {
    pub sample_rate_hz: u32,
    pub left: Vec<f32>,
    pub right: Vec<f32>,
}

impl BinauralRir {
    /// `len` samples of silence.
    pub fn silent(sample_rate_hz: u32, len: u32) -> BinauralRir {
        BinauralRir { sample_rate_hz, left: vec![0.0; len as usize], right: vec![0.0; len as usize] }
    }

    /// Samples per channel.
    pub fn len(&self) -> u32 {
        self.left.len() as u32
    }

    pub fn is_empty(&self) -> bool {
        self.left.is_empty()
    }

    pub fn duration_s(&self) -> f32 {
        self.left.len() as f32 / self.sample_rate_hz as f32
    }

    pub fn channel(&self, ear: Ear) -> &[f32] {
        match ear {
            Ear::Left => &self.left,
            Ear::Right => &self.right,
        }
    }

    /// Feeds the rate, length and every sample's bits into `hash`.
    pub fn digest_into(&self, hash: &mut Fnv1a) {
        hash.u32(self.sample_rate_hz);
        hash.u32(self.len());
        hash.f32s(&self.left);
        hash.f32s(&self.right);
    }
}

/// A small two-room scene (living room and bedroom joined by a door, a sofa and a bed) used for
/// the cross-target digest and the examples.
pub fn golden_scene() -> Scene {
    let json = r#"{
  "format": "sasavan-scene/1",
  "name": "acoustics-golden",
  "family": "test",
  "grid_m": 0.5,
  "ceiling_height_m": 2.7,
  "rooms": [
    {"name": "living", "kind": "living_room", "min": [0.0, 0.0], "max": [5.0, 4.0],
     "floor_material": "wood_floor", "ceiling_material": "plaster"},
    {"name": "bed", "kind": "bedroom", "min": [5.0, 0.0], "max": [8.0, 4.0],
     "floor_material": "carpet", "ceiling_material": "plaster"}
  ],
  "walls": [
    {"from": [0.0, 0.0], "to": [8.0, 0.0], "thickness_m": 0.15, "height_m": 2.7, "material": "brick"},
    {"from": [8.0, 0.0], "to": [8.0, 4.0], "thickness_m": 0.15, "height_m": 2.7, "material": "brick"},
    {"from": [8.0, 4.0], "to": [0.0, 4.0], "thickness_m": 0.15, "height_m": 2.7, "material": "brick",
     "doors": [{"center_m": 6.0, "width_m": 1.0, "height_m": 2.1}]},
    {"from": [0.0, 4.0], "to": [0.0, 0.0], "thickness_m": 0.15, "height_m": 2.7, "material": "glass"},
    {"from": [5.0, 0.0], "to": [5.0, 4.0], "thickness_m": 0.1, "height_m": 2.7, "material": "plaster",
     "doors": [{"center_m": 2.8, "width_m": 0.9, "height_m": 2.05}]}
  ],
  "furniture": [
    {"kind": "sofa", "min": [0.5, 2.8], "max": [2.5, 3.6], "height_m": 0.8, "material": "fabric"},
    {"kind": "bed", "min": [6.2, 0.3], "max": [7.7, 2.3], "height_m": 0.6, "material": "fabric"}
  ]
}"#;
    match Scene::from_json(json.as_bytes(), "acoustics-golden") {
        Ok(scene) => scene,
        Err(e) => panic!("the built-in golden scene must be valid: {e}"),
    }
}

/// FNV-1a digest of the four-heading RIR from a fixed source in the living room to a fixed
/// listener in the bedroom of [`golden_scene`] at 16 kHz with the default configuration. The
/// same number natively and in wasm32 proves the renderer is bit-portable.
pub fn golden_digest() -> u64 {
    let scene = golden_scene();
    let Ok(renderer) = AcousticRenderer::new(&scene, AcousticConfig::default()) else { return 0 };
    let source = glam::Vec3::new(1.3, 1.2, 1.1);
    let receiver = glam::Vec3::new(6.5, crate::agent::EAR_HEIGHT_M, 3.0);
    let mut hash = Fnv1a::default();
    for rir in renderer.render_all_headings_at(source, receiver) {
        rir.digest_into(&mut hash);
    }
    hash.finish()
}

//! Head-related transfer functions: how one ear hears a plane wave from a direction.
//!
//! The default is the analytic spherical head of Brown & Duda (1998, "A structural model for
//! binaural sound synthesis"): a per-ear delay from Woodworth's formula and a per-ear head-shadow
//! one-pole/one-zero filter `H(ω) = (1 + jαω/2ω₀)/(1 + jω/2ω₀)`, `ω₀ = c/a`, whose high-frequency
//! gain `α(θ)` depends on the angle θ between the ear axis and the source. It needs no data.
//!
//! A sphere is front/back symmetric, so on top of it a rear "pinna shadow" scales `α` by
//! `1 − 0.5·max(0, −cos φ)` (φ = angle from straight ahead): up to −6 dB above ~2 kHz for sources
//! behind, about what the pinna does on measured heads. This is our addition, not Brown–Duda's.
//!
//! Every response this module produces has the form `delay + (P + α·Q)` (with `P`, `Q` the two
//! parts of the head-shadow filter), which lets the renderer accumulate arrivals cheaply. A
//! measured HRTF ([`Hrtf::Measured`], MIT KEMAR via openal-soft, see [`super::hrtf_measured`])
//! supplies a per-direction delay and magnitude spectrum instead; the renderer applies it per
//! arrival and ear.

use super::hrtf_measured::MeasuredHrtf;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Which ear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ear {
    Left,
    Right,
}

impl Ear {
    pub const BOTH: [Ear; 2] = [Ear::Left, Ear::Right];

    /// The ear's axis in the head frame (x right, y up, −z forward).
    pub fn axis_in_head(self) -> Vec3 {
        match self {
            Ear::Left => Vec3::NEG_X,
            Ear::Right => Vec3::X,
        }
    }
}

/// The head model used for every arrival.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Hrtf {
    /// Brown–Duda spherical head (plus the rear pinna shadow described in the module docs).
    SphericalHead {
        /// Head radius; 8.75 cm is Brown & Duda's average adult head.
        head_radius_m: f32,
    },
    /// Two coincident omnidirectional microphones at the head centre: no ITD, no ILD. Handy for
    /// comparing against mono room-acoustics references.
    Omni,
    /// A measured HRTF (`{"model": "measured", "name": "kemar-openal-44100"}` in a config). Config
    /// files hold only the name; the host attaches the data (`sasavan sounds fetch` converts it
    /// into the sound cache), and a renderer refuses a measured HRTF without data.
    Measured(MeasuredHrtf),
}

impl Default for Hrtf {
    fn default() -> Self {
        Hrtf::SphericalHead { head_radius_m: DEFAULT_HEAD_RADIUS_M }
    }
}

pub const DEFAULT_HEAD_RADIUS_M: f32 = 0.0875;

/// Brown–Duda's deepest-shadow parameters: α reaches `ALPHA_MIN` at `THETA_MIN` from the ear.
const ALPHA_MIN: f32 = 0.1;
const THETA_MIN_RAD: f32 = 150.0 * core::f32::consts::PI / 180.0;
/// Our rear pinna shadow: α is scaled by `1 − REAR_SHADOW·max(0, −cos φ)`.
const REAR_SHADOW: f32 = 0.5;

/// One ear's response to one arrival.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EarResponse {
    /// Extra delay of this ear relative to the head centre (negative: the ear facing the source
    /// hears it first).
    pub delay_s: f32,
    /// High-frequency gain of the head-shadow shelf (1 = no shadow, 2 = +6 dB, 0.1 = −20 dB).
    pub shadow_alpha: f32,
}

impl Hrtf {
    /// The response of `ear` to a plane wave arriving from `direction_in_head` (unit vector from
    /// the head centre towards the source, head frame: x right, y up, −z forward).
    pub fn ear_response(&self, direction_in_head: Vec3, ear: Ear) -> EarResponse {
        match *self {
            Hrtf::Omni => EarResponse { delay_s: 0.0, shadow_alpha: 1.0 },
            // The spectrum is applied by the renderer (see `super::hrtf_measured`); α = 1 makes
            // the shelf flat.
            Hrtf::Measured(ref m) => EarResponse {
                delay_s: m.data.as_ref().map_or(0.0, |d| d.delay_s(direction_in_head, ear)),
                shadow_alpha: 1.0,
            },
            Hrtf::SphericalHead { head_radius_m } => {
                let cos_theta = direction_in_head.dot(ear.axis_in_head()).clamp(-1.0, 1.0);
                let theta = libm::acosf(cos_theta);
                let a_over_c = head_radius_m / SPEED_OF_SOUND_FOR_HEAD_M_S;
                // Woodworth: a straight path to the lit ear, a path wrapping round the sphere to the
                // shadowed one.
                let delay_s = if theta < core::f32::consts::FRAC_PI_2 {
                    -a_over_c * cos_theta
                } else {
                    a_over_c * (theta - core::f32::consts::FRAC_PI_2)
                };
                let alpha = (1.0 + ALPHA_MIN / 2.0)
                    + (1.0 - ALPHA_MIN / 2.0) * libm::cosf(theta / THETA_MIN_RAD * core::f32::consts::PI);
                let behind = direction_in_head.z.max(0.0);
                EarResponse { delay_s, shadow_alpha: alpha * (1.0 - REAR_SHADOW * behind) }
            }
        }
    }

    /// The head-shadow corner `ω₀ = c/a` in rad/s (irrelevant for [`Hrtf::Omni`], whose α is 1).
    pub fn shadow_corner_rad_s(&self) -> f32 {
        match *self {
            Hrtf::Omni | Hrtf::Measured(_) => SPEED_OF_SOUND_FOR_HEAD_M_S / DEFAULT_HEAD_RADIUS_M,
            Hrtf::SphericalHead { head_radius_m } => SPEED_OF_SOUND_FOR_HEAD_M_S / head_radius_m,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), String> {
        match *self {
            Hrtf::Omni => Ok(()),
            Hrtf::Measured(ref m) => match m.data {
                Some(_) => Ok(()),
                None => Err(format!(
                    "measured HRTF \"{}\" has no data attached: the host loads it (run `sasavan sounds \
                     fetch` to convert it into the sound cache)",
                    m.name
                )),
            },
            Hrtf::SphericalHead { head_radius_m } => {
                if head_radius_m.is_finite() && (0.03..=0.2).contains(&head_radius_m) {
                    Ok(())
                } else {
                    Err(format!("head_radius_m must be in [0.03, 0.2] m, got {head_radius_m}"))
                }
            }
        }
    }
}

/// The head model's speed of sound; the head is small, so the room's `c` setting is not needed.
const SPEED_OF_SOUND_FOR_HEAD_M_S: f32 = 343.0;

/// The two parts of the head-shadow filter at normalised frequency `x = ω/(2ω₀)`:
/// `H = P + α·Q` with `P = (1 − jx)/(1 + x²)`, `Q = (x² + jx)/(1 + x²)`. Returns `(P, Q)` as
/// `((re, im), (re, im))`.
pub(crate) fn shadow_parts(x: f32) -> ((f32, f32), (f32, f32)) {
    let d = 1.0 / (1.0 + x * x);
    ((d, -x * d), (x * x * d, x * d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn woodworth_itd_at_ninety_degrees() {
        let h = Hrtf::default();
        let right = h.ear_response(Vec3::X, Ear::Right);
        let left = h.ear_response(Vec3::X, Ear::Left);
        let itd_ms = (left.delay_s - right.delay_s) * 1000.0;
        assert!((itd_ms - 0.656).abs() < 0.01, "{itd_ms}");
        assert!(right.shadow_alpha > 1.9 && left.shadow_alpha < 0.4);
        let front = h.ear_response(Vec3::NEG_Z, Ear::Right);
        assert!(front.delay_s.abs() < 1e-9);
    }

    #[test]
    fn shadow_parts_sum_to_one_for_alpha_one() {
        for x in [0.0, 0.3, 1.0, 5.0] {
            let ((pr, pi), (qr, qi)) = shadow_parts(x);
            assert!((pr + qr - 1.0).abs() < 1e-6 && (pi + qi).abs() < 1e-6);
        }
    }
}

//! The Direction Follower (DF) baseline of the paper's Table I, which neither public repository
//! implements: "a pretrained direction-of-arrival predictor; an intermediate goal is set K m away
//! in the predicted direction and a planner navigates to it" (K = 2 m in Replica, 4 m in MP3D).
//!
//! Here the planner is AV-WaN's ([`super::planner`]) inside the [`WaypointEnv`]: at each
//! decision the caller's [`DirectionPredictor`] reads the current observation; the follower
//! turns its estimate into a lattice waypoint ([`DirectionFollower::decide`]) and the waypoint
//! env walks there (up to 10 primitive steps, on the agent's own geometric map). The predictor
//! is a trait object so that this crate stays free of the network (the trainer supplies one;
//! [`OraclePredictor`] reads the privileged truth and gives the upper bound).
//!
//! Decision rule, in order:
//! 1. **Stop.** The predictor's `stop` says so (its stop rule is the predictor's: the trained
//!    one thresholds its on-goal probability, the threshold chosen on validation) → the centre
//!    waypoint, i.e. STOP.
//! 2. **Reach.** `min(K, predicted distance)` when the predictor gives a distance, else K,
//!    rounded to whole lattice steps, at least 1 and at most 4 (the lattice's edge). Capping at
//!    the predicted distance is not in the paper's one sentence; without it the agent would
//!    overshoot a source nearer than K and oscillate around it, never standing on it at a
//!    decision (the lattice is discrete and STOP succeeds only on the goal node).
//! 3. **Waypoint.** The lattice point nearest `reach · (cos θ ahead, −sin θ right)` (θ the yaw,
//!    positive to the left as in [`crate::location_target`]); when the action map marks it an
//!    obstacle, the nearest point at the next shorter reach along the same ray that is not (if
//!    every one is, the full-reach point, which the planner then abandons or works around).
//!
//! Deterministic: the only randomness is the planner's, reseeded per episode
//! ([`DirectionFollower::run_episode`]), so results do not depend on which episodes ran before.

use super::{record_waypoint, Waypoint, WaypointEnv, WAYPOINT_SIDE};
use crate::env::{Observation, StepInfo};
use crate::maps::MapConfig;
use crate::report::EvalEpisode;
use crate::scene_gen::Family;
use serde::{Deserialize, Serialize};

/// Largest lattice offset from the agent along either axis (4 on the 9 × 9 grid).
const MAX_LATTICE_STEPS: i32 = (WAYPOINT_SIDE / 2) as i32;

/// What a predictor reads from one observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionEstimate {
    /// `[sin yaw, cos yaw]` of the source in the agent's frame (yaw positive to the left); need
    /// not be unit length. `[0, 0]` means "no idea" and goes straight ahead.
    pub yaw: [f32; 2],
    /// The estimated distance to the source, metres, when the predictor has one.
    pub distance_m: Option<f32>,
    /// Call STOP now.
    pub stop: bool,
}

impl DirectionEstimate {
    /// The estimate of a direction-of-arrival network's 4 outputs (on-goal logit, sin yaw, cos
    /// yaw, ln(1 + hops)): STOP when the on-goal probability exceeds `stop_threshold`, the
    /// distance in hops times `lattice_m`. The trainer's DF and the viewer's read them so.
    pub fn from_doa_outputs(outputs: [f32; 4], stop_threshold: f32, lattice_m: f32) -> DirectionEstimate {
        let [logit, sin, cos, log_hops] = outputs;
        let on_goal = 1.0 / (1.0 + libm::expf(-logit));
        DirectionEstimate {
            yaw: [sin, cos],
            distance_m: Some((libm::expf(log_hops) - 1.0).max(0.0) * lattice_m),
            stop: on_goal > stop_threshold,
        }
    }
}

/// The caller's direction-of-arrival predictor. `info`'s privileged fields (distances, the
/// location target) may only be read by oracles.
pub trait DirectionPredictor {
    fn name(&self) -> String;
    fn predict(&mut self, observation: &Observation, info: &StepInfo) -> Result<DirectionEstimate, String>;
}

/// The upper bound: the true direction ([`StepInfo::location_target`]), the true geodesic
/// distance, and STOP exactly when the goal is within the success distance.
#[derive(Clone, Copy, Debug)]
pub struct OraclePredictor {
    pub success_distance_m: f32,
}

impl DirectionPredictor for OraclePredictor {
    fn name(&self) -> String {
        "direction-follower-oracle".into()
    }
    fn predict(&mut self, _: &Observation, info: &StepInfo) -> Result<DirectionEstimate, String> {
        Ok(DirectionEstimate {
            yaw: [info.location_target[0], info.location_target[1]],
            distance_m: Some(info.distance_to_goal_m),
            stop: info.distance_to_goal_m < self.success_distance_m,
        })
    }
}

/// A diagnostic: `inner`'s direction and distance with the oracle's STOP (privileged), to tell
/// how much of a predictor's shortfall is its stop signal rather than its direction.
#[derive(Clone, Debug)]
pub struct WithOracleStop<P> {
    pub inner: P,
    pub success_distance_m: f32,
}

impl<P: DirectionPredictor> DirectionPredictor for WithOracleStop<P> {
    fn name(&self) -> String {
        format!("{}+oracle-stop", self.inner.name())
    }
    fn predict(&mut self, observation: &Observation, info: &StepInfo) -> Result<DirectionEstimate, String> {
        let estimate = self.inner.predict(observation, info)?;
        Ok(DirectionEstimate { stop: info.distance_to_goal_m < self.success_distance_m, ..estimate })
    }
}

/// K and the lattice it is laid on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionFollowerConfig {
    /// K: how far ahead the intermediate goal is set, metres.
    pub intermediate_goal_m: f32,
    /// The waypoint lattice's spacing, metres ([`MapConfig::lattice_m`]).
    pub lattice_m: f32,
}

impl DirectionFollowerConfig {
    /// The paper's K for a family (apartment, Replica-scale: 2 m; house, MP3D-scale: 4 m) on
    /// the family's lattice: 4 lattice steps in both.
    pub fn for_family(family: Family) -> DirectionFollowerConfig {
        let intermediate_goal_m = match family {
            Family::Apartment => 2.0,
            Family::House => 4.0,
        };
        DirectionFollowerConfig { intermediate_goal_m, lattice_m: MapConfig::for_family(family).lattice_m }
    }
}

/// Why a Direction Follower episode stopped without metrics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DirectionFollowerError {
    #[error("direction predictor {predictor}: episode {episode}: {reason}")]
    Predictor { predictor: String, episode: u32, reason: String },
    #[error(
        "direction predictor {predictor}: episode {episode}: non-finite estimate (yaw {yaw:?}, distance {distance:?}); \
         no metrics are reported for a predictor with NaN or infinite outputs"
    )]
    NonFinite { predictor: String, episode: u32, yaw: [f32; 2], distance: Option<f32> },
}

/// The Direction Follower agent (see the module docs for its rule).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionFollower {
    pub config: DirectionFollowerConfig,
}

impl DirectionFollower {
    pub fn new(config: DirectionFollowerConfig) -> DirectionFollower {
        DirectionFollower { config }
    }

    /// The waypoint for `estimate`, given the observation's action map (1 = free, in
    /// [`Waypoint`] order; an empty slice counts every waypoint free).
    pub fn decide(&self, estimate: &DirectionEstimate, action_map: &[f32]) -> Waypoint {
        if estimate.stop {
            return Waypoint::STOP;
        }
        let reach_m = match estimate.distance_m {
            Some(d) if d.is_finite() => d.min(self.config.intermediate_goal_m),
            _ => self.config.intermediate_goal_m,
        };
        let steps = libm::roundf(reach_m / self.config.lattice_m) as i32;
        let steps = steps.clamp(1, MAX_LATTICE_STEPS);
        let free = |w: Waypoint| action_map.get(w.index() as usize).is_none_or(|&v| v > 0.5);
        let full = waypoint_towards(estimate.yaw, steps);
        (1..=steps).rev().map(|s| waypoint_towards(estimate.yaw, s)).find(|&w| free(w)).unwrap_or(full)
    }

    /// Runs episode `index` of `env` to its end: a decision per waypoint until STOP or the step
    /// limit. The planner's RNG is reseeded from `(seed, index)` first. The report has every
    /// primitive step, each with the estimate of the decision it belongs to as
    /// `location_predicted` (`[sin, cos, 0]`), and every decision, as AV-WaN's evaluation records them.
    pub fn run_episode(
        &self,
        env: &mut WaypointEnv,
        predictor: &mut dyn DirectionPredictor,
        index: u32,
        seed: u64,
    ) -> Result<EvalEpisode, DirectionFollowerError> {
        let (mut observation, mut info) = env.reset_to_seeded(index, episode_seed(seed, index));
        let (mut steps, mut waypoints) = (Vec::new(), Vec::new());
        loop {
            let estimate = predictor.predict(&observation.primitive, &info.primitive).map_err(|reason| {
                DirectionFollowerError::Predictor { predictor: predictor.name(), episode: index, reason }
            })?;
            let finite = estimate.yaw.iter().all(|v| v.is_finite()) && estimate.distance_m.is_none_or(f32::is_finite);
            if !finite {
                return Err(DirectionFollowerError::NonFinite {
                    predictor: predictor.name(),
                    episode: index,
                    yaw: estimate.yaw,
                    distance: estimate.distance_m,
                });
            }
            let waypoint = self.decide(&estimate, &observation.action_map.data);
            let start = (info.primitive.pose, info.primitive.location_target);
            let result = env.step_waypoint(waypoint);
            let location_predicted = [estimate.yaw[0], estimate.yaw[1], 0.0];
            record_waypoint(env, start, &result, waypoint, location_predicted, &mut steps, &mut waypoints);
            if let Some(metrics) = result.info.primitive.episode_metrics {
                let inner = env.inner();
                let ep = &inner.episodes()[index as usize % inner.episodes().len()].episode;
                let p = inner.current_scene().nav.position(result.info.primitive.pose.node);
                return Ok(EvalEpisode {
                    episode_index: index,
                    episode_id: ep.episode_id.clone(),
                    scene_id: ep.scene_id.clone(),
                    sound: ep.info.sound.clone(),
                    metrics,
                    steps,
                    waypoints,
                    final_position: [p.x, p.y],
                    goal_position: ep.goals.first().map_or([0.0; 2], |g| [g.position[0], g.position[2]]),
                });
            }
            observation = result.observation;
            info = result.info;
        }
    }
}

/// The planner's seed for episode `index`: distinct per (seed, index), independent of order.
pub fn episode_seed(seed: u64, index: u32) -> u64 {
    seed ^ u64::from(index).wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// The lattice point nearest `steps` lattice steps along yaw `[sin, cos]` (never the centre).
pub fn waypoint_towards(yaw: [f32; 2], steps: i32) -> Waypoint {
    let norm = libm::sqrtf(yaw[0] * yaw[0] + yaw[1] * yaw[1]);
    let (sin, cos) = if norm > 1e-6 { (yaw[0] / norm, yaw[1] / norm) } else { (0.0, 1.0) };
    let s = steps as f32;
    let forward = (libm::roundf(s * cos) as i32).clamp(-MAX_LATTICE_STEPS, MAX_LATTICE_STEPS);
    let right = (libm::roundf(-s * sin) as i32).clamp(-MAX_LATTICE_STEPS, MAX_LATTICE_STEPS);
    let (forward, right) = if (forward, right) == (0, 0) {
        // Only for steps < 1 after rounding: take the dominant axis.
        if libm::fabsf(cos) >= libm::fabsf(sin) {
            (if cos >= 0.0 { 1 } else { -1 }, 0)
        } else {
            (0, if sin >= 0.0 { -1 } else { 1 })
        }
    } else {
        (forward, right)
    };
    Waypoint::from_offset(forward, right).unwrap_or(Waypoint::STOP)
}

/// Appends one [`EvalStep`] per primitive action of `execution`, replaying the poses from
/// `start` on the scene's navigation graph (the inner env's own move rule).
#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::{Rotation, EAR_HEIGHT_M};
    use crate::location_target::{location_target, LocationTargetMode};
    use glam::{Vec2, Vec3};

    fn yaw_of(source: (f32, f32)) -> [f32; 2] {
        // An agent at the origin facing −Z (rotation 0).
        let t = location_target(
            LocationTargetMode::Egocentric,
            Vec2::ZERO,
            Rotation::from_quarter_turns(0),
            Vec3::new(source.0, EAR_HEIGHT_M, source.1),
        );
        [t[0], t[1]]
    }

    fn estimate(yaw: [f32; 2]) -> DirectionEstimate {
        DirectionEstimate { yaw, distance_m: None, stop: false }
    }

    #[test]
    fn a_source_ahead_right_left_or_behind_gives_that_waypoint_four_steps_away() {
        let df = DirectionFollower::new(DirectionFollowerConfig::for_family(Family::Apartment));
        // Facing −Z: ahead is −Z, right is +X (the agent's right_xz), left −X, behind +Z.
        assert_eq!(df.decide(&estimate(yaw_of((0.0, -5.0))), &[]).offset(), (4, 0));
        assert_eq!(df.decide(&estimate(yaw_of((5.0, 0.0))), &[]).offset(), (0, 4));
        assert_eq!(df.decide(&estimate(yaw_of((-5.0, 0.0))), &[]).offset(), (0, -4));
        assert_eq!(df.decide(&estimate(yaw_of((0.0, 5.0))), &[]).offset(), (-4, 0));
        // Ahead-right at 45°: the diagonal, rounded (4·0.707 = 2.83 → 3).
        assert_eq!(df.decide(&estimate(yaw_of((5.0, -5.0))), &[]).offset(), (3, 3));
        assert_eq!(Rotation::from_quarter_turns(0).right_xz(), Vec2::new(1.0, 0.0), "right is +X here");
    }

    #[test]
    fn k_is_two_metres_in_apartments_and_four_in_houses_four_lattice_steps_both() {
        for (family, k) in [(Family::Apartment, 2.0), (Family::House, 4.0)] {
            let c = DirectionFollowerConfig::for_family(family);
            assert_eq!(c.intermediate_goal_m, k);
            assert_eq!(c.intermediate_goal_m / c.lattice_m, 4.0, "{family:?}");
        }
    }

    #[test]
    fn stop_gives_the_centre_and_a_near_source_caps_the_reach() {
        let df = DirectionFollower::new(DirectionFollowerConfig::for_family(Family::Apartment));
        let ahead = [0.0, 1.0];
        assert!(df.decide(&DirectionEstimate { yaw: ahead, distance_m: None, stop: true }, &[]).is_stop());
        let near = DirectionEstimate { yaw: ahead, distance_m: Some(0.5), stop: false };
        assert_eq!(df.decide(&near, &[]).offset(), (1, 0), "0.5 m is one lattice step");
        let on_it = DirectionEstimate { yaw: ahead, distance_m: Some(0.0), stop: false };
        assert_eq!(df.decide(&on_it, &[]).offset(), (1, 0), "never the centre without stop");
        let unknown = estimate([0.0, 0.0]);
        assert_eq!(df.decide(&unknown, &[]).offset(), (4, 0), "no direction: straight ahead");
    }

    #[test]
    fn a_blocked_waypoint_falls_back_along_the_ray() {
        let df = DirectionFollower::new(DirectionFollowerConfig::for_family(Family::Apartment));
        let mut map = vec![1.0; 81];
        for f in [4, 3] {
            map[Waypoint::from_offset(f, 0).unwrap().index() as usize] = 0.0;
        }
        assert_eq!(df.decide(&estimate([0.0, 1.0]), &map).offset(), (2, 0));
        let all_blocked = vec![0.0; 81];
        assert_eq!(df.decide(&estimate([0.0, 1.0]), &all_blocked).offset(), (4, 0));
    }

    #[test]
    fn episode_seeds_differ_by_index_and_seed() {
        let seeds: std::collections::BTreeSet<u64> =
            (0..2u64).flat_map(|s| (0..50u32).map(move |i| episode_seed(s, i))).collect();
        assert_eq!(seeds.len(), 100);
    }
}

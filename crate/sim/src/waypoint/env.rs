//! The waypoint-level AudioGoal env (AV-WaN, spec §4.3), beside the primitive
//! [`AudioGoalEnv`] it is built on: `reset(seed) -> (obs, info)`, `step(waypoint) -> {obs,
//! reward, terminated, truncated, info}` with Gymnasium's meanings.
//!
//! One step is one waypoint: the planner issues up to [`MAX_STEPS_PER_WAYPOINT`] primitive
//! actions to the inner env, updating the maps after each, and stops when the agent reaches the
//! waypoint's cell, when the waypoint becomes unreachable (checked before every step after the
//! first) or when the episode ends. The centre waypoint issues the primitive STOP. The reward is
//! the sum of the primitive rewards, in order. Step counting, the 500-step limit, success and
//! the metrics are the inner env's, so both envs score an episode the same way. Use
//! [`RewardConfig::AV_WAN`](crate::env::RewardConfig::AV_WAN) (distance scale 0.25) for the
//! reference's reward; [`WaypointEnvConfig::for_family`] does.

use super::planner::Planner;
use super::{Waypoint, WaypointError, MAX_STEPS_PER_WAYPOINT, WAYPOINT_SIDE};
use crate::agent::{Action, Pose};
use crate::audio::library::SoundLibrary;
use crate::depth::DepthConfig;
use crate::env::{AudioGoalEnv, EnvConfig, Observation, RewardConfig, Sensing, StepInfo, StepResult, Tensor};
use crate::episode::Episode;
use crate::maps::{MapCell, MapConfig, MapPose, Mapper, OBSTACLE};
use crate::report::{EvalStep, EvalWaypoint};
use crate::rng::Pcg32;
use crate::scene::Scene;
use crate::scene_gen::Family;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The primitive env's config plus the maps'.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointEnvConfig {
    pub env: EnvConfig,
    pub maps: MapConfig,
}

impl WaypointEnvConfig {
    /// The reference's AV-WaN setup for a family: 128 × 128 depth at HFOV 90° (normalised, the
    /// spec's recommendation over SA²'s unnormalised Replica depth; the maps de-normalise it),
    /// reward distance scale 0.25, and the family's map sizes and lattice. Audio and depth noise
    /// are the inner env's settings (off by default, as upstream SoundSpaces) and take effect
    /// when set: SA²'s `SA2MapNavEnv` applies its noise overrides after the simulator has read
    /// them, so they probably never acted on AV-WaN there (spec §6.4); that defect is not kept.
    pub fn for_family(family: Family) -> WaypointEnvConfig {
        WaypointEnvConfig {
            env: EnvConfig { depth: DepthConfig::soundspaces(), reward: RewardConfig::AV_WAN, ..EnvConfig::default() },
            maps: MapConfig::for_family(family),
        }
    }
}

/// What the AV-WaN policy sees after a waypoint (or at reset).
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointObservation {
    /// The last primitive observation (`depth`, `spectrogram`).
    pub primitive: Observation,
    /// `gm`: the egocentric geometric map, S × S × 2 (obstacle, explored), agent at (S/2, S/2)
    /// facing row 0.
    pub geometric_map: Tensor,
    /// `am`: the egocentric acoustic map, 20 × 20 × 1, agent at (10, 10) facing row 0.
    pub acoustic_map: Tensor,
    /// `action_map`: 9 × 9 × 1, 1 − obstacle at each waypoint's cell (unseen counts as free);
    /// the policy's mask over waypoints, in [`Waypoint`] order.
    pub action_map: Tensor,
}

impl WaypointObservation {
    /// The tensors by their SoundSpaces sensor names.
    pub fn named(&self) -> Vec<(&'static str, &Tensor)> {
        vec![
            ("depth", &self.primitive.depth),
            ("spectrogram", &self.primitive.spectrogram),
            ("gm", &self.geometric_map),
            ("am", &self.acoustic_map),
            ("action_map", &self.action_map),
        ]
    }
}

/// Why a waypoint's execution ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaypointEnd {
    /// The agent stands on the waypoint's cell.
    Reached,
    /// The waypoint left the planner's graph or could no longer be reached.
    Unreachable,
    /// [`MAX_STEPS_PER_WAYPOINT`] primitive steps were taken.
    StepBudget,
    /// The episode ended (STOP, or the inner env's step limit).
    EpisodeEnded,
}

/// What one waypoint did.
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointExecution {
    pub waypoint: Waypoint,
    /// The waypoint's cell in the episode's map frame.
    pub target: MapCell,
    /// The primitive actions taken, in order (1..=10).
    pub primitive_actions: Vec<Action>,
    /// The primitive rewards, in order; the waypoint's reward is their sum.
    pub primitive_rewards: Vec<f32>,
    /// Where each primitive step left the agent, in order: with the pose the waypoint started
    /// from, the per-step trajectory an evaluation records (the maps alone cannot give it back).
    pub primitive_arrivals: Vec<PrimitiveArrival>,
    pub end: WaypointEnd,
}

/// The agent after one primitive step of a waypoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimitiveArrival {
    pub pose: Pose,
    /// The location predictor's target at `pose` ([`StepInfo::location_target`]).
    pub location_target: [f32; 3],
}

#[derive(Clone, Debug, PartialEq)]
pub struct WaypointInfo {
    /// The inner env's info after the last primitive step (metrics when the episode ended).
    pub primitive: StepInfo,
    /// The agent in the episode's map frame.
    pub map_pose: MapPose,
    /// `None` after a reset.
    pub execution: Option<WaypointExecution>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct WaypointStepResult {
    pub observation: WaypointObservation,
    /// Sum of the waypoint's primitive rewards.
    pub reward: f32,
    /// The agent called STOP.
    pub terminated: bool,
    /// The inner env's step limit was reached.
    pub truncated: bool,
    pub info: WaypointInfo,
}

/// AV-WaN's env: waypoints over an [`AudioGoalEnv`], with the maps and the planner.
pub struct WaypointEnv {
    env: AudioGoalEnv,
    mapper: Mapper,
    planner: Planner,
    /// The planner's random choices (a turn to face behind, an action without a path).
    rng: Pcg32,
    pose: MapPose,
    done: bool,
}

impl WaypointEnv {
    /// Builds the inner env (see [`AudioGoalEnv::with_library`]) and the maps.
    pub fn new(
        scenes: Vec<Arc<Scene>>,
        library: Arc<SoundLibrary>,
        episodes: &[Episode],
        config: WaypointEnvConfig,
        file: &str,
    ) -> Result<WaypointEnv, WaypointError> {
        let env = AudioGoalEnv::with_library(scenes, library, episodes, config.env, file)?;
        WaypointEnv::from_env(env, config.maps)
    }

    /// Wraps an existing primitive env. Every scene's navigation grid must equal the lattice.
    pub fn from_env(env: AudioGoalEnv, maps: MapConfig) -> Result<WaypointEnv, WaypointError> {
        maps.validate()?;
        for scene in env.scenes() {
            if (scene.grid_m() - maps.lattice_m).abs() > 1e-4 {
                return Err(WaypointError::LatticeMismatch {
                    scene: scene.name().to_string(),
                    grid_m: scene.grid_m(),
                    lattice_m: maps.lattice_m,
                });
            }
        }
        let mapper = Mapper::new(maps.clone(), &env.config().depth)?;
        let planner = Planner::new(&maps);
        let pose = MapPose { cell: MapCell::new(0, 0), heading: crate::agent::Rotation::ALL[0] };
        Ok(WaypointEnv { env, mapper, planner, rng: Pcg32::new(0, WAYPOINT_RNG_STREAM), pose, done: true })
    }

    /// The primitive env inside (episodes, scenes, config).
    pub fn inner(&self) -> &AudioGoalEnv {
        &self.env
    }

    pub fn mapper(&self) -> &Mapper {
        &self.mapper
    }

    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// Starts the next episode; a seed re-seeds the inner env and the planner's RNG.
    pub fn reset(&mut self, seed: Option<u64>) -> (WaypointObservation, WaypointInfo) {
        if let Some(seed) = seed {
            self.rng = Pcg32::new(seed, WAYPOINT_RNG_STREAM);
        }
        let (obs, info) = self.env.reset(seed);
        self.start_episode(obs, info)
    }

    /// Starts episode `index` of the inner env, with the planner's RNG re-seeded from `index`: the
    /// episode plays out the same whatever the env ran before, as the primitive env's does (an
    /// evaluation's results then do not depend on which episodes share an env).
    pub fn reset_to(&mut self, index: u32) -> (WaypointObservation, WaypointInfo) {
        self.reset_to_seeded(index, u64::from(index))
    }

    /// Starts episode `index` with the planner's RNG reseeded from `seed`: what an evaluation
    /// needs so that an episode's result does not depend on the episodes run before it.
    pub fn reset_to_seeded(&mut self, index: u32, seed: u64) -> (WaypointObservation, WaypointInfo) {
        self.rng = Pcg32::new(seed, WAYPOINT_RNG_STREAM);
        let (obs, info) = self.env.reset_to(index);
        self.start_episode(obs, info)
    }

    fn start_episode(&mut self, obs: Observation, info: StepInfo) -> (WaypointObservation, WaypointInfo) {
        let grid_cell = self.env.current_scene().nav.nodes()[info.pose.node.index()].cell;
        self.mapper.reset(grid_cell, info.pose.rotation);
        self.planner.reset();
        self.pose = self.mapper.frame().map_pose(grid_cell, info.pose.rotation);
        self.integrate(&obs, &info);
        self.done = false;
        let observation = self.observe(obs);
        (observation, WaypointInfo { primitive: info, map_pose: self.pose, execution: None })
    }

    /// Runs waypoint `index` (0..81, 40 = STOP); an index out of range is an error and changes
    /// nothing. Stepping a finished episode resets first, as the primitive env does.
    pub fn step(&mut self, index: u32) -> Result<WaypointStepResult, WaypointError> {
        Ok(self.step_waypoint(Waypoint::new(index)?))
    }

    /// Runs `waypoint`.
    pub fn step_waypoint(&mut self, waypoint: Waypoint) -> WaypointStepResult {
        if self.done {
            self.reset(None);
        }
        let (forward, right) = waypoint.offset();
        let target = self.pose.cell_at(forward, right, self.mapper.config().stride() as i32);
        let mut actions = Vec::with_capacity(MAX_STEPS_PER_WAYPOINT as usize);
        let mut rewards = Vec::with_capacity(MAX_STEPS_PER_WAYPOINT as usize);
        let mut arrivals = Vec::with_capacity(MAX_STEPS_PER_WAYPOINT as usize);
        let mut end = WaypointEnd::StepBudget;
        let mut last: Option<StepResult> = None;
        for step in 0..MAX_STEPS_PER_WAYPOINT {
            let action = if waypoint.is_stop() {
                Action::Stop
            } else {
                let (action, has_path) = self.planner.next_action(self.pose, target, &mut self.rng);
                if step > 0 && !has_path {
                    end = WaypointEnd::Unreachable;
                    break;
                }
                action
            };
            // The maps need only depth and intensity; the decision's spectrogram is filled in below.
            let result = self.env.step_sensing(action, Sensing::MapOnly);
            actions.push(action);
            rewards.push(result.reward);
            arrivals.push(PrimitiveArrival { pose: result.info.pose, location_target: result.info.location_target });
            if result.info.collision {
                self.planner.cut_edge(self.planner.node_of(self.pose.cell), self.pose.heading);
            } else {
                let grid_cell = self.env.current_scene().nav.nodes()[result.info.pose.node.index()].cell;
                self.pose = self.mapper.frame().map_pose(grid_cell, result.info.pose.rotation);
                self.integrate(&result.observation, &result.info);
            }
            let ended = result.terminated || result.truncated;
            last = Some(result);
            if ended {
                end = WaypointEnd::EpisodeEnded;
                break;
            }
            if self.pose.cell == target {
                end = WaypointEnd::Reached;
                break;
            }
        }
        // The first step always runs (abandoning is checked only before later ones).
        let Some(mut last) = last else { unreachable!("a waypoint takes at least one primitive step") };
        last.observation.spectrogram = self.env.spectrogram_here();
        self.done = last.terminated || last.truncated;
        let reward = rewards.iter().sum();
        let observation = self.observe(last.observation);
        WaypointStepResult {
            observation,
            reward,
            terminated: last.terminated,
            truncated: last.truncated,
            info: WaypointInfo {
                primitive: last.info,
                map_pose: self.pose,
                execution: Some(WaypointExecution {
                    waypoint,
                    target,
                    primitive_actions: actions,
                    primitive_rewards: rewards,
                    primitive_arrivals: arrivals,
                    end,
                }),
            },
        }
    }

    /// The map update of one primitive step: ego map, geometric and acoustic maps, planner.
    fn integrate(&mut self, obs: &Observation, info: &StepInfo) {
        let touched = self.mapper.update(self.pose, &obs.depth.data, info.intensity);
        self.planner.update(self.mapper.geometric(), touched);
    }

    fn observe(&self, primitive: Observation) -> WaypointObservation {
        let maps = self.mapper.config();
        let gm_side = maps.egocentric_cells;
        let am_side = maps.acoustic_egocentric_cells;
        let stride = maps.stride() as i32;
        let half = (WAYPOINT_SIDE / 2) as i32;
        let mut action_map = Vec::with_capacity((WAYPOINT_SIDE * WAYPOINT_SIDE) as usize);
        for row in 0..WAYPOINT_SIDE as i32 {
            for col in 0..WAYPOINT_SIDE as i32 {
                let cell = self.pose.cell_at(half - row, col - half, stride);
                action_map.push(f32::from(u8::from(self.mapper.geometric().flags(cell) & OBSTACLE == 0)));
            }
        }
        WaypointObservation {
            primitive,
            geometric_map: Tensor {
                shape: [gm_side, gm_side, 2],
                data: self.mapper.geometric().egocentric(self.pose, gm_side).into(),
            },
            acoustic_map: Tensor {
                shape: [am_side, am_side, 1],
                data: self.mapper.acoustic().egocentric(self.pose, am_side, stride as u32).into(),
            },
            action_map: Tensor { shape: [WAYPOINT_SIDE, WAYPOINT_SIDE, 1], data: action_map.into() },
        }
    }
}

/// PCG stream of the planner's RNG (the inner env's is its own).
const WAYPOINT_RNG_STREAM: u64 = 0x3a7e_0a0b;

/// Appends what one waypoint decision did to an evaluation record: each primitive step it took
/// (pose before the step, action, reward, `location_predicted` of the decision, the true target
/// at that pose) to `steps`, and the decision itself to `waypoints`. `start` is the pose and
/// location target before the decision. Every waypoint evaluation (the AV-WaN policies', the
/// Direction Follower's) records through it.
pub fn record_waypoint(
    env: &WaypointEnv,
    start: (Pose, [f32; 3]),
    result: &WaypointStepResult,
    waypoint: Waypoint,
    location_predicted: [f32; 3],
    steps: &mut Vec<EvalStep>,
    waypoints: &mut Vec<EvalWaypoint>,
) {
    let Some(execution) = &result.info.execution else { return };
    let nav = &env.inner().current_scene().nav;
    let first_step = steps.len() as u32;
    let (mut pose, mut location_target) = start;
    let taken = execution.primitive_actions.iter().zip(&execution.primitive_rewards).zip(&execution.primitive_arrivals);
    for ((&action, &reward), arrival) in taken {
        let p = nav.position(pose.node);
        steps.push(EvalStep {
            position: [p.x, p.y],
            rotation_deg: pose.rotation.degrees(),
            action,
            reward,
            location_predicted,
            location_target,
        });
        (pose, location_target) = (arrival.pose, arrival.location_target);
    }
    waypoints.push(EvalWaypoint {
        waypoint,
        first_step,
        primitive_steps: execution.primitive_actions.len() as u32,
        end: execution.end,
        reward: result.reward,
        location_predicted,
        location_target: start.1,
    });
}

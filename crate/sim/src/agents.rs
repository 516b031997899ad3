//! Built-in agents, the episode runner that evaluation, benchmarks and the viewer share, and the
//! built-in agents' evaluation loop ([`evaluate_builtin`]) that `sasavan eval` and the trainer's
//! baselines both run (each caller adds its own threads and progress display around it).
//!
//! - [`RandomAgent`]: uniform over MOVE_FORWARD / TURN_LEFT / TURN_RIGHT; it never stops, so
//!   it always runs into the step limit and never succeeds.
//! - [`RandomOracleStopAgent`]: the reference code's `RandomAgent` — random moves, but it calls
//!   STOP by itself as soon as the goal is within the success distance (privileged).
//! - [`ShortestPathAgent`]: follows a shortest path in (node, heading) space and stops on the
//!   goal (privileged): SR = SPL = SNA = 1 by construction.

use crate::agent::{Action, Pose};
use crate::env::{AudioGoalEnv, Observation, StepInfo};
use crate::metrics::{EpisodeMetrics, MetricsSummary};
use crate::rng::Pcg32;
use serde::{Deserialize, Serialize};

/// Something that picks actions. `info`'s privileged fields may only be used by oracles.
pub trait Agent {
    fn name(&self) -> &str;
    /// Called at the start of every episode.
    fn reset(&mut self) {}
    fn act(&mut self, observation: &Observation, info: &StepInfo) -> Action;
}

const MOVES: [Action; 3] = [Action::MoveForward, Action::TurnLeft, Action::TurnRight];

pub struct RandomAgent {
    rng: Pcg32,
}

impl RandomAgent {
    pub fn new(seed: u64) -> Self {
        RandomAgent { rng: Pcg32::new(seed, 0xa9e7) }
    }
}

impl Agent for RandomAgent {
    fn name(&self) -> &str {
        "random"
    }
    fn act(&mut self, _: &Observation, _: &StepInfo) -> Action {
        MOVES[self.rng.below(3) as usize]
    }
}

pub struct RandomOracleStopAgent {
    rng: Pcg32,
    success_distance_m: f32,
}

impl RandomOracleStopAgent {
    pub fn new(seed: u64, success_distance_m: f32) -> Self {
        RandomOracleStopAgent { rng: Pcg32::new(seed, 0xa9e8), success_distance_m }
    }
}

impl Agent for RandomOracleStopAgent {
    fn name(&self) -> &str {
        "random-oracle-stop"
    }
    fn act(&mut self, _: &Observation, info: &StepInfo) -> Action {
        if info.distance_to_goal_m < self.success_distance_m {
            Action::Stop
        } else {
            MOVES[self.rng.below(3) as usize]
        }
    }
}

#[derive(Default)]
pub struct ShortestPathAgent;

impl Agent for ShortestPathAgent {
    fn name(&self) -> &str {
        "shortest-path"
    }
    fn act(&mut self, _: &Observation, info: &StepInfo) -> Action {
        info.shortest_path_action
    }
}

/// The names [`builtin_agent`] accepts.
pub const BUILTIN_AGENTS: [&str; 3] = ["random", "random-oracle-stop", "shortest-path"];

/// A built-in agent by name.
pub fn builtin_agent(name: &str, seed: u64, success_distance_m: f32) -> Option<Box<dyn Agent + Send>> {
    match name {
        "random" => Some(Box::new(RandomAgent::new(seed))),
        "random-oracle-stop" => Some(Box::new(RandomOracleStopAgent::new(seed, success_distance_m))),
        "shortest-path" => Some(Box::new(ShortestPathAgent)),
        _ => None,
    }
}

/// An agent name [`builtin_agent`] does not know.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown agent \"{0}\" (known: random, random-oracle-stop, shortest-path)")]
pub struct UnknownAgent(pub String);

/// The built-in agent `name` for episode `index`: seeded by `seed ^ index`, so that an episode's
/// result depends neither on which episodes ran before it nor on how a caller splits the
/// episodes among threads.
pub fn agent_for_episode(
    name: &str,
    seed: u64,
    index: u32,
    success_distance_m: f32,
) -> Result<Box<dyn Agent + Send>, UnknownAgent> {
    builtin_agent(name, seed ^ u64::from(index), success_distance_m).ok_or_else(|| UnknownAgent(name.to_string()))
}

/// Runs the built-in agent `name` on the episodes `indices` of `env`, one fresh agent per episode
/// ([`agent_for_episode`]), and returns each episode's record with its index in the order run;
/// `on_episode` is called after each (progress bars). The same loop for `sasavan eval` (which runs
/// it on several threads, each on its own env and share of the indices) and for the trainer's
/// baselines, so both report the same numbers for the same episodes and seed.
pub fn evaluate_builtin(
    env: &mut AudioGoalEnv,
    name: &str,
    seed: u64,
    indices: impl IntoIterator<Item = u32>,
    mut on_episode: impl FnMut(&EpisodeRecord),
) -> Result<Vec<(u32, EpisodeRecord)>, UnknownAgent> {
    let success_distance_m = env.config().success_distance_m;
    let mut records = Vec::new();
    for index in indices {
        let mut agent = agent_for_episode(name, seed, index, success_distance_m)?;
        let record = run_episode(env, agent.as_mut(), index);
        on_episode(&record);
        records.push((index, record));
    }
    Ok(records)
}

/// The mean metrics of `records` (as [`MetricsSummary`] averages them).
pub fn mean_metrics<'a>(records: impl IntoIterator<Item = &'a EpisodeRecord>) -> (u32, EpisodeMetrics) {
    let mut summary = MetricsSummary::default();
    for r in records {
        summary.add(&r.metrics);
    }
    (summary.episodes, summary.mean())
}

/// One step of a recorded trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryStep {
    /// Floor position `[x, z]` before the action.
    pub position: [f32; 2],
    /// Heading before the action, degrees (0, 90, 180, 270; counter-clockwise, 0 faces −Z).
    pub rotation_deg: u32,
    pub action: Action,
    pub reward: f32,
}

/// An evaluated episode with its trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    pub episode_id: String,
    pub scene_id: String,
    pub agent: String,
    pub metrics: EpisodeMetrics,
    pub steps: Vec<TrajectoryStep>,
    /// Final floor position `[x, z]`.
    pub final_position: [f32; 2],
}

fn position_of(env: &AudioGoalEnv, pose: Pose) -> [f32; 2] {
    let p = env.current_scene().nav.position(pose.node);
    [p.x, p.y]
}

/// Runs `agent` on episode `index` of `env` until it terminates or is truncated.
pub fn run_episode(env: &mut AudioGoalEnv, agent: &mut dyn Agent, index: u32) -> EpisodeRecord {
    let (mut obs, mut info) = env.reset_to(index);
    agent.reset();
    let mut steps = Vec::new();
    loop {
        let action = agent.act(&obs, &info);
        let before = info.pose;
        let result = env.step(action);
        steps.push(TrajectoryStep {
            position: position_of(env, before),
            rotation_deg: before.rotation.degrees(),
            action,
            reward: result.reward,
        });
        if let Some(metrics) = result.info.episode_metrics {
            let ep = &env.episodes()[index as usize % env.episodes().len()].episode;
            return EpisodeRecord {
                episode_id: ep.episode_id.clone(),
                scene_id: ep.scene_id.clone(),
                agent: agent.name().to_string(),
                metrics,
                steps,
                final_position: position_of(env, result.info.pose),
            };
        }
        obs = result.observation;
        info = result.info;
    }
}

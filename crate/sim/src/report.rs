//! The evaluation report: what `sasavan-train eval --out` writes and the viewer exports for the
//! runs on screen, one schema for both. Every episode's metrics and trajectory, the per-sound
//! breakdown and the means, all computed by [`crate::metrics`].

use crate::agent::Action;
use crate::metrics::{EpisodeMetrics, MetricsSummary};
use crate::waypoint::{Waypoint, WaypointEnd};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One step of an evaluated episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalStep {
    /// Floor position `[x, z]` before the action.
    pub position: [f32; 2],
    /// Heading before the action, degrees (counter-clockwise, 0 faces −Z).
    pub rotation_deg: u32,
    pub action: Action,
    pub reward: f32,
    /// The location predictor's `[sin yaw, cos yaw, sin pitch]` (zeros without a predictor).
    pub location_predicted: [f32; 3],
    /// The true `[sin yaw, cos yaw, sin pitch]` for comparison.
    pub location_target: [f32; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalEpisode {
    pub episode_index: u32,
    pub episode_id: String,
    pub scene_id: String,
    pub sound: Option<String>,
    pub metrics: EpisodeMetrics,
    pub steps: Vec<EvalStep>,
    pub final_position: [f32; 2],
    /// The goal (sound source) on the floor, `[x, z]`.
    #[serde(default)]
    pub goal_position: [f32; 2],
    /// AV-WaN's decisions, in order, each covering a run of `steps`; empty for primitive-action
    /// policies (and absent from their files).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub waypoints: Vec<EvalWaypoint>,
}

/// One waypoint decision of an evaluated AV-WaN episode (spec §4.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalWaypoint {
    /// The chosen waypoint, 0..81 row-major over the 9 × 9 lattice drawn facing up (40 = STOP).
    pub waypoint: Waypoint,
    /// Its first primitive step's index in the episode's `steps`.
    pub first_step: u32,
    /// How many primitive steps the planner took for it (1..=10).
    pub primitive_steps: u32,
    pub end: WaypointEnd,
    /// The sum of its primitive rewards.
    pub reward: f32,
    /// The location predictor's `[sin yaw, cos yaw, sin pitch]` at the decision (zeros without a
    /// predictor); its steps in `steps` carry the same value.
    pub location_predicted: [f32; 3],
    /// The true `[sin yaw, cos yaw, sin pitch]` at the decision.
    pub location_target: [f32; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CategoryMetrics {
    pub episodes: u32,
    pub mean: EpisodeMetrics,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    pub policy: String,
    /// The episode file (or generated-data description) the episodes came from.
    pub source: String,
    /// Which sounds: `heard`, `unheard` or a folder (set by the caller; empty when not said).
    #[serde(default)]
    pub sounds: String,
    pub deterministic: bool,
    /// The sensor noise the episodes ran under (Table III); clean when absent (reports written
    /// before it was recorded).
    #[serde(default)]
    pub noise: crate::env::SensorNoise,
    pub episodes: u32,
    /// Means over all episodes (SR = `success`, SPL, SoftSPL, SNA, DTG = `distance_to_goal`).
    pub mean: EpisodeMetrics,
    /// Per sound category (`"(none)"` for episodes without a sound).
    pub by_sound: BTreeMap<String, CategoryMetrics>,
    /// Built-in agents on the same episodes, when asked for.
    #[serde(default)]
    pub baselines: BTreeMap<String, EpisodeMetrics>,
    pub records: Vec<EvalEpisode>,
}

impl EvalReport {
    /// A report over `records` (in their order): the mean of every metric and the means per
    /// sound category (`"(none)"` for episodes without a sound); no baselines, `sounds` unsaid.
    pub fn from_records(policy: String, source: String, deterministic: bool, records: Vec<EvalEpisode>) -> EvalReport {
        let mut summary = MetricsSummary::default();
        let mut by: BTreeMap<String, MetricsSummary> = BTreeMap::new();
        for e in &records {
            summary.add(&e.metrics);
            by.entry(e.sound.clone().unwrap_or_else(|| "(none)".into())).or_default().add(&e.metrics);
        }
        EvalReport {
            policy,
            source,
            sounds: String::new(),
            noise: crate::env::SensorNoise::CLEAN,
            baselines: BTreeMap::new(),
            deterministic,
            episodes: summary.episodes,
            mean: summary.mean(),
            by_sound: by
                .into_iter()
                .map(|(k, s)| (k, CategoryMetrics { episodes: s.episodes, mean: s.mean() }))
                .collect(),
            records,
        }
    }
}

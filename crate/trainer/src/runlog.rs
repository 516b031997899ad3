//! The run log: `metrics.jsonl`, one [`UpdateRecord`] per PPO update, written by the training
//! loop and read back by resume (which cuts it at the checkpoint), checkpoint selection
//! ([`crate::publish`]), the learning curve ([`crate::plot`]), the recipe study and the results
//! collector. Its own module so that all of them depend on it, not on the training loop.

use crate::error::{io_err, TrainError};
use crate::ppo::{UpdateStats, UpdateTimes};
use sasavan_sim::metrics::EpisodeMetrics;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// The run log's name in a run folder.
pub const METRICS_FILE: &str = "metrics.jsonl";

/// Seconds spent in each phase of an update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    pub env_s: f64,
    pub act_s: f64,
    pub update_s: f64,
    /// The update's parts.
    pub update: UpdateTimes,
}

/// What the policy did during one rollout: the STOP behaviour behind a stop-early trap or an
/// agent that walks through the goal without calling STOP. "On the goal" means within the
/// success distance, where STOP would succeed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RolloutDiagnostics {
    /// Mean probability of STOP over the rollout's steps.
    pub stop_prob: f32,
    /// Steps taken on the goal.
    pub goal_steps: u32,
    /// Mean STOP probability on those steps (0 when there were none).
    pub stop_prob_on_goal: f32,
    /// Steps on the goal whose sampled action was not STOP: the agent walked on or turned.
    pub goal_steps_without_stop: u32,
    /// STOPs sampled, and how many of them on the goal (successes).
    pub stops: u32,
    pub stops_on_goal: u32,
    /// AV-WaN: the primitive env steps the rollout's waypoints took (its decisions are the
    /// record's steps). Left out for AV-Nav, where every step is one primitive step.
    #[serde(skip_serializing_if = "is_zero")]
    pub primitive_steps: u32,
    /// An imitation run's ([`crate::config::ImitationConfig`]); absent in every PPO run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<ImitationDiagnostics>,
}

/// How close an imitation run's policy is to the oracle it imitates, over a rollout.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ImitationDiagnostics {
    /// β: the probability that a decision was the oracle's rather than the policy's sample.
    pub expert_share: f32,
    /// Decisions where the policy's most likely waypoint is the oracle's.
    pub agreement: f32,
    /// The policy's mean probability of the oracle's waypoint.
    pub label_prob: f32,
    /// Decisions where the action map marked the oracle's first choice (its full reach along
    /// the true direction) an obstacle, so that it fell back to a nearer waypoint on the ray.
    pub fallbacks: u32,
    /// Decisions where every waypoint on the ray was masked (the Direction Follower then sends
    /// the planner to a masked waypoint, which the masked actor cannot pick): the label is the
    /// free waypoint nearest the oracle's first choice.
    pub masked_labels: u32,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// Tallies a rollout's STOP diagnostics as its actions are sampled, for both trainers (AV-Nav's
/// STOP action, AV-WaN's centre waypoint).
#[derive(Clone, Copy, Debug, Default)]
pub struct StopTally {
    diagnostics: RolloutDiagnostics,
    stop_prob_sum: f64,
    stop_prob_on_goal_sum: f64,
}

impl StopTally {
    /// One sampled `action` from the action `logits` (`stop` is STOP's index), taken where the
    /// agent stands `on_goal` or not.
    pub fn record(&mut self, logits: &[f32], stop: usize, action: usize, on_goal: bool) {
        let stop_prob = f64::from(crate::ppo::log_softmax_row(logits)[stop]).exp();
        let stopped = action == stop;
        let d = &mut self.diagnostics;
        self.stop_prob_sum += stop_prob;
        d.stops += u32::from(stopped);
        if on_goal {
            d.goal_steps += 1;
            self.stop_prob_on_goal_sum += stop_prob;
            d.stops_on_goal += u32::from(stopped);
            d.goal_steps_without_stop += u32::from(!stopped);
        }
    }

    /// The diagnostics of a rollout of `decisions` sampled actions in all.
    pub fn finish(self, decisions: usize) -> RolloutDiagnostics {
        let mut d = self.diagnostics;
        d.stop_prob = (self.stop_prob_sum / decisions.max(1) as f64) as f32;
        d.stop_prob_on_goal = (self.stop_prob_on_goal_sum / f64::from(d.goal_steps.max(1))) as f32;
        d
    }
}

/// One line of `metrics.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UpdateRecord {
    pub update: u64,
    pub env_steps: u64,
    pub episodes: u64,
    pub wall_clock_s: f64,
    pub steps_per_s: f64,
    /// Means over the last `metrics_window` finished training episodes.
    pub train: EpisodeMetrics,
    pub train_window: u32,
    pub losses: UpdateStats,
    pub times: PhaseTimes,
    /// Present on updates that ran a validation.
    pub val: Option<EpisodeMetrics>,
    /// Absent in runs older than the field.
    #[serde(default)]
    pub diagnostics: RolloutDiagnostics,
}

/// Appends one record as a line.
pub fn append_record(path: &Path, record: &UpdateRecord) -> Result<(), TrainError> {
    let mut f = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| io_err(path, e))?;
    let line = serde_json::to_string(record).map_err(|e| io_err(path, e))?;
    writeln!(f, "{line}").map_err(|e| io_err(path, e))
}

/// A `metrics.jsonl`, checked: a missing file or a malformed line is an error naming the file,
/// the line and the field (a resume must not silently drop records). Only an unterminated last
/// line is skipped: a run killed, or still training, may be halfway through writing it.
pub fn read_metrics(path: &Path) -> Result<Vec<UpdateRecord>, TrainError> {
    let file = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| TrainError::Io { file: file.clone(), reason: e.to_string() })?;
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut records = Vec::with_capacity(lines.len());
    for (k, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let de = &mut serde_json::Deserializer::from_str(line);
        match serde_path_to_error::deserialize::<_, UpdateRecord>(de) {
            Ok(r) => records.push(r),
            Err(_) if k + 1 == lines.len() && !line.ends_with('\n') => {}
            Err(e) => {
                return Err(TrainError::Io {
                    file,
                    reason: format!("line {}: field `{}`: {}", k + 1, e.path(), e.inner()),
                })
            }
        }
    }
    Ok(records)
}

/// A run folder's `metrics.jsonl` ([`read_metrics`]), the error saying what the file is.
pub fn read_run_metrics(run_dir: &Path) -> Result<Vec<UpdateRecord>, TrainError> {
    let path = run_dir.join(METRICS_FILE);
    if !path.exists() {
        return Err(TrainError::Io {
            file: path.display().to_string(),
            reason: "not found (a run folder holds the metrics.jsonl its training writes)".into(),
        });
    }
    read_metrics(&path)
}

/// Keeps only the records up to `updates` (a killed run may have logged past its last checkpoint).
/// The kept lines stay byte for byte as written: parsing and re-printing them would move some
/// floats by an ULP (serde_json's default float parser is not exact), and a resumed run's log
/// must equal the uninterrupted one's.
pub fn truncate_metrics(path: &Path, updates: u64) -> Result<(), TrainError> {
    if !path.exists() {
        return Ok(());
    }
    let records = read_metrics(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    let lines = text.lines().filter(|l| !l.trim().is_empty());
    let mut kept = String::new();
    for (record, line) in records.iter().zip(lines) {
        if record.update <= updates {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    crate::checkpoint::write_atomic(path, kept.as_bytes()).map_err(TrainError::from)
}

/// What the learning curve plots of a run log, as (env steps, value) points: the training
/// window's SR and SPL (updates with finished episodes only) and the validation SPL.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LearningCurve {
    pub max_env_steps: u64,
    pub train_success: Vec<(f64, f64)>,
    pub train_spl: Vec<(f64, f64)>,
    pub val_spl: Vec<(f64, f64)>,
}

impl LearningCurve {
    pub fn of(records: &[UpdateRecord]) -> LearningCurve {
        let train = |value: fn(&UpdateRecord) -> f32| -> Vec<(f64, f64)> {
            records.iter().filter(|r| r.train_window > 0).map(|r| (r.env_steps as f64, f64::from(value(r)))).collect()
        };
        LearningCurve {
            max_env_steps: records.iter().map(|r| r.env_steps).max().unwrap_or(1).max(1),
            train_success: train(|r| r.train.success),
            train_spl: train(|r| r.train.spl),
            val_spl: records.iter().filter_map(|r| r.val.map(|v| (r.env_steps as f64, f64::from(v.spl)))).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncating_on_resume_keeps_the_kept_lines_byte_for_byte() {
        let dir = std::env::temp_dir().join(format!("runlog-truncate-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(METRICS_FILE);
        let line = |update: u64| {
            let record = UpdateRecord {
                update,
                env_steps: update * 100,
                episodes: 0,
                wall_clock_s: 0.5,
                steps_per_s: 1.0,
                train: Default::default(),
                train_window: 0,
                losses: Default::default(),
                times: Default::default(),
                val: None,
                diagnostics: Default::default(),
            };
            // A float that serde_json's default parser reads one ULP off: re-printing the
            // parsed record would write ...668 (what a resumed run's log once showed).
            serde_json::to_string(&record).unwrap().replace("\"lr\":0.0", "\"lr\":0.0009666666666666667")
        };
        let lines: Vec<String> = (1..=4).map(line).collect();
        assert!(lines[0].contains("0.0009666666666666667"), "{}", lines[0]);
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        truncate_metrics(&path, 2).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), format!("{}\n{}\n", lines[0], lines[1]));
        let _ = std::fs::remove_dir_all(dir);
    }
}

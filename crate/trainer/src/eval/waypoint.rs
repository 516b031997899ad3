//! AV-WaN's evaluation (spec §4): [`super::evaluate`] for waypoint policies, one decision per
//! waypoint on a [`WaypointEnv`]. The trainer's validation and `sasavan-train eval` both run it,
//! on the burn network or on an exported ONNX file run by tract.
//!
//! Waypoints are taken greedily with `deterministic` (the reference evaluates AV-WaN so) or
//! sampled. Each episode draws from its own RNG stream (seed, episode index), as AV-Nav's
//! evaluation does, so results do not depend on how many episodes run side by side. A record's
//! `steps` are the primitive steps the planner took, with the position and heading before each
//! (as AV-Nav's records), and its `waypoints` the decisions that led to them.

use super::{progress_bar, EvalEpisode, EvalOptions, EvalReport, EvalStep, EvalWaypoint};
use crate::av_wan::{AvWanNet, WaypointShapes, NUM_WAYPOINTS};
use crate::data::Dataset;
use crate::layers::{tensor2, tensor4, to_vec};
use crate::ppo::sample_categorical;
use burn::module::Module;
use burn::tensor::Device;
use sasavan_policy::WaypointPolicyRunner;
use sasavan_sim::agent::Pose;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder, Tensor};
use sasavan_sim::maps::MapConfig;
use sasavan_sim::metrics::MetricsSummary;
use sasavan_sim::rng::Pcg32;
use sasavan_sim::waypoint::{record_waypoint, Waypoint, WaypointEnv, WaypointInfo, WaypointObservation};

/// One decision's inputs for a batch of B envs, flat row-major in the contract's layouts
/// (`sasavan_policy::WaypointPolicyDims`).
pub struct WaypointBatchInputs<'a> {
    /// `[B, F, T, 2]`.
    pub spectrogram: &'a [f32],
    /// `[B, G, G, 2]`.
    pub geometric_map: &'a [f32],
    /// `[B, A, A, 1]`.
    pub acoustic_map: &'a [f32],
    /// `[B, 9, 9, 1]`.
    pub action_map: &'a [f32],
    /// `[B, H]`, already zeroed where an episode starts.
    pub state: &'a [f32],
}

/// What a batched waypoint policy returns for one decision.
pub struct WaypointBatchOutput {
    /// `[B, 81]`, masked by the action map.
    pub logits: Vec<f32>,
    /// `[B, H]`.
    pub state: Vec<f32>,
    /// `[B, 3]` (zeros without a location predictor).
    pub location: Vec<f32>,
}

/// A policy that chooses waypoints for B envs at once.
pub trait WaypointBatchPolicy {
    fn name(&self) -> String;
    fn hidden_size(&self) -> usize;
    /// The observation sizes it takes: an env whose maps differ is refused before any step.
    fn shapes(&self) -> WaypointShapes;
    fn step(&mut self, batch: usize, inputs: &WaypointBatchInputs<'_>) -> Result<WaypointBatchOutput, String>;
}

/// The burn network (inference copy, no autodiff).
pub struct BurnWaypointPolicy {
    pub model: AvWanNet,
    pub device: Device,
}

impl BurnWaypointPolicy {
    pub fn new(model: &AvWanNet) -> BurnWaypointPolicy {
        BurnWaypointPolicy { model: model.valid(), device: Device::flex() }
    }
}

impl WaypointBatchPolicy for BurnWaypointPolicy {
    fn name(&self) -> String {
        "burn".into()
    }
    fn hidden_size(&self) -> usize {
        self.model.hidden_size()
    }
    fn shapes(&self) -> WaypointShapes {
        self.model.shapes
    }
    fn step(&mut self, batch: usize, inputs: &WaypointBatchInputs<'_>) -> Result<WaypointBatchOutput, String> {
        let s = self.model.shapes;
        let (g, a, h) = (s.geometric_map_side, s.acoustic_map_side, self.hidden_size());
        let device = &self.device;
        let out = self.model.step(
            tensor4(inputs.spectrogram.to_vec(), [batch, s.spectrogram_freq_bins, s.spectrogram_frames, 2], device),
            tensor4(inputs.geometric_map.to_vec(), [batch, g, g, 2], device),
            tensor4(inputs.acoustic_map.to_vec(), [batch, a, a, 1], device),
            tensor2(inputs.action_map.to_vec(), [batch, NUM_WAYPOINTS], device),
            tensor2(inputs.state.to_vec(), [batch, h], device),
            tensor2(vec![1.0; batch], [batch, 1], device),
        );
        let location = match &self.model.location_predictor {
            Some(lp) => to_vec(lp.forward(out.features.clone())),
            None => vec![0.0; batch * 3],
        };
        Ok(WaypointBatchOutput { logits: to_vec(out.logits), state: to_vec(out.features), location })
    }
}

/// An exported AV-WaN ONNX policy run by tract.
pub struct OnnxWaypointPolicy {
    pub runner: WaypointPolicyRunner,
}

impl WaypointBatchPolicy for OnnxWaypointPolicy {
    fn name(&self) -> String {
        format!("onnx:{}", self.runner.file())
    }
    fn hidden_size(&self) -> usize {
        self.runner.dims().hidden_size
    }
    fn shapes(&self) -> WaypointShapes {
        let d = self.runner.dims();
        WaypointShapes {
            geometric_map_side: d.geometric_map_side,
            acoustic_map_side: d.acoustic_map_side,
            spectrogram_freq_bins: d.spectrogram_freq_bins,
            spectrogram_frames: d.spectrogram_frames,
        }
    }
    fn step(&mut self, _batch: usize, inputs: &WaypointBatchInputs<'_>) -> Result<WaypointBatchOutput, String> {
        let out = self
            .runner
            .step(inputs.spectrogram, inputs.geometric_map, inputs.acoustic_map, inputs.action_map, inputs.state)
            .map_err(|e| e.to_string())?;
        Ok(WaypointBatchOutput { logits: out.action_logits, state: out.gru_state, location: out.location })
    }
}

/// The greedy waypoint of one row of masked logits (ties to the lower index).
pub fn argmax_waypoint(logits: &[f32]) -> u32 {
    (0..logits.len()).fold(0, |best, a| if logits[a] > logits[best] { a } else { best }) as u32
}

/// Refuses an env whose observations the policy cannot take, naming the policy and the input.
fn check_shapes(policy: &str, shapes: &WaypointShapes, obs: &WaypointObservation) -> Result<(), String> {
    let (g, a) = (shapes.geometric_map_side as u32, shapes.acoustic_map_side as u32);
    let spectrogram = [shapes.spectrogram_freq_bins as u32, shapes.spectrogram_frames as u32, 2];
    let want: [(&str, &Tensor, [u32; 3]); 4] = [
        ("spectrogram", &obs.primitive.spectrogram, spectrogram),
        ("gm", &obs.geometric_map, [g, g, 2]),
        ("am", &obs.acoustic_map, [a, a, 1]),
        ("action_map", &obs.action_map, [9, 9, 1]),
    ];
    for (name, t, shape) in want {
        if t.shape != shape {
            return Err(format!(
                "{policy}: input \"{name}\" takes {shape:?} per env, but the env's {name} observation is {:?} (a \
                 policy trained for another scene family or map config; give the matching --config or --family)",
                t.shape
            ));
        }
    }
    Ok(())
}

/// Stops an evaluation whose policy produced NaN or infinite outputs, naming the episode.
fn check_outputs_finite(policy: &str, out: &WaypointBatchOutput, episodes: &[u32]) -> Result<(), String> {
    let parts =
        [("action logits", &out.logits), ("recurrent state", &out.state), ("location prediction", &out.location)];
    for (what, values) in parts {
        let per_item = (values.len() / episodes.len().max(1)).max(1);
        if let Some((i, value)) = sasavan_policy::integrity::first_non_finite(values) {
            let index = episodes.get(i / per_item).copied().unwrap_or(0);
            return Err(format!(
                "{policy}: its {what} are {value} in episode {index}: evaluation stopped, no metrics are reported \
                 for a policy with NaN or infinite outputs"
            ));
        }
    }
    Ok(())
}

struct Slot {
    env: WaypointEnv,
    active: Option<Running>,
}

struct Running {
    index: u32,
    observation: WaypointObservation,
    info: WaypointInfo,
    rng: Pcg32,
    steps: Vec<EvalStep>,
    waypoints: Vec<EvalWaypoint>,
}

fn floor_position(env: &WaypointEnv, pose: &Pose) -> [f32; 2] {
    let p = env.inner().current_scene().nav.position(pose.node);
    [p.x, p.y]
}

/// Evaluates `policy` on episodes `indices` of `data`, with `maps` for the waypoint env.
pub fn evaluate_waypoints(
    policy: &mut dyn WaypointBatchPolicy,
    data: &Dataset,
    env_config: &EnvConfig,
    maps: &MapConfig,
    indices: &[u32],
    options: &EvalOptions,
) -> Result<EvalReport, String> {
    let (episodes, source) = (&data.episodes, data.source.as_str());
    let config = EnvConfig { episode_order: EpisodeOrder::Sequential, ..env_config.clone() };
    let parallel = options.parallel.clamp(1, indices.len().max(1));
    let mut slots = Vec::with_capacity(parallel);
    for _ in 0..parallel {
        let env =
            AudioGoalEnv::with_library(data.scenes.clone(), data.library.clone(), episodes, config.clone(), source)
                .map_err(|e| e.to_string())?;
        let env = WaypointEnv::from_env(env, maps.clone()).map_err(|e| e.to_string())?;
        slots.push(Slot { env, active: None });
    }
    let (name, hidden, shapes) = (policy.name(), policy.hidden_size(), policy.shapes());
    let bar = progress_bar(options, indices.len());
    let mut running = MetricsSummary::default();
    let mut states = vec![0.0f32; parallel * hidden];
    let mut queue = indices.iter().copied();
    let mut finished: Vec<EvalEpisode> = Vec::with_capacity(indices.len());
    let start = |slot: &mut Slot, index: u32, state: &mut [f32]| -> Result<(), String> {
        let (observation, info) = slot.env.reset_to(index);
        check_shapes(&name, &shapes, &observation)?;
        state.fill(0.0);
        slot.active = Some(Running {
            index,
            observation,
            info,
            rng: Pcg32::new(options.seed, u64::from(index)),
            steps: Vec::new(),
            waypoints: Vec::new(),
        });
        Ok(())
    };
    for (k, slot) in slots.iter_mut().enumerate() {
        if let Some(i) = queue.next() {
            start(slot, i, &mut states[k * hidden..(k + 1) * hidden])?;
        }
    }
    loop {
        let active: Vec<usize> = (0..parallel).filter(|&k| slots[k].active.is_some()).collect();
        if active.is_empty() {
            break;
        }
        let running_now: Vec<&Running> = active.iter().filter_map(|&k| slots[k].active.as_ref()).collect();
        let flat = |f: &dyn Fn(&Running) -> &[f32]| -> Vec<f32> {
            running_now.iter().flat_map(|r| f(r).iter().copied()).collect()
        };
        let spectrogram = flat(&|r| &r.observation.primitive.spectrogram.data);
        let geometric_map = flat(&|r| &r.observation.geometric_map.data);
        let acoustic_map = flat(&|r| &r.observation.acoustic_map.data);
        let action_map = flat(&|r| &r.observation.action_map.data);
        let episode_indices: Vec<u32> = running_now.iter().map(|r| r.index).collect();
        let state: Vec<f32> = active.iter().flat_map(|&k| states[k * hidden..(k + 1) * hidden].to_vec()).collect();
        let inputs = WaypointBatchInputs {
            spectrogram: &spectrogram,
            geometric_map: &geometric_map,
            acoustic_map: &acoustic_map,
            action_map: &action_map,
            state: &state,
        };
        let out = policy.step(active.len(), &inputs)?;
        check_outputs_finite(&name, &out, &episode_indices)?;
        for (b, &k) in active.iter().enumerate() {
            states[k * hidden..(k + 1) * hidden].copy_from_slice(&out.state[b * hidden..(b + 1) * hidden]);
            let slot = &mut slots[k];
            let Some(r) = slot.active.as_mut() else { continue };
            let logits = &out.logits[b * NUM_WAYPOINTS..(b + 1) * NUM_WAYPOINTS];
            let id =
                if options.deterministic { argmax_waypoint(logits) } else { sample_categorical(logits, &mut r.rng).0 };
            let waypoint = Waypoint::new(id).map_err(|e| e.to_string())?;
            let (pose_before, target_before) = (r.info.primitive.pose, r.info.primitive.location_target);
            let result = slot.env.step_waypoint(waypoint);
            if options.keep_trajectories {
                let mut location_predicted = [0.0; 3];
                location_predicted.copy_from_slice(&out.location[b * 3..(b + 1) * 3]);
                let start = (pose_before, target_before);
                record_waypoint(
                    &slot.env,
                    start,
                    &result,
                    waypoint,
                    location_predicted,
                    &mut r.steps,
                    &mut r.waypoints,
                );
            }
            if let Some(metrics) = result.info.primitive.episode_metrics {
                running.add(&metrics);
                bar.inc(1);
                let m = running.mean();
                bar.set_message(format!("SR {:.3} SPL {:.3}", m.success, m.spl));
                let ep = &episodes[r.index as usize % episodes.len()];
                finished.push(EvalEpisode {
                    episode_index: r.index,
                    episode_id: ep.episode_id.clone(),
                    scene_id: ep.scene_id.clone(),
                    sound: ep.info.sound.clone(),
                    metrics,
                    steps: std::mem::take(&mut r.steps),
                    final_position: floor_position(&slot.env, &result.info.primitive.pose),
                    goal_position: ep.goals.first().map_or([0.0; 2], |g| [g.position[0], g.position[2]]),
                    waypoints: std::mem::take(&mut r.waypoints),
                });
                slot.active = None;
                if let Some(i) = queue.next() {
                    start(slot, i, &mut states[k * hidden..(k + 1) * hidden])?;
                }
            } else {
                r.observation = result.observation;
                r.info = result.info;
            }
        }
    }
    bar.finish_and_clear();
    finished.sort_by_key(|e| e.episode_index);
    Ok(EvalReport::from_records(name, source.to_string(), options.deterministic, finished))
}

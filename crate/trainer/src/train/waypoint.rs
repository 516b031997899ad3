//! AV-WaN's training run (spec §4): PPO on a `VecEnv<WaypointEnv>`, one decision per waypoint,
//! with the same losses, optimiser, checkpoints and run log as AV-Nav's [`Trainer`](super::Trainer)
//! ([`crate::ppo::ppo_update`] through [`crate::ppo::PpoPolicy`]).
//!
//! A rollout step is one waypoint: the env runs up to 10 primitive steps for it and returns the
//! summed reward. `progress.env_steps` counts decisions (the reference's "waypoint steps");
//! `progress.primitive_steps` and each record's `diagnostics.primitive_steps` count the primitive
//! steps, so speeds compare with AV-Nav's in primitive steps per second.
//!
//! Resume is exact as AV-Nav's: a checkpoint stores each env's resets and the waypoint ids of its
//! current episode, and the waypoint env (planner RNG included) is a deterministic function of
//! its seed and those inputs.

use super::{load_data, replay_envs, resolve_num_classes, validation_options, EnvLedger, Learner};
use crate::av_wan::{build_av_wan, map_config, waypoint_shapes, AvWanNet, WaypointShapes, NUM_WAYPOINTS};
use crate::checkpoint::{apply_parameters, Checkpoint, CheckpointHeader, EnvReplay, TrainProgress, FORMAT_VERSION};
use crate::config::TrainConfig;
use crate::data::Dataset;
use crate::error::TrainError;
use crate::eval::waypoint::{evaluate_waypoints, BurnWaypointPolicy};
use crate::eval::EvalReport;
use crate::layers::{tensor2, tensor4, to_vec};
use crate::optim::{named_parameters, Adam};
use crate::ppo::{ppo_update, sample_categorical, Objective, RolloutStorage, UpdateStats};
use crate::runlog::{ImitationDiagnostics, PhaseTimes, RolloutDiagnostics, StopTally};
use burn::module::Module;
use burn::tensor::{Device, Tensor};
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder};
use sasavan_sim::metrics::{EpisodeMetrics, MetricsSummary};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::waypoint::direction_follower::{
    DirectionFollower, DirectionFollowerConfig, DirectionPredictor, OraclePredictor,
};
use sasavan_sim::waypoint::{Waypoint, WaypointEnv, WaypointInfo, WaypointObservation};
use sasavan_vec_env::VecEnv;
use std::collections::VecDeque;
use std::time::Instant;

/// The state of an AV-WaN run between updates.
pub struct WaypointTrainer {
    pub config: TrainConfig,
    pub device: Device,
    pub model: AvWanNet,
    pub adam: Adam,
    pub rng: Pcg32,
    pub progress: TrainProgress,
    vec_env: VecEnv<WaypointEnv>,
    replay: Vec<EnvReplay>,
    observations: Vec<WaypointObservation>,
    infos: Vec<WaypointInfo>,
    masks: Vec<f32>,
    gru_state: Vec<f32>,
    window: VecDeque<EpisodeMetrics>,
    pub storage: RolloutStorage,
    pub diagnostics: RolloutDiagnostics,
    pub train_data: Dataset,
    pub val_data: Option<Dataset>,
    pub git_commit: Option<String>,
    /// An imitation run's labels; `None` for PPO.
    expert: Option<Expert>,
}

fn waypoint_env(config: &TrainConfig, data: &Dataset, order: EpisodeOrder) -> Result<WaypointEnv, TrainError> {
    let env_config = EnvConfig { episode_order: order, ..config.env.clone() };
    let env =
        AudioGoalEnv::with_library(data.scenes.clone(), data.library.clone(), &data.episodes, env_config, &data.source)
            .map_err(|e| TrainError::Env(e.to_string()))?;
    WaypointEnv::from_env(env, map_config(config)?).map_err(|e| TrainError::Env(e.to_string()))
}

fn make_envs(config: &TrainConfig, data: &Dataset) -> Result<Vec<WaypointEnv>, TrainError> {
    (0..config.run.num_envs).map(|_| waypoint_env(config, data, EpisodeOrder::Shuffled)).collect()
}

fn check_observation(shapes: &WaypointShapes, obs: &WaypointObservation) -> Result<(), TrainError> {
    let g = shapes.geometric_map_side as u32;
    let a = shapes.acoustic_map_side as u32;
    let want = [
        (
            "spectrogram",
            &obs.primitive.spectrogram,
            [shapes.spectrogram_freq_bins as u32, shapes.spectrogram_frames as u32, 2],
        ),
        ("gm", &obs.geometric_map, [g, g, 2]),
        ("am", &obs.acoustic_map, [a, a, 1]),
        ("action_map", &obs.action_map, [9, 9, 1]),
    ];
    for (name, t, shape) in want {
        if t.shape != shape || t.data.len() != shape.iter().map(|&d| d as usize).product::<usize>() {
            return Err(TrainError::Env(format!("{name} observation is {:?}, the network expects {shape:?}", t.shape)));
        }
    }
    Ok(())
}

/// The primitive steps a waypoint step took (its execution is the finished episode's when the
/// step ended one: the returned info then starts the next).
fn primitive_steps_of(info: &WaypointInfo, final_info: Option<&WaypointInfo>) -> u32 {
    final_info.unwrap_or(info).execution.as_ref().map_or(0, |x| x.primitive_actions.len() as u32)
}

/// The labels of an imitation run ([`crate::config::ImitationConfig`]): the Direction
/// Follower's decision rule on the oracle's estimate (true direction and geodesic distance,
/// STOP within the success distance), i.e. the agent whose validation SR is 1.000.
struct Expert {
    follower: DirectionFollower,
    oracle: OraclePredictor,
}

/// What the expert chose at one decision.
struct ExpertLabel {
    waypoint: Waypoint,
    /// Its first choice (full reach along the true direction) was masked.
    fell_back: bool,
    /// The whole ray was masked, so the label is the nearest free waypoint instead.
    masked: bool,
}

impl Expert {
    fn new(config: &TrainConfig) -> Result<Expert, TrainError> {
        let family = crate::av_wan::family(config)?;
        let follower = DirectionFollower::new(DirectionFollowerConfig::for_family(family));
        Ok(Expert { follower, oracle: OraclePredictor { success_distance_m: config.env.success_distance_m } })
    }

    fn label(&mut self, obs: &WaypointObservation, info: &WaypointInfo) -> Result<ExpertLabel, TrainError> {
        let estimate = self.oracle.predict(&obs.primitive, &info.primitive).map_err(TrainError::Env)?;
        let map = &obs.action_map.data;
        let waypoint = self.follower.decide(&estimate, map);
        let first_choice = self.follower.decide(&estimate, &[]);
        let free = |w: Waypoint| w.is_stop() || map.get(w.index() as usize).is_none_or(|&v| v > 0.5);
        if free(waypoint) {
            return Ok(ExpertLabel { waypoint, fell_back: waypoint != first_choice, masked: false });
        }
        // Every waypoint on the ray is masked, so the masked actor cannot pick the oracle's (its
        // log-probability is the mask's offset): the label is the free waypoint nearest the
        // oracle's first choice, ties to the lower index.
        let (f, r) = first_choice.offset();
        let nearest = (0..NUM_WAYPOINTS as u32)
            .filter_map(|i| Waypoint::new(i).ok())
            .filter(|&w| !w.is_stop() && free(w))
            .min_by_key(|w| {
                let (wf, wr) = w.offset();
                (wf - f).pow(2) + (wr - r).pow(2)
            })
            .unwrap_or(waypoint);
        Ok(ExpertLabel { waypoint: nearest, fell_back: true, masked: true })
    }
}

/// Sums [`ImitationDiagnostics`] over a rollout's decisions.
#[derive(Default)]
struct ImitationTally {
    agree: u32,
    label_prob: f64,
    fallbacks: u32,
    masked: u32,
}

impl ImitationTally {
    fn record(&mut self, logits: &[f32], label: u32, fell_back: bool, masked: bool) {
        let argmax = logits.iter().enumerate().fold(0, |best, (i, &v)| if v > logits[best] { i } else { best });
        self.agree += u32::from(argmax == label as usize);
        self.label_prob += f64::from(crate::ppo::log_softmax_row(logits)[label as usize]).exp();
        self.fallbacks += u32::from(fell_back);
        self.masked += u32::from(masked);
    }

    fn finish(self, expert_share: f32, decisions: usize) -> ImitationDiagnostics {
        let d = decisions.max(1) as f64;
        ImitationDiagnostics {
            expert_share,
            agreement: (f64::from(self.agree) / d) as f32,
            label_prob: (self.label_prob / d) as f32,
            fallbacks: self.fallbacks,
            masked_labels: self.masked,
        }
    }
}

/// The observations of `obs` as the network's four input tensors (`[N, …]`).
fn batch_tensors(
    shapes: &WaypointShapes,
    obs: &[&WaypointObservation],
    device: &Device,
) -> (Tensor<4>, Tensor<4>, Tensor<4>, Tensor<2>) {
    let g = shapes.geometric_map_side;
    let gm: Vec<f32> = obs.iter().flat_map(|o| o.geometric_map.data.iter().copied()).collect();
    let (spec, am, amap) = tensors_but_geometric_map(shapes, obs, device);
    (spec, tensor4(gm, [obs.len(), g, g, 2], device), am, amap)
}

/// [`batch_tensors`] without the geometric map (which a rollout step takes pooled from the
/// storage): the spectrograms, acoustic maps and action maps.
fn tensors_but_geometric_map(
    shapes: &WaypointShapes,
    obs: &[&WaypointObservation],
    device: &Device,
) -> (Tensor<4>, Tensor<4>, Tensor<2>) {
    let n = obs.len();
    let flat = |f: &dyn Fn(&WaypointObservation) -> &[f32]| -> Vec<f32> {
        obs.iter().flat_map(|o| f(o).iter().copied()).collect()
    };
    let a = shapes.acoustic_map_side;
    (
        tensor4(
            flat(&|o| &o.primitive.spectrogram.data),
            [n, shapes.spectrogram_freq_bins, shapes.spectrogram_frames, 2],
            device,
        ),
        tensor4(flat(&|o| &o.acoustic_map.data), [n, a, a, 1], device),
        tensor2(flat(&|o| &o.action_map.data), [n, NUM_WAYPOINTS], device),
    )
}

impl WaypointTrainer {
    /// A new run from `config` (`model.backbone = "av_wan"`).
    pub fn new(mut config: TrainConfig) -> Result<WaypointTrainer, TrainError> {
        config.validate("(config)")?;
        crate::memory::check_fits(&config, "(config)", crate::memory::physical_memory_bytes())?;
        resolve_num_classes(&mut config, "(config)")?;
        let device = Device::flex().autodiff();
        let model = build_av_wan(&config, &device)?;
        let (train_data, val_data) = load_data(&config)?;
        let mut vec_env = VecEnv::new(make_envs(&config, &train_data)?, config.run.env_threads)?;
        let (observations, infos): (Vec<_>, Vec<_>) = vec_env.reset(Some(config.run.seed))?.into_iter().unzip();
        let n = config.run.num_envs as usize;
        let shapes = waypoint_shapes(&config)?;
        check_observation(&shapes, &observations[0])?;
        let h = config.model.hidden_size;
        Ok(WaypointTrainer {
            adam: Adam::new(config.ppo.eps),
            rng: Pcg32::new(config.run.seed, 0x7ea1),
            progress: TrainProgress { primitive_steps: Some(0), ..TrainProgress::default() },
            vec_env,
            replay: vec![EnvReplay { resets: 1, actions: Vec::new() }; n],
            observations,
            infos,
            masks: vec![0.0; n],
            gru_state: vec![0.0; n * h],
            window: VecDeque::new(),
            storage: RolloutStorage::with_maps(config.ppo.num_steps, n, shapes, config.model.geometric_map_pool, h),
            diagnostics: RolloutDiagnostics::default(),
            device,
            model,
            train_data,
            val_data,
            git_commit: super::git_commit(),
            expert: config.imitation.as_ref().map(|_| Expert::new(&config)).transpose()?,
            config,
        })
    }

    /// Continues a run from a checkpoint, replaying every env's resets and waypoints.
    pub fn resume(checkpoint: Checkpoint, file: &str) -> Result<WaypointTrainer, TrainError> {
        let config = checkpoint.header.config.clone();
        config.validate(file)?;
        crate::memory::check_fits(&config, file, crate::memory::physical_memory_bytes())?;
        let device = Device::flex().autodiff();
        let model = apply_parameters(build_av_wan(&config, &device)?, &checkpoint.parameters, file)?;
        let (train_data, val_data) = load_data(&config)?;
        let n = config.run.num_envs as usize;
        let h = config.model.hidden_size;
        let header = &checkpoint.header;
        let mut envs = make_envs(&config, &train_data)?;
        let (observations, infos) =
            replay_envs(&mut envs, &checkpoint, config.run.seed, h, file, |a| Waypoint::new(u32::from(a)).ok())?;
        let vec_env = VecEnv::new(envs, config.run.env_threads)?;
        let shapes = waypoint_shapes(&config)?;
        Ok(WaypointTrainer {
            adam: checkpoint.adam.clone(),
            rng: header.rng.clone(),
            progress: header.progress.clone(),
            vec_env,
            replay: header.envs.clone(),
            observations,
            infos,
            masks: header.masks.clone(),
            gru_state: checkpoint.gru_state.clone(),
            window: header.window.iter().copied().collect(),
            storage: RolloutStorage::with_maps(config.ppo.num_steps, n, shapes, config.model.geometric_map_pool, h),
            diagnostics: RolloutDiagnostics::default(),
            device,
            model,
            train_data,
            val_data,
            git_commit: super::git_commit(),
            expert: config.imitation.as_ref().map(|_| Expert::new(&config)).transpose()?,
            config,
        })
    }

    /// Fills the rollout buffer (`num_steps` waypoint decisions of every env) and the returns.
    pub fn collect_rollout(&mut self) -> Result<PhaseTimes, TrainError> {
        let mut times = PhaseTimes::default();
        let policy = self.model.valid();
        let device = Device::flex();
        let n = self.config.run.num_envs as usize;
        let hs = self.config.model.hidden_size;
        let window = self.config.run.metrics_window as usize;
        self.storage.h0.copy_from_slice(&self.gru_state);
        let mut h = tensor2(self.gru_state.clone(), [n, hs], &device);
        let mut actions = vec![Waypoint::STOP; n];
        let success_distance_m = self.config.env.success_distance_m;
        let stop = Waypoint::STOP.index() as usize;
        let mut tally = StopTally::default();
        let expert_share = self.config.imitation.as_ref().map_or(0.0, |c| c.expert_share(self.progress.updates));
        let mut imitation = ImitationTally::default();
        let mut primitive_steps = 0u32;
        let Some(maps) = self.storage.maps.as_mut() else {
            return Err(TrainError::Env("the AV-WaN rollout has no map buffers".into()));
        };
        let sh = maps.shapes;
        let (al, ml, sl) = (sh.acoustic_map_len(), sh.action_map_len(), sh.spectrogram_len());
        for t in 0..self.storage.steps {
            let act_start = Instant::now();
            let base = t * n;
            let maps = self.storage.maps.as_mut().expect("checked above");
            for (e, (obs, info)) in self.observations.iter().zip(&self.infos).enumerate() {
                let i = base + e;
                self.storage.spectrogram[i * sl..(i + 1) * sl].copy_from_slice(&obs.primitive.spectrogram.data);
                maps.store_geometric_map(i, &obs.geometric_map.data);
                maps.acoustic_maps[i * al..(i + 1) * al].copy_from_slice(&obs.acoustic_map.data);
                maps.action_maps[i * ml..(i + 1) * ml].copy_from_slice(&obs.action_map.data);
                self.storage.masks[i] = self.masks[e];
                self.storage.class_ids[i] = info.primitive.sound_class_id.map_or(-1, |c| c as i32);
                self.storage.location_targets[i * 3..i * 3 + 3].copy_from_slice(&info.primitive.location_target);
            }
            // The step's maps were just stored pooled, side by side (the storage is step-major):
            // the network takes them from there instead of pooling the observations again.
            let (spec, am, amap) =
                tensors_but_geometric_map(&sh, &self.observations.iter().collect::<Vec<_>>(), &device);
            let (gl, ps) = (maps.stored_geometric_map_len(), policy.geometric_map_encoder_side());
            let gm = tensor4(maps.geometric_maps[base * gl..(base + n) * gl].to_vec(), [n, ps, ps, 2], &device);
            let mask = tensor2(self.masks.clone(), [n, 1], &device);
            let out = policy.step_pooled(spec, gm, am, amap, h, mask);
            let logits = to_vec(out.logits);
            let values = to_vec(out.value);
            h = out.features;
            for e in 0..n {
                let row = &logits[e * NUM_WAYPOINTS..(e + 1) * NUM_WAYPOINTS];
                let (sampled, log_p) = sample_categorical(row, &mut self.rng);
                let i = base + e;
                // PPO learns from the action taken; imitation from the oracle's label, whoever
                // took the decision (DAgger).
                let (taken, learned) = match self.expert.as_mut() {
                    None => (sampled, sampled),
                    Some(expert) => {
                        let label = expert.label(&self.observations[e], &self.infos[e])?;
                        let l = label.waypoint.index();
                        imitation.record(row, l, label.fell_back, label.masked);
                        let take_expert = self.rng.next_f32() < expert_share;
                        (if take_expert { l } else { sampled }, l)
                    }
                };
                let on_goal = self.infos[e].primitive.distance_to_goal_m < success_distance_m;
                tally.record(row, stop, taken as usize, on_goal);
                self.storage.actions[i] = learned;
                self.storage.log_probs[i] = log_p;
                self.storage.values[i] = values[e];
                actions[e] = Waypoint::new(taken).unwrap_or(Waypoint::STOP);
            }
            times.act_s += act_start.elapsed().as_secs_f64();
            let env_start = Instant::now();
            let results = self.vec_env.step(&actions)?;
            times.env_s += env_start.elapsed().as_secs_f64();
            for (e, r) in results.into_iter().enumerate() {
                self.storage.rewards[base + e] = r.reward;
                primitive_steps += primitive_steps_of(&r.info, r.final_info.as_ref());
                let done = r.terminated || r.truncated;
                let metrics = r.final_info.as_ref().and_then(|i| i.primitive.episode_metrics);
                let ledger = EnvLedger {
                    replay: &mut self.replay[e],
                    mask: &mut self.masks[e],
                    progress: &mut self.progress,
                    window: &mut self.window,
                };
                // Waypoint ids are below 81, so they fit the checkpoint's u8 action ids.
                ledger.record(done, actions[e].index() as u8, metrics, window);
                self.observations[e] = r.observation;
                self.infos[e] = r.info;
            }
        }
        let act_start = Instant::now();
        self.gru_state = to_vec(h.clone());
        let (spec, gm, am, amap) = batch_tensors(&sh, &self.observations.iter().collect::<Vec<_>>(), &device);
        let out = policy.step(spec, gm, am, amap, h, tensor2(self.masks.clone(), [n, 1], &device));
        let next_value = to_vec(out.value);
        let decisions = self.storage.steps * n;
        self.diagnostics = RolloutDiagnostics {
            primitive_steps,
            imitation: self.expert.is_some().then(|| imitation.finish(expert_share, decisions)),
            ..tally.finish(decisions)
        };
        self.storage.next_masks.copy_from_slice(&self.masks);
        self.storage.compute_returns(&next_value, self.config.ppo.gamma, self.config.ppo.gae_lambda);
        times.act_s += act_start.elapsed().as_secs_f64();
        self.progress.env_steps += self.config.steps_per_update();
        self.progress.primitive_steps =
            Some(self.progress.primitive_steps.unwrap_or(0) + u64::from(self.diagnostics.primitive_steps));
        Ok(times)
    }

    /// One update on the collected rollout: PPO's, or an imitation run's.
    pub fn update(&mut self) -> (UpdateStats, crate::ppo::UpdateTimes) {
        let objective = if self.expert.is_some() { Objective::Imitation } else { Objective::Ppo };
        let (model, stats, times) = ppo_update(
            self.model.clone(),
            &mut self.adam,
            &self.storage,
            &self.config,
            self.progress.updates,
            &mut self.rng,
            &self.device,
            objective,
        );
        self.model = model;
        self.progress.updates += 1;
        (stats, times)
    }

    /// Evaluates the current policy on the validation subset: `run.validation_episodes` val
    /// episodes, `run.num_envs` side by side, greedy when `run.deterministic_eval` (the
    /// reference's AV-WaN evaluation), sampled otherwise.
    pub fn evaluate(&self, data: &Dataset, indices: &[u32]) -> Result<EvalReport, TrainError> {
        let mut policy = BurnWaypointPolicy::new(&self.model);
        let options = validation_options(&self.config, self.progress.updates);
        let maps = map_config(&self.config)?;
        evaluate_waypoints(&mut policy, data, &self.config.env, &maps, indices, &options).map_err(TrainError::Eval)
    }
}

impl Learner for WaypointTrainer {
    fn config(&self) -> &TrainConfig {
        &self.config
    }
    fn progress(&self) -> &TrainProgress {
        &self.progress
    }
    fn progress_mut(&mut self) -> &mut TrainProgress {
        &mut self.progress
    }
    fn diagnostics(&self) -> RolloutDiagnostics {
        self.diagnostics
    }
    fn train_one_update(&mut self) -> Result<(UpdateStats, PhaseTimes), TrainError> {
        let mut times = self.collect_rollout()?;
        let start = Instant::now();
        let (stats, update_times) = self.update();
        times.update_s = start.elapsed().as_secs_f64();
        times.update = update_times;
        Ok((stats, times))
    }
    fn validate(&self) -> Result<Option<EvalReport>, TrainError> {
        let Some(val) = &self.val_data else { return Ok(None) };
        let run = &self.config.run;
        let indices = super::validation_indices(val.episodes.len(), run.validation_episodes, run.validation_spread);
        self.evaluate(val, &indices).map(Some)
    }
    fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            header: CheckpointHeader {
                format: FORMAT_VERSION,
                config: self.config.clone(),
                progress: self.progress.clone(),
                rng: self.rng.clone(),
                envs: self.replay.clone(),
                masks: self.masks.clone(),
                window: self.window.iter().copied().collect(),
                adam_steps: self.adam.steps,
                git_commit: self.git_commit.clone(),
                tensors: Vec::new(),
            },
            parameters: named_parameters(&self.model),
            adam: self.adam.clone(),
            gru_state: self.gru_state.clone(),
        }
    }
    fn window_metrics(&self) -> (EpisodeMetrics, u32) {
        let mut s = MetricsSummary::default();
        for m in &self.window {
            s.add(m);
        }
        (s.mean(), s.episodes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The imitation diagnostic trains the actor on the oracle's waypoints: on one generated
    /// apartment the policy's probability of the oracle's waypoint rises well above its starting
    /// ~1/81 within a few dozen updates, while a PPO run's rollout draws no expert at all.
    #[test]
    fn an_imitation_run_raises_the_probability_of_the_oracles_waypoint() {
        let text = include_str!("../../../../configs/smoke_av_wan.toml");
        let mut config = TrainConfig::from_toml_str(text, "configs/smoke_av_wan.toml").unwrap();
        config.run.validation_interval = 0;
        config.run.num_updates = 1000;
        config.sa2.classifier = false;
        config.sa2.location_predictor = false;
        config.ppo.num_steps = 16;
        config.ppo.lr = 3e-3;
        let mut ppo = WaypointTrainer::new(config.clone()).unwrap();
        ppo.collect_rollout().unwrap();
        assert_eq!(ppo.diagnostics.imitation, None, "a PPO run has no expert");
        config.imitation = Some(crate::config::ImitationConfig { expert_share_updates: 20, final_expert_share: 0.0 });
        let mut trainer = WaypointTrainer::new(config).unwrap();
        let mut label_prob = Vec::new();
        for _ in 0..40 {
            trainer.train_one_update().unwrap();
            let d = trainer.diagnostics.imitation.expect("an imitation run's diagnostics");
            label_prob.push(d.label_prob);
        }
        let first = label_prob[0];
        let last = label_prob[label_prob.len() - 5..].iter().sum::<f32>() / 5.0;
        assert!(first < 0.05, "the untrained policy is near uniform over 81 waypoints, got {first}");
        assert!(last > 1.6 * first, "p(oracle's waypoint) {first} -> {last}: {label_prob:?}");
    }

    /// AV-WaN's update, like AV-Nav's (`both_gru_backward_routes_give_the_same_gradients` in
    /// `train.rs`): the written-out GRU backward gives autodiff's gradients for every parameter,
    /// both SA² heads and the masked 81-way actor included.
    #[test]
    fn an_av_wan_update_gets_autodiffs_gradients_through_the_written_out_gru() {
        let text = include_str!("../../../../configs/smoke_av_wan.toml");
        let mut config = TrainConfig::from_toml_str(text, "configs/smoke_av_wan.toml").unwrap();
        config.run.validation_interval = 0;
        // Long enough for episodes to end inside the rollout (the smoke's episodes are 40
        // primitive steps), so that the GRU's resets are differentiated through too.
        config.ppo.num_steps = 16;
        let mut trainer = WaypointTrainer::new(config).unwrap();
        trainer.collect_rollout().unwrap();
        assert!(trainer.storage.masks.contains(&0.0), "no episode start inside the rollout");
        let grads = |route| {
            crate::ppo::whole_rollout_gradients(
                &trainer.model,
                &trainer.storage,
                &trainer.config,
                route,
                &trainer.device,
            )
        };
        crate::ppo::assert_same_gradients(
            &grads(crate::ppo::GruBackward::WrittenOut),
            &grads(crate::ppo::GruBackward::Autodiff),
        );
    }
}

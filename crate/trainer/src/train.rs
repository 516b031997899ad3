//! The training run: rollouts from a [`VecEnv`], PPO updates, metrics, validation, checkpoints
//! and exact resumption.
//!
//! Determinism: weights come from the seed ([`crate::init`]), actions are sampled on the CPU from
//! the trainer's own PCG32, each env is seeded `seed + i`, and the optimiser is plain Rust. A
//! checkpoint stores the RNG, the recurrent state, the masks and, per env, how many resets it has
//! done and the actions of its current episode; resuming replays those on fresh envs, which puts
//! every env back into exactly the state it had (the env is a deterministic function of its
//! seed and its inputs).

mod waypoint;

pub use waypoint::WaypointTrainer;

use crate::checkpoint::{apply_parameters, Checkpoint, CheckpointHeader, EnvReplay, TrainProgress, FORMAT_VERSION};
use crate::config::{Backbone, ConfigError, TrainConfig};
use crate::data::{self, Dataset};
use crate::error::{io_err, TrainError};
use crate::eval::{self, BurnPolicy, EvalOptions, EvalReport};
use crate::layers::{tensor2, tensor4, to_vec};
use crate::model::{build_model, input_shapes, AvNavNet, InputShapes};
use crate::optim::{named_parameters, Adam};
use crate::ppo::{ppo_update, sample_categorical, Objective, RolloutStorage, UpdateStats, UpdateTimes};
use crate::runlog::{
    append_record, read_metrics, truncate_metrics, PhaseTimes, RolloutDiagnostics, StopTally, UpdateRecord,
    METRICS_FILE,
};
use burn::module::Module;
use burn::tensor::Device;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sasavan_sim::agent::Action;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder, Observation, StepInfo};
use sasavan_sim::metrics::{EpisodeMetrics, MetricsSummary};
use sasavan_sim::rng::Pcg32;
use sasavan_vec_env::{SteppableEnv, VecEnv};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A new run's config from `path` with the command line's overrides (`run.num_updates`,
/// `run.env_threads`), checked against the machine's memory before anything is allocated (the
/// error names the file; [`Trainer::new`] checks again).
pub fn run_config(path: &Path, num_updates: Option<u64>, env_threads: Option<u32>) -> Result<TrainConfig, TrainError> {
    let mut config = TrainConfig::from_file(path)?;
    if let Some(u) = num_updates {
        config.run.num_updates = u;
    }
    if let Some(t) = env_threads {
        config.run.env_threads = t;
    }
    crate::memory::check_fits(&config, &path.display().to_string(), crate::memory::physical_memory_bytes())?;
    Ok(config)
}

/// Fills in `model.num_classes` from the sound library's training categories (the SA²
/// classifier's classes), or checks a value the config gives against it.
pub fn resolve_num_classes(config: &mut TrainConfig, file: &str) -> Result<(), TrainError> {
    let library_classes = data::sound_library_for(&config.data)?.train_class_count() as usize;
    match config.model.num_classes {
        0 => config.model.num_classes = library_classes,
        n if n == library_classes => {}
        n => {
            return Err(TrainError::Config(ConfigError::Invalid {
                file: file.into(),
                field: "model.num_classes",
                reason: format!(
                    "{n}, but the sound library has {library_classes} training categories (leave the field out to \
                     use the library's count)"
                ),
            }))
        }
    }
    Ok(())
}

/// How [`run_training`] behaves.
#[derive(Clone, Debug, Default)]
pub struct TrainOptions {
    pub out_dir: PathBuf,
    /// Continue from `out_dir/latest.ckpt`.
    pub resume: bool,
    /// Stop (with a checkpoint) once this many updates are done, even if the config wants more.
    pub stop_after_updates: Option<u64>,
    /// Draw the progress bar (hidden anyway when stderr is not a terminal).
    pub progress_bar: bool,
    /// Export `policy.onnx` + `policy.model_card.json` of the selected checkpoint at the end.
    pub export_at_end: bool,
}

/// The state of a run between updates.
pub struct Trainer {
    pub config: TrainConfig,
    pub device: Device,
    pub model: AvNavNet,
    pub adam: Adam,
    pub rng: Pcg32,
    pub progress: TrainProgress,
    vec_env: VecEnv,
    replay: Vec<EnvReplay>,
    observations: Vec<Observation>,
    infos: Vec<StepInfo>,
    masks: Vec<f32>,
    gru_state: Vec<f32>,
    window: VecDeque<EpisodeMetrics>,
    storage: RolloutStorage,
    /// The last rollout's STOP diagnostics.
    pub diagnostics: RolloutDiagnostics,
    pub train_data: Dataset,
    pub val_data: Option<Dataset>,
    pub git_commit: Option<String>,
}

fn make_envs(config: &TrainConfig, data: &Dataset) -> Result<Vec<AudioGoalEnv>, TrainError> {
    let env_config = EnvConfig { episode_order: EpisodeOrder::Shuffled, ..config.env.clone() };
    (0..config.run.num_envs)
        .map(|_| {
            AudioGoalEnv::with_library(
                data.scenes.clone(),
                data.library.clone(),
                &data.episodes,
                env_config.clone(),
                &data.source,
            )
            .map_err(|e| TrainError::Env(e.to_string()))
        })
        .collect()
}

/// The commit this binary was built on (see build.rs), when it was built in a git checkout.
pub fn git_commit() -> Option<String> {
    Some(env!("SASAVAN_BUILD_COMMIT")).filter(|c| !c.is_empty()).map(str::to_string)
}

/// A run's training split and, when it validates, its validation split (seeded as every run
/// seeds them, so a resumed run reads the same episodes in the same order).
fn load_data(config: &TrainConfig) -> Result<(Dataset, Option<Dataset>), TrainError> {
    let train = data::load_split(&config.data, &config.data.train_split, config.run.seed)?;
    let val = if config.run.validation_interval > 0 {
        Some(data::load_split(&config.data, &config.data.val_split, config.run.seed.wrapping_add(1))?)
    } else {
        None
    };
    Ok((train, val))
}

/// Puts fresh `envs` back where a checkpoint left them, for either trainer: checks that its env
/// state fits `hidden_size` and the config's env count, then replays each env's resets (the first
/// seeded as [`VecEnv::reset`] seeds env `i`) and its current episode's actions, decoded by
/// `action_of`. Returns each env's current observation and info.
fn replay_envs<E: SteppableEnv>(
    envs: &mut [E],
    checkpoint: &Checkpoint,
    seed: u64,
    hidden_size: usize,
    file: &str,
    action_of: impl Fn(u8) -> Option<E::Action>,
) -> Result<ResetsOf<E>, TrainError> {
    let n = envs.len();
    let resume_err = |reason: String| TrainError::Resume { file: file.to_string(), reason };
    let header = &checkpoint.header;
    if header.envs.len() != n || header.masks.len() != n || checkpoint.gru_state.len() != n * hidden_size {
        return Err(resume_err(format!(
            "the checkpoint holds state for {} envs, the config has {n}",
            header.envs.len()
        )));
    }
    let mut observations = Vec::with_capacity(n);
    let mut infos = Vec::with_capacity(n);
    for (i, (env, replay)) in envs.iter_mut().zip(&header.envs).enumerate() {
        if replay.resets == 0 {
            return Err(resume_err(format!("env {i} has no reset recorded")));
        }
        let (mut obs, mut info) = env.reset(Some(seed.wrapping_add(i as u64)));
        for _ in 1..replay.resets {
            (obs, info) = env.reset(None);
        }
        for &a in &replay.actions {
            let action = action_of(a).ok_or_else(|| resume_err(format!("env {i}: action id {a}")))?;
            let r = env.step(action);
            if r.terminated || r.truncated {
                return Err(resume_err(format!("env {i}: the replayed episode ended early (different data?)")));
            }
            (obs, info) = (r.observation, r.info);
        }
        observations.push(obs);
        infos.push(info);
    }
    Ok((observations, infos))
}

/// What both trainers keep per env as its steps return: the replay log a checkpoint resumes
/// from (resets and the current episode's actions), the mask, and the finished episodes' count
/// and metric window.
struct EnvLedger<'a> {
    replay: &'a mut EnvReplay,
    mask: &'a mut f32,
    progress: &'a mut TrainProgress,
    window: &'a mut VecDeque<EpisodeMetrics>,
}

impl EnvLedger<'_> {
    /// One step that took `action_id` and ended the episode (`done`, with its `metrics`) or not;
    /// the window keeps the last `window_len` episodes.
    fn record(self, done: bool, action_id: u8, metrics: Option<EpisodeMetrics>, window_len: usize) {
        *self.mask = if done { 0.0 } else { 1.0 };
        if done {
            self.replay.resets += 1;
            self.replay.actions.clear();
            self.progress.episodes += 1;
            if let Some(m) = metrics {
                self.window.push_back(m);
                while self.window.len() > window_len.max(1) {
                    self.window.pop_front();
                }
            }
        } else {
            self.replay.actions.push(action_id);
        }
    }
}

/// How both trainers run a validation after `updates` updates: greedy or sampled as the config
/// says, on an RNG stream of its own per validation, `num_envs` episodes side by side, quietly.
fn validation_options(config: &TrainConfig, updates: u64) -> EvalOptions {
    EvalOptions {
        deterministic: config.run.deterministic_eval,
        seed: config.run.seed ^ 0x0e7a_1000 ^ updates,
        parallel: config.run.num_envs as usize,
        keep_trajectories: false,
        progress_bar: false,
    }
}

/// Every env's current observation and info, as [`replay_envs`] returns them.
type ResetsOf<E> = (Vec<<E as SteppableEnv>::Observation>, Vec<<E as SteppableEnv>::Info>);

fn check_observation(shapes: &InputShapes, obs: &Observation) -> Result<(), TrainError> {
    let want_depth = [shapes.depth_height as u32, shapes.depth_width as u32, 1];
    let want_spec = [shapes.spectrogram_freq_bins as u32, shapes.spectrogram_frames as u32, 2];
    if obs.depth.shape != want_depth || obs.depth.data.len() != shapes.depth_len() {
        return Err(TrainError::Env(format!(
            "depth observation is {:?}, the network expects {want_depth:?}",
            obs.depth.shape
        )));
    }
    if obs.spectrogram.shape != want_spec || obs.spectrogram.data.len() != shapes.spectrogram_len() {
        return Err(TrainError::Env(format!(
            "spectrogram observation is {:?}, the network expects {want_spec:?}",
            obs.spectrogram.shape
        )));
    }
    Ok(())
}

impl Trainer {
    /// A new run from `config`.
    pub fn new(mut config: TrainConfig) -> Result<Trainer, TrainError> {
        config.validate("(config)")?;
        crate::memory::check_fits(&config, "(config)", crate::memory::physical_memory_bytes())?;
        resolve_num_classes(&mut config, "(config)")?;
        let device = Device::flex().autodiff();
        let model = build_model(&config, &device)?;
        let (train_data, val_data) = load_data(&config)?;
        let mut vec_env = VecEnv::new(make_envs(&config, &train_data)?, config.run.env_threads)?;
        let (observations, infos): (Vec<_>, Vec<_>) = vec_env.reset(Some(config.run.seed))?.into_iter().unzip();
        let n = config.run.num_envs as usize;
        let shapes = input_shapes(&config);
        check_observation(&shapes, &observations[0])?;
        let h = config.model.hidden_size;
        Ok(Trainer {
            adam: Adam::new(config.ppo.eps),
            rng: Pcg32::new(config.run.seed, 0x7ea1),
            progress: TrainProgress::default(),
            vec_env,
            replay: vec![EnvReplay { resets: 1, actions: Vec::new() }; n],
            observations,
            infos,
            masks: vec![0.0; n],
            gru_state: vec![0.0; n * h],
            window: VecDeque::new(),
            storage: RolloutStorage::new(config.ppo.num_steps, n, shapes, h),
            diagnostics: RolloutDiagnostics::default(),
            device,
            model,
            train_data,
            val_data,
            git_commit: git_commit(),
            config,
        })
    }

    /// Continues a run from a checkpoint, putting every env back where it was.
    pub fn resume(checkpoint: Checkpoint, file: &str) -> Result<Trainer, TrainError> {
        let config = checkpoint.header.config.clone();
        config.validate(file)?;
        crate::memory::check_fits(&config, file, crate::memory::physical_memory_bytes())?;
        let device = Device::flex().autodiff();
        let model = apply_parameters(build_model(&config, &device)?, &checkpoint.parameters, file)?;
        let (train_data, val_data) = load_data(&config)?;
        let n = config.run.num_envs as usize;
        let h = config.model.hidden_size;
        let header = &checkpoint.header;
        let mut envs = make_envs(&config, &train_data)?;
        let (observations, infos) =
            replay_envs(&mut envs, &checkpoint, config.run.seed, h, file, |a| Action::from_id(u32::from(a)))?;
        let vec_env = VecEnv::new(envs, config.run.env_threads)?;
        let shapes = input_shapes(&config);
        Ok(Trainer {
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
            storage: RolloutStorage::new(config.ppo.num_steps, n, shapes, h),
            diagnostics: RolloutDiagnostics::default(),
            device,
            model,
            train_data,
            val_data,
            git_commit: git_commit(),
            config,
        })
    }

    /// The whole state as a checkpoint.
    pub fn checkpoint(&self) -> Checkpoint {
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

    /// Means over the metric window.
    pub fn window_metrics(&self) -> (EpisodeMetrics, u32) {
        let mut s = MetricsSummary::default();
        for m in &self.window {
            s.add(m);
        }
        (s.mean(), s.episodes)
    }

    /// Fills the rollout buffer (`num_steps` steps of every env) and computes the returns.
    pub fn collect_rollout(&mut self) -> Result<PhaseTimes, TrainError> {
        let mut times = PhaseTimes::default();
        let policy = self.model.valid();
        let device = Device::flex();
        let n = self.config.run.num_envs as usize;
        let sh = self.storage.shapes;
        let (dl, sl) = (sh.depth_len(), sh.spectrogram_len());
        let hs = self.config.model.hidden_size;
        let window = self.config.run.metrics_window as usize;
        self.storage.h0.copy_from_slice(&self.gru_state);
        let mut h = tensor2(self.gru_state.clone(), [n, hs], &device);
        let mut actions = vec![Action::Stop; n];
        let success_distance_m = self.config.env.success_distance_m;
        let mut tally = StopTally::default();
        for t in 0..self.storage.steps {
            let act_start = Instant::now();
            let base = t * n;
            for (e, (obs, info)) in self.observations.iter().zip(&self.infos).enumerate() {
                let i = base + e;
                self.storage.depth[i * dl..(i + 1) * dl].copy_from_slice(&obs.depth.data);
                self.storage.spectrogram[i * sl..(i + 1) * sl].copy_from_slice(&obs.spectrogram.data);
                self.storage.masks[i] = self.masks[e];
                self.storage.class_ids[i] = info.sound_class_id.map_or(-1, |c| c as i32);
                self.storage.location_targets[i * 3..i * 3 + 3].copy_from_slice(&info.location_target);
            }
            let depth = tensor4(
                self.storage.depth[base * dl..(base + n) * dl].to_vec(),
                [n, sh.depth_height, sh.depth_width, 1],
                &device,
            );
            let spec = tensor4(
                self.storage.spectrogram[base * sl..(base + n) * sl].to_vec(),
                [n, sh.spectrogram_freq_bins, sh.spectrogram_frames, 2],
                &device,
            );
            let mask = tensor2(self.masks.clone(), [n, 1], &device);
            let out = policy.step(depth, spec, h, mask);
            let logits = to_vec(out.logits);
            let values = to_vec(out.value);
            h = out.features;
            for e in 0..n {
                let row = &logits[e * 4..(e + 1) * 4];
                let (a, log_p) = sample_categorical(row, &mut self.rng);
                let on_goal = self.infos[e].distance_to_goal_m < success_distance_m;
                tally.record(row, usize::from(Action::Stop.id()), a as usize, on_goal);
                let i = base + e;
                self.storage.actions[i] = a;
                self.storage.log_probs[i] = log_p;
                self.storage.values[i] = values[e];
                actions[e] = Action::from_id(a).unwrap_or(Action::Stop);
            }
            times.act_s += act_start.elapsed().as_secs_f64();
            let env_start = Instant::now();
            let results = self.vec_env.step(&actions)?;
            times.env_s += env_start.elapsed().as_secs_f64();
            for (e, r) in results.into_iter().enumerate() {
                self.storage.rewards[base + e] = r.reward;
                let done = r.terminated || r.truncated;
                let metrics = r.final_info.as_ref().and_then(|i| i.episode_metrics);
                let ledger = EnvLedger {
                    replay: &mut self.replay[e],
                    mask: &mut self.masks[e],
                    progress: &mut self.progress,
                    window: &mut self.window,
                };
                ledger.record(done, actions[e].id(), metrics, window);
                self.observations[e] = r.observation;
                self.infos[e] = r.info;
            }
        }
        let act_start = Instant::now();
        self.gru_state = to_vec(h.clone());
        // Bootstrap value of the observation after the rollout.
        let depth: Vec<f32> = self.observations.iter().flat_map(|o| o.depth.data.iter().copied()).collect();
        let spec: Vec<f32> = self.observations.iter().flat_map(|o| o.spectrogram.data.iter().copied()).collect();
        let out = policy.step(
            tensor4(depth, [n, sh.depth_height, sh.depth_width, 1], &device),
            tensor4(spec, [n, sh.spectrogram_freq_bins, sh.spectrogram_frames, 2], &device),
            h,
            tensor2(self.masks.clone(), [n, 1], &device),
        );
        let next_value = to_vec(out.value);
        self.diagnostics = tally.finish(self.storage.steps * n);
        self.storage.next_masks.copy_from_slice(&self.masks);
        self.storage.compute_returns(&next_value, self.config.ppo.gamma, self.config.ppo.gae_lambda);
        times.act_s += act_start.elapsed().as_secs_f64();
        self.progress.env_steps += self.config.steps_per_update();
        Ok(times)
    }

    /// One PPO update on the collected rollout.
    pub fn update(&mut self) -> (UpdateStats, UpdateTimes) {
        let (model, stats, times) = ppo_update(
            self.model.clone(),
            &mut self.adam,
            &self.storage,
            &self.config,
            self.progress.updates,
            &mut self.rng,
            &self.device,
            Objective::Ppo,
        );
        self.model = model;
        self.progress.updates += 1;
        (stats, times)
    }

    /// Rollout + update, with timings.
    pub fn train_one_update(&mut self) -> Result<(UpdateStats, PhaseTimes), TrainError> {
        let mut times = self.collect_rollout()?;
        let start = Instant::now();
        let (stats, update_times) = self.update();
        times.update_s = start.elapsed().as_secs_f64();
        times.update = update_times;
        Ok((stats, times))
    }

    /// Evaluates the current policy on the validation subset ([`validation_indices`]).
    pub fn validate(&self) -> Result<Option<EvalReport>, TrainError> {
        let Some(val) = &self.val_data else { return Ok(None) };
        let run = &self.config.run;
        let indices = validation_indices(val.episodes.len(), run.validation_episodes, run.validation_spread);
        let mut policy = BurnPolicy::new(&self.model);
        let options = validation_options(&self.config, self.progress.updates);
        eval::evaluate(&mut policy, val, &self.config.env, &indices, &options).map(Some).map_err(TrainError::Eval)
    }
}

/// What [`run_training`] drives: AV-Nav's [`Trainer`] or AV-WaN's [`WaypointTrainer`]. The
/// loop (validation, best and periodic checkpoints, early stopping, the run log) is one.
pub trait Learner {
    fn config(&self) -> &TrainConfig;
    fn progress(&self) -> &TrainProgress;
    fn progress_mut(&mut self) -> &mut TrainProgress;
    /// The last rollout's diagnostics.
    fn diagnostics(&self) -> RolloutDiagnostics;
    /// Rollout + update, with timings.
    fn train_one_update(&mut self) -> Result<(UpdateStats, PhaseTimes), TrainError>;
    /// The validation subset's report (`None` without validation data).
    fn validate(&self) -> Result<Option<EvalReport>, TrainError>;
    fn checkpoint(&self) -> Checkpoint;
    /// Means over the metric window, and its episode count.
    fn window_metrics(&self) -> (EpisodeMetrics, u32);
}

impl Learner for Trainer {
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
        Trainer::train_one_update(self)
    }
    fn validate(&self) -> Result<Option<EvalReport>, TrainError> {
        Trainer::validate(self)
    }
    fn checkpoint(&self) -> Checkpoint {
        Trainer::checkpoint(self)
    }
    fn window_metrics(&self) -> (EpisodeMetrics, u32) {
        Trainer::window_metrics(self)
    }
}

/// A new run of `config`'s backbone.
pub fn new_learner(config: TrainConfig) -> Result<Box<dyn Learner>, TrainError> {
    Ok(match config.model.backbone {
        Backbone::AvNav => Box::new(Trainer::new(config)?),
        Backbone::AvWan => Box::new(WaypointTrainer::new(config)?),
    })
}

/// A run continued from `checkpoint`, of the backbone its config names.
pub fn resume_learner(checkpoint: Checkpoint, file: &str) -> Result<Box<dyn Learner>, TrainError> {
    Ok(match checkpoint.header.config.model.backbone {
        Backbone::AvNav => Box::new(Trainer::resume(checkpoint, file)?),
        Backbone::AvWan => Box::new(WaypointTrainer::resume(checkpoint, file)?),
    })
}

/// The first loss (or the gradient norm) of an update that is NaN or infinite: the weights it
/// produced are then garbage, and no checkpoint may be written from them.
pub fn first_non_finite(s: &UpdateStats) -> Option<(&'static str, f32)> {
    [
        ("value loss", s.value_loss),
        ("action loss", s.action_loss),
        ("entropy", s.entropy),
        ("classifier loss", s.classifier_loss),
        ("location loss", s.location_loss),
        ("gradient norm", s.grad_norm),
    ]
    .into_iter()
    .find(|(_, v)| !v.is_finite())
}

/// Whether a run has validated `run.early_stop_validations` times since its best validation
/// (at `best_update`) without beating it, at update `update`.
pub fn plateaued(run: &crate::config::RunConfig, best_update: Option<u64>, update: u64) -> bool {
    let (Some(best), patience, interval) = (best_update, run.early_stop_validations, run.validation_interval) else {
        return false;
    };
    patience > 0 && interval > 0 && update.is_multiple_of(interval) && (update - best) / interval >= u64::from(patience)
}

/// The val episodes a validation runs: the first `count`, or (`spread`) `count` indices evenly
/// spaced over all `len` episodes, so that every scene of the split is in the subset.
pub fn validation_indices(len: usize, count: u32, spread: bool) -> Vec<u32> {
    let count = (count as usize).min(len);
    if spread {
        (0..count).map(|i| (i * len / count.max(1)) as u32).collect()
    } else {
        (0..count as u32).collect()
    }
}

/// What a finished (or stopped) run reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainSummary {
    pub updates: u64,
    pub env_steps: u64,
    pub wall_clock_s: f64,
    pub final_train: EpisodeMetrics,
    pub best_val_spl: Option<f32>,
    pub best_update: Option<u64>,
    pub out_dir: PathBuf,
}

fn prune_checkpoints(dir: &Path, keep: u32) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut periodic: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("ckpt-") && n.ends_with(".ckpt"))
        })
        .collect();
    periodic.sort();
    let excess = periodic.len().saturating_sub(keep.max(1) as usize);
    for p in periodic.into_iter().take(excess) {
        let _ = std::fs::remove_file(p);
    }
}

/// Runs (or resumes) training into `options.out_dir`: `metrics.jsonl`, `learning_curve.png`,
/// `checkpoints/`, `latest.ckpt`, `best.ckpt` (best validation SPL) and, at the end,
/// `policy.onnx` + `policy.model_card.json` of the best checkpoint (or the latest without validation).
pub fn run_training(config: Option<TrainConfig>, options: &TrainOptions) -> Result<TrainSummary, TrainError> {
    let out = &options.out_dir;
    std::fs::create_dir_all(out).map_err(|e| io_err(out, e))?;
    let latest = out.join("latest.ckpt");
    let best = out.join("best.ckpt");
    let metrics_path = out.join(METRICS_FILE);
    let mut trainer = if options.resume {
        let ckpt = Checkpoint::load(&latest)?;
        truncate_metrics(&metrics_path, ckpt.header.progress.updates)?;
        resume_learner(ckpt, &latest.display().to_string())?
    } else {
        let config = config.ok_or_else(|| TrainError::Resume {
            file: latest.display().to_string(),
            reason: "no config given and not resuming".into(),
        })?;
        let _ = std::fs::remove_file(&metrics_path);
        let t = new_learner(config)?;
        crate::checkpoint::write_atomic(&out.join("config.toml"), t.config().to_toml().as_bytes())?;
        t
    };
    let cfg = trainer.config().clone();
    let total_updates = cfg.run.num_updates;
    let stop_at = options.stop_after_updates.map_or(total_updates, |s| s.min(total_updates));
    let steps_per_update = cfg.steps_per_update();
    let bar = ProgressBar::with_draw_target(
        Some(total_updates * steps_per_update),
        if options.progress_bar { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() },
    );
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {human_pos}/{human_len} steps {msg} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(cfg.run.name.clone());
    bar.set_position(trainer.progress().env_steps);
    let session_start = Instant::now();
    let wall_before = trainer.progress().wall_clock_s;
    let ckpt_dir = out.join("checkpoints");
    let mut stopped_early = false;
    while trainer.progress().updates < stop_at {
        let update_start = Instant::now();
        let (losses, times) = trainer.train_one_update()?;
        let u = trainer.progress().updates;
        if let Some((what, value)) = first_non_finite(&losses) {
            return Err(TrainError::NotFinite { update: u, what, value, latest: latest.display().to_string() });
        }
        let mut val = None;
        if cfg.run.validation_interval > 0 && (u % cfg.run.validation_interval == 0 || u == total_updates) {
            if let Some(report) = trainer.validate()? {
                val = Some(report.mean);
                let to_beat =
                    trainer.progress().best_val_spl.map(|s| (s, trainer.progress().best_val_softspl.unwrap_or(0.0)));
                if crate::publish::better_validation(&report.mean, to_beat) {
                    trainer.progress_mut().best_val_spl = Some(report.mean.spl);
                    trainer.progress_mut().best_val_softspl = Some(report.mean.softspl);
                    trainer.progress_mut().best_update = Some(u);
                    trainer.progress_mut().wall_clock_s = wall_before + session_start.elapsed().as_secs_f64();
                    trainer.checkpoint().save(&best)?;
                }
            }
        }
        trainer.progress_mut().wall_clock_s = wall_before + session_start.elapsed().as_secs_f64();
        let (train, window) = trainer.window_metrics();
        let record = UpdateRecord {
            update: u,
            env_steps: trainer.progress().env_steps,
            episodes: trainer.progress().episodes,
            wall_clock_s: trainer.progress().wall_clock_s,
            steps_per_s: steps_per_update as f64 / update_start.elapsed().as_secs_f64().max(1e-9),
            train,
            train_window: window,
            losses,
            times,
            val,
            diagnostics: trainer.diagnostics(),
        };
        append_record(&metrics_path, &record)?;
        let periodic = cfg.run.checkpoint_interval > 0 && u % cfg.run.checkpoint_interval == 0;
        if periodic || u == stop_at {
            let ckpt = trainer.checkpoint();
            if periodic {
                ckpt.save(&ckpt_dir.join(format!("ckpt-{u:06}.ckpt")))?;
                prune_checkpoints(&ckpt_dir, cfg.run.keep_checkpoints);
            }
            ckpt.save(&latest)?;
            // The plot is a convenience: a metrics file it cannot read never stops training.
            if let Ok(records) = read_metrics(&metrics_path) {
                let _ = crate::plot::learning_curve(&records, &out.join("learning_curve.png"));
            }
        }
        if plateaued(&cfg.run, trainer.progress().best_update, u) {
            let ckpt = trainer.checkpoint();
            ckpt.save(&latest)?;
            bar.println(format!(
                "{}: stopped at update {u}: {} validations in a row without a better validation SPL than update {}",
                cfg.run.name,
                cfg.run.early_stop_validations,
                trainer.progress().best_update.unwrap_or(0)
            ));
            stopped_early = true;
            break;
        }
        bar.set_position(trainer.progress().env_steps);
        bar.set_message(format!(
            "{:.0} steps/s SR {:.2} SPL {:.2}{}",
            record.steps_per_s,
            train.success,
            train.spl,
            val.map(|v| format!(" | val SPL {:.2}", v.spl)).unwrap_or_default()
        ));
    }
    bar.finish_and_clear();
    if options.export_at_end && (trainer.progress().updates == total_updates || stopped_early) {
        let source = if best.exists() { &best } else { &latest };
        crate::publish::export_checkpoint(source, &out.join("policy.onnx"), "")?;
    }
    let (final_train, _) = trainer.window_metrics();
    Ok(TrainSummary {
        updates: trainer.progress().updates,
        env_steps: trainer.progress().env_steps,
        wall_clock_s: trainer.progress().wall_clock_s,
        final_train,
        best_val_spl: trainer.progress().best_val_spl,
        best_update: trainer.progress().best_update,
        out_dir: out.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smoke-sized config on generated data (which, like the committed datasets, carries sounds).
    fn small_config() -> TrainConfig {
        let text = include_str!("../../../configs/smoke.toml");
        let mut config = TrainConfig::from_toml_str(text, "configs/smoke.toml").unwrap();
        config.run.validation_interval = 0;
        config
    }

    #[test]
    fn rollouts_carry_binaural_spectrograms_and_sound_class_targets() {
        let mut trainer = Trainer::new(small_config()).unwrap();
        assert_eq!(
            trainer.config.model.num_classes,
            data::sound_library().train_class_count() as usize,
            "num_classes comes from the sound library's training categories"
        );
        assert_eq!(trainer.model.classifier.as_ref().map(|c| c.num_classes()), Some(73));
        trainer.collect_rollout().unwrap();
        let s = &trainer.storage;
        let sl = s.shapes.spectrogram_len();
        let energy: f64 = s.spectrogram.iter().map(|&x| f64::from(x.abs())).sum();
        assert!(energy > 0.0, "the training spectrograms are silent");
        // Channels are last (F × T × 2): left and right differ somewhere (binaural, not mono).
        let binaural = (0..s.steps * s.envs).any(|i| {
            let obs = &s.spectrogram[i * sl..(i + 1) * sl];
            obs.chunks_exact(2).any(|lr| (lr[0] - lr[1]).abs() > 1e-3)
        });
        assert!(binaural, "left and right spectrogram channels are identical everywhere");
        assert!(s.class_ids.iter().all(|&c| (0..73).contains(&c)), "every training episode has a class target");
        assert!(s.location_targets.iter().any(|&x| x != 0.0));
    }

    #[test]
    fn an_update_trains_the_audio_encoder_on_the_spectrograms() {
        let mut trainer = Trainer::new(small_config()).unwrap();
        let weights = |t: &Trainer| crate::layers::to_vec(t.model.audio_encoder.convs[0].weight.val());
        let before = weights(&trainer);
        trainer.train_one_update().unwrap();
        // With silent spectrograms the first audio conv's weights get no gradient and stay put.
        let moved = before.iter().zip(weights(&trainer)).filter(|(a, b)| *a != b).count();
        assert!(moved * 2 > before.len(), "only {moved} of {} audio conv weights moved", before.len());
    }

    /// The update reports how far it moved the policy: with a vanishing lr the ratio stays 1
    /// (KL ≈ 0, nothing clipped); a large lr moves it past a tight clip on some samples (KL > 0).
    #[test]
    fn an_update_reports_its_clip_fraction_and_approximate_kl() {
        let update = |lr: f64, clip: f32| {
            let mut config = small_config();
            config.ppo.lr = lr;
            config.ppo.use_linear_lr_decay = false;
            config.ppo.clip_param = clip;
            let mut trainer = Trainer::new(config).unwrap();
            trainer.train_one_update().unwrap().0
        };
        let still = update(1e-12, 0.1);
        assert!(still.approx_kl.abs() < 1e-5 && still.clip_fraction == 0.0, "lr 1e-12 moved the policy: {still:?}");
        let moved = update(1e-2, 0.002);
        assert!(
            moved.approx_kl > 20.0 * still.approx_kl.abs().max(1e-7) && moved.approx_kl.is_finite(),
            "{still:?} {moved:?}"
        );
        assert!(moved.clip_fraction > 0.0 && moved.clip_fraction <= 1.0, "{moved:?}");
    }

    #[test]
    fn sharded_updates_add_up_to_the_whole_minibatch() {
        // Three envs in two shards (two envs and one): the weights are unequal.
        let update = |shards: usize| {
            let mut config = small_config();
            config.run.num_envs = 3;
            config.ppo.update_shards = shards;
            let mut trainer = Trainer::new(config).unwrap();
            let (stats, _) = trainer.train_one_update().unwrap();
            (stats, crate::optim::named_parameters(&trainer.model))
        };
        let (whole, whole_params) = update(1);
        let (sharded, sharded_params) = update(2);
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1e-3);
        for (name, a, b) in [
            ("value loss", whole.value_loss, sharded.value_loss),
            ("action loss", whole.action_loss, sharded.action_loss),
            ("entropy", whole.entropy, sharded.entropy),
            ("classifier loss", whole.classifier_loss, sharded.classifier_loss),
            ("location loss", whole.location_loss, sharded.location_loss),
            // The norm of the summed gradients, before clipping: a dropped or mis-weighted
            // shard's gradient changes it.
            ("grad norm", whole.grad_norm, sharded.grad_norm),
        ] {
            assert!(a != 0.0 && close(a, b), "{name}: whole minibatch {a}, two shards {b}");
        }
        for (a, b) in whole_params.iter().zip(&sharded_params) {
            assert_eq!(a.path, b.path);
            let diff = a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max);
            assert!(diff <= 1e-6, "{}: parameters differ by {diff} after one update", a.path);
        }
    }

    /// The update's written-out GRU backward (crate::gru, two passes) gives burn autodiff's
    /// gradients through the step loop, for every parameter of AV-Nav with both SA² heads, on a
    /// real rollout (episode starts inside it).
    #[test]
    fn both_gru_backward_routes_give_the_same_gradients() {
        let mut trainer = Trainer::new(small_config()).unwrap();
        // A second rollout, so that it starts from the GRU states the first one left (h0 ≠ 0)
        // and the weights have had an update.
        trainer.train_one_update().unwrap();
        trainer.collect_rollout().unwrap();
        assert!(trainer.storage.h0.iter().any(|&h| h != 0.0), "the rollout starts from zero states");
        assert!(trainer.storage.masks.contains(&0.0), "no episode start inside the rollout");
        let device = trainer.device.clone();
        let grads = |route| {
            crate::ppo::whole_rollout_gradients(&trainer.model, &trainer.storage, &trainer.config, route, &device)
        };
        crate::ppo::assert_same_gradients(
            &grads(crate::ppo::GruBackward::WrittenOut),
            &grads(crate::ppo::GruBackward::Autodiff),
        );
    }

    #[test]
    fn a_nan_or_infinite_loss_is_named() {
        let ok = UpdateStats { value_loss: 1.0, grad_norm: 0.3, ..UpdateStats::default() };
        assert_eq!(first_non_finite(&ok), None);
        let bad = UpdateStats { location_loss: f32::NAN, grad_norm: f32::INFINITY, ..ok };
        let (what, value) = first_non_finite(&bad).unwrap();
        assert!(what == "location loss" && value.is_nan());
    }

    #[test]
    fn a_run_stops_after_its_patience_of_validations_without_a_better_one() {
        let mut run =
            crate::config::RunConfig { validation_interval: 50, early_stop_validations: 3, ..Default::default() };
        assert!(!plateaued(&run, None, 500), "no validation yet");
        assert!(!plateaued(&run, Some(400), 500), "two validations since the best");
        assert!(plateaued(&run, Some(400), 550), "three");
        assert!(!plateaued(&run, Some(400), 549), "not a validation update");
        run.early_stop_validations = 0;
        assert!(!plateaued(&run, Some(0), 5000), "off");
    }

    #[test]
    fn spread_validation_covers_the_whole_split_and_first_keeps_the_old_subset() {
        assert_eq!(validation_indices(500, 4, true), vec![0, 125, 250, 375]);
        assert_eq!(validation_indices(500, 3, false), vec![0, 1, 2]);
        // More asked than there are: every episode once, either way.
        assert_eq!(validation_indices(3, 10, true), vec![0, 1, 2]);
        assert_eq!(validation_indices(3, 10, false), vec![0, 1, 2]);
        let spread = validation_indices(500, 200, true);
        assert_eq!(spread.len(), 200);
        assert!(spread.windows(2).all(|w| w[0] < w[1]) && spread[199] >= 495, "{:?}", &spread[195..]);
    }

    /// The rollout's STOP diagnostics count what the rollout did: every STOP sampled, the steps
    /// on the goal, and a STOP on the goal only together with a success.
    #[test]
    fn rollout_diagnostics_count_stops_and_goal_steps() {
        let mut trainer = Trainer::new(small_config()).unwrap();
        trainer.collect_rollout().unwrap();
        let d = trainer.diagnostics;
        let s = &trainer.storage;
        let stops = s.actions.iter().filter(|&&a| a == u32::from(Action::Stop.id())).count() as u32;
        assert_eq!(d.stops, stops);
        assert!(d.stops_on_goal <= d.goal_steps && d.goal_steps_without_stop + d.stops_on_goal == d.goal_steps);
        // An untrained policy is near uniform over the four actions.
        assert!((d.stop_prob - 0.25).abs() < 0.05, "{d:?}");
        let successes = s.rewards.iter().filter(|&&r| r > 5.0).count() as u32;
        assert_eq!(d.stops_on_goal, successes, "{d:?}");
    }

    /// A learning rate of 10³⁰ makes the first update's weights huge but finite, and the second
    /// update's losses infinite or NaN: training stops there with `NotFinite`, and `latest.ckpt`
    /// still holds update 1, finite, loadable and resumable.
    #[test]
    fn a_non_finite_loss_stops_training_and_keeps_the_last_good_checkpoint() {
        let out = std::env::temp_dir().join(format!("sasavan-nan-guard-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let mut config = small_config();
        config.ppo.lr = 1e30;
        config.ppo.use_linear_lr_decay = false;
        // One Adam step per update, so that update 1's losses all come from the initial weights.
        config.ppo.ppo_epoch = 1;
        config.run.checkpoint_interval = 1;
        config.run.num_updates = 6;
        let options = TrainOptions { out_dir: out.clone(), progress_bar: false, ..TrainOptions::default() };
        let e = run_training(Some(config), &options).err().unwrap();
        let TrainError::NotFinite { update, .. } = &e else { panic!("{e}") };
        assert!(e.to_string().contains("latest.ckpt") && e.to_string().contains("last good checkpoint"), "{e}");
        let latest = Checkpoint::load(&out.join("latest.ckpt")).unwrap();
        assert_eq!(latest.header.progress.updates, update - 1, "no checkpoint from the failing update");
        assert!(latest.parameters.iter().all(|p| p.data.iter().all(|v| v.is_finite())));
        let periodic = out.join("checkpoints").join(format!("ckpt-{update:06}.ckpt"));
        assert!(!periodic.exists(), "{} was written from non-finite weights", periodic.display());
        assert!(Trainer::resume(latest, "latest.ckpt").is_ok());
        let _ = std::fs::remove_dir_all(&out);
    }

    /// Validation stops with a clear message when the policy's outputs are not finite, instead
    /// of sampling from NaN logits and reporting the metrics.
    #[test]
    fn non_finite_policy_outputs_stop_validation_with_a_clear_message() {
        let mut config = small_config();
        config.run.validation_interval = 2;
        let mut trainer = Trainer::new(config).unwrap();
        assert!(trainer.validate().unwrap().is_some());
        trainer.model = crate::optim::map_parameters(trainer.model.clone(), |path, _, v| {
            Some(if path == "actor.bias" { vec![f32::NAN; v.len()] } else { v })
        });
        let e = trainer.validate().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("action logits") && e.contains("NaN") && e.contains("evaluation stopped"), "{e}");
    }

    #[test]
    fn a_num_classes_that_disagrees_with_the_library_is_rejected() {
        let mut config = small_config();
        config.model.num_classes = 5;
        let e = Trainer::new(config).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("model.num_classes") && e.contains("73"), "{e}");
    }
}

//! Evaluation of a policy — the burn network or an exported ONNX file run by tract — on a list
//! of episodes: the paper's metrics (from `sasavan_sim::metrics`), a per-sound-category
//! breakdown, and every episode's trajectory with the location predictor's output per step.
//!
//! Actions are sampled from the policy as the AV-Nav reference evaluates (spec §5), or taken
//! greedily with `deterministic`. Each episode draws from its own RNG stream (seed, episode
//! index), so results do not depend on how many episodes run side by side. AV-WaN's waypoint
//! policies have their own loop, [`waypoint`]; [`load_policy`] tells the two kinds apart.

pub mod waypoint;

use crate::av_wan::build_av_wan;
use crate::checkpoint::{apply_parameters, Checkpoint};
use crate::config::Backbone;
use crate::data::{self, Dataset, EvalBank, EvalSounds, SoundChoice};
use crate::error::{io_err, TrainError};
use crate::layers::{tensor2, tensor4, to_vec};
use crate::logging::Log;
use crate::model::{build_model, AvNavNet};
use crate::ppo::{log_softmax_row, sample_categorical};
use crate::TrainConfig;
use burn::module::Module;
use burn::tensor::Device;
use sasavan_policy::contract::INPUT_GEOMETRIC_MAP;
use sasavan_policy::{pb, ModelCard, PolicyRunner, WaypointPolicyRunner, MODEL_CARD_METADATA_KEY};
use sasavan_sim::agent::Action;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder, Observation, StepInfo};
use sasavan_sim::metrics::{EpisodeMetrics, MetricsSummary};
use sasavan_sim::rng::Pcg32;
use std::path::{Path, PathBuf};
use waypoint::{BurnWaypointPolicy, OnnxWaypointPolicy, WaypointBatchPolicy};

/// What a batched policy returns for one step.
pub struct BatchOutput {
    /// `[B, 4]`.
    pub logits: Vec<f32>,
    /// `[B, H]`.
    pub state: Vec<f32>,
    /// `[B, 3]`.
    pub location: Vec<f32>,
}

/// A policy that steps B envs at once from flat SoundSpaces-layout inputs.
pub trait BatchPolicy {
    fn name(&self) -> String;
    fn hidden_size(&self) -> usize;
    /// `state` is `[B, H]`, already zeroed where an episode starts.
    fn step(&mut self, batch: usize, depth: &[f32], spectrogram: &[f32], state: &[f32]) -> Result<BatchOutput, String>;
}

/// The burn network (inference copy, no autodiff).
pub struct BurnPolicy {
    pub model: AvNavNet,
    pub device: Device,
}

impl BurnPolicy {
    pub fn new(model: &AvNavNet) -> BurnPolicy {
        let model = model.valid();
        let device = Device::flex();
        BurnPolicy { model, device }
    }
}

impl BatchPolicy for BurnPolicy {
    fn name(&self) -> String {
        "burn".into()
    }
    fn hidden_size(&self) -> usize {
        self.model.hidden_size()
    }
    fn step(&mut self, batch: usize, depth: &[f32], spectrogram: &[f32], state: &[f32]) -> Result<BatchOutput, String> {
        let s = self.model.shapes;
        let h = self.hidden_size();
        let d = tensor4(depth.to_vec(), [batch, s.depth_height, s.depth_width, 1], &self.device);
        let a = tensor4(spectrogram.to_vec(), [batch, s.spectrogram_freq_bins, s.spectrogram_frames, 2], &self.device);
        let st = tensor2(state.to_vec(), [batch, h], &self.device);
        let ones = tensor2(vec![1.0; batch], [batch, 1], &self.device);
        let out = self.model.step(d, a, st, ones);
        let location = match &self.model.location_predictor {
            Some(lp) => to_vec(lp.forward(out.features.clone())),
            None => vec![0.0; batch * 3],
        };
        Ok(BatchOutput { logits: to_vec(out.logits), state: to_vec(out.features), location })
    }
}

/// An exported ONNX policy run by tract.
pub struct OnnxPolicy {
    pub runner: PolicyRunner,
}

impl BatchPolicy for OnnxPolicy {
    fn name(&self) -> String {
        format!("onnx:{}", self.runner.file())
    }
    fn hidden_size(&self) -> usize {
        self.runner.dims().hidden_size
    }
    fn step(
        &mut self,
        _batch: usize,
        depth: &[f32],
        spectrogram: &[f32],
        state: &[f32],
    ) -> Result<BatchOutput, String> {
        let out = self.runner.step(depth, spectrogram, state).map_err(|e| e.to_string())?;
        Ok(BatchOutput { logits: out.action_logits, state: out.gru_state, location: out.location })
    }
}

pub use sasavan_sim::report::{CategoryMetrics, EvalEpisode, EvalReport, EvalStep, EvalWaypoint};

/// The report as a table: overall, baselines, then one row per sound category.
pub fn format_report(report: &EvalReport) -> String {
    use std::fmt::Write;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} on {} ({} episodes, {} sounds, {})",
        report.policy,
        report.source,
        report.episodes,
        if report.sounds.is_empty() { "the file's" } else { report.sounds.as_str() },
        if report.deterministic { "greedy" } else { "sampled" }
    );
    let _ =
        writeln!(t, "{:<28} {:>8} {:>7} {:>7} {:>7} {:>8} {:>7}", "", "episodes", "SR", "SPL", "SNA", "SoftSPL", "DTG");
    let mut row = |name: &str, n: u32, m: &EpisodeMetrics| {
        let _ = writeln!(
            t,
            "{:<28} {:>8} {:>7.3} {:>7.3} {:>7.3} {:>8.3} {:>7.2}",
            name, n, m.success, m.spl, m.sna, m.softspl, m.distance_to_goal
        );
    };
    row("(all)", report.episodes, &report.mean);
    for (agent, m) in &report.baselines {
        row(&format!("[{agent}]"), report.episodes, m);
    }
    for (sound, c) in &report.by_sound {
        row(sound, c.episodes, &c.mean);
    }
    t
}

#[derive(Clone, Debug)]
pub struct EvalOptions {
    pub deterministic: bool,
    pub seed: u64,
    /// Episodes stepped side by side (the policy's batch).
    pub parallel: usize,
    /// Keep per-step trajectories in the report.
    pub keep_trajectories: bool,
    /// Draw a progress bar on stderr (hidden when stderr is not a terminal).
    pub progress_bar: bool,
}

struct Slot {
    env: AudioGoalEnv,
    active: Option<Running>,
}

struct Running {
    index: u32,
    observation: Observation,
    info: StepInfo,
    rng: Pcg32,
    steps: Vec<EvalStep>,
}

/// The episode counter both evaluations draw on stderr (hidden unless `options` asks for it).
fn progress_bar(options: &EvalOptions, episodes: usize) -> indicatif::ProgressBar {
    let bar = if options.progress_bar {
        indicatif::ProgressBar::new(episodes as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("eval [{bar:30}] {pos}/{len} episodes {msg} ETA {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

pub(crate) fn position(env: &AudioGoalEnv, info: &StepInfo) -> [f32; 2] {
    let p = env.current_scene().nav.position(info.pose.node);
    [p.x, p.y]
}

/// Stops an evaluation whose policy produced NaN or infinite outputs: every action and metric
/// after that would be noise, so none is reported.
fn check_outputs_finite(policy: &str, out: &BatchOutput, active: &[usize], slots: &[Slot]) -> Result<(), String> {
    let parts =
        [("action logits", &out.logits), ("recurrent state", &out.state), ("location prediction", &out.location)];
    for (what, values) in parts {
        let per_item = values.len() / active.len().max(1);
        if let Some((i, value)) = sasavan_policy::integrity::first_non_finite(values) {
            let episode = active.get(i / per_item.max(1)).and_then(|&k| slots[k].active.as_ref());
            let index = episode.map_or(0, |r| r.index);
            return Err(format!(
                "{policy}: its {what} are {value} in episode {index}: evaluation stopped, no metrics are reported \
                 for a policy with NaN or infinite outputs"
            ));
        }
    }
    Ok(())
}

/// Evaluates `policy` on episodes `indices` of the given scenes/episodes.
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    policy: &mut dyn BatchPolicy,
    data: &Dataset,
    env_config: &EnvConfig,
    indices: &[u32],
    options: &EvalOptions,
) -> Result<EvalReport, String> {
    let (scenes, episodes, source) = (&data.scenes, &data.episodes, data.source.as_str());
    let config = EnvConfig { episode_order: EpisodeOrder::Sequential, ..env_config.clone() };
    let parallel = options.parallel.clamp(1, indices.len().max(1));
    let mut slots = Vec::with_capacity(parallel);
    for _ in 0..parallel {
        let env = AudioGoalEnv::with_library(scenes.clone(), data.library.clone(), episodes, config.clone(), source)
            .map_err(|e| e.to_string())?;
        slots.push(Slot { env, active: None });
    }
    let hidden = policy.hidden_size();
    let bar = progress_bar(options, indices.len());
    let mut running = MetricsSummary::default();
    let mut states = vec![0.0f32; parallel * hidden];
    let mut queue = indices.iter().copied();
    let mut finished: Vec<EvalEpisode> = Vec::with_capacity(indices.len());
    let start = |slot: &mut Slot, index: u32, state: &mut [f32]| {
        let (observation, info) = slot.env.reset_to(index);
        state.fill(0.0);
        slot.active = Some(Running {
            index,
            observation,
            info,
            rng: Pcg32::new(options.seed, u64::from(index)),
            steps: Vec::new(),
        });
    };
    for (k, slot) in slots.iter_mut().enumerate() {
        if let Some(i) = queue.next() {
            start(slot, i, &mut states[k * hidden..(k + 1) * hidden]);
        }
    }
    loop {
        let active: Vec<usize> = (0..parallel).filter(|&k| slots[k].active.is_some()).collect();
        if active.is_empty() {
            break;
        }
        let (mut depth, mut spec, mut state) = (Vec::new(), Vec::new(), Vec::new());
        for &k in &active {
            if let Some(r) = &slots[k].active {
                depth.extend_from_slice(&r.observation.depth.data);
                spec.extend_from_slice(&r.observation.spectrogram.data);
                state.extend_from_slice(&states[k * hidden..(k + 1) * hidden]);
            }
        }
        let out = policy.step(active.len(), &depth, &spec, &state)?;
        check_outputs_finite(&policy.name(), &out, &active, &slots)?;
        for (b, &k) in active.iter().enumerate() {
            states[k * hidden..(k + 1) * hidden].copy_from_slice(&out.state[b * hidden..(b + 1) * hidden]);
            let slot = &mut slots[k];
            let Some(r) = slot.active.as_mut() else { continue };
            let logits = &out.logits[b * 4..(b + 1) * 4];
            let action_id = if options.deterministic {
                let lp = log_softmax_row(logits);
                (0..4).fold(0, |best, a| if lp[a] > lp[best] { a } else { best }) as u32
            } else {
                sample_categorical(logits, &mut r.rng).0
            };
            let action = Action::from_id(action_id).unwrap_or(Action::Stop);
            let before = position(&slot.env, &r.info);
            let rotation_deg = r.info.pose.rotation.degrees();
            let location_target = r.info.location_target;
            let result = slot.env.step(action);
            if options.keep_trajectories {
                let mut lp = [0.0; 3];
                lp.copy_from_slice(&out.location[b * 3..(b + 1) * 3]);
                r.steps.push(EvalStep {
                    position: before,
                    rotation_deg,
                    action,
                    reward: result.reward,
                    location_predicted: lp,
                    location_target,
                });
            }
            if let Some(metrics) = result.info.episode_metrics {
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
                    final_position: position(&slot.env, &result.info),
                    goal_position: ep.goals.first().map_or([0.0; 2], |g| [g.position[0], g.position[2]]),
                    waypoints: Vec::new(),
                });
                slot.active = None;
                if let Some(i) = queue.next() {
                    start(slot, i, &mut states[k * hidden..(k + 1) * hidden]);
                }
            } else {
                r.observation = result.observation;
                r.info = result.info;
            }
        }
    }
    bar.finish_and_clear();
    finished.sort_by_key(|e| e.episode_index);
    Ok(EvalReport::from_records(policy.name(), source.to_string(), options.deterministic, finished))
}

/// A built-in baseline agent (`sasavan_sim::agents`) on the same episodes, for comparison.
pub fn evaluate_builtin(
    agent_name: &str,
    data: &Dataset,
    env_config: &EnvConfig,
    indices: &[u32],
    seed: u64,
) -> Result<EpisodeMetrics, String> {
    let mut env = AudioGoalEnv::with_library(
        data.scenes.clone(),
        data.library.clone(),
        &data.episodes,
        env_config.clone(),
        &data.source,
    )
    .map_err(|e| e.to_string())?;
    let records = sasavan_sim::agents::evaluate_builtin(&mut env, agent_name, seed, indices.iter().copied(), |_| {})
        .map_err(|e| e.to_string())?;
    Ok(sasavan_sim::agents::mean_metrics(records.iter().map(|(_, r)| r)).1)
}

/// A loaded policy of either action space: AV-Nav's four primitive actions or AV-WaN's 81
/// waypoints.
pub enum LoadedPolicy {
    Primitive(Box<dyn BatchPolicy>),
    Waypoint(Box<dyn WaypointBatchPolicy>),
}

impl LoadedPolicy {
    pub fn name(&self) -> String {
        match self {
            LoadedPolicy::Primitive(p) => p.name(),
            LoadedPolicy::Waypoint(p) => p.name(),
        }
    }

    /// Evaluates the policy on episodes `indices` of `data`, in `config`'s env (and, for a
    /// waypoint policy, its maps).
    pub fn evaluate(
        &mut self,
        data: &Dataset,
        config: &TrainConfig,
        indices: &[u32],
        options: &EvalOptions,
    ) -> Result<EvalReport, TrainError> {
        match self {
            LoadedPolicy::Primitive(p) => {
                evaluate(p.as_mut(), data, &config.env, indices, options).map_err(TrainError::Eval)
            }
            LoadedPolicy::Waypoint(p) => {
                let maps = crate::av_wan::map_config(config)?;
                waypoint::evaluate_waypoints(p.as_mut(), data, &config.env, &maps, indices, options)
                    .map_err(TrainError::Eval)
            }
        }
    }
}

/// Whether the policy file `file` is AV-WaN's: its model card's config says
/// `backbone = "av_wan"`, or, without a card that parses, its graph takes the geometric map.
fn onnx_is_waypoint_policy(proto: &pb::ModelProto, card_config: Option<&TrainConfig>) -> bool {
    match card_config {
        Some(config) => config.model.backbone == Backbone::AvWan,
        None => proto.graph.as_ref().is_some_and(|g| g.input.iter().any(|v| v.name == INPUT_GEOMETRIC_MAP)),
    }
}

/// The model card an exported ONNX file carries in its metadata (`None` when it has none; an
/// error naming `file` when it has one that does not parse).
pub fn card_in(proto: &pb::ModelProto, file: &str) -> Option<Result<ModelCard, sasavan_policy::ModelCardError>> {
    proto.metadata_props.iter().find(|p| p.key == MODEL_CARD_METADATA_KEY).map(|p| ModelCard::from_json(&p.value, file))
}

/// A policy file to evaluate: an exported `.onnx` (run by tract, as the viewer runs it) or a
/// training checkpoint (run by burn), with the training config it carries: the checkpoint's, or
/// the ONNX model card's when it has one that parses. AV-WaN files (a checkpoint whose config has
/// `backbone = "av_wan"`, an ONNX file whose card says so or whose graph takes the maps) load as
/// waypoint policies and must satisfy the waypoint contract.
pub fn load_policy(path: &Path) -> Result<(LoadedPolicy, Option<TrainConfig>), TrainError> {
    let file = path.display().to_string();
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("onnx")) {
        let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
        let proto = sasavan_policy::decode_model(&bytes, &file)?;
        let config = card_in(&proto, &file)
            .and_then(|card| card.ok())
            .and_then(|card| serde_json::from_value::<TrainConfig>(card.config).ok());
        let policy = if onnx_is_waypoint_policy(&proto, config.as_ref()) {
            let runner = WaypointPolicyRunner::from_proto(&proto, &file)?;
            LoadedPolicy::Waypoint(Box::new(OnnxWaypointPolicy { runner }))
        } else {
            LoadedPolicy::Primitive(Box::new(OnnxPolicy { runner: PolicyRunner::from_proto(&proto, &file)? }))
        };
        Ok((policy, config))
    } else {
        let ckpt = Checkpoint::load(path)?;
        let config = ckpt.header.config.clone();
        let policy = match config.model.backbone {
            Backbone::AvNav => {
                let net = apply_parameters(build_model(&config, &Device::flex())?, &ckpt.parameters, &file)?;
                LoadedPolicy::Primitive(Box::new(BurnPolicy::new(&net)))
            }
            Backbone::AvWan => {
                let net = apply_parameters(build_av_wan(&config, &Device::flex())?, &ckpt.parameters, &file)?;
                LoadedPolicy::Waypoint(Box::new(BurnWaypointPolicy::new(&net)))
            }
        };
        Ok((policy, Some(config)))
    }
}

/// What `sasavan-train eval` runs a policy on, besides the config's data and env.
#[derive(Clone, Debug)]
pub struct EvalRequest {
    /// A committed split (`test`, or a dataset name such as `val_unheard`).
    pub split: String,
    /// `--sounds` as given: heard, unheard, unheard-family or a folder of recordings.
    pub sounds: String,
    pub bank: Option<EvalBank>,
    /// An episode file instead of the committed split, and the folder of the scenes it names.
    pub episodes: Option<PathBuf>,
    pub scenes: Option<PathBuf>,
    /// Only the first N episodes.
    pub limit: Option<u32>,
    /// Also the random and random-with-oracle-stop agents on the same episodes.
    pub baselines: bool,
    pub options: EvalOptions,
}

/// Evaluates `policy` as `request` asks, on `config`'s data (episodes a sound folder cannot
/// serve are skipped, each reported to `log`) and env.
pub fn evaluate_request(
    policy: &mut LoadedPolicy,
    config: &TrainConfig,
    request: &EvalRequest,
    log: &dyn Log,
) -> Result<EvalReport, TrainError> {
    let sounds = EvalSounds { choice: SoundChoice::parse(&request.sounds), bank: request.bank };
    let (dataset, problems) = data::load_eval_data(
        &config.data,
        &request.split,
        &sounds,
        request.episodes.as_deref(),
        request.scenes.as_deref(),
        config.env.audio.acoustics.sample_rate_hz,
        config.run.seed.wrapping_add(1),
    )?;
    for p in &problems {
        log.line(&format!("skipped: {p}"));
    }
    let count = request.limit.map_or(dataset.episodes.len() as u32, |l| l.min(dataset.episodes.len() as u32));
    let indices: Vec<u32> = (0..count).collect();
    let mut report = policy.evaluate(&dataset, config, &indices, &request.options)?;
    if request.baselines {
        for agent in ["random", "random-oracle-stop"] {
            let m = evaluate_builtin(agent, &dataset, &config.env, &indices, request.options.seed)
                .map_err(TrainError::Eval)?;
            report.baselines.insert(agent.to_string(), m);
        }
    }
    report.sounds = request.sounds.clone();
    report.noise = sasavan_sim::env::SensorNoise::of_config(&config.env);
    Ok(report)
}

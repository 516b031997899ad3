//! The Direction Follower (DF) baseline of the paper's Table I (issue 21): a direction-of-arrival
//! (DoA) predictor trained supervised on single spectrograms, driving
//! [`sasavan_sim::waypoint::direction_follower`] (intermediate goal K m away along the predicted
//! direction, AV-WaN's planner walks to it).
//!
//! The DoA predictor *is* [`crate::probe`]'s network (the config's audio CNN and a linear head:
//! on-goal logit, sin/cos of the source's yaw, ln(1 + hops)), trained on the probe's walks of
//! the training split. The follower reads all three: the direction, the distance (to cap the
//! reach) and the stop signal.
//!
//! **Stop rule**: STOP when `sigmoid(on-goal logit) > stop_threshold`. The threshold is chosen
//! on the config's validation split only, never test: the DF is run on the first
//! `threshold_episodes` validation episodes once per candidate in [`STOP_THRESHOLD_CANDIDATES`],
//! and the candidate with the highest SR wins (then SPL, then the higher threshold). The choice
//! and every trial are written into the DF's card.
//!
//! `sasavan-train df train` writes `<out>/doa.ckpt` (the trainer's checkpoint format: the config
//! and the weights, no optimiser state) and `<out>/direction_follower.json` (the card);
//! `sasavan-train eval --df <out>` evaluates it with the standard report, as does
//! `--df oracle` for the upper bound (true direction and distance, STOP on the goal).

use crate::av_wan::map_config;
use crate::checkpoint::{apply_parameters, write_atomic, Checkpoint, CheckpointHeader, TrainProgress, FORMAT_VERSION};
use crate::data::{self, Dataset, EvalSounds, SoundChoice};
use crate::error::{io_err, TrainError};
use crate::eval::{evaluate_builtin, EvalOptions, EvalReport, EvalRequest};
use crate::layers::tensor4;
use crate::logging::Log;
use crate::optim::{named_parameters, Adam};
use crate::probe::{self, ProbeNet, ProbeReport};
use crate::TrainConfig;
use burn::tensor::Device;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder, Observation, StepInfo};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::Family;
use sasavan_sim::waypoint::direction_follower::{
    DirectionEstimate, DirectionFollower, DirectionFollowerConfig, DirectionPredictor, OraclePredictor, WithOracleStop,
};
use sasavan_sim::waypoint::WaypointEnv;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The card's file name in a DF folder.
pub const CARD_FILE: &str = "direction_follower.json";
/// The DoA predictor's checkpoint in a DF folder.
pub const DOA_CHECKPOINT_FILE: &str = "doa.ckpt";
/// The stop thresholds tried on validation.
pub const STOP_THRESHOLD_CANDIDATES: [f32; 6] = [0.3, 0.5, 0.7, 0.85, 0.95, 0.99];
/// `--df oracle`: the privileged upper bound.
pub const ORACLE: &str = "oracle";

/// One candidate stop threshold's DF run on validation episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThresholdTrial {
    pub stop_threshold: f32,
    pub episodes: u32,
    pub sr: f32,
    pub spl: f32,
    pub sna: f32,
}

/// What `df train` chose and measured; `eval --df` reads the follower and the stop rule here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DfCard {
    /// Always `direction_follower`.
    pub method: String,
    pub family: String,
    pub follower: DirectionFollowerConfig,
    /// The DoA checkpoint, relative to the card's folder.
    pub doa_checkpoint: String,
    pub stop_rule: String,
    pub stop_threshold: f32,
    /// The split the threshold was chosen on (the config's validation split) and every trial.
    pub threshold_split: String,
    pub threshold_trials: Vec<ThresholdTrial>,
    pub train_split: String,
    pub train_episodes: u32,
    pub val_episodes: u32,
    pub epochs: u32,
    pub seed: u64,
    /// The DoA predictor on walks of the validation split (direction error, on-goal AUC, ...).
    pub val: ProbeReport,
    pub git_commit: Option<String>,
}

/// `sasavan-train df train`.
#[derive(Clone, Debug)]
pub struct DfTrainRequest {
    pub config: PathBuf,
    pub out: PathBuf,
    pub train_episodes: u32,
    pub val_episodes: u32,
    pub epochs: u32,
    /// Validation episodes each stop-threshold candidate is run on.
    pub threshold_episodes: u32,
    pub seed: u64,
    /// Episodes run side by side while choosing the threshold.
    pub parallel: usize,
    pub progress_bar: bool,
}

/// The trained DoA predictor as the follower's [`DirectionPredictor`].
#[derive(Clone)]
pub struct DoaPredictor {
    pub net: ProbeNet,
    pub shape: [usize; 3],
    pub stop_threshold: f32,
    /// Metres per predicted hop (the scene grid, equal to the waypoint lattice).
    pub lattice_m: f32,
    pub name: String,
}

impl DirectionPredictor for DoaPredictor {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn predict(&mut self, observation: &Observation, _: &StepInfo) -> Result<DirectionEstimate, String> {
        let data = &observation.spectrogram.data;
        let [f, t, c] = self.shape;
        if data.len() != f * t * c {
            return Err(format!(
                "the spectrogram has {} values, the DoA network takes {f} × {t} × {c} (a different audio config?)",
                data.len()
            ));
        }
        let input = tensor4(data.to_vec(), [1, f, t, c], &Device::flex());
        let outputs = probe::predict_batch(&self.net, &input)[0];
        Ok(DirectionEstimate::from_doa_outputs(outputs, self.stop_threshold, self.lattice_m))
    }
}

/// A DF folder (or its card file) loaded: the card, the DoA network's config and the predictor.
pub struct DfModel {
    pub card: DfCard,
    pub config: TrainConfig,
    pub predictor: DoaPredictor,
}

/// Loads the card at `path` (a DF folder or its `direction_follower.json`) and its checkpoint;
/// a missing or damaged file is an error naming it.
pub fn load(path: &Path) -> Result<DfModel, TrainError> {
    let card_path = if path.is_dir() { path.join(CARD_FILE) } else { path.to_path_buf() };
    let text = std::fs::read_to_string(&card_path).map_err(|e| io_err(&card_path, e))?;
    let card: DfCard = serde_json::from_str(&text)
        .map_err(|e| io_err(&card_path, format!("not a Direction Follower card ({CARD_FILE}): {e}")))?;
    let folder = card_path.parent().unwrap_or(Path::new("."));
    let ckpt_path = folder.join(&card.doa_checkpoint);
    let ckpt = Checkpoint::load(&ckpt_path)?;
    let config = ckpt.header.config.clone();
    let file = ckpt_path.display().to_string();
    let net = ProbeNet::new(&config, card.seed, &Device::flex()).map_err(|e| io_err(&ckpt_path, e))?;
    let net = apply_parameters(net, &ckpt.parameters, &file)?;
    let predictor = DoaPredictor {
        net,
        shape: probe::spectrogram_shape(&config),
        stop_threshold: card.stop_threshold,
        lattice_m: card.follower.lattice_m,
        name: format!("direction-follower:{}", card_path.display()),
    };
    Ok(DfModel { card, config, predictor })
}

/// Writes the DF at `path` (a folder or its card) as one ONNX file for the viewer: the DoA
/// network with the card in its metadata ([`crate::onnx_export::export_doa`]), plus
/// `train_sounds`, the categories it was trained on. Returns the file's size in bytes.
pub fn export(path: &Path, out: &Path) -> Result<usize, TrainError> {
    let model = load(path)?;
    // The card, and the sounds its DoA network trained on (for the page's heard / unheard marks).
    let mut card = serde_json::to_value(&model.card).map_err(|e| io_err(out, e.to_string()))?;
    let train_sounds = crate::publish::train_sound_names(&model.config.data)?;
    if let Some(fields) = card.as_object_mut() {
        fields.insert("train_sounds".into(), serde_json::json!(train_sounds));
    }
    let card = card.to_string();
    let proto = crate::onnx_export::export_doa(&model.predictor.net, model.predictor.shape, &card);
    let bytes = prost::Message::encode_to_vec(&proto);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    }
    std::fs::write(out, &bytes).map_err(|e| io_err(out, e))?;
    Ok(bytes.len())
}

fn family_of(config: &TrainConfig) -> Result<Family, TrainError> {
    Ok(crate::av_wan::family(config)?)
}

fn waypoint_env(config: &TrainConfig, data: &Dataset) -> Result<WaypointEnv, String> {
    let env_config = EnvConfig { episode_order: EpisodeOrder::Sequential, ..config.env.clone() };
    let env =
        AudioGoalEnv::with_library(data.scenes.clone(), data.library.clone(), &data.episodes, env_config, &data.source)
            .map_err(|e| e.to_string())?;
    let maps = map_config(config).map_err(|e| e.to_string())?;
    WaypointEnv::from_env(env, maps).map_err(|e| e.to_string())
}

fn progress_bar(show: bool, len: u64, template: &str) -> indicatif::ProgressBar {
    let bar = if show { indicatif::ProgressBar::new(len) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Runs the Direction Follower with a fresh predictor from `make_predictor` per thread on
/// episodes `indices` of `data`, `options.parallel` threads side by side (each episode seeded
/// by (seed, index), so the report does not depend on that number), in the standard report.
pub fn evaluate<P, F>(
    make_predictor: F,
    name: &str,
    config: &TrainConfig,
    follower: DirectionFollower,
    data: &Dataset,
    indices: &[u32],
    options: &EvalOptions,
) -> Result<EvalReport, String>
where
    P: DirectionPredictor,
    F: Fn() -> P + Sync,
{
    let parallel = options.parallel.clamp(1, indices.len().max(1));
    let bar = progress_bar(
        options.progress_bar,
        indices.len() as u64,
        "direction follower [{bar:30}] {pos}/{len} episodes {msg} ETA {eta}",
    );
    let results: Vec<Result<Vec<sasavan_sim::report::EvalEpisode>, String>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..parallel)
            .map(|k| {
                let (bar, make_predictor) = (&bar, &make_predictor);
                scope.spawn(move || -> Result<Vec<_>, String> {
                    let mut env = waypoint_env(config, data)?;
                    let mut predictor = make_predictor();
                    let mut out = Vec::new();
                    for &index in indices.iter().skip(k).step_by(parallel) {
                        let mut episode = follower
                            .run_episode(&mut env, &mut predictor, index, options.seed)
                            .map_err(|e| e.to_string())?;
                        if !options.keep_trajectories {
                            episode.steps.clear();
                        }
                        bar.inc(1);
                        out.push(episode);
                    }
                    Ok(out)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_else(|_| Err("an evaluation thread panicked".into()))).collect()
    });
    bar.finish_and_clear();
    let mut records = Vec::with_capacity(indices.len());
    for r in results {
        records.extend(r?);
    }
    records.sort_by_key(|e| e.episode_index);
    Ok(EvalReport::from_records(name.to_string(), data.source.clone(), true, records))
}

/// The trained DF of `model` on episodes `indices` of `data`, its family's K, as
/// [`evaluate_request`] runs it (what `results collect --df` reports).
pub fn evaluate_model(
    model: &DfModel,
    data: &Dataset,
    indices: &[u32],
    options: &EvalOptions,
) -> Result<EvalReport, String> {
    let follower = DirectionFollower::new(DirectionFollowerConfig::for_family(
        family_of(&model.config).map_err(|e| e.to_string())?,
    ));
    let mut predictor = model.predictor.clone();
    predictor.lattice_m = follower.config.lattice_m;
    let name = predictor.name.clone();
    evaluate(|| predictor.clone(), &name, &model.config, follower, data, indices, options)
}

/// `sasavan-train eval --df <folder | card | oracle>`: the DF on the episodes `request` names,
/// in the standard report. `config` (required for `oracle`) replaces the DoA checkpoint's for
/// the data and env; `family` overrides the data's family, and K follows it.
pub fn evaluate_request(
    df: &str,
    config: Option<&Path>,
    family: Option<String>,
    request: &EvalRequest,
    log: &dyn Log,
) -> Result<EvalReport, TrainError> {
    let adjust = |cfg: &mut TrainConfig| {
        if let Some(f) = &family {
            cfg.data.family = f.clone();
        }
        Ok(())
    };
    evaluate_request_with(df, config, &adjust, false, request, log)
}

/// [`evaluate_request`] with `adjust` applied to the config before the data loads (the CLI's
/// --family and noise options); with `oracle_stop`, the DoA model's direction and distance but the
/// oracle's STOP ([`WithOracleStop`], a diagnostic of the stop signal's share of the failures).
pub fn evaluate_request_with(
    df: &str,
    config: Option<&Path>,
    adjust: &dyn Fn(&mut TrainConfig) -> Result<(), TrainError>,
    oracle_stop: bool,
    request: &EvalRequest,
    log: &dyn Log,
) -> Result<EvalReport, TrainError> {
    let model = if df == ORACLE { None } else { Some(load(Path::new(df))?) };
    let mut cfg = match (config, &model) {
        (Some(p), _) => TrainConfig::from_file(p)?,
        (None, Some(m)) => m.config.clone(),
        (None, None) => {
            return Err(TrainError::Eval("--df oracle needs --config (the data and env to run it on)".into()))
        }
    };
    adjust(&mut cfg)?;
    let follower = DirectionFollower::new(DirectionFollowerConfig::for_family(family_of(&cfg)?));
    let sounds = EvalSounds { choice: SoundChoice::parse(&request.sounds), bank: request.bank };
    let (dataset, problems) = data::load_eval_data(
        &cfg.data,
        &request.split,
        &sounds,
        request.episodes.as_deref(),
        request.scenes.as_deref(),
        cfg.env.audio.acoustics.sample_rate_hz,
        cfg.run.seed.wrapping_add(1),
    )?;
    for p in &problems {
        log.line(&format!("skipped: {p}"));
    }
    let count = request.limit.map_or(dataset.episodes.len() as u32, |l| l.min(dataset.episodes.len() as u32));
    let indices: Vec<u32> = (0..count).collect();
    let mut report = match &model {
        Some(m) if oracle_stop => {
            let mut inner = m.predictor.clone();
            inner.lattice_m = follower.config.lattice_m;
            let predictor = WithOracleStop { inner, success_distance_m: cfg.env.success_distance_m };
            let name = predictor.name();
            evaluate(|| predictor.clone(), &name, &cfg, follower, &dataset, &indices, &request.options)
        }
        Some(m) => {
            let mut predictor = m.predictor.clone();
            predictor.lattice_m = follower.config.lattice_m;
            let name = predictor.name.clone();
            evaluate(|| predictor.clone(), &name, &cfg, follower, &dataset, &indices, &request.options)
        }
        None => {
            let oracle = OraclePredictor { success_distance_m: cfg.env.success_distance_m };
            evaluate(|| oracle, "direction-follower-oracle", &cfg, follower, &dataset, &indices, &request.options)
        }
    }
    .map_err(TrainError::Eval)?;
    if request.baselines {
        for agent in ["random", "random-oracle-stop"] {
            let m = evaluate_builtin(agent, &dataset, &cfg.env, &indices, request.options.seed)
                .map_err(TrainError::Eval)?;
            report.baselines.insert(agent.to_string(), m);
        }
    }
    report.sounds = request.sounds.clone();
    report.noise = sasavan_sim::env::SensorNoise::of_config(&cfg.env);
    Ok(report)
}

/// The DoA checkpoint: the config and the weights (no optimiser state, no envs).
fn doa_checkpoint(config: &TrainConfig, net: &ProbeNet, seed: u64) -> Checkpoint {
    Checkpoint {
        header: CheckpointHeader {
            format: FORMAT_VERSION,
            config: config.clone(),
            progress: TrainProgress::default(),
            rng: Pcg32::new(seed, 0x9b10),
            envs: Vec::new(),
            masks: Vec::new(),
            window: Vec::new(),
            adam_steps: 0,
            git_commit: crate::train::git_commit(),
            tensors: Vec::new(),
        },
        parameters: named_parameters(net),
        adam: Adam::new(config.ppo.eps),
        gru_state: Vec::new(),
    }
}

/// The best trial: highest SR, then SPL, then the higher (more cautious) threshold.
pub fn choose_threshold(trials: &[ThresholdTrial]) -> Option<f32> {
    trials
        .iter()
        .max_by(|a, b| {
            (a.sr, a.spl, a.stop_threshold)
                .partial_cmp(&(b.sr, b.spl, b.stop_threshold))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|t| t.stop_threshold)
}

/// Trains the DoA predictor on the config's training split, scores it on walks of the
/// validation split, chooses the stop threshold there and writes the checkpoint and the card.
pub fn train(request: &DfTrainRequest, log: &dyn Log) -> Result<DfCard, TrainError> {
    let mut cfg = TrainConfig::from_file(&request.config)?;
    crate::train::resolve_num_classes(&mut cfg, &request.config.display().to_string())?;
    let family = family_of(&cfg)?;
    let follower = DirectionFollower::new(DirectionFollowerConfig::for_family(family));
    let started = std::time::Instant::now();
    let train_data = data::load_split(&cfg.data, &cfg.data.train_split, cfg.run.seed)?;
    let val_data = data::load_split(&cfg.data, &cfg.data.val_split, cfg.run.seed.wrapping_add(1))?;
    let seed = request.seed;
    let train_samples =
        probe::collect_samples(&train_data, &cfg.env, request.train_episodes, seed).map_err(TrainError::Probe)?;
    let val_samples =
        probe::collect_samples(&val_data, &cfg.env, request.val_episodes, seed ^ 1).map_err(TrainError::Probe)?;
    log.line(&format!(
        "df: {} training and {} {} observations walked in {:.0} s; training the DoA predictor for {} epochs ...",
        train_samples.len(),
        val_samples.len(),
        cfg.data.val_split,
        started.elapsed().as_secs_f64(),
        request.epochs
    ));
    let bar = progress_bar(request.progress_bar, 0, "DoA training [{bar:30}] {pos}/{len} minibatches ETA {eta}");
    let net = probe::train_probe(&cfg, &train_samples, request.epochs, seed, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })
    .map_err(TrainError::Probe)?;
    bar.finish_and_clear();
    let outputs = probe::predict(&net, &cfg, &val_samples);
    let val = probe::score(&val_samples, &outputs, train_samples.len(), request.epochs);
    log.line(&format!(
        "  {}: direction error {:.1}° (chance 90°), on-goal AUC {:.3}, distance correlation {:.3} ({:.0} s)",
        cfg.data.val_split,
        val.direction_error_deg,
        val.on_goal_auc,
        val.distance_correlation,
        started.elapsed().as_secs_f64()
    ));
    let ckpt_path = request.out.join(DOA_CHECKPOINT_FILE);
    doa_checkpoint(&cfg, &net, seed).save(&ckpt_path)?;
    let count = request.threshold_episodes.min(val_data.episodes.len() as u32);
    let indices: Vec<u32> = (0..count).collect();
    let options = EvalOptions {
        deterministic: true,
        seed,
        parallel: request.parallel,
        keep_trajectories: false,
        progress_bar: request.progress_bar,
    };
    let mut trials = Vec::new();
    for stop_threshold in STOP_THRESHOLD_CANDIDATES {
        let predictor = DoaPredictor {
            net: net.clone(),
            shape: probe::spectrogram_shape(&cfg),
            stop_threshold,
            lattice_m: follower.config.lattice_m,
            name: "direction-follower".into(),
        };
        let report =
            evaluate(|| predictor.clone(), "direction-follower", &cfg, follower, &val_data, &indices, &options)
                .map_err(TrainError::Eval)?;
        let m = report.mean;
        log.line(&format!(
            "  stop threshold {stop_threshold:.2}: SR {:.3} SPL {:.3} SNA {:.3} on {count} {} episodes",
            m.success, m.spl, m.sna, cfg.data.val_split
        ));
        trials.push(ThresholdTrial { stop_threshold, episodes: count, sr: m.success, spl: m.spl, sna: m.sna });
    }
    let stop_threshold = choose_threshold(&trials).unwrap_or(0.5);
    let card = DfCard {
        method: "direction_follower".into(),
        family: family.name().into(),
        follower: follower.config,
        doa_checkpoint: DOA_CHECKPOINT_FILE.into(),
        stop_rule: "STOP when sigmoid(on-goal logit) > stop_threshold; the threshold is the candidate with the \
                    highest DF SR (then SPL, then the higher threshold) on the first threshold_trials[].episodes \
                    episodes of threshold_split"
            .into(),
        stop_threshold,
        threshold_split: cfg.data.val_split.clone(),
        threshold_trials: trials,
        train_split: cfg.data.train_split.clone(),
        train_episodes: request.train_episodes,
        val_episodes: request.val_episodes,
        epochs: request.epochs,
        seed,
        val,
        git_commit: crate::train::git_commit(),
    };
    let card_path = request.out.join(CARD_FILE);
    let json = serde_json::to_vec_pretty(&card).map_err(|e| io_err(&card_path, e))?;
    write_atomic(&card_path, &json)?;
    log.line(&format!(
        "  chose stop threshold {stop_threshold} on {}; wrote {} and {} ({:.0} s in all)",
        cfg.data.val_split,
        ckpt_path.display(),
        card_path.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(card)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_threshold_with_the_best_sr_then_spl_then_the_higher_one_is_chosen() {
        let t = |stop_threshold, sr, spl| ThresholdTrial { stop_threshold, episodes: 10, sr, spl, sna: 0.0 };
        assert_eq!(choose_threshold(&[t(0.3, 0.2, 0.1), t(0.5, 0.4, 0.1), t(0.7, 0.4, 0.05)]), Some(0.5));
        assert_eq!(choose_threshold(&[t(0.3, 0.4, 0.1), t(0.9, 0.4, 0.1)]), Some(0.9));
        assert_eq!(choose_threshold(&[]), None);
    }
}

//! `sasavan-train results collect` (what `sasavan results collect` runs): evaluates the training
//! runs' selected checkpoints, the built-in agents and the runs' learning curves, and writes the
//! results files of `sasavan_results` to `docs/results/`, from which `sasavan results render`
//! writes `docs/RESULTS.md`. This is the slow half of the pipeline; rendering never evaluates.
//!
//! Everything is a function of the committed data, the run folders and the seeds: each run's
//! checkpoint is chosen on validation only (best validation-unheard SPL, SoftSPL breaking ties,
//! among updates ≤ the budget: `publish::select_checkpoint`), every checkpoint sees the same
//! first N episodes of `test_heard` / `test_unheard`; the recorded pack's sounds are re-drawn
//! with one fixed seed for every run; each episode samples its actions from its own stream
//! (seed, episode index), so the cross-sound runs of a task share their random numbers and
//! differ only by what the agent hears.
//!
//! The slow evaluations are cached under `<out>/cache/` ([`Memo`]), keyed by everything that
//! determines them (the checkpoint's digest, episodes, seeds, budget), so re-running `collect`
//! as more runs finish evaluates only what is new.

use crate::av_wan::build_av_wan;
use crate::checkpoint::{apply_parameters, Checkpoint, CheckpointError};
use crate::config::Backbone;
use crate::config::ConfigError;
use crate::data::{self, DataError, Dataset, EvalBank, EvalSounds, SoundChoice};
use crate::error::TrainError;
use crate::eval::waypoint::BurnWaypointPolicy;
use crate::eval::{self, BurnPolicy, EvalEpisode, EvalOptions, LoadedPolicy};
use crate::logging::Log;
use crate::model::build_model;
use crate::publish;
use crate::runlog::{read_run_metrics, UpdateRecord};
use crate::TrainConfig;
use burn::tensor::Device;
use sasavan_policy::ModelIndex;
use sasavan_policy::{ModelCard, ModelCardError, ModelIndexError, PolicyError};
use sasavan_results::{
    compact_path, Bank, BaselineResults, CollectSettings, Consistency, CurvePoint, DirectionFollowerResults,
    Evaluations, Hearing, Layout, LearningCurves, Method, MethodConsistency, PathRun, PendingRun, RunCurve, RunResults,
    ShippedModel, SplitResult, TaskGeometry, TaskRuns, TrainingPoint, Trajectories, CONSISTENCY_FILE, EVALUATIONS_FILE,
    FORMAT, LEARNING_CURVES_FILE, TRAJECTORIES_FILE,
};
use sasavan_sim::agents::{run_episode, ShortestPathAgent, BUILTIN_AGENTS};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::consistency::mean_pairwise_divergence;
use sasavan_sim::digest::Fnv1a;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EnvError};
use sasavan_sim::episode::Episode;
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_sim::report::EvalReport;
use sasavan_sim::scene_gen::Family;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Seed of the re-drawn recorded-pack sounds: the one `sasavan-train eval` uses for a seed-0
/// run (`run.seed + 1`), fixed here so that every run, whatever its seed, hears the same.
const RESOUND_SEED: u64 = 1;
/// The cache folder under the results folder.
pub const CACHE_DIR: &str = "cache";
/// The main methods: the learning curves and the figures compare these two.
const AV_NAV: Method = Method::AvNav;
const SA2_AV_NAV: Method = Method::Sa2AvNav;

/// What collecting can fail on; each names the file, run or part it was about.
#[derive(Debug, thiserror::Error)]
pub enum CollectError {
    #[error("{file}: {reason}")]
    Io { file: String, reason: String },
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Data(#[from] DataError),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error(transparent)]
    ModelCard(#[from] ModelCardError),
    #[error(transparent)]
    ModelIndex(#[from] ModelIndexError),
    #[error(transparent)]
    Results(#[from] sasavan_results::ResultsError),
    /// A family or method name that is not one (in `models/index.json` or a run's config).
    #[error("{what}: {reason}")]
    Name { what: String, reason: String },
    /// A model card whose `config` is not a training config.
    #[error("{card}: config: not a training config: {reason}")]
    CardConfig { card: String, reason: String },
    /// An evaluation that stopped (a non-finite policy output, an env error mid-episode).
    #[error("evaluating {what}: {reason}")]
    Evaluation { what: String, reason: String },
    /// A run's selected checkpoint was trained with another config than its folder's.
    #[error(
        "{file}: its config (method {method}, family {family}, seed {seed}) is not the run folder's config.toml \
         (method {run_method}, family {run_family}, seed {run_seed})"
    )]
    NotTheRunsCheckpoint {
        file: String,
        method: Method,
        family: String,
        seed: u64,
        run_method: Method,
        run_family: String,
        run_seed: u64,
    },
    #[error("{dir}: no checkpoints/ckpt-*.ckpt")]
    NoCheckpoints { dir: String },
    /// A part that has nothing to work on (no policies, no episodes, too few sounds).
    #[error("{0}")]
    NothingToCollect(&'static str),
    /// `source`, while doing `context` (a run, a bank and split).
    #[error("{context}: {source}")]
    In {
        context: String,
        #[source]
        source: Box<CollectError>,
    },
}

impl CollectError {
    fn io(path: &Path, e: impl std::fmt::Display) -> CollectError {
        CollectError::Io { file: path.display().to_string(), reason: e.to_string() }
    }

    fn within(context: String) -> impl FnOnce(CollectError) -> CollectError {
        move |e| CollectError::In { context, source: Box::new(e) }
    }
}

type Result<T, E = CollectError> = std::result::Result<T, E>;

/// The parts `collect` can write, one results file each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Part {
    /// Table I / II: every run's selected checkpoint and the built-in agents, per bank and
    /// heard / unheard.
    Evaluations,
    /// Fig. 3: test-unheard SPL of every retained checkpoint of every seed's main runs.
    Curves,
    /// Fig. 4 and 5 trajectories.
    Trajectories,
    /// Cross-sound path divergence (and its overlay figure's trajectories).
    Consistency,
}

/// What to collect and how much.
#[derive(Clone)]
pub struct CollectOptions {
    pub models_index: PathBuf,
    pub out_dir: PathBuf,
    pub parts: Vec<Part>,
    pub episodes: u32,
    pub runs: Vec<PathBuf>,
    /// Direction Follower folders (`sasavan-train df train --out`): Table I's DF rows.
    pub df_runs: Vec<PathBuf>,
    /// Exported ONNX policies whose run folders are gone: rows read from the model card each
    /// carries ([`load_model_run`]), evaluated by tract on the same test cells as the runs.
    pub model_runs: Vec<PathBuf>,
    /// Checkpoints are selected among updates ≤ this; runs short of it are pending.
    pub budget_updates: Option<u64>,
    /// Compare the runs trained to convergence instead of at one budget: a run counts once it
    /// has ended ([`at_convergence`]) and its checkpoint is selected among all its validated
    /// updates; runs still training are pending. Excludes `budget_updates`.
    pub to_convergence: bool,
    pub curve_episodes: u32,
    /// At most this many checkpoints per run, evenly spaced (the first and the last included).
    pub curve_points: u32,
    pub consistency_tasks: u32,
    pub consistency_sounds: u32,
    pub seed: u64,
    pub parallel: usize,
    /// Where the progress lines, notes and warnings go.
    pub log: Arc<dyn Log>,
}

/// Where a policy's weights come from.
#[derive(Clone, Debug)]
enum Source {
    /// An exported ONNX file, run by tract as in the viewer.
    Onnx(PathBuf),
    /// A training checkpoint, run by the burn network.
    Checkpoint(PathBuf),
}

/// A policy the figures run: a run's selected checkpoint or a shipped model.
#[derive(Clone, Debug)]
struct Agent {
    /// The run name or the index id.
    id: String,
    method: Method,
    family: Family,
    config: TrainConfig,
    source: Source,
}

impl Agent {
    /// The policy, AV-Nav's or AV-WaN's as its file says ([`eval::load_policy`]).
    fn policy(&self) -> Result<LoadedPolicy> {
        match &self.source {
            Source::Onnx(path) => Ok(eval::load_policy(path)?.0),
            Source::Checkpoint(path) => {
                let ckpt = Checkpoint::load(path)?;
                burn_policy(&ckpt, path)
            }
        }
    }
}

/// The burn network of `ckpt`, AV-Nav's or AV-WaN's as its config's backbone says.
fn burn_policy(ckpt: &Checkpoint, path: &Path) -> Result<LoadedPolicy> {
    let cfg = &ckpt.header.config;
    let file = path.display().to_string();
    Ok(match cfg.model.backbone {
        Backbone::AvNav => {
            let net = apply_parameters(build_model(cfg, &Device::flex())?, &ckpt.parameters, &file)?;
            LoadedPolicy::Primitive(Box::new(BurnPolicy::new(&net)))
        }
        Backbone::AvWan => {
            let net = apply_parameters(build_av_wan(cfg, &Device::flex())?, &ckpt.parameters, &file)?;
            LoadedPolicy::Waypoint(Box::new(BurnWaypointPolicy::new(&net)))
        }
    })
}

/// The models of `models/index.json` with their cards: the doc's listing and, when no run is
/// given, the figures' policies. No index file: none.
fn load_models(index_path: &Path, log: &dyn Log) -> Result<Vec<(Agent, ShippedModel)>> {
    let file = index_path.display().to_string();
    let text = match std::fs::read_to_string(index_path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            log.line(&format!("note: no {file}: no shipped models to list"));
            return Ok(Vec::new());
        }
        Err(e) => return Err(CollectError::io(index_path, e)),
    };
    let index = ModelIndex::from_json(&text, &file)?;
    let base = index_path.parent().unwrap_or(Path::new("."));
    let mut models = Vec::new();
    for (k, entry) in index.models.iter().enumerate() {
        // The Direction Follower ships for the viewer (its DoA network, `df export`); its figures
        // come from `eval --df` (docs/direction-follower.md), not from a policy card.
        if entry.method == "direction_follower" {
            log.line(&format!(
                "note: {file}: models[{k}] ({}) is the Direction Follower: not a policy, left out",
                entry.id
            ));
            continue;
        }
        let card_file = base.join(&entry.card);
        let card_name = card_file.display().to_string();
        let card_text = std::fs::read_to_string(&card_file).map_err(|e| CollectError::Io {
            file: format!("{file}: models[{k}].card: {card_name}"),
            reason: e.to_string(),
        })?;
        let card = ModelCard::from_json(&card_text, &card_name)?;
        let config: TrainConfig = serde_json::from_value(card.config.clone())
            .map_err(|e| CollectError::CardConfig { card: card_name.clone(), reason: e.to_string() })?;
        let (method, family) = (method_named(&entry.method, &file, k)?, family_named(&entry.family, &file, k)?);
        let agent =
            Agent { id: entry.id.clone(), method, family, config, source: Source::Onnx(base.join(&entry.onnx)) };
        let listing = ShippedModel {
            id: entry.id.clone(),
            family,
            method,
            seed: card.seed,
            updates: card.updates,
            env_steps: card.env_steps,
        };
        models.push((agent, listing));
    }
    Ok(models)
}

/// The method `models[k].method` of the index `file` names.
fn method_named(name: &str, file: &str, k: usize) -> Result<Method> {
    Method::from_name(name).ok_or_else(|| CollectError::Name {
        what: format!("{file}: models[{k}].method"),
        reason: format!("unknown method \"{name}\" (expected one of: {})", Method::ALL.map(Method::name).join(", ")),
    })
}

/// The family `models[k].family` of the index `file` names.
fn family_named(name: &str, file: &str, k: usize) -> Result<Family> {
    name.parse().map_err(|e: sasavan_sim::scene_gen::ParseNameError| CollectError::Name {
        what: format!("{file}: models[{k}].family"),
        reason: e.to_string(),
    })
}

/// A training run folder, read: its config, its metrics and where it stands against the budget.
struct Run {
    dir: PathBuf,
    name: String,
    config: TrainConfig,
    method: Method,
    /// The family of its config's `data.family`.
    family: Family,
    records: Vec<UpdateRecord>,
    /// The run at the budget (or where it ended, to convergence); `None` while it has not got
    /// there.
    at_budget: Option<TrainingPoint>,
}

fn training_point(r: &UpdateRecord) -> TrainingPoint {
    TrainingPoint { update: r.update, env_steps: r.env_steps, wall_clock_s: r.wall_clock_s }
}

/// Reads a run folder (`config.toml`, `metrics.jsonl`); errors name the file and field.
fn load_run(dir: &Path, budget: Option<u64>, to_convergence: bool) -> Result<Run> {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| CollectError::io(dir, "not a run folder"))?;
    let config = TrainConfig::from_file(&dir.join("config.toml")).map_err(|e| CollectError::In {
        context: format!("run {name}: the run folder's config.toml names its method, family and seed"),
        source: Box::new(e.into()),
    })?;
    let records = read_run_metrics(dir)?;
    let at_budget = if to_convergence { at_convergence(&config, &records) } else { at_budget(&records, budget) };
    let family = config.data.family.parse().map_err(|e: sasavan_sim::scene_gen::ParseNameError| {
        CollectError::Name { what: format!("run {name}: config.toml: data.family"), reason: e.to_string() }
    })?;
    Ok(Run { dir: dir.to_path_buf(), name, method: publish::method_of(&config), family, config, records, at_budget })
}

/// The run at update `budget` (the last record when there is no budget); `None` before the
/// run logged it.
fn at_budget(records: &[UpdateRecord], budget: Option<u64>) -> Option<TrainingPoint> {
    match budget {
        None => records.last().map(training_point),
        Some(b) => records.iter().find(|r| r.update == b).map(training_point),
    }
}

/// Where the run ended, once it has trained to convergence: its last update is the config's
/// `num_updates`, or its validation plateaued there (`train::plateaued`, the rule the trainer
/// stops by); `None` while it is still training (or was stopped by hand before either).
fn at_convergence(config: &TrainConfig, records: &[UpdateRecord]) -> Option<TrainingPoint> {
    let last = records.last()?;
    let ended = last.update >= config.run.num_updates
        || crate::train::plateaued(&config.run, best_validated_update(records), last.update);
    ended.then(|| training_point(last))
}

/// The update of the best validation in `records`, by the trainer's own rule
/// (`publish::better_validation`: SPL, SoftSPL breaking ties), first one on ties.
fn best_validated_update(records: &[UpdateRecord]) -> Option<u64> {
    let mut best: Option<(u64, f32, f32)> = None;
    for r in records {
        let Some(v) = &r.val else { continue };
        if publish::better_validation(v, best.map(|(_, spl, softspl)| (spl, softspl))) {
            best = Some((r.update, v.spl, v.softspl));
        }
    }
    best.map(|(update, _, _)| update)
}

/// A run's selected checkpoint, loaded, with the digest that keys its cached evaluation.
struct Chosen {
    selection: publish::Selection,
    checkpoint: Checkpoint,
    digest: String,
}

fn file_digest(path: &Path) -> Result<(Vec<u8>, String)> {
    let bytes = std::fs::read(path).map_err(|e| CollectError::io(path, e))?;
    let mut h = Fnv1a::default();
    h.bytes(&bytes);
    Ok((bytes, format!("{:016x}", h.finish())))
}

fn choose(run: &Run, budget: Option<u64>) -> Result<Chosen> {
    let selection = publish::select_checkpoint(&run.dir, &run.records, budget)?;
    let (bytes, digest) = file_digest(&selection.file)?;
    let file = selection.file.display().to_string();
    let checkpoint = Checkpoint::from_bytes(&bytes, &file)?;
    let cfg = &checkpoint.header.config;
    // The checkpoint's own config is what trained; config.toml only labels the run.
    if publish::method_of(cfg) != run.method
        || cfg.data.family != run.config.data.family
        || cfg.run.seed != run.config.run.seed
    {
        return Err(CollectError::NotTheRunsCheckpoint {
            file,
            method: publish::method_of(cfg),
            family: cfg.data.family.clone(),
            seed: cfg.run.seed,
            run_method: run.method,
            run_family: run.config.data.family.clone(),
            run_seed: run.config.run.seed,
        });
    }
    Ok(Chosen { selection, checkpoint, digest })
}

fn relative(path: &Path, base: &Path) -> String {
    path.strip_prefix(base).unwrap_or(path).to_string_lossy().replace('\\', "/")
}

/// One cached value and what determines it.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct MemoEntry<K, V> {
    key: K,
    value: V,
}

#[derive(Debug, Serialize, Deserialize)]
struct MemoFile<K, V> {
    format: u32,
    entries: Vec<MemoEntry<K, V>>,
}

/// A cache file of slow evaluations (`<out>/cache/<name>.json`): values keyed by everything that
/// determines them, reused when the key is unchanged. Saved after every new value, so an
/// interrupted collect keeps what it finished; entries not asked for again are dropped on
/// [`Memo::save`]. An unreadable file is a warning naming the file and field, and is
/// re-evaluated: it is a cache, not a result.
struct Memo<K, V> {
    dir: PathBuf,
    name: String,
    old: Vec<MemoEntry<K, V>>,
    kept: Vec<MemoEntry<K, V>>,
}

impl<K, V> Memo<K, V>
where
    K: Serialize + DeserializeOwned + PartialEq + Clone,
    V: Serialize + DeserializeOwned + Clone,
{
    fn open(out_dir: &Path, name: &str, log: &dyn Log) -> Memo<K, V> {
        let dir = out_dir.join(CACHE_DIR);
        let path = dir.join(name);
        let old = match std::fs::read_to_string(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => {
                log.line(&format!("warning: {}: {e}; evaluating again", path.display()));
                Vec::new()
            }
            Ok(text) => {
                let de = &mut serde_json::Deserializer::from_str(&text);
                match serde_path_to_error::deserialize::<_, MemoFile<K, V>>(de) {
                    Ok(f) if f.format == FORMAT => f.entries,
                    Ok(f) => {
                        log.line(&format!(
                            "note: {}: cache format {} (not {FORMAT}); evaluating again",
                            path.display(),
                            f.format
                        ));
                        Vec::new()
                    }
                    Err(e) => {
                        log.line(&format!(
                            "warning: {}: field `{}`: {}; evaluating again",
                            path.display(),
                            e.path(),
                            e.inner()
                        ));
                        Vec::new()
                    }
                }
            }
        };
        Memo { dir, name: name.to_string(), old, kept: Vec::new() }
    }

    fn get(&mut self, key: &K) -> Option<V> {
        let value = self.old.iter().find(|e| &e.key == key)?.value.clone();
        if self.kept.iter().all(|e| &e.key != key) {
            self.kept.push(MemoEntry { key: key.clone(), value: value.clone() });
        }
        Some(value)
    }

    fn put(&mut self, key: K, value: V) -> Result<()> {
        self.kept.retain(|e| e.key != key);
        self.kept.push(MemoEntry { key, value });
        self.save()
    }

    fn save(&self) -> Result<()> {
        let file = MemoFile { format: FORMAT, entries: self.kept.clone() };
        sasavan_results::write(&self.dir, &self.name, &file, Layout::Pretty)?;
        Ok(())
    }
}

/// What determines a run's evaluation: its cache key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct RunKey {
    /// The checkpoint file, relative to the run folder, and its FNV-1a digest.
    checkpoint: String,
    checkpoint_fnv1a: String,
    budget_updates: Option<u64>,
    episodes: u32,
    seed: u64,
    deterministic: bool,
    resound_seed: u64,
}

/// What determines a model-card row's test results: the ONNX file's digest, episodes and seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct ModelRunKey {
    onnx_fnv1a: String,
    episodes: u32,
    seed: u64,
    resound_seed: u64,
}

/// An exported policy whose run folder is gone, read: the model card inside it says which
/// config, seed and update trained it and what validation selected it.
struct ModelRun {
    file: PathBuf,
    card: ModelCard,
    config: TrainConfig,
    method: Method,
    family: Family,
    digest: String,
}

/// A model card's metric group `group` (e.g. `val_unheard`) as episode metrics; a missing one is
/// an error naming the card's field.
fn card_metrics(card: &ModelCard, group: &str, file: &str) -> Result<EpisodeMetrics> {
    let Some(m) = card.metrics.get(group) else {
        return Err(CollectError::Io {
            file: file.to_string(),
            reason: format!("model card: metrics.{group}: missing (the validation that selected the model)"),
        });
    };
    let get = |name: &str| -> Result<f32> {
        m.get(name).map(|v| *v as f32).ok_or_else(|| CollectError::Io {
            file: file.to_string(),
            reason: format!("model card: metrics.{group}.{name}: missing"),
        })
    };
    Ok(EpisodeMetrics {
        success: get("success")?,
        spl: get("spl")?,
        softspl: get("softspl")?,
        sna: get("sna")?,
        distance_to_goal: get("distance_to_goal")?,
        normalized_distance_to_goal: get("normalized_distance_to_goal")?,
        na: get("na")?,
    })
}

/// Reads `--model-run FILE.onnx`: the card in its metadata (an error naming the file when it has
/// none, or one that is not a training config).
fn load_model_run(path: &Path) -> Result<ModelRun> {
    let (bytes, digest) = file_digest(path)?;
    let file = path.display().to_string();
    let proto = sasavan_policy::decode_model(&bytes, &file)?;
    let card = eval::card_in(&proto, &file).ok_or_else(|| {
        CollectError::io(
            path,
            "no model card in its metadata (sasavan.model_card): a --model-run row needs the card to say what \
             trained it",
        )
    })??;
    let config: TrainConfig = serde_json::from_value(card.config.clone())
        .map_err(|e| CollectError::CardConfig { card: file.clone(), reason: e.to_string() })?;
    let family = crate::av_wan::family(&config)
        .map_err(CollectError::from)
        .map_err(CollectError::within(format!("{file}: model card: config")))?;
    Ok(ModelRun { file: path.to_path_buf(), method: publish::method_of(&config), family, config, card, digest })
}

/// The Table I / II rows of the `--model-run` files, evaluated by tract on their test cells
/// (cached like the runs'). With a budget, a model past it is an error: its row would mix budgets.
fn model_run_rows(models: &[ModelRun], options: &CollectOptions) -> Result<Vec<RunResults>> {
    let log = options.log.as_ref();
    let mut plan = Vec::new();
    let mut cell_count = 0;
    for m in models {
        let file = m.file.display().to_string();
        if let Some(budget) = options.budget_updates {
            if m.card.updates > budget {
                return Err(CollectError::Io {
                    file,
                    reason: format!(
                        "model card: updates {} is past --budget-updates {budget}: not comparable at that budget",
                        m.card.updates
                    ),
                });
            }
        }
        let key = ModelRunKey {
            onnx_fnv1a: m.digest.clone(),
            episodes: options.episodes,
            seed: options.seed,
            resound_seed: RESOUND_SEED,
        };
        let name = m.config.run.name.clone();
        let mut memo: Memo<ModelRunKey, RunResults> =
            Memo::open(&options.out_dir, &format!("model-run-{name}-seed{}.json", m.card.seed), log);
        let cached = memo.get(&key);
        if cached.is_none() {
            cell_count += test_cells(&m.config)?.len();
        }
        plan.push((m, file, name, key, memo, cached));
    }
    let mut progress =
        Progress::new(options.log.clone(), "model-card rows", cell_count as u64 * u64::from(options.episodes));
    let mut out = Vec::new();
    for (m, file, name, key, mut memo, cached) in plan {
        if let Some(r) = cached {
            log.line(&format!("{name} (model card of {file}): from the cache"));
            memo.save()?;
            out.push(r);
            continue;
        }
        let selected_val = card_metrics(&m.card, &m.config.data.val_split, &file)?;
        log.line(&format!(
            "{name}: its run folder is gone; evaluating {file} (update {}, validation SPL {:.3}) from its model card",
            m.card.updates, selected_val.spl
        ));
        let (mut policy, _) = eval::load_policy(&m.file)?;
        let cfg = &m.config;
        let results = evaluate_test_cells(&name, cfg, options, &mut progress, |data, indices, eval| {
            policy.evaluate(data, cfg, indices, eval).map_err(|e| e.to_string())
        })?;
        let point =
            TrainingPoint { update: m.card.updates, env_steps: m.card.env_steps, wall_clock_s: m.card.wall_clock_s };
        let r = RunResults {
            run: name,
            family: m.family,
            method: m.method,
            seed: m.card.seed,
            trained_sounds: format!("{:?}", cfg.data.sounds).to_lowercase(),
            held_out_families: cfg.data.held_out_families.clone(),
            git_commit: m.card.git_commit.clone(),
            checkpoint: file.replace('\\', "/"),
            selected: point,
            selected_val,
            validation_episodes: cfg.run.validation_episodes,
            at_budget: point,
            results,
            model_card: Some(file.replace('\\', "/")),
        };
        memo.put(key, r.clone())?;
        out.push(r);
    }
    Ok(out)
}

/// What determines a family's built-in agent results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct BaselineKey {
    family: String,
    episodes: u32,
    seed: u64,
}

/// What determines one learning-curve point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct CurveKey {
    checkpoint: String,
    checkpoint_fnv1a: String,
    episodes: u32,
    seed: u64,
}

/// Progress over a part's evaluations, printed as a line per finished piece (the per-episode bar
/// of `eval::evaluate` shows only on a terminal): a bar, the time so far and an estimate of the
/// time left from the episodes done so far (episodes differ in length, so it is rough).
struct Progress {
    log: Arc<dyn Log>,
    label: &'static str,
    total_episodes: u64,
    done_episodes: u64,
    started: Instant,
}

impl Progress {
    fn new(log: Arc<dyn Log>, label: &'static str, total_episodes: u64) -> Progress {
        Progress { log, label, total_episodes, done_episodes: 0, started: Instant::now() }
    }

    fn advance(&mut self, episodes: u64, what: &str) {
        self.done_episodes += episodes;
        let elapsed = self.started.elapsed().as_secs_f64();
        let fraction = self.done_episodes as f64 / self.total_episodes.max(1) as f64;
        let width = 24;
        let filled = ((fraction * width as f64).round() as usize).min(width);
        let left = if self.done_episodes > 0 { elapsed / fraction - elapsed } else { f64::NAN };
        self.log.line(&format!(
            "{} [{}{}] {}/{} episodes, {} elapsed, ~{} left — {what}",
            self.label,
            "=".repeat(filled),
            " ".repeat(width - filled),
            self.done_episodes,
            self.total_episodes,
            duration(elapsed),
            duration(left)
        ));
    }
}

/// `1 h 05 min`, `4 min 10 s`, `12 s`.
fn duration(s: f64) -> String {
    if !s.is_finite() {
        return "?".into();
    }
    let s = s.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

fn eval_options(seed: u64, parallel: usize, keep_trajectories: bool) -> EvalOptions {
    EvalOptions { deterministic: false, seed, parallel, keep_trajectories, progress_bar: true }
}

fn to_eval_bank(bank: Bank) -> EvalBank {
    match bank {
        Bank::Embedded => EvalBank::Embedded,
        Bank::Real => EvalBank::Real,
    }
}

fn sound_choice(hearing: Hearing) -> SoundChoice {
    match hearing {
        Hearing::Heard => SoundChoice::Heard,
        Hearing::Unheard => SoundChoice::Unheard,
        Hearing::UnheardFamily => SoundChoice::UnheardFamily,
    }
}

/// The committed test split of `config`'s family with `hearing` sounds, from `bank` if given.
fn test_data(config: &TrainConfig, hearing: Hearing, bank: Option<Bank>, log: &dyn Log) -> Result<Dataset> {
    let (data, problems) = data::load_eval_data(
        &config.data,
        hearing.test_dataset(),
        &EvalSounds { choice: sound_choice(hearing), bank: bank.map(to_eval_bank) },
        None,
        None,
        config.env.audio.acoustics.sample_rate_hz,
        RESOUND_SEED,
    )?;
    for p in problems {
        log.line(&format!("skipped: {p}"));
    }
    Ok(data)
}

fn first(n: u32, data: &Dataset) -> Vec<u32> {
    (0..n.min(data.episodes.len() as u32)).collect()
}

/// Runs every selected part and writes its file; returns the files written.
pub fn collect(options: &CollectOptions) -> Result<Vec<PathBuf>> {
    let log = options.log.as_ref();
    let models = load_models(&options.models_index, log)?;
    let runs: Vec<Run> = options
        .runs
        .iter()
        .map(|d| load_run(d, options.budget_updates, options.to_convergence))
        .collect::<Result<_>>()?;
    let model_runs: Vec<ModelRun> = options.model_runs.iter().map(|p| load_model_run(p)).collect::<Result<_>>()?;
    let mut written = Vec::new();
    for part in &options.parts {
        let started = Instant::now();
        let path = match part {
            Part::Evaluations => {
                let shipped = models.iter().map(|(_, s)| s.clone()).collect();
                let e = evaluations(&runs, &model_runs, shipped, options)?;
                sasavan_results::write(&options.out_dir, EVALUATIONS_FILE, &e, Layout::Pretty)?
            }
            Part::Curves => {
                if runs.is_empty() {
                    log.line(&format!(
                        "curves: no --run folders given; {} left as it is",
                        options.out_dir.join(LEARNING_CURVES_FILE).display()
                    ));
                    continue;
                }
                let c = learning_curves(&runs, options)?;
                sasavan_results::write(&options.out_dir, LEARNING_CURVES_FILE, &c, Layout::Pretty)?
            }
            Part::Trajectories => {
                let Some(agents) = figure_agents(&runs, &model_runs, &models, options.budget_updates)? else {
                    log.line(&format!("trajectories: {NO_FIGURE_PAIR}; {TRAJECTORIES_FILE} left as it is"));
                    continue;
                };
                let t = trajectories(&agents, options)?;
                sasavan_results::write(&options.out_dir, TRAJECTORIES_FILE, &t, Layout::Compact)?
            }
            Part::Consistency => {
                let Some(agents) = figure_agents(&runs, &model_runs, &models, options.budget_updates)? else {
                    log.line(&format!("consistency: {NO_FIGURE_PAIR}; {CONSISTENCY_FILE} left as it is"));
                    continue;
                };
                let (c, examples) = consistency(&agents, options)?;
                // The overlay figure's runs go with the other trajectories.
                let mut t = sasavan_results::read_optional::<Trajectories>(&options.out_dir, TRAJECTORIES_FILE)?
                    .unwrap_or(Trajectories {
                        format: FORMAT,
                        same_task_four_sounds: None,
                        one_per_test_scene: Vec::new(),
                        consistency_examples: Vec::new(),
                    });
                t.consistency_examples = examples;
                sasavan_results::write(&options.out_dir, TRAJECTORIES_FILE, &t, Layout::Compact)?;
                sasavan_results::write(&options.out_dir, CONSISTENCY_FILE, &c, Layout::Pretty)?
            }
        };
        log.line(&format!("{part:?}: wrote {} in {}", path.display(), duration(started.elapsed().as_secs_f64())));
        written.push(path);
    }
    Ok(written)
}

/// The test cells of a run with `config` in `bank`: heard and unheard, and the held-out-family
/// set when the run holds families out and `bank` has sounds of them.
fn hearings_of(config: &TrainConfig, bank: Bank) -> Result<Vec<Hearing>> {
    let mut out = Hearing::ALL.to_vec();
    if !config.data.held_out_families.is_empty() {
        let library = data::sound_library_for(&config.data)?;
        let in_bank = library
            .held_out_family_ids()
            .into_iter()
            .any(|i| library.entry(i).is_some_and(|e| to_eval_bank(bank).holds(&e.name)));
        if in_bank {
            out.push(Hearing::UnheardFamily);
        }
    }
    Ok(out)
}

/// The test cells of `cfg`: bank × heard / unheard, and the held-out families where it has them.
fn test_cells(cfg: &TrainConfig) -> Result<Vec<(Bank, Hearing)>> {
    let mut cells = Vec::new();
    for bank in Bank::ALL {
        cells.extend(hearings_of(cfg, bank)?.into_iter().map(|h| (bank, h)));
    }
    Ok(cells)
}

/// Runs `evaluate` on the first `options.episodes` episodes of each of `cfg`'s test cells
/// ([`test_cells`]), one progress line a cell: what a training run and a Direction Follower both
/// go through.
fn evaluate_test_cells(
    name: &str,
    cfg: &TrainConfig,
    options: &CollectOptions,
    progress: &mut Progress,
    mut evaluate: impl FnMut(&Dataset, &[u32], &EvalOptions) -> std::result::Result<EvalReport, String>,
) -> Result<Vec<SplitResult>> {
    let mut results = Vec::new();
    for (bank, hearing) in test_cells(cfg)? {
        let started = Instant::now();
        let data = test_data(cfg, hearing, Some(bank), options.log.as_ref()).map_err(CollectError::within(format!(
            "{name}: {} bank, {}",
            bank.name(),
            hearing.test_dataset()
        )))?;
        let indices = first(options.episodes, &data);
        let report =
            evaluate(&data, &indices, &eval_options(options.seed, options.parallel, false)).map_err(|reason| {
                CollectError::Evaluation {
                    what: format!("{name} on {} ({} bank)", hearing.test_dataset(), bank.name()),
                    reason,
                }
            })?;
        progress.advance(
            u64::from(options.episodes),
            &format!(
                "{name} {} {} bank: SR {:.3} SPL {:.3} SNA {:.3} ({})",
                hearing.test_dataset(),
                bank.name(),
                report.mean.success,
                report.mean.spl,
                report.mean.sna,
                duration(started.elapsed().as_secs_f64())
            ),
        );
        results.push(SplitResult { bank, hearing, episodes: report.episodes, mean: report.mean });
    }
    Ok(results)
}

/// Evaluates one checkpoint on its test cells (bank × heard / unheard, and the held-out
/// families when the run has them).
fn evaluate_cells(
    name: &str,
    ckpt: &Checkpoint,
    file: &Path,
    options: &CollectOptions,
    progress: &mut Progress,
) -> Result<Vec<SplitResult>> {
    let cfg = &ckpt.header.config;
    let mut policy = burn_policy(ckpt, file)?;
    evaluate_test_cells(name, cfg, options, progress, |data, indices, eval| {
        policy.evaluate(data, cfg, indices, eval).map_err(|e| e.to_string())
    })
}

fn evaluations(
    runs: &[Run],
    model_runs: &[ModelRun],
    shipped: Vec<ShippedModel>,
    options: &CollectOptions,
) -> Result<Evaluations> {
    let log = options.log.as_ref();
    let budget = options.budget_updates;
    let mut pending = Vec::new();
    // Select every run's checkpoint and look up its cache first, so the progress can say how
    // much is left.
    let mut plan = Vec::new();
    for run in runs {
        let Some(at_budget) = run.at_budget else {
            let updates = run.records.last().map_or(0, |r| r.update);
            if options.to_convergence {
                log.line(&format!(
                    "{}: at update {updates}, still training (not converged): pending, not evaluated",
                    run.name
                ));
            } else {
                log.line(&format!(
                    "{}: at update {updates} of the budget {}: pending, not evaluated",
                    run.name,
                    budget.map_or("—".into(), |b| b.to_string())
                ));
            }
            pending.push(PendingRun {
                run: run.name.clone(),
                family: run.family,
                method: run.method,
                seed: run.config.run.seed,
                updates,
            });
            continue;
        };
        let chosen = choose(run, budget)?;
        let key = RunKey {
            checkpoint: relative(&chosen.selection.file, &run.dir),
            checkpoint_fnv1a: chosen.digest.clone(),
            budget_updates: budget,
            episodes: options.episodes,
            seed: options.seed,
            deterministic: false,
            resound_seed: RESOUND_SEED,
        };
        let mut memo: Memo<RunKey, RunResults> = Memo::open(&options.out_dir, &format!("run-{}.json", run.name), log);
        let cached = memo.get(&key);
        plan.push((run, at_budget, chosen, key, memo, cached));
    }
    let to_do = plan.iter().filter(|p| p.5.is_none()).count();
    // Runs that hold families out have one more cell per bank that holds some of them.
    let mut cell_count = 0usize;
    for p in plan.iter().filter(|p| p.5.is_none()) {
        for bank in Bank::ALL {
            cell_count += hearings_of(&p.0.config, bank)?.len();
        }
    }

    log.line(&format!(
        "evaluations: {} runs ({} cached, {to_do} to evaluate: {cell_count} cells × {} episodes), {} pending, {} \
         from model cards",
        plan.len(),
        plan.len() - to_do,
        options.episodes,
        pending.len(),
        model_runs.len()
    ));
    let mut progress =
        Progress::new(options.log.clone(), "evaluations", cell_count as u64 * u64::from(options.episodes));
    let mut out = Vec::new();
    for (run, at_budget, chosen, key, mut memo, cached) in plan {
        let result = match cached {
            Some(r) => {
                log.line(&format!("{}: update {} from the cache", run.name, r.selected.update));
                memo.save()?;
                r
            }
            None => {
                let ckpt = &chosen.checkpoint;
                log.line(&format!(
                    "{}: update {} (validation SPL {:.3}, SoftSPL {:.3}), {}",
                    run.name,
                    chosen.selection.update,
                    chosen.selection.val.spl,
                    chosen.selection.val.softspl,
                    key.checkpoint
                ));
                let results = evaluate_cells(&run.name, ckpt, &chosen.selection.file, options, &mut progress)?;
                let p = &ckpt.header.progress;
                let r = RunResults {
                    run: run.name.clone(),
                    family: run.family,
                    method: run.method,
                    seed: run.config.run.seed,
                    trained_sounds: format!("{:?}", run.config.data.sounds).to_lowercase(),
                    held_out_families: run.config.data.held_out_families.clone(),
                    git_commit: ckpt.header.git_commit.clone(),
                    checkpoint: key.checkpoint.clone(),
                    selected: TrainingPoint { update: p.updates, env_steps: p.env_steps, wall_clock_s: p.wall_clock_s },
                    selected_val: chosen.selection.val,
                    validation_episodes: ckpt.header.config.run.validation_episodes,
                    at_budget,
                    results,
                    model_card: None,
                };
                memo.put(key, r.clone())?;
                r
            }
        };
        out.push(result);
    }
    out.extend(model_run_rows(model_runs, options)?);
    let baselines = baselines(runs, options)?;
    Ok(Evaluations {
        format: FORMAT,
        settings: CollectSettings {
            episodes: options.episodes,
            seed: options.seed,
            deterministic: false,
            budget_updates: budget,
            to_convergence: options.to_convergence,
        },
        runs: out,
        pending,
        shipped,
        baselines,
        direction_followers: direction_followers(options)?,
    })
}

/// What determines a Direction Follower's test results: its card and DoA checkpoint (digests).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct DfKey {
    card_fnv1a: String,
    checkpoint_fnv1a: String,
    episodes: u32,
    seed: u64,
    resound_seed: u64,
}

/// Every `--df` folder on its family's test cells (bank × heard / unheard, and the held-out
/// families when its DoA network held them out), as `sasavan-train eval --df` runs it.
fn direction_followers(options: &CollectOptions) -> Result<Vec<DirectionFollowerResults>> {
    let log = options.log.as_ref();
    let mut out = Vec::new();
    for dir in &options.df_runs {
        let name = dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned());
        let model = crate::df::load(dir)
            .map_err(CollectError::from)
            .map_err(CollectError::within(format!("--df {}", dir.display())))?;
        let card_path = if dir.is_dir() { dir.join(crate::df::CARD_FILE) } else { dir.clone() };
        let folder = card_path.parent().unwrap_or(Path::new("."));
        let key = DfKey {
            card_fnv1a: file_digest(&card_path)?.1,
            checkpoint_fnv1a: file_digest(&folder.join(&model.card.doa_checkpoint))?.1,
            episodes: options.episodes,
            seed: options.seed,
            resound_seed: RESOUND_SEED,
        };
        let family = family_named(&model.config.data.family, &card_path.display().to_string(), 0)?;
        let mut memo: Memo<DfKey, Vec<SplitResult>> = Memo::open(&options.out_dir, &format!("df-{name}.json"), log);
        let results = match memo.get(&key) {
            Some(r) => {
                log.line(&format!("{name}: from the cache"));
                memo.save()?;
                r
            }
            None => {
                let cells = test_cells(&model.config)?.len() as u64;
                let mut progress =
                    Progress::new(options.log.clone(), "direction followers", cells * u64::from(options.episodes));
                let results =
                    evaluate_test_cells(&name, &model.config, options, &mut progress, |data, indices, eval| {
                        crate::df::evaluate_model(&model, data, indices, eval)
                    })?;
                memo.put(key, results.clone())?;
                results
            }
        };
        out.push(DirectionFollowerResults {
            run: name,
            family,
            seed: model.card.seed,
            stop_threshold: model.card.stop_threshold,
            trained_sounds: format!("{:?}", model.config.data.sounds).to_lowercase(),
            held_out_families: model.config.data.held_out_families.clone(),
            results,
        });
    }
    Ok(out)
}

/// The built-in agents on every family's test splits (they need no run of that family: they act
/// on privileged information only, not on what they hear).
fn baselines(runs: &[Run], options: &CollectOptions) -> Result<Vec<BaselineResults>> {
    let log = options.log.as_ref();
    let Some(base) = runs.first() else {
        log.line("baselines: no --run given, so no config to run them with");
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for family in Family::ALL {
        let key = BaselineKey { family: family.name().to_string(), episodes: options.episodes, seed: options.seed };
        let mut memo: Memo<BaselineKey, Vec<BaselineResults>> =
            Memo::open(&options.out_dir, &format!("baselines-{}.json", family.name()), log);
        if let Some(b) = memo.get(&key) {
            log.line(&format!("baselines {}: from the cache", family.name()));
            memo.save()?;
            out.extend(b);
            continue;
        }
        let mut config = base.config.clone();
        config.data.family = family.name().to_string();
        // Hearing would be wasted work.
        let mut env = config.env.clone();
        env.audio.enabled = false;
        let mut results = Vec::new();
        let mut progress = Progress::new(
            options.log.clone(),
            "baselines",
            (Hearing::ALL.len() * BUILTIN_AGENTS.len()) as u64 * u64::from(options.episodes),
        );
        for hearing in Hearing::ALL {
            let data = test_data(&config, hearing, Some(Bank::Embedded), log)?;
            let indices = first(options.episodes, &data);
            for agent in BUILTIN_AGENTS {
                let mean = eval::evaluate_builtin(agent, &data, &env, &indices, options.seed).map_err(|reason| {
                    CollectError::Evaluation {
                        what: format!("{agent} on {} {}", family.name(), hearing.name()),
                        reason,
                    }
                })?;
                progress.advance(
                    u64::from(options.episodes),
                    &format!(
                        "[{agent}] {} {}: SR {:.3} SPL {:.3}",
                        family.name(),
                        hearing.name(),
                        mean.success,
                        mean.spl
                    ),
                );
                results.push(BaselineResults {
                    agent: agent.to_string(),
                    family,
                    hearing,
                    episodes: indices.len() as u32,
                    mean,
                });
            }
        }
        memo.put(key, results.clone())?;
        out.extend(results);
    }
    Ok(out)
}

/// The runs of `method` in `family` that reached the budget, lowest seed first.
fn seeds_of(runs: &[Run], family: Family, method: Method) -> Vec<&Run> {
    let mut seeds: Vec<&Run> =
        runs.iter().filter(|r| r.at_budget.is_some() && r.method == method && r.family == family).collect();
    seeds.sort_by_key(|r| r.config.run.seed);
    seeds
}

/// Curves of every seed of the two main methods (lowest seed first), so the figure can show
/// their mean and each seed; the ablations have none (Fig. 3 compares the main two).
fn learning_curves(runs: &[Run], options: &CollectOptions) -> Result<LearningCurves> {
    let mut chosen = Vec::new();
    for family in Family::ALL {
        for method in [AV_NAV, SA2_AV_NAV] {
            chosen.extend(seeds_of(runs, family, method));
        }
    }
    let mut plan = Vec::new();
    for run in &chosen {
        let ckpt_dir = run.dir.join("checkpoints");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&ckpt_dir)
            .map_err(|e| CollectError::io(&ckpt_dir, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|x| x == "ckpt")
                    && p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("ckpt-"))
            })
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(CollectError::NoCheckpoints { dir: run.dir.display().to_string() });
        }
        plan.push((run, evenly_spaced(files, options.curve_points as usize)));
    }
    let total: usize = plan.iter().map(|(_, f)| f.len()).sum();
    let mut progress = Progress::new(options.log.clone(), "curves", total as u64 * u64::from(options.curve_episodes));
    let mut out = Vec::new();
    for (run, files) in plan {
        let mut memo: Memo<CurveKey, CurvePoint> =
            Memo::open(&options.out_dir, &format!("curve-{}.json", run.name), options.log.as_ref());
        let mut data: Option<Dataset> = None;
        let mut test_unheard = Vec::new();
        for file in &files {
            let (bytes, digest) = file_digest(file)?;
            let key = CurveKey {
                checkpoint: relative(file, &run.dir),
                checkpoint_fnv1a: digest,
                episodes: options.curve_episodes,
                seed: options.seed,
            };
            if let Some(p) = memo.get(&key) {
                progress
                    .advance(u64::from(options.curve_episodes), &format!("{} update {}: cached", run.name, p.update));
                test_unheard.push(p);
                continue;
            }
            let ckpt = Checkpoint::from_bytes(&bytes, &file.display().to_string())?;
            let cfg = &ckpt.header.config;
            if data.is_none() {
                data = Some(test_data(cfg, Hearing::Unheard, None, options.log.as_ref())?);
            }
            let Some(dataset) = data.as_ref() else { continue };
            let mut policy = burn_policy(&ckpt, file)?;
            let indices = first(options.curve_episodes, dataset);
            let report = policy
                .evaluate(dataset, cfg, &indices, &eval_options(options.seed, options.parallel, false))
                .map_err(|e| CollectError::Evaluation { what: file.display().to_string(), reason: e.to_string() })?;
            let point = CurvePoint {
                update: ckpt.header.progress.updates,
                env_steps: ckpt.header.progress.env_steps,
                episodes: report.episodes,
                success: report.mean.success,
                spl: report.mean.spl,
            };
            progress.advance(
                u64::from(options.curve_episodes),
                &format!("{} update {} on test_unheard: SPL {:.3}", run.name, point.update, point.spl),
            );
            memo.put(key, point.clone())?;
            test_unheard.push(point);
        }
        memo.save()?;
        let validation = run
            .records
            .iter()
            .filter_map(|r| {
                r.val.as_ref().map(|v| CurvePoint {
                    update: r.update,
                    env_steps: r.env_steps,
                    episodes: run.config.run.validation_episodes,
                    success: v.success,
                    spl: v.spl,
                })
            })
            .collect();
        out.push(RunCurve {
            run: run.name.clone(),
            method: run.method,
            family: run.family,
            seed: run.config.run.seed,
            test_unheard,
            validation,
            budget: options.budget_updates.and(run.at_budget),
        });
    }
    Ok(LearningCurves {
        format: FORMAT,
        episodes_per_checkpoint: options.curve_episodes,
        seed: options.seed,
        runs: out,
    })
}

/// At most `count` of `items`, evenly spaced, the first and the last always included.
fn evenly_spaced<T: Clone>(items: Vec<T>, count: usize) -> Vec<T> {
    let n = items.len();
    if count == 0 || n <= count {
        return items;
    }
    if count == 1 {
        return items[n - 1..].to_vec();
    }
    (0..count).map(|k| items[k * (n - 1) / (count - 1)].clone()).collect()
}

/// Why the figures were not drawn.
const NO_FIGURE_PAIR: &str = "no AV-Nav and SA²+AV-Nav pair of one family (a run that reached the budget or ended, \
a --model-run file, or a model in --models when neither is given)";

/// The figures' two policies: with runs (ended ones, and the `--model-run` files, which count as
/// runs of their card's seed), the lowest-seed AV-Nav and SA²+AV-Nav of the first family that has
/// both (a run's selected checkpoint, as in Table I); with neither given, the first AV-Nav and
/// SA²+AV-Nav models of one family in `models/index.json`. `None`: no pair.
fn figure_agents(
    runs: &[Run],
    model_runs: &[ModelRun],
    models: &[(Agent, ShippedModel)],
    budget: Option<u64>,
) -> Result<Option<Vec<Agent>>> {
    /// A policy the figures may draw: an ended run or a `--model-run` file.
    enum Pick<'a> {
        Run(&'a Run),
        Model(&'a ModelRun),
    }
    let candidates: Vec<(Family, Method, u64, Pick)> = runs
        .iter()
        .filter(|r| r.at_budget.is_some())
        .map(|r| (r.family, r.method, r.config.run.seed, Pick::Run(r)))
        .chain(model_runs.iter().map(|m| (m.family, m.method, m.card.seed, Pick::Model(m))))
        .collect();
    let agent = |pick: &Pick| -> Result<Agent> {
        Ok(match pick {
            Pick::Run(run) => Agent {
                id: run.name.clone(),
                method: run.method,
                family: run.family,
                config: run.config.clone(),
                source: Source::Checkpoint(publish::select_checkpoint(&run.dir, &run.records, budget)?.file),
            },
            Pick::Model(m) => Agent {
                id: m.config.run.name.clone(),
                method: m.method,
                family: m.family,
                config: m.config.clone(),
                source: Source::Onnx(m.file.clone()),
            },
        })
    };
    let lowest = |family: Family, method: Method| {
        candidates.iter().filter(|c| c.0 == family && c.1 == method).min_by_key(|c| c.2)
    };
    // Runs given but none ended yet: no figures (not the shipped models in their place).
    if !runs.is_empty() || !model_runs.is_empty() {
        let pair = candidates.iter().find_map(|c| Some([lowest(c.0, AV_NAV)?, lowest(c.0, SA2_AV_NAV)?]));
        return match pair {
            Some(pair) => Ok(Some(pair.iter().map(|c| agent(&c.3)).collect::<Result<_>>()?)),
            None => Ok(None),
        };
    }
    let agents: Vec<&Agent> = models.iter().map(|(a, _)| a).collect();
    let Some(av) = agents.iter().find(|m| m.method == AV_NAV) else { return Ok(None) };
    let Some(sa2) = agents.iter().find(|m| m.method == SA2_AV_NAV && m.family == av.family) else { return Ok(None) };
    Ok(Some(vec![(*av).clone(), (*sa2).clone()]))
}

/// `count` of the test split's unheard categories of `data`'s library, evenly spaced in
/// library order (so both banks are represented when the library holds both).
fn spread_unheard_sounds(data: &Dataset, count: u32) -> Vec<String> {
    let ids = data.library.in_split(SoundSplit::Test);
    let n = ids.len();
    if n == 0 || count == 0 {
        return Vec::new();
    }
    let count = (count as usize).min(n);
    (0..count).filter_map(|k| data.library.entry(ids[k * n / count]).map(|e| e.name.clone())).collect()
}

/// The path an evaluated episode walked, start to end.
fn walked(e: &EvalEpisode) -> Vec<[f32; 2]> {
    compact_path(e.steps.iter().map(|s| s.position).chain(std::iter::once(e.final_position)))
}

/// Runs the shortest-path agent on `episode` for the figure's green line.
fn task_geometry(
    data: &Dataset,
    episode: &Episode,
    dataset: &str,
    family: Family,
    env: &EnvConfig,
) -> Result<TaskGeometry> {
    let mut env_config = env.clone();
    env_config.audio.enabled = false;
    let episodes = vec![episode.clone()];
    let mut sim =
        AudioGoalEnv::with_library(data.scenes.clone(), data.library.clone(), &episodes, env_config, &data.source)?;
    let record = run_episode(&mut sim, &mut ShortestPathAgent, 0);
    let path = compact_path(record.steps.iter().map(|s| s.position).chain(std::iter::once(record.final_position)));
    Ok(TaskGeometry {
        family,
        scene_id: episode.scene_id.clone(),
        episode_id: episode.episode_id.clone(),
        dataset: dataset.to_string(),
        start: path.first().copied().unwrap_or([episode.start_position[0], episode.start_position[2]]),
        goal: episode.goals.first().map_or([0.0; 2], |g| [g.position[0], g.position[2]]),
        shortest_path: path,
    })
}

/// `tasks` with every sound replaced by `sound` (variant 0, so the recording does not vary).
fn with_sound(data: &Dataset, tasks: &[Episode], sound: &str) -> Dataset {
    let mut d = data.clone();
    d.episodes = tasks
        .iter()
        .map(|t| {
            let mut e = t.clone();
            e.info.sound = Some(sound.to_string());
            e.info.sound_variant = Some(0);
            e
        })
        .collect();
    d
}

/// Evaluates `model` on every episode of `data` with action seed `seed`, keeping trajectories.
fn walk(model: &Agent, policy: &mut LoadedPolicy, data: &Dataset, seed: u64, parallel: usize) -> Result<Vec<PathRun>> {
    let indices: Vec<u32> = (0..data.episodes.len() as u32).collect();
    let report = policy
        .evaluate(data, &model.config, &indices, &eval_options(seed, parallel, true))
        .map_err(|e| CollectError::Evaluation { what: model.id.clone(), reason: e.to_string() })?;
    Ok(report
        .records
        .iter()
        .map(|e| PathRun {
            method: model.method,
            model_id: model.id.clone(),
            sound: e.sound.clone().unwrap_or_default(),
            seed,
            success: e.metrics.success > 0.5,
            spl: e.metrics.spl,
            path: walked(e),
        })
        .collect())
}

/// The episode of `data` with the longest geodesic distance among the first `among`: a task
/// long enough to show a path. Chosen on geometry only, never on how an agent did.
fn long_task(data: &Dataset, among: usize) -> Result<Episode> {
    data.episodes
        .iter()
        .take(among)
        .fold(None::<&Episode>, |best, e| match best {
            Some(b) if b.info.geodesic_distance >= e.info.geodesic_distance => Some(b),
            _ => Some(e),
        })
        .cloned()
        .ok_or(CollectError::NothingToCollect("the test split has no episodes"))
}

/// The first episode of every scene, in scene order.
fn first_per_scene(data: &Dataset) -> Vec<Episode> {
    data.scenes.iter().filter_map(|s| data.episodes.iter().find(|e| e.scene_id == s.name()).cloned()).collect()
}

fn trajectories(chosen: &[Agent], options: &CollectOptions) -> Result<Trajectories> {
    let base = chosen.first().ok_or(CollectError::NothingToCollect("no policies for the figures"))?;
    let data = test_data(&base.config, Hearing::Unheard, None, options.log.as_ref())?;
    let family = base.family;
    let task = long_task(&data, 20)?;
    let sounds = spread_unheard_sounds(&data, 4);
    let geometry = task_geometry(&data, &task, "test_unheard", family, &base.config.env)?;
    let mut four = TaskRuns { task: geometry, runs: Vec::new() };
    let mut per_scene: Vec<TaskRuns> = Vec::new();
    let scene_tasks = first_per_scene(&data);
    for t in &scene_tasks {
        per_scene.push(TaskRuns {
            task: task_geometry(&data, t, "test_unheard", family, &base.config.env)?,
            runs: Vec::new(),
        });
    }
    for model in chosen {
        let mut policy = model.policy()?;
        options.log.line(&format!("{}: one task × {} sounds, one task per test scene", model.id, sounds.len()));
        for sound in &sounds {
            four.runs.extend(walk(
                model,
                &mut policy,
                &with_sound(&data, std::slice::from_ref(&task), sound),
                options.seed,
                1,
            )?);
        }
        let mut d = data.clone();
        d.episodes = scene_tasks.clone();
        for (k, run) in walk(model, &mut policy, &d, options.seed, options.parallel)?.into_iter().enumerate() {
            per_scene[k].runs.push(run);
        }
    }
    // The consistency part owns the overlay examples; keep the ones already collected.
    let keep = sasavan_results::read_optional::<Trajectories>(&options.out_dir, TRAJECTORIES_FILE).ok().flatten();
    Ok(Trajectories {
        format: FORMAT,
        same_task_four_sounds: Some(four),
        one_per_test_scene: per_scene,
        consistency_examples: keep.map(|t| t.consistency_examples).unwrap_or_default(),
    })
}

/// How many consistency tasks keep their trajectories for the overlay figure.
const CONSISTENCY_EXAMPLES: usize = 3;

fn consistency(chosen: &[Agent], options: &CollectOptions) -> Result<(Consistency, Vec<TaskRuns>)> {
    let base = chosen.first().ok_or(CollectError::NothingToCollect("no policies for the figures"))?;
    let data = test_data(&base.config, Hearing::Unheard, None, options.log.as_ref())?;
    // Tasks round-robin over the test scenes, so no one scene dominates.
    let mut by_scene: Vec<Vec<&Episode>> =
        data.scenes.iter().map(|s| data.episodes.iter().filter(|e| e.scene_id == s.name()).collect()).collect();
    let mut tasks: Vec<Episode> = Vec::new();
    let mut round = 0;
    while tasks.len() < options.consistency_tasks as usize && by_scene.iter().any(|v| v.len() > round) {
        for v in &mut by_scene {
            if let Some(e) = v.get(round) {
                if tasks.len() < options.consistency_tasks as usize {
                    tasks.push((*e).clone());
                }
            }
        }
        round += 1;
    }
    let sounds = spread_unheard_sounds(&data, options.consistency_sounds);
    if tasks.is_empty() || sounds.len() < 2 {
        return Err(CollectError::NothingToCollect("consistency needs at least one task and two unheard test sounds"));
    }
    let seeds: Vec<u64> = (0..sounds.len() as u64).map(|k| options.seed + k).collect();
    let mut examples: Vec<TaskRuns> = Vec::new();
    for t in tasks.iter().take(CONSISTENCY_EXAMPLES) {
        examples.push(TaskRuns {
            task: task_geometry(&data, t, "test_unheard", base.family, &base.config.env)?,
            runs: Vec::new(),
        });
    }
    let mut methods = Vec::new();
    for model in chosen {
        let mut policy = model.policy()?;
        options.log.line(&format!(
            "{}: {} tasks × {} sounds, and × {} action seeds with {}",
            model.id,
            tasks.len(),
            sounds.len(),
            seeds.len(),
            sounds[0]
        ));
        // runs[sound][task]; the first sound's run doubles as the first seed's.
        let mut by_sound: Vec<Vec<PathRun>> = Vec::new();
        for sound in &sounds {
            by_sound.push(walk(model, &mut policy, &with_sound(&data, &tasks, sound), options.seed, options.parallel)?);
        }
        let mut by_seed: Vec<Vec<PathRun>> = vec![by_sound[0].clone()];
        for &seed in &seeds[1..] {
            by_seed.push(walk(model, &mut policy, &with_sound(&data, &tasks, &sounds[0]), seed, options.parallel)?);
        }
        let divergence = |runs: &[Vec<PathRun>], task: usize| -> Option<f64> {
            let paths: Vec<Vec<[f32; 2]>> = runs.iter().map(|r| r[task].path.clone()).collect();
            let d = mean_pairwise_divergence(&paths);
            d.is_finite().then_some(d)
        };
        let across_sounds_m = (0..tasks.len()).map(|t| divergence(&by_sound, t)).collect();
        let across_seeds_m = (0..tasks.len()).map(|t| divergence(&by_seed, t)).collect();
        let all: Vec<&PathRun> = by_sound.iter().flatten().collect();
        let success = all.iter().filter(|r| r.success).count() as f32 / all.len().max(1) as f32;
        for (k, example) in examples.iter_mut().enumerate() {
            example.runs.extend(by_sound.iter().map(|r| r[k].clone()));
        }
        methods.push(MethodConsistency {
            method: model.method,
            model_id: model.id.clone(),
            across_sounds_m,
            across_seeds_m,
            success,
        });
    }
    let consistency = Consistency {
        format: FORMAT,
        family: base.family,
        tasks: tasks.iter().map(|t| [t.scene_id.clone(), t.episode_id.clone()]).collect(),
        sounds,
        seeds,
        methods,
    };
    Ok((consistency, examples))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logging::MemoryLog;
    use sasavan_sim::metrics::EpisodeMetrics;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sasavan-collect-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn record(update: u64) -> UpdateRecord {
        UpdateRecord {
            update,
            env_steps: update * 1200,
            episodes: 1,
            wall_clock_s: update as f64 * 8.0,
            steps_per_s: 1.0,
            train: EpisodeMetrics::default(),
            train_window: 1,
            losses: Default::default(),
            times: Default::default(),
            val: None,
            diagnostics: Default::default(),
        }
    }

    /// A `--model-run` row reads what trained it from the card inside the ONNX file; a file
    /// without a card, or a card without the validation that selected it, is an error naming the
    /// file and the field.
    #[test]
    fn a_model_run_row_comes_from_the_card_in_its_onnx_and_a_missing_card_or_field_is_named() {
        let dir = temp_dir("model-run");
        let mut config = TrainConfig::default();
        config.run.seed = 3;
        config.data.family = "house".into();
        let net = build_model(&config, &Device::flex()).unwrap();
        let mut card = ModelCard {
            model: "av_nav".into(),
            config: serde_json::to_value(&config).unwrap(),
            seed: 3,
            updates: 1_500,
            env_steps: 1_800_000,
            ..Default::default()
        };
        let val = card.metrics.entry(config.data.val_split.clone()).or_default();
        for (name, v) in [("success", 0.5), ("spl", 0.4), ("softspl", 0.45), ("sna", 0.2)] {
            val.insert(name.into(), v);
        }
        let with_card = dir.join("policy.onnx");
        let write = |path: &Path, card: Option<&ModelCard>| {
            std::fs::write(path, crate::onnx_export::export_policy_bytes(&net, config.model.num_classes, card)).unwrap()
        };
        write(&with_card, Some(&card));
        let m = load_model_run(&with_card).unwrap();
        assert_eq!((m.method, m.family, m.card.seed, m.card.updates), (AV_NAV, Family::House, 3, 1_500));
        // The card above lacks distance_to_goal: named with its group.
        let err = card_metrics(&m.card, &m.config.data.val_split, "policy.onnx").unwrap_err().to_string();
        assert!(err.contains("policy.onnx") && err.contains("metrics.val_unheard.distance_to_goal"), "{err}");
        for (name, v) in [("distance_to_goal", 0.3), ("normalized_distance_to_goal", 0.1), ("na", 40.0)] {
            card.metrics.get_mut(&config.data.val_split).unwrap().insert(name.into(), v);
        }
        let val = card_metrics(&card, &config.data.val_split, "policy.onnx").unwrap();
        assert_eq!((val.success, val.spl, val.na), (0.5, 0.4, 40.0));

        let without = dir.join("no_card.onnx");
        write(&without, None);
        let err = load_model_run(&without).err().expect("no card").to_string();
        assert!(err.contains("no_card.onnx") && err.contains("no model card"), "{err}");
    }

    #[test]
    fn a_run_counts_as_converged_once_validation_plateaued_or_its_last_update_is_done() {
        let mut config = TrainConfig::default();
        config.run.num_updates = 400;
        config.run.validation_interval = 50;
        config.run.early_stop_validations = 3;
        // Validation SPL rises to update 100, then stays lower: plateaued at 250 (150, 200, 250).
        let spl_at = |u: u64| if u <= 100 { u as f32 / 200.0 } else { 0.3 };
        let records = |last: u64| -> Vec<UpdateRecord> {
            (1..=last)
                .map(|u| {
                    let mut r = record(u);
                    if u % 50 == 0 {
                        r.val = Some(EpisodeMetrics { spl: spl_at(u), softspl: 0.5, ..Default::default() });
                    }
                    r
                })
                .collect()
        };
        assert_eq!(best_validated_update(&records(300)), Some(100));
        assert_eq!(at_convergence(&config, &records(249)), None, "two validations without a better one: training");
        assert_eq!(
            at_convergence(&config, &records(250)).map(|p| p.update),
            Some(250),
            "plateaued: the trainer stops here"
        );
        config.run.early_stop_validations = 0;
        assert_eq!(at_convergence(&config, &records(399)), None, "no early stop: training until num_updates");
        let end = at_convergence(&config, &records(400)).expect("its last update");
        assert_eq!((end.update, end.env_steps), (400, 480_000), "the cost is the whole run's");
    }

    /// The figures draw the lowest-seed pair, a `--model-run` file counting as a run of its card's
    /// seed; runs given but none ended draw nothing rather than the shipped models.
    #[test]
    fn the_figures_pair_is_the_lowest_seed_and_model_runs_count_as_runs() {
        let config = |seed: u64, method: Method| {
            let mut c = TrainConfig::default();
            c.run.seed = seed;
            c.run.name = format!("{method}_seed{seed}");
            c.sa2.classifier = method == SA2_AV_NAV;
            c.sa2.location_predictor = method == SA2_AV_NAV;
            c
        };
        let model_run = |seed: u64, method: Method| ModelRun {
            file: PathBuf::from(format!("models/{method}.onnx")),
            card: ModelCard { seed, ..Default::default() },
            config: config(seed, method),
            method,
            family: Family::Apartment,
            digest: String::new(),
        };
        let run = |seed: u64, method: Method, ended: bool| Run {
            dir: PathBuf::from(format!("runs/{method}_seed{seed}")),
            name: format!("{method}_seed{seed}"),
            config: config(seed, method),
            method,
            family: Family::Apartment,
            records: Vec::new(),
            at_budget: ended.then(|| training_point(&record(100))),
        };
        let shipped = Agent {
            id: "apartment/av_nav".into(),
            method: AV_NAV,
            family: Family::Apartment,
            config: config(0, AV_NAV),
            source: Source::Onnx("models/index-listed.onnx".into()),
        };
        let shipped_sa2 = Agent { method: SA2_AV_NAV, id: "apartment/sa2_av_nav".into(), ..shipped.clone() };
        let listing = |a: &Agent| ShippedModel {
            id: a.id.clone(),
            family: a.family,
            method: a.method,
            seed: 0,
            updates: 0,
            env_steps: 0,
        };
        let models = vec![(shipped.clone(), listing(&shipped)), (shipped_sa2.clone(), listing(&shipped_sa2))];
        let ids = |agents: Option<Vec<Agent>>| agents.map(|a| a.into_iter().map(|a| a.id).collect::<Vec<_>>());

        // Seed-0 model files beat seed-1 runs; each method's own lowest seed.
        let runs = vec![run(1, AV_NAV, true), run(1, SA2_AV_NAV, true)];
        let files = vec![model_run(0, AV_NAV), model_run(0, SA2_AV_NAV)];
        let pair = figure_agents(&runs, &files, &models, None).unwrap().unwrap();
        assert_eq!(
            pair.iter().map(|a| (a.id.as_str(), matches!(a.source, Source::Onnx(_)))).collect::<Vec<_>>(),
            [("av_nav_seed0", true), ("sa2_av_nav_seed0", true)]
        );
        // Runs given, none ended, no model files: no pair, not the shipped models.
        let training = vec![run(1, AV_NAV, false), run(1, SA2_AV_NAV, false)];
        assert_eq!(ids(figure_agents(&training, &[], &models, None).unwrap()), None);
        // Only one method has an ended candidate: no pair.
        assert_eq!(ids(figure_agents(&training, &files[..1], &models, None).unwrap()), None);
        // Neither runs nor model files: the shipped models.
        assert_eq!(
            ids(figure_agents(&[], &[], &models, None).unwrap()),
            Some(vec!["apartment/av_nav".to_string(), "apartment/sa2_av_nav".to_string()])
        );
    }

    #[test]
    fn a_run_folder_without_its_files_is_an_error_naming_them() {
        let dir = temp_dir("run");
        let err = format!("{:#}", load_run(&dir, Some(250), false).err().expect("no config.toml"));
        assert!(err.contains(&dir.join("config.toml").display().to_string()), "{err}");
        std::fs::write(dir.join("config.toml"), TrainConfig::default().to_toml()).unwrap();
        let err = format!("{:#}", load_run(&dir, Some(250), false).err().expect("no metrics.jsonl"));
        assert!(err.contains(&dir.join("metrics.jsonl").display().to_string()), "{err}");
        std::fs::write(dir.join("metrics.jsonl"), "{\"update\": \"one\"}\n").unwrap();
        let err = format!("{:#}", load_run(&dir, Some(250), false).err().expect("a malformed line"));
        assert!(err.contains("metrics.jsonl") && err.contains("line 1") && err.contains("update"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_budget_point_is_the_update_at_the_budget_and_none_before_it() {
        let records: Vec<UpdateRecord> = (1..=300).map(record).collect();
        let p = at_budget(&records, Some(250)).unwrap();
        assert_eq!((p.update, p.env_steps, p.wall_clock_s), (250, 300_000, 2000.0), "not the last update (300)");
        assert_eq!(at_budget(&records[..249], Some(250)), None, "a run at update 249 has not reached 250");
        assert_eq!(at_budget(&records, None).map(|p| p.update), Some(300), "no budget: the last update");
    }

    #[test]
    fn the_cache_returns_a_value_only_for_its_exact_key_and_survives_a_bad_file() {
        let dir = temp_dir("memo");
        let key = |episodes| CurveKey { checkpoint: "c".into(), checkpoint_fnv1a: "00".into(), episodes, seed: 0 };
        let log = MemoryLog::default();
        let mut memo: Memo<CurveKey, u32> = Memo::open(&dir, "m.json", &log);
        assert_eq!(memo.get(&key(10)), None);
        memo.put(key(10), 7).unwrap();
        let mut memo: Memo<CurveKey, u32> = Memo::open(&dir, "m.json", &log);
        assert_eq!(memo.get(&key(10)), Some(7));
        assert_eq!(memo.get(&key(11)), None, "other episodes, another evaluation");
        std::fs::write(dir.join(CACHE_DIR).join("m.json"), "{\"format\": 2, \"entries\": 5}").unwrap();
        let mut memo: Memo<CurveKey, u32> = Memo::open(&dir, "m.json", &log);
        assert_eq!(memo.get(&key(10)), None, "an unreadable cache is evaluated again, not an error");
        let lines = log.lines();
        assert!(lines.len() == 1 && lines[0].starts_with("warning: ") && lines[0].contains("m.json"), "{lines:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn evenly_spaced_keeps_the_first_and_the_last() {
        let v: Vec<u32> = (0..10).collect();
        assert_eq!(evenly_spaced(v.clone(), 4), vec![0, 3, 6, 9]);
        assert_eq!(evenly_spaced(v.clone(), 20), v);
        assert_eq!(evenly_spaced(v.clone(), 1), vec![9]);
        assert_eq!(evenly_spaced(v.clone(), 0), v);
    }
}

//! # sasavan-results
//!
//! The results files behind `docs/RESULTS.md`: what `sasavan results collect` (run by the
//! trainer's binary, which can evaluate policies) writes to `docs/results/*.json`, and what
//! `sasavan results render` (the CLI, which draws) reads back. The schema lives here, once, so
//! the writer and the reader cannot disagree; the doc is a pure function of these files.
//!
//! Four files, each with `"format": 2`:
//!
//! - [`EVALUATIONS_FILE`] ([`Evaluations`]): SR / SPL / SNA / SoftSPL / DTG of every training
//!   run's selected checkpoint (best validation-unheard SPL within the update budget) and of the
//!   built-in agents, per scene family, sound bank and heard / unheard split (the Table I and II
//!   analogues), with each run's env steps and wall-clock at the budget;
//! - [`LEARNING_CURVES_FILE`] ([`LearningCurves`]): test-unheard SPL of every retained checkpoint
//!   of the training runs, and the runs' validation curve (Fig. 3);
//! - [`TRAJECTORIES_FILE`] ([`Trajectories`]): the few trajectories the figures draw (Fig. 4, 5
//!   and the cross-sound overlays), with consecutive repeated positions dropped;
//! - [`CONSISTENCY_FILE`] ([`Consistency`]): cross-sound path divergence per task and method
//!   (`sasavan_sim::consistency`).
//!
//! Reading never panics: a missing file, malformed JSON or a wrong field is a [`ResultsError`]
//! naming the file and the field's path (`models[0].results[2].bank`).
//!
//! The charts the results doc and the trainer's `learning_curve.png` both draw live here too
//! ([`chart`], with the [`pixel_font`] for their labels), so there is one chart drawer.

pub mod analysis;
pub mod chart;
pub mod doc;
pub mod figures;
pub mod floorplan;
pub mod paper;
pub mod pixel_font;
pub mod style;

use sasavan_sim::metrics::EpisodeMetrics;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` every results file carries; bumped when a field changes meaning (2: the tables
/// come from training runs selected within a budget, no longer from the shipped models).
pub const FORMAT: u32 = 2;
pub const EVALUATIONS_FILE: &str = "evaluations.json";
pub const LEARNING_CURVES_FILE: &str = "learning_curves.json";
pub const TRAJECTORIES_FILE: &str = "trajectories.json";
pub const CONSISTENCY_FILE: &str = "consistency.json";

#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    #[error("reading {file}: {reason} (run `sasavan results collect` to write it)")]
    Read { file: String, reason: String },
    #[error("{file}: field `{field}`: {reason}")]
    Field { file: String, field: String, reason: String },
    #[error("writing {file}: {reason}")]
    Write { file: String, reason: String },
}

/// Why a figure or floor plan could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error(transparent)]
    Chart(#[from] chart::ChartError),
    #[error("{0}")]
    Canvas(String),
    #[error("{0}: out of memory or a zero-sized image")]
    Image(&'static str),
    #[error("encoding {name} as PNG: {reason}")]
    Encode { name: String, reason: String },
    #[error("task {episode_id} of {scene_id}: {reason}")]
    Scene { episode_id: String, scene_id: String, reason: String },
}

/// The scene family a run trained and was tested in (`apartment`, `house`): the simulator's own.
pub use sasavan_sim::scene_gen::Family;

/// A trained method: AV-Nav, and which of the SA² heads it adds (from the run's config). In the
/// files as its [`Method::name`]. Declared in the names' alphabetical order, so sorting by
/// method sorts as the names did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Method {
    /// No SA² head.
    #[serde(rename = "av_nav")]
    AvNav,
    /// The sound classifier head only (Table II's "w/o LP").
    #[serde(rename = "av_nav_classifier_only")]
    AvNavClassifierOnly,
    /// The location predictor head only (Table II's "w/o AC").
    #[serde(rename = "av_nav_location_only")]
    AvNavLocationOnly,
    /// AV-WaN (waypoints and maps), no SA² head.
    #[serde(rename = "av_wan")]
    AvWan,
    /// AV-WaN with the sound classifier head only.
    #[serde(rename = "av_wan_classifier_only")]
    AvWanClassifierOnly,
    /// AV-WaN with the location predictor head only.
    #[serde(rename = "av_wan_location_only")]
    AvWanLocationOnly,
    /// Both heads.
    #[serde(rename = "sa2_av_nav")]
    Sa2AvNav,
    /// AV-WaN with both heads.
    #[serde(rename = "sa2_av_wan")]
    Sa2AvWan,
}

impl Method {
    pub const ALL: [Method; 8] = [
        Method::AvNav,
        Method::AvNavClassifierOnly,
        Method::AvNavLocationOnly,
        Method::AvWan,
        Method::AvWanClassifierOnly,
        Method::AvWanLocationOnly,
        Method::Sa2AvNav,
        Method::Sa2AvWan,
    ];

    /// The name in the results files, run folders and model ids, e.g. `sa2_av_nav`.
    pub fn name(self) -> &'static str {
        match self {
            Method::AvNav => "av_nav",
            Method::AvNavClassifierOnly => "av_nav_classifier_only",
            Method::AvNavLocationOnly => "av_nav_location_only",
            Method::AvWan => "av_wan",
            Method::AvWanClassifierOnly => "av_wan_classifier_only",
            Method::AvWanLocationOnly => "av_wan_location_only",
            Method::Sa2AvNav => "sa2_av_nav",
            Method::Sa2AvWan => "sa2_av_wan",
        }
    }

    /// The method called `name` ([`Method::name`]), `None` for anything else.
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    /// A human-readable name, as the paper writes it.
    pub fn label(self) -> &'static str {
        match self {
            Method::AvNav => "AV-Nav",
            Method::Sa2AvNav => "SA²+AV-Nav",
            Method::AvNavLocationOnly => "AV-Nav w/o AC (location predictor only)",
            Method::AvNavClassifierOnly => "AV-Nav w/o LP (classifier only)",
            Method::AvWan => "AV-WaN",
            Method::Sa2AvWan => "SA²+AV-WaN",
            Method::AvWanLocationOnly => "AV-WaN w/o AC (location predictor only)",
            Method::AvWanClassifierOnly => "AV-WaN w/o LP (classifier only)",
        }
    }

    /// The short name a method goes by in the doc's verdicts ("SA² beats AV-Nav", "w/o AC beats
    /// AV-Nav"; the ablations as in the paper's Table II).
    pub fn short_label(self) -> &'static str {
        match self {
            Method::AvNav => "AV-Nav",
            Method::Sa2AvNav => "SA²",
            Method::AvNavLocationOnly => "w/o AC",
            Method::AvNavClassifierOnly => "w/o LP",
            Method::AvWan => "AV-WaN",
            Method::Sa2AvWan => "SA²+AV-WaN",
            Method::AvWanLocationOnly => "AV-WaN w/o AC",
            Method::AvWanClassifierOnly => "AV-WaN w/o LP",
        }
    }

    /// The name on a figure, in the pixel font's characters (no `²`).
    pub fn figure_label(self) -> &'static str {
        match self {
            Method::AvNav => "AV-NAV",
            Method::Sa2AvNav => "SA2+AV-NAV",
            Method::AvWan => "AV-WAN",
            Method::Sa2AvWan => "SA2+AV-WAN",
            other => other.name(),
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The sound bank an evaluation's episode sounds come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bank {
    /// The procedural bank built into the simulator (the committed episodes' own sounds).
    Embedded,
    /// The recorded pack (`sasavan sounds fetch`), `real/<name>`: sounds re-drawn per episode.
    Real,
}

impl Bank {
    pub const ALL: [Bank; 2] = [Bank::Embedded, Bank::Real];

    pub fn name(self) -> &'static str {
        match self {
            Bank::Embedded => "embedded",
            Bank::Real => "real",
        }
    }
}

/// Heard (training categories, SoundSpaces `test_multiple`) or unheard (held-out categories,
/// `test_multiple_unheard`) sounds; for runs that hold whole sound families out of training
/// (`data.held_out_families`), also the unheard tasks with sounds of those families.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hearing {
    Heard,
    Unheard,
    /// Sounds of families absent from training (`test_unheard_family`): a harder unheard test
    /// than held-out clusters of families the agent did hear. Only runs that hold families out
    /// have it, so it is not in [`Hearing::ALL`], the cells of every run.
    UnheardFamily,
}

impl Hearing {
    /// The cells every run and baseline is evaluated on.
    pub const ALL: [Hearing; 2] = [Hearing::Heard, Hearing::Unheard];

    pub fn name(self) -> &'static str {
        match self {
            Hearing::Heard => "heard",
            Hearing::Unheard => "unheard",
            Hearing::UnheardFamily => "unheard family",
        }
    }

    /// The committed test dataset with these sounds.
    pub fn test_dataset(self) -> &'static str {
        match self {
            Hearing::Heard => "test_heard",
            Hearing::Unheard => "test_unheard",
            Hearing::UnheardFamily => "test_unheard_family",
        }
    }
}

/// How `collect` ran, so the doc can say it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollectSettings {
    /// Episodes per (run, bank, split): the first N of the committed test dataset.
    pub episodes: u32,
    /// Seed of the sampled actions (each episode has its own stream of it).
    pub seed: u64,
    /// Greedy actions instead of sampling (the reference samples).
    pub deterministic: bool,
    /// Checkpoints were selected among updates ≤ this, so that every run is compared at the same
    /// training budget; `None`: among all validated updates.
    pub budget_updates: Option<u64>,
    /// Every run trained to convergence (until its validation stopped improving, or to its last
    /// update) and was evaluated only once it had; each checkpoint is selected among all of its
    /// validated updates, and each run's cost is what it took to get there.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub to_convergence: bool,
}

/// Metrics of one (bank, heard/unheard) evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SplitResult {
    pub bank: Bank,
    pub hearing: Hearing,
    pub episodes: u32,
    /// Means over the episodes (SR = `success`, SPL, SoftSPL, SNA, DTG = `distance_to_goal`).
    pub mean: EpisodeMetrics,
}

/// Where a training run stood at one update (from its `metrics.jsonl`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingPoint {
    pub update: u64,
    pub env_steps: u64,
    /// Wall-clock of training up to this update (summed over resumes).
    pub wall_clock_s: f64,
}

/// One training run's selected checkpoint and how it scored on the test splits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResults {
    /// The run folder's name, e.g. `sa2_av_nav_cpu_union_seed1`.
    pub run: String,
    pub family: Family,
    /// Which SA² heads it trains (from the run's config).
    pub method: Method,
    pub seed: u64,
    /// The banks it trained on (`data.sounds` of its config: `embedded`, `real` or `both`).
    pub trained_sounds: String,
    /// The sound families it never trained on (`data.held_out_families`); its results then
    /// have [`Hearing::UnheardFamily`] cells. Absent in files of runs without.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub held_out_families: Vec<String>,
    pub git_commit: Option<String>,
    /// The checkpoint file evaluated, relative to the run folder.
    pub checkpoint: String,
    /// The selected update: best validation-unheard SPL, SoftSPL breaking ties, among the
    /// validated updates ≤ the budget that kept a checkpoint.
    pub selected: TrainingPoint,
    /// The validation metrics that selected it, and from how many episodes.
    pub selected_val: EpisodeMetrics,
    pub validation_episodes: u32,
    /// The run at the budget (or at its last update when no budget was set): its training cost.
    /// For a row read from a model card ([`RunResults::model_card`]) the selected checkpoint's.
    pub at_budget: TrainingPoint,
    pub results: Vec<SplitResult>,
    /// The exported ONNX file this row was evaluated from, when its run folder is gone and the
    /// model card inside it says what trained it (`collect --model-run`). Such a row has no
    /// learning curve, and its cost is the selected checkpoint's, not where the run ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_card: Option<String>,
}

/// A run that was given to `collect` but has not reached the budget yet: not evaluated, so
/// that no row mixes budgets. The doc lists it as in training.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PendingRun {
    pub run: String,
    pub family: Family,
    pub method: Method,
    pub seed: u64,
    /// The last update in its `metrics.jsonl` (0 when none yet).
    pub updates: u64,
}

/// A model of `models/index.json` (what the viewer ships), for the doc to say which run and
/// update each one is; the tables evaluate the runs, not these files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShippedModel {
    /// The index id, e.g. `apartment/av_nav`.
    pub id: String,
    pub family: Family,
    pub method: Method,
    pub seed: u64,
    pub updates: u64,
    pub env_steps: u64,
}

/// A built-in agent (random, random with oracle stop, shortest path) on the same episodes. Its
/// actions ignore the sound, so one evaluation per family and heard/unheard split serves every
/// bank.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BaselineResults {
    pub agent: String,
    pub family: Family,
    pub hearing: Hearing,
    pub episodes: u32,
    pub mean: EpisodeMetrics,
}

/// The Direction Follower (Table I's "DF" row): a direction-of-arrival network trained
/// supervised on the spectrograms, its STOP threshold chosen on validation, and AV-WaN's planner
/// walking to an intermediate goal K m away (`sasavan-train df`). Not PPO-trained, so it has no
/// update or learning curve; it hears, so (unlike the built-in agents) each bank is its own cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DirectionFollowerResults {
    /// The DF folder's name, e.g. `df_apartment_v2`.
    pub run: String,
    pub family: Family,
    pub seed: u64,
    /// The on-goal probability above which it calls STOP (chosen on validation).
    pub stop_threshold: f32,
    /// The banks its DoA network trained on (`data.sounds`).
    pub trained_sounds: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub held_out_families: Vec<String>,
    pub results: Vec<SplitResult>,
}

/// `docs/results/evaluations.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluations {
    pub format: u32,
    pub settings: CollectSettings,
    /// The evaluated runs, in the order given to `collect`.
    pub runs: Vec<RunResults>,
    /// Runs given that had not reached the budget.
    pub pending: Vec<PendingRun>,
    pub shipped: Vec<ShippedModel>,
    pub baselines: Vec<BaselineResults>,
    /// The Direction Followers given (`collect --df`); absent in files written before them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub direction_followers: Vec<DirectionFollowerResults>,
}

/// One point of a learning curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    pub update: u64,
    pub env_steps: u64,
    pub episodes: u32,
    pub success: f32,
    pub spl: f32,
}

/// The curves of one training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunCurve {
    /// The run folder's name, e.g. `sa2_av_nav_cpu_union`.
    pub run: String,
    pub method: Method,
    pub family: Family,
    pub seed: u64,
    /// Test-unheard metrics of every retained checkpoint, by update.
    pub test_unheard: Vec<CurvePoint>,
    /// The validation curve the run logged in `metrics.jsonl` (what selected the checkpoint).
    pub validation: Vec<CurvePoint>,
    /// The run at the selection budget (the figure marks it); `None` without a budget or
    /// before the run reached it.
    pub budget: Option<TrainingPoint>,
}

/// `docs/results/learning_curves.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningCurves {
    pub format: u32,
    /// Test-unheard episodes per checkpoint (the first N of `test_unheard`).
    pub episodes_per_checkpoint: u32,
    pub seed: u64,
    pub runs: Vec<RunCurve>,
}

/// A task drawn on a floor plan: where it starts, where the sound is, the oracle's path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskGeometry {
    pub family: Family,
    pub scene_id: String,
    pub episode_id: String,
    /// The committed dataset it comes from, e.g. `test_unheard`.
    pub dataset: String,
    pub start: [f32; 2],
    pub goal: [f32; 2],
    /// The shortest-path agent's positions, start to goal.
    pub shortest_path: Vec<[f32; 2]>,
}

/// One agent walk on a task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathRun {
    pub method: Method,
    /// What walked it: the training run's name (or a `models/index.json` id).
    pub model_id: String,
    pub sound: String,
    /// Seed of the sampled actions.
    pub seed: u64,
    pub success: bool,
    pub spl: f32,
    /// Floor positions `[x, z]`, consecutive repeats (turns, bumps) dropped.
    pub path: Vec<[f32; 2]>,
}

/// A task with the runs drawn on it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskRuns {
    pub task: TaskGeometry,
    pub runs: Vec<PathRun>,
}

/// `docs/results/trajectories.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectories {
    pub format: u32,
    /// Fig. 4: one task, four sounds, each method.
    pub same_task_four_sounds: Option<TaskRuns>,
    /// Fig. 5: one task per test scene (its own sound), each method.
    pub one_per_test_scene: Vec<TaskRuns>,
    /// The first tasks of the consistency measurement with all their runs (overlay figure).
    pub consistency_examples: Vec<TaskRuns>,
}

/// Cross-sound divergence of one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodConsistency {
    pub method: Method,
    pub model_id: String,
    /// Per task: mean path divergence (m) over all pairs of its sound runs; `None` where a
    /// path was empty.
    pub across_sounds_m: Vec<Option<f64>>,
    /// Per task: the same measure over runs with one sound and different action seeds, i.e.
    /// how much the paths differ from sampling alone (the noise floor).
    pub across_seeds_m: Vec<Option<f64>>,
    /// SR over all the runs across sounds.
    pub success: f32,
}

/// `docs/results/consistency.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Consistency {
    pub format: u32,
    pub family: Family,
    /// The tasks (scene, episode id) of `test_unheard`, in order.
    pub tasks: Vec<[String; 2]>,
    /// The sound categories every task is run with.
    pub sounds: Vec<String>,
    /// Action seeds of the noise-floor runs (with `sounds[0]`).
    pub seeds: Vec<u64>,
    pub methods: Vec<MethodConsistency>,
}

/// Something with a `format` field to check after parsing.
pub trait Versioned {
    fn format(&self) -> u32;
}

macro_rules! versioned {
    ($($t:ty),*) => {$(impl Versioned for $t { fn format(&self) -> u32 { self.format } })*};
}
versioned!(Evaluations, LearningCurves, Trajectories, Consistency);

/// Parses a results file's text; `file` names it in errors, with the failing field's path.
pub fn parse<T: DeserializeOwned + Versioned>(text: &str, file: &str) -> Result<T, ResultsError> {
    // The format first: a file of another format fails on its first changed field otherwise,
    // which would hide the reason.
    #[derive(Deserialize)]
    struct FormatOnly {
        format: u32,
    }
    if let Ok(FormatOnly { format }) = serde_json::from_str::<FormatOnly>(text) {
        if format != FORMAT {
            return Err(ResultsError::Field {
                file: file.to_string(),
                field: "format".into(),
                reason: format!(
                    "format {format} is not supported (this build reads {FORMAT}; run `sasavan results collect` again)"
                ),
            });
        }
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(de).map_err(|e| {
        let field = e.path().to_string();
        ResultsError::Field {
            file: file.to_string(),
            field: if field == "." { "(top level)".into() } else { field },
            reason: e.into_inner().to_string(),
        }
    })?;
    if value.format() != FORMAT {
        return Err(ResultsError::Field {
            file: file.to_string(),
            field: "format".into(),
            reason: format!("format {} is not supported (this build reads {FORMAT})", value.format()),
        });
    }
    Ok(value)
}

/// Reads and parses `dir/name`.
pub fn read<T: DeserializeOwned + Versioned>(dir: &Path, name: &str) -> Result<T, ResultsError> {
    let path = dir.join(name);
    let file = path.display().to_string();
    let text =
        std::fs::read_to_string(&path).map_err(|e| ResultsError::Read { file: file.clone(), reason: e.to_string() })?;
    parse(&text, &file)
}

/// Like [`read`], but `Ok(None)` when the file does not exist (that part was not collected).
pub fn read_optional<T: DeserializeOwned + Versioned>(dir: &Path, name: &str) -> Result<Option<T>, ResultsError> {
    if !dir.join(name).exists() {
        return Ok(None);
    }
    read(dir, name).map(Some)
}

/// How a file is laid out: pretty for the small tables (readable diffs), compact for the
/// trajectory file (thousands of coordinates).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    Pretty,
    Compact,
}

/// Writes `value` to `dir/name` (temporary file + rename, creating `dir`). Returns the path.
pub fn write<T: Serialize>(dir: &Path, name: &str, value: &T, layout: Layout) -> Result<PathBuf, ResultsError> {
    let path = dir.join(name);
    let file = path.display().to_string();
    let err = |e: &dyn std::fmt::Display| ResultsError::Write { file: file.clone(), reason: e.to_string() };
    let mut bytes = match layout {
        Layout::Pretty => serde_json::to_vec_pretty(value),
        Layout::Compact => serde_json::to_vec(value),
    }
    .map_err(|e| err(&e))?;
    bytes.push(b'\n');
    std::fs::create_dir_all(dir).map_err(|e| err(&e))?;
    let tmp = path.with_extension("json.tmp-write");
    std::fs::write(&tmp, &bytes).map_err(|e| err(&e))?;
    std::fs::rename(&tmp, &path).map_err(|e| err(&e))?;
    Ok(path)
}

/// A trajectory as the results files store it: positions rounded to the centimetre, consecutive
/// repeats dropped (turning in place or bumping into a wall adds a step but no new point). The
/// path divergence of `sasavan_sim::consistency` does not change under either.
pub fn compact_path(points: impl IntoIterator<Item = [f32; 2]>) -> Vec<[f32; 2]> {
    let round = |v: f32| (v * 100.0).round() / 100.0;
    let mut out: Vec<[f32; 2]> = Vec::new();
    for p in points {
        let p = [round(p[0]), round(p[1])];
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    out
}

/// A metric over seeds: mean, sample standard deviation (n − 1 in the denominator, the unbiased
/// variance; 0 for one seed) and the range. With 2–3 seeds the sd is itself very uncertain,
/// which is why the doc prints the range next to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// `None` for no values.
    pub fn of(values: &[f64]) -> Option<Spread> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let sd =
            if n > 1 { (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() } else { 0.0 };
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(Spread { n, mean, sd, min, max })
    }
}

/// A 95 % stratified-bootstrap confidence interval of a mean over runs, as the rliable library
/// computes interval estimates for few-run deep RL results (Agarwal et al., 2021): each of
/// `resamples` draws picks, within every stratum (a task: here a sound bank), as many runs as it
/// has, with replacement; the statistic is the mean over strata of each stratum's mean; the
/// interval is the 2.5th and 97.5th percentile of the draws. Seeded, so a doc renders the same
/// every time. `None` when a stratum is empty or there are none.
pub fn stratified_bootstrap_ci(strata: &[Vec<f64>], resamples: u32, seed: u64) -> Option<(f64, f64)> {
    if strata.is_empty() || strata.iter().any(Vec::is_empty) || resamples == 0 {
        return None;
    }
    let mut rng = sasavan_sim::rng::Pcg32::new(seed, 0xb007);
    let mut draws: Vec<f64> = (0..resamples)
        .map(|_| {
            let per_stratum = strata.iter().map(|runs| {
                let n = runs.len() as u32;
                (0..n).map(|_| runs[rng.below(n) as usize]).sum::<f64>() / f64::from(n)
            });
            per_stratum.sum::<f64>() / strata.len() as f64
        })
        .collect();
    draws.sort_by(f64::total_cmp);
    let at = |q: f64| draws[((q * f64::from(resamples - 1)).round() as usize).min(draws.len() - 1)];
    Some((at(0.025), at(0.975)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_and_families_read_and_write_the_names_the_files_have() {
        let names = [
            "av_nav",
            "av_nav_classifier_only",
            "av_nav_location_only",
            "av_wan",
            "av_wan_classifier_only",
            "av_wan_location_only",
            "sa2_av_nav",
            "sa2_av_wan",
        ];
        for (m, name) in Method::ALL.into_iter().zip(names) {
            assert_eq!(m.name(), name);
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{name}\""));
            assert_eq!(serde_json::from_str::<Method>(&format!("\"{name}\"")).unwrap(), m);
            assert_eq!(Method::from_name(name), Some(m));
            assert_eq!(m.to_string(), name);
        }
        // Declared in the names' order, so sorting by method sorts as the strings did.
        let mut sorted = Method::ALL;
        sorted.sort();
        assert_eq!(sorted.map(Method::name), names);
        for (f, name) in [(Family::Apartment, "apartment"), (Family::House, "house")] {
            assert_eq!(serde_json::to_string(&f).unwrap(), format!("\"{name}\""));
            assert_eq!(serde_json::from_str::<Family>(&format!("\"{name}\"")).unwrap(), f);
        }
        assert!(serde_json::from_str::<Method>("\"av_wan_v2\"").is_err());
        assert!(serde_json::from_str::<Family>("\"Apartment\"").is_err());
    }

    #[test]
    fn the_stratified_bootstrap_interval_holds_the_mean_and_shrinks_to_a_point_for_equal_runs() {
        let strata = vec![vec![0.2, 0.4, 0.6], vec![0.5, 0.5, 0.8]];
        let (lo, hi) = stratified_bootstrap_ci(&strata, 2000, 7).unwrap();
        let mean = (0.4 + 0.6) / 2.0;
        assert!(lo < mean && mean < hi, "{lo} {mean} {hi}");
        // Bounded by the most extreme resample: every stratum's lowest (highest) run drawn.
        assert!(lo >= (0.2 + 0.5) / 2.0 - 1e-12 && hi <= (0.6 + 0.8) / 2.0 + 1e-12, "{lo} {hi}");
        assert_eq!(stratified_bootstrap_ci(&strata, 2000, 7), Some((lo, hi)), "seeded");
        assert_eq!(stratified_bootstrap_ci(&[vec![0.3, 0.3]], 100, 1), Some((0.3, 0.3)));
        assert_eq!(stratified_bootstrap_ci(&[vec![0.3], vec![]], 100, 1), None);
    }

    fn evaluations() -> Evaluations {
        let point = TrainingPoint { update: 250, env_steps: 300_000, wall_clock_s: 2.0 };
        Evaluations {
            format: FORMAT,
            settings: CollectSettings {
                episodes: 10,
                seed: 0,
                deterministic: false,
                budget_updates: Some(250),
                to_convergence: false,
            },
            runs: vec![RunResults {
                run: "av_nav_cpu_union".into(),
                family: Family::Apartment,
                method: Method::AvNav,
                seed: 0,
                trained_sounds: "both".into(),
                held_out_families: Vec::new(),
                git_commit: None,
                checkpoint: "checkpoints/ckpt-000250.ckpt".into(),
                selected: point,
                selected_val: EpisodeMetrics::default(),
                validation_episodes: 50,
                at_budget: point,
                results: vec![SplitResult {
                    bank: Bank::Embedded,
                    hearing: Hearing::Unheard,
                    episodes: 10,
                    mean: EpisodeMetrics::default(),
                }],
                model_card: None,
            }],
            pending: Vec::new(),
            shipped: Vec::new(),
            baselines: Vec::new(),
            direction_followers: Vec::new(),
        }
    }

    #[test]
    fn evaluations_round_trip_through_json() {
        let e = evaluations();
        let text = serde_json::to_string(&e).unwrap();
        assert_eq!(parse::<Evaluations>(&text, "e.json").unwrap(), e);
    }

    #[test]
    fn a_wrong_field_is_named_with_its_path_and_the_file() {
        let text = serde_json::to_string(&evaluations()).unwrap().replace("\"embedded\"", "\"vinyl\"");
        let err = parse::<Evaluations>(&text, "docs/results/evaluations.json").unwrap_err().to_string();
        assert!(err.contains("docs/results/evaluations.json"), "{err}");
        assert!(err.contains("runs[0].results[0].bank"), "{err}");
    }

    #[test]
    fn a_missing_field_and_a_missing_file_are_errors_not_panics() {
        let err = parse::<Evaluations>("{\"format\": 2, \"runs\": []}", "e.json").unwrap_err().to_string();
        assert!(err.contains("e.json") && err.contains("settings"), "{err}");
        let err = read::<Evaluations>(Path::new("/nonexistent-dir"), EVALUATIONS_FILE).unwrap_err().to_string();
        assert!(err.contains("/nonexistent-dir/evaluations.json"), "{err}");
        assert!(read_optional::<Evaluations>(Path::new("/nonexistent-dir"), EVALUATIONS_FILE).unwrap().is_none());
    }

    #[test]
    fn an_unknown_format_is_refused() {
        let mut e = evaluations();
        e.format = 99;
        let err = parse::<Evaluations>(&serde_json::to_string(&e).unwrap(), "e.json").unwrap_err().to_string();
        assert!(err.contains("format 99"), "{err}");
    }

    #[test]
    fn the_seed_spread_is_the_sample_sd_and_the_range() {
        assert_eq!(Spread::of(&[]), None);
        let one = Spread::of(&[0.25]).unwrap();
        assert_eq!((one.n, one.mean, one.sd, one.min, one.max), (1, 0.25, 0.0, 0.25, 0.25), "one seed: no spread");
        // 0.1, 0.2, 0.6: mean 0.3, squared deviations 0.04 + 0.01 + 0.09 = 0.14, / (3 − 1) = 0.07.
        let s = Spread::of(&[0.2, 0.6, 0.1]).unwrap();
        assert_eq!(s.n, 3);
        assert!((s.mean - 0.3).abs() < 1e-12, "{s:?}");
        assert!((s.sd - 0.07f64.sqrt()).abs() < 1e-12, "sample sd (n − 1): {s:?}");
        assert_eq!((s.min, s.max), (0.1, 0.6));
    }

    #[test]
    fn compact_paths_drop_repeats_and_round_to_centimetres() {
        let p = compact_path([[0.0, 0.0], [0.0, 0.0], [0.504, 1.0], [0.5, 1.0], [0.0, 0.0]]);
        assert_eq!(p, vec![[0.0, 0.0], [0.5, 1.0], [0.0, 0.0]]);
    }
}

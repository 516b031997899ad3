//! `sasavan-train results collect` (what `sasavan results collect` runs): evaluates the shipped
//! policies, the built-in agents and the training runs' checkpoints, and writes the results
//! files of `sasavan_results` to `docs/results/`, from which `sasavan results render` writes
//! `docs/RESULTS.md`. This is the slow half of the pipeline; rendering never evaluates.
//!
//! Everything is a function of the committed data, the models, the run folders and the seeds:
//! each model sees the same first N episodes of `test_heard` / `test_unheard`; the recorded
//! pack's sounds are re-drawn with one fixed seed for every model; each episode samples its
//! actions from its own stream (seed, episode index), so the cross-sound runs of a task share
//! their random numbers and differ only by what the agent hears.

use crate::checkpoint::{apply_parameters, Checkpoint};
use crate::data::{self, Dataset, EvalBank, EvalSounds, SoundChoice};
use crate::eval::{self, BatchPolicy, BurnPolicy, EvalEpisode, EvalOptions, OnnxPolicy};
use crate::publish::{self, ModelIndex};
use crate::train::{build_model, read_metrics};
use crate::TrainConfig;
use anyhow::{bail, Context, Result};
use burn::tensor::Device;
use sasavan_policy::{ModelCard, PolicyRunner};
use sasavan_results::{
    compact_path, Bank, BaselineResults, CollectSettings, Consistency, CurvePoint, Evaluations, Hearing, Layout,
    LearningCurves, MethodConsistency, ModelResults, PathRun, RunCurve, SplitResult, TaskGeometry, TaskRuns,
    Trajectories, CONSISTENCY_FILE, EVALUATIONS_FILE, FORMAT, LEARNING_CURVES_FILE, TRAJECTORIES_FILE,
};
use sasavan_sim::agents::{builtin_agent, run_episode, BUILTIN_AGENTS};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::consistency::mean_pairwise_divergence;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig};
use sasavan_sim::episode::Episode;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Seed of the re-drawn recorded-pack sounds: the one `sasavan-train eval` uses for a seed-0
/// run (`run.seed + 1`), fixed here so that every model, whatever its seed, hears the same.
const RESOUND_SEED: u64 = 1;

/// The parts `collect` can write, one results file each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Part {
    /// Table I / II: every model and built-in agent, per bank and heard / unheard.
    Evaluations,
    /// Fig. 3: test-unheard SPL of every retained checkpoint of the `--run` folders.
    Curves,
    /// Fig. 4 and 5 trajectories.
    Trajectories,
    /// Cross-sound path divergence (and its overlay figure's trajectories).
    Consistency,
}

/// What to collect and how much.
#[derive(Clone, Debug)]
pub struct CollectOptions {
    pub models_index: PathBuf,
    pub out_dir: PathBuf,
    pub parts: Vec<Part>,
    pub episodes: u32,
    pub runs: Vec<PathBuf>,
    pub curve_episodes: u32,
    /// At most this many checkpoints per run, evenly spaced (the first and the last included).
    pub curve_points: u32,
    pub consistency_tasks: u32,
    pub consistency_sounds: u32,
    pub seed: u64,
    pub parallel: usize,
}

/// A shipped model, loaded.
struct Model {
    id: String,
    method: String,
    family: String,
    card: ModelCard,
    config: TrainConfig,
    runner_file: PathBuf,
}

impl Model {
    fn policy(&self) -> Result<OnnxPolicy> {
        let file = self.runner_file.display().to_string();
        let bytes = std::fs::read(&self.runner_file).with_context(|| format!("reading {file}"))?;
        Ok(OnnxPolicy { runner: PolicyRunner::from_bytes(&bytes, &file)? })
    }
}

fn load_models(index_path: &Path) -> Result<Vec<Model>> {
    let file = index_path.display().to_string();
    let text = std::fs::read_to_string(index_path).with_context(|| format!("reading {file}"))?;
    let index: ModelIndex = serde_json::from_str(&text).with_context(|| format!("{file}: not a models index"))?;
    let base = index_path.parent().unwrap_or(Path::new("."));
    let mut models = Vec::new();
    for (k, entry) in index.models.iter().enumerate() {
        let card_file = base.join(&entry.card);
        let card_name = card_file.display().to_string();
        let card_text =
            std::fs::read_to_string(&card_file).with_context(|| format!("{file}: models[{k}].card: {card_name}"))?;
        let card = ModelCard::from_json(&card_text, &card_name)?;
        let config: TrainConfig = serde_json::from_value(card.config.clone())
            .with_context(|| format!("{card_name}: config: not a training config"))?;
        models.push(Model {
            id: entry.id.clone(),
            method: entry.method.clone(),
            family: entry.family.clone(),
            card,
            config,
            runner_file: base.join(&entry.onnx),
        });
    }
    Ok(models)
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
    }
}

/// The committed test split of `config`'s family with `hearing` sounds, from `bank` if given.
fn test_data(config: &TrainConfig, hearing: Hearing, bank: Option<Bank>) -> Result<Dataset> {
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
        eprintln!("skipped: {p}");
    }
    Ok(data)
}

fn first(n: u32, data: &Dataset) -> Vec<u32> {
    (0..n.min(data.episodes.len() as u32)).collect()
}

/// Runs every selected part and writes its file; returns the files written.
pub fn collect(options: &CollectOptions) -> Result<Vec<PathBuf>> {
    let models = load_models(&options.models_index)?;
    let mut written = Vec::new();
    for part in &options.parts {
        let started = Instant::now();
        let path = match part {
            Part::Evaluations => {
                let e = evaluations(&models, options)?;
                sasavan_results::write(&options.out_dir, EVALUATIONS_FILE, &e, Layout::Pretty)?
            }
            Part::Curves => {
                if options.runs.is_empty() {
                    eprintln!(
                        "curves: no --run folders given (the model cards do not name their runs); {} left as it is",
                        options.out_dir.join(LEARNING_CURVES_FILE).display()
                    );
                    continue;
                }
                let c = learning_curves(options)?;
                sasavan_results::write(&options.out_dir, LEARNING_CURVES_FILE, &c, Layout::Pretty)?
            }
            Part::Trajectories => {
                let t = trajectories(&models, options)?;
                sasavan_results::write(&options.out_dir, TRAJECTORIES_FILE, &t, Layout::Compact)?
            }
            Part::Consistency => {
                let (c, examples) = consistency(&models, options)?;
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
        eprintln!("{part:?}: wrote {} in {:.0} s", path.display(), started.elapsed().as_secs_f64());
        written.push(path);
    }
    Ok(written)
}

fn evaluations(models: &[Model], options: &CollectOptions) -> Result<Evaluations> {
    let mut out = Vec::new();
    let total = models.len() * Bank::ALL.len() * Hearing::ALL.len();
    let mut done = 0;
    for model in models {
        let mut policy = model.policy()?;
        let mut results = Vec::new();
        for bank in Bank::ALL {
            for hearing in Hearing::ALL {
                done += 1;
                eprintln!(
                    "[{done}/{total}] {} on test_{} sounds from the {} bank",
                    model.id,
                    hearing.name(),
                    bank.name()
                );
                let data = test_data(&model.config, hearing, Some(bank))
                    .with_context(|| format!("{}: {} bank, {}", model.id, bank.name(), hearing.test_dataset()))?;
                let indices = first(options.episodes, &data);
                let report = eval::evaluate(
                    &mut policy,
                    &data,
                    &model.config.env,
                    &indices,
                    &eval_options(options.seed, options.parallel, false),
                )
                .map_err(anyhow::Error::msg)?;
                eprintln!("    SR {:.3} SPL {:.3} SNA {:.3}", report.mean.success, report.mean.spl, report.mean.sna);
                results.push(SplitResult { bank, hearing, episodes: report.episodes, mean: report.mean });
            }
        }
        out.push(ModelResults {
            id: model.id.clone(),
            family: model.family.clone(),
            method: model.method.clone(),
            seed: model.card.seed,
            env_steps: model.card.env_steps,
            updates: model.card.updates,
            wall_clock_s: model.card.wall_clock_s,
            git_commit: model.card.git_commit.clone(),
            trained_sounds: format!("{:?}", model.config.data.sounds).to_lowercase(),
            notes: model.card.notes.clone(),
            results,
        });
    }
    let mut baselines = Vec::new();
    let mut families: Vec<&Model> = Vec::new();
    for m in models {
        if families.iter().all(|f| f.family != m.family) {
            families.push(m);
        }
    }
    for model in families {
        // The built-in agents act on privileged information only: hearing would be wasted work.
        let mut env = model.config.env.clone();
        env.audio.enabled = false;
        for hearing in Hearing::ALL {
            let data = test_data(&model.config, hearing, Some(Bank::Embedded))?;
            let indices = first(options.episodes, &data);
            for agent in BUILTIN_AGENTS {
                let mean =
                    eval::evaluate_builtin(agent, &data, &env, &indices, options.seed).map_err(anyhow::Error::msg)?;
                eprintln!(
                    "    [{agent}] {} {}: SR {:.3} SPL {:.3}",
                    model.family,
                    hearing.name(),
                    mean.success,
                    mean.spl
                );
                baselines.push(BaselineResults {
                    agent: agent.to_string(),
                    family: model.family.clone(),
                    hearing,
                    episodes: indices.len() as u32,
                    mean,
                });
            }
        }
    }
    Ok(Evaluations {
        format: FORMAT,
        settings: CollectSettings { episodes: options.episodes, seed: options.seed, deterministic: false },
        models: out,
        baselines,
    })
}

fn learning_curves(options: &CollectOptions) -> Result<LearningCurves> {
    let mut runs = Vec::new();
    for run_dir in &options.runs {
        let name = run_dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let ckpt_dir = run_dir.join("checkpoints");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&ckpt_dir)
            .with_context(|| format!("listing {}", ckpt_dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|x| x == "ckpt")
                    && p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("ckpt-"))
            })
            .collect();
        files.sort();
        if files.is_empty() {
            bail!("{}: no checkpoints/ckpt-*.ckpt", run_dir.display());
        }
        let files = evenly_spaced(files, options.curve_points as usize);
        let mut test_unheard = Vec::new();
        let mut config: Option<TrainConfig> = None;
        let mut data: Option<Dataset> = None;
        for (k, file) in files.iter().enumerate() {
            let ckpt = Checkpoint::load(file)?;
            let cfg = ckpt.header.config.clone();
            if data.is_none() {
                data = Some(test_data(&cfg, Hearing::Unheard, None)?);
            }
            let Some(dataset) = data.as_ref() else { continue };
            let net =
                apply_parameters(build_model(&cfg, &Device::flex())?, &ckpt.parameters, &file.display().to_string())?;
            let mut policy = BurnPolicy::new(&net);
            eprintln!(
                "[{}/{}] {name} update {} ({} env steps) on test_unheard",
                k + 1,
                files.len(),
                ckpt.header.progress.updates,
                ckpt.header.progress.env_steps
            );
            let indices = first(options.curve_episodes, dataset);
            let report = eval::evaluate(
                &mut policy,
                dataset,
                &cfg.env,
                &indices,
                &eval_options(options.seed, options.parallel, false),
            )
            .map_err(anyhow::Error::msg)?;
            test_unheard.push(CurvePoint {
                update: ckpt.header.progress.updates,
                env_steps: ckpt.header.progress.env_steps,
                episodes: report.episodes,
                success: report.mean.success,
                spl: report.mean.spl,
            });
            config = Some(cfg);
        }
        let Some(cfg) = config else { continue };
        let validation = read_metrics(&run_dir.join("metrics.jsonl"))
            .into_iter()
            .filter_map(|r| {
                r.val.map(|v| CurvePoint {
                    update: r.update,
                    env_steps: r.env_steps,
                    episodes: cfg.run.validation_episodes,
                    success: v.success,
                    spl: v.spl,
                })
            })
            .collect();
        runs.push(RunCurve {
            run: name,
            method: publish::method_name(&cfg).to_string(),
            family: cfg.data.family.clone(),
            seed: cfg.run.seed,
            test_unheard,
            validation,
        });
    }
    Ok(LearningCurves { format: FORMAT, episodes_per_checkpoint: options.curve_episodes, seed: options.seed, runs })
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

/// The models the figures compare: the first AV-Nav and the first SA²+AV-Nav of one family
/// (the family of the first AV-Nav model).
fn figure_models(models: &[Model]) -> Result<Vec<&Model>> {
    let av = models.iter().find(|m| m.method == "av_nav").context("models/index.json lists no av_nav model")?;
    let sa2 = models
        .iter()
        .find(|m| m.method == "sa2_av_nav" && m.family == av.family)
        .with_context(|| format!("models/index.json lists no sa2_av_nav model of family {}", av.family))?;
    Ok(vec![av, sa2])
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
    family: &str,
    env: &EnvConfig,
) -> Result<TaskGeometry> {
    let mut env_config = env.clone();
    env_config.audio.enabled = false;
    let episodes = vec![episode.clone()];
    let mut sim =
        AudioGoalEnv::with_library(data.scenes.clone(), data.library.clone(), &episodes, env_config, &data.source)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut agent = builtin_agent("shortest-path", 0, env.success_distance_m).context("no shortest-path agent")?;
    let record = run_episode(&mut sim, agent.as_mut(), 0);
    let path = compact_path(record.steps.iter().map(|s| s.position).chain(std::iter::once(record.final_position)));
    Ok(TaskGeometry {
        family: family.to_string(),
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
fn walk(
    model: &Model,
    policy: &mut dyn BatchPolicy,
    data: &Dataset,
    seed: u64,
    parallel: usize,
) -> Result<Vec<PathRun>> {
    let indices: Vec<u32> = (0..data.episodes.len() as u32).collect();
    let report = eval::evaluate(policy, data, &model.config.env, &indices, &eval_options(seed, parallel, true))
        .map_err(anyhow::Error::msg)?;
    Ok(report
        .records
        .iter()
        .map(|e| PathRun {
            method: model.method.clone(),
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
        .context("the test split has no episodes")
}

/// The first episode of every scene, in scene order.
fn first_per_scene(data: &Dataset) -> Vec<Episode> {
    data.scenes.iter().filter_map(|s| data.episodes.iter().find(|e| e.scene_id == s.name()).cloned()).collect()
}

fn trajectories(models: &[Model], options: &CollectOptions) -> Result<Trajectories> {
    let chosen = figure_models(models)?;
    let base = &chosen[0];
    let data = test_data(&base.config, Hearing::Unheard, None)?;
    let family = base.family.clone();
    let task = long_task(&data, 20)?;
    let sounds = spread_unheard_sounds(&data, 4);
    let geometry = task_geometry(&data, &task, "test_unheard", &family, &base.config.env)?;
    let mut four = TaskRuns { task: geometry, runs: Vec::new() };
    let mut per_scene: Vec<TaskRuns> = Vec::new();
    let scene_tasks = first_per_scene(&data);
    for t in &scene_tasks {
        per_scene.push(TaskRuns {
            task: task_geometry(&data, t, "test_unheard", &family, &base.config.env)?,
            runs: Vec::new(),
        });
    }
    for model in &chosen {
        let mut policy = model.policy()?;
        eprintln!("{}: one task × {} sounds, one task per test scene", model.id, sounds.len());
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

fn consistency(models: &[Model], options: &CollectOptions) -> Result<(Consistency, Vec<TaskRuns>)> {
    let chosen = figure_models(models)?;
    let base = &chosen[0];
    let data = test_data(&base.config, Hearing::Unheard, None)?;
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
        bail!("consistency needs at least one task and two unheard test sounds");
    }
    let seeds: Vec<u64> = (0..sounds.len() as u64).map(|k| options.seed + k).collect();
    let mut examples: Vec<TaskRuns> = Vec::new();
    for t in tasks.iter().take(CONSISTENCY_EXAMPLES) {
        examples.push(TaskRuns {
            task: task_geometry(&data, t, "test_unheard", &base.family, &base.config.env)?,
            runs: Vec::new(),
        });
    }
    let mut methods = Vec::new();
    for model in &chosen {
        let mut policy = model.policy()?;
        eprintln!(
            "{}: {} tasks × {} sounds, and × {} action seeds with {}",
            model.id,
            tasks.len(),
            sounds.len(),
            seeds.len(),
            sounds[0]
        );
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
            method: model.method.clone(),
            model_id: model.id.clone(),
            across_sounds_m,
            across_seeds_m,
            success,
        });
    }
    let consistency = Consistency {
        format: FORMAT,
        family: base.family.clone(),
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

    #[test]
    fn evenly_spaced_keeps_the_first_and_the_last() {
        let v: Vec<u32> = (0..10).collect();
        assert_eq!(evenly_spaced(v.clone(), 4), vec![0, 3, 6, 9]);
        assert_eq!(evenly_spaced(v.clone(), 20), v);
        assert_eq!(evenly_spaced(v.clone(), 1), vec![9]);
        assert_eq!(evenly_spaced(v.clone(), 0), v);
    }
}

//! `sasavan-train`: train, evaluate, export and benchmark the AV-Nav / SA² policy. Only the command
//! line lives here: each command parses its arguments, calls the library (`train`, `eval`,
//! `publish`, `collect`, `probe`, `df`, `study`, `bench`) and prints what it returns; the library's
//! progress lines come to [`StderrLog`].

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use sasavan_sim::env::SensorNoise;
use sasavan_trainer::checkpoint::write_atomic;
use sasavan_trainer::eval::{self, EvalOptions};
use sasavan_trainer::logging::Log;
use sasavan_trainer::train::{self, run_training, TrainOptions};
use sasavan_trainer::{bench, collect, data, df, probe, publish, study, TrainConfig};
use sasavan_vec_env::layout;
use std::path::PathBuf;

/// `print!` that never panics: once stdout is closed (`sasavan-train eval … | head -1`) the rest
/// of the output is dropped and the command finishes its work; `println!` would panic on the
/// broken pipe and skip the files still to be written.
macro_rules! say_text {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        let _ = out.write_fmt(format_args!($($arg)*)).and_then(|()| out.flush());
    }};
}

/// `println!` that never panics (see [`say_text!`]).
macro_rules! say {
    ($($arg:tt)*) => {
        say_text!("{}\n", format_args!($($arg)*))
    };
}

#[derive(Parser)]
#[command(name = "sasavan-train", about = "PPO training of the AV-Nav policy with the SA² heads")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Train (or resume) a policy from a TOML config.
    Train {
        /// Config file, e.g. configs/sa2_av_nav_cpu.toml (not needed with --resume).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output folder (default: runs/<run.name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue from <out>/latest.ckpt exactly where it stopped.
        #[arg(long)]
        resume: bool,
        /// Stop after this many updates (with a checkpoint), e.g. to split a run.
        #[arg(long)]
        stop_after: Option<u64>,
        /// Override run.num_updates.
        #[arg(long)]
        updates: Option<u64>,
        /// Override run.env_threads (threads stepping the envs; results do not depend on it).
        /// The network's threads are set by RAYON_NUM_THREADS.
        #[arg(long)]
        env_threads: Option<u32>,
    },
    /// Evaluate a trained policy: SR / SPL / SNA / SoftSPL / DTG overall and per sound category.
    ///
    /// Runs on a committed split (`--split test --sounds unheard` = the SoundSpaces
    /// `test_multiple_unheard` set) or on any episode file and sound folder (`--episodes FILE
    /// --sounds DIR`). AV-Nav and AV-WaN policies are both evaluated: an AV-WaN file (a
    /// checkpoint with backbone = "av_wan", an ONNX file whose model card or graph says so)
    /// chooses waypoints that the planner walks. Actions are sampled unless --deterministic
    /// takes the greedy one; the reference evaluates AV-Nav by sampling and AV-WaN greedily,
    /// so give --deterministic for AV-WaN figures. `--out` writes a JSON report with every
    /// episode's trajectory (positions, headings, actions, rewards, the location predictor's
    /// output and its target per primitive step; for AV-WaN also each chosen waypoint) for the
    /// viewer and for plots.
    #[command(verbatim_doc_comment)]
    Eval {
        /// The policy: an exported .onnx file (run by tract, like the viewer) or a training
        /// checkpoint (.ckpt, run by burn), AV-Nav or AV-WaN.
        #[arg(long, visible_alias = "checkpoint", visible_alias = "onnx", required_unless_present = "df")]
        model: Option<PathBuf>,
        /// Evaluate the Direction Follower baseline instead of a policy: a folder written by
        /// `df train` (or its direction_follower.json), or `oracle` for its privileged upper bound
        /// (true direction and distance, STOP on the goal; needs --config).
        #[arg(long, conflicts_with = "model")]
        df: Option<String>,
        /// With --df <folder>: a diagnostic with the DoA model's direction but the oracle's STOP
        /// (privileged), to tell the stop signal's share of the failures.
        #[arg(long, requires = "df")]
        df_oracle_stop: bool,
        /// Config for the data and env (default: the checkpoint's, or the ONNX model card's).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Scene family (default: the config's): apartment or house.
        #[arg(long)]
        family: Option<String>,
        /// Split: train, val or test (or a dataset name such as val_unheard).
        #[arg(long, default_value = "test")]
        split: String,
        /// heard (training categories), unheard (the split's held-out categories),
        /// unheard-family (the families the model's config holds out of training,
        /// data.held_out_families), or a folder of WAV/OGG/FLAC recordings whose sounds replace
        /// the episodes' sounds.
        #[arg(long, default_value = "heard")]
        sounds: String,
        /// Only the sounds of one bank: `embedded` (the committed episodes' own sounds) or `real`
        /// (the recorded pack; each episode's sound re-drawn, seeded, from the pack's heard or
        /// unheard categories). For models trained on both banks, whose heard and unheard
        /// categories come from both. Default: the sounds the model's config selects.
        #[arg(long)]
        bank: Option<data::EvalBank>,
        /// An episode file (Habitat JSON, .json or .json.gz) instead of a committed split.
        #[arg(long)]
        episodes: Option<PathBuf>,
        /// Folder with the scene files an --episodes file names (default: every scene under scenes/).
        #[arg(long)]
        scenes: Option<PathBuf>,
        /// Evaluate only the first N episodes.
        #[arg(long)]
        limit: Option<u32>,
        /// Greedy actions (or waypoints) instead of sampling: the reference samples for AV-Nav
        /// and takes AV-WaN's waypoints greedily.
        #[arg(long)]
        deterministic: bool,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Episodes run side by side.
        #[arg(long, default_value_t = 8)]
        parallel: usize,
        /// Also evaluate the random and random-with-oracle-stop agents on the same episodes.
        #[arg(long)]
        baselines: bool,
        /// Audio noise (the paper's Table III): white Gaussian noise added to every received
        /// waveform at this signal-to-noise ratio in dB (e.g. 50, 40, 30, 20), per clip, frozen
        /// per pose as SoundSpaces' cache freezes it. Default: the model's config (no noise).
        #[arg(long, value_name = "DB")]
        snr_db: Option<f32>,
        /// Depth noise: habitat-sim's Redwood depth noise model (noise multiplier 1.0, as SA²
        /// uses it), on every depth frame, and so on AV-WaN's maps.
        #[arg(long)]
        depth_noise: bool,
        /// Write the report with per-episode trajectories here (JSON).
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Export a checkpoint as an ONNX policy, with its model card next to it
    /// (`<out stem>.model_card.json`) and inside it; optionally listed in a models index.
    Export {
        /// The checkpoint, e.g. runs/av_nav_cpu/best.ckpt (the best validation-unheard SPL).
        #[arg(long, required_unless_present = "run", conflicts_with = "run")]
        checkpoint: Option<PathBuf>,
        /// A run folder: export its best retained checkpoint by validation-unheard SPL (ties,
        /// e.g. while no episode succeeds yet, broken by SoftSPL), read from its metrics.jsonl.
        #[arg(long)]
        run: Option<PathBuf>,
        /// With --run: choose only among updates ≤ N (the training budget the results compare at,
        /// as `results collect --budget-updates`).
        #[arg(long, requires = "run")]
        budget_updates: Option<u64>,
        /// The ONNX file to write, e.g. models/apartment/av_nav.onnx.
        #[arg(long, short)]
        out: PathBuf,
        /// Add or replace the model's entry in this index (e.g. models/index.json).
        #[arg(long)]
        index: Option<PathBuf>,
        /// Text for the card's `notes`, e.g. "preliminary: short CPU run".
        #[arg(long, default_value = "")]
        notes: String,
    },
    /// The results doc's data: `results collect` evaluates the models, baselines and checkpoints
    /// and writes docs/results/*.json (`sasavan results render` turns them into docs/RESULTS.md).
    Results {
        #[command(subcommand)]
        command: ResultsCommand,
    },
    /// Compare the runs of a recipe study from their run folders alone (config.toml and
    /// metrics.jsonl; nothing is evaluated, no test split is read).
    ///
    /// Prints a Markdown table: each run's deviations from the reference recipe, its best
    /// validation SPL (the trainer's selection rule) with the SR and SoftSPL there, the last
    /// validation, the training window's SR and the STOP diagnostics of its last 10 updates
    /// (mean P(STOP) per step, P(STOP) on the goal node, and the steps on the goal that did not
    /// STOP). `--figure` also draws validation SPL, validation SR and P(STOP) against env steps.
    #[command(verbatim_doc_comment)]
    Study {
        /// Run folders (as written by `train --out`), in the order of the table and the colours.
        #[arg(long, required = true, num_args = 1..)]
        run: Vec<PathBuf>,
        /// Write the figure here (PNG).
        #[arg(long)]
        figure: Option<PathBuf>,
        /// Write the table here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Is the signal there? A supervised probe of what one binaural spectrogram tells.
    ///
    /// Walks episodes of the config's training split (shortest path with random detours,
    /// lingering on the goal), trains the config's audio CNN with a linear head to predict from
    /// one observation whether the agent is on the goal node, the source's direction and the
    /// distance, then scores it on walks of --eval-split (default: the config's validation
    /// split; test splits are never used to choose anything). Prints one JSON line: on-goal
    /// balanced accuracy and AUC over goal vs one-hop poses (chance 0.5), direction error in
    /// degrees (chance 90), distance correlation (chance 0).
    #[command(verbatim_doc_comment)]
    Probe {
        /// The config whose data, env and audio CNN the probe uses.
        #[arg(long)]
        config: PathBuf,
        /// Training episodes walked (from the first).
        #[arg(long, default_value_t = 600)]
        train_episodes: u32,
        /// Episodes of the evaluation split walked.
        #[arg(long, default_value_t = 200)]
        eval_episodes: u32,
        /// The split scored (default: the config's data.val_split).
        #[arg(long)]
        eval_split: Option<String>,
        #[arg(long, default_value_t = 8)]
        epochs: u32,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// The Direction Follower baseline (paper Table I): train its direction-of-arrival predictor.
    #[command(subcommand)]
    Df(DfCommand),
    /// Env steps/s of full PPO training for the cpu, paper and av_wan_cpu presets, GFLOP/s, 512³ matmul.
    Bench {
        /// Timed updates per preset (after one warm-up update).
        #[arg(long, default_value_t = 2)]
        updates: u32,
        /// Only these presets (cpu, paper, av_wan_cpu).
        #[arg(long, num_args = 1..)]
        preset: Vec<String>,
        /// Benchmark these config files instead of the presets.
        #[arg(long, num_args = 1..)]
        config: Vec<PathBuf>,
        /// What to train on: `generated` (one generated scene, self-contained) or `files` (the
        /// config's committed episodes and sounds, as a real run: cold caches at new episodes).
        #[arg(long, value_enum, default_value_t = bench::BenchData::Generated)]
        data: bench::BenchData,
    },
}

#[derive(Subcommand)]
enum DfCommand {
    /// Train the DoA predictor, choose its stop threshold on validation, write the DF folder.
    ///
    /// Walks --train-episodes episodes of the config's training split as `probe` does (shortest
    /// path with random detours, lingering on the goal) and trains the config's audio CNN with
    /// the probe's head (on-goal logit, sin/cos of the source's yaw, ln(1 + hops)) on them. Scores
    /// it on walks of --val-episodes episodes of the config's validation split (direction error
    /// in degrees, on-goal AUC), then runs the Direction Follower on the first
    /// --threshold-episodes validation episodes once per stop-threshold candidate (STOP when the
    /// on-goal probability exceeds it) and keeps the one with the best SR, then SPL. Test splits
    /// are never used. Writes <out>/doa.ckpt and <out>/direction_follower.json (the card: K, the
    /// stop rule and threshold, every trial, the validation scores) and prints the card.
    /// Evaluate with `sasavan-train eval --df <out> --split test --sounds heard`.
    #[command(verbatim_doc_comment)]
    Train {
        /// The config whose data, env and audio CNN the DF uses (e.g. configs/df_apartment.toml).
        #[arg(long)]
        config: PathBuf,
        /// The DF folder to write.
        #[arg(long, short)]
        out: PathBuf,
        /// Training episodes walked (from the first).
        #[arg(long, default_value_t = 200)]
        train_episodes: u32,
        /// Validation episodes walked to score the predictor.
        #[arg(long, default_value_t = 60)]
        val_episodes: u32,
        #[arg(long, default_value_t = 6)]
        epochs: u32,
        /// Validation episodes each stop-threshold candidate is run on.
        #[arg(long, default_value_t = 50)]
        threshold_episodes: u32,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Episodes run side by side while choosing the threshold.
        #[arg(long, default_value_t = 2)]
        parallel: usize,
    },
    /// Write a trained DF as one ONNX file for the viewer: the DoA network (input `spectrogram`,
    /// output `doa`: on-goal logit, sin yaw, cos yaw, ln(1 + hops)) with the DF card (reach K,
    /// stop threshold) in its metadata. Load it in the page like a policy.
    Export {
        /// The DF folder `df train` wrote (or its direction_follower.json).
        #[arg(long)]
        df: PathBuf,
        /// The ONNX file to write, e.g. models/apartment/direction_follower.onnx.
        #[arg(long, short)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum ResultsCommand {
    /// Evaluate everything docs/RESULTS.md reports and write docs/results/*.json (slow).
    ///
    /// For every --run folder that reached --budget-updates: its checkpoint with the best
    /// validation-unheard SPL (SoftSPL breaking ties) among updates ≤ the budget, on the first
    /// --episodes episodes of test_heard and test_unheard, once with the embedded bank's sounds
    /// and once with the recorded pack's (re-drawn, one seed for all runs); runs short of the
    /// budget are listed as pending. Each run's evaluation is cached in <out>/cache/ under what
    /// determines it (checkpoint digest, episodes, seed, budget), so re-running as runs finish
    /// evaluates only the new ones. The random, random with oracle stop and shortest-path agents
    /// on the same episodes of every family. Learning curves: every retained checkpoint (at
    /// most --curve-points) of every seed's AV-Nav and SA²+AV-Nav run of each family on
    /// --curve-episodes test_unheard episodes, with the validation curve of its metrics.jsonl.
    /// The figures' trajectories (one task × four sounds; one task per test scene) and the
    /// cross-sound consistency (--consistency-tasks tasks × --consistency-sounds unheard
    /// sounds, plus as many action seeds with one sound as the noise floor) for the
    /// lowest-seed AV-Nav and SA²+AV-Nav runs (the models in --models when no run is given).
    /// Needs the recorded pack (`sasavan sounds fetch`). Nothing here selects or tunes anything
    /// on test numbers.
    #[command(verbatim_doc_comment)]
    Collect {
        /// The models index: listed in the doc (which run and update each shipped model is), and
        /// the figures' policies when no --run is given.
        #[arg(long, default_value = layout::MODELS_INDEX)]
        models: PathBuf,
        /// Folder of the results files.
        #[arg(long, default_value = layout::RESULTS_DIR)]
        out: PathBuf,
        /// Only these parts (default: all; `curves` needs --run).
        #[arg(long, value_enum, num_args = 1..)]
        only: Vec<collect::Part>,
        /// Test episodes per model, bank and heard/unheard split (the first N; the doc states N).
        #[arg(long, default_value_t = 1000)]
        episodes: u32,
        /// Training run folders (each with config.toml, metrics.jsonl and checkpoints/): the rows
        /// of Table I / II, the learning curves and the figures' policies.
        #[arg(long = "run")]
        runs: Vec<PathBuf>,
        /// Direction Follower folders (`sasavan-train df train --out`; repeatable): Table I's DF
        /// row of their family, on the same test cells as the runs.
        #[arg(long = "df")]
        df_runs: Vec<PathBuf>,
        /// An exported policy whose run folder is gone (repeatable), e.g.
        /// models/apartment/av_nav.onnx: a Table I / II row read from the model card inside it
        /// (config, seed, selected update, wall-clock, the validation that selected it), evaluated
        /// by tract on the same test cells as the runs. It has no learning curve, and its cost is
        /// the selected checkpoint's, not where the run ended. Counts as ended with
        /// --to-convergence; with --budget-updates its card's update must not be past the budget.
        #[arg(long = "model-run")]
        model_runs: Vec<PathBuf>,
        /// Select each run's checkpoint among updates ≤ N, and evaluate only runs that reached N
        /// (so every row has the same training budget). With --run, this or --to-convergence.
        #[arg(long, conflicts_with = "to_convergence")]
        budget_updates: Option<u64>,
        /// Compare the runs trained to convergence: evaluate only runs that ended (validation
        /// plateaued for the config's early_stop_validations, or all num_updates done), each at
        /// its best validated checkpoint over the whole run; runs still training are pending.
        #[arg(long)]
        to_convergence: bool,
        /// Test-unheard episodes per checkpoint on the learning curves.
        #[arg(long, default_value_t = 100)]
        curve_episodes: u32,
        /// At most this many checkpoints per run, evenly spaced (first and last included).
        #[arg(long, default_value_t = 25)]
        curve_points: u32,
        /// Tasks of the cross-sound consistency measure.
        #[arg(long, default_value_t = 10)]
        consistency_tasks: u32,
        /// Unheard sound categories per task (and action seeds of the noise floor).
        #[arg(long, default_value_t = 5)]
        consistency_sounds: u32,
        /// Seed of the sampled actions.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Episodes run side by side.
        #[arg(long, default_value_t = 8)]
        parallel: usize,
    },
}

/// The library's progress lines ([`sasavan_trainer::logging::Log`]) go to stderr, beside the
/// progress bars; stdout carries only the commands' results.
struct StderrLog;

impl Log for StderrLog {
    fn line(&self, text: &str) {
        use std::io::Write as _;
        // A closed stderr (`2>&1 | head`) must not stop a training or an evaluation either.
        let _ = writeln!(std::io::stderr().lock(), "{text}");
    }
}

fn main() -> Result<()> {
    sasavan_trainer::allocator::keep_freed_memory();
    let log = StderrLog;
    match Cli::parse().command {
        Command::Train { config, out, resume, stop_after, updates, env_threads } => {
            let cfg = match &config {
                // Resuming takes the checkpoint's config; a --config is only read (and named in
                // an error when it is not a config).
                Some(p) if resume => {
                    TrainConfig::from_file(p)?;
                    log.line("note: resuming uses the configuration stored in the checkpoint");
                    None
                }
                Some(p) => Some(train::run_config(p, updates, env_threads)?),
                None if resume => None,
                None => bail!("--config is required unless --resume is given"),
            };
            let out_dir = match (out, &cfg) {
                (Some(o), _) => o,
                (None, Some(c)) => PathBuf::from(layout::RUNS_DIR).join(&c.run.name),
                (None, None) => bail!("--out is required with --resume and no --config"),
            };
            let options = TrainOptions {
                out_dir,
                resume,
                stop_after_updates: stop_after,
                progress_bar: true,
                export_at_end: true,
            };
            let summary = run_training(cfg, &options)?;
            say!("{}", serde_json::to_string(&summary)?);
        }
        Command::Eval {
            model,
            df,
            df_oracle_stop,
            config,
            family,
            split,
            sounds,
            bank,
            episodes,
            scenes,
            limit,
            deterministic,
            seed,
            parallel,
            baselines,
            snr_db,
            depth_noise,
            out,
        } => {
            // --family and the noise options apply to the model's (or --config's) env alike.
            let noise = SensorNoise::new(snr_db, depth_noise).context("--snr-db")?;
            let adjust = |cfg: &mut TrainConfig| -> Result<(), sasavan_trainer::TrainError> {
                if let Some(f) = &family {
                    cfg.data.family = f.clone();
                }
                noise.apply(&mut cfg.env);
                Ok(cfg.validate("(eval options)")?)
            };
            let request = eval::EvalRequest {
                split,
                sounds,
                bank,
                episodes,
                scenes,
                limit,
                baselines,
                options: EvalOptions {
                    deterministic,
                    seed,
                    parallel,
                    keep_trajectories: out.is_some(),
                    progress_bar: true,
                },
            };
            let report = match (&model, &df) {
                (_, Some(df)) => {
                    df::evaluate_request_with(df, config.as_deref(), &adjust, df_oracle_stop, &request, &log)?
                }
                (Some(model), None) => {
                    let (mut policy, card_config) = eval::load_policy(model)?;
                    let mut cfg = match &config {
                        Some(p) => TrainConfig::from_file(p)?,
                        None => card_config.with_context(|| {
                            format!("{} carries no training config; give --config", model.display())
                        })?,
                    };
                    adjust(&mut cfg)?;
                    eval::evaluate_request(&mut policy, &cfg, &request, &log)?
                }
                (None, None) => bail!("give --model or --df"),
            };
            if let Some(out) = &out {
                write_atomic(out, &serde_json::to_vec_pretty(&report)?)?;
            }
            say_text!("{}", eval::format_report(&report));
            if let Some(out) = &out {
                say!("wrote the report and {} trajectories to {}", report.records.len(), out.display());
            }
        }
        Command::Export { checkpoint, run, budget_updates, out, index, notes } => {
            let what = match (checkpoint, run) {
                (Some(c), _) => publish::ToPublish::Checkpoint(c),
                (None, Some(run)) => publish::ToPublish::BestOfRun { run, budget_updates },
                (None, None) => bail!("give --checkpoint or --run"),
            };
            let published = publish::publish(what, &out, &notes, index.as_deref())?;
            if let Some(chosen) = &published.selection {
                say!(
                    "selected {} (update {}) by validation SPL, then SoftSPL{}",
                    chosen.file.display(),
                    chosen.update,
                    budget_updates.map_or(String::new(), |b| format!(", among updates ≤ {b}"))
                );
            }
            say!(
                "wrote {} ({} parameters, {:.1} MB) and {}",
                out.display(),
                published.card.parameters,
                published.bytes as f64 / 1e6,
                publish::card_path(&out).display()
            );
            if let (Some(index), Some(idx)) = (&index, &published.index) {
                say!("{} lists {} models", index.display(), idx.models.len());
            }
        }
        Command::Results {
            command:
                ResultsCommand::Collect {
                    models,
                    out,
                    only,
                    episodes,
                    runs,
                    df_runs,
                    model_runs,
                    budget_updates,
                    to_convergence,
                    curve_episodes,
                    curve_points,
                    consistency_tasks,
                    consistency_sounds,
                    seed,
                    parallel,
                },
        } => {
            if !runs.is_empty() && budget_updates.is_none() && !to_convergence {
                bail!(
                    "--run needs --budget-updates N (the runs compared at one training budget) or --to-convergence \
                     (each run once it has ended)"
                );
            }
            let parts = if only.is_empty() {
                vec![
                    collect::Part::Evaluations,
                    collect::Part::Curves,
                    collect::Part::Trajectories,
                    collect::Part::Consistency,
                ]
            } else {
                only
            };
            let options = collect::CollectOptions {
                models_index: models,
                out_dir: out,
                parts,
                episodes,
                runs,
                df_runs,
                model_runs,
                budget_updates,
                to_convergence,
                curve_episodes,
                curve_points,
                consistency_tasks,
                consistency_sounds,
                seed,
                parallel,
                log: std::sync::Arc::new(StderrLog),
            };
            let started = std::time::Instant::now();
            let written = collect::collect(&options)?;
            say!(
                "wrote {} results files in {:.0} s; render them with `sasavan results render`",
                written.len(),
                started.elapsed().as_secs_f64()
            );
        }
        Command::Probe { config, train_episodes, eval_episodes, eval_split, epochs, seed } => {
            let request = probe::ProbeRequest { config, train_episodes, eval_episodes, eval_split, epochs, seed };
            let report = probe::run(&request, &log)?;
            say!("{}", serde_json::to_string(&report)?);
        }
        Command::Df(DfCommand::Train {
            config,
            out,
            train_episodes,
            val_episodes,
            epochs,
            threshold_episodes,
            seed,
            parallel,
        }) => {
            let request = df::DfTrainRequest {
                config,
                out,
                train_episodes,
                val_episodes,
                epochs,
                threshold_episodes,
                seed,
                parallel,
                progress_bar: true,
            };
            let card = df::train(&request, &log)?;
            say!("{}", serde_json::to_string(&card)?);
        }
        Command::Df(DfCommand::Export { df, out }) => {
            let bytes = df::export(&df, &out)?;
            log.line(&format!(
                "wrote {} ({:.1} KB), the DoA network with the DF card",
                out.display(),
                bytes as f64 / 1e3
            ));
        }
        Command::Study { run, figure, out } => {
            let runs = run
                .iter()
                .map(|dir| study::StudyRun::load(dir).with_context(|| format!("run {}", dir.display())))
                .collect::<Result<Vec<_>>>()?;
            let table = study::table(&runs);
            match out {
                Some(path) => write_atomic(&path, table.as_bytes())?,
                None => say_text!("{table}"),
            }
            if let Some(path) = figure {
                let png = study::figure_png(&runs).map_err(anyhow::Error::msg)?;
                write_atomic(&path, &png)?;
                log.line(&format!("wrote {}", path.display()));
            }
        }
        Command::Bench { updates, preset, config, data } => {
            let request = bench::BenchRequest { configs: config, presets: preset, updates, data };
            let report = bench::run(&request, &log)?;
            say!("{}", serde_json::to_string(&report)?);
        }
    }
    Ok(())
}

//! `sasavan`: the command-line entry point of the lab.

#[macro_use]
mod output;
mod cmd_audio;
mod cmd_bench;
mod cmd_episodes;
mod cmd_eval;
mod cmd_results;
mod cmd_scenes;
mod cmd_sounds;
mod cmd_train;
mod data;

use clap::{Parser, Subcommand};

/// sasavan — a visual-audio navigation lab (SoundSpaces AudioGoal, AV-Nav, SA²).
///
/// An agent in a house hears a sound source and must walk to it using egocentric depth and
/// binaural audio. This tool generates and inspects scenes and episodes, renders what the agent
/// sees and hears, evaluates agents and benchmarks the simulator.
#[derive(Parser)]
#[command(name = "sasavan", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate, validate, inspect and draw scenes.
    Scenes(cmd_scenes::ScenesArgs),
    /// Fetch the real recorded sound pack; list the sound library (embedded bank, real pack, user folders).
    Sounds(cmd_sounds::SoundsArgs),
    /// Generate episode datasets.
    Episodes(cmd_episodes::EpisodesArgs),
    /// Evaluate the built-in agents, or a trained policy with --model, on a split and print
    /// SR / SPL / SNA / SoftSPL / DTG.
    #[command(after_help = "With --model FILE (.onnx or .ckpt) a trained policy is evaluated instead: \
        `sasavan eval --model models/apartment/sa2_av_nav.onnx --split test --sounds unheard`, or \
        `--episodes FILE --sounds DIR`. Runs `sasavan-train eval` (see `sasavan eval --model x --help`).")]
    Eval(cmd_eval::EvalArgs),
    /// Train (or resume) an AV-Nav / SA² policy with PPO: `sasavan train --config configs/sa2_av_nav_cpu.toml`.
    #[command(after_help = cmd_train::DELEGATION_NOTE)]
    Train(cmd_train::TrainArgs),
    /// Write what the agent hears at a pose to a WAV file.
    Listen(cmd_audio::ListenArgs),
    /// Plot a binaural room impulse response and its spectrogram to PNG.
    Rir(cmd_audio::RirArgs),
    /// The results doc: `results collect` evaluates models, baselines and checkpoints into
    /// docs/results/*.json (slow); `results render` writes docs/RESULTS.md and its figures from
    /// them (fast; `--check` fails if the committed docs differ).
    Results(cmd_results::ResultsArgs),
    /// Benchmarks that print figures and end with one JSON line (`sasavan bench train`: PPO
    /// training speed, run by `sasavan-train bench`).
    Bench(cmd_bench::BenchArgs),
}

fn main() -> anyhow::Result<()> {
    // Learned-policy commands run the trainer's binary (see cmd_train for why and how).
    let argv: Vec<std::ffi::OsString> = std::env::args_os().collect();
    if let Some(args) = cmd_train::model_eval_args(&argv) {
        return cmd_train::delegate("eval", args);
    }
    if let Some(args) = cmd_train::bench_train_args(&argv) {
        return cmd_train::delegate("bench", args);
    }
    let cli = Cli::parse();
    match cli.command {
        Command::Scenes(args) => cmd_scenes::run(args),
        Command::Sounds(args) => cmd_sounds::run(args),
        Command::Episodes(args) => cmd_episodes::run(args),
        Command::Eval(args) => cmd_eval::run(args),
        Command::Listen(args) => cmd_audio::listen(args),
        Command::Rir(args) => cmd_audio::rir(args),
        Command::Bench(args) => cmd_bench::run(args),
        Command::Train(args) => cmd_train::train(args),
        Command::Results(args) => cmd_results::run(args),
    }
}

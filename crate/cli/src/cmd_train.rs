//! `sasavan train`, `sasavan eval --model` and `sasavan bench train`: the learned-policy commands.
//!
//! They run the trainer's own binary, `sasavan-train` (package `sasavan-trainer`), with the same
//! arguments. Training pulls in burn, whose compile is heavy (~20 CPU-minutes from scratch), so
//! the `sasavan` tool stays light and builds without it.
//!
//! Where `sasavan-train` is looked for, in order: `$SASAVAN_TRAIN`; next to this executable
//! (`target/<profile>/`); the other cargo profile folder beside it (`target/release/`,
//! `target/debug/`); `PATH`. The CLI never builds it: building is cargo's and xtask's job
//! (`cargo xtask test` builds it beside `sasavan`), so when it is missing the error says which
//! command builds it ([`TRAINER_BUILD_COMMAND`]).

use anyhow::{bail, Context, Result};
use clap::Args;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

const TRAINER_BIN: &str = "sasavan-train";

/// The command that builds `sasavan-train` beside a release `sasavan`, run in the workspace.
pub const TRAINER_BUILD_COMMAND: &str = "cargo build --release -p sasavan-trainer";

/// What `sasavan --help` shows for the delegated commands.
pub const DELEGATION_NOTE: &str = "Runs `sasavan-train` (the trainer's binary, package sasavan-trainer) \
with the same arguments; it is looked for in $SASAVAN_TRAIN, next to this executable, in target/{release,debug} \
and on PATH. Build it once with `cargo build --release -p sasavan-trainer` (or `cargo xtask test`).";

/// `sasavan train …`: every argument goes to `sasavan-train train` (see `sasavan train --help`).
#[derive(Args)]
#[command(disable_help_flag = true)]
pub struct TrainArgs {
    /// Arguments for `sasavan-train train`, e.g. `--config configs/sa2_av_nav_cpu.toml`,
    /// `--resume --out runs/sa2_av_nav_cpu`, `--help`.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, num_args = 0..)]
    args: Vec<OsString>,
}

pub fn train(args: TrainArgs) -> Result<()> {
    delegate("train", args.args)
}

/// The arguments after `sasavan eval` when they ask for a learned policy (`--model`), which
/// `sasavan-train eval` evaluates; `None` for the built-in agents' evaluation.
pub fn model_eval_args(argv: &[OsString]) -> Option<Vec<OsString>> {
    let is_eval = argv.get(1).is_some_and(|a| a == "eval");
    let has_model = argv.iter().skip(2).any(|a| {
        let a = a.to_string_lossy();
        a == "--model" || a.starts_with("--model=")
    });
    (is_eval && has_model).then(|| argv[2..].to_vec())
}

/// The arguments after `sasavan bench train`, which `sasavan-train bench` runs.
pub fn bench_train_args(argv: &[OsString]) -> Option<Vec<OsString>> {
    (argv.get(1).is_some_and(|a| a == "bench") && argv.get(2).is_some_and(|a| a == "train")).then(|| argv[3..].to_vec())
}

/// Runs `sasavan-train <subcommand> <args>` and exits with its status.
pub fn delegate(subcommand: &str, args: Vec<OsString>) -> Result<()> {
    let trainer = find_trainer(&candidates())?;
    let status = Command::new(&trainer)
        .arg(subcommand)
        .args(&args)
        .status()
        .with_context(|| format!("running {}", trainer.display()))?;
    if !status.success() {
        std::process::exit(status.code().unwrap_or(1));
    }
    Ok(())
}

fn exe_name() -> String {
    format!("{TRAINER_BIN}{}", std::env::consts::EXE_SUFFIX)
}

/// Where `sasavan-train` could be, in the order they are tried (see the module docs).
fn candidates() -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(p) = std::env::var_os("SASAVAN_TRAIN") {
        out.push(PathBuf::from(p));
    }
    if let Some(dir) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) {
        out.push(dir.join(exe_name()));
        if let Some(target) = dir.parent() {
            for profile in ["release", "debug"] {
                out.push(target.join(profile).join(exe_name()));
            }
        }
    }
    if let Some(path) = std::env::var_os("PATH") {
        out.extend(std::env::split_paths(&path).map(|d| d.join(exe_name())));
    }
    out
}

/// The first of `candidates` that is a file; none is an error that lists where it looked and
/// says how to build the trainer.
fn find_trainer(candidates: &[PathBuf]) -> Result<PathBuf> {
    if let Some(found) = candidates.iter().find(|p| p.is_file()) {
        return Ok(found.clone());
    }
    let looked: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
    bail!(
        "{TRAINER_BIN} not found; looked for {}. Build it in the sasavan workspace with `{TRAINER_BUILD_COMMAND}` \
         (the first build of burn takes ~20 CPU-minutes; `cargo xtask test` builds it too), or set SASAVAN_TRAIN to \
         its path",
        if looked.is_empty() { "nothing (no executable path, no PATH)".to_string() } else { looked.join(", ") }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn argv(args: &[&str]) -> Vec<OsString> {
        args.iter().map(OsString::from).collect()
    }

    #[test]
    fn eval_with_a_model_goes_to_the_trainer_and_built_in_eval_does_not() {
        let got = model_eval_args(&argv(&["sasavan", "eval", "--model", "m.onnx", "--split", "test"]));
        assert_eq!(got, Some(argv(&["--model", "m.onnx", "--split", "test"])));
        assert_eq!(model_eval_args(&argv(&["sasavan", "eval", "--model=m.onnx"])), Some(argv(&["--model=m.onnx"])));
        assert_eq!(model_eval_args(&argv(&["sasavan", "eval", "--agent", "random"])), None);
        assert_eq!(model_eval_args(&argv(&["sasavan", "scenes", "--model"])), None);
    }

    #[test]
    fn a_missing_trainer_is_an_error_naming_where_it_looked_and_the_build_command() {
        let dir = std::env::temp_dir().join(format!("sasavan-find-trainer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (absent, present) = (dir.join("absent").join(exe_name()), dir.join(exe_name()));
        let err = find_trainer(std::slice::from_ref(&absent)).unwrap_err().to_string();
        assert!(err.contains(&absent.display().to_string()) && err.contains(TRAINER_BUILD_COMMAND), "{err}");
        std::fs::write(&present, b"").unwrap();
        assert_eq!(find_trainer(&[absent, present.clone()]).unwrap(), present, "the first that exists");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bench_train_goes_to_the_trainer_and_other_benches_do_not() {
        assert_eq!(
            bench_train_args(&argv(&["sasavan", "bench", "train", "--updates", "3"])),
            Some(argv(&["--updates", "3"]))
        );
        assert_eq!(bench_train_args(&argv(&["sasavan", "bench", "sim"])), None);
    }
}

//! Bakes the commit the trainer is built on into the binary, so a run's checkpoints and model
//! cards name the code that trained them, not whatever the working directory holds when a
//! (possibly older) binary is started. Uncommitted edits are not tracked: watching the index
//! would rebuild the trainer on every `git status`.
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    // HEAD and the branch it points to; only existing files (a missing one would rerun always).
    let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
    watched.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for name in watched {
        if let Some(path) = git(&["rev-parse", "--path-format=absolute", "--git-path", &name]) {
            if std::path::Path::new(&path).exists() {
                println!("cargo:rerun-if-changed={path}");
            }
        }
    }
    println!("cargo:rustc-env=SASAVAN_BUILD_COMMIT={}", git(&["rev-parse", "HEAD"]).unwrap_or_default());
}

//! # sasavan-fuzz
//!
//! A stable-toolchain, mutation-based fuzzer for every loader that reads a file a user can hand
//! us: scene JSON, episode files (`.json`, `.json.gz`), sound files (WAV, OGG, FLAC), the sound
//! pack's `pack.json`, model cards, `models/index.json`, ONNX policies and, with the `trainer`
//! feature (on by default), checkpoints and training configs. No cargo-fuzz, no nightly, no
//! extra crates: [`mutate`] edits committed seeds (`corpus/<target>/`), [`targets`] calls the
//! real loaders, and [`run_target`] runs each input under `catch_unwind` with a time limit.
//! A panic or a slow input is a finding, saved under `target/fuzz-findings/<target>/`.
//!
//! `cargo xtask fuzz` runs it; `cargo xtask test` runs every target for a few seconds.

pub mod generated;
pub mod mutate;
pub mod targets;

use mutate::{mutate, Rng};
use sasavan_sim::digest::Fnv1a;
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
pub use targets::{Target, TARGETS};

/// An input that runs longer than this is a finding.
pub const SLOW_INPUT: Duration = Duration::from_secs(1);
/// An input still running after this is saved by the watchdog, which then ends the process
/// (a hang cannot be unwound).
pub const HANG: Duration = Duration::from_secs(20);

/// Where the binary seeds live: the sound files (generated test tones, not recordings) are the
/// repository's test fixtures, `tests/fixtures/fuzz/<target>/`, not part of the corpus folder.
pub const FIXTURE_SEEDS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/fuzz");

/// The seeds of a target: every file in `corpus_root/<target>/` and in
/// [`FIXTURE_SEEDS`]`/<target>/` (whichever exist), sorted by name.
pub fn load_corpus(corpus_root: &Path, target: &str) -> std::io::Result<Vec<(String, Vec<u8>)>> {
    let dirs = [corpus_root.join(target), Path::new(FIXTURE_SEEDS).join(target)];
    let existing: Vec<&PathBuf> = dirs.iter().filter(|d| d.is_dir()).collect();
    if existing.is_empty() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("no seeds for {target} in {} or {}", dirs[0].display(), dirs[1].display()),
        ));
    }
    let mut seeds = Vec::new();
    for dir in existing {
        for entry in std::fs::read_dir(dir)? {
            let path = entry?.path();
            if path.is_file() {
                let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                seeds.push((name, std::fs::read(&path)?));
            }
        }
    }
    seeds.sort();
    Ok(seeds)
}

/// How long one target runs: until either limit is reached (at least one input always runs).
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub seconds: Option<f64>,
    pub execs: Option<u64>,
}

/// One saved finding.
#[derive(Clone, Debug)]
pub struct Finding {
    pub path: PathBuf,
    pub message: String,
}

/// What one target's run did.
#[derive(Clone, Debug)]
pub struct Report {
    pub target: &'static str,
    pub execs: u64,
    pub seconds: f64,
    /// Distinct findings (by message and location), each saved once.
    pub findings: Vec<Finding>,
    /// Every failing execution, distinct or not.
    pub failing_execs: u64,
}

impl Report {
    pub fn execs_per_second(&self) -> f64 {
        self.execs as f64 / self.seconds.max(1e-9)
    }
}

thread_local! {
    /// The last panic's message and location, set by the hook [`install_quiet_panic_hook`].
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Replaces the default hook (which prints every caught panic) with one that records the
/// message and location for the finding.
pub fn install_quiet_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(non-string panic payload)".into());
        let at = info.location().map(|l| format!("{}:{}", l.file(), l.line())).unwrap_or_default();
        LAST_PANIC.with(|p| *p.borrow_mut() = Some(format!("panicked at {at}: {msg}")));
    }));
}

/// Runs `f(input)`; `Err` is the panic's message, or says the input was slow.
///
/// A run over [`SLOW_INPUT`] is timed [`SLOW_RETRIES`] more times and the input counts as slow
/// only when every run was: on a busy machine (the fuzzer shares two cores with trainings) the
/// scheduler can stall one run, and an input that decodes in milliseconds once took 1.15 s.
pub fn run_one(f: fn(&[u8]), input: &[u8]) -> Result<Duration, String> {
    LAST_PANIC.with(|p| *p.borrow_mut() = None);
    let t = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| f(input)));
    let took = t.elapsed();
    match outcome {
        Err(_) => Err(LAST_PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| "panicked".into())),
        Ok(()) if took > SLOW_INPUT => {
            let mut fastest = took;
            for _ in 0..SLOW_RETRIES {
                let t = Instant::now();
                // The first run did not panic, and the targets are deterministic.
                let _ = catch_unwind(AssertUnwindSafe(|| f(input)));
                fastest = fastest.min(t.elapsed());
                if fastest <= SLOW_INPUT {
                    return Ok(fastest);
                }
            }
            Err(format!(
                "slow input: {:.2} s at best of {} runs (limit {:.0} s)",
                fastest.as_secs_f64(),
                SLOW_RETRIES + 1,
                SLOW_INPUT.as_secs_f64()
            ))
        }
        Ok(()) => Ok(took),
    }
}

/// How many more times a slow input is timed before it counts as a finding.
pub const SLOW_RETRIES: u32 = 2;

/// Saves a finding as `<FNV-1a of the input>.bin` and its message beside it.
fn save_finding(dir: &Path, input: &[u8], message: &str) -> PathBuf {
    let path = dir.join(format!("{:016x}.bin", Fnv1a::of(input)));
    let _ = std::fs::create_dir_all(dir);
    let _ = std::fs::write(&path, input);
    let _ = std::fs::write(path.with_extension("txt"), format!("{message}\n"));
    path
}

/// The part of a panic message that identifies the bug: its location, without the values
/// that differ from input to input.
fn finding_key(message: &str) -> String {
    match message.strip_prefix("panicked at ") {
        Some(rest) => rest.split(": ").next().unwrap_or(rest).to_string(),
        None if message.starts_with("slow input") => "slow input".into(),
        None => message.to_string(),
    }
}

/// Fuzzes one target: first every seed as it is, then mutations of them until the budget is
/// spent. `progress` is called about once a second with the report so far.
pub fn run_target(
    target: &'static Target,
    seeds: &[(String, Vec<u8>)],
    budget: Budget,
    seed: u64,
    findings_dir: &Path,
    progress: &mut dyn FnMut(&Report),
) -> Report {
    let dir = findings_dir.join(target.name);
    let mut report = Report { target: target.name, execs: 0, seconds: 0.0, findings: Vec::new(), failing_execs: 0 };
    let mut seen = BTreeSet::new();
    let watchdog = Watchdog::start(dir.clone());
    let start = Instant::now();
    let mut last_progress = Instant::now();
    let empty: Vec<u8> = Vec::new();
    let mut rng = Rng::new(seed ^ Fnv1a::of(target.name.as_bytes()));
    let mut i = 0u64;
    loop {
        let input = if (i as usize) < seeds.len() {
            seeds[i as usize].1.clone()
        } else if seeds.is_empty() {
            mutate(&mut rng, &empty, &empty, target.text)
        } else {
            let a = &rng.pick(seeds).1;
            let b = &rng.pick(seeds).1;
            mutate(&mut rng, a, b, target.text)
        };
        i += 1;
        watchdog.arm(&input);
        let outcome = run_one(target.run, &input);
        watchdog.disarm();
        report.execs += 1;
        if let Err(message) = outcome {
            report.failing_execs += 1;
            if seen.insert(finding_key(&message)) {
                let path = save_finding(&dir, &input, &message);
                eprintln!("\n{}: finding: {message}\n    saved to {}", target.name, path.display());
                report.findings.push(Finding { path, message });
            }
        }
        report.seconds = start.elapsed().as_secs_f64();
        if last_progress.elapsed() >= Duration::from_secs(1) {
            last_progress = Instant::now();
            progress(&report);
        }
        let out_of_time = budget.seconds.is_some_and(|s| report.seconds >= s);
        let out_of_execs = budget.execs.is_some_and(|n| report.execs >= n);
        let no_limit = budget.seconds.is_none() && budget.execs.is_none();
        if (out_of_time || out_of_execs || no_limit) && i as usize >= seeds.len() {
            break;
        }
    }
    watchdog.stop();
    report
}

/// Saves the running input and ends the process when one execution passes [`HANG`].
struct Watchdog {
    /// Milliseconds since `epoch` when the running input started; 0 when none runs.
    started_ms: Arc<AtomicU64>,
    input: Arc<Mutex<Vec<u8>>>,
    stop: Arc<AtomicBool>,
    epoch: Instant,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Watchdog {
    fn start(dir: PathBuf) -> Watchdog {
        let started_ms = Arc::new(AtomicU64::new(0));
        let input = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let epoch = Instant::now();
        let (s, inp, st) = (started_ms.clone(), input.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            while !st.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                let at = s.load(Ordering::Relaxed);
                if at == 0 {
                    continue;
                }
                let running = epoch.elapsed().saturating_sub(Duration::from_millis(at));
                if running > HANG {
                    let bytes = inp.lock().map(|b| b.clone()).unwrap_or_default();
                    let msg = format!("hang: still running after {} s", HANG.as_secs());
                    let path = save_finding(&dir, &bytes, &msg);
                    eprintln!("\nfinding: {msg}\n    saved to {}", path.display());
                    std::process::exit(3);
                }
            }
        });
        Watchdog { started_ms, input, stop, epoch, thread: Some(thread) }
    }

    fn arm(&self, input: &[u8]) {
        if let Ok(mut b) = self.input.lock() {
            b.clear();
            b.extend_from_slice(input);
        }
        // +1: 0 means idle.
        self.started_ms.store(self.epoch.elapsed().as_millis() as u64 + 1, Ordering::Relaxed);
    }

    fn disarm(&self) {
        self.started_ms.store(0, Ordering::Relaxed);
    }

    fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panics_on_zero(b: &[u8]) {
        assert!(!b.contains(&0), "a zero byte");
    }

    #[test]
    fn a_panic_is_a_finding_saved_once_per_location() {
        install_quiet_panic_hook();
        let dir = std::env::temp_dir().join(format!("sasavan-fuzz-test-{}", std::process::id()));
        let target: &'static Target = Box::leak(Box::new(Target { name: "zero", text: false, run: panics_on_zero }));
        let seeds = vec![("a".to_string(), b"abc".to_vec())];
        let budget = Budget { seconds: None, execs: Some(5_000) };
        let report = run_target(target, &seeds, budget, 1, &dir, &mut |_| {});
        assert_eq!(report.execs, 5_000);
        assert!(report.failing_execs > 0);
        assert_eq!(report.findings.len(), 1, "{:?}", report.findings);
        let saved = std::fs::read(&report.findings[0].path).unwrap();
        assert!(saved.contains(&0));
        assert!(report.findings[0].message.contains("a zero byte"));
        let _ = std::fs::remove_dir_all(dir);
    }
}

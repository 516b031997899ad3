//! `sasavan-fuzz`: runs the fuzz targets; `cargo xtask fuzz` builds and runs it.

use sasavan_fuzz::{install_quiet_panic_hook, load_corpus, run_target, Budget, Report, TARGETS};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "\
sasavan-fuzz: mutation-based fuzzing of sasavan's loaders

USAGE:
    sasavan-fuzz [--target NAME]... [--seconds N | --execs N] [--seed S]
                 [--corpus DIR] [--findings DIR]
    sasavan-fuzz --list
    sasavan-fuzz [--corpus DIR] --write-seeds

    --target NAME   Fuzz only these targets (repeat it, or a comma-separated list); default all
    --seconds N     Seconds per target (default 10 when --execs is not given)
    --execs N       Executions per target (with --seconds too: whichever comes first)
    --seed S        Mutation seed (default 0); the same seed gives the same inputs
    --corpus DIR    Seed corpora, one folder per target (default crate/fuzz/corpus)
    --findings DIR  Where findings go, one folder per target (default target/fuzz-findings)
    --write-seeds   (Re)write the seeds made in code (a tiny ONNX policy, a tiny checkpoint)

Every seed runs as it is first, then mutations of them. A panic or an input taking over 1 s
is a finding: the input is saved as <findings>/<target>/<hash>.bin with the message beside it
(.txt). Exits 1 when there is a finding.
";

struct Args {
    targets: Vec<String>,
    budget: Budget,
    seed: u64,
    corpus: PathBuf,
    findings: PathBuf,
}

fn parse(args: &[String]) -> Result<Option<Args>, String> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let workspace = manifest.parent().and_then(|p| p.parent()).map(PathBuf::from).unwrap_or_default();
    let mut a = Args {
        targets: Vec::new(),
        budget: Budget { seconds: None, execs: None },
        seed: 0,
        corpus: manifest.join("corpus"),
        findings: workspace.join("target").join("fuzz-findings"),
    };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f, Some(v.to_string())),
            _ => (arg.as_str(), None),
        };
        let mut value = || inline.clone().or_else(|| it.next().cloned()).ok_or(format!("`{flag}` needs a value"));
        match flag {
            "-h" | "--help" => {
                print!("{USAGE}");
                return Ok(None);
            }
            "--write-seeds" => {
                for (target, name, bytes) in sasavan_fuzz::generated::seeds() {
                    let path = a.corpus.join(target).join(name);
                    std::fs::create_dir_all(a.corpus.join(target)).map_err(|e| format!("{}: {e}", path.display()))?;
                    std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
                    println!("wrote {}", path.display());
                }
                return Ok(None);
            }
            "--list" => {
                for t in TARGETS {
                    println!("{}", t.name);
                }
                return Ok(None);
            }
            "--target" => {
                a.targets.extend(value()?.split(',').map(str::trim).filter(|s| !s.is_empty()).map(String::from))
            }
            "--seconds" => {
                let v = value()?;
                let s: f64 = v.parse().map_err(|_| format!("`--seconds {v}`: not a number"))?;
                if !(s.is_finite() && s >= 0.0) {
                    return Err(format!("`--seconds {v}`: not a duration"));
                }
                a.budget.seconds = Some(s);
            }
            "--execs" => {
                let v = value()?;
                a.budget.execs = Some(v.parse().map_err(|_| format!("`--execs {v}`: not a count"))?);
            }
            "--seed" => {
                let v = value()?;
                a.seed = v.parse().map_err(|_| format!("`--seed {v}`: not a number"))?;
            }
            "--corpus" => a.corpus = PathBuf::from(value()?),
            "--findings" => a.findings = PathBuf::from(value()?),
            _ => return Err(format!("unknown option `{arg}`")),
        }
    }
    if a.budget.seconds.is_none() && a.budget.execs.is_none() {
        a.budget.seconds = Some(10.0);
    }
    for t in &a.targets {
        if sasavan_fuzz::targets::find(t).is_none() {
            let names: Vec<_> = TARGETS.iter().map(|t| t.name).collect();
            return Err(format!("unknown target `{t}`; the targets are: {}", names.join(", ")));
        }
    }
    Ok(Some(a))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a = match parse(&args) {
        Ok(Some(a)) => a,
        Ok(None) => return ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}\n\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    install_quiet_panic_hook();
    let selected: Vec<_> =
        TARGETS.iter().filter(|t| a.targets.is_empty() || a.targets.iter().any(|n| n == t.name)).collect();
    let mut reports: Vec<Report> = Vec::new();
    for target in selected {
        let seeds = match load_corpus(&a.corpus, target.name) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {}: {e}", a.corpus.join(target.name).display());
                return ExitCode::from(2);
            }
        };
        eprintln!("{}: {} seeds from {}", target.name, seeds.len(), a.corpus.join(target.name).display());
        let mut progress = |r: &Report| {
            eprint!(
                "\r    {}: {} execs, {:.0} execs/s, {} findings, {:.0} s   ",
                r.target,
                r.execs,
                r.execs_per_second(),
                r.findings.len(),
                r.seconds
            );
            let _ = std::io::stderr().flush();
        };
        let report = run_target(target, &seeds, a.budget, a.seed, &a.findings, &mut progress);
        progress(&report);
        eprintln!();
        reports.push(report);
    }
    println!("\n{:<14} {:>12} {:>9} {:>11} {:>9}", "target", "executions", "seconds", "execs/s", "findings");
    for r in &reports {
        println!(
            "{:<14} {:>12} {:>9.1} {:>11.0} {:>9}",
            r.target,
            r.execs,
            r.seconds,
            r.execs_per_second(),
            r.findings.len()
        );
    }
    let findings: Vec<_> = reports.iter().flat_map(|r| r.findings.iter().map(move |f| (r.target, f))).collect();
    if findings.is_empty() {
        println!("\nno findings (seed {})", a.seed);
        return ExitCode::SUCCESS;
    }
    println!("\n{} findings (seed {}):", findings.len(), a.seed);
    for (target, f) in findings {
        println!("  {target}: {}\n      {}", f.path.display(), f.message);
    }
    ExitCode::FAILURE
}

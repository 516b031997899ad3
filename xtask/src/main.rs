//! `cargo xtask`: the one entry point for building, testing and running sasavan.
//!
//! `cargo xtask test` is what CI runs (`.ci/run`); `cargo xtask demo` builds and serves the
//! browser viewer; `cargo xtask bench` measures it. See `cargo xtask --help`. Dependencies are
//! std and anyhow only, so this compiles in seconds on a fresh machine; everything else (rustup
//! components, the wasm32 target, wasm-bindgen-cli, Chromium, npm packages) is installed on
//! demand by `tools`.

mod serve;
mod sh;
mod site;
mod steps;
mod tools;
mod web;

use anyhow::{bail, Result};
use sh::{bold, dim, fmt_duration, green, header, note, red, Cmd};
use std::ffi::OsString;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use steps::STEPS;

/// What every step gets: where the workspace is, the cargo that started xtask, and state that
/// tool checks share across steps.
pub struct Ctx {
    pub root: PathBuf,
    cargo: OsString,
    /// Time spent installing tools in the current step.
    pub setup_time: Duration,
    /// Set by `tools::ensure_wasm_bindgen` once the runner is verified.
    pub wasm_bindgen_runner: Option<PathBuf>,
}

impl Ctx {
    fn new() -> Self {
        let root =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask/ is inside the workspace").to_path_buf();
        // `cargo xtask` sets CARGO to the cargo binary that runs us; use the same one.
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        Ctx { root, cargo, setup_time: Duration::ZERO, wasm_bindgen_runner: None }
    }

    /// `cargo` in the workspace root.
    pub fn cargo(&self) -> Cmd {
        Cmd::new(&self.cargo).dir(&self.root)
    }
}

/// `cargo xtask demo --cli`: `cargo DEMO_CMD DEMO_DEFAULTS ARGS`, leaving out a default whose
/// flag appears in ARGS (clap rejects a flag given twice).
const DEMO_CMD: &[&str] = &["run", "--release", "-p", "sasavan-cli", "--", "eval"];
const DEMO_DEFAULTS: &[(&str, &str)] = &[("--family", "apartment"), ("--split", "test"), ("--agent", "all")];

fn demo_args(extra: &[String]) -> Vec<String> {
    let given = |flag: &str| extra.iter().any(|a| a == flag || a.starts_with(&format!("{flag}=")));
    let mut args: Vec<String> = DEMO_CMD.iter().map(|s| s.to_string()).collect();
    for (flag, value) in DEMO_DEFAULTS.iter().filter(|(flag, _)| !given(flag)) {
        args.extend([flag.to_string(), value.to_string()]);
    }
    args.extend(extra.iter().cloned());
    args
}

fn help() -> String {
    let mut steps = String::new();
    for (i, step) in STEPS.iter().enumerate() {
        let wasm = if step.wasm { " [wasm]" } else { "" };
        steps.push_str(&format!("      {}. {:<11} {}{wasm}\n", i + 1, step.name, step.about));
    }
    format!(
        "\
cargo xtask: build, test and run sasavan

USAGE:
    cargo xtask <COMMAND> [OPTIONS]

COMMANDS:
    test    Run every check CI runs, cheapest first; stop at the first failure
    demo    Build the browser viewer and serve it on http://127.0.0.1:8477/
    site    Write the viewer as a static folder for any static host (demo pages)
    bench   Measure the viewer in headless Chromium; ends with one JSON line
    fuzz    Fuzz every loader (crate/fuzz) for a while; fails on any finding
    help    Print this help (also -h, --help)

cargo xtask test [OPTIONS]
    --skip-wasm       Skip the wasm32 steps (then no Node, wasm target or wasm-bindgen is needed)
    --only <STEP>     Run only these steps (repeat it, or give a comma-separated list)
    --skip <STEP>     Skip these steps (repeat it, or give a comma-separated list)
    --list            List the steps and exit

    Steps, in this order:
{steps}
    Ends with a timing summary. Installs what is missing: the rustfmt and clippy components,
    the wasm32-unknown-unknown target (rustup), and wasm-bindgen-cli at exactly the
    wasm-bindgen version in Cargo.lock (`cargo install`, about 7 minutes on 2 cores, once).
    Needs on PATH: cargo and rustup; node (18 or later) for the wasm steps.
    CI=true gives plain output and sets CARGO_INCREMENTAL=0 unless it is set.
    `.ci/run` is `cargo xtask test`.

cargo xtask demo [--port <PORT>] [--no-build]
    Installs what is missing (the wasm32 target, wasm-bindgen-cli), fetches the real sound pack
    where apt is present (`sasavan sounds fetch`), builds crate/web for wasm32 in release, writes
    the bundle to web/pkg/ (git-ignored) and serves web/, scenes/, models/ (and the sound pack,
    $SASAVAN_SOUND_CACHE or .cache/sound-pack/, when fetched) on 127.0.0.1 only:
    static files, GET/HEAD, no directory listings, no path traversal. Ctrl-C stops it.
    --port <PORT>     Port (default 8477; 0 picks a free one)
    --no-build        Serve the existing web/pkg/ without rebuilding

cargo xtask demo --cli [ARGS...]
    The command-line evaluation instead of the viewer. Runs, with ARGS appended:
        cargo {demo}
    An ARG flag replaces its default (`cargo xtask demo --cli --split val --limit 100`);
    `cargo xtask demo --cli --help` lists the options of `sasavan eval`.

cargo xtask site [--out <DIR>] [--no-build] [--no-sounds]
    Builds the bundle (as demo does) and writes the viewer as a static folder (default
    target/site/, replaced): the page and its bundle, scenes/, models/, and the real sound
    pack's categories that CC0, CC-BY-3.0 or MIT let anyone redistribute, with their
    CREDITS.md (`sasavan sounds site`; share-alike and copyleft ones stay out). Every path is
    relative and nothing needs server logic, so it works from any static host at any URL path.
    Embed mode: add ?embed=1 to a link from \"Copy link\" (or use \"Copy embed code\") for an
    iframe that shows that one comparison without the controls.
    --out <DIR>       Where to write (outside the checkout, or under target/)
    --no-build        Use the existing web/pkg/ bundle
    --no-sounds       Leave the real sound pack out

cargo xtask fuzz [--target <NAME>] [--seconds <N> | --execs <N>] [--seed <S>]
    Builds the tested packages' release test build (the `build` step, which makes
    target/release/sasavan-fuzz) and runs the fuzzer: each target (all by default; repeat
    --target or give a comma-separated list; `target/release/sasavan-fuzz --list` names them)
    starts from its seed corpus in crate/fuzz/corpus/<target>/ and mutates it for N seconds
    (default 60) or N executions, deterministically from the seed (default 0). Prints a
    progress line and a table (target, executions, seconds, findings). A panic or an input
    taking over 1 s is a finding, saved in target/fuzz-findings/<target>/ with its message.

cargo xtask bench [--models <INDEX> | --models-dir <DIR>] [--steps <N>] [--no-build]
    Builds the bundle, serves it on a free port and opens it in headless Debian Chromium
    (installed when missing): cold start to first frame and when each of its phases ended
    (script start, wasm instantiated, sound library, pack index, dataset, scene, task sounds),
    wasm instantiate time, total transfer,
    then per policy the median policy step over N steps (default 200), and the median env step
    of the shortest-path agent walking episodes (every step a new pose: a fresh RIR and
    spectrogram). Prints the figures, then one JSON line. --models is an index URL path
    (default models/index.json, or the committed test fixtures when that lists no model);
    --models-dir serves a folder with an index.json (e.g. freshly exported policies) instead.
    --no-build measures the bundle already in web/pkg/ (to compare two builds side by side:
    swap their web/pkg/ contents between runs).
",
        demo = demo_args(&[]).join(" ")
    )
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let code = match args.first().map(String::as_str) {
        None | Some("help" | "-h" | "--help") => {
            print!("{}", help());
            if args.is_empty() {
                2
            } else {
                0
            }
        }
        Some("test") => match parse_test_args(&args[1..]) {
            Ok(TestArgs::List) => {
                for step in STEPS {
                    println!("{:<11} {}", step.name, step.about);
                }
                0
            }
            Ok(TestArgs::Run(selected)) => run_tests(&selected),
            Err(e) => usage_error(&e),
        },
        Some("demo") => {
            let rest = &args[1..];
            let result = if rest.first().map(String::as_str) == Some("--cli") {
                let passthrough = match rest.get(1).map(String::as_str) {
                    Some("--") => &rest[2..],
                    _ => &rest[1..],
                };
                Ctx::new().cargo().args(demo_args(passthrough)).run()
            } else if rest.iter().any(|a| a == "-h" || a == "--help") {
                print!("{}", help());
                std::process::exit(0);
            } else {
                parse_demo_args(rest).and_then(|o| run_demo(&o))
            };
            match result {
                Ok(()) => 0,
                Err(e) => {
                    eprintln!("{} {e:#}", red("error:"));
                    1
                }
            }
        }
        Some("site") => {
            if args[1..].iter().any(|a| a == "-h" || a == "--help") {
                print!("{}", help());
                std::process::exit(0);
            }
            match site::parse_site_args(&args[1..]).and_then(|o| site::run_site(&o)) {
                Ok(_) => 0,
                Err(e) => {
                    eprintln!("{} {e:#}", red("error:"));
                    1
                }
            }
        }
        Some("fuzz") => {
            if args[1..].iter().any(|a| a == "-h" || a == "--help") {
                print!("{}", help());
                std::process::exit(0);
            }
            match parse_fuzz_args(&args[1..]).and_then(|a| steps::run_fuzz(&mut Ctx::new(), &a)) {
                Ok(()) => 0,
                Err(e) => {
                    eprintln!("{} {e:#}", red("error:"));
                    1
                }
            }
        }
        Some("bench") => {
            if args[1..].iter().any(|a| a == "-h" || a == "--help") {
                print!("{}", help());
                std::process::exit(0);
            }
            match parse_bench_args(&args[1..]).and_then(|o| run_bench(&o)) {
                Ok(()) => 0,
                Err(e) => {
                    eprintln!("{} {e:#}", red("error:"));
                    1
                }
            }
        }
        Some(other) => usage_error(&anyhow::anyhow!("unknown command `{other}`")),
    };
    std::process::exit(code);
}

#[derive(Debug, PartialEq)]
struct DemoOptions {
    port: u16,
    build: bool,
}

/// `--flag=value` → (`--flag`, `Some("value")`); anything else → (`arg`, `None`).
fn split_flag(arg: &str) -> (&str, Option<String>) {
    match arg.split_once('=') {
        Some((f, v)) if f.starts_with("--") => (f, Some(v.to_string())),
        _ => (arg, None),
    }
}

/// The port `cargo xtask demo` serves on by default.
const DEMO_PORT: u16 = 8477;

fn parse_demo_args(args: &[String]) -> Result<DemoOptions> {
    let mut o = DemoOptions { port: DEMO_PORT, build: true };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = split_flag(arg);
        match flag {
            "--no-build" => o.build = false,
            "--port" => {
                let Some(v) = inline.or_else(|| it.next().cloned()) else { bail!("`--port` needs a number") };
                o.port = v.parse().map_err(|_| anyhow::anyhow!("`--port {v}`: not a port number (0-65535)"))?;
            }
            _ => {
                bail!("unknown option `{arg}` for `cargo xtask demo` (the CLI evaluation is `cargo xtask demo --cli`)")
            }
        }
    }
    Ok(o)
}

fn run_demo(o: &DemoOptions) -> Result<()> {
    let mut ctx = Ctx::new();
    if o.build {
        // The real sound pack is optional for the page: a failed fetch is reported, not fatal.
        header("fetching the real sound pack (sasavan sounds fetch; skips without apt)");
        if let Err(e) = ctx.cargo().args(["run", "--release", "-p", "sasavan-cli", "--", "sounds", "fetch"]).run() {
            note(&format!("sound pack not fetched ({e:#}); the viewer uses the embedded sounds"));
        }
        header("building the viewer (crate/web → web/pkg)");
        web::build_bundle(&mut ctx)?;
    } else if !ctx.root.join("web/pkg/sasavan_web.js").is_file() {
        bail!("web/pkg/ has no bundle yet; run `cargo xtask demo` without --no-build once");
    }
    let server = serve::Server::bind(o.port, web::mounts(&ctx))?;
    header(&format!("sasavan viewer: {}", server.url()));
    println!("    serving web/, scenes/ and models/ on 127.0.0.1 only; Ctrl-C stops it");
    server.serve_forever();
    Ok(())
}

#[derive(Debug, PartialEq)]
struct BenchOptions {
    models: Option<String>,
    /// A folder with an `index.json` and its policies, served at `/bench-models/`.
    models_dir: Option<PathBuf>,
    steps: u32,
    /// Measure the bundle in `web/pkg/` as it is (for a side-by-side of two builds).
    no_build: bool,
}

fn parse_bench_args(args: &[String]) -> Result<BenchOptions> {
    let mut o = BenchOptions { models: None, models_dir: None, steps: 200, no_build: false };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = split_flag(arg);
        let mut value =
            || inline.clone().or_else(|| it.next().cloned()).ok_or_else(|| anyhow::anyhow!("`{flag}` needs a value"));
        match flag {
            "--models" => o.models = Some(value()?),
            "--no-build" => o.no_build = true,
            "--models-dir" => o.models_dir = Some(PathBuf::from(value()?)),
            "--steps" => {
                let v = value()?;
                o.steps = v.parse().map_err(|_| anyhow::anyhow!("`--steps {v}`: not a number"))?;
            }
            _ => bail!("unknown option `{arg}` for `cargo xtask bench`"),
        }
    }
    Ok(o)
}

/// `cargo xtask fuzz`'s options, passed on to `sasavan-fuzz`.
#[derive(Debug, PartialEq)]
pub struct FuzzArgs {
    pub targets: Vec<String>,
    pub seconds: Option<f64>,
    pub execs: Option<u64>,
    pub seed: u64,
}

fn parse_fuzz_args(args: &[String]) -> Result<FuzzArgs> {
    let mut o = FuzzArgs { targets: Vec::new(), seconds: None, execs: None, seed: 0 };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = split_flag(arg);
        let mut value =
            || inline.clone().or_else(|| it.next().cloned()).ok_or_else(|| anyhow::anyhow!("`{flag}` needs a value"));
        match flag {
            "--target" => {
                o.targets.extend(value()?.split(',').map(str::trim).filter(|t| !t.is_empty()).map(String::from))
            }
            "--seconds" => {
                let v = value()?;
                let s: f64 = v.parse().map_err(|_| anyhow::anyhow!("`--seconds {v}`: not a number"))?;
                if !(s.is_finite() && s >= 0.0) {
                    bail!("`--seconds {v}`: not a duration");
                }
                o.seconds = Some(s);
            }
            "--execs" => {
                let v = value()?;
                o.execs = Some(v.parse().map_err(|_| anyhow::anyhow!("`--execs {v}`: not a count"))?);
            }
            "--seed" => {
                let v = value()?;
                o.seed = v.parse().map_err(|_| anyhow::anyhow!("`--seed {v}`: not a number"))?;
            }
            _ => bail!("unknown option `{arg}` for `cargo xtask fuzz`"),
        }
    }
    if o.seconds.is_some() && o.execs.is_some() {
        bail!("give either --seconds or --execs, not both");
    }
    if o.seconds.is_none() && o.execs.is_none() {
        o.seconds = Some(60.0);
    }
    Ok(o)
}

fn run_bench(o: &BenchOptions) -> Result<()> {
    let mut ctx = Ctx::new();
    tools::check_node()?;
    tools::ensure_chromium(&mut ctx)?;
    let e2e = tools::ensure_e2e_packages(&mut ctx)?;
    if !o.no_build {
        web::build_bundle(&mut ctx)?;
    } else if !ctx.root.join("web/pkg/sasavan_web_bg.wasm").is_file() {
        bail!("--no-build: web/pkg/ holds no bundle; run `cargo xtask bench` once without it");
    }
    let mut mounts = steps::e2e_mounts(&ctx);
    if let Some(dir) = &o.models_dir {
        if !dir.join("index.json").is_file() {
            bail!("--models-dir {}: no index.json there", dir.display());
        }
        mounts.push(serve::Mount::new("bench-models", dir));
    }
    let url = serve::Server::bind(0, mounts)?.spawn();
    let models = match (&o.models, &o.models_dir) {
        (Some(m), _) => m.clone(),
        (None, Some(_)) => "bench-models/index.json".into(),
        (None, None) => steps::default_models_index(&ctx),
    };
    sh::Cmd::new("node")
        .arg(e2e.join("bench.mjs"))
        .arg(&url)
        .args(["--models", &models, "--steps", &o.steps.to_string()])
        .run()
}

fn usage_error(e: &anyhow::Error) -> i32 {
    eprintln!("{} {e:#}\nRun `cargo xtask --help` for usage.", red("error:"));
    2
}

enum TestArgs {
    List,
    /// Indices into `STEPS`, in order.
    Run(Vec<usize>),
}

fn parse_test_args(args: &[String]) -> Result<TestArgs> {
    let mut only: Vec<usize> = Vec::new();
    let mut skip: Vec<usize> = Vec::new();
    let mut skip_wasm = false;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = split_flag(arg);
        match flag {
            "--skip-wasm" => skip_wasm = true,
            "--list" => return Ok(TestArgs::List),
            "-h" | "--help" => {
                print!("{}", help());
                std::process::exit(0);
            }
            "--only" | "--skip" => {
                let Some(value) = inline.or_else(|| it.next().cloned()) else { bail!("`{flag}` needs a step name") };
                let target = if flag == "--only" { &mut only } else { &mut skip };
                for name in value.split(',').map(str::trim).filter(|n| !n.is_empty()) {
                    let Some(i) = STEPS.iter().position(|s| s.name == name) else {
                        let names: Vec<_> = STEPS.iter().map(|s| s.name).collect();
                        bail!("unknown step `{name}`; the steps are: {}", names.join(", "));
                    };
                    target.push(i);
                }
            }
            _ => bail!("unknown option `{arg}` for `cargo xtask test`"),
        }
    }
    let selected: Vec<usize> = (0..STEPS.len())
        .filter(|i| only.is_empty() || only.contains(i))
        .filter(|i| !skip.contains(i))
        .filter(|i| !(skip_wasm && STEPS[*i].wasm))
        .collect();
    if selected.is_empty() {
        bail!("these options select no step");
    }
    Ok(TestArgs::Run(selected))
}

enum Outcome {
    Ok { time: Duration, setup: Duration },
    Failed { time: Duration },
    NotRun,
    Skipped,
}

fn run_tests(selected: &[usize]) -> i32 {
    let start = Instant::now();
    let mut ctx = Ctx::new();
    if sh::is_ci() && std::env::var_os("CARGO_INCREMENTAL").is_none() {
        // A fresh CI clone never reuses incremental state; not writing it is faster.
        std::env::set_var("CARGO_INCREMENTAL", "0");
    }
    let mut outcomes: Vec<Outcome> =
        (0..STEPS.len()).map(|i| if selected.contains(&i) { Outcome::NotRun } else { Outcome::Skipped }).collect();

    // Cheap checks of what xtask cannot install, before anything is built.
    for &i in selected {
        if let Some(preflight) = STEPS[i].preflight {
            if let Err(e) = preflight(&ctx) {
                eprintln!("\n{} step `{}` cannot run: {e:#}", red("error:"), STEPS[i].name);
                return 1;
            }
        }
    }

    let mut failure = None;
    for (n, &i) in selected.iter().enumerate() {
        let step = &STEPS[i];
        header(&format!("[{}/{}] {}: {}", n + 1, selected.len(), step.name, step.about));
        ctx.setup_time = Duration::ZERO;
        let t = Instant::now();
        let result = (step.run)(&mut ctx);
        let time = t.elapsed();
        match result {
            Ok(()) => {
                note(&format!("{} passed in {}", step.name, fmt_duration(time)));
                outcomes[i] = Outcome::Ok { time, setup: ctx.setup_time };
            }
            Err(e) => {
                outcomes[i] = Outcome::Failed { time };
                failure = Some((step, e));
                break;
            }
        }
    }

    header("summary");
    for (step, outcome) in STEPS.iter().zip(&outcomes) {
        let (status, time, extra) = match outcome {
            Outcome::Ok { time, setup } => {
                let extra = if setup.is_zero() {
                    String::new()
                } else {
                    format!("  (of which {} installing tools)", fmt_duration(*setup))
                };
                (green("ok     "), fmt_duration(*time), extra)
            }
            Outcome::Failed { time } => (red("FAILED "), fmt_duration(*time), String::new()),
            Outcome::NotRun => (dim("not run"), String::new(), String::new()),
            Outcome::Skipped => (dim("skipped"), String::new(), String::new()),
        };
        println!("    {:<11} {status} {time:>8}{extra}", step.name);
    }
    println!("    {:<11} {:7} {:>8}", "total", "", fmt_duration(start.elapsed()));

    match failure {
        None => {
            println!("\n{}", bold(&green("all steps passed")));
            0
        }
        Some((step, e)) => {
            eprintln!("\n{} step `{}` failed: {e:#}", red("error:"), step.name);
            eprintln!("{} {}", bold("hint:"), step.hint);
            1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| s.to_string()).collect()
    }

    fn selected(args: &[&str]) -> Vec<&'static str> {
        match parse_test_args(&strings(args)).unwrap() {
            TestArgs::Run(steps) => steps.iter().map(|&i| STEPS[i].name).collect(),
            TestArgs::List => panic!("unexpected --list"),
        }
    }

    #[test]
    fn step_selection() {
        let all: Vec<_> = STEPS.iter().map(|s| s.name).collect();
        assert_eq!(selected(&[]), all);
        assert_eq!(selected(&["--only", "clippy,fmt"]), ["fmt", "clippy"], "--only keeps the step order");
        assert_eq!(selected(&["--only=test"]), ["test"]);
        assert!(!selected(&["--skip-wasm"]).contains(&"wasm-node"));
        assert!(!selected(&["--skip", "fmt"]).contains(&"fmt"));
        assert!(parse_test_args(&strings(&["--only", "nope"])).is_err());
        assert!(parse_test_args(&strings(&["--only", "wasm-node", "--skip-wasm"])).is_err());
        assert!(parse_test_args(&strings(&["--only"])).is_err());
        assert!(parse_test_args(&strings(&["--frobnicate"])).is_err());
    }

    #[test]
    fn step_names_are_unique() {
        for (i, a) in STEPS.iter().enumerate() {
            assert!(STEPS[i + 1..].iter().all(|b| b.name != a.name), "duplicate step {}", a.name);
        }
    }

    #[test]
    fn demo_arguments_replace_defaults() {
        let args = demo_args(&strings(&["--split", "val", "--limit=5"]));
        let line = args.join(" ");
        assert!(line.starts_with("run --release -p sasavan-cli -- eval "));
        assert!(line.contains("--family apartment") && line.contains("--agent all"));
        assert_eq!(args.iter().filter(|a| a.starts_with("--split")).count(), 1);
        assert!(line.ends_with("--split val --limit=5"));
        assert!(demo_args(&strings(&["--agent=random"])).iter().all(|a| a != "all"));
    }

    #[test]
    fn demo_options_parse() {
        assert_eq!(parse_demo_args(&[]).unwrap(), DemoOptions { port: DEMO_PORT, build: true });
        assert_eq!(
            parse_demo_args(&strings(&["--port", "0", "--no-build"])).unwrap(),
            DemoOptions { port: 0, build: false }
        );
        assert_eq!(parse_demo_args(&strings(&["--port=9000"])).unwrap().port, 9000);
        assert!(parse_demo_args(&strings(&["--port", "http"])).is_err());
        assert!(parse_demo_args(&strings(&["--split", "val"])).is_err(), "eval options need --cli");
        assert_eq!(parse_bench_args(&strings(&["--steps=50"])).unwrap().steps, 50);
        assert!(parse_bench_args(&strings(&["--steps"])).is_err());
    }

    #[test]
    fn fuzz_options_parse() {
        let o =
            parse_fuzz_args(&strings(&["--target", "scene_json,onnx_model", "--execs=1000", "--seed", "3"])).unwrap();
        assert_eq!(
            o,
            FuzzArgs { targets: strings(&["scene_json", "onnx_model"]), seconds: None, execs: Some(1000), seed: 3 }
        );
        assert_eq!(parse_fuzz_args(&[]).unwrap().seconds, Some(60.0));
        assert!(parse_fuzz_args(&strings(&["--seconds", "5", "--execs", "5"])).is_err());
        assert!(parse_fuzz_args(&strings(&["--seconds", "-1"])).is_err());
        assert!(parse_fuzz_args(&strings(&["--seed"])).is_err());
        assert!(parse_fuzz_args(&strings(&["--frobnicate"])).is_err());
    }

    #[test]
    fn reads_the_locked_wasm_bindgen_version() {
        let root = Ctx::new().root;
        let version = tools::locked_version(&root, "wasm-bindgen").unwrap();
        assert!(version.split('.').count() == 3, "{version}");
        assert!(tools::locked_version(&root, "no-such-package-xyz").is_err());
    }
}

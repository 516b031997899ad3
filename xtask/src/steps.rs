//! The steps of `cargo xtask test`, cheapest first.
//!
//! To add a step, append a [`Step`] to [`STEPS`] at the place its cost puts it: a name for
//! `--only`/`--skip`, one line for `--help` and the summary, `wasm: true` if `--skip-wasm` should
//! skip it, an optional `preflight` (quick checks of things xtask cannot install, run for every
//! selected step before the first one starts, so a missing browser is reported in seconds, not
//! after the native build), the `run` function (which installs what it needs through
//! `crate::tools`, then runs its commands) and a `hint` printed when it fails.

use crate::tools;
use crate::Ctx;
use anyhow::{bail, Context, Result};

pub struct Step {
    pub name: &'static str,
    pub about: &'static str,
    /// Skipped by `--skip-wasm`.
    pub wasm: bool,
    pub preflight: Option<fn(&Ctx) -> Result<()>>,
    pub run: fn(&mut Ctx) -> Result<()>,
    /// Printed under the error when the step fails.
    pub hint: &'static str,
}

pub const STEPS: &[Step] = &[
    Step {
        name: "fmt",
        about: "cargo fmt --check (tested packages)",
        wasm: false,
        preflight: None,
        run: fmt,
        hint: "run `cargo fmt --all` to reformat, then commit the result",
    },
    Step {
        name: "clippy",
        about: "cargo clippy --release --all-targets -- -D warnings (tested packages)",
        wasm: false,
        preflight: None,
        run: clippy,
        hint: "fix the lints above (warnings are errors); re-run with `cargo xtask test --only clippy`",
    },
    Step {
        name: "build",
        about: "cargo test --release --no-run (tested packages): the binaries the sound-pack and test steps run",
        wasm: false,
        preflight: None,
        run: build,
        hint: "fix the compile error above; re-run with `cargo xtask test --only build`",
    },
    Step {
        name: "sound-pack",
        about: "sasavan sounds fetch (real recorded sounds + measured HRTF into .cache/sound-pack; skips without apt)",
        wasm: false,
        preflight: None,
        run: sound_pack,
        hint: "re-run with `cargo run --release -p sasavan-cli -- sounds fetch`; tests that need the pack skip \
               (with a message) when it is absent",
    },
    Step {
        name: "test",
        about: "cargo test --release (tested packages: native unit, integration and doc tests)",
        wasm: false,
        preflight: None,
        run: test,
        hint:
            "re-run one crate with `cargo test --release -p <crate>`, or this step with `cargo xtask test --only test`",
    },
    Step {
        name: "fuzz",
        about: "every fuzz target of crate/fuzz for a few seconds from its seed corpus; fails on any finding",
        wasm: false,
        preflight: None,
        run: fuzz,
        hint: "the input and its panic message are in target/fuzz-findings/<target>/; re-run with `cargo xtask \
               fuzz --target <target>` (the same seed gives the same inputs) or `cargo xtask test --only fuzz`",
    },
    Step {
        name: "py",
        about: "crate/py (the `sasavan` Python package): fmt, clippy, maturin develop into target/py-venv, pytest \
                (skips without python3)",
        wasm: false,
        preflight: None,
        run: py,
        hint: "re-run with `cargo xtask test --only py`; by hand: `target/py-venv/bin/maturin develop --release -m \
               crate/py/Cargo.toml` then `target/py-venv/bin/python -m pytest crate/py/tests`",
    },
    Step {
        name: "wasm-node",
        about: "cargo test --release -p sasavan-sim --target wasm32-unknown-unknown --test wasm_node (Node)",
        wasm: true,
        preflight: Some(|_| tools::check_node().map(drop)),
        run: wasm_node,
        hint: "re-run with `cargo xtask test --only wasm-node`; a golden-digest mismatch that the native \
               twin (tests/determinism_native.rs) does not show is a native/wasm32 divergence",
    },
    Step {
        name: "web-wasm",
        about: "crate/web, crate/web-3d for wasm32: clippy, and the wasm tests in headless Chromium",
        wasm: true,
        preflight: Some(|_| tools::check_node().map(drop)),
        run: web_wasm,
        hint: "re-run with `cargo xtask test --only web-wasm`; a policy mismatch in Chromium but not natively \
               (tests/policy_native.rs) is a tract native/wasm32 difference beyond the tolerance",
    },
    Step {
        name: "e2e",
        about: "viewer end to end: bundle, server, Playwright in Debian Chromium (screenshots in target/e2e-artifacts)",
        wasm: true,
        preflight: Some(|_| tools::check_node().map(drop)),
        run: e2e,
        hint: "re-run with `cargo xtask test --only e2e` and look at target/e2e-artifacts/*.png; \
               `cargo xtask demo` serves the same page for a look by hand",
    },
];

/// The packages the native steps (fmt, clippy, test) check. The viewer's crates are here too
/// (their pure parts and the native policy check run natively), so that their native build
/// shares one feature set, and one build of tract, with the rest; the `web-wasm` step adds
/// their wasm32 clippy and browser tests.
pub const TESTED_PACKAGES: [&str; 11] = [
    "sasavan-sim",
    "sasavan-vec-env",
    "sasavan-sound-pack",
    "sasavan-results",
    "sasavan-cli",
    "sasavan-policy",
    "sasavan-trainer",
    "sasavan-web",
    "sasavan-web-3d",
    "sasavan-fuzz",
    "xtask",
];

fn package_args() -> Vec<&'static str> {
    TESTED_PACKAGES.iter().flat_map(|p| ["-p", *p]).collect()
}

fn fmt(ctx: &mut Ctx) -> Result<()> {
    tools::ensure_cargo_component(ctx, "rustfmt", "fmt")?;
    let mut cmd = ctx.cargo().args(["fmt"]).args(package_args()).args(["--check"]);
    if !crate::sh::color() {
        // rustfmt colours its diff even when writing to a file or a CI log.
        cmd = cmd.args(["--", "--color", "never"]);
    }
    cmd.run()
}

/// `--release` like the `test` step after it: clippy only checks the dependencies, but it
/// compiles every proc macro and build script (syn, serde_derive, wasm-bindgen's macros, ...),
/// and in the release profile those are the very artifacts `test` then reuses. In the dev
/// profile they are a second set, at opt-level 2 (see [`test`]). Measured on the 2-core machine
/// (`CARGO_INCREMENTAL=0`, loaded): dev clippy on a fresh `target/debug` 796 CPU-s / 444 s wall;
/// `--release` clippy with the release host artifacts in place 275 CPU-s / 151 s.
fn clippy(ctx: &mut Ctx) -> Result<()> {
    tools::ensure_cargo_component(ctx, "clippy", "clippy")?;
    ctx.cargo().args(["clippy", "--release"]).args(package_args()).args(["--all-targets", "--", "-D", "warnings"]).run()
}

/// `--release`, not the dev profile: it builds faster here. The workspace's dev profile sets
/// `[profile.dev.package."*"] opt-level = 2`, which (it outranks `build-override`) also compiles
/// every proc macro and build script (syn, serde_derive, ...) optimised, while the release
/// profile keeps those at opt-level 0. Measured on the 2-core machine (fresh target dir,
/// `CARGO_INCREMENTAL=0`, shared and loaded, so CPU seconds matter more than wall seconds):
/// `cargo test -p sasavan-sim` took 219 s CPU / 304 s wall in dev and 122 s / 206 s in release;
/// the wasm32 test 191 s / 244 s in dev and 80 s / 131 s in release. The tests run faster
/// too, and release artifacts are shared with `cargo xtask demo` and between the native and
/// wasm32 steps (host proc macros). Cost: no debug assertions or overflow checks in tests;
/// no test relies on them (no `should_panic` on a `debug_assert!`).
fn test(ctx: &mut Ctx) -> Result<()> {
    ctx.cargo().args(["test", "--release"]).args(package_args()).run()
}

/// Compiles what `test` runs, and the `sasavan` binary with it (sasavan-cli's integration tests
/// need it), in the one feature set of all tested packages with their dev-dependencies. The
/// sound-pack step used to `cargo run -p sasavan-cli`, whose smaller feature set made cargo build
/// the CLI and a dozen of its dependencies (sim, symphonia, serde_json, clap, tiny-skia, ...) a
/// second time for the test step.
fn build(ctx: &mut Ctx) -> Result<()> {
    ctx.cargo().args(["test", "--release", "--no-run"]).args(package_args()).run()
}

/// Fetches the real sound pack before the tests, so the tests that need it run (they skip
/// without it). Idempotent: about 25 s cold (288 MB of .debs), a few ms when the cache is up to
/// date; on a machine without apt it prints why and succeeds. Runs the binary [`build`] made
/// (building it first when this step runs alone; a no-op after `build`).
fn sound_pack(ctx: &mut Ctx) -> Result<()> {
    build(ctx)?;
    let sasavan = crate::web::target_dir(ctx).join("release").join(tools::exe("sasavan"));
    crate::sh::Cmd::new(&sasavan).args(["sounds", "fetch"]).dir(&ctx.root).run()
}

/// Seconds each fuzz target runs in the `fuzz` step: 12 targets (with the trainer's two) take
/// under 60 s on the 2-core machine, beside the binary [`build`] already made.
const FUZZ_STEP_SECONDS: f64 = 4.0;

/// Every fuzz target for [`FUZZ_STEP_SECONDS`] from its seeds, a fixed mutation seed (so a
/// failure reproduces), failing on any finding. Runs the binary [`build`] made: sasavan-fuzz is
/// in [`TESTED_PACKAGES`] and its integration test makes cargo build it in the tested build's
/// feature set (building it alone would resolve other features and rebuild part of burn).
fn fuzz(ctx: &mut Ctx) -> Result<()> {
    let args = crate::FuzzArgs { targets: Vec::new(), seconds: Some(FUZZ_STEP_SECONDS), execs: None, seed: 0 };
    run_fuzz(ctx, &args)
}

/// `cargo xtask fuzz`: the [`build`] step, then `target/release/sasavan-fuzz` with `args`.
pub fn run_fuzz(ctx: &mut Ctx, args: &crate::FuzzArgs) -> Result<()> {
    build(ctx)?;
    let bin = crate::web::target_dir(ctx).join("release").join(tools::exe("sasavan-fuzz"));
    let mut cmd = crate::sh::Cmd::new(&bin).dir(&ctx.root).args(["--seed", &args.seed.to_string()]);
    if !args.targets.is_empty() {
        cmd = cmd.args(["--target", &args.targets.join(",")]);
    }
    if let Some(s) = args.seconds {
        cmd = cmd.args(["--seconds", &s.to_string()]);
    }
    if let Some(n) = args.execs {
        cmd = cmd.args(["--execs", &n.to_string()]);
    }
    cmd.run().context("fuzzing found a crash or a slow input (see the table above)")
}

/// The Python package: its crate is a workspace member but not in [`TESTED_PACKAGES`] (its
/// pyo3 and numpy would change the tested packages' feature set, and a Rust test binary would
/// have to link libpython), so it is formatted and linted here, built by maturin into the
/// step's venv (sharing `target/`) and tested with pytest. Skips, saying so, without python3.
fn py(ctx: &mut Ctx) -> Result<()> {
    let Some(python) = tools::find_python3() else {
        crate::sh::note(
            "python3 was not found on PATH: the py step is skipped (install CPython 3.9+ to test crate/py)",
        );
        return Ok(());
    };
    let mut fmt = ctx.cargo().args(["fmt", "-p", PY_PACKAGE, "--check"]);
    if !crate::sh::color() {
        fmt = fmt.args(["--", "--color", "never"]);
    }
    fmt.run()?;
    check_py_feature_alignment(ctx)?;
    ctx.cargo().args(["clippy", "--release", "-p", PY_PACKAGE, "--all-targets", "--", "-D", "warnings"]).run()?;
    let venv = tools::ensure_py_venv(ctx, &python, &ctx.root.join("crate/py/requirements-test.txt"))?;
    venv.command("maturin").args(["develop", "--release", "-m", "crate/py/Cargo.toml"]).dir(&ctx.root).run()?;
    venv.command("python").args(["-m", "pytest", "crate/py/tests", "-q"]).dir(&ctx.root).run()
}

/// The Python bindings' package (crate/py).
const PY_PACKAGE: &str = "sasavan-py";

/// Fails when a dependency that crate/py shares with the tested packages gets other features
/// when crate/py is built alone (as maturin builds it) than in the tested packages' `cargo
/// test` build. Cargo would then compile it, and everything above it (tract, the simulator),
/// a second time: about 9 minutes of the 2-core CI. crate/py/Cargo.toml lists the shared
/// dependencies with the tested build's features; this says which line to add or change.
fn check_py_feature_alignment(ctx: &mut Ctx) -> Result<()> {
    // Target-side units (no build scripts, no proc macros), then every unit: a proc macro's
    // features change the hashes of everything that uses it, so the host side counts too.
    let mut drift = Vec::new();
    for (edges_tested, edges_py) in
        [("normal,dev,no-proc-macro", "normal,no-proc-macro"), ("normal,build,dev", "normal,build")]
    {
        let tested = feature_lines(ctx, &package_args(), edges_tested)?;
        let py = feature_lines(ctx, &["-p", PY_PACKAGE], edges_py)?;
        for (package, features) in &py {
            let Some(in_tested) = tested.get(package) else { continue };
            for f in features.difference(in_tested) {
                let had = in_tested.iter().map(|f| format!("[{f}]")).collect::<Vec<_>>().join(" or ");
                drift.push(format!("  {package}: [{f}] alone, {had} in the tested build"));
            }
        }
    }
    drift.sort();
    drift.dedup();
    if drift.is_empty() {
        return Ok(());
    }
    bail!(
        "crate/py alone resolves other features than the tested packages for:\n{}\n\
         maturin would rebuild these and all that depends on them; add or update their lines in \
         crate/py/Cargo.toml's feature-alignment block (host-side ones, such as syn, under \
         [build-dependencies])",
        drift.join("\n")
    )
}

/// `cargo tree`'s packages (`name vX.Y.Z`) with the feature sets they are built with (a
/// package built for the host and the target with different features has two).
fn feature_lines(
    ctx: &Ctx,
    packages: &[&str],
    edges: &str,
) -> Result<std::collections::BTreeMap<String, std::collections::BTreeSet<String>>> {
    let cmd = ctx.cargo().args(["tree", "--prefix", "none", "-f", "{p}|{f}", "-e", edges]).args(packages);
    let out = cmd.probe().with_context(|| format!("`{}` failed", cmd.display()))?;
    let mut map: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> = Default::default();
    for line in out.lines() {
        let line = line.trim_end_matches(" (*)");
        let Some((package, features)) = line.split_once('|') else { continue };
        // `{p}` is `name vX.Y.Z` plus ` (path)` or ` (proc-macro)` for some.
        let package = package.split(" (").next().unwrap_or(package).trim().to_string();
        map.entry(package).or_default().insert(features.trim().to_string());
    }
    Ok(map)
}

fn wasm_node(ctx: &mut Ctx) -> Result<()> {
    tools::ensure_wasm_target(ctx)?;
    let node = tools::check_node()?;
    crate::sh::note(&format!("node {node}"));
    tools::ensure_wasm_bindgen(ctx)?;
    ctx.cargo()
        .args(["test", "--release", "-p", "sasavan-sim", "--target", tools::WASM_TARGET, "--test", "wasm_node"])
        .run()
}

/// The wasm32 side of crate/web and crate/web-3d (their native fmt, clippy and tests run in the
/// native steps): clippy for wasm32, the target they exist for, and the browser tests. One
/// cargo call per package, as for the bundle, so sasavan-web is checked without the 3D
/// module's wgpu view.
fn web_wasm(ctx: &mut Ctx) -> Result<()> {
    tools::ensure_wasm_target(ctx)?;
    tools::ensure_wasm_bindgen(ctx)?;
    tools::ensure_chromium(ctx)?;
    let (web, web_3d) = (crate::web::WEB_PACKAGE, crate::web::WEB_3D_PACKAGE);
    for package in [web, web_3d] {
        ctx.cargo()
            .args(["clippy", "--release", "-p", package, "--all-targets", "--target", tools::WASM_TARGET])
            .args(["--", "-D", "warnings"])
            .run()?;
    }
    let webdriver = ctx.root.join("crate/web/webdriver.json");
    let mut browser_tests = vec![(web, "browser")];
    if crate::web::VIEW3D {
        browser_tests.push((web_3d, "view3d_browser"));
    }
    for (package, test) in browser_tests {
        ctx.cargo()
            .args(["test", "--release", "-p", package, "--target", tools::WASM_TARGET, "--test", test])
            .env("CHROMEDRIVER", "/usr/bin/chromedriver")
            .env("WASM_BINDGEN_TEST_WEBDRIVER_JSON", &webdriver)
            .env("WASM_BINDGEN_TEST_TIMEOUT", "300")
            .run()?;
    }
    Ok(())
}

/// What the tests serve: the demo's mounts plus the viewer's test fixtures at `/fixtures/`.
pub fn e2e_mounts(ctx: &Ctx) -> Vec<crate::serve::Mount> {
    let mut m = crate::web::mounts(ctx);
    m.push(crate::serve::Mount::new("fixtures", ctx.root.join("crate/web/tests/fixtures")));
    m
}

/// `models/index.json` when it lists a model, else the committed fixtures' index.
pub fn default_models_index(ctx: &Ctx) -> String {
    let real = std::fs::read_to_string(ctx.root.join("models/index.json")).unwrap_or_default();
    if real.contains("\"onnx\"") {
        "models/index.json".into()
    } else {
        "fixtures/index.json".into()
    }
}

fn e2e(ctx: &mut Ctx) -> Result<()> {
    tools::check_node()?;
    tools::ensure_chromium(ctx)?;
    let dir = tools::ensure_e2e_packages(ctx)?;
    crate::web::build_bundle(ctx)?;
    let url = crate::serve::Server::bind(0, e2e_mounts(ctx))?.spawn();
    crate::sh::note(&format!("serving the viewer for the test at {url}"));
    crate::sh::Cmd::new("node")
        .arg(dir.join("viewer.test.mjs"))
        .arg(&url)
        .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
        .run()?;
    // A policy trained and exported by PyTorch (the Python example's fixture), loaded from disk.
    crate::sh::Cmd::new("node")
        .arg(dir.join("torch_policy.test.mjs"))
        .arg(&url)
        .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
        .run()?;
    // An AV-WaN policy loaded from disk: its waypoints played out, its maps and marks.
    crate::sh::Cmd::new("node")
        .arg(dir.join("waypoint.test.mjs"))
        .arg(&url)
        .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
        .run()?;
    // The exports: runs as eval --out JSON, the map as PNG, a WebM recording.
    crate::sh::Cmd::new("node")
        .arg(dir.join("export.test.mjs"))
        .arg(&url)
        .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
        .run()?;
    // Walking by hand, the shared link and the heat map, on the fixtures too.
    crate::sh::Cmd::new("node")
        .arg(dir.join("session.test.mjs"))
        .arg(&url)
        .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
        .run()?;
    // The shipped models (and the real sound pack when fetched); skipped while models/ lists
    // none, the fixture run above then being the only one.
    let models = default_models_index(ctx);
    if models == "models/index.json" {
        crate::sh::Cmd::new("node")
            .arg(dir.join("models.test.mjs"))
            .arg(&url)
            .args(["--models", &models])
            .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
            .run()?;
    } else {
        crate::sh::note("models/index.json lists no model: the shipped-models e2e is skipped");
    }
    // The static site (`cargo xtask site`) served under a sub-path, as a static host would, and
    // its embed mode.
    let sasavan = crate::web::target_dir(ctx).join("release").join(tools::exe("sasavan"));
    let cli = if sasavan.is_file() { crate::site::Cli::Binary(sasavan) } else { crate::site::Cli::CargoRun };
    let site = crate::site::write_site(ctx, &crate::web::target_dir(ctx).join("e2e-site"), Some(cli))?;
    let site_url = crate::serve::Server::bind(0, vec![crate::serve::Mount::new("demo/site", site)])?.spawn();
    crate::sh::Cmd::new("node")
        .arg(dir.join("site.test.mjs"))
        .arg(format!("{site_url}demo/site/"))
        .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
        .run()?;
    if crate::web::VIEW3D {
        crate::sh::Cmd::new("node")
            .arg(dir.join("view3d.test.mjs"))
            .arg(&url)
            .env("E2E_ARTIFACTS", ctx.root.join("target/e2e-artifacts"))
            .run()?;
    }
    Ok(())
}

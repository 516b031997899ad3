//! Tools the steps need, installed when missing so that a fresh clone on a fresh machine works:
//! rustup components, the wasm32 target, `wasm-bindgen-test-runner` at the exact version of
//! `wasm-bindgen` in `Cargo.lock`, and a check for Node.js (which xtask cannot install).
//!
//! Each `ensure_*` is idempotent and cheap when the tool is already there, so any number of
//! steps may call it.

use crate::sh::{note, Cmd};
use crate::Ctx;
use anyhow::{bail, Context, Result};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub const WASM_TARGET: &str = "wasm32-unknown-unknown";

/// A rustup component (`rustfmt`, `clippy`) that answers `cargo <sub> --version`.
pub fn ensure_cargo_component(ctx: &mut Ctx, component: &str, subcommand: &str) -> Result<()> {
    if ctx.cargo().arg(subcommand).arg("--version").probe().is_some() {
        return Ok(());
    }
    note(&format!("`cargo {subcommand}` is missing; installing the rustup component `{component}`"));
    ctx.timed_setup(|| Cmd::new("rustup").args(["component", "add", component]).run())
        .with_context(|| format!("could not install `{component}`; install it with `rustup component add {component}`"))
}

/// The wasm32 standard library of the toolchain cargo uses (`rustup target add` when missing).
pub fn ensure_wasm_target(ctx: &mut Ctx) -> Result<()> {
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let sysroot = Cmd::new(&rustc)
        .args(["--print", "sysroot"])
        .probe()
        .context("`rustc --print sysroot` failed; is a Rust toolchain installed?")?;
    let lib = Path::new(&sysroot).join("lib/rustlib").join(WASM_TARGET);
    if lib.is_dir() {
        return Ok(());
    }
    note(&format!("the `{WASM_TARGET}` target is not installed; adding it with rustup"));
    ctx.timed_setup(|| Cmd::new("rustup").args(["target", "add", WASM_TARGET]).run())
        .with_context(|| format!("could not add the `{WASM_TARGET}` target; run `rustup target add {WASM_TARGET}`"))
}

/// Node.js on `PATH`; wasm-bindgen-test runs the non-browser wasm tests in it.
pub fn check_node() -> Result<String> {
    let Some(version) = Cmd::new("node").arg("--version").probe() else {
        bail!(
            "`node` was not found on PATH. The wasm32 tests run in Node.js (version 18 or later, \
             tested with 20): install it (Debian: `apt-get install nodejs`, or from \
             https://nodejs.org) or skip these steps with `cargo xtask test --skip-wasm`"
        );
    };
    let major = version.trim_start_matches('v').split('.').next().and_then(|m| m.parse::<u32>().ok());
    if major.is_some_and(|m| m < 18) {
        note(&format!("warning: node {version} is old; the wasm tests are run with Node 18+ (tested with 20)"));
    }
    Ok(version)
}

/// The version of `package` locked in `Cargo.lock`.
pub fn locked_version(root: &Path, package: &str) -> Result<String> {
    let path = root.join("Cargo.lock");
    let lock = std::fs::read_to_string(&path).with_context(|| format!("could not read {}", path.display()))?;
    let mut versions = Vec::new();
    let mut name = None;
    for line in lock.lines().map(str::trim) {
        if line == "[[package]]" {
            name = None;
        } else if let Some(v) = line.strip_prefix("name = ") {
            name = Some(v.trim_matches('"').to_string());
        } else if let Some(v) = line.strip_prefix("version = ") {
            if name.as_deref() == Some(package) {
                versions.push(v.trim_matches('"').to_string());
            }
        }
    }
    match versions.as_slice() {
        [one] => Ok(one.clone()),
        [] => bail!("`{package}` is not in {}", path.display()),
        many => bail!("{} locks several versions of `{package}` ({}); keep one", path.display(), many.join(", ")),
    }
}

/// `wasm-bindgen-test-runner` (and `wasm-bindgen`) at exactly the locked `wasm-bindgen` version.
///
/// The CLI and the `wasm-bindgen` library must match to the patch version. Looks on `PATH`, then
/// in cargo's bin dir; otherwise builds it with `cargo install wasm-bindgen-cli --version X` (no
/// `--locked`: the locked `webpki-roots` of 0.2.130 is not in every index). Only the two binaries
/// used, and without the default `rustls-tls` feature: the runner talks plain HTTP to a local
/// ChromeDriver, and rustls with its crypto was a quarter of the build (measured on the 2-core
/// machine, loaded: 504 CPU-s / 298 s wall with defaults, 384 CPU-s / 230 s without). Then puts
/// its directory first on `PATH` and points cargo's wasm32 runner at it, so every later command
/// (cargo's runner, wasm-pack) finds this exact version.
pub fn ensure_wasm_bindgen(ctx: &mut Ctx) -> Result<PathBuf> {
    if let Some(runner) = &ctx.wasm_bindgen_runner {
        return Ok(runner.clone());
    }
    let version = locked_version(&ctx.root, "wasm-bindgen")?;
    let runner = match find_wasm_bindgen(&version) {
        Some(runner) => runner,
        None => {
            let found = Cmd::new("wasm-bindgen").arg("--version").probe();
            note(&format!(
                "need wasm-bindgen-cli {version} (the wasm-bindgen version in Cargo.lock), found {}; installing it",
                found.as_deref().unwrap_or("none")
            ));
            let root = cargo_home()?;
            ctx.timed_setup(|| {
                ctx_cargo_install(&root, &version).run().context(
                    "could not build wasm-bindgen-cli; it needs crates.io and a C toolchain (cc) for its dependencies",
                )
            })?;
            find_wasm_bindgen(&version).with_context(|| {
                format!(
                    "installed wasm-bindgen-cli {version} but no matching wasm-bindgen-test-runner found in {}/bin",
                    root.display()
                )
            })?
        }
    };
    let dir = runner.parent().expect("a file in a directory").to_path_buf();
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut dirs = vec![dir];
    dirs.extend(std::env::split_paths(&path));
    let joined = std::env::join_paths(dirs).context("PATH contains an invalid entry")?;
    // xtask is single-threaded; children inherit these.
    std::env::set_var("PATH", joined);
    std::env::set_var("CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER", &runner);
    note(&format!("using wasm-bindgen-test-runner {version} at {}", runner.display()));
    ctx.wasm_bindgen_runner = Some(runner.clone());
    Ok(runner)
}

fn ctx_cargo_install(root: &Path, version: &str) -> Cmd {
    Cmd::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
        .args(["install", "wasm-bindgen-cli", "--version", version, "--no-default-features"])
        .args(["--bin", "wasm-bindgen", "--bin", "wasm-bindgen-test-runner", "--root"])
        .arg(root)
}

/// A `wasm-bindgen-test-runner` whose `wasm-bindgen` sibling and itself both report `version`.
fn find_wasm_bindgen(version: &str) -> Option<PathBuf> {
    let mut dirs: Vec<PathBuf> =
        std::env::var_os("PATH").map(|p| std::env::split_paths(&p).collect()).unwrap_or_default();
    if let Ok(home) = cargo_home() {
        dirs.push(home.join("bin"));
    }
    dirs.into_iter().find_map(|dir| {
        let runner = dir.join(exe("wasm-bindgen-test-runner"));
        let bindgen = dir.join(exe("wasm-bindgen"));
        let ok = |bin: &Path, name: &str| {
            bin.is_file() && Cmd::new(bin).arg("--version").probe().as_deref() == Some(&format!("{name} {version}"))
        };
        (ok(&runner, "wasm-bindgen-test-runner") && ok(&bindgen, "wasm-bindgen")).then_some(runner)
    })
}

/// `name` with the platform's executable suffix.
pub fn exe(name: &str) -> OsString {
    format!("{name}{}", std::env::consts::EXE_SUFFIX).into()
}

/// `$CARGO_HOME`, by default `~/.cargo`: where `cargo install` puts binaries (in `bin/`).
fn cargo_home() -> Result<PathBuf> {
    if let Some(home) = std::env::var_os("CARGO_HOME") {
        return Ok(PathBuf::from(home));
    }
    let home = std::env::var_os("HOME")
        .or_else(|| std::env::var_os("USERPROFILE"))
        .context("neither CARGO_HOME nor HOME is set")?;
    Ok(PathBuf::from(home).join(".cargo"))
}

/// Time spent installing tools inside a step, reported apart in the summary.
impl Ctx {
    pub fn timed_setup<T>(&mut self, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let start = Instant::now();
        let out = f();
        self.setup_time += start.elapsed();
        out
    }
}

/// Debian's Chromium and ChromeDriver, for the browser tests (`/usr/bin/chromium`,
/// `/usr/bin/chromedriver`). Installed with `apt-get` when missing; that needs root, which CI
/// has (about 20 s and 520 MB). Never a browser downloaded by a test tool.
pub fn ensure_chromium(ctx: &mut Ctx) -> Result<PathBuf> {
    let chromium = PathBuf::from("/usr/bin/chromium");
    let driver = PathBuf::from("/usr/bin/chromedriver");
    if chromium.is_file() && driver.is_file() {
        return Ok(chromium);
    }
    let root = Cmd::new("id").arg("-u").probe().as_deref() == Some("0");
    if !root || Cmd::new("apt-get").arg("--version").probe().is_none() {
        bail!(
            "Chromium and ChromeDriver are missing and xtask cannot install them here (needs root and apt-get). \
             Install Debian's `chromium` and `chromium-driver` (`sudo apt-get install chromium chromium-driver`), \
             or skip the browser steps with `cargo xtask test --skip-wasm`"
        );
    }
    note("Chromium is missing; installing Debian's chromium and chromium-driver with apt-get");
    ctx.timed_setup(|| {
        Cmd::new("apt-get").arg("update").run()?;
        Cmd::new("apt-get")
            .args(["install", "-y", "chromium", "chromium-driver"])
            .env("DEBIAN_FRONTEND", "noninteractive")
            .run()
    })
    .context("could not install chromium and chromium-driver with apt-get")?;
    Ok(chromium)
}

/// The npm packages of `tests/e2e` (playwright-core, exactly as locked), via `npm ci` when
/// `node_modules` is missing or older than the lock file.
pub fn ensure_e2e_packages(ctx: &mut Ctx) -> Result<PathBuf> {
    let dir = ctx.root.join("tests/e2e");
    let installed = dir.join("node_modules/playwright-core/package.json");
    let lock = dir.join("package-lock.json");
    let fresh = match (std::fs::metadata(&installed), std::fs::metadata(&lock)) {
        (Ok(i), Ok(l)) => i.modified().ok() >= l.modified().ok(),
        _ => false,
    };
    if !fresh {
        if Cmd::new("npm").arg("--version").probe().is_none() {
            bail!("`npm` was not found on PATH; it comes with Node.js (Debian: `apt-get install npm`)");
        }
        note("installing the e2e test's npm packages (playwright-core; no browser download)");
        ctx.timed_setup(|| {
            Cmd::new("npm")
                .args(["ci", "--no-audit", "--no-fund"])
                .env("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1")
                .dir(&dir)
                .run()
        })?;
    }
    Ok(dir)
}

/// `python3` (or, where only that name exists, `python` that is version 3) on PATH.
pub fn find_python3() -> Option<PathBuf> {
    ["python3", "python"].into_iter().find_map(|name| {
        let version = Cmd::new(name).arg("--version").probe()?;
        version.starts_with("Python 3.").then(|| PathBuf::from(name))
    })
}

/// A Python virtual environment: its folder, and its commands with `VIRTUAL_ENV` set and its
/// scripts first on `PATH` (maturin installs into the env that `VIRTUAL_ENV` names).
pub struct Venv {
    pub dir: PathBuf,
}

impl Venv {
    fn bin_dir(&self) -> PathBuf {
        self.dir.join(if cfg!(windows) { "Scripts" } else { "bin" })
    }

    /// One of the env's scripts (`python`, `pip`, `maturin`).
    pub fn command(&self, script: &str) -> Cmd {
        let path = std::env::var_os("PATH").unwrap_or_default();
        let mut dirs = vec![self.bin_dir()];
        dirs.extend(std::env::split_paths(&path));
        let joined = std::env::join_paths(dirs).unwrap_or(path);
        Cmd::new(self.bin_dir().join(exe(script))).env("VIRTUAL_ENV", &self.dir).env("PATH", joined)
    }
}

/// `target/py-venv` with exactly the packages of `requirements` (a pinned pip requirements
/// file): created with `python -m venv` when missing, and `pip install -r` again whenever the
/// requirements differ from the copy kept in the venv after the last install.
pub fn ensure_py_venv(ctx: &mut Ctx, python: &Path, requirements: &Path) -> Result<Venv> {
    let venv = Venv { dir: crate::web::target_dir(ctx).join("py-venv") };
    if !venv.bin_dir().join(exe("python")).is_file() {
        note(&format!("creating the Python venv {}", venv.dir.display()));
        ctx.timed_setup(|| Cmd::new(python).args(["-m", "venv"]).arg(&venv.dir).run()).context(
            "could not create a Python venv (Debian: `apt-get install python3-venv`); or skip this step with \
             `cargo xtask test --skip py`",
        )?;
    }
    let wanted =
        std::fs::read_to_string(requirements).with_context(|| format!("could not read {}", requirements.display()))?;
    let installed_copy = venv.dir.join("installed-requirements.txt");
    if std::fs::read_to_string(&installed_copy).ok().as_deref() != Some(wanted.as_str()) {
        note(&format!("installing the packages of {} into the venv", requirements.display()));
        ctx.timed_setup(|| {
            venv.command("python")
                .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"])
                .arg(requirements)
                .run()
        })
        .context("pip could not install the test requirements (it needs PyPI)")?;
        std::fs::write(&installed_copy, wanted)
            .with_context(|| format!("could not write {}", installed_copy.display()))?;
    }
    Ok(venv)
}

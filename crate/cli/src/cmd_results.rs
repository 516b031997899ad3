//! `sasavan results`: the two-step pipeline behind `docs/RESULTS.md` (issue 6).
//!
//! 1. `collect` (slow) evaluates the models, the built-in agents and the training runs'
//!    checkpoints and writes `docs/results/*.json`. Evaluating policies needs the trainer, so it
//!    runs `sasavan-train results collect` (see `cmd_train` for why the CLI never builds burn).
//! 2. `render` (fast, no evaluation) reads those files and writes `docs/RESULTS.md` and
//!    `docs/figures/results-*.png`; `render --check` fails when the committed docs differ from
//!    what the files render, so the doc cannot drift from its data (a test runs it).

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use sasavan_results::analysis::ResultsData;
use sasavan_results::figures::SceneCache;
use sasavan_results::{CONSISTENCY_FILE, EVALUATIONS_FILE, LEARNING_CURVES_FILE, TRAJECTORIES_FILE};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct ResultsArgs {
    #[command(subcommand)]
    command: ResultsCommand,
}

#[derive(Subcommand)]
enum ResultsCommand {
    /// Evaluate the --run folders' checkpoints (selected on validation within --budget-updates),
    /// the built-in agents and the learning curves; write docs/results/*.json (slow: minutes to
    /// hours, with progress lines; finished runs are cached in docs/results/cache/). Runs
    /// `sasavan-train results collect`; see `sasavan results collect --help`.
    #[command(disable_help_flag = true, after_help = crate::cmd_train::DELEGATION_NOTE)]
    Collect {
        /// Arguments for `sasavan-train results collect`, e.g. `--episodes 100 --budget-updates 250
        /// --run runs/av_nav_cpu_union --run runs/sa2_av_nav_cpu_union`, `--only evaluations`, `--help`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, num_args = 0..)]
        args: Vec<OsString>,
    },
    /// Write docs/RESULTS.md and docs/figures/results-*.png from docs/results/*.json (fast,
    /// deterministic, no evaluation). With --check, write nothing and fail if they differ.
    Render(RenderArgs),
}

#[derive(Args)]
pub struct RenderArgs {
    /// Folder of the results files (evaluations.json is required; learning_curves.json,
    /// trajectories.json and consistency.json are drawn when present, and a PREFACE.md goes under
    /// the doc's title: what sets a further results set apart, e.g. `docs/<name>/results/`).
    #[arg(long)]
    results: Option<PathBuf>,
    /// The Markdown file to write (default: docs/RESULTS.md).
    #[arg(long)]
    doc: Option<PathBuf>,
    /// Folder of the figures, referenced from the doc as `figures/…` (default: docs/figures).
    #[arg(long)]
    figures: Option<PathBuf>,
    /// Write nothing; fail, naming the files, if the doc or a figure differs from what the
    /// results render (or a stale results-*.png is left over).
    #[arg(long)]
    check: bool,
}

pub fn run(args: ResultsArgs) -> Result<()> {
    match args.command {
        ResultsCommand::Collect { args } => {
            let mut all = vec![OsString::from("collect")];
            all.extend(args);
            crate::cmd_train::delegate("results", all)
        }
        ResultsCommand::Render(r) => render_command(r),
    }
}

/// The repository's `docs/` folder: `./docs` if there is one, else the one next to the
/// workspace this binary was built from.
pub fn docs_root() -> PathBuf {
    let local = PathBuf::from("docs");
    if local.is_dir() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs")
}

/// The results set's preface, put under the doc's title when present.
pub const PREFACE_FILE: &str = "PREFACE.md";

/// Reads the results files of `dir`; only the evaluations are required. `render_args` are the
/// `render` arguments that write this doc (empty for the main doc).
pub fn load(dir: &Path, render_args: String) -> Result<ResultsData> {
    let preface_path = dir.join(PREFACE_FILE);
    let preface = match std::fs::read_to_string(&preface_path) {
        Ok(text) => Some(text),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(e).with_context(|| format!("reading {}", preface_path.display())),
    };
    Ok(ResultsData {
        folder: repo_relative(dir),
        render_args,
        preface,
        evaluations: sasavan_results::read(dir, EVALUATIONS_FILE)?,
        curves: sasavan_results::read_optional(dir, LEARNING_CURVES_FILE)?,
        trajectories: sasavan_results::read_optional(dir, TRAJECTORIES_FILE)?,
        consistency: sasavan_results::read_optional(dir, CONSISTENCY_FILE)?,
    })
}

/// `path` as the docs name it: relative to the repository (the folder above `docs/`) when it is
/// inside it, so the doc reads the same wherever `render` runs from.
fn repo_relative(path: &Path) -> String {
    let repo = docs_root().join("..");
    // A doc not written yet: its folder's real path, then its name.
    let real = path.canonicalize().or_else(|e| match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) => parent.canonicalize().map(|p| p.join(name)),
        _ => Err(e),
    });
    match (real, repo.canonicalize()) {
        (Ok(p), Ok(r)) => match p.strip_prefix(&r) {
            Ok(rel) => rel.display().to_string(),
            Err(_) => p.display().to_string(),
        },
        _ => path.display().to_string(),
    }
}

/// The doc and its figures, rendered in memory.
pub struct Rendered {
    pub doc: String,
    /// (file name under the figures folder, PNG bytes).
    pub figures: Vec<(String, Vec<u8>)>,
}

pub fn render(data: &ResultsData) -> Result<Rendered> {
    // The figures crate reads no files: the scenes come from the repository's scenes/.
    let mut scenes = SceneCache::new(|family, split, scene_id| {
        crate::data::check_family_split(family, split)
            .and_then(|()| {
                let path = crate::data::scenes_root().join(family).join(split).join(format!("{scene_id}.json"));
                crate::data::load_scene(&path)
            })
            .map_err(|e| format!("{e:#}"))
    });
    let figures = sasavan_results::figures::draw_all(data, &mut scenes)?;
    let names: Vec<String> = figures.iter().map(|(n, _)| n.clone()).collect();
    Ok(Rendered { doc: sasavan_results::doc::markdown(data, &names), figures })
}

/// The figure files of ours already in `dir` (`results-*.png`), sorted.
fn existing_figures(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
                .filter(|n| n.starts_with("results-") && n.ends_with(".png"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The files whose content differs from `rendered` (missing, different, or stale figures).
pub fn out_of_date(rendered: &Rendered, doc: &Path, figures_dir: &Path) -> Vec<String> {
    let mut stale = Vec::new();
    if std::fs::read_to_string(doc).ok().as_deref() != Some(rendered.doc.as_str()) {
        stale.push(doc.display().to_string());
    }
    for (name, bytes) in &rendered.figures {
        let path = figures_dir.join(name);
        if std::fs::read(&path).ok().as_deref() != Some(bytes.as_slice()) {
            stale.push(path.display().to_string());
        }
    }
    for name in existing_figures(figures_dir) {
        if rendered.figures.iter().all(|(n, _)| *n != name) {
            stale.push(format!("{} (no longer rendered)", figures_dir.join(name).display()));
        }
    }
    stale
}

fn render_command(args: RenderArgs) -> Result<()> {
    let docs = docs_root();
    let mut render_args = String::new();
    let defaults = [docs.join("results"), docs.join("RESULTS.md"), docs.join("figures")];
    for ((flag, given), default) in
        [("--results", &args.results), ("--doc", &args.doc), ("--figures", &args.figures)].into_iter().zip(&defaults)
    {
        if let Some(path) = given.as_ref().map(|p| repo_relative(p)).filter(|p| *p != repo_relative(default)) {
            render_args.push_str(&format!(" {flag} {path}"));
        }
    }
    let results = args.results.unwrap_or_else(|| docs.join("results"));
    let doc = args.doc.unwrap_or_else(|| docs.join("RESULTS.md"));
    let figures_dir = args.figures.unwrap_or_else(|| docs.join("figures"));
    let data = load(&results, render_args)?;
    let rendered = render(&data)?;
    if args.check {
        let stale = out_of_date(&rendered, &doc, &figures_dir);
        if !stale.is_empty() {
            bail!(
                "the results docs are out of date with {}: {} differ; run `sasavan results render` and commit the \
                 result",
                results.display(),
                stale.join(", ")
            );
        }
        say!("{} and {} figures match {}", doc.display(), rendered.figures.len(), results.display());
        return Ok(());
    }
    crate::output::write_atomic(&doc, rendered.doc.as_bytes())?;
    std::fs::create_dir_all(&figures_dir).with_context(|| format!("creating {}", figures_dir.display()))?;
    for (name, bytes) in &rendered.figures {
        crate::output::write_atomic(&figures_dir.join(name), bytes)?;
    }
    for name in existing_figures(&figures_dir) {
        if rendered.figures.iter().all(|(n, _)| *n != name) {
            let path = figures_dir.join(&name);
            std::fs::remove_file(&path).with_context(|| format!("removing the stale {}", path.display()))?;
        }
    }
    say!("wrote {} and {} figures in {}", doc.display(), rendered.figures.len(), figures_dir.display());
    Ok(())
}

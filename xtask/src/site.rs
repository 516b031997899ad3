//! `cargo xtask site`: the viewer as a static folder that works from any static host (GitHub
//! Pages, `python3 -m http.server`, an S3 bucket), at any URL path: the page fetches everything
//! by relative path and needs no server logic (no gzip negotiation: episodes are `.json.gz`
//! files the page inflates itself, and the bundle's `.gz` siblings are left out).
//!
//! What goes in is what `cargo xtask demo` serves ([`crate::web::mounts`]): `web/` at the root
//! (the page and its bundle), `scenes/`, `models/`, and the real sound pack when it was fetched,
//! reduced to the categories its licences let anyone redistribute (`sasavan sounds site`).

use crate::sh::note;
use crate::Ctx;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// `cargo xtask site`'s options.
#[derive(Debug, PartialEq)]
pub struct SiteOptions {
    pub out: Option<PathBuf>,
    pub build: bool,
    pub sounds: bool,
}

/// The folder written when no `--out` is given.
pub fn default_out(ctx: &Ctx) -> PathBuf {
    crate::web::target_dir(ctx).join("site")
}

/// What a site leaves out of a mounted folder: the server's gzip siblings and dot files.
fn skipped(name: &str) -> bool {
    name.starts_with('.') || name.ends_with(".gz") && !name.ends_with(".json.gz")
}

/// Copies `from` into `to` recursively (regular files only; symlinks are followed, so a site
/// never holds a link back into the checkout), returning the files and bytes copied.
fn copy_tree(from: &Path, to: &Path) -> Result<(u64, u64)> {
    let (mut files, mut bytes) = (0, 0);
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    let entries = std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))?;
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", from.display()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if skipped(&name) {
            continue;
        }
        let path = entry.path();
        let meta = std::fs::metadata(&path).with_context(|| format!("reading {}", path.display()))?;
        if meta.is_dir() {
            let (f, b) = copy_tree(&path, &to.join(&name))?;
            files += f;
            bytes += b;
        } else if meta.is_file() {
            bytes += std::fs::copy(&path, to.join(&name)).with_context(|| format!("copying {}", path.display()))?;
            files += 1;
        }
    }
    Ok((files, bytes))
}

/// How the site's sound step runs the `sasavan` CLI.
pub enum Cli {
    /// `cargo run --release -p sasavan-cli --` (the user's command: builds it when needed).
    CargoRun,
    /// A binary already built (the test step's, so no second feature set gets compiled).
    Binary(PathBuf),
}

/// Builds the bundle (unless `--no-build`), then writes the site folder afresh.
pub fn run_site(o: &SiteOptions) -> Result<PathBuf> {
    let mut ctx = Ctx::new();
    let out = o.out.clone().unwrap_or_else(|| default_out(&ctx));
    if o.build {
        crate::sh::header("building the viewer (crate/web → web/pkg)");
        crate::web::build_bundle(&mut ctx)?;
    } else if !ctx.root.join("web/pkg/sasavan_web.js").is_file() {
        bail!("web/pkg/ has no bundle yet; run `cargo xtask site` without --no-build once");
    }
    let out = if out.is_absolute() { out } else { std::env::current_dir()?.join(&out) };
    write_site(&ctx, &out, o.sounds.then_some(Cli::CargoRun))
}

/// Writes the site into `out` (replaced) from the bundle in `web/pkg/`; the sound pack's
/// redistributable part through `sounds` when given and the pack was fetched.
pub fn write_site(ctx: &Ctx, out: &Path, sounds: Option<Cli>) -> Result<PathBuf> {
    if out.starts_with(&ctx.root) && !out.starts_with(crate::web::target_dir(ctx)) {
        bail!("--out {}: inside the checkout but not under target/; pick a folder outside it", out.display());
    }
    if out.exists() {
        std::fs::remove_dir_all(out).with_context(|| format!("removing the old site {}", out.display()))?;
    }
    crate::sh::header(&format!("writing the static site to {}", out.display()));
    let (mut files, mut bytes) = (0, 0);
    for mount in crate::web::mounts(ctx) {
        if mount.prefix == "sounds" {
            continue; // only its redistributable part, below
        }
        let (f, b) = copy_tree(&mount.dir, &out.join(&mount.prefix))?;
        files += f;
        bytes += b;
    }
    let cache = crate::web::sound_cache(ctx);
    match sounds {
        None => note("--no-sounds: the site lists the embedded sounds only"),
        Some(_) if !cache.join("pack.json").is_file() => note(&format!(
            "no fetched sound pack in {} (`sasavan sounds fetch`): the site lists the embedded sounds only",
            cache.display()
        )),
        Some(cli) => {
            let cmd = match cli {
                Cli::CargoRun => ctx.cargo().args(["run", "--release", "-p", "sasavan-cli", "--"]),
                Cli::Binary(path) => crate::sh::Cmd::new(path).dir(&ctx.root),
            };
            cmd.args(["sounds", "site", "--cache"]).arg(&cache).arg("--to").arg(out.join("sounds")).run()?;
        }
    }
    note(&format!(
        "site: {files} files, {:.1} MB, plus the sounds; serve {} from any static host (e.g. `python3 -m http.server -d {}`); \
         add ?embed=1 to a shared link for an iframe",
        bytes as f64 / 1e6,
        out.display(),
        out.display()
    ));
    Ok(out.to_path_buf())
}

pub fn parse_site_args(args: &[String]) -> Result<SiteOptions> {
    let mut o = SiteOptions { out: None, build: true, sounds: true };
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = crate::split_flag(arg);
        match flag {
            "--out" => {
                let Some(v) = inline.or_else(|| it.next().cloned()) else { bail!("`--out` needs a folder") };
                o.out = Some(PathBuf::from(v));
            }
            "--no-build" => o.build = false,
            "--no-sounds" => o.sounds = false,
            _ => bail!("unknown option `{arg}` for `cargo xtask site`"),
        }
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn site_options_parse() {
        let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(parse_site_args(&[]).unwrap(), SiteOptions { out: None, build: true, sounds: true });
        assert_eq!(
            parse_site_args(&args(&["--out=/tmp/s", "--no-build", "--no-sounds"])).unwrap(),
            SiteOptions { out: Some("/tmp/s".into()), build: false, sounds: false }
        );
        assert!(parse_site_args(&args(&["--out"])).is_err());
        assert!(parse_site_args(&args(&["--port", "1"])).is_err());
    }

    #[test]
    fn the_site_leaves_out_the_servers_gzip_siblings_but_keeps_episode_files() {
        assert!(skipped("sasavan_web_bg.wasm.gz"));
        assert!(skipped(".gitignore"));
        assert!(!skipped("test_heard.json.gz"));
        assert!(!skipped("sasavan_web_bg.wasm"));
    }
}

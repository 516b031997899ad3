//! The viewer's bundle and server: builds `crate/web` for wasm32 (release) and runs
//! `wasm-bindgen --target web` into `web/pkg/` (git-ignored), and lists what the page is served
//! with (`web/` at `/`, `scenes/`, `models/`, the sound pack when fetched).

use crate::serve::Mount;
use crate::sh::note;
use crate::tools;
use crate::Ctx;
use anyhow::{Context, Result};
use std::path::PathBuf;

pub const WEB_PACKAGE: &str = "sasavan-web";
/// The 3D view's own wasm module (wgpu), fetched by the page only when the 3D tab opens.
pub const WEB_3D_PACKAGE: &str = "sasavan-web-3d";

/// Whether the bundle and the viewer tests include the wgpu 3D module (about 1.1 MB gzip, on
/// the wire only for a visitor who opens the 3D tab). Off, the 3D tab says the bundle lacks it.
pub const VIEW3D: bool = true;

/// cargo's target directory (`CARGO_TARGET_DIR`, else `target/` in the workspace).
pub fn target_dir(ctx: &Ctx) -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            if d.is_absolute() {
                d
            } else {
                ctx.root.join(d)
            }
        }
        None => ctx.root.join("target"),
    }
}

/// Where gzip copies of the committed models live (served with Content-Encoding: gzip; the
/// ONNX weights shrink by about 9 %). Outside `models/`, so nothing generated lands there.
fn models_gzip_dir(ctx: &Ctx) -> PathBuf {
    target_dir(ctx).join("web-gzip/models")
}

/// The cargo profile of the viewer's modules (`Cargo.toml`, `[profile.web]`).
const WASM_PROFILE: &str = "web";

/// Installs what is missing (wasm32 target, wasm-bindgen-cli at the locked version), builds the
/// release wasm modules (the viewer, and the 3D view when [`VIEW3D`]) and writes their JS
/// bindings and `.wasm` files into `web/pkg/`, each with a gzip sibling.
pub fn build_bundle(ctx: &mut Ctx) -> Result<PathBuf> {
    tools::ensure_wasm_target(ctx)?;
    let runner = tools::ensure_wasm_bindgen(ctx)?;
    let bindgen = runner.with_file_name(tools::exe("wasm-bindgen"));
    let out = ctx.root.join("web/pkg");
    let mut packages = vec![WEB_PACKAGE];
    if VIEW3D {
        packages.push(WEB_3D_PACKAGE);
    } else {
        let _ = std::fs::remove_file(out.join("sasavan_web_3d.js"));
        let _ = std::fs::remove_file(out.join("sasavan_web_3d_bg.wasm"));
    }
    for package in packages {
        // One cargo call per module: in one call cargo would unify sasavan-web-3d's features
        // and link its wgpu view into the main module too.
        ctx.cargo()
            .args(["build", "--profile", WASM_PROFILE, "-p", package, "--lib", "--target", tools::WASM_TARGET])
            .run()?;
        let stem = package.replace('-', "_");
        let wasm = target_dir(ctx).join(tools::WASM_TARGET).join(WASM_PROFILE).join(format!("{stem}.wasm"));
        crate::sh::Cmd::new(&bindgen)
            .args(["--target", "web", "--no-typescript", "--remove-name-section", "--out-dir"])
            .arg(&out)
            .arg(&wasm)
            .run()
            .with_context(|| format!("wasm-bindgen could not process {}", wasm.display()))?;
        let wasm_out = out.join(format!("{stem}_bg.wasm"));
        let js_out = out.join(format!("{stem}.js"));
        // Precompressed for the server: about a quarter of the size on the wire.
        gzip_copy(&wasm_out, &wasm_out.with_extension("wasm.gz"));
        gzip_copy(&js_out, &js_out.with_extension("js.gz"));
        let size = |p: &std::path::Path| std::fs::metadata(p).map(|m| m.len() as f64 / 1e6).unwrap_or(0.0);
        note(&format!(
            "bundle: web/pkg/{stem}_bg.wasm, {:.2} MB ({:.2} MB gzip)",
            size(&wasm_out),
            size(&wasm_out.with_extension("wasm.gz"))
        ));
    }
    precompress_models(ctx);
    Ok(out)
}

/// Writes `gz`, the gzip -9 copy of `plain`. Optional: without `gzip` the file is served
/// uncompressed.
fn gzip_copy(plain: &std::path::Path, gz: &std::path::Path) {
    let _ = std::fs::remove_file(gz);
    let probe = crate::sh::Cmd::new("sh").args(["-c", "gzip -9 -c -- \"$0\" > \"$1\""]).arg(plain).arg(gz).probe();
    if probe.is_none() || !gz.is_file() {
        let _ = std::fs::remove_file(gz);
        note(&format!("`gzip` failed or is missing: {} is served uncompressed", plain.display()));
    }
}

/// gzip copies of the `.onnx` files under `models/` (only the stale ones), for [`mounts`].
fn precompress_models(ctx: &Ctx) {
    let (models, gz_root) = (ctx.root.join("models"), models_gzip_dir(ctx));
    let mut stack = vec![models.clone()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for path in entries.flatten().map(|e| e.path()) {
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "onnx") {
                let Ok(rel) = path.strip_prefix(&models) else { continue };
                let mut gz = gz_root.join(rel).into_os_string();
                gz.push(".gz");
                let gz = PathBuf::from(gz);
                if crate::serve::is_fresh(&path, &gz) {
                    continue;
                }
                if let Some(parent) = gz.parent() {
                    let _ = std::fs::create_dir_all(parent);
                }
                gzip_copy(&path, &gz);
            }
        }
    }
}

/// The real sound pack's cache: `$SASAVAN_SOUND_CACHE`, else `.cache/sound-pack/`.
pub fn sound_cache(ctx: &Ctx) -> PathBuf {
    std::env::var_os("SASAVAN_SOUND_CACHE")
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| ctx.root.join(".cache/sound-pack"))
}

/// What `cargo xtask demo` serves. The real sound pack (`$SASAVAN_SOUND_CACHE`, else
/// `.cache/sound-pack/` where the `sound-pack` step fetches it) is mounted at `/sounds/` when it
/// exists; the page lists it from `/sounds/pack.json` and fetches a sound's clips when it is
/// first used (web/js/sounds.js).
pub fn mounts(ctx: &Ctx) -> Vec<Mount> {
    let root = &ctx.root;
    let mut m = vec![
        Mount::new("", root.join("web")),
        Mount::new("scenes", root.join("scenes")),
        Mount::new("models", root.join("models")).with_gzip_copies(models_gzip_dir(ctx)),
    ];
    let sounds = sound_cache(ctx);
    if sounds.is_dir() {
        m.push(Mount::new("sounds", sounds));
    }
    m
}

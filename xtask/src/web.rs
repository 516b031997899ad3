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

/// Whether the bundle and the viewer tests include the wgpu 3D view (sasavan-web's `view3d`
/// feature: about +1.1 MB gzip on the wire). Off, the 3D tab says the bundle lacks it.
pub const VIEW3D: bool = true;

/// The cargo arguments that select the bundle's features.
pub fn feature_args() -> &'static [&'static str] {
    if VIEW3D {
        &["--features", "view3d"]
    } else {
        &[]
    }
}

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

/// Installs what is missing (wasm32 target, wasm-bindgen-cli at the locked version), builds the
/// release wasm and writes the JS bindings and the `.wasm` into `web/pkg/`.
pub fn build_bundle(ctx: &mut Ctx) -> Result<PathBuf> {
    tools::ensure_wasm_target(ctx)?;
    let runner = tools::ensure_wasm_bindgen(ctx)?;
    let bindgen = runner.with_file_name(format!("wasm-bindgen{}", std::env::consts::EXE_SUFFIX));
    ctx.cargo()
        .args(["build", "--release", "-p", WEB_PACKAGE, "--lib", "--target", tools::WASM_TARGET])
        .args(feature_args())
        .run()?;
    let wasm = target_dir(ctx).join(tools::WASM_TARGET).join("release/sasavan_web.wasm");
    let out = ctx.root.join("web/pkg");
    crate::sh::Cmd::new(&bindgen)
        .args(["--target", "web", "--no-typescript", "--remove-name-section", "--out-dir"])
        .arg(&out)
        .arg(&wasm)
        .run()
        .with_context(|| format!("wasm-bindgen could not process {}", wasm.display()))?;
    let wasm_out = out.join("sasavan_web_bg.wasm");
    // Precompressed for the server (served with Content-Encoding: gzip): about a quarter of
    // the size on the wire. Optional: without `gzip` the page is served uncompressed.
    // The JS glue too (about 140 KB with the 3D view's WebGPU bindings).
    let gz = wasm_out.with_extension("wasm.gz");
    let js_out = out.join("sasavan_web.js");
    let _ = std::fs::remove_file(&gz);
    let _ = std::fs::remove_file(js_out.with_extension("js.gz"));
    if crate::sh::Cmd::new("gzip").args(["-9", "-k", "-f"]).arg(&wasm_out).arg(&js_out).probe().is_none() {
        note("`gzip` not found: the bundle is served uncompressed");
    }
    let size = |p: &std::path::Path| std::fs::metadata(p).map(|m| m.len() as f64 / 1e6).unwrap_or(0.0);
    note(&format!("bundle: web/pkg/sasavan_web_bg.wasm, {:.2} MB ({:.2} MB gzip)", size(&wasm_out), size(&gz)));
    Ok(out)
}

/// What `cargo xtask demo` serves. The real sound pack (`$SASAVAN_SOUND_CACHE`, else
/// `.cache/sound-pack/` where the `sound-pack` step fetches it) is mounted at `/sounds/` when it
/// exists. (The page itself plays the embedded bank so far; see web/js/app.js.)
pub fn mounts(ctx: &Ctx) -> Vec<Mount> {
    let root = &ctx.root;
    let mut m = vec![
        Mount::new("", root.join("web")),
        Mount::new("scenes", root.join("scenes")),
        Mount::new("models", root.join("models")),
    ];
    let sounds =
        std::env::var_os("SASAVAN_SOUND_CACHE").map(PathBuf::from).unwrap_or_else(|| root.join(".cache/sound-pack"));
    if sounds.is_dir() {
        m.push(Mount::new("sounds", sounds));
    }
    m
}

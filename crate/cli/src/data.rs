//! Finding and loading the committed data: scenes under `scenes/{family}/{split}/` and episode
//! datasets under `scenes/episodes/{family}/{split}.json.gz`.

use anyhow::{bail, Context, Result};
use sasavan_sim::episode::{Episode, EpisodeDataset, MAX_EPISODE_FILE_BYTES};
use sasavan_sim::scene::MAX_SCENE_FILE_BYTES;
use sasavan_sim::Scene;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub const FAMILIES: [&str; 2] = ["apartment", "house"];
pub const SPLITS: [&str; 3] = ["train", "val", "test"];

pub use sasavan_vec_env::layout::scenes_root;

pub fn check_family_split(family: &str, split: &str) -> Result<()> {
    if !FAMILIES.contains(&family) {
        bail!("unknown family \"{family}\" (known: {})", FAMILIES.join(", "));
    }
    if !SPLITS.contains(&split) {
        bail!("unknown split \"{split}\" (known: {})", SPLITS.join(", "));
    }
    Ok(())
}

/// Loads and validates one scene file.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let bytes = read_bounded(path, MAX_SCENE_FILE_BYTES as u64, "scene")?;
    Ok(Scene::from_json(&bytes, &path.display().to_string())?)
}

/// The scene files of a family's split, sorted by name.
pub fn scene_paths(family: &str, split: &str) -> Result<Vec<PathBuf>> {
    check_family_split(family, split)?;
    let dir = scenes_root().join(family).join(split);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("listing scenes in {} (run `sasavan scenes generate`?)", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        bail!("no scene files in {}", dir.display());
    }
    Ok(paths)
}

pub fn load_scenes(family: &str, split: &str) -> Result<Vec<Arc<Scene>>> {
    scene_paths(family, split)?.iter().map(|p| load_scene(p).map(Arc::new)).collect()
}

/// `scenes/episodes/{family}/{dataset}.json.gz`, dataset = `train`, `val_heard`, `test_unheard`, …
pub fn episodes_path(family: &str, dataset: &str) -> PathBuf {
    sasavan_vec_env::layout::episodes_file(&scenes_root(), family, dataset)
}

/// Reads an episode dataset file (JSON or gzip JSON).
pub fn load_episodes(path: &Path) -> Result<Vec<Episode>> {
    load_first_episodes(path, None)
}

/// Reads the first `limit` episodes of a dataset file (all without one); parsing and
/// decompression stop at the limit.
pub fn load_first_episodes(path: &Path, limit: Option<u32>) -> Result<Vec<Episode>> {
    let bytes = read_bounded(path, MAX_EPISODE_FILE_BYTES, "episodes")?;
    let file = path.display().to_string();
    let dataset = match limit {
        Some(n) => EpisodeDataset::first_from_bytes(&bytes, &file, n)?,
        None => EpisodeDataset::from_bytes(&bytes, &file)?,
    };
    Ok(dataset.episodes)
}

/// Reads at most `max` bytes of `path` (through `Read::take`); a longer file is an error that
/// names it, before anything is parsed.
fn read_bounded(path: &Path, max: u64, what: &str) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(max + 1).read_to_end(&mut bytes))
        .with_context(|| format!("reading {what} {}", path.display()))?;
    if bytes.len() as u64 > max {
        bail!("{}: larger than {max} bytes, the most a {what} file may have", path.display());
    }
    Ok(bytes)
}

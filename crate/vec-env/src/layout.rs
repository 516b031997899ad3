//! Where the repository's data lives, for the native tools (CLI, trainer, Python package): one
//! place instead of one copy per tool. The relative layout of scenes and episode datasets is
//! `sasavan_sim::layout` (the viewer fetches the same paths); this module adds the roots on disk
//! and the folders only the native tools write.
//!
//! ```text
//! scenes/{family}/{train,val,test}/*.json        scenes            scenes_root()
//! scenes/episodes/{family}/{dataset}.json.gz     episode datasets  episodes_file(root, family, dataset)
//! models/index.json (+ the ONNX files, cards)    published models  MODELS_INDEX
//! docs/results/*.json                            the results files RESULTS_DIR (docs_root())
//! runs/<run.name>/                               training runs     RUNS_DIR
//! ```
//!
//! ```
//! use sasavan_vec_env::layout;
//! use std::path::Path;
//! let file = layout::episodes_file(Path::new("scenes"), "house", "test_unheard");
//! assert_eq!(file, Path::new("scenes/episodes/house/test_unheard.json.gz"));
//! assert_eq!(layout::repo_episodes_file("house", "train"), "scenes/episodes/house/train.json.gz");
//! ```

use std::path::{Path, PathBuf};

pub use sasavan_sim::layout::{scene_file, EPISODES_DIR, SCENES_DIR};
/// The published models' index, relative to the repository root (the viewer's default too).
pub const MODELS_INDEX: &str = "models/index.json";
/// Where `sasavan-train train` puts a run by default (`runs/<run.name>`), relative to the
/// working folder.
pub const RUNS_DIR: &str = "runs";
/// The docs folder, relative to the repository root.
pub const DOCS_DIR: &str = "docs";
/// The results files (`sasavan-train results collect` writes, `sasavan results render` reads),
/// relative to the repository root.
pub const RESULTS_DIR: &str = "docs/results";

/// The repository's `scenes/` folder: `$SASAVAN_SCENES`, else `./scenes`, else the one of the
/// checkout this crate was built from.
pub fn scenes_root() -> PathBuf {
    if let Ok(p) = std::env::var("SASAVAN_SCENES") {
        return PathBuf::from(p);
    }
    local_or_checkout(SCENES_DIR)
}

/// The repository's `docs/` folder: `./docs`, else the one of the checkout this crate was built from.
pub fn docs_root() -> PathBuf {
    local_or_checkout(DOCS_DIR)
}

/// The episode datasets under a scenes folder: `<scenes_root>/episodes`.
pub fn episodes_root(scenes_root: &Path) -> PathBuf {
    scenes_root.join(EPISODES_DIR)
}

/// One episode dataset: `<scenes_root>/episodes/{family}/{dataset}.json.gz`, dataset = `train`,
/// `val_heard`, `test_unheard`, …
pub fn episodes_file(scenes_root: &Path, family: &str, dataset: &str) -> PathBuf {
    episodes_root(scenes_root).join(family).join(format!("{dataset}.json.gz"))
}

/// [`episodes_file`] as the repository names it (`scenes/episodes/…`, `/`-separated whatever the
/// platform): how model cards record where their training episodes came from.
pub fn repo_episodes_file(family: &str, dataset: &str) -> String {
    sasavan_sim::layout::episodes_file(family, dataset)
}

/// `./<dir>` when it is a folder, else `<dir>` of the checkout this crate was built from.
fn local_or_checkout(dir: &str) -> PathBuf {
    let local = PathBuf::from(dir);
    if local.is_dir() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(dir)
}

//! Where the repository's data lives, for the native tools (CLI, trainer, Python package): one
//! place instead of one copy per tool. The simulator reads bytes only, so it has no such module.

use std::path::{Path, PathBuf};

/// The repository's `scenes/` folder: `$SASAVAN_SCENES`, else `./scenes`, else the one of the
/// checkout this crate was built from.
pub fn scenes_root() -> PathBuf {
    if let Ok(p) = std::env::var("SASAVAN_SCENES") {
        return PathBuf::from(p);
    }
    let local = PathBuf::from("scenes");
    if local.is_dir() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

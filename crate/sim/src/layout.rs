//! The repository's task-data layout as `/`-separated relative paths: where a family's scenes and
//! episode datasets are, for every reader (the native tools through `sasavan_vec_env::layout`,
//! which adds the roots on disk, and the viewer, which fetches these paths relative to its page).
//! Strings only: the simulator still reads no files.
//!
//! ```text
//! scenes/{family}/{train,val,test}/{scene}.json    a scene
//! scenes/episodes/{family}/{dataset}.json.gz       an episode dataset (train, val_heard, test_unheard, …)
//! ```
//!
//! ```
//! use sasavan_sim::layout;
//! assert_eq!(layout::episodes_file("house", "test_unheard"), "scenes/episodes/house/test_unheard.json.gz");
//! assert_eq!(layout::scene_file("apartment", "test_heard", "apartment-test-02"), "scenes/apartment/test/apartment-test-02.json");
//! ```

/// The scenes folder, relative to the repository root.
pub const SCENES_DIR: &str = "scenes";
/// The episode datasets' folder inside the scenes folder.
pub const EPISODES_DIR: &str = "episodes";

/// One episode dataset: `scenes/episodes/{family}/{dataset}.json.gz`.
pub fn episodes_file(family: &str, dataset: &str) -> String {
    format!("{SCENES_DIR}/{EPISODES_DIR}/{family}/{dataset}.json.gz")
}

/// The scene split a dataset's scenes come from: the part before `_` (`test_heard` → `test`).
pub fn scene_split(dataset: &str) -> &str {
    dataset.split('_').next().unwrap_or(dataset)
}

/// One scene of a dataset: `scenes/{family}/{split}/{scene}.json`, where split is
/// [`scene_split`] of the dataset.
pub fn scene_file(family: &str, dataset: &str, scene: &str) -> String {
    format!("{SCENES_DIR}/{family}/{}/{scene}.json", scene_split(dataset))
}

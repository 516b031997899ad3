//! # sasavan-web
//!
//! The wasm side of the browser viewer (`web/`): the simulator ([`World`], [`Run`]) and exported
//! policies ([`WebPolicy`]) behind a small wasm-bindgen API. Structured results cross into
//! JavaScript as JSON text (one `JSON.parse` per call, no extra serializer crate); bulk arrays
//! (depth images, spectrograms, audio) as `Float32Array`s. Every error that bad input can cause
//! comes back as a thrown `Error` naming the file and field; a Rust panic is reported to the page
//! by [`panic_hook`] instead of dying silently.
//!
//! Natively this crate builds too (the rlib), so the pure parts (the cross-sound consistency
//! measure, the policy fixture) are tested with plain `cargo test`.

pub mod audio;
pub mod consistency;
pub mod evaluation;
/// The panic hook, shared with the 3D module (both install it when they start).
pub use sasavan_web_3d::panic_hook;
pub mod models;
pub mod pack;
pub mod policy;
pub mod run;
pub mod sounds;
pub mod timing;
pub mod world;

pub use evaluation::Evaluation;
pub use policy::WebPolicy;
pub use run::Run;
pub use sounds::Sounds;
pub use world::World;

use wasm_bindgen::prelude::*;

/// Runs when the module is instantiated: installs the panic hook.
#[wasm_bindgen(start)]
pub fn start() {
    panic_hook::install();
}

/// Where the page fetches a family's episode dataset (`test_heard`, …), relative to the page:
/// [`sasavan_sim::layout::episodes_file`], the path the native tools use too.
#[wasm_bindgen]
pub fn dataset_path(family: &str, dataset: &str) -> String {
    sasavan_sim::layout::episodes_file(family, dataset)
}

/// Where the page fetches a scene of a dataset, relative to the page:
/// [`sasavan_sim::layout::scene_file`].
#[wasm_bindgen]
pub fn scene_path(family: &str, dataset: &str, scene: &str) -> String {
    sasavan_sim::layout::scene_file(family, dataset, scene)
}

/// The trajectory style the results' figures use, for the page's map: markers, the shortest
/// path, each agent slot's dark → light colours, the "you" path and each method's label and
/// colours ([`sasavan_results::style::style_json`]).
#[wasm_bindgen]
pub fn style_json() -> String {
    sasavan_results::style::style_json()
}

/// The crate version, shown in the page footer.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// Mean cross-sound path divergence (metres) of the trajectories `flat_xz` (x, z pairs, all
/// concatenated) with `lengths` points each: see [`consistency::mean_pairwise_divergence`].
#[wasm_bindgen]
pub fn cross_sound_divergence(flat_xz: &[f32], lengths: &[u32]) -> f64 {
    let mut paths = Vec::with_capacity(lengths.len());
    let mut at = 0usize;
    for &n in lengths {
        let n = n as usize;
        let end = (at + 2 * n).min(flat_xz.len());
        paths.push(flat_xz[at..end].chunks_exact(2).map(|p| [p[0], p[1]]).collect::<Vec<_>>());
        at = end;
    }
    consistency::mean_pairwise_divergence(&paths)
}

/// An episode dataset file (Habitat JSON, gzip or not), inflated and parsed once: the page lists
/// its scenes and loads each scene's episodes from it ([`World::load_episode_file`]) without
/// parsing the file again.
#[wasm_bindgen]
pub struct EpisodeFile {
    pub(crate) dataset: sasavan_sim::episode::EpisodeDataset,
    pub(crate) file: String,
}

#[wasm_bindgen]
impl EpisodeFile {
    /// Parses `bytes`; errors name `file` and the field.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8], file: &str) -> Result<EpisodeFile, JsError> {
        let dataset = sasavan_sim::episode::EpisodeDataset::from_bytes(bytes, file).map_err(js_error)?;
        Ok(EpisodeFile { dataset, file: file.to_string() })
    }

    /// The scenes the file refers to, as JSON `[{scene_id, episodes}]` in first-use order.
    pub fn scenes_json(&self) -> String {
        let mut order: Vec<(String, u32)> = Vec::new();
        for e in &self.dataset.episodes {
            match order.iter_mut().find(|(s, _)| *s == e.scene_id) {
                Some((_, n)) => *n += 1,
                None => order.push((e.scene_id.clone(), 1)),
            }
        }
        let list: Vec<_> = order.iter().map(|(s, n)| serde_json::json!({"scene_id": s, "episodes": n})).collect();
        serde_json::Value::Array(list).to_string()
    }
}

/// [`EpisodeFile::scenes_json`] of the file `bytes`, parsed for this call only.
#[wasm_bindgen]
pub fn dataset_scenes_json(bytes: &[u8], file: &str) -> Result<String, JsError> {
    Ok(EpisodeFile::new(bytes, file)?.scenes_json())
}

pub(crate) fn js_error(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

#[cfg(test)]
mod episode_file_tests {
    use super::EpisodeFile;
    use crate::test_world::with_placed_episode;
    use sasavan_sim::episode::{generate_episodes, EpisodeDataset};

    /// The page parses a dataset once: its scene list, and a scene's episodes loaded from the
    /// parsed file, are what the bytes give.
    #[test]
    fn a_parsed_episode_file_gives_the_scenes_and_episodes_the_bytes_give() {
        let (mut from_file, _) = with_placed_episode();
        let (mut from_bytes, _) = with_placed_episode();
        let episodes = generate_episodes(&from_file.scene, 5, 3, 0);
        let bytes = serde_json::to_vec(&EpisodeDataset { episodes }).expect("JSON");
        let file = EpisodeFile::new(&bytes, "gen.json").unwrap_or_else(|_| panic!("parses"));
        assert_eq!(file.scenes_json(), super::dataset_scenes_json(&bytes, "gen.json").unwrap_or_default());
        let scenes: serde_json::Value = serde_json::from_str(&file.scenes_json()).expect("JSON");
        assert_eq!(scenes[0]["episodes"], 5);
        let added = from_file.load_episode_file(&file).unwrap_or_else(|_| panic!("loads"));
        assert_eq!(added, 5);
        assert_eq!(from_bytes.load_episodes(&bytes, "gen.json").unwrap_or_else(|_| panic!("loads")), added);
        assert_eq!(from_file.episodes_json(), from_bytes.episodes_json());
    }
}

/// A generated apartment with one episode placed across it, for the native unit tests.
#[cfg(test)]
pub(crate) mod test_world {
    use crate::{Sounds, World};
    use sasavan_sim::scene_gen::{generate_scene, Family, Split};

    pub fn with_placed_episode() -> (World, u32) {
        let json = sasavan_sim::scene::scene_file_to_json(&generate_scene(Family::Apartment, Split::Test, 1));
        let mut world = World::new(json.as_bytes(), "generated apartment-test-01", &Sounds::new())
            .unwrap_or_else(|_| panic!("loads"));
        let n =
            serde_json::from_str::<serde_json::Value>(&world.map_json()).unwrap()["nodes"].as_array().unwrap().len();
        let episode = world.place_episode(0, 0, (n - 1) as u32, 1.2).unwrap_or_else(|_| panic!("placed"));
        (world, episode)
    }
}

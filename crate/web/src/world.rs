//! [`World`]: one validated scene, the episodes loaded for it (from a dataset file or placed on
//! the map), the page's sound library, and what the map and the audio panel need from them.

use crate::audio;
use crate::js_error;
use crate::sounds::Sounds;
use sasavan_sim::acoustics::{AcousticConfig, AcousticRenderer};
use sasavan_sim::env::SensorNoise;
use sasavan_sim::episode::{
    min_actions, resolve_episode, resolve_episode_cached, Episode, EpisodeDataset, EpisodeInfo, Goal, ResolveCache,
    ResolvedEpisode,
};
use sasavan_sim::nav::UNREACHABLE;
use sasavan_sim::scene::SolidSource;
use sasavan_sim::{NodeId, Pose, Rotation, Scene};
use serde_json::json;
use std::cell::{Cell, RefCell};
use std::sync::Arc;
use wasm_bindgen::prelude::*;

#[wasm_bindgen]
pub struct World {
    pub(crate) scene: Arc<Scene>,
    /// Episodes of this scene: dataset ones first, then placed ones.
    pub(crate) episodes: Vec<ResolvedEpisode>,
    /// Which file each episode came from (for error messages and the episode list).
    pub(crate) sources: Vec<String>,
    pub(crate) file: String,
    /// The page's sound library, shared with every world it made.
    pub(crate) sounds: Sounds,
    /// The renderer for [`World::binaural`], kept per sample rate.
    renderer: RefCell<Option<(u32, AcousticRenderer)>>,
    /// The sensor noise every run made from this world observes ([`World::set_noise`]).
    pub(crate) noise: Cell<SensorNoise>,
}

#[wasm_bindgen]
impl World {
    /// Parses and validates a scene file; the error names `file` and the failing field. Its
    /// episodes, runs and sounds use the library of `sounds`.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8], file: &str, sounds: &Sounds) -> Result<World, JsError> {
        let scene = Scene::from_json(bytes, file).map_err(js_error)?;
        Ok(World {
            scene: Arc::new(scene),
            episodes: Vec::new(),
            sources: Vec::new(),
            file: file.to_string(),
            sounds: sounds.clone(),
            renderer: RefCell::new(None),
            noise: Cell::new(SensorNoise::CLEAN),
        })
    }

    /// The sensor noise of every run made from now on (the paper's Table III conditions, the
    /// same [`SensorNoise`] as `sasavan-train eval --snr-db/--depth-noise`): white noise on the
    /// received audio at `snr_db` (none when absent) and Redwood depth noise. Runs already
    /// made keep what they had. An SNR that is not a finite number is an error.
    pub fn set_noise(&self, snr_db: Option<f32>, depth_noise: bool) -> Result<(), JsError> {
        self.noise.set(SensorNoise::new(snr_db, depth_noise).map_err(js_error)?);
        Ok(())
    }

    pub fn name(&self) -> String {
        self.scene.name().to_string()
    }

    /// What the map draws, as JSON: bounds, grid, rooms, wall pieces and furniture footprints
    /// (oriented rectangles as four corners), door openings and the navigation nodes.
    pub fn map_json(&self) -> String {
        let s = &self.scene;
        let (min, max) = s.bounds();
        let corners =
            |r: &sasavan_sim::geom::OrientedRect| -> Vec<[f32; 2]> { r.corners().iter().map(|c| [c.x, c.y]).collect() };
        let mut walls = Vec::new();
        let mut lintels = Vec::new();
        let mut furniture = Vec::new();
        for solid in &s.solids {
            match solid.source {
                SolidSource::Wall { .. } => walls.push(corners(&solid.footprint)),
                SolidSource::Lintel { .. } => lintels.push(corners(&solid.footprint)),
                SolidSource::Furniture { index } => furniture.push(json!({
                    "kind": s.file.furniture.get(index as usize).map(|f| f.kind.as_str()).unwrap_or(""),
                    "corners": corners(&solid.footprint),
                    "height_m": solid.y1,
                })),
            }
        }
        let rooms: Vec<_> = s
            .rooms
            .iter()
            .map(|r| json!({"name": r.name, "kind": r.kind.name(), "min": [r.min.x, r.min.y], "max": [r.max.x, r.max.y]}))
            .collect();
        let nodes: Vec<[f32; 2]> = s.nav.nodes().iter().map(|n| [n.position.x, n.position.y]).collect();
        json!({
            "name": s.name(),
            "family": s.file.family,
            "grid_m": s.grid_m(),
            "ceiling_height_m": s.ceiling_height_m(),
            "floor_area_m2": s.floor_area_m2(),
            "min": [min.x, min.y],
            "max": [max.x, max.y],
            "rooms": rooms,
            "walls": walls,
            "lintels": lintels,
            "furniture": furniture,
            "nodes": nodes,
        })
        .to_string()
    }

    /// The scene as the 3D module draws it (`sasavan_web_3d::geometry::SceneGeometry` JSON): the
    /// two wasm modules share no memory, so the scene crosses as text.
    pub fn geometry_json(&self) -> String {
        sasavan_web_3d::geometry::SceneGeometry::from_scene(&self.scene).to_json()
    }

    /// Adds the episodes of a dataset file (Habitat JSON, gzip or not) that belong to this
    /// scene, validating each; returns how many were added. Errors name the file and the field.
    pub fn load_episodes(&mut self, bytes: &[u8], file: &str) -> Result<u32, JsError> {
        let dataset = EpisodeDataset::from_bytes(bytes, file).map_err(js_error)?;
        self.add_episodes(&dataset, file)
    }

    /// [`World::load_episodes`] from a file the page has already parsed ([`crate::EpisodeFile`]).
    pub fn load_episode_file(&mut self, episodes: &crate::EpisodeFile) -> Result<u32, JsError> {
        self.add_episodes(&episodes.dataset, &episodes.file)
    }
}

impl World {
    fn add_episodes(&mut self, dataset: &EpisodeDataset, file: &str) -> Result<u32, JsError> {
        let mut added = 0;
        let mut cache = ResolveCache::default();
        for (i, e) in dataset.episodes.iter().enumerate() {
            if e.scene_id != self.scene.name() {
                continue;
            }
            let resolved = resolve_episode_cached(&self.scene, 0, e, file, &format!("episodes[{i}]"), &mut cache)
                .map_err(js_error)?;
            if let Some(sound) = &e.info.sound {
                // A real-pack sound counts when the pack lists it; its clips load on first use.
                if self.sounds.library().find(sound).is_none() && self.sounds.registered(sound).is_none() {
                    return Err(JsError::new(&format!(
                        "{file}: episodes[{i}].info.sound: unknown sound \"{sound}\" (not in the sound library)"
                    )));
                }
            }
            self.episodes.push(resolved);
            self.sources.push(file.to_string());
            added += 1;
        }
        Ok(added)
    }
}

#[wasm_bindgen]
impl World {
    /// The episodes as JSON: `[{index, id, source, start, start_deg, goal, geodesic_m,
    /// num_action, sound, source_height_m}]`, positions as `[x, z]`.
    pub fn episodes_json(&self) -> String {
        let list: Vec<_> = self
            .episodes
            .iter()
            .zip(&self.sources)
            .enumerate()
            .map(|(i, (e, src))| {
                let s = self.scene.nav.position(e.start.node);
                let g = self.scene.nav.position(e.goal);
                json!({
                    "index": i,
                    "id": e.episode.episode_id,
                    "source": src,
                    "start": [s.x, s.y],
                    "start_node": e.start.node.0,
                    "start_deg": e.start.rotation.degrees(),
                    "goal": [g.x, g.y],
                    "goal_node": e.goal.0,
                    "geodesic_m": e.episode.info.geodesic_distance,
                    "num_action": e.episode.info.num_action,
                    "sound": e.episode.info.sound,
                    "source_height_m": e.episode.info.source_height_m,
                })
            })
            .collect();
        serde_json::Value::Array(list).to_string()
    }

    /// The navigation node nearest to floor point (x, z), or `undefined` when none is within
    /// one grid step.
    pub fn nearest_node(&self, x: f32, z: f32) -> Option<u32> {
        let p = glam::Vec2::new(x, z);
        let (best, d) = self
            .scene
            .nav
            .nodes()
            .iter()
            .enumerate()
            .map(|(i, n)| (i, (n.position - p).length()))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        (d <= self.scene.grid_m()).then_some(best as u32)
    }

    /// Places a new episode from `start_node` (facing `quarter_turns` × 90° counter-clockwise
    /// from −Z) to `goal_node`, the source `source_height_m` above the goal's floor, and
    /// returns its index. Errors when the goal cannot be reached from the start.
    pub fn place_episode(
        &mut self,
        start_node: u32,
        quarter_turns: u32,
        goal_node: u32,
        source_height_m: f32,
    ) -> Result<u32, JsError> {
        let nav = &self.scene.nav;
        let n = nav.len() as u32;
        if start_node >= n || goal_node >= n {
            return Err(JsError::new(&format!("node out of range (the scene has {n} nodes)")));
        }
        let start = Pose { node: NodeId(start_node), rotation: Rotation::from_quarter_turns(quarter_turns) };
        let goal = NodeId(goal_node);
        let hops = nav.hops_from(goal)[start.node.index()];
        if hops == UNREACHABLE {
            return Err(JsError::new("the goal cannot be reached from that start"));
        }
        let num_action = min_actions(&self.scene, start, goal).unwrap_or(1);
        let s = nav.position(start.node);
        let g = nav.position(goal);
        let index = self.episodes.len() as u32;
        let episode = Episode {
            episode_id: format!("placed-{index}"),
            scene_id: self.scene.name().to_string(),
            start_position: [s.x, 0.0, s.y],
            start_rotation: start.rotation.to_quaternion(),
            goals: vec![Goal { position: [g.x, 0.0, g.y], radius: None }],
            info: EpisodeInfo {
                geodesic_distance: hops as f32 * nav.grid_m(),
                num_action,
                source_height_m: source_height_m.clamp(0.0, self.scene.ceiling_height_m()),
                sound: None,
                sound_variant: None,
            },
        };
        let resolved = resolve_episode(&self.scene, 0, &episode, "(placed on the map)", "episode").map_err(js_error)?;
        self.episodes.push(resolved);
        self.sources.push("(placed on the map)".into());
        Ok(index)
    }

    /// The shortest path of episode `index` as `[x0, z0, x1, z1, …]`, start to goal (BFS over
    /// the navigation graph, the geodesic SPL is measured against).
    pub fn shortest_path(&self, index: u32) -> Result<Vec<f32>, JsError> {
        let e = self.episode(index)?;
        let nav = &self.scene.nav;
        let hops = nav.hops_from(e.goal);
        let mut node = e.start.node;
        let mut out = Vec::new();
        loop {
            let p = nav.position(node);
            out.extend([p.x, p.y]);
            let h = hops[node.index()];
            if h == 0 || h == UNREACHABLE {
                break;
            }
            match nav.neighbours(node).find(|m| hops[m.index()] + 1 == h) {
                Some(next) => node = next,
                None => break,
            }
        }
        Ok(out)
    }

    /// The dry (anechoic) clip of sound `name`, mono, at `sample_rate_hz`.
    pub fn dry_sound(&self, name: &str, variant: u32, sample_rate_hz: u32) -> Result<Vec<f32>, JsError> {
        audio::dry(&self.sounds, name, variant, sample_rate_hz).map_err(|e| JsError::new(&e))
    }

    /// The sound `name` as heard at (`node`, `quarter_turns`) with the source of episode
    /// `index`: `[left…, right…]`, each the clip's length, at `sample_rate_hz` (16000 or 44100).
    pub fn binaural(
        &self,
        index: u32,
        name: &str,
        variant: u32,
        node: u32,
        quarter_turns: u32,
        sample_rate_hz: u32,
    ) -> Result<Vec<f32>, JsError> {
        let e = self.episode(index)?;
        if node as usize >= self.scene.nav.len() {
            return Err(JsError::new(&format!("node {node} out of range")));
        }
        let mut cache = self.renderer.borrow_mut();
        if cache.as_ref().is_none_or(|(sr, _)| *sr != sample_rate_hz) {
            let config = AcousticConfig { sample_rate_hz, ..AcousticConfig::default() };
            let renderer = AcousticRenderer::new(&self.scene, config).map_err(js_error)?;
            *cache = Some((sample_rate_hz, renderer));
        }
        let Some((_, renderer)) = cache.as_ref() else { unreachable!("just filled") };
        let pose = Pose { node: NodeId(node), rotation: Rotation::from_quarter_turns(quarter_turns) };
        audio::binaural(&self.sounds, renderer, e.source_position, pose, name, variant, sample_rate_hz)
            .map_err(|e| JsError::new(&e))
    }
}

impl World {
    pub(crate) fn episode(&self, index: u32) -> Result<&ResolvedEpisode, JsError> {
        self.episodes.get(index as usize).ok_or_else(|| {
            JsError::new(&format!("{}: no episode {index} (there are {})", self.file, self.episodes.len()))
        })
    }
}

//! Episodes: the Habitat/SoundSpaces JSON format, validation against a scene, and deterministic
//! generation with the SoundSpaces rules (geodesic > 4 m, geodesic/Euclidean > 1.1, start
//! heading a multiple of 90°).
//!
//! Files are `{"episodes": [...]}`, optionally gzip-compressed (`{split}.json.gz`). Field names
//! follow Habitat's `NavigationEpisode`: `episode_id`, `scene_id`, `start_position` `[x, y, z]`,
//! `start_rotation` quaternion `[x, y, z, w]`, `goals[{position, radius}]`,
//! `info{geodesic_distance, num_action}`; we add `info.source_height_m` (the emitter's height
//! above the floor, which gives the location target a pitch) and `info.sound` (a category name).

use crate::agent::{Pose, Rotation};
use crate::nav::{NodeId, UNREACHABLE};
use crate::rng::Pcg32;
use crate::scene::Scene;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::{Read, Write};

/// SoundSpaces' filters (sound-spaces issue #12).
pub const MIN_GEODESIC_M: f32 = 4.0;
pub const MIN_GEODESIC_TO_EUCLIDEAN: f32 = 1.1;
/// Largest accepted |‖start_rotation‖ − 1| (files round to about 7 digits).
pub const MAX_QUATERNION_NORM_ERROR: f32 = 1e-3;
/// Most bytes of JSON an episode file may hold after decompression, read through
/// `Read::take` so that a small gzip bomb cannot fill memory (the committed 20,000-episode
/// training sets are 5.5 MB).
pub const MAX_EPISODE_FILE_BYTES: u64 = 128 << 20;
/// Most episodes a file may hold (20× the committed training sets; about 100 MB in memory).
pub const MAX_EPISODES: usize = 400_000;
/// Range of sound-source heights above the floor, metres.
pub const SOURCE_HEIGHT_RANGE_M: (f32, f32) = (0.2, 2.2);

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeDataset {
    pub episodes: Vec<Episode>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    pub episode_id: String,
    pub scene_id: String,
    pub start_position: [f32; 3],
    pub start_rotation: [f32; 4],
    pub goals: Vec<Goal>,
    pub info: EpisodeInfo,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Goal {
    /// The goal node on the floor, `[x, 0, z]`.
    pub position: [f32; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f32>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeInfo {
    /// Geodesic start–goal distance, metres (hops × grid).
    pub geodesic_distance: f32,
    /// Fewest actions to succeed, turns and the final STOP included.
    pub num_action: u32,
    /// Height of the sound source above the goal node's floor, metres.
    pub source_height_m: f32,
    /// Sound category name (a [`crate::audio::library::SoundLibrary`] name); an episode without
    /// one is silent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sound: Option<String>,
    /// Which recording/variant of the category (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sound_variant: Option<u32>,
}

/// An episode checked against its scene: nodes instead of coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedEpisode {
    pub episode: Episode,
    /// Index of the episode's scene in the list the env was built with.
    pub scene_index: u32,
    pub start: Pose,
    pub goal: NodeId,
    /// The sound source, in world coordinates.
    pub source_position: Vec3,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EpisodeError {
    #[error("{file}: {field}: {reason}")]
    Invalid { file: String, field: String, reason: String },
    #[error("{file}: not a gzip file or corrupt gzip data: {reason}")]
    Gzip { file: String, reason: String },
    #[error("{file}: more than {MAX_EPISODE_FILE_BYTES} bytes of JSON (after decompression), the most an episode file may hold")]
    TooLarge { file: String },
}

fn invalid(file: &str, field: impl Into<String>, reason: impl Into<String>) -> EpisodeError {
    EpisodeError::Invalid { file: file.to_string(), field: field.into(), reason: reason.into() }
}

impl EpisodeDataset {
    /// Parses JSON or gzip-compressed JSON (detected by the gzip magic bytes).
    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<EpisodeDataset, EpisodeError> {
        read_dataset(bytes, file, None)
    }

    /// The first `count` episodes only: parsing (and decompression) stops there, so the rest of
    /// the file is neither read nor checked.
    pub fn first_from_bytes(bytes: &[u8], file: &str, count: u32) -> Result<EpisodeDataset, EpisodeError> {
        read_dataset(bytes, file, Some(count as usize))
    }

    /// Canonical JSON text (one episode per line, so diffs stay readable).
    pub fn to_json(&self) -> String {
        let mut s = String::from("{\"episodes\": [\n");
        for (i, e) in self.episodes.iter().enumerate() {
            s.push_str(&serde_json::to_string(e).unwrap_or_default());
            s.push_str(if i + 1 < self.episodes.len() { ",\n" } else { "\n" });
        }
        s.push_str("]}\n");
        s
    }

    /// Deterministic gzip of [`EpisodeDataset::to_json`] (no timestamp in the header).
    pub fn to_json_gz(&self) -> Vec<u8> {
        let mut enc = flate2::GzBuilder::new().mtime(0).write(Vec::new(), flate2::Compression::best());
        // Writing to a Vec cannot fail.
        let _ = enc.write_all(self.to_json().as_bytes());
        enc.finish().unwrap_or_default()
    }
}

fn read_dataset(bytes: &[u8], file: &str, limit: Option<usize>) -> Result<EpisodeDataset, EpisodeError> {
    if !bytes.starts_with(&[0x1f, 0x8b]) {
        if bytes.len() as u64 > MAX_EPISODE_FILE_BYTES {
            return Err(EpisodeError::TooLarge { file: file.to_string() });
        }
        return parse_dataset(&mut serde_json::Deserializer::from_slice(bytes), file, limit);
    }
    // Streamed: the JSON text is never held, and a limit stops the decompression too.
    let mut capped = flate2::read::GzDecoder::new(bytes).take(MAX_EPISODE_FILE_BYTES + 1);
    let parsed =
        parse_dataset(&mut serde_json::Deserializer::from_reader(std::io::BufReader::new(&mut capped)), file, limit);
    if capped.limit() == 0 {
        return Err(EpisodeError::TooLarge { file: file.to_string() });
    }
    parsed
}

fn parse_dataset<'de, R: serde_json::de::Read<'de>>(
    de: &mut serde_json::Deserializer<R>,
    file: &str,
    limit: Option<usize>,
) -> Result<EpisodeDataset, EpisodeError> {
    let mut episodes = Vec::new();
    let mut stopped = false;
    let mut track = serde_path_to_error::Track::new();
    let seed = DatasetSeed { limit, episodes: &mut episodes, stopped: &mut stopped };
    let parsed =
        serde::de::DeserializeSeed::deserialize(seed, serde_path_to_error::Deserializer::new(&mut *de, &mut track));
    let parsed = match parsed {
        Err(_) if stopped => Ok(()),
        Ok(()) => de.end(),
        Err(e) => Err(e),
    };
    match parsed {
        Ok(()) => Ok(EpisodeDataset { episodes }),
        Err(e) if e.is_io() => Err(EpisodeError::Gzip { file: file.to_string(), reason: e.to_string() }),
        Err(e) => {
            let path = track.path().to_string();
            Err(invalid(file, if path == "." { "(document)".to_string() } else { path }, e.to_string()))
        }
    }
}

/// `{"episodes": [...]}` read into `episodes`, at most `limit` of them and never more than
/// [`MAX_EPISODES`]. Reaching `limit` sets `stopped` and returns an error, the one way to end a
/// serde parse early.
struct DatasetSeed<'a> {
    limit: Option<usize>,
    episodes: &'a mut Vec<Episode>,
    stopped: &'a mut bool,
}

impl<'de> serde::de::DeserializeSeed<'de> for DatasetSeed<'_> {
    type Value = ();

    fn deserialize<D: serde::Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de> serde::de::Visitor<'de> for DatasetSeed<'_> {
    type Value = ();

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an object {\"episodes\": [...]}")
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = false;
        while let Some(key) = map.next_key::<String>()? {
            if key != "episodes" {
                map.next_value::<serde::de::IgnoredAny>()?;
                continue;
            }
            if seen {
                return Err(serde::de::Error::duplicate_field("episodes"));
            }
            seen = true;
            map.next_value_seed(EpisodeList {
                limit: self.limit,
                episodes: &mut *self.episodes,
                stopped: &mut *self.stopped,
            })?;
        }
        if !seen {
            return Err(serde::de::Error::missing_field("episodes"));
        }
        Ok(())
    }
}

struct EpisodeList<'a> {
    limit: Option<usize>,
    episodes: &'a mut Vec<Episode>,
    stopped: &'a mut bool,
}

impl<'de> serde::de::DeserializeSeed<'de> for EpisodeList<'_> {
    type Value = ();

    fn deserialize<D: serde::Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_seq(self)
    }
}

impl<'de> serde::de::Visitor<'de> for EpisodeList<'_> {
    type Value = ();

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a list of episodes")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        loop {
            if self.limit.is_some_and(|l| self.episodes.len() >= l) {
                *self.stopped = true;
                return Err(serde::de::Error::custom("episode limit reached"));
            }
            let Some(episode) = seq.next_element::<Episode>()? else { return Ok(()) };
            if self.episodes.len() >= MAX_EPISODES {
                return Err(serde::de::Error::custom(format!(
                    "more than {MAX_EPISODES} episodes, the most a file may hold"
                )));
            }
            self.episodes.push(episode);
        }
    }
}

fn node_of(scene: &Scene, p: [f32; 3], file: &str, field: &str) -> Result<NodeId, EpisodeError> {
    if !p.iter().all(|v| v.is_finite()) {
        return Err(invalid(file, field, format!("position {p:?} is not finite")));
    }
    scene.nav.node_at(Vec2::new(p[0], p[2])).ok_or_else(|| {
        invalid(
            file,
            field,
            format!(
                "position [{:.2}, {:.2}, {:.2}] is not a navigation node of scene \"{}\" (position misalignment)",
                p[0],
                p[1],
                p[2],
                scene.name()
            ),
        )
    })
}

/// Checks an episode against `scene` and resolves its nodes. Every value a metric reads is
/// checked against the graph: start ≠ goal, `geodesic_distance` (SPL), `num_action` (SNA), a
/// unit `start_rotation`. `field` prefixes error paths, e.g. `episodes[12]`.
pub fn resolve_episode(
    scene: &Scene,
    scene_index: u32,
    episode: &Episode,
    file: &str,
    field: &str,
) -> Result<ResolvedEpisode, EpisodeError> {
    resolve_episode_cached(scene, scene_index, episode, file, field, &mut ResolveCache::default())
}

/// The graph searches that checking an episode needs, each done once per goal: a dataset has
/// far fewer goals than episodes (the apartment training split: 20,000 episodes, 1,056 goals),
/// and every env of a training run resolves the whole dataset. Keyed by the scene's index in
/// the list the episodes are resolved against; a cache serves one such list.
#[derive(Debug, Default)]
pub struct ResolveCache {
    /// `hops_from(goal)`, by (scene index, goal).
    hops: HashMap<(u32, u32), Vec<u32>>,
    /// `actions_to_goal(goal)`, by (scene index, goal).
    actions: HashMap<(u32, u32), Vec<u32>>,
}

/// [`resolve_episode`] with the graph searches kept in `cache` for the next episodes of the same
/// scenes: the same results, the same errors.
pub fn resolve_episode_cached(
    scene: &Scene,
    scene_index: u32,
    episode: &Episode,
    file: &str,
    field: &str,
    cache: &mut ResolveCache,
) -> Result<ResolvedEpisode, EpisodeError> {
    resolve(scene, scene_index, episode, file, field, cache).map_err(|e| match e {
        EpisodeError::Invalid { file, field, reason } => {
            EpisodeError::Invalid { file, field, reason: format!("{reason} (episode_id \"{}\")", episode.episode_id) }
        }
        other => other,
    })
}

fn resolve(
    scene: &Scene,
    scene_index: u32,
    episode: &Episode,
    file: &str,
    field: &str,
    cache: &mut ResolveCache,
) -> Result<ResolvedEpisode, EpisodeError> {
    if episode.scene_id != scene.name() {
        return Err(invalid(
            file,
            format!("{field}.scene_id"),
            format!("episode is for scene \"{}\", not \"{}\"", episode.scene_id, scene.name()),
        ));
    }
    let start_node = node_of(scene, episode.start_position, file, &format!("{field}.start_position"))?;
    let q = episode.start_rotation;
    let norm = libm::sqrtf(q.iter().map(|v| v * v).sum::<f32>());
    if !norm.is_finite() || (norm - 1.0).abs() > MAX_QUATERNION_NORM_ERROR {
        return Err(invalid(
            file,
            format!("{field}.start_rotation"),
            format!("{q:?} is not a unit quaternion (norm {norm})"),
        ));
    }
    let rotation = Rotation::from_quaternion(episode.start_rotation).ok_or_else(|| {
        invalid(
            file,
            format!("{field}.start_rotation"),
            format!("{:?} is not a yaw about +Y that is a multiple of 90°", episode.start_rotation),
        )
    })?;
    let goal_field = format!("{field}.goals");
    let goal = episode.goals.first().ok_or_else(|| invalid(file, &goal_field, "an episode needs one goal"))?;
    let goal_node = node_of(scene, goal.position, file, &format!("{goal_field}[0].position"))?;
    if goal_node == start_node {
        return Err(invalid(
            file,
            format!("{goal_field}[0].position"),
            "is the start's node; an episode must need at least one move",
        ));
    }
    let h = episode.info.source_height_m;
    if !h.is_finite() || !(0.0..=scene.ceiling_height_m()).contains(&h) {
        return Err(invalid(
            file,
            format!("{field}.info.source_height_m"),
            format!("{h} is not between the floor and the ceiling ({} m)", scene.ceiling_height_m()),
        ));
    }
    // `NavGraph::geodesic_m(start, goal)`, from the goal's cached search (the graph is
    // undirected, so hops from the goal equal hops to it, and a dataset has fewer goals).
    let hops = cache.hops.entry((scene_index, goal_node.0)).or_insert_with(|| scene.nav.hops_from(goal_node));
    let geodesic = match hops[start_node.index()] {
        UNREACHABLE => f32::INFINITY,
        h => h as f32 * scene.nav.grid_m(),
    };
    if (geodesic - episode.info.geodesic_distance).abs() > 1e-3 {
        return Err(invalid(
            file,
            format!("{field}.info.geodesic_distance"),
            format!("is {} but the scene's graph gives {geodesic}", episode.info.geodesic_distance),
        ));
    }
    let start = Pose { node: start_node, rotation };
    // SNA divides by it, so a wrong value skews the metric silently.
    let table = cache.actions.entry((scene_index, goal_node.0)).or_insert_with(|| scene.nav.actions_to_goal(goal_node));
    let fewest = min_actions_in(table, start);
    if fewest != Some(episode.info.num_action) {
        return Err(invalid(
            file,
            format!("{field}.info.num_action"),
            format!(
                "is {} but the scene's graph needs {} (turns, moves and the final STOP)",
                episode.info.num_action,
                fewest.map_or("more than any path: unreachable".into(), |a| a.to_string())
            ),
        ));
    }
    let g = scene.nav.position(goal_node);
    Ok(ResolvedEpisode {
        episode: episode.clone(),
        scene_index,
        start,
        goal: goal_node,
        source_position: Vec3::new(g.x, h, g.y),
    })
}

/// Fewest actions from `start` to reach and STOP on `goal` (SoundSpaces' `num_action`).
pub fn min_actions(scene: &Scene, start: Pose, goal: NodeId) -> Option<u32> {
    min_actions_in(&scene.nav.actions_to_goal(goal), start)
}

/// [`min_actions`] read from the goal's `NavGraph::actions_to_goal` table.
fn min_actions_in(table: &[u32], start: Pose) -> Option<u32> {
    let a = table[start.node.index() * 4 + start.rotation.index()];
    (a != UNREACHABLE).then_some(a + 1)
}

fn round2(v: f32) -> f32 {
    libm::roundf(v * 100.0) / 100.0
}

/// Generates `count` episodes for `scene` with the SoundSpaces filters, deterministically from
/// `seed`. Returns fewer if the scene is too small to satisfy the filters often enough.
pub fn generate_episodes(scene: &Scene, count: u32, seed: u64, id_offset: u32) -> Vec<Episode> {
    let mut rng = Pcg32::new(seed, 0x5eed_e915);
    let nav = &scene.nav;
    let n = nav.len() as u32;
    let mut episodes = Vec::with_capacity(count as usize);
    let max_attempts = count.saturating_mul(200).max(1000);
    let mut attempts = 0;
    while (episodes.len() as u32) < count && attempts < max_attempts {
        attempts += 1;
        let goal = NodeId(rng.below(n));
        let hops = nav.hops_from(goal);
        let table = nav.actions_to_goal(goal);
        // Several starts per goal keeps generation cheap; the goal is redrawn often enough.
        for _ in 0..4 {
            if episodes.len() as u32 >= count {
                break;
            }
            let start = NodeId(rng.below(n));
            let rotation = Rotation::from_quarter_turns(rng.below(4));
            let source_height_m = round2(rng.range_f32(SOURCE_HEIGHT_RANGE_M.0, SOURCE_HEIGHT_RANGE_M.1));
            let h = hops[start.index()];
            if h == UNREACHABLE {
                continue;
            }
            let geodesic = h as f32 * nav.grid_m();
            let euclid = (nav.position(start) - nav.position(goal)).length();
            if geodesic <= MIN_GEODESIC_M || euclid <= 0.0 || geodesic / euclid <= MIN_GEODESIC_TO_EUCLIDEAN {
                continue;
            }
            let num_action = table[start.index() * 4 + rotation.index()] + 1;
            let s = nav.position(start);
            let g = nav.position(goal);
            episodes.push(Episode {
                episode_id: (id_offset + episodes.len() as u32).to_string(),
                scene_id: scene.name().to_string(),
                start_position: [round2(s.x), 0.0, round2(s.y)],
                start_rotation: rotation.to_quaternion(),
                goals: vec![Goal { position: [round2(g.x), 0.0, round2(g.y)], radius: None }],
                info: EpisodeInfo {
                    geodesic_distance: geodesic,
                    num_action,
                    source_height_m,
                    sound: None,
                    sound_variant: None,
                },
            });
        }
    }
    episodes
}

/// Gives every episode a sound drawn from `sound_ids` of `library` (uniform category, uniform
/// variant), deterministically from `seed`.
pub fn assign_sounds(
    episodes: &mut [Episode],
    library: &crate::audio::library::SoundLibrary,
    sound_ids: &[u32],
    seed: u64,
) {
    if sound_ids.is_empty() {
        return;
    }
    let mut rng = Pcg32::new(seed, 0x50_0a_d5);
    for e in episodes {
        let id = sound_ids[rng.below(sound_ids.len() as u32) as usize];
        let variant = rng.below(library.variant_count(id).max(1));
        if let Some(entry) = library.entry(id) {
            e.info.sound = Some(entry.name.clone());
            e.info.sound_variant = Some(variant);
        }
    }
}

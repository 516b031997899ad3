//! Scenes and episodes for training and evaluation: the repository's committed data, or scenes
//! and episodes generated in memory (tests and smoke runs need no files).

use crate::config::{DataConfig, DataSource};
use sasavan_sim::agent::Rotation;
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::library::{SoundLibrary, SoundSelection, REAL_PREFIX, USER_PREFIX};
use sasavan_sim::episode::{assign_sounds, generate_episodes, min_actions, Episode, EpisodeDataset, EpisodeInfo, Goal};
use sasavan_sim::nav::{NodeId, UNREACHABLE};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::{Pose, Scene};
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error("data.{field}: {reason}")]
    Config { field: &'static str, reason: String },
    #[error("reading {file}: {reason}")]
    Read { file: String, reason: String },
    #[error("{0}")]
    Invalid(String),
}

/// Scenes, the episodes on them and the sound library their sounds come from.
#[derive(Clone)]
pub struct Dataset {
    pub scenes: Vec<Arc<Scene>>,
    pub episodes: Vec<Episode>,
    /// Where it came from, for error messages and the model card.
    pub source: String,
    pub library: Arc<SoundLibrary>,
}

/// The sound library training draws from: the embedded bank. Its training categories are the
/// SA² classifier's classes ([`SoundLibrary::train_class_count`], 73).
pub fn sound_library() -> Arc<SoundLibrary> {
    Arc::new(SoundLibrary::embedded())
}

/// The sound library `config.sounds` selects: the embedded bank, the fetched real pack, or both
/// (see [`DataConfig::sounds`]). The real pack is read from `sasavan_sound_pack::cache_dir`.
pub fn sound_library_for(config: &DataConfig) -> Result<Arc<SoundLibrary>, DataError> {
    let library = if config.sounds.includes_real() {
        let cache = sasavan_sound_pack::cache_dir(None);
        sasavan_sound_pack::library(config.sounds, &cache, TRAINING_SAMPLE_RATE_HZ).map_err(|e| DataError::Config {
            field: "sounds",
            reason: format!("{e} (fetch it with `sasavan sounds fetch`)"),
        })?
    } else {
        SoundLibrary::embedded()
    };
    if config.held_out_families.is_empty() {
        return Ok(Arc::new(library));
    }
    library
        .with_held_out_families(&config.held_out_families)
        .map(Arc::new)
        .map_err(|e| DataError::Config { field: "held_out_families", reason: e.to_string() })
}

/// The sample rate the policy hears at (the SoundSpaces spectrogram recipe's 16 kHz).
const TRAINING_SAMPLE_RATE_HZ: u32 = 16_000;

/// Seed salt for re-drawing committed episodes' sounds from a non-embedded library.
const RESOUND_SEED_SALT: u64 = 0x5e_1e_c7;

/// A dataset name (`train`, `val_heard`, `val_unheard`, `test_heard`, `test_unheard`,
/// `val_unheard_family`, `test_unheard_family`): the scene split is the part before `_`, the
/// suffix says which sounds the episodes carry. The `_unheard_family` sets are the `_unheard`
/// tasks with sounds of the families the config holds out of training
/// ([`DataConfig::held_out_families`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitName {
    pub scenes: Split,
    /// `true` for the held-out (unheard) sounds of the scene split.
    pub unheard: bool,
    /// `true` for sounds of the held-out families.
    pub held_out_family: bool,
}

impl SplitName {
    pub const ALL: [&'static str; 7] = [
        "train",
        "val_heard",
        "val_unheard",
        "test_heard",
        "test_unheard",
        "val_unheard_family",
        "test_unheard_family",
    ];

    pub fn parse(name: &str) -> Result<SplitName, DataError> {
        let (scenes, unheard, held_out_family) = match name {
            "train" => (Split::Train, false, false),
            "val_heard" => (Split::Val, false, false),
            "val_unheard" => (Split::Val, true, false),
            "test_heard" => (Split::Test, false, false),
            "test_unheard" => (Split::Test, true, false),
            "val_unheard_family" => (Split::Val, true, true),
            "test_unheard_family" => (Split::Test, true, true),
            other => {
                return Err(DataError::Config {
                    field: "split",
                    reason: format!("\"{other}\" is not a dataset; expected one of {}", SplitName::ALL.join(", ")),
                })
            }
        };
        Ok(SplitName { scenes, unheard, held_out_family })
    }

    /// The committed episode file's stem: the family sets reuse the unheard sets' tasks.
    pub fn dataset_stem(self) -> String {
        let scenes = self.scenes.name();
        match (self.unheard, self.scenes) {
            (_, Split::Train) => scenes.to_string(),
            (false, _) => format!("{scenes}_heard"),
            (true, _) => format!("{scenes}_unheard"),
        }
    }

    /// The sound split its episodes draw from.
    pub fn sound_split(self) -> SoundSplit {
        match (self.unheard, self.scenes) {
            (false, _) | (true, Split::Train) => SoundSplit::Train,
            (true, Split::Val) => SoundSplit::Val,
            (true, Split::Test) => SoundSplit::Test,
        }
    }
}

impl Dataset {
    /// The distinct sound categories of the episodes, sorted.
    pub fn sound_categories(&self) -> Vec<String> {
        let mut v: Vec<String> = self.episodes.iter().filter_map(|e| e.info.sound.clone()).collect();
        v.sort();
        v.dedup();
        v
    }
}

pub use sasavan_vec_env::layout::scenes_root;

fn read(path: &Path) -> Result<Vec<u8>, DataError> {
    std::fs::read(path).map_err(|e| DataError::Read { file: path.display().to_string(), reason: e.to_string() })
}

/// One sound bank, for evaluating a policy on the sounds of that bank alone
/// (`sasavan-train eval --bank`): a policy trained on `data.sounds = "both"` has heard and
/// unheard categories in each bank, and the issue asks for each bank's numbers separately.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EvalBank {
    /// The embedded procedural bank: the committed episodes keep their own (embedded) sounds.
    Embedded,
    /// The recorded pack (`real/<name>`): every episode's sound is re-drawn (seeded) from the
    /// pack's categories of the split's sound split.
    Real,
}

impl EvalBank {
    /// Whether library entry `name` belongs to this bank.
    pub fn holds(self, name: &str) -> bool {
        name.starts_with(REAL_PREFIX) == (self == EvalBank::Real)
    }
}

impl core::str::FromStr for EvalBank {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "embedded" => Ok(EvalBank::Embedded),
            "real" => Ok(EvalBank::Real),
            other => Err(format!("unknown sound bank \"{other}\" (known: embedded, real)")),
        }
    }
}

/// The library an evaluation restricted to `bank` needs: the config's banks plus `bank`.
fn selection_with(selection: SoundSelection, bank: Option<EvalBank>) -> SoundSelection {
    match (selection, bank) {
        (s, None) => s,
        (SoundSelection::Embedded, Some(EvalBank::Embedded)) => SoundSelection::Embedded,
        (SoundSelection::Real, Some(EvalBank::Real)) => SoundSelection::Real,
        _ => SoundSelection::Both,
    }
}

/// Loads one split as the config says. `seed` drives generated episodes.
pub fn load_split(config: &DataConfig, split_name: &str, seed: u64) -> Result<Dataset, DataError> {
    load_split_from_bank(config, split_name, seed, None)
}

/// [`load_split`], with every episode's sound from `bank` only when one is given (see
/// [`EvalBank`]); the library then holds the config's banks and `bank`.
pub fn load_split_from_bank(
    config: &DataConfig,
    split_name: &str,
    seed: u64,
    bank: Option<EvalBank>,
) -> Result<Dataset, DataError> {
    let family: Family = config.family.parse().map_err(|e: sasavan_sim::scene_gen::ParseNameError| {
        DataError::Config { field: "family", reason: e.to_string() }
    })?;
    let split = SplitName::parse(split_name)?;
    if split.held_out_family && config.held_out_families.is_empty() {
        return Err(DataError::Config {
            field: "held_out_families",
            reason: format!(
                "{split_name} draws sounds of the families held out of training, but the config holds none out"
            ),
        });
    }
    let config = &DataConfig { sounds: selection_with(config.sounds, bank), ..config.clone() };
    match config.source {
        DataSource::Generated => generated(config, family, split, seed, bank),
        DataSource::Files => from_files(config, family, split_name, split, seed, bank),
    }
}

/// The ids of `library`'s entries the episodes of `name` draw from (its sound split, or the
/// held-out families), of `bank` only when one is given.
fn split_sound_ids(library: &SoundLibrary, name: SplitName, bank: Option<EvalBank>) -> Vec<u32> {
    let ids = if name.held_out_family { library.held_out_family_ids() } else { library.in_split(name.sound_split()) };
    match bank {
        None => ids,
        Some(b) => ids.into_iter().filter(|&i| library.entry(i).is_some_and(|e| b.holds(&e.name))).collect(),
    }
}

fn from_files(
    config: &DataConfig,
    family: Family,
    dataset_name: &str,
    split_name: SplitName,
    seed: u64,
    bank: Option<EvalBank>,
) -> Result<Dataset, DataError> {
    let root = scenes_root();
    let dir = root.join(family.name()).join(split_name.scenes.name());
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| DataError::Read {
            file: dir.display().to_string(),
            reason: format!("{e} (run `sasavan scenes generate`, or use data.source = \"generated\")"),
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    let mut scenes = Vec::new();
    for p in &paths {
        let name = p.display().to_string();
        scenes.push(Arc::new(Scene::from_json(&read(p)?, &name).map_err(|e| DataError::Invalid(e.to_string()))?));
    }
    let ep_path = sasavan_vec_env::layout::episodes_file(&root, family.name(), &split_name.dataset_stem());
    let name = ep_path.display().to_string();
    let mut episodes =
        EpisodeDataset::from_bytes(&read(&ep_path)?, &name).map_err(|e| DataError::Invalid(e.to_string()))?.episodes;
    let library = sound_library_for(config)?;
    let mut source = name;
    // The committed episodes carry embedded sounds: kept as they are for the embedded bank (or
    // an embedded-only library), re-drawn from the library (or the real bank) otherwise.
    // With families held out, every set is re-drawn: committed episodes may carry their sounds.
    let redraw = split_name.held_out_family
        || !config.held_out_families.is_empty()
        || match bank {
            Some(b) => b == EvalBank::Real,
            None => config.sounds != SoundSelection::Embedded,
        };
    if redraw {
        let sound_ids = split_sound_ids(&library, split_name, bank);
        if sound_ids.is_empty() {
            return Err(DataError::Invalid(format!("{dataset_name}: the sound library has no sounds for it")));
        }
        assign_sounds(&mut episodes, &library, &sound_ids, seed ^ RESOUND_SEED_SALT);
        let drawn_from = if bank.is_some() { SoundSelection::Real } else { config.sounds };
        source = format!("{source} with {:?} sounds", drawn_from).to_lowercase();
        if split_name.held_out_family {
            source = format!("{source} of the held-out families {}", config.held_out_families.join(", "));
        }
    }
    Ok(Dataset { scenes, episodes, source, library })
}

fn generated(
    config: &DataConfig,
    family: Family,
    name: SplitName,
    seed: u64,
    bank: Option<EvalBank>,
) -> Result<Dataset, DataError> {
    let split = name.scenes;
    let count = if config.generated_scenes == 0 { family.scene_count(split) } else { config.generated_scenes };
    let mut scenes = Vec::new();
    let mut episodes = Vec::new();
    for index in 0..count {
        let file = generate_scene(family, split, index);
        let name = format!("generated:{}", file.name);
        let scene = Scene::from_file(file, &name).map_err(|e| DataError::Invalid(e.to_string()))?;
        let scene_seed = seed ^ (u64::from(index) << 32) ^ 0x5ca1_ab1e;
        let offset = episodes.len() as u32;
        let n = config.generated_episodes_per_scene;
        if config.fixed_goal_per_scene {
            let range = (config.min_start_distance_m, config.max_start_distance_m);
            episodes.extend(fixed_goal_episodes(&scene, n, range, scene_seed, offset));
        } else {
            episodes.extend(generate_episodes(&scene, n, scene_seed, offset));
        }
        scenes.push(Arc::new(scene));
    }
    if episodes.is_empty() {
        return Err(DataError::Invalid(format!("no episodes could be generated for {family} {split}")));
    }
    // Sounds as the committed datasets get them: training sounds, or the split's held-out ones.
    let library = sound_library_for(config)?;
    let sound_ids = if config.generated_sounds { split_sound_ids(&library, name, bank) } else { Vec::new() };
    assign_sounds(&mut episodes, &library, &sound_ids, seed ^ 0x50_0a_d5);
    let source = format!(
        "generated {family}/{split}: {count} scenes × {} episodes{}",
        config.generated_episodes_per_scene,
        if config.fixed_goal_per_scene {
            format!(
                ", one goal per scene, starts {}–{} m away",
                config.min_start_distance_m, config.max_start_distance_m
            )
        } else {
            String::new()
        }
    );
    Ok(Dataset { scenes, episodes, source, library })
}

/// Episodes that all lead to one goal node of `scene` (the node with the most candidate starts),
/// from random starts whose geodesic distance lies in `(min_m, max_m)` (at least one hop). A tiny
/// task for tests: the goal is learnable from depth alone.
pub fn fixed_goal_episodes(
    scene: &Scene,
    count: u32,
    (min_m, max_m): (f32, f32),
    seed: u64,
    id_offset: u32,
) -> Vec<Episode> {
    let nav = &scene.nav;
    let grid = nav.grid_m();
    let max_hops = (max_m / grid).floor().max(1.0) as u32;
    let min_hops = ((min_m / grid).ceil() as u32).clamp(1, max_hops);
    let candidates = |goal: NodeId| -> Vec<u32> {
        let hops = nav.hops_from(goal);
        (0..nav.len() as u32)
            .filter(|&i| hops[i as usize] != UNREACHABLE && (min_hops..=max_hops).contains(&hops[i as usize]))
            .collect()
    };
    let mut best = (NodeId(0), Vec::new());
    for g in 0..nav.len() as u32 {
        let c = candidates(NodeId(g));
        if c.len() > best.1.len() {
            best = (NodeId(g), c);
        }
    }
    let (goal, starts) = best;
    if starts.is_empty() {
        return Vec::new();
    }
    let mut rng = Pcg32::new(seed, 0xf1ed);
    let g = nav.position(goal);
    let round2 = |v: f32| (v * 100.0).round() / 100.0;
    (0..count)
        .filter_map(|k| {
            let start = NodeId(starts[rng.below(starts.len() as u32) as usize]);
            let rotation = Rotation::from_quarter_turns(rng.below(4));
            let s = nav.position(start);
            let num_action = min_actions(scene, Pose { node: start, rotation }, goal)?;
            Some(Episode {
                episode_id: (id_offset + k).to_string(),
                scene_id: scene.name().to_string(),
                start_position: [round2(s.x), 0.0, round2(s.y)],
                start_rotation: rotation.to_quaternion(),
                goals: vec![Goal { position: [round2(g.x), 0.0, round2(g.y)], radius: None }],
                info: EpisodeInfo {
                    geodesic_distance: nav.geodesic_m(start, goal)?,
                    num_action,
                    source_height_m: 1.0,
                    sound: None,
                    sound_variant: None,
                },
            })
        })
        .collect()
}

/// Every scene file under the scenes folder (`{family}/{split}/*.json`, `examples/*.json`), by
/// scene name, so an episode file can name scenes from any split.
fn all_scene_files(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![root.join("examples")];
    for family in ["apartment", "house"] {
        for split in Split::ALL {
            dirs.push(root.join(family).join(split.name()));
        }
    }
    for dir in dirs {
        if let Ok(entries) = std::fs::read_dir(&dir) {
            out.extend(
                entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "json")),
            );
        }
    }
    out.sort();
    out
}

/// Any episode file (Habitat JSON, `.json` or `.json.gz`) with the scenes it names, found in
/// `scenes_dir` (if given) or among the repository's scenes; `library` resolves its sounds.
/// A sound name the library only has as a user sound (`user/<name>`) is mapped to it, so an
/// episode file written for a folder of recordings works with `--sounds DIR`.
pub fn load_episode_file(
    path: &Path,
    scenes_dir: Option<&Path>,
    library: Arc<SoundLibrary>,
) -> Result<Dataset, DataError> {
    let name = path.display().to_string();
    let mut episodes =
        EpisodeDataset::from_bytes(&read(path)?, &name).map_err(|e| DataError::Invalid(e.to_string()))?.episodes;
    if episodes.is_empty() {
        return Err(DataError::Invalid(format!("{name}: episodes: the file holds no episodes")));
    }
    for e in &mut episodes {
        if let Some(sound) = &e.info.sound {
            let user = format!("{USER_PREFIX}{sound}");
            if library.find(sound).is_none() && library.find(&user).is_some() {
                e.info.sound = Some(user);
            }
        }
    }
    let wanted: std::collections::BTreeSet<&str> = episodes.iter().map(|e| e.scene_id.as_str()).collect();
    let candidates = match scenes_dir {
        Some(dir) => {
            let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
                .map_err(|e| DataError::Read { file: dir.display().to_string(), reason: e.to_string() })?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .collect();
            v.sort();
            v
        }
        None => all_scene_files(&scenes_root()),
    };
    let mut scenes = Vec::new();
    for p in candidates {
        let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
        if !wanted.contains(stem) {
            continue;
        }
        let file = p.display().to_string();
        let scene = Scene::from_json(&read(&p)?, &file).map_err(|e| DataError::Invalid(e.to_string()))?;
        if wanted.contains(scene.name()) && scenes.iter().all(|s: &Arc<Scene>| s.name() != scene.name()) {
            scenes.push(Arc::new(scene));
        }
    }
    for w in &wanted {
        if scenes.iter().all(|s| s.name() != *w) {
            return Err(DataError::Invalid(format!(
                "{name}: scene_id \"{w}\": no scene file {w}.json found{}",
                scenes_dir.map(|d| format!(" in {}", d.display())).unwrap_or_else(|| " under scenes/".into())
            )));
        }
    }
    Ok(Dataset { scenes, episodes, source: name, library })
}

/// The embedded library plus the recordings in `dir` (WAV, OGG, FLAC; one category per
/// subfolder, or per file at the top or in a SoundSpaces `1s_all` folder), added as unheard
/// `user/<category>` sounds. Returns the library and the files that could not be decoded.
pub fn library_with_sound_folder(dir: &Path, sample_rate_hz: u32) -> Result<(SoundLibrary, Vec<String>), DataError> {
    if !dir.is_dir() {
        return Err(DataError::Config {
            field: "sounds",
            reason: format!("\"{}\" is neither `heard`, `unheard` nor a folder of sound files", dir.display()),
        });
    }
    let (sounds, problems) = sasavan_sound_pack::load_sound_folder(dir, sample_rate_hz)
        .map_err(|e| DataError::Read { file: dir.display().to_string(), reason: e.to_string() })?;
    if sounds.is_empty() {
        return Err(DataError::Invalid(format!(
            "{}: no decodable sound files (WAV, OGG, FLAC){}",
            dir.display(),
            if problems.is_empty() { String::new() } else { format!("; {}", problems.join("; ")) }
        )));
    }
    Ok((SoundLibrary::embedded().with_user_sounds(sounds), problems))
}

/// What `sasavan-train eval --sounds` asks for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SoundChoice {
    /// The training categories (SoundSpaces' `test_multiple`).
    Heard,
    /// The split's held-out categories (`test_multiple_unheard`).
    Unheard,
    /// The families held out of training (`data.held_out_families`), on the unheard tasks.
    UnheardFamily,
    /// A folder of recordings: the episodes get these sounds instead.
    Folder(PathBuf),
}

impl SoundChoice {
    /// `heard`, `unheard`, `unheard-family`, or else a folder path.
    pub fn parse(text: &str) -> SoundChoice {
        match text {
            "heard" => SoundChoice::Heard,
            "unheard" => SoundChoice::Unheard,
            "unheard-family" | "unheard_family" => SoundChoice::UnheardFamily,
            dir => SoundChoice::Folder(PathBuf::from(dir)),
        }
    }
}

/// The sounds of an evaluation: `--sounds` (heard, unheard or a folder) and `--bank`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EvalSounds {
    pub choice: SoundChoice,
    /// Only the sounds of this bank (committed splits only).
    pub bank: Option<EvalBank>,
}

/// The episodes an evaluation runs on: the committed (or generated) dataset `split` with
/// `sounds`, or an episode file; with a sound folder, every episode gets one of the folder's
/// sounds (deterministically from `seed`) unless the file already names folder sounds.
pub fn load_eval_data(
    config: &DataConfig,
    split: &str,
    sounds: &EvalSounds,
    episodes_file: Option<&Path>,
    scenes_dir: Option<&Path>,
    sample_rate_hz: u32,
    seed: u64,
) -> Result<(Dataset, Vec<String>), DataError> {
    let EvalSounds { choice: sounds, bank } = sounds;
    let bank = *bank;
    if bank.is_some() && (episodes_file.is_some() || matches!(sounds, SoundChoice::Folder(_))) {
        return Err(DataError::Config {
            field: "bank",
            reason: "a sound bank applies to the committed splits only, not to --episodes or a sound folder".into(),
        });
    }
    let (library, problems) = match sounds {
        SoundChoice::Folder(dir) => {
            let (lib, problems) = library_with_sound_folder(dir, sample_rate_hz)?;
            (Arc::new(lib), problems)
        }
        _ => {
            let config = DataConfig { sounds: selection_with(config.sounds, bank), ..config.clone() };
            (sound_library_for(&config)?, Vec::new())
        }
    };
    let mut data = match episodes_file {
        Some(file) => load_episode_file(file, scenes_dir, library.clone())?,
        None => {
            let name = match (split, sounds) {
                ("train", _) => "train".to_string(),
                (s, _) if s.contains('_') => s.to_string(),
                (s, SoundChoice::Unheard) => format!("{s}_unheard"),
                (s, SoundChoice::UnheardFamily) => format!("{s}_unheard_family"),
                (s, _) => format!("{s}_heard"),
            };
            let mut d = load_split_from_bank(config, &name, seed, bank)?;
            d.library = library.clone();
            d
        }
    };
    if let SoundChoice::Folder(dir) = sounds {
        let folder_ids: Vec<u32> = (0..library.entries().len() as u32)
            .filter(|&i| library.entry(i).is_some_and(|e| e.name.starts_with(USER_PREFIX)))
            .collect();
        let names_folder_sounds =
            data.episodes.iter().all(|e| e.info.sound.as_deref().is_some_and(|s| s.starts_with(USER_PREFIX)));
        if !names_folder_sounds {
            assign_sounds(&mut data.episodes, &library, &folder_ids, seed ^ 0x50_f0_1d);
            data.source = format!("{} with the sounds of {}", data.source, dir.display());
        }
    }
    Ok((data, problems))
}

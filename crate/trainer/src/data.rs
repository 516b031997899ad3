//! Scenes and episodes for training and evaluation: the repository's committed data, or scenes
//! and episodes generated in memory (tests and smoke runs need no files).

use crate::config::{DataConfig, DataSource};
use sasavan_sim::agent::Rotation;
use sasavan_sim::audio::library::{SoundLibrary, USER_PREFIX};
use sasavan_sim::episode::{assign_sounds, generate_episodes, min_actions, Episode, EpisodeDataset, EpisodeInfo, Goal};
use sasavan_sim::nav::{NodeId, UNREACHABLE};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::{Pose, Scene};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use sasavan_vec_env::data::{selection_with, CommittedTask};
pub use sasavan_vec_env::data::{split_sound_ids, DataError, Dataset, EvalBank, SplitName};

/// The sound library training draws from: the embedded bank. Its training categories are the
/// SA² classifier's classes ([`SoundLibrary::train_class_count`], 73).
pub fn sound_library() -> Arc<SoundLibrary> {
    Arc::new(SoundLibrary::embedded())
}

/// The sound library `config.sounds` selects: the embedded bank, the fetched real pack, or both
/// (see [`DataConfig::sounds`]). The real pack is read from `sasavan_sound_pack::cache_dir`.
pub fn sound_library_for(config: &DataConfig) -> Result<Arc<SoundLibrary>, DataError> {
    sasavan_vec_env::data::sound_library(config.sounds, &config.held_out_families)
}

pub use sasavan_vec_env::layout::scenes_root;

fn read(path: &Path) -> Result<Vec<u8>, DataError> {
    std::fs::read(path).map_err(|e| DataError::Read {
        file: path.display().to_string(),
        reason: e.to_string(),
        kind: e.kind(),
    })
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
        DataSource::Files => from_files(config, family, split_name, seed, bank),
    }
}

fn from_files(
    config: &DataConfig,
    family: Family,
    dataset_name: &str,
    seed: u64,
    bank: Option<EvalBank>,
) -> Result<Dataset, DataError> {
    // `config.sounds` already holds `bank`'s bank (load_split_from_bank); the shared loader adds it again, idempotently.
    sasavan_vec_env::data::load_committed(
        &scenes_root(),
        &CommittedTask {
            family,
            dataset: dataset_name,
            sounds: config.sounds,
            held_out_families: &config.held_out_families,
            seed,
            bank,
        },
    )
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
                .map_err(|e| DataError::Read {
                    file: dir.display().to_string(),
                    reason: e.to_string(),
                    kind: e.kind(),
                })?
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
    let (sounds, problems) =
        sasavan_sound_pack::load_sound_folder(dir, sample_rate_hz).map_err(|e| DataError::Read {
            file: dir.display().to_string(),
            reason: e.to_string(),
            kind: std::io::ErrorKind::InvalidData,
        })?;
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

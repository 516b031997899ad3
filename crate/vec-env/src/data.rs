//! The committed task data an env is built from, for every native tool (the trainer, the CLI
//! through it, and the Python package): a family's scenes, one of its episode datasets and the
//! sound library the episodes' sounds come from, with the sounds re-drawn (seeded) when the
//! library is not the embedded bank the files were written with, or when whole sound families are
//! held out of training. One place, so that `gymnasium.make("sasavan/AudioGoal-v0", ...)` gives
//! exactly the episodes and sounds a `sasavan-train` config trains and validates on.

use crate::layout;
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::library::{SoundLibrary, SoundSelection, REAL_PREFIX};
use sasavan_sim::episode::{assign_sounds, Episode, EpisodeDataset};
use sasavan_sim::scene_gen::{Family, Split};
use sasavan_sim::Scene;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Why task data could not be loaded. `field` names the config field (`data.<field>`) or the
/// argument that was wrong; `file` the file that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error("data.{field}: {reason}")]
    Config { field: &'static str, reason: String },
    #[error("reading {file}: {reason}")]
    Read { file: String, reason: String, kind: std::io::ErrorKind },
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

impl Dataset {
    /// The distinct sound categories of the episodes, sorted.
    pub fn sound_categories(&self) -> Vec<String> {
        let mut v: Vec<String> = self.episodes.iter().filter_map(|e| e.info.sound.clone()).collect();
        v.sort();
        v.dedup();
        v
    }
}

/// The sample rate the policy hears at (the SoundSpaces spectrogram recipe's 16 kHz).
pub const TRAINING_SAMPLE_RATE_HZ: u32 = 16_000;

/// Seed salt for re-drawing committed episodes' sounds from a non-embedded library.
const RESOUND_SEED_SALT: u64 = 0x5e_1e_c7;

/// A dataset name (`train`, `val_heard`, `val_unheard`, `test_heard`, `test_unheard`,
/// `val_unheard_family`, `test_unheard_family`): the scene split is the part before `_`, the
/// suffix says which sounds the episodes carry. The `_unheard_family` sets are the `_unheard`
/// tasks with sounds of the families held out of training.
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

/// One sound bank, for evaluating a policy on the sounds of that bank alone
/// (`sasavan-train eval --bank`): a policy trained on `data.sounds = "both"` has heard and
/// unheard categories in each bank, and each bank's numbers are reported separately.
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

/// The library an evaluation restricted to `bank` needs: `selection`'s banks plus `bank`.
pub fn selection_with(selection: SoundSelection, bank: Option<EvalBank>) -> SoundSelection {
    match (selection, bank) {
        (s, None) => s,
        (SoundSelection::Embedded, Some(EvalBank::Embedded)) => SoundSelection::Embedded,
        (SoundSelection::Real, Some(EvalBank::Real)) => SoundSelection::Real,
        _ => SoundSelection::Both,
    }
}

/// The sound library `selection` names (the embedded bank, the fetched real pack, or both), with
/// `held_out_families` moved out of training. The real pack is read from
/// `sasavan_sound_pack::cache_dir` (`$SASAVAN_SOUND_CACHE` or `.cache/sound-pack`).
pub fn sound_library(selection: SoundSelection, held_out_families: &[String]) -> Result<Arc<SoundLibrary>, DataError> {
    let library = if selection.includes_real() {
        let cache = sasavan_sound_pack::cache_dir(None);
        sasavan_sound_pack::library(selection, &cache, TRAINING_SAMPLE_RATE_HZ).map_err(|e| DataError::Config {
            field: "sounds",
            reason: format!("{e} (fetch it with `sasavan sounds fetch`)"),
        })?
    } else {
        SoundLibrary::embedded()
    };
    if held_out_families.is_empty() {
        return Ok(Arc::new(library));
    }
    library
        .with_held_out_families(held_out_families)
        .map(Arc::new)
        .map_err(|e| DataError::Config { field: "held_out_families", reason: e.to_string() })
}

/// The ids of `library`'s entries the episodes of `name` draw from (its sound split, or the
/// held-out families), of `bank` only when one is given.
pub fn split_sound_ids(library: &SoundLibrary, name: SplitName, bank: Option<EvalBank>) -> Vec<u32> {
    let ids = if name.held_out_family { library.held_out_family_ids() } else { library.in_split(name.sound_split()) };
    match bank {
        None => ids,
        Some(b) => ids.into_iter().filter(|&i| library.entry(i).is_some_and(|e| b.holds(&e.name))).collect(),
    }
}

fn read(path: &Path) -> Result<Vec<u8>, DataError> {
    std::fs::read(path).map_err(|e| DataError::Read {
        file: path.display().to_string(),
        reason: e.to_string(),
        kind: e.kind(),
    })
}

/// What to load: a family's committed dataset `dataset` (a [`SplitName`]) with the sounds of
/// `sounds`, `held_out_families` held out of training, and `seed` for re-drawn sounds (the
/// trainer passes `run.seed` for the training set and `run.seed + 1` for validation).
#[derive(Clone, Debug)]
pub struct CommittedTask<'a> {
    pub family: Family,
    pub dataset: &'a str,
    pub sounds: SoundSelection,
    pub held_out_families: &'a [String],
    pub seed: u64,
    /// Only the sounds of this bank (see [`EvalBank`]); the library then holds `sounds`' banks
    /// and this one.
    pub bank: Option<EvalBank>,
}

/// Loads the scenes of `task`'s scene split under `root` and its episode file, with the sound
/// library and sounds as [`CommittedTask`] says. The committed episodes carry embedded sounds:
/// they are kept as they are for the embedded bank, and re-drawn (seeded) from the library (or
/// the real bank) otherwise; with families held out every set is re-drawn, since a committed
/// episode may carry one of their sounds.
pub fn load_committed(root: &Path, task: &CommittedTask) -> Result<Dataset, DataError> {
    let split_name = SplitName::parse(task.dataset)?;
    if split_name.held_out_family && task.held_out_families.is_empty() {
        return Err(DataError::Config {
            field: "held_out_families",
            reason: format!(
                "{} draws sounds of the families held out of training, but none are held out",
                task.dataset
            ),
        });
    }
    let selection = selection_with(task.sounds, task.bank);
    let dir = root.join(task.family.name()).join(split_name.scenes.name());
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| DataError::Read {
            file: dir.display().to_string(),
            reason: format!("{e} (run `sasavan scenes generate`, or use data.source = \"generated\")"),
            kind: e.kind(),
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(DataError::Invalid(format!("no scene files in {}", dir.display())));
    }
    let mut scenes = Vec::with_capacity(paths.len());
    for p in &paths {
        let name = p.display().to_string();
        scenes.push(Arc::new(Scene::from_json(&read(p)?, &name).map_err(|e| DataError::Invalid(e.to_string()))?));
    }
    let ep_path = layout::episodes_file(root, task.family.name(), &split_name.dataset_stem());
    let name = ep_path.display().to_string();
    let mut episodes =
        EpisodeDataset::from_bytes(&read(&ep_path)?, &name).map_err(|e| DataError::Invalid(e.to_string()))?.episodes;
    let library = sound_library(selection, task.held_out_families)?;
    let mut source = name;
    let redraw = split_name.held_out_family
        || !task.held_out_families.is_empty()
        || match task.bank {
            Some(b) => b == EvalBank::Real,
            None => selection != SoundSelection::Embedded,
        };
    if redraw {
        let sound_ids = split_sound_ids(&library, split_name, task.bank);
        if sound_ids.is_empty() {
            return Err(DataError::Invalid(format!("{}: the sound library has no sounds for it", task.dataset)));
        }
        assign_sounds(&mut episodes, &library, &sound_ids, task.seed ^ RESOUND_SEED_SALT);
        let drawn_from = if task.bank.is_some() { SoundSelection::Real } else { selection };
        source = format!("{source} with {:?} sounds", drawn_from).to_lowercase();
        if split_name.held_out_family {
            source = format!("{source} of the held-out families {}", task.held_out_families.join(", "));
        }
    }
    Ok(Dataset { scenes, episodes, source, library })
}

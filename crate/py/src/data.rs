//! The Python arguments that name a task (family, split, sounds, sound bank, held-out families)
//! and the committed data they load, through the loader the trainer uses
//! (`sasavan_vec_env::data`): scenes under `scenes/{family}/{split}/`, episodes under
//! `scenes/episodes/{family}/{dataset}.json.gz`, sounds from the embedded bank or the fetched
//! real pack. Names are parsed by the simulator's own `Family` / `Split` so the accepted values
//! cannot drift.

use sasavan_sim::audio::library::SoundSelection;
use sasavan_sim::env::{EnvConfig, EpisodeOrder};
use sasavan_sim::scene_gen::{Family, Split};
use sasavan_vec_env::data::{CommittedTask, Dataset};
use std::path::{Path, PathBuf};

/// Why an env could not be built; each variant becomes one Python exception type.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A keyword argument has a value the env does not accept (Python `ValueError`).
    #[error("{argument}: {reason}")]
    Argument { argument: &'static str, reason: String },
    /// The shared loader's error (`sasavan_vec_env::data`): a file missing or unreadable
    /// (Python `FileNotFoundError` / `OSError`), or data that does not parse or validate
    /// (`ValueError`). Its config field names become the keyword arguments' names.
    #[error("{}", data_message(.0))]
    Data(#[from] sasavan_vec_env::data::DataError),
}

/// The shared loader's message in the Python API's words: `data.sounds` is the `sound_bank`
/// argument here, and a missing folder gets the hint a Python user needs.
fn data_message(e: &sasavan_vec_env::data::DataError) -> String {
    use sasavan_vec_env::data::DataError as D;
    match e {
        D::Config { field, reason } => {
            let argument = match *field {
                "sounds" => "sound_bank",
                other => other,
            };
            format!("{argument}: {reason}")
        }
        D::Read { .. } => {
            format!("{e} (run `sasavan scenes generate` / `sasavan episodes generate`, or pass scenes_root=)")
        }
        D::Invalid(_) => e.to_string(),
    }
}

/// Which sounds a task's episodes carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskSounds {
    /// The training categories (SoundSpaces' `test_multiple`).
    Heard,
    /// The split's held-out categories (`test_multiple_unheard`).
    Unheard,
    /// The unheard tasks with sounds of the families held out of training.
    UnheardFamily,
}

/// Which committed episodes an env runs: a family, a scene split and whose sounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Task {
    pub family: Family,
    pub split: Split,
    pub sounds: TaskSounds,
}

impl Task {
    /// Parses the Python keyword arguments; errors name the argument.
    pub fn parse(family: &str, split: &str, sounds: &str) -> Result<Task, DataError> {
        let family: Family = family.parse().map_err(|e: sasavan_sim::scene_gen::ParseNameError| {
            DataError::Argument { argument: "family", reason: e.to_string() }
        })?;
        let split: Split = split.parse().map_err(|e: sasavan_sim::scene_gen::ParseNameError| DataError::Argument {
            argument: "split",
            reason: e.to_string(),
        })?;
        let sounds = match (sounds, split) {
            ("heard", _) => TaskSounds::Heard,
            ("unheard" | "unheard_family", Split::Train) => {
                return Err(DataError::Argument {
                    argument: "sounds",
                    reason: "the train split has training (heard) sounds only; use split=\"val\" or \"test\"".into(),
                })
            }
            ("unheard", _) => TaskSounds::Unheard,
            ("unheard_family", _) => TaskSounds::UnheardFamily,
            (other, _) => {
                return Err(DataError::Argument {
                    argument: "sounds",
                    reason: format!("unknown sounds \"{other}\" (expected one of: heard, unheard, unheard_family)"),
                })
            }
        };
        Ok(Task { family, split, sounds })
    }

    /// The dataset's name (`sasavan_vec_env::data::SplitName`): `train`, `val_heard`,
    /// `test_unheard`, `test_unheard_family`, ...
    pub fn dataset(self) -> String {
        match (self.split, self.sounds) {
            (Split::Train, _) => "train".into(),
            (split, TaskSounds::Heard) => format!("{split}_heard"),
            (split, TaskSounds::Unheard) => format!("{split}_unheard"),
            (split, TaskSounds::UnheardFamily) => format!("{split}_unheard_family"),
        }
    }

    /// Training walks the episodes in random order, evaluation in dataset order.
    pub fn default_order(self) -> EpisodeOrder {
        if self.split == Split::Train {
            EpisodeOrder::Shuffled
        } else {
            EpisodeOrder::Sequential
        }
    }
}

/// The sound library a task draws from, as a training config's `data` table says it
/// (`sounds`, `held_out_families`, and the run seed that re-draws the committed episodes'
/// sounds): the `sound_bank`, `held_out_families` and `sound_seed` keyword arguments.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SoundOptions {
    pub bank: SoundSelection,
    pub held_out_families: Vec<String>,
    pub seed: u64,
}

impl SoundOptions {
    /// Parses the keyword arguments; errors name the argument.
    pub fn parse(bank: &str, held_out_families: Option<Vec<String>>, seed: u64) -> Result<SoundOptions, DataError> {
        let bank: SoundSelection =
            bank.parse().map_err(|reason: String| DataError::Argument { argument: "sound_bank", reason })?;
        Ok(SoundOptions { bank, held_out_families: held_out_families.unwrap_or_default(), seed })
    }
}

/// The repository's `scenes/` folder: the `scenes_root` argument, else the native tools' one
/// ([`sasavan_vec_env::layout::scenes_root`]).
pub fn scenes_root(explicit: Option<&str>) -> PathBuf {
    explicit.map_or_else(sasavan_vec_env::layout::scenes_root, PathBuf::from)
}

/// Loads and validates the scenes and episodes of `task` under `root`, with its sound library,
/// through the loader the trainer uses (`sasavan_vec_env::data`), so the same arguments give the
/// same episodes and sounds as a `sasavan-train` config.
pub fn load_task(root: &Path, task: Task, sounds: &SoundOptions) -> Result<Dataset, DataError> {
    let dataset = task.dataset();
    Ok(sasavan_vec_env::data::load_committed(
        root,
        &CommittedTask {
            family: task.family,
            dataset: &dataset,
            sounds: sounds.bank,
            held_out_families: &sounds.held_out_families,
            seed: sounds.seed,
            bank: None,
        },
    )?)
}

/// The env config from the `env_config` argument (a JSON object in `EnvConfig`'s serde form,
/// e.g. a model card's `config.env`; missing fields keep their defaults), with the
/// `episode_order` and `max_episode_steps` arguments applied on top.
pub fn env_config(
    json: Option<&str>,
    episode_order: Option<&str>,
    max_episode_steps: Option<u32>,
    task: Task,
) -> Result<EnvConfig, DataError> {
    let mut config: EnvConfig = match json {
        None => EnvConfig { episode_order: task.default_order(), ..EnvConfig::default() },
        Some(text) => serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text)).map_err(|e| {
            DataError::Argument { argument: "env_config", reason: format!("{}: {}", e.path(), e.inner()) }
        })?,
    };
    if let Some(order) = episode_order {
        config.episode_order = match order {
            "sequential" => EpisodeOrder::Sequential,
            "shuffled" => EpisodeOrder::Shuffled,
            other => {
                return Err(DataError::Argument {
                    argument: "episode_order",
                    reason: format!("unknown order \"{other}\" (expected one of: sequential, shuffled)"),
                })
            }
        };
    }
    if let Some(steps) = max_episode_steps {
        if steps == 0 {
            return Err(DataError::Argument { argument: "max_episode_steps", reason: "must be at least 1".into() });
        }
        config.max_episode_steps = steps;
    }
    Ok(config)
}

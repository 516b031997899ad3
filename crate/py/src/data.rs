//! The committed task data an env is built from: scenes under `scenes/{family}/{split}/` and the
//! episodes under `scenes/episodes/{family}/{dataset}.json.gz`, the layout `sasavan scenes
//! generate` and `sasavan episodes generate` write (and the CLI and trainer read). Names are
//! parsed by the simulator's own `Family` / `Split` so the accepted values cannot drift.

use sasavan_sim::env::{EnvConfig, EpisodeOrder};
use sasavan_sim::episode::{Episode, EpisodeDataset};
use sasavan_sim::scene_gen::{Family, Split};
use sasavan_sim::Scene;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Why an env could not be built; each variant becomes one Python exception type.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A keyword argument has a value the env does not accept (Python `ValueError`).
    #[error("{argument}: {reason}")]
    Argument { argument: &'static str, reason: String },
    /// A data file is missing or unreadable (Python `FileNotFoundError` / `OSError`).
    #[error(
        "reading {file}: {source} (run `sasavan scenes generate` / `sasavan episodes generate`, or pass scenes_root=)"
    )]
    Read { file: String, source: std::io::Error },
    /// A data file exists but does not parse or validate (Python `ValueError`).
    #[error("{0}")]
    Invalid(String),
}

/// Which committed episodes an env runs: a family, a scene split and whose sounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Task {
    pub family: Family,
    pub split: Split,
    /// The val/test episodes with held-out sounds (`{split}_unheard`) instead of training ones.
    pub unheard: bool,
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
        let unheard = match (sounds, split) {
            ("heard", _) => false,
            ("unheard", Split::Train) => {
                return Err(DataError::Argument {
                    argument: "sounds",
                    reason: "the train split has training (heard) sounds only; use split=\"val\" or \"test\"".into(),
                })
            }
            ("unheard", _) => true,
            (other, _) => {
                return Err(DataError::Argument {
                    argument: "sounds",
                    reason: format!("unknown sounds \"{other}\" (expected one of: heard, unheard)"),
                })
            }
        };
        Ok(Task { family, split, unheard })
    }

    /// The episode file's stem: `train`, `val_heard`, `test_unheard`, ...
    pub fn dataset(self) -> String {
        match (self.split, self.unheard) {
            (Split::Train, _) => "train".into(),
            (split, false) => format!("{split}_heard"),
            (split, true) => format!("{split}_unheard"),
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

/// The repository's `scenes/` folder: the `scenes_root` argument, else the native tools' one
/// ([`sasavan_vec_env::layout::scenes_root`]).
pub fn scenes_root(explicit: Option<&str>) -> PathBuf {
    explicit.map_or_else(sasavan_vec_env::layout::scenes_root, PathBuf::from)
}

/// Scenes and episodes of one task, loaded once and shared by every env built from them.
pub struct TaskData {
    pub scenes: Vec<Arc<Scene>>,
    pub episodes: Vec<Episode>,
    /// The episode file, for error messages.
    pub source: String,
}

fn read(path: &Path) -> Result<Vec<u8>, DataError> {
    std::fs::read(path).map_err(|source| DataError::Read { file: path.display().to_string(), source })
}

/// Loads and validates the scenes and episodes of `task` under `root`.
pub fn load_task(root: &Path, task: Task) -> Result<TaskData, DataError> {
    let dir = root.join(task.family.name()).join(task.split.name());
    let entries =
        std::fs::read_dir(&dir).map_err(|source| DataError::Read { file: dir.display().to_string(), source })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(DataError::Invalid(format!("no scene files in {}", dir.display())));
    }
    let mut scenes = Vec::with_capacity(paths.len());
    for path in &paths {
        let name = path.display().to_string();
        let scene = Scene::from_json(&read(path)?, &name).map_err(|e| DataError::Invalid(e.to_string()))?;
        scenes.push(Arc::new(scene));
    }
    let path = sasavan_vec_env::layout::episodes_file(root, task.family.name(), &task.dataset());
    let source = path.display().to_string();
    let episodes =
        EpisodeDataset::from_bytes(&read(&path)?, &source).map_err(|e| DataError::Invalid(e.to_string()))?.episodes;
    Ok(TaskData { scenes, episodes, source })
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

//! One `AudioGoalEnv` behind Python (`sasavan._native.NativeEnv`); `sasavan.env.AudioGoalEnv`
//! wraps it in the Gymnasium API (spaces, `np_random`, argument checks).

use crate::convert::{env_error, info_dict, no_panic, observation_dict, ObservationTransfer};
use crate::data::{env_config, load_task, scenes_root, DataError, SoundOptions, Task};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use sasavan_sim::agent::Action;
use sasavan_sim::audio::library::SoundLibrary;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig};
use std::sync::{Arc, Mutex};

/// What every env constructor takes, parsed and loaded once.
pub struct EnvSetup {
    pub data: sasavan_vec_env::data::Dataset,
    pub config: EnvConfig,
    pub library: Arc<SoundLibrary>,
}

impl EnvSetup {
    #[allow(clippy::too_many_arguments, reason = "one parameter per Python keyword argument")]
    pub fn load(
        family: &str,
        split: &str,
        sounds: &str,
        sound_options: &SoundOptions,
        env_config_json: Option<&str>,
        episode_order: Option<&str>,
        max_episode_steps: Option<u32>,
        root: Option<&str>,
    ) -> Result<EnvSetup, DataError> {
        let task = Task::parse(family, split, sounds)?;
        let config = env_config(env_config_json, episode_order, max_episode_steps, task)?;
        let data = load_task(&scenes_root(root), task, sound_options)?;
        let library = data.library.clone();
        Ok(EnvSetup { data, config, library })
    }

    /// Episodes `index, index + count, ...` of the task: one of `count` disjoint shards that
    /// together hold every episode once (the vector env's sequential order, Ray's evaluation).
    pub fn shard(&self, index: u32, count: u32) -> Result<Vec<sasavan_sim::episode::Episode>, DataError> {
        let total = self.data.episodes.len();
        if count == 0 || index >= count || count as usize > total {
            return Err(DataError::Argument {
                argument: "shard",
                reason: format!(
                    "({index}, {count}) is not a shard of the {total} episodes of {}: needs index < count <= {total}",
                    self.data.source
                ),
            });
        }
        Ok(self.data.episodes.iter().skip(index as usize).step_by(count as usize).cloned().collect())
    }

    /// An env over `episodes` (all of the task's when `None`).
    pub fn build(&self, episodes: Option<&[sasavan_sim::episode::Episode]>) -> PyResult<AudioGoalEnv> {
        let episodes = episodes.unwrap_or(&self.data.episodes);
        AudioGoalEnv::with_library(
            self.data.scenes.clone(),
            self.library.clone(),
            episodes,
            self.config.clone(),
            &self.data.source,
        )
        .map_err(env_error)
    }
}

/// The env config's observation sizes and depth range, for the Python side's spaces.
pub fn spaces_dict<'py>(py: Python<'py>, config: &EnvConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("depth_shape", (config.depth.height, config.depth.width, 1u32))?;
    let spectrogram =
        sasavan_sim::audio::spectrogram::SpectrogramShape::binaural_one_second(config.audio.acoustics.sample_rate_hz);
    d.set_item("spectrogram_shape", (spectrogram.freq_bins, spectrogram.frames, spectrogram.channels))?;
    let depth_high = if config.depth.normalize { 1.0 } else { config.depth.max_depth_m };
    d.set_item("depth_high", depth_high)?;
    d.set_item("max_episode_steps", config.max_episode_steps)?;
    Ok(d)
}

/// Parses a Gymnasium action (an integer 0–3, SoundSpaces ids).
pub fn action_of(id: i64) -> PyResult<Action> {
    u32::try_from(id).ok().and_then(Action::from_id).ok_or_else(|| {
        PyValueError::new_err(format!(
            "action: {id} is not an action id (0 STOP, 1 MOVE_FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT)"
        ))
    })
}

#[pyclass(module = "sasavan._native")]
pub struct NativeEnv {
    env: Mutex<AudioGoalEnv>,
    spaces: Py<PyDict>,
    num_episodes: u32,
    train_class_count: u32,
    episode_sounds: Vec<Option<String>>,
    transfer: ObservationTransfer,
}

impl NativeEnv {
    fn env(&self) -> PyResult<std::sync::MutexGuard<'_, AudioGoalEnv>> {
        self.env.lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err("the env panicked in an earlier call; make a new one")
        })
    }
}

#[pymethods]
impl NativeEnv {
    #[new]
    #[allow(clippy::too_many_arguments, reason = "one parameter per Python keyword argument")]
    #[pyo3(signature = (family, split, sounds, env_config=None, episode_order=None, max_episode_steps=None, scenes_root=None, zero_copy=false, shard=None, sound_bank="embedded", held_out_families=None, sound_seed=0))]
    fn new(
        py: Python<'_>,
        family: &str,
        split: &str,
        sounds: &str,
        env_config: Option<&str>,
        episode_order: Option<&str>,
        max_episode_steps: Option<u32>,
        scenes_root: Option<&str>,
        zero_copy: bool,
        shard: Option<(u32, u32)>,
        sound_bank: &str,
        held_out_families: Option<Vec<String>>,
        sound_seed: u64,
    ) -> PyResult<NativeEnv> {
        let sound_options = SoundOptions::parse(sound_bank, held_out_families, sound_seed)?;
        let setup = py.detach(|| {
            EnvSetup::load(
                family,
                split,
                sounds,
                &sound_options,
                env_config,
                episode_order,
                max_episode_steps,
                scenes_root,
            )
        })?;
        let shard_episodes = shard.map(|(index, count)| setup.shard(index, count)).transpose()?;
        let episodes = shard_episodes.as_deref().unwrap_or(&setup.data.episodes);
        let env = setup.build(Some(episodes))?;
        let episode_sounds = episodes.iter().map(|e| e.info.sound.clone()).collect();
        let spaces = spaces_dict(py, &setup.config)?.unbind();
        Ok(NativeEnv {
            num_episodes: env.episodes().len() as u32,
            train_class_count: setup.library.train_class_count(),
            episode_sounds,
            env: Mutex::new(env),
            spaces,
            transfer: if zero_copy { ObservationTransfer::View } else { ObservationTransfer::Copy },
        })
    }

    /// Observation sizes and bounds: `depth_shape`, `spectrogram_shape`, `depth_high`.
    #[getter]
    fn spaces(&self, py: Python<'_>) -> Py<PyDict> {
        self.spaces.clone_ref(py)
    }

    #[getter]
    fn num_episodes(&self) -> u32 {
        self.num_episodes
    }

    /// Number of SA² classifier classes (the training sound categories).
    #[getter]
    fn train_class_count(&self) -> u32 {
        self.train_class_count
    }

    /// Each episode's sound category (library name, e.g. `real/dog_bark`), in the env's
    /// episode order; `None` for an episode without one.
    #[getter]
    fn episode_sounds(&self) -> Vec<Option<String>> {
        self.episode_sounds.clone()
    }

    /// `(obs, info)` of the next episode; a seed re-seeds the env and rewinds its episode order.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyTuple>> {
        let mut env = self.env()?;
        let (obs, info) = no_panic("reset", || env.reset(seed))?;
        PyTuple::new(py, [observation_dict(py, &obs, self.transfer)?.into_any(), info_dict(py, &info)?.into_any()])
    }

    /// `(obs, reward, terminated, truncated, info)`; `info["metrics"]` on the last step.
    fn step<'py>(&self, py: Python<'py>, action: i64) -> PyResult<Bound<'py, PyTuple>> {
        let action = action_of(action)?;
        let mut env = self.env()?;
        let r = no_panic("step", || env.step(action))?;
        let items: [Bound<'py, PyAny>; 5] = [
            observation_dict(py, &r.observation, self.transfer)?.into_any(),
            r.reward.into_pyobject(py)?.into_any(),
            pyo3::types::PyBool::new(py, r.terminated).to_owned().into_any(),
            pyo3::types::PyBool::new(py, r.truncated).to_owned().into_any(),
            info_dict(py, &r.info)?.into_any(),
        ];
        PyTuple::new(py, items)
    }
}

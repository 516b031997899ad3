//! AV-WaN's waypoint env behind Python (`sasavan._native.NativeWaypointEnv`):
//! `sasavan.waypoint.AudioGoalWaypointEnv` wraps it in the Gymnasium API. One step is one of the
//! 81 waypoints of the 9 × 9 lattice around the agent (40 = STOP), walked by the simulator's
//! planner in up to 10 primitive steps; the observation adds the geometric, acoustic and action
//! maps to the last primitive observation.

use crate::convert::{info_dict, no_panic, tensor_copy};
use crate::data::{DataError, SoundOptions};
use crate::env::EnvSetup;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use sasavan_sim::scene_gen::Family;
use sasavan_sim::waypoint::{
    WaypointEnv, WaypointEnvConfig, WaypointInfo, WaypointObservation, WAYPOINT_COUNT, WAYPOINT_SIDE,
};
use std::sync::Mutex;

/// The waypoint env's config: the `env_config` argument (a `WaypointEnvConfig` as JSON, `{"env":
/// {...}, "maps": {...}}`, e.g. an AV-WaN model card's `config.env`), else the reference's setup
/// for the family (`WaypointEnvConfig::for_family`).
fn waypoint_config(family: &str, json: Option<&str>) -> Result<WaypointEnvConfig, DataError> {
    match json {
        Some(text) => serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text)).map_err(|e| {
            DataError::Argument { argument: "env_config", reason: format!("{}: {}", e.path(), e.inner()) }
        }),
        None => {
            let family: Family = family.parse().map_err(|e: sasavan_sim::scene_gen::ParseNameError| {
                DataError::Argument { argument: "family", reason: e.to_string() }
            })?;
            Ok(WaypointEnvConfig::for_family(family))
        }
    }
}

#[pyclass(module = "sasavan._native")]
pub struct NativeWaypointEnv {
    env: Mutex<WaypointEnv>,
    spaces: Py<PyDict>,
    num_episodes: u32,
    train_class_count: u32,
}

impl NativeWaypointEnv {
    fn env(&self) -> PyResult<std::sync::MutexGuard<'_, WaypointEnv>> {
        self.env.lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err("the env panicked in an earlier call; make a new one")
        })
    }
}

/// `{"depth", "spectrogram", "gm", "am", "action_map"}`, fresh arrays (the SoundSpaces sensor
/// names AV-WaN uses).
fn waypoint_observation_dict<'py>(py: Python<'py>, obs: &WaypointObservation) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (name, tensor) in obs.named() {
        dict.set_item(name, tensor_copy(py, tensor)?)?;
    }
    Ok(dict)
}

/// The primitive env's info after the waypoint's last step, plus the agent's map pose and what
/// the waypoint did (`waypoint`, `primitive_actions`, `primitive_rewards`, `end`).
fn waypoint_info_dict<'py>(py: Python<'py>, info: &WaypointInfo) -> PyResult<Bound<'py, PyDict>> {
    let dict = info_dict(py, &info.primitive)?;
    dict.set_item("map_cell", (info.map_pose.cell.row, info.map_pose.cell.col))?;
    dict.set_item("map_heading", info.map_pose.heading.quarter_turns())?;
    if let Some(x) = &info.execution {
        let execution = PyDict::new(py);
        execution.set_item("waypoint", x.waypoint.index())?;
        execution.set_item("target_cell", (x.target.row, x.target.col))?;
        execution.set_item("primitive_actions", PyList::new(py, x.primitive_actions.iter().map(|a| a.id()))?)?;
        execution.set_item("primitive_rewards", PyList::new(py, &x.primitive_rewards)?)?;
        let end = serde_json::to_value(x.end).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
        execution.set_item("end", end)?;
        dict.set_item("execution", execution)?;
    }
    Ok(dict)
}

#[pymethods]
impl NativeWaypointEnv {
    #[new]
    #[allow(clippy::too_many_arguments, reason = "one parameter per Python keyword argument")]
    #[pyo3(signature = (family, split, sounds, env_config=None, episode_order=None, max_episode_steps=None, scenes_root=None, sound_bank="embedded", held_out_families=None, sound_seed=0))]
    fn new(
        py: Python<'_>,
        family: &str,
        split: &str,
        sounds: &str,
        env_config: Option<&str>,
        episode_order: Option<&str>,
        max_episode_steps: Option<u32>,
        scenes_root: Option<&str>,
        sound_bank: &str,
        held_out_families: Option<Vec<String>>,
        sound_seed: u64,
    ) -> PyResult<NativeWaypointEnv> {
        let config = waypoint_config(family, env_config)?;
        let sound_options = SoundOptions::parse(sound_bank, held_out_families, sound_seed)?;
        let primitive_json = serde_json::to_string(&config.env)
            .map_err(|e| DataError::Argument { argument: "env_config", reason: e.to_string() })?;
        // Without an env_config the reference setup has no episode order of its own: training
        // walks the episodes shuffled, evaluation in dataset order, as the primitive env does.
        let default_order = match (env_config, split) {
            (Some(_), _) => None,
            (None, "train") => Some("shuffled"),
            (None, _) => Some("sequential"),
        };
        let episode_order = episode_order.or(default_order);
        let setup = py.detach(|| {
            EnvSetup::load(
                family,
                split,
                sounds,
                &sound_options,
                Some(&primitive_json),
                episode_order,
                max_episode_steps,
                scenes_root,
            )
        })?;
        let inner = setup.build(None)?;
        let num_episodes = inner.episodes().len() as u32;
        let env = WaypointEnv::from_env(inner, config.maps.clone())
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("env_config: {e}")))?;
        let spaces = crate::env::spaces_dict(py, &setup.config)?;
        let ego = config.maps.egocentric_cells;
        let acoustic = config.maps.acoustic_egocentric_cells;
        spaces.set_item("gm_shape", (ego, ego, 2u32))?;
        spaces.set_item("am_shape", (acoustic, acoustic, 1u32))?;
        spaces.set_item("action_map_shape", (WAYPOINT_SIDE, WAYPOINT_SIDE, 1u32))?;
        spaces.set_item("waypoints", WAYPOINT_COUNT)?;
        Ok(NativeWaypointEnv {
            num_episodes,
            train_class_count: setup.library.train_class_count(),
            env: Mutex::new(env),
            spaces: spaces.unbind(),
        })
    }

    /// Observation sizes: the primitive env's, plus `gm_shape`, `am_shape`, `action_map_shape`
    /// and `waypoints` (81).
    #[getter]
    fn spaces(&self, py: Python<'_>) -> Py<PyDict> {
        self.spaces.clone_ref(py)
    }

    #[getter]
    fn num_episodes(&self) -> u32 {
        self.num_episodes
    }

    #[getter]
    fn train_class_count(&self) -> u32 {
        self.train_class_count
    }

    /// `(obs, info)` of the next episode; a seed re-seeds the env and the planner.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyTuple>> {
        let mut env = self.env()?;
        let (obs, info) = no_panic("reset", || env.reset(seed))?;
        PyTuple::new(py, [waypoint_observation_dict(py, &obs)?.into_any(), waypoint_info_dict(py, &info)?.into_any()])
    }

    /// Walks waypoint `waypoint` (0..81, 40 = STOP): `(obs, reward, terminated, truncated,
    /// info)`, the reward summed over its primitive steps; `info["metrics"]` on the last step.
    fn step<'py>(&self, py: Python<'py>, waypoint: i64) -> PyResult<Bound<'py, PyTuple>> {
        let index = u32::try_from(waypoint).map_err(|_| {
            pyo3::exceptions::PyValueError::new_err(format!(
                "waypoint: {waypoint} is not a waypoint index (0..{WAYPOINT_COUNT}, {} = STOP)",
                WAYPOINT_COUNT / 2
            ))
        })?;
        let mut env = self.env()?;
        let r = no_panic("step", || env.step(index))?
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("waypoint: {e}")))?;
        let items: [Bound<'py, PyAny>; 5] = [
            waypoint_observation_dict(py, &r.observation)?.into_any(),
            r.reward.into_pyobject(py)?.into_any(),
            pyo3::types::PyBool::new(py, r.terminated).to_owned().into_any(),
            pyo3::types::PyBool::new(py, r.truncated).to_owned().into_any(),
            waypoint_info_dict(py, &r.info)?.into_any(),
        ];
        PyTuple::new(py, items)
    }
}

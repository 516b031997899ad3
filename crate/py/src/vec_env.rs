//! The Rust `VecEnv` behind Python (`sasavan._native.NativeVecEnv`); `sasavan.vector` wraps it
//! as a Gymnasium `VectorEnv`.
//!
//! A step releases the GIL for the whole Rust part: stepping the envs on the worker threads and
//! copying their observations into one batch buffer per tensor. Back under the GIL the buffers
//! become numpy arrays without a further copy (`PyArray::from_vec`).

use crate::convert::{class_id_or_minus_one, no_panic, vec_env_error};
use crate::data::{DataError, SoundOptions};
use crate::env::{spaces_dict, EnvSetup};
use numpy::{PyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use sasavan_sim::agent::Action;
use sasavan_sim::env::{EpisodeOrder, Observation, StepInfo};
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_vec_env::{VecEnv, VecStepResult};
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::time::Instant;

/// Observations of every env, stacked env-major into one buffer per tensor.
struct ObsBatch {
    depth: Vec<f32>,
    spectrogram: Vec<f32>,
}

impl ObsBatch {
    fn with_capacity(n: usize, depth_len: usize, spectrogram_len: usize) -> ObsBatch {
        ObsBatch { depth: Vec::with_capacity(n * depth_len), spectrogram: Vec::with_capacity(n * spectrogram_len) }
    }

    fn push(&mut self, obs: &Observation) {
        self.depth.extend_from_slice(&obs.depth.data);
        self.spectrogram.extend_from_slice(&obs.spectrogram.data);
    }
}

/// One info field per env, as Gymnasium's vector info holds them (arrays of `num_envs`).
#[derive(Default)]
struct InfoBatch {
    sound_class_id: Vec<i64>,
    location_target: Vec<f32>,
    distance_to_goal: Vec<f32>,
    episode_index: Vec<u32>,
    step: Vec<u32>,
    collision: Vec<bool>,
    shortest_path_action: Vec<i64>,
    node: Vec<u32>,
    rotation: Vec<u32>,
    goal_node: Vec<u32>,
}

impl InfoBatch {
    fn push(&mut self, info: &StepInfo) {
        self.sound_class_id.push(class_id_or_minus_one(info.sound_class_id));
        self.location_target.extend_from_slice(&info.location_target);
        self.distance_to_goal.push(info.distance_to_goal_m);
        self.episode_index.push(info.episode_index);
        self.step.push(info.step);
        self.collision.push(info.collision);
        self.shortest_path_action.push(i64::from(info.shortest_path_action.id()));
        self.node.push(info.pose.node.0);
        self.rotation.push(info.pose.rotation.quarter_turns());
        self.goal_node.push(info.goal.0);
    }

    /// Zeros where an env has no such info (the `final_info` of envs that did not finish).
    fn push_absent(&mut self) {
        self.sound_class_id.push(0);
        self.location_target.extend_from_slice(&[0.0; 3]);
        self.distance_to_goal.push(0.0);
        self.episode_index.push(0);
        self.step.push(0);
        self.collision.push(false);
        self.shortest_path_action.push(0);
        self.node.push(0);
        self.rotation.push(0);
        self.goal_node.push(0);
    }

    /// The fields into `dict`, each with its `_name` presence mask (Gymnasium's convention).
    fn fill<'py>(self, dict: &Bound<'py, PyDict>, mask: &Bound<'py, PyArray1<bool>>) -> PyResult<()> {
        let py = dict.py();
        let n = self.step.len();
        let set = |name: &str, value: Bound<'py, PyAny>| -> PyResult<()> {
            dict.set_item(name, value)?;
            dict.set_item(format!("_{name}"), mask)
        };
        set("sound_class_id", PyArray::from_vec(py, self.sound_class_id).into_any())?;
        set("location_target", PyArray::from_vec(py, self.location_target).reshape([n, 3])?.into_any())?;
        set("distance_to_goal", PyArray::from_vec(py, self.distance_to_goal).into_any())?;
        set("episode_index", PyArray::from_vec(py, self.episode_index).into_any())?;
        set("step", PyArray::from_vec(py, self.step).into_any())?;
        set("collision", PyArray::from_vec(py, self.collision).into_any())?;
        set("shortest_path_action", PyArray::from_vec(py, self.shortest_path_action).into_any())?;
        set("node", PyArray::from_vec(py, self.node).into_any())?;
        set("rotation", PyArray::from_vec(py, self.rotation).into_any())?;
        set("goal_node", PyArray::from_vec(py, self.goal_node).into_any())?;
        Ok(())
    }
}

/// The metrics of the episodes that ended this step, per env (zeros where none ended), by
/// their names in `EpisodeMetrics`' serde form (so the names live in one place).
struct MetricsBatch {
    columns: BTreeMap<String, Vec<f32>>,
}

impl MetricsBatch {
    fn new() -> MetricsBatch {
        MetricsBatch { columns: BTreeMap::new() }
    }

    fn push(&mut self, m: Option<&EpisodeMetrics>) {
        let fields = match serde_json::to_value(m.copied().unwrap_or_default()) {
            Ok(serde_json::Value::Object(fields)) => fields,
            _ => return,
        };
        let present = m.is_some();
        for (name, v) in fields {
            let v = if present { v.as_f64().unwrap_or(f64::NAN) as f32 } else { 0.0 };
            self.columns.entry(name).or_default().push(v);
        }
    }

    fn fill<'py>(self, dict: &Bound<'py, PyDict>, mask: &Bound<'py, PyArray1<bool>>) -> PyResult<()> {
        for (name, column) in self.columns {
            dict.set_item(format!("_{name}"), mask)?;
            dict.set_item(name, PyArray::from_vec(dict.py(), column))?;
        }
        Ok(())
    }
}

/// What one vectorised step gathered without the GIL.
struct StepBatch {
    obs: ObsBatch,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    info: InfoBatch,
    /// Per env: did its episode end this step.
    ended: Vec<bool>,
    final_info: InfoBatch,
    final_metrics: MetricsBatch,
    /// The finished episodes' last observations, by env index.
    final_obs: Vec<(u32, Observation)>,
}

#[pyclass(module = "sasavan._native")]
pub struct NativeVecEnv {
    /// `None` once closed.
    env: Mutex<Option<VecEnv>>,
    num_envs: u32,
    depth_shape: [usize; 3],
    spectrogram_shape: [usize; 3],
    spaces: Py<PyDict>,
    train_class_count: u32,
}

impl NativeVecEnv {
    fn with_env<T: Send>(&self, py: Python<'_>, work: impl FnOnce(&mut VecEnv) -> PyResult<T> + Send) -> PyResult<T> {
        let mut guard = self.env.lock().map_err(|_| PyRuntimeError::new_err("the vector env panicked earlier"))?;
        let env = guard.as_mut().ok_or_else(|| PyRuntimeError::new_err("the vector env is closed"))?;
        py.detach(|| work(env))
    }

    fn lens(&self) -> (usize, usize, usize) {
        let n = self.num_envs as usize;
        (n, self.depth_shape.iter().product(), self.spectrogram_shape.iter().product())
    }

    fn obs_dict<'py>(&self, py: Python<'py>, obs: ObsBatch) -> PyResult<Bound<'py, PyDict>> {
        let n = self.num_envs as usize;
        let [dh, dw, dc] = self.depth_shape;
        let [sf, st, sc] = self.spectrogram_shape;
        let dict = PyDict::new(py);
        dict.set_item("depth", PyArray::from_vec(py, obs.depth).reshape([n, dh, dw, dc])?)?;
        dict.set_item("spectrogram", PyArray::from_vec(py, obs.spectrogram).reshape([n, sf, st, sc])?)?;
        Ok(dict)
    }
}

/// The actions of one step, checked: one per env, each a SoundSpaces id.
fn actions_of(ids: &[i64]) -> PyResult<Vec<Action>> {
    ids.iter()
        .enumerate()
        .map(|(i, &id)| {
            u32::try_from(id).ok().and_then(Action::from_id).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "actions[{i}]: {id} is not an action id (0 STOP, 1 MOVE_FORWARD, 2 TURN_LEFT, 3 TURN_RIGHT)"
                ))
            })
        })
        .collect()
}

fn gather(results: Vec<VecStepResult>, depth_len: usize, spectrogram_len: usize) -> StepBatch {
    let n = results.len();
    let mut batch = StepBatch {
        obs: ObsBatch::with_capacity(n, depth_len, spectrogram_len),
        rewards: Vec::with_capacity(n),
        terminated: Vec::with_capacity(n),
        truncated: Vec::with_capacity(n),
        info: InfoBatch::default(),
        ended: Vec::with_capacity(n),
        final_info: InfoBatch::default(),
        final_metrics: MetricsBatch::new(),
        final_obs: Vec::new(),
    };
    for (i, r) in results.into_iter().enumerate() {
        batch.obs.push(&r.observation);
        batch.rewards.push(f64::from(r.reward));
        batch.terminated.push(r.terminated);
        batch.truncated.push(r.truncated);
        batch.info.push(&r.info);
        batch.ended.push(r.final_info.is_some());
        match &r.final_info {
            Some(last) => {
                batch.final_info.push(last);
                batch.final_metrics.push(last.episode_metrics.as_ref());
            }
            None => {
                batch.final_info.push_absent();
                batch.final_metrics.push(None);
            }
        }
        if let Some(obs) = r.final_observation {
            batch.final_obs.push((i as u32, obs));
        }
    }
    batch
}

#[pymethods]
impl NativeVecEnv {
    /// `num_envs` envs on `threads` worker threads (default: one per core, at most one per
    /// env). Shuffled order: every env holds all episodes, env `i` seeded `seed + i` at reset.
    /// Sequential order: env `i` holds episodes `i, i + n, i + 2n, ...`, so together they run
    /// the split once.
    #[new]
    #[allow(clippy::too_many_arguments, reason = "one parameter per Python keyword argument")]
    #[pyo3(signature = (num_envs, family, split, sounds, env_config=None, episode_order=None, max_episode_steps=None, scenes_root=None, threads=None, sound_bank="embedded", held_out_families=None, sound_seed=0))]
    fn new(
        py: Python<'_>,
        num_envs: u32,
        family: &str,
        split: &str,
        sounds: &str,
        env_config: Option<&str>,
        episode_order: Option<&str>,
        max_episode_steps: Option<u32>,
        scenes_root: Option<&str>,
        threads: Option<u32>,
        sound_bank: &str,
        held_out_families: Option<Vec<String>>,
        sound_seed: u64,
    ) -> PyResult<NativeVecEnv> {
        if num_envs == 0 {
            return Err(DataError::Argument { argument: "num_envs", reason: "must be at least 1".into() }.into());
        }
        if threads == Some(0) {
            return Err(DataError::Argument { argument: "threads", reason: "must be at least 1".into() }.into());
        }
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
        let episode_count = setup.data.episodes.len();
        let sharded = setup.config.episode_order == EpisodeOrder::Sequential;
        if sharded && (num_envs as usize) > episode_count {
            return Err(DataError::Argument {
                argument: "num_envs",
                reason: format!(
                    "{num_envs} envs share the {episode_count} episodes of {} in sequential order; use at most {episode_count}",
                    setup.data.source
                ),
            }
            .into());
        }
        let envs = py.detach(|| {
            (0..num_envs)
                .map(|i| if sharded { setup.build(Some(&setup.shard(i, num_envs)?)) } else { setup.build(None) })
                .collect::<PyResult<Vec<_>>>()
        })?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get() as u32);
        let env = VecEnv::new(envs, threads.unwrap_or(cores)).map_err(vec_env_error)?;
        let spaces = spaces_dict(py, &setup.config)?;
        let depth = &setup.config.depth;
        let spectrogram = sasavan_sim::audio::spectrogram::SpectrogramShape::binaural_one_second(
            setup.config.audio.acoustics.sample_rate_hz,
        );
        Ok(NativeVecEnv {
            env: Mutex::new(Some(env)),
            num_envs,
            depth_shape: [depth.height as usize, depth.width as usize, 1],
            spectrogram_shape: [spectrogram.freq_bins, spectrogram.frames, spectrogram.channels],
            spaces: spaces.unbind(),
            train_class_count: setup.library.train_class_count(),
        })
    }

    #[getter]
    fn num_envs(&self) -> u32 {
        self.num_envs
    }

    #[getter]
    fn spaces(&self, py: Python<'_>) -> Py<PyDict> {
        self.spaces.clone_ref(py)
    }

    #[getter]
    fn train_class_count(&self) -> u32 {
        self.train_class_count
    }

    /// `(obs, info)` of every env; env `i` gets seed `seed + i`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyTuple>> {
        let (n, depth_len, spectrogram_len) = self.lens();
        let (obs, info) = self.with_env(py, |env| {
            let results = no_panic("reset", || env.reset(seed))?.map_err(vec_env_error)?;
            let mut obs = ObsBatch::with_capacity(n, depth_len, spectrogram_len);
            let mut info = InfoBatch::default();
            for (o, i) in &results {
                obs.push(o);
                info.push(i);
            }
            Ok((obs, info))
        })?;
        let info_dict = PyDict::new(py);
        info.fill(&info_dict, &PyArray::from_vec(py, vec![true; n]))?;
        PyTuple::new(py, [self.obs_dict(py, obs)?.into_any(), info_dict.into_any()])
    }

    /// `(obs, rewards, terminated, truncated, info, final_obs)` with same-step auto-reset:
    /// where an episode ended, `obs` and `info` are the next episode's first, and
    /// `info["final_info"]` (with `metrics`) and `final_obs` (a list of `(env, obs)`) the
    /// ended one's last.
    fn step<'py>(&self, py: Python<'py>, actions: PyReadonlyArray1<'py, i64>) -> PyResult<Bound<'py, PyTuple>> {
        let (n, depth_len, spectrogram_len) = self.lens();
        let actions = actions_of(actions.as_slice()?)?;
        if actions.len() != n {
            return Err(PyValueError::new_err(format!("actions: expected {n} actions, got {}", actions.len())));
        }
        let batch = self.with_env(py, |env| {
            let results = no_panic("step", || env.step(&actions))?.map_err(vec_env_error)?;
            Ok(gather(results, depth_len, spectrogram_len))
        })?;
        let all = PyArray::from_vec(py, vec![true; n]);
        let info = PyDict::new(py);
        batch.info.fill(&info, &all)?;
        let final_obs = PyList::empty(py);
        if batch.ended.iter().any(|&e| e) {
            let ended = PyArray::from_vec(py, batch.ended);
            let final_info = PyDict::new(py);
            batch.final_info.fill(&final_info, &ended)?;
            let metrics = PyDict::new(py);
            batch.final_metrics.fill(&metrics, &ended)?;
            final_info.set_item("metrics", metrics)?;
            final_info.set_item("_metrics", &ended)?;
            info.set_item("final_info", final_info)?;
            info.set_item("_final_info", &ended)?;
            for (i, obs) in &batch.final_obs {
                final_obs.append((
                    i,
                    crate::convert::observation_dict(py, obs, crate::convert::ObservationTransfer::Copy)?,
                ))?;
            }
        }
        let items: [Bound<'py, PyAny>; 6] = [
            self.obs_dict(py, batch.obs)?.into_any(),
            PyArray::from_vec(py, batch.rewards).into_any(),
            PyArray::from_vec(py, batch.terminated).into_any(),
            PyArray::from_vec(py, batch.truncated).into_any(),
            info.into_any(),
            final_obs.into_any(),
        ];
        PyTuple::new(py, items)
    }

    /// Steps the envs `actions.shape[0]` times from Rust alone (no numpy, no dicts: the results
    /// are dropped) and returns the seconds it took: the baseline `bench.py` compares the Python
    /// vector env with.
    fn time_native_steps(&self, py: Python<'_>, actions: PyReadonlyArray2<'_, i64>) -> PyResult<f64> {
        let n = self.num_envs as usize;
        let shape = actions.shape();
        if shape[1] != n {
            return Err(PyValueError::new_err(format!("actions: expected shape (steps, {n}), got {shape:?}")));
        }
        let steps: Vec<Vec<Action>> = actions.as_slice()?.chunks(n).map(actions_of).collect::<PyResult<Vec<_>>>()?;
        self.with_env(py, |env| {
            let start = Instant::now();
            for step in &steps {
                let results = no_panic("step", || env.step(step))?.map_err(vec_env_error)?;
                drop(results);
            }
            Ok(start.elapsed().as_secs_f64())
        })
    }

    /// Stops the worker threads; later calls raise `RuntimeError`.
    fn close(&self, py: Python<'_>) -> PyResult<()> {
        let mut guard = self.env.lock().map_err(|_| PyRuntimeError::new_err("the vector env panicked earlier"))?;
        let env = guard.take();
        py.detach(|| drop(env));
        Ok(())
    }
}

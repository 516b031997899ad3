//! A rollout of the plain Rust env, with no Python env class or numpy views in between: what
//! the parity tests (crate/py/tests/test_parity.py) compare the Gymnasium envs with.

use crate::env::{action_of, EnvSetup};
use numpy::{PyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Resets `AudioGoalEnv` with `seed`, applies `actions`, resets (without a seed) after every
/// episode end, and returns every observation in order (`depth` `[K, H, W, 1]`, `spectrogram`
/// `[K, F, T, 2]`: the reset's, then each step's, then the next reset's, ...) with the steps'
/// `rewards`, `terminated`, `truncated` and `sound_class_id`s.
#[pyfunction]
#[pyo3(signature = (family, split, sounds, seed, actions, env_config=None, episode_order=None, max_episode_steps=None, scenes_root=None))]
#[allow(clippy::too_many_arguments)]
pub fn reference_rollout<'py>(
    py: Python<'py>,
    family: &str,
    split: &str,
    sounds: &str,
    seed: u64,
    actions: Vec<i64>,
    env_config: Option<&str>,
    episode_order: Option<&str>,
    max_episode_steps: Option<u32>,
    scenes_root: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let actions = actions.into_iter().map(action_of).collect::<PyResult<Vec<_>>>()?;
    let sound_options = crate::data::SoundOptions::default();
    let setup = EnvSetup::load(
        family,
        split,
        sounds,
        &sound_options,
        env_config,
        episode_order,
        max_episode_steps,
        scenes_root,
    )?;
    let mut env = setup.build(None)?;
    let (mut depth, mut spectrogram) = (Vec::new(), Vec::new());
    let (mut rewards, mut terminated, mut truncated, mut class_ids) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (obs, info) = env.reset(Some(seed));
    let (depth_shape, spectrogram_shape) = (obs.depth.shape, obs.spectrogram.shape);
    depth.extend_from_slice(&obs.depth.data);
    spectrogram.extend_from_slice(&obs.spectrogram.data);
    class_ids.push(crate::convert::class_id_or_minus_one(info.sound_class_id));
    for action in actions {
        let r = env.step(action);
        depth.extend_from_slice(&r.observation.depth.data);
        spectrogram.extend_from_slice(&r.observation.spectrogram.data);
        rewards.push(r.reward);
        terminated.push(r.terminated);
        truncated.push(r.truncated);
        if r.terminated || r.truncated {
            let (obs, info) = env.reset(None);
            depth.extend_from_slice(&obs.depth.data);
            spectrogram.extend_from_slice(&obs.spectrogram.data);
            class_ids.push(crate::convert::class_id_or_minus_one(info.sound_class_id));
        }
    }
    let [dh, dw, dc] = depth_shape.map(|n| n as usize);
    let [sf, st, sc] = spectrogram_shape.map(|n| n as usize);
    let k = depth.len() / (dh * dw * dc);
    let dict = PyDict::new(py);
    dict.set_item("depth", PyArray::from_vec(py, depth).reshape([k, dh, dw, dc])?)?;
    dict.set_item("spectrogram", PyArray::from_vec(py, spectrogram).reshape([k, sf, st, sc])?)?;
    dict.set_item("rewards", PyArray::from_vec(py, rewards))?;
    dict.set_item("terminated", PyArray::from_vec(py, terminated))?;
    dict.set_item("truncated", PyArray::from_vec(py, truncated))?;
    dict.set_item("episode_sound_class_ids", PyArray::from_vec(py, class_ids))?;
    Ok(dict)
}

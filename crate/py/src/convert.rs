//! Simulator values as Python values: tensors as numpy arrays, `StepInfo` and metrics as dicts,
//! and Rust errors as Python exceptions (nothing panics across the FFI).

use crate::data::DataError;
use numpy::ndarray::ArrayView;
use numpy::{PyArray, PyArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sasavan_sim::env::{EnvError, StepInfo, Tensor};
use sasavan_sim::metrics::EpisodeMetrics;
use sasavan_vec_env::VecEnvError;
use std::sync::Arc;

impl From<DataError> for PyErr {
    fn from(e: DataError) -> PyErr {
        use sasavan_vec_env::data::DataError as Shared;
        match &e {
            DataError::Data(Shared::Read { kind: std::io::ErrorKind::NotFound, .. }) => {
                PyFileNotFoundError::new_err(e.to_string())
            }
            DataError::Data(Shared::Read { .. }) => PyOSError::new_err(e.to_string()),
            DataError::Argument { .. } | DataError::Data(_) => PyValueError::new_err(e.to_string()),
        }
    }
}

/// An env that cannot be built from valid-looking data names the file and field.
pub fn env_error(e: EnvError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A worker that panicked is a bug, reported as `RuntimeError` rather than a crash.
pub fn vec_env_error(e: VecEnvError) -> PyErr {
    match e {
        VecEnvError::WrongActionCount { .. } => PyValueError::new_err(format!("actions: {e}")),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Runs `work`, turning a panic into `RuntimeError`, so a simulator bug never unwinds into
/// the interpreter.
pub fn no_panic<T>(what: &str, work: impl FnOnce() -> T) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)).map_err(|panic| {
        let message = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".into());
        PyRuntimeError::new_err(format!("{what} panicked (a sasavan bug): {message}"))
    })
}

/// Keeps an env's cached tensor alive while a numpy array views it.
#[pyclass(frozen, module = "sasavan._native")]
pub struct SharedTensor {
    _data: Arc<[f32]>,
}

/// The tensor as a read-only `H×W×C` float32 array over the simulator's own buffer: no copy.
/// Read-only because the env's caches hand the same buffer to later steps.
pub fn tensor_view<'py>(py: Python<'py>, tensor: &Tensor) -> PyResult<Bound<'py, PyArray<f32, numpy::Ix3>>> {
    let shape = tensor.shape.map(|n| n as usize);
    let view = ArrayView::from_shape(shape, &tensor.data[..])
        .map_err(|e| PyRuntimeError::new_err(format!("tensor of shape {shape:?}: {e}")))?;
    let owner = Bound::new(py, SharedTensor { _data: tensor.data.clone() })?;
    // SAFETY: `owner` becomes the array's base object and holds an `Arc` of the buffer `view`
    // points into; an `Arc<[f32]>` is never reallocated or written while shared.
    let array = unsafe { PyArray::borrow_from_array(&view, owner.into_any()) };
    // Clearing the flag is for good: the array does not own its data, so numpy will not set it again.
    drop(array.readwrite().make_nonwriteable());
    Ok(array)
}

/// The tensor as a fresh `H×W×C` float32 array (one copy): what Gymnasium's contract asks,
/// since the env's caches hand the same buffer to later steps and a caller may keep or modify
/// what it got.
pub fn tensor_copy<'py>(py: Python<'py>, tensor: &Tensor) -> PyResult<Bound<'py, PyArray<f32, numpy::Ix3>>> {
    PyArray::from_slice(py, &tensor.data).reshape(tensor.shape.map(|n| n as usize))
}

/// How observations cross into Python.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObservationTransfer {
    /// A fresh array per call (the default; passes `check_env`).
    Copy,
    /// A read-only view of the simulator's buffer: no copy, but later calls may return views of
    /// the same buffer, which Gymnasium's `check_env` rejects.
    View,
}

/// The `{"depth": ..., "spectrogram": ...}` observation dict.
pub fn observation_dict<'py>(
    py: Python<'py>,
    obs: &sasavan_sim::env::Observation,
    transfer: ObservationTransfer,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    match transfer {
        ObservationTransfer::Copy => {
            dict.set_item("depth", tensor_copy(py, &obs.depth)?)?;
            dict.set_item("spectrogram", tensor_copy(py, &obs.spectrogram)?)?;
        }
        ObservationTransfer::View => {
            dict.set_item("depth", tensor_view(py, &obs.depth)?)?;
            dict.set_item("spectrogram", tensor_view(py, &obs.spectrogram)?)?;
        }
    }
    Ok(dict)
}

/// The metrics under their SoundSpaces names (`success`, `spl`, `softspl`, `sna`, ...), taken
/// from `EpisodeMetrics`' serde form so the names live in one place.
pub fn metrics_dict<'py>(py: Python<'py>, metrics: &EpisodeMetrics) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    let value = serde_json::to_value(metrics).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    if let serde_json::Value::Object(fields) = value {
        for (name, v) in fields {
            dict.set_item(name, v.as_f64().unwrap_or(f64::NAN))?;
        }
    }
    Ok(dict)
}

/// `sound_class_id` in Python: the SA² classifier target, or −1 for a sound outside the
/// training classes (unheard sounds), so the vector env can batch it as an integer array.
pub fn class_id_or_minus_one(id: Option<u32>) -> i64 {
    id.map_or(-1, i64::from)
}

/// One env's info dict: the SA² targets, the privileged fields (pose, goal, distance, the
/// shortest-path action) and, on the step that ends an episode, `metrics`.
pub fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("sound_class_id", class_id_or_minus_one(info.sound_class_id))?;
    dict.set_item("location_target", PyArray::from_slice(py, &info.location_target))?;
    dict.set_item("distance_to_goal", info.distance_to_goal_m)?;
    dict.set_item("episode_index", info.episode_index)?;
    dict.set_item("step", info.step)?;
    dict.set_item("collision", info.collision)?;
    dict.set_item("shortest_path_action", i64::from(info.shortest_path_action.id()))?;
    dict.set_item("node", info.pose.node.0)?;
    dict.set_item("rotation", info.pose.rotation.quarter_turns())?;
    dict.set_item("goal_node", info.goal.0)?;
    if let Some(m) = &info.episode_metrics {
        dict.set_item("metrics", metrics_dict(py, m)?)?;
    }
    Ok(dict)
}

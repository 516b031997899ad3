//! An exported policy (`models/*.onnx`) run by `sasavan-policy`'s tract runner
//! (`sasavan._native.Policy`), with numpy in and out.

use crate::convert::no_panic;
use numpy::{PyArray, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sasavan_policy::{PolicyError, PolicyRunner, MODEL_CARD_METADATA_KEY};
use std::sync::Mutex;

fn policy_error(e: PolicyError) -> PyErr {
    match e {
        PolicyError::Run { .. } | PolicyError::Plan { .. } => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

#[pyclass(module = "sasavan._native")]
pub struct Policy {
    runner: Mutex<PolicyRunner>,
}

#[pymethods]
impl Policy {
    /// Loads and contract-checks an exported policy file.
    #[new]
    fn new(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Policy> {
        let name = path.display().to_string();
        let bytes = std::fs::read(&path).map_err(|e| {
            let message = format!("path: reading {name}: {e}");
            if e.kind() == std::io::ErrorKind::NotFound {
                PyFileNotFoundError::new_err(message)
            } else {
                PyOSError::new_err(message)
            }
        })?;
        let runner = py.detach(|| no_panic("loading the policy", || PolicyRunner::from_bytes(&bytes, &name)))?;
        Ok(Policy { runner: Mutex::new(runner.map_err(policy_error)?) })
    }

    /// The sizes the file fixes: depth height/width, spectrogram bins/frames, GRU hidden size,
    /// classifier classes.
    #[getter]
    fn dims<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let runner = self.runner()?;
        let d = runner.dims();
        let dict = PyDict::new(py);
        dict.set_item("depth_height", d.depth_height)?;
        dict.set_item("depth_width", d.depth_width)?;
        dict.set_item("spectrogram_freq_bins", d.spectrogram_freq_bins)?;
        dict.set_item("spectrogram_frames", d.spectrogram_frames)?;
        dict.set_item("hidden_size", d.hidden_size)?;
        dict.set_item("num_classes", d.num_classes)?;
        Ok(dict)
    }

    /// The model card stored in the file, as JSON text (`None` when absent).
    #[getter]
    fn model_card_json(&self) -> PyResult<Option<String>> {
        Ok(self.runner()?.metadata(MODEL_CARD_METADATA_KEY).map(str::to_string))
    }

    /// The zero recurrent state `[1, batch, S]` an episode starts from.
    fn initial_state<'py>(&self, py: Python<'py>, batch: usize) -> PyResult<Bound<'py, PyAny>> {
        let runner = self.runner()?;
        let hidden = runner.dims().hidden_size;
        Ok(PyArray::from_vec(py, runner.initial_state(batch)).reshape([1, batch, hidden])?.into_any())
    }

    /// One step for a batch: `depth` `[N, H, W, 1]`, `spectrogram` `[N, F, T, 2]`, `state`
    /// `[1, N, S]` (float32). Returns `action_logits` `[N, 4]`, `value` `[N, 1]`, `state`
    /// `[1, N, S]`, `location` `[N, 3]`, `class_logits` `[N, C]`. Runs without the GIL.
    fn step<'py>(
        &self,
        py: Python<'py>,
        depth: PyReadonlyArrayDyn<'py, f32>,
        spectrogram: PyReadonlyArrayDyn<'py, f32>,
        state: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (depth, spectrogram, state) =
            (contiguous("depth", &depth)?, contiguous("spectrogram", &spectrogram)?, contiguous("state", &state)?);
        let mut guard = self.runner()?;
        let runner: &mut PolicyRunner = &mut guard;
        let hidden = runner.dims().hidden_size;
        let out = py
            .detach(|| no_panic("the policy step", || runner.step(depth, spectrogram, state)))?
            .map_err(policy_error)?;
        let n = out.batch;
        let dict = PyDict::new(py);
        dict.set_item("action_logits", PyArray::from_vec(py, out.action_logits).reshape([n, 4])?)?;
        dict.set_item("value", PyArray::from_vec(py, out.value).reshape([n, 1])?)?;
        dict.set_item("state", PyArray::from_vec(py, out.gru_state).reshape([1, n, hidden])?)?;
        dict.set_item("location", PyArray::from_vec(py, out.location).reshape([n, 3])?)?;
        let classes = out.class_logits.len() / n.max(1);
        dict.set_item("class_logits", PyArray::from_vec(py, out.class_logits).reshape([n, classes])?)?;
        Ok(dict)
    }
}

/// The array's values, which the runner takes flat and row-major.
fn contiguous<'a>(name: &str, array: &'a PyReadonlyArrayDyn<'_, f32>) -> PyResult<&'a [f32]> {
    array.as_slice().map_err(|_| PyValueError::new_err(format!("{name}: needs a C-contiguous float32 array")))
}

impl Policy {
    fn runner(&self) -> PyResult<std::sync::MutexGuard<'_, PolicyRunner>> {
        self.runner.lock().map_err(|_| PyRuntimeError::new_err("the policy panicked in an earlier call"))
    }
}

//! The simulator's metrics (`sasavan_sim::metrics`) for Python: one episode's SR / SPL /
//! SoftSPL / SNA / DTG from its outcome, and the mean over episodes.

use crate::convert::metrics_dict;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sasavan_sim::metrics::{EpisodeMetrics, EpisodeOutcome, MetricsSummary};

/// One episode's metrics, exactly as the env computes them at its end.
#[pyfunction]
#[allow(clippy::too_many_arguments, reason = "one parameter per Python keyword argument")]
#[pyo3(signature = (*, success, start_distance_m, final_distance_m, dataset_geodesic_m, path_length_m, min_actions, actions_taken))]
pub fn episode_metrics<'py>(
    py: Python<'py>,
    success: bool,
    start_distance_m: f32,
    final_distance_m: f32,
    dataset_geodesic_m: f32,
    path_length_m: f32,
    min_actions: u32,
    actions_taken: u32,
) -> PyResult<Bound<'py, PyDict>> {
    let outcome = EpisodeOutcome {
        success,
        start_distance_m,
        final_distance_m,
        dataset_geodesic_m,
        path_length_m,
        min_actions,
        actions_taken,
    };
    metrics_dict(py, &EpisodeMetrics::from_outcome(&outcome))
}

/// The mean of each metric over `episodes` (dicts as `info["metrics"]` holds them), with
/// `episodes` the count; all zero for none.
#[pyfunction]
pub fn summarize<'py>(py: Python<'py>, episodes: Vec<Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyDict>> {
    let mut summary = MetricsSummary::default();
    for (i, episode) in episodes.iter().enumerate() {
        let mut fields = serde_json::Map::new();
        for (key, value) in episode.iter() {
            let name: String = key.extract()?;
            let number: f64 = value
                .extract()
                .map_err(|_| PyValueError::new_err(format!("episodes[{i}][\"{name}\"]: not a number")))?;
            fields.insert(name, serde_json::Value::from(number));
        }
        let metrics: EpisodeMetrics = serde_json::from_value(serde_json::Value::Object(fields))
            .map_err(|e| PyValueError::new_err(format!("episodes[{i}]: {e}")))?;
        summary.add(&metrics);
    }
    let dict = metrics_dict(py, &summary.mean())?;
    dict.set_item("episodes", summary.episodes)?;
    Ok(dict)
}

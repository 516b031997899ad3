//! `sasavan._native`: the Rust side of the `sasavan` Python package (crate/py/python/sasavan).
//!
//! It exposes the simulator's `AudioGoalEnv` ([`env::NativeEnv`]), AV-WaN's `WaypointEnv`
//! ([`waypoint::NativeWaypointEnv`]), the threaded `VecEnv`
//! ([`vec_env::NativeVecEnv`], stepped without the GIL), the metrics and the ONNX policy
//! runner. The Gymnasium classes, spaces and registration are Python (`sasavan.env`,
//! `sasavan.vector`), where Gymnasium's users read them. Every Rust error becomes a Python
//! exception and every call that runs simulator code catches panics, so nothing unwinds across
//! the FFI.

mod convert;
mod data;
mod env;
mod metrics;
mod policy;
mod reference;
mod vec_env;
mod waypoint;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::NativeEnv>()?;
    m.add_class::<vec_env::NativeVecEnv>()?;
    m.add_class::<waypoint::NativeWaypointEnv>()?;
    m.add_class::<policy::Policy>()?;
    m.add_class::<convert::SharedTensor>()?;
    m.add_function(wrap_pyfunction!(metrics::episode_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::summarize, m)?)?;
    m.add_function(wrap_pyfunction!(reference::reference_rollout, m)?)?;
    Ok(())
}

//! The trainer's error: one type for everything a run, an export or an evaluation can fail on,
//! so that the modules below `train` (publishing, the run log) can return it without depending
//! on the training loop.

use crate::checkpoint::CheckpointError;
use crate::config::ConfigError;
use crate::data::DataError;
use sasavan_vec_env::VecEnvError;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Data(#[from] DataError),
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("environment: {0}")]
    Env(String),
    #[error(transparent)]
    VecEnv(#[from] VecEnvError),
    #[error("{file}: {reason}")]
    Io { file: String, reason: String },
    #[error("evaluation: {0}")]
    Eval(String),
    #[error(transparent)]
    Policy(#[from] sasavan_policy::PolicyError),
    #[error("probe: {0}")]
    Probe(String),
    #[error("resuming {file}: {reason}")]
    Resume { file: String, reason: String },
    #[error(
        "update {update}: the {what} is {value}, not a finite number; training stopped, and {latest} still holds the \
         last good checkpoint (resume from it with another seed or a lower lr)"
    )]
    NotFinite { update: u64, what: &'static str, value: f32, latest: String },
}

/// An I/O (or encoding) failure on `path`.
pub(crate) fn io_err(path: &Path, e: impl std::fmt::Display) -> TrainError {
    TrainError::Io { file: path.display().to_string(), reason: e.to_string() }
}

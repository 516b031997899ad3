//! # sasavan-trainer
//!
//! Native PPO training of the AV-Nav and AV-WaN actor-critics with the SA² auxiliary heads on the sasavan
//! simulator (burn 0.22, flex CPU backend), evaluation of trained policies (burn or exported
//! ONNX via tract), ONNX export following `sasavan_policy::contract`, and a training benchmark.
//!
//! Layout, in the order data flows: [`config`] (TOML) → [`data`] (scenes, episodes) →
//! [`model`] (AV-Nav network, built from a config by [`model::build_model`]) or [`av_wan`]
//! (AV-WaN's map network, [`av_wan::build_av_wan`]) + [`sa2`] (auxiliary
//! heads), all made of [`layers`] with the convolution shapes of [`geometry`] → [`ppo`]
//! (rollouts, losses) + [`optim`] (Adam, global clip) → [`train`] (the run, [`checkpoint`]s, the
//! run log [`runlog`] and its curve [`plot`]) → [`eval`] / [`onnx_export`] / [`bench`] →
//! [`publish`] (ONNX + model card + `models/index.json`). [`init`] holds the deterministic
//! initialisers; [`memory`] estimates what a config needs before a run allocates it; [`error`]
//! is the one error type below the binary and [`logging`] where progress lines go. [`collect`]
//! evaluates everything the results doc reports (`sasavan-train results collect`). [`study`]
//! compares the runs of a recipe study from their metrics alone (`sasavan-train study`);
//! [`probe`] measures what one observation tells (`sasavan-train probe`); [`df`] trains the probe's
//! network as the Direction Follower baseline's direction-of-arrival predictor and evaluates it. No two modules import
//! each other, directly or through others (ARCHITECTURE.md, "Inside the trainer").
//!
//! The binary `sasavan-train` (`train`, `eval`, `export`, `bench`, `results collect`) is what `sasavan train`,
//! `sasavan eval --model` and `sasavan bench train` run.

pub mod allocator;
pub mod av_wan;
pub mod bench;
pub mod checkpoint;
pub mod collect;
pub mod config;
pub mod data;
pub mod df;
pub mod error;
pub mod eval;
pub mod geometry;
pub mod gru;
pub mod init;
pub mod layers;
pub mod logging;
pub mod memory;
pub mod model;
pub mod onnx_export;
pub mod optim;
pub mod plot;
pub mod ppo;
pub mod probe;
pub mod publish;
pub mod runlog;
pub mod sa2;
pub mod study;
pub mod train;

pub use config::TrainConfig;
pub use error::TrainError;
pub use model::AvNavNet;
pub use train::{run_training, TrainOptions, Trainer, WaypointTrainer};

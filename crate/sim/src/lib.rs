//! # sasavan-sim
//!
//! The simulator of the sasavan visual-audio navigation lab: scenes and their navigation graph,
//! the agent, the depth sensor, acoustics and audio, episodes, the Gymnasium-style environment
//! (primitive actions in [`env`](mod@env); AV-WaN's waypoints, maps and planner in [`waypoint`] and
//! [`maps`]) and the metrics. It compiles to wasm32 and to native code and produces bit-identical results
//! on both (no threads, no clocks, no filesystem, seeded RNGs, `libm` for transcendental maths).
//! It knows nothing about training or the browser.

pub mod acoustics;
pub mod agent;
pub mod agents;
pub mod audio;
pub mod consistency;
pub mod depth;
pub mod digest;
pub mod env;
pub mod episode;
pub mod fft;
pub mod geom;
pub mod layout;
pub mod location_target;
pub mod maps;
pub mod material;
pub mod metrics;
pub mod nav;
pub mod report;
pub mod rng;
pub mod scene;
pub mod scene_gen;
pub mod waypoint;

pub use agent::{Action, Pose, Rotation};
pub use nav::{NavGraph, NodeId};
pub use scene::{Scene, SceneError, SceneFile};

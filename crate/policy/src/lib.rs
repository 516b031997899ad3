//! # sasavan-policy
//!
//! What a trained sasavan policy looks like from outside: the ONNX I/O [`contract`], a
//! tract-onnx [`PolicyRunner`] that loads an exported file and steps it (native and wasm32; no
//! threads, no filesystem), the [`ModelCard`] that describes how it was trained, the [`ModelIndex`]
//! (`models/index.json`) that lists the published ones, and the [`integrity`]
//! digests that exported graphs and the trainer's checkpoints carry. The trainer
//! writes these files; the CLI evaluator and the browser viewer read them.

pub mod contract;
pub mod integrity;
pub mod model_card;
pub mod model_index;
pub mod runner;

pub use contract::{ContractError, DoaDims, PolicyDims, WaypointPolicyDims};
pub use model_card::{ModelCard, ModelCardError, SoundSplit, MODEL_CARD_METADATA_KEY};
pub use model_index::{IndexEntry, IndexReading, ModelIndex, ModelIndexError, MODEL_INDEX_FORMAT};
pub use runner::{decode_model, DoaRunner, PolicyError, PolicyOutput, PolicyRunner, WaypointPolicyRunner};
/// Re-exported so exporters build protos with exactly the types the runner decodes.
pub use tract_onnx::pb;

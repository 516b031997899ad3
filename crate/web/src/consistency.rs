//! The cross-sound consistency measure of the "across sounds" view. It lives in the simulator
//! (`sasavan_sim::consistency`) so the native results figures and the page compute the same
//! number; this module only re-exports it for the wasm API.

pub use sasavan_sim::consistency::*;

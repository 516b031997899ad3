//! The trainer's integration tests, in one test binary: each links burn and tract (about 30 MB
//! of code), so one binary instead of four saves three large links in every `cargo xtask test`.

mod av_wan_training;
mod closed_stdout;
mod direction_follower;
mod learning_beats_random;
mod model_integrity;
mod onnx_parity;
mod real_sound_selection;
mod resume_is_bit_exact;
mod waypoint_eval;

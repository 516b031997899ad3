//! wasm32 tests of the simulator, run in Node:
//!
//! ```text
//! cargo test -p sasavan-sim --target wasm32-unknown-unknown --test wasm_node
//! ```
//!
//! (the runner, `wasm-bindgen-test-runner`, is set in `.cargo/config.toml`; `cargo xtask test`
//! installs it and the wasm32 target when missing). No `wasm_bindgen_test_configure!
//! (run_in_browser)` here: browser tests go in their own file. Natively this file is empty.
//!
//! The golden-digest tests mirror `tests/determinism_native.rs` one for one, sharing the code
//! and the committed constants of `tests/common/golden.rs`.

#![cfg(target_arch = "wasm32")]

use wasm_bindgen_test::wasm_bindgen_test;

#[path = "common/golden.rs"]
mod golden;

#[wasm_bindgen_test]
fn rng_stream_matches_golden_digest() {
    let got = golden::rng_digest();
    assert_eq!(got, golden::RNG_DIGEST, "RNG digest changed: got {got:#018x}");
}

#[path = "common/episode_digest.rs"]
mod episode_digest;

/// Scene generator, nav graph, depth, acoustics, sound bank, spectrogram, env and agent together:
/// the same trajectory and observations bit for bit as natively (`determinism_golden.rs`).
#[wasm_bindgen_test]
fn episode_digest_matches_native_golden_value() {
    let got = episode_digest::episode_digest();
    assert_eq!(got, episode_digest::GOLDEN_EPISODE_DIGEST, "episode digest changed: got {got:#018x}");
}

/// The embedded sound bank synthesises the same bits as natively (`sound_bank.rs`).
#[wasm_bindgen_test]
fn sound_bank_matches_native_golden_digests() {
    assert_eq!(sasavan_sim::audio::bank::bank_digest(16_000), 0xa770_385a_fad8_20e0);
}

/// The acoustic renderer's golden RIR is the same as natively (`acoustics.rs`).
#[wasm_bindgen_test]
fn acoustics_matches_native_golden_digest() {
    assert_eq!(sasavan_sim::acoustics::golden_digest(), 0x78fb_bb29_2869_f20e);
}

#[path = "common/avwan_digest.rs"]
mod avwan_digest;

/// AV-WaN's ego, geometric and acoustic maps (and the intensity sensor) along a primitive
/// trajectory: the same bits as natively (`determinism_native.rs`).
#[wasm_bindgen_test]
fn avwan_maps_match_native_golden_digest() {
    let got = avwan_digest::maps_digest();
    assert_eq!(got, avwan_digest::MAPS_DIGEST, "AV-WaN maps digest changed: got {got:#018x}");
}

/// The waypoint env (planner, maps, observations, rewards, metrics) in both families: the same
/// trajectory bit for bit as natively.
#[wasm_bindgen_test]
fn waypoint_env_trajectory_matches_native_golden_digest() {
    let got = avwan_digest::waypoint_trajectory_digest();
    assert_eq!(got, avwan_digest::WAYPOINT_TRAJECTORY_DIGEST, "waypoint trajectory digest changed: got {got:#018x}");
}

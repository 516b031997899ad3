//! Native half of the cross-target determinism tests: the same golden digests as
//! `tests/wasm_node.rs` (wasm32, Node), computed by the shared functions in
//! `tests/common/golden.rs`. See that module for the pattern.

#![cfg(not(target_arch = "wasm32"))]

#[path = "common/golden.rs"]
mod golden;

#[test]
fn rng_stream_matches_golden_digest() {
    let got = golden::rng_digest();
    assert_eq!(got, golden::RNG_DIGEST, "RNG digest changed: got {got:#018x}");
}

#[path = "common/avwan_digest.rs"]
mod avwan_digest;

#[test]
fn avwan_maps_match_golden_digest() {
    let got = avwan_digest::maps_digest();
    assert_eq!(got, avwan_digest::MAPS_DIGEST, "AV-WaN maps digest changed: got {got:#018x}");
}

#[test]
fn waypoint_env_trajectory_matches_golden_digest() {
    let got = avwan_digest::waypoint_trajectory_digest();
    assert_eq!(got, avwan_digest::WAYPOINT_TRAJECTORY_DIGEST, "waypoint trajectory digest changed: got {got:#018x}");
}

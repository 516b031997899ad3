//! The policy fixture natively: pins the values the browser test (`browser.rs`) compares with.

#![cfg(not(target_arch = "wasm32"))]

#[path = "common/policy_fixture.rs"]
mod policy_fixture;

#[test]
fn tract_policy_outputs_match_the_golden_values_natively() {
    let got = policy_fixture::runner_outputs();
    let err = policy_fixture::max_error(&got);
    assert!(err <= policy_fixture::NATIVE_TOLERANCE, "max error {err}; outputs now: {got:?}");
    // The location head of an SA² policy is live, not the zeros of a model without one.
    assert!(got[5..8].iter().any(|v| *v != 0.0), "{got:?}");
}

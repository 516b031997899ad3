//! The policy fixture shared by the native and the browser test: the tiny SA² policy of
//! `tests/fixtures/` (GRU, both heads) run for three steps on fixed inputs, feeding the state
//! back. Natively it must give [`GOLDEN_POLICY_OUTPUTS`] (computed natively, committed); in wasm
//! the same within [`WASM_TOLERANCE`] (tract's wasm kernels round differently from its native
//! SIMD ones, so bit equality is not expected here, unlike the simulator).

// Each test file uses a part of this module.
#![allow(dead_code)]

use sasavan_policy::PolicyRunner;

pub const FIXTURE_ONNX: &[u8] = include_bytes!("../fixtures/tiny_sa2.onnx");
pub const FIXTURE_FILE: &str = "tests/fixtures/tiny_sa2.onnx";
pub const STEPS: usize = 3;
/// Per step: 4 action logits, the value, 3 location values.
pub const PER_STEP: usize = 8;
pub const NATIVE_TOLERANCE: f32 = 1e-5;
pub const WASM_TOLERANCE: f32 = 1e-4;

/// Per step `[logits × 4, value, sin yaw, cos yaw, sin pitch]`, computed natively (x86_64).
/// Update only when the fixture file changes.
#[rustfmt::skip]
pub const GOLDEN_POLICY_OUTPUTS: [f32; STEPS * PER_STEP] = [
    0.013668056, -0.0035528487, -0.01224046, 0.008524647, 0.0017672752, 0.046426684, -0.013593186, -0.048642077,
    0.01851498, -0.0056544207, -0.013796711, 0.010407396, -0.005308191, 0.044364426, -0.013113109, -0.052610397,
    0.024376433, -0.0093680415, -0.018398581, 0.0108690895, -0.0626281, 0.041591436, -0.013309713, -0.05791551,
];

/// Deterministic inputs of the right sizes: smooth patterns that change per step.
pub fn inputs(runner: &PolicyRunner, step: usize) -> (Vec<f32>, Vec<f32>) {
    let d = runner.dims();
    let depth = (0..d.depth_height * d.depth_width).map(|i| ((i * 7 + step * 13) % 97) as f32 / 96.0).collect();
    let spectrogram = (0..d.spectrogram_freq_bins * d.spectrogram_frames * 2)
        .map(|i| ((i * 5 + step * 11) % 89) as f32 / 22.0)
        .collect();
    (depth, spectrogram)
}

/// Runs the fixture; `step_fn` does one step (the native runner, or the wasm `WebPolicy`).
pub fn fixture_outputs(mut step_fn: impl FnMut(&[f32], &[f32], &[f32]) -> (Vec<f32>, Vec<f32>)) -> Vec<f32> {
    let runner = PolicyRunner::from_bytes(FIXTURE_ONNX, FIXTURE_FILE).expect("the fixture is a valid policy");
    let mut state = runner.initial_state(1);
    let mut out = Vec::with_capacity(STEPS * PER_STEP);
    for step in 0..STEPS {
        let (depth, spectrogram) = inputs(&runner, step);
        let (values, next_state) = step_fn(&depth, &spectrogram, &state);
        out.extend_from_slice(&values[..PER_STEP]);
        state = next_state;
    }
    out
}

/// The fixture through [`PolicyRunner`] directly.
pub fn runner_outputs() -> Vec<f32> {
    let mut runner = PolicyRunner::from_bytes(FIXTURE_ONNX, FIXTURE_FILE).expect("the fixture is a valid policy");
    fixture_outputs(|depth, spectrogram, state| {
        let o = runner.step(depth, spectrogram, state).expect("the fixture runs");
        let mut v = o.action_logits.clone();
        v.extend(&o.value);
        v.extend(&o.location);
        (v, o.gru_state)
    })
}

/// The largest absolute difference from the golden values.
pub fn max_error(got: &[f32]) -> f32 {
    assert_eq!(got.len(), GOLDEN_POLICY_OUTPUTS.len());
    got.iter().zip(GOLDEN_POLICY_OUTPUTS).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max)
}

//! wasm32 tests of the viewer's wasm side in headless Chromium (wasm-bindgen-test with
//! chromedriver; `cargo xtask test --only web-wasm` installs both and runs this file):
//!
//! - the simulator's golden episode digest in the browser equals the native one (the same
//!   shared code and constant as `crate/sim/tests/determinism_golden.rs` and `wasm_node.rs`);
//! - the tract policy in wasm gives the natively pinned outputs (`policy_native.rs`);
//! - a binaural buffer from [`World::binaural`] plays through an `OfflineAudioContext`
//!   unchanged, with the two ears different.

#![cfg(target_arch = "wasm32")]

use sasavan_web::{Run, Sounds, WebPolicy, World};
use wasm_bindgen::JsCast;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

#[path = "../../sim/tests/common/episode_digest.rs"]
mod episode_digest;

#[path = "common/policy_fixture.rs"]
mod policy_fixture;

#[wasm_bindgen_test]
fn episode_digest_in_the_browser_matches_native() {
    let got = episode_digest::episode_digest();
    assert_eq!(got, episode_digest::GOLDEN_EPISODE_DIGEST, "episode digest in Chromium: {got:#018x}");
}

#[wasm_bindgen_test]
fn tract_policy_in_wasm_matches_native_outputs() {
    let got = policy_fixture::runner_outputs();
    let err = policy_fixture::max_error(&got);
    assert!(err <= policy_fixture::WASM_TOLERANCE, "max error {err} vs native; got {got:?}");

    // The same through the JS-facing wrapper the page uses.
    let policy = WebPolicy::new(policy_fixture::FIXTURE_ONNX, policy_fixture::FIXTURE_FILE)
        .unwrap_or_else(|_| panic!("WebPolicy::new failed"));
    let via_wrapper = policy_fixture::fixture_outputs(|d, s, h| {
        let v = policy.raw_step(d, s, h).unwrap_or_else(|_| panic!("raw_step failed"));
        let state = v[policy_fixture::PER_STEP..].to_vec();
        (v, state)
    });
    assert_eq!(via_wrapper, got);
}

fn test_world() -> World {
    use sasavan_sim::scene_gen::{generate_scene, Family, Split};
    let json = sasavan_sim::scene::scene_file_to_json(&generate_scene(Family::Apartment, Split::Test, 1));
    World::new(json.as_bytes(), "generated apartment-test-01", &Sounds::new()).unwrap_or_else(|_| panic!("scene loads"))
}

#[wasm_bindgen_test]
fn a_policy_run_steps_to_the_end_of_an_episode() {
    let mut world = test_world();
    let n = serde_json::from_str::<serde_json::Value>(&world.map_json()).unwrap()["nodes"].as_array().unwrap().len();
    let episode = world.place_episode(0, 0, (n - 1) as u32, 1.0).unwrap_or_else(|_| panic!("placed"));
    let policy = WebPolicy::new(policy_fixture::FIXTURE_ONNX, policy_fixture::FIXTURE_FILE)
        .unwrap_or_else(|_| panic!("policy loads"));
    let mut run = Run::with_policy(&world, episode, Some("telephone_ring".into()), &policy, true, 1)
        .or_else(|_| Run::with_policy(&world, episode, None, &policy, true, 1))
        .unwrap_or_else(|_| panic!("run starts"));
    let first: serde_json::Value = serde_json::from_str(&run.frame_json()).unwrap();
    assert!(first["probs"].as_array().is_some_and(|p| p.len() == 4), "{first}");
    let last: serde_json::Value = serde_json::from_str(&run.run_to_end(600).unwrap_or_default()).unwrap();
    assert_eq!(last["done"], true, "{last}");
    assert!(run.trajectory().len() >= 4);
}

#[wasm_bindgen_test]
async fn binaural_buffer_renders_through_an_offline_audio_context() {
    use web_sys::{AudioBuffer, OfflineAudioContext, OfflineAudioContextOptions};
    let mut world = test_world();
    // A fresh library lists what the world's does: the embedded bank, no pack.
    let sounds: serde_json::Value = serde_json::from_str(&Sounds::new().sounds_json()).unwrap();
    let name = sounds[0]["name"].as_str().unwrap().to_string();
    let n = serde_json::from_str::<serde_json::Value>(&world.map_json()).unwrap()["nodes"].as_array().unwrap().len();
    let episode = world.place_episode(0, 0, (n - 1) as u32, 1.0).unwrap_or_else(|_| panic!("placed"));
    let rate = 16_000u32;
    let stereo = world.binaural(episode, &name, 0, 0, 1, rate).unwrap_or_else(|_| panic!("binaural renders"));
    let len = stereo.len() / 2;
    let (left, right) = stereo.split_at(len);
    assert!(left.iter().any(|v| v.abs() > 1e-4), "left ear is silent");
    assert!(left.iter().zip(right).any(|(l, r)| (l - r).abs() > 1e-4), "both ears are identical");

    let options = OfflineAudioContextOptions::new(len as u32, rate as f32);
    options.set_number_of_channels(2);
    let ctx = OfflineAudioContext::new_with_context_options(&options).expect("OfflineAudioContext");
    let buffer = ctx.create_buffer(2, len as u32, rate as f32).expect("AudioBuffer");
    buffer.copy_to_channel(left, 0).expect("left channel");
    buffer.copy_to_channel(right, 1).expect("right channel");
    let source = ctx.create_buffer_source().expect("source node");
    source.set_buffer(Some(&buffer));
    source.connect_with_audio_node(&ctx.destination()).expect("connect");
    source.start().expect("start");
    let rendered = wasm_bindgen_futures::JsFuture::from(ctx.start_rendering().expect("start_rendering"))
        .await
        .expect("rendering finishes");
    let rendered: AudioBuffer = rendered.dyn_into().expect("an AudioBuffer");
    assert_eq!(rendered.number_of_channels(), 2);
    for (ch, want) in [(0, left), (1, right)] {
        let got = rendered.get_channel_data(ch).expect("channel data");
        assert_eq!(got.len(), len);
        let err = got.iter().zip(want).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(err < 1e-6, "channel {ch} changed by {err} through the audio graph");
    }
}

//! The exported ONNX policy, run by tract, computes what the burn network computes: on random
//! inputs and along a 20-step rollout with the recurrent state fed back (max abs diff ≤ 1e-4).

use burn::tensor::Device;
use sasavan_policy::{PolicyRunner, MODEL_CARD_METADATA_KEY};
use sasavan_sim::rng::Pcg32;
use sasavan_trainer::config::{DepthCnn, EncoderStyle, ModelConfig};
use sasavan_trainer::eval::{BatchPolicy, BurnPolicy};
use sasavan_trainer::layers::{tensor2, tensor4, to_vec};
use sasavan_trainer::model::{AvNavNet, InputShapes};
use sasavan_trainer::onnx_export::export_policy_bytes;
use sasavan_trainer::optim::map_parameters;

const TOLERANCE: f32 = 1e-4;

fn shapes(depth: usize) -> InputShapes {
    InputShapes { depth_height: depth, depth_width: depth, spectrogram_freq_bins: 65, spectrogram_frames: 26 }
}

/// Adds noise to every parameter so zero-initialised biases are exercised too.
fn perturbed(model: AvNavNet, seed: u64) -> AvNavNet {
    let mut rng = Pcg32::new(seed, 99);
    map_parameters(model, |_, _, mut v| {
        for x in &mut v {
            *x += (rng.next_f32() - 0.5) * 0.1;
        }
        Some(v)
    })
}

fn random(rng: &mut Pcg32, n: usize, scale: f32) -> Vec<f32> {
    (0..n).map(|_| rng.next_f32() * scale).collect()
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

struct BurnOutputs {
    logits: Vec<f32>,
    value: Vec<f32>,
    state: Vec<f32>,
    location: Vec<f32>,
    classes: Vec<f32>,
}

fn burn_step(model: &AvNavNet, batch: usize, depth: &[f32], spec: &[f32], state: &[f32]) -> BurnOutputs {
    let device = Device::flex();
    let s = model.shapes;
    let out = model.step(
        tensor4(depth.to_vec(), [batch, s.depth_height, s.depth_width, 1], &device),
        tensor4(spec.to_vec(), [batch, 65, 26, 2], &device),
        tensor2(state.to_vec(), [batch, model.hidden_size()], &device),
        tensor2(vec![1.0; batch], [batch, 1], &device),
    );
    let location =
        model.location_predictor.as_ref().map_or(vec![0.0; batch * 3], |l| to_vec(l.forward(out.features.clone())));
    let classes = model.classifier.as_ref().map_or(Vec::new(), |c| to_vec(c.forward(out.audio_embedding.clone())));
    BurnOutputs { logits: to_vec(out.logits), value: to_vec(out.value), state: to_vec(out.features), location, classes }
}

fn check_parity(model: AvNavNet, num_classes: usize, batch: usize) -> f32 {
    let bytes = export_policy_bytes(&model, num_classes, None);
    let mut runner = PolicyRunner::from_bytes(&bytes, "parity.onnx").expect("the export satisfies the contract");
    assert_eq!(runner.dims().hidden_size, model.hidden_size());
    let s = model.shapes;
    let h = model.hidden_size();
    let mut rng = Pcg32::new(42, 0);
    let mut worst = 0.0f32;
    // Random inputs, random state.
    let depth = random(&mut rng, batch * s.depth_len(), 1.0);
    let spec = random(&mut rng, batch * s.spectrogram_len(), 4.0);
    let state = random(&mut rng, batch * h, 2.0).iter().map(|x| x - 1.0).collect::<Vec<_>>();
    let b = burn_step(&model, batch, &depth, &spec, &state);
    let o = runner.step(&depth, &spec, &state).expect("tract runs the policy");
    for (name, x, y) in [
        ("action_logits", &b.logits, &o.action_logits),
        ("value", &b.value, &o.value),
        ("gru_state_out", &b.state, &o.gru_state),
        ("location", &b.location, &o.location),
    ] {
        let d = max_diff(x, y);
        assert!(d <= TOLERANCE, "{name}: max abs diff {d}");
        worst = worst.max(d);
    }
    if !b.classes.is_empty() {
        worst = worst.max(max_diff(&b.classes, &o.class_logits));
        assert!(worst <= TOLERANCE, "class_logits: {worst}");
    } else {
        assert!(o.class_logits.iter().all(|&x| x == 0.0) && o.class_logits.len() == batch * num_classes);
    }
    // A 20-step rollout from the zero state, each side feeding back its own state.
    let mut burn_state = vec![0.0; batch * h];
    let mut onnx_state = runner.initial_state(batch);
    for step in 0..20 {
        let depth = random(&mut rng, batch * s.depth_len(), 1.0);
        let spec = random(&mut rng, batch * s.spectrogram_len(), 4.0);
        let b = burn_step(&model, batch, &depth, &spec, &burn_state);
        let o = runner.step(&depth, &spec, &onnx_state).expect("tract runs the policy");
        let d = max_diff(&b.logits, &o.action_logits)
            .max(max_diff(&b.state, &o.gru_state))
            .max(max_diff(&b.value, &o.value));
        assert!(d <= TOLERANCE, "step {step}: max abs diff {d}");
        worst = worst.max(d);
        burn_state = b.state;
        onnx_state = o.gru_state;
    }
    worst
}

#[test]
fn exported_sa2_policy_matches_burn_on_random_inputs_and_a_20_step_rollout() {
    let device = Device::flex();
    let model =
        AvNavNet::new(&ModelConfig { num_classes: 73, ..ModelConfig::cpu() }, shapes(64), true, true, 3, &device)
            .unwrap();
    let mut model = perturbed(model, 1);
    // The classifier's spectrally normalised weights are baked into the export.
    if let Some(c) = model.classifier.as_mut() {
        c.spectral_norm = true;
    }
    let worst = check_parity(model, 73, 3);
    println!("sa2 cpu preset: max abs diff {worst:e}");
}

#[test]
fn exported_plain_av_nav_exports_zero_heads_and_matches() {
    let device = Device::flex();
    let config = ModelConfig {
        depth_channels: [4, 8, 8],
        audio_channels: [4, 8, 8],
        hidden_size: 16,
        encoder_style: EncoderStyle::Sa2,
        depth_cnn: DepthCnn::Reference,
        encoder_spectral_norm: true,
        num_classes: 7,
        ..ModelConfig::paper()
    };
    let model = AvNavNet::new(&config, shapes(40), false, false, 5, &device).unwrap();
    let mut model = perturbed(model, 2);
    // SA²-style encoders with spectral normalisation: the normalised weights are exported.
    model.audio_encoder.spectral_norm = true;
    model.depth_encoder.spectral_norm = true;
    let worst = check_parity(model, 7, 2);
    println!("plain small: max abs diff {worst:e}");
}

/// The spatial depth CNN (stride-1 last convolution) exports its own geometry.
#[test]
fn exported_av_nav_with_the_spatial_depth_cnn_matches() {
    let device = Device::flex();
    let config = ModelConfig { depth_cnn: DepthCnn::Spatial, ..ModelConfig::cpu() };
    let model = AvNavNet::new(&config, shapes(64), false, false, 11, &device).unwrap();
    assert_eq!(model.depth_encoder.flat_len, 32 * 4 * 4);
    let worst = check_parity(perturbed(model, 4), 0, 2);
    println!("spatial depth cnn: max abs diff {worst:e}");
}

#[test]
fn burn_policy_wrapper_and_model_card_metadata_survive_export() {
    let device = Device::flex();
    let model =
        AvNavNet::new(&ModelConfig { num_classes: 73, ..ModelConfig::cpu() }, shapes(64), false, true, 9, &device)
            .unwrap();
    let card = sasavan_policy::ModelCard { model: "test".into(), seed: 9, ..Default::default() };
    let bytes = export_policy_bytes(&model, 73, Some(&card));
    let runner = PolicyRunner::from_bytes(&bytes, "card.onnx").unwrap();
    let text = runner.metadata(MODEL_CARD_METADATA_KEY).unwrap();
    // The embedded card is the given one plus the digest of the graph, which loading checked.
    let digest = runner.graph_sha256().map(str::to_string);
    assert!(digest.is_some());
    let with_digest = sasavan_policy::ModelCard { graph_sha256: digest, ..card };
    assert_eq!(sasavan_policy::ModelCard::from_json(text, "card").unwrap(), with_digest);
    let mut policy = BurnPolicy::new(&model);
    let out = policy.step(1, &vec![0.5; 64 * 64], &vec![0.0; 65 * 26 * 2], &vec![0.0; 128]).unwrap();
    assert_eq!((out.logits.len(), out.state.len(), out.location.len()), (4, 128, 3));
}

/// AV-WaN's export (spec §4.1, `WaypointPolicyDims`): on random maps, spectrograms, states and
/// action maps with ruled-out waypoints, and along a 10-step rollout with the state fed back, tract
/// computes what burn computes (masked logits included) within 1e-4.
#[test]
fn exported_av_wan_policy_matches_burn_on_random_inputs_and_a_rollout() {
    check_av_wan_parity(1);
}

/// The same with `model.geometric_map_pool = 2`: the exported graph still takes the full
/// 200 × 200 map and max-pools it itself (an ONNX `MaxPool`), as burn pools it before the CNN.
/// The maps are sparse obstacles, so that each pooling window's maximum matters.
#[test]
fn exported_pooled_av_wan_policy_takes_the_full_map_and_matches_burn() {
    check_av_wan_parity(2);
}

fn check_av_wan_parity(geometric_map_pool: usize) {
    use sasavan_policy::WaypointPolicyRunner;
    use sasavan_trainer::av_wan::{AvWanNet, WaypointShapes, NUM_WAYPOINTS};
    use sasavan_trainer::onnx_export::export_waypoint_policy_bytes;
    let device = Device::flex();
    let shapes = WaypointShapes {
        geometric_map_side: 200,
        acoustic_map_side: 20,
        spectrogram_freq_bins: 65,
        spectrogram_frames: 26,
    };
    let config = ModelConfig {
        num_classes: 11,
        encoder_style: EncoderStyle::Sa2,
        geometric_map_pool,
        ..ModelConfig::av_wan_cpu()
    };
    let mut model = perturbed_wan(AvWanNet::new(&config, shapes, true, true, 13, &device).unwrap(), 5);
    model.audio_encoder.spectral_norm = true;
    if let Some(c) = model.classifier.as_mut() {
        c.spectral_norm = true;
    }
    let bytes = export_waypoint_policy_bytes(&model, 11, None);
    let mut runner = WaypointPolicyRunner::from_bytes(&bytes, "wan.onnx").expect("the export satisfies the contract");
    assert_eq!(runner.dims().geometric_map_side, 200, "the graph takes the simulator's full map");
    assert!(PolicyRunner::from_bytes(&bytes, "wan.onnx").is_err(), "an AV-WaN file is not an AV-Nav policy");
    let (batch, h) = (3, model.hidden_size());
    let mut rng = Pcg32::new(21, 0);
    let mut burn_state = vec![0.0; batch * h];
    let mut onnx_state = runner.initial_state(batch);
    let mut worst = 0.0f32;
    for step in 0..10 {
        let spec = random(&mut rng, batch * shapes.spectrogram_len(), 4.0);
        // Half the cells occupied unpooled; one in ten pooled, so that most windows hold a mix.
        let occupied = if geometric_map_pool > 1 { 0.9 } else { 0.5 };
        let gm: Vec<f32> = random(&mut rng, batch * shapes.geometric_map_len(), 1.0)
            .iter()
            .map(|&x| if x >= occupied { 1.0 } else { 0.0 })
            .collect();
        let am = random(&mut rng, batch * shapes.acoustic_map_len(), 0.1);
        let action_map: Vec<f32> =
            random(&mut rng, batch * NUM_WAYPOINTS, 1.0).iter().map(|&x| if x < 0.2 { 0.0 } else { 1.0 }).collect();
        if step == 0 {
            burn_state = random(&mut rng, batch * h, 2.0).iter().map(|x| x - 1.0).collect();
            onnx_state = burn_state.clone();
        }
        let t4 = |v: &[f32], s: [usize; 4]| tensor4(v.to_vec(), s, &device);
        let out = model.step(
            t4(&spec, [batch, 65, 26, 2]),
            t4(&gm, [batch, 200, 200, 2]),
            t4(&am, [batch, 20, 20, 1]),
            tensor2(action_map.clone(), [batch, NUM_WAYPOINTS], &device),
            tensor2(burn_state.clone(), [batch, h], &device),
            tensor2(vec![1.0; batch], [batch, 1], &device),
        );
        let location = to_vec(model.location_predictor.as_ref().unwrap().forward(out.features.clone()));
        let classes = to_vec(model.classifier.as_ref().unwrap().forward(out.audio_embedding.clone()));
        let (logits, value, state) = (to_vec(out.logits), to_vec(out.value), to_vec(out.features));
        let o = runner.step(&spec, &gm, &am, &action_map, &onnx_state).expect("tract runs the policy");
        assert_eq!(o.action_logits.len(), batch * NUM_WAYPOINTS);
        assert_eq!(o.logits_of(1).len(), NUM_WAYPOINTS);
        // Masked waypoints: both sides give the same (huge negative) logit.
        for (i, &m) in action_map.iter().enumerate() {
            if m == 0.0 {
                assert!(o.action_logits[i] < -1e8 && logits[i] < -1e8, "waypoint {i} not masked");
            }
        }
        for (name, x, y) in [
            ("action_logits", &logits, &o.action_logits),
            ("value", &value, &o.value),
            ("gru_state_out", &state, &o.gru_state),
            ("location", &location, &o.location),
            ("class_logits", &classes, &o.class_logits),
        ] {
            let d = max_diff(x, y);
            assert!(d <= TOLERANCE, "step {step}: {name}: max abs diff {d}");
            worst = worst.max(d);
        }
        burn_state = state;
        onnx_state = o.gru_state;
    }
    println!("av_wan cpu preset, geometric_map_pool {geometric_map_pool}: max abs diff {worst:e}");
}

fn perturbed_wan(model: sasavan_trainer::av_wan::AvWanNet, seed: u64) -> sasavan_trainer::av_wan::AvWanNet {
    let mut rng = Pcg32::new(seed, 99);
    map_parameters(model, |_, _, mut v| {
        for x in &mut v {
            *x += (rng.next_f32() - 0.5) * 0.1;
        }
        Some(v)
    })
}

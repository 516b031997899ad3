//! An exported model carries its graph's SHA-256 in its model card and the runner checks it on
//! load: flipped bytes are an error naming the file, while models exported before the digest
//! existed (cards without it) load as before. NaN or infinite weights are refused at load, and
//! NaN or infinite outputs stop a step with an error instead of feeding actions and metrics.

use burn::tensor::Device;
use prost::Message;
use sasavan_policy::pb;
use sasavan_policy::{ModelCard, PolicyError, PolicyRunner, MODEL_CARD_METADATA_KEY};
use sasavan_trainer::config::ModelConfig;
use sasavan_trainer::model::{AvNavNet, InputShapes};
use sasavan_trainer::onnx_export::export_policy;
use sasavan_trainer::optim::map_parameters;

fn network() -> AvNavNet {
    let shapes = InputShapes { depth_height: 64, depth_width: 64, spectrogram_freq_bins: 65, spectrogram_frames: 26 };
    let config = ModelConfig { num_classes: 73, ..ModelConfig::cpu() };
    AvNavNet::new(&config, shapes, true, true, 3, &Device::flex()).unwrap()
}

fn exported_network(model: &AvNavNet) -> pb::ModelProto {
    let card = ModelCard { model: "sa2_av_nav".into(), seed: 3, ..Default::default() };
    export_policy(model, 73, Some(&card))
}

fn exported() -> pb::ModelProto {
    exported_network(&network())
}

/// `network()` with the parameter at `path` replaced by `f` of each value.
fn edited(path: &str, f: impl Fn(f32) -> f32) -> AvNavNet {
    map_parameters(network(), |p, _, v| Some(if p == path { v.into_iter().map(&f).collect() } else { v }))
}

fn load(proto: &pb::ModelProto, file: &str) -> Result<PolicyRunner, PolicyError> {
    PolicyRunner::from_bytes(&proto.encode_to_vec(), file)
}

#[test]
fn a_flipped_weight_byte_in_an_exported_model_is_an_error_naming_the_file() {
    let proto = exported();
    let bytes = proto.encode_to_vec();
    assert!(PolicyRunner::from_bytes(&bytes, "intact.onnx").unwrap().graph_sha256().is_some());
    // Flip the lowest mantissa bit of a GRU weight where it sits in the file.
    let graph = proto.graph.as_ref().unwrap();
    let w = graph.initializer.iter().find(|t| t.name == "gru.W").unwrap();
    let needle: Vec<u8> = w.float_data[10..14].iter().flat_map(|v| v.to_le_bytes()).collect();
    let at = bytes.windows(needle.len()).position(|win| win == needle.as_slice()).unwrap();
    let mut damaged = bytes.clone();
    damaged[at] ^= 0x01;
    let e = PolicyRunner::from_bytes(&damaged, "models/flipped.onnx").err().unwrap();
    assert!(matches!(e, PolicyError::Checksum { .. }), "{e}");
    assert!(e.to_string().contains("models/flipped.onnx") && e.to_string().contains("damaged"), "{e}");
}

#[test]
fn a_model_whose_card_has_no_digest_still_loads_unchecked() {
    let mut proto = exported();
    let entry = proto.metadata_props.iter_mut().find(|p| p.key == MODEL_CARD_METADATA_KEY).unwrap();
    let mut card: serde_json::Value = serde_json::from_str(&entry.value).unwrap();
    assert!(card.as_object_mut().unwrap().remove("graph_sha256").is_some());
    entry.value = card.to_string();
    let runner = load(&proto, "legacy.onnx").unwrap();
    assert_eq!(runner.graph_sha256(), None);
    // A weight changed under a card without a digest goes unnoticed, as before the digest.
    let graph = proto.graph.as_mut().unwrap();
    graph.initializer.iter_mut().find(|t| t.name == "gru.W").unwrap().float_data[0] += 1.0;
    assert!(load(&proto, "legacy.onnx").is_ok());
    // With the digest, the same change is refused.
    let mut proto = exported();
    let graph = proto.graph.as_mut().unwrap();
    graph.initializer.iter_mut().find(|t| t.name == "gru.W").unwrap().float_data[0] += 1.0;
    let e = load(&proto, "edited.onnx").err().unwrap().to_string();
    assert!(e.contains("edited.onnx"), "{e}");
}

#[test]
fn an_exported_model_with_nan_weights_is_refused_at_load_naming_the_file_and_the_weight() {
    let model = map_parameters(network(), |path, _, mut v| {
        if path.starts_with("gru.hidden") {
            v[5] = f32::NAN;
        }
        Some(v)
    });
    // Exported with a card, so the digest matches: the NaN itself is what is refused.
    let e = load(&exported_network(&model), "models/nan.onnx").err().unwrap();
    assert!(matches!(e, PolicyError::NonFiniteWeight { .. }), "{e}");
    let text = e.to_string();
    assert!(text.contains("models/nan.onnx") && text.contains("gru.") && text.contains("NaN"), "{text}");
    // Infinity in a bias too, and in a model exported without a card.
    let model = edited("critic.bias", |_| f32::INFINITY);
    let bytes = sasavan_trainer::onnx_export::export_policy_bytes(&model, 73, None);
    let e = PolicyRunner::from_bytes(&bytes, "inf.onnx").err().unwrap().to_string();
    assert!(e.contains("inf.onnx") && e.contains("critic.bias") && e.contains("inf"), "{e}");
}

#[test]
fn nan_or_infinite_outputs_of_a_loaded_model_are_an_error_not_an_action() {
    // Finite weights that overflow: with every audio-encoder and classifier parameter 1, a
    // spectrogram of f32::MAX / 2 reaches the class logits as +inf (all terms positive, so no
    // NaN that tract's clamped activations could swallow), while 0.1 stays finite.
    let audio_path = |p: &str| p.starts_with("audio_encoder.") || p.starts_with("classifier.");
    let model = map_parameters(network(), |p, _, v| Some(if audio_path(p) { vec![1.0; v.len()] } else { v }));
    let mut runner = load(&exported_network(&model), "overflow.onnx").unwrap();
    let (depth, spec, state) = (vec![0.5; 64 * 64], vec![0.1; 65 * 26 * 2], vec![0.0; 128]);
    assert!(runner.step(&depth, &spec, &state).is_ok(), "finite on ordinary inputs");
    let e = runner.step(&depth, &vec![f32::MAX / 2.0; 65 * 26 * 2], &state).err().unwrap();
    assert!(matches!(e, PolicyError::NonFiniteOutput { .. }), "{e}");
    assert!(e.to_string().contains("overflow.onnx"), "{e}");
    let mut nan_depth = depth.clone();
    nan_depth[7] = f32::NAN;
    let e = runner.step(&nan_depth, &spec, &state).err().unwrap();
    assert!(matches!(e, PolicyError::NonFiniteInput { name: "depth", .. }), "{e}");
}

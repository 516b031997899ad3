//! An exported model carries its graph's SHA-256 in its model card and the runner checks it on
//! load: flipped bytes are an error naming the file, while models exported before the digest
//! existed (cards without it) load as before.

use burn::tensor::Device;
use prost::Message;
use sasavan_policy::pb;
use sasavan_policy::{ModelCard, PolicyError, PolicyRunner, MODEL_CARD_METADATA_KEY};
use sasavan_trainer::config::ModelConfig;
use sasavan_trainer::model::{AvNavNet, InputShapes};
use sasavan_trainer::onnx_export::export_policy;

fn exported() -> pb::ModelProto {
    let shapes = InputShapes { depth_height: 64, depth_width: 64, spectrogram_freq_bins: 65, spectrogram_frames: 26 };
    let config = ModelConfig { num_classes: 73, ..ModelConfig::cpu() };
    let model = AvNavNet::new(&config, shapes, true, true, 3, &Device::flex()).unwrap();
    let card = ModelCard { model: "sa2_av_nav".into(), seed: 3, ..Default::default() };
    export_policy(&model, 73, Some(&card))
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

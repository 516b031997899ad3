//! Seeds made in code where the smallest committed file is too big for a corpus: a contract-true
//! ONNX policy of a few hundred bytes (the viewer's fixtures are 280 KB and more) and a tiny
//! checkpoint. `sasavan-fuzz --write-seeds` writes them into the corpus.

use sasavan_policy::contract::{value_info, INPUT_NAMES, OUTPUT_NAMES};
use sasavan_policy::{pb, PolicyDims};

/// `--write-seeds`: (target, file name, bytes).
pub fn seeds() -> Vec<(&'static str, &'static str, Vec<u8>)> {
    #[allow(unused_mut)]
    let mut out = vec![("onnx_model", "tiny_policy.onnx", tiny_policy())];
    #[cfg(feature = "trainer")]
    out.push(("checkpoint", "tiny.ckpt", tiny_checkpoint()));
    out
}

/// The smallest policy the contract accepts and tract runs: depth `[N,1,1,1]`, spectrogram
/// `[N,1,2,2]`, state `[1,N,2]`, 2 classes. `value = Flatten(depth)`, `action_logits =
/// Flatten(spectrogram)`, `location = value · W(1×3)`, `class_logits = value · W(1×2)`,
/// `gru_state_out = Identity(gru_state_in)`.
pub fn tiny_policy() -> Vec<u8> {
    use prost::Message;
    let dims = PolicyDims {
        depth_height: 1,
        depth_width: 1,
        spectrogram_freq_bins: 1,
        spectrogram_frames: 2,
        hidden_size: 2,
        num_classes: 2,
    };
    let node = |op: &str, inputs: &[&str], output: &str| pb::NodeProto {
        op_type: op.to_string(),
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.to_string()],
        name: output.to_string(),
        ..Default::default()
    };
    let weight = |name: &str, values: &[f32]| pb::TensorProto {
        name: name.to_string(),
        dims: vec![1, values.len() as i64],
        data_type: pb::tensor_proto::DataType::Float as i32,
        float_data: values.to_vec(),
        ..Default::default()
    };
    let [depth, spectrogram, state_in] = INPUT_NAMES;
    let [logits, value, state_out, location, classes] = OUTPUT_NAMES;
    let graph = pb::GraphProto {
        name: "tiny".into(),
        node: vec![
            node("Flatten", &[depth], value),
            node("Flatten", &[spectrogram], logits),
            node("MatMul", &[value, "w_location"], location),
            node("MatMul", &[value, "w_classes"], classes),
            node("Identity", &[state_in], state_out),
        ],
        initializer: vec![weight("w_location", &[0.5, -0.5, 0.25]), weight("w_classes", &[1.0, -1.0])],
        input: dims.inputs().iter().map(value_info).collect(),
        output: dims.outputs().iter().map(value_info).collect(),
        ..Default::default()
    };
    let model = pb::ModelProto {
        ir_version: 8,
        opset_import: vec![pb::OperatorSetIdProto { domain: String::new(), version: 17 }],
        producer_name: "sasavan-fuzz".into(),
        graph: Some(graph),
        ..Default::default()
    };
    model.encode_to_vec()
}

/// A checkpoint of a two-parameter model with Adam moments, one env and the smoke config.
#[cfg(feature = "trainer")]
pub fn tiny_checkpoint() -> Vec<u8> {
    use sasavan_trainer::checkpoint::{Checkpoint, CheckpointHeader, EnvReplay, TrainProgress, FORMAT_VERSION};
    use sasavan_trainer::config::TrainConfig;
    use sasavan_trainer::optim::{Adam, Moments, NamedTensor};
    let config = TrainConfig::from_toml_str(include_str!("../../../configs/smoke.toml"), "configs/smoke.toml")
        .expect("the committed smoke config loads");
    let mut adam = Adam::new(config.ppo.eps);
    adam.steps = 3;
    adam.moments.insert("w".into(), Moments { first: vec![0.1, -0.2], second: vec![0.01, 0.04] });
    let header = CheckpointHeader {
        format: FORMAT_VERSION,
        config,
        progress: TrainProgress { updates: 3, env_steps: 96, episodes: 2, ..TrainProgress::default() },
        rng: sasavan_sim::rng::Pcg32::new(7, 1),
        envs: vec![EnvReplay { resets: 2, actions: vec![1, 2, 3, 0] }],
        masks: vec![1.0],
        window: Vec::new(),
        adam_steps: 3,
        git_commit: None,
        tensors: Vec::new(),
    };
    let parameters = vec![NamedTensor { path: "w".into(), shape: vec![2], data: vec![0.5, -0.25] }];
    Checkpoint { header, parameters, adam, gru_state: vec![0.0, 0.125] }.to_bytes()
}

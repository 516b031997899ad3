//! ONNX export of the policy step (route 2 of `trainer-framework.md`): a hand-built
//! `tract_onnx::pb::ModelProto` following [`sasavan_policy::contract`], with one native ONNX
//! `GRU` node (`linear_before_reset = 1`, which is the `reset_after` form [`crate::model::FusedGru`]
//! computes) taking the graph's `gru_state_in` as `initial_h` and returning `gru_state_out` as `Y_h`.
//!
//! Weight mapping: burn's Linear weight is `[in, out]`; ONNX Gemm (`transB = 1`) and GRU want
//! `[out, in]`, so every matrix is transposed. The fused GRU projections' column blocks are
//! already in ONNX gate order z, r, h: `W = [1, 3H, in]`, `R = [1, 3H, H]`,
//! `B = [1, 6H] = [Wb_z, Wb_r, Wb_h, Rb_z, Rb_r, Rb_h]`. Convolution weights are
//! `[out, in, k, k]` in both. The classifier's gradient reversal is the identity forward, so it
//! does not appear in the graph. A model without an SA² head exports that output as zeros.

use crate::av_wan::{AvWanNet, MASKED_LOGIT_OFFSET, NUM_WAYPOINTS};
use crate::init::transpose;
use crate::layers::to_vec;
use crate::model::{AvNavNet, ConvEncoder, FusedGru};
use crate::sa2::{AudioClassifier, LocationPredictor};
use burn::module::Module;
use burn::nn::Linear;
use sasavan_policy::contract::{self, value_info, PolicyDims, WaypointPolicyDims};
use sasavan_policy::pb;
use sasavan_policy::{ModelCard, MODEL_CARD_METADATA_KEY};

/// The opset the exporter targets (Squeeze/Unsqueeze take axes as inputs from 13 on).
pub const OPSET: i64 = 17;

#[derive(Default)]
struct GraphBuilder {
    nodes: Vec<pb::NodeProto>,
    initializers: Vec<pb::TensorProto>,
    counter: usize,
}

fn attr_int(name: &str, v: i64) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Int as i32,
        i: v,
        ..Default::default()
    }
}

fn attr_ints(name: &str, v: &[i64]) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Ints as i32,
        ints: v.to_vec(),
        ..Default::default()
    }
}

fn attr_float(name: &str, v: f32) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Float as i32,
        f: v,
        ..Default::default()
    }
}

impl GraphBuilder {
    fn fresh(&mut self, stem: &str) -> String {
        self.counter += 1;
        format!("{stem}_{}", self.counter)
    }

    fn float(&mut self, name: &str, dims: &[usize], data: Vec<f32>) -> String {
        self.initializers.push(pb::TensorProto {
            name: name.into(),
            dims: dims.iter().map(|&d| d as i64).collect(),
            data_type: pb::tensor_proto::DataType::Float as i32,
            float_data: data,
            ..Default::default()
        });
        name.into()
    }

    fn int64(&mut self, name: &str, data: Vec<i64>) -> String {
        self.initializers.push(pb::TensorProto {
            name: name.into(),
            dims: vec![data.len() as i64],
            data_type: pb::tensor_proto::DataType::Int64 as i32,
            int64_data: data,
            ..Default::default()
        });
        name.into()
    }

    /// Adds a node; `output` None gets a fresh name. Returns the (first) output name.
    fn node(&mut self, op: &str, inputs: &[&str], output: Option<&str>, attrs: Vec<pb::AttributeProto>) -> String {
        let out = output.map(str::to_string).unwrap_or_else(|| self.fresh(&op.to_lowercase()));
        let name = self.fresh(op);
        self.nodes.push(pb::NodeProto {
            input: inputs.iter().map(|s| s.to_string()).collect(),
            output: vec![out.clone()],
            name,
            op_type: op.into(),
            attribute: attrs,
            ..Default::default()
        });
        out
    }

    /// Gemm with a burn `[in, out]` Linear (exported as `[out, in]`, `transB = 1`).
    fn linear(&mut self, prefix: &str, x: &str, layer: &Linear, output: Option<&str>) -> String {
        let [d_in, d_out] = layer.weight.dims();
        let w = transpose(&to_vec(layer.weight.val()), d_in, d_out);
        let w = self.float(&format!("{prefix}.weight"), &[d_out, d_in], w);
        let b = match &layer.bias {
            Some(b) => to_vec(b.val()),
            None => vec![0.0; d_out],
        };
        let b = self.float(&format!("{prefix}.bias"), &[d_out], b);
        self.node("Gemm", &[x, &w, &b], output, vec![attr_int("transB", 1)])
    }

    /// A Gemm producing zeros `[N, d_out]` from `x` `[N, d_in]` (a head the model lacks).
    fn zeros(&mut self, prefix: &str, x: &str, d_in: usize, d_out: usize, output: &str) -> String {
        let w = self.float(&format!("{prefix}.weight"), &[d_out, d_in], vec![0.0; d_in * d_out]);
        let b = self.float(&format!("{prefix}.bias"), &[d_out], vec![0.0; d_out]);
        self.node("Gemm", &[x, &w, &b], Some(output), vec![attr_int("transB", 1)])
    }

    fn encoder(&mut self, prefix: &str, input_nhwc: &str, enc: &ConvEncoder) -> String {
        self.pooled_encoder(prefix, input_nhwc, 1, enc)
    }

    /// [`Self::encoder`] after a `pool` × `pool` max-pool of stride `pool` (none at 1), as
    /// [`AvWanNet::pooled_geometric_map`] pools the geometric map.
    fn pooled_encoder(&mut self, prefix: &str, input_nhwc: &str, pool: usize, enc: &ConvEncoder) -> String {
        let mut x = self.node("Transpose", &[input_nhwc], None, vec![attr_ints("perm", &[0, 3, 1, 2])]);
        if pool > 1 {
            let k = [pool as i64; 2];
            x = self.node("MaxPool", &[&x], None, vec![attr_ints("kernel_shape", &k), attr_ints("strides", &k)]);
        }
        let last = enc.convs.len() - 1;
        for (i, conv) in enc.convs.iter().enumerate() {
            let dims = conv.weight.dims();
            let w = self.float(&format!("{prefix}.conv{i}.weight"), &dims, to_vec(conv.weight.val()));
            let b = match &conv.bias {
                Some(b) => to_vec(b.val()),
                None => vec![0.0; dims[0]],
            };
            let b = self.float(&format!("{prefix}.conv{i}.bias"), &[dims[0]], b);
            let k = conv.kernel_size.map(|v| v as i64);
            let s = conv.stride.map(|v| v as i64);
            x = self.node("Conv", &[&x, &w, &b], None, vec![attr_ints("kernel_shape", &k), attr_ints("strides", &s)]);
            if i < last || enc.relu_after_last_conv {
                x = self.node("Relu", &[&x], None, vec![]);
            }
        }
        let flat = self.node("Flatten", &[&x], None, vec![attr_int("axis", 1)]);
        let y = self.linear(&format!("{prefix}.linear"), &flat, &enc.linear, None);
        if enc.relu_after_linear {
            self.node("Relu", &[&y], None, vec![])
        } else {
            y
        }
    }
}

/// The contract sizes of `model`.
pub fn policy_dims(model: &AvNavNet, num_classes: usize) -> PolicyDims {
    let s = model.shapes;
    PolicyDims {
        depth_height: s.depth_height,
        depth_width: s.depth_width,
        spectrogram_freq_bins: s.spectrogram_freq_bins,
        spectrogram_frames: s.spectrogram_frames,
        hidden_size: model.hidden_size(),
        num_classes,
    }
}

/// The GRU node over `fused` `[N, d_in]` from the graph's state input; returns the features
/// `[N, H]` (its `Y_h` without the direction axis, which is also the graph's state output).
fn gru_step(g: &mut GraphBuilder, gru: &FusedGru, fused: &str, d_in: usize) -> String {
    let h = gru.hidden_size;
    let axes0 = g.int64("axes_0", vec![0]);
    let sequence = g.node("Unsqueeze", &[fused, &axes0], None, vec![]);
    // GRU weights: [in, 3H] (burn) → [1, 3H, in] (ONNX), gate blocks already z, r, h.
    let w = g.float("gru.W", &[1, 3 * h, d_in], transpose(&to_vec(gru.input.weight.val()), d_in, 3 * h));
    let r = g.float("gru.R", &[1, 3 * h, h], transpose(&to_vec(gru.hidden.weight.val()), h, 3 * h));
    let mut bias = gru.input.bias.as_ref().map_or(vec![0.0; 3 * h], |b| to_vec(b.val()));
    bias.extend(gru.hidden.bias.as_ref().map_or(vec![0.0; 3 * h], |b| to_vec(b.val())));
    let b = g.float("gru.B", &[1, 6 * h], bias);
    let gru_name = g.fresh("GRU");
    g.nodes.push(pb::NodeProto {
        input: vec![sequence, w, r, b, String::new(), contract::INPUT_GRU_STATE.into()],
        output: vec!["gru_y".into(), contract::OUTPUT_GRU_STATE.into()],
        name: gru_name,
        op_type: "GRU".into(),
        attribute: vec![attr_int("hidden_size", h as i64), attr_int("linear_before_reset", 1)],
        ..Default::default()
    });
    g.node("Squeeze", &[contract::OUTPUT_GRU_STATE, &axes0], None, vec![])
}

/// The SA² outputs: the location predictor on `features`, the classifier on `audio` (the GRL is
/// the identity forward); zeros for a head the model lacks.
fn sa2_outputs(
    g: &mut GraphBuilder,
    features: &str,
    audio: &str,
    location_predictor: Option<&LocationPredictor>,
    classifier: Option<&AudioClassifier>,
    h: usize,
    num_classes: usize,
) {
    match location_predictor {
        Some(lp) => {
            let mut x = features.to_string();
            let last = lp.layers.len() - 1;
            for (i, layer) in lp.layers.iter().enumerate() {
                x = g.linear(&format!("location_predictor.{i}"), &x, layer, None);
                let out = (i == last).then_some(contract::OUTPUT_LOCATION);
                x = g.node(if i == last { "Tanh" } else { "Relu" }, &[&x], out, vec![]);
            }
        }
        None => {
            g.zeros("location_predictor", features, h, contract::LOCATION_DIMS, contract::OUTPUT_LOCATION);
        }
    }
    match classifier {
        Some(c) => {
            let mut x = audio.to_string();
            let last = c.layers.len() - 1;
            for (i, layer) in c.effective_layers().iter().enumerate() {
                let out = (i == last).then_some(contract::OUTPUT_CLASS_LOGITS);
                x = g.linear(&format!("classifier.{i}"), &x, layer, out);
                if i < last {
                    x = g.node("LeakyRelu", &[&x], None, vec![attr_float("alpha", 0.2)]);
                }
            }
        }
        None => {
            g.zeros("classifier", audio, h, num_classes, contract::OUTPUT_CLASS_LOGITS);
        }
    }
}

/// The model around a finished graph, with `card` embedded (carrying the graph's digest).
fn model_proto(
    g: GraphBuilder,
    inputs: &[contract::TensorSpec],
    outputs: &[contract::TensorSpec],
    card: Option<&ModelCard>,
) -> pb::ModelProto {
    let graph = pb::GraphProto {
        name: "sasavan_policy_step".into(),
        node: g.nodes,
        initializer: g.initializers,
        input: inputs.iter().map(value_info).collect(),
        output: outputs.iter().map(value_info).collect(),
        ..Default::default()
    };
    // The embedded card carries the graph's digest, which the runner checks on load.
    let graph_sha256 = sasavan_policy::integrity::graph_sha256(&graph);
    let metadata_props = card
        .map(|c| {
            let card = ModelCard { graph_sha256: Some(graph_sha256), ..c.clone() };
            vec![pb::StringStringEntryProto { key: MODEL_CARD_METADATA_KEY.into(), value: card.to_json() }]
        })
        .unwrap_or_default();
    pb::ModelProto {
        ir_version: 8,
        opset_import: vec![pb::OperatorSetIdProto { domain: String::new(), version: OPSET }],
        producer_name: "sasavan-trainer".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        graph: Some(graph),
        metadata_props,
        ..Default::default()
    }
}

/// Builds the ONNX model of one policy step. `num_classes` sizes `class_logits` when the model
/// has no classifier; `card` is embedded as metadata, with `graph_sha256` set to the graph's
/// digest (a model exported without a card carries no digest).
pub fn export_policy(model: &AvNavNet, num_classes: usize, card: Option<&ModelCard>) -> pb::ModelProto {
    let model = model.valid();
    let h = model.hidden_size();
    let num_classes = model.classifier.as_ref().map_or(num_classes, |c| c.num_classes());
    let dims = policy_dims(&model, num_classes);
    let mut g = GraphBuilder::default();
    let audio = g.encoder("audio_encoder", contract::INPUT_SPECTROGRAM, &model.audio_encoder.effective());
    let visual = g.encoder("depth_encoder", contract::INPUT_DEPTH, &model.depth_encoder.effective());
    let fused = g.node("Concat", &[&audio, &visual], None, vec![attr_int("axis", 1)]);
    let features = gru_step(&mut g, &model.gru, &fused, 2 * h);
    g.linear("actor", &features, &model.actor, Some(contract::OUTPUT_ACTION_LOGITS));
    g.linear("critic", &features, &model.critic, Some(contract::OUTPUT_VALUE));
    sa2_outputs(
        &mut g,
        &features,
        &audio,
        model.location_predictor.as_ref(),
        model.classifier.as_ref(),
        h,
        num_classes,
    );
    model_proto(g, &dims.inputs(), &dims.outputs(), card)
}

/// [`export_policy`] serialised to ONNX bytes.
pub fn export_policy_bytes(model: &AvNavNet, num_classes: usize, card: Option<&ModelCard>) -> Vec<u8> {
    prost::Message::encode_to_vec(&export_policy(model, num_classes, card))
}

/// The contract sizes of an AV-WaN `model`.
pub fn waypoint_policy_dims(model: &AvWanNet, num_classes: usize) -> WaypointPolicyDims {
    let s = model.shapes;
    WaypointPolicyDims {
        geometric_map_side: s.geometric_map_side,
        acoustic_map_side: s.acoustic_map_side,
        spectrogram_freq_bins: s.spectrogram_freq_bins,
        spectrogram_frames: s.spectrogram_frames,
        hidden_size: model.hidden_size(),
        num_classes,
    }
}

/// [`export_policy`] for AV-WaN ([`WaypointPolicyDims`]): the three encoders (the geometric
/// map's behind a `MaxPool` when the model pools it) concatenated `[audio, gm, am]` into the GRU, and the actor's 81 logits masked by the `action_map` input as
/// [`crate::av_wan::masked_logits`] does: `logits + (action_map − 1) · 10⁹`.
pub fn export_waypoint_policy(model: &AvWanNet, num_classes: usize, card: Option<&ModelCard>) -> pb::ModelProto {
    let model = model.valid();
    let h = model.hidden_size();
    let num_classes = model.classifier.as_ref().map_or(num_classes, |c| c.num_classes());
    let dims = waypoint_policy_dims(&model, num_classes);
    let mut g = GraphBuilder::default();
    let audio = g.encoder("audio_encoder", contract::INPUT_SPECTROGRAM, &model.audio_encoder.effective());
    // The graph takes the full map the simulator produces and pools it itself.
    let gm = g.pooled_encoder(
        "geometric_map_encoder",
        contract::INPUT_GEOMETRIC_MAP,
        model.geometric_map_pool,
        &model.geometric_map_encoder.effective(),
    );
    let am = g.encoder("acoustic_map_encoder", contract::INPUT_ACOUSTIC_MAP, &model.acoustic_map_encoder.effective());
    let fused = g.node("Concat", &[&audio, &gm, &am], None, vec![attr_int("axis", 1)]);
    let features = gru_step(&mut g, &model.gru, &fused, 3 * h);
    let logits = g.linear("actor", &features, &model.actor, None);
    let shape = g.int64("action_map_shape", vec![-1, NUM_WAYPOINTS as i64]);
    let action_map = g.node("Reshape", &[contract::INPUT_ACTION_MAP, &shape], None, vec![]);
    let one = g.float("one", &[], vec![1.0]);
    let scale = g.float("mask_scale", &[], vec![-MASKED_LOGIT_OFFSET]);
    let shifted = g.node("Sub", &[&action_map, &one], None, vec![]);
    let offset = g.node("Mul", &[&shifted, &scale], None, vec![]);
    g.node("Add", &[&logits, &offset], Some(contract::OUTPUT_ACTION_LOGITS), vec![]);
    g.linear("critic", &features, &model.critic, Some(contract::OUTPUT_VALUE));
    sa2_outputs(
        &mut g,
        &features,
        &audio,
        model.location_predictor.as_ref(),
        model.classifier.as_ref(),
        h,
        num_classes,
    );
    model_proto(g, &dims.inputs(), &dims.outputs(), card)
}

/// [`export_waypoint_policy`] serialised to ONNX bytes.
pub fn export_waypoint_policy_bytes(model: &AvWanNet, num_classes: usize, card: Option<&ModelCard>) -> Vec<u8> {
    prost::Message::encode_to_vec(&export_waypoint_policy(model, num_classes, card))
}

/// The Direction Follower's direction-of-arrival network as an ONNX file
/// ([`sasavan_policy::DoaDims`]): the probe's audio CNN and its 4-output head on `spectrogram`,
/// with the DF card (`card_json`: its reach, stop rule and threshold) under
/// [`contract::DOA_CARD_METADATA_KEY`], so the viewer runs the DF from this one file.
pub fn export_doa(net: &crate::probe::ProbeNet, shape: [usize; 3], card_json: &str) -> pb::ModelProto {
    let dims = sasavan_policy::DoaDims { spectrogram_freq_bins: shape[0], spectrogram_frames: shape[1] };
    let mut g = GraphBuilder::default();
    let audio = g.encoder("audio_encoder", contract::INPUT_SPECTROGRAM, &net.audio.effective());
    g.linear("head", &audio, &net.head, Some(contract::OUTPUT_DOA));
    let mut proto = model_proto(g, &dims.inputs(), &dims.outputs(), None);
    if let Some(graph) = proto.graph.as_mut() {
        graph.name = "sasavan_direction_of_arrival".into();
    }
    proto
        .metadata_props
        .push(pb::StringStringEntryProto { key: contract::DOA_CARD_METADATA_KEY.into(), value: card_json.to_string() });
    proto
}

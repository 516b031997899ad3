//! The ONNX I/O contract of an exported sasavan policy: the one place that says which tensors a
//! policy file takes and returns. The trainer's exporter writes it, [`crate::PolicyRunner`] and
//! the browser viewer read it, so a mismatch is caught when a file is loaded, not as garbage
//! actions later.
//!
//! One call is one step of every env in a batch of `N` (the batch axis is symbolic, `"N"`):
//!
//! | name | direction | shape | dtype | meaning |
//! |---|---|---|---|---|
//! | `depth` | input | `[N, H, W, 1]` | f32 | depth image, SoundSpaces layout (normalised to [0, 1] by the env) |
//! | `spectrogram` | input | `[N, F, T, 2]` | f32 | binaural log1p spectrogram, `F × T = 65 × 26` at 16 kHz |
//! | `gru_state_in` | input | `[1, N, S]` | f32 | the recurrent state; zeros at an episode's first step |
//! | `action_logits` | output | `[N, 4]` | f32 | unnormalised log-probabilities of STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT |
//! | `value` | output | `[N, 1]` | f32 | the critic's value estimate |
//! | `gru_state_out` | output | `[1, N, S]` | f32 | the state to feed back as `gru_state_in` next step |
//! | `location` | output | `[N, 3]` | f32 | SA² location predictor: `[sin yaw, cos yaw, sin pitch]` of the source in the agent's frame (zeros when the model has no predictor) |
//! | `class_logits` | output | `[N, C]` | f32 | SA² audio classifier logits over the `C` training sound categories (zeros when the model has no classifier) |
//!
//! `H`, `W`, `F`, `T`, `S` and `C` are fixed per file and read from it ([`PolicyDims`]); `1`,
//! `2`, `4` and `3` are fixed by the contract. The state's leading `1` is ONNX GRU's
//! `num_directions` axis, so the exported GRU node's `initial_h` / `Y_h` are the graph's
//! state input / output directly.

use serde::{Deserialize, Serialize};
use tract_onnx::pb;

pub const INPUT_DEPTH: &str = "depth";
pub const INPUT_SPECTROGRAM: &str = "spectrogram";
pub const INPUT_GRU_STATE: &str = "gru_state_in";
pub const OUTPUT_ACTION_LOGITS: &str = "action_logits";
pub const OUTPUT_VALUE: &str = "value";
pub const OUTPUT_GRU_STATE: &str = "gru_state_out";
pub const OUTPUT_LOCATION: &str = "location";
pub const OUTPUT_CLASS_LOGITS: &str = "class_logits";

/// Inputs in the order the runner feeds them.
pub const INPUT_NAMES: [&str; 3] = [INPUT_DEPTH, INPUT_SPECTROGRAM, INPUT_GRU_STATE];
/// Outputs in the order the runner reports them.
pub const OUTPUT_NAMES: [&str; 5] =
    [OUTPUT_ACTION_LOGITS, OUTPUT_VALUE, OUTPUT_GRU_STATE, OUTPUT_LOCATION, OUTPUT_CLASS_LOGITS];

/// The symbolic batch axis's name in exported files.
pub const BATCH_DIM_NAME: &str = "N";
/// STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT (SoundSpaces action ids 0–3).
pub const NUM_ACTIONS: usize = 4;
/// `[sin yaw, cos yaw, sin pitch]`.
pub const LOCATION_DIMS: usize = 3;
pub const DEPTH_CHANNELS: usize = 1;
pub const SPECTROGRAM_CHANNELS: usize = 2;

/// The sizes a policy file fixes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PolicyDims {
    pub depth_height: usize,
    pub depth_width: usize,
    pub spectrogram_freq_bins: usize,
    pub spectrogram_frames: usize,
    /// GRU hidden size `S`.
    pub hidden_size: usize,
    /// Number of sound categories `C` of the classifier head.
    pub num_classes: usize,
}

/// One axis of a tensor in the contract.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// The batch axis `N` (symbolic in exported files, any value at run time).
    Batch,
    Fixed(usize),
}

/// A named tensor of the contract with its expected shape.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TensorSpec {
    pub name: &'static str,
    pub axes: Vec<Axis>,
}

impl TensorSpec {
    /// Number of values for a batch of `batch`.
    pub fn len(&self, batch: usize) -> usize {
        self.axes.iter().map(|a| if let Axis::Fixed(n) = a { *n } else { batch }).product()
    }

    pub fn is_empty(&self, batch: usize) -> bool {
        self.len(batch) == 0
    }

    /// Concrete shape for a batch of `batch`.
    pub fn shape(&self, batch: usize) -> Vec<usize> {
        self.axes.iter().map(|a| if let Axis::Fixed(n) = a { *n } else { batch }).collect()
    }

    /// `[N, 64, 64, 1]`-style text for error messages.
    pub fn describe(&self) -> String {
        let axes: Vec<String> = self
            .axes
            .iter()
            .map(|a| match a {
                Axis::Batch => BATCH_DIM_NAME.to_string(),
                Axis::Fixed(n) => n.to_string(),
            })
            .collect();
        format!("[{}]", axes.join(", "))
    }
}

impl PolicyDims {
    pub fn inputs(&self) -> [TensorSpec; 3] {
        use Axis::{Batch, Fixed};
        [
            TensorSpec {
                name: INPUT_DEPTH,
                axes: vec![Batch, Fixed(self.depth_height), Fixed(self.depth_width), Fixed(DEPTH_CHANNELS)],
            },
            spectrogram_spec(self.spectrogram_freq_bins, self.spectrogram_frames),
            TensorSpec { name: INPUT_GRU_STATE, axes: vec![Fixed(1), Batch, Fixed(self.hidden_size)] },
        ]
    }

    pub fn outputs(&self) -> [TensorSpec; 5] {
        use Axis::{Batch, Fixed};
        [
            TensorSpec { name: OUTPUT_ACTION_LOGITS, axes: vec![Batch, Fixed(NUM_ACTIONS)] },
            TensorSpec { name: OUTPUT_VALUE, axes: vec![Batch, Fixed(1)] },
            TensorSpec { name: OUTPUT_GRU_STATE, axes: vec![Fixed(1), Batch, Fixed(self.hidden_size)] },
            TensorSpec { name: OUTPUT_LOCATION, axes: vec![Batch, Fixed(LOCATION_DIMS)] },
            TensorSpec { name: OUTPUT_CLASS_LOGITS, axes: vec![Batch, Fixed(self.num_classes)] },
        ]
    }

    /// Reads the sizes from a model's graph inputs/outputs and checks every name, dtype and
    /// axis against the contract. `file` names the model in errors.
    pub fn from_model_proto(proto: &pb::ModelProto, file: &str) -> Result<PolicyDims, ContractError> {
        let io = GraphIo::read(proto, file, &INPUT_NAMES, &OUTPUT_NAMES)?;
        let depth = io.axes(INPUT_DEPTH, "input")?;
        let spectrogram = io.axes(INPUT_SPECTROGRAM, "input")?;
        let state = io.axes(INPUT_GRU_STATE, "input")?;
        let classes = io.axes(OUTPUT_CLASS_LOGITS, "output")?;
        let dims = PolicyDims {
            depth_height: io.fixed(&depth, 1, INPUT_DEPTH)?,
            depth_width: io.fixed(&depth, 2, INPUT_DEPTH)?,
            spectrogram_freq_bins: io.fixed(&spectrogram, 1, INPUT_SPECTROGRAM)?,
            spectrogram_frames: io.fixed(&spectrogram, 2, INPUT_SPECTROGRAM)?,
            hidden_size: io.fixed(&state, 2, INPUT_GRU_STATE)?,
            num_classes: io.fixed(&classes, 1, OUTPUT_CLASS_LOGITS)?,
        };
        io.check(&dims.inputs(), &dims.outputs())?;
        Ok(dims)
    }
}

/// A graph's inputs (initializers left out) and outputs, checked against a contract's names.
struct GraphIo<'a> {
    file: &'a str,
    inputs: Vec<&'a pb::ValueInfoProto>,
    outputs: Vec<&'a pb::ValueInfoProto>,
}

impl<'a> GraphIo<'a> {
    fn err(&self, problem: String) -> ContractError {
        ContractError { file: self.file.to_string(), problem }
    }

    fn read(
        proto: &'a pb::ModelProto,
        file: &'a str,
        input_names: &[&str],
        output_names: &[&str],
    ) -> Result<GraphIo<'a>, ContractError> {
        let err = |what: String| ContractError { file: file.to_string(), problem: what };
        let graph = proto.graph.as_ref().ok_or_else(|| err("the model has no graph".into()))?;
        let initializers: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
        let inputs: Vec<&pb::ValueInfoProto> =
            graph.input.iter().filter(|v| !initializers.contains(&v.name.as_str())).collect();
        for v in &inputs {
            if !input_names.contains(&v.name.as_str()) {
                return Err(err(format!(
                    "unexpected graph input \"{}\" (the contract's inputs are {})",
                    v.name,
                    input_names.join(", ")
                )));
            }
        }
        let outputs: Vec<&pb::ValueInfoProto> = graph.output.iter().collect();
        for v in &outputs {
            if !output_names.contains(&v.name.as_str()) {
                return Err(err(format!(
                    "unexpected graph output \"{}\" (the contract's outputs are {})",
                    v.name,
                    output_names.join(", ")
                )));
            }
        }
        Ok(GraphIo { file, inputs, outputs })
    }

    /// The axes of input or output (`kind`) `name`.
    fn axes(&self, name: &str, kind: &str) -> Result<Vec<AxisValue>, ContractError> {
        let list = if kind == "input" { &self.inputs } else { &self.outputs };
        let v = list
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| self.err(format!("the graph has no {kind} named \"{name}\"")))?;
        axes_of(v).map_err(|p| self.err(format!("{kind} \"{name}\": {p}")))
    }

    fn fixed(&self, axes: &[AxisValue], i: usize, name: &str) -> Result<usize, ContractError> {
        match axes.get(i) {
            Some(AxisValue::Fixed(n)) => Ok(*n),
            Some(AxisValue::Symbolic(s)) => {
                Err(self.err(format!("\"{name}\" axis {i} is symbolic (\"{s}\") but must be a fixed size")))
            }
            None => Err(self.err(format!("\"{name}\" has rank {} but axis {i} is needed", axes.len()))),
        }
    }

    /// Every tensor against its full expected shape, with one batch axis shared by all.
    fn check(&self, inputs: &[TensorSpec], outputs: &[TensorSpec]) -> Result<(), ContractError> {
        let mut batch: Option<AxisValue> = None;
        let checks = inputs.iter().map(|s| (s, "input")).chain(outputs.iter().map(|s| (s, "output")));
        for (spec, kind) in checks {
            let got = self.axes(spec.name, kind)?;
            let shown = describe_axes(&got);
            if got.len() != spec.axes.len() {
                return Err(self.err(format!(
                    "{kind} \"{}\" has shape {shown} but the contract wants {}",
                    spec.name,
                    spec.describe()
                )));
            }
            for (i, (want, have)) in spec.axes.iter().zip(&got).enumerate() {
                match want {
                    Axis::Fixed(n) => {
                        if *have != AxisValue::Fixed(*n) {
                            return Err(self.err(format!(
                                "{kind} \"{}\" has shape {shown} but the contract wants {} (axis {i})",
                                spec.name,
                                spec.describe()
                            )));
                        }
                    }
                    Axis::Batch => match &batch {
                        None => batch = Some(have.clone()),
                        Some(b) if b != have => {
                            return Err(self.err(format!(
                                "{kind} \"{}\" has batch axis {} but other tensors use {}",
                                spec.name,
                                have.describe(),
                                b.describe()
                            )));
                        }
                        Some(_) => {}
                    },
                }
            }
        }
        Ok(())
    }
}

/// AV-WaN's policy step (spec §4.1): the same state, value and SA² outputs as AV-Nav's
/// [`PolicyDims`], but no depth input; the maps and the action map instead, and one logit per
/// waypoint.
///
/// | name | direction | shape | dtype | meaning |
/// |---|---|---|---|---|
/// | `spectrogram` | input | `[N, F, T, 2]` | f32 | as AV-Nav's |
/// | `gm` | input | `[N, G, G, 2]` | f32 | egocentric geometric map (obstacle, explored), agent at the centre facing row 0 |
/// | `am` | input | `[N, A, A, 1]` | f32 | egocentric acoustic map (mean-square intensities at visited lattice cells) |
/// | `action_map` | input | `[N, 9, 9, 1]` | f32 | 1 where a waypoint may be chosen, 0 where the map rules it out |
/// | `gru_state_in` | input | `[1, N, S]` | f32 | as AV-Nav's |
/// | `action_logits` | output | `[N, 81]` | f32 | waypoint logits, row-major over the 9 × 9 lattice (centre 40 = STOP), with [`MASKED_LOGIT_OFFSET`] added where `action_map` is 0, so a softmax over them is the reference's renormalised masked distribution |
/// | `value`, `gru_state_out`, `location`, `class_logits` | output | | f32 | as AV-Nav's |
///
/// `G` (200 apartment, 400 house), `A` (20), `F`, `T`, `S` and `C` are fixed per file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WaypointPolicyDims {
    pub geometric_map_side: usize,
    pub acoustic_map_side: usize,
    pub spectrogram_freq_bins: usize,
    pub spectrogram_frames: usize,
    pub hidden_size: usize,
    pub num_classes: usize,
}

pub const INPUT_GEOMETRIC_MAP: &str = "gm";
pub const INPUT_ACOUSTIC_MAP: &str = "am";
pub const INPUT_ACTION_MAP: &str = "action_map";
/// AV-WaN's inputs in the order a runner feeds them.
pub const WAYPOINT_INPUT_NAMES: [&str; 5] =
    [INPUT_SPECTROGRAM, INPUT_GEOMETRIC_MAP, INPUT_ACOUSTIC_MAP, INPUT_ACTION_MAP, INPUT_GRU_STATE];
/// The waypoint lattice's side (9) and its waypoints (81).
pub const WAYPOINT_SIDE: usize = 9;
pub const NUM_WAYPOINTS: usize = WAYPOINT_SIDE * WAYPOINT_SIDE;
pub const GEOMETRIC_MAP_CHANNELS: usize = 2;
/// What the exported graph adds to a ruled-out waypoint's logit.
pub const MASKED_LOGIT_OFFSET: f32 = -1e9;

impl WaypointPolicyDims {
    pub fn inputs(&self) -> [TensorSpec; 5] {
        use Axis::{Batch, Fixed};
        let (g, a) = (self.geometric_map_side, self.acoustic_map_side);
        [
            spectrogram_spec(self.spectrogram_freq_bins, self.spectrogram_frames),
            TensorSpec {
                name: INPUT_GEOMETRIC_MAP,
                axes: vec![Batch, Fixed(g), Fixed(g), Fixed(GEOMETRIC_MAP_CHANNELS)],
            },
            TensorSpec { name: INPUT_ACOUSTIC_MAP, axes: vec![Batch, Fixed(a), Fixed(a), Fixed(1)] },
            TensorSpec {
                name: INPUT_ACTION_MAP,
                axes: vec![Batch, Fixed(WAYPOINT_SIDE), Fixed(WAYPOINT_SIDE), Fixed(1)],
            },
            TensorSpec { name: INPUT_GRU_STATE, axes: vec![Fixed(1), Batch, Fixed(self.hidden_size)] },
        ]
    }

    pub fn outputs(&self) -> [TensorSpec; 5] {
        use Axis::{Batch, Fixed};
        [
            TensorSpec { name: OUTPUT_ACTION_LOGITS, axes: vec![Batch, Fixed(NUM_WAYPOINTS)] },
            TensorSpec { name: OUTPUT_VALUE, axes: vec![Batch, Fixed(1)] },
            TensorSpec { name: OUTPUT_GRU_STATE, axes: vec![Fixed(1), Batch, Fixed(self.hidden_size)] },
            TensorSpec { name: OUTPUT_LOCATION, axes: vec![Batch, Fixed(LOCATION_DIMS)] },
            TensorSpec { name: OUTPUT_CLASS_LOGITS, axes: vec![Batch, Fixed(self.num_classes)] },
        ]
    }

    /// [`PolicyDims::from_model_proto`] for an AV-WaN policy file.
    pub fn from_model_proto(proto: &pb::ModelProto, file: &str) -> Result<WaypointPolicyDims, ContractError> {
        let io = GraphIo::read(proto, file, &WAYPOINT_INPUT_NAMES, &OUTPUT_NAMES)?;
        let gm = io.axes(INPUT_GEOMETRIC_MAP, "input")?;
        let am = io.axes(INPUT_ACOUSTIC_MAP, "input")?;
        let spectrogram = io.axes(INPUT_SPECTROGRAM, "input")?;
        let state = io.axes(INPUT_GRU_STATE, "input")?;
        let classes = io.axes(OUTPUT_CLASS_LOGITS, "output")?;
        let dims = WaypointPolicyDims {
            geometric_map_side: io.fixed(&gm, 1, INPUT_GEOMETRIC_MAP)?,
            acoustic_map_side: io.fixed(&am, 1, INPUT_ACOUSTIC_MAP)?,
            spectrogram_freq_bins: io.fixed(&spectrogram, 1, INPUT_SPECTROGRAM)?,
            spectrogram_frames: io.fixed(&spectrogram, 2, INPUT_SPECTROGRAM)?,
            hidden_size: io.fixed(&state, 2, INPUT_GRU_STATE)?,
            num_classes: io.fixed(&classes, 1, OUTPUT_CLASS_LOGITS)?,
        };
        io.check(&dims.inputs(), &dims.outputs())?;
        Ok(dims)
    }
}

/// The Direction Follower's direction-of-arrival network (paper Table I's DF), what the page runs
/// to show the DF beside the policies:
///
/// | name | direction | shape | dtype | meaning |
/// |---|---|---|---|---|
/// | `spectrogram` | input | `[N, F, T, 2]` | f32 | as AV-Nav's |
/// | `doa` | output | `[N, 4]` | f32 | on-goal logit, sin yaw, cos yaw (the source in the agent's frame, yaw positive to the left), ln(1 + hops to the source) |
///
/// The follower's rule (its stop threshold and reach) travels in the file's metadata under
/// [`DOA_CARD_METADATA_KEY`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DoaDims {
    pub spectrogram_freq_bins: usize,
    pub spectrogram_frames: usize,
}

pub const OUTPUT_DOA: &str = "doa";
/// The DoA network's outputs per item.
pub const DOA_OUTPUTS: usize = 4;
/// Metadata key of the Direction Follower card (JSON) inside a DoA file.
pub const DOA_CARD_METADATA_KEY: &str = "sasavan.direction_follower";

impl DoaDims {
    pub fn inputs(&self) -> [TensorSpec; 1] {
        [spectrogram_spec(self.spectrogram_freq_bins, self.spectrogram_frames)]
    }

    pub fn outputs(&self) -> [TensorSpec; 1] {
        use Axis::{Batch, Fixed};
        [TensorSpec { name: OUTPUT_DOA, axes: vec![Batch, Fixed(DOA_OUTPUTS)] }]
    }

    /// [`PolicyDims::from_model_proto`] for a DoA file.
    pub fn from_model_proto(proto: &pb::ModelProto, file: &str) -> Result<DoaDims, ContractError> {
        let io = GraphIo::read(proto, file, &[INPUT_SPECTROGRAM], &[OUTPUT_DOA])?;
        let spectrogram = io.axes(INPUT_SPECTROGRAM, "input")?;
        let dims = DoaDims {
            spectrogram_freq_bins: io.fixed(&spectrogram, 1, INPUT_SPECTROGRAM)?,
            spectrogram_frames: io.fixed(&spectrogram, 2, INPUT_SPECTROGRAM)?,
        };
        io.check(&dims.inputs(), &dims.outputs())?;
        Ok(dims)
    }
}

/// The `spectrogram` input every contract shares: `[N, F, T, 2]`.
fn spectrogram_spec(freq_bins: usize, frames: usize) -> TensorSpec {
    use Axis::{Batch, Fixed};
    TensorSpec {
        name: INPUT_SPECTROGRAM,
        axes: vec![Batch, Fixed(freq_bins), Fixed(frames), Fixed(SPECTROGRAM_CHANNELS)],
    }
}

/// A tensor file does not follow the contract.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: not a sasavan policy: {problem}")]
pub struct ContractError {
    pub file: String,
    pub problem: String,
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum AxisValue {
    Fixed(usize),
    Symbolic(String),
}

impl AxisValue {
    fn describe(&self) -> String {
        match self {
            AxisValue::Fixed(n) => n.to_string(),
            AxisValue::Symbolic(s) => s.clone(),
        }
    }
}

fn describe_axes(axes: &[AxisValue]) -> String {
    format!("[{}]", axes.iter().map(AxisValue::describe).collect::<Vec<_>>().join(", "))
}

fn axes_of(v: &pb::ValueInfoProto) -> Result<Vec<AxisValue>, String> {
    use pb::tensor_shape_proto::dimension::Value;
    use pb::type_proto::Value as TypeValue;
    let Some(TypeValue::TensorType(t)) = v.r#type.as_ref().and_then(|t| t.value.as_ref()) else {
        return Err("is not a tensor".into());
    };
    if t.elem_type != pb::tensor_proto::DataType::Float as i32 {
        return Err(format!("has element type {} but must be float32 (ONNX type 1)", t.elem_type));
    }
    let shape = t.shape.as_ref().ok_or("has no shape")?;
    shape
        .dim
        .iter()
        .enumerate()
        .map(|(i, d)| match &d.value {
            Some(Value::DimValue(n)) if *n >= 0 => Ok(AxisValue::Fixed(*n as usize)),
            Some(Value::DimParam(s)) => Ok(AxisValue::Symbolic(s.clone())),
            _ => Err(format!("axis {i} has no size")),
        })
        .collect()
}

/// Builds the `ValueInfoProto` of a contract tensor (the exporter uses this, so writer and
/// reader cannot drift apart).
pub fn value_info(spec: &TensorSpec) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{dimension::Value, Dimension};
    let dim = spec
        .axes
        .iter()
        .map(|a| Dimension {
            value: Some(match a {
                Axis::Batch => Value::DimParam(BATCH_DIM_NAME.to_string()),
                Axis::Fixed(n) => Value::DimValue(*n as i64),
            }),
            ..Default::default()
        })
        .collect();
    pb::ValueInfoProto {
        name: spec.name.to_string(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto { dim }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dims() -> PolicyDims {
        PolicyDims {
            depth_height: 64,
            depth_width: 64,
            spectrogram_freq_bins: 65,
            spectrogram_frames: 26,
            hidden_size: 8,
            num_classes: 5,
        }
    }

    fn proto(inputs: Vec<pb::ValueInfoProto>, outputs: Vec<pb::ValueInfoProto>) -> pb::ModelProto {
        pb::ModelProto {
            graph: Some(pb::GraphProto { input: inputs, output: outputs, ..Default::default() }),
            ..Default::default()
        }
    }

    fn contract_proto(d: &PolicyDims) -> pb::ModelProto {
        proto(d.inputs().iter().map(value_info).collect(), d.outputs().iter().map(value_info).collect())
    }

    #[test]
    fn the_exported_value_infos_satisfy_the_contract() {
        let d = dims();
        assert_eq!(PolicyDims::from_model_proto(&contract_proto(&d), "x.onnx"), Ok(d));
    }

    #[test]
    fn a_missing_or_misshapen_tensor_is_named_in_the_error() {
        let d = dims();
        let mut p = contract_proto(&d);
        let graph = p.graph.as_mut().unwrap();
        graph.output.retain(|v| v.name != OUTPUT_VALUE);
        let e = PolicyDims::from_model_proto(&p, "policy.onnx").unwrap_err().to_string();
        assert!(e.contains("policy.onnx") && e.contains("\"value\""), "{e}");

        let mut p = contract_proto(&d);
        let bad = TensorSpec { name: OUTPUT_ACTION_LOGITS, axes: vec![Axis::Batch, Axis::Fixed(5)] };
        let graph = p.graph.as_mut().unwrap();
        graph.output[0] = value_info(&bad);
        let e = PolicyDims::from_model_proto(&p, "policy.onnx").unwrap_err().to_string();
        assert!(e.contains("action_logits") && e.contains("[N, 5]") && e.contains("[N, 4]"), "{e}");

        let mut p = contract_proto(&d);
        p.graph.as_mut().unwrap().input.push(value_info(&TensorSpec { name: "rgb", axes: vec![Axis::Batch] }));
        let e = PolicyDims::from_model_proto(&p, "policy.onnx").unwrap_err().to_string();
        assert!(e.contains("\"rgb\""), "{e}");
    }

    fn waypoint_dims() -> WaypointPolicyDims {
        WaypointPolicyDims {
            geometric_map_side: 200,
            acoustic_map_side: 20,
            spectrogram_freq_bins: 65,
            spectrogram_frames: 26,
            hidden_size: 8,
            num_classes: 5,
        }
    }

    /// An AV-WaN file satisfies its own contract and not AV-Nav's (and the reverse), each error
    /// naming the tensor that differs.
    #[test]
    fn waypoint_policies_have_their_own_contract_and_are_told_apart_from_av_nav() {
        let d = waypoint_dims();
        let p = proto(d.inputs().iter().map(value_info).collect(), d.outputs().iter().map(value_info).collect());
        assert_eq!(WaypointPolicyDims::from_model_proto(&p, "wan.onnx"), Ok(d));
        let e = PolicyDims::from_model_proto(&p, "wan.onnx").unwrap_err().to_string();
        assert!(e.contains("wan.onnx") && e.contains("\"gm\""), "{e}");
        let e = WaypointPolicyDims::from_model_proto(&contract_proto(&dims()), "nav.onnx").unwrap_err().to_string();
        assert!(e.contains("nav.onnx") && e.contains("\"depth\""), "{e}");
        let mut p = p;
        let bad = TensorSpec { name: OUTPUT_ACTION_LOGITS, axes: vec![Axis::Batch, Axis::Fixed(4)] };
        let graph = p.graph.as_mut().unwrap();
        graph.output[0] = value_info(&bad);
        let e = WaypointPolicyDims::from_model_proto(&p, "wan.onnx").unwrap_err().to_string();
        assert!(e.contains("action_logits") && e.contains("[N, 81]"), "{e}");
    }
}

//! Runs an exported policy with tract-onnx, natively and in wasm32 (no threads, no files: the
//! model comes in as bytes).

use crate::contract::{
    self, ContractError, DoaDims, PolicyDims, TensorSpec, WaypointPolicyDims, INPUT_NAMES, OUTPUT_NAMES,
    WAYPOINT_INPUT_NAMES,
};
use std::panic::{catch_unwind, AssertUnwindSafe};
use tract_onnx::pb;
use tract_onnx::prelude::*;

#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    #[error("{file}: not an ONNX model: {reason}")]
    Decode { file: String, reason: String },
    #[error(transparent)]
    Contract(#[from] ContractError),
    #[error("{file}: tract cannot build a plan for batch {batch}: {reason}")]
    Plan { file: String, batch: usize, reason: String },
    #[error("{file}: input \"{name}\" has {got} values, which is not a whole batch of {per_item} (shape {shape})")]
    InputSize { file: String, name: &'static str, got: usize, per_item: usize, shape: String },
    #[error("{file}: inputs disagree on the batch size: {first} says {depth}, \"{name}\" says {other}")]
    BatchMismatch { file: String, first: &'static str, name: &'static str, depth: usize, other: usize },
    #[error("{file}: running the policy failed: {reason}")]
    Run { file: String, reason: String },
    #[error(
        "{file}: the model is damaged: its graph's SHA-256 is {computed}, its model card says {stored} (flipped or \
         missing bytes; export it again)"
    )]
    Checksum { file: String, stored: String, computed: String },
    #[error(
        "{file}: weight \"{tensor}\" holds {value} at index {index}: a model with NaN or infinite weights cannot \
         be evaluated (a diverged training run, or a damaged file)"
    )]
    NonFiniteWeight { file: String, tensor: String, index: usize, value: f64 },
    #[error("{file}: input \"{name}\" of batch item {item} is {value}; the inputs must be finite")]
    NonFiniteInput { file: String, name: &'static str, item: usize, value: f32 },
    #[error(
        "{file}: output \"{name}\" of batch item {item} is {value}: the policy's arithmetic overflowed on finite \
         inputs; its actions and metrics would be meaningless, so the step is refused"
    )]
    NonFiniteOutput { file: String, name: &'static str, item: usize, value: f32 },
}

/// What one step returns, flat row-major, for a batch of `batch`.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyOutput {
    pub batch: usize,
    /// `[N, 4]`.
    pub action_logits: Vec<f32>,
    /// `[N, 1]`.
    pub value: Vec<f32>,
    /// `[1, N, S]`: feed back as the next step's state.
    pub gru_state: Vec<f32>,
    /// `[N, 3]`.
    pub location: Vec<f32>,
    /// `[N, C]`.
    pub class_logits: Vec<f32>,
}

impl PolicyOutput {
    /// The logits of env `i` (4 actions for AV-Nav, 81 waypoints for AV-WaN).
    pub fn logits_of(&self, i: usize) -> &[f32] {
        let width = self.action_logits.len().checked_div(self.batch).unwrap_or(contract::NUM_ACTIONS);
        &self.action_logits[i * width..(i + 1) * width]
    }

    /// The greedy action id of env `i` (ties go to the lower id).
    pub fn argmax_action(&self, i: usize) -> u32 {
        let logits = self.logits_of(i);
        let mut best = 0;
        for (a, &l) in logits.iter().enumerate() {
            if l > logits[best] {
                best = a;
            }
        }
        best as u32
    }
}

/// A loaded, contract-checked policy. Plans are built per batch size on first use and kept.
pub struct PolicyRunner {
    dims: PolicyDims,
    core: Core,
}

/// A loaded, contract-checked AV-WaN policy ([`WaypointPolicyDims`]).
pub struct WaypointPolicyRunner {
    dims: WaypointPolicyDims,
    core: Core,
}

/// A loaded, contract-checked direction-of-arrival network ([`DoaDims`]), the Direction
/// Follower's.
pub struct DoaRunner {
    dims: DoaDims,
    core: Core,
}

impl DoaRunner {
    /// [`PolicyRunner::from_bytes`] for a DoA file.
    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<DoaRunner, PolicyError> {
        Self::from_proto(&decode(bytes, file)?, file)
    }

    pub fn from_proto(proto: &pb::ModelProto, file: &str) -> Result<DoaRunner, PolicyError> {
        let dims = DoaDims::from_model_proto(proto, file)?;
        Ok(DoaRunner { dims, core: Core::load(proto, file, &[contract::INPUT_SPECTROGRAM], &[contract::OUTPUT_DOA])? })
    }

    pub fn dims(&self) -> &DoaDims {
        &self.dims
    }

    pub fn file(&self) -> &str {
        &self.core.file
    }

    pub fn metadata(&self, key: &str) -> Option<&str> {
        self.core.metadata(key)
    }

    /// The 4 outputs of each item of `spectrogram` `[N, F, T, 2]`, flat `[N, 4]`.
    pub fn step(&mut self, spectrogram: &[f32]) -> Result<Vec<f32>, PolicyError> {
        let (_, mut flat) = self.core.run(&self.dims.inputs(), &[spectrogram], &self.dims.outputs())?;
        Ok(flat.pop().unwrap_or_default())
    }
}

/// What both runners share: the tract model, where each contract tensor sits, the plans.
struct Core {
    file: String,
    model: InferenceModel,
    /// Position of each contract input among the model's inputs.
    input_slots: Vec<usize>,
    /// Position of each contract output among the model's outputs.
    output_slots: Vec<usize>,
    plans: Vec<(usize, Arc<TypedSimplePlan>)>,
    properties: Vec<(String, String)>,
    graph_sha256: Option<String>,
}

/// Refuses NaN or infinite values in the graph's initializers and in its `Constant` nodes.
fn check_weights_finite(graph: &pb::GraphProto, file: &str) -> Result<(), PolicyError> {
    let constants = graph.node.iter().flat_map(|n| n.attribute.iter().filter_map(move |a| Some((n, a.t.as_ref()?))));
    let tensors = graph.initializer.iter().map(|t| (t.name.clone(), t)).chain(constants.map(|(n, t)| {
        let name = if n.name.is_empty() { format!("{} node constant", n.op_type) } else { n.name.clone() };
        (name, t)
    }));
    for (tensor, t) in tensors {
        if let Some((index, value)) = crate::integrity::first_non_finite_in_tensor(t) {
            return Err(PolicyError::NonFiniteWeight { file: file.to_string(), tensor, index, value });
        }
    }
    Ok(())
}

/// Checks the graph against the digest its embedded model card carries, and returns that
/// digest. A card without one (or no card, or one that is not JSON: its readers report that)
/// passes unchecked, as models exported before the digest existed do.
fn verify_graph_digest(
    proto: &pb::ModelProto,
    graph: &pb::GraphProto,
    file: &str,
) -> Result<Option<String>, PolicyError> {
    let Some(card) = proto.metadata_props.iter().find(|p| p.key == crate::MODEL_CARD_METADATA_KEY) else {
        return Ok(None);
    };
    let stored = serde_json::from_str::<serde_json::Value>(&card.value)
        .ok()
        .and_then(|v| v.get("graph_sha256").and_then(|d| d.as_str()).map(str::to_string));
    let Some(stored) = stored else { return Ok(None) };
    let computed = crate::integrity::graph_sha256(graph);
    if computed != stored {
        return Err(PolicyError::Checksum { file: file.to_string(), stored, computed });
    }
    Ok(Some(computed))
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "tract panicked".into())
}

/// Decodes an ONNX file's bytes, e.g. to read its metadata before choosing a runner; `file`
/// names the model in the error.
pub fn decode_model(bytes: &[u8], file: &str) -> Result<pb::ModelProto, PolicyError> {
    decode(bytes, file)
}

fn decode(bytes: &[u8], file: &str) -> Result<pb::ModelProto, PolicyError> {
    tract_onnx::onnx()
        .proto_model_for_read(&mut &bytes[..])
        .map_err(|e| PolicyError::Decode { file: file.to_string(), reason: format!("{e:#}") })
}

impl Core {
    /// The model of a contract-checked `proto` whose tensors are `input_names` / `output_names`.
    fn load(
        proto: &pb::ModelProto,
        file: &str,
        input_names: &[&str],
        output_names: &[&str],
    ) -> Result<Core, PolicyError> {
        let decode_err = |reason: String| PolicyError::Decode { file: file.to_string(), reason };
        let graph = proto.graph.as_ref().ok_or_else(|| decode_err("no graph".into()))?;
        let graph_sha256 = verify_graph_digest(proto, graph, file)?;
        check_weights_finite(graph, file)?;
        let initializers: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
        let input_order: Vec<&str> =
            graph.input.iter().map(|v| v.name.as_str()).filter(|n| !initializers.contains(n)).collect();
        let output_order: Vec<&str> = graph.output.iter().map(|v| v.name.as_str()).collect();
        let slot = |order: &[&str], name: &str| order.iter().position(|n| *n == name);
        let input_slots = input_names
            .iter()
            .map(|name| slot(&input_order, name).ok_or_else(|| decode_err(format!("no input {name}"))))
            .collect::<Result<Vec<_>, _>>()?;
        let output_slots = output_names
            .iter()
            .map(|name| slot(&output_order, name).ok_or_else(|| decode_err(format!("no output {name}"))))
            .collect::<Result<Vec<_>, _>>()?;
        let model = catch_unwind(AssertUnwindSafe(|| tract_onnx::onnx().model_for_proto_model(proto)))
            .map_err(|p| decode_err(panic_text(p)))?
            .map_err(|e| decode_err(format!("{e:#}")))?;
        let properties = proto.metadata_props.iter().map(|p| (p.key.clone(), p.value.clone())).collect();
        Ok(Core {
            file: file.to_string(),
            model,
            input_slots,
            output_slots,
            plans: Vec::new(),
            properties,
            graph_sha256,
        })
    }

    fn metadata(&self, key: &str) -> Option<&str> {
        self.properties.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    fn plan(&mut self, specs: &[TensorSpec], batch: usize) -> Result<Arc<TypedSimplePlan>, PolicyError> {
        if let Some((_, p)) = self.plans.iter().find(|(b, _)| *b == batch) {
            return Ok(p.clone());
        }
        let plan_err = |reason: String| PolicyError::Plan { file: self.file.clone(), batch, reason };
        let mut model = self.model.clone();
        let build = || -> TractResult<Arc<TypedSimplePlan>> {
            for (spec, &slot) in specs.iter().zip(&self.input_slots) {
                model.set_input_fact(slot, f32::fact(spec.shape(batch)).into())?;
            }
            model.into_optimized()?.into_runnable()
        };
        let plan = catch_unwind(AssertUnwindSafe(build))
            .map_err(|p| plan_err(panic_text(p)))?
            .map_err(|e| plan_err(format!("{e:#}")))?;
        // A viewer uses one or two batch sizes; keep the cache from growing without bound.
        if self.plans.len() >= 8 {
            self.plans.remove(0);
        }
        self.plans.push((batch, plan.clone()));
        Ok(plan)
    }

    /// One step: `data[i]` is the flat row-major value of `specs[i]`; the batch comes from the
    /// first input. Returns the batch and the outputs of `out_specs`, in order.
    fn run(
        &mut self,
        specs: &[TensorSpec],
        data: &[&[f32]],
        out_specs: &[TensorSpec],
    ) -> Result<(usize, Vec<Vec<f32>>), PolicyError> {
        let batch_of = |spec: &TensorSpec, data: &[f32]| -> Result<usize, PolicyError> {
            let per_item = spec.len(1);
            if per_item == 0 || !data.len().is_multiple_of(per_item) || data.is_empty() {
                return Err(PolicyError::InputSize {
                    file: self.file.clone(),
                    name: spec.name,
                    got: data.len(),
                    per_item,
                    shape: spec.describe(),
                });
            }
            Ok(data.len() / per_item)
        };
        let batch = batch_of(&specs[0], data[0])?;
        for (spec, data) in specs[1..].iter().zip(&data[1..]) {
            let b = batch_of(spec, data)?;
            if b != batch {
                return Err(PolicyError::BatchMismatch {
                    file: self.file.clone(),
                    first: specs[0].name,
                    name: spec.name,
                    depth: batch,
                    other: b,
                });
            }
        }
        for (spec, data) in specs.iter().zip(data) {
            if let Some((i, value)) = crate::integrity::first_non_finite(data) {
                let (file, name, item) = (self.file.clone(), spec.name, i / spec.len(1).max(1));
                return Err(PolicyError::NonFiniteInput { file, name, item, value });
            }
        }
        let plan = self.plan(specs, batch)?;
        let run_err = |reason: String| PolicyError::Run { file: self.file.clone(), reason };
        let mut inputs: Vec<Option<TValue>> = vec![None; specs.len()];
        for ((spec, data), &slot) in specs.iter().zip(data).zip(&self.input_slots) {
            let t = Tensor::from_shape(&spec.shape(batch), data).map_err(|e| run_err(format!("{e:#}")))?;
            inputs[slot] = Some(t.into());
        }
        let inputs: TVec<TValue> = inputs.into_iter().flatten().collect();
        let outputs = catch_unwind(AssertUnwindSafe(|| plan.run(inputs)))
            .map_err(|p| run_err(panic_text(p)))?
            .map_err(|e| run_err(format!("{e:#}")))?;
        let mut flat: Vec<Vec<f32>> = Vec::with_capacity(out_specs.len());
        for (spec, &slot) in out_specs.iter().zip(&self.output_slots) {
            let t = outputs.get(slot).ok_or_else(|| run_err(format!("output \"{}\" is missing", spec.name)))?;
            let view =
                t.to_plain_array_view::<f32>().map_err(|e| run_err(format!("output \"{}\": {e:#}", spec.name)))?;
            if view.shape() != spec.shape(batch).as_slice() {
                return Err(run_err(format!(
                    "output \"{}\" has shape {:?}, the contract wants {:?}",
                    spec.name,
                    view.shape(),
                    spec.shape(batch)
                )));
            }
            let values: Vec<f32> = view.iter().copied().collect();
            if let Some((i, value)) = crate::integrity::first_non_finite(&values) {
                let (file, name, item) = (self.file.clone(), spec.name, i / spec.len(1).max(1));
                return Err(PolicyError::NonFiniteOutput { file, name, item, value });
            }
            flat.push(values);
        }
        Ok((batch, flat))
    }
}

fn policy_output(batch: usize, flat: Vec<Vec<f32>>) -> PolicyOutput {
    let mut it = flat.into_iter();
    let mut next = || it.next().unwrap_or_default();
    PolicyOutput {
        batch,
        action_logits: next(),
        value: next(),
        gru_state: next(),
        location: next(),
        class_logits: next(),
    }
}

impl PolicyRunner {
    /// Decodes, validates against the contract and prepares `bytes`; `file` names the model in
    /// every error.
    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<PolicyRunner, PolicyError> {
        Self::from_proto(&decode(bytes, file)?, file)
    }

    /// Like [`PolicyRunner::from_bytes`] for an already decoded model.
    pub fn from_proto(proto: &pb::ModelProto, file: &str) -> Result<PolicyRunner, PolicyError> {
        let dims = PolicyDims::from_model_proto(proto, file)?;
        Ok(PolicyRunner { dims, core: Core::load(proto, file, &INPUT_NAMES, &OUTPUT_NAMES)? })
    }

    /// The graph's SHA-256 (hex), checked against the embedded model card's on load; `None` for a
    /// model whose card carries none (exported before the digest existed, or without a card).
    pub fn graph_sha256(&self) -> Option<&str> {
        self.core.graph_sha256.as_deref()
    }

    pub fn dims(&self) -> &PolicyDims {
        &self.dims
    }

    pub fn file(&self) -> &str {
        &self.core.file
    }

    /// The model's `metadata_props` (the exporter stores the model card under `sasavan.model_card`).
    pub fn metadata(&self, key: &str) -> Option<&str> {
        self.core.metadata(key)
    }

    /// The zero state `[1, N, S]` an episode starts from.
    pub fn initial_state(&self, batch: usize) -> Vec<f32> {
        vec![0.0; batch * self.dims.hidden_size]
    }

    /// One step for a batch: `depth` `[N, H, W, 1]`, `spectrogram` `[N, F, T, 2]`, `state`
    /// `[1, N, S]`, all flat row-major. `N` is taken from `depth`.
    pub fn step(&mut self, depth: &[f32], spectrogram: &[f32], state: &[f32]) -> Result<PolicyOutput, PolicyError> {
        let (batch, flat) = self.core.run(&self.dims.inputs(), &[depth, spectrogram, state], &self.dims.outputs())?;
        Ok(policy_output(batch, flat))
    }
}

impl WaypointPolicyRunner {
    /// [`PolicyRunner::from_bytes`] for an AV-WaN policy file.
    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<WaypointPolicyRunner, PolicyError> {
        Self::from_proto(&decode(bytes, file)?, file)
    }

    pub fn from_proto(proto: &pb::ModelProto, file: &str) -> Result<WaypointPolicyRunner, PolicyError> {
        let dims = WaypointPolicyDims::from_model_proto(proto, file)?;
        Ok(WaypointPolicyRunner { dims, core: Core::load(proto, file, &WAYPOINT_INPUT_NAMES, &OUTPUT_NAMES)? })
    }

    pub fn graph_sha256(&self) -> Option<&str> {
        self.core.graph_sha256.as_deref()
    }

    pub fn dims(&self) -> &WaypointPolicyDims {
        &self.dims
    }

    pub fn file(&self) -> &str {
        &self.core.file
    }

    pub fn metadata(&self, key: &str) -> Option<&str> {
        self.core.metadata(key)
    }

    pub fn initial_state(&self, batch: usize) -> Vec<f32> {
        vec![0.0; batch * self.dims.hidden_size]
    }

    /// One decision for a batch: `spectrogram` `[N, F, T, 2]`, `gm` `[N, G, G, 2]`, `am`
    /// `[N, A, A, 1]`, `action_map` `[N, 9, 9, 1]`, `state` `[1, N, S]`, flat row-major; `N` from
    /// the spectrogram. `action_logits` is `[N, 81]` (masked).
    pub fn step(
        &mut self,
        spectrogram: &[f32],
        gm: &[f32],
        am: &[f32],
        action_map: &[f32],
        state: &[f32],
    ) -> Result<PolicyOutput, PolicyError> {
        let (batch, flat) =
            self.core.run(&self.dims.inputs(), &[spectrogram, gm, am, action_map, state], &self.dims.outputs())?;
        Ok(policy_output(batch, flat))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn garbage_bytes_are_an_error_naming_the_file_not_a_panic() {
        for bytes in [&b""[..], b"not an onnx file at all", &[0xff; 64]] {
            let e = PolicyRunner::from_bytes(bytes, "broken.onnx").err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains("broken.onnx"), "{e}");
        }
    }
}

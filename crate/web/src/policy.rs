//! [`WebPolicy`]: an exported ONNX policy, AV-Nav's (checked against the contract by
//! [`sasavan_policy::PolicyRunner`]) or AV-WaN's ([`sasavan_policy::WaypointPolicyRunner`]),
//! with its model card and the env configuration its observations must follow.

use crate::js_error;
use sasavan_policy::contract::{DOA_CARD_METADATA_KEY, INPUT_GEOMETRIC_MAP, OUTPUT_DOA};
use sasavan_policy::{decode_model, DoaRunner, ModelCard, PolicyRunner, WaypointPolicyRunner, MODEL_CARD_METADATA_KEY};
use sasavan_sim::audio::hearing::Hearing;
use sasavan_sim::env::EnvConfig;
use sasavan_sim::waypoint::direction_follower::DirectionFollowerConfig;
use serde_json::json;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

/// The network of a policy file: one primitive action per step (AV-Nav and its SA² variants) or
/// one waypoint per decision (AV-WaN), told apart by the file's inputs (AV-WaN's take maps).
#[derive(Clone)]
pub(crate) enum Network {
    Primitive(Rc<RefCell<PolicyRunner>>),
    Waypoint(Rc<RefCell<WaypointPolicyRunner>>),
    /// The Direction Follower: its DoA network and the rule its card carries.
    DirectionFollower(Rc<RefCell<DoaRunner>>, DfRule),
}

/// What the page needs of a Direction Follower card (`sasavan-train df train` writes it; `df
/// export` embeds it in the DoA file): the family it was trained for, K and the lattice, the stop
/// threshold chosen on validation.
#[derive(Clone, Debug, serde::Deserialize)]
pub(crate) struct DfRule {
    pub family: String,
    pub follower: DirectionFollowerConfig,
    pub stop_threshold: f32,
    /// The sound categories its DoA network trained on (`df export` adds them); empty: unknown.
    #[serde(default)]
    pub train_sounds: Vec<String>,
}

impl Network {
    fn from_bytes(bytes: &[u8], file: &str) -> Result<Network, String> {
        let proto = decode_model(bytes, file).map_err(|e| e.to_string())?;
        let graph = proto.graph.as_ref();
        let takes_maps = graph.is_some_and(|g| g.input.iter().any(|i| i.name == INPUT_GEOMETRIC_MAP));
        let gives_doa = graph.is_some_and(|g| g.output.iter().any(|o| o.name == OUTPUT_DOA));
        Ok(if gives_doa {
            let runner = DoaRunner::from_proto(&proto, file).map_err(|e| e.to_string())?;
            let card = runner
                .metadata(DOA_CARD_METADATA_KEY)
                .ok_or_else(|| format!("{file}: a DoA network without its Direction Follower card ({DOA_CARD_METADATA_KEY}); export it with `sasavan-train df export`"))?;
            let rule: DfRule = serde_json::from_str(card).map_err(|e| {
                format!("{file}: metadata {DOA_CARD_METADATA_KEY} is not a Direction Follower card: {e}")
            })?;
            if !(rule.stop_threshold.is_finite()
                && rule.follower.lattice_m > 0.0
                && rule.follower.intermediate_goal_m > 0.0)
            {
                return Err(format!("{file}: the Direction Follower card's stop_threshold, follower.lattice_m or follower.intermediate_goal_m is not a positive finite number"));
            }
            Network::DirectionFollower(Rc::new(RefCell::new(runner)), rule)
        } else if takes_maps {
            Network::Waypoint(Rc::new(RefCell::new(
                WaypointPolicyRunner::from_proto(&proto, file).map_err(|e| e.to_string())?,
            )))
        } else {
            Network::Primitive(Rc::new(RefCell::new(
                PolicyRunner::from_proto(&proto, file).map_err(|e| e.to_string())?,
            )))
        })
    }

    fn metadata(&self, key: &str) -> Option<String> {
        match self {
            Network::Primitive(r) => r.borrow().metadata(key).map(str::to_string),
            Network::Waypoint(r) => r.borrow().metadata(key).map(str::to_string),
            Network::DirectionFollower(r, _) => r.borrow().metadata(key).map(str::to_string),
        }
    }

    /// The contract's sizes as JSON (AV-Nav's `PolicyDims`, AV-WaN's `WaypointPolicyDims` or the
    /// DF's `DoaDims`).
    fn dims_json(&self) -> serde_json::Value {
        match self {
            Network::Primitive(r) => json!(r.borrow().dims()),
            Network::Waypoint(r) => json!(r.borrow().dims()),
            Network::DirectionFollower(r, _) => json!(r.borrow().dims()),
        }
    }

    /// The spectrogram size the network takes, and the depth size (AV-Nav only: AV-WaN's depth
    /// feeds its maps, any size).
    fn input_sizes(&self) -> ((usize, usize), Option<(usize, usize)>) {
        match self {
            Network::Primitive(r) => {
                let d = *r.borrow().dims();
                ((d.spectrogram_freq_bins, d.spectrogram_frames), Some((d.depth_height, d.depth_width)))
            }
            Network::Waypoint(r) => {
                let d = *r.borrow().dims();
                ((d.spectrogram_freq_bins, d.spectrogram_frames), None)
            }
            Network::DirectionFollower(r, _) => {
                let d = *r.borrow().dims();
                ((d.spectrogram_freq_bins, d.spectrogram_frames), None)
            }
        }
    }
}

#[wasm_bindgen]
pub struct WebPolicy {
    pub(crate) network: Network,
    pub(crate) card: Option<ModelCard>,
    /// Depth and audio as the model was trained on; the task itself (reward, success distance,
    /// step limit) stays the standard one so that every method is scored on the same task.
    pub(crate) env_config: EnvConfig,
    pub(crate) file: String,
    pub(crate) load_ms: f64,
}

/// The env config for a policy: the observation settings from its model card's `config.env`
/// (when present), the task settings from [`EnvConfig::default`]; then checked against the
/// tensor sizes fixed in the file.
pub(crate) fn env_config_for(network: &Network, card: Option<&ModelCard>, file: &str) -> Result<EnvConfig, String> {
    let mut config = EnvConfig::default();
    if let Some(env) = card.and_then(ModelCard::env_config) {
        let trained: EnvConfig = serde_json::from_value(env.clone())
            .map_err(|e| format!("{file}: model card config.env is not an env config: {e}"))?;
        config.depth = trained.depth;
        config.audio = trained.audio;
    }
    let ((freq_bins, frames), depth) = network.input_sizes();
    if let Some((depth_height, depth_width)) = depth {
        if card.is_none_or(|c| c.env_config().is_none()) {
            config.depth.height = depth_height as u32;
            config.depth.width = depth_width as u32;
        }
        if (config.depth.height as usize, config.depth.width as usize) != (depth_height, depth_width) {
            return Err(format!(
                "{file}: the model takes depth {depth_height}×{depth_width} but its model card's env renders {}×{}",
                config.depth.height, config.depth.width
            ));
        }
    }
    let shape = Hearing::shape(config.audio.acoustics.sample_rate_hz);
    if (shape.freq_bins, shape.frames) != (freq_bins, frames) {
        return Err(format!(
            "{file}: the model takes spectrograms of {freq_bins}×{frames} but the env at {} Hz makes {}×{}",
            config.audio.acoustics.sample_rate_hz, shape.freq_bins, shape.frames
        ));
    }
    Ok(config)
}

#[wasm_bindgen]
impl WebPolicy {
    /// Loads an ONNX policy; errors (not ONNX, wrong tensors, bad model card) name `file`.
    #[wasm_bindgen(constructor)]
    pub fn new(bytes: &[u8], file: &str) -> Result<WebPolicy, JsError> {
        let t = crate::timing::now_ms();
        let network = Network::from_bytes(bytes, file).map_err(|e| JsError::new(&e))?;
        let card = match network.metadata(MODEL_CARD_METADATA_KEY) {
            Some(text) => Some(ModelCard::from_json(&text, file).map_err(js_error)?),
            None => None,
        };
        let env_config = env_config_for(&network, card.as_ref(), file).map_err(|e| JsError::new(&e))?;
        Ok(WebPolicy { network, card, env_config, file: file.to_string(), load_ms: crate::timing::now_ms() - t })
    }

    /// Replaces the model card embedded in the file with one loaded from `card.json`.
    pub fn set_card_json(&mut self, text: &str, file: &str) -> Result<(), JsError> {
        let card = ModelCard::from_json(text, file).map_err(js_error)?;
        let env_config = env_config_for(&self.network, Some(&card), file).map_err(|e| JsError::new(&e))?;
        self.card = Some(card);
        self.env_config = env_config;
        Ok(())
    }

    /// `{file, model, backbone, dims, card, load_ms, train_sounds, sample_rate_hz, depth,
    /// hfov_deg}` as JSON (`card`, `model`, `train_sounds` and `sample_rate_hz` as
    /// [`crate::models::card_info`] gives them; `null` without a card). `backbone` is `av_nav`
    /// (one primitive action a step), `av_wan` (one waypoint a decision) or
    /// `direction_follower` (a waypoint K metres along its DoA network's direction).
    pub fn info_json(&self) -> String {
        json!({
            "file": self.file,
            "model": self.card.as_ref().map(|c| c.model.clone()),
            "backbone": self.backbone(),
            "dims": self.network.dims_json(),
            "card": self.card,
            "load_ms": self.load_ms,
            "train_sounds": self.train_sounds(),
            "sample_rate_hz": self.card.as_ref().and_then(ModelCard::sample_rate_hz),
            "depth": [self.env_config.depth.height, self.env_config.depth.width],
            "hfov_deg": self.env_config.depth.hfov_deg,
        })
        .to_string()
    }

    /// `av_nav`, `av_wan` or `direction_follower` (see [`WebPolicy::info_json`]).
    pub fn backbone(&self) -> String {
        match self.network {
            Network::Primitive(_) => "av_nav".into(),
            Network::Waypoint(_) => "av_wan".into(),
            Network::DirectionFollower(..) => "direction_follower".into(),
        }
    }

    /// Whether this policy was trained on sound `name`: `true` when its model card lists it
    /// among the training sounds, `false` when the card lists others, `undefined` when there is
    /// no card or it lists none (an old or tiny card says nothing, which is not "unheard").
    pub fn hears(&self, name: &str) -> Option<bool> {
        crate::models::heard_in_training(self.train_sounds()?, name)
    }

    /// The training sounds of its model card, or of a Direction Follower's card.
    fn train_sounds(&self) -> Option<&[String]> {
        match (&self.network, &self.card) {
            (Network::DirectionFollower(_, rule), _) => Some(&rule.train_sounds),
            (_, Some(card)) => Some(card.train_sounds()),
            (_, None) => None,
        }
    }

    /// One raw step on caller-given inputs (the contract's flat tensors): `[logits…(4),
    /// value, location…(3), state…(S)]`. Used by the tests that compare wasm with native.
    pub fn raw_step(&self, depth: &[f32], spectrogram: &[f32], state: &[f32]) -> Result<Vec<f32>, JsError> {
        let Network::Primitive(runner) = &self.network else {
            return Err(JsError::new(&format!("{}: raw_step takes AV-Nav policies; this one is AV-WaN's", self.file)));
        };
        let out = runner.borrow_mut().step(depth, spectrogram, state).map_err(js_error)?;
        let mut v = out.action_logits;
        v.extend(out.value);
        v.extend(out.location);
        v.extend(out.gru_state);
        Ok(v)
    }
}

//! [`WebPolicy`]: an exported ONNX policy (checked against the contract by
//! [`sasavan_policy::PolicyRunner`]) with its model card and the env configuration its
//! observations must follow.

use crate::js_error;
use sasavan_policy::{ModelCard, PolicyRunner, MODEL_CARD_METADATA_KEY};
use sasavan_sim::audio::hearing::Hearing;
use sasavan_sim::env::EnvConfig;
use serde_json::json;
use std::cell::RefCell;
use std::rc::Rc;
use wasm_bindgen::prelude::*;

#[wasm_bindgen]
pub struct WebPolicy {
    pub(crate) runner: Rc<RefCell<PolicyRunner>>,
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
pub fn env_config_for(runner: &PolicyRunner, card: Option<&ModelCard>, file: &str) -> Result<EnvConfig, String> {
    let mut config = EnvConfig::default();
    if let Some(env) = card.and_then(ModelCard::env_config) {
        let trained: EnvConfig = serde_json::from_value(env.clone())
            .map_err(|e| format!("{file}: model card config.env is not an env config: {e}"))?;
        config.depth = trained.depth;
        config.audio = trained.audio;
    }
    let dims = runner.dims();
    if card.is_none_or(|c| c.env_config().is_none()) {
        config.depth.height = dims.depth_height as u32;
        config.depth.width = dims.depth_width as u32;
    }
    if (config.depth.height as usize, config.depth.width as usize) != (dims.depth_height, dims.depth_width) {
        return Err(format!(
            "{file}: the model takes depth {}×{} but its model card's env renders {}×{}",
            dims.depth_height, dims.depth_width, config.depth.height, config.depth.width
        ));
    }
    let shape = Hearing::shape(config.audio.acoustics.sample_rate_hz);
    if (shape.freq_bins, shape.frames) != (dims.spectrogram_freq_bins, dims.spectrogram_frames) {
        return Err(format!(
            "{file}: the model takes spectrograms of {}×{} but the env at {} Hz makes {}×{}",
            dims.spectrogram_freq_bins,
            dims.spectrogram_frames,
            config.audio.acoustics.sample_rate_hz,
            shape.freq_bins,
            shape.frames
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
        let runner = PolicyRunner::from_bytes(bytes, file).map_err(js_error)?;
        let card = match runner.metadata(MODEL_CARD_METADATA_KEY) {
            Some(text) => Some(ModelCard::from_json(text, file).map_err(js_error)?),
            None => None,
        };
        let env_config = env_config_for(&runner, card.as_ref(), file).map_err(|e| JsError::new(&e))?;
        Ok(WebPolicy {
            runner: Rc::new(RefCell::new(runner)),
            card,
            env_config,
            file: file.to_string(),
            load_ms: crate::timing::now_ms() - t,
        })
    }

    /// Replaces the model card embedded in the file with one loaded from `card.json`.
    pub fn set_card_json(&mut self, text: &str, file: &str) -> Result<(), JsError> {
        let card = ModelCard::from_json(text, file).map_err(js_error)?;
        let env_config = env_config_for(&self.runner.borrow(), Some(&card), file).map_err(|e| JsError::new(&e))?;
        self.card = Some(card);
        self.env_config = env_config;
        Ok(())
    }

    /// `{file, model, dims, card, load_ms, train_sounds, sample_rate_hz, depth, hfov_deg}` as JSON
    /// (`card`, `model`, `train_sounds` and `sample_rate_hz` as [`crate::models::card_info`]
    /// gives them; `null` without a card).
    pub fn info_json(&self) -> String {
        let runner = self.runner.borrow();
        json!({
            "file": self.file,
            "model": self.card.as_ref().map(|c| c.model.clone()),
            "dims": runner.dims(),
            "card": self.card,
            "load_ms": self.load_ms,
            "train_sounds": self.card.as_ref().map(|c| c.train_sounds()),
            "sample_rate_hz": self.card.as_ref().and_then(ModelCard::sample_rate_hz),
            "depth": [self.env_config.depth.height, self.env_config.depth.width],
            "hfov_deg": self.env_config.depth.hfov_deg,
        })
        .to_string()
    }

    /// Whether this policy was trained on sound `name`: `true` when its model card lists it
    /// among the training sounds, `false` when the card lists others, `undefined` when there is
    /// no card or it lists none (an old or tiny card says nothing, which is not "unheard").
    pub fn hears(&self, name: &str) -> Option<bool> {
        crate::models::heard_in_training(self.card.as_ref()?.train_sounds(), name)
    }

    /// One raw step on caller-given inputs (the contract's flat tensors): `[logits…(4),
    /// value, location…(3), state…(S)]`. Used by the tests that compare wasm with native.
    pub fn raw_step(&self, depth: &[f32], spectrogram: &[f32], state: &[f32]) -> Result<Vec<f32>, JsError> {
        let out = self.runner.borrow_mut().step(depth, spectrogram, state).map_err(js_error)?;
        let mut v = out.action_logits;
        v.extend(out.value);
        v.extend(out.location);
        v.extend(out.gru_state);
        Ok(v)
    }
}

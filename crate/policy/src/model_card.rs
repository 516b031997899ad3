//! The model card that travels with a trained policy (next to the `.onnx` as JSON and inside it
//! as the `sasavan.model_card` metadata entry): what was trained, how, on what, and how well.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Key of the model card in an exported ONNX file's `metadata_props`.
pub const MODEL_CARD_METADATA_KEY: &str = "sasavan.model_card";

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelCard {
    /// Architecture name, e.g. `av_nav` or `sa2_av_nav`.
    pub model: String,
    /// The full training configuration (the TOML file's content as JSON).
    pub config: serde_json::Value,
    pub seed: u64,
    pub env_steps: u64,
    pub updates: u64,
    pub wall_clock_s: f64,
    /// `git rev-parse HEAD` of the tree that trained it, when known.
    pub git_commit: Option<String>,
    pub sound_split: SoundSplit,
    /// Parameter count of the whole network (heads included).
    pub parameters: u64,
    /// Named metric groups, e.g. `"val_unheard" -> {"spl": 0.41, ...}`.
    pub metrics: BTreeMap<String, BTreeMap<String, f64>>,
    /// Free text a reader should see first, e.g. "preliminary: short CPU run". Absent in cards
    /// written before it existed.
    #[serde(default)]
    pub notes: String,
    /// SHA-256 (hex) of the exported graph ([`crate::integrity::graph_sha256`]): every node and
    /// weight, not the metadata that holds this card. The runner checks it when it loads the file
    /// ([`crate::PolicyRunner::from_bytes`]), so flipped bytes are an error; the card next to the
    /// `.onnx` carries it too, to tell which model it describes. Absent in cards written before it
    /// existed (those models load unchecked).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graph_sha256: Option<String>,
}

/// Which sounds the policy heard in training and which were held out.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SoundSplit {
    /// Sound categories of the training episodes (the classifier's classes, in id order).
    pub train: Vec<String>,
    /// Categories of the validation episodes used for checkpoint selection.
    pub val: Vec<String>,
    /// Where the episodes came from (files or a generated-data description).
    pub episode_sources: Vec<String>,
}

impl ModelCard {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses a card; `file` names the source in the error.
    pub fn from_json(text: &str, file: &str) -> Result<ModelCard, ModelCardError> {
        serde_json::from_str(text).map_err(|e| ModelCardError { file: file.to_string(), reason: e.to_string() })
    }

    // What readers take from `config` without knowing the trainer's config type (the trainer
    // owns it; the viewer and the index must not depend on the trainer). Each is `None` when the
    // card's config does not say.

    /// The env configuration the policy was trained with (`config.env`, as JSON): its depth and
    /// audio settings are the observations the policy expects.
    pub fn env_config(&self) -> Option<&serde_json::Value> {
        self.config.get("env")
    }

    /// The sample rate the trained env rendered audio at (`config.env.audio.acoustics.sample_rate_hz`).
    pub fn sample_rate_hz(&self) -> Option<u32> {
        let rate = self.config.pointer("/env/audio/acoustics/sample_rate_hz")?.as_u64()?;
        u32::try_from(rate).ok()
    }

    /// The scene family of the training episodes (`config.data.family`).
    pub fn family(&self) -> Option<&str> {
        self.config.pointer("/data/family")?.as_str()
    }

    /// The split that chose the checkpoint (`config.data.val_split`), whose metrics the card
    /// holds under that name.
    pub fn val_split(&self) -> Option<&str> {
        self.config.pointer("/data/val_split")?.as_str()
    }

    /// The sound categories the policy heard in training (its classifier's classes, in id order);
    /// empty when the card does not list them (old or tiny cards), which says nothing either way.
    pub fn train_sounds(&self) -> &[String] {
        &self.sound_split.train
    }
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: not a sasavan model card: {reason}")]
pub struct ModelCardError {
    pub file: String,
    pub reason: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_json() {
        let mut card = ModelCard { model: "sa2_av_nav".into(), seed: 7, env_steps: 1200, ..Default::default() };
        card.metrics.entry("val_unheard".into()).or_default().insert("spl".into(), 0.25);
        let back = ModelCard::from_json(&card.to_json(), "card.json").unwrap();
        assert_eq!(back, card);
        assert!(ModelCard::from_json("{", "card.json").unwrap_err().to_string().contains("card.json"));
    }

    #[test]
    fn the_accessors_read_the_trainers_config_and_say_none_when_it_does_not() {
        let mut card = ModelCard::default();
        assert_eq!(
            (card.sample_rate_hz(), card.family(), card.val_split(), card.env_config()),
            (None, None, None, None)
        );
        card.config = serde_json::json!({
            "env": {"audio": {"acoustics": {"sample_rate_hz": 16000}}},
            "data": {"family": "house", "val_split": "val_unheard"},
        });
        card.sound_split.train = vec!["bell".into()];
        assert_eq!(
            (card.sample_rate_hz(), card.family(), card.val_split()),
            (Some(16000), Some("house"), Some("val_unheard"))
        );
        assert!(card.env_config().is_some_and(|e| e.get("audio").is_some()));
        assert_eq!(card.train_sounds(), ["bell".to_string()]);
    }
}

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
}

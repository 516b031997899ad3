//! `models/index.json`: the list of published policies that the trainer writes (`sasavan-train
//! export --index`), the results collector reads and the browser viewer reads through
//! `sasavan-web`. It lives here, beside the model card, so that writer and readers share one
//! schema instead of each parsing the file its own way.
//!
//! Format 1 (paths relative to the index's folder):
//!
//! ```json
//! { "format": 1,
//!   "models": [ { "id": "apartment/av_nav", "name": "AV-Nav (apartment)", "family": "apartment",
//!                 "method": "av_nav", "onnx": "apartment/av_nav.onnx",
//!                 "card": "apartment/av_nav.model_card.json", "bytes": 1234567,
//!                 "env_steps": 480000, "notes": "preliminary: short CPU run",
//!                 "val_unheard": { "success": 0.2, "spl": 0.1 } } ] }
//! ```
//!
//! Hand-written indexes (the viewer's test fixtures) need only `id` and `onnx` per entry (the
//! others default to empty or 0) and may be a bare list of entries.
//!
//! ```
//! use sasavan_policy::ModelIndex;
//! let text = r#"{"models": [{"id": "a", "name": "A", "method": "av_nav", "family": "house",
//!                            "onnx": "a.onnx", "card": "a.model_card.json"}]}"#;
//! let index = ModelIndex::from_json(text, "index.json").unwrap();
//! assert_eq!(index.models[0].onnx, "a.onnx");
//! assert!(ModelIndex::from_json(r#"{"models": [{"id": "a"}]}"#, "index.json")
//!     .unwrap_err().to_string().starts_with("index.json: models[0]"));
//! ```

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The index format this crate writes.
pub const MODEL_INDEX_FORMAT: u32 = 1;

/// One entry of `models/index.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IndexEntry {
    /// Unique, e.g. `apartment/av_nav`.
    pub id: String,
    /// What the viewer shows, e.g. `AV-Nav (apartment)`.
    #[serde(default)]
    pub name: String,
    /// The scene family the policy was trained on (`apartment`, `house`); empty when unknown.
    #[serde(default)]
    pub family: String,
    /// The model card's `model`, e.g. `av_nav`.
    #[serde(default)]
    pub method: String,
    /// The ONNX file, relative to the index. Early hand-written indexes called it `file` or `path`.
    #[serde(alias = "file", alias = "path")]
    pub onnx: String,
    /// The model card, relative to the index; empty when there is none.
    #[serde(default)]
    pub card: String,
    #[serde(default)]
    pub bytes: u64,
    #[serde(default)]
    pub env_steps: u64,
    #[serde(default)]
    pub notes: String,
    /// Validation metrics on unheard sounds at the selected checkpoint (empty if none).
    #[serde(default)]
    pub val_unheard: BTreeMap<String, f64>,
    /// The viewer fetches it only when someone checks it, not with its family's models at start
    /// (a baseline or a large file, so the first load stays light).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub on_demand: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelIndex {
    #[serde(default = "default_format")]
    pub format: u32,
    pub models: Vec<IndexEntry>,
}

fn default_format() -> u32 {
    MODEL_INDEX_FORMAT
}

impl Default for ModelIndex {
    fn default() -> Self {
        ModelIndex { format: MODEL_INDEX_FORMAT, models: Vec::new() }
    }
}

/// An index that could not be read; `field` is the JSON path of the first bad value (e.g.
/// `models[2].onnx`), empty when the text is not JSON at all.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {}{reason}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
pub struct ModelIndexError {
    pub file: String,
    pub field: String,
    pub reason: String,
}

/// An index read entry by entry ([`ModelIndex::read_entries`]): the entries that parsed, and one
/// error for each that did not.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexReading {
    pub index: ModelIndex,
    pub skipped: Vec<ModelIndexError>,
}

/// The top level of an index before its entries are checked: an object with `models`, or a bare list.
#[derive(Deserialize)]
#[serde(untagged)]
enum RawIndex {
    Object {
        #[serde(default = "default_format")]
        format: u32,
        #[serde(default)]
        models: Vec<serde_json::Value>,
    },
    List(Vec<serde_json::Value>),
}

impl ModelIndex {
    /// Parses an index; any bad entry is an error naming `file` and the field.
    pub fn from_json(text: &str, file: &str) -> Result<ModelIndex, ModelIndexError> {
        let reading = Self::read_entries(text, file)?;
        match reading.skipped.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(reading.index),
        }
    }

    /// Parses an index entry by entry, so that one bad entry costs only itself (the viewer lists
    /// the others and shows the error). Only a file that is not an index at all is an error.
    pub fn read_entries(text: &str, file: &str) -> Result<IndexReading, ModelIndexError> {
        let raw: RawIndex = serde_json::from_str(text).map_err(|e| ModelIndexError {
            file: file.to_string(),
            field: String::new(),
            reason: format!("not a models index (an object with \"models\"): {e}"),
        })?;
        let (format, raw_models) = match raw {
            RawIndex::Object { format, models } => (format, models),
            RawIndex::List(models) => (MODEL_INDEX_FORMAT, models),
        };
        if format != MODEL_INDEX_FORMAT {
            return Err(ModelIndexError {
                file: file.to_string(),
                field: "format".into(),
                reason: format!("{format}, but this build reads format {MODEL_INDEX_FORMAT}"),
            });
        }
        let mut reading = IndexReading { index: ModelIndex { format, models: Vec::new() }, skipped: Vec::new() };
        for (i, value) in raw_models.into_iter().enumerate() {
            match serde_path_to_error::deserialize::<_, IndexEntry>(value) {
                Ok(entry) => reading.index.models.push(entry),
                Err(e) => {
                    let path = e.path().to_string();
                    let field = if path == "." { format!("models[{i}]") } else { format!("models[{i}].{path}") };
                    reading.skipped.push(ModelIndexError {
                        file: file.to_string(),
                        field,
                        reason: e.into_inner().to_string(),
                    });
                }
            }
        }
        Ok(reading)
    }

    /// The index as the trainer writes it: pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// Adds `entry`, or replaces the entry with its id; entries stay sorted by id.
    pub fn upsert(&mut self, entry: IndexEntry) {
        match self.models.iter_mut().find(|m| m.id == entry.id) {
            Some(m) => *m = entry,
            None => self.models.push(entry),
        }
        self.models.sort_by(|a, b| a.id.cmp(&b.id));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(id: &str) -> IndexEntry {
        IndexEntry {
            id: id.into(),
            name: id.to_uppercase(),
            family: "apartment".into(),
            method: "av_nav".into(),
            onnx: format!("{id}.onnx"),
            card: format!("{id}.model_card.json"),
            bytes: 3,
            env_steps: 4,
            notes: String::new(),
            val_unheard: BTreeMap::from([("spl".to_string(), 0.5)]),
            on_demand: false,
        }
    }

    #[test]
    fn an_index_round_trips_and_upsert_replaces_by_id_keeping_ids_sorted() {
        let mut index = ModelIndex::default();
        index.upsert(entry("b"));
        index.upsert(entry("a"));
        let mut again = entry("b");
        again.env_steps = 9;
        index.upsert(again);
        assert_eq!(index.models.iter().map(|m| (m.id.as_str(), m.env_steps)).collect::<Vec<_>>(), [("a", 4), ("b", 9)]);
        let text = index.to_json();
        assert!(text.ends_with("}\n"), "{text}");
        assert_eq!(ModelIndex::from_json(&text, "index.json").unwrap(), index);
    }

    #[test]
    fn hand_written_indexes_read_with_defaults_and_a_bare_list_reads_as_format_1() {
        let fixture = r#"{"about": "x", "models": [{"id": "f", "name": "F", "method": "av_nav",
            "family": "apartment", "onnx": "f.onnx", "card": "f.model_card.json"}]}"#;
        let index = ModelIndex::from_json(fixture, "fixtures/index.json").unwrap();
        assert_eq!((index.format, index.models[0].bytes, index.models[0].notes.as_str()), (1, 0, ""));
        let list = r#"[{"id": "g", "name": "G", "method": "av_nav", "file": "g.onnx", "card": "g.json"}]"#;
        let index = ModelIndex::from_json(list, "list.json").unwrap();
        assert_eq!((index.models[0].onnx.as_str(), index.models[0].family.as_str()), ("g.onnx", ""));
    }

    #[test]
    fn bad_entries_are_errors_naming_the_file_and_field_and_cost_only_themselves() {
        let text = r#"{"models": [
            {"id": "ok", "name": "OK", "method": "av_nav", "onnx": "ok.onnx", "card": "ok.json"},
            {"id": "no-onnx", "name": "N", "method": "av_nav", "card": "n.json"},
            {"id": "bad-bytes", "name": "B", "method": "av_nav", "onnx": "b.onnx", "card": "b.json", "bytes": "many"}]}"#;
        let reading = ModelIndex::read_entries(text, "m/index.json").unwrap();
        assert_eq!(reading.index.models.iter().map(|m| m.id.as_str()).collect::<Vec<_>>(), ["ok"]);
        let errors: Vec<String> = reading.skipped.iter().map(|e| e.to_string()).collect();
        assert!(errors[0].starts_with("m/index.json: models[1]") && errors[0].contains("onnx"), "{errors:?}");
        assert!(errors[1].starts_with("m/index.json: models[2].bytes: "), "{errors:?}");
        let strict = ModelIndex::from_json(text, "m/index.json").unwrap_err();
        assert_eq!(strict, reading.skipped[0]);
        let not_json = ModelIndex::from_json("{", "m/index.json").unwrap_err().to_string();
        assert!(not_json.starts_with("m/index.json: not a models index"), "{not_json}");
        let future = ModelIndex::from_json(r#"{"format": 2, "models": []}"#, "m/index.json").unwrap_err();
        assert_eq!(future.field, "format");
    }
}

//! The models index and model cards for the page: parsed and checked by `sasavan-policy`
//! ([`ModelIndex`], [`ModelCard`]), the same code the trainer writes them with, so `web/js`
//! never parses either itself.

use crate::js_error;
use sasavan_policy::{ModelCard, ModelIndex};
use serde_json::{json, Value};
use wasm_bindgen::prelude::*;

/// The index at `index_url` for the page: `{models: [{id, name, family, method, onnx, card, notes,
/// on_demand}],
/// errors: [..]}` with `onnx` and `card` resolved against the index's folder (as URLs are: the
/// part of `index_url` up to its last `/`). `family` is `null` when the entry names none (the
/// model is offered for every family). An entry that does not parse is left out and its error
/// (naming the file and `models[i].<field>`) listed in `errors`; a file that is not an index at
/// all is an error.
pub fn index_for_page(text: &str, index_url: &str) -> Result<Value, sasavan_policy::ModelIndexError> {
    let reading = ModelIndex::read_entries(text, index_url)?;
    let base = &index_url[..index_url.rfind('/').map_or(0, |i| i + 1)];
    let models: Vec<Value> = reading
        .index
        .models
        .iter()
        .map(|m| {
            json!({
                "id": m.id,
                "name": m.name,
                "family": (!m.family.is_empty()).then_some(&m.family),
                "method": m.method,
                "onnx": format!("{base}{}", m.onnx),
                "card": (!m.card.is_empty()).then(|| format!("{base}{}", m.card)),
                "notes": m.notes,
                "on_demand": m.on_demand,
            })
        })
        .collect();
    let errors: Vec<String> = reading.skipped.iter().map(ToString::to_string).collect();
    Ok(json!({ "models": models, "errors": errors }))
}

/// What the page reads from a model card: `{card, model, train_sounds, sample_rate_hz}` (the
/// card itself is shown as it is).
pub fn card_info(card: &ModelCard) -> Value {
    json!({
        "card": card,
        "model": card.model,
        "train_sounds": card.train_sounds(),
        "sample_rate_hz": card.sample_rate_hz(),
    })
}

/// Whether a model whose card lists `train` as its training sounds heard sound `name`: `None`
/// when the list is empty (an old or tiny card says nothing, which is not "unheard").
pub fn heard_in_training(train: &[String], name: &str) -> Option<bool> {
    (!train.is_empty()).then(|| train.iter().any(|s| s == name))
}

/// The page's heard / unheard marks: the models on screen (a label and the training sounds of
/// its card each) and, for any sound, each one's verdict and the sound's class over them.
#[wasm_bindgen]
#[derive(Default)]
pub struct SoundMarks {
    models: Vec<(String, Vec<String>)>,
}

impl SoundMarks {
    /// The verdicts on `sound` (in the order the models were added) and its class: `heard`
    /// (every model that says heard it), `unheard` (none did), `mixed`, or `unknown` (no card
    /// says).
    pub fn marks(&self, sound: &str) -> (Vec<Option<bool>>, &'static str) {
        let verdicts: Vec<_> = self.models.iter().map(|(_, train)| heard_in_training(train, sound)).collect();
        let known: Vec<bool> = verdicts.iter().flatten().copied().collect();
        let class = if known.is_empty() {
            "unknown"
        } else if known.iter().all(|&h| h) {
            "heard"
        } else if known.iter().all(|&h| !h) {
            "unheard"
        } else {
            "mixed"
        };
        (verdicts, class)
    }
}

#[wasm_bindgen]
impl SoundMarks {
    #[wasm_bindgen(constructor)]
    pub fn new() -> SoundMarks {
        SoundMarks::default()
    }

    /// Adds a model: its label and its card's training sounds (empty: the card says nothing).
    pub fn add_model(&mut self, label: &str, train_sounds: Vec<String>) {
        self.models.push((label.to_string(), train_sounds));
    }

    /// `{<sound>: {class, heard: [true | false | null, one per model in the order added]}}` for
    /// every name in `sounds` (see [`SoundMarks::marks`]).
    pub fn marks_json(&self, sounds: Vec<String>) -> String {
        let map: serde_json::Map<String, Value> = sounds
            .into_iter()
            .map(|name| {
                let (heard, class) = self.marks(&name);
                (name, json!({"class": class, "heard": heard}))
            })
            .collect();
        Value::Object(map).to_string()
    }
}

/// [`index_for_page`] as JSON text; errors name the file.
#[wasm_bindgen]
pub fn models_index_json(text: &str, index_url: &str) -> Result<String, JsError> {
    Ok(index_for_page(text, index_url).map_err(js_error)?.to_string())
}

/// [`card_info`] of the card `text` as JSON text; an invalid card is an error naming `file`.
#[wasm_bindgen]
pub fn model_card_info_json(text: &str, file: &str) -> Result<String, JsError> {
    let card = ModelCard::from_json(text, file).map_err(js_error)?;
    Ok(card_info(&card).to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_gets_paths_resolved_against_the_index_folder_and_bad_entries_as_errors() {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/index.json")).unwrap();
        let page = index_for_page(&text, "fixtures/index.json").unwrap();
        let models = page["models"].as_array().unwrap();
        assert_eq!(models.len(), 3);
        assert_eq!(models[0]["onnx"], "fixtures/tiny_av_nav.onnx");
        assert_eq!(models[0]["card"], "fixtures/tiny_av_nav.model_card.json");
        assert_eq!(models[2]["onnx"], "fixtures/tiny_av_nav.onnx?family=house");
        assert_eq!((models[0]["family"].as_str(), models[2]["family"].as_str()), (Some("apartment"), Some("house")));
        assert_eq!(page["errors"], json!([]));

        let text = r#"[{"id": "x", "name": "X", "method": "av_nav", "onnx": "x.onnx", "card": "x.json"},
                       {"id": "y", "name": "Y", "method": "av_nav", "card": "y.json"}]"#;
        let page = index_for_page(text, "index.json").unwrap();
        assert_eq!(page["models"][0]["onnx"], "x.onnx", "no folder: paths as written");
        assert_eq!(page["models"][0]["family"], Value::Null, "no family: offered for every family");
        let errors = page["errors"].as_array().unwrap();
        assert!(errors.len() == 1 && errors[0].as_str().unwrap().starts_with("index.json: models[1]"), "{errors:?}");
        assert!(index_for_page("<html>", "m/index.json").unwrap_err().to_string().starts_with("m/index.json: "));
    }

    #[test]
    fn a_sound_is_heard_unheard_mixed_or_unknown_over_the_models_cards() {
        let train = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(heard_in_training(&train(&["a", "b"]), "a"), Some(true));
        assert_eq!(heard_in_training(&train(&["a", "b"]), "c"), Some(false));
        assert_eq!(heard_in_training(&[], "a"), None, "an empty list says nothing");
        let mut marks = SoundMarks::new();
        assert_eq!(marks.marks("a").1, "unknown", "no model");
        marks.add_model("AV-Nav", train(&["a", "b"]));
        marks.add_model("SA²", train(&["a"]));
        marks.add_model("tiny", vec![]);
        assert_eq!(marks.marks("a"), (vec![Some(true), Some(true), None], "heard"));
        assert_eq!(marks.marks("b"), (vec![Some(true), Some(false), None], "mixed"));
        assert_eq!(marks.marks("z"), (vec![Some(false), Some(false), None], "unheard"));
        let page: Value = serde_json::from_str(&marks.marks_json(vec!["b".into(), "z".into()])).unwrap();
        assert_eq!(
            page,
            json!({"b": {"class": "mixed", "heard": [true, false, null]}, "z": {"class": "unheard", "heard": [false, false, null]}})
        );
    }

    #[test]
    fn card_info_carries_the_training_sounds_and_the_sample_rate() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/tiny_sa2.model_card.json"))
                .unwrap();
        let card = ModelCard::from_json(&text, "tiny_sa2.model_card.json").unwrap();
        let info = card_info(&card);
        assert_eq!(info["train_sounds"], json!(card.sound_split.train));
        assert_eq!(info["sample_rate_hz"].as_u64(), card.sample_rate_hz().map(u64::from));
        assert!(info["sample_rate_hz"].is_u64(), "the fixture's config names its rate: {info}");
        assert_eq!(info["card"]["model"], card.model.as_str());
    }
}

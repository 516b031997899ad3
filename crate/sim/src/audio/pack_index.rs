//! `pack.json`, the index a completed `sasavan sounds fetch` leaves in the sound-pack cache: its
//! schema and its checks, in one place for the writer (crate/sound-pack, native) and both
//! readers (the native pack loader and the browser page, which fetches it from `/sounds/`).
//! Parsing only; no file access, so it builds for wasm32 too.

use super::bank::SoundSplit;
use serde::{Deserialize, Serialize};

/// Format tag of `pack.json`.
pub const PACK_INDEX_FORMAT: &str = "sasavan-sound-pack-cache/1";
/// Most variants a category may list (the fetch writes a handful).
pub const MAX_PACK_VARIANTS: u32 = 64;

/// `pack.json`: what a completed fetch left in the cache.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PackIndex {
    pub format: String,
    /// sha256 of the processing version and the manifest the pack was built from (a change of
    /// either means a rebuild).
    #[serde(default)]
    pub manifest_sha256: String,
    /// Sample rates the clips are stored at.
    pub rates_hz: Vec<u32>,
    pub categories: Vec<IndexedCategory>,
    /// The HRTF file, relative to the cache; `None` if its package was unavailable.
    #[serde(default)]
    pub hrtf: Option<String>,
    /// Members, variants or categories left out, with the reason.
    #[serde(default)]
    pub skipped: Vec<String>,
    /// A package could not be downloaded or extracted: the next fetch tries again.
    #[serde(default)]
    pub incomplete: bool,
}

/// One category of the pack.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IndexedCategory {
    /// The bare name (the library's is `real/<name>`; the clips' folder is `<name>`).
    pub name: String,
    /// The manifest's group (`animals`, ...): the library entry's family.
    pub group: String,
    #[serde(default)]
    pub cluster: String,
    /// `train`, `val` or `test`.
    pub split: String,
    /// Clips stored per rate (`00.wav`, `01.wav`, ...).
    pub variants: u32,
    /// Debian packages the clips come from, `, `-separated.
    pub source: String,
    /// Licences, `; `-separated.
    pub licence: String,
}

impl IndexedCategory {
    /// The category's split (checked by [`parse_pack_index`]; `Test` for an unchecked unknown).
    pub fn sound_split(&self) -> SoundSplit {
        SoundSplit::from_name(&self.split).unwrap_or(SoundSplit::Test)
    }
}

/// Parses and checks `pack.json` bytes; every error names `file` and the field, e.g.
/// `sounds/pack.json: categories[3].split: "heard" is not a split (train, val or test)`.
pub fn parse_pack_index(bytes: &[u8], file: &str) -> Result<PackIndex, String> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let index: PackIndex =
        serde_path_to_error::deserialize(de).map_err(|e| format!("{file}: {}: {}", e.path(), e.inner()))?;
    if index.format != PACK_INDEX_FORMAT {
        return Err(format!(
            "{file}: format: {:?}, expected {PACK_INDEX_FORMAT:?} (re-run `sasavan sounds fetch`)",
            index.format
        ));
    }
    if index.rates_hz.is_empty() || index.rates_hz.iter().any(|r| !(8_000..=192_000).contains(r)) {
        return Err(format!("{file}: rates_hz: {:?} is not a list of clip sample rates", index.rates_hz));
    }
    for (i, c) in index.categories.iter().enumerate() {
        let at = |field: &str| format!("{file}: categories[{i}].{field}");
        // The name becomes a folder name and a URL path segment: keep it to what the fetch writes.
        let safe = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !safe(&c.name) {
            return Err(format!("{}: {:?} is not a category name (letters, digits, _ and - only)", at("name"), c.name));
        }
        if SoundSplit::from_name(&c.split).is_none() {
            return Err(format!("{}: {:?} is not a split (train, val or test)", at("split"), c.split));
        }
        if !(1..=MAX_PACK_VARIANTS).contains(&c.variants) {
            return Err(format!("{}: {} (1 to {MAX_PACK_VARIANTS})", at("variants"), c.variants));
        }
        if index.categories[..i].iter().any(|d| d.name == c.name) {
            return Err(format!("{}: {:?} is listed twice", at("name"), c.name));
        }
    }
    Ok(index)
}

#[cfg(test)]
mod tests {
    use super::*;

    const INDEX: &str = r#"{"format": "sasavan-sound-pack-cache/1", "rates_hz": [16000, 44100], "hrtf": null,
        "categories": [{"name": "frog", "group": "animals", "cluster": "frog", "split": "train", "variants": 2,
        "source": "gcompris-qt-data", "licence": "GPL-3+"}], "skipped": []}"#;

    #[test]
    fn pack_index_is_read_and_bad_fields_are_named() {
        let index = parse_pack_index(INDEX.as_bytes(), "sounds/pack.json").expect("valid");
        assert_eq!((index.rates_hz, index.categories.len(), index.incomplete), (vec![16_000, 44_100], 1, false));
        assert_eq!(index.categories[0].sound_split(), SoundSplit::Train);
        let bad = |from: &str, to: &str| {
            parse_pack_index(INDEX.replace(from, to).as_bytes(), "sounds/pack.json").expect_err("invalid")
        };
        assert!(bad("\"frog\", \"group\"", "\"../x\", \"group\"").contains("categories[0].name"));
        assert!(bad("\"train\"", "\"heard\"").contains("categories[0].split"));
        assert!(bad("\"variants\": 2", "\"variants\": 0").contains("categories[0].variants"));
        assert!(bad("\"variants\": 2", "\"variants\": \"2\"").contains("categories[0].variants"));
        assert!(bad("cache/1", "cache/9").contains("format"));
        assert!(bad("[16000, 44100]", "[]").contains("rates_hz"));
        assert!(bad("}], \"skipped\"", "}, {\"name\": \"frog\", \"group\": \"a\", \"split\": \"val\", \"variants\": 1, \"source\": \"s\", \"licence\": \"l\"}], \"skipped\"").contains("listed twice"));
    }
}

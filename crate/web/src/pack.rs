//! The real recorded sound pack in the page. `cargo xtask demo` serves the fetched cache
//! (`sasavan sounds fetch`, crate/sound-pack) at `/sounds/`; the page reads its index
//! (`pack.json`, written by `sasavan_sound_pack::PackIndex`) with [`load_pack_index`], lists
//! every category as `real/<name>`, and fetches a category's WAV clips only when it is first
//! played or run, handing the bytes to [`add_pack_sound`]. The clips are decoded by the
//! simulator's one decoder (`sasavan_sim::audio::decode::decode_clip`, as the native
//! `load_pack` does) and join the shared library through
//! `SoundLibrary::with_recorded_sounds`, so envs, dry and binaural playback use them like any
//! other sound.
//!
//! Only the fields the page needs are read here; unknown fields are ignored, so the index can
//! grow without breaking the page.

use crate::world::{replace_library, shared_library};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::decode::decode_clip;
use sasavan_sim::audio::library::{RecordedSound, SoundLibrary, SoundSelection, REAL_PREFIX};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::sync::Arc;
use wasm_bindgen::prelude::*;

/// `pack.json`'s `format` this page reads (`sasavan_sound_pack::INDEX_FORMAT`).
pub const PACK_INDEX_FORMAT: &str = "sasavan-sound-pack-cache/1";
/// Most variants a category may list (the fetch writes a handful).
const MAX_VARIANTS: u32 = 64;

#[derive(Deserialize)]
struct PackIndexFile {
    format: String,
    rates_hz: Vec<u32>,
    categories: Vec<PackCategory>,
    #[serde(default)]
    incomplete: bool,
}

/// One category of the pack as the page lists it.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct PackCategory {
    /// The bare name (the library's is `real/<name>`; the clips' folder is `<name>`).
    pub name: String,
    /// The manifest's group (`animals`, ...): the library entry's family.
    pub group: String,
    #[serde(default)]
    pub cluster: String,
    pub split: String,
    pub variants: u32,
    /// Debian packages the clips come from, `, `-separated.
    pub source: String,
    /// Licences, `; `-separated.
    pub licence: String,
}

/// The pack the page registered: stored rates, categories (loaded or not) and the clips loaded
/// so far (by category index).
#[derive(Default)]
struct Pack {
    rates_hz: Vec<u32>,
    categories: Vec<PackCategory>,
    loaded: Vec<LoadedClips>,
}

/// A category's decoded clips: (index in `categories`, sample rate, one clip per variant).
type LoadedClips = (usize, u32, Vec<Arc<[f32]>>);

impl Pack {
    /// The library: the embedded bank, then the loaded categories in index order (so a
    /// sound's entry does not depend on the order the page happened to load them in).
    fn library(&self) -> SoundLibrary {
        let mut loaded: Vec<_> = self.loaded.iter().collect();
        loaded.sort_by_key(|(i, _, _)| *i);
        let recorded = loaded
            .into_iter()
            .filter_map(|(i, rate, variants)| {
                let c = self.categories.get(*i)?;
                Some(RecordedSound {
                    name: c.name.clone(),
                    family: c.group.clone(),
                    split: split_of(&c.split).unwrap_or(SoundSplit::Test),
                    sample_rate_hz: *rate,
                    variants: variants.clone(),
                    source: c.source.clone(),
                    licence: c.licence.clone(),
                })
            })
            .collect();
        SoundLibrary::select(SoundSelection::Both, recorded)
    }
}

thread_local! {
    static PACK: RefCell<Pack> = RefCell::new(Pack::default());
}

fn split_of(s: &str) -> Option<SoundSplit> {
    match s {
        "train" => Some(SoundSplit::Train),
        "val" => Some(SoundSplit::Val),
        "test" => Some(SoundSplit::Test),
        _ => None,
    }
}

/// Parses and checks `pack.json`; every error names `file` and the field.
pub fn parse_index(bytes: &[u8], file: &str) -> Result<(Vec<u32>, Vec<PackCategory>, bool), String> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let index: PackIndexFile =
        serde_path_to_error::deserialize(de).map_err(|e| format!("{file}: {}: {}", e.path(), e.inner()))?;
    if index.format != PACK_INDEX_FORMAT {
        return Err(format!(
            "{file}: format: {:?}, this page reads {PACK_INDEX_FORMAT:?} (re-run `sasavan sounds fetch`)",
            index.format
        ));
    }
    if index.rates_hz.is_empty() || index.rates_hz.iter().any(|r| !(8_000..=192_000).contains(r)) {
        return Err(format!("{file}: rates_hz: {:?} is not a list of clip sample rates", index.rates_hz));
    }
    for (i, c) in index.categories.iter().enumerate() {
        let at = |field: &str| format!("{file}: categories[{i}].{field}");
        // The name becomes a URL path segment: keep it to what the fetch writes.
        let safe = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !safe(&c.name) {
            return Err(format!("{}: {:?} is not a category name (letters, digits, _ and - only)", at("name"), c.name));
        }
        if split_of(&c.split).is_none() {
            return Err(format!("{}: {:?} is not a split (train, val or test)", at("split"), c.split));
        }
        if !(1..=MAX_VARIANTS).contains(&c.variants) {
            return Err(format!("{}: {} (1 to {MAX_VARIANTS})", at("variants"), c.variants));
        }
        if index.categories[..i].iter().any(|d| d.name == c.name) {
            return Err(format!("{}: {:?} is listed twice", at("name"), c.name));
        }
    }
    Ok((index.rates_hz, index.categories, index.incomplete))
}

/// Registers the pack from its index (`pack.json` bytes) and returns `{rates_hz, incomplete,
/// categories}` as JSON. Registered sounds are listed by `sounds_json` (`loaded: false` until
/// [`add_pack_sound`]) and accepted as episode sounds.
#[wasm_bindgen]
pub fn load_pack_index(bytes: &[u8], file: &str) -> Result<String, JsError> {
    let (rates_hz, categories, incomplete) = parse_index(bytes, file).map_err(|e| JsError::new(&e))?;
    let out = serde_json::json!({"rates_hz": rates_hz, "incomplete": incomplete, "categories": categories}).to_string();
    PACK.with(|p| *p.borrow_mut() = Pack { rates_hz, categories, loaded: Vec::new() });
    replace_library(SoundLibrary::embedded());
    Ok(out)
}

/// The registered category of library name `real/<name>`.
pub fn registered(name: &str) -> Option<PackCategory> {
    let bare = name.strip_prefix(REAL_PREFIX)?;
    PACK.with(|p| p.borrow().categories.iter().find(|c| c.name == bare).cloned())
}

/// The registered categories not in the library yet.
pub fn unloaded() -> Vec<PackCategory> {
    let library = shared_library();
    PACK.with(|p| {
        p.borrow()
            .categories
            .iter()
            .filter(|c| library.find(&format!("{REAL_PREFIX}{}", c.name)).is_none())
            .cloned()
            .collect()
    })
}

/// The stored clip rate to fetch for an env at `env_rate_hz`: that rate when the pack has it
/// (the clip is then the one a native run decodes), else the highest stored one.
#[wasm_bindgen]
pub fn pack_clip_rate(env_rate_hz: u32) -> u32 {
    PACK.with(|p| {
        let rates = &p.borrow().rates_hz;
        if rates.contains(&env_rate_hz) {
            env_rate_hz
        } else {
            rates.iter().copied().max().unwrap_or(env_rate_hz)
        }
    })
}

/// Adds the registered category `name` (`real/<x>`) to the sound library from its clips'
/// bytes: `wav` holds the variants' files concatenated, `lengths` each one's byte count, all
/// stored at `rate_hz` under `folder` (the URL, for error messages: `folder/00.wav`, ...).
#[wasm_bindgen]
pub fn add_pack_sound(name: &str, wav: &[u8], lengths: &[u32], rate_hz: u32, folder: &str) -> Result<(), JsError> {
    let bare = name.strip_prefix(REAL_PREFIX).unwrap_or("");
    let Some((index, c)) = PACK
        .with(|p| p.borrow().categories.iter().enumerate().find(|(_, c)| c.name == bare).map(|(i, c)| (i, c.clone())))
    else {
        return Err(JsError::new(&format!("{name}: not a sound of the registered pack (load sounds/pack.json first)")));
    };
    if lengths.len() as u32 != c.variants {
        return Err(JsError::new(&format!("{name}: {} clips given, the index lists {}", lengths.len(), c.variants)));
    }
    let mut variants = Vec::with_capacity(lengths.len());
    let mut at = 0usize;
    for (v, &n) in lengths.iter().enumerate() {
        let file = format!("{folder}/{v:02}.wav");
        let end = at.checked_add(n as usize).filter(|&e| e <= wav.len()).ok_or_else(|| {
            JsError::new(&format!("{file}: {n} bytes announced but only {} given", wav.len() - at.min(wav.len())))
        })?;
        let clip = decode_clip(&wav[at..end], &file, rate_hz).map_err(crate::js_error)?;
        variants.push(Arc::<[f32]>::from(clip));
        at = end;
    }
    let library = PACK.with(|p| {
        let mut p = p.borrow_mut();
        p.loaded.retain(|(i, _, _)| *i != index);
        p.loaded.push((index, rate_hz, variants));
        p.library()
    });
    replace_library(library);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const INDEX: &str = r#"{"format": "sasavan-sound-pack-cache/1", "rates_hz": [16000, 44100], "hrtf": null,
        "categories": [{"name": "frog", "group": "animals", "cluster": "frog", "split": "train", "variants": 2,
        "source": "gcompris-qt-data", "licence": "GPL-3+"}], "skipped": []}"#;

    #[test]
    fn pack_index_is_read_and_bad_fields_are_named() {
        let (rates, cats, incomplete) = parse_index(INDEX.as_bytes(), "sounds/pack.json").expect("valid");
        assert_eq!((rates, cats.len(), incomplete), (vec![16_000, 44_100], 1, false));
        let bad =
            |from: &str, to: &str| parse_index(INDEX.replace(from, to).as_bytes(), "sounds/pack.json").unwrap_err();
        assert!(bad("\"frog\", \"group\"", "\"../x\", \"group\"").contains("categories[0].name"));
        assert!(bad("\"train\"", "\"heard\"").contains("categories[0].split"));
        assert!(bad("\"variants\": 2", "\"variants\": 0").contains("categories[0].variants"));
        assert!(bad("\"variants\": 2", "\"variants\": \"2\"").contains("categories[0].variants"));
        assert!(bad("cache/1", "cache/9").contains("format"));
        assert!(bad("[16000, 44100]", "[]").contains("rates_hz"));
    }
}

//! The real recorded sound pack in the page. `cargo xtask demo` serves the fetched cache
//! (`sasavan sounds fetch`, crate/sound-pack) at `/sounds/`; the page reads its index
//! (`pack.json`, schema and checks in `sasavan_sim::audio::pack_index`) with
//! [`Sounds::load_pack_index`], lists every category as `real/<name>`, and fetches a
//! category's WAV clips only when it is first played or run, handing the bytes to
//! [`Sounds::add_pack_sound`]. The clips are decoded by the simulator's one decoder
//! (`sasavan_sim::audio::decode::decode_clip`, as the native `load_pack` does) and join the
//! page's library (its [`Sounds`]) through `SoundLibrary::with_recorded_sounds`, so envs, dry
//! and binaural playback use them like any other sound.

use crate::sounds::Sounds;
use sasavan_sim::audio::decode::decode_clip;
use sasavan_sim::audio::library::{RecordedSound, SoundLibrary, SoundSelection, REAL_PREFIX};
use sasavan_sim::audio::pack_index::{parse_pack_index, IndexedCategory};
use std::sync::Arc;
use wasm_bindgen::prelude::*;

/// One category of the pack as the page lists it.
pub type PackCategory = IndexedCategory;

/// The pack the page registered: stored rates, categories (loaded or not) and the clips loaded
/// so far (by category index).
#[derive(Default)]
pub(crate) struct Pack {
    pub(crate) rates_hz: Vec<u32>,
    pub(crate) categories: Vec<PackCategory>,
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
                    split: c.sound_split(),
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

#[wasm_bindgen]
impl Sounds {
    /// Registers the pack from its index (`pack.json` bytes) and returns `{rates_hz, incomplete,
    /// categories}` as JSON. Registered sounds are listed by `sounds_json` (`loaded: false`
    /// until [`Sounds::add_pack_sound`]) and accepted as episode sounds.
    pub fn load_pack_index(&self, bytes: &[u8], file: &str) -> Result<String, JsError> {
        let index = parse_pack_index(bytes, file).map_err(|e| JsError::new(&e))?;
        let (rates_hz, categories, incomplete) = (index.rates_hz, index.categories, index.incomplete);
        let out =
            serde_json::json!({"rates_hz": rates_hz, "incomplete": incomplete, "categories": categories}).to_string();
        self.with_state(|s| {
            s.pack = Pack { rates_hz, categories, loaded: Vec::new() };
            s.library = Arc::new(SoundLibrary::embedded());
        });
        Ok(out)
    }

    /// The stored clip rate to fetch for an env at `env_rate_hz`: that rate when the pack has it
    /// (the clip is then the one a native run decodes), else the highest stored one.
    pub fn pack_clip_rate(&self, env_rate_hz: u32) -> u32 {
        self.with_state(|s| {
            let rates = &s.pack.rates_hz;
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
    pub fn add_pack_sound(
        &self,
        name: &str,
        wav: &[u8],
        lengths: &[u32],
        rate_hz: u32,
        folder: &str,
    ) -> Result<(), JsError> {
        let bare = name.strip_prefix(REAL_PREFIX).unwrap_or("");
        let Some((index, c)) = self.with_state(|s| {
            s.pack.categories.iter().enumerate().find(|(_, c)| c.name == bare).map(|(i, c)| (i, c.clone()))
        }) else {
            return Err(JsError::new(&format!(
                "{name}: not a sound of the registered pack (load sounds/pack.json first)"
            )));
        };
        if lengths.len() as u32 != c.variants {
            return Err(JsError::new(&format!(
                "{name}: {} clips given, the index lists {}",
                lengths.len(),
                c.variants
            )));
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
        self.with_state(|s| {
            s.pack.loaded.retain(|(i, _, _)| *i != index);
            s.pack.loaded.push((index, rate_hz, variants));
            s.library = Arc::new(s.pack.library());
        });
        Ok(())
    }
}

//! [`Sounds`]: the page's sound library (the embedded bank plus the real pack's categories
//! loaded so far) and the pack it registered. The page makes one at start and hands it to every
//! [`World`](crate::World); worlds, runs and the audio panel read the library through it. An
//! object instead of a global, so that what a page, a test or a second viewer on the same module
//! sees is what it was given.

use crate::pack::{Pack, PackCategory};
use sasavan_sim::audio::library::{SoundLibrary, REAL_PREFIX};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use wasm_bindgen::prelude::*;

/// The sound library and the registered pack, shared by the worlds it is handed to (cloning
/// shares it; wasm32 has one thread).
#[wasm_bindgen]
#[derive(Clone)]
pub struct Sounds {
    state: Rc<RefCell<SoundsState>>,
}

pub(crate) struct SoundsState {
    /// Envs keep the library they were built with; a newly loaded pack sound replaces this one.
    pub(crate) library: Arc<SoundLibrary>,
    pub(crate) pack: Pack,
}

impl Default for Sounds {
    fn default() -> Self {
        Sounds {
            state: Rc::new(RefCell::new(SoundsState {
                library: Arc::new(SoundLibrary::embedded()),
                pack: Pack::default(),
            })),
        }
    }
}

#[wasm_bindgen]
impl Sounds {
    /// The embedded bank and no pack.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Sounds {
        Sounds::default()
    }

    /// Every sound the page can offer, as JSON: `[{name, family, split, origin, source, licence,
    /// variants, loaded}]` (see [`crate::audio::sounds_json`]).
    pub fn sounds_json(&self) -> String {
        crate::audio::sounds_json(&self.library(), &self.unloaded())
    }
}

impl Sounds {
    /// The current library.
    pub fn library(&self) -> Arc<SoundLibrary> {
        self.state.borrow().library.clone()
    }

    pub(crate) fn with_state<T>(&self, f: impl FnOnce(&mut SoundsState) -> T) -> T {
        f(&mut self.state.borrow_mut())
    }

    /// The registered pack category of library name `real/<name>`.
    pub fn registered(&self, name: &str) -> Option<PackCategory> {
        let bare = name.strip_prefix(REAL_PREFIX)?;
        self.state.borrow().pack.categories.iter().find(|c| c.name == bare).cloned()
    }

    /// The registered categories not in the library yet.
    pub fn unloaded(&self) -> Vec<PackCategory> {
        let state = self.state.borrow();
        state
            .pack
            .categories
            .iter()
            .filter(|c| state.library.find(&format!("{REAL_PREFIX}{}", c.name)).is_none())
            .cloned()
            .collect()
    }

    /// Checks that `name` can be used now: in the library, or say why not (a pack sound whose
    /// clips the page has not fetched yet, or an unknown name).
    pub fn check(&self, name: &str) -> Result<(), String> {
        if self.library().find(name).is_some() {
            Ok(())
        } else if self.registered(name).is_some() {
            Err(format!("sound \"{name}\" is listed by the real pack but its clips are not loaded yet"))
        } else {
            Err(format!("unknown sound \"{name}\" (not in the sound library)"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sasavan_sim::audio::wav::{encode, WavSamples};

    const INDEX: &str = r#"{"format": "sasavan-sound-pack-cache/1", "rates_hz": [16000],
        "categories": [{"name": "tabla", "group": "instruments", "cluster": "hand_drums", "split": "val", "variants": 1, "source": "test", "licence": "CC0"}]}"#;

    fn tone() -> Vec<u8> {
        let clip: Vec<f32> = (0..16_000).map(|i| (i as f32 * 0.05).sin() * 0.5).collect();
        encode(&[&clip], 16_000, WavSamples::Pcm16Clamped).expect("encodes")
    }

    #[test]
    fn each_sounds_object_has_its_own_library_and_pack_and_its_worlds_share_it() {
        let (a, b) = (Sounds::new(), Sounds::new());
        a.load_pack_index(INDEX.as_bytes(), "pack.json").unwrap_or_else(|_| panic!("index"));
        assert!(a.registered("real/tabla").is_some() && b.registered("real/tabla").is_none());
        assert!(a.check("real/tabla").is_err_and(|e| e.contains("not loaded yet")));
        let wav = tone();
        a.add_pack_sound("real/tabla", &wav, &[wav.len() as u32], 16_000, "sounds/clips/16000/tabla")
            .unwrap_or_else(|_| panic!("clip"));
        assert!(a.check("real/tabla").is_ok());
        assert!(a.unloaded().is_empty());
        assert!(b.check("real/tabla").is_err_and(|e| e.contains("unknown sound")));
        // A clone is the same library: what a world holds sees what the page loads later.
        let held = a.clone();
        assert!(Arc::ptr_eq(&held.library(), &a.library()));
        let listed: serde_json::Value = serde_json::from_str(&held.sounds_json()).unwrap();
        assert!(listed.as_array().unwrap().iter().any(|s| s["name"] == "real/tabla" && s["loaded"] == true));
        assert_eq!(a.pack_clip_rate(44_100), 16_000);
        assert_eq!(b.pack_clip_rate(44_100), 44_100);
    }
}

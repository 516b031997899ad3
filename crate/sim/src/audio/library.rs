//! The sound library an env draws from: the embedded procedural bank plus sounds a user loaded
//! (decoded elsewhere: the library never touches the filesystem). Names are namespaced so they
//! never collide: embedded categories keep their bare names, user sounds are `user/<name>`, and
//! the real recorded pack (`sasavan sounds fetch`, read by the `sasavan-sound-pack` crate) is
//! `real/<name>`. [`SoundSelection`] picks the embedded bank, the real pack or both.
//!
//! Training-class ids (the SA² classifier's targets) are dense over the library's
//! [`SoundSplit::Train`] entries, in library order.

use super::bank::{SoundBank, SoundSplit};
use super::decode::resample;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

/// Prefix of user-loaded sound names.
pub const USER_PREFIX: &str = "user/";
/// Prefix of the real recorded pack's sound names.
pub const REAL_PREFIX: &str = "real/";

/// Which sounds a library offers episodes and the trainer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SoundSelection {
    /// The embedded procedural bank only (no files needed; the default).
    #[default]
    Embedded,
    /// The real recorded pack only (`real/<name>`).
    Real,
    /// Both, embedded first.
    Both,
}

impl SoundSelection {
    pub fn includes_embedded(self) -> bool {
        matches!(self, SoundSelection::Embedded | SoundSelection::Both)
    }
    pub fn includes_real(self) -> bool {
        matches!(self, SoundSelection::Real | SoundSelection::Both)
    }
}

impl core::str::FromStr for SoundSelection {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "embedded" => Ok(SoundSelection::Embedded),
            "real" => Ok(SoundSelection::Real),
            "both" => Ok(SoundSelection::Both),
            other => Err(format!("unknown sound selection \"{other}\" (known: embedded, real, both)")),
        }
    }
}

/// Where a library entry's audio comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum SoundOrigin {
    /// An embedded bank category, synthesised on demand.
    Embedded { category_index: u32 },
    /// Decoded one-second clips (one per variant) at `sample_rate_hz`, from a user folder.
    Clips { sample_rate_hz: u32, variants: Vec<Arc<[f32]>> },
    /// One-second clips of the real recorded pack, with where they come from.
    Recorded {
        sample_rate_hz: u32,
        variants: Vec<Arc<[f32]>>,
        /// The Debian packages the clips were cut from.
        source: String,
        /// The clips' licences (SPDX-like, `; `-separated when they differ).
        licence: String,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct SoundEntry {
    pub name: String,
    pub family: String,
    pub split: SoundSplit,
    pub origin: SoundOrigin,
    /// Its whole family is held out of training ([`SoundLibrary::with_held_out_families`]): the
    /// entry is in no split and has no classifier id, only in the held-out-family set.
    pub held_out_family: bool,
}

/// A held-out family that no entry of the library belongs to.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no sound of the library is of family \"{family}\" (families: {known})")]
pub struct UnknownFamily {
    pub family: String,
    pub known: String,
}

/// Rendered clips by (entry id, variant, sample rate).
type ClipCache = Mutex<BTreeMap<(u32, u32, u32), Arc<[f32]>>>;

/// A user sound to add: name (without prefix), split, sample rate and one clip per variant.
pub struct UserSound {
    pub name: String,
    pub split: SoundSplit,
    pub sample_rate_hz: u32,
    pub variants: Vec<Arc<[f32]>>,
}

/// A category of the real pack to add: name (without prefix), family (the manifest's group),
/// split, one clip per variant, provenance.
pub struct RecordedSound {
    pub name: String,
    pub family: String,
    pub split: SoundSplit,
    pub sample_rate_hz: u32,
    pub variants: Vec<Arc<[f32]>>,
    pub source: String,
    pub licence: String,
}

/// Categories by name with lazily rendered, cached clips. Shared between envs (`Arc`).
#[derive(Debug)]
pub struct SoundLibrary {
    bank: SoundBank,
    entries: Vec<SoundEntry>,
    by_name: BTreeMap<String, u32>,
    train_ids: Vec<Option<u32>>,
    clips: ClipCache,
}

impl SoundLibrary {
    /// Just the embedded bank.
    pub fn embedded() -> SoundLibrary {
        let bank = SoundBank::embedded();
        let entries = bank
            .categories()
            .iter()
            .enumerate()
            .map(|(i, c)| SoundEntry {
                name: c.name.to_string(),
                family: c.family.as_str().to_string(),
                split: c.split,
                origin: SoundOrigin::Embedded { category_index: i as u32 },
                held_out_family: false,
            })
            .collect();
        SoundLibrary::from_entries(bank, entries)
    }

    fn from_entries(bank: SoundBank, entries: Vec<SoundEntry>) -> SoundLibrary {
        let by_name = entries.iter().enumerate().map(|(i, e)| (e.name.clone(), i as u32)).collect();
        let mut next = 0;
        let train_ids = entries
            .iter()
            .map(|e| {
                (e.split == SoundSplit::Train && !e.held_out_family).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        SoundLibrary { bank, entries, by_name, train_ids, clips: Mutex::new(BTreeMap::new()) }
    }

    /// The library of `selection`: the embedded bank and/or `recorded` (the real pack) as
    /// `real/<name>`. `recorded` is ignored for [`SoundSelection::Embedded`].
    pub fn select(selection: SoundSelection, recorded: Vec<RecordedSound>) -> SoundLibrary {
        let mut library = SoundLibrary::embedded();
        if !selection.includes_embedded() {
            library.entries.clear();
        }
        if selection.includes_real() {
            library = library.with_recorded_sounds(recorded);
        }
        SoundLibrary::from_entries(library.bank, library.entries)
    }

    /// Adds real-pack categories as `real/<name>` (replacing entries of the same name).
    pub fn with_recorded_sounds(self, sounds: Vec<RecordedSound>) -> SoundLibrary {
        let mut entries = self.entries;
        for RecordedSound { name, family, split, sample_rate_hz, variants, source, licence } in sounds {
            let name = format!("{REAL_PREFIX}{name}");
            entries.retain(|e| e.name != name);
            entries.push(SoundEntry {
                name,
                family,
                split,
                origin: SoundOrigin::Recorded { sample_rate_hz, variants, source, licence },
                held_out_family: false,
            });
        }
        SoundLibrary::from_entries(self.bank, entries)
    }

    /// Adds user clips as `user/<name>` (replacing an entry of the same name).
    pub fn with_user_sounds(self, sounds: Vec<UserSound>) -> SoundLibrary {
        let mut entries: Vec<SoundEntry> =
            self.entries.into_iter().filter(|e| !matches!(e.origin, SoundOrigin::Clips { .. })).collect();
        for UserSound { name, split, sample_rate_hz, variants } in sounds {
            let name = format!("{USER_PREFIX}{name}");
            entries.retain(|e| e.name != name);
            entries.push(SoundEntry {
                name,
                family: "user".into(),
                split,
                origin: SoundOrigin::Clips { sample_rate_hz, variants },
                held_out_family: false,
            });
        }
        SoundLibrary::from_entries(self.bank, entries)
    }

    pub fn entries(&self) -> &[SoundEntry] {
        &self.entries
    }

    pub fn find(&self, name: &str) -> Option<u32> {
        self.by_name.get(name).copied()
    }

    pub fn entry(&self, id: u32) -> Option<&SoundEntry> {
        self.entries.get(id as usize)
    }

    /// Ids of the entries in `split`, in library order (never a held-out family's).
    pub fn in_split(&self, split: SoundSplit) -> Vec<u32> {
        (0..self.entries.len() as u32)
            .filter(|&i| {
                let e = &self.entries[i as usize];
                e.split == split && !e.held_out_family
            })
            .collect()
    }

    /// Holds whole families out of training, for a test of sounds of a kind never heard (the
    /// unheard splits hold out clusters, so every family still has training sounds). The
    /// families' categories, of every split, leave the train, val and test splits and get no
    /// classifier id; [`Self::held_out_family_ids`] lists them. Family names are the entries'
    /// `family` (embedded: `voice`, `water`, …; the real pack: its manifest groups such as
    /// `nature_crowd`). A name no entry has is an error, so a typo cannot hold out nothing.
    pub fn with_held_out_families(self, families: &[String]) -> Result<SoundLibrary, UnknownFamily> {
        if let Some(unknown) = families.iter().find(|f| !self.entries.iter().any(|e| &e.family == *f)) {
            let mut known: Vec<&str> = self.entries.iter().map(|e| e.family.as_str()).collect();
            known.sort_unstable();
            known.dedup();
            return Err(UnknownFamily { family: unknown.clone(), known: known.join(", ") });
        }
        let mut entries = self.entries;
        for e in &mut entries {
            e.held_out_family = families.contains(&e.family);
        }
        Ok(SoundLibrary::from_entries(self.bank, entries))
    }

    /// Ids of the entries whose family is held out, in library order.
    pub fn held_out_family_ids(&self) -> Vec<u32> {
        (0..self.entries.len() as u32).filter(|&i| self.entries[i as usize].held_out_family).collect()
    }

    /// The SA² classifier target of entry `id` (`None` unless it is a training sound).
    pub fn train_class_id(&self, id: u32) -> Option<u32> {
        self.train_ids.get(id as usize).copied().flatten()
    }

    /// Number of training sounds: the classifier's output size.
    pub fn train_class_count(&self) -> u32 {
        self.train_ids.iter().flatten().count() as u32
    }

    /// Number of variants of entry `id`.
    pub fn variant_count(&self, id: u32) -> u32 {
        match self.entries.get(id as usize).map(|e| &e.origin) {
            Some(SoundOrigin::Embedded { .. }) => self.bank.variants_per_category(),
            Some(SoundOrigin::Clips { variants, .. } | SoundOrigin::Recorded { variants, .. }) => {
                variants.len().max(1) as u32
            }
            None => 0,
        }
    }

    /// One second of mono audio of entry `id`, `variant` (taken modulo the variant count), at
    /// `sample_rate_hz`; cached. `None` for an unknown id.
    pub fn clip(&self, id: u32, variant: u32, sample_rate_hz: u32) -> Option<Arc<[f32]>> {
        let entry = self.entries.get(id as usize)?;
        let variant = variant % self.variant_count(id).max(1);
        let key = (id, variant, sample_rate_hz);
        if let Ok(cache) = self.clips.lock() {
            if let Some(c) = cache.get(&key) {
                return Some(c.clone());
            }
        }
        let clip: Arc<[f32]> = match &entry.origin {
            SoundOrigin::Embedded { category_index } => self.bank.clip(*category_index, variant, sample_rate_hz).into(),
            SoundOrigin::Clips { sample_rate_hz: rate, variants }
            | SoundOrigin::Recorded { sample_rate_hz: rate, variants, .. } => {
                let v = variants.get(variant as usize)?;
                if *rate == sample_rate_hz {
                    v.clone()
                } else {
                    let mut r = resample(v, *rate, sample_rate_hz);
                    r.resize(sample_rate_hz as usize, 0.0);
                    r.into()
                }
            }
        };
        if let Ok(mut cache) = self.clips.lock() {
            cache.insert(key, clip.clone());
        }
        Some(clip)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_out_families_leave_every_split_and_the_classifier() {
        let lib = SoundLibrary::embedded();
        let voice: Vec<u32> =
            (0..lib.entries().len() as u32).filter(|&i| lib.entries()[i as usize].family == "voice").collect();
        assert!(voice.len() >= 3, "the embedded bank has voices");
        let train_before = lib.train_class_count();
        let voice_train =
            voice.iter().filter(|&&i| lib.entries()[i as usize].split == SoundSplit::Train).count() as u32;
        let lib = lib.with_held_out_families(&["voice".to_string()]).unwrap();
        assert_eq!(lib.held_out_family_ids(), voice);
        assert_eq!(lib.train_class_count(), train_before - voice_train);
        for split in [SoundSplit::Train, SoundSplit::Val, SoundSplit::Test] {
            assert!(lib.in_split(split).iter().all(|i| !voice.contains(i)), "{split:?}");
        }
        assert!(voice.iter().all(|&i| lib.train_class_id(i).is_none()));
        // Training ids stay dense over what is left.
        let ids: Vec<u32> = (0..lib.entries().len() as u32).filter_map(|i| lib.train_class_id(i)).collect();
        assert_eq!(ids, (0..lib.train_class_count()).collect::<Vec<_>>());
        let e = SoundLibrary::embedded().with_held_out_families(&["voices".to_string()]).unwrap_err();
        assert!(e.to_string().contains("\"voices\"") && e.to_string().contains("voice"), "{e}");
    }

    #[test]
    fn user_sounds_are_namespaced_and_train_ids_stay_dense() {
        let lib = SoundLibrary::embedded();
        let n_train = lib.train_class_count();
        let clip: Arc<[f32]> = vec![0.5; 8000].into();
        let lib = lib.with_user_sounds(vec![UserSound {
            name: "telephone".into(),
            split: SoundSplit::Train,
            sample_rate_hz: 8000,
            variants: vec![clip],
        }]);
        let id = lib.find("user/telephone").unwrap();
        assert_eq!(lib.train_class_id(id), Some(n_train));
        assert_eq!(lib.train_class_count(), n_train + 1);
        assert_eq!(lib.clip(id, 5, 16_000).unwrap().len(), 16_000, "resampled to the requested rate");
        let ids: Vec<u32> = lib.in_split(SoundSplit::Train).iter().filter_map(|&i| lib.train_class_id(i)).collect();
        assert_eq!(ids, (0..n_train + 1).collect::<Vec<_>>());
    }

    fn recorded(name: &str, split: SoundSplit) -> RecordedSound {
        RecordedSound {
            name: name.into(),
            family: "animals".into(),
            split,
            sample_rate_hz: 16_000,
            variants: vec![vec![0.25; 16_000].into(), vec![-0.25; 16_000].into()],
            source: "tuxpaint-stamps-default".into(),
            licence: "GPL-2".into(),
        }
    }

    #[test]
    fn selection_merges_real_pack_under_its_own_prefix() {
        let embedded = SoundLibrary::embedded();
        let bank_name = embedded.entries()[0].name.clone();
        let pack = || vec![recorded(&bank_name, SoundSplit::Train), recorded("cow", SoundSplit::Test)];
        let both = SoundLibrary::select(SoundSelection::Both, pack());
        assert_eq!(both.entries().len(), embedded.entries().len() + 2);
        // Same bare name in the bank and the pack: two entries, no collision.
        assert!(both.find(&bank_name).is_some());
        let real = both.find(&format!("real/{bank_name}")).unwrap();
        assert_eq!(both.train_class_id(real), Some(embedded.train_class_count()));
        assert_eq!(both.variant_count(real), 2);
        assert_eq!(both.clip(real, 3, 16_000).unwrap()[0], -0.25, "variant taken modulo the count");

        let only = SoundLibrary::select(SoundSelection::Real, pack());
        assert_eq!(only.entries().len(), 2);
        assert_eq!(only.train_class_count(), 1);
        assert!(only.find(&bank_name).is_none() && only.find("real/cow").is_some());
        let plain = SoundLibrary::select(SoundSelection::Embedded, pack());
        assert_eq!(plain.entries(), embedded.entries());
        assert_eq!("both".parse::<SoundSelection>(), Ok(SoundSelection::Both));
        assert!("all".parse::<SoundSelection>().is_err());
    }
}

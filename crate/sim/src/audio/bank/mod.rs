//! The embedded sound bank: 102 procedurally synthesised sound categories, each with several
//! variants, split into heard (train) and unheard (val / test) categories like SoundSpaces'
//! `1s_all` pool (73 / 11 / 18).
//!
//! Why procedural: the recorded pools a user may have (SoundSpaces' `1s_all`, Debian sound packages)
//! cannot be committed, and the browser build cannot fetch them. A synthesised bank is always there,
//! costs nothing to ship, and is bit-identical natively and in wasm32 (`libm` for every
//! transcendental function, the crate's own [`Pcg32`], no clocks, no threads, no filesystem).
//!
//! Every clip is exactly one second of mono `f32` at the requested rate, peak-normalised to
//! [`CLIP_PEAK`], with 5 ms fades. Generators keep their content below [`CONTENT_LIMIT_HZ`] and the
//! output passes a 7 kHz lowpass, so a clip rendered at 16 kHz and at 44.1 kHz sounds alike.
//!
//! Splits are held out by **cluster** (near-synonyms share one, e.g. all sirens), so an "unheard"
//! test sound never has a near-twin among the training sounds. The assignment is the fixed table in
//! `recipes/mod.rs`; every family has training categories.
//!
//! This module holds the public types ([`SoundBank`], [`SoundCategory`], [`SoundFamily`],
//! [`SoundSplit`]) and renders one clip; `synth` is the synthesis engine and its DSP kit, and
//! `recipes` has one module per sound family and the table.

use serde::{Deserialize, Serialize};

use crate::digest::Fnv1a;
use crate::rng::Pcg32;

use recipes::{Entry, TABLE};
use synth::{finish, Noise, Synth};

mod recipes;
mod synth;

/// Sample rate of the MP3D-style simulator and the default for clips.
pub const DEFAULT_SAMPLE_RATE_HZ: u32 = 16_000;
/// How many distinct variants each category has (variant ids are taken modulo this).
pub const VARIANTS_PER_CATEGORY: u32 = 8;
/// Peak amplitude of every clip.
pub const CLIP_PEAK: f32 = 0.9;
/// Generators keep tonal content below this, so that 16 kHz and 44.1 kHz renderings agree.
pub const CONTENT_LIMIT_HZ: f32 = 7_500.0;

/// Which part of the SoundSpaces-style split a category belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SoundSplit {
    /// Heard sounds: used in training and in the "heard" evaluation.
    Train,
    /// Unheard sounds for model selection (`val_multiple_unheard`).
    Val,
    /// Unheard sounds for reporting (`test_multiple_unheard`).
    Test,
}

impl SoundSplit {
    /// The name used in files and on the command line (the serde name): `train`, `val`, `test`.
    pub fn name(self) -> &'static str {
        match self {
            SoundSplit::Train => "train",
            SoundSplit::Val => "val",
            SoundSplit::Test => "test",
        }
    }

    /// The split called `name` ([`SoundSplit::name`]), `None` for anything else.
    pub fn from_name(name: &str) -> Option<SoundSplit> {
        [SoundSplit::Train, SoundSplit::Val, SoundSplit::Test].into_iter().find(|s| s.name() == name)
    }
}

/// Coarse kind of sound; every family has training categories.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SoundFamily {
    Instrument,
    Percussion,
    Alarm,
    Engine,
    Water,
    Impact,
    Noise,
    Voice,
    Animal,
    Click,
    Tone,
}

impl SoundFamily {
    pub const ALL: [SoundFamily; 11] = [
        SoundFamily::Instrument,
        SoundFamily::Percussion,
        SoundFamily::Alarm,
        SoundFamily::Engine,
        SoundFamily::Water,
        SoundFamily::Impact,
        SoundFamily::Noise,
        SoundFamily::Voice,
        SoundFamily::Animal,
        SoundFamily::Click,
        SoundFamily::Tone,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            SoundFamily::Instrument => "instrument",
            SoundFamily::Percussion => "percussion",
            SoundFamily::Alarm => "alarm",
            SoundFamily::Engine => "engine",
            SoundFamily::Water => "water",
            SoundFamily::Impact => "impact",
            SoundFamily::Noise => "noise",
            SoundFamily::Voice => "voice",
            SoundFamily::Animal => "animal",
            SoundFamily::Click => "click",
            SoundFamily::Tone => "tone",
        }
    }
}

/// Metadata of one sound category.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct SoundCategory {
    /// Unique snake_case name, e.g. `siren_wail`.
    pub name: &'static str,
    pub family: SoundFamily,
    /// Near-synonyms share a cluster; splits never cut through one.
    pub cluster: &'static str,
    pub split: SoundSplit,
}

/// The embedded procedural bank. Creating it is cheap (metadata only); clips are synthesised on
/// demand by [`SoundBank::clip`].
#[derive(Clone, Debug)]
pub struct SoundBank {
    categories: Vec<SoundCategory>,
    /// Dense classifier id per category, `None` outside the training split.
    train_ids: Vec<Option<u32>>,
    train_count: u32,
}

impl Default for SoundBank {
    fn default() -> Self {
        SoundBank::embedded()
    }
}

impl SoundBank {
    /// The built-in bank of [`TABLE`]'s categories.
    pub fn embedded() -> SoundBank {
        let categories: Vec<SoundCategory> = TABLE
            .iter()
            .map(|e| SoundCategory { name: e.name, family: e.family, cluster: e.cluster, split: e.split })
            .collect();
        let mut train_count = 0;
        let train_ids = categories
            .iter()
            .map(|c| {
                (c.split == SoundSplit::Train).then(|| {
                    train_count += 1;
                    train_count - 1
                })
            })
            .collect();
        SoundBank { categories, train_ids, train_count }
    }

    pub fn categories(&self) -> &[SoundCategory] {
        &self.categories
    }

    /// Number of categories.
    pub fn len(&self) -> u32 {
        self.categories.len() as u32
    }

    pub fn is_empty(&self) -> bool {
        self.categories.is_empty()
    }

    pub fn get(&self, category_index: u32) -> Option<&SoundCategory> {
        self.categories.get(category_index as usize)
    }

    /// Index of the category called `name`.
    pub fn find(&self, name: &str) -> Option<u32> {
        self.categories.iter().position(|c| c.name == name).map(|i| i as u32)
    }

    /// Indices of the categories in `split`, in table order.
    pub fn in_split(&self, split: SoundSplit) -> Vec<u32> {
        (0..self.len()).filter(|&i| self.categories[i as usize].split == split).collect()
    }

    /// Dense id among the training categories (0..[`Self::train_class_count`]), the target of the
    /// SA² sound classifier; `None` for val/test categories and unknown indices.
    pub fn train_class_id(&self, category_index: u32) -> Option<u32> {
        self.train_ids.get(category_index as usize).copied().flatten()
    }

    /// Number of training categories (the classifier's output size).
    pub fn train_class_count(&self) -> u32 {
        self.train_count
    }

    pub fn variants_per_category(&self) -> u32 {
        VARIANTS_PER_CATEGORY
    }

    /// One second of mono audio at `sample_rate_hz` (`sample_rate_hz` samples), deterministic from
    /// (category, variant, rate). `variant` is taken modulo [`Self::variants_per_category`].
    ///
    /// # Panics
    /// If `category_index` is out of range (check with [`Self::get`]).
    pub fn clip(&self, category_index: u32, variant: u32, sample_rate_hz: u32) -> Vec<f32> {
        let entry = TABLE
            .get(category_index as usize)
            .unwrap_or_else(|| panic!("sound category {category_index} out of range 0..{}", TABLE.len()));
        render(entry, variant % VARIANTS_PER_CATEGORY, sample_rate_hz)
    }
}

/// FNV-1a digest over every category's name and one clip (variant `index % variants`) at
/// `sample_rate_hz`. Compared with a committed value natively and in wasm32 to prove the bank is
/// bit-identical across targets.
pub fn bank_digest(sample_rate_hz: u32) -> u64 {
    let bank = SoundBank::embedded();
    let mut h = Fnv1a::default();
    for i in 0..bank.len() {
        h.bytes(bank.categories[i as usize].name.as_bytes());
        h.f32s(&bank.clip(i, i % VARIANTS_PER_CATEGORY, sample_rate_hz));
    }
    h.finish()
}

/// One clip of `entry`: its recipe on a fresh [`Synth`], then [`finish`].
fn render(entry: &Entry, variant: u32, sample_rate_hz: u32) -> Vec<f32> {
    // Seeded from the name, not the table position, so reordering the table keeps every sound.
    let seed = Fnv1a::of(entry.name.as_bytes());
    let sr = sample_rate_hz as f32;
    let mut s = Synth {
        sr,
        out: vec![0.0; sample_rate_hz as usize],
        rng: Pcg32::new(seed, u64::from(variant)),
        noise: Noise::new(Pcg32::new(seed, u64::from(variant) | 1 << 40), sr),
    };
    if s.out.is_empty() {
        return s.out;
    }
    (entry.synth)(&mut s);
    finish(&mut s.out, s.sr);
    s.out
}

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
//! test sound never has a near-twin among the training sounds. The assignment is the fixed table at
//! the end of this file; every family has training categories.

use core::f32::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

use crate::digest::Fnv1a;
use crate::rng::Pcg32;

/// Sample rate of the MP3D-style simulator and the default for clips.
pub const DEFAULT_SAMPLE_RATE_HZ: u32 = 16_000;
/// How many distinct variants each category has (variant ids are taken modulo this).
pub const VARIANTS_PER_CATEGORY: u32 = 8;
/// Peak amplitude of every clip.
pub const CLIP_PEAK: f32 = 0.9;
/// Generators keep tonal content below this, so that 16 kHz and 44.1 kHz renderings agree.
pub const CONTENT_LIMIT_HZ: f32 = 7_500.0;
/// Cut-off of the final lowpass every clip passes through.
const OUTPUT_LOWPASS_HZ: f32 = 7_000.0;
/// Fade-in and fade-out length, to avoid clicks at the clip edges.
const FADE_S: f32 = 0.005;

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

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

struct Entry {
    name: &'static str,
    family: SoundFamily,
    cluster: &'static str,
    split: SoundSplit,
    synth: fn(&mut Synth),
}

fn render(entry: &Entry, variant: u32, sample_rate_hz: u32) -> Vec<f32> {
    // Seeded from the name, not the table position, so reordering the table keeps every sound.
    let mut name_hash = Fnv1a::default();
    name_hash.bytes(entry.name.as_bytes());
    let seed = name_hash.finish();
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

/// DC blocker, 4th-order Butterworth lowpass, fades and peak normalisation.
fn finish(out: &mut [f32], sr: f32) {
    let mut dc = OnePole::lowpass(20.0, sr);
    let fc = OUTPUT_LOWPASS_HZ.min(0.45 * sr);
    let mut lp1 = Biquad::lowpass(fc, 0.5412, sr);
    let mut lp2 = Biquad::lowpass(fc, 1.3066, sr);
    for y in out.iter_mut() {
        let x = *y - dc.tick(*y);
        *y = lp2.tick(lp1.tick(x));
    }
    let n = out.len();
    let fade = ((FADE_S * sr) as usize).clamp(1, n / 2 + 1);
    for k in 0..fade.min(n) {
        let g = 0.5 - 0.5 * libm::cosf(PI * k as f32 / fade as f32);
        out[k] *= g;
        out[n - 1 - k] *= g;
    }
    let peak = out.iter().fold(0.0f32, |m, &y| m.max(y.abs()));
    if peak > 0.0 && peak.is_finite() {
        let g = CLIP_PEAK / peak;
        for y in out.iter_mut() {
            *y *= g;
        }
    }
}

/// Synthesis context of one clip: the output buffer, its rate and the variant's generator.
struct Synth {
    sr: f32,
    out: Vec<f32>,
    /// Parameter draws. Kept apart from the per-sample noise so that a variant's parameters do
    /// not depend on the sample rate.
    rng: Pcg32,
    noise: Noise,
}

/// Per-sample noise. [`Noise::white`] has a fixed power per Hz (its variance grows with the
/// rate), so a filtered noise band is equally loud at 16 kHz and at 44.1 kHz.
struct Noise {
    rng: Pcg32,
    gain: f32,
}

impl Noise {
    fn new(rng: Pcg32, sr: f32) -> Self {
        Noise { rng, gain: libm::sqrtf(sr / DEFAULT_SAMPLE_RATE_HZ as f32) }
    }
    /// Uniform in `[-1, 1)` at every rate.
    fn uniform(&mut self) -> f32 {
        self.rng.next_f32() * 2.0 - 1.0
    }
    /// White noise with the power density that [`Self::uniform`] has at 16 kHz.
    fn white(&mut self) -> f32 {
        self.gain * self.uniform()
    }
    fn next_f32(&mut self) -> f32 {
        self.rng.next_f32()
    }
    fn chance(&mut self, p: f32) -> bool {
        self.rng.chance(p)
    }
}

fn sample_index(t: f32, sr: f32) -> usize {
    if t <= 0.0 {
        0
    } else {
        (t * sr) as usize
    }
}

impl Synth {
    /// Highest frequency a generator may produce at this rate.
    fn limit(&self) -> f32 {
        CONTENT_LIMIT_HZ.min(0.45 * self.sr)
    }
    fn r(&mut self, lo: f32, hi: f32) -> f32 {
        self.rng.range_f32(lo, hi)
    }
    /// Log-uniform in `[lo, hi)`: the natural distribution for frequencies and rates.
    fn rlog(&mut self, lo: f32, hi: f32) -> f32 {
        lo * libm::powf(hi / lo, self.rng.next_f32())
    }
    fn ri(&mut self, lo: u32, hi: u32) -> u32 {
        self.rng.range_u32(lo, hi)
    }
    fn chance(&mut self, p: f32) -> bool {
        self.rng.chance(p)
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.rng.below(xs.len() as u32) as usize]
    }

    /// Adds `f(t, rng)` for local time `t` in `[0, dur)` seconds, starting at `t0` seconds.
    fn add(&mut self, t0: f32, dur: f32, mut f: impl FnMut(f32, &mut Noise) -> f32) {
        let sr = self.sr;
        let n = self.out.len();
        let start = sample_index(t0, sr).min(n);
        let end = sample_index(t0 + dur, sr).min(n);
        let rng = &mut self.noise;
        for (k, y) in self.out[start..end].iter_mut().enumerate() {
            *y += f(k as f32 / sr, rng);
        }
    }

    /// Adds `f(t, rng)` over the whole clip.
    fn fill(&mut self, f: impl FnMut(f32, &mut Noise) -> f32) {
        self.add(0.0, 1.0, f);
    }

    /// Mixes a rendered buffer in at `t0` seconds.
    fn mix(&mut self, t0: f32, buf: &[f32], gain: f32) {
        let start = sample_index(t0, self.sr).min(self.out.len());
        for (y, &x) in self.out[start..].iter_mut().zip(buf) {
            *y += gain * x;
        }
    }

    /// Applies `f` to the samples in `[t0, t0 + dur)`, e.g. a saturation.
    fn shape(&mut self, t0: f32, dur: f32, f: impl Fn(f32) -> f32) {
        let n = self.out.len();
        let start = sample_index(t0, self.sr).min(n);
        let end = sample_index(t0 + dur, self.sr).min(n);
        for y in &mut self.out[start..end] {
            *y = f(*y);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// DSP kit (all f32, libm only)
// ---------------------------------------------------------------------------------------------

fn white(noise: &mut Noise) -> f32 {
    noise.white()
}

fn sin_turns(p: f32) -> f32 {
    libm::sinf(TAU * p)
}

/// `f` moved by `st` semitones.
fn semi(f: f32, st: f32) -> f32 {
    f * libm::exp2f(st / 12.0)
}

fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

fn lerp(a: f32, b: f32, u: f32) -> f32 {
    a + (b - a) * u
}

/// Linear attack over `att` seconds, then exponential decay with time constant `tau`.
fn ad(t: f32, att: f32, tau: f32) -> f32 {
    if t < att {
        t / att
    } else {
        libm::expf(-(t - att) / tau)
    }
}

/// A gate of `dur` seconds with linear ramps `att` and `rel` inside it.
fn gate(t: f32, dur: f32, att: f32, rel: f32) -> f32 {
    if t < 0.0 || t >= dur {
        0.0
    } else {
        (t / att).min((dur - t) / rel).min(1.0)
    }
}

/// A raised-sine bump over `[0, dur)`: smooth notes and chirps without clicks.
fn bump(t: f32, dur: f32) -> f32 {
    if t < 0.0 || t >= dur {
        0.0
    } else {
        let s = libm::sinf(PI * t / dur);
        s * s
    }
}

/// Phase accumulator in turns.
#[derive(Clone, Copy, Default)]
struct Phasor {
    p: f32,
}

impl Phasor {
    fn at(p: f32) -> Self {
        Phasor { p }
    }
    /// The current phase; then advances by `freq / sr`.
    fn tick(&mut self, freq: f32, sr: f32) -> f32 {
        let p = self.p;
        self.p += freq / sr;
        if !(0.0..1.0).contains(&self.p) {
            self.p -= libm::floorf(self.p);
        }
        p
    }
    /// Like [`Self::tick`], also telling whether the phase wrapped (a period started).
    fn tick_wrap(&mut self, freq: f32, sr: f32) -> (f32, bool) {
        let before = self.p;
        let p = self.tick(freq, sr);
        (p, self.p < before)
    }
}

fn poly_blep(p: f32, dt: f32) -> f32 {
    if p < dt {
        let x = p / dt;
        x + x - x * x - 1.0
    } else if p > 1.0 - dt {
        let x = (p - 1.0) / dt;
        x * x + x + x + 1.0
    } else {
        0.0
    }
}

/// Band-limited (PolyBLEP) sawtooth in `[-1, 1]`: a cheap rich source for voices and buzzes.
fn saw(p: f32, freq: f32, sr: f32) -> f32 {
    let dt = (freq / sr).min(0.5);
    2.0 * p - 1.0 - poly_blep(p, dt)
}

/// Sum of harmonics `k = 1..=amps.len()` of phase `p` (turns) and fundamental `f0` by the
/// Chebyshev recursion (one `sinf`/`cosf` per sample); partials near `limit` fade out so nothing
/// folds over Nyquist.
fn harmonics(p: f32, f0: f32, amps: &[f32], limit: f32) -> f32 {
    let th = TAU * p;
    let c2 = 2.0 * libm::cosf(th);
    let (mut prev, mut cur) = (0.0f32, libm::sinf(th));
    let fade_start = 0.8 * limit;
    let mut f = f0;
    let mut sum = 0.0;
    for &a in amps {
        if f >= limit {
            break;
        }
        let g = if f > fade_start { (limit - f) / (limit - fade_start) } else { 1.0 };
        sum += a * g * cur;
        let next = c2 * cur - prev;
        prev = cur;
        cur = next;
        f += f0;
    }
    sum
}

/// `n` harmonic amplitudes `1 / k^tilt`.
fn tilt(n: usize, tilt: f32) -> Vec<f32> {
    (1..=n).map(|k| libm::powf(k as f32, -tilt)).collect()
}

/// Odd harmonics only (clarinet, square-ish alarms), `1 / k^tilt`.
fn odd(n: usize, tilt: f32) -> Vec<f32> {
    (1..=n).map(|k| if k % 2 == 1 { libm::powf(k as f32, -tilt) } else { 0.0 }).collect()
}

/// One-pole lowpass `y += (1 - a)(x - y)`, its cut-off given in Hz so it is rate independent.
#[derive(Clone, Copy)]
struct OnePole {
    a: f32,
    y: f32,
}

impl OnePole {
    fn lowpass(f: f32, sr: f32) -> Self {
        OnePole { a: libm::expf(-TAU * f.min(0.45 * sr) / sr), y: 0.0 }
    }
    fn tick(&mut self, x: f32) -> f32 {
        self.y = x + self.a * (self.y - x);
        self.y
    }
}

/// RBJ cookbook biquad, direct form I (its state survives coefficient changes).
#[derive(Clone, Copy, Default)]
struct Biquad {
    b0: f32,
    b1: f32,
    b2: f32,
    a1: f32,
    a2: f32,
    x1: f32,
    x2: f32,
    y1: f32,
    y2: f32,
}

fn rbj(f: f32, q: f32, sr: f32) -> (f32, f32) {
    let w = TAU * f.clamp(1.0, 0.49 * sr) / sr;
    (libm::cosf(w), libm::sinf(w) / (2.0 * q.max(0.05)))
}

impl Biquad {
    fn lowpass(f: f32, q: f32, sr: f32) -> Self {
        let mut b = Biquad::default();
        b.set_lowpass(f, q, sr);
        b
    }
    fn highpass(f: f32, q: f32, sr: f32) -> Self {
        let mut b = Biquad::default();
        b.set_highpass(f, q, sr);
        b
    }
    fn bandpass(f: f32, q: f32, sr: f32) -> Self {
        let mut b = Biquad::default();
        b.set_bandpass(f, q, sr);
        b
    }
    fn set(&mut self, b: [f32; 3], a0: f32, a1: f32, a2: f32) {
        self.b0 = b[0] / a0;
        self.b1 = b[1] / a0;
        self.b2 = b[2] / a0;
        self.a1 = a1 / a0;
        self.a2 = a2 / a0;
    }
    fn set_lowpass(&mut self, f: f32, q: f32, sr: f32) {
        let (c, al) = rbj(f, q, sr);
        self.set([(1.0 - c) / 2.0, 1.0 - c, (1.0 - c) / 2.0], 1.0 + al, -2.0 * c, 1.0 - al);
    }
    fn set_highpass(&mut self, f: f32, q: f32, sr: f32) {
        let (c, al) = rbj(f, q, sr);
        self.set([(1.0 + c) / 2.0, -(1.0 + c), (1.0 + c) / 2.0], 1.0 + al, -2.0 * c, 1.0 - al);
    }
    /// Bandpass with 0 dB gain at the centre.
    fn set_bandpass(&mut self, f: f32, q: f32, sr: f32) {
        let (c, al) = rbj(f, q, sr);
        self.set([al, 0.0, -al], 1.0 + al, -2.0 * c, 1.0 - al);
    }
    fn tick(&mut self, x: f32) -> f32 {
        let y = self.b0 * x + self.b1 * self.x1 + self.b2 * self.x2 - self.a1 * self.y1 - self.a2 * self.y2;
        self.x2 = self.x1;
        self.x1 = x;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }
}

/// A two-pole resonator: one vibration mode of a struck object. Its unit-impulse response is
/// `amp · e^(-t/tau) · sin(2π f t)`.
#[derive(Clone, Copy)]
struct Mode {
    c: f32,
    r2: f32,
    g: f32,
    y1: f32,
    y2: f32,
}

impl Mode {
    fn new(freq: f32, tau: f32, amp: f32, sr: f32) -> Self {
        let w = TAU * freq.clamp(1.0, 0.49 * sr) / sr;
        let r = libm::expf(-1.0 / (tau * sr));
        Mode { c: 2.0 * r * libm::cosf(w), r2: r * r, g: amp * libm::sinf(w), y1: 0.0, y2: 0.0 }
    }
    fn tick(&mut self, x: f32) -> f32 {
        let y = self.g * x + self.c * self.y1 - self.r2 * self.y2;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }
}

/// Pink noise: Paul Kellet's three-pole filter with its poles placed in Hz, so the spectrum does not
/// depend on the sample rate.
struct Pink {
    p: [f32; 3],
    g: [f32; 3],
    b: [f32; 3],
}

impl Pink {
    fn new(sr: f32) -> Self {
        const P44: [f32; 3] = [0.99765, 0.963, 0.57];
        const G44: [f32; 3] = [0.099046, 0.2965164, 1.052691];
        let mut p = [0.0; 3];
        let mut g = [0.0; 3];
        for i in 0..3 {
            let f = -libm::logf(P44[i]) * 44_100.0 / TAU;
            p[i] = libm::expf(-TAU * f.min(0.45 * sr) / sr);
            g[i] = G44[i] * (1.0 - p[i]) / (1.0 - P44[i]);
        }
        Pink { p, g, b: [0.0; 3] }
    }
    fn tick(&mut self, noise: &mut Noise) -> f32 {
        let w = noise.white();
        let mut sum = 0.1848 * w;
        for ((b, p), g) in self.b.iter_mut().zip(self.p).zip(self.g) {
            *b = p * *b + g * w;
            sum += *b;
        }
        0.25 * sum
    }
}

/// Brown (red) noise: white noise through a one-pole lowpass at `corner` Hz, scaled to unit variance.
struct Brown {
    lp: OnePole,
    gain: f32,
}

impl Brown {
    fn new(corner: f32, sr: f32) -> Self {
        let lp = OnePole::lowpass(corner, sr);
        let gain = libm::sqrtf(3.0 * (1.0 + lp.a) / (1.0 - lp.a));
        Brown { lp, gain }
    }
    /// Uses rate-independent [`Noise::uniform`]: the unit-variance scaling already makes the
    /// (low-frequency) spectrum the same at every rate.
    fn tick(&mut self, noise: &mut Noise) -> f32 {
        self.gain * self.lp.tick(noise.uniform())
    }
}

/// Smoothly interpolated random values in `[-1, 1]`, about `rate` new values a second: gusts,
/// flicker, drifting pitch.
struct Wobble {
    rate: f32,
    phase: f32,
    a: f32,
    b: f32,
}

impl Wobble {
    fn new(rate: f32, rng: &mut Pcg32) -> Self {
        let mut u = || rng.next_f32() * 2.0 - 1.0;
        Wobble { rate, phase: 0.5 + 0.5 * u(), a: u(), b: u() }
    }
    fn tick(&mut self, sr: f32, noise: &mut Noise) -> f32 {
        self.phase += self.rate / sr;
        if self.phase >= 1.0 {
            self.phase -= libm::floorf(self.phase);
            self.a = self.b;
            self.b = noise.uniform();
        }
        lerp(self.a, self.b, smoothstep(self.phase))
    }
}

/// How a struck object is excited; each shape has unit area, so low modes ring at their nominal
/// amplitude whatever the rate. (No noise bursts: a mode's response to one has a random amplitude,
/// which would differ between sample rates.)
#[derive(Clone, Copy)]
enum Exc {
    /// A single-sample impulse: hard, bright strike.
    Click,
    /// A one-pole lowpassed impulse with this cut-off in Hz: a soft mallet, knuckle or heel.
    Soft(f32),
}

impl Exc {
    fn len(self, sr: f32) -> usize {
        match self {
            Exc::Click => 1,
            Exc::Soft(fc) => ((6.9 * sr / (TAU * fc.min(0.45 * sr))) as usize).max(1),
        }
    }
    fn sample(self, k: usize, sr: f32) -> f32 {
        match self {
            Exc::Click => {
                if k == 0 {
                    1.0
                } else {
                    0.0
                }
            }
            Exc::Soft(fc) => {
                let a = libm::expf(-TAU * fc.min(0.45 * sr) / sr);
                (1.0 - a) * libm::powf(a, k as f32)
            }
        }
    }
}

/// A modal object `(freq, amp, tau)` struck at each `(time, strength)` hit. The object is linear, so
/// all hits share one resonator bank.
fn resonate(s: &mut Synth, modes: &[(f32, f32, f32)], hits: &[(f32, f32)], exc: Exc) {
    let sr = s.sr;
    let limit = s.limit();
    let mut bank: Vec<Mode> =
        modes.iter().filter(|m| m.0 < limit).map(|&(f, a, tau)| Mode::new(f, tau, a, sr)).collect();
    if bank.is_empty() || hits.is_empty() {
        return;
    }
    let tau_max = modes.iter().fold(0.0f32, |m, x| m.max(x.2));
    let len = exc.len(sr);
    let mut starts: Vec<(usize, f32)> = hits.iter().map(|&(t, a)| (sample_index(t, sr), a)).collect();
    starts.sort_by_key(|h| h.0);
    let n = s.out.len();
    let first = starts[0].0.min(n);
    let last = starts[starts.len() - 1].0;
    let end = (last + len + (7.0 * tau_max * sr) as usize).min(n);
    let mut active = 0;
    for i in first..end {
        while active < starts.len() && starts[active].0 + len <= i {
            active += 1;
        }
        let mut x = 0.0;
        for &(h, a) in &starts[active..] {
            if h > i {
                break;
            }
            x += a * exc.sample(i - h, sr);
        }
        let mut y = 0.0;
        for m in bank.iter_mut() {
            y += m.tick(x);
        }
        s.out[i] += y;
    }
}

/// Like [`resonate`] for one hit.
fn strike(s: &mut Synth, t0: f32, modes: &[(f32, f32, f32)], exc: Exc, amp: f32) {
    resonate(s, modes, &[(t0, amp)], exc);
}

/// A noise burst through `filter`: attack `att`, exponential decay `tau`.
fn noise_burst(s: &mut Synth, t0: f32, mut filter: Biquad, att: f32, tau: f32, amp: f32) {
    s.add(t0, att + 7.0 * tau, |t, rng| amp * ad(t, att, tau) * filter.tick(white(rng)));
}

// ---------------------------------------------------------------------------------------------
// Instruments
// ---------------------------------------------------------------------------------------------

const MAJOR: [f32; 8] = [0.0, 2.0, 4.0, 5.0, 7.0, 9.0, 11.0, 12.0];
const PENTATONIC: [f32; 8] = [0.0, 2.0, 4.0, 7.0, 9.0, 12.0, 14.0, 16.0];

/// First-order lowpass `k (1 + b z⁻¹) / (1 − a z⁻¹)` with unity DC gain whose magnitude follows
/// the analog one-pole `1 / sqrt(1 + (f / fc)²)` up to ~0.4 × the rate. In a Karplus–Strong loop
/// the response compounds on every pass, so a pole-only filter (too bright near Nyquist) or a
/// bilinear one (too dark) would make a string sound different at 16 kHz and at 44.1 kHz.
struct LoopFilter {
    k: f32,
    b: f32,
    a: f32,
    x1: f32,
    y1: f32,
}

impl LoopFilter {
    fn new(fc: f32, sr: f32) -> Self {
        let fc = fc.min(0.4 * sr);
        let gain2 = |a: f32, b: f32, f: f32| {
            let c = libm::cosf(TAU * f / sr);
            let k = (1.0 - a) / (1.0 + b);
            k * k * (1.0 + b * b + 2.0 * b * c) / (1.0 + a * a - 2.0 * a * c)
        };
        let c0 = libm::cosf(TAU * fc / sr);
        let mut best = (f32::INFINITY, 0.0, 0.0);
        for step in 0..=20 {
            let b = step as f32 / 20.0;
            // The pole that puts the -3 dB point at `fc` for this zero: a quadratic in `a`.
            let big_b = 1.0 + b * b + 2.0 * b * c0;
            let big_c = 0.5 * (1.0 + b) * (1.0 + b);
            let (p, q) = (big_b - big_c, big_b - big_c * c0);
            if p <= 1e-9 {
                continue;
            }
            let disc = q * q - p * p;
            if disc < 0.0 {
                continue;
            }
            let a = (q - libm::sqrtf(disc)) / p;
            if !(0.0..1.0).contains(&a) {
                continue;
            }
            let mut err = 0.0;
            for m in [0.5, 1.5, 2.0, 2.5, 3.0] {
                let f = m * fc;
                if f < 0.45 * sr {
                    let want = 1.0 / (1.0 + m * m);
                    let d = libm::logf(gain2(a, b, f) / want);
                    err += d * d;
                }
            }
            if err < best.0 {
                best = (err, a, b);
            }
        }
        let (_, a, b) = best;
        LoopFilter { k: (1.0 - a) / (1.0 + b), b, a, x1: 0.0, y1: 0.0 }
    }
    /// Group delay at DC in samples.
    fn delay(&self) -> f32 {
        self.a / (1.0 - self.a) + self.b / (1.0 + self.b)
    }
    fn tick(&mut self, x: f32) -> f32 {
        let y = self.k * (x + self.b * self.x1) + self.a * self.y1;
        self.x1 = x;
        self.y1 = y;
        y
    }
}

/// Karplus–Strong plucked string: a noise burst circulating in a one-period delay line with a
/// lowpass in the loop, so high partials die first as on a real string. The fractional part of the
/// period is a first-order Thiran allpass (flat magnitude), so brightness does not depend on the
/// sample rate as it would with linear interpolation.
fn pluck(s: &mut Synth, t0: f32, f: f32, bright: f32, t60: f32, amp: f32) {
    let sr = s.sr;
    let f = f.clamp(20.0, 0.2 * sr);
    let mut lp = LoopFilter::new(bright, sr);
    // The loop filter delays the low partials; compensate the tuning.
    let period = (sr / f - lp.delay()).max(2.0);
    let d = (libm::floorf(period - 0.5) as usize).max(1);
    let frac = period - d as f32;
    let c = (1.0 - frac) / (1.0 + frac);
    let len = d + 1;
    // The string starts displaced as a triangle peaking at the pluck point (harmonic k has
    // amplitude ~ sin(π k β) / k²), softened by the finger. Deterministic rather than a noise burst,
    // so that the partials' amplitudes are the same at every rate.
    let beta = s.r(0.1, 0.3);
    let mut line = vec![0.0f32; len];
    let mut exc = LoopFilter::new(bright, sr);
    for pass in 0..2 {
        for (j, v) in line.iter_mut().enumerate() {
            let u = j as f32 / len as f32;
            let x = exc.tick(if u < beta { u / beta } else { (1.0 - u) / (1.0 - beta) });
            if pass == 1 {
                *v = x;
            }
        }
    }
    let mean = line.iter().sum::<f32>() / len as f32;
    line.iter_mut().for_each(|v| *v -= mean);
    let g = libm::powf(0.001, 1.0 / (f * t60));
    let mut w = 0usize;
    let (mut ap, mut prev) = (0.0f32, 0.0f32);
    s.add(t0, 1.0, |_, _| {
        // `line[w]` holds the output of `d` samples ago.
        let v = line[w];
        ap = c * v + prev - c * ap;
        prev = v;
        let y = g * lp.tick(ap);
        line[w] = y;
        w = (w + 1) % len;
        amp * y
    });
}

fn guitar_pluck(s: &mut Synth) {
    let root = s.rlog(110.0, 220.0);
    let bright = s.r(2500.0, 4000.0);
    let chord = if s.chance(0.5) { [0.0, 7.0, 12.0, 16.0, 19.0] } else { [0.0, 7.0, 12.0, 15.0, 19.0] };
    let notes = s.ri(3, 5);
    let step = 0.85 / notes as f32;
    for k in 0..notes {
        let t0 = k as f32 * step + s.r(0.0, 0.03);
        let t60 = s.r(1.0, 2.0);
        pluck(s, t0, semi(root, chord[k as usize]), bright, t60, 1.0);
    }
}

fn bass_pluck(s: &mut Synth) {
    let root = s.rlog(41.0, 70.0);
    let bright = s.r(600.0, 1000.0);
    let second = s.pick(&[5.0, 7.0, 12.0, -5.0]);
    let t1 = s.r(0.4, 0.55);
    pluck(s, 0.01, root, bright, 2.5, 1.0);
    pluck(s, t1, semi(root, second), bright, 2.5, 1.0);
}

fn harp_arpeggio(s: &mut Synth) {
    let root = s.rlog(220.0, 400.0);
    let notes = s.ri(6, 9);
    let step = s.r(0.08, 0.11);
    let bright = s.r(3000.0, 5000.0);
    for k in 0..notes {
        let deg = PENTATONIC[k as usize % 8] + if k >= 8 { 12.0 } else { 0.0 };
        let amp = s.r(0.7, 1.0);
        pluck(s, 0.01 + k as f32 * step, semi(root, deg), bright, 1.2, amp);
    }
}

/// Chowning FM bell: inharmonic sidebands from a 1 : 1.4 ratio whose index decays with the tone.
fn fm_bell(s: &mut Synth, t0: f32, fc: f32, ratio: f32, index: f32, tau: f32, amp: f32) {
    let sr = s.sr;
    let fm = fc * ratio;
    let index = index.min(((s.limit() - fc) / fm - 2.0).max(0.5));
    let (mut pc, mut pm) = (Phasor::default(), Phasor::default());
    s.add(t0, 1.0, |t, _| {
        let e = ad(t, 0.002, tau);
        let i = index * libm::expf(-t / (0.6 * tau));
        amp * e * libm::sinf(TAU * pc.tick(fc, sr) + i * sin_turns(pm.tick(fm, sr)))
    });
}

fn bell_fm(s: &mut Synth) {
    let fc = s.rlog(500.0, 900.0);
    let index = s.r(3.0, 5.0);
    let tau = s.r(0.4, 0.7);
    fm_bell(s, 0.01, fc, 1.4, index, tau, 1.0);
    if s.chance(0.6) {
        let t1 = s.r(0.45, 0.6);
        fm_bell(s, t1, fc, 1.4, index, tau, 0.8);
    }
}

fn church_bell(s: &mut Synth) {
    let f = s.rlog(200.0, 330.0);
    // Hum, prime, tierce, quint, nominal and upper partials of a tuned bell.
    const PARTIALS: [(f32, f32, f32); 9] = [
        (0.5, 0.6, 2.0),
        (1.0, 1.0, 1.2),
        (1.19, 0.6, 0.9),
        (1.5, 0.4, 0.7),
        (2.0, 0.8, 0.6),
        (2.5, 0.3, 0.4),
        (2.66, 0.3, 0.35),
        (3.0, 0.25, 0.3),
        (4.2, 0.2, 0.2),
    ];
    let beat = s.r(1.001, 1.003);
    let mut modes = Vec::new();
    for &(r, a, tau) in &PARTIALS {
        modes.push((f * r, a, tau));
        modes.push((f * r * beat, 0.5 * a, tau));
    }
    strike(s, 0.01, &modes, Exc::Soft(2500.0), 1.0);
}

fn wind_chimes(s: &mut Synth) {
    let root = s.rlog(900.0, 1400.0);
    let tubes: Vec<f32> = (0..5).map(|k| semi(root, PENTATONIC[k])).collect();
    let hits = s.ri(8, 14);
    for _ in 0..hits {
        let f = s.pick(&tubes);
        let t0 = s.r(0.0, 0.85);
        let amp = s.r(0.3, 1.0);
        strike(s, t0, &[(f, 1.0, 0.6), (f * 2.76, 0.5, 0.25), (f * 5.4, 0.25, 0.1)], Exc::Click, amp);
    }
}

fn organ_chord(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let root = s.rlog(130.0, 260.0);
    let third = if s.chance(0.5) { 4.0 } else { 3.0 };
    let freqs = [root, semi(root, third), semi(root, 7.0)];
    // Drawbars 8', 4', 2 2/3', 2', 1 3/5' and 1' as harmonics 1, 2, 3, 4, 5, 8.
    let amps = [1.0, 0.8, 0.5, 0.6, 0.2, 0.0, 0.0, 0.35];
    let leslie = s.r(5.5, 7.0);
    let mut ph = [Phasor::at(0.0), Phasor::at(0.3), Phasor::at(0.6)];
    let mut lfo = Phasor::default();
    s.fill(|t, _| {
        let am = 1.0 + 0.12 * sin_turns(lfo.tick(leslie, sr));
        let mut y = 0.0;
        for (p, &f) in ph.iter_mut().zip(&freqs) {
            y += harmonics(p.tick(f, sr), f, &amps, limit);
        }
        y * am * gate(t, 1.0, 0.02, 0.03)
    });
}

/// A bowed string: sawtooth-like harmonics, slow bow attack, delayed vibrato, bow noise and body
/// resonances (parallel bandpasses mixed with the dry string).
fn bowed(s: &mut Synth, notes: [f32; 2], body: [(f32, f32); 3]) {
    let sr = s.sr;
    let limit = s.limit();
    let amps = tilt(60, 1.0);
    let vib_rate = s.r(5.0, 6.0);
    let vib_depth = s.r(0.004, 0.007);
    let change = s.r(0.45, 0.55);
    let att = s.r(0.1, 0.2);
    let mut res: Vec<Biquad> = body.iter().map(|&(f, q)| Biquad::bandpass(f, q, sr)).collect();
    let mut bow = Biquad::bandpass(2500.0, 0.7, sr);
    let (mut ph, mut lfo) = (Phasor::default(), Phasor::default());
    s.fill(|t, rng| {
        let f = if t < change { notes[0] } else { lerp(notes[0], notes[1], smoothstep((t - change) / 0.04)) };
        let vib = vib_depth * smoothstep((t - 0.15) / 0.2) * sin_turns(lfo.tick(vib_rate, sr));
        let f = f * (1.0 + vib);
        let x = harmonics(ph.tick(f, sr), f, &amps, limit);
        let mut y = 0.4 * x;
        for r in res.iter_mut() {
            y += r.tick(x);
        }
        let env = smoothstep(t / att) * (1.0 - 0.25 * bump(t - change + 0.05, 0.1));
        env * (y + 0.05 * bow.tick(white(rng)))
    });
}

fn violin_bowed(s: &mut Synth) {
    let f = s.rlog(350.0, 700.0);
    let step = s.pick(&[2.0, 4.0, 5.0, -3.0]);
    bowed(s, [f, semi(f, step)], [(280.0, 2.0), (480.0, 3.0), (2800.0, 1.5)]);
}

fn cello_bowed(s: &mut Synth) {
    let f = s.rlog(100.0, 200.0);
    let step = s.pick(&[2.0, 4.0, 5.0, -3.0]);
    bowed(s, [f, semi(f, step)], [(110.0, 2.0), (230.0, 3.0), (1500.0, 1.5)]);
}

/// Notes on a tuned bar: one struck modal object per note.
fn bar_notes(s: &mut Synth, root: f32, ratios: &[(f32, f32, f32)], times: &[f32], scale: &[f32], exc: Exc) {
    for &t0 in times {
        let f = semi(root, s.pick(scale));
        let amp = s.r(0.6, 1.0);
        let modes: Vec<(f32, f32, f32)> = ratios.iter().map(|&(r, a, tau)| (f * r, a, tau)).collect();
        strike(s, t0, &modes, exc, amp);
    }
}

fn marimba(s: &mut Synth) {
    let root = s.rlog(200.0, 450.0);
    let notes = s.ri(4, 6);
    let step = 0.85 / notes as f32;
    let times: Vec<f32> = (0..notes).map(|k| 0.01 + k as f32 * step).collect();
    let ratios = [(1.0, 1.0, 0.45), (3.9, 0.35, 0.07), (9.2, 0.12, 0.02)];
    bar_notes(s, root, &ratios, &times, &PENTATONIC, Exc::Soft(1500.0));
}

fn xylophone(s: &mut Synth) {
    let root = s.rlog(600.0, 1100.0);
    let notes = s.ri(7, 10);
    let step = 0.9 / notes as f32;
    let times: Vec<f32> = (0..notes).map(|k| 0.01 + k as f32 * step).collect();
    let ratios = [(1.0, 1.0, 0.15), (3.0, 0.6, 0.05), (6.0, 0.25, 0.02)];
    bar_notes(s, root, &ratios, &times, &MAJOR, Exc::Soft(5000.0));
}

fn flute(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f1 = s.rlog(400.0, 900.0);
    let f2 = semi(f1, s.pick(&[2.0, 3.0, 5.0, 7.0, -2.0]));
    let change = s.r(0.45, 0.6);
    let vib_rate = s.r(4.5, 5.5);
    let amps = [1.0, 0.3, 0.12, 0.05, 0.02];
    let (mut ph, mut lfo) = (Phasor::default(), Phasor::default());
    let mut breath = Biquad::bandpass(2.0 * f1, 1.0, sr);
    let mut chiff = Biquad::bandpass(2500.0, 1.0, sr);
    s.fill(|t, rng| {
        let f = if t < change { f1 } else { f2 };
        let f = f * (1.0 + 0.006 * sin_turns(lfo.tick(vib_rate, sr)));
        let since = if t < change { t } else { t - change };
        let env = smoothstep(since / 0.08) * (1.0 - 0.5 * bump(t - change + 0.03, 0.06));
        let tone = harmonics(ph.tick(f, sr), f, &amps, limit);
        let n = white(rng);
        env * (tone + 0.25 * breath.tick(n)) + 0.4 * ad(since, 0.01, 0.02) * chiff.tick(n)
    });
}

fn clarinet(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f1 = s.rlog(147.0, 300.0);
    let f2 = semi(f1, s.pick(&[3.0, 4.0, 5.0, -2.0]));
    let change = s.r(0.5, 0.65);
    let mut amps = odd(25, 1.0);
    for (k, a) in amps.iter_mut().enumerate() {
        if k % 2 == 1 {
            *a = 0.04 / (k as f32 + 1.0);
        }
    }
    let mut ph = Phasor::default();
    let mut breath = Biquad::bandpass(1500.0, 0.8, sr);
    s.fill(|t, rng| {
        let f = if t < change { f1 } else { f2 };
        let env = smoothstep(t / 0.05) * (0.85 + 0.15 * t) * (1.0 - 0.6 * bump(t - change + 0.02, 0.04));
        env * (harmonics(ph.tick(f, sr), f, &amps, limit) + 0.03 * breath.tick(white(rng)))
    });
}

/// Brass: a bright harmonic series through a lowpass that opens with the loudness, plus a pitch
/// scoop at each attack.
fn trumpet(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let root = s.rlog(233.0, 470.0);
    let pattern = s.pick(&[[0.0, 7.0, 12.0], [0.0, 4.0, 7.0], [7.0, 7.0, 12.0], [0.0, 12.0, 7.0]]);
    let note = s.r(0.28, 0.33);
    let amps = tilt(30, 0.7);
    let mut ph = Phasor::default();
    let mut lp = Biquad::lowpass(2000.0, 0.9, sr);
    let mut k = 0usize;
    s.fill(|t, _| {
        let idx = ((t / note) as usize).min(2);
        let since = t - idx as f32 * note;
        let env = smoothstep(since / 0.04) * (1.0 - smoothstep((since - note + 0.05) / 0.05)).max(0.05);
        let scoop = 1.0 - 0.03 * (1.0 - smoothstep(since / 0.05));
        let f = semi(root, pattern[idx]) * scoop;
        if k.is_multiple_of(32) {
            lp.set_lowpass(800.0 + 3500.0 * env, 1.2, sr);
        }
        k += 1;
        env * lp.tick(harmonics(ph.tick(f, sr), f, &amps, limit))
    });
}

/// A piano key: inharmonic string partials `k f0 sqrt(1 + B k²)`, each as a detuned pair of strings
/// (beating), struck by a felt hammer.
fn piano_key(s: &mut Synth, t0: f32, f0: f32, amp: f32) {
    let b = 0.0003;
    let mut modes = Vec::new();
    for k in 1..=16 {
        let kf = k as f32;
        let f = kf * f0 * libm::sqrtf(1.0 + b * kf * kf);
        let a = libm::powf(kf, -0.9);
        let tau = 1.0 / (1.0 + 0.25 * kf);
        modes.push((f, a, tau));
        modes.push((f * 1.0008, 0.7 * a, tau));
    }
    strike(s, t0, &modes, Exc::Soft(3000.0), amp);
}

fn piano_note(s: &mut Synth) {
    let root = s.rlog(130.0, 520.0);
    let spacing = s.r(0.25, 0.33);
    for k in 0..3 {
        let deg = s.pick(&MAJOR);
        let amp = s.r(0.7, 1.0);
        piano_key(s, 0.01 + k as f32 * spacing, semi(root, deg), amp);
    }
}

fn music_box(s: &mut Synth) {
    let root = s.rlog(900.0, 1400.0);
    let notes = s.ri(6, 9);
    let step = 0.9 / notes as f32;
    for k in 0..notes {
        let f = semi(root, s.pick(&PENTATONIC));
        let t0 = 0.01 + k as f32 * step;
        let amp = s.r(0.6, 1.0);
        strike(s, t0, &[(f, 1.0, 0.35), (f * 6.27, 0.15, 0.05)], Exc::Click, amp);
        strike(s, t0, &[(4200.0, 0.05, 0.002), (3100.0, 0.05, 0.003)], Exc::Click, 1.0);
    }
}

// ---------------------------------------------------------------------------------------------
// Percussion
// ---------------------------------------------------------------------------------------------

fn kick(s: &mut Synth, t0: f32, amp: f32) {
    let sr = s.sr;
    let mut ph = Phasor::default();
    s.add(t0, 0.5, |t, _| {
        let f = 50.0 + 100.0 * libm::expf(-t / 0.03);
        amp * ad(t, 0.002, 0.12) * sin_turns(ph.tick(f, sr))
    });
}

fn snare(s: &mut Synth, t0: f32, amp: f32, tau: f32) {
    let sr = s.sr;
    strike(s, t0, &[(190.0, 0.6, 0.05), (330.0, 0.3, 0.03)], Exc::Soft(2000.0), amp);
    noise_burst(s, t0, Biquad::highpass(1500.0, 0.7, sr), 0.001, tau, 0.5 * amp);
}

fn hihat(s: &mut Synth, t0: f32, amp: f32) {
    let sr = s.sr;
    noise_burst(s, t0, Biquad::bandpass(6000.0, 1.0, sr), 0.0005, 0.02, amp);
}

fn drum_beat(s: &mut Synth) {
    let beat = 60.0 / s.r(100.0, 130.0);
    let start = s.r(0.0, 0.03);
    let kick2 = s.pick(&[1.5, 1.75]);
    kick(s, start, 1.0);
    kick(s, start + kick2 * beat, 0.8);
    snare(s, start + beat, 0.9, 0.06);
    let mut t = start;
    while t < 1.0 {
        hihat(s, t, 0.35);
        t += beat / 2.0;
    }
}

fn snare_roll(s: &mut Synth) {
    let rate = s.r(14.0, 22.0);
    let mut t = 0.01;
    let mut k = 0;
    while t < 0.95 {
        let amp = (0.3 + 0.7 * t) * if k % 2 == 0 { 1.0 } else { 0.8 };
        snare(s, t, amp, 0.04);
        t += (1.0 + s.r(-0.08, 0.08)) / rate;
        k += 1;
    }
}

fn bongo(s: &mut Synth) {
    let hi = s.rlog(380.0, 450.0);
    let lo = hi * s.r(0.65, 0.75);
    let sixteenth = 60.0 / s.r(100.0, 130.0) / 4.0;
    let mut slot = 0.0;
    while slot * sixteenth < 0.95 {
        if slot == 0.0 || s.chance(0.55) {
            let f = if s.chance(0.5) { hi } else { lo };
            let amp = s.r(0.6, 1.0);
            let modes = [(f, 1.0, 0.09), (f * 1.59, 0.5, 0.04), (f * 2.14, 0.25, 0.03)];
            strike(s, 0.01 + slot * sixteenth, &modes, Exc::Soft(1500.0), amp);
        }
        slot += 1.0;
    }
}

fn shaker(s: &mut Synth) {
    let sr = s.sr;
    let rate = s.r(7.0, 9.0);
    let centre = s.r(3500.0, 5500.0);
    let mut k = 0;
    loop {
        let t0 = 0.01 + k as f32 / rate;
        if t0 > 0.95 {
            break;
        }
        let amp = if k % 2 == 0 { 1.0 } else { 0.6 };
        noise_burst(s, t0, Biquad::bandpass(centre, 1.5, sr), 0.015, 0.03, amp);
        k += 1;
    }
}

fn cowbell(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let scale = s.r(0.9, 1.1);
    let (f1, f2) = (540.0 * scale, 800.0 * scale);
    let hits = s.ri(2, 4);
    let gap = 0.9 / hits as f32;
    let amps = odd(9, 1.0);
    for k in 0..hits {
        let (mut p1, mut p2) = (Phasor::default(), Phasor::default());
        let mut bp = Biquad::bandpass(2000.0, 0.8, sr);
        s.add(0.01 + k as f32 * gap, 0.6, |t, _| {
            let env = 0.7 * ad(t, 0.001, 0.04) + 0.3 * ad(t, 0.001, 0.25);
            let x = harmonics(p1.tick(f1, sr), f1, &amps, limit) + harmonics(p2.tick(f2, sr), f2, &amps, limit);
            env * (0.5 * x + bp.tick(x))
        });
    }
}

fn cymbal_crash(s: &mut Synth) {
    let sr = s.sr;
    let t0 = s.r(0.0, 0.05);
    // Dense inharmonic plate modes under a bright noise wash.
    let modes: Vec<(f32, f32, f32)> = (0..40).map(|_| (s.rlog(300.0, 7000.0), s.r(0.05, 0.3), s.r(0.2, 0.9))).collect();
    strike(s, t0, &modes, Exc::Click, 1.0);
    let mut hp = Biquad::highpass(s.r(2000.0, 3500.0), 0.7, sr);
    let tau = s.r(0.3, 0.5);
    s.add(t0, 1.0, |t, rng| ad(t, 0.002, tau) * hp.tick(white(rng)));
}

// ---------------------------------------------------------------------------------------------
// Alarms
// ---------------------------------------------------------------------------------------------

/// A tone following `freq(t)` with the given harmonic amplitudes and amplitude `env(t)`.
fn tone(s: &mut Synth, amps: &[f32], freq: impl Fn(f32) -> f32, env: impl Fn(f32) -> f32) {
    let sr = s.sr;
    let limit = s.limit();
    let mut ph = Phasor::default();
    s.fill(|t, _| {
        let f = freq(t);
        env(t) * harmonics(ph.tick(f, sr), f, amps, limit)
    });
}

fn siren_wail(s: &mut Synth) {
    let mid = s.r(900.0, 1100.0);
    let dev = s.r(300.0, 450.0);
    let period = s.r(2.5, 4.0);
    let phase = s.r(0.0, 1.0);
    tone(s, &[1.0, 0.5, 0.3, 0.15, 0.1], |t| mid + dev * sin_turns(t / period + phase), |_| 1.0);
}

fn siren_yelp(s: &mut Synth) {
    let lo = s.r(600.0, 750.0);
    let hi = s.r(1400.0, 1700.0);
    let rate = s.r(3.0, 4.5);
    let phase = s.r(0.0, 1.0);
    let shape = |u: f32| if u < 0.85 { u / 0.85 } else { (1.0 - u) / 0.15 };
    tone(
        s,
        &[1.0, 0.5, 0.3, 0.15, 0.1],
        |t| {
            let u = t * rate + phase;
            lo + (hi - lo) * shape(u - libm::floorf(u))
        },
        |_| 1.0,
    );
}

fn siren_two_tone(s: &mut Synth) {
    let lo = s.r(440.0, 470.0);
    let hi = lo * s.r(1.3, 1.36);
    let half = s.r(0.4, 0.55);
    let phase = s.r(0.0, 2.0 * half);
    tone(
        s,
        &[1.0, 0.3, 0.5, 0.15, 0.3, 0.1, 0.2],
        |t| {
            let u = (t + phase) / half;
            let k = libm::floorf(u);
            let frac = u - k;
            let (from, to) = if (k as i32) % 2 == 0 { (lo, hi) } else { (hi, lo) };
            lerp(from, to, smoothstep(frac / 0.03))
        },
        |_| 1.0,
    );
}

fn car_alarm(s: &mut Synth) {
    let centre = s.r(1300.0, 1600.0);
    let dev = s.r(400.0, 700.0);
    let rate = s.r(8.0, 12.0);
    let tri = |u: f32| {
        let f = u - libm::floorf(u);
        4.0 * (f - 0.5).abs() - 1.0
    };
    tone(s, &[1.0, 0.0, 0.33, 0.0, 0.2], |t| centre + dev * tri(t * rate), |_| 1.0);
}

/// On/off beeping: `on(t)` gives the gate.
fn beeps(s: &mut Synth, f: f32, amps: &[f32], on: impl Fn(f32) -> bool) {
    let ramp = 0.003;
    let sr = s.sr;
    let limit = s.limit();
    let mut ph = Phasor::default();
    let mut g = 0.0f32;
    let step = 1.0 / (ramp * sr);
    s.fill(|t, _| {
        g = if on(t) { (g + step).min(1.0) } else { (g - step).max(0.0) };
        g * harmonics(ph.tick(f, sr), f, amps, limit)
    });
}

fn alarm_beep(s: &mut Synth) {
    let f = s.r(2000.0, 2800.0);
    let len = s.r(0.06, 0.08);
    let gap = s.r(0.05, 0.07);
    let offset = s.r(0.0, 0.1);
    beeps(s, f, &[1.0, 0.0, 0.3], |t| {
        let u = (t + 0.5 - offset) % 0.5;
        let k = (u / (len + gap)) as u32;
        k < 4 && u - k as f32 * (len + gap) < len
    });
}

fn reversing_beeper(s: &mut Synth) {
    let f = s.r(1000.0, 1250.0);
    let on = s.r(0.45, 0.55);
    let offset = s.r(0.0, 0.35);
    beeps(s, f, &[1.0, 0.2, 0.35, 0.1], |t| ((t + 1.0 - offset) % 1.0) < on);
}

fn smoke_alarm_chirp(s: &mut Synth) {
    let f = s.r(3000.0, 3400.0);
    let len = s.r(0.13, 0.17);
    let gap = s.r(0.08, 0.1);
    let start = s.r(0.02, 0.15);
    beeps(s, f, &[1.0, 0.15], |t| {
        let u = t - start;
        u >= 0.0 && u < 3.0 * (len + gap) && u % (len + gap) < len
    });
}

fn buzzer(s: &mut Synth) {
    let sr = s.sr;
    let f = s.r(100.0, 160.0);
    let start = s.r(0.02, 0.08);
    let dur = s.r(0.6, 0.9);
    let drive = s.r(2.0, 4.0);
    let mut ph = Phasor::default();
    let mut bp = Biquad::bandpass(s.r(800.0, 1500.0), 0.7, sr);
    s.add(start, dur, |t, _| {
        let x = libm::tanhf(drive * saw(ph.tick(f, sr), f, sr));
        gate(t, dur, 0.005, 0.01) * (0.5 * x + bp.tick(x))
    });
}

fn alarm_bell(s: &mut Synth) {
    let f = s.rlog(800.0, 1200.0);
    let rate = s.r(15.0, 22.0);
    let modes = [(f, 1.0, 0.4), (f * 2.32, 0.6, 0.2), (f * 3.9, 0.4, 0.12), (f * 5.2, 0.2, 0.08)];
    let mut hits = Vec::new();
    let mut t = 0.005;
    while t < 0.97 {
        hits.push((t, s.r(0.7, 1.0)));
        t += (1.0 + s.r(-0.05, 0.05)) / rate;
    }
    resonate(s, &modes, &hits, Exc::Soft(4000.0));
}

// ---------------------------------------------------------------------------------------------
// Engines and motors
// ---------------------------------------------------------------------------------------------

/// Combustion engine: each firing (rate from `rate(t)`) excites exhaust and body resonances; jitter
/// in timing and strength makes the idle rough, `knock` adds the diesel clatter, `drive` saturates.
fn engine(s: &mut Synth, rate: impl Fn(f32) -> f32, modes: &[(f32, f32, f32)], knock: f32, drive: f32) {
    let sr = s.sr;
    let mut bank: Vec<Mode> = modes.iter().map(|&(f, a, tau)| Mode::new(f, tau, a, sr)).collect();
    let mut ph = Phasor::default();
    let mut strength = 1.0;
    let mut since = 1.0f32;
    let mut knock_bp = Biquad::bandpass(2200.0, 1.0, sr);
    let mut rumble = Brown::new(40.0, sr);
    let mut jitter = 0.0;
    s.fill(|t, rng| {
        let (_, wrapped) = ph.tick_wrap(rate(t) * (1.0 + jitter), sr);
        let mut x = 0.0;
        if wrapped {
            strength = 0.7 + 0.6 * rng.next_f32();
            jitter = 0.08 * rng.uniform();
            x = strength;
            since = 0.0;
        }
        since += 1.0 / sr;
        let mut y = 0.0;
        for m in bank.iter_mut() {
            y += m.tick(x);
        }
        y += knock * strength * libm::expf(-since / 0.004) * knock_bp.tick(white(rng));
        y += 0.03 * rumble.tick(rng);
        libm::tanhf(drive * y) / drive
    });
}

fn car_engine_idle(s: &mut Synth) {
    let rate = s.r(22.0, 32.0);
    let f1 = s.r(60.0, 80.0);
    let modes = [(f1, 1.0, 0.02), (f1 * 2.4, 0.6, 0.015), (380.0, 0.3, 0.008), (900.0, 0.1, 0.004)];
    engine(s, |_| rate, &modes, 0.1, 1.0);
}

fn motorcycle_rev(s: &mut Synth) {
    let idle = s.r(30.0, 45.0);
    let peak = s.r(95.0, 130.0);
    let up = s.r(0.1, 0.3);
    let top = up + s.r(0.25, 0.4);
    let modes = [(120.0, 1.0, 0.012), (300.0, 0.6, 0.008), (700.0, 0.4, 0.004), (1400.0, 0.2, 0.002)];
    engine(
        s,
        |t| {
            let rise = smoothstep((t - up) / 0.2);
            let fall = smoothstep((t - top) / 0.35);
            idle + (peak - idle) * rise * (1.0 - 0.6 * fall)
        },
        &modes,
        0.15,
        2.5,
    );
}

fn diesel_truck(s: &mut Synth) {
    let rate = s.r(18.0, 28.0);
    let modes = [(50.0, 1.0, 0.03), (110.0, 0.6, 0.02), (250.0, 0.3, 0.01)];
    engine(s, |_| rate, &modes, 0.6, 1.5);
}

fn electric_motor(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let top = s.r(250.0, 500.0);
    let spin = s.r(0.15, 0.35);
    let slot = s.pick(&[9.0, 12.0, 16.0]);
    let (mut ph, mut ps) = (Phasor::default(), Phasor::default());
    let mut brush = Biquad::highpass(3000.0, 0.7, sr);
    s.fill(|t, rng| {
        let f = top * (0.6 + 0.4 * (1.0 - libm::expf(-t / spin)));
        let p = ph.tick(f, sr);
        let whine = harmonics(p, f, &[1.0, 0.5, 0.3, 0.0, 0.2], limit);
        let fs = f * slot;
        let slot_tone = if fs < limit { 0.15 * sin_turns(ps.tick(fs, sr)) } else { 0.0 };
        whine + slot_tone + 0.1 * (0.6 + 0.4 * sin_turns(p)) * brush.tick(white(rng))
    });
}

fn power_drill(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f0 = s.r(450.0, 700.0);
    let bite = s.r(0.3, 0.45);
    let release = bite + s.r(0.3, 0.4);
    let amps = [1.0, 0.7, 0.5, 0.4, 0.3, 0.2, 0.15, 0.1];
    let mut ph = Phasor::default();
    let mut gear = Biquad::bandpass(2000.0, 1.5, sr);
    s.fill(|t, rng| {
        let load = smoothstep((t - bite) / 0.05) * (1.0 - smoothstep((t - release) / 0.05));
        let f = f0 * (1.0 - 0.15 * load) * smoothstep(t / 0.08).max(0.3);
        let p = ph.tick(f, sr);
        let x = libm::tanhf(1.5 * harmonics(p, f, &amps, limit));
        x + (0.15 + 0.3 * load) * (0.5 + 0.5 * sin_turns(p)) * gear.tick(white(rng))
    });
}

fn circular_saw(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f0 = s.r(1800.0, 2600.0);
    let cut = s.r(0.25, 0.4);
    let mut ph = Phasor::default();
    let mut bp = Biquad::bandpass(s.r(1500.0, 3000.0), 0.8, sr);
    let mut flutter = Wobble::new(30.0, &mut s.rng);
    s.fill(|t, rng| {
        let cutting = smoothstep((t - cut) / 0.05);
        let f = f0 * (1.0 - 0.15 * cutting);
        let whine = harmonics(ph.tick(f, sr), f, &[1.0, 0.4, 0.2], limit);
        let grind = cutting * (0.6 + 0.4 * flutter.tick(sr, rng)) * bp.tick(white(rng));
        0.5 * whine + 1.5 * grind
    });
}

fn desk_fan(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let blade = s.r(15.0, 25.0) * s.pick(&[3.0, 4.0, 5.0]);
    let hum = s.pick(&[100.0, 120.0]);
    let mut pink = Pink::new(sr);
    let mut lp = Biquad::lowpass(s.r(1200.0, 2000.0), 0.7, sr);
    let (mut pb, mut ph) = (Phasor::default(), Phasor::default());
    s.fill(|_, rng| {
        let p = pb.tick(blade, sr);
        let am = 1.0 + 0.3 * sin_turns(p);
        am * lp.tick(pink.tick(rng))
            + 0.05 * harmonics(p, blade, &[1.0, 0.3], limit)
            + 0.03 * sin_turns(ph.tick(hum, sr))
    });
}

fn vacuum_cleaner(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f = s.r(700.0, 1100.0);
    let whistle = s.r(3000.0, 5000.0);
    let mut pink = Pink::new(sr);
    let mut hp = Biquad::highpass(300.0, 0.7, sr);
    let mut peak = Biquad::bandpass(s.r(1800.0, 3000.0), 1.0, sr);
    let (mut ph, mut pw) = (Phasor::default(), Phasor::default());
    s.fill(|t, rng| {
        let x = hp.tick(pink.tick(rng));
        let y = 0.5 * x + 2.0 * peak.tick(x);
        let env = smoothstep(t / 0.1);
        env * (y + 0.1 * harmonics(ph.tick(f, sr), f, &[1.0, 0.5, 0.3], limit) + 0.03 * sin_turns(pw.tick(whistle, sr)))
    });
}

fn mains_hum(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f = s.pick(&[50.0, 60.0]) * s.r(0.998, 1.002);
    let buzz = s.r(0.05, 0.4);
    let mut amps = vec![0.5, 1.0, 0.4, 0.3, 0.2, 0.15];
    amps.extend((7..40).map(|k| buzz / k as f32));
    let mut ph = Phasor::default();
    s.fill(|_, _| harmonics(ph.tick(f, sr), f, &amps, limit));
}

fn helicopter(s: &mut Synth) {
    let sr = s.sr;
    let rate = s.r(12.0, 20.0);
    let turbine = s.r(1000.0, 2500.0);
    let mut lp = Biquad::lowpass(s.r(400.0, 800.0), 0.8, sr);
    let mut thump = Mode::new(s.r(60.0, 90.0), 0.03, 1.0, sr);
    let (mut pr, mut pt) = (Phasor::default(), Phasor::default());
    s.fill(|_, rng| {
        let (p, wrapped) = pr.tick_wrap(rate, sr);
        let chop = libm::expf(-p / 0.12);
        let x = thump.tick(if wrapped { 1.0 } else { 0.0 });
        chop * lp.tick(white(rng)) * 1.5 + 0.8 * x + 0.04 * sin_turns(pt.tick(turbine, sr))
    });
}

fn jackhammer(s: &mut Synth) {
    let sr = s.sr;
    let rate = s.r(14.0, 22.0);
    let f = s.r(1200.0, 2000.0);
    let modes = [(f, 1.0, 0.015), (f * 2.3, 0.6, 0.01), (90.0, 1.0, 0.02)];
    let hits: Vec<(f32, f32)> = (0..((0.97 * rate) as u32)).map(|k| (0.01 + k as f32 / rate, 1.0)).collect();
    resonate(s, &modes, &hits, Exc::Click);
    let mut hiss = Biquad::bandpass(4000.0, 1.0, sr);
    let mut ph = Phasor::default();
    s.fill(|_, rng| {
        let on = if ph.tick(rate, sr) < 0.5 { 0.15 } else { 0.03 };
        on * hiss.tick(white(rng))
    });
}

// ---------------------------------------------------------------------------------------------
// Water
// ---------------------------------------------------------------------------------------------

/// A resonating air bubble (van den Doel 2005): a sine at the Minnaert frequency that decays while
/// its pitch rises, saturating at `(1 + rise)` times the start.
fn bubble(s: &mut Synth, t0: f32, f0: f32, amp: f32, rise: f32, tau_scale: f32) {
    let sr = s.sr;
    let limit = s.limit();
    if f0 >= limit {
        return;
    }
    let tau = tau_scale / (0.043 * f0 + 0.0014 * libm::powf(f0, 1.5));
    let decay = libm::expf(-1.0 / (tau * sr));
    let mut e = 1.0f32;
    let mut ph = Phasor::default();
    s.add(t0, 6.0 * tau, |_, _| {
        let f = (f0 * (1.0 + rise * (1.0 - e))).min(limit);
        let y = amp * e * sin_turns(ph.tick(f, sr));
        e *= decay;
        y
    });
}

fn running_tap(s: &mut Synth) {
    let sr = s.sr;
    let density = s.r(200.0, 350.0) as u32;
    for _ in 0..density {
        let t0 = s.r(0.0, 1.0);
        let f = s.rlog(800.0, 3500.0);
        let amp = s.r(0.1, 1.0);
        let rise = s.r(0.1, 0.3);
        bubble(s, t0, f, amp * amp, rise, 1.0);
    }
    let mut bp = Biquad::bandpass(s.r(1500.0, 2500.0), 0.5, sr);
    let mut w = Wobble::new(6.0, &mut s.rng);
    s.fill(|_, rng| (0.3 + 0.05 * w.tick(sr, rng)) * bp.tick(white(rng)));
}

fn babbling_brook(s: &mut Synth) {
    let sr = s.sr;
    let density = s.r(60.0, 120.0) as u32;
    for _ in 0..density {
        let t0 = s.r(0.0, 1.0);
        let f = s.rlog(300.0, 1500.0);
        let amp = s.r(0.1, 1.0);
        let rise = s.r(0.2, 0.5);
        bubble(s, t0, f, amp * amp * amp, rise, 1.0);
    }
    let mut pink = Pink::new(sr);
    let mut bp = Biquad::bandpass(600.0, 1.0, sr);
    let mut w = Wobble::new(4.0, &mut s.rng);
    let mut k = 0u32;
    s.fill(|_, rng| {
        if k.is_multiple_of(32) {
            bp.set_bandpass(600.0 + 300.0 * w.tick(sr, rng), 1.5, sr);
        }
        k += 1;
        0.5 * bp.tick(pink.tick(rng))
    });
}

fn water_drips(s: &mut Synth) {
    let sr = s.sr;
    let count = s.ri(3, 6);
    let mut t = s.r(0.02, 0.1);
    for _ in 0..count {
        if t > 0.95 {
            break;
        }
        let f = s.rlog(900.0, 2200.0);
        let rise = s.r(0.8, 1.5);
        let amp = s.r(0.6, 1.0);
        bubble(s, t, f, amp, rise, 2.0);
        noise_burst(s, t, Biquad::highpass(3000.0, 0.7, sr), 0.0005, 0.002, 0.3 * amp);
        t += s.r(0.12, 0.28);
    }
}

fn rain(s: &mut Synth) {
    let sr = s.sr;
    let rate = s.r(1500.0, 3000.0);
    let p = rate / sr;
    let mut drops = [Mode::new(s.r(1500.0, 2500.0), 0.001, 1.0, sr), Mode::new(s.r(3000.0, 5000.0), 0.0007, 0.8, sr)];
    let mut pink = Pink::new(sr);
    let mut hp = Biquad::highpass(400.0, 0.7, sr);
    s.fill(|_, rng| {
        let mut x = 0.0;
        if rng.next_f32() < p {
            let a = rng.next_f32();
            x = a * a * a * if rng.chance(0.5) { 1.0 } else { -1.0 };
        }
        let mut y = 0.0;
        for m in drops.iter_mut() {
            y += m.tick(x);
        }
        y + 0.15 * hp.tick(pink.tick(rng))
    });
    let big = s.ri(10, 30);
    for _ in 0..big {
        let t0 = s.r(0.0, 1.0);
        let f = s.rlog(1000.0, 3000.0);
        let amp = s.r(0.05, 0.3);
        bubble(s, t0, f, amp, 0.3, 1.0);
    }
}

fn pouring_water(s: &mut Synth) {
    let sr = s.sr;
    let f_start = s.r(300.0, 450.0);
    let f_end = f_start * s.r(2.5, 3.5);
    let q = s.r(8.0, 12.0);
    let glug = s.r(8.0, 15.0);
    let mut bp = Biquad::bandpass(f_start, q, sr);
    let mut w = Wobble::new(glug, &mut s.rng);
    let mut k = 0u32;
    s.fill(|t, rng| {
        let f = f_start * libm::powf(f_end / f_start, t);
        if k.is_multiple_of(32) {
            bp.set_bandpass(f, q, sr);
        }
        k += 1;
        let am = 0.6 + 0.4 * w.tick(sr, rng);
        am * (3.0 * bp.tick(white(rng)) + 0.05 * white(rng)) * smoothstep(t / 0.05)
    });
    for _ in 0..s.ri(40, 80) {
        let t0 = s.r(0.0, 1.0);
        let f = f_start * libm::powf(f_end / f_start, t0) * s.r(0.9, 1.3);
        let amp = s.r(0.05, 0.3);
        bubble(s, t0, f, amp, 0.2, 1.0);
    }
}

fn boiling_water(s: &mut Synth) {
    let sr = s.sr;
    let mut rumble = Brown::new(40.0, sr);
    let mut lp = Biquad::lowpass(300.0, 0.7, sr);
    let mut hiss = Biquad::highpass(3000.0, 0.7, sr);
    s.fill(|_, rng| 0.3 * lp.tick(rumble.tick(rng)) + 0.03 * hiss.tick(white(rng)));
    for _ in 0..s.ri(40, 80) {
        let t0 = s.r(0.0, 1.0);
        let f = s.rlog(150.0, 600.0);
        let amp = s.r(0.2, 1.0);
        bubble(s, t0, f, amp * amp, -0.1, 0.5);
    }
}

fn ocean_wave(s: &mut Synth) {
    let sr = s.sr;
    let crest = s.r(0.35, 0.6);
    let mut pink = Pink::new(sr);
    let mut lp = Biquad::lowpass(300.0, 0.7, sr);
    let mut hp = Biquad::highpass(2500.0, 0.7, sr);
    let mut k = 0u32;
    s.fill(|t, rng| {
        let env = if t < crest { smoothstep(t / crest) } else { 0.4 + 0.6 * libm::expf(-(t - crest) / 0.25) };
        if k.is_multiple_of(32) {
            lp.set_lowpass(300.0 + 3000.0 * env * env, 0.7, sr);
        }
        k += 1;
        let fizz = if t > crest { libm::expf(-(t - crest) / 0.3) } else { 0.0 };
        let n = pink.tick(rng);
        (0.2 + env) * lp.tick(n) + 0.5 * fizz * hp.tick(white(rng))
    });
}

// ---------------------------------------------------------------------------------------------
// Impacts and knocks
// ---------------------------------------------------------------------------------------------

fn door_knock(s: &mut Synth) {
    let sr = s.sr;
    let f1 = s.r(180.0, 240.0);
    let modes = [(f1, 1.0, 0.02), (f1 * 2.3, 0.6, 0.012), (f1 * 4.1, 0.35, 0.008), (f1 * 6.7, 0.2, 0.005)];
    let gap = s.r(0.15, 0.22);
    let count = s.ri(3, 4);
    let start = s.r(0.03, 0.15);
    let hits: Vec<(f32, f32)> = (0..count).map(|k| (start + k as f32 * gap, 1.0 - 0.1 * k as f32)).collect();
    resonate(s, &modes, &hits, Exc::Soft(1200.0));
    for &(t, a) in &hits {
        noise_burst(s, t, Biquad::highpass(2000.0, 0.7, sr), 0.0003, 0.003, 0.15 * a);
    }
}

fn hammer_nail(s: &mut Synth) {
    let f = s.r(2500.0, 3200.0);
    let gap = s.r(0.22, 0.3);
    let count = s.ri(3, 4);
    for k in 0..count {
        let fk = f * (1.0 + 0.05 * k as f32);
        let t0 = 0.02 + k as f32 * gap;
        let modes = [(fk, 1.0, 0.03), (fk * 2.1, 0.6, 0.02), (fk * 0.45, 0.5, 0.05), (140.0, 0.8, 0.015)];
        strike(s, t0, &modes, Exc::Click, 1.0);
    }
}

fn footsteps(s: &mut Synth) {
    let sr = s.sr;
    let interval = s.r(0.45, 0.6);
    let start = s.r(0.03, 0.2);
    let heel = s.r(90.0, 130.0);
    let scuff = s.r(800.0, 1500.0);
    let toe_delay = s.r(0.06, 0.09);
    let mut t = start;
    while t < 0.95 {
        strike(s, t, &[(heel, 1.0, 0.02), (heel * 2.5, 0.4, 0.01), (1800.0, 0.1, 0.003)], Exc::Soft(600.0), 1.0);
        noise_burst(s, t + toe_delay, Biquad::bandpass(scuff, 1.0, sr), 0.005, 0.02, 0.12);
        t += interval;
    }
}

/// A dropped object bouncing: intervals and strengths shrink by the restitution `e` each bounce.
fn bounces(s: &mut Synth, first: f32, interval: f32, e: f32, modes: &[(f32, f32, f32)], exc: Exc) {
    let mut hits = Vec::new();
    let (mut t, mut dt, mut a) = (first, interval, 1.0f32);
    while t < 0.97 && dt > 0.008 {
        hits.push((t, a));
        t += dt;
        dt *= e;
        a *= libm::sqrtf(e);
    }
    resonate(s, modes, &hits, exc);
}

fn bouncing_ball(s: &mut Synth) {
    let f = s.r(120.0, 180.0);
    let ring = s.r(700.0, 900.0);
    let first = s.r(0.02, 0.1);
    let interval = s.r(0.25, 0.4);
    let e = s.r(0.7, 0.85);
    bounces(s, first, interval, e, &[(f, 1.0, 0.025), (ring, 0.3, 0.04)], Exc::Soft(800.0));
}

fn ping_pong(s: &mut Synth) {
    let f = s.r(3000.0, 3800.0);
    let first = s.r(0.02, 0.08);
    let interval = s.r(0.18, 0.28);
    let e = s.r(0.8, 0.9);
    bounces(s, first, interval, e, &[(f, 1.0, 0.004), (f * 0.4, 0.6, 0.006), (f * 1.7, 0.3, 0.003)], Exc::Click);
}

fn glass_clink(s: &mut Synth) {
    let f = s.r(1800.0, 2800.0);
    let beat = s.r(1.002, 1.005);
    let mut modes = Vec::new();
    for &(r, a, tau) in &[(1.0, 1.0, 0.5), (2.32, 0.5, 0.25), (4.25, 0.3, 0.1)] {
        modes.push((f * r, a, tau));
        modes.push((f * r * beat, 0.6 * a, tau));
    }
    strike(s, 0.02, &modes, Exc::Click, 1.0);
    if s.chance(0.5) {
        let t1 = s.r(0.4, 0.6);
        strike(s, t1, &modes, Exc::Click, 0.7);
    }
}

fn door_slam(s: &mut Synth) {
    let sr = s.sr;
    let t0 = s.r(0.03, 0.08);
    let f = s.r(50.0, 70.0);
    strike(
        s,
        t0,
        &[(f, 1.0, 0.08), (f * 2.1, 0.7, 0.05), (260.0, 0.4, 0.03), (600.0, 0.2, 0.015)],
        Exc::Soft(400.0),
        1.0,
    );
    noise_burst(s, t0, Biquad::lowpass(1500.0, 0.7, sr), 0.001, 0.03, 0.3);
    strike(s, t0 + 0.01, &[(2200.0, 0.3, 0.005), (3100.0, 0.2, 0.004)], Exc::Click, 1.0);
    for _ in 0..s.ri(5, 10) {
        let t = t0 + s.r(0.02, 0.17);
        let fr = s.r(1500.0, 3000.0);
        let a = s.r(0.05, 0.15);
        strike(s, t, &[(fr, a, 0.004)], Exc::Click, 1.0);
    }
    let mut pink = Pink::new(sr);
    let mut lp = Biquad::lowpass(600.0, 0.7, sr);
    s.add(t0, 1.0, |t, rng| 0.2 * libm::expf(-t / 0.15) * lp.tick(pink.tick(rng)));
}

fn coins_jingle(s: &mut Synth) {
    let count = s.ri(15, 30);
    let centre = s.r(0.3, 0.6);
    for _ in 0..count {
        let t0 = (centre + 0.25 * s.rng.gaussian()).clamp(0.02, 0.9);
        let f = s.rlog(2500.0, 5500.0);
        let amp = s.r(0.2, 1.0);
        let tau = s.r(0.03, 0.1);
        strike(s, t0, &[(f, 1.0, tau), (f * 1.52, 0.5, 0.7 * tau), (f * 0.63, 0.3, tau)], Exc::Click, amp);
    }
}

// ---------------------------------------------------------------------------------------------
// Noise textures
// ---------------------------------------------------------------------------------------------

fn pink_noise(s: &mut Synth) {
    let sr = s.sr;
    let mut pink = Pink::new(sr);
    let mut lp = Biquad::lowpass(s.r(5000.0, 7000.0), 0.7, sr);
    s.fill(|_, rng| lp.tick(pink.tick(rng)));
}

fn brown_noise(s: &mut Synth) {
    let sr = s.sr;
    let mut brown = Brown::new(s.r(15.0, 60.0), sr);
    s.fill(|_, rng| brown.tick(rng));
}

fn white_noise(s: &mut Synth) {
    let sr = s.sr;
    let mut lp = Biquad::lowpass(s.r(5500.0, 7000.0), 0.7, sr);
    s.fill(|_, rng| lp.tick(white(rng)));
}

fn wind_gusts(s: &mut Synth) {
    let sr = s.sr;
    let (c1, c2) = (s.r(300.0, 900.0), s.r(900.0, 1800.0));
    let q = s.r(2.0, 5.0);
    let whistle = s.r(1500.0, 2500.0);
    let mut bands = [Biquad::default(), Biquad::default(), Biquad::default()];
    let mut drift = Wobble::new(s.r(1.0, 2.0), &mut s.rng);
    let mut gust = Wobble::new(s.r(1.5, 3.0), &mut s.rng);
    let mut k = 0u32;
    let mut d = 0.0;
    s.fill(|_, rng| {
        let g = 0.5 + 0.5 * gust.tick(sr, rng);
        if k.is_multiple_of(32) {
            d = drift.tick(sr, rng);
            bands[0].set_bandpass(c1 * (1.0 + 0.4 * d), q, sr);
            bands[1].set_bandpass(c2 * (1.0 + 0.3 * d), q, sr);
            bands[2].set_bandpass(whistle * (1.0 + 0.2 * d + 0.2 * g), 25.0, sr);
        } else {
            drift.tick(sr, rng);
        }
        k += 1;
        let n = white(rng);
        (0.3 + g * g) * (bands[0].tick(n) + 0.6 * bands[1].tick(n) + 0.8 * g * bands[2].tick(n))
    });
}

fn fire_crackle(s: &mut Synth) {
    let sr = s.sr;
    let rate = s.r(30.0, 80.0);
    let p = rate / sr;
    let mut bed = Brown::new(200.0, sr);
    let mut flicker = Wobble::new(s.r(3.0, 6.0), &mut s.rng);
    let mut crack = [Mode::new(s.r(1500.0, 2500.0), 0.0015, 1.0, sr), Mode::new(s.r(3000.0, 5000.0), 0.001, 0.8, sr)];
    let mut hp = Biquad::highpass(1500.0, 0.7, sr);
    s.fill(|_, rng| {
        let mut x = 0.0;
        if rng.next_f32() < p {
            let a = rng.next_f32();
            x = 2.0 * a * a;
        }
        let mut y = 0.0;
        for m in crack.iter_mut() {
            y += m.tick(x);
        }
        0.25 * (0.7 + 0.3 * flicker.tick(sr, rng)) * bed.tick(rng) * 0.3 + hp.tick(y)
    });
    for _ in 0..s.ri(2, 5) {
        let t0 = s.r(0.05, 0.9);
        noise_burst(s, t0, Biquad::lowpass(800.0, 0.7, sr), 0.001, 0.01, 0.8);
    }
}

fn steam_hiss(s: &mut Synth) {
    let sr = s.sr;
    let mut hp = Biquad::highpass(s.r(2000.0, 3000.0), 0.7, sr);
    let mut bp = Biquad::bandpass(s.r(4000.0, 6000.0), 1.0, sr);
    let mut w = Wobble::new(8.0, &mut s.rng);
    s.fill(|t, rng| {
        let x = hp.tick(white(rng));
        smoothstep(t / 0.05) * (1.0 + 0.1 * w.tick(sr, rng)) * (x + bp.tick(x))
    });
}

fn radio_static(s: &mut Synth) {
    let sr = s.sr;
    let mut band = [Biquad::highpass(300.0, 0.7, sr), Biquad::lowpass(3400.0, 0.7, sr)];
    let het = s.r(800.0, 3000.0);
    let buzz = s.pick(&[50.0, 60.0, 100.0, 120.0]);
    let mut drift = Wobble::new(0.7, &mut s.rng);
    let mut fade = Wobble::new(2.0, &mut s.rng);
    let (mut ph, mut pb) = (Phasor::default(), Phasor::default());
    let mut crackle = Mode::new(s.r(1000.0, 2000.0), 0.001, 1.0, sr);
    let p = 16.0 / sr;
    s.fill(|_, rng| {
        let spike = if rng.chance(p) { 4.0 * rng.uniform() } else { 0.0 };
        let x = band[0].tick(white(rng)) + crackle.tick(spike);
        let n = band[1].tick(x);
        let am = 1.0 + 0.3 * sin_turns(pb.tick(buzz, sr));
        let whistle = 0.15 * sin_turns(ph.tick(het * (1.0 + 0.05 * drift.tick(sr, rng)), sr));
        (0.8 + 0.2 * fade.tick(sr, rng)) * am * n + whistle
    });
}

fn applause(s: &mut Synth) {
    let sr = s.sr;
    let claps = s.r(100.0, 220.0) as u32;
    let clappers: Vec<f32> = (0..8).map(|_| s.r(800.0, 2500.0)).collect();
    for _ in 0..claps {
        let t0 = s.r(0.0, 0.98);
        let f = s.pick(&clappers);
        let tau = s.r(0.003, 0.008);
        let amp = s.r(0.3, 1.0);
        noise_burst(s, t0, Biquad::bandpass(f, 1.5, sr), 0.0005, tau, amp);
    }
}

// ---------------------------------------------------------------------------------------------
// Voices (formant synthesis)
// ---------------------------------------------------------------------------------------------

/// Male formants F1–F4 of a, e, i, o, u, æ, ʌ, ɪ (Peterson & Barney averages).
const VOWELS: [[f32; 4]; 8] = [
    [730.0, 1090.0, 2440.0, 3400.0],
    [530.0, 1840.0, 2480.0, 3500.0],
    [270.0, 2290.0, 3010.0, 3700.0],
    [570.0, 840.0, 2410.0, 3300.0],
    [300.0, 870.0, 2240.0, 3300.0],
    [660.0, 1720.0, 2410.0, 3400.0],
    [640.0, 1190.0, 2390.0, 3400.0],
    [390.0, 1990.0, 2550.0, 3600.0],
];
const NASAL: [f32; 4] = [250.0, 1000.0, 2200.0, 3300.0];

fn scaled(f: [f32; 4], k: f32) -> [f32; 4] {
    f.map(|x| x * k)
}

fn mix4(a: [f32; 4], b: [f32; 4], u: f32) -> [f32; 4] {
    [lerp(a[0], b[0], u), lerp(a[1], b[1], u), lerp(a[2], b[2], u), lerp(a[3], b[3], u)]
}

/// One control frame of the formant voice.
#[derive(Clone, Copy)]
struct Vf {
    f0: f32,
    /// Glottal (voiced) source level.
    voiced: f32,
    /// Aspiration noise through the vocal tract.
    breath: f32,
    /// Sibilant noise that bypasses the tract.
    hiss: f32,
    formants: [f32; 4],
}

/// Source–filter voice (Klatt-style parallel formants): a band-limited sawtooth glottal source and
/// aspiration noise through four formant resonators, plus sibilant noise. Returns `dur` seconds.
fn voice(s: &mut Synth, dur: f32, bw_scale: f32, gains: [f32; 4], mut ctl: impl FnMut(f32) -> Vf) -> Vec<f32> {
    const BW: [f32; 4] = [80.0, 100.0, 140.0, 180.0];
    let sr = s.sr;
    let mut out = vec![0.0f32; (dur * sr) as usize];
    let mut bank = [Biquad::default(); 4];
    let mut sib = Biquad::highpass(4500.0, 0.7, sr);
    let mut ph = Phasor::default();
    let mut jitter = Wobble::new(30.0, &mut s.rng);
    for (k, y) in out.iter_mut().enumerate() {
        let v = ctl(k as f32 / sr);
        if k.is_multiple_of(32) {
            for ((b, f), bw) in bank.iter_mut().zip(v.formants).zip(BW) {
                b.set_bandpass(f, f / (bw * bw_scale), sr);
            }
        }
        let f0 = v.f0 * (1.0 + 0.01 * jitter.tick(sr, &mut s.noise));
        let src = v.voiced * saw(ph.tick(f0, sr), f0, sr) + v.breath * white(&mut s.noise);
        let mut acc = 0.0;
        for (b, g) in bank.iter_mut().zip(gains) {
            acc += g * b.tick(src);
        }
        *y = acc + v.hiss * sib.tick(white(&mut s.noise));
    }
    out
}

#[derive(Clone, Copy, PartialEq)]
enum Onset {
    Open,
    Stop,
    Fricative,
    Nasal,
}

#[derive(Clone, Copy)]
struct Syllable {
    start: f32,
    dur: f32,
    vowel: [f32; 4],
    pitch: f32,
    onset: Onset,
}

/// A random syllable sequence over the clip, with pauses, accents and falling declination.
fn babble_plan(s: &mut Synth, rate: f32, f0: f32, fscale: f32) -> Vec<Syllable> {
    let mut plan = Vec::new();
    let mut t = s.r(0.0, 0.05);
    while t < 1.0 {
        let dur = s.r(0.7, 1.3) / rate;
        let vowel = scaled(s.pick(&VOWELS), fscale);
        let accent = if s.chance(0.3) { s.r(1.08, 1.2) } else { s.r(0.95, 1.03) };
        let onset = s.pick(&[Onset::Open, Onset::Stop, Onset::Stop, Onset::Fricative, Onset::Nasal]);
        plan.push(Syllable { start: t, dur, vowel, pitch: f0 * accent * (1.08 - 0.16 * t), onset });
        t += dur;
        if s.chance(0.12) {
            t += s.r(0.08, 0.15);
        }
    }
    plan
}

/// Controls for [`voice`] that speak `plan`; `whisper` turns voicing into aspiration.
fn babble_ctl(plan: Vec<Syllable>, fscale: f32, whisper: bool) -> impl FnMut(f32) -> Vf {
    let mut idx = 0;
    let silent = Vf { f0: 100.0, voiced: 0.0, breath: 0.0, hiss: 0.0, formants: plan[0].vowel };
    move |t| {
        while idx + 1 < plan.len() && t >= plan[idx + 1].start {
            idx += 1;
        }
        let syl = plan[idx];
        let u = (t - syl.start) / syl.dur;
        if !(0.0..1.0).contains(&u) {
            return Vf { formants: syl.vowel, ..silent };
        }
        let prev = if idx > 0 { plan[idx - 1].vowel } else { syl.vowel };
        let mut formants = mix4(prev, syl.vowel, smoothstep(u / 0.35));
        let (mut voiced, mut breath, mut hiss) = (1.0, 0.02, 0.0);
        let u0 = match syl.onset {
            Onset::Open => 0.0,
            Onset::Stop => {
                if u < 0.1 {
                    voiced = 0.0;
                } else if u < 0.16 {
                    voiced = 0.0;
                    breath = 0.8;
                    hiss = 0.2;
                }
                0.16
            }
            Onset::Fricative => {
                if u < 0.25 {
                    voiced = 0.0;
                    hiss = 0.5 * bump(u, 0.25);
                }
                0.25
            }
            Onset::Nasal => {
                if u < 0.2 {
                    voiced = 0.5;
                    formants = scaled(NASAL, fscale);
                }
                0.2
            }
        };
        let env = if u < u0 { 1.0 } else { smoothstep((u - u0) / 0.15) * (1.0 - smoothstep((u - 0.8) / 0.2)) };
        if whisper {
            breath = (breath + 0.7 * voiced) * env;
            voiced = 0.0;
        } else {
            voiced *= env;
        }
        Vf { f0: syl.pitch * (1.0 + 0.05 * (0.5 - u)), voiced, breath, hiss, formants }
    }
}

fn speech(s: &mut Synth, f0: f32, fscale: f32, rate: f32, whisper: bool, gain: f32) {
    let plan = babble_plan(s, rate, f0, fscale);
    let buf = voice(s, 1.0, fscale, [1.0, 0.6, 0.35, 0.2], babble_ctl(plan, fscale, whisper));
    s.mix(0.0, &buf, gain);
}

fn male_voice_babble(s: &mut Synth) {
    let f0 = s.r(100.0, 130.0);
    let rate = s.r(4.0, 5.0);
    speech(s, f0, 1.0, rate, false, 1.0);
}

fn female_voice_babble(s: &mut Synth) {
    let f0 = s.r(190.0, 240.0);
    let rate = s.r(4.0, 5.0);
    speech(s, f0, 1.17, rate, false, 1.0);
}

fn child_voice_babble(s: &mut Synth) {
    let f0 = s.r(270.0, 330.0);
    let rate = s.r(4.5, 5.5);
    speech(s, f0, 1.3, rate, false, 1.0);
}

fn whisper(s: &mut Synth) {
    let fscale = s.r(1.0, 1.2);
    let rate = s.r(4.0, 5.0);
    speech(s, 150.0, fscale, rate, true, 1.0);
}

fn crowd_babble(s: &mut Synth) {
    let voices = s.ri(5, 7);
    for _ in 0..voices {
        let (f0, fscale) = if s.chance(0.5) { (s.r(95.0, 140.0), 1.0) } else { (s.r(180.0, 250.0), 1.17) };
        let rate = s.r(3.5, 5.5);
        let gain = s.r(0.4, 1.0);
        speech(s, f0, fscale, rate, false, gain);
    }
}

fn singing_vowel(s: &mut Synth) {
    let f1 = s.rlog(180.0, 420.0);
    let melody = s.pick(&[[0.0, 2.0, 4.0], [0.0, 4.0, 7.0], [7.0, 5.0, 4.0], [0.0, 5.0, 2.0]]);
    let fscale = if f1 > 260.0 { 1.17 } else { 1.0 };
    let vowel = scaled(s.pick(&[VOWELS[0], VOWELS[3], VOWELS[1]]), fscale);
    let vib_rate = s.r(5.0, 6.0);
    let note = 1.0 / 3.0;
    let mut lfo = Phasor::default();
    let sr = s.sr;
    let mut formants = vowel;
    formants[3] = 2900.0;
    let buf = voice(s, 1.0, 1.0, [1.0, 0.7, 0.4, 0.5], |t| {
        let idx = ((t / note) as usize).min(2);
        let since = t - idx as f32 * note;
        let glide = smoothstep(since / 0.05);
        let prev = if idx > 0 { melody[idx - 1] } else { melody[0] };
        let f = semi(f1, lerp(prev, melody[idx], glide));
        let vib = 0.015 * smoothstep(t / 0.3) * sin_turns(lfo.tick(vib_rate, sr));
        Vf { f0: f * (1.0 + vib), voiced: smoothstep(t / 0.06), breath: 0.02, hiss: 0.0, formants }
    });
    s.mix(0.0, &buf, 1.0);
}

fn laughter(s: &mut Synth) {
    let count = s.ri(5, 7);
    let gap = s.r(0.12, 0.16);
    let f_start = s.r(260.0, 340.0);
    let fscale = s.r(1.0, 1.2);
    let vowel = scaled(VOWELS[0], fscale);
    let total = count as f32 * gap;
    let buf = voice(s, total.min(1.0), fscale, [1.0, 0.6, 0.35, 0.2], |t| {
        let k = (t / gap) as u32;
        let u = (t - k as f32 * gap) / gap;
        let series = k as f32 / count as f32;
        let amp = 1.0 - 0.6 * series;
        let f0 = f_start * (1.0 - 0.25 * series) * (1.0 - 0.08 * u);
        let (voiced, breath) = if u < 0.25 { (0.0, 0.6 * amp) } else { (amp * bump(u - 0.25, 0.75), 0.2 * amp) };
        Vf { f0, voiced, breath, hiss: 0.0, formants: vowel }
    });
    s.mix(0.02, &buf, 1.0);
}

fn humming(s: &mut Synth) {
    let f1 = s.rlog(110.0, 250.0);
    let melody = s.pick(&[[0.0, 4.0, 2.0], [0.0, -3.0, 2.0], [4.0, 2.0, 0.0], [0.0, 7.0, 5.0]]);
    let note = 1.0 / 3.0;
    let buf = voice(s, 1.0, 1.0, [1.0, 0.1, 0.05, 0.02], |t| {
        let idx = ((t / note) as usize).min(2);
        let since = t - idx as f32 * note;
        let prev = if idx > 0 { melody[idx - 1] } else { melody[0] };
        let f = semi(f1, lerp(prev, melody[idx], smoothstep(since / 0.06)));
        Vf { f0: f, voiced: smoothstep(t / 0.08), breath: 0.01, hiss: 0.0, formants: NASAL }
    });
    s.mix(0.0, &buf, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Animals
// ---------------------------------------------------------------------------------------------

/// A pure whistle following `freq(t)` over `[0, dur)` with a smooth bump envelope.
fn whistle(s: &mut Synth, t0: f32, dur: f32, amp: f32, freq: impl Fn(f32) -> f32) {
    let sr = s.sr;
    let limit = s.limit();
    let mut ph = Phasor::default();
    s.add(t0, dur, |t, _| {
        let f = freq(t).min(limit);
        amp * bump(t, dur) * harmonics(ph.tick(f, sr), f, &[1.0, 0.1], limit)
    });
}

fn bird_chirp(s: &mut Synth) {
    let count = s.ri(4, 7);
    let hi = s.r(4000.0, 6000.0);
    let lo = s.r(2000.0, 3000.0);
    let mut t = s.r(0.02, 0.1);
    for _ in 0..count {
        if t > 0.92 {
            break;
        }
        let dur = s.r(0.04, 0.09);
        let up = s.chance(0.25);
        let amp = s.r(0.6, 1.0);
        whistle(s, t, dur, amp, |u| {
            let x = u / dur;
            if up {
                lo * libm::powf(hi / lo, x)
            } else {
                hi * libm::powf(lo / hi, x)
            }
        });
        t += dur + s.r(0.04, 0.12);
    }
}

fn bird_trill(s: &mut Synth) {
    let rate = s.r(16.0, 25.0);
    let lo = s.r(2500.0, 3200.0);
    let hi = lo * s.r(1.3, 1.6);
    let start = s.r(0.05, 0.15);
    let len = s.r(0.5, 0.8);
    let notes = (len * rate) as u32;
    for k in 0..notes {
        let x = k as f32 / notes as f32;
        let drop = 1.0 - 0.2 * x;
        let dur = 0.7 / rate;
        whistle(s, start + k as f32 / rate, dur, bump(x, 1.0).max(0.2), |u| drop * lerp(lo, hi, u / dur));
    }
}

fn dog_bark(s: &mut Synth) {
    let count = s.ri(2, 3);
    let gap = s.r(0.3, 0.4);
    let f_hi = s.r(500.0, 700.0);
    let f1 = s.r(550.0, 700.0);
    let formants = [f1, s.r(1200.0, 1500.0), 2400.0, 3500.0];
    for k in 0..count {
        let dur = s.r(0.12, 0.2);
        let t0 = 0.02 + k as f32 * gap;
        let buf = voice(s, dur, 2.0, [1.0, 0.7, 0.4, 0.2], |t| Vf {
            f0: f_hi * (0.6 + 0.4 * libm::expf(-t / 0.05)),
            voiced: ad(t, 0.005, 0.08),
            breath: 0.3 * ad(t, 0.005, 0.05),
            hiss: 0.0,
            formants,
        });
        s.mix(t0, &buf, 1.0);
        s.shape(t0, dur, |y| libm::tanhf(3.0 * y));
    }
}

fn cat_meow(s: &mut Synth) {
    let dur = s.r(0.55, 0.8);
    let f0 = s.r(450.0, 600.0);
    let peak = f0 * s.r(1.3, 1.5);
    let fscale = s.r(1.3, 1.5);
    let (i, a, u) = (scaled(VOWELS[2], fscale), scaled(VOWELS[0], fscale), scaled(VOWELS[4], fscale));
    let buf = voice(s, dur, 1.2, [1.0, 0.7, 0.35, 0.2], |t| {
        let x = t / dur;
        let f = if x < 0.3 {
            lerp(f0, peak, smoothstep(x / 0.3))
        } else {
            lerp(peak, f0 * 0.85, smoothstep((x - 0.3) / 0.7))
        };
        let formants = if x < 0.4 { mix4(i, a, smoothstep(x / 0.4)) } else { mix4(a, u, smoothstep((x - 0.4) / 0.6)) };
        Vf { f0: f, voiced: gate(t, dur, 0.06, 0.15), breath: 0.05, hiss: 0.0, formants }
    });
    s.mix(0.05, &buf, 1.0);
}

fn frog_croak(s: &mut Synth) {
    let count = s.ri(2, 3);
    let pulse = s.r(60.0, 110.0);
    let f = s.r(400.0, 700.0);
    let modes = [(f, 1.0, 0.006), (f * 1.8, 0.4, 0.004)];
    let mut hits = Vec::new();
    let mut t0 = s.r(0.02, 0.1);
    for _ in 0..count {
        let len = s.r(0.15, 0.3);
        let n = (len * pulse) as u32;
        for k in 0..n {
            hits.push((t0 + k as f32 / pulse, bump(k as f32 + 0.5, n as f32)));
        }
        t0 += len + s.r(0.08, 0.15);
    }
    resonate(s, &modes, &hits, Exc::Click);
}

fn cricket(s: &mut Synth) {
    let sr = s.sr;
    let carrier = s.r(4000.0, 5000.0);
    let period = s.r(0.3, 0.5);
    let pulses = s.ri(3, 5);
    let pulse_len = s.r(0.015, 0.02);
    let pulse_gap = s.r(0.03, 0.04);
    let start = s.r(0.0, 0.1);
    let mut ph = Phasor::default();
    s.fill(|t, _| {
        let u = t - start;
        if u < 0.0 {
            return 0.0;
        }
        let c = u % period;
        let k = (c / pulse_gap) as u32;
        let env = if k < pulses { bump(c - k as f32 * pulse_gap, pulse_len) } else { 0.0 };
        env * sin_turns(ph.tick(carrier, sr))
    });
}

/// Soft hooting calls: `(start, dur, freq)` notes with a gentle pitch drop and breath.
fn hoots(s: &mut Synth, notes: &[(f32, f32, f32)]) {
    let sr = s.sr;
    for &(t0, dur, f) in notes {
        let mut bp = Biquad::bandpass(f, 3.0, sr);
        let limit = s.limit();
        let mut ph = Phasor::default();
        s.add(t0, dur, |t, rng| {
            let fi = f * (1.0 - 0.05 * t / dur);
            bump(t, dur) * (harmonics(ph.tick(fi, sr), fi, &[1.0, 0.2, 0.05], limit) + 0.3 * bp.tick(white(rng)))
        });
    }
}

fn owl_hoot(s: &mut Synth) {
    let f = s.r(300.0, 420.0);
    let first = s.r(0.22, 0.32);
    let n2 = s.r(0.15, 0.2);
    let t2 = first + s.r(0.15, 0.25);
    hoots(s, &[(0.02, first, f), (t2, n2, f * 0.97), (t2 + n2 + 0.05, n2, f * 0.95)]);
}

fn cuckoo(s: &mut Synth) {
    let f = s.r(620.0, 780.0);
    let d1 = s.r(0.18, 0.22);
    let d2 = s.r(0.22, 0.27);
    let t2 = 0.02 + d1 + s.r(0.06, 0.1);
    let mut notes = vec![(0.02, d1, f), (t2, d2, f * 0.794)];
    if t2 + d2 + 0.1 + d1 < 1.0 {
        notes.push((t2 + d2 + 0.1, d1, f));
    }
    hoots(s, &notes);
}

fn crow_caw(s: &mut Synth) {
    let count = s.ri(2, 3);
    let f0 = s.r(300.0, 450.0);
    let f1 = s.r(800.0, 1100.0);
    let formants = [f1, s.r(1600.0, 1800.0), 2500.0, 3500.0];
    let mut t0 = 0.02;
    for _ in 0..count {
        let dur = s.r(0.18, 0.28);
        let mut rough = Wobble::new(f0 * 0.5, &mut s.rng);
        let sr = s.sr;
        let mut rng = Noise::new(s.rng.fork(7), sr);
        let buf = voice(s, dur, 2.5, [1.0, 0.8, 0.4, 0.2], |t| Vf {
            f0: f0 * (1.0 - 0.2 * t / dur) * (1.0 + 0.1 * rough.tick(sr, &mut rng)),
            voiced: gate(t, dur, 0.01, 0.05),
            breath: 0.5 * gate(t, dur, 0.01, 0.05),
            hiss: 0.0,
            formants,
        });
        s.mix(t0, &buf, 1.0);
        s.shape(t0, dur, |y| libm::tanhf(2.0 * y));
        t0 += dur + s.r(0.1, 0.2);
        if t0 > 0.85 {
            break;
        }
    }
}

/// Insect wing buzz: a rich sawtooth at the wingbeat rate with manoeuvring drift and flutter.
fn wing_buzz(s: &mut Synth, f0: f32, drift: f32, flutter: f32, band: (f32, f32)) {
    let sr = s.sr;
    let mut ph = Phasor::default();
    let mut d = Wobble::new(s.r(1.5, 3.0), &mut s.rng);
    let mut fl = Wobble::new(s.r(3.0, 6.0), &mut s.rng);
    let mut hp = Biquad::highpass(band.0, 0.7, sr);
    let mut lp = Biquad::lowpass(band.1, 0.7, sr);
    s.fill(|_, rng| {
        let f = f0 * (1.0 + drift * d.tick(sr, rng));
        let am = 1.0 + flutter * fl.tick(sr, rng);
        am * lp.tick(hp.tick(saw(ph.tick(f, sr), f, sr)))
    });
}

fn bee_buzz(s: &mut Synth) {
    let f0 = s.r(190.0, 250.0);
    wing_buzz(s, f0, 0.04, 0.3, (200.0, 3000.0));
}

fn mosquito_whine(s: &mut Synth) {
    let f0 = s.r(450.0, 650.0);
    wing_buzz(s, f0, 0.03, 0.5, (400.0, 4000.0));
}

fn cow_moo(s: &mut Synth) {
    let dur = s.r(0.75, 0.9);
    let f0 = s.r(110.0, 150.0);
    let (m, oo, a) = (NASAL, [350.0, 700.0, 2200.0, 3200.0], [650.0, 1000.0, 2400.0, 3300.0]);
    let buf = voice(s, dur, 1.3, [1.0, 0.6, 0.3, 0.15], |t| {
        let x = t / dur;
        let f = f0
            * if x < 0.4 { lerp(0.8, 1.0, smoothstep(x / 0.4)) } else { lerp(1.0, 0.85, smoothstep((x - 0.4) / 0.6)) };
        let formants = if x < 0.15 {
            mix4(m, oo, smoothstep(x / 0.15))
        } else if x < 0.6 {
            mix4(oo, a, smoothstep((x - 0.15) / 0.45))
        } else {
            mix4(a, oo, smoothstep((x - 0.6) / 0.4))
        };
        Vf { f0: f, voiced: gate(t, dur, 0.1, 0.2), breath: 0.05, hiss: 0.0, formants }
    });
    s.mix(0.05, &buf, 1.0);
}

fn duck_quack(s: &mut Synth) {
    let count = s.ri(2, 3);
    let gap = s.r(0.25, 0.35);
    let f0 = s.r(200.0, 300.0);
    let formants = [s.r(800.0, 1000.0), s.r(1500.0, 1700.0), 2500.0, 3500.0];
    for k in 0..count {
        let dur = s.r(0.12, 0.18);
        let t0 = 0.02 + k as f32 * gap;
        let buf = voice(s, dur, 0.7, [1.0, 0.9, 0.5, 0.2], |t| Vf {
            f0: f0 * (1.0 - 0.25 * t / dur),
            voiced: gate(t, dur, 0.01, 0.04),
            breath: 0.15,
            hiss: 0.0,
            formants,
        });
        s.mix(t0, &buf, 1.0);
        s.shape(t0, dur, |y| libm::tanhf(4.0 * y));
    }
}

fn sheep_bleat(s: &mut Synth) {
    let sr = s.sr;
    let dur = s.r(0.6, 0.8);
    let f0 = s.r(250.0, 380.0);
    let rate = s.r(7.0, 9.0);
    let formants = [600.0, 1700.0, 2600.0, 3500.0];
    let mut lfo = Phasor::default();
    let buf = voice(s, dur, 1.5, [1.0, 0.6, 0.35, 0.2], |t| {
        let m = sin_turns(lfo.tick(rate, sr));
        Vf {
            f0: f0 * (1.0 + 0.06 * m),
            voiced: gate(t, dur, 0.04, 0.2) * (0.6 + 0.4 * m.abs()),
            breath: 0.1,
            hiss: 0.0,
            formants,
        }
    });
    s.mix(0.05, &buf, 1.0);
}

fn wolf_howl(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f0 = s.r(350.0, 450.0);
    let rise = s.r(1.4, 1.7);
    let vib = s.r(4.0, 5.0);
    let (mut ph, mut lfo) = (Phasor::default(), Phasor::default());
    let mut breath = Biquad::bandpass(f0 * 2.0, 2.0, sr);
    s.add(0.03, 0.95, |t, rng| {
        let f = f0 * lerp(1.0, rise, smoothstep(t / 0.35)) * (1.0 - 0.1 * smoothstep((t - 0.75) / 0.2));
        let f = f * (1.0 + 0.01 * sin_turns(lfo.tick(vib, sr)));
        gate(t, 0.95, 0.1, 0.15)
            * (harmonics(ph.tick(f, sr), f, &[1.0, 0.25, 0.1], limit) + 0.1 * breath.tick(white(rng)))
    });
}

// ---------------------------------------------------------------------------------------------
// Clicks and ticks
// ---------------------------------------------------------------------------------------------

fn clock_tick(s: &mut Synth) {
    let f = s.r(2000.0, 3000.0);
    let interval = s.pick(&[0.5, 1.0 / 3.0, 0.25]);
    let mut t = s.r(0.02, 0.15);
    let mut k = 0;
    while t < 0.97 {
        let fk = if k % 2 == 0 { f } else { f * 0.85 };
        strike(s, t, &[(fk, 1.0, 0.006), (fk * 1.7, 0.6, 0.004), (fk * 0.45, 0.5, 0.01)], Exc::Click, 1.0);
        t += interval;
        k += 1;
    }
}

fn metronome(s: &mut Synth) {
    let interval = 60.0 / s.r(100.0, 180.0);
    let bell = s.r(1500.0, 2000.0);
    let wood = s.r(1000.0, 1300.0);
    let mut t = s.r(0.02, 0.1);
    let mut k = 0;
    while t < 0.97 {
        strike(s, t, &[(wood, 1.0, 0.012), (wood * 2.6, 0.5, 0.006)], Exc::Click, 1.0);
        if k == 0 {
            strike(s, t, &[(bell, 0.8, 0.06)], Exc::Click, 1.0);
        }
        t += interval;
        k += 1;
    }
}

fn typing(s: &mut Synth) {
    let mut t = s.r(0.01, 0.05);
    while t < 0.95 {
        let space = s.chance(0.12);
        let f = if space { s.r(500.0, 700.0) } else { s.r(2000.0, 3500.0) };
        let thock = s.r(900.0, 1300.0);
        let amp = s.r(0.6, 1.0);
        strike(s, t, &[(f, 1.0, 0.004), (thock, 0.6, 0.008)], Exc::Click, amp);
        let release = t + s.r(0.06, 0.1);
        strike(s, release, &[(f * 1.1, 0.5, 0.003)], Exc::Click, 0.4 * amp);
        t += s.r(0.06, 0.2);
    }
}

fn geiger_counter(s: &mut Synth) {
    let rate = s.r(8.0, 40.0);
    let f = s.r(1800.0, 2500.0);
    let mut hits = Vec::new();
    let mut t = 0.0;
    loop {
        t += -libm::logf(1.0 - s.rng.next_f32()) / rate;
        if t > 0.97 {
            break;
        }
        hits.push((t, 1.0));
    }
    while hits.len() < 3 {
        hits.push((s.r(0.02, 0.95), 1.0));
    }
    resonate(s, &[(f, 1.0, 0.0015), (4000.0, 0.5, 0.001), (700.0, 0.3, 0.003)], &hits, Exc::Click);
}

fn ratchet(s: &mut Synth) {
    let rate = s.r(25.0, 40.0);
    let f = s.r(3000.0, 4500.0);
    let burst = s.r(0.25, 0.4);
    let second = burst + s.r(0.1, 0.2);
    let mut hits = Vec::new();
    for start in [0.02, second] {
        let mut k = 0;
        while (k as f32) / rate < burst && start + k as f32 / rate < 0.97 {
            hits.push((start + k as f32 / rate, if k % 2 == 0 { 1.0 } else { 0.8 }));
            k += 1;
        }
    }
    resonate(s, &[(f, 1.0, 0.003), (f * 0.45, 0.6, 0.004)], &hits, Exc::Click);
}

// ---------------------------------------------------------------------------------------------
// Chirps, sweeps and telephone tones
// ---------------------------------------------------------------------------------------------

fn sweep_linear(s: &mut Synth) {
    let sr = s.sr;
    let (f1, f2) = (s.r(200.0, 500.0), s.r(3500.0, 6000.0));
    let mut ph = Phasor::default();
    s.add(0.05, 0.9, |t, _| gate(t, 0.9, 0.01, 0.01) * sin_turns(ph.tick(lerp(f1, f2, t / 0.9), sr)));
}

fn sweep_exponential(s: &mut Synth) {
    let sr = s.sr;
    let (f1, f2) = (s.r(80.0, 200.0), s.r(4000.0, 7000.0));
    let mut ph = Phasor::default();
    s.add(0.05, 0.9, |t, _| gate(t, 0.9, 0.01, 0.01) * sin_turns(ph.tick(f1 * libm::powf(f2 / f1, t / 0.9), sr)));
}

fn fm_chirp(s: &mut Synth) {
    let sr = s.sr;
    let count = s.ri(4, 6);
    let gap = 0.95 / count as f32;
    let c0 = s.r(800.0, 2000.0);
    let span = s.r(1.5, 3.0);
    let ratio = s.r(0.5, 1.0);
    let index = s.r(1.0, 3.0);
    let limit = s.limit();
    for k in 0..count {
        let dur = s.r(0.07, 0.12);
        let (mut pc, mut pm) = (Phasor::default(), Phasor::default());
        s.add(0.02 + k as f32 * gap, dur, |t, _| {
            let fc = (c0 * libm::powf(span, t / dur)).min(0.6 * limit);
            let i = index.min(((limit - fc) / (fc * ratio) - 1.0).max(0.0));
            bump(t, dur) * libm::sinf(TAU * pc.tick(fc, sr) + i * sin_turns(pm.tick(fc * ratio, sr)))
        });
    }
}

fn phone_ring(s: &mut Synth) {
    let f1 = s.r(1000.0, 1400.0);
    let f2 = f1 * s.r(1.15, 1.25);
    let rate = s.r(20.0, 25.0);
    let double = s.chance(0.6);
    let mut hits_a = Vec::new();
    let mut hits_b = Vec::new();
    let mut k = 0;
    let mut t = 0.01;
    while t < 0.97 {
        let on = !double || !(0.4..0.6).contains(&t);
        if on {
            if k % 2 == 0 {
                hits_a.push((t, 1.0));
            } else {
                hits_b.push((t, 1.0));
            }
        }
        t += 0.5 / rate;
        k += 1;
    }
    resonate(s, &[(f1, 1.0, 0.08), (f1 * 2.4, 0.3, 0.03)], &hits_a, Exc::Soft(4000.0));
    resonate(s, &[(f2, 1.0, 0.08), (f2 * 2.4, 0.3, 0.03)], &hits_b, Exc::Soft(4000.0));
}

/// A sum of sine tones gated by `on(t)`.
fn dual_tone(s: &mut Synth, freqs: &[f32], on: impl Fn(f32) -> bool) {
    let sr = s.sr;
    let mut ph: Vec<Phasor> = freqs.iter().map(|_| Phasor::default()).collect();
    let step = 1.0 / (0.003 * sr);
    let mut g = 0.0f32;
    s.fill(|t, _| {
        g = if on(t) { (g + step).min(1.0) } else { (g - step).max(0.0) };
        let mut y = 0.0;
        for (p, &f) in ph.iter_mut().zip(freqs) {
            y += sin_turns(p.tick(f, sr));
        }
        g * y
    });
}

fn dial_tone(s: &mut Synth) {
    let standard = s.pick(&[&[350.0, 440.0][..], &[350.0, 450.0][..], &[425.0][..], &[400.0, 450.0][..]]);
    let detune = s.r(0.998, 1.002);
    let freqs: Vec<f32> = standard.iter().map(|f| f * detune).collect();
    dual_tone(s, &freqs, |_| true);
    let sr = s.sr;
    let mut lp = Biquad::lowpass(3000.0, 0.7, sr);
    s.fill(|_, rng| 0.02 * lp.tick(white(rng)));
}

fn busy_signal(s: &mut Synth) {
    let (freqs, period) = s.pick(&[(&[480.0, 620.0][..], 1.0), (&[425.0][..], 0.5), (&[400.0][..], 0.75)]);
    let offset = s.r(0.0, period);
    dual_tone(s, freqs, |t| ((t + offset) % period) < 0.5 * period);
}

fn dtmf_digits(s: &mut Synth) {
    const ROWS: [f32; 4] = [697.0, 770.0, 852.0, 941.0];
    const COLS: [f32; 3] = [1209.0, 1336.0, 1477.0];
    let len = s.r(0.07, 0.1);
    let gap = s.r(0.04, 0.07);
    let mut t = 0.02;
    while t + len < 0.98 {
        let (r, c) = (s.pick(&ROWS), s.pick(&COLS));
        let sr = s.sr;
        let (mut p1, mut p2) = (Phasor::default(), Phasor::default());
        s.add(t, len, |u, _| gate(u, len, 0.003, 0.003) * (sin_turns(p1.tick(r, sr)) + sin_turns(p2.tick(c, sr))));
        t += len + gap;
    }
}

fn sonar_ping(s: &mut Synth) {
    let sr = s.sr;
    let f = s.r(1000.0, 2000.0);
    let tau = s.r(0.15, 0.25);
    let delay = s.r(0.35, 0.6);
    let echo = s.r(0.3, 0.5);
    for (t0, amp) in [(0.02, 1.0), (0.02 + delay, echo)] {
        let mut ph = Phasor::default();
        s.add(t0, 1.0, |t, _| amp * ad(t, 0.005, tau) * sin_turns(ph.tick(f * (1.0 - 0.01 * t), sr)));
    }
}

fn laser_zap(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let count = s.ri(2, 3);
    let gap = 0.95 / count as f32;
    let hi = s.r(3000.0, 5000.0);
    let lo = s.r(150.0, 300.0);
    let wobble = s.r(30.0, 60.0);
    for k in 0..count {
        let dur = s.r(0.12, 0.25);
        let (mut ph, mut lfo) = (Phasor::default(), Phasor::default());
        s.add(0.02 + k as f32 * gap, dur, |t, _| {
            let f = hi * libm::powf(lo / hi, t / dur) * (1.0 + 0.1 * sin_turns(lfo.tick(wobble, sr)));
            ad(t, 0.002, dur / 2.0) * harmonics(ph.tick(f, sr), f, &[1.0, 0.5, 0.33], limit)
        });
    }
}

// ---------------------------------------------------------------------------------------------
// The table: name (= synthesis function), family, cluster, split.
//
// Splits follow SoundSpaces' 73 / 11 / 18 of 102 and hold out whole clusters, one or two per
// family, so that every family still has training sounds:
//   val  (11): music_box, cowbell, smoke_alarm_chirp, vacuum_cleaner, boiling_water, glass_clink,
//              steam_hiss, laughter, duck_quack, geiger_counter, laser_zap
//   test (18): violin/cello (bowed_string), wind_chimes, bongo, buzzer, helicopter, jackhammer,
//              pouring_water, coins_jingle, bouncing_ball/ping_pong (bounce), fire_crackle,
//              whisper, owl_hoot/cuckoo (hooting_bird), sheep_bleat, ratchet, phone_ring
// ---------------------------------------------------------------------------------------------

macro_rules! table {
    ($($name:ident, $family:ident, $cluster:literal, $split:ident;)*) => {
        const TABLE: &[Entry] = &[$(Entry {
            name: stringify!($name),
            family: SoundFamily::$family,
            cluster: $cluster,
            split: SoundSplit::$split,
            synth: $name,
        },)*];
    };
}

table! {
    guitar_pluck, Instrument, "plucked_string", Train;
    bass_pluck, Instrument, "plucked_string", Train;
    harp_arpeggio, Instrument, "plucked_string", Train;
    bell_fm, Instrument, "bell", Train;
    church_bell, Instrument, "bell", Train;
    wind_chimes, Instrument, "chimes", Test;
    organ_chord, Instrument, "organ", Train;
    violin_bowed, Instrument, "bowed_string", Test;
    cello_bowed, Instrument, "bowed_string", Test;
    marimba, Instrument, "mallet", Train;
    xylophone, Instrument, "mallet", Train;
    flute, Instrument, "flute", Train;
    clarinet, Instrument, "reed", Train;
    trumpet, Instrument, "brass", Train;
    piano_note, Instrument, "piano", Train;
    music_box, Instrument, "music_box", Val;

    drum_beat, Percussion, "drum_kit", Train;
    snare_roll, Percussion, "drum_kit", Train;
    bongo, Percussion, "hand_drum", Test;
    shaker, Percussion, "shaker", Train;
    cowbell, Percussion, "cowbell", Val;
    cymbal_crash, Percussion, "cymbal", Train;

    siren_wail, Alarm, "siren", Train;
    siren_yelp, Alarm, "siren", Train;
    siren_two_tone, Alarm, "siren", Train;
    car_alarm, Alarm, "siren", Train;
    alarm_beep, Alarm, "beeper", Train;
    reversing_beeper, Alarm, "beeper", Train;
    smoke_alarm_chirp, Alarm, "piezo_chirp", Val;
    buzzer, Alarm, "buzzer", Test;
    alarm_bell, Alarm, "alarm_bell", Train;

    car_engine_idle, Engine, "combustion_engine", Train;
    motorcycle_rev, Engine, "combustion_engine", Train;
    diesel_truck, Engine, "combustion_engine", Train;
    electric_motor, Engine, "electric_motor", Train;
    power_drill, Engine, "power_tool", Train;
    circular_saw, Engine, "power_tool", Train;
    desk_fan, Engine, "fan", Train;
    vacuum_cleaner, Engine, "vacuum", Val;
    mains_hum, Engine, "hum", Train;
    helicopter, Engine, "rotor", Test;
    jackhammer, Engine, "jackhammer", Test;

    running_tap, Water, "running_water", Train;
    babbling_brook, Water, "running_water", Train;
    water_drips, Water, "drips", Train;
    rain, Water, "rain", Train;
    pouring_water, Water, "pouring", Test;
    boiling_water, Water, "boiling", Val;
    ocean_wave, Water, "waves", Train;

    door_knock, Impact, "knock", Train;
    hammer_nail, Impact, "hammer", Train;
    footsteps, Impact, "footsteps", Train;
    bouncing_ball, Impact, "bounce", Test;
    ping_pong, Impact, "bounce", Test;
    glass_clink, Impact, "glass", Val;
    door_slam, Impact, "slam", Train;
    coins_jingle, Impact, "coins", Test;

    pink_noise, Noise, "colored_noise", Train;
    brown_noise, Noise, "colored_noise", Train;
    white_noise, Noise, "colored_noise", Train;
    wind_gusts, Noise, "wind", Train;
    fire_crackle, Noise, "fire", Test;
    steam_hiss, Noise, "hiss", Val;
    radio_static, Noise, "static", Train;
    applause, Noise, "applause", Train;

    male_voice_babble, Voice, "speech", Train;
    female_voice_babble, Voice, "speech", Train;
    child_voice_babble, Voice, "speech", Train;
    whisper, Voice, "whisper", Test;
    crowd_babble, Voice, "crowd", Train;
    singing_vowel, Voice, "singing", Train;
    laughter, Voice, "laughter", Val;
    humming, Voice, "singing", Train;

    bird_chirp, Animal, "songbird", Train;
    bird_trill, Animal, "songbird", Train;
    dog_bark, Animal, "dog", Train;
    cat_meow, Animal, "cat", Train;
    frog_croak, Animal, "frog", Train;
    cricket, Animal, "cricket", Train;
    owl_hoot, Animal, "hooting_bird", Test;
    cuckoo, Animal, "hooting_bird", Test;
    crow_caw, Animal, "crow", Train;
    bee_buzz, Animal, "buzzing_insect", Train;
    mosquito_whine, Animal, "buzzing_insect", Train;
    cow_moo, Animal, "cattle", Train;
    duck_quack, Animal, "duck", Val;
    sheep_bleat, Animal, "sheep", Test;
    wolf_howl, Animal, "howl", Train;

    clock_tick, Click, "ticking", Train;
    metronome, Click, "ticking", Train;
    typing, Click, "typing", Train;
    geiger_counter, Click, "geiger", Val;
    ratchet, Click, "ratchet", Test;

    sweep_linear, Tone, "sweep", Train;
    sweep_exponential, Tone, "sweep", Train;
    fm_chirp, Tone, "chirp", Train;
    phone_ring, Tone, "phone_ring", Test;
    dial_tone, Tone, "telephone_tone", Train;
    busy_signal, Tone, "telephone_tone", Train;
    dtmf_digits, Tone, "dtmf", Train;
    sonar_ping, Tone, "ping", Train;
    laser_zap, Tone, "zap", Val;
}

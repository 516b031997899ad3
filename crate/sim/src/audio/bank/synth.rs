//! The bank's synthesis engine: one clip's context ([`Synth`]: output buffer, rate, the
//! variant's parameter and noise generators), the output stage every clip passes ([`finish`]),
//! and the DSP kit the recipes are made of (oscillators, envelopes, filters, resonators, noise).

use core::f32::consts::{PI, TAU};

use super::{CLIP_PEAK, CONTENT_LIMIT_HZ, DEFAULT_SAMPLE_RATE_HZ};
use crate::rng::Pcg32;

/// Cut-off of the final lowpass every clip passes through.
const OUTPUT_LOWPASS_HZ: f32 = 7_000.0;
/// Fade-in and fade-out length, to avoid clicks at the clip edges.
const FADE_S: f32 = 0.005;

/// DC blocker, 4th-order Butterworth lowpass, fades and peak normalisation.
pub(super) fn finish(out: &mut [f32], sr: f32) {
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
pub(super) struct Synth {
    pub(super) sr: f32,
    pub(super) out: Vec<f32>,
    /// Parameter draws. Kept apart from the per-sample noise so that a variant's parameters do
    /// not depend on the sample rate.
    pub(super) rng: Pcg32,
    pub(super) noise: Noise,
}

/// Per-sample noise. [`Noise::white`] has a fixed power per Hz (its variance grows with the
/// rate), so a filtered noise band is equally loud at 16 kHz and at 44.1 kHz.
pub(super) struct Noise {
    rng: Pcg32,
    gain: f32,
}

impl Noise {
    pub(super) fn new(rng: Pcg32, sr: f32) -> Self {
        Noise { rng, gain: libm::sqrtf(sr / DEFAULT_SAMPLE_RATE_HZ as f32) }
    }
    /// Uniform in `[-1, 1)` at every rate.
    pub(super) fn uniform(&mut self) -> f32 {
        self.rng.next_f32() * 2.0 - 1.0
    }
    /// White noise with the power density that [`Self::uniform`] has at 16 kHz.
    pub(super) fn white(&mut self) -> f32 {
        self.gain * self.uniform()
    }
    pub(super) fn next_f32(&mut self) -> f32 {
        self.rng.next_f32()
    }
    pub(super) fn chance(&mut self, p: f32) -> bool {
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
    pub(super) fn limit(&self) -> f32 {
        CONTENT_LIMIT_HZ.min(0.45 * self.sr)
    }
    pub(super) fn r(&mut self, lo: f32, hi: f32) -> f32 {
        self.rng.range_f32(lo, hi)
    }
    /// Log-uniform in `[lo, hi)`: the natural distribution for frequencies and rates.
    pub(super) fn rlog(&mut self, lo: f32, hi: f32) -> f32 {
        lo * libm::powf(hi / lo, self.rng.next_f32())
    }
    pub(super) fn ri(&mut self, lo: u32, hi: u32) -> u32 {
        self.rng.range_u32(lo, hi)
    }
    pub(super) fn chance(&mut self, p: f32) -> bool {
        self.rng.chance(p)
    }
    pub(super) fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.rng.below(xs.len() as u32) as usize]
    }

    /// Adds `f(t, rng)` for local time `t` in `[0, dur)` seconds, starting at `t0` seconds.
    pub(super) fn add(&mut self, t0: f32, dur: f32, mut f: impl FnMut(f32, &mut Noise) -> f32) {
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
    pub(super) fn fill(&mut self, f: impl FnMut(f32, &mut Noise) -> f32) {
        self.add(0.0, 1.0, f);
    }

    /// Mixes a rendered buffer in at `t0` seconds.
    pub(super) fn mix(&mut self, t0: f32, buf: &[f32], gain: f32) {
        let start = sample_index(t0, self.sr).min(self.out.len());
        for (y, &x) in self.out[start..].iter_mut().zip(buf) {
            *y += gain * x;
        }
    }

    /// Applies `f` to the samples in `[t0, t0 + dur)`, e.g. a saturation.
    pub(super) fn shape(&mut self, t0: f32, dur: f32, f: impl Fn(f32) -> f32) {
        let n = self.out.len();
        let start = sample_index(t0, self.sr).min(n);
        let end = sample_index(t0 + dur, self.sr).min(n);
        for y in &mut self.out[start..end] {
            *y = f(*y);
        }
    }
}

// The DSP kit (all f32, libm only).

pub(super) fn white(noise: &mut Noise) -> f32 {
    noise.white()
}

pub(super) fn sin_turns(p: f32) -> f32 {
    libm::sinf(TAU * p)
}

/// `f` moved by `st` semitones.
pub(super) fn semi(f: f32, st: f32) -> f32 {
    f * libm::exp2f(st / 12.0)
}

pub(super) fn smoothstep(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

pub(super) fn lerp(a: f32, b: f32, u: f32) -> f32 {
    a + (b - a) * u
}

/// Linear attack over `att` seconds, then exponential decay with time constant `tau`.
pub(super) fn ad(t: f32, att: f32, tau: f32) -> f32 {
    if t < att {
        t / att
    } else {
        libm::expf(-(t - att) / tau)
    }
}

/// A gate of `dur` seconds with linear ramps `att` and `rel` inside it.
pub(super) fn gate(t: f32, dur: f32, att: f32, rel: f32) -> f32 {
    if t < 0.0 || t >= dur {
        0.0
    } else {
        (t / att).min((dur - t) / rel).min(1.0)
    }
}

/// A raised-sine bump over `[0, dur)`: smooth notes and chirps without clicks.
pub(super) fn bump(t: f32, dur: f32) -> f32 {
    if t < 0.0 || t >= dur {
        0.0
    } else {
        let s = libm::sinf(PI * t / dur);
        s * s
    }
}

/// Phase accumulator in turns.
#[derive(Clone, Copy, Default)]
pub(super) struct Phasor {
    p: f32,
}

impl Phasor {
    pub(super) fn at(p: f32) -> Self {
        Phasor { p }
    }
    /// The current phase; then advances by `freq / sr`.
    pub(super) fn tick(&mut self, freq: f32, sr: f32) -> f32 {
        let p = self.p;
        self.p += freq / sr;
        if !(0.0..1.0).contains(&self.p) {
            self.p -= libm::floorf(self.p);
        }
        p
    }
    /// Like [`Self::tick`], also telling whether the phase wrapped (a period started).
    pub(super) fn tick_wrap(&mut self, freq: f32, sr: f32) -> (f32, bool) {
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
pub(super) fn saw(p: f32, freq: f32, sr: f32) -> f32 {
    let dt = (freq / sr).min(0.5);
    2.0 * p - 1.0 - poly_blep(p, dt)
}

/// Sum of harmonics `k = 1..=amps.len()` of phase `p` (turns) and fundamental `f0` by the
/// Chebyshev recursion (one `sinf`/`cosf` per sample); partials near `limit` fade out so nothing
/// folds over Nyquist.
pub(super) fn harmonics(p: f32, f0: f32, amps: &[f32], limit: f32) -> f32 {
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
pub(super) fn tilt(n: usize, tilt: f32) -> Vec<f32> {
    (1..=n).map(|k| libm::powf(k as f32, -tilt)).collect()
}

/// Odd harmonics only (clarinet, square-ish alarms), `1 / k^tilt`.
pub(super) fn odd(n: usize, tilt: f32) -> Vec<f32> {
    (1..=n).map(|k| if k % 2 == 1 { libm::powf(k as f32, -tilt) } else { 0.0 }).collect()
}

/// One-pole lowpass `y += (1 - a)(x - y)`, its cut-off given in Hz so it is rate independent.
#[derive(Clone, Copy)]
struct OnePole {
    a: f32,
    y: f32,
}

impl OnePole {
    pub(super) fn lowpass(f: f32, sr: f32) -> Self {
        OnePole { a: libm::expf(-TAU * f.min(0.45 * sr) / sr), y: 0.0 }
    }
    pub(super) fn tick(&mut self, x: f32) -> f32 {
        self.y = x + self.a * (self.y - x);
        self.y
    }
}

/// RBJ cookbook biquad, direct form I (its state survives coefficient changes).
#[derive(Clone, Copy, Default)]
pub(super) struct Biquad {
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
    pub(super) fn lowpass(f: f32, q: f32, sr: f32) -> Self {
        let mut b = Biquad::default();
        b.set_lowpass(f, q, sr);
        b
    }
    pub(super) fn highpass(f: f32, q: f32, sr: f32) -> Self {
        let mut b = Biquad::default();
        b.set_highpass(f, q, sr);
        b
    }
    pub(super) fn bandpass(f: f32, q: f32, sr: f32) -> Self {
        let mut b = Biquad::default();
        b.set_bandpass(f, q, sr);
        b
    }
    pub(super) fn set(&mut self, b: [f32; 3], a0: f32, a1: f32, a2: f32) {
        self.b0 = b[0] / a0;
        self.b1 = b[1] / a0;
        self.b2 = b[2] / a0;
        self.a1 = a1 / a0;
        self.a2 = a2 / a0;
    }
    pub(super) fn set_lowpass(&mut self, f: f32, q: f32, sr: f32) {
        let (c, al) = rbj(f, q, sr);
        self.set([(1.0 - c) / 2.0, 1.0 - c, (1.0 - c) / 2.0], 1.0 + al, -2.0 * c, 1.0 - al);
    }
    pub(super) fn set_highpass(&mut self, f: f32, q: f32, sr: f32) {
        let (c, al) = rbj(f, q, sr);
        self.set([(1.0 + c) / 2.0, -(1.0 + c), (1.0 + c) / 2.0], 1.0 + al, -2.0 * c, 1.0 - al);
    }
    /// Bandpass with 0 dB gain at the centre.
    pub(super) fn set_bandpass(&mut self, f: f32, q: f32, sr: f32) {
        let (c, al) = rbj(f, q, sr);
        self.set([al, 0.0, -al], 1.0 + al, -2.0 * c, 1.0 - al);
    }
    pub(super) fn tick(&mut self, x: f32) -> f32 {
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
pub(super) struct Mode {
    c: f32,
    r2: f32,
    g: f32,
    y1: f32,
    y2: f32,
}

impl Mode {
    pub(super) fn new(freq: f32, tau: f32, amp: f32, sr: f32) -> Self {
        let w = TAU * freq.clamp(1.0, 0.49 * sr) / sr;
        let r = libm::expf(-1.0 / (tau * sr));
        Mode { c: 2.0 * r * libm::cosf(w), r2: r * r, g: amp * libm::sinf(w), y1: 0.0, y2: 0.0 }
    }
    pub(super) fn tick(&mut self, x: f32) -> f32 {
        let y = self.g * x + self.c * self.y1 - self.r2 * self.y2;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }
}

/// Pink noise: Paul Kellet's three-pole filter with its poles placed in Hz, so the spectrum does not
/// depend on the sample rate.
pub(super) struct Pink {
    p: [f32; 3],
    g: [f32; 3],
    b: [f32; 3],
}

impl Pink {
    pub(super) fn new(sr: f32) -> Self {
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
    pub(super) fn tick(&mut self, noise: &mut Noise) -> f32 {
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
pub(super) struct Brown {
    lp: OnePole,
    gain: f32,
}

impl Brown {
    pub(super) fn new(corner: f32, sr: f32) -> Self {
        let lp = OnePole::lowpass(corner, sr);
        let gain = libm::sqrtf(3.0 * (1.0 + lp.a) / (1.0 - lp.a));
        Brown { lp, gain }
    }
    /// Uses rate-independent [`Noise::uniform`]: the unit-variance scaling already makes the
    /// (low-frequency) spectrum the same at every rate.
    pub(super) fn tick(&mut self, noise: &mut Noise) -> f32 {
        self.gain * self.lp.tick(noise.uniform())
    }
}

/// Smoothly interpolated random values in `[-1, 1]`, about `rate` new values a second: gusts,
/// flicker, drifting pitch.
pub(super) struct Wobble {
    rate: f32,
    phase: f32,
    a: f32,
    b: f32,
}

impl Wobble {
    pub(super) fn new(rate: f32, rng: &mut Pcg32) -> Self {
        let mut u = || rng.next_f32() * 2.0 - 1.0;
        Wobble { rate, phase: 0.5 + 0.5 * u(), a: u(), b: u() }
    }
    pub(super) fn tick(&mut self, sr: f32, noise: &mut Noise) -> f32 {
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
pub(super) enum Exc {
    /// A single-sample impulse: hard, bright strike.
    Click,
    /// A one-pole lowpassed impulse with this cut-off in Hz: a soft mallet, knuckle or heel.
    Soft(f32),
}

impl Exc {
    pub(super) fn len(self, sr: f32) -> usize {
        match self {
            Exc::Click => 1,
            Exc::Soft(fc) => ((6.9 * sr / (TAU * fc.min(0.45 * sr))) as usize).max(1),
        }
    }
    pub(super) fn sample(self, k: usize, sr: f32) -> f32 {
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
pub(super) fn resonate(s: &mut Synth, modes: &[(f32, f32, f32)], hits: &[(f32, f32)], exc: Exc) {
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
pub(super) fn strike(s: &mut Synth, t0: f32, modes: &[(f32, f32, f32)], exc: Exc, amp: f32) {
    resonate(s, modes, &[(t0, amp)], exc);
}

/// A noise burst through `filter`: attack `att`, exponential decay `tau`.
pub(super) fn noise_burst(s: &mut Synth, t0: f32, mut filter: Biquad, att: f32, tau: f32, amp: f32) {
    s.add(t0, att + 7.0 * tau, |t, rng| amp * ad(t, att, tau) * filter.tick(white(rng)));
}

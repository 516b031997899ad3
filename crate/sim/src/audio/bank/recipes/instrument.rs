//! The `instrument` family's recipes: plucked and bowed strings, bells, organ, mallets, winds and
//! brass, piano and music box.

use core::f32::consts::TAU;

use crate::audio::bank::synth::{
    ad, bump, gate, harmonics, lerp, odd, semi, sin_turns, smoothstep, strike, tilt, white, Biquad, Exc, Phasor, Synth,
};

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
    pub(super) fn new(fc: f32, sr: f32) -> Self {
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
    pub(super) fn delay(&self) -> f32 {
        self.a / (1.0 - self.a) + self.b / (1.0 + self.b)
    }
    pub(super) fn tick(&mut self, x: f32) -> f32 {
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

pub(super) fn guitar_pluck(s: &mut Synth) {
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

pub(super) fn bass_pluck(s: &mut Synth) {
    let root = s.rlog(41.0, 70.0);
    let bright = s.r(600.0, 1000.0);
    let second = s.pick(&[5.0, 7.0, 12.0, -5.0]);
    let t1 = s.r(0.4, 0.55);
    pluck(s, 0.01, root, bright, 2.5, 1.0);
    pluck(s, t1, semi(root, second), bright, 2.5, 1.0);
}

pub(super) fn harp_arpeggio(s: &mut Synth) {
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

pub(super) fn bell_fm(s: &mut Synth) {
    let fc = s.rlog(500.0, 900.0);
    let index = s.r(3.0, 5.0);
    let tau = s.r(0.4, 0.7);
    fm_bell(s, 0.01, fc, 1.4, index, tau, 1.0);
    if s.chance(0.6) {
        let t1 = s.r(0.45, 0.6);
        fm_bell(s, t1, fc, 1.4, index, tau, 0.8);
    }
}

pub(super) fn church_bell(s: &mut Synth) {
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

pub(super) fn wind_chimes(s: &mut Synth) {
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

pub(super) fn organ_chord(s: &mut Synth) {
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

pub(super) fn violin_bowed(s: &mut Synth) {
    let f = s.rlog(350.0, 700.0);
    let step = s.pick(&[2.0, 4.0, 5.0, -3.0]);
    bowed(s, [f, semi(f, step)], [(280.0, 2.0), (480.0, 3.0), (2800.0, 1.5)]);
}

pub(super) fn cello_bowed(s: &mut Synth) {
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

pub(super) fn marimba(s: &mut Synth) {
    let root = s.rlog(200.0, 450.0);
    let notes = s.ri(4, 6);
    let step = 0.85 / notes as f32;
    let times: Vec<f32> = (0..notes).map(|k| 0.01 + k as f32 * step).collect();
    let ratios = [(1.0, 1.0, 0.45), (3.9, 0.35, 0.07), (9.2, 0.12, 0.02)];
    bar_notes(s, root, &ratios, &times, &PENTATONIC, Exc::Soft(1500.0));
}

pub(super) fn xylophone(s: &mut Synth) {
    let root = s.rlog(600.0, 1100.0);
    let notes = s.ri(7, 10);
    let step = 0.9 / notes as f32;
    let times: Vec<f32> = (0..notes).map(|k| 0.01 + k as f32 * step).collect();
    let ratios = [(1.0, 1.0, 0.15), (3.0, 0.6, 0.05), (6.0, 0.25, 0.02)];
    bar_notes(s, root, &ratios, &times, &MAJOR, Exc::Soft(5000.0));
}

pub(super) fn flute(s: &mut Synth) {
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

pub(super) fn clarinet(s: &mut Synth) {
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
pub(super) fn trumpet(s: &mut Synth) {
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

pub(super) fn piano_note(s: &mut Synth) {
    let root = s.rlog(130.0, 520.0);
    let spacing = s.r(0.25, 0.33);
    for k in 0..3 {
        let deg = s.pick(&MAJOR);
        let amp = s.r(0.7, 1.0);
        piano_key(s, 0.01 + k as f32 * spacing, semi(root, deg), amp);
    }
}

pub(super) fn music_box(s: &mut Synth) {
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

//! The `alarm` family's recipes: sirens, beepers, buzzers and bells.

use crate::audio::bank::synth::{
    gate, harmonics, lerp, resonate, saw, sin_turns, smoothstep, Biquad, Exc, Phasor, Synth,
};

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

pub(super) fn siren_wail(s: &mut Synth) {
    let mid = s.r(900.0, 1100.0);
    let dev = s.r(300.0, 450.0);
    let period = s.r(2.5, 4.0);
    let phase = s.r(0.0, 1.0);
    tone(s, &[1.0, 0.5, 0.3, 0.15, 0.1], |t| mid + dev * sin_turns(t / period + phase), |_| 1.0);
}

pub(super) fn siren_yelp(s: &mut Synth) {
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

pub(super) fn siren_two_tone(s: &mut Synth) {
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

pub(super) fn car_alarm(s: &mut Synth) {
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

pub(super) fn alarm_beep(s: &mut Synth) {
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

pub(super) fn reversing_beeper(s: &mut Synth) {
    let f = s.r(1000.0, 1250.0);
    let on = s.r(0.45, 0.55);
    let offset = s.r(0.0, 0.35);
    beeps(s, f, &[1.0, 0.2, 0.35, 0.1], |t| ((t + 1.0 - offset) % 1.0) < on);
}

pub(super) fn smoke_alarm_chirp(s: &mut Synth) {
    let f = s.r(3000.0, 3400.0);
    let len = s.r(0.13, 0.17);
    let gap = s.r(0.08, 0.1);
    let start = s.r(0.02, 0.15);
    beeps(s, f, &[1.0, 0.15], |t| {
        let u = t - start;
        u >= 0.0 && u < 3.0 * (len + gap) && u % (len + gap) < len
    });
}

pub(super) fn buzzer(s: &mut Synth) {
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

pub(super) fn alarm_bell(s: &mut Synth) {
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

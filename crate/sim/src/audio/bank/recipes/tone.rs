//! The `tone` family's recipes: chirps, sweeps and telephone tones.

use core::f32::consts::TAU;

use crate::audio::bank::synth::{
    ad, bump, gate, harmonics, lerp, resonate, sin_turns, white, Biquad, Exc, Phasor, Synth,
};

pub(super) fn sweep_linear(s: &mut Synth) {
    let sr = s.sr;
    let (f1, f2) = (s.r(200.0, 500.0), s.r(3500.0, 6000.0));
    let mut ph = Phasor::default();
    s.add(0.05, 0.9, |t, _| gate(t, 0.9, 0.01, 0.01) * sin_turns(ph.tick(lerp(f1, f2, t / 0.9), sr)));
}

pub(super) fn sweep_exponential(s: &mut Synth) {
    let sr = s.sr;
    let (f1, f2) = (s.r(80.0, 200.0), s.r(4000.0, 7000.0));
    let mut ph = Phasor::default();
    s.add(0.05, 0.9, |t, _| gate(t, 0.9, 0.01, 0.01) * sin_turns(ph.tick(f1 * libm::powf(f2 / f1, t / 0.9), sr)));
}

pub(super) fn fm_chirp(s: &mut Synth) {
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

pub(super) fn phone_ring(s: &mut Synth) {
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

pub(super) fn dial_tone(s: &mut Synth) {
    let standard = s.pick(&[&[350.0, 440.0][..], &[350.0, 450.0][..], &[425.0][..], &[400.0, 450.0][..]]);
    let detune = s.r(0.998, 1.002);
    let freqs: Vec<f32> = standard.iter().map(|f| f * detune).collect();
    dual_tone(s, &freqs, |_| true);
    let sr = s.sr;
    let mut lp = Biquad::lowpass(3000.0, 0.7, sr);
    s.fill(|_, rng| 0.02 * lp.tick(white(rng)));
}

pub(super) fn busy_signal(s: &mut Synth) {
    let (freqs, period) = s.pick(&[(&[480.0, 620.0][..], 1.0), (&[425.0][..], 0.5), (&[400.0][..], 0.75)]);
    let offset = s.r(0.0, period);
    dual_tone(s, freqs, |t| ((t + offset) % period) < 0.5 * period);
}

pub(super) fn dtmf_digits(s: &mut Synth) {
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

pub(super) fn sonar_ping(s: &mut Synth) {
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

pub(super) fn laser_zap(s: &mut Synth) {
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

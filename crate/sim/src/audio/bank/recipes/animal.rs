//! The `animal` family's recipes: birds, mammals, frogs and insects.

use super::voice::{mix4, scaled, voice, Vf, NASAL, VOWELS};
use crate::audio::bank::synth::{
    ad, bump, gate, harmonics, lerp, resonate, saw, sin_turns, smoothstep, white, Biquad, Exc, Noise, Phasor, Synth,
    Wobble,
};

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

pub(super) fn bird_chirp(s: &mut Synth) {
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

pub(super) fn bird_trill(s: &mut Synth) {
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

pub(super) fn dog_bark(s: &mut Synth) {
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

pub(super) fn cat_meow(s: &mut Synth) {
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

pub(super) fn frog_croak(s: &mut Synth) {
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

pub(super) fn cricket(s: &mut Synth) {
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

pub(super) fn owl_hoot(s: &mut Synth) {
    let f = s.r(300.0, 420.0);
    let first = s.r(0.22, 0.32);
    let n2 = s.r(0.15, 0.2);
    let t2 = first + s.r(0.15, 0.25);
    hoots(s, &[(0.02, first, f), (t2, n2, f * 0.97), (t2 + n2 + 0.05, n2, f * 0.95)]);
}

pub(super) fn cuckoo(s: &mut Synth) {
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

pub(super) fn crow_caw(s: &mut Synth) {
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

pub(super) fn bee_buzz(s: &mut Synth) {
    let f0 = s.r(190.0, 250.0);
    wing_buzz(s, f0, 0.04, 0.3, (200.0, 3000.0));
}

pub(super) fn mosquito_whine(s: &mut Synth) {
    let f0 = s.r(450.0, 650.0);
    wing_buzz(s, f0, 0.03, 0.5, (400.0, 4000.0));
}

pub(super) fn cow_moo(s: &mut Synth) {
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

pub(super) fn duck_quack(s: &mut Synth) {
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

pub(super) fn sheep_bleat(s: &mut Synth) {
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

pub(super) fn wolf_howl(s: &mut Synth) {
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

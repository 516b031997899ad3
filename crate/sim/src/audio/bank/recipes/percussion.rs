//! The `percussion` family's recipes: drum kit, hand drums, shaker, cowbell and cymbal.

use crate::audio::bank::synth::{
    ad, harmonics, noise_burst, odd, sin_turns, strike, white, Biquad, Exc, Phasor, Synth,
};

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

pub(super) fn drum_beat(s: &mut Synth) {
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

pub(super) fn snare_roll(s: &mut Synth) {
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

pub(super) fn bongo(s: &mut Synth) {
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

pub(super) fn shaker(s: &mut Synth) {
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

pub(super) fn cowbell(s: &mut Synth) {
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

pub(super) fn cymbal_crash(s: &mut Synth) {
    let sr = s.sr;
    let t0 = s.r(0.0, 0.05);
    // Dense inharmonic plate modes under a bright noise wash.
    let modes: Vec<(f32, f32, f32)> = (0..40).map(|_| (s.rlog(300.0, 7000.0), s.r(0.05, 0.3), s.r(0.2, 0.9))).collect();
    strike(s, t0, &modes, Exc::Click, 1.0);
    let mut hp = Biquad::highpass(s.r(2000.0, 3500.0), 0.7, sr);
    let tau = s.r(0.3, 0.5);
    s.add(t0, 1.0, |t, rng| ad(t, 0.002, tau) * hp.tick(white(rng)));
}

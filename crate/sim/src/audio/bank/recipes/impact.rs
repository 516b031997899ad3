//! The `impact` family's recipes: impacts and knocks.

use crate::audio::bank::synth::{noise_burst, resonate, strike, Biquad, Exc, Pink, Synth};

pub(super) fn door_knock(s: &mut Synth) {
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

pub(super) fn hammer_nail(s: &mut Synth) {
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

pub(super) fn footsteps(s: &mut Synth) {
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

pub(super) fn bouncing_ball(s: &mut Synth) {
    let f = s.r(120.0, 180.0);
    let ring = s.r(700.0, 900.0);
    let first = s.r(0.02, 0.1);
    let interval = s.r(0.25, 0.4);
    let e = s.r(0.7, 0.85);
    bounces(s, first, interval, e, &[(f, 1.0, 0.025), (ring, 0.3, 0.04)], Exc::Soft(800.0));
}

pub(super) fn ping_pong(s: &mut Synth) {
    let f = s.r(3000.0, 3800.0);
    let first = s.r(0.02, 0.08);
    let interval = s.r(0.18, 0.28);
    let e = s.r(0.8, 0.9);
    bounces(s, first, interval, e, &[(f, 1.0, 0.004), (f * 0.4, 0.6, 0.006), (f * 1.7, 0.3, 0.003)], Exc::Click);
}

pub(super) fn glass_clink(s: &mut Synth) {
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

pub(super) fn door_slam(s: &mut Synth) {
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

pub(super) fn coins_jingle(s: &mut Synth) {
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

//! The `click` family's recipes: clicks and ticks.

use crate::audio::bank::synth::{resonate, strike, Exc, Synth};

pub(super) fn clock_tick(s: &mut Synth) {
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

pub(super) fn metronome(s: &mut Synth) {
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

pub(super) fn typing(s: &mut Synth) {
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

pub(super) fn geiger_counter(s: &mut Synth) {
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

pub(super) fn ratchet(s: &mut Synth) {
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

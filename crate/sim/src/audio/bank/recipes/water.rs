//! The `water` family's recipes: taps, brooks, drips, rain, pouring, boiling and waves.

use crate::audio::bank::synth::{
    noise_burst, sin_turns, smoothstep, white, Biquad, Brown, Mode, Phasor, Pink, Synth, Wobble,
};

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

pub(super) fn running_tap(s: &mut Synth) {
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

pub(super) fn babbling_brook(s: &mut Synth) {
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

pub(super) fn water_drips(s: &mut Synth) {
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

pub(super) fn rain(s: &mut Synth) {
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

pub(super) fn pouring_water(s: &mut Synth) {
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

pub(super) fn boiling_water(s: &mut Synth) {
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

pub(super) fn ocean_wave(s: &mut Synth) {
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

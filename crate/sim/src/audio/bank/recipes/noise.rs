//! The `noise` family's recipes: noise textures.

use crate::audio::bank::synth::{
    noise_burst, sin_turns, smoothstep, white, Biquad, Brown, Mode, Phasor, Pink, Synth, Wobble,
};

pub(super) fn pink_noise(s: &mut Synth) {
    let sr = s.sr;
    let mut pink = Pink::new(sr);
    let mut lp = Biquad::lowpass(s.r(5000.0, 7000.0), 0.7, sr);
    s.fill(|_, rng| lp.tick(pink.tick(rng)));
}

pub(super) fn brown_noise(s: &mut Synth) {
    let sr = s.sr;
    let mut brown = Brown::new(s.r(15.0, 60.0), sr);
    s.fill(|_, rng| brown.tick(rng));
}

pub(super) fn white_noise(s: &mut Synth) {
    let sr = s.sr;
    let mut lp = Biquad::lowpass(s.r(5500.0, 7000.0), 0.7, sr);
    s.fill(|_, rng| lp.tick(white(rng)));
}

pub(super) fn wind_gusts(s: &mut Synth) {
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

pub(super) fn fire_crackle(s: &mut Synth) {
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

pub(super) fn steam_hiss(s: &mut Synth) {
    let sr = s.sr;
    let mut hp = Biquad::highpass(s.r(2000.0, 3000.0), 0.7, sr);
    let mut bp = Biquad::bandpass(s.r(4000.0, 6000.0), 1.0, sr);
    let mut w = Wobble::new(8.0, &mut s.rng);
    s.fill(|t, rng| {
        let x = hp.tick(white(rng));
        smoothstep(t / 0.05) * (1.0 + 0.1 * w.tick(sr, rng)) * (x + bp.tick(x))
    });
}

pub(super) fn radio_static(s: &mut Synth) {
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

pub(super) fn applause(s: &mut Synth) {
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

//! The `engine` family's recipes: engines and motors.

use crate::audio::bank::synth::{
    harmonics, resonate, sin_turns, smoothstep, white, Biquad, Brown, Exc, Mode, Phasor, Pink, Synth, Wobble,
};

/// Combustion engine: each firing (rate from `rate(t)`) excites exhaust and body resonances; jitter
/// in timing and strength makes the idle rough, `knock` adds the diesel clatter, `drive` saturates.
fn engine(s: &mut Synth, rate: impl Fn(f32) -> f32, modes: &[(f32, f32, f32)], knock: f32, drive: f32) {
    let sr = s.sr;
    let mut bank: Vec<Mode> = modes.iter().map(|&(f, a, tau)| Mode::new(f, tau, a, sr)).collect();
    let mut ph = Phasor::default();
    let mut strength = 1.0;
    let mut since = 1.0f32;
    let mut knock_bp = Biquad::bandpass(2200.0, 1.0, sr);
    let mut rumble = Brown::new(40.0, sr);
    let mut jitter = 0.0;
    s.fill(|t, rng| {
        let (_, wrapped) = ph.tick_wrap(rate(t) * (1.0 + jitter), sr);
        let mut x = 0.0;
        if wrapped {
            strength = 0.7 + 0.6 * rng.next_f32();
            jitter = 0.08 * rng.uniform();
            x = strength;
            since = 0.0;
        }
        since += 1.0 / sr;
        let mut y = 0.0;
        for m in bank.iter_mut() {
            y += m.tick(x);
        }
        y += knock * strength * libm::expf(-since / 0.004) * knock_bp.tick(white(rng));
        y += 0.03 * rumble.tick(rng);
        libm::tanhf(drive * y) / drive
    });
}

pub(super) fn car_engine_idle(s: &mut Synth) {
    let rate = s.r(22.0, 32.0);
    let f1 = s.r(60.0, 80.0);
    let modes = [(f1, 1.0, 0.02), (f1 * 2.4, 0.6, 0.015), (380.0, 0.3, 0.008), (900.0, 0.1, 0.004)];
    engine(s, |_| rate, &modes, 0.1, 1.0);
}

pub(super) fn motorcycle_rev(s: &mut Synth) {
    let idle = s.r(30.0, 45.0);
    let peak = s.r(95.0, 130.0);
    let up = s.r(0.1, 0.3);
    let top = up + s.r(0.25, 0.4);
    let modes = [(120.0, 1.0, 0.012), (300.0, 0.6, 0.008), (700.0, 0.4, 0.004), (1400.0, 0.2, 0.002)];
    engine(
        s,
        |t| {
            let rise = smoothstep((t - up) / 0.2);
            let fall = smoothstep((t - top) / 0.35);
            idle + (peak - idle) * rise * (1.0 - 0.6 * fall)
        },
        &modes,
        0.15,
        2.5,
    );
}

pub(super) fn diesel_truck(s: &mut Synth) {
    let rate = s.r(18.0, 28.0);
    let modes = [(50.0, 1.0, 0.03), (110.0, 0.6, 0.02), (250.0, 0.3, 0.01)];
    engine(s, |_| rate, &modes, 0.6, 1.5);
}

pub(super) fn electric_motor(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let top = s.r(250.0, 500.0);
    let spin = s.r(0.15, 0.35);
    let slot = s.pick(&[9.0, 12.0, 16.0]);
    let (mut ph, mut ps) = (Phasor::default(), Phasor::default());
    let mut brush = Biquad::highpass(3000.0, 0.7, sr);
    s.fill(|t, rng| {
        let f = top * (0.6 + 0.4 * (1.0 - libm::expf(-t / spin)));
        let p = ph.tick(f, sr);
        let whine = harmonics(p, f, &[1.0, 0.5, 0.3, 0.0, 0.2], limit);
        let fs = f * slot;
        let slot_tone = if fs < limit { 0.15 * sin_turns(ps.tick(fs, sr)) } else { 0.0 };
        whine + slot_tone + 0.1 * (0.6 + 0.4 * sin_turns(p)) * brush.tick(white(rng))
    });
}

pub(super) fn power_drill(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f0 = s.r(450.0, 700.0);
    let bite = s.r(0.3, 0.45);
    let release = bite + s.r(0.3, 0.4);
    let amps = [1.0, 0.7, 0.5, 0.4, 0.3, 0.2, 0.15, 0.1];
    let mut ph = Phasor::default();
    let mut gear = Biquad::bandpass(2000.0, 1.5, sr);
    s.fill(|t, rng| {
        let load = smoothstep((t - bite) / 0.05) * (1.0 - smoothstep((t - release) / 0.05));
        let f = f0 * (1.0 - 0.15 * load) * smoothstep(t / 0.08).max(0.3);
        let p = ph.tick(f, sr);
        let x = libm::tanhf(1.5 * harmonics(p, f, &amps, limit));
        x + (0.15 + 0.3 * load) * (0.5 + 0.5 * sin_turns(p)) * gear.tick(white(rng))
    });
}

pub(super) fn circular_saw(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f0 = s.r(1800.0, 2600.0);
    let cut = s.r(0.25, 0.4);
    let mut ph = Phasor::default();
    let mut bp = Biquad::bandpass(s.r(1500.0, 3000.0), 0.8, sr);
    let mut flutter = Wobble::new(30.0, &mut s.rng);
    s.fill(|t, rng| {
        let cutting = smoothstep((t - cut) / 0.05);
        let f = f0 * (1.0 - 0.15 * cutting);
        let whine = harmonics(ph.tick(f, sr), f, &[1.0, 0.4, 0.2], limit);
        let grind = cutting * (0.6 + 0.4 * flutter.tick(sr, rng)) * bp.tick(white(rng));
        0.5 * whine + 1.5 * grind
    });
}

pub(super) fn desk_fan(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let blade = s.r(15.0, 25.0) * s.pick(&[3.0, 4.0, 5.0]);
    let hum = s.pick(&[100.0, 120.0]);
    let mut pink = Pink::new(sr);
    let mut lp = Biquad::lowpass(s.r(1200.0, 2000.0), 0.7, sr);
    let (mut pb, mut ph) = (Phasor::default(), Phasor::default());
    s.fill(|_, rng| {
        let p = pb.tick(blade, sr);
        let am = 1.0 + 0.3 * sin_turns(p);
        am * lp.tick(pink.tick(rng))
            + 0.05 * harmonics(p, blade, &[1.0, 0.3], limit)
            + 0.03 * sin_turns(ph.tick(hum, sr))
    });
}

pub(super) fn vacuum_cleaner(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f = s.r(700.0, 1100.0);
    let whistle = s.r(3000.0, 5000.0);
    let mut pink = Pink::new(sr);
    let mut hp = Biquad::highpass(300.0, 0.7, sr);
    let mut peak = Biquad::bandpass(s.r(1800.0, 3000.0), 1.0, sr);
    let (mut ph, mut pw) = (Phasor::default(), Phasor::default());
    s.fill(|t, rng| {
        let x = hp.tick(pink.tick(rng));
        let y = 0.5 * x + 2.0 * peak.tick(x);
        let env = smoothstep(t / 0.1);
        env * (y + 0.1 * harmonics(ph.tick(f, sr), f, &[1.0, 0.5, 0.3], limit) + 0.03 * sin_turns(pw.tick(whistle, sr)))
    });
}

pub(super) fn mains_hum(s: &mut Synth) {
    let sr = s.sr;
    let limit = s.limit();
    let f = s.pick(&[50.0, 60.0]) * s.r(0.998, 1.002);
    let buzz = s.r(0.05, 0.4);
    let mut amps = vec![0.5, 1.0, 0.4, 0.3, 0.2, 0.15];
    amps.extend((7..40).map(|k| buzz / k as f32));
    let mut ph = Phasor::default();
    s.fill(|_, _| harmonics(ph.tick(f, sr), f, &amps, limit));
}

pub(super) fn helicopter(s: &mut Synth) {
    let sr = s.sr;
    let rate = s.r(12.0, 20.0);
    let turbine = s.r(1000.0, 2500.0);
    let mut lp = Biquad::lowpass(s.r(400.0, 800.0), 0.8, sr);
    let mut thump = Mode::new(s.r(60.0, 90.0), 0.03, 1.0, sr);
    let (mut pr, mut pt) = (Phasor::default(), Phasor::default());
    s.fill(|_, rng| {
        let (p, wrapped) = pr.tick_wrap(rate, sr);
        let chop = libm::expf(-p / 0.12);
        let x = thump.tick(if wrapped { 1.0 } else { 0.0 });
        chop * lp.tick(white(rng)) * 1.5 + 0.8 * x + 0.04 * sin_turns(pt.tick(turbine, sr))
    });
}

pub(super) fn jackhammer(s: &mut Synth) {
    let sr = s.sr;
    let rate = s.r(14.0, 22.0);
    let f = s.r(1200.0, 2000.0);
    let modes = [(f, 1.0, 0.015), (f * 2.3, 0.6, 0.01), (90.0, 1.0, 0.02)];
    let hits: Vec<(f32, f32)> = (0..((0.97 * rate) as u32)).map(|k| (0.01 + k as f32 / rate, 1.0)).collect();
    resonate(s, &modes, &hits, Exc::Click);
    let mut hiss = Biquad::bandpass(4000.0, 1.0, sr);
    let mut ph = Phasor::default();
    s.fill(|_, rng| {
        let on = if ph.tick(rate, sr) < 0.5 { 0.15 } else { 0.03 };
        on * hiss.tick(white(rng))
    });
}

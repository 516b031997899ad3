//! The `voice` family's recipes: voices by formant synthesis. Its `voice` and `Vf` also serve the
//! animals.

use crate::audio::bank::synth::{bump, lerp, saw, semi, sin_turns, smoothstep, white, Biquad, Phasor, Synth, Wobble};

/// Male formants F1–F4 of a, e, i, o, u, æ, ʌ, ɪ (Peterson & Barney averages).
pub(super) const VOWELS: [[f32; 4]; 8] = [
    [730.0, 1090.0, 2440.0, 3400.0],
    [530.0, 1840.0, 2480.0, 3500.0],
    [270.0, 2290.0, 3010.0, 3700.0],
    [570.0, 840.0, 2410.0, 3300.0],
    [300.0, 870.0, 2240.0, 3300.0],
    [660.0, 1720.0, 2410.0, 3400.0],
    [640.0, 1190.0, 2390.0, 3400.0],
    [390.0, 1990.0, 2550.0, 3600.0],
];
pub(super) const NASAL: [f32; 4] = [250.0, 1000.0, 2200.0, 3300.0];

pub(super) fn scaled(f: [f32; 4], k: f32) -> [f32; 4] {
    f.map(|x| x * k)
}

pub(super) fn mix4(a: [f32; 4], b: [f32; 4], u: f32) -> [f32; 4] {
    [lerp(a[0], b[0], u), lerp(a[1], b[1], u), lerp(a[2], b[2], u), lerp(a[3], b[3], u)]
}

/// One control frame of the formant voice.
#[derive(Clone, Copy)]
pub(super) struct Vf {
    pub(super) f0: f32,
    /// Glottal (voiced) source level.
    pub(super) voiced: f32,
    /// Aspiration noise through the vocal tract.
    pub(super) breath: f32,
    /// Sibilant noise that bypasses the tract.
    pub(super) hiss: f32,
    pub(super) formants: [f32; 4],
}

/// Source–filter voice (Klatt-style parallel formants): a band-limited sawtooth glottal source and
/// aspiration noise through four formant resonators, plus sibilant noise. Returns `dur` seconds.
pub(super) fn voice(
    s: &mut Synth,
    dur: f32,
    bw_scale: f32,
    gains: [f32; 4],
    mut ctl: impl FnMut(f32) -> Vf,
) -> Vec<f32> {
    const BW: [f32; 4] = [80.0, 100.0, 140.0, 180.0];
    let sr = s.sr;
    let mut out = vec![0.0f32; (dur * sr) as usize];
    let mut bank = [Biquad::default(); 4];
    let mut sib = Biquad::highpass(4500.0, 0.7, sr);
    let mut ph = Phasor::default();
    let mut jitter = Wobble::new(30.0, &mut s.rng);
    for (k, y) in out.iter_mut().enumerate() {
        let v = ctl(k as f32 / sr);
        if k.is_multiple_of(32) {
            for ((b, f), bw) in bank.iter_mut().zip(v.formants).zip(BW) {
                b.set_bandpass(f, f / (bw * bw_scale), sr);
            }
        }
        let f0 = v.f0 * (1.0 + 0.01 * jitter.tick(sr, &mut s.noise));
        let src = v.voiced * saw(ph.tick(f0, sr), f0, sr) + v.breath * white(&mut s.noise);
        let mut acc = 0.0;
        for (b, g) in bank.iter_mut().zip(gains) {
            acc += g * b.tick(src);
        }
        *y = acc + v.hiss * sib.tick(white(&mut s.noise));
    }
    out
}

#[derive(Clone, Copy, PartialEq)]
enum Onset {
    Open,
    Stop,
    Fricative,
    Nasal,
}

#[derive(Clone, Copy)]
struct Syllable {
    start: f32,
    dur: f32,
    vowel: [f32; 4],
    pitch: f32,
    onset: Onset,
}

/// A random syllable sequence over the clip, with pauses, accents and falling declination.
fn babble_plan(s: &mut Synth, rate: f32, f0: f32, fscale: f32) -> Vec<Syllable> {
    let mut plan = Vec::new();
    let mut t = s.r(0.0, 0.05);
    while t < 1.0 {
        let dur = s.r(0.7, 1.3) / rate;
        let vowel = scaled(s.pick(&VOWELS), fscale);
        let accent = if s.chance(0.3) { s.r(1.08, 1.2) } else { s.r(0.95, 1.03) };
        let onset = s.pick(&[Onset::Open, Onset::Stop, Onset::Stop, Onset::Fricative, Onset::Nasal]);
        plan.push(Syllable { start: t, dur, vowel, pitch: f0 * accent * (1.08 - 0.16 * t), onset });
        t += dur;
        if s.chance(0.12) {
            t += s.r(0.08, 0.15);
        }
    }
    plan
}

/// Controls for [`voice`] that speak `plan`; `whisper` turns voicing into aspiration.
fn babble_ctl(plan: Vec<Syllable>, fscale: f32, whisper: bool) -> impl FnMut(f32) -> Vf {
    let mut idx = 0;
    let silent = Vf { f0: 100.0, voiced: 0.0, breath: 0.0, hiss: 0.0, formants: plan[0].vowel };
    move |t| {
        while idx + 1 < plan.len() && t >= plan[idx + 1].start {
            idx += 1;
        }
        let syl = plan[idx];
        let u = (t - syl.start) / syl.dur;
        if !(0.0..1.0).contains(&u) {
            return Vf { formants: syl.vowel, ..silent };
        }
        let prev = if idx > 0 { plan[idx - 1].vowel } else { syl.vowel };
        let mut formants = mix4(prev, syl.vowel, smoothstep(u / 0.35));
        let (mut voiced, mut breath, mut hiss) = (1.0, 0.02, 0.0);
        let u0 = match syl.onset {
            Onset::Open => 0.0,
            Onset::Stop => {
                if u < 0.1 {
                    voiced = 0.0;
                } else if u < 0.16 {
                    voiced = 0.0;
                    breath = 0.8;
                    hiss = 0.2;
                }
                0.16
            }
            Onset::Fricative => {
                if u < 0.25 {
                    voiced = 0.0;
                    hiss = 0.5 * bump(u, 0.25);
                }
                0.25
            }
            Onset::Nasal => {
                if u < 0.2 {
                    voiced = 0.5;
                    formants = scaled(NASAL, fscale);
                }
                0.2
            }
        };
        let env = if u < u0 { 1.0 } else { smoothstep((u - u0) / 0.15) * (1.0 - smoothstep((u - 0.8) / 0.2)) };
        if whisper {
            breath = (breath + 0.7 * voiced) * env;
            voiced = 0.0;
        } else {
            voiced *= env;
        }
        Vf { f0: syl.pitch * (1.0 + 0.05 * (0.5 - u)), voiced, breath, hiss, formants }
    }
}

fn speech(s: &mut Synth, f0: f32, fscale: f32, rate: f32, whisper: bool, gain: f32) {
    let plan = babble_plan(s, rate, f0, fscale);
    let buf = voice(s, 1.0, fscale, [1.0, 0.6, 0.35, 0.2], babble_ctl(plan, fscale, whisper));
    s.mix(0.0, &buf, gain);
}

pub(super) fn male_voice_babble(s: &mut Synth) {
    let f0 = s.r(100.0, 130.0);
    let rate = s.r(4.0, 5.0);
    speech(s, f0, 1.0, rate, false, 1.0);
}

pub(super) fn female_voice_babble(s: &mut Synth) {
    let f0 = s.r(190.0, 240.0);
    let rate = s.r(4.0, 5.0);
    speech(s, f0, 1.17, rate, false, 1.0);
}

pub(super) fn child_voice_babble(s: &mut Synth) {
    let f0 = s.r(270.0, 330.0);
    let rate = s.r(4.5, 5.5);
    speech(s, f0, 1.3, rate, false, 1.0);
}

pub(super) fn whisper(s: &mut Synth) {
    let fscale = s.r(1.0, 1.2);
    let rate = s.r(4.0, 5.0);
    speech(s, 150.0, fscale, rate, true, 1.0);
}

pub(super) fn crowd_babble(s: &mut Synth) {
    let voices = s.ri(5, 7);
    for _ in 0..voices {
        let (f0, fscale) = if s.chance(0.5) { (s.r(95.0, 140.0), 1.0) } else { (s.r(180.0, 250.0), 1.17) };
        let rate = s.r(3.5, 5.5);
        let gain = s.r(0.4, 1.0);
        speech(s, f0, fscale, rate, false, gain);
    }
}

pub(super) fn singing_vowel(s: &mut Synth) {
    let f1 = s.rlog(180.0, 420.0);
    let melody = s.pick(&[[0.0, 2.0, 4.0], [0.0, 4.0, 7.0], [7.0, 5.0, 4.0], [0.0, 5.0, 2.0]]);
    let fscale = if f1 > 260.0 { 1.17 } else { 1.0 };
    let vowel = scaled(s.pick(&[VOWELS[0], VOWELS[3], VOWELS[1]]), fscale);
    let vib_rate = s.r(5.0, 6.0);
    let note = 1.0 / 3.0;
    let mut lfo = Phasor::default();
    let sr = s.sr;
    let mut formants = vowel;
    formants[3] = 2900.0;
    let buf = voice(s, 1.0, 1.0, [1.0, 0.7, 0.4, 0.5], |t| {
        let idx = ((t / note) as usize).min(2);
        let since = t - idx as f32 * note;
        let glide = smoothstep(since / 0.05);
        let prev = if idx > 0 { melody[idx - 1] } else { melody[0] };
        let f = semi(f1, lerp(prev, melody[idx], glide));
        let vib = 0.015 * smoothstep(t / 0.3) * sin_turns(lfo.tick(vib_rate, sr));
        Vf { f0: f * (1.0 + vib), voiced: smoothstep(t / 0.06), breath: 0.02, hiss: 0.0, formants }
    });
    s.mix(0.0, &buf, 1.0);
}

pub(super) fn laughter(s: &mut Synth) {
    let count = s.ri(5, 7);
    let gap = s.r(0.12, 0.16);
    let f_start = s.r(260.0, 340.0);
    let fscale = s.r(1.0, 1.2);
    let vowel = scaled(VOWELS[0], fscale);
    let total = count as f32 * gap;
    let buf = voice(s, total.min(1.0), fscale, [1.0, 0.6, 0.35, 0.2], |t| {
        let k = (t / gap) as u32;
        let u = (t - k as f32 * gap) / gap;
        let series = k as f32 / count as f32;
        let amp = 1.0 - 0.6 * series;
        let f0 = f_start * (1.0 - 0.25 * series) * (1.0 - 0.08 * u);
        let (voiced, breath) = if u < 0.25 { (0.0, 0.6 * amp) } else { (amp * bump(u - 0.25, 0.75), 0.2 * amp) };
        Vf { f0, voiced, breath, hiss: 0.0, formants: vowel }
    });
    s.mix(0.02, &buf, 1.0);
}

pub(super) fn humming(s: &mut Synth) {
    let f1 = s.rlog(110.0, 250.0);
    let melody = s.pick(&[[0.0, 4.0, 2.0], [0.0, -3.0, 2.0], [4.0, 2.0, 0.0], [0.0, 7.0, 5.0]]);
    let note = 1.0 / 3.0;
    let buf = voice(s, 1.0, 1.0, [1.0, 0.1, 0.05, 0.02], |t| {
        let idx = ((t / note) as usize).min(2);
        let since = t - idx as f32 * note;
        let prev = if idx > 0 { melody[idx - 1] } else { melody[0] };
        let f = semi(f1, lerp(prev, melody[idx], smoothstep(since / 0.06)));
        Vf { f0: f, voiced: smoothstep(t / 0.08), breath: 0.01, hiss: 0.0, formants: NASAL }
    });
    s.mix(0.0, &buf, 1.0);
}

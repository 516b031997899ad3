//! Tests on the fetched pack and HRTF. They need `sasavan sounds fetch` to have run (`cargo xtask
//! test` does it first); without the cache they print why and pass.

use sasavan_sim::acoustics::{Ear, Hrtf, MeasuredHrtfData, Vec3};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::library::SoundSelection;
use sasavan_sound_pack::{cache_dir, library, load_hrtf, load_pack, manifest::Manifest};
use std::io::Write;
use std::sync::Arc;

/// Says a test was skipped, past the test harness's output capture (which hides `eprintln!` of
/// passing tests), so a run without the cache shows it.
fn skipped(test: &str, cache: &std::path::Path, what: &str) {
    let _ =
        writeln!(std::io::stderr(), "SKIPPED {test}: no {what} in {} (run `sasavan sounds fetch`)", cache.display());
}

fn hrtf_or_skip(test: &str) -> Option<Arc<MeasuredHrtfData>> {
    let cache = cache_dir(None);
    match load_hrtf(&cache) {
        Ok(Some(h)) => Some(h),
        Ok(None) => {
            skipped(test, &cache, "measured HRTF");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

/// ITD (left − right delay, s) and a broadband ILD (right − left, dB, mean over 0.5–8 kHz) of a
/// head model for a source in `direction` (head frame).
fn itd_ild(itd: impl Fn(Ear) -> f32, magnitude: impl Fn(Ear, f32) -> f32) -> (f32, f32) {
    let freqs: Vec<f32> = (0..32).map(|i| 500.0 * 16f32.powf(i as f32 / 31.0)).collect();
    let level = |ear| freqs.iter().map(|&f| 20.0 * magnitude(ear, f).max(1e-6).log10()).sum::<f32>() / 32.0;
    (itd(Ear::Left) - itd(Ear::Right), level(Ear::Right) - level(Ear::Left))
}

fn spherical(direction: Vec3) -> (f32, f32) {
    let h = Hrtf::default();
    let corner = h.shadow_corner_rad_s();
    itd_ild(
        |ear| h.ear_response(direction, ear).delay_s,
        |ear, f| {
            // |P + αQ| of the head-shadow shelf at x = ω/(2ω₀).
            let x = 2.0 * std::f32::consts::PI * f / (2.0 * corner);
            let alpha = h.ear_response(direction, ear).shadow_alpha;
            let d = 1.0 / (1.0 + x * x);
            let (re, im) = (d + alpha * x * x * d, -x * d + alpha * x * d);
            (re * re + im * im).sqrt()
        },
    )
}

fn measured(h: &MeasuredHrtfData, direction: Vec3) -> (f32, f32) {
    itd_ild(|ear| h.delay_s(direction, ear), |ear, f| h.ear_response(direction, ear).magnitude_at(f))
}

#[test]
fn measured_hrtf_agrees_with_the_spherical_head_on_itd_and_ild() {
    let Some(h) = hrtf_or_skip("measured_hrtf_agrees_with_the_spherical_head_on_itd_and_ild") else { return };
    assert_eq!(h.direction_count(), 828);
    let directions = [
        ("+90° (right)", Vec3::X),
        ("-90° (left)", Vec3::NEG_X),
        ("+45°", Vec3::new(1.0, 0.0, -1.0).normalize()),
        ("-45°", Vec3::new(-1.0, 0.0, -1.0).normalize()),
        ("+135°", Vec3::new(1.0, 0.0, 1.0).normalize()),
    ];
    for (name, d) in directions {
        let (s_itd, s_ild) = spherical(d);
        let (m_itd, m_ild) = measured(&h, d);
        eprintln!(
            "{name:>12}: ITD spherical {:.3} ms, measured {:.3} ms; ILD spherical {s_ild:.1} dB, measured {m_ild:.1} dB",
            s_itd * 1e3,
            m_itd * 1e3
        );
        assert_eq!(s_itd.signum(), m_itd.signum(), "{name}: ITD signs differ");
        assert_eq!(s_ild.signum(), m_ild.signum(), "{name}: ILD signs differ");
    }
    for d in [Vec3::X, Vec3::NEG_X] {
        let (s_itd, _) = spherical(d);
        let (m_itd, _) = measured(&h, d);
        let ratio = m_itd / s_itd;
        assert!((0.7..=1.3).contains(&ratio), "ITD at ±90°: measured/spherical = {ratio:.2}");
    }
    // Straight ahead: no ITD, a small ILD.
    let (itd, ild) = measured(&h, Vec3::NEG_Z);
    assert!(itd.abs() < 2.5e-5 && ild.abs() < 3.0, "front: ITD {itd} s, ILD {ild} dB");
}

#[test]
fn fetched_pack_is_in_the_library_with_manifest_splits_and_one_second_clips() {
    let cache = cache_dir(None);
    let Some(pack) = load_pack(&cache, 16_000).unwrap() else {
        skipped("fetched_pack_is_in_the_library_with_manifest_splits_and_one_second_clips", &cache, "sound pack");
        return;
    };
    let manifest = Manifest::builtin().unwrap();
    assert!(pack.len() >= 150, "{} categories", pack.len());
    for sound in &pack {
        let entry = manifest.sounds.iter().find(|s| s.category == sound.name).expect("category in the manifest");
        let split = match entry.split.as_str() {
            "train" => SoundSplit::Train,
            "val" => SoundSplit::Val,
            _ => SoundSplit::Test,
        };
        assert_eq!(sound.split, split, "{}", sound.name);
        for clip in &sound.variants {
            assert_eq!(clip.len(), 16_000, "{}", sound.name);
            let rms = (clip.iter().map(|x| x * x).sum::<f32>() / 16_000.0).sqrt();
            assert!(rms > 10f32.powf(-50.0 / 20.0) && clip.iter().all(|x| x.is_finite()), "{}: rms {rms}", sound.name);
        }
    }
    // Held-out clusters never share a split with training ones.
    for s in &manifest.sounds {
        for t in &manifest.sounds {
            if s.cluster == t.cluster {
                assert_eq!(s.split, t.split, "{} / {}", s.category, t.category);
            }
        }
    }
    let both = library(SoundSelection::Both, &cache, 16_000).unwrap();
    let embedded = sasavan_sim::audio::library::SoundLibrary::embedded();
    assert_eq!(both.entries().len(), embedded.entries().len() + pack.len());
    let cow = both.find("real/cow").expect("real/cow");
    assert_eq!(both.entry(cow).map(|e| e.split), Some(SoundSplit::Train));
    assert_eq!(both.clip(cow, 0, 44_100).map(|c| c.len()), Some(44_100));
    let real = library(SoundSelection::Real, &cache, 44_100).unwrap();
    assert_eq!(real.entries().len(), pack.len());
    assert!(real.entries().iter().all(|e| e.name.starts_with("real/")));
}

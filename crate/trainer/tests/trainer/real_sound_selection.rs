//! `data.sounds = "both"` trains on the embedded bank and the real pack together: committed
//! episodes get their sounds re-drawn from the selected library's split, and the classifier gets
//! one class per training category of that library. Needs the fetched pack (`sasavan sounds
//! fetch`; `cargo xtask test` fetches it first) and skips with a message without it.

use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::library::SoundSelection;
use sasavan_trainer::config::DataConfig;
use sasavan_trainer::data::{load_split, load_split_from_bank, sound_library, EvalBank};

#[test]
fn both_libraries_redraw_episode_sounds_by_split_and_widen_the_classifier() {
    let cache = sasavan_sound_pack::cache_dir(None);
    if sasavan_sound_pack::library(SoundSelection::Real, &cache, 16_000).is_err() {
        eprintln!("SKIPPED: the real sound pack is not in {} (run `sasavan sounds fetch`)", cache.display());
        return;
    }
    let config = DataConfig { sounds: SoundSelection::Both, ..DataConfig::default() };
    let train = load_split(&config, "train", 0).expect("train split with both libraries");
    let classes = train.library.train_class_count();
    assert!(classes > sound_library().train_class_count(), "both libraries have more classes: {classes}");
    let mut real = 0;
    for e in &train.episodes {
        let name = e.info.sound.as_deref().expect("every training episode has a sound");
        let id = train.library.find(name).unwrap_or_else(|| panic!("{name} is in the library"));
        assert!(train.library.train_class_id(id).is_some(), "{name} is a training sound");
        real += usize::from(name.starts_with("real/"));
    }
    assert!(real > train.episodes.len() / 4, "real sounds are drawn too: {real} of {}", train.episodes.len());

    let unheard = load_split(&config, "val_unheard", 0).expect("val_unheard with both libraries");
    let val_ids = unheard.library.in_split(SoundSplit::Val);
    for e in &unheard.episodes {
        let id = unheard.library.find(e.info.sound.as_deref().unwrap_or_default()).expect("a library sound");
        assert!(val_ids.contains(&id) && unheard.library.train_class_id(id).is_none(), "held out: {:?}", e.info.sound);
    }
}

#[test]
fn an_eval_bank_restricts_the_sounds_of_a_both_banks_model_to_that_bank() {
    let cache = sasavan_sound_pack::cache_dir(None);
    if sasavan_sound_pack::library(SoundSelection::Real, &cache, 16_000).is_err() {
        eprintln!("SKIPPED: the real sound pack is not in {} (run `sasavan sounds fetch`)", cache.display());
        return;
    }
    let both = DataConfig { sounds: SoundSelection::Both, ..DataConfig::default() };
    let committed = load_split(&DataConfig::default(), "test_unheard", 0).expect("committed test_unheard");
    // Embedded bank: the committed episodes exactly as they are, also for a model trained on both.
    let embedded = load_split_from_bank(&both, "test_unheard", 0, Some(EvalBank::Embedded)).expect("embedded bank");
    assert_eq!(embedded.episodes, committed.episodes);
    // Recorded pack: every sound re-drawn from the pack's held-out test categories, for a model
    // trained on both banks and for one trained on the embedded bank only.
    for config in [both, DataConfig::default()] {
        let real = load_split_from_bank(&config, "test_unheard", 0, Some(EvalBank::Real)).expect("real bank");
        let test_ids = real.library.in_split(SoundSplit::Test);
        assert_eq!(real.episodes.len(), committed.episodes.len());
        for e in &real.episodes {
            let name = e.info.sound.as_deref().unwrap_or_default();
            let id = real.library.find(name).unwrap_or_else(|| panic!("{name} is in the library"));
            assert!(name.starts_with("real/") && test_ids.contains(&id), "a held-out real sound: {name}");
        }
    }
}

/// `data.held_out_families` removes whole families from training: no training, validation or
/// unheard-test episode carries one of their sounds, the classifier loses their classes, and
/// `test_unheard_family` gives the unheard tasks sounds of those families only. Asking for the
/// family set without held-out families is an error naming the field.
#[test]
fn held_out_families_are_never_trained_on_and_form_their_own_test_set() {
    let families = vec!["voice".to_string(), "water".to_string()];
    let config = DataConfig { held_out_families: families.clone(), ..DataConfig::default() };
    let family_of = |d: &sasavan_trainer::data::Dataset, name: &str| {
        let id = d.library.find(name).unwrap_or_else(|| panic!("{name} is in the library"));
        d.library.entry(id).map(|e| e.family.clone()).unwrap_or_default()
    };
    let full = sound_library().train_class_count();
    for split in ["train", "val_unheard", "test_heard", "test_unheard"] {
        let d = load_split(&config, split, 0).unwrap_or_else(|e| panic!("{split}: {e}"));
        assert!(d.library.train_class_count() < full, "{split}: held-out classes leave the classifier");
        for e in &d.episodes {
            let name = e.info.sound.as_deref().expect("every episode has a sound");
            assert!(!families.contains(&family_of(&d, name)), "{split}: {name} is of a held-out family");
        }
    }
    let family_set = load_split(&config, "test_unheard_family", 0).expect("the held-out-family test set");
    let committed = load_split(&DataConfig::default(), "test_unheard", 0).expect("committed test_unheard");
    assert_eq!(family_set.episodes.len(), committed.episodes.len());
    let mut seen = std::collections::BTreeSet::new();
    for (e, c) in family_set.episodes.iter().zip(&committed.episodes) {
        assert_eq!((e.start_position, e.goals[0].position), (c.start_position, c.goals[0].position), "same tasks");
        let name = e.info.sound.as_deref().expect("every episode has a sound");
        seen.insert(family_of(&family_set, name));
    }
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), families, "both families are drawn");
    let error = |config: &DataConfig, split: &str| match load_split(config, split, 0) {
        Ok(_) => panic!("{split} loaded"),
        Err(e) => e.to_string(),
    };
    let e = error(&DataConfig::default(), "test_unheard_family");
    assert!(e.contains("data.held_out_families"), "{e}");
    let e = error(&DataConfig { held_out_families: vec!["voices".into()], ..DataConfig::default() }, "train");
    assert!(e.contains("data.held_out_families") && e.contains("voices"), "{e}");
}

//! Every target has a committed seed corpus, and every seed (and a short burst of mutations)
//! runs without a finding. The long runs are `cargo xtask fuzz`; `cargo xtask test` runs each
//! target for a few seconds.

use sasavan_fuzz::{install_quiet_panic_hook, load_corpus, run_one, run_target, Budget, TARGETS};
use std::path::Path;

fn corpus() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/corpus"))
}

#[test]
fn every_target_has_small_seeds_that_run_without_a_finding() {
    install_quiet_panic_hook();
    for target in TARGETS {
        let seeds = load_corpus(corpus(), target.name).unwrap_or_else(|e| panic!("{}: {e}", target.name));
        assert!(!seeds.is_empty(), "{}: no seeds in corpus/{}", target.name, target.name);
        for (name, bytes) in &seeds {
            assert!(bytes.len() <= 8 * 1024, "{}/{name}: {} bytes; keep seeds to a few KB", target.name, bytes.len());
            if let Err(message) = run_one(target.run, bytes) {
                panic!("{}/{name}: {message}", target.name);
            }
        }
    }
}

#[test]
fn a_short_burst_of_mutations_finds_nothing() {
    install_quiet_panic_hook();
    let findings = std::env::temp_dir().join(format!("sasavan-fuzz-burst-{}", std::process::id()));
    for target in TARGETS {
        let seeds = load_corpus(corpus(), target.name).unwrap();
        let report =
            run_target(target, &seeds, Budget { seconds: Some(5.0), execs: Some(300) }, 1, &findings, &mut |_| {});
        assert!(report.findings.is_empty(), "{}: {:?}", target.name, report.findings);
    }
    let _ = std::fs::remove_dir_all(findings);
}

#[test]
fn the_binary_lists_every_target() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sasavan-fuzz")).arg("--list").output().unwrap();
    let listed = String::from_utf8(out.stdout).unwrap();
    let names: Vec<&str> = TARGETS.iter().map(|t| t.name).collect();
    assert_eq!(listed.lines().collect::<Vec<_>>(), names);
}

/// The seeds made in code (`--write-seeds`) are what is committed, and the loaders accept
/// them: mutations then start from files that get past the first checks.
#[test]
fn the_generated_seeds_are_committed_and_load() {
    for (target, name, bytes) in sasavan_fuzz::generated::seeds() {
        let committed = std::fs::read(corpus().join(target).join(name)).unwrap();
        assert!(committed == bytes, "corpus/{target}/{name} differs from --write-seeds' (re-run it)");
    }
    let mut runner = sasavan_policy::PolicyRunner::from_bytes(&sasavan_fuzz::generated::tiny_policy(), "tiny.onnx")
        .unwrap_or_else(|e| panic!("{e}"));
    let out = runner.step(&[0.5], &[0.1, 0.2, 0.3, 0.4], &runner.initial_state(1)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.logits_of(0), [0.1, 0.2, 0.3, 0.4]);
    #[cfg(feature = "trainer")]
    {
        use sasavan_trainer::checkpoint::Checkpoint;
        Checkpoint::from_bytes(&sasavan_fuzz::generated::tiny_checkpoint(), "tiny.ckpt")
            .unwrap_or_else(|e| panic!("{e}"));
        for (name, text) in load_corpus(corpus(), "train_config").unwrap() {
            let text = String::from_utf8(text).unwrap();
            sasavan_trainer::config::TrainConfig::from_toml_str(&text, &name).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}

/// A loader as the seed check calls it: (file name, bytes) → accepted or the error.
type Check<'a> = &'a dyn Fn(&str, &[u8]) -> Result<(), String>;

/// Every committed seed of the other targets is a valid file its loader accepts.
#[test]
fn the_committed_seeds_are_valid_files() {
    let each = |target: &str, check: Check| {
        for (name, bytes) in load_corpus(corpus(), target).unwrap() {
            check(&name, &bytes).unwrap_or_else(|e| panic!("{target}/{name}: {e}"));
        }
    };
    let text = |b: &[u8]| String::from_utf8(b.to_vec()).map_err(|e| e.to_string());
    each("scene_json", &|n, b| sasavan_sim::Scene::from_json(b, n).map(drop).map_err(|e| e.to_string()));
    for t in ["episodes_json", "episodes_gz"] {
        each(t, &|n, b| sasavan_sim::episode::EpisodeDataset::from_bytes(b, n).map(drop).map_err(|e| e.to_string()));
    }
    for t in ["sound_wav", "sound_ogg", "sound_flac"] {
        each(t, &|n, b| sasavan_sim::audio::decode::decode_clip(b, n, 16_000).map(drop).map_err(|e| e.to_string()));
    }
    each("pack_json", &|n, b| sasavan_sim::audio::pack_index::parse_pack_index(b, n).map(drop));
    each("model_card", &|n, b| sasavan_policy::ModelCard::from_json(&text(b)?, n).map(drop).map_err(|e| e.to_string()));
    each("models_index", &|n, b| {
        sasavan_policy::ModelIndex::from_json(&text(b)?, n).map(drop).map_err(|e| e.to_string())
    });
}

#[test]
fn an_input_slow_once_is_not_a_finding_but_one_slow_every_time_is() {
    use std::sync::atomic::{AtomicU32, Ordering};
    use std::time::Duration;
    static CALLS: AtomicU32 = AtomicU32::new(0);
    // Stalls on its first call only, as a run the scheduler held up.
    fn stalls_once(_: &[u8]) {
        if CALLS.fetch_add(1, Ordering::SeqCst) == 0 {
            std::thread::sleep(sasavan_fuzz::SLOW_INPUT + Duration::from_millis(50));
        }
    }
    fn always_slow(_: &[u8]) {
        std::thread::sleep(sasavan_fuzz::SLOW_INPUT + Duration::from_millis(50));
    }
    assert!(sasavan_fuzz::run_one(stalls_once, b"x").is_ok());
    assert_eq!(CALLS.load(Ordering::SeqCst), 2, "timed again once, and fast then");
    let slow = sasavan_fuzz::run_one(always_slow, b"x").expect_err("slow every time");
    assert!(slow.starts_with("slow input") && slow.contains("best of 3 runs"), "{slow}");
}

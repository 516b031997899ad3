//! Stopping a run after k updates and resuming it gives exactly the run that never stopped:
//! the same weights, Adam moments, RNG, recurrent state, env positions and logged metrics.

use sasavan_trainer::checkpoint::Checkpoint;
use sasavan_trainer::runlog::{read_metrics, UpdateRecord};
use sasavan_trainer::train::{run_training, TrainOptions};
use sasavan_trainer::TrainConfig;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sasavan-trainer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn smoke() -> TrainConfig {
    let mut c =
        TrainConfig::from_toml_str(include_str!("../../../../configs/smoke.toml"), "configs/smoke.toml").unwrap();
    c.run.num_updates = 4;
    c
}

fn options(out: &Path, resume: bool, stop: Option<u64>) -> TrainOptions {
    TrainOptions {
        out_dir: out.to_path_buf(),
        resume,
        stop_after_updates: stop,
        progress_bar: false,
        export_at_end: true,
    }
}

/// The logged numbers without the wall-clock ones.
fn comparable(records: &[UpdateRecord]) -> Vec<String> {
    records
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r.wall_clock_s = 0.0;
            r.steps_per_s = 0.0;
            r.times = Default::default();
            serde_json::to_string(&r).unwrap()
        })
        .collect()
}

#[test]
fn a_stopped_and_resumed_run_equals_the_uninterrupted_one_bit_for_bit() {
    let straight = scratch("straight");
    let split = scratch("split");
    let s = run_training(Some(smoke()), &options(&straight, false, None)).unwrap();
    assert_eq!(s.updates, 4);
    let first = run_training(Some(smoke()), &options(&split, false, Some(2))).unwrap();
    assert_eq!(first.updates, 2);
    let resumed = run_training(None, &options(&split, true, None)).unwrap();
    assert_eq!(resumed.updates, 4);

    let a = Checkpoint::load(&straight.join("latest.ckpt")).unwrap();
    let b = Checkpoint::load(&split.join("latest.ckpt")).unwrap();
    assert_eq!(a.parameters, b.parameters, "weights differ");
    assert_eq!(a.adam, b.adam, "Adam state differs");
    assert_eq!(a.gru_state, b.gru_state);
    assert_eq!(a.header.rng, b.header.rng);
    assert_eq!(a.header.envs, b.header.envs);
    assert_eq!(a.header.masks, b.header.masks);
    assert_eq!(a.header.window, b.header.window);
    assert_eq!(
        (
            a.header.progress.env_steps,
            a.header.progress.episodes,
            a.header.progress.best_val_spl,
            a.header.progress.best_update
        ),
        (
            b.header.progress.env_steps,
            b.header.progress.episodes,
            b.header.progress.best_val_spl,
            b.header.progress.best_update
        )
    );
    let read =
        |dir: &std::path::Path| read_metrics(&dir.join("metrics.jsonl")).expect("the runs write readable metrics");
    let (ma, mb) = (read(&straight), read(&split));
    assert_eq!(ma.len(), 4);
    assert_eq!(comparable(&ma), comparable(&mb));
    // Every artefact of a finished run is there.
    for f in ["best.ckpt", "policy.onnx", "policy.model_card.json", "learning_curve.png", "config.toml"] {
        assert!(split.join(f).exists(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&straight);
    let _ = std::fs::remove_dir_all(&split);
}

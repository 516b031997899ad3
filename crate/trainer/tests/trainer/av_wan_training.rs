//! AV-WaN's training run (`model.backbone = "av_wan"`) on `configs/smoke_av_wan.toml`: it
//! completes with validation, checkpoints and export; it counts decisions and primitive steps;
//! and a run stopped and resumed equals the uninterrupted one bit for bit, as AV-Nav's
//! (`resume_is_bit_exact`).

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
    let text = include_str!("../../../../configs/smoke_av_wan.toml");
    let mut c = TrainConfig::from_toml_str(text, "configs/smoke_av_wan.toml").unwrap();
    c.run.num_updates = 3;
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
fn an_av_wan_run_resumed_after_a_stop_equals_the_uninterrupted_one_bit_for_bit() {
    let straight = scratch("wan-straight");
    let split = scratch("wan-split");
    let s = run_training(Some(smoke()), &options(&straight, false, None)).unwrap();
    assert_eq!(s.updates, 3);
    assert_eq!(run_training(Some(smoke()), &options(&split, false, Some(1))).unwrap().updates, 1);
    assert_eq!(run_training(None, &options(&split, true, None)).unwrap().updates, 3);

    let a = Checkpoint::load(&straight.join("latest.ckpt")).unwrap();
    let b = Checkpoint::load(&split.join("latest.ckpt")).unwrap();
    assert_eq!(a.parameters, b.parameters, "weights differ");
    assert_eq!(a.adam, b.adam, "Adam state differs");
    assert_eq!(a.gru_state, b.gru_state);
    assert_eq!(a.header.rng, b.header.rng);
    assert_eq!(a.header.envs, b.header.envs);
    assert_eq!(a.header.masks, b.header.masks);
    assert_eq!(a.header.window, b.header.window);
    let (pa, pb) = (&a.header.progress, &b.header.progress);
    assert_eq!((pa.env_steps, pa.primitive_steps, pa.episodes), (pb.env_steps, pb.primitive_steps, pb.episodes));
    // 3 updates × 2 envs × 4 decisions; each decision takes 1 to 10 primitive steps.
    assert_eq!(pa.env_steps, 24);
    let primitive = pa.primitive_steps.expect("an AV-WaN run counts primitive steps");
    assert!((24..=240).contains(&primitive), "{primitive} primitive steps for 24 decisions");
    // The checkpoint names its backbone and holds AV-WaN's tensors.
    assert!(a.parameters.iter().any(|p| p.path.starts_with("geometric_map_encoder.")));

    let read = |dir: &Path| read_metrics(&dir.join("metrics.jsonl")).expect("the runs write readable metrics");
    let (ma, mb) = (read(&straight), read(&split));
    assert_eq!(ma.len(), 3);
    assert_eq!(comparable(&ma), comparable(&mb));
    assert_eq!(ma.iter().map(|r| u64::from(r.diagnostics.primitive_steps)).sum::<u64>(), primitive);
    assert!(ma.iter().all(|r| r.losses.classifier_loss > 0.0 && r.losses.location_loss > 0.0), "SA² heads train");
    assert!(ma.iter().any(|r| r.val.is_some()), "validation ran");
    for f in ["best.ckpt", "policy.onnx", "policy.model_card.json", "config.toml"] {
        assert!(split.join(f).exists(), "{f} missing");
    }
    let config = std::fs::read_to_string(split.join("config.toml")).unwrap();
    assert!(config.contains("backbone = \"av_wan\""), "{config}");
    let _ = std::fs::remove_dir_all(&straight);
    let _ = std::fs::remove_dir_all(&split);
}

/// A run with `model.geometric_map_pool = 2` trains on the pooled map end to end (rollout,
/// update, validation, export): its geometric-map Linear is sized for the pooled CNN's 9 × 9
/// output, its config keeps the field, and the exported policy takes the full 200 × 200 map.
#[test]
fn a_pooled_av_wan_run_trains_validates_and_exports_a_full_map_policy() {
    let out = scratch("wan-pooled");
    let mut config = smoke();
    config.model.geometric_map_pool = 2;
    config.run.num_updates = 2;
    assert_eq!(run_training(Some(config), &options(&out, false, None)).unwrap().updates, 2);
    let ckpt = Checkpoint::load(&out.join("latest.ckpt")).unwrap();
    let linear = ckpt
        .parameters
        .iter()
        .find(|p| p.path.starts_with("geometric_map_encoder.linear.weight"))
        .expect("the checkpoint holds the geometric-map Linear");
    let channels = ckpt.header.config.model.map_channels[2];
    assert_eq!(linear.shape[0], channels * 9 * 9, "{:?}", linear.shape);
    assert_eq!(ckpt.header.config.model.geometric_map_pool, 2);
    assert!(read_metrics(&out.join("metrics.jsonl")).unwrap().iter().any(|r| r.val.is_some()), "validation ran");
    let bytes = std::fs::read(out.join("policy.onnx")).unwrap();
    let runner = sasavan_policy::WaypointPolicyRunner::from_bytes(&bytes, "policy.onnx").unwrap();
    assert_eq!(runner.dims().geometric_map_side, 200);
    let _ = std::fs::remove_dir_all(&out);
}

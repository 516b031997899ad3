//! The Direction Follower end to end on generated data (smoke config): `df train` for a few
//! minibatches writes a DF folder, `eval --df` runs it in the standard report, the report does
//! not depend on how many episodes run side by side, `df export` writes the DoA network as ONNX
//! for the viewer (equal to burn's to 1e-4, the card inside), and a missing or damaged DoA file
//! is an error naming the file.

use sasavan_trainer::df::{self, DfTrainRequest, CARD_FILE, DOA_CHECKPOINT_FILE};
use sasavan_trainer::eval::{EvalOptions, EvalRequest};
use sasavan_trainer::logging::Log;
use std::path::PathBuf;

struct Quiet;

impl Log for Quiet {
    fn line(&self, _: &str) {}
}

fn smoke_config() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/smoke.toml"))
}

fn request(parallel: usize) -> EvalRequest {
    EvalRequest {
        split: "val_unheard".into(),
        sounds: "unheard".into(),
        bank: None,
        episodes: None,
        scenes: None,
        limit: Some(4),
        baselines: false,
        options: EvalOptions { deterministic: true, seed: 3, parallel, keep_trajectories: true, progress_bar: false },
    }
}

#[test]
fn a_briefly_trained_direction_follower_runs_through_eval_whatever_the_parallelism() {
    let dir = std::env::temp_dir().join(format!("sasavan-trainer-df-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let train = DfTrainRequest {
        config: smoke_config(),
        out: dir.clone(),
        train_episodes: 4,
        val_episodes: 2,
        epochs: 1,
        threshold_episodes: 2,
        seed: 0,
        parallel: 2,
        progress_bar: false,
    };
    let card = df::train(&train, &Quiet).expect("trains");
    assert_eq!(card.follower.intermediate_goal_m, 2.0, "apartment K");
    assert_eq!(card.threshold_split, "val_unheard", "the threshold is chosen on validation");
    assert_eq!(card.threshold_trials.len(), df::STOP_THRESHOLD_CANDIDATES.len());
    assert!(df::STOP_THRESHOLD_CANDIDATES.contains(&card.stop_threshold));
    let folder = dir.display().to_string();
    let one = df::evaluate_request(&folder, None, None, &request(1), &Quiet).expect("evaluates");
    assert_eq!(one.episodes, 4);
    assert!(one.policy.starts_with("direction-follower:"), "{}", one.policy);
    assert!(one.records.iter().all(|r| !r.steps.is_empty() && r.steps.len() as f32 == r.metrics.na));
    let three = df::evaluate_request(&folder, None, None, &request(3), &Quiet).expect("evaluates");
    assert_eq!(one.records, three.records, "episodes run side by side change nothing");
    // What `results collect --df` runs on a test cell's data is what `eval --df` reports.
    let loaded = df::load(&dir).expect("loads");
    let cfg = &loaded.config;
    let (data, _) = sasavan_trainer::data::load_eval_data(
        &cfg.data,
        "val_unheard",
        &sasavan_trainer::data::EvalSounds { choice: sasavan_trainer::data::SoundChoice::Unheard, bank: None },
        None,
        None,
        cfg.env.audio.acoustics.sample_rate_hz,
        cfg.run.seed.wrapping_add(1),
    )
    .expect("the same data");
    let collected = df::evaluate_model(&loaded, &data, &[0, 1, 2, 3], &request(2).options).expect("evaluates");
    assert_eq!(collected.records, one.records, "collect's DF evaluation equals eval's");
    let diagnostic = df::evaluate_request_with(&folder, None, &|_| Ok(()), true, &request(2), &Quiet).expect("runs");
    assert!(diagnostic.policy.ends_with("+oracle-stop"), "{}", diagnostic.policy);
    let oracle =
        df::evaluate_request(df::ORACLE, Some(&smoke_config()), None, &request(2), &Quiet).expect("the oracle runs");
    assert!(oracle.mean.success >= 0.5, "oracle SR {}", oracle.mean.success);

    // The viewer's file: the DoA network as ONNX, run by tract, equals burn's; the card rides along.
    let onnx = dir.join("direction_follower.onnx");
    df::export(&dir, &onnx).expect("exports");
    let bytes = std::fs::read(&onnx).expect("written");
    let mut runner = sasavan_policy::DoaRunner::from_bytes(&bytes, "direction_follower.onnx").expect("a DoA file");
    let model = df::load(&dir).expect("loads");
    let [f, t, c] = model.predictor.shape;
    let mut rng = sasavan_sim::rng::Pcg32::new(5, 1);
    let input: Vec<f32> = (0..3 * f * t * c).map(|_| 4.0 * rng.next_f32()).collect();
    let got = runner.step(&input).expect("runs");
    let spectrograms = sasavan_trainer::layers::tensor4(input, [3, f, t, c], &burn::tensor::Device::flex());
    let want: Vec<f32> =
        sasavan_trainer::probe::predict_batch(&model.predictor.net, &spectrograms).into_iter().flatten().collect();
    assert_eq!(got.len(), want.len());
    let worst = got.iter().zip(&want).map(|(a, b)| (a - b).abs() / b.abs().max(1.0)).fold(0.0f32, f32::max);
    assert!(worst <= 1e-4, "tract vs burn: {worst}; {got:?} vs {want:?}");
    let inside = runner.metadata(sasavan_policy::contract::DOA_CARD_METADATA_KEY).expect("the card is embedded");
    let mut inside: serde_json::Value = serde_json::from_str(inside).expect("JSON");
    let sounds = inside.as_object_mut().and_then(|o| o.remove("train_sounds")).expect("the training sounds");
    assert!(sounds.as_array().is_some_and(|s| !s.is_empty()), "for the page's heard / unheard marks");
    assert_eq!(serde_json::from_value::<df::DfCard>(inside).expect("a DF card"), model.card);
    assert!(sasavan_policy::PolicyRunner::from_bytes(&bytes, "direction_follower.onnx").is_err(), "not a policy");

    // A damaged checkpoint and a missing card are errors that name the file.
    let ckpt = dir.join(DOA_CHECKPOINT_FILE);
    let mut bytes = std::fs::read(&ckpt).expect("written");
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(&ckpt, &bytes).expect("writable");
    let error = df::evaluate_request(&folder, None, None, &request(1), &Quiet).expect_err("damaged");
    assert!(error.to_string().contains(&ckpt.display().to_string()), "{error}");
    std::fs::remove_file(&ckpt).expect("removable");
    let error = df::evaluate_request(&folder, None, None, &request(1), &Quiet).expect_err("missing");
    assert!(error.to_string().contains(&ckpt.display().to_string()), "{error}");
    let card_path = dir.join(CARD_FILE);
    std::fs::write(&card_path, b"{\"method\": 3").expect("writable");
    let error = df::evaluate_request(&folder, None, None, &request(1), &Quiet).expect_err("garbled card");
    assert!(error.to_string().contains(&card_path.display().to_string()), "{error}");
    let missing = dir.join("nowhere");
    let error = df::evaluate_request(&missing.display().to_string(), None, None, &request(1), &Quiet)
        .expect_err("no such folder");
    assert!(error.to_string().contains("nowhere"), "{error}");
    let _ = std::fs::remove_dir_all(&dir);
}

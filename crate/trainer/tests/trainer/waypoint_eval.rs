//! `sasavan-train eval` on AV-WaN policies (issue 21): a checkpoint with `backbone = "av_wan"`
//! and its ONNX export both load as waypoint policies and give the same metrics and trajectories
//! on the same episodes (sampled with the same seed); results do not depend on how many
//! episodes run side by side; the report round-trips through its JSON schema; and files that do
//! not fit the waypoint contract or the env are refused with errors naming the file and the field.

use burn::tensor::Device;
use sasavan_policy::ModelCard;
use sasavan_trainer::av_wan::{build_av_wan, map_config, waypoint_shapes, AvWanNet, WaypointShapes};
use sasavan_trainer::data::{self, Dataset};
use sasavan_trainer::eval::waypoint::{evaluate_waypoints, BurnWaypointPolicy};
use sasavan_trainer::eval::{load_policy, EvalOptions, EvalReport, LoadedPolicy};
use sasavan_trainer::model::build_model;
use sasavan_trainer::onnx_export::{export_policy_bytes, export_waypoint_policy, export_waypoint_policy_bytes};
use sasavan_trainer::train::{resolve_num_classes, run_training, TrainOptions};
use sasavan_trainer::TrainConfig;
use std::path::PathBuf;
use std::sync::OnceLock;

fn smoke_config() -> TrainConfig {
    let text = include_str!("../../../../configs/smoke_av_wan.toml");
    let mut c = TrainConfig::from_toml_str(text, "configs/smoke_av_wan.toml").unwrap();
    resolve_num_classes(&mut c, "configs/smoke_av_wan.toml").unwrap();
    c
}

/// A one-update smoke run (no validation yet): its `latest.ckpt` and the `policy.onnx` exported
/// from it, shared by the tests of this file.
fn smoke_run() -> &'static PathBuf {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("sasavan-trainer-wan-eval-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut config = smoke_config();
        config.run.num_updates = 1;
        let options = TrainOptions {
            out_dir: dir.clone(),
            resume: false,
            stop_after_updates: None,
            progress_bar: false,
            export_at_end: true,
        };
        run_training(Some(config), &options).expect("the smoke run trains");
        dir
    })
}

fn val_data(config: &TrainConfig) -> Dataset {
    data::load_split(&config.data, &config.data.val_split, config.run.seed.wrapping_add(1)).unwrap()
}

fn options(deterministic: bool, seed: u64, parallel: usize) -> EvalOptions {
    EvalOptions { deterministic, seed, parallel, keep_trajectories: true, progress_bar: false }
}

/// Everything but the location predictions, which tract and burn compute within float rounding.
fn assert_same_walks(a: &EvalReport, b: &EvalReport, tolerance: f32) {
    assert_eq!(a.mean, b.mean);
    assert_eq!(a.by_sound, b.by_sound);
    assert_eq!(a.records.len(), b.records.len());
    for (x, y) in a.records.iter().zip(&b.records) {
        assert_eq!((x.episode_index, &x.metrics, x.final_position), (y.episode_index, &y.metrics, y.final_position));
        assert_eq!(x.steps.len(), y.steps.len(), "episode {}", x.episode_index);
        for (s, t) in x.steps.iter().zip(&y.steps) {
            assert_eq!(
                (s.position, s.rotation_deg, s.action, s.reward),
                (t.position, t.rotation_deg, t.action, t.reward)
            );
            assert_eq!(s.location_target, t.location_target);
            let diff = s.location_predicted.iter().zip(&t.location_predicted).map(|(p, q)| (p - q).abs());
            assert!(diff.fold(0.0, f32::max) <= tolerance, "{:?} vs {:?}", s.location_predicted, t.location_predicted);
        }
        assert_eq!(x.waypoints.len(), y.waypoints.len());
        for (v, w) in x.waypoints.iter().zip(&y.waypoints) {
            assert_eq!(
                (v.waypoint, v.first_step, v.primitive_steps, v.end),
                (w.waypoint, w.first_step, w.primitive_steps, w.end)
            );
            assert_eq!((v.reward, v.location_target), (w.reward, w.location_target));
        }
    }
}

#[test]
fn an_av_wan_checkpoint_and_its_onnx_export_evaluate_to_the_same_metrics_and_trajectories() {
    let run = smoke_run();
    let (mut from_ckpt, ckpt_config) = load_policy(&run.join("latest.ckpt")).unwrap();
    let (mut from_onnx, card_config) = load_policy(&run.join("policy.onnx")).unwrap();
    assert!(matches!(from_ckpt, LoadedPolicy::Waypoint(_)), "the checkpoint loads as a waypoint policy");
    assert!(matches!(from_onnx, LoadedPolicy::Waypoint(_)), "the export loads as a waypoint policy");
    let config = ckpt_config.unwrap();
    assert_eq!(card_config.as_ref().map(|c| c.model.backbone), Some(config.model.backbone));
    let data = val_data(&config);
    let indices = [0, 1, 2, 3];
    let sampled = options(false, 5, 2);
    let burn = from_ckpt.evaluate(&data, &config, &indices, &sampled).unwrap();
    let onnx = from_onnx.evaluate(&data, &config, &indices, &sampled).unwrap();
    assert!(onnx.policy.starts_with("onnx:") && burn.policy == "burn");
    assert_same_walks(&burn, &onnx, 1e-4);

    // The trajectory is per primitive step, each decision covering its run of steps.
    for e in &burn.records {
        assert!(!e.waypoints.is_empty());
        let covered: u32 = e.waypoints.iter().map(|w| w.primitive_steps).sum();
        assert_eq!(covered as usize, e.steps.len());
        for pair in e.waypoints.windows(2) {
            assert_eq!(pair[1].first_step, pair[0].first_step + pair[0].primitive_steps);
        }
        assert_eq!(e.metrics.na as usize, e.steps.len(), "one step per primitive action");
        for w in &e.waypoints {
            let steps = &e.steps[w.first_step as usize..(w.first_step + w.primitive_steps) as usize];
            assert!(steps.iter().all(|s| s.location_predicted == w.location_predicted));
            assert_eq!(steps[0].location_target, w.location_target);
        }
        assert!(e.waypoints.iter().any(|w| w.location_predicted != [0.0; 3]), "the smoke model has a predictor");
    }
}

#[test]
fn waypoint_evaluation_results_do_not_depend_on_the_number_of_parallel_envs() {
    let run = smoke_run();
    let (policy, config) = load_policy(&run.join("policy.onnx")).unwrap();
    let (LoadedPolicy::Waypoint(mut policy), Some(config)) = (policy, config) else {
        panic!("the export is a waypoint policy with a card")
    };
    let data = val_data(&config);
    let maps = map_config(&config).unwrap();
    let indices = [0, 1, 2, 3, 4];
    for deterministic in [false, true] {
        let one =
            evaluate_waypoints(policy.as_mut(), &data, &config.env, &maps, &indices, &options(deterministic, 9, 1))
                .unwrap();
        let three =
            evaluate_waypoints(policy.as_mut(), &data, &config.env, &maps, &indices, &options(deterministic, 9, 3))
                .unwrap();
        assert_eq!(one.records.iter().map(|e| e.episode_index).collect::<Vec<_>>(), indices);
        assert_same_walks(&one, &three, 1e-5);
    }
}

#[test]
fn a_waypoint_report_round_trips_through_its_json_schema_and_primitive_records_need_no_waypoints() {
    let config = smoke_config();
    let model = build_av_wan(&config, &Device::flex()).unwrap();
    let data = val_data(&config);
    let maps = map_config(&config).unwrap();
    let report = evaluate_waypoints(
        &mut BurnWaypointPolicy::new(&model),
        &data,
        &config.env,
        &maps,
        &[0, 1],
        &options(true, 0, 2),
    )
    .unwrap();
    let text = serde_json::to_string(&report).unwrap();
    let back: EvalReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back, report);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let first = &json["records"][0]["waypoints"][0];
    assert!(first["waypoint"].is_u64() && first["end"].is_string(), "{first}");
    // A file written before waypoints existed (AV-Nav's) still parses, with none.
    let mut old = json.clone();
    for r in old["records"].as_array_mut().unwrap() {
        r.as_object_mut().unwrap().remove("waypoints");
    }
    let parsed: EvalReport = serde_json::from_value(old).unwrap();
    assert!(parsed.records.iter().all(|r| r.waypoints.is_empty()));
    // A waypoint id off the lattice is refused.
    let mut bad = json;
    bad["records"][0]["waypoints"][0]["waypoint"] = 81.into();
    assert!(serde_json::from_value::<EvalReport>(bad).is_err());
}

fn scratch_file(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sasavan-trainer-wan-eval-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn load_error(path: &std::path::Path) -> String {
    load_policy(path).err().map(|e| e.to_string()).expect("the file is refused")
}

#[test]
fn waypoint_files_that_break_the_contract_or_do_not_fit_the_env_are_refused_naming_file_and_field() {
    let config = smoke_config();
    let device = Device::flex();
    let model = build_av_wan(&config, &device).unwrap();
    let card =
        ModelCard { model: "av_wan".into(), config: serde_json::to_value(&config).unwrap(), ..ModelCard::default() };

    // A waypoint graph whose logits are declared with AV-Nav's 4 actions.
    let mut proto = export_waypoint_policy(&model, config.model.num_classes, Some(&card));
    let graph = proto.graph.as_mut().unwrap();
    let logits = graph.output.iter_mut().find(|v| v.name == "action_logits").unwrap();
    let four = sasavan_policy::contract::TensorSpec {
        name: "action_logits",
        axes: vec![sasavan_policy::contract::Axis::Batch, sasavan_policy::contract::Axis::Fixed(4)],
    };
    *logits = sasavan_policy::contract::value_info(&four);
    let path = scratch_file("four_logits.onnx", &prost::Message::encode_to_vec(&proto));
    let e = load_error(&path);
    assert!(e.contains("four_logits.onnx") && e.contains("action_logits") && e.contains("[N, 81]"), "{e}");

    // An AV-Nav graph whose model card says AV-WaN goes to the waypoint path and is refused there.
    let nav_config = {
        let text = include_str!("../../../../configs/smoke.toml");
        let mut c = TrainConfig::from_toml_str(text, "configs/smoke.toml").unwrap();
        resolve_num_classes(&mut c, "configs/smoke.toml").unwrap();
        c
    };
    let nav = build_model(&nav_config, &device).unwrap();
    let path = scratch_file("nav_as_wan.onnx", &export_policy_bytes(&nav, nav_config.model.num_classes, Some(&card)));
    let e = load_error(&path);
    assert!(e.contains("nav_as_wan.onnx") && (e.contains("\"depth\"") || e.contains("\"gm\"")), "{e}");

    // A waypoint policy for 100-cell maps on the apartment's 200-cell ones: refused at the
    // first episode, naming the file and the map.
    let shapes = WaypointShapes { geometric_map_side: 100, ..waypoint_shapes(&config).unwrap() };
    let small = AvWanNet::new(&config.model, shapes, true, true, 1, &device).unwrap();
    let bytes = export_waypoint_policy_bytes(&small, config.model.num_classes, None);
    let path = scratch_file("small_maps.onnx", &bytes);
    let (policy, card_config) = load_policy(&path).unwrap();
    assert!(card_config.is_none(), "no card: told apart by its inputs");
    let LoadedPolicy::Waypoint(mut policy) = policy else { panic!("a graph with a \"gm\" input is a waypoint policy") };
    let data = val_data(&config);
    let e = evaluate_waypoints(
        policy.as_mut(),
        &data,
        &config.env,
        &map_config(&config).unwrap(),
        &[0],
        &options(true, 0, 1),
    )
    .unwrap_err();
    assert!(e.contains("small_maps.onnx") && e.contains("\"gm\"") && e.contains("[100, 100, 2]"), "{e}");
}

//! PPO learns: on one small generated apartment where every episode leads to the same goal
//! (starts 2–3.5 m away, success = STOP within 1 m as SoundSpaces upstream), about 50 k env
//! steps (~1.5 CPU-minutes in release on 2 cores) give a policy that ends far nearer the goal,
//! more efficiently, than the random agent on the same episodes. The generated episodes carry no sound here
//! (`generated_sounds = false` in the config), so this is depth-only learning: the policy has to
//! recognise where the goal is from what it sees and call STOP there. That training uses the
//! binaural audio is pinned by the trainer's unit tests (`train::tests`).

use sasavan_trainer::eval::{evaluate, evaluate_builtin, BurnPolicy, EvalOptions};
use sasavan_trainer::train::{run_training, TrainOptions, Trainer};
use sasavan_trainer::TrainConfig;

const CONFIG: &str = include_str!("../../../../configs/learn_tiny.toml");

#[test]
fn ppo_beats_the_random_agent_on_a_small_apartment() {
    let config = TrainConfig::from_toml_str(CONFIG, "configs/learn_tiny.toml").unwrap();
    let out = std::env::temp_dir().join(format!("sasavan-trainer-learn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let start = std::time::Instant::now();
    let options = TrainOptions { out_dir: out.clone(), progress_bar: false, ..TrainOptions::default() };
    let summary = run_training(Some(config.clone()), &options).unwrap();
    let trained_for = start.elapsed().as_secs_f64();
    let ckpt = sasavan_trainer::checkpoint::Checkpoint::load(&out.join("latest.ckpt")).unwrap();
    let trainer = Trainer::resume(ckpt, "latest.ckpt").unwrap();
    let data = &trainer.train_data;
    let indices: Vec<u32> = (0..100.min(data.episodes.len() as u32)).collect();
    let options =
        EvalOptions { deterministic: false, seed: 11, parallel: 8, keep_trajectories: false, progress_bar: false };
    let mut policy = BurnPolicy::new(&trainer.model);
    let trained = evaluate(&mut policy, data, &config.env, &indices, &options).unwrap().mean;
    let random = evaluate_builtin("random", data, &config.env, &indices, 11).unwrap();
    let oracle_stop = evaluate_builtin("random-oracle-stop", data, &config.env, &indices, 11).unwrap();
    println!(
        "after {} env steps ({trained_for:.0} s): trained SR {:.2} SPL {:.2} SoftSPL {:.2} DTG {:.2} | random SR {:.2} \
         SoftSPL {:.2} DTG {:.2} | random-oracle-stop SR {:.2} SPL {:.2}",
        summary.env_steps,
        trained.success,
        trained.spl,
        trained.softspl,
        trained.distance_to_goal,
        random.success,
        random.softspl,
        random.distance_to_goal,
        oracle_stop.success,
        oracle_stop.spl
    );
    // What the budget gives varies with the seed far more than with float rounding: seeds 1/2/3
    // reached SR 0.28 / 0.29 / 0.48 (SoftSPL 0.41 / 0.40 / 0.54, DTG 1.60 / 1.40 / 0.88) with the
    // update's written-out GRU, and 0.48 / 0.08 / 0.42 (SoftSPL 0.52 / 0.29 / 0.52, DTG 0.94 /
    // 1.99 / 0.95) with autodiff through it, against random's SR 0, SoftSPL 0.07–0.08, DTG
    // 3.15–3.30 (Dec 21). So the test pins learning by how close it ends and how efficiently,
    // which every one of those runs shows by a wide margin, and by a success rate above random's.
    assert!(trained.success >= random.success + 0.05, "SR {} vs random {}", trained.success, random.success);
    assert!(trained.softspl >= random.softspl + 0.15, "SoftSPL {} vs random {}", trained.softspl, random.softspl);
    assert!(
        trained.distance_to_goal < 0.7 * random.distance_to_goal,
        "DTG {} vs random {}",
        trained.distance_to_goal,
        random.distance_to_goal
    );
    assert!(oracle_stop.success > 0.0, "random-oracle-stop never succeeds: the episodes are broken");
    let _ = std::fs::remove_dir_all(&out);
}

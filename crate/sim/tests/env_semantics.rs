//! Pins the task semantics: actions, collisions, STOP, truncation, rewards, success and the
//! shortest-path oracle on the committed test splits.

use sasavan_sim::agent::{Action, Rotation};
use sasavan_sim::agents::{agent_for_episode, evaluate_builtin, mean_metrics, run_episode, ShortestPathAgent};
use sasavan_sim::env::{AudioGoalEnv, EnvConfig};
use sasavan_sim::episode::{generate_episodes, EpisodeDataset};
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::Scene;
use std::path::Path;
use std::sync::Arc;

fn generated_env(config: EnvConfig) -> AudioGoalEnv {
    let scene = Arc::new(Scene::from_file(generate_scene(Family::Apartment, Split::Train, 0), "gen").unwrap());
    let episodes = generate_episodes(&scene, 20, 3, 0);
    AudioGoalEnv::new(vec![scene], &episodes, config, "gen").unwrap()
}

#[test]
fn turns_rotate_in_place_and_forward_moves_one_grid_step_or_collides() {
    let mut env = generated_env(EnvConfig::default());
    let (_, info) = env.reset(Some(0));
    let start = info.pose;
    let r = env.step(Action::TurnLeft);
    assert_eq!(r.info.pose.node, start.node);
    assert_eq!(r.info.pose.rotation, start.rotation.left());
    let r = env.step(Action::TurnRight);
    assert_eq!(r.info.pose, start);
    // Walk forward until a collision: every successful move is exactly one grid step.
    let grid = env.current_scene().grid_m();
    let mut pose = start;
    for _ in 0..200 {
        let r = env.step(Action::MoveForward);
        let nav = &env.current_scene().nav;
        if r.info.collision {
            assert_eq!(r.info.pose, pose, "a blocked move leaves the agent in place");
            assert!(nav.forward(pose.node, pose.rotation).is_none());
            return;
        }
        let step = nav.position(r.info.pose.node) - nav.position(pose.node);
        assert!((step.length() - grid).abs() < 1e-5);
        assert!((step.normalize() - pose.rotation.forward_xz()).length() < 1e-5, "moves along the heading");
        pose = r.info.pose;
    }
    panic!("never collided in a bounded scene");
}

#[test]
fn stop_terminates_and_succeeds_only_on_the_goal() {
    let mut env = generated_env(EnvConfig::default());
    env.reset(Some(1));
    let r = env.step(Action::Stop);
    assert!(r.terminated && !r.truncated);
    let m = r.info.episode_metrics.expect("metrics at episode end");
    assert_eq!(m.success, 0.0, "start is > 4 m from the goal");
    assert!((r.reward - (-0.01)).abs() < 1e-6, "a STOP away from the goal earns only the slack");
}

#[test]
fn step_limit_truncates_after_exactly_max_steps() {
    let mut env = generated_env(EnvConfig { max_episode_steps: 7, ..EnvConfig::default() });
    env.reset(Some(2));
    for i in 1..=7 {
        let r = env.step(Action::TurnLeft);
        assert_eq!(r.truncated, i == 7);
        assert!(!r.terminated);
    }
}

#[test]
fn reward_is_slack_plus_scaled_geodesic_progress_plus_success_bonus() {
    let mut env = generated_env(EnvConfig::default());
    let (_, mut info) = env.reset_to(0);
    let mut total = 0.0;
    loop {
        let before = info.distance_to_goal_m;
        let r = env.step(info.shortest_path_action);
        let expected = -0.01 + (before - r.info.distance_to_goal_m) + if r.terminated { 10.0 } else { 0.0 };
        assert!((r.reward - expected).abs() < 1e-5, "reward {} expected {expected}", r.reward);
        total += r.reward;
        if r.terminated {
            assert_eq!(r.info.episode_metrics.unwrap().success, 1.0);
            break;
        }
        info = r.info;
    }
    let ep = &env.episodes()[0].episode;
    let n = ep.info.num_action as f32;
    assert!((total - (ep.info.geodesic_distance + 10.0 - 0.01 * n)).abs() < 1e-3);
}

#[test]
fn reset_with_a_seed_is_reproducible() {
    let config = EnvConfig { episode_order: sasavan_sim::env::EpisodeOrder::Shuffled, ..EnvConfig::default() };
    let mut a = generated_env(config.clone());
    let mut b = generated_env(config);
    let sa: Vec<u32> = (0..10).map(|i| a.reset(if i == 0 { Some(9) } else { None }).1.episode_index).collect();
    let sb: Vec<u32> = (0..10).map(|i| b.reset(if i == 0 { Some(9) } else { None }).1.episode_index).collect();
    assert_eq!(sa, sb);
    let _ = Rotation::ALL;
}

/// The built-in agents' evaluation loop (`sasavan eval`, the trainer's baselines) runs one agent
/// per episode seeded by its index: split into interleaved shares, as `sasavan eval` splits them
/// among threads, it gives the records of the sequential run, which equal `run_episode` with
/// `agent_for_episode`.
#[test]
fn the_builtin_evaluation_does_not_depend_on_how_episodes_are_split() {
    let mut config = EnvConfig::default();
    config.audio.enabled = false;
    let mut env = generated_env(config);
    for name in ["random", "random-oracle-stop", "shortest-path"] {
        let mut calls = 0;
        let all = evaluate_builtin(&mut env, name, 7, 0..20, |_| calls += 1).unwrap();
        assert_eq!((calls, all.len()), (20, 20));
        let mut shares: Vec<_> =
            (0..3).flat_map(|t| evaluate_builtin(&mut env, name, 7, (t..20).step_by(3), |_| {}).unwrap()).collect();
        shares.sort_by_key(|(i, _)| *i);
        assert_eq!(shares, all, "{name}");
        let mut agent = agent_for_episode(name, 7, 5, 0.2).unwrap();
        assert_eq!(run_episode(&mut env, agent.as_mut(), 5), all[5].1, "{name}");
        let (episodes, mean) = mean_metrics(all.iter().map(|(_, r)| r));
        assert_eq!(episodes, 20);
        if name == "shortest-path" {
            assert_eq!((mean.success, mean.spl), (1.0, 1.0));
        }
    }
    assert!(evaluate_builtin(&mut env, "walker", 0, 0..1, |_| {}).unwrap_err().to_string().contains("walker"));
}

#[test]
fn shortest_path_oracle_has_sr_and_spl_one_on_every_committed_test_episode() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for family in ["apartment", "house"] {
        let dir = root.join(family).join("test");
        let mut scenes = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let bytes = std::fs::read(&path).unwrap();
            scenes.push(Arc::new(Scene::from_json(&bytes, &path.display().to_string()).unwrap()));
        }
        let ep_path = root.join("episodes").join(family).join("test_heard.json.gz");
        let ds = EpisodeDataset::from_bytes(&std::fs::read(&ep_path).unwrap(), "test").unwrap();
        assert_eq!(ds.episodes.len(), 1000);
        // The oracle acts on privileged info only: skip rendering audio.
        let mut config = EnvConfig::default();
        config.audio.enabled = false;
        let mut env = AudioGoalEnv::new(scenes, &ds.episodes, config, "test").unwrap();
        let mut sna_sum = 0.0;
        for i in 0..ds.episodes.len() as u32 {
            let rec = run_episode(&mut env, &mut ShortestPathAgent, i);
            let m = rec.metrics;
            assert_eq!((m.success, m.spl), (1.0, 1.0), "{family} episode {i}");
            // num_action minimises actions, the oracle minimises path length first: they agree
            // unless saving turns needs a detour, so SNA is 1 on (almost) every episode.
            assert!(rec.steps.len() as u32 >= ds.episodes[i as usize].info.num_action);
            sna_sum += m.sna;
        }
        assert!(sna_sum / ds.episodes.len() as f32 > 0.97, "{family}: oracle SNA {}", sna_sum / 1000.0);
    }
}

/// The audio cache counters count what the caches did: a new pose renders its node's four RIRs
/// once, a turn on the spot reuses them, and a pose seen before in the episode is a hit.
#[test]
fn audio_cache_stats_count_renders_reuses_and_hits() {
    use sasavan_sim::audio::bank::SoundSplit;
    use sasavan_sim::audio::library::SoundLibrary;
    let scene = Arc::new(Scene::from_file(generate_scene(Family::Apartment, Split::Train, 0), "gen").unwrap());
    let mut episodes = generate_episodes(&scene, 4, 3, 0);
    let library = Arc::new(SoundLibrary::embedded());
    sasavan_sim::episode::assign_sounds(&mut episodes, &library, &library.in_split(SoundSplit::Train), 1);
    let mut env = AudioGoalEnv::with_library(vec![scene], library, &episodes, EnvConfig::default(), "gen").unwrap();
    env.reset(Some(0));
    let s = env.audio_cache_stats();
    assert_eq!((s.spectrogram_misses, s.rir_renders, s.rir_reuses, s.spectrogram_hits), (1, 1, 0, 0));
    env.step(Action::TurnLeft);
    let s = env.audio_cache_stats();
    assert_eq!((s.spectrogram_misses, s.rir_renders, s.rir_reuses, s.spectrogram_hits), (2, 1, 1, 0));
    env.step(Action::TurnRight);
    let s = env.audio_cache_stats();
    assert_eq!((s.spectrogram_misses, s.rir_renders, s.rir_reuses, s.spectrogram_hits), (2, 1, 1, 1));
}

/// A map-only step (AV-WaN's planner steps between decisions) observes the same depth and
/// intensity as a full step, and the spectrogram it left out, asked for afterwards, has the full
/// step's bits: right after the step (from the kept waveform), after other poses were heard
/// (rendered again), and under audio noise (frozen per pose).
#[test]
fn a_map_only_step_leaves_out_only_the_spectrogram_and_gives_its_bits_when_asked() {
    use sasavan_sim::audio::bank::SoundSplit;
    use sasavan_sim::audio::library::SoundLibrary;
    use sasavan_sim::env::{Sensing, SensorNoise};
    let scene = Arc::new(Scene::from_file(generate_scene(Family::Apartment, Split::Train, 0), "gen").unwrap());
    let mut episodes = generate_episodes(&scene, 4, 3, 0);
    let library = Arc::new(SoundLibrary::embedded());
    sasavan_sim::episode::assign_sounds(&mut episodes, &library, &library.in_split(SoundSplit::Train), 1);
    let actions = [
        Action::MoveForward,
        Action::TurnLeft,
        Action::MoveForward,
        Action::TurnRight,
        Action::TurnRight,
        Action::MoveForward,
        Action::TurnLeft,
        Action::TurnLeft,
    ];
    for noise in [SensorNoise::CLEAN, SensorNoise::new(Some(20.0), false).unwrap()] {
        let mut config = EnvConfig::default();
        noise.apply(&mut config);
        let env = || AudioGoalEnv::with_library(vec![scene.clone()], library.clone(), &episodes, config.clone(), "gen");
        let (mut full, mut map_only) = (env().unwrap(), env().unwrap());
        full.reset(Some(0));
        map_only.reset(Some(0));
        let mut spectrograms = Vec::new();
        for (i, &action) in actions.iter().enumerate() {
            let want = full.step(action);
            let got = map_only.step_sensing(action, Sensing::MapOnly);
            assert_eq!(got.observation.depth, want.observation.depth, "step {i}");
            assert_eq!(got.info.intensity.to_bits(), want.info.intensity.to_bits(), "step {i}");
            assert_eq!((got.reward, got.terminated, got.info.pose), (want.reward, want.terminated, want.info.pose));
            assert_eq!(got.observation.spectrogram.shape, [0, 0, 0], "left out");
            spectrograms.push(want.observation.spectrogram.clone());
            if i % 3 == 2 {
                assert_eq!(map_only.spectrogram_here(), want.observation.spectrogram, "step {i}, {}", noise.label());
            }
        }
        // The last pose again, now from the cache.
        assert_eq!(map_only.spectrogram_here(), spectrograms[actions.len() - 1]);
        let stats = map_only.audio_cache_stats();
        assert!(stats.spectrograms_skipped > 0 && stats.spectrograms_skipped < actions.len() as u64);
        // Back to the start pose with full steps: a pose first heard map-only is rendered again.
        assert_eq!(full.step(Action::TurnRight).observation, map_only.step(Action::TurnRight).observation);
    }
}

#[test]
fn a_sensor_noise_condition_applied_to_a_config_reads_back_as_itself() {
    use sasavan_sim::audio::noise::AudioNoise;
    use sasavan_sim::env::SensorNoise;
    for (snr_db, depth_noise, label) in [
        (None, false, "clean"),
        (Some(30.0), false, "30 dB"),
        (None, true, "clean + depth noise"),
        (Some(20.0), true, "20 dB + depth noise"),
    ] {
        let noise = SensorNoise::new(snr_db, depth_noise).expect("a finite SNR");
        let mut config = EnvConfig::default();
        noise.apply(&mut config);
        assert_eq!(SensorNoise::of_config(&config), noise, "{label}");
        assert_eq!(noise.label(), label);
        assert_eq!(config.depth.noise.is_some(), depth_noise, "{label}");
        assert_eq!(config.audio.noise == AudioNoise::None, snr_db.is_none(), "{label}");
    }
    assert!(SensorNoise::new(Some(f32::NAN), false).is_err(), "a NaN SNR is refused");
    assert!(SensorNoise::new(Some(f32::INFINITY), true).is_err(), "an infinite SNR is refused");
    let mut config = EnvConfig::default();
    SensorNoise::CLEAN.apply(&mut config);
    assert_eq!(config, EnvConfig::default(), "clean changes nothing");
}

//! AV-WaN's waypoint env behind the same vectorised machinery as the primitive one: each env of
//! a `VecEnv<WaypointEnv>` gives exactly what the same env stepped alone gives (with the
//! same-step auto-reset), whatever the thread count.

use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::library::SoundLibrary;
use sasavan_sim::digest::Fnv1a;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder};
use sasavan_sim::episode::{assign_sounds, generate_episodes};
use sasavan_sim::maps::MapConfig;
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::waypoint::{Waypoint, WaypointEnv, WaypointObservation, WAYPOINT_COUNT};
use sasavan_sim::Scene;
use sasavan_vec_env::{SteppableEnv, VecEnv};
use std::sync::Arc;

const ENVS: u32 = 3;
const STEPS: u32 = 25;

fn envs() -> Vec<WaypointEnv> {
    let scene = Arc::new(Scene::from_file(generate_scene(Family::Apartment, Split::Val, 0), "gen").unwrap());
    let library = Arc::new(SoundLibrary::embedded());
    let mut episodes = generate_episodes(&scene, 8, 1, 0);
    assign_sounds(&mut episodes, &library, &library.in_split(SoundSplit::Train), 2);
    // A short step limit, so the run crosses episode boundaries.
    let config = EnvConfig { episode_order: EpisodeOrder::Shuffled, max_episode_steps: 40, ..EnvConfig::default() };
    (0..ENVS)
        .map(|_| {
            let env =
                AudioGoalEnv::with_library(vec![scene.clone()], library.clone(), &episodes, config.clone(), "gen")
                    .unwrap();
            WaypointEnv::from_env(env, MapConfig::for_family(Family::Apartment)).unwrap()
        })
        .collect()
}

/// The waypoints of step `t` for every env (STOP now and then).
fn actions(rng: &mut Pcg32) -> Vec<Waypoint> {
    (0..ENVS).map(|_| Waypoint::new(rng.below(WAYPOINT_COUNT)).unwrap()).collect()
}

fn observe(h: &mut Fnv1a, obs: &WaypointObservation) {
    for (_, t) in obs.named() {
        h.f32s(&t.data);
    }
}

/// One digest per env over the whole run, and the episodes finished.
fn vectorised(threads: u32) -> (Vec<u64>, u32) {
    let mut vec_env = VecEnv::new(envs(), threads).unwrap();
    let mut hashes: Vec<Fnv1a> = (0..ENVS).map(|_| Fnv1a::default()).collect();
    for (h, (obs, _)) in hashes.iter_mut().zip(vec_env.reset(Some(3)).unwrap()) {
        observe(h, &obs);
    }
    let (mut rng, mut finished) = (Pcg32::new(5, 5), 0);
    for _ in 0..STEPS {
        for (h, r) in hashes.iter_mut().zip(vec_env.step(&actions(&mut rng)).unwrap()) {
            h.f32(r.reward);
            observe(h, &r.observation);
            if r.terminated || r.truncated {
                finished += 1;
                let last = r.final_info.expect("a finished episode reports its final info");
                assert!(last.primitive.episode_metrics.is_some());
                assert!(r.info.execution.is_none(), "the returned observation starts the next episode");
            }
        }
    }
    (hashes.into_iter().map(Fnv1a::finish).collect(), finished)
}

/// The same envs stepped one by one, resetting by hand where the vec env auto-resets.
fn alone() -> Vec<u64> {
    let mut envs = envs();
    let mut hashes: Vec<Fnv1a> = (0..ENVS).map(|_| Fnv1a::default()).collect();
    for (i, (env, h)) in envs.iter_mut().zip(&mut hashes).enumerate() {
        observe(h, &SteppableEnv::reset(env, Some(3 + i as u64)).0);
    }
    let mut rng = Pcg32::new(5, 5);
    for _ in 0..STEPS {
        for ((env, h), waypoint) in envs.iter_mut().zip(&mut hashes).zip(actions(&mut rng)) {
            let r = env.step_waypoint(waypoint);
            h.f32(r.reward);
            if r.terminated || r.truncated {
                observe(h, &env.reset(None).0);
            } else {
                observe(h, &r.observation);
            }
        }
    }
    hashes.into_iter().map(Fnv1a::finish).collect()
}

#[test]
fn a_vectorised_waypoint_env_steps_each_env_as_it_would_step_alone() {
    let (one, finished) = vectorised(1);
    assert!(finished >= 2, "the run should cross episode boundaries ({finished})");
    assert_eq!(one, alone());
    assert_eq!(vectorised(2), (one.clone(), finished));
    assert_eq!(vectorised(3), (one, finished));
}

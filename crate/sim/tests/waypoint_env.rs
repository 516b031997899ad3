//! Pins the waypoint env (AV-WaN, spec §4.3): the 9 × 9 action space and its errors, STOP at
//! the centre, at most 10 primitive steps per waypoint, abandoning unreachable waypoints, the
//! waypoint reward as the sum of its primitive rewards, and that episodes, the step limit and
//! the metrics are the primitive env's.

#[path = "common/avwan_digest.rs"]
mod avwan_digest;

use avwan_digest::{generated, random_waypoint};
use sasavan_sim::agent::Action;
use sasavan_sim::env::{AudioGoalEnv, RewardConfig};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::Family;
use sasavan_sim::waypoint::env::WaypointEnd;
use sasavan_sim::waypoint::{
    Waypoint, WaypointEnv, WaypointEnvConfig, WaypointError, MAX_STEPS_PER_WAYPOINT, WAYPOINT_COUNT,
};

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

fn apartment_env(max_episode_steps: u32) -> WaypointEnv {
    let (scene, episodes, library) = generated(Family::Apartment, 1, 4);
    let mut config = WaypointEnvConfig::for_family(Family::Apartment);
    config.env.max_episode_steps = max_episode_steps;
    WaypointEnv::new(vec![scene], library, &episodes, config, "generated").expect("valid")
}

#[test]
fn waypoint_indices_follow_the_egocentric_grid_with_stop_at_the_centre() {
    assert_eq!(Waypoint::STOP.index(), 40);
    assert_eq!(Waypoint::new(40).unwrap().offset(), (0, 0));
    assert_eq!(Waypoint::new(4).unwrap().offset(), (4, 0), "row 0 is four steps ahead");
    assert_eq!(Waypoint::new(0).unwrap().offset(), (4, -4));
    assert_eq!(Waypoint::new(80).unwrap().offset(), (-4, 4));
    for i in 0..WAYPOINT_COUNT {
        let w = Waypoint::new(i).unwrap();
        let (forward, right) = w.offset();
        assert_eq!(Waypoint::from_offset(forward, right), Some(w));
    }
    assert_eq!(Waypoint::from_offset(5, 0), None);
}

#[test]
fn malformed_waypoints_are_errors_that_change_nothing() {
    let mut env = apartment_env(500);
    env.reset(Some(0));
    for bad in [81, 200, u32::MAX] {
        let error = env.step(bad).expect_err("out of range");
        assert_eq!(error, WaypointError::OutOfRange { index: bad });
        assert!(error.to_string().contains(&format!("waypoint index {bad} is out of range")), "{error}");
        assert!(error.to_string().contains("0..81"), "{error}");
    }
    assert!(serde_json::from_str::<Waypoint>("81").is_err());
    assert_eq!(serde_json::from_str::<Waypoint>("40").unwrap(), Waypoint::STOP);
    let r = env.step(Waypoint::STOP.index()).expect("in range");
    assert_eq!(r.info.primitive.step, 1, "the refused waypoints took no step");
}

#[test]
fn a_map_config_of_the_wrong_family_is_an_error_naming_the_scene() {
    let (scene, episodes, library) = generated(Family::Apartment, 1, 2);
    let mut config = WaypointEnvConfig::for_family(Family::Apartment);
    config.maps = WaypointEnvConfig::for_family(Family::House).maps;
    let Err(error) = WaypointEnv::new(vec![scene], library, &episodes, config, "generated") else {
        panic!("a 1 m lattice on a 0.5 m grid must be refused");
    };
    assert!(matches!(error, WaypointError::LatticeMismatch { .. }));
    assert!(error.to_string().starts_with("scene \"apartment-test-01\""), "{error}");
    assert!(error.to_string().contains("maps.lattice_m = 1"), "{error}");
}

#[test]
fn observations_have_the_reference_shapes() {
    let mut env = apartment_env(500);
    let (obs, info) = env.reset(Some(1));
    let shapes: Vec<_> = obs.named().iter().map(|(name, t)| (*name, t.shape)).collect();
    assert_eq!(
        shapes,
        [
            ("depth", [128, 128, 1]),
            ("spectrogram", [65, 26, 2]),
            ("gm", [200, 200, 2]),
            ("am", [20, 20, 1]),
            ("action_map", [9, 9, 1])
        ]
    );
    assert_eq!(info.execution, None);
    assert_eq!(env.inner().config().reward, RewardConfig::AV_WAN);
    assert_eq!(RewardConfig::AV_WAN.distance_scale, 0.25);
    // The agent hears its own pose first: the acoustic map's centre is the reset's intensity.
    assert_eq!(obs.acoustic_map.data[10 * 20 + 10], info.primitive.intensity);
    assert!(info.primitive.intensity > 0.0, "the episode has a sound");
}

#[test]
fn the_centre_waypoint_calls_stop() {
    let mut env = apartment_env(500);
    env.reset(Some(2));
    let r = env.step(Waypoint::STOP.index()).unwrap();
    let execution = r.info.execution.unwrap();
    assert_eq!(execution.primitive_actions, [Action::Stop]);
    assert_eq!(execution.end, WaypointEnd::EpisodeEnded);
    assert!(r.terminated && !r.truncated);
    assert!(r.info.primitive.episode_metrics.is_some());
}

#[test]
fn a_waypoint_takes_at_most_10_primitive_steps_and_ends_for_its_stated_reason() {
    let mut env = apartment_env(500);
    let mut rng = Pcg32::new(4, 5);
    let (mut obs, _) = env.reset(Some(4));
    let mut ends = Vec::new();
    for _ in 0..150 {
        let waypoint = random_waypoint(&obs, &mut rng);
        let r = env.step(waypoint).unwrap();
        let execution = r.info.execution.as_ref().unwrap();
        let steps = execution.primitive_actions.len() as u32;
        assert!((1..=MAX_STEPS_PER_WAYPOINT).contains(&steps), "{steps} steps");
        match execution.end {
            WaypointEnd::Reached => assert_eq!(r.info.map_pose.cell, execution.target),
            WaypointEnd::StepBudget => {
                assert_eq!(steps, MAX_STEPS_PER_WAYPOINT);
                assert_ne!(r.info.map_pose.cell, execution.target);
            }
            WaypointEnd::Unreachable => assert!(steps < MAX_STEPS_PER_WAYPOINT),
            WaypointEnd::EpisodeEnded => assert!(r.terminated || r.truncated),
        }
        assert_eq!(execution.end == WaypointEnd::EpisodeEnded, r.terminated || r.truncated);
        if !ends.contains(&execution.end) {
            ends.push(execution.end);
        }
        obs = r.observation;
    }
    assert!(ends.contains(&WaypointEnd::Reached) && ends.contains(&WaypointEnd::EpisodeEnded), "{ends:?}");
}

#[test]
fn a_waypoint_on_a_seen_obstacle_is_abandoned_after_one_step() {
    let mut env = apartment_env(500);
    let episodes = env.inner().episodes().len() as u32;
    let mut tried = 0;
    for index in 0..episodes {
        let (obs, _) = env.reset_to(index);
        // A masked waypoint is on an obstacle the agent has seen: its node is out of the graph.
        let Some(masked) = (0..WAYPOINT_COUNT).find(|&i| obs.action_map.data[i as usize] == 0.0) else { continue };
        tried += 1;
        let r = env.step(masked).unwrap();
        let execution = r.info.execution.unwrap();
        // The first step always runs (a random action, as there is no path); then it gives up.
        assert_eq!(execution.primitive_actions.len(), 1);
        assert!(matches!(execution.primitive_actions[0], Action::MoveForward | Action::TurnLeft | Action::TurnRight));
        assert_eq!(execution.end, WaypointEnd::Unreachable);
    }
    assert!(tried > 0, "some start sees a wall within the waypoint grid");
}

#[test]
fn a_waypoints_reward_is_the_sum_of_its_primitive_rewards_and_replays_on_the_primitive_env() {
    let mut env = apartment_env(120);
    let (scene, episodes, library) = generated(Family::Apartment, 1, 4);
    let mut config = WaypointEnvConfig::for_family(Family::Apartment).env;
    config.max_episode_steps = 120;
    let mut primitive = AudioGoalEnv::with_library(vec![scene], library, &episodes, config, "generated").unwrap();
    let mut rng = Pcg32::new(6, 7);
    let (mut obs, info) = env.reset(Some(6));
    let (_, expected_info) = primitive.reset(Some(6));
    assert_eq!(info.primitive, expected_info);
    let mut episodes_ended = 0;
    for _ in 0..120 {
        let r = env.step(random_waypoint(&obs, &mut rng)).unwrap();
        let execution = r.info.execution.as_ref().unwrap();
        let mut replayed = Vec::new();
        let mut last = None;
        for &action in &execution.primitive_actions {
            let p = primitive.step(action);
            replayed.push(p.reward);
            last = Some(p);
        }
        let last = last.unwrap();
        assert_eq!(execution.primitive_rewards, replayed, "the same primitive rewards, bit for bit");
        assert_eq!(r.reward.to_bits(), replayed.iter().sum::<f32>().to_bits());
        assert_eq!(r.info.primitive, last.info, "pose, steps and metrics are the primitive env's");
        assert_eq!(r.observation.primitive, last.observation);
        assert_eq!((r.terminated, r.truncated), (last.terminated, last.truncated));
        if r.terminated || r.truncated {
            episodes_ended += 1;
            // Both go on in dataset order: the waypoint env resets when stepped next, this one now.
            primitive.reset(None);
        }
        obs = r.observation;
    }
    assert!(episodes_ended >= 2, "{episodes_ended} episodes ended");
}

#[test]
fn the_step_limit_counts_primitive_steps_as_the_primitive_env_does() {
    let mut env = apartment_env(23);
    let mut rng = Pcg32::new(8, 9);
    let (mut obs, _) = env.reset(Some(8));
    let mut steps = 0;
    loop {
        let mut waypoint = random_waypoint(&obs, &mut rng);
        if waypoint == Waypoint::STOP.index() {
            waypoint = 31; // one step ahead instead: this test wants the limit
        }
        let r = env.step(waypoint).unwrap();
        steps += r.info.execution.as_ref().unwrap().primitive_actions.len() as u32;
        assert_eq!(r.info.primitive.step, steps);
        if r.terminated || r.truncated {
            assert!(r.truncated, "no STOP was asked for, so only the limit ends it");
            assert_eq!(steps, 23);
            assert!(r.info.primitive.episode_metrics.is_some());
            break;
        }
        obs = r.observation;
    }
}

#[test]
fn the_same_seed_gives_the_same_bits() {
    let a = avwan_digest::waypoint_trajectory(Family::Apartment, 1, 25, 3);
    let b = avwan_digest::waypoint_trajectory(Family::Apartment, 1, 25, 3);
    assert_eq!(a, b);
    assert_ne!(a, avwan_digest::waypoint_trajectory(Family::Apartment, 1, 25, 4), "the seed matters");
}

#[test]
fn an_oracle_that_picks_the_waypoint_nearest_the_goal_succeeds() {
    // End to end: waypoints decoded through the map frame land where the world says, and the
    // planner walks there. The oracle takes the waypoint whose node is fewest hops from the goal
    // (STOP on the goal); mistakes in the frame's rotation or handedness would make it wander.
    for (family, scene_index) in [(Family::Apartment, 1), (Family::House, 0)] {
        let (scene, episodes, library) = generated(family, scene_index, 4);
        let mut config = WaypointEnvConfig::for_family(family);
        config.env.audio.enabled = false;
        let mut env = WaypointEnv::new(vec![scene.clone()], library, &episodes, config, "generated").unwrap();
        let stride = env.mapper().config().stride() as i32;
        let mut successes = 0;
        for index in 0..episodes.len() as u32 {
            let (_, mut info) = env.reset_to(index);
            let goal = info.primitive.goal;
            let hops = scene.nav.hops_from(goal);
            loop {
                let waypoint = if info.primitive.pose.node == goal {
                    Waypoint::STOP
                } else {
                    let hops_at = |w: Waypoint| {
                        let (forward, right) = w.offset();
                        let cell = info.map_pose.cell_at(forward, right, stride);
                        let (i, j) = env.mapper().frame().grid_cell(cell)?;
                        let grid_m = scene.grid_m();
                        let node = scene.nav.node_at(glam::Vec2::new(i as f32 * grid_m, j as f32 * grid_m))?;
                        Some(hops[node.index()])
                    };
                    (0..WAYPOINT_COUNT)
                        .filter_map(|i| Waypoint::new(i).ok())
                        .filter(|w| !w.is_stop())
                        .filter_map(|w| hops_at(w).map(|h| (h, w)))
                        .min()
                        .map(|(_, w)| w)
                        .expect("some waypoint is on the graph")
                };
                let r = env.step_waypoint(waypoint);
                info = r.info;
                if r.terminated || r.truncated {
                    let metrics = info.primitive.episode_metrics.expect("metrics at the end");
                    successes += u32::from(metrics.success > 0.5);
                    break;
                }
            }
        }
        assert_eq!(successes, episodes.len() as u32, "{}: every episode succeeds", family.name());
    }
}

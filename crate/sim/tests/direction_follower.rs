//! Pins the Direction Follower baseline on generated episodes: with the oracle predictor (true
//! direction and distance, STOP on the goal) it reaches most goals, its reported trajectory is
//! the one the env walked, its results do not depend on the episodes run before, and a failing
//! predictor is an error naming it, not a silent zero.

#[path = "common/avwan_digest.rs"]
mod avwan_digest;

use avwan_digest::generated;
use sasavan_sim::env::{Observation, StepInfo};
use sasavan_sim::scene_gen::Family;
use sasavan_sim::waypoint::direction_follower::{
    DirectionEstimate, DirectionFollower, DirectionFollowerConfig, DirectionFollowerError, DirectionPredictor,
    OraclePredictor, WithOracleStop,
};
use sasavan_sim::waypoint::{WaypointEnv, WaypointEnvConfig};

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

const EPISODES: u32 = 8;

fn apartment_env() -> WaypointEnv {
    let (scene, episodes, library) = generated(Family::Apartment, 1, EPISODES);
    let config = WaypointEnvConfig::for_family(Family::Apartment);
    WaypointEnv::new(vec![scene], library, &episodes, config, "generated").expect("valid")
}

fn follower() -> DirectionFollower {
    DirectionFollower::new(DirectionFollowerConfig::for_family(Family::Apartment))
}

#[test]
fn the_oracle_direction_follower_reaches_most_goals_and_reports_the_walked_trajectory() {
    let mut env = apartment_env();
    let mut oracle = OraclePredictor { success_distance_m: env.inner().config().success_distance_m };
    let mut successes = 0.0;
    for index in 0..EPISODES {
        let episode = follower().run_episode(&mut env, &mut oracle, index, 0).expect("the oracle never fails");
        successes += episode.metrics.success;
        let steps = &episode.steps;
        assert_eq!(steps.len() as f32, episode.metrics.na, "one reported step per primitive action");
        if episode.metrics.success > 0.0 {
            // It stopped where it stood last: the replayed poses end on the final position.
            let last = steps.last().expect("steps");
            assert_eq!(last.action, sasavan_sim::agent::Action::Stop);
            assert_eq!(last.position, episode.final_position, "episode {index}");
            let d = (last.position[0] - episode.goal_position[0]).hypot(last.position[1] - episode.goal_position[1]);
            assert!(d < 0.3, "episode {index}: stopped {d} m from the goal");
        }
    }
    let sr = successes / EPISODES as f32;
    eprintln!("oracle direction follower SR on {EPISODES} generated apartment episodes: {sr:.3}");
    assert!(sr >= 0.75, "oracle SR {sr}");
}

#[test]
fn an_episode_does_not_depend_on_the_episodes_run_before_it() {
    let mut oracle = OraclePredictor { success_distance_m: 0.2 };
    let mut env = apartment_env();
    let alone = follower().run_episode(&mut env, &mut oracle, 5, 3).expect("runs");
    let mut env = apartment_env();
    for index in [2, 0, 7] {
        follower().run_episode(&mut env, &mut oracle, index, 3).expect("runs");
    }
    let after_others = follower().run_episode(&mut env, &mut oracle, 5, 3).expect("runs");
    assert_eq!(alone, after_others);
}

struct Broken;

impl DirectionPredictor for Broken {
    fn name(&self) -> String {
        "broken".into()
    }
    fn predict(&mut self, _: &Observation, info: &StepInfo) -> Result<DirectionEstimate, String> {
        if info.step >= 3 {
            return Ok(DirectionEstimate { yaw: [f32::NAN, 1.0], distance_m: None, stop: false });
        }
        Ok(DirectionEstimate { yaw: [0.0, 1.0], distance_m: None, stop: false })
    }
}

#[test]
fn a_non_finite_estimate_is_an_error_naming_the_predictor_and_episode() {
    let mut env = apartment_env();
    let error = follower().run_episode(&mut env, &mut Broken, 1, 0).expect_err("NaN yaw");
    assert!(matches!(error, DirectionFollowerError::NonFinite { episode: 1, .. }), "{error:?}");
    let text = error.to_string();
    assert!(text.contains("broken") && text.contains("episode 1") && text.contains("NaN"), "{text}");
}

struct AlwaysStop;

impl DirectionPredictor for AlwaysStop {
    fn name(&self) -> String {
        "always-stop".into()
    }
    fn predict(&mut self, _: &Observation, _: &StepInfo) -> Result<DirectionEstimate, String> {
        Ok(DirectionEstimate { yaw: [0.0, 1.0], distance_m: None, stop: true })
    }
}

#[test]
fn the_oracle_stop_diagnostic_replaces_only_the_stop_signal() {
    let mut env = apartment_env();
    let alone = follower().run_episode(&mut env, &mut AlwaysStop, 0, 0).expect("runs");
    assert_eq!(alone.metrics.na, 1.0, "STOP at the first decision");
    assert_eq!(alone.metrics.success, 0.0);
    let mut wrapped = WithOracleStop { inner: AlwaysStop, success_distance_m: 0.2 };
    assert_eq!(wrapped.name(), "always-stop+oracle-stop");
    let walked = follower().run_episode(&mut env, &mut wrapped, 0, 0).expect("runs");
    assert!(walked.metrics.na > 1.0, "the oracle does not stop off the goal");
}

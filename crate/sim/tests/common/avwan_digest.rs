//! Golden digests of AV-WaN's simulator side, shared by the native and the wasm32 determinism
//! tests (see `golden.rs` for the pattern): the maps built along a primitive trajectory, and a
//! waypoint-env trajectory in both families. Update a constant only for an intended change, and
//! say why in the commit message.

// Each test file uses only some of the checks.
#![allow(dead_code)]

use sasavan_sim::agents::{Agent, RandomOracleStopAgent};
use sasavan_sim::audio::bank::SoundSplit;
use sasavan_sim::audio::library::SoundLibrary;
use sasavan_sim::digest::Fnv1a;
use sasavan_sim::env::{AudioGoalEnv, EnvConfig, EpisodeOrder};
use sasavan_sim::episode::{assign_sounds, generate_episodes, Episode};
use sasavan_sim::maps::{MapConfig, Mapper};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::waypoint::env::WaypointEnd;
use sasavan_sim::waypoint::{WaypointEnv, WaypointEnvConfig, WaypointObservation, WAYPOINT_COUNT};
use sasavan_sim::Scene;
use std::sync::Arc;

/// Digest of [`maps_digest`].
pub const MAPS_DIGEST: u64 = 0x6243_0433_8826_5cf1;
/// Digest of [`waypoint_trajectory_digest`].
pub const WAYPOINT_TRAJECTORY_DIGEST: u64 = 0xb643_9ee5_02eb_48f9;

/// A generated test scene of `family` with `count` episodes that have training sounds.
pub fn generated(family: Family, index: u32, count: u32) -> (Arc<Scene>, Vec<Episode>, Arc<SoundLibrary>) {
    let file = generate_scene(family, Split::Test, index);
    let scene = Arc::new(Scene::from_file(file, "generated").expect("generated scene is valid"));
    let mut episodes = generate_episodes(&scene, count, 7, 0);
    let library = Arc::new(SoundLibrary::embedded());
    assign_sounds(&mut episodes, &library, &library.in_split(SoundSplit::Train), 3);
    (scene, episodes, library)
}

/// Ego maps, intensities and the final geometric and acoustic maps along 150 primitive steps
/// of a seeded random agent (apartment family, the AV-WaN depth sensor).
pub fn maps_digest() -> u64 {
    let (scene, episodes, library) = generated(Family::Apartment, 1, 3);
    let preset = WaypointEnvConfig::for_family(Family::Apartment);
    let config = EnvConfig { episode_order: EpisodeOrder::Shuffled, max_episode_steps: 60, ..preset.env };
    let mut env = AudioGoalEnv::with_library(vec![scene.clone()], library, &episodes, config, "generated")
        .expect("episodes are valid");
    let mut mapper = Mapper::new(MapConfig::for_family(Family::Apartment), &env.config().depth).expect("valid");
    let mut agent = RandomOracleStopAgent::new(11, 0.2);
    let mut h = Fnv1a::default();
    let (mut obs, mut info) = env.reset(Some(5));
    let cell_of = |info: &sasavan_sim::env::StepInfo| scene.nav.nodes()[info.pose.node.index()].cell;
    mapper.reset(cell_of(&info), info.pose.rotation);
    for _ in 0..150 {
        let pose = mapper.frame().map_pose(cell_of(&info), info.pose.rotation);
        mapper.update(pose, &obs.depth.data, info.intensity);
        h.bytes(mapper.ego().cells());
        h.f32(info.intensity);
        let r = env.step(agent.act(&obs, &info));
        if r.info.episode_metrics.is_some() {
            h.bytes(mapper.geometric().cells());
            h.f32s(mapper.acoustic().values());
            let (o, i) = env.reset(None);
            mapper.reset(cell_of(&i), i.pose.rotation);
            (obs, info) = (o, i);
        } else {
            (obs, info) = (r.observation, r.info);
        }
    }
    h.bytes(mapper.geometric().cells());
    h.f32s(mapper.acoustic().values());
    h.finish()
}

/// A seeded random policy over the waypoints the action map leaves open, STOP now and then.
pub fn random_waypoint(obs: &WaypointObservation, rng: &mut Pcg32) -> u32 {
    if rng.chance(0.05) {
        return WAYPOINT_COUNT / 2;
    }
    let open: Vec<u32> =
        (0..WAYPOINT_COUNT).filter(|&i| i != WAYPOINT_COUNT / 2 && obs.action_map.data[i as usize] > 0.5).collect();
    rng.choose(&open).copied().unwrap_or_else(|| rng.below(WAYPOINT_COUNT))
}

/// Hashes every tensor of a waypoint observation.
pub fn hash_observation(h: &mut Fnv1a, obs: &WaypointObservation) {
    for (_, tensor) in obs.named() {
        for d in tensor.shape {
            h.u32(d);
        }
        h.f32s(&tensor.data);
    }
}

fn end_code(end: WaypointEnd) -> u32 {
    match end {
        WaypointEnd::Reached => 1,
        WaypointEnd::Unreachable => 2,
        WaypointEnd::StepBudget => 3,
        WaypointEnd::EpisodeEnded => 4,
    }
}

/// `decisions` waypoints of [`random_waypoint`] on a generated scene of `family`, hashing
/// observations (maps included), rewards, primitive actions, poses and metrics.
pub fn waypoint_trajectory(family: Family, scene_index: u32, decisions: u32, seed: u64) -> u64 {
    let (scene, episodes, library) = generated(family, scene_index, 3);
    let mut config = WaypointEnvConfig::for_family(family);
    config.env.episode_order = EpisodeOrder::Shuffled;
    config.env.max_episode_steps = 100;
    let mut env = WaypointEnv::new(vec![scene], library, &episodes, config, "generated").expect("valid");
    let mut rng = Pcg32::new(seed, 99);
    let mut h = Fnv1a::default();
    let (mut obs, _) = env.reset(Some(seed));
    for _ in 0..decisions {
        hash_observation(&mut h, &obs);
        let waypoint = random_waypoint(&obs, &mut rng);
        let r = env.step(waypoint).expect("in range");
        h.u32(waypoint);
        h.f32(r.reward);
        h.u32(u32::from(r.terminated) | (u32::from(r.truncated) << 1));
        let execution = r.info.execution.as_ref().expect("a step runs a waypoint");
        for (&a, &reward) in execution.primitive_actions.iter().zip(&execution.primitive_rewards) {
            h.u32(u32::from(a.id()));
            h.f32(reward);
        }
        h.u32(end_code(execution.end));
        h.u32(r.info.map_pose.cell.col as u32);
        h.u32(r.info.map_pose.cell.row as u32);
        h.u32(r.info.map_pose.heading.quarter_turns());
        h.u32(r.info.primitive.pose.node.0);
        h.u32(r.info.primitive.step);
        if let Some(m) = r.info.primitive.episode_metrics {
            h.f32s(&[m.success, m.spl, m.softspl, m.sna, m.distance_to_goal]);
        }
        obs = r.observation;
    }
    h.finish()
}

/// The waypoint env in both families: 40 waypoints in an apartment, 12 in a house.
pub fn waypoint_trajectory_digest() -> u64 {
    let mut h = Fnv1a::default();
    h.bytes(&waypoint_trajectory(Family::Apartment, 1, 40, 21).to_le_bytes());
    h.bytes(&waypoint_trajectory(Family::House, 0, 12, 22).to_le_bytes());
    h.finish()
}

//! Does the Redwood depth noise put obstacles into AV-WaN's maps where there are none?
//!
//! Walks the Direction Follower oracle (true direction and distance) through N training
//! episodes spread over every scene of a config's family, once with clean depth and once with the Redwood
//! noise, and reports its SR, the action map's masked waypoints a decision and the share of the
//! explored map cells marked obstacle at each episode's end. The oracle's direction is exact,
//! so a change between the two is the maps' (and the planner's on them).
//!
//! `cargo run --release -p sasavan-trainer --example waypoint_map_noise -- configs/df_house.toml 50`
use sasavan_sim::env::{AudioGoalEnv, EnvConfig};
use sasavan_sim::maps::{EXPLORED, OBSTACLE};
use sasavan_sim::waypoint::direction_follower::{
    DirectionFollower, DirectionFollowerConfig, DirectionPredictor, OraclePredictor,
};
use sasavan_sim::waypoint::{Waypoint, WaypointEnv};
use sasavan_trainer::config::TrainConfig;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or_else(|| anyhow::anyhow!("usage: waypoint_map_noise CONFIG [EPISODES]"))?;
    let episodes: u32 = args.next().map_or(Ok(50), |s| s.parse())?;
    let text = std::fs::read_to_string(&path)?;
    let config = TrainConfig::from_toml_str(&text, &path)?;
    let family: sasavan_sim::scene_gen::Family = config.data.family.parse().map_err(|e| anyhow::anyhow!("{e}"))?;
    let data = sasavan_trainer::data::load_split(&config.data, &config.data.train_split, config.run.seed)?;
    let maps = sasavan_sim::maps::MapConfig::for_family(family);
    let make = |noisy: bool| -> anyhow::Result<WaypointEnv> {
        let mut env_config: EnvConfig = config.env.clone();
        if noisy {
            env_config.depth.noise = Some(sasavan_sim::depth::DepthNoise::default());
        }
        let env = AudioGoalEnv::with_library(
            data.scenes.clone(),
            data.library.clone(),
            &data.episodes,
            env_config,
            &data.source,
        )?;
        Ok(WaypointEnv::from_env(env, maps.clone())?)
    };
    let df = DirectionFollower::new(DirectionFollowerConfig::for_family(family));
    let mut oracle = OraclePredictor { success_distance_m: config.env.success_distance_m };
    println!("{path}: the oracle Direction Follower on {episodes} training episodes spread over the split");
    for noisy in [false, true] {
        let mut env = make(noisy)?;
        let (mut decisions, mut masked, mut obstacle, mut explored, mut successes, mut ran) =
            (0u64, 0u64, 0u64, 0u64, 0u64, 0u64);
        // Spread over the split (its episodes come grouped by scene).
        let total = data.episodes.len() as u32;
        let stride = (total / episodes.clamp(1, total.max(1))).max(1);
        for index in (0..total).step_by(stride as usize).take(episodes as usize) {
            let (mut obs, mut info) = env.reset_to(index);
            ran += 1;
            loop {
                decisions += 1;
                masked += obs.action_map.data.iter().filter(|&&v| v < 0.5).count() as u64;
                let est = oracle.predict(&obs.primitive, &info.primitive).map_err(|e| anyhow::anyhow!(e))?;
                let w: Waypoint = df.decide(&est, &obs.action_map.data);
                let r = env.step_waypoint(w);
                if r.terminated || r.truncated {
                    let g = env.mapper().geometric().cells();
                    obstacle += g.iter().filter(|&&f| f & OBSTACLE != 0).count() as u64;
                    explored += g.iter().filter(|&&f| f & EXPLORED != 0).count() as u64;
                    successes += u64::from(r.info.primitive.episode_metrics.is_some_and(|m| m.success > 0.0));
                    break;
                }
                (obs, info) = (r.observation, r.info);
            }
        }
        println!(
            "  {}: SR {:.3}; masked waypoints a decision {:.2} of 81; at the episode's end {:.1} % of the explored map cells are obstacles ({} decisions)",
            if noisy { "Redwood depth noise" } else { "clean depth        " },
            successes as f64 / ran.max(1) as f64,
            masked as f64 / decisions.max(1) as f64,
            100.0 * obstacle as f64 / explored.max(1) as f64,
            decisions
        );
    }
    pixel_check(&config, &data)?;
    Ok(())
}

/// Where the noisy frame's extra obstacle points come from: at the start pose of episodes
/// spread over the split, the pixels whose back-projected point is an obstacle (height 0.5-2 m,
/// depth <= 3.1 m) with noise but not without, by the ratio of noisy to clean depth.
fn pixel_check(config: &TrainConfig, data: &sasavan_trainer::data::Dataset) -> anyhow::Result<()> {
    let make = |noisy: bool| -> anyhow::Result<AudioGoalEnv> {
        let mut env_config: EnvConfig = config.env.clone();
        env_config.depth.normalize = false;
        if noisy {
            env_config.depth.noise = Some(sasavan_sim::depth::DepthNoise::default());
        }
        Ok(AudioGoalEnv::with_library(
            data.scenes.clone(),
            data.library.clone(),
            &data.episodes,
            env_config,
            &data.source,
        )?)
    };
    let (mut clean, mut noisy) = (make(false)?, make(true)?);
    let d = &config.env.depth;
    let (w, h) = (d.width as usize, d.height as usize);
    let tan_h = (d.hfov_deg.to_radians() / 2.0).tan();
    let tan_v = tan_h * h as f32 / w as f32;
    let height_of = |row: usize, depth: f32| 1.25 + depth * (1.0 - (2 * row + 1) as f32 / h as f32) * tan_v;
    let is_obstacle =
        |row: usize, depth: f32| depth > 0.0 && depth <= 3.1 && (0.5..2.0).contains(&height_of(row, depth));
    let (mut frames, mut extra, mut ratios, mut zeroed) = (0u64, 0u64, [0u64; 6], 0u64);
    let total = data.episodes.len() as u32;
    for index in (0..total).step_by((total / 100).max(1) as usize).take(100) {
        let (oc, _) = clean.reset_to(index);
        let (on, _) = noisy.reset_to(index);
        frames += 1;
        for r in 0..h {
            for c in 0..w {
                let (a, b) = (oc.depth.data[r * w + c], on.depth.data[r * w + c]);
                zeroed += u64::from(b == 0.0 && a > 0.0 && a < 10.0);
                if is_obstacle(r, b) && !is_obstacle(r, a) {
                    extra += 1;
                    let q = b / a.max(1e-6);
                    let bin = if q < 0.5 {
                        0
                    } else if q < 0.8 {
                        1
                    } else if q < 0.95 {
                        2
                    } else if q < 1.05 {
                        3
                    } else if q < 1.25 {
                        4
                    } else {
                        5
                    };
                    ratios[bin] += 1;
                }
            }
        }
    }
    println!("pixels a frame that are obstacle points only with noise: {:.1} of {} ({} frames); by noisy/clean depth <0.5 {} | 0.5-0.8 {} | 0.8-0.95 {} | 0.95-1.05 {} | 1.05-1.25 {} | >1.25 {}; pixels zeroed a frame {:.1}",
        extra as f64 / frames as f64, w * h, frames, ratios[0], ratios[1], ratios[2], ratios[3], ratios[4], ratios[5], zeroed as f64 / frames as f64);
    Ok(())
}

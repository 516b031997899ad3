//! What AV-WaN's per-primitive-step map work costs: the ego map of a 128 × 128 depth frame, its
//! integration into the geometric and acoustic maps and the planner's graph update (every
//! primitive step), one planner step (a search, every primitive step), and the egocentric crops
//! (once per waypoint). Frames are rendered beforehand, so rendering is not in the numbers.
//!
//! ```text
//! nice cargo bench -p sasavan-sim --bench map_update
//! ```
//!
//! Prints, for each family, the median and the minimum over rounds of the mean time per call,
//! in this thread's CPU time (Linux `/proc/thread-self/schedstat`, which does not count the time
//! the thread waited for a core, so the numbers hold on a loaded machine), or wall-clock time
//! where that file is missing.

use sasavan_sim::agents::{Agent, RandomAgent};
use sasavan_sim::env::{AudioGoalEnv, EpisodeOrder};
use sasavan_sim::episode::generate_episodes;
use sasavan_sim::maps::{EgoMap, EgoProjector, MapPose, Mapper};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::waypoint::{Planner, WaypointEnvConfig};
use sasavan_sim::Scene;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

/// Nanoseconds this thread has run on a CPU, if the kernel says.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// A stopwatch in thread CPU time where available, else wall-clock time.
struct Stopwatch {
    cpu_ns: Option<u64>,
    wall: Instant,
}

impl Stopwatch {
    fn start() -> Stopwatch {
        Stopwatch { cpu_ns: thread_cpu_ns(), wall: Instant::now() }
    }

    fn ns_per(&self, calls: usize) -> f64 {
        let ns = match (self.cpu_ns, thread_cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64,
            _ => self.wall.elapsed().as_nanos() as f64,
        };
        ns / calls as f64
    }
}

const STEPS: usize = 400;
const ROUNDS: usize = 31;
/// Each round repeats the walk, so that it lasts tens of milliseconds: the kernel's thread CPU
/// time advances at scheduler ticks, not per call.
const REPEATS: usize = 2;
const CROPS: usize = 300;

/// (median, minimum) of the per-call means of the rounds, in µs. On a loaded machine the
/// minimum is the least disturbed round.
fn summary(mut values: Vec<f64>) -> String {
    values.sort_by(f64::total_cmp);
    format!("median {:.1} µs, min {:.1} µs", values[values.len() / 2] / 1e3, values[0] / 1e3)
}

fn main() {
    for family in Family::ALL {
        let scene = Arc::new(Scene::from_file(generate_scene(family, Split::Test, 1), "bench").expect("valid"));
        let episodes = generate_episodes(&scene, 8, 3, 0);
        let mut config = WaypointEnvConfig::for_family(family);
        config.env.audio.enabled = false;
        config.env.episode_order = EpisodeOrder::Sequential;
        config.env.max_episode_steps = STEPS as u32 + 1;
        let mut env = AudioGoalEnv::new(vec![scene.clone()], &episodes, config.env.clone(), "bench").expect("valid");
        let mut mapper = Mapper::new(config.maps.clone(), &env.config().depth).expect("valid");
        let mut planner = Planner::new(&config.maps);
        // A random walk without STOP, its frames rendered now.
        let mut agent = RandomAgent::new(5);
        let (mut obs, mut info) = env.reset(Some(1));
        let cell = |node: sasavan_sim::NodeId| scene.nav.nodes()[node.index()].cell;
        mapper.reset(cell(info.pose.node), info.pose.rotation);
        let start = (cell(info.pose.node), info.pose.rotation);
        let mut walk: Vec<(MapPose, Arc<[f32]>)> = Vec::with_capacity(STEPS);
        while walk.len() < STEPS {
            walk.push((mapper.frame().map_pose(cell(info.pose.node), info.pose.rotation), obs.depth.data.clone()));
            let mut action = agent.act(&obs, &info);
            if action == sasavan_sim::Action::Stop {
                action = sasavan_sim::Action::TurnLeft;
            }
            let r = env.step(action);
            (obs, info) = (r.observation, r.info);
        }
        let mut projector = EgoProjector::new(&env.config().depth, config.maps.cell_m);
        let mut ego = EgoMap::default();
        let mut ego_ns = Vec::new();
        let mut update_ns = Vec::new();
        let mut plan_ns = Vec::new();
        let mut crop_ns = Vec::new();
        let mut rng = Pcg32::new(2, 3);
        let stride = config.maps.stride() as i32;
        for _ in 0..ROUNDS {
            let t = Stopwatch::start();
            for _ in 0..REPEATS {
                for (_, frame) in &walk {
                    projector.project(frame, &mut ego);
                    black_box(&ego);
                }
            }
            ego_ns.push(t.ns_per(REPEATS * STEPS));
            let t = Stopwatch::start();
            for _ in 0..REPEATS {
                mapper.reset(start.0, start.1);
                planner.reset();
                for (pose, frame) in &walk {
                    let touched = mapper.update(*pose, frame, 1e-3);
                    planner.update(mapper.geometric(), touched);
                }
            }
            update_ns.push(t.ns_per(REPEATS * STEPS));
            // A waypoint 3 lattice steps ahead and 2 to the right, from every pose of the walk.
            let t = Stopwatch::start();
            for _ in 0..4 * REPEATS {
                for (pose, _) in &walk {
                    black_box(planner.next_action(*pose, pose.cell_at(3, 2, stride), &mut rng));
                }
            }
            plan_ns.push(t.ns_per(4 * REPEATS * STEPS));
            let t = Stopwatch::start();
            for (pose, _) in walk.iter().take(CROPS) {
                black_box(mapper.geometric().egocentric(*pose, config.maps.egocentric_cells));
                black_box(mapper.acoustic().egocentric(*pose, config.maps.acoustic_egocentric_cells, stride as u32));
            }
            crop_ns.push(t.ns_per(CROPS));
        }
        let name = family.name();
        println!("clock: {}", if thread_cpu_ns().is_some() { "thread CPU time" } else { "wall clock" });
        println!("{name:9} ego map of a 128² frame, per primitive step: {}", summary(ego_ns));
        println!(
            "{name:9} map update (ego map, geometric, acoustic, planner graph), per primitive step: {}",
            summary(update_ns)
        );
        println!("{name:9} planner step (search + choice), per primitive step: {}", summary(plan_ns));
        println!("{name:9} egocentric gm + am crops, per waypoint: {}", summary(crop_ns));
    }
}

//! Pins that AV-WaN's per-primitive-step work allocates nothing once built: the ego map of a
//! depth frame, its integration into the geometric and acoustic maps, the planner's graph update
//! and one planner step. A counting global allocator (per thread, so the test harness's own
//! threads do not count) measures it. Native only: the allocator is this binary's.

#![cfg(not(target_arch = "wasm32"))]

use sasavan_sim::env::AudioGoalEnv;
use sasavan_sim::episode::generate_episodes;
use sasavan_sim::maps::Mapper;
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::{generate_scene, Family, Split};
use sasavan_sim::waypoint::{Planner, WaypointEnvConfig};
use sasavan_sim::{Action, Scene};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
// const-initialised thread-local `Cell`, which never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn the_map_update_and_a_planner_step_do_not_allocate() {
    let before = allocations();
    drop(std::hint::black_box(vec![0u8; 16]));
    assert_eq!(allocations(), before + 1, "the counter sees this thread's allocations");
    for family in Family::ALL {
        let scene = Arc::new(Scene::from_file(generate_scene(family, Split::Test, 0), "gen").unwrap());
        let episodes = generate_episodes(&scene, 2, 1, 0);
        let mut config = WaypointEnvConfig::for_family(family);
        config.env.audio.enabled = false;
        let mut env = AudioGoalEnv::new(vec![scene.clone()], &episodes, config.env.clone(), "gen").unwrap();
        let mut mapper = Mapper::new(config.maps.clone(), &env.config().depth).unwrap();
        let mut planner = Planner::new(&config.maps);
        let mut rng = Pcg32::new(0, 1);
        let (mut obs, mut info) = env.reset(Some(0));
        let cell = |node: sasavan_sim::NodeId| scene.nav.nodes()[node.index()].cell;
        mapper.reset(cell(info.pose.node), info.pose.rotation);
        let stride = config.maps.stride() as i32;
        let mut counted = 0;
        for step in 0..60 {
            let pose = mapper.frame().map_pose(cell(info.pose.node), info.pose.rotation);
            let before = allocations();
            let touched = mapper.update(pose, &obs.depth.data, info.intensity);
            planner.update(mapper.geometric(), touched);
            let (action, _) = planner.next_action(pose, pose.cell_at(4, -(step % 5), stride), &mut rng);
            let unreachable = planner.next_action(pose, pose.cell_at(0, 400, stride), &mut rng);
            counted += allocations() - before;
            let _ = unreachable;
            let r = env.step(if action == Action::Stop { Action::TurnLeft } else { action });
            if r.terminated || r.truncated {
                break;
            }
            (obs, info) = (r.observation, r.info);
        }
        assert_eq!(counted, 0, "{}: allocations in the per-step map and planner work", family.name());
    }
}

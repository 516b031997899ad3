//! Pins AV-WaN's maps (spec §4.2) on a hand-built square room: what the ego map of one depth
//! frame marks, that integration into the allocentric map does not depend on the heading a
//! wall is seen from, the egocentric crops, the acoustic map's averaging, and the planner's
//! graph (spec §4.3).

use glam::Vec2;
use sasavan_sim::agent::Action;
use sasavan_sim::depth::{DepthConfig, DepthSensor};
use sasavan_sim::maps::ego::EGO_MAP_CELLS;
use sasavan_sim::maps::{
    AcousticMap, EgoMap, EgoProjector, GeometricMap, MapCell, MapConfig, MapConfigError, MapFrame, MapPose, Mapper,
    EXPLORED, OBSTACLE,
};
use sasavan_sim::rng::Pcg32;
use sasavan_sim::scene_gen::Family;
use sasavan_sim::waypoint::Planner;
use sasavan_sim::{NodeId, Pose, Rotation, Scene};

#[cfg(target_arch = "wasm32")]
use wasm_bindgen_test::wasm_bindgen_test as test;

/// A 4 × 4 m room (x, z in 0..4) with 0.2 m thick, ceiling-high walls on its edges, so the wall
/// faces are 0.1 m inside: from the centre node (2, 2) every wall face is 1.9 m away.
fn square_room() -> Scene {
    let json = r#"{
  "format": "sasavan-scene/1",
  "name": "square-room",
  "family": "test",
  "grid_m": 0.5,
  "ceiling_height_m": 2.5,
  "rooms": [{"name": "main", "kind": "living_room", "min": [0, 0], "max": [4, 4],
             "floor_material": "wood_floor", "ceiling_material": "plaster"}],
  "walls": [
    {"from": [0, 0], "to": [4, 0], "thickness_m": 0.2, "height_m": 2.5, "material": "plaster"},
    {"from": [4, 0], "to": [4, 4], "thickness_m": 0.2, "height_m": 2.5, "material": "plaster"},
    {"from": [4, 4], "to": [0, 4], "thickness_m": 0.2, "height_m": 2.5, "material": "plaster"},
    {"from": [0, 4], "to": [0, 0], "thickness_m": 0.2, "height_m": 2.5, "material": "plaster"}
  ],
  "furniture": []
}"#;
    Scene::from_json(json.as_bytes(), "square-room.json").expect("test scene is valid")
}

fn node_at(scene: &Scene, x: f32, z: f32) -> NodeId {
    scene.nav.node_at(Vec2::new(x, z)).expect("a node there")
}

fn ego_map_at(scene: &Scene, depth: &mut DepthSensor, pose: Pose) -> EgoMap {
    let frame = depth.observe(scene, pose);
    let mut ego = EgoMap::default();
    EgoProjector::new(depth.config(), 0.1).project(&frame, &mut ego);
    ego
}

const FACE_MINUS_Z: Rotation = Rotation::ALL[0];

#[test]
fn the_ego_map_of_a_frame_facing_a_wall_marks_that_walls_cells() {
    let scene = square_room();
    let mut depth = DepthSensor::new(DepthConfig::soundspaces()).unwrap();
    let ego = ego_map_at(&scene, &mut depth, Pose { node: node_at(&scene, 2.0, 2.0), rotation: FACE_MINUS_Z });
    // The wall face is 1.9 m ahead: 19 cells. A 90° view spans ±1.9 m there (±19 cells, clipped
    // to the map's ±15), and the wall is taller than 2 m, so it is an obstacle across the map.
    for right in -15..=15 {
        assert_eq!(ego.at(19, right), OBSTACLE | EXPLORED, "wall cell 19 ahead, {right} right");
        for beyond in 20..=EGO_MAP_CELLS as i32 {
            assert_eq!(ego.at(beyond, right), 0, "behind the wall: {beyond} ahead, {right} right");
        }
    }
    // The floor enters the 90° view 1.25 m ahead (the camera is 1.25 m up): explored, free.
    for forward in 14..=18 {
        assert_eq!(ego.at(forward, 0), EXPLORED, "floor {forward} cells ahead");
    }
    for forward in 1..=11 {
        assert_eq!(ego.at(forward, 0), 0, "{forward} cells ahead is below the view");
    }
}

#[test]
fn unnormalised_and_normalised_depth_give_the_same_ego_map() {
    let scene = square_room();
    let pose = Pose { node: node_at(&scene, 1.5, 2.5), rotation: Rotation::ALL[3] };
    let mut normalised = DepthSensor::new(DepthConfig::soundspaces()).unwrap();
    let mut metres = DepthSensor::new(DepthConfig { normalize: false, ..DepthConfig::soundspaces() }).unwrap();
    assert_eq!(ego_map_at(&scene, &mut normalised, pose), ego_map_at(&scene, &mut metres, pose));
}

/// The map after looking all around from the room's centre node, starting with `start`.
fn map_after_turning_in_place(scene: &Scene, start: Rotation) -> (Mapper, MapPose) {
    let depth_config = DepthConfig::soundspaces();
    let mut depth = DepthSensor::new(depth_config.clone()).unwrap();
    let mut mapper = Mapper::new(MapConfig::for_family(Family::Apartment), &depth_config).unwrap();
    let node = node_at(scene, 2.0, 2.0);
    let grid_cell = scene.nav.nodes()[node.index()].cell;
    mapper.reset(grid_cell, start);
    let mut rotation = start;
    let mut first = None;
    for _ in 0..4 {
        let pose = mapper.frame().map_pose(grid_cell, rotation);
        first.get_or_insert(pose);
        mapper.update(pose, &depth.observe(scene, Pose { node, rotation }), 0.0);
        rotation = rotation.left();
    }
    (mapper, first.unwrap())
}

#[test]
fn integration_is_consistent_when_the_agent_turns_in_place() {
    let scene = square_room();
    let (mapper, pose) = map_after_turning_in_place(&scene, FACE_MINUS_Z);
    let map = mapper.geometric();
    assert_eq!(pose.cell, MapCell::new(250, 250), "the start node is the map centre");
    // The room is square and the agent at its centre: seen from four headings, the four walls
    // land 19 cells away in every direction, so the map is symmetric under a quarter turn about
    // the agent's cell.
    let c = pose.cell;
    for dr in -25..=25 {
        for dc in -25..=25 {
            let here = map.flags(MapCell::new(c.col + dc, c.row + dr));
            let turned = map.flags(MapCell::new(c.col - dr, c.row + dc));
            assert_eq!(here, turned, "cell ({dc}, {dr}) vs its quarter turn");
        }
    }
    for k in -15..=15 {
        for wall in [MapCell::new(c.col + k, c.row - 19), MapCell::new(c.col + 19, c.row + k)] {
            assert!(map.is_blocked(wall), "wall at {wall:?}");
        }
    }
    // Which heading the episode started with only turns the map.
    let (other, other_pose) = map_after_turning_in_place(&scene, Rotation::ALL[3]);
    assert_eq!(other_pose.cell, pose.cell);
    assert_eq!(other.geometric().cells(), map.cells(), "a symmetric room gives the same map from any start");
}

#[test]
fn a_wall_seen_before_and_after_a_forward_move_stays_in_the_same_cells() {
    let scene = square_room();
    let depth_config = DepthConfig::soundspaces();
    let mut depth = DepthSensor::new(depth_config.clone()).unwrap();
    let config = MapConfig::for_family(Family::Apartment);
    let (a, b) = (node_at(&scene, 2.0, 2.0), node_at(&scene, 2.0, 1.5));
    let frame = MapFrame::new(&config, scene.nav.nodes()[a.index()].cell, FACE_MINUS_Z);
    let mut far = GeometricMap::new(config.internal_cells);
    let mut near = GeometricMap::new(config.internal_cells);
    let pose_a = frame.map_pose(scene.nav.nodes()[a.index()].cell, FACE_MINUS_Z);
    let pose_b = frame.map_pose(scene.nav.nodes()[b.index()].cell, FACE_MINUS_Z);
    assert_eq!(pose_b.cell, MapCell::new(250, 245), "one forward move is one lattice step (5 cells) up");
    far.integrate(pose_a, &ego_map_at(&scene, &mut depth, Pose { node: a, rotation: FACE_MINUS_Z }));
    near.integrate(pose_b, &ego_map_at(&scene, &mut depth, Pose { node: b, rotation: FACE_MINUS_Z }));
    for k in -15..=15 {
        let wall = MapCell::new(250 + k, 250 - 19);
        assert!(far.is_blocked(wall) && near.is_blocked(wall), "wall cell {wall:?}");
    }
    assert!(!near.is_blocked(MapCell::new(250, 250 - 18)) && !near.is_blocked(MapCell::new(250, 250 - 20)));
}

#[test]
fn the_egocentric_geometric_map_puts_the_agent_at_its_centre_facing_up() {
    let scene = square_room();
    let (mapper, pose) = map_after_turning_in_place(&scene, FACE_MINUS_Z);
    let side = mapper.config().egocentric_cells;
    // Facing +X (a quarter turn right of the start): the wall at +19 columns is now ahead.
    let facing_right = MapPose { cell: pose.cell, heading: pose.heading.right() };
    let crop = mapper.geometric().egocentric(facing_right, side);
    assert_eq!(crop.len(), (side * side * 2) as usize);
    let at = |row: u32, col: u32, channel: u32| crop[((row * side + col) * 2 + channel) as usize];
    let centre = side / 2;
    assert_eq!((at(centre - 19, centre, 0), at(centre - 19, centre, 1)), (1.0, 1.0), "wall 19 cells ahead");
    assert_eq!((at(centre - 16, centre, 0), at(centre - 16, centre, 1)), (0.0, 1.0), "floor ahead");
    assert_eq!(at(centre, centre + 19, 0), 1.0, "the wall behind the start heading is now to the right");
    // Far outside the internal map the crop is zero.
    let corner = MapPose { cell: MapCell::new(0, 0), heading: pose.heading };
    assert!(mapper.geometric().egocentric(corner, side)[..(side * 2) as usize].iter().all(|&v| v == 0.0));
}

#[test]
fn the_acoustic_map_sets_a_cell_on_the_first_visit_and_averages_later_ones() {
    let mut map = AcousticMap::new(100);
    map.record(50, 50, 0.0);
    map.record(50, 50, 0.8);
    assert_eq!(map.value(50, 50), 0.4, "a first visit that heard silence still counts as visited");
    map.record(51, 50, 0.8);
    map.record(51, 50, 0.4);
    assert_eq!(map.value(51, 50), 0.6);
    map.record(-1, 200, 5.0);
    assert_eq!(map.values().iter().filter(|&&v| v != 0.0).count(), 2, "outside the map is dropped");
    // Crops are in the agent's frame: facing left (a quarter turn), the cell to the start
    // heading's right is behind the agent.
    let pose = MapPose { cell: MapCell::new(250, 250), heading: Rotation::ALL[1] };
    let crop = map.egocentric(pose, 20, 5);
    assert_eq!(crop[10 * 20 + 10], 0.4, "the agent's own node at (10, 10)");
    assert_eq!(crop[11 * 20 + 10], 0.6, "one node behind");
    map.clear();
    assert!(map.values().iter().all(|&v| v == 0.0));
}

#[test]
fn bad_map_configs_are_errors_naming_the_field() {
    let good = MapConfig::for_family(Family::House);
    assert_eq!(good.validate(), Ok(()));
    assert_eq!((good.stride(), good.lattice_nodes()), (10, 120));
    let apartment = MapConfig::for_family(Family::Apartment);
    assert_eq!((apartment.stride(), apartment.lattice_nodes()), (5, 100));
    let cases = [
        (MapConfig { lattice_m: 0.25, ..good.clone() }, "lattice_m"),
        (MapConfig { cell_m: f32::NAN, ..good.clone() }, "cell_m"),
        (MapConfig { internal_cells: 0, ..good.clone() }, "internal_cells"),
        (MapConfig { internal_cells: 1210, ..good.clone() }, "internal_cells"),
        (MapConfig { egocentric_cells: 5000, ..good.clone() }, "egocentric_cells"),
    ];
    for (config, field) in cases {
        let error = config.validate().expect_err(field);
        assert!(error.to_string().contains(field), "{error}");
    }
    let error = MapConfig { lattice_m: 0.25, ..good }.validate().unwrap_err();
    assert!(matches!(error, MapConfigError::LatticeSpacing { .. }));
}

/// A map of the apartment family's size with the cells of `blocked` marked as seen walls.
fn map_with_walls(blocked: &[MapCell]) -> (GeometricMap, Planner) {
    let config = MapConfig::for_family(Family::Apartment);
    let mut map = GeometricMap::new(config.internal_cells);
    // One seen wall cell, placed at each blocked cell by an agent right behind it facing up.
    let mut one = [0u8; EGO_MAP_CELLS * EGO_MAP_CELLS];
    one[(EGO_MAP_CELLS - 1) * EGO_MAP_CELLS + EGO_MAP_CELLS / 2] = OBSTACLE | EXPLORED;
    let ego = EgoMap::from_cells(&one).expect("31 × 31 cells");
    let mut planner = Planner::new(&config);
    for &cell in blocked {
        let pose = MapPose { cell: MapCell::new(cell.col, cell.row + 1), heading: Rotation::ALL[0] };
        let touched = map.integrate(pose, &ego);
        planner.update(&map, touched);
    }
    (map, planner)
}

#[test]
fn the_planner_goes_straight_on_an_empty_map_and_turns_towards_a_side_waypoint() {
    let (_, mut planner) = map_with_walls(&[]);
    let mut rng = Pcg32::new(1, 2);
    let pose = MapPose { cell: MapCell::new(250, 250), heading: Rotation::ALL[0] };
    let ahead = MapCell::new(250, 250 - 15);
    assert_eq!(planner.next_action(pose, ahead, &mut rng), (Action::MoveForward, true));
    assert_eq!(planner.hops(planner.node_of(pose.cell), planner.node_of(ahead)), Some(3));
    let right = MapCell::new(250 + 10, 250);
    assert_eq!(planner.next_action(pose, right, &mut rng), (Action::TurnRight, true));
    let left = MapCell::new(250 - 10, 250);
    assert_eq!(planner.next_action(pose, left, &mut rng), (Action::TurnLeft, true));
    let behind = MapCell::new(250, 250 + 5);
    let (turn, has_path) = planner.next_action(pose, behind, &mut rng);
    assert!(has_path && matches!(turn, Action::TurnLeft | Action::TurnRight));
}

#[test]
fn a_seen_wall_removes_nodes_and_edges_and_a_collision_cuts_the_edge_ahead() {
    // A wall across the column just ahead of (250, 250): cells (245..=255, 247).
    let wall: Vec<MapCell> = (245..=255).map(|col| MapCell::new(col, 247)).collect();
    let (map, mut planner) = map_with_walls(&wall);
    assert!(map.is_blocked(MapCell::new(250, 247)));
    let start = planner.node_of(MapCell::new(250, 250));
    let ahead = planner.node_of(MapCell::new(250, 245));
    assert!(planner.has_node(ahead), "the node beyond the wall is free");
    assert_eq!(planner.neighbour(start, Rotation::ALL[0]), None, "the edge through the wall is gone");
    // Around the wall, which cuts the edges up from columns 245, 250 and 255: 2 left, 1 up, 2 right.
    assert_eq!(planner.hops(start, ahead), Some(2 + 1 + 2));
    // A node on a seen wall is out of the graph.
    let (_, mut on_wall) = map_with_walls(&[MapCell::new(250, 240)]);
    assert!(!on_wall.has_node(MapCell::new(50, 48)));
    assert_eq!(on_wall.hops(start, MapCell::new(50, 48)), None);
    // A collision removes the edge ahead only; a reset restores everything.
    let (_, mut open) = map_with_walls(&[]);
    open.cut_edge(start, Rotation::ALL[0]);
    assert_eq!(open.neighbour(start, Rotation::ALL[0]), None);
    assert_eq!(open.neighbour(ahead, Rotation::ALL[2]), None, "edges are undirected");
    assert_eq!(open.hops(start, ahead), Some(3));
    let pose = MapPose { cell: MapCell::new(250, 250), heading: Rotation::ALL[0] };
    let mut rng = Pcg32::new(3, 4);
    let removed_target = MapCell::new(250, 240);
    let mut seen = Vec::new();
    for _ in 0..30 {
        // No path (the target is on a wall): a random F, L or R.
        let (action, has_path) = on_wall.next_action(pose, removed_target, &mut rng);
        assert!(!has_path && action != Action::Stop);
        if !seen.contains(&action) {
            seen.push(action);
        }
    }
    assert_eq!(seen.len(), 3, "forward, left and right all drawn: {seen:?}");
    on_wall.cut_edge(start, Rotation::ALL[0]);
    for _ in 0..30 {
        // ... but never forward into a missing edge.
        let (action, has_path) = on_wall.next_action(pose, removed_target, &mut rng);
        assert!(!has_path && matches!(action, Action::TurnLeft | Action::TurnRight), "{action:?}");
    }
    open.reset();
    assert_eq!(open.hops(start, ahead), Some(1));
}

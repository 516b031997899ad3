//! Procedural scenes: the `apartment` family (Replica-scale, 0.5 m grid) and the `house` family
//! (Matterport3D-scale, 1.0 m grid), with SoundSpaces' split sizes.
//!
//! A scene is a pure function of (family, split, index): its seed is a hash of the scene name,
//! and the generator draws only from [`Pcg32`] and uses plain `f32` arithmetic and `libm`, so
//! the files committed under `scenes/` are reproduced byte for byte on every target.
//!
//! Layouts are built on the navigation grid, which makes connectivity a matter of construction
//! rather than luck: every wall centre line is a grid line, room sizes are whole grid cells, and
//! every door is centred on a grid node, so the node in a door opening keeps the agent's
//! clearance and the graph passes through every door. Furniture is placed piece by piece
//! against the walls; a piece is kept only if the room's navigable floor stays connected (the
//! room's graph loses exactly the nodes the piece covers and keeps enough of them).

use crate::agent::AGENT_RADIUS_M;
use crate::digest::Fnv1a;
use crate::geom::OrientedRect;
use crate::nav::NavGraph;
use crate::rng::Pcg32;
use crate::scene::{
    DoorSpec, FurnitureSpec, MaterialId, Room, RoomKind, RoomSpec, Scene, SceneFile, Solid, SolidSource, WallSpec,
    SCENE_FORMAT,
};
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

/// A scene family: a scale of building and its navigation grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Replica-scale: 1–4 rooms, about 47 m², 0.5 m grid.
    Apartment,
    /// Matterport3D-scale: 6–20 rooms along corridors, about 500 m², 1.0 m grid.
    House,
}

impl Family {
    pub const ALL: [Family; 2] = [Family::Apartment, Family::House];

    pub fn name(self) -> &'static str {
        match self {
            Family::Apartment => "apartment",
            Family::House => "house",
        }
    }

    /// Navigation grid spacing (SoundSpaces: 0.5 m on Replica, 1.0 m on MP3D).
    pub fn grid_m(self) -> f32 {
        match self {
            Family::Apartment => 0.5,
            Family::House => 1.0,
        }
    }

    /// Number of scenes per split, in [`Split::ALL`] order (the paper's 9/4/5 and 57/10/12).
    pub fn scene_counts(self) -> [(Split, u32); 3] {
        match self {
            Family::Apartment => [(Split::Train, 9), (Split::Val, 4), (Split::Test, 5)],
            Family::House => [(Split::Train, 57), (Split::Val, 10), (Split::Test, 12)],
        }
    }

    pub fn scene_count(self, split: Split) -> u32 {
        self.scene_counts().iter().find(|(s, _)| *s == split).map_or(0, |&(_, n)| n)
    }

    /// The mean floor area the family aims at (Replica 47.24 m², MP3D 517.34 m² in the paper).
    pub fn target_mean_area_m2(self) -> f32 {
        match self {
            Family::Apartment => 47.0,
            Family::House => 500.0,
        }
    }

    /// Inclusive range of room counts (corridors included).
    pub fn room_count_range(self) -> (u32, u32) {
        match self {
            Family::Apartment => (1, 4),
            Family::House => (6, 20),
        }
    }

    /// Door opening width range, metres (both ends are used; doors centre on a grid node).
    fn door_width_m(self) -> (f32, f32) {
        match self {
            Family::Apartment => (0.9, 1.0),
            Family::House => (1.0, 1.2),
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a family or split.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} \"{got}\" (expected one of: {expected})")]
pub struct ParseNameError {
    pub what: &'static str,
    pub got: String,
    pub expected: String,
}

impl FromStr for Family {
    type Err = ParseNameError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Family::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| ParseNameError {
            what: "family",
            got: s.to_string(),
            expected: Family::ALL.map(Family::name).join(", "),
        })
    }
}

/// A dataset split.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    Train,
    Val,
    Test,
}

impl Split {
    pub const ALL: [Split; 3] = [Split::Train, Split::Val, Split::Test];

    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Split {
    type Err = ParseNameError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Split::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| ParseNameError {
            what: "split",
            got: s.to_string(),
            expected: Split::ALL.map(Split::name).join(", "),
        })
    }
}

/// `{family}-{split}-{index:02}`, e.g. `apartment-test-03`.
pub fn scene_name(family: Family, split: Split, index: u32) -> String {
    format!("{}-{}-{index:02}", family.name(), split.name())
}

/// Generates one scene. Always returns a scene that [`Scene::from_file`] accepts.
pub fn generate_scene(family: Family, split: Split, index: u32) -> SceneFile {
    let name = scene_name(family, split, index);
    let mut root = Pcg32::new(Fnv1a::of(name.as_bytes()), RNG_STREAM);
    for attempt in 0..MAX_ATTEMPTS {
        let mut rng = root.fork(u64::from(attempt));
        if let Some(file) = try_generate(family, &name, &mut rng) {
            return file;
        }
    }
    fallback_scene(family, &name)
}

/// Every scene of a family, split by split in [`Split::ALL`] order.
pub fn generate_family(family: Family) -> Vec<(Split, SceneFile)> {
    let mut out = Vec::new();
    for (split, count) in family.scene_counts() {
        for index in 0..count {
            out.push((split, generate_scene(family, split, index)));
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Constants

const RNG_STREAM: u64 = 0x5ca5_5ce7e;
/// Layout attempts before giving up (a layout is rejected when, e.g., its rooms cannot all be
/// joined by doors or its room count is out of range). In practice a few suffice.
const MAX_ATTEMPTS: u32 = 64;
const EXTERIOR_THICKNESS_M: f32 = 0.2;
const INTERIOR_THICKNESS_M: f32 = 0.1;
/// Gap between furniture and the wall surface behind it.
const WALL_GAP_M: f32 = 0.02;
/// Gap between two pieces of furniture.
const PIECE_GAP_M: f32 = 0.05;
/// Minimum distance from a door opening's edge to the end of its wall (a perpendicular wall).
const DOOR_END_MARGIN_M: f32 = 0.2;
/// Furniture keeps this clear zone in front of (and behind) every door.
const DOOR_CLEAR_DEPTH_M: f32 = 1.0;
const DOOR_CLEAR_SIDE_M: f32 = 0.1;
/// Free-standing tables keep this walkway to the walls.
const CENTRE_WALKWAY_M: f32 = 0.6;
/// A room keeps at least this share of its unfurnished navigable nodes.
const MIN_NODE_SHARE: f32 = 0.4;

// ---------------------------------------------------------------------------------------------
// Small helpers

/// Rounds to the centimetre so that serde prints short decimals (`2.45`, not `2.4500002`).
fn cm(v: f32) -> f32 {
    let r = libm::roundf(v * 100.0) / 100.0;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// Rounds to a multiple of `step` metres, then to the centimetre.
fn snap(v: f32, step: f32) -> f32 {
    cm(libm::roundf(v / step) * step)
}

/// A uniform draw in `[lo, hi]` snapped to `step`.
fn draw(rng: &mut Pcg32, (lo, hi): (f32, f32), step: f32) -> f32 {
    if hi <= lo {
        return snap(lo, step);
    }
    snap(rng.range_f32(lo, hi), step)
}

/// A room rectangle in grid cells (one cell = `grid_m`), measured to the wall centre lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CellRect {
    x0: i32,
    z0: i32,
    x1: i32,
    z1: i32,
}

impl CellRect {
    fn new(x0: i32, z0: i32, x1: i32, z1: i32) -> Self {
        CellRect { x0, z0, x1, z1 }
    }
    fn width(&self) -> i32 {
        self.x1 - self.x0
    }
    fn depth(&self) -> i32 {
        self.z1 - self.z0
    }
    fn area(&self) -> i32 {
        self.width() * self.depth()
    }
}

/// Rooms as cell rectangles tiling a rectangular footprint, with their kinds.
struct Layout {
    width_cells: i32,
    depth_cells: i32,
    rects: Vec<CellRect>,
    kinds: Vec<RoomKind>,
    /// The living room also holds a kitchenette (small apartments without a kitchen).
    kitchenette_in_living: bool,
    /// The living room also holds a bed (studios).
    bed_in_living: bool,
}

// ---------------------------------------------------------------------------------------------
// Apartment layouts: binary space partition of a rectangle.

fn apartment_layout(rng: &mut Pcg32) -> Option<Layout> {
    let grid = Family::Apartment.grid_m();
    let area_m2 = rng.range_f32(30.0, 65.0);
    let aspect = rng.range_f32(1.0, 1.8);
    let width_m = libm::sqrtf(area_m2 * aspect);
    let width_cells = (libm::roundf(width_m / grid) as i32).max(8);
    let depth_cells = (libm::roundf(area_m2 / (width_cells as f32 * grid * grid)) as i32).max(8);
    let room_count = match rng.below(20) {
        0..=2 => 1,
        3..=7 => 2,
        8..=13 => 3,
        _ => 4,
    };
    // Rooms are at least 2.5 m each way (the bathroom slice 2 m), so every shared wall can hold
    // a door and a bed fits in a bedroom.
    let min_cells = 5;
    let bath_cells = 4;
    let splittable = |r: &CellRect| r.width().max(r.depth()) >= 2 * min_cells;
    let mut rects = vec![CellRect::new(0, 0, width_cells, depth_cells)];
    let mut bathroom: Option<CellRect> = None;
    while rects.len() < room_count {
        let last_of_three_or_more = room_count >= 3 && rects.len() == room_count - 1;
        let pick = if last_of_three_or_more {
            // The bathroom: a 2–2.5 m slice off the splittable room with the shortest side.
            (0..rects.len())
                .filter(|&i| splittable(&rects[i]))
                .min_by_key(|&i| (rects[i].width().min(rects[i].depth()), std::cmp::Reverse(rects[i].area()), i))
        } else {
            let mut order: Vec<usize> = (0..rects.len()).collect();
            order.sort_by_key(|&i| (std::cmp::Reverse(rects[i].area()), i));
            order.into_iter().find(|&i| splittable(&rects[i]))
        };
        let Some(pick) = pick else {
            break;
        };
        let r = rects[pick];
        let along_x = r.width() >= r.depth();
        let span = if along_x { r.width() } else { r.depth() };
        let (cut, small_first) = if last_of_three_or_more {
            let slice = bath_cells + rng.below(2) as i32;
            if rng.chance(0.5) {
                (slice, true)
            } else {
                (span - slice, false)
            }
        } else {
            ((libm::roundf(span as f32 * rng.range_f32(0.3, 0.7)) as i32).clamp(min_cells, span - min_cells), false)
        };
        let (a, b) = if along_x {
            (CellRect::new(r.x0, r.z0, r.x0 + cut, r.z1), CellRect::new(r.x0 + cut, r.z0, r.x1, r.z1))
        } else {
            (CellRect::new(r.x0, r.z0, r.x1, r.z0 + cut), CellRect::new(r.x0, r.z0 + cut, r.x1, r.z1))
        };
        if last_of_three_or_more {
            bathroom = Some(if small_first { a } else { b });
        }
        rects[pick] = a;
        rects.push(b);
    }
    rects.sort_by_key(|r| (r.z0, r.x0));

    // Kinds by size: the largest room is the living room; with three or more rooms the slice
    // cut last is the bathroom.
    let mut by_area: Vec<usize> = (0..rects.len()).filter(|&i| Some(rects[i]) != bathroom).collect();
    by_area.sort_by_key(|&i| (std::cmp::Reverse(rects[i].area()), i));
    let mut kinds = vec![RoomKind::Other; rects.len()];
    for (i, r) in rects.iter().enumerate() {
        if Some(*r) == bathroom {
            kinds[i] = RoomKind::Bathroom;
        }
    }
    let mut kitchenette_in_living = true;
    let mut bed_in_living = false;
    match by_area.len() {
        0 => return None,
        1 => {
            let kind = *rng.choose(&[RoomKind::LivingRoom, RoomKind::LivingRoom, RoomKind::Office])?;
            kinds[by_area[0]] = kind;
            // A studio, unless it is an office (Replica has several) or there is a bathroom.
            bed_in_living = kind == RoomKind::LivingRoom && bathroom.is_none();
            kitchenette_in_living = kind == RoomKind::LivingRoom;
        }
        _ => {
            kinds[by_area[0]] = RoomKind::LivingRoom;
            kinds[by_area[1]] = if rng.chance(0.8) { RoomKind::Bedroom } else { RoomKind::Office };
            if let Some(&third) = by_area.get(2) {
                kinds[third] = match rng.below(20) {
                    0..=11 => RoomKind::Kitchen,
                    12..=16 => RoomKind::Bedroom,
                    _ => RoomKind::Office,
                };
                kitchenette_in_living = kinds[third] != RoomKind::Kitchen;
            }
        }
    }
    Some(Layout { width_cells, depth_cells, rects, kinds, kitchenette_in_living, bed_in_living })
}

// ---------------------------------------------------------------------------------------------
// House layouts: a corridor spine, optional branch corridors, rows of rooms along them and
// blocks of rooms at the spine's ends.

struct HouseBuilder {
    rects: Vec<CellRect>,
    corridors: Vec<usize>,
    /// Target area of an ordinary room, cells.
    room_area_cells: f32,
}

impl HouseBuilder {
    /// Splits a row `[x0, x1] × [z0, z1]` into rooms side by side along x.
    fn row(&mut self, rng: &mut Pcg32, x0: i32, x1: i32, z0: i32, z1: i32) {
        let depth = (z1 - z0) as f32;
        let mut x = x0;
        while x < x1 {
            let remaining = x1 - x;
            let mut w = libm::roundf(self.room_area_cells / depth * rng.range_f32(0.7, 1.3)) as i32;
            w = w.clamp(3, 12);
            if remaining - w < 3 {
                w = remaining;
            }
            self.rects.push(CellRect::new(x, z0, x + w, z1));
            x += w;
        }
    }

    /// A strip beside the spine: one row, or a front row on the corridor and a back row behind it
    /// (reached through its neighbours). `corridor_at_max_z` says which side touches the spine.
    fn strip(&mut self, rng: &mut Pcg32, x0: i32, x1: i32, z0: i32, z1: i32, corridor_at_max_z: bool) {
        let depth = z1 - z0;
        if depth >= 7 && (depth >= 10 || rng.chance(0.75)) {
            let front = rng.range_u32(3, (depth - 3).min(5) as u32) as i32;
            if corridor_at_max_z {
                self.row(rng, x0, x1, z1 - front, z1);
                self.row(rng, x0, x1, z0, z1 - front);
            } else {
                self.row(rng, x0, x1, z0, z0 + front);
                self.row(rng, x0, x1, z0 + front, z1);
            }
        } else {
            self.row(rng, x0, x1, z0, z1);
        }
    }

    /// A strip with an optional branch corridor running across it.
    fn strip_with_branch(&mut self, rng: &mut Pcg32, x0: i32, x1: i32, z0: i32, z1: i32, corridor_at_max_z: bool) {
        let depth = z1 - z0;
        if depth >= 7 && x1 - x0 >= 16 && rng.chance(0.45) {
            let bx = rng.range_u32((x0 + 5) as u32, (x1 - 7) as u32) as i32;
            self.corridors.push(self.rects.len());
            self.rects.push(CellRect::new(bx, z0, bx + 2, z1));
            self.strip(rng, x0, bx, z0, z1, corridor_at_max_z);
            self.strip(rng, bx + 2, x1, z0, z1, corridor_at_max_z);
        } else {
            self.strip(rng, x0, x1, z0, z1, corridor_at_max_z);
        }
    }

    /// A block of full-depth rooms at an end of the spine, stacked along z. No room boundary
    /// cuts the spine's end wall, so the room there can open onto the corridor.
    fn end_block(&mut self, rng: &mut Pcg32, x0: i32, x1: i32, depth: i32, spine_z0: i32) {
        let count = libm::roundf(((x1 - x0) * depth) as f32 / self.room_area_cells).clamp(1.0, 4.0) as i32;
        let mut cuts: Vec<i32> = Vec::new();
        for k in 1..count {
            let mut z = libm::roundf(depth as f32 * k as f32 / count as f32 + rng.range_f32(-1.5, 1.5)) as i32;
            if z > spine_z0 && z < spine_z0 + 2 {
                z = if rng.chance(0.5) { spine_z0 } else { spine_z0 + 2 };
            }
            let prev = cuts.last().copied().unwrap_or(0);
            if z - prev >= 3 && depth - z >= 3 {
                cuts.push(z);
            }
        }
        let mut z = 0;
        for cut in cuts.into_iter().chain([depth]) {
            self.rects.push(CellRect::new(x0, z, x1, cut));
            z = cut;
        }
    }
}

fn house_layout(rng: &mut Pcg32) -> Option<Layout> {
    let area_m2 = rng.range_f32(300.0, 700.0);
    let aspect = rng.range_f32(1.2, 2.0);
    let width_cells = libm::roundf(libm::sqrtf(area_m2 * aspect)) as i32;
    let depth_cells = libm::roundf(area_m2 / width_cells as f32) as i32;
    let west = if rng.chance(0.6) { rng.range_u32(5, 8) as i32 } else { 0 };
    let east = if rng.chance(0.4) { rng.range_u32(5, 8) as i32 } else { 0 };
    // The spine needs length, and each side of it a strip of at least 3 m.
    if width_cells - west - east < 10 || depth_cells < 8 {
        return None;
    }
    let north_depth = libm::roundf((depth_cells - 2) as f32 * rng.range_f32(0.35, 0.65)) as i32;
    let north_depth = north_depth.clamp(3, depth_cells - 5);
    let spine_z0 = north_depth;
    let target_rooms = rng.range_u32(8, 17) as f32;
    let mut b = HouseBuilder {
        rects: Vec::new(),
        corridors: Vec::new(),
        room_area_cells: (width_cells * depth_cells) as f32 / target_rooms,
    };
    b.corridors.push(0);
    b.rects.push(CellRect::new(west, spine_z0, width_cells - east, spine_z0 + 2));
    b.strip_with_branch(rng, west, width_cells - east, 0, spine_z0, true);
    b.strip_with_branch(rng, west, width_cells - east, spine_z0 + 2, depth_cells, false);
    if west > 0 {
        b.end_block(rng, 0, west, depth_cells, spine_z0);
    }
    if east > 0 {
        b.end_block(rng, width_cells - east, width_cells, depth_cells, spine_z0);
    }
    // Bathrooms: 3 m slices cut off the end of long, narrow rooms (an en-suite or a bathroom
    // off a bedroom or hall), about one per five rooms.
    let wanted = ((b.rects.len() - b.corridors.len()) / 5).max(1);
    let mut long_rooms: Vec<usize> = (0..b.rects.len()).filter(|i| !b.corridors.contains(i)).collect();
    long_rooms.sort_by_key(|&i| (std::cmp::Reverse(b.rects[i].width().max(b.rects[i].depth())), i));
    let mut bathrooms = Vec::new();
    for i in long_rooms {
        let r = b.rects[i];
        let (short, long) = (r.width().min(r.depth()), r.width().max(r.depth()));
        if bathrooms.len() >= wanted || short > 5 || long < 7 {
            continue;
        }
        let slice = 3;
        let low_end = rng.chance(0.5);
        let (rest, bath) = match (r.width() > r.depth(), low_end) {
            (true, true) => {
                (CellRect::new(r.x0 + slice, r.z0, r.x1, r.z1), CellRect::new(r.x0, r.z0, r.x0 + slice, r.z1))
            }
            (true, false) => {
                (CellRect::new(r.x0, r.z0, r.x1 - slice, r.z1), CellRect::new(r.x1 - slice, r.z0, r.x1, r.z1))
            }
            (false, true) => {
                (CellRect::new(r.x0, r.z0 + slice, r.x1, r.z1), CellRect::new(r.x0, r.z0, r.x1, r.z0 + slice))
            }
            (false, false) => {
                (CellRect::new(r.x0, r.z0, r.x1, r.z1 - slice), CellRect::new(r.x0, r.z1 - slice, r.x1, r.z1))
            }
        };
        b.rects[i] = rest;
        bathrooms.push(b.rects.len());
        b.rects.push(bath);
    }
    let (lo, hi) = Family::House.room_count_range();
    let n = b.rects.len() as u32;
    if n < lo || n > hi {
        return None;
    }

    // Kinds: corridors and bathrooms are fixed; among the other rooms the largest is the living
    // room, the smallest are service rooms, and the rest are mostly bedrooms.
    let mut kinds = vec![RoomKind::Other; b.rects.len()];
    for &c in &b.corridors {
        kinds[c] = RoomKind::Corridor;
    }
    for &c in &bathrooms {
        kinds[c] = RoomKind::Bathroom;
    }
    let mut by_area: Vec<usize> = (0..b.rects.len()).filter(|&i| kinds[i] == RoomKind::Other).collect();
    by_area.sort_by_key(|&i| (std::cmp::Reverse(b.rects[i].area()), i));
    let rooms = by_area.len() + bathrooms.len();
    let mut small = by_area.iter().rev().copied();
    if bathrooms.is_empty() {
        if let Some(i) = small.next() {
            kinds[i] = RoomKind::Bathroom;
        }
    }
    if rooms >= 8 && rng.chance(0.6) {
        if let Some(i) = small.next() {
            kinds[i] = RoomKind::Laundry;
        }
    }
    if rooms >= 10 && rng.chance(0.5) {
        if let Some(i) = small.next() {
            kinds[i] = RoomKind::Storage;
        }
    }
    let mut big: Vec<usize> = by_area.iter().copied().filter(|&i| kinds[i] == RoomKind::Other).collect();
    let mut fixed = vec![RoomKind::LivingRoom, RoomKind::Kitchen];
    if rooms >= 7 {
        fixed.push(RoomKind::DiningRoom);
    }
    if !big.is_empty() {
        kinds[big.remove(0)] = RoomKind::LivingRoom;
    }
    // The kitchen and dining room are among the larger remaining rooms, not always the largest.
    for kind in fixed.into_iter().skip(1) {
        if big.is_empty() {
            break;
        }
        let k = rng.below(big.len().min(3) as u32) as usize;
        kinds[big.remove(k)] = kind;
    }
    for i in big {
        kinds[i] = match rng.below(20) {
            0..=12 => RoomKind::Bedroom,
            13..=16 => RoomKind::Office,
            17 => RoomKind::LivingRoom,
            18 => RoomKind::Hall,
            _ => RoomKind::Other,
        };
    }

    // Stable, readable order: by position.
    let mut order: Vec<usize> = (0..b.rects.len()).collect();
    order.sort_by_key(|&i| (b.rects[i].z0, b.rects[i].x0));
    let rects = order.iter().map(|&i| b.rects[i]).collect();
    let kinds = order.iter().map(|&i| kinds[i]).collect();
    Some(Layout { width_cells, depth_cells, rects, kinds, kitchenette_in_living: false, bed_in_living: false })
}

// ---------------------------------------------------------------------------------------------
// Walls and doors

/// A maximal wall segment on one grid line with the same room on each side.
#[derive(Clone, Debug)]
struct WallRun {
    /// Along x (at z = `line`) or along z (at x = `line`).
    along_x: bool,
    line: i32,
    /// Start and end along the line, cells.
    a: i32,
    b: i32,
    /// Room on the low-coordinate side and on the high-coordinate side of the line.
    low: Option<usize>,
    high: Option<usize>,
}

impl WallRun {
    fn is_exterior(&self) -> bool {
        self.low.is_none() || self.high.is_none()
    }
}

/// One side of a room rectangle lying on a grid line.
#[derive(Clone, Copy, Debug)]
struct RoomEdge {
    /// Start and end along the line, cells.
    a: i32,
    b: i32,
    room: usize,
    /// The room lies on the line's high-coordinate side.
    room_on_high_side: bool,
}

/// Splits all room edges into runs so that each shared wall between two rooms is one run.
fn wall_runs(rects: &[CellRect]) -> Vec<WallRun> {
    // (along_x, line) → the room edges on that line.
    let mut lines: BTreeMap<(bool, i32), Vec<RoomEdge>> = BTreeMap::new();
    for (room, r) in rects.iter().enumerate() {
        let edge = |a, b, room_on_high_side| RoomEdge { a, b, room, room_on_high_side };
        lines.entry((true, r.z0)).or_default().push(edge(r.x0, r.x1, true));
        lines.entry((true, r.z1)).or_default().push(edge(r.x0, r.x1, false));
        lines.entry((false, r.x0)).or_default().push(edge(r.z0, r.z1, true));
        lines.entry((false, r.x1)).or_default().push(edge(r.z0, r.z1, false));
    }
    let mut runs = Vec::new();
    for ((along_x, line), edges) in lines {
        let mut cuts: Vec<i32> = edges.iter().flat_map(|e| [e.a, e.b]).collect();
        cuts.sort_unstable();
        cuts.dedup();
        let mut current: Option<WallRun> = None;
        for pair in cuts.windows(2) {
            let (p, q) = (pair[0], pair[1]);
            let covering =
                |high: bool| edges.iter().find(|e| e.room_on_high_side == high && e.a <= p && q <= e.b).map(|e| e.room);
            let (low, high) = (covering(false), covering(true));
            if low.is_none() && high.is_none() {
                runs.extend(current.take());
                continue;
            }
            match &mut current {
                Some(run) if run.low == low && run.high == high && run.b == p => run.b = q,
                _ => {
                    runs.extend(current.take());
                    current = Some(WallRun { along_x, line, a: p, b: q, low, high });
                }
            }
        }
        runs.extend(current);
    }
    runs
}

/// A door planned on a run: centre offset from the run start in cells, opening size in metres.
#[derive(Clone, Copy, Debug)]
struct DoorPlan {
    center_cells: i32,
    width_m: f32,
    height_m: f32,
}

/// Disjoint-set forest for the spanning tree of doors.
struct UnionFind(Vec<usize>);

impl UnionFind {
    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    fn union(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        self.0[ra] = rb;
        true
    }
}

/// How much a room kind prefers not to be a passage (doors are first given to cheap pairs).
fn passage_cost(kind: RoomKind) -> f32 {
    match kind {
        RoomKind::Corridor => 0.0,
        RoomKind::Hall => 0.2,
        RoomKind::LivingRoom => 0.5,
        RoomKind::DiningRoom => 0.6,
        RoomKind::Kitchen => 0.8,
        RoomKind::Other => 1.0,
        RoomKind::Bedroom | RoomKind::Office => 1.5,
        RoomKind::Bathroom | RoomKind::Storage | RoomKind::Laundry => 3.0,
    }
}

fn is_open_plan(kind: RoomKind) -> bool {
    matches!(kind, RoomKind::LivingRoom | RoomKind::DiningRoom | RoomKind::Kitchen | RoomKind::Hall)
}

/// Chooses the doors: a spanning tree over room adjacency (cheapest passages first) plus a few
/// extra loops. `None` if some room cannot be joined.
fn plan_doors(family: Family, layout: &Layout, runs: &[WallRun], rng: &mut Pcg32) -> Option<BTreeMap<usize, DoorPlan>> {
    let grid = family.grid_m();
    // Which centre offsets keep an opening of `width_m` clear of the run's ends.
    let centres = |run: &WallRun, width_m: f32| -> Vec<i32> {
        let length_m = (run.b - run.a) as f32 * grid;
        (1..run.b - run.a)
            .filter(|&k| {
                let c = k as f32 * grid;
                c - width_m * 0.5 >= DOOR_END_MARGIN_M - 1e-4
                    && c + width_m * 0.5 <= length_m - DOOR_END_MARGIN_M + 1e-4
            })
            .collect()
    };
    let (w_lo, w_hi) = family.door_width_m();
    let mut candidates: Vec<(f32, usize)> = Vec::new();
    for (k, run) in runs.iter().enumerate() {
        if let (Some(a), Some(b)) = (run.low, run.high) {
            if !centres(run, w_hi).is_empty() {
                let cost = passage_cost(layout.kinds[a]) + passage_cost(layout.kinds[b]) + rng.range_f32(0.0, 0.6);
                candidates.push((cost, k));
            }
        }
    }
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut sets = UnionFind((0..layout.rects.len()).collect());
    let mut chosen = Vec::new();
    let mut extra = Vec::new();
    for &(_, k) in &candidates {
        let (a, b) = (runs[k].low.unwrap_or(0), runs[k].high.unwrap_or(0));
        if sets.union(a, b) {
            chosen.push(k);
        } else {
            extra.push(k);
        }
    }
    let root = sets.find(0);
    if (0..layout.rects.len()).any(|i| sets.find(i) != root) {
        return None;
    }
    // Extra loops between rooms that people walk through anyway.
    let loop_chance = match family {
        Family::Apartment => 0.3,
        Family::House => 0.25,
    };
    for k in extra {
        let (a, b) = (runs[k].low.unwrap_or(0), runs[k].high.unwrap_or(0));
        let quiet = |i: usize| passage_cost(layout.kinds[i]) >= 3.0;
        if !quiet(a) && !quiet(b) && rng.chance(loop_chance) {
            chosen.push(k);
        }
    }
    chosen.sort_unstable();
    let mut doors = BTreeMap::new();
    for k in chosen {
        let run = &runs[k];
        let (a, b) = (run.low.unwrap_or(0), run.high.unwrap_or(0));
        let mut width_m = if rng.chance(0.5) { w_lo } else { w_hi };
        let wide = family == Family::House
            && ((is_open_plan(layout.kinds[a]) && is_open_plan(layout.kinds[b]))
                || (layout.kinds[a] == RoomKind::Corridor && layout.kinds[b] == RoomKind::Corridor));
        if wide {
            let wide_m = if rng.chance(0.5) { 1.6 } else { 2.0 };
            if !centres(run, wide_m).is_empty() {
                width_m = wide_m;
            }
        }
        let options = centres(run, width_m);
        let &center_cells = rng.choose(&options)?;
        let height_m = draw(rng, (2.0, 2.1), 0.05);
        doors.insert(k, DoorPlan { center_cells, width_m, height_m });
    }
    Some(doors)
}

/// Turns the runs into wall specs. Exterior walls are extended by half their thickness at the
/// footprint's corners so the outer shell has no notch.
fn wall_specs(
    layout: &Layout,
    runs: &[WallRun],
    doors: &BTreeMap<usize, DoorPlan>,
    grid: f32,
    height_m: f32,
    exterior_material: &str,
) -> Vec<WallSpec> {
    runs.iter()
        .enumerate()
        .map(|(k, run)| {
            let exterior = run.is_exterior();
            let thickness_m = if exterior { EXTERIOR_THICKNESS_M } else { INTERIOR_THICKNESS_M };
            let end = if run.along_x { layout.width_cells } else { layout.depth_cells };
            let on_shell = exterior
                && (run.line == 0 || run.line == if run.along_x { layout.depth_cells } else { layout.width_cells });
            let ext_a = if on_shell && run.a == 0 { thickness_m * 0.5 } else { 0.0 };
            let ext_b = if on_shell && run.b == end { thickness_m * 0.5 } else { 0.0 };
            let a_m = run.a as f32 * grid - ext_a;
            let b_m = run.b as f32 * grid + ext_b;
            let line_m = run.line as f32 * grid;
            let (from, to) = if run.along_x {
                ([cm(a_m), cm(line_m)], [cm(b_m), cm(line_m)])
            } else {
                ([cm(line_m), cm(a_m)], [cm(line_m), cm(b_m)])
            };
            let doors = doors
                .get(&k)
                .map(|d| {
                    vec![DoorSpec {
                        center_m: cm(d.center_cells as f32 * grid + ext_a),
                        width_m: cm(d.width_m),
                        height_m: cm(d.height_m),
                    }]
                })
                .unwrap_or_default();
            WallSpec {
                from,
                to,
                thickness_m,
                height_m,
                material: if exterior { exterior_material.to_string() } else { "plaster".to_string() },
                doors,
            }
        })
        .collect()
}

fn floor_material(kind: RoomKind, rng: &mut Pcg32) -> &'static str {
    match kind {
        RoomKind::Bedroom => {
            if rng.chance(0.75) {
                "carpet"
            } else {
                "wood_floor"
            }
        }
        RoomKind::Office => {
            if rng.chance(0.5) {
                "carpet"
            } else {
                "wood_floor"
            }
        }
        RoomKind::Bathroom | RoomKind::Kitchen | RoomKind::Laundry => "tile",
        RoomKind::Storage => "concrete",
        RoomKind::Corridor | RoomKind::Hall => {
            if rng.chance(0.3) {
                "tile"
            } else {
                "wood_floor"
            }
        }
        RoomKind::LivingRoom | RoomKind::DiningRoom | RoomKind::Other => "wood_floor",
    }
}

fn ceiling_material(kind: RoomKind, rng: &mut Pcg32) -> &'static str {
    match kind {
        RoomKind::Office if rng.chance(0.6) => "acoustic_tile",
        RoomKind::Corridor if rng.chance(0.2) => "acoustic_tile",
        _ => "plaster",
    }
}

fn room_specs(layout: &Layout, grid: f32, rng: &mut Pcg32) -> Vec<RoomSpec> {
    let mut counters: BTreeMap<&'static str, u32> = BTreeMap::new();
    layout
        .rects
        .iter()
        .zip(&layout.kinds)
        .map(|(r, &kind)| {
            let n = counters.entry(kind.name()).or_insert(0);
            *n += 1;
            RoomSpec {
                name: format!("{}-{}", kind.name(), n),
                kind,
                min: [cm(r.x0 as f32 * grid), cm(r.z0 as f32 * grid)],
                max: [cm(r.x1 as f32 * grid), cm(r.z1 as f32 * grid)],
                floor_material: floor_material(kind, rng).to_string(),
                ceiling_material: ceiling_material(kind, rng).to_string(),
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Scene assembly

fn assemble(family: Family, name: &str, layout: &Layout, rng: &mut Pcg32) -> Option<(SceneFile, Vec<DoorZone>)> {
    let grid = family.grid_m();
    let ceiling_height_m = cm(2.4 + 0.05 * rng.below(13) as f32);
    let exterior_material = if rng.chance(0.6) { "brick" } else { "concrete" };
    let runs = wall_runs(&layout.rects);
    let doors = plan_doors(family, layout, &runs, rng)?;
    let walls = wall_specs(layout, &runs, &doors, grid, ceiling_height_m, exterior_material);
    let rooms = room_specs(layout, grid, rng);
    let zones = doors
        .iter()
        .map(|(&k, d)| {
            let run = &runs[k];
            let centre_m = (run.a + d.center_cells) as f32 * grid;
            DoorZone::new(run.along_x, run.line as f32 * grid, centre_m, d.width_m)
        })
        .collect();
    let file = SceneFile {
        format: SCENE_FORMAT.to_string(),
        name: name.to_string(),
        family: family.name().to_string(),
        grid_m: grid,
        ceiling_height_m,
        materials: BTreeMap::new(),
        rooms,
        walls,
        furniture: Vec::new(),
    };
    Some((file, zones))
}

fn try_generate(family: Family, name: &str, rng: &mut Pcg32) -> Option<SceneFile> {
    let layout = match family {
        Family::Apartment => apartment_layout(rng)?,
        Family::House => house_layout(rng)?,
    };
    let (mut file, zones) = assemble(family, name, &layout, rng)?;
    let bare = Scene::from_file(file.clone(), name).ok()?;
    file.furniture = Furnisher::new(&bare, &layout, zones).furnish(rng);
    Scene::from_file(file.clone(), name).ok()?;
    Some(file)
}

/// A single 6 × 6 m room: valid for either grid. Only used if every attempt failed, which the
/// tests show does not happen for the committed scenes.
fn fallback_scene(family: Family, name: &str) -> SceneFile {
    let cells = libm::roundf(6.0 / family.grid_m()) as i32;
    let layout = Layout {
        width_cells: cells,
        depth_cells: cells,
        rects: vec![CellRect::new(0, 0, cells, cells)],
        kinds: vec![RoomKind::LivingRoom],
        kitchenette_in_living: false,
        bed_in_living: false,
    };
    let mut rng = Pcg32::new(Fnv1a::of(name.as_bytes()), RNG_STREAM + 1);
    let runs = wall_runs(&layout.rects);
    let grid = family.grid_m();
    SceneFile {
        format: SCENE_FORMAT.to_string(),
        name: name.to_string(),
        family: family.name().to_string(),
        grid_m: grid,
        ceiling_height_m: 2.5,
        materials: BTreeMap::new(),
        rooms: room_specs(&layout, grid, &mut rng),
        walls: wall_specs(&layout, &runs, &BTreeMap::new(), grid, 2.5, "brick"),
        furniture: Vec::new(),
    }
}

// ---------------------------------------------------------------------------------------------
// Furniture

/// The area in front of and behind a door that furniture keeps clear.
#[derive(Clone, Copy, Debug)]
struct DoorZone {
    min: Vec2,
    max: Vec2,
}

impl DoorZone {
    fn new(along_x: bool, line_m: f32, centre_m: f32, width_m: f32) -> Self {
        let half = width_m * 0.5 + DOOR_CLEAR_SIDE_M;
        if along_x {
            DoorZone {
                min: Vec2::new(centre_m - half, line_m - DOOR_CLEAR_DEPTH_M),
                max: Vec2::new(centre_m + half, line_m + DOOR_CLEAR_DEPTH_M),
            }
        } else {
            DoorZone {
                min: Vec2::new(line_m - DOOR_CLEAR_DEPTH_M, centre_m - half),
                max: Vec2::new(line_m + DOOR_CLEAR_DEPTH_M, centre_m + half),
            }
        }
    }
}

/// The four walls of a room, as sides of its rectangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    ZMin,
    ZMax,
    XMin,
    XMax,
}

impl Side {
    const ALL: [Side; 4] = [Side::ZMin, Side::ZMax, Side::XMin, Side::XMax];
    fn index(self) -> usize {
        self as usize
    }
    /// Does the side's wall run along x?
    fn along_x(self) -> bool {
        matches!(self, Side::ZMin | Side::ZMax)
    }
}

/// Where a template goes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Placement {
    /// Back against a wall.
    Wall,
    /// Free-standing, with a walkway to the walls.
    Centre,
    /// Against the same wall as the last piece of `kind`, right beside it.
    Beside(&'static str),
    /// Facing the last piece of `kind`, this far in front of it.
    InFront(&'static str, f32),
    /// Against the wall opposite the last piece of `kind`, facing it (a TV facing the sofa).
    Opposite(&'static str),
}

/// A kind of furniture with its size ranges (metres) and how to place it.
#[derive(Clone, Copy, Debug)]
struct Template {
    kind: &'static str,
    /// Size along the wall it stands against (its width).
    along_m: (f32, f32),
    /// Size away from the wall.
    depth_m: (f32, f32),
    height_m: (f32, f32),
    material: &'static str,
    placement: Placement,
    chance: f32,
    count: (u32, u32),
}

#[allow(clippy::too_many_arguments)]
const fn t(
    kind: &'static str,
    along_m: (f32, f32),
    depth_m: (f32, f32),
    height_m: (f32, f32),
    material: &'static str,
    placement: Placement,
    chance: f32,
    count: (u32, u32),
) -> Template {
    Template { kind, along_m, depth_m, height_m, material, placement, chance, count }
}

use Placement::{Beside, Centre, InFront, Opposite, Wall};

const BEDROOM: &[Template] = &[
    t("bed", (0.9, 1.8), (2.0, 2.1), (0.5, 0.6), "fabric", Wall, 1.0, (1, 1)),
    t("nightstand", (0.4, 0.5), (0.4, 0.45), (0.5, 0.6), "wood", Beside("bed"), 0.9, (1, 2)),
    t("wardrobe", (1.0, 2.0), (0.6, 0.6), (1.9, 2.0), "wood", Wall, 0.9, (1, 1)),
    t("dresser", (0.8, 1.2), (0.45, 0.5), (0.8, 0.9), "wood", Wall, 0.5, (1, 1)),
    t("desk", (1.0, 1.4), (0.6, 0.7), (0.72, 0.76), "wood", Wall, 0.25, (1, 1)),
];
const LIVING_ROOM: &[Template] = &[
    t("sofa", (1.8, 2.4), (0.85, 0.95), (0.8, 0.9), "fabric", Wall, 1.0, (1, 1)),
    t("coffee_table", (0.9, 1.2), (0.5, 0.7), (0.4, 0.45), "wood", InFront("sofa", 0.45), 0.8, (1, 1)),
    t("tv_stand", (1.2, 1.8), (0.4, 0.5), (0.45, 0.6), "wood", Opposite("sofa"), 0.8, (1, 1)),
    t("armchair", (0.8, 0.9), (0.8, 0.9), (0.8, 0.95), "fabric", Wall, 0.6, (1, 2)),
    t("bookshelf", (0.8, 1.2), (0.3, 0.4), (1.8, 2.0), "wood", Wall, 0.7, (1, 2)),
    t("plant", (0.4, 0.5), (0.4, 0.5), (0.8, 1.6), "wood", Wall, 0.5, (1, 2)),
];
const KITCHENETTE: &[Template] = &[
    t("counter", (1.8, 2.6), (0.6, 0.6), (0.9, 0.9), "wood", Wall, 1.0, (1, 1)),
    t("fridge", (0.6, 0.7), (0.65, 0.7), (1.7, 1.9), "metal", Beside("counter"), 1.0, (1, 1)),
];
const STUDIO_BED: &[Template] = &[
    t("bed", (1.4, 1.6), (2.0, 2.0), (0.5, 0.55), "fabric", Wall, 1.0, (1, 1)),
    t("nightstand", (0.4, 0.45), (0.4, 0.4), (0.5, 0.55), "wood", Beside("bed"), 0.7, (1, 1)),
];
const KITCHEN: &[Template] = &[
    t("counter", (1.8, 3.0), (0.6, 0.6), (0.9, 0.9), "wood", Wall, 1.0, (1, 2)),
    t("fridge", (0.6, 0.75), (0.65, 0.75), (1.7, 1.9), "metal", Wall, 1.0, (1, 1)),
    t("stove", (0.6, 0.6), (0.6, 0.6), (0.9, 0.9), "metal", Beside("counter"), 0.6, (1, 1)),
    t("kitchen_table", (1.0, 1.4), (0.7, 0.9), (0.74, 0.76), "wood", Centre, 0.6, (1, 1)),
];
const DINING_ROOM: &[Template] = &[
    t("dining_table", (1.4, 2.2), (0.8, 1.0), (0.74, 0.76), "wood", Centre, 1.0, (1, 1)),
    t("sideboard", (1.2, 1.8), (0.45, 0.5), (0.8, 0.9), "wood", Wall, 0.7, (1, 1)),
    t("display_cabinet", (0.8, 1.2), (0.4, 0.45), (1.8, 2.0), "glass", Wall, 0.4, (1, 1)),
];
const OFFICE: &[Template] = &[
    t("desk", (1.2, 1.6), (0.7, 0.8), (0.72, 0.76), "wood", Wall, 1.0, (1, 3)),
    t("bookshelf", (0.8, 1.2), (0.3, 0.4), (1.8, 2.0), "wood", Wall, 0.8, (1, 2)),
    t("filing_cabinet", (0.45, 0.5), (0.6, 0.6), (1.0, 1.3), "metal", Wall, 0.6, (1, 2)),
    t("meeting_table", (1.4, 1.8), (0.8, 0.9), (0.74, 0.76), "wood", Centre, 0.3, (1, 1)),
];
const BATHROOM: &[Template] = &[
    t("bathtub", (1.5, 1.7), (0.7, 0.8), (0.55, 0.6), "tile", Wall, 0.6, (1, 1)),
    t("toilet", (0.38, 0.42), (0.65, 0.7), (0.75, 0.8), "tile", Wall, 1.0, (1, 1)),
    t("sink", (0.5, 0.9), (0.45, 0.55), (0.85, 0.9), "tile", Wall, 1.0, (1, 1)),
    t("shower", (0.8, 0.9), (0.8, 0.9), (2.0, 2.0), "glass", Wall, 0.4, (1, 1)),
];
const LAUNDRY: &[Template] = &[
    t("washing_machine", (0.6, 0.6), (0.6, 0.6), (0.85, 0.85), "metal", Wall, 1.0, (1, 1)),
    t("dryer", (0.6, 0.6), (0.6, 0.6), (0.85, 0.85), "metal", Beside("washing_machine"), 0.7, (1, 1)),
    t("utility_sink", (0.5, 0.6), (0.5, 0.6), (0.85, 0.9), "tile", Wall, 0.5, (1, 1)),
    t("shelf", (0.8, 1.2), (0.4, 0.4), (1.8, 2.0), "metal", Wall, 0.6, (1, 1)),
];
const STORAGE: &[Template] = &[
    t("shelf", (0.8, 1.5), (0.4, 0.5), (1.8, 2.0), "metal", Wall, 1.0, (1, 3)),
    t("box", (0.5, 0.7), (0.4, 0.6), (0.4, 0.6), "wood", Wall, 0.6, (1, 2)),
];
const HALL: &[Template] = &[
    t("shoe_cabinet", (0.8, 1.2), (0.35, 0.35), (0.9, 1.1), "wood", Wall, 0.8, (1, 1)),
    t("console_table", (0.9, 1.2), (0.35, 0.4), (0.8, 0.8), "wood", Wall, 0.6, (1, 1)),
    t("coat_rack", (0.4, 0.4), (0.4, 0.4), (1.8, 1.8), "wood", Wall, 0.5, (1, 1)),
    t("bench", (1.0, 1.4), (0.4, 0.4), (0.45, 0.45), "wood", Wall, 0.4, (1, 1)),
];
const CORRIDOR: &[Template] = &[
    t("console_table", (0.8, 1.2), (0.3, 0.3), (0.8, 0.8), "wood", Wall, 0.3, (1, 2)),
    t("bookshelf", (0.8, 1.0), (0.3, 0.3), (1.8, 1.8), "wood", Wall, 0.2, (1, 1)),
    t("plant", (0.4, 0.4), (0.4, 0.4), (1.0, 1.4), "wood", Wall, 0.3, (1, 1)),
];
/// Extra pieces for large rooms, so that a 40 m² room is not as bare as a 12 m² one.
const DECOR: &[Template] = &[
    t("plant", (0.4, 0.5), (0.4, 0.5), (0.8, 1.6), "wood", Wall, 1.0, (1, 1)),
    t("cabinet", (0.8, 1.2), (0.4, 0.5), (0.8, 1.2), "wood", Wall, 1.0, (1, 1)),
    t("side_table", (0.4, 0.6), (0.4, 0.6), (0.5, 0.65), "wood", Wall, 1.0, (1, 1)),
    t("bookshelf", (0.8, 1.2), (0.3, 0.4), (1.8, 2.0), "wood", Wall, 1.0, (1, 1)),
    t("armchair", (0.8, 0.9), (0.8, 0.9), (0.8, 0.95), "fabric", Wall, 1.0, (1, 1)),
];
/// Decor pieces per m² of floor beyond the first 12 m².
const DECOR_PER_M2: f32 = 1.0 / 12.0;
const MAX_DECOR: u32 = 4;

const OTHER: &[Template] = &[
    t("table", (1.0, 1.6), (0.6, 0.9), (0.72, 0.76), "wood", Centre, 0.6, (1, 1)),
    t("shelf", (0.8, 1.2), (0.35, 0.4), (1.6, 2.0), "wood", Wall, 0.7, (1, 2)),
    t("armchair", (0.8, 0.9), (0.8, 0.9), (0.8, 0.95), "fabric", Wall, 0.5, (1, 1)),
];

fn templates(kind: RoomKind, layout: &Layout) -> Vec<Template> {
    match kind {
        RoomKind::LivingRoom => {
            let mut list = Vec::new();
            if layout.kitchenette_in_living {
                list.extend_from_slice(KITCHENETTE);
            }
            if layout.bed_in_living {
                list.extend_from_slice(STUDIO_BED);
            }
            list.extend_from_slice(LIVING_ROOM);
            list
        }
        RoomKind::Kitchen => KITCHEN.to_vec(),
        RoomKind::DiningRoom => DINING_ROOM.to_vec(),
        RoomKind::Bedroom => BEDROOM.to_vec(),
        RoomKind::Bathroom => BATHROOM.to_vec(),
        RoomKind::Office => OFFICE.to_vec(),
        RoomKind::Corridor => CORRIDOR.to_vec(),
        RoomKind::Hall => HALL.to_vec(),
        RoomKind::Laundry => LAUNDRY.to_vec(),
        RoomKind::Storage => STORAGE.to_vec(),
        RoomKind::Other => OTHER.to_vec(),
    }
}

/// A placed piece and, for wall pieces, which wall it stands against and its extent along it.
#[derive(Clone, Debug)]
struct Placed {
    room: usize,
    spec: FurnitureSpec,
    wall: Option<(Side, f32, f32)>,
}

/// A candidate position: the box and the wall it backs onto.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    min: Vec2,
    max: Vec2,
    wall: Option<(Side, f32, f32)>,
}

struct Furnisher<'a> {
    grid_m: f32,
    rooms: &'a [Room],
    /// Distance from each room's wall centre line to the wall surface plus a gap, per side.
    insets: Vec<[f32; 4]>,
    wall_solids: Vec<Solid>,
    zones: Vec<DoorZone>,
    placed: Vec<Placed>,
    /// Each room's current navigable nodes (its own graph), and how many it had unfurnished.
    nodes: Vec<Vec<Vec2>>,
    initial_nodes: Vec<usize>,
    templates: Vec<Vec<Template>>,
}

impl<'a> Furnisher<'a> {
    fn new(bare: &'a Scene, layout: &Layout, zones: Vec<DoorZone>) -> Self {
        let grid_m = bare.grid_m();
        let (lo, hi) = bare.bounds();
        let insets = bare
            .rooms
            .iter()
            .map(|r| {
                let side = |on_shell: bool| {
                    (if on_shell { EXTERIOR_THICKNESS_M } else { INTERIOR_THICKNESS_M }) * 0.5 + WALL_GAP_M
                };
                [
                    side(r.min.y <= lo.y + 1e-3),
                    side(r.max.y >= hi.y - 1e-3),
                    side(r.min.x <= lo.x + 1e-3),
                    side(r.max.x >= hi.x - 1e-3),
                ]
            })
            .collect();
        let wall_solids = bare.solids.clone();
        let templates = layout.kinds.iter().map(|&k| templates(k, layout)).collect();
        let mut f = Furnisher {
            grid_m,
            rooms: &bare.rooms,
            insets,
            wall_solids,
            zones,
            placed: Vec::new(),
            nodes: Vec::new(),
            initial_nodes: Vec::new(),
            templates,
        };
        for i in 0..bare.rooms.len() {
            let nodes = f.room_nodes(i, None);
            f.initial_nodes.push(nodes.len());
            f.nodes.push(nodes);
        }
        f
    }

    /// The navigable nodes of room `room` alone (its largest component), with an extra box.
    fn room_nodes(&self, room: usize, extra: Option<(Vec2, Vec2)>) -> Vec<Vec2> {
        let r = &self.rooms[room];
        let (lo, hi) = (r.min - Vec2::splat(1.0), r.max + Vec2::splat(1.0));
        let near = |s: &Solid| {
            let (a, b) = s.footprint.bounds();
            a.x <= hi.x && b.x >= lo.x && a.y <= hi.y && b.y >= lo.y
        };
        let mut solids: Vec<Solid> = self.wall_solids.iter().filter(|s| near(s)).copied().collect();
        let furniture = self.placed.iter().map(|p| (Vec2::from(p.spec.min), Vec2::from(p.spec.max))).chain(extra);
        for (index, (min, max)) in furniture.enumerate() {
            let s = Solid {
                footprint: OrientedRect::from_min_max(min, max),
                y0: 0.0,
                y1: 1.0,
                material: MaterialId(0),
                source: SolidSource::Furniture { index: index as u32 },
            };
            if near(&s) {
                solids.push(s);
            }
        }
        let graph = NavGraph::build(std::slice::from_ref(r), &solids, self.grid_m, AGENT_RADIUS_M);
        graph.nodes().iter().map(|n| n.position).collect()
    }

    fn furnish(mut self, rng: &mut Pcg32) -> Vec<FurnitureSpec> {
        for room in 0..self.rooms.len() {
            let templates = self.templates[room].clone();
            for template in templates {
                if !rng.chance(template.chance) {
                    continue;
                }
                let count = rng.range_u32(template.count.0, template.count.1);
                for _ in 0..count {
                    self.place(room, &template, rng);
                }
            }
            let kind = self.rooms[room].kind;
            let decorated = !matches!(
                kind,
                RoomKind::Corridor | RoomKind::Bathroom | RoomKind::Laundry | RoomKind::Storage | RoomKind::Kitchen
            );
            if decorated {
                let extra = ((self.rooms[room].area_m2() - 12.0) * DECOR_PER_M2).max(0.0) as u32;
                for _ in 0..extra.min(MAX_DECOR) {
                    if let Some(template) = rng.choose(DECOR).copied() {
                        self.place(room, &template, rng);
                    }
                }
            }
        }
        self.placed.into_iter().map(|p| p.spec).collect()
    }

    /// Tries to place one piece of `template` in `room`; keeps the candidate that costs the
    /// fewest navigable nodes, if any candidate keeps the room connected.
    fn place(&mut self, room: usize, template: &Template, rng: &mut Pcg32) {
        let along = draw(rng, template.along_m, 0.05);
        let depth = draw(rng, template.depth_m, 0.05);
        let height = draw(rng, template.height_m, 0.05);
        let candidates = self.candidates(room, template.placement, along, depth, rng);
        let before = self.nodes[room].len();
        let floor = (libm::ceilf(self.initial_nodes[room] as f32 * MIN_NODE_SHARE) as usize).max(2);
        let mut best: Option<(usize, Candidate, Vec<Vec2>)> = None;
        for c in candidates {
            if !self.fits(room, &c) {
                continue;
            }
            let footprint = OrientedRect::from_min_max(c.min, c.max);
            let covered =
                self.nodes[room].iter().filter(|&&p| footprint.distance_to_point(p) + 1e-4 < AGENT_RADIUS_M).count();
            if best.as_ref().is_some_and(|b| b.0 <= covered) || before - covered < floor {
                continue;
            }
            let after = self.room_nodes(room, Some((c.min, c.max)));
            // Losing more than the covered nodes means the piece cut the room's floor apart.
            if after.len() + covered == before {
                best = Some((covered, c, after));
            }
        }
        if let Some((_, c, after)) = best {
            self.nodes[room] = after;
            self.placed.push(Placed {
                room,
                spec: FurnitureSpec {
                    kind: template.kind.to_string(),
                    min: [c.min.x, c.min.y],
                    max: [c.max.x, c.max.y],
                    height_m: height,
                    material: template.material.to_string(),
                },
                wall: c.wall,
            });
        }
    }

    /// Inside the room's walls, clear of door zones and of other pieces.
    fn fits(&self, room: usize, c: &Candidate) -> bool {
        let r = &self.rooms[room];
        let inset = self.insets[room];
        let eps = 1e-4;
        if c.min.x < r.min.x + inset[Side::XMin.index()] - eps
            || c.max.x > r.max.x - inset[Side::XMax.index()] + eps
            || c.min.y < r.min.y + inset[Side::ZMin.index()] - eps
            || c.max.y > r.max.y - inset[Side::ZMax.index()] + eps
        {
            return false;
        }
        let overlaps = |min: Vec2, max: Vec2, gap: f32| {
            c.min.x < max.x + gap && c.max.x > min.x - gap && c.min.y < max.y + gap && c.max.y > min.y - gap
        };
        if self.zones.iter().any(|z| overlaps(z.min, z.max, 0.0)) {
            return false;
        }
        !self.placed.iter().any(|p| overlaps(Vec2::from(p.spec.min), Vec2::from(p.spec.max), PIECE_GAP_M))
    }

    /// The box of a piece against wall `side`, `along` wide and `depth` deep, starting at
    /// `lo` along the wall, `offset` beyond the wall surface.
    fn wall_box(&self, room: usize, side: Side, lo: f32, along: f32, depth: f32, offset: f32) -> Candidate {
        let r = &self.rooms[room];
        let inset = self.insets[room][side.index()] + offset;
        let (lo, hi) = (cm(lo), cm(lo + along));
        let (min, max) = match side {
            Side::ZMin => (Vec2::new(lo, r.min.y + inset), Vec2::new(hi, r.min.y + inset + depth)),
            Side::ZMax => (Vec2::new(lo, r.max.y - inset - depth), Vec2::new(hi, r.max.y - inset)),
            Side::XMin => (Vec2::new(r.min.x + inset, lo), Vec2::new(r.min.x + inset + depth, hi)),
            Side::XMax => (Vec2::new(r.max.x - inset - depth, lo), Vec2::new(r.max.x - inset, hi)),
        };
        let min = Vec2::new(cm(min.x), cm(min.y));
        let max = Vec2::new(cm(max.x), cm(max.y));
        Candidate { min, max, wall: Some((side, lo, hi)) }
    }

    /// Range of start positions along wall `side` for a piece `along` wide.
    fn along_range(&self, room: usize, side: Side, along: f32) -> (f32, f32) {
        let r = &self.rooms[room];
        let inset = self.insets[room];
        if side.along_x() {
            (r.min.x + inset[Side::XMin.index()], r.max.x - inset[Side::XMax.index()] - along)
        } else {
            (r.min.y + inset[Side::ZMin.index()], r.max.y - inset[Side::ZMax.index()] - along)
        }
    }

    /// Start positions in `[lo, hi]` that leave node lines free: just past a node line, or
    /// ending just before one, plus both ends, the middle and a few random ones.
    fn starts(&self, lo: f32, hi: f32, along: f32, rng: &mut Pcg32) -> Vec<f32> {
        if hi < lo - 1e-4 {
            return Vec::new();
        }
        let hi = hi.max(lo);
        let clear = AGENT_RADIUS_M + 0.01;
        let mut out = vec![lo, hi, (lo + hi) * 0.5];
        let first = libm::floorf(lo / self.grid_m) as i32;
        let last = libm::ceilf((hi + along) / self.grid_m) as i32;
        for k in first..=last {
            let node = k as f32 * self.grid_m;
            out.push(node + clear);
            out.push(node - clear - along);
        }
        for _ in 0..3 {
            out.push(rng.range_f32(lo, hi));
        }
        let mut starts: Vec<f32> = out.into_iter().map(cm).filter(|&s| s >= lo - 1e-4 && s <= hi + 1e-4).collect();
        starts.dedup();
        starts
    }

    fn candidates(&self, room: usize, placement: Placement, along: f32, depth: f32, rng: &mut Pcg32) -> Vec<Candidate> {
        let mut out = Vec::new();
        match placement {
            Placement::Wall => {
                let mut sides = Side::ALL;
                rng.shuffle(&mut sides);
                for side in sides {
                    let (lo, hi) = self.along_range(room, side, along);
                    for s in self.starts(lo, hi, along, rng) {
                        out.push(self.wall_box(room, side, s, along, depth, 0.0));
                    }
                }
            }
            Placement::Beside(anchor) => {
                if let Some((side, lo, hi)) = self.last_wall_piece(room, anchor) {
                    let mut starts = [lo - PIECE_GAP_M - 0.01 - along, hi + PIECE_GAP_M + 0.01];
                    rng.shuffle(&mut starts);
                    for s in starts {
                        out.push(self.wall_box(room, side, s, along, depth, 0.0));
                    }
                }
            }
            Placement::InFront(anchor, gap) => {
                if let Some(p) = self.placed.iter().rev().find(|p| p.room == room && p.spec.kind == anchor) {
                    if let Some((side, lo, hi)) = p.wall {
                        let anchor_depth =
                            if side.along_x() { p.spec.max[1] - p.spec.min[1] } else { p.spec.max[0] - p.spec.min[0] };
                        let centre = (lo + hi) * 0.5 - along * 0.5;
                        for extra in [0.0, 0.1, 0.2] {
                            out.push(self.wall_box(room, side, centre, along, depth, anchor_depth + gap + extra));
                        }
                    }
                }
            }
            Placement::Opposite(anchor) => {
                if let Some((side, lo, hi)) = self.last_wall_piece(room, anchor) {
                    let opposite = match side {
                        Side::ZMin => Side::ZMax,
                        Side::ZMax => Side::ZMin,
                        Side::XMin => Side::XMax,
                        Side::XMax => Side::XMin,
                    };
                    let (min_start, max_start) = self.along_range(room, opposite, along);
                    let centred = (lo + hi) * 0.5 - along * 0.5;
                    for shift in [0.0, -0.2, 0.2, -0.4, 0.4] {
                        let s = centred + shift;
                        if s >= min_start - 1e-4 && s <= max_start + 1e-4 {
                            out.push(self.wall_box(room, opposite, s, along, depth, 0.0));
                        }
                    }
                }
            }
            Placement::Centre => {
                let r = &self.rooms[room];
                let size = r.max - r.min;
                // Long side parallel to the room's long side, mostly.
                let (sx, sz) = if (size.x >= size.y) == rng.chance(0.8) { (along, depth) } else { (depth, along) };
                let inset = self.insets[room];
                let lo = Vec2::new(
                    r.min.x + inset[Side::XMin.index()] + CENTRE_WALKWAY_M,
                    r.min.y + inset[Side::ZMin.index()] + CENTRE_WALKWAY_M,
                );
                let hi = Vec2::new(
                    r.max.x - inset[Side::XMax.index()] - CENTRE_WALKWAY_M - sx,
                    r.max.y - inset[Side::ZMax.index()] - CENTRE_WALKWAY_M - sz,
                );
                if hi.x < lo.x || hi.y < lo.y {
                    return out;
                }
                let xs = self.starts(lo.x, hi.x, sx, rng);
                let zs = self.starts(lo.y, hi.y, sz, rng);
                for &x in &xs {
                    for &z in &zs {
                        let min = Vec2::new(cm(x), cm(z));
                        let max = Vec2::new(cm(x + sx), cm(z + sz));
                        out.push(Candidate { min, max, wall: None });
                    }
                }
                // Cap the cost of a big room: keep the centre and a random sample.
                if out.len() > 24 {
                    let centre = (r.min + r.max) * 0.5 - Vec2::new(sx, sz) * 0.5;
                    rng.shuffle(&mut out);
                    out.truncate(23);
                    out.insert(
                        0,
                        Candidate {
                            min: Vec2::new(cm(centre.x), cm(centre.y)),
                            max: Vec2::new(cm(centre.x + sx), cm(centre.y + sz)),
                            wall: None,
                        },
                    );
                }
            }
        }
        out
    }

    fn last_wall_piece(&self, room: usize, kind: &str) -> Option<(Side, f32, f32)> {
        self.placed.iter().rev().find(|p| p.room == room && p.spec.kind == kind).and_then(|p| p.wall)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_print() {
        assert_eq!(scene_name(Family::Apartment, Split::Test, 3), "apartment-test-03");
        assert_eq!("house".parse::<Family>(), Ok(Family::House));
        assert_eq!("val".parse::<Split>(), Ok(Split::Val));
        assert!("flat".parse::<Family>().is_err());
        assert_eq!(Family::House.scene_count(Split::Train), 57);
    }

    #[test]
    fn wall_runs_split_shared_walls() {
        // Two rooms side by side: 4 exterior runs on the long sides (2 each), 2 end walls, 1 shared.
        let rects = [CellRect::new(0, 0, 4, 4), CellRect::new(4, 0, 10, 4)];
        let runs = wall_runs(&rects);
        assert_eq!(runs.len(), 7);
        assert_eq!(runs.iter().filter(|r| !r.is_exterior()).count(), 1);
    }

    #[test]
    fn generated_scenes_validate_and_repeat() {
        for family in Family::ALL {
            let a = generate_scene(family, Split::Val, 1);
            let b = generate_scene(family, Split::Val, 1);
            assert_eq!(a, b);
            Scene::from_file(a, "generated").unwrap();
        }
    }
}

//! Scenes: the JSON file format a person can write by hand, and the validated [`Scene`].
//!
//! Axes follow Habitat: +Y is up, X points right, the agent at yaw 0 faces −Z. Floor plans are
//! given as `[x, z]` pairs in metres; the floor is at y = 0. See `scenes/README.md` for a full
//! example. A [`SceneFile`] is only parsed; a [`Scene`] has passed every check and carries its
//! navigation graph, so code that holds a `Scene` never re-validates.

use crate::agent::{AGENT_RADIUS_M, EAR_HEIGHT_M};
use crate::geom::OrientedRect;
use crate::material::{builtin_materials, Material};
use crate::nav::NavGraph;
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `format` tag every scene file starts with.
pub const SCENE_FORMAT: &str = "sasavan-scene/1";

/// A scene file exactly as written on disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Always [`SCENE_FORMAT`].
    pub format: String,
    /// Unique scene id, used as `scene_id` in episodes.
    pub name: String,
    /// `apartment`, `house` or anything for hand-written scenes.
    pub family: String,
    /// Spacing of the navigation grid (SoundSpaces: 0.5 m Replica, 1.0 m MP3D).
    pub grid_m: f32,
    /// Ceiling height for the whole floor, metres.
    pub ceiling_height_m: f32,
    /// Extra or overriding acoustic materials; the built-in library is always available.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub materials: BTreeMap<String, Material>,
    pub rooms: Vec<RoomSpec>,
    pub walls: Vec<WallSpec>,
    #[serde(default)]
    pub furniture: Vec<FurnitureSpec>,
}

/// An axis-aligned rectangular room (its interior, measured to the wall centre lines).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomSpec {
    pub name: String,
    pub kind: RoomKind,
    /// `[x, z]` of the corner with the smallest coordinates.
    pub min: [f32; 2],
    /// `[x, z]` of the corner with the largest coordinates.
    pub max: [f32; 2],
    pub floor_material: String,
    pub ceiling_material: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomKind {
    LivingRoom,
    Kitchen,
    DiningRoom,
    Bedroom,
    Bathroom,
    Office,
    Corridor,
    Hall,
    Laundry,
    Storage,
    Other,
}

impl RoomKind {
    pub fn name(self) -> &'static str {
        match self {
            RoomKind::LivingRoom => "living_room",
            RoomKind::Kitchen => "kitchen",
            RoomKind::DiningRoom => "dining_room",
            RoomKind::Bedroom => "bedroom",
            RoomKind::Bathroom => "bathroom",
            RoomKind::Office => "office",
            RoomKind::Corridor => "corridor",
            RoomKind::Hall => "hall",
            RoomKind::Laundry => "laundry",
            RoomKind::Storage => "storage",
            RoomKind::Other => "other",
        }
    }
}

/// A straight wall between two floor points, with door openings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub from: [f32; 2],
    pub to: [f32; 2],
    pub thickness_m: f32,
    pub height_m: f32,
    pub material: String,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub doors: Vec<DoorSpec>,
}

/// An opening in a wall from the floor up to `height_m`; the wall continues above it as a lintel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorSpec {
    /// Distance of the opening's centre from the wall's `from` point, along the wall.
    pub center_m: f32,
    pub width_m: f32,
    pub height_m: f32,
}

/// A piece of furniture: an axis-aligned box standing on the floor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FurnitureSpec {
    /// What it is (`bed`, `sofa`, `table`, …); free text, used for drawing and stats.
    pub kind: String,
    pub min: [f32; 2],
    pub max: [f32; 2],
    pub height_m: f32,
    pub material: String,
}

/// Index into [`Scene::materials`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u16);

/// What a [`Solid`] belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolidSource {
    /// A wall piece beside or between door openings, floor to wall top.
    Wall {
        wall: u32,
    },
    /// The part of a wall above a door opening.
    Lintel {
        wall: u32,
        door: u32,
    },
    Furniture {
        index: u32,
    },
}

/// A vertical extrusion of an oriented rectangle between heights `y0` and `y1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solid {
    pub footprint: OrientedRect,
    pub y0: f32,
    pub y1: f32,
    pub material: MaterialId,
    pub source: SolidSource,
}

impl Solid {
    /// Does this solid stop an agent walking on the floor?
    pub fn blocks_agent(&self) -> bool {
        self.y0 < EAR_HEIGHT_M
    }
}

/// A validated room.
#[derive(Clone, Debug, PartialEq)]
pub struct Room {
    pub name: String,
    pub kind: RoomKind,
    pub min: Vec2,
    pub max: Vec2,
    pub floor_material: MaterialId,
    pub ceiling_material: MaterialId,
}

impl Room {
    pub fn area_m2(&self) -> f32 {
        (self.max.x - self.min.x) * (self.max.y - self.min.y)
    }
    /// Inclusive: points on the boundary (e.g. in a door) belong to both rooms.
    pub fn contains(&self, p: Vec2) -> bool {
        p.x >= self.min.x - 1e-4 && p.x <= self.max.x + 1e-4 && p.y >= self.min.y - 1e-4 && p.y <= self.max.y + 1e-4
    }
}

/// A validated scene with its navigation graph.
#[derive(Clone, Debug)]
pub struct Scene {
    pub file: SceneFile,
    pub rooms: Vec<Room>,
    pub solids: Vec<Solid>,
    pub material_names: Vec<String>,
    pub materials: Vec<Material>,
    pub nav: NavGraph,
}

/// Why a scene was rejected: the file, the field (a JSON path) and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {field}: {reason}")]
pub struct SceneError {
    pub file: String,
    pub field: String,
    pub reason: String,
}

/// Largest accepted coordinate magnitude and room or wall size, metres.
const MAX_COORD_M: f32 = 2000.0;
const MAX_EXTENT_M: f32 = 500.0;
/// Minimum navigation nodes a scene must have (SoundSpaces drops smaller graphs).
pub const MIN_NAV_NODES: usize = 10;
/// Most grid points the rooms' bounding box may span; building the graph visits each one, so
/// this bounds the work a hostile file can cause (the committed scenes span at most 805). It was
/// 4e6 until a 370-byte scene, made while writing the fuzzer's scene_json target (crate/fuzz),
/// showed the cost: one 199 m room at 0.1 m, whose validation took 17 s; 1e5 points (6,250 m²
/// at 0.25 m) build in well under a second.
pub const MAX_GRID_POINTS: f64 = 1.0e5;
/// Most grid points × (rooms + solids) the graph may test: every point and every move is checked
/// against each room and each solid, so many pieces of furniture on a large grid multiply the
/// work (the committed scenes need at most 2.3e5).
pub const MAX_NAV_WORK: f64 = 2.0e7;
/// Largest scene file, bytes (the committed scenes are under 40 KB).
pub const MAX_SCENE_FILE_BYTES: usize = 16 << 20;
/// Most rooms, walls and furniture pieces a scene may list (the committed maxima are 20, 61
/// and 88); depth rays and acoustic paths test every wall and piece, so these bound the work.
pub const MAX_ROOMS: usize = 1_000;
pub const MAX_WALLS: usize = 10_000;
pub const MAX_FURNITURE: usize = 10_000;

impl Scene {
    /// Parses and validates scene JSON. `file` names the source in error messages.
    pub fn from_json(bytes: &[u8], file: &str) -> Result<Scene, SceneError> {
        if bytes.len() > MAX_SCENE_FILE_BYTES {
            return Err(SceneError {
                file: file.to_string(),
                field: "(document)".into(),
                reason: format!("{} bytes; a scene file may have at most {MAX_SCENE_FILE_BYTES}", bytes.len()),
            });
        }
        let mut de = serde_json::Deserializer::from_slice(bytes);
        let parsed: Result<SceneFile, _> = serde_path_to_error::deserialize(&mut de);
        let scene_file = parsed.map_err(|e| {
            let path = e.path().to_string();
            SceneError {
                file: file.to_string(),
                field: if path == "." { "(document)".into() } else { path },
                reason: e.into_inner().to_string(),
            }
        })?;
        Scene::from_file(scene_file, file)
    }

    /// Validates a parsed scene file.
    pub fn from_file(scene_file: SceneFile, file: &str) -> Result<Scene, SceneError> {
        Validator { file }.validate(scene_file)
    }

    pub fn name(&self) -> &str {
        &self.file.name
    }

    pub fn grid_m(&self) -> f32 {
        self.file.grid_m
    }

    pub fn ceiling_height_m(&self) -> f32 {
        self.file.ceiling_height_m
    }

    /// Total floor area of all rooms, m².
    pub fn floor_area_m2(&self) -> f32 {
        self.rooms.iter().map(Room::area_m2).sum()
    }

    /// Bounding box of all rooms, (min, max) as (x, z).
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let mut lo = Vec2::splat(f32::INFINITY);
        let mut hi = Vec2::splat(f32::NEG_INFINITY);
        for r in &self.rooms {
            lo = lo.min(r.min);
            hi = hi.max(r.max);
        }
        (lo, hi)
    }

    /// Index of the first room containing `p`.
    pub fn room_at(&self, p: Vec2) -> Option<usize> {
        self.rooms.iter().position(|r| r.contains(p))
    }

    pub fn material(&self, id: MaterialId) -> &Material {
        &self.materials[id.0 as usize]
    }

    pub fn material_id(&self, name: &str) -> Option<MaterialId> {
        self.material_names.iter().position(|n| n == name).map(|i| MaterialId(i as u16))
    }

    /// Serialises the scene file as the canonical, committed JSON (pretty, trailing newline).
    pub fn to_json(&self) -> String {
        scene_file_to_json(&self.file)
    }
}

/// Canonical JSON text of a scene file, as committed in `scenes/`.
pub fn scene_file_to_json(file: &SceneFile) -> String {
    let mut s = serde_json::to_string_pretty(file).unwrap_or_default();
    s.push('\n');
    s
}

struct Validator<'a> {
    file: &'a str,
}

impl Validator<'_> {
    fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> SceneError {
        SceneError { file: self.file.to_string(), field: field.into(), reason: reason.into() }
    }

    fn finite_in(&self, field: &str, v: f32, lo: f32, hi: f32) -> Result<(), SceneError> {
        if !v.is_finite() {
            return Err(self.err(field, format!("must be a finite number, got {v}")));
        }
        if v < lo || v > hi {
            return Err(self.err(field, format!("{v} is outside the accepted range [{lo}, {hi}]")));
        }
        Ok(())
    }

    fn point(&self, field: &str, p: [f32; 2]) -> Result<Vec2, SceneError> {
        self.finite_in(&format!("{field}[0]"), p[0], -MAX_COORD_M, MAX_COORD_M)?;
        self.finite_in(&format!("{field}[1]"), p[1], -MAX_COORD_M, MAX_COORD_M)?;
        Ok(Vec2::new(p[0], p[1]))
    }

    fn validate(&self, file: SceneFile) -> Result<Scene, SceneError> {
        if file.format != SCENE_FORMAT {
            return Err(self.err("format", format!("expected \"{SCENE_FORMAT}\", got \"{}\"", file.format)));
        }
        if file.name.trim().is_empty() {
            return Err(self.err("name", "must not be empty"));
        }
        for (field, count, max) in [
            ("rooms", file.rooms.len(), MAX_ROOMS),
            ("walls", file.walls.len(), MAX_WALLS),
            ("furniture", file.furniture.len(), MAX_FURNITURE),
        ] {
            if count > max {
                return Err(self.err(field, format!("{count} entries; at most {max} are supported")));
            }
        }
        self.finite_in("grid_m", file.grid_m, 0.1, 2.0)?;
        self.finite_in("ceiling_height_m", file.ceiling_height_m, 2.0, 6.0)?;

        // Materials: built-ins first, then the file's own (which may override).
        let mut library = builtin_materials();
        for (name, mat) in &file.materials {
            for (b, &a) in mat.absorption.iter().enumerate() {
                self.finite_in(&format!("materials.{name}.absorption[{b}]"), a, 0.0, 1.0)?;
            }
            for (b, &tl) in mat.transmission_loss_db.iter().enumerate() {
                self.finite_in(&format!("materials.{name}.transmission_loss_db[{b}]"), tl, 0.0, 150.0)?;
            }
            library.insert(name.clone(), mat.clone());
        }
        if library.len() > usize::from(u16::MAX) {
            return Err(
                self.err("materials", format!("{} materials; at most {} are supported", library.len(), u16::MAX))
            );
        }
        let material_names: Vec<String> = library.keys().cloned().collect();
        let materials: Vec<Material> = library.values().cloned().collect();
        let material_id = |field: String, name: &str| -> Result<MaterialId, SceneError> {
            material_names.iter().position(|n| n == name).map(|i| MaterialId(i as u16)).ok_or_else(|| {
                self.err(field, format!("unknown material \"{name}\" (known: {})", material_names.join(", ")))
            })
        };

        // Rooms.
        if file.rooms.is_empty() {
            return Err(self.err("rooms", "a scene needs at least one room"));
        }
        let mut rooms = Vec::with_capacity(file.rooms.len());
        for (i, r) in file.rooms.iter().enumerate() {
            let f = format!("rooms[{i}]");
            if r.name.trim().is_empty() {
                return Err(self.err(format!("{f}.name"), "must not be empty"));
            }
            let min = self.point(&format!("{f}.min"), r.min)?;
            let max = self.point(&format!("{f}.max"), r.max)?;
            let size = max - min;
            if size.x < 0.5 || size.y < 0.5 {
                return Err(self.err(
                    f,
                    format!(
                        "room is degenerate: size {:.3} × {:.3} m, need ≥ 0.5 m each way (min must be below max)",
                        size.x, size.y
                    ),
                ));
            }
            if size.x > MAX_EXTENT_M || size.y > MAX_EXTENT_M {
                return Err(self.err(f, format!("room is absurdly large: {:.1} × {:.1} m", size.x, size.y)));
            }
            let floor_material = material_id(format!("{f}.floor_material"), &r.floor_material)?;
            let ceiling_material = material_id(format!("{f}.ceiling_material"), &r.ceiling_material)?;
            rooms.push(Room { name: r.name.clone(), kind: r.kind, min, max, floor_material, ceiling_material });
        }
        for i in 0..rooms.len() {
            for j in 0..i {
                let (a, b) = (&rooms[i], &rooms[j]);
                let ox = a.max.x.min(b.max.x) - a.min.x.max(b.min.x);
                let oz = a.max.y.min(b.max.y) - a.min.y.max(b.min.y);
                if ox > 0.01 && oz > 0.01 {
                    return Err(self.err(
                        format!("rooms[{i}]"),
                        format!("overlaps rooms[{j}] (\"{}\") by {ox:.2} × {oz:.2} m", b.name),
                    ));
                }
            }
            if file.rooms[..i].iter().any(|r| r.name == file.rooms[i].name) {
                return Err(
                    self.err(format!("rooms[{i}].name"), format!("duplicate room name \"{}\"", file.rooms[i].name))
                );
            }
        }

        // Walls, split into solid pieces around their doors.
        let ceiling = file.ceiling_height_m;
        let mut solids = Vec::new();
        if file.walls.is_empty() {
            return Err(self.err("walls", "a scene needs walls"));
        }
        for (i, w) in file.walls.iter().enumerate() {
            let f = format!("walls[{i}]");
            let from = self.point(&format!("{f}.from"), w.from)?;
            let to = self.point(&format!("{f}.to"), w.to)?;
            let length = (to - from).length();
            if length < 0.05 {
                return Err(self.err(f, format!("wall is degenerate: length {length:.3} m (from equals to?)")));
            }
            if length > MAX_EXTENT_M {
                return Err(self.err(f, format!("wall is absurdly long: {length:.1} m")));
            }
            self.finite_in(&format!("{f}.thickness_m"), w.thickness_m, 0.01, 1.0)?;
            self.finite_in(&format!("{f}.height_m"), w.height_m, 0.1, ceiling + 1e-3)?;
            let material = material_id(format!("{f}.material"), &w.material)?;
            let dir = (to - from) / length;
            let mut doors: Vec<(f32, f32, f32, u32)> = Vec::new();
            for (k, d) in w.doors.iter().enumerate() {
                let g = format!("{f}.doors[{k}]");
                self.finite_in(&format!("{g}.width_m"), d.width_m, 0.3, length)?;
                self.finite_in(&format!("{g}.height_m"), d.height_m, 0.5, w.height_m)?;
                self.finite_in(&format!("{g}.center_m"), d.center_m, d.width_m * 0.5, length - d.width_m * 0.5)?;
                doors.push((d.center_m - d.width_m * 0.5, d.center_m + d.width_m * 0.5, d.height_m, k as u32));
            }
            doors.sort_by(|a, b| a.0.total_cmp(&b.0));
            for pair in doors.windows(2) {
                if pair[1].0 < pair[0].1 {
                    return Err(self.err(format!("{f}.doors[{}]", pair[1].3), format!("overlaps doors[{}]", pair[0].3)));
                }
            }
            let mut cursor = 0.0;
            let piece = |a: f32, b: f32| OrientedRect::from_segment(from + dir * a, from + dir * b, w.thickness_m);
            for &(d0, d1, dh, k) in &doors {
                if d0 - cursor > 1e-3 {
                    solids.push(Solid {
                        footprint: piece(cursor, d0),
                        y0: 0.0,
                        y1: w.height_m,
                        material,
                        source: SolidSource::Wall { wall: i as u32 },
                    });
                }
                if w.height_m - dh > 1e-3 {
                    solids.push(Solid {
                        footprint: piece(d0, d1),
                        y0: dh,
                        y1: w.height_m,
                        material,
                        source: SolidSource::Lintel { wall: i as u32, door: k },
                    });
                }
                cursor = d1;
            }
            if length - cursor > 1e-3 {
                solids.push(Solid {
                    footprint: piece(cursor, length),
                    y0: 0.0,
                    y1: w.height_m,
                    material,
                    source: SolidSource::Wall { wall: i as u32 },
                });
            }
        }
        let wall_solid_count = solids.len();

        // Furniture.
        for (i, fu) in file.furniture.iter().enumerate() {
            let f = format!("furniture[{i}]");
            let min = self.point(&format!("{f}.min"), fu.min)?;
            let max = self.point(&format!("{f}.max"), fu.max)?;
            let size = max - min;
            if size.x < 0.05 || size.y < 0.05 {
                return Err(self.err(
                    f,
                    format!(
                        "furniture is degenerate: footprint {:.3} × {:.3} m (min must be below max)",
                        size.x, size.y
                    ),
                ));
            }
            if size.x > 20.0 || size.y > 20.0 {
                return Err(self.err(f, format!("furniture is absurdly large: {:.1} × {:.1} m", size.x, size.y)));
            }
            self.finite_in(&format!("{f}.height_m"), fu.height_m, 0.02, ceiling)?;
            let material = material_id(format!("{f}.material"), &fu.material)?;
            let centre = (min + max) * 0.5;
            if !rooms.iter().any(|r| r.contains(centre)) {
                return Err(
                    self.err(f, format!("stands outside every room (centre at [{:.2}, {:.2}])", centre.x, centre.y))
                );
            }
            let footprint = OrientedRect::from_min_max(min, max);
            for (k, s) in solids.iter().enumerate() {
                let depth = footprint.overlap_depth(&s.footprint);
                if depth > 0.01 {
                    let what = match s.source {
                        SolidSource::Furniture { index } => format!("furniture[{index}]"),
                        SolidSource::Wall { wall } | SolidSource::Lintel { wall, .. } => format!("walls[{wall}]"),
                    };
                    let _ = k;
                    return Err(self.err(f, format!("overlaps {what} by {depth:.3} m")));
                }
            }
            solids.push(Solid {
                footprint,
                y0: 0.0,
                y1: fu.height_m,
                material,
                source: SolidSource::Furniture { index: i as u32 },
            });
        }
        let _ = wall_solid_count;

        let (lo, hi) = rooms.iter().fold((rooms[0].min, rooms[0].max), |(lo, hi), r| (lo.min(r.min), hi.max(r.max)));
        let grid = f64::from(file.grid_m);
        let points = (f64::from(hi.x - lo.x) / grid + 2.0) * (f64::from(hi.y - lo.y) / grid + 2.0);
        if points > MAX_GRID_POINTS {
            return Err(self.err(
                "grid_m",
                format!(
                    "the rooms span {:.0} × {:.0} m, {points:.0} grid points at {} m; at most {MAX_GRID_POINTS:.0} are supported",
                    hi.x - lo.x,
                    hi.y - lo.y,
                    file.grid_m
                ),
            ));
        }
        let work = points * (rooms.len() + solids.len()) as f64;
        if work > MAX_NAV_WORK {
            return Err(self.err(
                "grid_m",
                format!(
                    "{points:.0} grid points at {} m, each tested against {} rooms and {} solids: {work:.1e} tests, \
                     at most {MAX_NAV_WORK:.1e} are supported (use a coarser grid or fewer pieces)",
                    file.grid_m,
                    rooms.len(),
                    solids.len()
                ),
            ));
        }
        let nav = NavGraph::build(&rooms, &solids, file.grid_m, AGENT_RADIUS_M);
        if nav.len() < MIN_NAV_NODES {
            return Err(self.err("rooms", format!("only {} navigable grid points (need ≥ {MIN_NAV_NODES}); is the agent (radius {AGENT_RADIUS_M} m) able to fit anywhere?", nav.len())));
        }
        for (i, r) in rooms.iter().enumerate() {
            if !nav.nodes().iter().any(|n| {
                r.contains(n.position)
                    && r.min.x < n.position.x
                    && n.position.x < r.max.x
                    && r.min.y < n.position.y
                    && n.position.y < r.max.y
            }) {
                return Err(self.err(format!("rooms[{i}]"), format!("room \"{}\" is unreachable: none of its floor is connected to the main navigable area (check doors and furniture)", r.name)));
            }
        }

        Ok(Scene { file, rooms, solids, material_names, materials, nav })
    }
}

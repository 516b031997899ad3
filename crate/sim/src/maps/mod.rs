//! AV-WaN's maps (spec §4.2): the egocentric 31×31×2 map of one depth frame ([`ego`]), the
//! allocentric geometric map it is integrated into ([`geometric`]) and the acoustic map of the
//! intensity heard at every visited pose ([`acoustic`]). [`Mapper`] keeps all three for one
//! episode and is updated after every primitive step.
//!
//! ## Frames
//! Maps are grids of square cells of [`MapConfig::cell_m`] (0.1 m), addressed by [`MapCell`]
//! `(col, row)`: `col` grows to the right and `row` downwards when the map is drawn with the
//! agent's *starting* heading pointing up, as in the reference (the agent starts at the map
//! centre with internal orientation 270°). Odometry is perfect, so the agent's map pose is a
//! pure function of its graph pose: [`MapFrame::map_pose`] turns the node's grid cell and the
//! heading into the map cell and heading. Cells are centred on their point (a point at lateral
//! offset `x` lands in cell `round(x / cell_m)`), so the agent's cell is centred on its node and
//! a wall lands in the same cells whatever heading it is seen from. The reference's
//! `x / 0.1 + 15` truncates instead, which puts the agent on a cell corner and moves a wall by
//! one cell when seen from the opposite side; the centred cells keep its 31 × 31 size and give
//! exactly the "±1.55 m sideways" of its configuration (spec §4.2 table).
//!
//! ## Lattice
//! Waypoints, the planner's graph and the acoustic map live on a coarser lattice, every
//! [`MapConfig::stride`] cells (lattice spacing 0.5 m in the apartment family, 1.0 m in the
//! house family: the reference's Replica and MP3D). The spacing must equal the scene's
//! navigation grid, so every graph node is a lattice node and every MOVE_FORWARD moves the
//! agent exactly one lattice step.

pub mod acoustic;
pub mod ego;
pub mod geometric;

use crate::agent::Rotation;
use crate::scene_gen::Family;
use serde::{Deserialize, Serialize};

pub use acoustic::AcousticMap;
pub use ego::{EgoMap, EgoProjector};
pub use geometric::GeometricMap;

/// Geometric-map cell flag: something between the height thresholds was seen here.
pub const OBSTACLE: u8 = 1;
/// Geometric-map cell flag: this cell was seen (floor or obstacle).
pub const EXPLORED: u8 = 2;
/// Largest accepted map side, cells (a 4096² internal map is 16 MiB per env).
pub const MAX_MAP_CELLS: u32 = 4096;

/// Sizes and resolutions of AV-WaN's maps and waypoint lattice (spec §4.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapConfig {
    /// Side of a geometric-map cell, metres (0.1).
    pub cell_m: f32,
    /// Side of the internal allocentric geometric map, cells (500 apartment, 1200 house).
    pub internal_cells: u32,
    /// Side of the egocentric geometric map given to the policy, cells (200 / 400).
    pub egocentric_cells: u32,
    /// Spacing of the waypoint lattice, the planner's graph and the acoustic map, metres
    /// (0.5 / 1.0); must equal the scene's navigation grid.
    pub lattice_m: f32,
    /// Side of the egocentric acoustic map given to the policy, lattice cells (20).
    pub acoustic_egocentric_cells: u32,
}

impl MapConfig {
    /// The reference's Replica (apartment) or MP3D (house) configuration.
    pub fn for_family(family: Family) -> MapConfig {
        match family {
            Family::Apartment => MapConfig {
                cell_m: 0.1,
                internal_cells: 500,
                egocentric_cells: 200,
                lattice_m: 0.5,
                acoustic_egocentric_cells: 20,
            },
            Family::House => MapConfig {
                cell_m: 0.1,
                internal_cells: 1200,
                egocentric_cells: 400,
                lattice_m: 1.0,
                acoustic_egocentric_cells: 20,
            },
        }
    }

    /// Geometric-map cells per lattice step (5 apartment, 10 house). Valid after
    /// [`MapConfig::validate`].
    pub fn stride(&self) -> u32 {
        libm::roundf(self.lattice_m / self.cell_m) as u32
    }

    /// Lattice nodes along a side of the internal map (100 / 120): the side of the internal
    /// acoustic map and of the planner's graph.
    pub fn lattice_nodes(&self) -> u32 {
        self.internal_cells / self.stride()
    }

    pub fn validate(&self) -> Result<(), MapConfigError> {
        if !(self.cell_m.is_finite() && self.cell_m >= 0.01 && self.cell_m <= 1.0) {
            return Err(MapConfigError::CellSize(self.cell_m));
        }
        let steps = self.lattice_m / self.cell_m;
        let stride = libm::roundf(steps);
        if !(self.lattice_m.is_finite() && (1.0..=100.0).contains(&stride) && (steps - stride).abs() < 1e-3) {
            return Err(MapConfigError::LatticeSpacing { lattice_m: self.lattice_m, cell_m: self.cell_m });
        }
        let stride = stride as u32;
        let sides = [
            ("internal_cells", self.internal_cells),
            ("egocentric_cells", self.egocentric_cells),
            ("acoustic_egocentric_cells", self.acoustic_egocentric_cells),
        ];
        for (field, cells) in sides {
            if cells == 0 || cells > MAX_MAP_CELLS {
                return Err(MapConfigError::Side { field, cells });
            }
        }
        if !self.internal_cells.is_multiple_of(2 * stride) {
            return Err(MapConfigError::InternalNotOnLattice { internal_cells: self.internal_cells, stride });
        }
        Ok(())
    }
}

/// Why a [`MapConfig`] was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapConfigError {
    #[error("maps.cell_m must be finite and in [0.01, 1] m, got {0}")]
    CellSize(f32),
    #[error("maps.lattice_m = {lattice_m} must be a whole number (1..=100) of cells of {cell_m} m")]
    LatticeSpacing { lattice_m: f32, cell_m: f32 },
    #[error("maps.{field} = {cells}: must be in 1..={MAX_MAP_CELLS}")]
    Side { field: &'static str, cells: u32 },
    #[error("maps.internal_cells = {internal_cells} must be a multiple of 2 × stride ({stride} cells), so that its centre is a lattice node")]
    InternalNotOnLattice { internal_cells: u32, stride: u32 },
}

/// A geometric-map cell: `col` to the right, `row` down, in the starting-heading-up frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MapCell {
    pub col: i32,
    pub row: i32,
}

impl MapCell {
    pub const fn new(col: i32, row: i32) -> MapCell {
        MapCell { col, row }
    }

    /// This cell moved `steps` times along `direction`.
    pub fn offset(self, direction: MapCell, steps: i32) -> MapCell {
        MapCell::new(self.col + direction.col * steps, self.row + direction.row * steps)
    }
}

/// The agent in the map: its cell and its heading relative to its starting heading (quarter
/// turns counter-clockwise, so heading 0 faces up, the reference's orientation 270°).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapPose {
    pub cell: MapCell,
    pub heading: Rotation,
}

impl MapPose {
    /// Unit step straight ahead, in cells.
    pub fn forward(self) -> MapCell {
        direction(self.heading)
    }

    /// Unit step to the agent's right, in cells.
    pub fn right(self) -> MapCell {
        direction(self.heading.right())
    }

    /// The cell `forward` steps ahead and `right` steps to the right, each step `scale` cells.
    pub fn cell_at(self, forward: i32, right: i32, scale: i32) -> MapCell {
        self.cell.offset(self.forward(), forward * scale).offset(self.right(), right * scale)
    }
}

/// The unit map step of a relative heading: up, left, down, right for 0..4 quarter turns
/// counter-clockwise (the same sequence as [`Rotation::forward_xz`] in world (x, z)).
pub fn direction(heading: Rotation) -> MapCell {
    match heading.quarter_turns() {
        0 => MapCell::new(0, -1),
        1 => MapCell::new(-1, 0),
        2 => MapCell::new(0, 1),
        _ => MapCell::new(1, 0),
    }
}

/// Where an episode's maps are anchored: the start node sits at the map centre, facing up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapFrame {
    centre: MapCell,
    start_grid_cell: (i32, i32),
    start_rotation: Rotation,
    stride: i32,
}

impl MapFrame {
    /// `start_grid_cell` is the start node's navigation-grid cell ([`crate::nav::NavNode::cell`]).
    pub fn new(config: &MapConfig, start_grid_cell: (i32, i32), start_rotation: Rotation) -> MapFrame {
        let half = (config.internal_cells / 2) as i32;
        MapFrame { centre: MapCell::new(half, half), start_grid_cell, start_rotation, stride: config.stride() as i32 }
    }

    /// The map pose of an agent on grid cell `grid_cell` facing `rotation`. World (x, z)
    /// displacements are turned by −(start heading) so the start heading points up (−row).
    pub fn map_pose(&self, grid_cell: (i32, i32), rotation: Rotation) -> MapPose {
        let (mut dx, mut dz) = (grid_cell.0 - self.start_grid_cell.0, grid_cell.1 - self.start_grid_cell.1);
        for _ in 0..self.start_rotation.quarter_turns() {
            (dx, dz) = (-dz, dx);
        }
        let heading = Rotation::from_quarter_turns(rotation.quarter_turns() + 4 - self.start_rotation.quarter_turns());
        MapPose { cell: MapCell::new(self.centre.col + dx * self.stride, self.centre.row + dz * self.stride), heading }
    }
}

impl MapFrame {
    /// The navigation-grid cell at map cell `cell`, the inverse of [`MapFrame::map_pose`]'s
    /// cell; `None` between lattice nodes. Puts waypoints back into the world (viewers, oracles).
    pub fn grid_cell(&self, cell: MapCell) -> Option<(i32, i32)> {
        let (dc, dr) = (cell.col - self.centre.col, cell.row - self.centre.row);
        if dc % self.stride != 0 || dr % self.stride != 0 {
            return None;
        }
        let (mut dx, mut dz) = (dc / self.stride, dr / self.stride);
        for _ in 0..self.start_rotation.quarter_turns() {
            (dx, dz) = (dz, -dx);
        }
        Some((self.start_grid_cell.0 + dx, self.start_grid_cell.1 + dz))
    }
}

/// A rectangle of map cells, inclusive bounds; what one update touched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellRect {
    pub min: MapCell,
    pub max: MapCell,
}

/// The maps of one episode, updated after every primitive step (allocation-free after
/// [`Mapper::new`]).
#[derive(Clone, Debug)]
pub struct Mapper {
    config: MapConfig,
    projector: EgoProjector,
    ego: EgoMap,
    geometric: GeometricMap,
    acoustic: AcousticMap,
    frame: MapFrame,
}

impl Mapper {
    /// Maps for depth frames of `depth` (its size, field of view, range and normalisation).
    pub fn new(config: MapConfig, depth: &crate::depth::DepthConfig) -> Result<Mapper, MapConfigError> {
        config.validate()?;
        let frame = MapFrame::new(&config, (0, 0), Rotation::ALL[0]);
        Ok(Mapper {
            projector: EgoProjector::new(depth, config.cell_m),
            ego: EgoMap::default(),
            geometric: GeometricMap::new(config.internal_cells),
            acoustic: AcousticMap::new(config.lattice_nodes()),
            frame,
            config,
        })
    }

    pub fn config(&self) -> &MapConfig {
        &self.config
    }

    /// Empties the maps and anchors them at the episode's start pose.
    pub fn reset(&mut self, start_grid_cell: (i32, i32), start_rotation: Rotation) {
        self.frame = MapFrame::new(&self.config, start_grid_cell, start_rotation);
        self.geometric.clear();
        self.acoustic.clear();
    }

    pub fn frame(&self) -> &MapFrame {
        &self.frame
    }

    /// Integrates what the agent sees and hears at `pose` (its depth frame as the sensor gave
    /// it, and the intensity); returns the geometric-map cells that may have changed.
    pub fn update(&mut self, pose: MapPose, depth_frame: &[f32], intensity: f32) -> CellRect {
        self.projector.project(depth_frame, &mut self.ego);
        let touched = self.geometric.integrate(pose, &self.ego);
        let stride = self.config.stride() as i32;
        self.acoustic.record(pose.cell.col.div_euclid(stride), pose.cell.row.div_euclid(stride), intensity);
        touched
    }

    /// The ego map of the latest update.
    pub fn ego(&self) -> &EgoMap {
        &self.ego
    }

    pub fn geometric(&self) -> &GeometricMap {
        &self.geometric
    }

    pub fn acoustic(&self) -> &AcousticMap {
        &self.acoustic
    }
}

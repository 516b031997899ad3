//! The allocentric geometric map (spec §4.2, "Geometric map update"): the internal square map of
//! [`super::MapConfig::internal_cells`] cells, two flags per cell, into which every ego map is
//! OR-ed at the agent's pose. Cells only ever gain flags during an episode.
//!
//! The reference rotates the whole internal map into the agent's frame (`np.rot90`), adds the
//! ego map in the 31 rows ahead of the agent and rotates back. Rotating the 31 × 31 patch into
//! the map's frame instead writes the same cells and touches 961 of them rather than the whole
//! map.

use super::ego::{EgoMap, EGO_MAP_CELLS};
use super::{CellRect, MapCell, MapPose, EXPLORED, OBSTACLE};

/// Lateral reach of the ego map on each side, cells.
const EGO_HALF: i32 = (EGO_MAP_CELLS / 2) as i32;

#[derive(Clone, Debug)]
pub struct GeometricMap {
    side: u32,
    /// `cells[row · side + col]`: [`OBSTACLE`] | [`EXPLORED`] flags.
    cells: Vec<u8>,
}

impl GeometricMap {
    pub fn new(side: u32) -> GeometricMap {
        GeometricMap { side, cells: vec![0; side as usize * side as usize] }
    }

    pub fn side(&self) -> u32 {
        self.side
    }

    pub fn clear(&mut self) {
        self.cells.fill(0);
    }

    fn index(&self, cell: MapCell) -> Option<usize> {
        let side = self.side as i32;
        ((0..side).contains(&cell.col) && (0..side).contains(&cell.row))
            .then(|| cell.row as usize * self.side as usize + cell.col as usize)
    }

    /// The flags of `cell`; 0 outside the map.
    pub fn flags(&self, cell: MapCell) -> u8 {
        self.index(cell).map_or(0, |i| self.cells[i])
    }

    /// Blocked for the planner: both obstacle and explored (the reference's `≥ 0.5` on both
    /// channels). Unseen and outside cells are free, so planning is optimistic.
    pub fn is_blocked(&self, cell: MapCell) -> bool {
        self.flags(cell) & (OBSTACLE | EXPLORED) == OBSTACLE | EXPLORED
    }

    /// ORs `ego` into the cells ahead of `pose` (the agent's own cell is not part of it);
    /// parts outside the map are dropped. Returns the rectangle it covered.
    pub fn integrate(&mut self, pose: MapPose, ego: &EgoMap) -> CellRect {
        let (forward, right) = (pose.forward(), pose.right());
        for f in 1..=EGO_MAP_CELLS as i32 {
            for r in -EGO_HALF..=EGO_HALF {
                let flags = ego.at(f, r);
                if flags == 0 {
                    continue;
                }
                if let Some(i) = self.index(pose.cell.offset(forward, f).offset(right, r)) {
                    self.cells[i] |= flags;
                }
            }
        }
        let a = pose.cell.offset(forward, 1).offset(right, -EGO_HALF);
        let b = pose.cell.offset(forward, EGO_MAP_CELLS as i32).offset(right, EGO_HALF);
        CellRect {
            min: MapCell::new(a.col.min(b.col), a.row.min(b.row)),
            max: MapCell::new(a.col.max(b.col), a.row.max(b.row)),
        }
    }

    /// The egocentric map given to the policy: `side × side × 2` (obstacle, explored) of 0/1,
    /// the agent at row and column `side / 2` facing up (row 0), zeros outside the internal map.
    pub fn egocentric(&self, pose: MapPose, side: u32) -> Vec<f32> {
        let half = (side / 2) as i32;
        let n = side as usize;
        // Zeroed at once; only the few flagged cells are written.
        let mut out = vec![0.0; n * n * 2];
        for row in 0..n {
            let row_start = pose.cell_at(half - row as i32, -half, 1);
            for col in 0..n {
                let Some(i) = self.index(row_start.offset(pose.right(), col as i32)) else { continue };
                let flags = self.cells[i];
                if flags != 0 {
                    let k = (row * n + col) * 2;
                    out[k] = f32::from(flags & OBSTACLE);
                    out[k + 1] = f32::from((flags & EXPLORED) >> 1);
                }
            }
        }
        out
    }

    /// All flags, row-major (for digests and viewers).
    pub fn cells(&self) -> &[u8] {
        &self.cells
    }
}

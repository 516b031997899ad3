//! The egocentric map of one depth frame (spec §4.2, "Ego map construction"): 31 × 31 cells of
//! 0.1 m, two flags per cell ([`OBSTACLE`], [`EXPLORED`]), covering 3.1 m ahead of the agent and
//! ±1.55 m to each side.
//!
//! Each pixel with a depth `d` in (0, 3.1] m is back-projected through the pinhole camera of the
//! depth sensor (the same pixel centres the renderer uses, so a frame of a wall projects back
//! onto that wall), lifted by the sensor height, and dropped into its cell: an obstacle if its
//! height is in (0.5, 2.0) m, explored if below 2.0 m. Both channels then get a 3 × 3
//! morphological close, and explored becomes explored OR obstacle. The reference back-projects
//! with `linspace(-1, 1, W)`, which puts the outermost pixel centres at the image edge and
//! stretches the map sideways by W / (W − 1); here they sit where the renderer cast them.

use super::{EXPLORED, OBSTACLE};
use crate::depth::DepthConfig;

/// Side of the ego map, cells.
pub const EGO_MAP_CELLS: usize = 31;
/// Cells to each side of the agent's column.
const HALF: usize = EGO_MAP_CELLS / 2;
/// A point is an obstacle above this height, metres (`HEIGHT_THRESH[0]`).
pub const OBSTACLE_MIN_HEIGHT_M: f32 = 0.5;
/// A point is an obstacle, and explored, below this height, metres (`HEIGHT_THRESH[1]`).
pub const OBSTACLE_MAX_HEIGHT_M: f32 = 2.0;

/// One ego map: `cells[row · 31 + col]`, row 0 the farthest (31 cells ahead), row 30 one cell
/// ahead, col 15 the agent's own column. The agent's cell itself is not in it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EgoMap {
    cells: [u8; EGO_MAP_CELLS * EGO_MAP_CELLS],
}

impl Default for EgoMap {
    fn default() -> Self {
        EgoMap { cells: [0; EGO_MAP_CELLS * EGO_MAP_CELLS] }
    }
}

impl EgoMap {
    /// Flags of the cell `forward` cells ahead (1..=31) and `right` cells to the right
    /// (−15..=15); 0 outside the map.
    pub fn at(&self, forward: i32, right: i32) -> u8 {
        let (Ok(row), Ok(col)) =
            (usize::try_from(EGO_MAP_CELLS as i32 - forward), usize::try_from(right + HALF as i32))
        else {
            return 0;
        };
        if row < EGO_MAP_CELLS && col < EGO_MAP_CELLS {
            self.cells[row * EGO_MAP_CELLS + col]
        } else {
            0
        }
    }

    /// An ego map from its flags in row-major order (row 0 farthest); `None` unless there are
    /// 31 × 31 of them.
    pub fn from_cells(cells: &[u8]) -> Option<EgoMap> {
        Some(EgoMap { cells: cells.try_into().ok()? })
    }

    /// The flags in row-major order (row 0 farthest).
    pub fn cells(&self) -> &[u8] {
        &self.cells
    }

    /// The map as the reference's `ego_map` sensor: 31 × 31 × 2 (obstacle, explored) of 0/1.
    pub fn to_f32(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.cells.len() * 2);
        for &c in &self.cells {
            out.push(f32::from(c & OBSTACLE));
            out.push(f32::from((c & EXPLORED) >> 1));
        }
        out
    }
}

/// Back-projects depth frames of one [`DepthConfig`] into ego maps. Holds the per-column and
/// per-row ray slopes, so [`EgoProjector::project`] does no trigonometry and no allocation.
#[derive(Clone, Debug)]
pub struct EgoProjector {
    width: usize,
    /// Lateral metres per metre of depth, per image column.
    lateral_slope: Vec<f32>,
    /// Rise per metre of depth, per image row.
    rise_slope: Vec<f32>,
    sensor_height_m: f32,
    /// A stored value `v` is `v · depth_scale + depth_offset` metres.
    depth_scale: f32,
    depth_offset: f32,
    /// Cells per metre (1 / cell size: a product per pixel, not a division).
    cells_per_m: f32,
    /// Pixels farther than this are left out: the map's reach, 31 cells.
    reach_m: f32,
}

impl EgoProjector {
    /// For frames of `depth` (already validated by the depth sensor) and cells of `cell_m`.
    pub fn new(depth: &DepthConfig, cell_m: f32) -> EgoProjector {
        let (width, height) = (depth.width as usize, depth.height as usize);
        let tan_half_hfov = libm::tanf(depth.hfov_deg * (core::f32::consts::PI / 360.0));
        let tan_half_vfov = tan_half_hfov * height as f32 / width as f32;
        let lateral_slope =
            (0..width).map(|col| ((col as f32 + 0.5) / width as f32 * 2.0 - 1.0) * tan_half_hfov).collect();
        let rise_slope =
            (0..height).map(|row| (1.0 - (row as f32 + 0.5) / height as f32 * 2.0) * tan_half_vfov).collect();
        let (depth_scale, depth_offset) =
            if depth.normalize { (depth.max_depth_m - depth.min_depth_m, depth.min_depth_m) } else { (1.0, 0.0) };
        EgoProjector {
            width,
            lateral_slope,
            rise_slope,
            sensor_height_m: depth.sensor_height_m,
            depth_scale,
            depth_offset,
            cells_per_m: 1.0 / cell_m,
            reach_m: EGO_MAP_CELLS as f32 * cell_m,
        }
    }

    /// The ego map of `frame` (`H × W` values as the depth sensor returns them) into `out`.
    pub fn project(&mut self, frame: &[f32], out: &mut EgoMap) {
        let cells = &mut out.cells;
        cells.fill(0);
        for (row_values, &rise) in frame.chunks_exact(self.width).zip(&self.rise_slope) {
            for (&value, &lateral) in row_values.iter().zip(&self.lateral_slope) {
                let depth_m = value * self.depth_scale + self.depth_offset;
                if !(depth_m > 0.0 && depth_m <= self.reach_m) {
                    continue;
                }
                // Centred cells: `round(v)` as `trunc(v + 0.5)` for v + 0.5 ≥ 0.
                let forward = (depth_m * self.cells_per_m + 0.5) as usize;
                let column = lateral * depth_m * self.cells_per_m + (HALF as f32 + 0.5);
                if forward == 0 || forward > EGO_MAP_CELLS || column.is_nan() || column < 0.0 {
                    continue;
                }
                let col = column as usize;
                if col >= EGO_MAP_CELLS {
                    continue;
                }
                let height_m = rise * depth_m + self.sensor_height_m;
                if height_m < OBSTACLE_MAX_HEIGHT_M {
                    let flags = if height_m > OBSTACLE_MIN_HEIGHT_M { OBSTACLE | EXPLORED } else { EXPLORED };
                    cells[(EGO_MAP_CELLS - forward) * EGO_MAP_CELLS + col] |= flags;
                }
            }
        }
        // Explored as seen (before the obstacle closing is folded in), closed; then OR obstacle.
        for flag in [OBSTACLE, EXPLORED] {
            close_3x3(cells, flag);
        }
        for c in cells.iter_mut() {
            if *c & OBSTACLE != 0 {
                *c |= EXPLORED;
            }
        }
    }
}

/// Morphological close (dilate, then erode) of one flag with a 3 × 3 square, as OpenCV's
/// `morphologyEx(MORPH_CLOSE)` with its default border: outside counts as unset when dilating
/// and as set when eroding, so the border itself neither grows nor shrinks anything. Each row
/// of the flag is a 31-bit mask (bit `col`), so a pass is a few shifts per row.
fn close_3x3(cells: &mut [u8; EGO_MAP_CELLS * EGO_MAP_CELLS], flag: u8) {
    const N: usize = EGO_MAP_CELLS;
    const FULL: u32 = (1 << N) - 1;
    let mut rows = [0u32; N];
    for (mask, row) in rows.iter_mut().zip(cells.chunks_exact(N)) {
        *mask = row.iter().enumerate().fold(0, |m, (col, &c)| m | (u32::from(c & flag != 0) << col));
    }
    let spread = |m: u32| (m | (m << 1) | (m >> 1)) & FULL;
    let shrink = |m: u32| m & ((m << 1) | 1) & ((m >> 1) | (1 << (N - 1)));
    let mut dilated = [0u32; N];
    for r in 0..N {
        let above = if r > 0 { rows[r - 1] } else { 0 };
        let below = if r + 1 < N { rows[r + 1] } else { 0 };
        dilated[r] = spread(above | rows[r] | below);
    }
    for r in 0..N {
        let above = if r > 0 { dilated[r - 1] } else { FULL };
        let below = if r + 1 < N { dilated[r + 1] } else { FULL };
        rows[r] = shrink(above & dilated[r] & below);
    }
    for (mask, row) in rows.iter().zip(cells.chunks_exact_mut(N)) {
        for (col, c) in row.iter_mut().enumerate() {
            *c = if mask >> col & 1 != 0 { *c | flag } else { *c & !flag };
        }
    }
}

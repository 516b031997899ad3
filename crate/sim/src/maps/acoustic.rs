//! The acoustic map (spec §4.2, "Acoustic map update"): one value per lattice node of the
//! internal map, the intensity heard there. The first visit sets it; every later one (a turn
//! on the spot included) makes it `0.5 · new + 0.5 · old` (the reference's
//! `average_intensity` encoding).

use super::MapPose;

#[derive(Clone, Debug)]
pub struct AcousticMap {
    side: u32,
    values: Vec<f32>,
    visited: Vec<bool>,
}

impl AcousticMap {
    /// `side` lattice nodes a side (100 apartment, 120 house).
    pub fn new(side: u32) -> AcousticMap {
        let n = side as usize * side as usize;
        AcousticMap { side, values: vec![0.0; n], visited: vec![false; n] }
    }

    pub fn side(&self) -> u32 {
        self.side
    }

    pub fn clear(&mut self) {
        self.values.fill(0.0);
        self.visited.fill(false);
    }

    fn index(&self, col: i32, row: i32) -> Option<usize> {
        let side = self.side as i32;
        ((0..side).contains(&col) && (0..side).contains(&row)).then(|| row as usize * self.side as usize + col as usize)
    }

    /// Records `intensity` at lattice node (`col`, `row`); outside the map it is dropped.
    pub fn record(&mut self, col: i32, row: i32, intensity: f32) {
        if let Some(i) = self.index(col, row) {
            self.values[i] = if self.visited[i] { 0.5 * intensity + 0.5 * self.values[i] } else { intensity };
            self.visited[i] = true;
        }
    }

    /// The value at lattice node (`col`, `row`); 0 where never visited or outside.
    pub fn value(&self, col: i32, row: i32) -> f32 {
        self.index(col, row).map_or(0.0, |i| self.values[i])
    }

    /// The egocentric acoustic map given to the policy: `side × side × 1`, the agent at row and
    /// column `side / 2` facing up; `stride` converts the pose's map cell to lattice nodes.
    pub fn egocentric(&self, pose: MapPose, side: u32, stride: u32) -> Vec<f32> {
        let half = (side / 2) as i32;
        let stride = stride as i32;
        let agent = MapPose {
            cell: super::MapCell::new(pose.cell.col.div_euclid(stride), pose.cell.row.div_euclid(stride)),
            heading: pose.heading,
        };
        let mut out = Vec::with_capacity(side as usize * side as usize);
        for row in 0..side as i32 {
            for col in 0..side as i32 {
                let node = agent.cell_at(half - row, col - half, 1);
                out.push(self.value(node.col, node.row));
            }
        }
        out
    }

    /// All values, row-major (for digests and viewers).
    pub fn values(&self) -> &[f32] {
        &self.values
    }
}

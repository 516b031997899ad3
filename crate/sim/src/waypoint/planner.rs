//! The waypoint planner (spec §4.3, `models/planner.py`): shortest paths on a 4-connected graph
//! of lattice nodes over the whole internal geometric map, built from what the map knows.
//!
//! * The graph starts as the full lattice (the map is empty, and unseen cells are free: planning
//!   is optimistic). The reference then keeps its largest connected component, which on the
//!   full lattice is all of it, so nothing is dropped here.
//! * After each map update, lattice nodes whose cell is blocked (obstacle and explored) are
//!   removed, and so are edges whose straight segment crosses a blocked cell. A MOVE_FORWARD
//!   that collides removes the edge ahead. Everything comes back at episode reset.
//! * One step: breadth-first search from the waypoint (unweighted shortest path; the paper says
//!   Dijkstra, which on an unweighted graph finds the same lengths). The agent's own node is
//!   always a path end, even if the map marks it. Of its neighbours one hop closer, the one
//!   straight ahead is preferred, then right, left, behind (fewest turns first; the reference
//!   leaves ties to networkx's insertion order). Next node ahead → MOVE_FORWARD, to the right
//!   → TURN_RIGHT, to the left → TURN_LEFT, behind → TURN_LEFT or TURN_RIGHT at random.
//! * No path: a random action from {MOVE_FORWARD, TURN_LEFT, TURN_RIGHT}, or from {TURN_LEFT,
//!   TURN_RIGHT} when the edge ahead is missing.
//!
//! All buffers are allocated once; a search marks nodes with a generation number instead of
//! clearing its tables, and stops once it reaches the agent.

use crate::agent::{Action, Rotation};
use crate::maps::{direction, CellRect, GeometricMap, MapCell, MapConfig, MapPose};
use crate::rng::Pcg32;

const NODE_REMOVED: u8 = 1;
/// The edge to the node at col + 1 is removed.
const EAST_CUT: u8 = 2;
/// The edge to the node at row + 1 is removed.
const SOUTH_CUT: u8 = 4;

#[derive(Clone, Debug)]
pub struct Planner {
    /// Lattice nodes a side.
    side: u32,
    /// Map cells per lattice step.
    stride: u32,
    /// Per lattice node (`row · side + col`): [`NODE_REMOVED`], [`EAST_CUT`], [`SOUTH_CUT`].
    flags: Vec<u8>,
    /// Generation of the search that last reached each node, and its hops to the target.
    reached_in: Vec<u32>,
    hops: Vec<u32>,
    queue: Vec<u32>,
    generation: u32,
}

impl Planner {
    pub fn new(config: &MapConfig) -> Planner {
        let side = config.lattice_nodes();
        let n = side as usize * side as usize;
        Planner {
            side,
            stride: config.stride(),
            flags: vec![0; n],
            reached_in: vec![0; n],
            hops: vec![0; n],
            queue: Vec::with_capacity(n),
            generation: 0,
        }
    }

    /// Restores every removed node and edge.
    pub fn reset(&mut self) {
        self.flags.fill(0);
    }

    /// The lattice node of a map cell (cells between nodes belong to the node above-left).
    pub fn node_of(&self, cell: MapCell) -> MapCell {
        let s = self.stride as i32;
        MapCell::new(cell.col.div_euclid(s), cell.row.div_euclid(s))
    }

    /// The map cell of a lattice node.
    pub fn cell_of(&self, node: MapCell) -> MapCell {
        let s = self.stride as i32;
        MapCell::new(node.col * s, node.row * s)
    }

    fn index(&self, node: MapCell) -> Option<usize> {
        let side = self.side as i32;
        ((0..side).contains(&node.col) && (0..side).contains(&node.row))
            .then(|| node.row as usize * self.side as usize + node.col as usize)
    }

    /// The node is on the lattice and not removed.
    pub fn has_node(&self, node: MapCell) -> bool {
        self.index(node).is_some_and(|i| self.flags[i] & NODE_REMOVED == 0)
    }

    /// Where the edge from `node` one step along `heading` is recorded: (node index, flag).
    fn edge_slot(&self, node: MapCell, heading: Rotation) -> Option<(usize, u8)> {
        let step = direction(heading);
        let other = node.offset(step, 1);
        let (a, b) = (self.index(node)?, self.index(other)?);
        Some(match (step.col, step.row) {
            (1, _) => (a, EAST_CUT),
            (-1, _) => (b, EAST_CUT),
            (_, 1) => (a, SOUTH_CUT),
            _ => (b, SOUTH_CUT),
        })
    }

    /// The neighbour of `node` along `heading`, if the edge exists (`node` itself may be
    /// removed: the agent stands on it whatever the map says).
    pub fn neighbour(&self, node: MapCell, heading: Rotation) -> Option<MapCell> {
        let (i, cut) = self.edge_slot(node, heading)?;
        let other = node.offset(direction(heading), 1);
        (self.flags[i] & cut == 0 && self.has_node(other)).then_some(other)
    }

    /// Removes the edge from `node` along `heading` (a collision).
    pub fn cut_edge(&mut self, node: MapCell, heading: Rotation) {
        if let Some((i, cut)) = self.edge_slot(node, heading) {
            self.flags[i] |= cut;
        }
    }

    /// Removes the nodes and edges that the map cells in `touched` now block.
    pub fn update(&mut self, map: &GeometricMap, touched: CellRect) {
        let s = self.stride as i32;
        let side = self.side as i32;
        let (lo, hi) = (self.node_of(touched.min), self.node_of(touched.max));
        // An edge from the node before `lo` may cross the rectangle too.
        for row in (lo.row - 1).max(0)..=hi.row.min(side - 1) {
            for col in (lo.col - 1).max(0)..=hi.col.min(side - 1) {
                let node = MapCell::new(col, row);
                let cell = self.cell_of(node);
                let i = row as usize * self.side as usize + col as usize;
                if map.is_blocked(cell) {
                    self.flags[i] |= NODE_REMOVED;
                }
                if col + 1 < side && (1..s).any(|t| map.is_blocked(MapCell::new(cell.col + t, cell.row))) {
                    self.flags[i] |= EAST_CUT;
                }
                if row + 1 < side && (1..s).any(|t| map.is_blocked(MapCell::new(cell.col, cell.row + t))) {
                    self.flags[i] |= SOUTH_CUT;
                }
            }
        }
    }

    /// Hops from `from` to `target` on the current graph; `None` if `target` is not in the
    /// graph or not reachable. Leaves the search's marks for [`Planner::next_action`].
    pub fn hops(&mut self, from: MapCell, target: MapCell) -> Option<u32> {
        let (Some(from_index), Some(target_index)) = (self.index(from), self.index(target)) else {
            return None;
        };
        if !self.has_node(target) {
            return None;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            // Wrapped after 2³² searches: old marks could collide, so forget them.
            self.reached_in.fill(0);
            self.generation = 1;
        }
        let generation = self.generation;
        self.reached_in[target_index] = generation;
        self.hops[target_index] = 0;
        if from_index == target_index {
            return Some(0);
        }
        self.queue.clear();
        self.queue.push(target_index as u32);
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            let node = MapCell::new((u % self.side as usize) as i32, (u / self.side as usize) as i32);
            for heading in Rotation::ALL {
                let next = node.offset(direction(heading), 1);
                let Some((slot, cut)) = self.edge_slot(node, heading) else { continue };
                let Some(v) = self.index(next) else { continue };
                if self.flags[slot] & cut != 0 || self.reached_in[v] == generation {
                    continue;
                }
                if v != from_index && self.flags[v] & NODE_REMOVED != 0 {
                    continue;
                }
                self.reached_in[v] = generation;
                self.hops[v] = self.hops[u] + 1;
                if v == from_index {
                    return Some(self.hops[v]);
                }
                self.queue.push(v as u32);
            }
        }
        None
    }

    /// The next primitive action from `pose` towards `target`, and whether a path exists.
    /// Without one the action is random (see the module doc).
    pub fn next_action(&mut self, pose: MapPose, target: MapCell, rng: &mut Pcg32) -> (Action, bool) {
        let from = self.node_of(pose.cell);
        let target = self.node_of(target);
        let Some(hops) = self.hops(from, target) else {
            let ahead_open = self.neighbour(from, pose.heading).is_some();
            let action = if ahead_open {
                [Action::MoveForward, Action::TurnLeft, Action::TurnRight][rng.below(3) as usize]
            } else {
                [Action::TurnLeft, Action::TurnRight][rng.below(2) as usize]
            };
            return (action, false);
        };
        if hops == 0 {
            return (Action::Stop, true);
        }
        let h = pose.heading;
        for (heading, action) in [
            (h, Action::MoveForward),
            (h.right(), Action::TurnRight),
            (h.left(), Action::TurnLeft),
            (h.left().left(), Action::TurnLeft),
        ] {
            let Some(next) = self.neighbour(from, heading) else { continue };
            let Some(v) = self.index(next) else { continue };
            if self.reached_in[v] == self.generation && self.hops[v] + 1 == hops {
                if heading == h.left().left() {
                    let turn = [Action::TurnLeft, Action::TurnRight][rng.below(2) as usize];
                    return (turn, true);
                }
                return (action, true);
            }
        }
        // Unreachable: a path of `hops` starts with a neighbour one hop closer.
        (Action::TurnLeft, true)
    }
}

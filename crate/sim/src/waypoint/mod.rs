//! AV-WaN's waypoint action space (spec §4.3): a 9 × 9 lattice of waypoints around the agent,
//! one lattice step apart (0.5 m in the apartment family, 1.0 m in the house family), the
//! planner that walks to one ([`planner`]), the waypoint-level env ([`env`](mod@env)) and the
//! Direction Follower baseline that drives it from a direction-of-arrival estimate
//! ([`direction_follower`]).
//!
//! Waypoint `a` (0..81) is row `a / 9`, column `a % 9` of the egocentric grid drawn with the
//! agent facing up: `4 − row` lattice steps ahead and `column − 4` to the right. The centre,
//! [`Waypoint::STOP`] (40), is the agent's own cell and means STOP.

pub mod direction_follower;
pub mod env;
pub mod planner;

pub use env::{
    record_waypoint, PrimitiveArrival, WaypointEnd, WaypointEnv, WaypointEnvConfig, WaypointExecution, WaypointInfo,
    WaypointObservation, WaypointStepResult,
};
pub use planner::Planner;

use serde::{Deserialize, Serialize};

/// Waypoints along a side of the grid.
pub const WAYPOINT_SIDE: u32 = 9;
/// Size of the action space, 9 × 9.
pub const WAYPOINT_COUNT: u32 = WAYPOINT_SIDE * WAYPOINT_SIDE;
/// Most primitive steps one waypoint may take (`PREDICTION_INTERVAL`).
pub const MAX_STEPS_PER_WAYPOINT: u32 = 10;
const HALF_SIDE: i32 = (WAYPOINT_SIDE / 2) as i32;

/// A waypoint index, checked to be in `0..81`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "u32", into = "u32")]
pub struct Waypoint(u32);

impl Waypoint {
    /// The centre of the grid: STOP.
    pub const STOP: Waypoint = Waypoint(WAYPOINT_COUNT / 2);

    pub fn new(index: u32) -> Result<Waypoint, WaypointError> {
        if index < WAYPOINT_COUNT {
            Ok(Waypoint(index))
        } else {
            Err(WaypointError::OutOfRange { index })
        }
    }

    /// The waypoint `forward` lattice steps ahead and `right` to the right, if on the grid.
    pub fn from_offset(forward: i32, right: i32) -> Option<Waypoint> {
        let (row, col) = (HALF_SIDE - forward, right + HALF_SIDE);
        let side = WAYPOINT_SIDE as i32;
        ((0..side).contains(&row) && (0..side).contains(&col)).then(|| Waypoint((row * side + col) as u32))
    }

    pub fn index(self) -> u32 {
        self.0
    }

    pub fn is_stop(self) -> bool {
        self == Waypoint::STOP
    }

    /// (lattice steps ahead, lattice steps to the right).
    pub fn offset(self) -> (i32, i32) {
        let (row, col) = ((self.0 / WAYPOINT_SIDE) as i32, (self.0 % WAYPOINT_SIDE) as i32);
        (HALF_SIDE - row, col - HALF_SIDE)
    }
}

impl TryFrom<u32> for Waypoint {
    type Error = WaypointError;
    fn try_from(index: u32) -> Result<Waypoint, WaypointError> {
        Waypoint::new(index)
    }
}

impl From<Waypoint> for u32 {
    fn from(w: Waypoint) -> u32 {
        w.0
    }
}

/// Why a waypoint env could not be built or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WaypointError {
    #[error("waypoint index {index} is out of range: the action space has {WAYPOINT_COUNT} waypoints (0..{WAYPOINT_COUNT}, {} = STOP)", WAYPOINT_COUNT / 2)]
    OutOfRange { index: u32 },
    #[error(transparent)]
    Env(#[from] crate::env::EnvError),
    #[error(transparent)]
    Maps(#[from] crate::maps::MapConfigError),
    #[error("scene \"{scene}\": navigation grid {grid_m} m differs from the waypoint lattice maps.lattice_m = {lattice_m} m (use the map config of the scene's family)")]
    LatticeMismatch { scene: String, grid_m: f32, lattice_m: f32 },
}

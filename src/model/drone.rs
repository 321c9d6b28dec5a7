use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Index of a drone in the swarm `V = {v_1 … v_n}`; drones are numbered `0..n`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct DroneId(pub u32);

impl DroneId {
    /// The drone's index as a `usize`, for indexing per-drone arrays.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for DroneId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "d{}", self.0)
    }
}

/// A drone's state `s`: position and velocity (the paper's velocity-controlled state without
/// orientation, which a light show does not need).
#[derive(Copy, Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct DroneState {
    /// Position of the drone's centre, metres, z up.
    pub position: Vec3,
    /// Velocity, metres per second.
    pub velocity: Vec3,
}

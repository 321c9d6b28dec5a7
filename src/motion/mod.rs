//! Drone motion: the physical [`Limits`], [`Trajectory`] as timed waypoints with straight lines
//! between them (the paper's straight-line motions with start delays), and continuous-time
//! separation: the exact closest approach of two linear motions and a uniform-grid broad phase
//! ([`SpatialHash`]) so that checking a step of thousands of drones is near-linear.

mod grid;
mod limits;
mod separation;
mod trajectory;

pub(crate) use grid::floor_to_i32;
pub use grid::{Cell, CellRange, SpatialHash};
pub use limits::Limits;
pub use separation::{DelayedMove, closest_approach, min_distance_delayed, min_distance_paths};
pub use trajectory::{Trajectory, TrajectoryError, Waypoint};

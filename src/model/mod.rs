//! The paper's problem model (§IV): drones and their states, pixels, frames, pixel trajectory
//! tracking specifications Ω, the frame tree with its decision variables, formations and plans,
//! and the [`Show`] — what a swarm actually flew. The model holds data and checks its own
//! invariants; it makes no planning decisions.

mod drone;
mod frame;
mod pixel;
mod plan;
mod show;
mod tree;

pub use drone::{DroneId, DroneState};
pub use frame::{Frame, FrameError};
pub use pixel::{Pixel, Rgb};
pub use plan::{ContingencyPlan, FramePlan, NO_DRONE, NO_PIXEL};
pub use show::{DroneTrack, LightKey, Show, ShownFrame};
pub use tree::{DecisionVariable, FrameId, FrameNode, FrameTree, TrackedPixel, TreeError};

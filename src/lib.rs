//! # swarmcade
//!
//! A drone swarm as an interactive game display. Data flows one way:
//!
//! ```text
//! game ──frames──▶ frame tree ──▶ planner (SPICOMP) ──plan──▶ controller / sim ──states──▶ renderer
//!                                                                   │
//!                                                                   └──▶ verify, export
//! ```
//!
//! * [`model`] holds the paper's objects (§IV of "Contingency Formation Planning for Interactive
//!   Drone Light Shows"): drones, pixels, frames, frame trees, formations and plans, and the flown
//!   [`model::Show`].
//! * [`motion`] holds the physics: [`motion::Limits`], timed-waypoint trajectories and
//!   continuous-time separation with a broad phase.
//! * [`planner`] solves the frame transformation problem and the pixel contingency formation
//!   planning problem (SPICOMP).
//! * [`controller`] runs the paper's Algorithm 1 over a game; [`sim`] turns plans into flown
//!   trajectories and lights; [`verify`] judges a flown show independently of the planner.
//! * [`game`] is the authoring API: a world of entities, systems and the [`game::Game`] trait.
//! * [`export`] reads and writes show files (and other show software's formats).
//! * `render` (cargo feature `render`) draws the swarm with wgpu.
//! * [`app`] is the whole command line (`play`, `run`, `screenshot`, `record`, …) for any set
//!   of games: a game crate's `main` is one call, [`app::main`]; [`prelude`] is what a game's
//!   code needs in one `use`.
//!
//! World frame everywhere: metres, seconds, z up, ground at z = 0.

pub mod app;
pub mod controller;
pub mod export;
pub mod game;
pub mod model;
pub mod motion;
pub mod planner;
#[cfg(feature = "render")]
pub mod render;
pub mod sim;
pub mod verify;

/// What a game's code needs, in one `use swarmcade::prelude::*;`: the authoring API and the
/// types its signatures use (glam's vectors, colours, `Arc`).
pub mod prelude {
    pub use crate::game::{
        Decision, Entity, EntityId, Game, KeyBinding, Motion, Sprite, SpritePixel, Tag, World,
    };
    pub use crate::model::Rgb;
    pub use glam::{Vec2, Vec3};
    pub use std::sync::Arc;
}

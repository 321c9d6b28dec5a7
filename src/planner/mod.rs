//! Formation planning: the frame planner (the paper's frame transformation problem,
//! Definition 2), SPICOMP for frame trees (Definition 4, §VI) and, as a chain-shaped tree, the
//! pixel formation planning problem over a sequence (Definition 3).
//!
//! The planner reads a [`crate::model::FrameTree`] and writes a
//! [`crate::model::ContingencyPlan`]; it knows nothing of games, rendering or files. Its plans
//! are judged by [`crate::verify`], which shares none of its code.
//!
//! Motion model: within one step every drone holds for a start delay and then flies a straight
//! line at constant velocity, arriving at the step's end (see [`crate::model::FramePlan`]). A
//! drone that shows a hopping pixel holds it lit for [`PlannerParams::hold_fraction`] of the
//! step before it may leave, so bullets and balls stay on screen for most of their tick.

mod bitset;
mod initial;
mod spicomp;

pub use initial::{ParkingVolume, initial_formation};
pub use spicomp::{PlanReport, Spicomp};

use crate::model::{FrameId, TreeError};
use glam::Vec3;
use std::time::Duration;
use thiserror::Error;

/// Tunable parameters of the planner (a plain struct, like rapier's `IntegrationParameters`).
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerParams {
    /// Seed of the planner's random sampling: same seed, same tree → same plan.
    pub seed: u64,
    /// `Trial_max`: fresh samples per frame before backtracking to the parent (paper: 20).
    pub trial_max: u32,
    /// Stop planning after this much wall-clock time and say so (`None`: no limit). The budget
    /// only ever stops the planner; it never changes which plan is found.
    pub time_budget: Option<Duration>,
    /// Stop planning after this many trials in one call and say so (`None`: no limit). Unlike
    /// the time budget it does not depend on the machine or its load, so a show planned under
    /// it is the same on every run with the same seed and inputs.
    pub trial_budget: Option<u32>,
    /// Stop planning after this many conflict queries in one call — one drone's step checked
    /// against its neighbours, the planner's unit of work; each trial is charged a quarter of a
    /// query per drone for its set-up — and say so (`None`: no limit).
    /// Like the trial budget it gives the same show on every run with the same seed and inputs;
    /// unlike trials, whose cost varies a hundredfold, queries track time closely (about
    /// 1.1 µs each on the 2-core development machine; see docs/experiments.md).
    pub work_budget: Option<u64>,
    /// The backward search (RelocateHidden). Off: hidden drones are placed by the forward search
    /// alone, one step at a time (the paper's comparison).
    pub backward_search: bool,
    /// With the backward search, a frame whose only unserved pixels no drone could reach by
    /// the frame even flying straight at full speed is planned short at once (counted in
    /// [`Spicomp::shortfalls`], drones sent on their way to what it misses) instead of
    /// failing: a live show gains nothing by trying it again each tick until it is due, and the
    /// frames below it wait. Likewise a frame whose trials have all failed once is planned
    /// short of what its trials leave unserved at its next attempt. Off (the default), such a
    /// frame fails with [`PlanError::Unreachable`], as a scenario that cannot be flown should.
    /// The engine turns it on where frames may go short at all (`EngineConfig::short_when_due`
    /// and a longest hold).
    pub short_when_unreachable: bool,
    /// `ε` in the sampling weight `1 / (D + ε)`, metres.
    pub epsilon: f32,
    /// Fraction of a step a drone holds a hopping pixel lit before it may move on.
    pub hold_fraction: f32,
    /// Fraction of the physical reach the planner plans with (`D_max_assign` = this × reach),
    /// leaving a margin under the speed limit.
    pub reach_margin: f32,
    /// Extra clearance over the safe distance the planner keeps, metres, so rounding in files
    /// never turns a plan into a breach.
    pub clearance_margin: f32,
    /// Most backtracks (re-planning a parent frame) in one call before giving up.
    pub max_backtracks: u32,
    /// Most candidate drones tried for one pixel in the backward search, per trial.
    pub relocation_candidates: u32,
    /// A plane parallel to the display where hidden drones travel sideways; relocations leave
    /// their plane along its normal, cross in it, and come in along the normal, so they never
    /// brush past drones waiting in the parking or display planes. `None`: straight lines only.
    pub transit: Option<TransitPlane>,
}

/// The planes `{p : p · normal = offset + k × lane_spacing}`, `k < lanes`, hidden drones cross
/// in: more lanes, less crossing traffic in each.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TransitPlane {
    /// Unit normal (for a display in the x–z plane: +y).
    pub normal: Vec3,
    /// Offset of the first lane along the normal, metres.
    pub offset: f32,
    /// Number of parallel lanes.
    pub lanes: u32,
    /// Distance between lanes, metres (at least the safe distance).
    pub lane_spacing: f32,
    /// Offset along the normal of the plane where idle drones park: drones left idle between
    /// the display and this plane go back to it.
    pub parking: f32,
}

impl Default for PlannerParams {
    fn default() -> PlannerParams {
        PlannerParams {
            seed: 0,
            trial_max: 20,
            time_budget: None,
            trial_budget: None,
            work_budget: None,
            backward_search: true,
            short_when_unreachable: false,
            epsilon: 0.05,
            hold_fraction: 0.6,
            reach_margin: 0.995,
            clearance_margin: 0.01,
            max_backtracks: 64,
            relocation_candidates: 12,
            transit: None,
        }
    }
}

/// Why planning failed. Each variant carries the numbers that explain it.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlanError {
    /// A frame has more pixels than there are drones.
    #[error("frame at tick {tick} has {pixels} pixels but the swarm has only {drones} drones")]
    TooFewDrones {
        /// Tick of the frame.
        tick: u64,
        /// Its pixel count.
        pixels: usize,
        /// Number of drones.
        drones: usize,
    },
    /// A tracked pixel moves farther in one step than a drone can fly.
    #[error(
        "tracked pixel {pixel} of the frame at tick {tick} moves {distance:.2} m in one step; a drone flies at most {reach:.2} m"
    )]
    TrackTooFast {
        /// Tick of the child frame.
        tick: u64,
        /// Index of the end pixel in the child frame.
        pixel: u32,
        /// Distance it moves.
        distance: f32,
        /// Reach in one step.
        reach: f32,
    },
    /// Two tracked pixels' prescribed motions come closer than the safe distance.
    #[error(
        "tracked pixels {a} and {b} of the frame at tick {tick} pass {distance:.2} m apart, under the safe distance"
    )]
    TrackedConflict {
        /// Tick of the child frame.
        tick: u64,
        /// One end pixel.
        a: u32,
        /// The other end pixel.
        b: u32,
        /// Their closest approach.
        distance: f32,
    },
    /// No drone can reach a pixel in time.
    #[error(
        "frame at tick {tick} is {short} pixel(s) short: no free drone can reach pixel {pixel} at {position} by t = {time:.2} s (the first dark drone that could get there is {nearest_distance:.2} m away and would arrive at t = {nearest_arrival:.2} s) after {trials} trials"
    )]
    Unreachable {
        /// The frame.
        frame: FrameId,
        /// Its tick.
        tick: u64,
        /// Its designated time.
        time: f64,
        /// How many pixels had no drone on the last trial.
        short: usize,
        /// One unreachable pixel.
        pixel: usize,
        /// Its position.
        position: Vec3,
        /// Distance to the pixel from the earliest free position of the dark drone that could
        /// be there first.
        nearest_distance: f32,
        /// When that drone could be there at the earliest (straight line, full speed).
        nearest_arrival: f64,
        /// Trials made.
        trials: u32,
    },
    /// An idle drone cannot get out of a moving drone's way within one step.
    #[error(
        "frame at tick {tick}: idle drone d{drone} at {position} cannot get out of the way of d{by} in one step after {trials} trials"
    )]
    Boxed {
        /// Tick of the frame.
        tick: u64,
        /// The boxed-in drone.
        drone: u32,
        /// Where it was.
        position: Vec3,
        /// The drone coming at it (usually carrying a tracked sprite pixel).
        by: u32,
        /// Trials made.
        trials: u32,
    },
    /// The time budget ran out.
    #[error("time budget of {budget_ms:.1} ms ran out with {unplanned} frame(s) still unplanned")]
    OutOfTime {
        /// The budget.
        budget_ms: f64,
        /// Frames left without a plan.
        unplanned: usize,
    },
    /// The trial budget ran out.
    #[error("trial budget of {budget} trials ran out with {unplanned} frame(s) still unplanned")]
    OutOfTrials {
        /// The budget.
        budget: u32,
        /// Frames left without a plan.
        unplanned: usize,
    },
    /// The work budget ran out.
    #[error(
        "work budget of {budget} conflict queries ran out with {unplanned} frame(s) still unplanned"
    )]
    OutOfWork {
        /// The budget.
        budget: u64,
        /// Frames left without a plan.
        unplanned: usize,
    },
    /// The parking volume is too small for the hidden drones at the safe distance.
    #[error(
        "could place only {placed} of {wanted} hidden drones in the parking volume {min}..{max} at the safe distance; enlarge it or use fewer drones"
    )]
    NoRoomToPark {
        /// Drones placed before giving up.
        placed: usize,
        /// Drones to place.
        wanted: usize,
        /// Volume's low corner.
        min: Vec3,
        /// Volume's high corner.
        max: Vec3,
    },
    /// The root frame has no plan: give the planner an initial formation.
    #[error("the root frame has no plan (no initial formation)")]
    NoRootPlan,
    /// The frame tree itself is inconsistent.
    #[error(transparent)]
    Tree(#[from] TreeError),
}

impl PlanError {
    /// Whether the call stopped because its time, trial or work budget ran out (the tree may
    /// still be plannable with more), rather than on a frame it could not plan.
    pub fn is_budget_spent(&self) -> bool {
        matches!(
            self,
            PlanError::OutOfTime { .. }
                | PlanError::OutOfTrials { .. }
                | PlanError::OutOfWork { .. }
        )
    }

    /// A short name of the kind of failure, for grouping (e.g. the causes of held ticks).
    pub fn kind(&self) -> &'static str {
        match self {
            PlanError::TooFewDrones { .. } => "too few drones",
            PlanError::TrackTooFast { .. } => "sprite too fast",
            PlanError::TrackedConflict { .. } => "tracked pixels collide",
            PlanError::Unreachable { .. } => "pixel unreachable",
            PlanError::Boxed { .. } => "idle drone boxed in",
            PlanError::OutOfTime { .. } => "time budget spent",
            PlanError::OutOfTrials { .. } => "trial budget spent",
            PlanError::OutOfWork { .. } => "work budget spent",
            PlanError::NoRoomToPark { .. } => "no room to park",
            PlanError::NoRootPlan => "no root plan",
            PlanError::Tree(_) => "frame tree",
        }
    }
}

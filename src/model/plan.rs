use super::tree::FrameId;
use glam::Vec3;

/// Marks a drone that shows no pixel in a [`FramePlan`].
pub const NO_PIXEL: u32 = u32::MAX;
/// Marks a pixel that no drone shows in a [`FramePlan`].
pub const NO_DRONE: u32 = u32::MAX;

/// The plan at one frame of the tree: the formation `S` at the frame's time, the assignment
/// `g` of its pixels to drones, and — for a non-root frame — the formation plan `Π` that brings
/// the swarm there from the parent's formation.
///
/// Each drone's motion from the parent frame's time `t_p` to this frame's time `t_p + step`
/// holds at its parent position for `depart[i]` seconds (the paper's start delay; a drone that
/// just showed a hopping pixel holds it lit) and then moves in a straight line at constant
/// velocity to `positions[i]`, arriving exactly at the frame's time.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    /// Drone positions at the frame's time (the formation).
    pub positions: Vec<Vec3>,
    /// Per-drone start delay, seconds after the parent frame's time.
    pub depart: Vec<f32>,
    /// Drone → index of the pixel it shows at this frame's time, or [`NO_PIXEL`].
    pub pixel_of: Vec<u32>,
    /// Pixel → drone showing it, or [`NO_DRONE`] while unassigned.
    pub drone_of: Vec<u32>,
}

impl FramePlan {
    /// A plan where every drone holds `positions` and nothing is lit, for a frame of
    /// `pixel_count` pixels (all still unassigned).
    pub fn holding(positions: Vec<Vec3>, pixel_count: usize) -> FramePlan {
        let n = positions.len();
        FramePlan {
            positions,
            depart: vec![0.0; n],
            pixel_of: vec![NO_PIXEL; n],
            drone_of: vec![NO_DRONE; pixel_count],
        }
    }

    /// Number of drones.
    pub fn drone_count(&self) -> usize {
        self.positions.len()
    }

    /// Assigns pixel `pixel` to drone `drone`.
    pub fn assign(&mut self, pixel: usize, drone: usize) {
        self.pixel_of[drone] = pixel as u32;
        self.drone_of[pixel] = drone as u32;
    }

    /// Whether every pixel has a drone.
    pub fn is_complete(&self) -> bool {
        self.drone_of.iter().all(|&d| d != NO_DRONE)
    }

    /// Where the drones showing a pixel are.
    pub fn lit_positions(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.positions
            .iter()
            .zip(&self.pixel_of)
            .filter(|&(_, &p)| p != NO_PIXEL)
            .map(|(&at, _)| at)
    }

    /// The pixels still without a drone.
    pub fn unassigned_pixels(&self) -> impl Iterator<Item = usize> + '_ {
        self.drone_of
            .iter()
            .enumerate()
            .filter(|&(_, &d)| d == NO_DRONE)
            .map(|(p, _)| p)
    }
}

/// A contingency formation plan `Π`: a [`FramePlan`] for every planned frame of a frame tree,
/// keyed by [`FrameId`]. The formation plan `Π_{k1,k2}` of an edge is the child's plan read
/// against its parent's formation.
#[derive(Clone, Debug, Default)]
pub struct ContingencyPlan {
    slots: Vec<Option<(u32, FramePlan)>>,
    len: usize,
}

impl ContingencyPlan {
    /// An empty plan.
    pub fn new() -> ContingencyPlan {
        ContingencyPlan::default()
    }

    /// The plan of `frame`, if planned.
    pub fn get(&self, frame: FrameId) -> Option<&FramePlan> {
        match self.slots.get(frame.slot()) {
            Some(Some((generation, plan))) if *generation == frame.generation() => Some(plan),
            _ => None,
        }
    }

    /// Mutable access to the plan of `frame`.
    pub fn get_mut(&mut self, frame: FrameId) -> Option<&mut FramePlan> {
        match self.slots.get_mut(frame.slot()) {
            Some(Some((generation, plan))) if *generation == frame.generation() => Some(plan),
            _ => None,
        }
    }

    /// Whether `frame` has a plan.
    pub fn contains(&self, frame: FrameId) -> bool {
        self.get(frame).is_some()
    }

    /// Stores the plan of `frame`, returning the one it replaces.
    pub fn insert(&mut self, frame: FrameId, plan: FramePlan) -> Option<FramePlan> {
        if self.slots.len() <= frame.slot() {
            self.slots.resize_with(frame.slot() + 1, || None);
        }
        let old = self.slots[frame.slot()].replace((frame.generation(), plan));
        match old {
            Some((generation, plan)) if generation == frame.generation() => Some(plan),
            _ => {
                self.len += 1;
                None
            }
        }
    }

    /// Drops the plan of `frame`.
    pub fn remove(&mut self, frame: FrameId) -> Option<FramePlan> {
        let slot = self.slots.get_mut(frame.slot())?;
        match slot {
            Some((generation, _)) if *generation == frame.generation() => {
                self.len -= 1;
                slot.take().map(|(_, p)| p)
            }
            _ => None,
        }
    }

    /// Number of planned frames.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is planned.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

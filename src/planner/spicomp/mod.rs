//! SPICOMP: sampling-based pixel contingency formation planning (§VI).
//!
//! Frames are planned in depth-first order from the root. For each new frame the **forward
//! search** keeps tracked pixels on their drones, gives each hopping pixel a drone within one
//! step's reach by RandomAssignment (weights `1/(D+ε)`, most-constrained pixel first), and
//! resolves conflicts: a conflicting hopper is re-sampled, an idle drone in a tracked sprite's
//! way steps aside. The **backward search** (RelocateHidden) then serves the pixels still
//! without a drone: for every free drone it finds the earliest frame on the branch from which
//! the drone is idle everywhere below (so rewriting its motion cannot disturb any other
//! branch), keeps the drones that can reach the pixel in time, samples one, and plans its
//! relocation as a straight line checked against everything already planned — on the branch
//! and, where the drone now holds a new place, in the branches hanging off it.
//!
//! With the backward search off (the paper's comparison) the forward search places the hidden
//! drones itself: each step, for every pixel of the frames already below that needs a fresh
//! drone, the nearest free drone flies one step towards it.
//!
//! Up to `Trial_max` fresh samples are tried per frame; a frame that still fails sends the
//! search back to re-plan its parent (only frames planned in the same call: frames planned
//! earlier are verified and may already be flying). Plans of frames that stay in the tree are
//! kept between calls, so a call that adds no frame costs almost nothing (the paper's reuse).

use super::bitset::BitSet;
use super::{PlanError, PlannerParams};
use crate::model::{ContingencyPlan, FrameId, FramePlan, FrameTree, NO_DRONE, NO_PIXEL};
use crate::motion::{DelayedMove, Limits, SpatialHash, min_distance_delayed};
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustc_hash::{FxHashMap, FxHashSet};
use std::cell::Cell;
use std::sync::Arc;
use std::time::{Duration, Instant};

mod backward;
mod conflicts;
mod draft;
mod forward;
mod loss;
mod motion;
mod pathfind;
mod search;
mod store;
mod supply;
mod sweep;

use sweep::SweepMemo;

/// What one call of [`Spicomp::plan`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanReport {
    /// Frames planned in this call.
    pub planned_frames: usize,
    /// Hopping pixels served by the forward search.
    pub forward_assignments: usize,
    /// Hopping pixels served by relocating a hidden drone (backward search).
    pub relocations: usize,
    /// Idle drones moved out of a tracked sprite's way.
    pub dodges: usize,
    /// Hidden drones moved one step towards a pixel of a later frame by the forward search
    /// (only with the backward search off).
    pub steered: usize,
    /// Trials made over all frames.
    pub trials: u32,
    /// Times the search went back to re-plan a parent frame.
    pub backtracks: u32,
    /// Pixels no drone could reach in time that got a drone sent their way.
    pub late_dispatches: usize,
    /// Planned subtrees sent back for planning again because a relocation changed a drone's
    /// state where they fork off.
    pub replans: u32,
    /// Wall-clock time of the call.
    pub elapsed: Duration,
}

/// Planner-side bookkeeping of one planned frame.
#[derive(Clone, Debug)]
struct FrameAux {
    /// Drones by their position at this frame's time (the broad phase for this step).
    grid: SpatialHash,
    /// Drones active at this frame: lit, or moved during the step into it.
    own: BitSet,
    /// Drones firmly active anywhere in this frame's planned subtree (including itself): lit,
    /// or with a move that serves a pixel or carries the drone along the conveyor. A relocation
    /// for a pixel on another branch may rewrite the other loose moves there (step-backs,
    /// dodges, errands), as on its own branch: counted busy, they kept the dark drones of a full
    /// contingency tree from the bullets they could reach. The conveyor's stay binding: free
    /// to take, the drones it brings to where a wave will come were taken for bullets in the
    /// sibling branches, and the invaders' waves went short on more seeds.
    subtree: BitSet,
    /// Active drones whose move into this frame serves no pixel (see [`Draft::loose`]): on
    /// the branch, a relocation may still rewrite it. Counted busy, such a drone was lost to
    /// the pixel it had just left: a dark drone backing out of a pit in the jumper's floor
    /// could not come back when the floor lit there again a second later.
    loose: BitSet,
    /// Of the loose drones, those the conveyor moved into this frame (see
    /// [`FrameAux::subtree`]).
    conveyed: BitSet,
}

/// One logged change to a committed frame, undone when a trial fails.
#[derive(Clone, Debug)]
enum Undo {
    Motion {
        frame: FrameId,
        drone: u32,
        position: Vec3,
        depart: f32,
    },
    Own {
        frame: FrameId,
        drone: u32,
        was: bool,
    },
    Subtree {
        frame: FrameId,
        drone: u32,
        was: bool,
    },
    Loose {
        frame: FrameId,
        drone: u32,
        was: bool,
    },
    /// An intent added to a frame.
    Intent { frame: FrameId },
}

/// How far below a frame the planner looks for pixels that pre-positioned drones wait for.
const LOOKAHEAD_TICKS: u64 = 8;

/// Drones per conflict query a trial is charged for its set-up in the work budget. Measured
/// when it was set, a trial's fixed cost was about 0.25 µs per drone and a query about 1 µs.
/// Since the frames of a tick share their openings' sweeps, a frame's time at 16,000 drones
/// follows its queries alone (about 3.4 µs each, all in), and this charge stands for the
/// work around them.
const TRIAL_QUERIES_PER_DRONE: usize = 4;
/// What a conflict probe's spread allows beyond the reach its candidates keep within (their
/// rounding).
const SPREAD_SLACK: f32 = 1e-3;

/// Most planned subtrees one call may send back for planning again.
const MAX_REPLANS_PER_CALL: u32 = 512;

/// Working drones per pixel under which, after losses, a frame may go short for good: with
/// so few spares a complete frame is rarely found in time (at γ = 1.05 almost no gameplay
/// plans, docs/experiments.md), so the show degrades instead of holding.
const DEGRADED_BELOW_RATIO: f32 = 1.25;

/// Trials in a row short of exactly the same pixels after which a frame is given up early.
const FUTILE_TRIALS: u32 = 4;

/// Idle drones in the way that one pixel's relocation may send back to parking (each push is
/// another relocation to plan and check).
const MAX_PUSHES_PER_PIXEL: u32 = 2;

/// Why one trial failed.
enum TrialFailure {
    /// No sample can fix this (the frame tree itself is infeasible).
    Fatal(PlanError),
    /// These pixels found no drone this time.
    Short(Vec<usize>),
    /// An idle drone could not get out of a moving drone's way.
    Boxed {
        /// The drone in the way.
        drone: u32,
        /// Where it was.
        at: Vec3,
        /// The drone it could not escape.
        by: u32,
    },
}

/// A frame being planned: its formation, assignment and broad phase, before it is committed.
#[derive(Clone)]
struct Draft {
    plan: FramePlan,
    grid: SpatialHash,
    own: BitSet,
    /// Drones carrying a tracked pixel (fixed by the specification).
    tracked: BitSet,
    /// Drones given a hopping pixel by the forward search in this trial.
    hopper: BitSet,
    /// Drones lost mid-show: they take no pixel, and hold where they are or back out of the
    /// display (see [`Spicomp::lost_exit_step`]).
    lost: BitSet,
    /// The frame's pixel positions, for keeping idle drones off pixels still to be served.
    pixels: Vec<Vec3>,
    pixel_grid: Arc<SpatialHash>,
    /// Planned subtrees off the branch to plan again once this frame is committed (a
    /// relocation changed a drone's state at their fork).
    replan: Vec<FrameId>,
    /// Sprite pixels let go because a lost drone boxes in the drone in their way: shown
    /// short for this frame (reported) rather than the show holding.
    short_by_loss: FxHashSet<usize>,
    /// Idle drones that only backed away this step from a tracked sprite (towards parking,
    /// sideways where straight back was taken): a relocation may still take them. (A drone
    /// dodged out of a move's way is not among them; it is only [`Draft::loose`].)
    aside: BitSet,
    /// Drones let go of the tracked pixel they could not carry past the drone in its way (a
    /// frame let go short): dark where they stand for this frame, and given no other pixel.
    /// Handed back the same pixel as a hop, a drone lit in both frames moved off its
    /// straight line, the step check refused it every tick, and the show held for good
    /// (shapes seed 111, conveyor freed: 282 ticks).
    benched: BitSet,
    /// Dark drones whose move this step serves no pixel (back towards parking, out of a
    /// sprite's way, along the conveyor): kept in [`FrameAux::loose`] once committed.
    loose: BitSet,
    /// Of the loose drones, those moved by the conveyor: kept in [`FrameAux::conveyed`].
    conveyed: BitSet,
    /// Drones whose move this step gives way to anything it conflicts with (they stop
    /// instead): those flying on along a relocation planned in another branch, and lost drones
    /// backing out of the display.
    continuing: BitSet,
    /// Where the frames just below this one need fresh drones (pixels no drone carries in):
    /// an idle drone waiting there, pre-positioned, stays.
    upcoming: Arc<Upcoming>,
    /// The tracked drones where the opening put them, in cells of the watch radius of
    /// [`Spicomp::retreat_idle`]: built once a frame and shared by its trials. A trial may
    /// only untrack a drone, so a query of it checks [`Draft::tracked`] too.
    tracked_grid: Arc<SpatialHash>,
    /// What the last conflict sweep of this draft saw, so the next checks only what changed.
    sweep: SweepMemo,
}

/// Positions of pixels coming up that need fresh drones, with their broad phase.
#[derive(Clone, Debug)]
struct Upcoming {
    grid: SpatialHash,
    positions: Vec<Vec3>,
}

/// The SPICOMP planner, holding the contingency plan it maintains across calls.
#[derive(Clone, Debug)]
pub struct Spicomp {
    limits: Limits,
    params: PlannerParams,
    /// The display's unit normal, from `params.transit` (zero without one): normalised once,
    /// not in every per-drone test that asks for it.
    normal: Vec3,
    step: f64,
    drones: usize,
    plan: ContingencyPlan,
    aux: FxHashMap<FrameId, FrameAux>,
    rng: ChaCha8Rng,
    undo_log: Vec<Undo>,
    /// Drones lost mid-show.
    lost: BitSet,
    /// Frames up to this tick may be planned short of pixels (after a drone loss).
    short_until: Option<u64>,
    /// Frames up to this tick may go short on their first trial: the show has held as long
    /// as it may, and a full first trial of a frame short of a whole wave could spend the
    /// replan's budget before the short plan is made (the hold then outlasted its limit).
    short_at_once_until: Option<u64>,
    /// How many more planned subtrees this call may send back for planning again.
    replans_left: u32,
    /// Relocations under way at a frame: in a child planned later, the drone flies on.
    intents: FxHashMap<FrameId, Vec<Arc<Relocation>>>,
    /// Conflict queries made in this call (for the work budget).
    queries: Cell<u64>,
    /// Where the game will need fresh drones: idle hidden drones flow there.
    demand: supply::DemandMap,
    /// This call's stock of idle drones against demand.
    conveyor: supply::Conveyor,
    /// Frames this call planned short of pixels their parent did not miss.
    shortfalls: u32,
    /// Those of [`Spicomp::shortfalls`] short of a pixel some drone could have reached in time
    /// flying straight: what no trial served, not what no drone could make.
    reachable_shortfalls: u32,
    /// Unplanned frames whose trials have all failed once, in this call or an earlier one. In
    /// a live show (`short_when_unreachable`) such a frame's next attempt — once its parent
    /// is planned again, or in the next call — is planned short of what its trials cannot
    /// serve, drones sent on their way to it. Failing attempt after attempt, a frame left
    /// every frame below it unplanned: an invaders frame one pixel short (a drone 4.8 m away
    /// could make it, but no trial found it a clear way) failed for seven ticks, and the
    /// wave's frames below it were planned 3 ticks before they were due, 16 pixels short where
    /// 12 ticks would have served them.
    failed_before: FxHashSet<FrameId>,
    /// The last opening's conflict sweep, the next opening's starting point.
    opening_sweep: sweep::OpeningSweep,
}

/// A planned relocation of one hidden drone: timed waypoints, straight lines between them.
/// Only the end of the opening hold may fall inside a step; every other corner is at a tick.
#[derive(Clone, Debug)]
struct Relocation {
    drone: u32,
    start: Vec3,
    points: Vec<(f64, Vec3)>,
    /// What the drone does in each planned subtree hanging off the branch after it starts
    /// moving.
    off_path: Vec<(FrameId, OffPath)>,
    /// Cut at the frame short of its target (a drone sent on its way late): nothing to fly
    /// on in frames planned later, so the drone stays free for the replans to come.
    cut: bool,
}

/// A relocating drone in a planned subtree that forks off the branch while it is under way.
#[derive(Copy, Clone, Debug)]
enum OffPath {
    /// It flies the same relocation there too and waits at the target.
    Follow,
    /// It stops where it is at the fork and holds there.
    HoldAt(Vec3),
    /// The subtree is planned again, from the drone's state at the fork.
    Replan,
}

impl Relocation {
    fn at(&self, t: f64) -> Vec3 {
        let p = &self.points;
        if t <= p[0].0 {
            return p[0].1;
        }
        let last = p[p.len() - 1];
        if t >= last.0 {
            return last.1;
        }
        let i = p.partition_point(|w| w.0 <= t);
        let (a, b) = (p[i - 1], p[i]);
        if a.1 == b.1 {
            return a.1; // a hold: exactly still, so the step shows no phantom motion
        }
        let s = ((t - a.0) / (b.0 - a.0)) as f32;
        a.1 + (b.1 - a.1) * s
    }

    /// The step from `t0` to `t0 + step` as a delayed straight move.
    fn step_move(&self, t0: f64, step: f64) -> DelayedMove {
        let from = self.at(t0);
        let to = self.at(t0 + step);
        // The drone holds still (before its first waypoint, or on a repeated position) until its
        // first moving segment: that hold, if it ends inside the step, is the start delay.
        let moving_from = self
            .points
            .windows(2)
            .find(|w| w[1].0 > t0 + 1e-9 && w[0].1 != w[1].1)
            .map_or(t0, |w| w[0].0);
        let delay = if from == to {
            0.0
        } else {
            (moving_from - t0).clamp(0.0, step) as f32
        };
        DelayedMove { from, to, delay }
    }
}

/// Builds waypoints from `(time, position)` pairs, dropping repeated times.
fn waypoints(points: &[(f64, Vec3)]) -> Vec<(f64, Vec3)> {
    let mut out: Vec<(f64, Vec3)> = Vec::with_capacity(points.len());
    for &(t, p) in points {
        match out.last_mut() {
            Some(last) if (t - last.0).abs() < 1e-9 => last.1 = p,
            Some(last) if t < last.0 => return Vec::new(),
            _ => out.push((t, p)),
        }
    }
    out
}

impl Spicomp {
    /// A planner for `tree` whose root is shown by `root_plan` (the initial formation `S_0`).
    pub fn new(
        tree: &FrameTree,
        root_plan: FramePlan,
        limits: Limits,
        params: PlannerParams,
    ) -> Spicomp {
        let drones = root_plan.drone_count();
        let rng = ChaCha8Rng::seed_from_u64(params.seed);
        let mut planner = Spicomp {
            limits,
            step: tree.step(),
            drones,
            plan: ContingencyPlan::new(),
            aux: FxHashMap::default(),
            rng,
            undo_log: Vec::new(),
            lost: BitSet::new(drones),
            short_until: None,
            short_at_once_until: None,
            replans_left: 0,
            intents: FxHashMap::default(),
            queries: Cell::new(0),
            demand: supply::DemandMap::default(),
            conveyor: supply::Conveyor::default(),
            shortfalls: 0,
            reachable_shortfalls: 0,
            failed_before: FxHashSet::default(),
            opening_sweep: Default::default(),
            normal: unit_normal(&params),
            params,
        };
        let root = tree.root();
        let aux = planner.aux_for(&root_plan, None);
        planner.plan.insert(root, root_plan);
        planner.aux.insert(root, aux);
        planner
    }

    /// The limits planned under.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The parameters.
    pub fn params(&self) -> &PlannerParams {
        &self.params
    }

    /// Changes the parameters (e.g. the time budget) for later calls.
    pub fn set_params(&mut self, params: PlannerParams) {
        self.normal = unit_normal(&params);
        self.params = params;
    }

    /// Number of drones.
    pub fn drone_count(&self) -> usize {
        self.drones
    }

    /// The contingency plan: a [`FramePlan`] for every planned frame.
    pub fn contingency_plan(&self) -> &ContingencyPlan {
        &self.plan
    }

    /// The plan of one frame, if planned.
    pub fn frame_plan(&self, frame: FrameId) -> Option<&FramePlan> {
        self.plan.get(frame)
    }

    /// Sets the plan of `frame` directly (the controller uses this for a frame it holds still:
    /// a copy of the root shown by the same formation).
    pub fn set_frame_plan(&mut self, frame: FrameId, plan: FramePlan) {
        let aux = self.aux_for(&plan, None);
        self.plan.insert(frame, plan);
        self.aux.insert(frame, aux);
    }

    /// Lets frames up to tick `tick` be planned short of the pixels no drone can serve, so the
    /// show goes on degraded instead of holding (the controller uses this when it has held
    /// too long). Such frames are reported; they never compromise safety.
    pub fn allow_short_until(&mut self, tick: u64) {
        self.short_until = Some(self.short_until.map_or(tick, |s| s.max(tick)));
        self.short_at_once_until = Some(self.short_at_once_until.map_or(tick, |s| s.max(tick)));
    }

    /// Whether a frame of `tick` is among those let go short because the show has held to its
    /// longest hold (see [`Spicomp::allow_short_until`]).
    fn held_to_the_limit(&self, tick: u64) -> bool {
        self.short_at_once_until.is_some_and(|t| tick <= t)
    }

    /// Whether drone `d` has been lost.
    pub fn is_lost(&self, d: u32) -> bool {
        (d as usize) < self.drones && self.lost.get(d as usize)
    }

    /// Drops the plans of frames removed from the tree (Algorithm 1, lines 11 and 13).
    pub fn forget(&mut self, removed: &[FrameId]) {
        for &f in removed {
            self.plan.remove(f);
            self.aux.remove(&f);
            self.intents.remove(&f);
        }
    }

    /// Drops the plan of a frame and everything planned below it, so the next call re-plans
    /// them (the controller uses this when a planned step fails verification).
    pub fn unplan_subtree(&mut self, tree: &FrameTree, frame: FrameId) {
        if frame == tree.root() {
            return;
        }
        let mut stack = vec![frame];
        while let Some(f) = stack.pop() {
            self.plan.remove(f);
            self.aux.remove(&f);
            self.intents.remove(&f);
            stack.extend(tree.live_children(f));
        }
    }

    /// Builds the broad phase and activity bits of a frame plan.
    fn aux_for(&self, plan: &FramePlan, parent: Option<&FramePlan>) -> FrameAux {
        let mut grid = SpatialHash::new(self.broad_phase_cell());
        let mut own = BitSet::new(self.drones);
        for (i, &p) in plan.positions.iter().enumerate() {
            grid.insert(p, i as u32);
            let moved = parent.is_some_and(|pp| pp.positions[i] != p);
            if moved || plan.pixel_of[i] != NO_PIXEL {
                own.set(i, true);
            }
        }
        FrameAux {
            grid,
            subtree: own.clone(),
            own,
            loose: BitSet::new(self.drones),
            conveyed: BitSet::new(self.drones),
        }
    }

    /// The display's unit normal, pointing back towards the transit and parking planes (zero
    /// without a transit plane).
    fn display_normal(&self) -> Vec3 {
        self.normal
    }

    fn clearance(&self) -> f32 {
        self.limits.safe_distance + self.params.clearance_margin
    }

    /// How far apart two drones' end positions can be and still conflict within one step.
    fn query_radius(&self) -> f32 {
        self.clearance() + 2.0 * self.limits.reach(self.step)
    }

    /// The side of the broad phase's cells: twice the query radius, so a conflict query visits
    /// 8 cells, not the 27 of cells the radius in size. A cell lookup costs more than passing
    /// the extra neighbours it brings by the cheap bound (`surely_clear`): `run shapes --drones
    /// 16000 --ticks 300 --autoplay 7 --seed 7` planned at a median of 41.7 → 32.7 ms a tick,
    /// the same frames short (1.5 ×, 3 × and 4 × the radius: 35.2, 33.8 and 35.2 ms).
    fn broad_phase_cell(&self) -> f32 {
        2.0 * self.query_radius()
    }

    fn hold(&self) -> f64 {
        self.params.hold_fraction as f64 * self.step
    }
}

/// Whether two moves in one step surely keep `clearance` apart, by a cheap bound: each drone
/// stays within its move's length of where it starts, so starts farther apart than both
/// lengths plus the clearance cannot conflict. Most neighbours pass, and skip the exact test.
fn surely_clear(a: &DelayedMove, b: &DelayedMove, clearance: f32) -> bool {
    a.from.distance(b.from) - a.from.distance(a.to) - b.from.distance(b.to) >= clearance
}

/// Whether two moves are the same rigid translation over the step.
fn same_motion(a: &DelayedMove, b: &DelayedMove) -> bool {
    a.delay == b.delay && ((a.to - a.from) - (b.to - b.from)).length_squared() < 1e-10
}

/// The transit plane's normal made a unit vector (zero without a transit plane).
fn unit_normal(params: &PlannerParams) -> Vec3 {
    params
        .transit
        .map_or(Vec3::ZERO, |t| t.normal.normalize_or_zero())
}

/// Samples one candidate with probability proportional to `1 / (D + ε)`.
fn sample_weighted(
    rng: &mut ChaCha8Rng,
    candidates: &[(u32, f32)],
    epsilon: f32,
) -> Option<(u32, f32)> {
    if candidates.is_empty() {
        return None;
    }
    let total: f64 = candidates
        .iter()
        .map(|&(_, d)| 1.0 / (d as f64 + epsilon as f64))
        .sum();
    let mut x = rng.random::<f64>() * total;
    for &(u, d) in candidates {
        x -= 1.0 / (d as f64 + epsilon as f64);
        if x <= 0.0 {
            return Some((u, d));
        }
    }
    candidates.last().copied()
}

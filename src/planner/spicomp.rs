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
    /// Drones active anywhere in this frame's planned subtree (including itself).
    subtree: BitSet,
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
    /// An intent added to a frame.
    Intent { frame: FrameId },
}

/// How far below a frame the planner looks for pixels that pre-positioned drones wait for.
const LOOKAHEAD_TICKS: u64 = 8;

/// Drones per conflict query a trial is charged for its set-up in the work budget: measured,
/// a trial's fixed cost is about 0.25 µs per drone (1,000 drones: 0.25 ms; 16,000: 4 ms) and a
/// query about 1 µs.
const TRIAL_QUERIES_PER_DRONE: usize = 4;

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
    /// Drones whose move this step gives way to anything it conflicts with (they stop
    /// instead): those flying on along a relocation planned in another branch, and lost drones
    /// backing out of the display.
    continuing: BitSet,
    /// Where the frames just below this one need fresh drones (pixels no drone carries in):
    /// an idle drone waiting there, pre-positioned, stays.
    upcoming: Arc<Upcoming>,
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
    /// How many more planned subtrees this call may send back for planning again.
    replans_left: u32,
    /// Relocations under way at a frame: in a child planned later, the drone flies on.
    intents: FxHashMap<FrameId, Vec<Arc<Relocation>>>,
    /// Conflict queries made in this call (for the work budget).
    queries: Cell<u64>,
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
            replans_left: 0,
            intents: FxHashMap::default(),
            queries: Cell::new(0),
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

    /// Takes drones out of the show from the root frame on: each goes dark at the root's time
    /// and backs out of the display (if it is in it) or holds where it is; every frame planned
    /// with it lit, or where it should move, is planned again without it. Until tick
    /// `short_until` frames may be planned short of pixels (the pixels a lost drone carried,
    /// until another drone can reach them); later frames must be complete.
    pub fn lose_drones(&mut self, tree: &FrameTree, drones: &[u32], short_until: u64) {
        for &d in drones {
            if (d as usize) < self.drones {
                self.lost.set(d as usize, true);
            }
        }
        self.short_until = Some(self.short_until.map_or(short_until, |s| s.max(short_until)));
        let root = tree.root();
        // From now on the lost drones show nothing, starting with the frame being shown.
        if let Some(root_plan) = self.plan.get_mut(root) {
            for &d in drones {
                let Some(&pixel) = root_plan.pixel_of.get(d as usize) else {
                    continue;
                };
                if pixel != NO_PIXEL {
                    root_plan.drone_of[pixel as usize] = NO_DRONE;
                    root_plan.pixel_of[d as usize] = NO_PIXEL;
                }
            }
        }
        let Some(root_plan) = self.plan.get(root) else {
            return;
        };
        let held: Vec<(u32, Vec3)> = drones
            .iter()
            .filter(|&&d| (d as usize) < self.drones)
            .map(|&d| (d, root_plan.positions[d as usize]))
            .collect();
        // A lost drone backing out of the display moves on every branch: plan them all again.
        let backs_out = held.iter().any(|&(d, _)| {
            self.lost_exit_step(&root_plan.positions, d as usize)
                .is_some()
        });
        if backs_out {
            for f in tree.live_children(root).collect::<Vec<_>>() {
                self.unplan_subtree(tree, f);
            }
            return;
        }
        // Re-plan from the first frame on each branch where a lost drone was not simply holding.
        let mut stack: Vec<FrameId> = tree.live_children(root).collect();
        while let Some(f) = stack.pop() {
            let Some(plan) = self.plan.get(f) else {
                continue;
            };
            let changed = held.iter().any(|&(d, at)| {
                plan.positions[d as usize] != at || plan.pixel_of[d as usize] != NO_PIXEL
            });
            if changed {
                self.unplan_subtree(tree, f);
            } else {
                stack.extend(tree.live_children(f));
            }
        }
    }

    /// Lets frames up to tick `tick` be planned short of the pixels no drone can serve, so the
    /// show goes on degraded instead of holding (the controller uses this when it has held
    /// too long). Such frames are reported; they never compromise safety.
    pub fn allow_short_until(&mut self, tick: u64) {
        self.short_until = Some(self.short_until.map_or(tick, |s| s.max(tick)));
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
        let mut grid = SpatialHash::new(self.query_radius());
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
        }
    }

    /// The display's unit normal, pointing back towards the transit and parking planes (zero
    /// without a transit plane).
    fn display_normal(&self) -> Vec3 {
        self.params
            .transit
            .map_or(Vec3::ZERO, |t| t.normal.normalize_or_zero())
    }

    fn clearance(&self) -> f32 {
        self.limits.safe_distance + self.params.clearance_margin
    }

    /// How far apart two drones' end positions can be and still conflict within one step.
    fn query_radius(&self) -> f32 {
        self.clearance() + 2.0 * self.limits.reach(self.step)
    }

    fn hold(&self) -> f64 {
        self.params.hold_fraction as f64 * self.step
    }

    /// Plans every frame of `tree` that has no plan yet. Frames already planned keep their
    /// plans. On failure the frames planned so far are kept (they are complete and safe) and the
    /// error says which frame could not be planned and why.
    pub fn plan(&mut self, tree: &FrameTree) -> Result<PlanReport, PlanError> {
        let start = Instant::now();
        if !self.plan.contains(tree.root()) {
            return Err(PlanError::NoRootPlan);
        }
        self.aux.retain(|&f, _| tree.contains(f));
        self.refresh_subtree_bits(tree);
        let mut report = PlanReport::default();
        self.replans_left = MAX_REPLANS_PER_CALL;
        self.queries.set(0);
        let mut planned_here: FxHashSet<FrameId> = FxHashSet::default();
        let mut backtracked: FxHashMap<FrameId, u32> = FxHashMap::default();
        // Frames given up on in this call: their subtrees wait for the next call, while the rest
        // of the tree is still planned.
        let mut given_up: FxHashSet<FrameId> = FxHashSet::default();
        let mut first_error = None;
        while let Some(frame) = self.next_unplanned(tree, &given_up) {
            if let Some(budget) = self.params.time_budget
                && start.elapsed() > budget
            {
                return Err(PlanError::OutOfTime {
                    budget_ms: budget.as_secs_f64() * 1e3,
                    unplanned: self.unplanned(tree),
                });
            }
            self.check_budgets(tree, &report)?;
            match self.plan_frame(tree, frame, &mut report, start) {
                Ok(()) => {
                    planned_here.insert(frame);
                    report.planned_frames += 1;
                }
                Err(
                    error @ (PlanError::OutOfTime { .. }
                    | PlanError::OutOfTrials { .. }
                    | PlanError::OutOfWork { .. }),
                ) => {
                    return Err(error);
                }
                Err(error) => {
                    let target = self.backtrack_target(tree, frame, &planned_here, &backtracked);
                    match target {
                        Some(target) if report.backtracks < self.params.max_backtracks => {
                            report.backtracks += 1;
                            *backtracked.entry(target).or_default() += 1;
                            self.unplan_subtree(tree, target);
                            self.refresh_subtree_bits(tree);
                        }
                        _ => {
                            given_up.insert(frame);
                            first_error.get_or_insert(error);
                        }
                    }
                }
            }
        }
        report.elapsed = start.elapsed();
        match first_error {
            Some(error) => Err(error),
            None => Ok(report),
        }
    }

    /// Stops the call once it has made [`PlannerParams::trial_budget`] trials or
    /// [`PlannerParams::work_budget`] conflict queries.
    fn check_budgets(&self, tree: &FrameTree, report: &PlanReport) -> Result<(), PlanError> {
        if let Some(budget) = self.params.trial_budget
            && report.trials >= budget
        {
            return Err(PlanError::OutOfTrials {
                budget,
                unplanned: self.unplanned(tree),
            });
        }
        match self.params.work_budget {
            Some(budget) if self.queries.get() >= budget => Err(PlanError::OutOfWork {
                budget,
                unplanned: self.unplanned(tree),
            }),
            _ => Ok(()),
        }
    }

    /// The first unplanned frame in depth-first order outside the subtrees given up on.
    fn next_unplanned(&self, tree: &FrameTree, given_up: &FxHashSet<FrameId>) -> Option<FrameId> {
        let mut stack = vec![tree.root()];
        while let Some(f) = stack.pop() {
            if given_up.contains(&f) {
                continue;
            }
            if !self.plan.contains(f) {
                return Some(f);
            }
            let children: Vec<FrameId> = tree.live_children(f).collect();
            stack.extend(children.into_iter().rev());
        }
        None
    }

    /// Frames of `tree` without a plan.
    pub fn unplanned(&self, tree: &FrameTree) -> usize {
        tree.depth_first()
            .into_iter()
            .filter(|&f| !self.plan.contains(f))
            .count()
    }

    /// The ancestor to re-plan after `frame` failed: its parent, or higher once the parent has
    /// been re-planned a few times; only frames planned in this call qualify.
    fn backtrack_target(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        planned_here: &FxHashSet<FrameId>,
        backtracked: &FxHashMap<FrameId, u32>,
    ) -> Option<FrameId> {
        const TRIES_PER_ANCESTOR: u32 = 3;
        let mut target = tree.node(frame).parent()?;
        loop {
            if !planned_here.contains(&target) || target == tree.root() {
                return None;
            }
            if backtracked.get(&target).copied().unwrap_or(0) < TRIES_PER_ANCESTOR {
                return Some(target);
            }
            target = tree.node(target).parent()?;
        }
    }

    /// Recomputes every frame's subtree activity from the frames' own activity.
    fn refresh_subtree_bits(&mut self, tree: &FrameTree) {
        let order = tree.depth_first();
        for &f in order.iter().rev() {
            let Some(aux) = self.aux.get(&f) else {
                continue;
            };
            let mut subtree = aux.own.clone();
            for c in tree.live_children(f) {
                if let Some(child) = self.aux.get(&c) {
                    subtree.union_with(&child.subtree);
                }
            }
            self.aux.get_mut(&f).expect("present").subtree = subtree;
        }
    }

    fn plan_frame(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        report: &mut PlanReport,
        start: Instant,
    ) -> Result<(), PlanError> {
        let node = tree.get(frame)?;
        let parent = node.parent().ok_or(PlanError::NoRootPlan)?;
        if node.frame.len() > self.drones {
            return Err(PlanError::TooFewDrones {
                tick: node.tick,
                pixels: node.frame.len(),
                drones: self.drones,
            });
        }
        let path = tree.path_from_root(parent);
        // The same for every trial, so built once: what is coming below, and where this
        // frame's pixels are.
        let upcoming = Arc::new(self.upcoming_hops(tree, frame));
        let pixel_grid = Arc::new({
            let mut g = SpatialHash::new(self.clearance());
            for (i, p) in node.frame.pixels().iter().enumerate() {
                g.insert(p.position, i as u32);
            }
            g
        });
        let mut last_short = Vec::new();
        let mut repeats = 0;
        let mut last_boxed = None;
        // Once losses have left too few spare drones to plan complete frames, the show goes
        // on degraded rather than holding for good.
        let lost = self.lost.count_ones();
        let working = (self.drones - lost) as f32;
        let may_be_short = self.short_until.is_some_and(|t| node.tick <= t)
            || (lost > 0 && working < DEGRADED_BELOW_RATIO * node.frame.len() as f32);
        for trial in 1..=self.params.trial_max {
            // After a drone loss, a frame may go short rather than hold the show (second try on).
            let accept_short = may_be_short && trial >= 2;
            report.trials += 1;
            // A trial's own set-up (the draft's copies of the swarm's state, the passes over
            // every drone) costs about a quarter of a conflict query per drone.
            self.queries
                .set(self.queries.get() + (self.drones / TRIAL_QUERIES_PER_DRONE) as u64);
            let savepoint = self.undo_log.len();
            let counts = (
                report.forward_assignments,
                report.relocations,
                report.dodges,
            );
            match self.try_frame(
                tree,
                frame,
                &path,
                report,
                accept_short,
                (&upcoming, &pixel_grid),
            ) {
                Ok(draft) => {
                    report.replans += self.commit(tree, frame, &path, draft);
                    self.undo_log.clear();
                    return Ok(());
                }
                Err(failure) => {
                    self.rollback(savepoint);
                    (
                        report.forward_assignments,
                        report.relocations,
                        report.dodges,
                    ) = counts;
                    match failure {
                        TrialFailure::Fatal(e) => return Err(e),
                        TrialFailure::Short(short) => {
                            repeats = if short == last_short { repeats + 1 } else { 1 };
                            last_short = short;
                        }
                        TrialFailure::Boxed { drone, at, by } => last_boxed = Some((drone, at, by)),
                    }
                }
            }
            if let Some(budget) = self.params.time_budget
                && start.elapsed() > budget
            {
                return Err(PlanError::OutOfTime {
                    budget_ms: budget.as_secs_f64() * 1e3,
                    unplanned: self.unplanned(tree),
                });
            }
            self.check_budgets(tree, report)?;
            // The same pixels short trial after trial: fresh samples are not what is missing
            // (no free drone can reach them in time), so the time goes to other frames.
            if repeats >= FUTILE_TRIALS {
                break;
            }
        }
        match last_boxed {
            Some((drone, at, by)) if last_short.is_empty() => Err(PlanError::Boxed {
                tick: node.tick,
                drone,
                position: at,
                by,
                trials: self.params.trial_max,
            }),
            _ => Err(self.unreachable_error(tree, frame, &path, &last_short)),
        }
    }

    fn try_frame(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        report: &mut PlanReport,
        accept_short: bool,
        (upcoming, pixel_grid): (&Arc<Upcoming>, &Arc<SpatialHash>),
    ) -> Result<Draft, TrialFailure> {
        let parent = *path.last().expect("path ends at the parent");
        let node = tree.node(frame);
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let mut draft = Draft {
            plan: FramePlan::holding(parent_plan.positions.clone(), node.frame.len()),
            grid: self.aux[&parent].grid.clone(),
            own: BitSet::new(self.drones),
            tracked: BitSet::new(self.drones),
            hopper: BitSet::new(self.drones),
            lost: self.lost.clone(),
            pixels: node.frame.pixels().iter().map(|p| p.position).collect(),
            pixel_grid: Arc::clone(pixel_grid),
            replan: Vec::new(),
            short_by_loss: FxHashSet::default(),
            continuing: BitSet::new(self.drones),
            upcoming: Arc::clone(upcoming),
        };
        self.place_tracked(tree, frame, parent, &mut draft)?;
        self.back_out_lost(&parent_plan.positions, &mut draft);
        self.continue_relocations(tree, parent, &mut draft);
        self.retreat_idle(parent, &mut draft, true);
        // Pixels a lost drone hovers on cannot be shown by any other drone: they go short (and
        // are reported) instead of the show holding for ever on a frame that never changes.
        let blocked = self.blocked_by_lost(&draft);
        let open = |draft: &Draft| -> Vec<usize> {
            draft
                .plan
                .unassigned_pixels()
                .filter(|p| !blocked.contains(p) && !draft.short_by_loss.contains(p))
                .collect()
        };
        let mut pending: Vec<usize> = open(&draft);
        let mut excluded: FxHashSet<(usize, u32)> = FxHashSet::default();
        const ROUNDS: usize = 4;
        for round in 0..ROUNDS {
            report.forward_assignments +=
                self.forward_assign(tree, frame, parent, &mut draft, &pending, &excluded);
            let freed = self.resolve_conflicts(
                tree,
                frame,
                path,
                &mut draft,
                &mut excluded,
                report,
                accept_short,
            )?;
            pending = open(&draft);
            if freed == 0 || round + 1 == ROUNDS {
                break;
            }
        }
        if !pending.is_empty() && self.params.backward_search {
            report.dodges += self.clear_pixels(tree, frame, parent, &mut draft, &pending);
            report.relocations += self.relocate_hidden(tree, frame, path, &mut draft, &pending);
            pending = open(&draft);
        }
        if !self.params.backward_search {
            report.steered += self.steer_hidden(parent, &mut draft);
        }
        // Drones still idle go back to parking only now, so a drone on its way back can still
        // serve a pixel that reappears where it is.
        self.retreat_idle(parent, &mut draft, false);
        if pending.is_empty() || accept_short {
            Ok(draft)
        } else {
            Err(TrialFailure::Short(pending))
        }
    }

    /// The pixels that need a fresh drone (none carries them in) in the frames up to
    /// [`LOOKAHEAD_TICKS`] below `frame`.
    fn upcoming_hops(&self, tree: &FrameTree, frame: FrameId) -> Upcoming {
        let mut hops = Upcoming {
            grid: SpatialHash::new(1.0),
            positions: Vec::new(),
        };
        let last_tick = tree.node(frame).tick + LOOKAHEAD_TICKS;
        let mut stack: Vec<FrameId> = tree.live_children(frame).collect();
        while let Some(g) = stack.pop() {
            let node = tree.node(g);
            if node.tick > last_tick {
                continue;
            }
            let mut carried = vec![false; node.frame.len()];
            for w in &node.tracking {
                carried[w.end as usize] = true;
            }
            for (k, p) in node.frame.pixels().iter().enumerate() {
                if !carried[k] {
                    hops.grid.insert(p.position, hops.positions.len() as u32);
                    hops.positions.push(p.position);
                }
            }
            stack.extend(tree.live_children(g));
        }
        hops
    }

    /// Drones relocating at the parent fly on along their relocation (planned in another
    /// branch before this frame existed), and show a pixel of this frame waiting where they
    /// arrive. Conflicts are resolved with the rest of the draft.
    fn continue_relocations(&self, tree: &FrameTree, parent: FrameId, draft: &mut Draft) {
        let Some(intents) = self.intents.get(&parent) else {
            return;
        };
        let parent_positions = &self.plan.get(parent).expect("parent planned").positions;
        let t_parent = tree.time(parent);
        for r in intents {
            let i = r.drone as usize;
            let on_course = r.at(t_parent).distance(parent_positions[i]) < 1e-4;
            if !on_course || !draft.is_free(i, parent_positions) {
                continue;
            }
            let mv = r.step_move(t_parent, self.step);
            if mv.to != parent_positions[i] {
                draft.move_to(i, mv.to, mv.delay, parent_positions);
                draft.own.set(i, true);
                draft.continuing.set(i, true);
            }
            if let Some(pixel) = draft.open_pixel_at(mv.to) {
                draft.plan.assign(pixel, i);
                draft.own.set(i, true);
            }
        }
    }

    /// Where lost drone `d`, at `positions[d]` now, is one step later on its way out of the
    /// display, or `None` if it holds where it is. A drone lost in the display plane, or
    /// behind it within the clearance (on its way in), backs straight out towards the
    /// audience to one transit gap in front, where no working drone ever flies (hidden drones
    /// wait and travel behind the display): there it blocks no pixel, and it holds there,
    /// dark. From the display plane it moves away from every drone in or behind it, so only a
    /// drone flying at it can conflict; whatever it conflicts with, the lost drone waits. A
    /// drone lost farther back holds where it is (it blocks no pixel there), as does one whose
    /// place in front is within the clearance of a lost drone already there.
    fn lost_exit_step(&self, positions: &[Vec3], d: usize) -> Option<Vec3> {
        let transit = self.params.transit?;
        let normal = transit.normal.normalize_or_zero();
        let front = transit.offset.max(self.clearance());
        let at = positions[d];
        let depth = at.dot(normal);
        let on_the_way = depth < -0.01 && depth > 1e-4 - front;
        if !on_the_way {
            let blocks_display = depth > -0.01 && depth < self.clearance();
            if !blocks_display {
                return None;
            }
            let lateral = |p: Vec3| p - normal * p.dot(normal);
            let place_taken = self.lost.ones().any(|l| {
                l != d
                    && positions[l].dot(normal) < -0.01
                    && lateral(positions[l]).distance(lateral(at)) < self.clearance()
            });
            if place_taken {
                return None;
            }
        }
        let reach = self.limits.reach(self.step) * self.params.reach_margin;
        Some(at - normal * (depth + front).min(reach))
    }

    /// Lost drones on their way out of the display fly one step on (giving way in conflicts).
    fn back_out_lost(&self, parent_positions: &[Vec3], draft: &mut Draft) {
        for d in self.lost.ones() {
            if let Some(to) = self.lost_exit_step(parent_positions, d) {
                draft.move_to(d, to, 0.0, parent_positions);
                draft.own.set(d, true);
                draft.continuing.set(d, true);
            }
        }
    }

    /// Whether drone `d` is lost, or stands near a lost drone (which may be what boxes it in).
    fn boxed_by_lost(&self, parent_plan: &FramePlan, draft: &Draft, d: u32) -> bool {
        if draft.lost.get(d as usize) {
            return true;
        }
        // Lost drones in front of the display box no one in: nothing dodges forwards.
        let near = 2.0 * self.clearance() + self.limits.reach(self.step);
        let at = parent_plan.positions[d as usize];
        let normal = self.display_normal();
        draft
            .lost
            .ones()
            .filter(|&l| parent_plan.positions[l].dot(normal) > -0.01)
            .any(|l| parent_plan.positions[l].distance(at) < near)
    }

    /// Pixels of the draft's frame within the clearance of a lost drone where it is at the
    /// frame.
    fn blocked_by_lost(&self, draft: &Draft) -> FxHashSet<usize> {
        let clearance = self.clearance();
        let mut blocked = FxHashSet::default();
        for d in draft.lost.ones() {
            let at = draft.plan.positions[d];
            draft.pixel_grid.for_each_near(at, clearance, |p| {
                if draft.pixels[p as usize].distance(at) < clearance {
                    blocked.insert(p as usize);
                }
            });
        }
        blocked
    }

    /// Tracked pixels keep their drone and follow their straight line.
    fn place_tracked(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        parent: FrameId,
        draft: &mut Draft,
    ) -> Result<(), TrialFailure> {
        let node = tree.node(frame);
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let reach = self.limits.reach(self.step);
        for w in &node.tracking {
            let drone = parent_plan.drone_of[w.start as usize];
            let end = node.frame.pixels()[w.end as usize].position;
            if drone == NO_DRONE || draft.lost.get(drone as usize) {
                continue; // no (working) drone on the parent pixel: the end pixel hops
            }
            let distance = parent_plan.positions[drone as usize].distance(end);
            if distance > reach * 1.0001 {
                return Err(TrialFailure::Fatal(PlanError::TrackTooFast {
                    tick: node.tick,
                    pixel: w.end,
                    distance,
                    reach,
                }));
            }
            draft.move_to(drone as usize, end, 0.0, &parent_plan.positions);
            draft.plan.assign(w.end as usize, drone as usize);
            draft.tracked.set(drone as usize, true);
            draft.own.set(drone as usize, true);
        }
        Ok(())
    }

    /// Idle drones between the display and the parking plane go back to parking, a step at a
    /// time (and keep going once started): drones left in the display by hops would corner
    /// tracked sprites, and drones left in the transit plane would block its traffic. Drones
    /// idle in the display plane start back only when a tracked sprite comes near (they may
    /// still serve the next hop of a bullet at distance zero). A drone whose spot behind is
    /// taken slides sideways on its way in.
    ///
    /// With `early` (before the forward search) only drones standing in the display plane
    /// near a tracked sprite start back, and none a pixel of this frame could use where it
    /// stands; the rest go after the pixels are served, so a drone on its way back can still
    /// take a pixel that reappears where it is.
    fn retreat_idle(&self, parent: FrameId, draft: &mut Draft, early: bool) {
        let Some(transit) = self.params.transit else {
            return;
        };
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let normal = transit.normal.normalize_or_zero();
        let parking = transit.parking;
        let clearance = self.clearance();
        let watch = clearance + 3.0 * self.limits.reach(self.step);
        let (side_a, side_b) = normal.any_orthonormal_pair();
        for i in 0..self.drones {
            if !draft.is_free(i, &parent_plan.positions) {
                continue;
            }
            let from = parent_plan.positions[i];
            let depth = from.dot(normal);
            if depth < -0.01 || depth >= parking - 1e-3 {
                continue;
            }
            let retreating = depth > 0.01;
            if early && (retreating || draft.blocks_open_pixel(from, self.limits.reach(self.step)))
            {
                continue;
            }
            let threatened = retreating || {
                let mut near = false;
                draft.grid.for_each_near(from, watch, |u| {
                    near |= draft.tracked.get(u as usize)
                        && draft.plan.positions[u as usize].distance(from) < watch;
                });
                near
            };
            if !threatened || draft.awaits_hop(from) {
                continue;
            }
            let hold = self.hold_after(parent_plan, i);
            let reach = self.limits.reach(self.step - hold) * self.params.reach_margin;
            // Straight back first; where that is taken, back and sideways at once.
            let full_back = (parking - depth).min(reach);
            let mut targets = vec![from + normal * full_back];
            for back in [full_back, 0.7 * full_back, 0.4 * full_back] {
                let sideways = (reach * reach - back * back).max(0.0).sqrt() * 0.95;
                if sideways < 0.05 {
                    continue;
                }
                for dir in [
                    side_a,
                    -side_a,
                    side_b,
                    -side_b,
                    (side_a + side_b).normalize(),
                    (side_a - side_b).normalize(),
                    (side_b - side_a).normalize(),
                    -(side_a + side_b).normalize(),
                ] {
                    targets.push(from + normal * back + dir * sideways);
                }
            }
            let chosen = targets.into_iter().find(|&to| {
                let mv = DelayedMove {
                    from,
                    to,
                    delay: hold as f32,
                };
                !draft.blocks_open_pixel(to, clearance)
                    && self
                        .first_conflict(
                            &parent_plan.positions,
                            &draft.plan,
                            &draft.grid,
                            i as u32,
                            &mv,
                        )
                        .is_none()
            });
            if let Some(to) = chosen {
                draft.move_to(i, to, hold as f32, &parent_plan.positions);
                draft.own.set(i, true);
            }
        }
    }

    /// The forward search's own placement of hidden drones (the backward search off): for
    /// every pixel of the frames below that needs a fresh drone and has none waiting there, a
    /// free drone (the nearest of those within [`LOOKAHEAD_TICKS`] steps) flies one
    /// step towards it, where that step is safe. Returns how many drones were steered.
    fn steer_hidden(&self, parent: FrameId, draft: &mut Draft) -> usize {
        if draft.upcoming.positions.is_empty() {
            return 0;
        }
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let parent_positions = &parent_plan.positions;
        let reach = self.limits.reach(self.step) * self.params.reach_margin;
        let radius = reach * LOOKAHEAD_TICKS as f32;
        let clearance = self.clearance();
        let upcoming = Arc::clone(&draft.upcoming);
        let mut steered = 0;
        for &q in &upcoming.positions {
            let mut waiting = false;
            draft.grid.for_each_near(q, 0.05, |u| {
                waiting |= draft.plan.positions[u as usize].distance(q) < 0.05;
            });
            if waiting {
                continue;
            }
            let mut candidates: Vec<(u32, f32)> = Vec::new();
            draft.grid.for_each_near(q, radius, |u| {
                let i = u as usize;
                let d = parent_positions[i].distance(q);
                if d < radius && draft.is_free(i, parent_positions) {
                    candidates.push((u, d));
                }
            });
            // Nearest first, so the drone steered in the step before (now the nearest) flies on
            // instead of another one starting out each step.
            candidates.sort_unstable_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            for &(u, _) in candidates.iter().take(3) {
                let i = u as usize;
                let from = parent_positions[i];
                let hold = self.hold_after(parent_plan, i);
                let step = self.limits.reach(self.step - hold) * self.params.reach_margin;
                let mv = DelayedMove {
                    from,
                    to: from + (q - from).clamp_length_max(step),
                    delay: hold as f32,
                };
                let safe = !draft.blocks_open_pixel(mv.to, clearance)
                    && self
                        .first_conflict(parent_positions, &draft.plan, &draft.grid, u, &mv)
                        .is_none();
                if safe {
                    draft.move_to(i, mv.to, mv.delay, parent_positions);
                    draft.own.set(i, true);
                    steered += 1;
                    break;
                }
            }
        }
        steered
    }

    /// How long drone `i` must hold still at the start of a step out of `plan`'s frame: a drone
    /// showing a pixel there holds it lit for the hold time.
    fn hold_after(&self, plan: &FramePlan, i: usize) -> f64 {
        if plan.pixel_of[i] != NO_PIXEL {
            self.hold()
        } else {
            0.0
        }
    }

    /// RandomAssignment within one step: returns how many pixels got a drone.
    fn forward_assign(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        parent: FrameId,
        draft: &mut Draft,
        pixels: &[usize],
        excluded: &FxHashSet<(usize, u32)>,
    ) -> usize {
        let node = tree.node(frame);
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let parent_grid = &self.aux[&parent].grid;
        let full_reach = self.limits.reach(self.step) * self.params.reach_margin;
        let mut candidates: Vec<(usize, Vec<(u32, f32)>)> = pixels
            .iter()
            .map(|&p| {
                let q = node.frame.pixels()[p].position;
                let mut list = Vec::new();
                parent_grid.for_each_near(q, full_reach, |u| {
                    if !draft.is_free(u as usize, &parent_plan.positions)
                        || excluded.contains(&(p, u))
                    {
                        return;
                    }
                    let d = parent_plan.positions[u as usize].distance(q);
                    let hold = self.hold_after(parent_plan, u as usize);
                    let reach = self.limits.reach(self.step - hold) * self.params.reach_margin;
                    if d <= reach || d == 0.0 {
                        list.push((u, d));
                    }
                });
                list.sort_by_key(|&(u, _)| u);
                (p, list)
            })
            .collect();
        // Most constrained pixel first (fewest candidates), ties by index for determinism.
        candidates.sort_by_key(|(p, list)| (list.len(), *p));
        let mut assigned = 0;
        for (p, list) in candidates {
            let free: Vec<(u32, f32)> = list
                .into_iter()
                .filter(|&(u, _)| draft.is_free(u as usize, &parent_plan.positions))
                .collect();
            let Some((u, d)) = sample_weighted(&mut self.rng, &free, self.params.epsilon) else {
                continue;
            };
            let q = node.frame.pixels()[p].position;
            let delay = if d == 0.0 {
                0.0
            } else {
                self.hold_after(parent_plan, u as usize) as f32
            };
            draft.move_to(u as usize, q, delay, &parent_plan.positions);
            draft.plan.assign(p, u as usize);
            draft.hopper.set(u as usize, true);
            draft.own.set(u as usize, true);
            assigned += 1;
        }
        assigned
    }

    /// Finds conflicts among the drones that move in the draft's step and repairs them:
    /// hoppers give their pixel back (and are not tried for it again), idle drones step aside.
    /// Returns how many pixels were freed.
    fn resolve_conflicts(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        draft: &mut Draft,
        excluded: &mut FxHashSet<(usize, u32)>,
        report: &mut PlanReport,
        accept_short: bool,
    ) -> Result<usize, TrialFailure> {
        const ROUNDS: usize = 8;
        let parent = *path.last().expect("path ends at the parent");
        let mut parent_plan = self.plan.get(parent).expect("parent planned").clone();
        let mut freed = 0;
        for _ in 0..ROUNDS {
            let conflicts = self.draft_conflicts(&parent_plan, draft);
            if conflicts.is_empty() {
                return Ok(freed);
            }
            let mut handled = FxHashSet::default();
            for (a, b, distance) in conflicts {
                if handled.contains(&a) || handled.contains(&b) {
                    continue;
                }
                // A drone flying on along another branch's relocation, or a lost drone backing
                // out, simply stops instead.
                if let Some(c) = [a, b]
                    .into_iter()
                    .find(|&c| draft.continuing.get(c as usize))
                {
                    handled.insert(c);
                    draft.continuing.set(c as usize, false);
                    let pixel = draft.plan.pixel_of[c as usize];
                    draft.release(c as usize, &parent_plan.positions);
                    if pixel != NO_PIXEL {
                        freed += 1;
                    }
                    continue;
                }
                let (ta, tb) = (draft.tracked.get(a as usize), draft.tracked.get(b as usize));
                if ta && tb {
                    let node = tree.node(frame);
                    return Err(TrialFailure::Fatal(PlanError::TrackedConflict {
                        tick: node.tick,
                        a: draft.plan.pixel_of[a as usize],
                        b: draft.plan.pixel_of[b as usize],
                        distance,
                    }));
                }
                // The flexible one: a hopper first, else whichever is not tracked (and not lost:
                // a lost drone cannot move).
                let (ha, hb) = (draft.hopper.get(a as usize), draft.hopper.get(b as usize));
                let (la, lb) = (draft.lost.get(a as usize), draft.lost.get(b as usize));
                let flexible = if hb || ta || la {
                    b
                } else if ha || tb || lb {
                    a
                } else {
                    b
                };
                let other = if flexible == a { b } else { a };
                handled.insert(flexible);
                if draft.hopper.get(flexible as usize) {
                    let pixel = draft.plan.pixel_of[flexible as usize] as usize;
                    draft.release(flexible as usize, &parent_plan.positions);
                    excluded.insert((pixel, flexible));
                    freed += 1;
                } else if self.dodge(&parent_plan, draft, flexible, other) {
                    report.dodges += 1;
                } else if (accept_short || self.boxed_by_lost(&parent_plan, draft, flexible))
                    && draft.tracked.get(other as usize)
                {
                    if !accept_short {
                        let pixel = draft.plan.pixel_of[other as usize] as usize;
                        draft.short_by_loss.insert(pixel);
                    }
                    // Degraded: the sprite pixel that cannot get past (a lost drone never will)
                    // stays where it is, unshown for this frame, rather than the show holding.
                    let o = other as usize;
                    draft.tracked.set(o, false);
                    draft.hopper.set(o, true);
                    let pixel = draft.plan.pixel_of[o] as usize;
                    draft.release(o, &parent_plan.positions);
                    excluded.insert((pixel, other));
                    freed += 1;
                } else if !draft.lost.get(flexible as usize)
                    && self.push_back_boxed(tree, frame, path, draft, flexible)
                {
                    // Sent back to parking steps earlier, so it is gone before the sprite
                    // comes; that rewrote the parent's plan too.
                    parent_plan = self.plan.get(parent).expect("parent planned").clone();
                    report.dodges += 1;
                } else {
                    return Err(TrialFailure::Boxed {
                        drone: flexible,
                        at: parent_plan.positions[flexible as usize],
                        by: other,
                    });
                }
            }
        }
        match self.draft_conflicts(&parent_plan, draft).first() {
            None => Ok(freed),
            Some(&(a, b, _)) => Err(TrialFailure::Boxed {
                drone: a,
                at: parent_plan.positions[a as usize],
                by: b,
            }),
        }
    }

    /// All pairs (a, b, distance) closer than the clearance during the draft's step, where at
    /// least one of the two moves.
    fn draft_conflicts(&self, parent_plan: &FramePlan, draft: &Draft) -> Vec<(u32, u32, f32)> {
        let step = self.step as f32;
        let clearance = self.clearance();
        let radius = self.query_radius();
        let mut out = Vec::new();
        for i in 0..self.drones {
            let from = parent_plan.positions[i];
            let to = draft.plan.positions[i];
            if from == to {
                continue;
            }
            let mi = DelayedMove {
                from,
                to,
                delay: draft.plan.depart[i],
            };
            draft.grid.for_each_near(to, radius, |j| {
                let j = j as usize;
                if j == i {
                    return;
                }
                let mj = DelayedMove {
                    from: parent_plan.positions[j],
                    to: draft.plan.positions[j],
                    delay: draft.plan.depart[j],
                };
                let j_moves = mj.from != mj.to;
                if j_moves && j < i {
                    return; // the pair is seen from j's side
                }
                if draft.tracked.get(i) && draft.tracked.get(j) && same_motion(&mi, &mj) {
                    return; // one sprite moving rigidly: distances stay as in the frame
                }
                if surely_clear(&mi, &mj, clearance) {
                    return;
                }
                let d = min_distance_delayed(&mi, &mj, step);
                if d < clearance {
                    out.push((i as u32, j as u32, d));
                }
            });
        }
        out
    }

    /// Moves idle drone `w` out of the way of `threat` within one step, if a safe place exists.
    /// A drone boxed in by other idle drones pushes the one in its way first (up to `depth`
    /// deep).
    fn dodge(&self, parent_plan: &FramePlan, draft: &mut Draft, w: u32, threat: u32) -> bool {
        let from = draft.plan.positions[threat as usize];
        self.dodge_with_pushes(parent_plan, draft, w, from, Some(threat), 2)
    }

    fn dodge_with_pushes(
        &self,
        parent_plan: &FramePlan,
        draft: &mut Draft,
        w: u32,
        away_from: Vec3,
        threat: Option<u32>,
        depth: u32,
    ) -> bool {
        let wi = w as usize;
        if draft.tracked.get(wi) || draft.plan.pixel_of[wi] != NO_PIXEL || draft.lost.get(wi) {
            return false;
        }
        let from = parent_plan.positions[wi];
        let hold = self.hold_after(parent_plan, wi);
        // Prefer moves within the drone's own plane (parallel to the display) or straight back
        // out of it, away from the threat; every placement is checked anyway.
        let normal = self.display_normal();
        let in_plane = |d: Vec3| (d - normal * d.dot(normal)).normalize_or_zero();
        let away = in_plane(from - away_from);
        let (a, b) = if normal == Vec3::ZERO {
            (Vec3::X, Vec3::Z)
        } else {
            normal.any_orthonormal_pair()
        };
        let directions = [
            away,
            a,
            -a,
            b,
            -b,
            (a + b).normalize(),
            (a - b).normalize(),
            (b - a).normalize(),
            -(a + b).normalize(),
            // Last resorts, out of the plane: such a drone blocks the transit lanes for a while.
            (away + normal).normalize_or_zero(),
            normal,
        ];
        let mut blocker = None;
        // A drone holding a pixel lit may cut the hold short (the pixel then shows for less of
        // its tick) when a sprite needs the room — down to a sixteenth: a drone lit up to the
        // step before, with a tracked sprite coming at it, may need nearly a whole step's reach
        // (at a quarter, the 2,000-drone shapes soak held from tick 674 on; at a sixteenth it
        // plays on).
        // Never to nothing: the pixel must still be lit at its frame's time.
        for delay in [hold, hold / 2.0, hold / 4.0, hold / 16.0] {
            let reach = self.limits.reach(self.step - delay) * self.params.reach_margin;
            for scale in [0.95, 0.5] {
                for dir in directions {
                    if dir == Vec3::ZERO {
                        continue;
                    }
                    let to = from + dir * reach * scale;
                    if to.z < 1.0 || draft.blocks_open_pixel(to, self.clearance()) {
                        continue;
                    }
                    let mv = DelayedMove {
                        from,
                        to,
                        delay: delay as f32,
                    };
                    match self.first_conflict(
                        &parent_plan.positions,
                        &draft.plan,
                        &draft.grid,
                        w,
                        &mv,
                    ) {
                        None => {
                            draft.move_to(wi, to, delay as f32, &parent_plan.positions);
                            draft.own.set(wi, true);
                            return true;
                        }
                        Some(hit) if blocker.is_none() && Some(hit) != threat => {
                            blocker = Some(hit)
                        }
                        Some(_) => {}
                    }
                }
            }
            if hold == 0.0 {
                break;
            }
        }
        // Boxed in: push the first idle drone in the way, then try once more.
        if depth > 0
            && let Some(h) = blocker
            && draft.is_free(h as usize, &parent_plan.positions)
            && self.dodge_with_pushes(parent_plan, draft, h, from, Some(w), depth - 1)
        {
            return self.dodge_with_pushes(parent_plan, draft, w, away_from, threat, 0);
        }
        false
    }

    /// Moves idle drones that would stand too close to a pending pixel out of its way, so a
    /// relocated drone can take it. Returns how many moved.
    fn clear_pixels(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        parent: FrameId,
        draft: &mut Draft,
        pixels: &[usize],
    ) -> usize {
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let node = tree.node(frame);
        let clearance = self.clearance();
        let mut moved = 0;
        for &p in pixels {
            let q = node.frame.pixels()[p].position;
            let mut blockers = Vec::new();
            draft.grid.for_each_near(q, clearance, |u| {
                if draft.plan.positions[u as usize].distance(q) < clearance
                    && draft.is_free(u as usize, &parent_plan.positions)
                {
                    blockers.push(u);
                }
            });
            blockers.sort_unstable();
            for u in blockers {
                if self.dodge_with_pushes(parent_plan, draft, u, q, None, 1) {
                    moved += 1;
                }
            }
        }
        moved
    }

    /// The first drone whose motion in a step comes within the clearance of `mv` (drone `v`'s
    /// candidate motion in that step), if any.
    fn first_conflict(
        &self,
        parent_positions: &[Vec3],
        plan: &FramePlan,
        grid: &SpatialHash,
        v: u32,
        mv: &DelayedMove,
    ) -> Option<u32> {
        self.queries.set(self.queries.get() + 1);
        let step = self.step as f32;
        let clearance = self.clearance();
        let mut hit = None;
        grid.for_each_near(mv.to, self.query_radius(), |u| {
            if u == v || hit.is_some() {
                return;
            }
            let mu = DelayedMove {
                from: parent_positions[u as usize],
                to: plan.positions[u as usize],
                delay: plan.depart[u as usize],
            };
            if !surely_clear(mv, &mu, clearance) && min_distance_delayed(mv, &mu, step) < clearance
            {
                hit = Some(u);
            }
        });
        hit
    }

    /// The earliest path index from which each drone is idle everywhere below on the planned
    /// tree (so its motion after that frame may be rewritten without touching other branches).
    fn earliest_free(&self, tree: &FrameTree, frame: FrameId, path: &[FrameId]) -> Vec<u16> {
        let n = self.drones;
        let mut earliest = vec![0u16; n];
        let mut settled = BitSet::new(n);
        for j in (0..path.len()).rev() {
            let f = path[j];
            let next_on_path = path.get(j + 1).copied().unwrap_or(frame);
            let mut busy = self.aux[&f].own.clone();
            for c in tree.live_children(f) {
                if c != next_on_path
                    && let Some(aux) = self.aux.get(&c)
                {
                    busy.union_with(&aux.subtree);
                }
            }
            for (w, (&b, &s)) in busy.words().iter().zip(settled.words()).enumerate() {
                let mut fresh = b & !s;
                while fresh != 0 {
                    let bit = fresh.trailing_zeros() as usize;
                    fresh &= fresh - 1;
                    let i = w * 64 + bit;
                    if i < n {
                        earliest[i] = j as u16;
                    }
                }
            }
            settled.union_with(&busy);
        }
        earliest
    }

    /// RelocateHidden: serves `pixels` by relocating free drones from their earliest free
    /// states. Returns how many pixels got a drone.
    fn relocate_hidden(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        draft: &mut Draft,
        pixels: &[usize],
    ) -> usize {
        let parent = *path.last().expect("path ends at the parent");
        let earliest = self.earliest_free(tree, frame, path);
        let times: Vec<f64> = path.iter().map(|&f| tree.time(f)).collect();
        let t_frame = tree.time(frame);
        let vmax = self.limits.max_speed as f64 * self.params.reach_margin as f64;
        let parent_positions = self
            .plan
            .get(parent)
            .expect("parent planned")
            .positions
            .clone();
        // Every free drone's earliest free state: where, and from when it may move.
        let free: Vec<(u32, Vec3, f64)> = (0..self.drones)
            .filter(|&i| draft.is_free(i, &parent_positions))
            .map(|i| {
                let j = earliest[i] as usize;
                let plan_j = self.plan.get(path[j]).expect("path planned");
                let ready = times[j] + self.hold_after(plan_j, i);
                (i as u32, plan_j.positions[i], ready)
            })
            .filter(|&(_, _, ready)| ready < t_frame)
            .collect();
        let node = tree.node(frame);
        let mut lists: Vec<(usize, Vec<(u32, f32)>)> = pixels
            .iter()
            .map(|&p| {
                let q = node.frame.pixels()[p].position;
                let list = free
                    .iter()
                    .filter_map(|&(i, at, ready)| {
                        let d = at.distance(q);
                        ((d as f64) <= vmax * (t_frame - ready)).then_some((i, d))
                    })
                    .collect();
                (p, list)
            })
            .collect();
        lists.sort_by_key(|(p, list)| (list.len(), *p));
        let mut served = 0;
        for (p, list) in lists {
            let q = node.frame.pixels()[p].position;
            let mut options: Vec<(u32, f32)> = list
                .into_iter()
                .filter(|&(i, _)| draft.is_free(i as usize, &parent_positions))
                .collect();
            let mut pushes_left = MAX_PUSHES_PER_PIXEL;
            for _ in 0..self.params.relocation_candidates {
                let Some((i, _)) = sample_weighted(&mut self.rng, &options, self.params.epsilon)
                else {
                    break;
                };
                options.retain(|&(u, _)| u != i);
                let j = earliest[i as usize] as usize;
                let plan_j = self.plan.get(path[j]).expect("path planned");
                let start = plan_j.positions[i as usize];
                let ready = times[j] + self.hold_after(plan_j, i as usize);
                let attempt = |me: &Self, draft: &Draft, blocker: &mut Option<(u32, usize)>| {
                    me.find_relocation(
                        tree, frame, path, &times, draft, i, j, start, ready, q, blocker,
                    )
                };
                let mut blocker = None;
                let mut relocation = attempt(self, draft, &mut blocker);
                // A dark drone standing idle in the way (next to the pixel, most often) is
                // sent back to parking early enough to clear the way, and the paths tried
                // again.
                if relocation.is_none()
                    && pushes_left > 0
                    && let Some((u, at)) = blocker
                    && u != i
                    && self.push_back(tree, frame, path, &times, draft, &earliest, u, at)
                {
                    pushes_left -= 1;
                    relocation = attempt(self, draft, &mut blocker);
                }
                if let Some(relocation) = relocation {
                    self.apply_relocation(tree, path, &times, draft, j, &relocation, Some(p));
                    served += 1;
                    break;
                }
            }
        }
        served
    }

    /// Tries relocation paths — through the transit plane (out of the parking or display
    /// plane along its normal, across, and in along the normal), then straight lines (even
    /// speed, late departure, early arrival) — and returns the first that is safe on the branch
    /// and in the branches it touches.
    fn find_relocation(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        times: &[f64],
        draft: &Draft,
        drone: u32,
        from_index: usize,
        start: Vec3,
        ready: f64,
        target: Vec3,
        blocker: &mut Option<(u32, usize)>,
    ) -> Option<Relocation> {
        let t_frame = tree.time(frame);
        let vmax = self.limits.max_speed as f64 * self.params.reach_margin as f64;
        let per_tick = vmax * self.step;
        let next_tick = |t: f64| self.next_tick(times[from_index], t);
        let mut candidates: Vec<Vec<(f64, Vec3)>> = Vec::new();
        let lanes = self.params.transit.map_or(0, |t| t.lanes);
        for lane in 0..lanes {
            let transit = self.params.transit.expect("lanes imply a transit plane");
            let n = transit.normal.normalize_or_zero();
            let offset = transit.offset + lane as f32 * transit.lane_spacing;
            let onto = |p: Vec3| p + n * (offset - p.dot(n));
            let (a_foot, c_foot) = (onto(start), onto(target));
            let ticks = |d: f32| (d as f64 / per_tick - 1e-9).ceil().max(0.0);
            let (na, nc) = (
                ticks(a_foot.distance(start)),
                ticks(target.distance(c_foot)),
            );
            let across = c_foot - a_foot;
            let toward = across.normalize_or_zero();
            // The legs out of and into the planes round up to whole ticks; the slack carries
            // the drone part of the way across ("diagonal"), or none of it ("square").
            let slack = |legs: f64, depth: f32| {
                let length = legs * per_tick;
                ((length * length) as f32 - depth * depth).max(0.0).sqrt() * 0.95
            };
            let lateral = across.length();
            let la = slack(na, a_foot.distance(start)).min(lateral / 2.0);
            let lc = slack(nc, target.distance(c_foot)).min(lateral / 2.0);
            for (shift_a, shift_c) in [(la, lc), (0.0, 0.0)] {
                let a_end = a_foot + toward * shift_a;
                let c_start = c_foot - toward * shift_c;
                let nb = ticks(c_start.distance(a_end));
                let depart_late = t_frame - (na + nb + nc) * self.step;
                let depart_early = next_tick(ready);
                if depart_early > depart_late + 1e-9 {
                    continue;
                }
                // Like the paper's start delays: leave as late as possible, or earlier by whole
                // ticks, so crossing traffic in the transit plane can be avoided in time.
                let spare = ((depart_late - depart_early) / self.step).round() as u32;
                let shifts = [0, 1, 2, spare / 2, spare];
                let mut tried = Vec::new();
                for shift in shifts.into_iter().filter(|&k| k <= spare) {
                    if tried.contains(&shift) {
                        continue;
                    }
                    tried.push(shift);
                    let depart = depart_late - shift as f64 * self.step;
                    let t_a = depart + na * self.step;
                    let t_b = t_a + nb * self.step;
                    // Leaving early, the drone comes in at once and waits at the pixel, dark
                    // (pre-positioned), rather than blocking the transit plane.
                    candidates.push(waypoints(&[
                        (ready, start),
                        (depart, start),
                        (t_a, a_end),
                        (t_b, c_start),
                        (t_b + nc * self.step, target),
                        (t_frame, target),
                    ]));
                }
            }
        }
        let flight = start.distance(target) as f64 / vmax;
        let straight = [
            (ready, t_frame),
            ((t_frame - flight).max(ready), t_frame),
            (ready, next_tick(ready + flight).min(t_frame).max(ready)),
        ];
        for (depart, arrive) in straight {
            candidates.push(waypoints(&[
                (ready, start),
                (depart, start),
                (arrive, target),
                (t_frame, target),
            ]));
        }
        candidates
            .into_iter()
            .filter(|points| points.len() >= 2)
            .map(|points| Relocation {
                drone,
                start,
                points,
                off_path: Vec::new(),
            })
            .find_map(|mut r| {
                r.off_path = self
                    .relocation_is_safe(tree, frame, path, times, draft, from_index, &r, blocker)?;
                Some(r)
            })
    }

    /// The safe modes in the subtrees off the branch if `r` is safe; where a drone standing
    /// idle is in its way, the first such drone is kept in `blocker` (with the path index of
    /// the step).
    #[allow(clippy::too_many_arguments)]
    fn relocation_is_safe(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        times: &[f64],
        draft: &Draft,
        from_index: usize,
        r: &Relocation,
        blocker: &mut Option<(u32, usize)>,
    ) -> Option<Vec<(FrameId, OffPath)>> {
        let step = self.step;
        // Steps along the branch, into path frames after the earliest free one.
        for j in from_index + 1..path.len() {
            let g = path[j];
            let mv = r.step_move(times[j - 1], step);
            if mv.speed(step as f32) > self.limits.max_speed {
                return None;
            }
            let parent_positions = &self.plan.get(path[j - 1]).expect("planned").positions;
            let plan_g = self.plan.get(g).expect("planned");
            if let Some(u) =
                self.first_conflict(parent_positions, plan_g, &self.aux[&g].grid, r.drone, &mv)
            {
                let idle = plan_g.positions[u as usize] == parent_positions[u as usize]
                    && plan_g.pixel_of[u as usize] == NO_PIXEL;
                if idle {
                    blocker.get_or_insert((u, j));
                }
                return None;
            }
        }
        // The last step, into the frame being planned.
        let parent_positions = &self
            .plan
            .get(*path.last().expect("parent"))
            .expect("planned")
            .positions;
        let last = r.step_move(times[path.len() - 1], step);
        if last.speed(step as f32) > self.limits.max_speed {
            return None;
        }
        if let Some(u) =
            self.first_conflict(parent_positions, &draft.plan, &draft.grid, r.drone, &last)
        {
            if draft.is_free(u as usize, parent_positions) {
                blocker.get_or_insert((u, path.len()));
            }
            return None;
        }
        // Subtrees hanging off the path after the earliest free frame: the drone was idle
        // there. It flies the same relocation in them too and then waits at the target, where
        // those branches often need a drone as well (the same pixel in a sibling branch); or,
        // where that is not safe, it stops at the fork and holds there.
        let mut modes = Vec::new();
        for (j, root) in self.off_path_roots(tree, frame, path, from_index) {
            let frames = self.planned_subtree(tree, root);
            let idle = |g: FrameId| {
                let parent_of_g = tree.node(g).parent().expect("off-path frames have parents");
                let before = &self.plan.get(parent_of_g).expect("planned").positions;
                let plan_g = self.plan.get(g).expect("planned");
                plan_g.positions[r.drone as usize] == r.start && before[r.drone as usize] == r.start
            };
            if !frames.iter().all(|&g| idle(g)) {
                return None;
            }
            let relocation_safe = frames.iter().all(|&g| {
                let mv = r.step_move(tree.time(g) - step, step);
                self.safe_in_frame(tree, g, r.drone, &mv)
            });
            if relocation_safe {
                modes.push((root, OffPath::Follow));
                continue;
            }
            let fork = r.at(times[j]);
            let hold = DelayedMove {
                from: fork,
                to: fork,
                delay: 0.0,
            };
            // Only parked or at the target: a drone stopped between the planes would block
            // the transit traffic of that subtree for good.
            let target = r.points.last().expect("relocations have points").1;
            let at_rest = fork == r.start || fork == target;
            if at_rest
                && frames
                    .iter()
                    .all(|&g| self.safe_in_frame(tree, g, r.drone, &hold))
            {
                modes.push((root, OffPath::HoldAt(fork)));
            } else if self.may_replan(tree, root, draft) {
                modes.push((root, OffPath::Replan));
            } else {
                return None;
            }
        }
        Some(modes)
    }

    /// Whether `mv`, drone `v`'s motion in the step into planned frame `g`, keeps clear of
    /// every other drone's motion in that step.
    fn safe_in_frame(&self, tree: &FrameTree, g: FrameId, v: u32, mv: &DelayedMove) -> bool {
        let parent = tree
            .node(g)
            .parent()
            .expect("planned frames below the root");
        let parent_positions = &self.plan.get(parent).expect("planned").positions;
        let plan_g = self.plan.get(g).expect("planned");
        self.first_conflict(parent_positions, plan_g, &self.aux[&g].grid, v, mv)
            .is_none()
    }

    /// The planned children of path frames after `from_index` that are not on the path (with
    /// the path index they hang off).
    fn off_path_roots(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        from_index: usize,
    ) -> Vec<(usize, FrameId)> {
        let mut roots = Vec::new();
        for j in from_index + 1..path.len() {
            let next_on_path = path.get(j + 1).copied().unwrap_or(frame);
            roots.extend(
                tree.live_children(path[j])
                    .filter(|&c| c != next_on_path && self.plan.contains(c))
                    .map(|c| (j, c)),
            );
        }
        roots
    }

    /// The planned frames of the subtree under `root` (itself included).
    fn planned_subtree(&self, tree: &FrameTree, root: FrameId) -> Vec<FrameId> {
        let mut out = Vec::new();
        let mut stack = vec![root];
        while let Some(g) = stack.pop() {
            out.push(g);
            stack.extend(tree.live_children(g).filter(|&c| self.plan.contains(c)));
        }
        out
    }

    fn apply_relocation(
        &mut self,
        tree: &FrameTree,
        path: &[FrameId],
        times: &[f64],
        draft: &mut Draft,
        from_index: usize,
        r: &Relocation,
        pixel: Option<usize>,
    ) {
        let i = r.drone as usize;
        let intent = Arc::new(r.clone());
        let arrival = r.points.last().expect("relocations have points").0;
        for j in from_index + 1..path.len() {
            self.add_intent(path[j], &intent);
            let mv = r.step_move(times[j - 1], self.step);
            let moved = mv.from != mv.to;
            self.write_motion(path[j], r.drone, mv.to, mv.delay);
            if moved {
                self.mark_active(tree, path[j], r.drone);
            }
        }
        let mut shared = Vec::new();
        for &(root, mode) in &r.off_path {
            if let OffPath::Replan = mode {
                draft.replan.push(root);
                continue;
            }
            for g in self.planned_subtree(tree, root) {
                if matches!(mode, OffPath::Follow) && tree.time(g) < arrival - 1e-9 {
                    self.add_intent(g, &intent);
                }
                let mv = match mode {
                    OffPath::HoldAt(at) => DelayedMove {
                        from: at,
                        to: at,
                        delay: 0.0,
                    },
                    _ => r.step_move(tree.time(g) - self.step, self.step),
                };
                shared.push((g, mv));
            }
        }
        for (g, mv) in shared {
            self.write_motion(g, r.drone, mv.to, mv.delay);
            if mv.from != mv.to {
                self.mark_active(tree, g, r.drone);
            }
        }
        let parent_positions = &self
            .plan
            .get(*path.last().expect("parent"))
            .expect("planned")
            .positions;
        let last = r.step_move(times[path.len() - 1], self.step);
        draft.move_to(i, last.to, last.delay, parent_positions);
        if let Some(pixel) = pixel {
            draft.plan.assign(pixel, i);
        }
        draft.own.set(i, true);
    }

    /// The first tick at or after `t`, counting whole steps from the tick `origin`.
    fn next_tick(&self, origin: f64, t: f64) -> f64 {
        origin + ((t - origin) / self.step - 1e-9).ceil() * self.step
    }

    /// An idle drone boxed in where a sprite is coming, unable to step aside within the step:
    /// sends it back to parking from its earliest free state, earlier on the branch, if that is
    /// safe. Held in place, it would fail this frame on every tick for good.
    fn push_back_boxed(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        draft: &mut Draft,
        drone: u32,
    ) -> bool {
        let earliest = self.earliest_free(tree, frame, path);
        let times: Vec<f64> = path.iter().map(|&f| tree.time(f)).collect();
        self.push_back(
            tree,
            frame,
            path,
            &times,
            draft,
            &earliest,
            drone,
            path.len(),
        )
    }

    /// Sends idle drone `u`, standing in the way of a relocation in the step into path frame
    /// `at` (or the frame being planned), straight back to the parking plane from its earliest
    /// free state, if that is safe. Returns whether it went.
    #[allow(clippy::too_many_arguments)]
    fn push_back(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        times: &[f64],
        draft: &mut Draft,
        earliest: &[u16],
        u: u32,
        at: usize,
    ) -> bool {
        let Some(transit) = self.params.transit else {
            return false;
        };
        let parent = *path.last().expect("path ends at the parent");
        let parent_positions = &self.plan.get(parent).expect("parent planned").positions;
        let e = earliest[u as usize] as usize;
        if e >= at || !draft.is_free(u as usize, parent_positions) {
            return false;
        }
        let plan_e = self.plan.get(path[e]).expect("path planned");
        let start = plan_e.positions[u as usize];
        let normal = transit.normal.normalize_or_zero();
        let depth = start.dot(normal);
        if depth < -0.01 || depth >= transit.parking - 0.01 {
            return false; // not between the display and the parking plane
        }
        let target = start + normal * (transit.parking - depth);
        let vmax = self.limits.max_speed as f64 * self.params.reach_margin as f64;
        let ready = times[e] + self.hold_after(plan_e, u as usize);
        let ticks = (start.distance(target) as f64 / (vmax * self.step) - 1e-9).ceil();
        let arrive = self.next_tick(times[e], ready) + ticks * self.step;
        let t_frame = tree.time(frame);
        if arrive > t_frame + 1e-9 {
            return false;
        }
        let mut r = Relocation {
            drone: u,
            start,
            points: waypoints(&[(ready, start), (arrive, target), (t_frame, target)]),
            off_path: Vec::new(),
        };
        let mut ignored = None;
        match self.relocation_is_safe(tree, frame, path, times, draft, e, &r, &mut ignored) {
            Some(modes) => {
                r.off_path = modes;
                self.apply_relocation(tree, path, times, draft, e, &r, None);
                true
            }
            None => false,
        }
    }

    /// Records that `r` is under way at `frame` (logged, so a failed trial takes it back).
    fn add_intent(&mut self, frame: FrameId, r: &Arc<Relocation>) {
        self.intents.entry(frame).or_default().push(r.clone());
        self.undo_log.push(Undo::Intent { frame });
    }

    /// Rewrites one drone's motion into a committed frame, logging the old one.
    fn write_motion(&mut self, frame: FrameId, drone: u32, position: Vec3, depart: f32) {
        let plan = self.plan.get_mut(frame).expect("planned");
        let i = drone as usize;
        let (old_position, old_depart) = (plan.positions[i], plan.depart[i]);
        if old_position == position && old_depart == depart {
            return;
        }
        plan.positions[i] = position;
        plan.depart[i] = depart;
        let aux = self.aux.get_mut(&frame).expect("aux of planned frame");
        aux.grid.remove(old_position, drone);
        aux.grid.insert(position, drone);
        self.undo_log.push(Undo::Motion {
            frame,
            drone,
            position: old_position,
            depart: old_depart,
        });
    }

    /// Marks a drone active at `frame`, and in the subtrees of all its ancestors.
    fn mark_active(&mut self, tree: &FrameTree, frame: FrameId, drone: u32) {
        let i = drone as usize;
        let aux = self.aux.get_mut(&frame).expect("aux");
        if !aux.own.get(i) {
            aux.own.set(i, true);
            self.undo_log.push(Undo::Own {
                frame,
                drone,
                was: false,
            });
        }
        let mut cur = Some(frame);
        while let Some(f) = cur {
            let aux = self.aux.get_mut(&f).expect("aux");
            if aux.subtree.get(i) {
                break; // ancestors already have it
            }
            aux.subtree.set(i, true);
            self.undo_log.push(Undo::Subtree {
                frame: f,
                drone,
                was: false,
            });
            cur = tree.node(f).parent();
        }
    }

    fn rollback(&mut self, savepoint: usize) {
        while self.undo_log.len() > savepoint {
            match self.undo_log.pop().expect("non-empty") {
                Undo::Motion {
                    frame,
                    drone,
                    position,
                    depart,
                } => {
                    let plan = self.plan.get_mut(frame).expect("planned");
                    let i = drone as usize;
                    let now = plan.positions[i];
                    plan.positions[i] = position;
                    plan.depart[i] = depart;
                    let aux = self.aux.get_mut(&frame).expect("aux");
                    aux.grid.remove(now, drone);
                    aux.grid.insert(position, drone);
                }
                Undo::Own { frame, drone, was } => self
                    .aux
                    .get_mut(&frame)
                    .expect("aux")
                    .own
                    .set(drone as usize, was),
                Undo::Subtree { frame, drone, was } => self
                    .aux
                    .get_mut(&frame)
                    .expect("aux")
                    .subtree
                    .set(drone as usize, was),
                Undo::Intent { frame } => {
                    if let Some(list) = self.intents.get_mut(&frame) {
                        list.pop();
                    }
                }
            }
        }
    }

    /// Whether the planned subtree under `root` may be sent back for planning again: not one
    /// about to be flown, and only so many per call (two branches could otherwise keep
    /// undoing each other).
    fn may_replan(&self, tree: &FrameTree, root: FrameId, draft: &Draft) -> bool {
        let soonest = tree.node(tree.root()).tick + 3;
        tree.node(root).tick >= soonest && (draft.replan.len() as u32) < self.replans_left
    }

    /// Commits a drafted frame; returns how many subtrees it sent back for planning again.
    fn commit(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        mut draft: Draft,
    ) -> u32 {
        let replan = std::mem::take(&mut draft.replan);
        let parent = *path.last().expect("path ends at the parent");
        let t_frame = tree.time(frame);
        let carried: Vec<Arc<Relocation>> = self
            .intents
            .get(&parent)
            .map(|list| {
                list.iter()
                    .filter(|r| {
                        let arrival = r.points.last().expect("points").0;
                        t_frame < arrival - 1e-9
                            && draft.plan.positions[r.drone as usize].distance(r.at(t_frame)) < 1e-4
                    })
                    .cloned()
                    .collect()
            })
            .unwrap_or_default();
        if !carried.is_empty() {
            self.intents.entry(frame).or_default().extend(carried);
        }
        self.commit_draft(frame, path, draft);
        let mut replanned = 0;
        for root in replan {
            if tree.contains(root) && self.plan.contains(root) {
                self.unplan_subtree(tree, root);
                replanned += 1;
            }
        }
        if replanned > 0 {
            self.replans_left = self.replans_left.saturating_sub(replanned);
            self.refresh_subtree_bits(tree);
        }
        replanned
    }

    fn commit_draft(&mut self, frame: FrameId, path: &[FrameId], draft: Draft) {
        for &f in path {
            self.aux
                .get_mut(&f)
                .expect("path planned")
                .subtree
                .union_with(&draft.own);
        }
        self.aux.insert(
            frame,
            FrameAux {
                grid: draft.grid,
                subtree: draft.own.clone(),
                own: draft.own,
            },
        );
        self.plan.insert(frame, draft.plan);
    }

    /// Builds the failure report for a frame that stayed short: which pixel, and the dark drone
    /// that could be there first (how far, and when).
    fn unreachable_error(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        short: &[usize],
    ) -> PlanError {
        let node = tree.node(frame);
        let t_frame = tree.time(frame);
        let pixel = short.first().copied().unwrap_or(0);
        let position = node
            .frame
            .pixels()
            .get(pixel)
            .map_or(Vec3::ZERO, |p| p.position);
        let earliest = self.earliest_free(tree, frame, path);
        let parent_plan = self
            .plan
            .get(*path.last().expect("path"))
            .expect("path planned");
        // The dark drone that could be there first (its distance, and when it would arrive).
        let mut nearest = (f32::INFINITY, f64::INFINITY);
        for (i, &e) in earliest.iter().enumerate() {
            if parent_plan.pixel_of[i] != NO_PIXEL || self.lost.get(i) {
                continue;
            }
            let j = if self.params.backward_search {
                e as usize
            } else {
                path.len() - 1
            };
            let plan_j = self.plan.get(path[j]).expect("path planned");
            let d = plan_j.positions[i].distance(position);
            let ready = tree.time(path[j]) + self.hold_after(plan_j, i);
            let arrival = ready + d as f64 / self.limits.max_speed as f64;
            if arrival < nearest.1 {
                nearest = (d, arrival);
            }
        }
        PlanError::Unreachable {
            frame,
            tick: node.tick,
            time: t_frame,
            short: short.len(),
            pixel,
            position,
            nearest_distance: nearest.0,
            nearest_arrival: nearest.1,
            trials: self.params.trial_max,
        }
    }
}

impl Draft {
    /// A pixel of this frame without a drone, right at `at`.
    fn open_pixel_at(&self, at: Vec3) -> Option<usize> {
        let mut found = None;
        self.pixel_grid.for_each_near(at, 0.01, |p| {
            if found.is_none()
                && self.plan.drone_of[p as usize] == NO_DRONE
                && self.pixels[p as usize].distance(at) < 0.01
            {
                found = Some(p as usize);
            }
        });
        found
    }

    /// Whether a pixel just below needs a fresh drone right at `at`.
    fn awaits_hop(&self, at: Vec3) -> bool {
        let mut found = false;
        self.upcoming.grid.for_each_near(at, 0.05, |k| {
            found |= self.upcoming.positions[k as usize].distance(at) < 0.05;
        });
        found
    }

    /// Whether a drone at `at` would stand within `clearance` of a pixel still without a drone.
    fn blocks_open_pixel(&self, at: Vec3, clearance: f32) -> bool {
        let mut blocks = false;
        self.pixel_grid.for_each_near(at, clearance, |p| {
            blocks |= self.plan.drone_of[p as usize] == NO_DRONE
                && self.pixels[p as usize].distance(at) < clearance;
        });
        blocks
    }

    /// Whether drone `i` is still unused in this frame (holding, dark, not tracked).
    fn is_free(&self, i: usize, parent_positions: &[Vec3]) -> bool {
        self.plan.pixel_of[i] == NO_PIXEL
            && self.plan.positions[i] == parent_positions[i]
            && !self.lost.get(i)
    }

    fn move_to(&mut self, i: usize, to: Vec3, delay: f32, parent_positions: &[Vec3]) {
        let now = self.plan.positions[i];
        if now != to {
            self.grid.remove(now, i as u32);
            self.grid.insert(to, i as u32);
        }
        self.plan.positions[i] = to;
        self.plan.depart[i] = if to == parent_positions[i] {
            0.0
        } else {
            delay
        };
    }

    /// Takes a hopper's pixel back and returns it to holding.
    fn release(&mut self, i: usize, parent_positions: &[Vec3]) {
        let pixel = self.plan.pixel_of[i];
        if pixel != NO_PIXEL {
            self.plan.drone_of[pixel as usize] = NO_DRONE;
            self.plan.pixel_of[i] = NO_PIXEL;
        }
        self.move_to(i, parent_positions[i], 0.0, parent_positions);
        self.hopper.set(i, false);
        self.own.set(i, false);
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

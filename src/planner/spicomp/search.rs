//! The search driver: depth-first over the unplanned frames, trials per frame, backtracking
//! to the parent, the budgets, and the report of a frame that could not be planned.

use super::store::firm_activity;
use super::*;
use std::cell::RefCell;

impl Spicomp {
    /// Plans every frame of `tree` that has no plan yet. Frames already planned keep their
    /// plans. On failure the frames planned so far are kept (they are complete and safe) and the
    /// error says which frame could not be planned and why.
    pub fn plan(&mut self, tree: &FrameTree) -> Result<PlanReport, PlanError> {
        let start = Instant::now();
        if !self.plan.contains(tree.root()) {
            return Err(PlanError::NoRootPlan);
        }
        self.aux.retain(|&f, _| tree.contains(f));
        self.demand.decay();
        self.take_stock(tree, tree.root());
        self.refresh_subtree_bits(tree);
        let mut report = PlanReport::default();
        self.replans_left = MAX_REPLANS_PER_CALL;
        self.queries.set(0);
        self.shortfalls = 0;
        self.reachable_shortfalls = 0;
        let mut planned_here: FxHashSet<FrameId> = FxHashSet::default();
        let mut backtracked: FxHashMap<FrameId, u32> = FxHashMap::default();
        // Frames given up on in this call: their subtrees wait for the next call, while the rest
        // of the tree is still planned.
        let mut given_up: FxHashSet<FrameId> = FxHashSet::default();
        let mut first_error = None;
        self.failed_before
            .retain(|&f| tree.contains(f) && !self.plan.contains(f));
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
                    self.failed_before.remove(&frame);
                    report.planned_frames += 1;
                }
                Err(error) if error.is_budget_spent() => return Err(error),
                Err(error) => {
                    self.failed_before.insert(frame);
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
    pub(super) fn check_budgets(
        &self,
        tree: &FrameTree,
        report: &PlanReport,
    ) -> Result<(), PlanError> {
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

    /// The unplanned frame due first (the earliest tick; of those, the first in depth-first
    /// order) outside the subtrees given up on. Depth-first alone spent a replan's budget deep
    /// in one branch while the next frame of another branch, due at once, stayed unplanned.
    pub(super) fn next_unplanned(
        &self,
        tree: &FrameTree,
        given_up: &FxHashSet<FrameId>,
    ) -> Option<FrameId> {
        let mut due_first: Option<(u64, FrameId)> = None;
        let mut stack = vec![tree.root()];
        while let Some(f) = stack.pop() {
            if given_up.contains(&f) {
                continue;
            }
            if !self.plan.contains(f) {
                let tick = tree.node(f).tick;
                if due_first.is_none_or(|(t, _)| tick < t) {
                    due_first = Some((tick, f));
                }
                continue;
            }
            let children: Vec<FrameId> = tree.live_children(f).collect();
            stack.extend(children.into_iter().rev());
        }
        due_first.map(|(_, f)| f)
    }

    /// Frames the last call planned short of pixels their parent showed (a due frame let go
    /// short, a frame short of pixels no drone can reach in time); frames short only of what
    /// their parent already missed are not counted again.
    pub fn shortfalls(&self) -> u32 {
        self.shortfalls
    }

    /// Of [`Spicomp::shortfalls`], the frames short of some pixel a drone could have reached
    /// in time flying straight at full speed (the rest were short only of pixels no drone
    /// could reach: a matter of where the hidden drones were, not of the search).
    pub fn reachable_shortfalls(&self) -> u32 {
        self.reachable_shortfalls
    }

    /// Frames of `tree` without a plan.
    pub fn unplanned(&self, tree: &FrameTree) -> usize {
        tree.depth_first()
            .into_iter()
            .filter(|&f| !self.plan.contains(f))
            .count()
    }

    /// The ancestor to re-plan after `frame` failed: its parent, or higher once the parent has
    /// been re-planned a few times; only frames planned in this call qualify, and never one
    /// let go short because the show held to its longest hold (undone, and not planned again
    /// before the budget ran out, it held the show past that limit: invaders, 10 ticks).
    pub(super) fn backtrack_target(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        planned_here: &FxHashSet<FrameId>,
        backtracked: &FxHashMap<FrameId, u32>,
    ) -> Option<FrameId> {
        const TRIES_PER_ANCESTOR: u32 = 3;
        let mut target = tree.node(frame).parent()?;
        loop {
            if !planned_here.contains(&target)
                || target == tree.root()
                || self.held_to_the_limit(tree.node(target).tick)
            {
                return None;
            }
            if backtracked.get(&target).copied().unwrap_or(0) < TRIES_PER_ANCESTOR {
                return Some(target);
            }
            target = tree.node(target).parent()?;
        }
    }

    /// Recomputes every frame's subtree activity from the frames' own activity.
    pub(super) fn refresh_subtree_bits(&mut self, tree: &FrameTree) {
        let order = tree.depth_first();
        for &f in order.iter().rev() {
            let Some(aux) = self.aux.get(&f) else {
                continue;
            };
            let mut subtree = firm_activity(&aux.own, &aux.loose, &aux.conveyed);
            for c in tree.live_children(f) {
                if let Some(child) = self.aux.get(&c) {
                    subtree.union_with(&child.subtree);
                }
            }
            self.aux.get_mut(&f).expect("present").subtree = subtree;
        }
    }

    pub(super) fn plan_frame(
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
        let pixel_grid = Arc::new({
            // Cells twice the clearance, the radius most pixel queries ask: 8 cells a query.
            let mut g = SpatialHash::new(2.0 * self.clearance());
            for (i, p) in node.frame.pixels().iter().enumerate() {
                g.insert(p.position, i as u32);
            }
            g
        });
        let trial_setup = TrialSetup {
            upcoming: Arc::new(self.upcoming_hops(tree, frame)),
            excused: self.carried_short(tree, frame, &pixel_grid),
            leave_short: self.params.short_when_unreachable
                && self.params.backward_search
                && self.failed_before.contains(&frame),
            pixel_grid,
            hopeless: RefCell::new(Hopeless {
                // Before any trial: a trial's relocations take drones on the branch, and a
                // pixel is hopeless only if no drone of the committed plan could come.
                starts: (self.params.short_when_unreachable && self.params.backward_search)
                    .then(|| self.earliest_starts(tree, frame, &path)),
                answers: FxHashMap::default(),
            }),
        };
        let mut last_short = Vec::new();
        let mut repeats = 0;
        let mut last_boxed = None;
        // Once losses have left too few spare drones to plan complete frames, the show goes
        // on degraded rather than holding for good.
        let lost = self.lost.count_ones();
        let working = (self.drones - lost) as f32;
        let may_be_short = self.short_until.is_some_and(|t| node.tick <= t)
            || (lost > 0 && working < DEGRADED_BELOW_RATIO * node.frame.len() as f32);
        let at_once = self.held_to_the_limit(node.tick);
        for trial in 1..=self.params.trial_max {
            // After a drone loss, a frame may go short rather than hold the show (second try on;
            // at once when the show has held to its longest hold).
            let accept_short = may_be_short && (trial >= 2 || at_once);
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
            match self.try_frame(tree, frame, &path, report, accept_short, &trial_setup) {
                Ok(draft) => {
                    let short: Vec<usize> = draft
                        .plan
                        .unassigned_pixels()
                        .filter(|&p| !trial_setup.excused[p])
                        .collect();
                    if !short.is_empty() {
                        self.shortfalls += 1;
                        if short
                            .iter()
                            .any(|&p| !self.is_hopeless(tree, frame, &trial_setup, p))
                        {
                            self.reachable_shortfalls += 1;
                        }
                    }
                    let unserved: Vec<Vec3> = draft
                        .plan
                        .unassigned_pixels()
                        .map(|p| draft.pixels[p])
                        .collect();
                    self.note_unserved(&unserved);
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
        let unserved: Vec<Vec3> = last_short
            .iter()
            .map(|&p| node.frame.pixels()[p].position)
            .collect();
        self.note_unserved(&unserved);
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

    /// The opening of every trial of `frame`: the tracked pixels on their drones, lost drones
    /// backing out, relocations under way flying on, idle drones backing away from sprites.
    /// None of it samples, so it is the same for every trial.
    fn open_draft(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        parent: FrameId,
        setup: &TrialSetup,
    ) -> Result<Draft, TrialFailure> {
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
            pixel_grid: Arc::clone(&setup.pixel_grid),
            replan: Vec::new(),
            short_by_loss: FxHashSet::default(),
            continuing: BitSet::new(self.drones),
            aside: BitSet::new(self.drones),
            benched: BitSet::new(self.drones),
            loose: BitSet::new(self.drones),
            conveyed: BitSet::new(self.drones),
            upcoming: Arc::clone(&setup.upcoming),
            tracked_grid: Arc::new(SpatialHash::new(1.0)),
            sweep: SweepMemo::default(),
        };
        self.place_tracked(tree, frame, parent, &mut draft)?;
        draft.tracked_grid = Arc::new(self.tracked_grid(&draft));
        self.back_out_lost(&parent_plan.positions, &mut draft);
        self.continue_relocations(tree, parent, &mut draft);
        self.retreat_idle(parent, &mut draft, true);
        // Swept once here, so each trial's own sweeps check only what it changed.
        self.opening_sweep.seed(&mut draft);
        self.draft_conflicts(parent_plan, &mut draft);
        self.opening_sweep.keep(&draft);
        Ok(draft)
    }

    pub(super) fn try_frame(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        report: &mut PlanReport,
        accept_short: bool,
        trial: &TrialSetup,
    ) -> Result<Draft, TrialFailure> {
        let parent = *path.last().expect("path ends at the parent");
        // Rebuilt for every trial rather than copied from the first: a frame mostly plans at
        // its first trial, and the copy kept for the others was a twentieth of the planner's
        // time at 16,000 drones. The rebuild's sweep starts from this very opening's.
        let mut draft = self.open_draft(tree, frame, parent, trial)?;
        let excused = &trial.excused[..];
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
            // First with the idle drones where they stand (one right next to the pixel is
            // often the drone that can reach it), then with those in the way stepped aside.
            report.relocations += self.relocate_hidden(tree, frame, path, &mut draft, &pending);
            pending = open(&draft);
            if !pending.is_empty() {
                report.dodges += self.clear_pixels(tree, frame, parent, &mut draft, &pending);
                report.relocations += self.relocate_hidden(tree, frame, path, &mut draft, &pending);
                pending = open(&draft);
            }
        }
        // A frame going short: drones set off for what it misses, so the frames after it
        // get them. A pixel no drone can reach by the frame, even flying straight at full
        // speed, goes short at once: trying the frame again each tick until it is due (a
        // second later) only left every frame below it unplanned and the drones that could
        // make the next frames whole waiting.
        let short_anyway = accept_short
            || trial.leave_short
            || pending
                .iter()
                .all(|&p| excused[p] || self.is_hopeless(tree, frame, trial, p));
        if !pending.is_empty() && short_anyway && self.params.backward_search {
            report.late_dispatches += self.dispatch_late(tree, frame, path, &mut draft, &pending);
        }
        if !self.params.backward_search {
            report.steered += self.steer_hidden(parent, &mut draft);
        }
        // Drones still idle go back to parking only now, so a drone on its way back can still
        // serve a pixel that reappears where it is; parked ones flow to where they are wanted.
        self.retreat_idle(parent, &mut draft, false);
        self.convey_idle(parent, &mut draft);
        // Pixels already missing in the parent may stay missing: no new loss, and the frames
        // below, with more time, bring the drones. Demanding them at once blocked every frame
        // after a short one: hold, degrade, hold again.
        if pending.is_empty() || short_anyway {
            Ok(draft)
        } else {
            Err(TrialFailure::Short(pending))
        }
    }

    /// The pixels of `frame` excused from being shown because the parent went short of them:
    /// tracked from a missing pixel, or new but next to one (a missing sprite's other look),
    /// or new and joined to such a pixel by the rest of its picture (see
    /// [`excuse_joined_pixels`]; `pixel_grid` holds the frame's pixels).
    fn carried_short(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        pixel_grid: &SpatialHash,
    ) -> Vec<bool> {
        let node = tree.node(frame);
        let mut excused = vec![false; node.frame.len()];
        let parent = node.parent().expect("planned frames have parents");
        let parent_frame = &tree.node(parent).frame;
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let missing: Vec<Vec3> = parent_plan
            .unassigned_pixels()
            .map(|p| parent_frame.pixels()[p].position)
            .collect();
        if missing.is_empty() {
            return excused;
        }
        let mut tracked = vec![false; node.frame.len()];
        for w in &node.tracking {
            tracked[w.end as usize] = true;
            excused[w.end as usize] = parent_plan.drone_of[w.start as usize] == NO_DRONE;
        }
        // A sprite's other look lights cells next to its old ones (a cell diagonal is two safe
        // distances), moved on by up to a step.
        let near = 2.0 * self.limits.safe_distance + self.limits.reach(self.step);
        for (k, pixel) in node.frame.pixels().iter().enumerate() {
            if !tracked[k] {
                excused[k] = missing.iter().any(|m| m.distance(pixel.position) <= near);
            }
        }
        let positions: Vec<Vec3> = node.frame.pixels().iter().map(|p| p.position).collect();
        excuse_joined_pixels(
            &positions,
            pixel_grid,
            &tracked,
            &mut excused,
            self.joining_distance(),
        );
        excused
    }

    /// Two pixels this close belong to one picture for [`excuse_joined_pixels`]: two canvas
    /// cells at CAPT spacing (√2 safe distances each), and a little, so a sprite's row with
    /// gaps (`#.#.#`) holds together.
    fn joining_distance(&self) -> f32 {
        2.0 * std::f32::consts::SQRT_2 * self.limits.safe_distance * 1.05
    }

    /// Whether no working drone, lit or dark, but for those the frame's tracked pixels hold,
    /// could reach pixel `pixel` of `frame` by its time, flying straight at full speed from its
    /// earliest free state on the branch as committed before the frame's trials: a bound no
    /// motion can beat, so no trial of this frame can serve the pixel. Always `false` where
    /// the rule that lets such a pixel go short at once is off (no states were taken; see
    /// [`PlannerParams::short_when_unreachable`]).
    fn is_hopeless(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        setup: &TrialSetup,
        pixel: usize,
    ) -> bool {
        let mut memo = setup.hopeless.borrow_mut();
        if let Some(&answer) = memo.answers.get(&pixel) {
            return answer;
        }
        let Some(starts) = &memo.starts else {
            return false;
        };
        let target = tree.node(frame).frame.pixels()[pixel].position;
        let t_frame = tree.time(frame);
        let speed = self.limits.max_speed as f64;
        let answer = starts
            .iter()
            .all(|&(at, ready)| ready + at.distance(target) as f64 / speed > t_frame + 1e-6);
        memo.answers.insert(pixel, answer);
        answer
    }

    /// Every working drone's earliest free state on the branch to `frame`: where it is, and
    /// from when it may leave there (lost drones left out, and those its tracked pixels hold).
    fn earliest_starts(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
    ) -> Vec<(Vec3, f64)> {
        let parent_plan = self
            .plan
            .get(*path.last().expect("path ends at the parent"))
            .expect("parent planned");
        let mut held = self.lost.clone();
        for w in &tree.node(frame).tracking {
            let drone = parent_plan.drone_of[w.start as usize];
            if drone != NO_DRONE {
                held.set(drone as usize, true);
            }
        }
        let earliest = self.earliest_free(tree, frame, path);
        earliest
            .iter()
            .enumerate()
            .filter(|&(i, _)| !held.get(i))
            .map(|(i, &e)| {
                let plan_j = self.plan.get(path[e as usize]).expect("path planned");
                let ready = tree.time(path[e as usize]) + self.hold_after(plan_j, i);
                (plan_j.positions[i], ready)
            })
            .collect()
    }

    /// Builds the failure report for a frame that stayed short: which pixel, and the dark drone
    /// that could be there first (how far, and when).
    pub(super) fn unreachable_error(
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

/// What every trial of a frame reads and none changes: what is coming below, where the
/// frame's pixels are, and which of them the parent's shortfall excuses.
pub(super) struct TrialSetup {
    upcoming: Arc<Upcoming>,
    pixel_grid: Arc<SpatialHash>,
    excused: Vec<bool>,
    /// The frame has failed before (see [`Spicomp::failed_before`]): what a trial leaves
    /// without a drone goes short, with drones sent on their way to it, rather than the frame
    /// failing again.
    leave_short: bool,
    /// Pixels asked about so far, and whether no drone can reach them by the frame at all
    /// (see [`Spicomp::is_hopeless`]); the same for every trial, so found once.
    hopeless: RefCell<Hopeless>,
}

/// What [`Spicomp::is_hopeless`] works from for a frame: every working drone's earliest free
/// state on the branch (where it is, and from when it may leave; `None` where the rule is
/// off), and the answers per pixel so far.
#[derive(Default)]
struct Hopeless {
    starts: Option<Vec<(Vec3, f64)>>,
    answers: FxHashMap<usize, bool>,
}

/// Spreads the excuses of [`Spicomp::carried_short`] over the pictures they touch: an untracked
/// pixel joined to an excused one by a chain of pixels each within `joining` of the next (lit
/// cells, tracked or not) is excused too; `grid` holds the pixels under their indices. A sprite already short of drones may stay short of
/// the cells it lights next while the drones come: judged pixel by pixel, only the cells right
/// next to a missing one were excused, so a new invaders wave, let go short after a hold, held
/// the whole show again every ten ticks or so as it flew in and lit new cells of its sprites
/// (20 seeds: 255 of invaders' 335 held ticks were its waves; with this 115 of 180).
fn excuse_joined_pixels(
    positions: &[Vec3],
    grid: &SpatialHash,
    tracked: &[bool],
    excused: &mut [bool],
    joining: f32,
) {
    if !excused.contains(&true) {
        return;
    }
    let mut reached: Vec<bool> = excused.to_vec();
    let mut frontier: Vec<usize> = (0..positions.len()).filter(|&k| excused[k]).collect();
    while let Some(k) = frontier.pop() {
        let at = positions[k];
        grid.for_each_near(at, joining, |j| {
            let j = j as usize;
            if !reached[j] && positions[j].distance(at) <= joining {
                reached[j] = true;
                excused[j] |= !tracked[j];
                frontier.push(j);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An excuse spreads along a picture through tracked and untracked pixels alike, marks only
    /// the untracked ones, and stops at a gap wider than the joining distance.
    #[test]
    fn an_excuse_spreads_over_the_picture_it_touches_and_no_further() {
        let at = |x: f32| Vec3::new(x, 0.0, 20.0);
        // 0: excused; 1: tracked (its drone flies on); 2 and 3: new cells of the same picture,
        // 4.2 m apart (a row with a gap); 4: another picture 10 m further.
        let positions = [at(0.0), at(2.1), at(4.2), at(8.4), at(18.4)];
        let tracked = [false, true, false, false, false];
        let mut grid = SpatialHash::new(1.5);
        for (k, &p) in positions.iter().enumerate() {
            grid.insert(p, k as u32);
        }
        let mut excused = [true, false, false, false, false];
        excuse_joined_pixels(&positions, &grid, &tracked, &mut excused, 4.45);
        assert_eq!(excused, [true, false, true, true, false]);

        let mut none = [false; 5];
        excuse_joined_pixels(&positions, &grid, &tracked, &mut none, 4.45);
        assert_eq!(none, [false; 5], "no excuse, nothing to spread");
    }
}

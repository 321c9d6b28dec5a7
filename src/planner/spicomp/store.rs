//! The frame store's edits: rewriting a drone's motion in a committed frame, activity bits,
//! the undo log a failed trial rolls back, and committing a drafted frame.

use super::*;

impl Spicomp {
    /// Records that `r` is under way at `frame` (logged, so a failed trial takes it back).
    pub(super) fn add_intent(&mut self, frame: FrameId, r: &Arc<Relocation>) {
        self.intents.entry(frame).or_default().push(r.clone());
        self.undo_log.push(Undo::Intent { frame });
    }

    /// Rewrites one drone's motion into a committed frame, logging the old one.
    pub(super) fn write_motion(&mut self, frame: FrameId, drone: u32, position: Vec3, depart: f32) {
        let plan = self.plan.get_mut(frame).expect("planned");
        let i = drone as usize;
        let (old_position, old_depart) = (plan.positions[i], plan.depart[i]);
        if old_position == position && old_depart == depart {
            return;
        }
        plan.positions[i] = position;
        plan.depart[i] = depart;
        let aux = self.aux.get_mut(&frame).expect("aux of planned frame");
        aux.grid.relocate(old_position, position, drone);
        self.undo_log.push(Undo::Motion {
            frame,
            drone,
            position: old_position,
            depart: old_depart,
        });
    }

    /// Marks a drone active at `frame`, and in the subtrees of all its ancestors: its move
    /// there now serves a pixel, or with `loose` serves none (a drone on its way to a pixel
    /// still out of reach, see [`Spicomp::dispatch_late`]), so a relocation on the branch
    /// may still rewrite it.
    pub(super) fn mark_active(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        drone: u32,
        loose: bool,
    ) {
        let i = drone as usize;
        let aux = self.aux.get_mut(&frame).expect("aux");
        if aux.loose.get(i) != loose {
            aux.loose.set(i, loose);
            self.undo_log.push(Undo::Loose {
                frame,
                drone,
                was: !loose,
            });
        }
        if !aux.own.get(i) {
            aux.own.set(i, true);
            self.undo_log.push(Undo::Own {
                frame,
                drone,
                was: false,
            });
        }
        // A loose move leaves the subtrees' firm activity as it was.
        let mut cur = (!loose).then_some(frame);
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

    pub(super) fn rollback(&mut self, savepoint: usize) {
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
                    aux.grid.relocate(now, position, drone);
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
                Undo::Loose { frame, drone, was } => self
                    .aux
                    .get_mut(&frame)
                    .expect("aux")
                    .loose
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
    pub(super) fn may_replan(&self, tree: &FrameTree, root: FrameId, draft: &Draft) -> bool {
        let soonest = tree.node(tree.root()).tick + 3;
        tree.node(root).tick >= soonest && (draft.replan.len() as u32) < self.replans_left
    }

    /// Commits a drafted frame; returns how many subtrees it sent back for planning again.
    pub(super) fn commit(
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

    pub(super) fn commit_draft(&mut self, frame: FrameId, path: &[FrameId], draft: Draft) {
        let mut loose = draft.loose;
        for i in draft.plan.drone_of.iter().filter(|&&d| d != NO_DRONE) {
            loose.set(*i as usize, false);
        }
        // The conveyor moves dark drones only, and none it moved is given a pixel after it.
        let conveyed = draft.conveyed;
        debug_assert!(conveyed.ones().all(|i| draft.plan.pixel_of[i] == NO_PIXEL));
        let firm = firm_activity(&draft.own, &loose, &conveyed);
        for &f in path {
            self.aux
                .get_mut(&f)
                .expect("path planned")
                .subtree
                .union_with(&firm);
        }
        self.aux.insert(
            frame,
            FrameAux {
                grid: draft.grid,
                subtree: firm,
                own: draft.own,
                loose,
                conveyed,
            },
        );
        self.plan.insert(frame, draft.plan);
    }
}

/// The drones of `own` whose activity binds them off the branch (see [`FrameAux::subtree`]): lit,
/// or moving for a pixel or along the conveyor; the other `loose` moves left out.
pub(super) fn firm_activity(own: &BitSet, loose: &BitSet, conveyed: &BitSet) -> BitSet {
    let mut firm = own.clone();
    firm.difference_with(loose);
    firm.union_with(conveyed);
    firm
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::sweep::Conflict;
    use super::*;
    use crate::model::{Frame, Pixel, Rgb, TrackedPixel};

    /// A chain root → f1 → f2 of one pixel standing still, shown by drone 0; drone 1 parked
    /// 5 m behind. Planned.
    fn planned_chain() -> (FrameTree, Spicomp, Vec<FrameId>) {
        chain_of(2, Vec3::new(0.0, 5.0, 20.0))
    }

    /// A chain of `frames` frames after the root showing one still pixel lit by drone 0;
    /// drone 1 dark at `dark`. Planned.
    fn chain_of(frames: usize, dark: Vec3) -> (FrameTree, Spicomp, Vec<FrameId>) {
        let pixel = || Frame::new(vec![Pixel::new(Vec3::new(0.0, 0.0, 20.0), Rgb::WHITE)], 1.5);
        let mut tree = FrameTree::new(pixel().unwrap(), 0, 0.1);
        let mut chain = vec![tree.root()];
        for _ in 0..frames {
            let last = *chain.last().unwrap();
            let still = vec![TrackedPixel { start: 0, end: 0 }];
            chain.push(tree.add_child(last, pixel().unwrap(), still).unwrap());
        }
        let mut root_plan = FramePlan::holding(vec![Vec3::new(0.0, 0.0, 20.0), dark], 1);
        root_plan.assign(0, 0);
        let mut planner = Spicomp::new(
            &tree,
            root_plan,
            Limits::default(),
            PlannerParams::default(),
        );
        planner.plan(&tree).expect("a still pixel plans");
        (tree, planner, chain)
    }

    #[test]
    fn rollback_restores_motion_and_activity() {
        let (tree, mut planner, chain) = planned_chain();
        let f2 = chain[2];
        let before = planner.plan.get(f2).unwrap().clone();
        let (own, subtree) = (
            planner.aux[&f2].own.clone(),
            planner.aux[&chain[0]].subtree.clone(),
        );
        let savepoint = planner.undo_log.len();
        let moved = Vec3::new(0.5, 5.0, 20.0);
        planner.write_motion(f2, 1, moved, 0.02);
        planner.mark_active(&tree, f2, 1, false);
        assert_eq!(planner.plan.get(f2).unwrap().positions[1], moved);
        assert!(planner.aux[&f2].own.get(1) && planner.aux[&chain[0]].subtree.get(1));
        planner.rollback(savepoint);
        assert_eq!(planner.plan.get(f2).unwrap(), &before);
        assert_eq!(planner.aux[&f2].own, own);
        assert_eq!(planner.aux[&chain[0]].subtree, subtree);
    }

    #[test]
    fn earliest_free_is_the_last_frame_a_drone_is_active_on_the_branch() {
        let (tree, planner, chain) = planned_chain();
        let path = &chain[..2];
        let earliest = planner.earliest_free(&tree, chain[2], path);
        assert_eq!(earliest[0], 1, "the lit drone is busy up to the parent");
        assert_eq!(earliest[1], 0, "the parked one is free from the root on");
    }

    /// An empty draft of the frame after `parent`: every drone where it is there.
    pub(in crate::planner::spicomp) fn draft_after(planner: &Spicomp, parent: FrameId) -> Draft {
        let plan = planner.plan.get(parent).unwrap();
        let n = plan.drone_count();
        Draft {
            plan: FramePlan::holding(plan.positions.clone(), 0),
            grid: planner.aux[&parent].grid.clone(),
            own: BitSet::new(n),
            tracked: BitSet::new(n),
            hopper: BitSet::new(n),
            lost: BitSet::new(n),
            pixels: Vec::new(),
            pixel_grid: Arc::new(SpatialHash::new(1.0)),
            replan: Vec::new(),
            short_by_loss: FxHashSet::default(),
            continuing: BitSet::new(n),
            aside: BitSet::new(n),
            benched: BitSet::new(n),
            loose: BitSet::new(n),
            conveyed: BitSet::new(n),
            upcoming: Arc::new(Upcoming {
                grid: SpatialHash::new(1.0),
                positions: Vec::new(),
            }),
            tracked_grid: Arc::new(SpatialHash::new(1.0)),
            sweep: SweepMemo::default(),
        }
    }

    #[test]
    fn a_relocation_that_comes_too_close_to_a_lit_drone_is_refused() {
        let parked = Vec3::new(0.0, 3.1, 20.0);
        let (tree, planner, chain) = chain_of(8, parked);
        let (path, frame) = (&chain[..8], chain[8]);
        let times: Vec<f64> = path.iter().map(|&f| tree.time(f)).collect();
        let draft = draft_after(&planner, path[7]);
        let relocation = |to: Vec3| Relocation {
            drone: 1,
            start: parked,
            points: waypoints(&[(0.0, parked), (tree.time(frame), to)]),
            off_path: Vec::new(),
            cut: false,
        };
        let safe = |to: Vec3| {
            let mut blocker = None;
            planner
                .relocation_is_safe(
                    &tree,
                    frame,
                    path,
                    &times,
                    &draft,
                    0,
                    &relocation(to),
                    &mut blocker,
                )
                .is_some()
        };
        assert!(
            safe(Vec3::new(4.0, 3.1, 20.0)),
            "sideways, clear of the lit drone"
        );
        assert!(
            !safe(Vec3::new(1.0, 0.0, 20.0)),
            "ending 1 m from the lit drone"
        );
        assert!(!safe(Vec3::new(0.0, -3.0, 20.0)), "straight through it");
    }

    #[test]
    fn a_sweep_after_a_repair_finds_what_a_full_sweep_finds() {
        // One lit pixel, and a 6 × 6 lattice of dark drones 2 m apart behind it.
        let lit = Vec3::new(0.0, 0.0, 20.0);
        let frame = || Frame::new(vec![Pixel::new(lit, Rgb::WHITE)], 1.5).unwrap();
        let tree = FrameTree::new(frame(), 0, 0.1);
        let mut positions = vec![lit];
        positions.extend(
            (0..36).map(|k| Vec3::new((k % 6) as f32 * 2.0, 5.0, 20.0 + (k / 6) as f32 * 2.0)),
        );
        let mut root_plan = FramePlan::holding(positions.clone(), 1);
        root_plan.assign(0, 0);
        let root = tree.root();
        let planner = Spicomp::new(
            &tree,
            root_plan,
            Limits::default(),
            PlannerParams::default(),
        );
        let parent = planner.plan.get(root).unwrap().clone();
        let mut draft = draft_after(&planner, root);
        let pairs = |found: Vec<Conflict>| found.iter().map(|c| (c.0, c.1)).collect::<Vec<_>>();
        let step_right = |d: usize| positions[d] + Vec3::X * 0.7;
        // Drone 1 steps 0.7 m towards drone 2, 2 m away.
        draft.move_to(1, step_right(1), 0.0, &positions);
        assert_eq!(
            pairs(planner.draft_conflicts(&parent, &mut draft)),
            [(1, 2)]
        );
        // Repaired (back in its place), while drone 14 steps towards drone 15.
        draft.move_to(1, positions[1], 0.0, &positions);
        draft.move_to(14, step_right(14), 0.0, &positions);
        let after_repair = pairs(planner.draft_conflicts(&parent, &mut draft));
        assert_eq!(after_repair, [(14, 15)]);
        // Drone 20 backs away, clear of everything; then its neighbour 21 steps towards it:
        // the pair is drone 20's to report, though only 21 changed.
        draft.move_to(20, positions[20] - Vec3::Y * 0.7, 0.0, &positions);
        assert_eq!(
            pairs(planner.draft_conflicts(&parent, &mut draft)),
            [(14, 15)]
        );
        draft.move_to(21, positions[21] - Vec3::X * 0.7, 0.0, &positions);
        let found = pairs(planner.draft_conflicts(&parent, &mut draft));
        assert_eq!(found, [(14, 15), (20, 21)]);
        let mut fresh = draft.clone();
        fresh.sweep = SweepMemo::default();
        assert_eq!(pairs(planner.draft_conflicts(&parent, &mut fresh)), found);
    }

    /// A still swarm of `count` drones scattered at least 1.6 m apart over a `side` × `side`
    /// m patch of the display and 6 m behind it (so across the broad phase's cells), one lit.
    fn scattered_swarm(rng: &mut ChaCha8Rng, count: usize, side: f32) -> (FrameTree, Spicomp) {
        let mut positions: Vec<Vec3> = Vec::new();
        while positions.len() < count {
            let p = Vec3::new(
                rng.random_range(-side / 2.0..side / 2.0),
                rng.random_range(0.0..6.0),
                rng.random_range(8.0..8.0 + side),
            );
            if positions.iter().all(|q| q.distance(p) >= 1.6) {
                positions.push(p);
            }
        }
        let frame = Frame::new(vec![Pixel::new(positions[0], Rgb::WHITE)], 1.5).unwrap();
        let tree = FrameTree::new(frame, 0, 0.1);
        let mut root_plan = FramePlan::holding(positions, 1);
        root_plan.assign(0, 0);
        let planner = Spicomp::new(
            &tree,
            root_plan,
            Limits::default(),
            PlannerParams::default(),
        );
        (tree, planner)
    }

    /// Moves a random `share` of the drones that `among` picks 0.8 m in a random direction.
    fn scatter_moves(
        rng: &mut ChaCha8Rng,
        draft: &mut Draft,
        from: &[Vec3],
        share: f64,
        among: impl Fn(Vec3) -> bool,
    ) {
        for i in 0..from.len() {
            if among(from[i]) && rng.random_bool(share) {
                let way = Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let to = from[i] + way.clamp_length_max(1.0) * 0.8;
                draft.move_to(i, to, rng.random_range(0.0..0.05), from);
            }
        }
    }

    #[test]
    fn an_opening_swept_from_another_frames_sweep_finds_what_a_full_sweep_finds() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (tree, planner) = scattered_swarm(&mut rng, 1500, 100.0);
        let parent = planner.plan.get(tree.root()).unwrap().clone();
        let mut compared = 0;
        for round in 0..40 {
            // The other frame's opening, then this one's: some moves alike, some not.
            let mut other = draft_after(&planner, tree.root());
            scatter_moves(&mut rng, &mut other, &parent.positions, 0.4, |_| true);
            planner.draft_conflicts(&parent, &mut other);
            planner.opening_sweep.keep(&other);
            // This one makes the same moves in another order (so its broad phase orders the
            // drones of a cell otherwise), and differs in the half x < 0 only: the movers on
            // the far side of the cells along x = 0 must be checked again from the changes.
            let mut this = draft_after(&planner, tree.root());
            for i in (0..parent.positions.len()).rev() {
                let (to, delay) = (other.plan.positions[i], other.plan.depart[i]);
                this.move_to(i, to, delay, &parent.positions);
            }
            let west = |p: Vec3| p.x < 0.0;
            for i in 0..parent.positions.len() {
                if west(parent.positions[i]) && rng.random_bool(0.15) {
                    let back = parent.positions[i];
                    this.move_to(i, back, 0.0, &parent.positions);
                }
            }
            scatter_moves(&mut rng, &mut this, &parent.positions, 0.1, west);
            planner.opening_sweep.seed(&mut this);
            let seeded = planner.draft_conflicts(&parent, &mut this);
            let mut fresh = this.clone();
            fresh.sweep = SweepMemo::default();
            let full = planner.draft_conflicts(&parent, &mut fresh);
            assert_eq!(seeded.len(), full.len(), "round {round}");
            for (a, b) in seeded.iter().zip(&full) {
                assert_eq!((a.0, a.1, a.2.to_bits()), (b.0, b.1, b.2.to_bits()));
            }
            compared += full.len();
        }
        assert!(
            compared > 30,
            "the moves made conflicts to compare: {compared}"
        );
    }

    #[test]
    fn a_probe_answers_each_candidate_as_its_own_conflict_query() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (tree, planner) = scattered_swarm(&mut rng, 160, 24.0);
        let parent = planner.plan.get(tree.root()).unwrap().clone();
        let mut draft = draft_after(&planner, tree.root());
        scatter_moves(&mut rng, &mut draft, &parent.positions, 0.3, |_| true);
        let reach = 0.8;
        let (mut clear, mut blocked) = (0, 0);
        for v in 0..parent.positions.len() {
            if draft.plan.positions[v] != parent.positions[v] {
                continue;
            }
            let from = parent.positions[v];
            let probe = planner.probe(
                &parent.positions,
                &draft.plan,
                &draft.grid,
                v as u32,
                from,
                reach,
            );
            for _ in 0..10 {
                let way = Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let mv = DelayedMove {
                    from,
                    to: from + way.clamp_length_max(1.0) * reach,
                    delay: 0.0,
                };
                let alone = planner.first_conflict(
                    &parent.positions,
                    &draft.plan,
                    &draft.grid,
                    v as u32,
                    &mv,
                );
                assert_eq!(probe.first_conflict(&mv), alone, "drone {v}");
                if alone.is_some() {
                    blocked += 1;
                } else {
                    clear += 1;
                }
            }
        }
        assert!(
            clear > 50 && blocked > 50,
            "{clear} clear, {blocked} blocked"
        );
    }
}

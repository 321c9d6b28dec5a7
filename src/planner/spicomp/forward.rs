//! The forward search (RandomAssignment): tracked pixels keep their drones, hopping pixels
//! get a drone within one step's reach, idle drones go back to parking, and — with the
//! backward search off — hidden drones are steered one step a tick towards upcoming hops.

use super::*;

impl Spicomp {
    /// The pixels that need a fresh drone (none carries them in) in the frames up to
    /// [`LOOKAHEAD_TICKS`] below `frame`.
    pub(super) fn upcoming_hops(&self, tree: &FrameTree, frame: FrameId) -> Upcoming {
        let positions = self.upcoming_hop_positions(tree, frame);
        let mut grid = SpatialHash::new(1.0);
        for (k, &p) in positions.iter().enumerate() {
            grid.insert(p, k as u32);
        }
        Upcoming { grid, positions }
    }

    /// Where [`Spicomp::upcoming_hops`] finds them, every branch's in depth-first order.
    pub(super) fn upcoming_hop_positions(&self, tree: &FrameTree, frame: FrameId) -> Vec<Vec3> {
        let mut positions = Vec::new();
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
                    positions.push(p.position);
                }
            }
            stack.extend(tree.live_children(g));
        }
        positions
    }

    /// Tracked pixels keep their drone and follow their straight line.
    pub(super) fn place_tracked(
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
    /// taken slides sideways on its way in; where all of that is taken too, it heads for the
    /// nearest free place in the parking, sideways along the street half way back (see
    /// [`street_steps`]).
    ///
    /// With `early` (before the forward search) only drones standing in the display plane
    /// near a tracked sprite start back, and none a pixel of this frame could use where it
    /// stands; the rest go after the pixels are served, so a drone on its way back can still
    /// take a pixel that reappears where it is.
    pub(super) fn retreat_idle(&self, parent: FrameId, draft: &mut Draft, early: bool) {
        let Some(transit) = self.params.transit else {
            return;
        };
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let normal = self.display_normal();
        let parking = transit.parking;
        let clearance = self.clearance();
        let watch = self.retreat_watch();
        // Free drones between the display and parking: the ones that may step back.
        let candidates: Vec<usize> = (0..self.drones)
            .filter(|&i| draft.is_free(i, &parent_plan.positions))
            .filter(|&i| {
                let depth = parent_plan.positions[i].dot(normal);
                (-0.01..parking - 1e-3).contains(&depth)
            })
            .collect();
        // Only free drones move below, so which of them stand near a tracked drone is known
        // before the first moves.
        let near_tracked = NearTracked {
            positions: &draft.plan.positions,
            swarm_grid: &draft.grid,
            tracked_grid: &draft.tracked_grid,
            tracked: &draft.tracked,
            candidates: &candidates,
            watch,
        }
        .find();
        let (side_a, side_b) = normal.any_orthonormal_pair();
        for i in candidates {
            let from = parent_plan.positions[i];
            let depth = from.dot(normal);
            let retreating = depth > 0.01;
            if early && retreating {
                continue;
            }
            let threatened = retreating || near_tracked.get(i);
            if !threatened
                || (early && draft.blocks_open_pixel(from, self.limits.reach(self.step)))
                || draft.awaits_hop(from)
            {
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
            // Where the parking straight behind is taken (a sprite going out in the same
            // place again and again sends its drones there one after another), last along
            // the street half way back towards the nearest free place in it.
            let behind = from + normal * (parking - depth);
            if let Some(street) = self.street_depth()
                && parking_taken(draft, i as u32, behind, clearance)
            {
                for spot in free_parking_spots(draft, i as u32, behind, (side_a, side_b), clearance)
                {
                    targets.extend(street_steps(from, spot, normal, reach, street));
                }
            }
            let chosen = self.first_clear_move(
                &parent_plan.positions,
                &draft.plan,
                &draft.grid,
                (i as u32, from, hold as f32),
                reach + SPREAD_SLACK,
                targets,
                |to| !draft.blocks_open_pixel(to, clearance),
            );
            if let Some(to) = chosen {
                draft.move_to(i, to, hold as f32, &parent_plan.positions);
                draft.own.set(i, true);
                draft.aside.set(i, true);
                draft.loose.set(i, true);
            }
        }
    }

    /// The depth half way between the display and the parking plane, where idle drones on
    /// their way back move sideways clear of both (each is at least the clearance away);
    /// `None` where the two are too close for that.
    pub(super) fn street_depth(&self) -> Option<f32> {
        let parking = self.params.transit?.parking;
        (parking >= 2.0 * self.clearance()).then_some(parking / 2.0)
    }

    /// How near a tracked drone an idle drone between the display and parking starts back.
    fn retreat_watch(&self) -> f32 {
        self.clearance() + 3.0 * self.limits.reach(self.step)
    }

    /// The tracked drones of `draft` in a grid of [`Spicomp::retreat_watch`] cells.
    pub(super) fn tracked_grid(&self, draft: &Draft) -> SpatialHash {
        let mut grid = SpatialHash::new(self.retreat_watch());
        for u in draft.tracked.ones() {
            grid.insert(draft.plan.positions[u], u as u32);
        }
        grid
    }

    /// The forward search's own placement of hidden drones (the backward search off): for
    /// every pixel of the frames below that needs a fresh drone and has none waiting there, a
    /// free drone (the nearest of those within [`LOOKAHEAD_TICKS`] steps) flies one
    /// step towards it, where that step is safe. Returns how many drones were steered.
    pub(super) fn steer_hidden(&self, parent: FrameId, draft: &mut Draft) -> usize {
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
            let waiting = draft.grid.any_near(q, 0.05, |u| {
                draft.plan.positions[u as usize].distance(q) < 0.05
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
    pub(super) fn hold_after(&self, plan: &FramePlan, i: usize) -> f64 {
        if plan.pixel_of[i] != NO_PIXEL {
            self.hold()
        } else {
            0.0
        }
    }

    /// RandomAssignment within one step: returns how many pixels got a drone.
    pub(super) fn forward_assign(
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
}

/// Which of `candidates` stand within `watch` of a drone in `tracked` (`positions` indexed by
/// drone, `swarm_grid` holding every drone where `positions` has it, `tracked_grid` every
/// drone of `tracked`, and maybe more, where `positions` has it).
struct NearTracked<'a> {
    positions: &'a [Vec3],
    swarm_grid: &'a SpatialHash,
    tracked_grid: &'a SpatialHash,
    tracked: &'a BitSet,
    candidates: &'a [usize],
    watch: f32,
}

impl NearTracked<'_> {
    /// The answer, asked from the smaller side: a sprite among many idle drones (`run gun
    /// --drones 250`: 140 candidates a trial, each asked three grid queries, for a sprite of
    /// 19) asks from the tracked drones, a large display with few idle drones from the
    /// candidates.
    fn find(&self) -> BitSet {
        if self.tracked.count_ones() <= self.candidates.len() {
            self.asking_the_tracked()
        } else {
            self.asking_the_candidates()
        }
    }

    /// By a query of the swarm's grid around each tracked drone.
    fn asking_the_tracked(&self) -> BitSet {
        let positions = self.positions;
        let mut candidate = BitSet::new(positions.len());
        for &i in self.candidates {
            candidate.set(i, true);
        }
        let mut near = BitSet::new(positions.len());
        for u in self.tracked.ones() {
            let at = positions[u];
            self.swarm_grid.for_each_near(at, self.watch, |i| {
                let i = i as usize;
                if candidate.get(i) && positions[i].distance(at) < self.watch {
                    near.set(i, true);
                }
            });
        }
        near
    }

    /// By a query around each candidate of the grid of the tracked drones alone (asked of the
    /// whole swarm's grid, this was half of `run gun --drones 250 --buffer 20`'s replan time;
    /// built for each query, a tenth of `retreat_idle`'s at 16,000 drones).
    fn asking_the_candidates(&self) -> BitSet {
        let positions = self.positions;
        let mut near = BitSet::new(positions.len());
        for &i in self.candidates {
            let from = positions[i];
            let close = self.tracked_grid.any_near(from, self.watch, |u| {
                self.tracked.get(u as usize) && positions[u as usize].distance(from) < self.watch
            });
            near.set(i, close);
        }
        near
    }
}

/// Rings of places around a spot in the parking plane searched for a free one.
const PARKING_RINGS: u32 = 3;

/// Free places in the parking, nearest first, that a drone whose place straight behind is
/// taken tries in turn. The nearest alone may lie across the way of the drone backing out
/// after it: in the slot test a drone waiting in the street for the way there boxed the next
/// one in.
const FREE_SPOTS: usize = 4;

/// Whether a drone of `draft` other than `mover` ends this step within `clearance` of `at`.
pub(super) fn parking_taken(draft: &Draft, mover: u32, at: Vec3, clearance: f32) -> bool {
    draft.grid.any_near(at, clearance, |u| {
        u != mover && draft.plan.positions[u as usize].distance(at) < clearance
    })
}

/// The places nearest to `behind` (a spot in the parking plane, spanned by `sides`) that no
/// drone of `draft` but `mover` takes (see [`parking_taken`]), ring by ring out to
/// [`PARKING_RINGS`] rings a little over the clearance apart: at most [`FREE_SPOTS`] of
/// them, nearest first; none where all are taken.
pub(super) fn free_parking_spots(
    draft: &Draft,
    mover: u32,
    behind: Vec3,
    (side_a, side_b): (Vec3, Vec3),
    clearance: f32,
) -> Vec<Vec3> {
    let spacing = clearance * 1.1;
    (1..=PARKING_RINGS)
        .flat_map(|ring| {
            let radius = ring as f32 * spacing;
            // Six places a ring at the first, twelve at the second, ...
            let places = 6 * ring;
            (0..places).map(move |k| {
                let angle = std::f32::consts::TAU * k as f32 / places as f32;
                behind + (side_a * angle.cos() + side_b * angle.sin()) * radius
            })
        })
        .filter(|at| at.z >= 1.0 && !parking_taken(draft, mover, *at, clearance))
        .take(FREE_SPOTS)
        .collect()
}

/// Steps of `reach` from `from` to a free place `spot` in the parking by the street at depth
/// `street`: back to the street and sideways there until straight in front of the spot, then
/// back into it; after that, straight at the spot, and only sideways where the drone is.
/// Three drones going out in one slot of the invaders' score display, each going straight
/// back to the same spot in the parking, stopped half way behind one another, and the next
/// was boxed in the display until the wave flying through the score went short (invaders
/// seed 41, ticks 575–600: 26 frames short).
fn street_steps(from: Vec3, spot: Vec3, normal: Vec3, reach: f32, street: f32) -> Vec<Vec3> {
    let to = spot - from;
    let depth = from.dot(normal);
    let lateral = to - normal * to.dot(normal);
    let (sideways, dir) = (lateral.length(), lateral.normalize_or_zero());
    let target_depth = if sideways > 0.05 {
        street
    } else {
        spot.dot(normal)
    };
    let back = (target_depth - depth).clamp(-reach, reach);
    let side = (reach * reach - back * back).max(0.0).sqrt().min(sideways);
    vec![
        from + normal * back + dir * side,
        from + to.clamp_length_max(reach),
        from + dir * reach.min(sideways),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_sides_find_the_same_drones_near_a_tracked_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let watch = 2.3;
        for trial in 0..20 {
            let drones = 300;
            let positions: Vec<Vec3> = (0..drones)
                .map(|_| {
                    Vec3::new(
                        rng.random_range(-12.0..12.0),
                        rng.random_range(-8.0..8.0),
                        rng.random_range(-1.0..3.0),
                    )
                })
                .collect();
            let mut swarm_grid = SpatialHash::new(1.1);
            for (i, &p) in positions.iter().enumerate() {
                swarm_grid.insert(p, i as u32);
            }
            let mut tracked = BitSet::new(drones);
            let mut candidates = Vec::new();
            for i in 0..drones {
                match rng.random_range(0..10) {
                    0 => tracked.set(i, true),
                    1..=5 => candidates.push(i),
                    _ => {}
                }
            }
            // Every drone, tracked or not: the grid may hold more than the tracked ones (a
            // trial's untracked drones), and the answer must not change.
            let mut tracked_grid = SpatialHash::new(watch);
            for (i, &p) in positions.iter().enumerate() {
                tracked_grid.insert(p, i as u32);
            }
            let query = NearTracked {
                positions: &positions,
                swarm_grid: &swarm_grid,
                tracked_grid: &tracked_grid,
                tracked: &tracked,
                candidates: &candidates,
                watch,
            };
            let from_tracked = query.asking_the_tracked();
            let from_candidates = query.asking_the_candidates();
            let brute: Vec<usize> = candidates
                .iter()
                .copied()
                .filter(|&i| {
                    tracked
                        .ones()
                        .any(|u| positions[u].distance(positions[i]) < watch)
                })
                .collect();
            assert!(
                !brute.is_empty(),
                "trial {trial}: no drone near a tracked one"
            );
            assert_eq!(
                from_tracked.ones().collect::<Vec<_>>(),
                brute,
                "trial {trial}"
            );
            assert_eq!(
                from_candidates.ones().collect::<Vec<_>>(),
                brute,
                "trial {trial}"
            );
        }
    }
}

//! Conflict repair within one step: conflicts among the movers of a drafted step, hoppers
//! that give their pixel back, idle drones that dodge a tracked sprite (pushing neighbours),
//! and the single-drone conflict query every check goes through.

use super::*;

impl Spicomp {
    /// Finds conflicts among the drones that move in the draft's step and repairs them:
    /// hoppers give their pixel back (and are not tried for it again), idle drones step aside.
    /// Returns how many pixels were freed.
    pub(super) fn resolve_conflicts(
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
                } else if accept_short
                    && draft.stop_if_loose(other as usize, &parent_plan.positions)
                {
                    // A frame that may go short: the drone whose move serves no pixel (it
                    // dodged one threat into an idle drone boxed in where it stands) stops
                    // instead, and what it dodged is repaired again — a sprite pixel that
                    // cannot get past goes short below. Left to the idle one alone, the frame
                    // failed on every tick for good (jumper seed 104: held 116 ticks).
                    handled.insert(other);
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
                    draft.benched.set(o, true);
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

    /// Moves idle drone `w` out of the way of `threat` within one step, if a safe place exists.
    /// A drone boxed in by other idle drones pushes the one in its way first (up to `depth`
    /// deep).
    pub(super) fn dodge(
        &self,
        parent_plan: &FramePlan,
        draft: &mut Draft,
        w: u32,
        threat: u32,
    ) -> bool {
        let from = draft.plan.positions[threat as usize];
        self.dodge_with_pushes(parent_plan, draft, w, from, Some(threat), 2)
    }

    pub(super) fn dodge_with_pushes(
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
        let (a, b) = self.lateral_axes();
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
                            draft.loose.set(wi, true);
                            return true;
                        }
                        Some(hit) if blocker.is_none() && Some(hit) != threat => {
                            blocker = Some(hit)
                        }
                        Some(_) => {}
                    }
                }
            }
            // Off the fixed directions: the clearest gap within reach.
            if let Some(to) = self.clearest_escape(parent_plan, draft, w, reach, delay as f32) {
                draft.move_to(wi, to, delay as f32, &parent_plan.positions);
                draft.own.set(wi, true);
                draft.loose.set(wi, true);
                return true;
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

    /// A place for idle drone `w` to step to, within `reach` and between the display and the
    /// parking plane, whose whole move (after `delay`) keeps clear of everyone: points of a
    /// lattice over the reachable half-ball, the ones farthest from every other drone's end
    /// position first, each pushed a few times away from whoever still stands too near. The
    /// fixed directions of [`Spicomp::dodge_with_pushes`] miss the narrow gaps: a drone gone
    /// dark inside a descending sprite, with lit drones 1.7–2.6 m away on every side, is clear
    /// only a little back and between two of them (invaders seed 223: boxed in on every tick
    /// from 442 to 452, and 31 frames short).
    fn clearest_escape(
        &self,
        parent_plan: &FramePlan,
        draft: &Draft,
        w: u32,
        reach: f32,
        delay: f32,
    ) -> Option<Vec3> {
        /// Candidates refined and checked exactly, best first.
        const CHECKED: usize = 12;
        let from = parent_plan.positions[w as usize];
        let normal = self.display_normal();
        let clearance = self.clearance();
        let (a, b) = self.lateral_axes();
        let depth = from.dot(normal);
        let parking = self.params.transit.map_or(f32::INFINITY, |t| t.parking);
        // Within reach, above the ground and between the display and the parking plane.
        let bound = |mut to: Vec3| {
            to = from + (to - from).clamp_length_max(reach);
            if normal != Vec3::ZERO {
                let d = to.dot(normal).clamp(depth.min(0.0), parking.max(depth));
                to += normal * (d - to.dot(normal));
            }
            to
        };
        let neighbours = |to: Vec3| {
            let mut near = Vec::new();
            draft.grid.for_each_near(to, clearance * 1.5, |u| {
                if u != w {
                    near.push(draft.plan.positions[u as usize]);
                }
            });
            near
        };
        let nearest = |to: Vec3, near: &[Vec3]| {
            near.iter()
                .map(|q| q.distance(to))
                .fold(f32::INFINITY, f32::min)
        };
        let mut ranked: Vec<(f32, Vec3)> = escape_lattice(from, normal, (a, b), reach)
            .map(|to| {
                let to = bound(to);
                (nearest(to, &neighbours(to)), to)
            })
            .collect();
        ranked.sort_by(|x, y| y.0.total_cmp(&x.0));
        ranked.truncate(CHECKED);
        ranked.into_iter().find_map(|(_, to)| {
            let to = pushed_apart(to, clearance, neighbours, bound);
            let clear = to != from
                && to.z >= 1.0
                && nearest(to, &neighbours(to)) >= clearance
                && !draft.blocks_open_pixel(to, clearance);
            let mv = DelayedMove { from, to, delay };
            (clear
                && self
                    .first_conflict(&parent_plan.positions, &draft.plan, &draft.grid, w, &mv)
                    .is_none())
            .then_some(to)
        })
    }

    /// Moves idle drones that would stand too close to a pending pixel out of its way, so a
    /// relocated drone can take it. Returns how many moved.
    pub(super) fn clear_pixels(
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
    pub(super) fn first_conflict(
        &self,
        parent_positions: &[Vec3],
        plan: &FramePlan,
        grid: &SpatialHash,
        v: u32,
        mv: &DelayedMove,
    ) -> Option<u32> {
        self.queries.set(self.queries.get() + 1);
        self.step_world(parent_positions, plan, grid)
            .first_conflict(v, mv)
    }

    /// The neighbourhood drone `v` checks its candidate moves against, when every one of them
    /// starts at `from` and ends within `spread` of it: one broad-phase query for them all, not
    /// one each (the retreat tries up to 25 places, the conveyor 10). The
    /// candidates get the answer [`Spicomp::first_conflict`] gives, drone for drone.
    pub(super) fn probe<'a>(
        &self,
        parent_positions: &'a [Vec3],
        plan: &'a FramePlan,
        grid: &'a SpatialHash,
        v: u32,
        from: Vec3,
        spread: f32,
    ) -> Probe<'a> {
        self.queries.set(self.queries.get() + PROBE_QUERIES);
        let world = self.step_world(parent_positions, plan, grid);
        let mut near = Vec::new();
        // The box of every candidate's own query, so the drones come in the order each of
        // those queries visits them; kept only if their move passes within reach of one.
        grid.for_each_near(from, world.radius + spread, |u| {
            let mu = world.move_of(u);
            if u != v && segment_point_distance(mu.from, mu.to, from) < world.clearance + spread {
                near.push((u, mu));
            }
        });
        Probe {
            near,
            world,
            v,
            from,
            spread,
        }
    }

    /// The first of `candidates` (places drone `v` may move to from `from` after `delay`, none
    /// farther than `spread`) that `allowed` lets through and whose move conflicts with no one.
    /// The first is asked alone (it is mostly free); the rest share one probe.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn first_clear_move(
        &self,
        parent_positions: &[Vec3],
        plan: &FramePlan,
        grid: &SpatialHash,
        (v, from, delay): (u32, Vec3, f32),
        spread: f32,
        candidates: impl IntoIterator<Item = Vec3>,
        allowed: impl Fn(Vec3) -> bool,
    ) -> Option<Vec3> {
        let mv = |to| DelayedMove { from, to, delay };
        let mut candidates = candidates.into_iter().filter(|&to| allowed(to));
        let first = candidates.next()?;
        if self
            .first_conflict(parent_positions, plan, grid, v, &mv(first))
            .is_none()
        {
            return Some(first);
        }
        let mut probe = None;
        candidates.find(|&to| {
            probe
                .get_or_insert_with(|| self.probe(parent_positions, plan, grid, v, from, spread))
                .first_conflict(&mv(to))
                .is_none()
        })
    }

    fn step_world<'a>(
        &self,
        parent_positions: &'a [Vec3],
        plan: &'a FramePlan,
        grid: &'a SpatialHash,
    ) -> StepWorld<'a> {
        StepWorld {
            parent_positions,
            plan,
            grid,
            radius: self.query_radius(),
            clearance: self.clearance(),
            step: self.step as f32,
        }
    }
}

/// What a probe charges the work budget: its one broad-phase query covers the boxes of about
/// 27 cells, against 8 of a single conflict query, and passes the drones it keeps to each
/// candidate.
const PROBE_QUERIES: u64 = 2;

/// A drafted step as conflict queries read it: where each drone starts and ends, and the
/// broad phase over the ends.
struct StepWorld<'a> {
    parent_positions: &'a [Vec3],
    plan: &'a FramePlan,
    grid: &'a SpatialHash,
    radius: f32,
    clearance: f32,
    step: f32,
}

impl StepWorld<'_> {
    fn move_of(&self, u: u32) -> DelayedMove {
        let u = u as usize;
        DelayedMove {
            from: self.parent_positions[u],
            to: self.plan.positions[u],
            delay: self.plan.depart[u],
        }
    }

    /// The first drone, in the broad phase's order, whose move conflicts with drone `v`'s `mv`.
    fn first_conflict(&self, v: u32, mv: &DelayedMove) -> Option<u32> {
        let mut hit = None;
        self.grid.any_near(mv.to, self.radius, |u| {
            let conflict = u != v && conflicts(mv, &self.move_of(u), self.clearance, self.step);
            if conflict {
                hit = Some(u);
            }
            conflict
        });
        hit
    }
}

/// Whether two moves come closer than the clearance during the step.
fn conflicts(a: &DelayedMove, b: &DelayedMove, clearance: f32, step: f32) -> bool {
    !surely_clear(a, b, clearance) && min_distance_delayed(a, b, step) < clearance
}

fn segment_point_distance(a: Vec3, b: Vec3, p: Vec3) -> f32 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// The moves near one drone that its candidate moves may conflict with ([`Spicomp::probe`]).
pub(super) struct Probe<'a> {
    near: Vec<(u32, DelayedMove)>,
    world: StepWorld<'a>,
    v: u32,
    from: Vec3,
    spread: f32,
}

impl Probe<'_> {
    /// The first drone (in the order of a single conflict query) whose move conflicts with
    /// `mv`, which must start where the probe was taken and end within its spread.
    pub(super) fn first_conflict(&self, mv: &DelayedMove) -> Option<u32> {
        debug_assert!(mv.from == self.from && mv.to.distance(self.from) <= self.spread);
        let hit = self
            .near
            .iter()
            .find(|(_, mu)| conflicts(mv, mu, self.world.clearance, self.world.step))
            .map(|&(u, _)| u);
        debug_assert_eq!(
            hit,
            self.world.first_conflict(self.v, mv),
            "a probe differs from its conflict query"
        );
        hit
    }
}

/// Points within `reach` of `from`: 0–95 % of it back along `normal`, and sideways in the
/// plane of `a` and `b` in twelve directions, as far as the rest of the reach allows.
fn escape_lattice(
    from: Vec3,
    normal: Vec3,
    (a, b): (Vec3, Vec3),
    reach: f32,
) -> impl Iterator<Item = Vec3> {
    const DIRECTIONS: usize = 12;
    [0.0, 0.25, 0.5, 0.75, 0.95]
        .into_iter()
        .flat_map(move |back| {
            let back = back * reach;
            let side_room = (reach * reach - back * back).max(0.0).sqrt();
            let centre = from + normal * back;
            std::iter::once(centre).chain([0.35, 0.7, 0.95].into_iter().flat_map(move |side| {
                (0..DIRECTIONS).map(move |k| {
                    let angle = k as f32 * std::f32::consts::TAU / DIRECTIONS as f32;
                    centre + (a * angle.cos() + b * angle.sin()) * side * side_room
                })
            }))
        })
}

/// `to` pushed away from the points `neighbours` finds within `clearance` of it (and a little
/// more), a few times, kept within `bound`.
fn pushed_apart(
    mut to: Vec3,
    clearance: f32,
    neighbours: impl Fn(Vec3) -> Vec<Vec3>,
    bound: impl Fn(Vec3) -> Vec3,
) -> Vec3 {
    const ROUNDS: usize = 6;
    let wanted = clearance + 0.02;
    for _ in 0..ROUNDS {
        let push: Vec3 = neighbours(to)
            .iter()
            .filter(|q| q.distance(to) < wanted)
            .map(|q| (to - *q).normalize_or_zero() * (wanted - q.distance(to)))
            .sum();
        if push == Vec3::ZERO {
            break;
        }
        to = bound(to + push);
    }
    to
}

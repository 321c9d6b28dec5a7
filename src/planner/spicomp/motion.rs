//! The motion planner for one hidden drone: the candidate paths of a relocation, their
//! safety on the branch and in the subtrees hanging off it, writing them into the plan,
//! and relocations under way carried on into frames planned later.

use super::pathfind::Leg;
use super::*;

impl Spicomp {
    /// Drones relocating at the parent fly on along their relocation (planned in another
    /// branch before this frame existed), and show a pixel of this frame waiting where they
    /// arrive. Conflicts are resolved with the rest of the draft.
    pub(super) fn continue_relocations(
        &self,
        tree: &FrameTree,
        parent: FrameId,
        draft: &mut Draft,
    ) {
        let Some(intents) = self.intents.get(&parent) else {
            return;
        };
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let parent_positions = &parent_plan.positions;
        let t_parent = tree.time(parent);
        for r in intents {
            let i = r.drone as usize;
            let on_course = r.at(t_parent).distance(parent_positions[i]) < 1e-4;
            if !on_course || !draft.is_free(i, parent_positions) {
                continue;
            }
            let mv = r.step_move(t_parent, self.step);
            // A drone that lit a pixel it passed at the parent holds there for the hold: the
            // rest of its relocation, flown on at once, left that pixel dark at the parent's
            // time (a step the verifier refused: invaders 106, tick 104).
            let moves = mv.to != parent_positions[i];
            if moves && parent_plan.pixel_of[i] != NO_PIXEL {
                continue;
            }
            if moves {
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

    /// Tries relocation paths — through the transit plane (out of the parking or display
    /// plane along its normal, across, and in along the normal), then straight lines (even
    /// speed, late departure, early arrival) — and returns the first that is safe on the branch
    /// and in the branches it touches. With `search`, a leg every fixed path of which is
    /// blocked is searched step by step.
    pub(super) fn find_relocation(
        &self,
        leg: &Leg,
        draft: &Draft,
        search: bool,
        blocker: &mut Option<(u32, usize)>,
    ) -> Option<Relocation> {
        let Leg {
            tree,
            frame,
            path,
            times,
            drone,
            from_index,
            start,
            ready,
            target,
            arrive_by,
        } = *leg;
        let t_frame = tree.time(frame);
        let vmax = self.limits.max_speed as f64 * self.params.reach_margin as f64;
        let per_tick = vmax * self.step;
        let next_tick = |t: f64| self.next_tick(times[from_index], t);
        let mut candidates: Vec<Vec<(f64, Vec3)>> = Vec::new();
        let lanes = self.params.transit.map_or(0, |t| t.lanes);
        for lane in 0..lanes {
            let transit = self.params.transit.expect("lanes imply a transit plane");
            let n = self.display_normal();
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
                let depart_late = arrive_by - (na + nb + nc) * self.step;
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
                        (arrive_by, target),
                    ]));
                }
            }
        }
        let flight = start.distance(target) as f64 / vmax;
        let straight = [
            (ready, arrive_by),
            ((arrive_by - flight).max(ready), arrive_by),
            (ready, next_tick(ready + flight).min(arrive_by).max(ready)),
        ];
        for (depart, arrive) in straight {
            candidates.push(waypoints(&[
                (ready, start),
                (depart, start),
                (arrive, target),
                (arrive_by, target),
            ]));
        }
        // Sent on its way late, the drone flies as far as it gets by the frame and waits
        // there, dark: the frames after this one pick it up from there.
        let late = arrive_by > t_frame + 1e-9;
        if late {
            for points in &mut candidates {
                cut_at(points, t_frame);
            }
        }
        candidates
            .into_iter()
            .filter(|points| points.len() >= 2)
            .map(|points| Relocation {
                drone,
                start,
                points,
                off_path: Vec::new(),
                cut: late,
            })
            .find_map(|mut r| {
                r.off_path = self
                    .relocation_is_safe(tree, frame, path, times, draft, from_index, &r, blocker)?;
                Some(r)
            })
            .or_else(|| {
                // Something stands on every fixed path: search around it.
                (search && !late)
                    .then(|| self.search_relocation(leg, draft, blocker))
                    .flatten()
            })
    }

    /// The safe modes in the subtrees off the branch if `r` is safe; where a drone standing
    /// idle is in its way, the first such drone is kept in `blocker` (with the path index of
    /// the step).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn relocation_is_safe(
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
        // Steps along the branch, into path frames after the earliest free one, and the last
        // step, into the frame being planned.
        for j in from_index + 1..=path.len() {
            let mv = r.step_move(times[j - 1], step);
            if mv.speed(step as f32) > self.limits.max_speed {
                return None;
            }
            if let Some((u, idle)) = self.branch_step_conflict(path, draft, j, r.drone, &mv) {
                if idle {
                    blocker.get_or_insert((u, j));
                }
                return None;
            }
        }
        self.off_path_modes(tree, frame, path, times, draft, from_index, r)
    }

    /// The first drone whose motion in the step into path frame `j` (`path.len()`: the frame
    /// being planned, whose draft holds the step) comes within the clearance of `mv`, drone
    /// `v`'s motion in that step, and whether that drone stands idle there.
    pub(super) fn branch_step_conflict(
        &self,
        path: &[FrameId],
        draft: &Draft,
        j: usize,
        v: u32,
        mv: &DelayedMove,
    ) -> Option<(u32, bool)> {
        let parent_positions = &self.plan.get(path[j - 1]).expect("planned").positions;
        if j == path.len() {
            let u = self.first_conflict(parent_positions, &draft.plan, &draft.grid, v, mv)?;
            return Some((u, draft.is_free(u as usize, parent_positions)));
        }
        let g = path[j];
        let plan_g = self.plan.get(g).expect("planned");
        let u = self.first_conflict(parent_positions, plan_g, &self.aux[&g].grid, v, mv)?;
        let idle = plan_g.positions[u as usize] == parent_positions[u as usize]
            && plan_g.pixel_of[u as usize] == NO_PIXEL;
        Some((u, idle))
    }

    /// How relocation `r` (safe on the branch) behaves in each planned subtree hanging off
    /// the branch after it starts, or `None` where no mode is safe.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn off_path_modes(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        times: &[f64],
        draft: &Draft,
        from_index: usize,
        r: &Relocation,
    ) -> Option<Vec<(FrameId, OffPath)>> {
        let step = self.step;
        // Subtrees hanging off the path after the earliest free frame: the drone was dark
        // there. It flies the same relocation in them too and then waits at the target, where
        // those branches often need a drone as well (the same pixel in a sibling branch); or,
        // where that is not safe, it stops at the fork and holds there.
        let mut modes = Vec::new();
        for (j, root) in self.off_path_roots(tree, frame, path, from_index) {
            let frames = self.planned_subtree(tree, root);
            // Dark there throughout: its moves there, if any, are loose (the subtree bits), and
            // the relocation's motion replaces them.
            let dark = |g: FrameId| {
                self.plan.get(g).expect("planned").pixel_of[r.drone as usize] == NO_PIXEL
            };
            if !frames.iter().all(|&g| dark(g)) {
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
    pub(super) fn safe_in_frame(
        &self,
        tree: &FrameTree,
        g: FrameId,
        v: u32,
        mv: &DelayedMove,
    ) -> bool {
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
    pub(super) fn off_path_roots(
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
    pub(super) fn planned_subtree(&self, tree: &FrameTree, root: FrameId) -> Vec<FrameId> {
        let mut out = Vec::new();
        let mut stack = vec![root];
        while let Some(g) = stack.pop() {
            out.push(g);
            stack.extend(tree.live_children(g).filter(|&c| self.plan.contains(c)));
        }
        out
    }

    pub(super) fn apply_relocation(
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
        // A drone sent for no pixel (a late drone's errand) moves loose: a relocation on the
        // branch may still reroute it.
        let errand = pixel.is_none();
        let intent = Arc::new(r.clone());
        let arrival = r.points.last().expect("relocations have points").0;
        for j in from_index + 1..path.len() {
            if !r.cut {
                self.add_intent(path[j], &intent);
            }
            let mv = r.step_move(times[j - 1], self.step);
            let moved = mv.from != mv.to;
            self.write_motion(path[j], r.drone, mv.to, mv.delay);
            if moved {
                self.mark_active(tree, path[j], r.drone, errand);
            }
        }
        let mut shared = Vec::new();
        for &(root, mode) in &r.off_path {
            if let OffPath::Replan = mode {
                draft.replan.push(root);
                continue;
            }
            for g in self.planned_subtree(tree, root) {
                if matches!(mode, OffPath::Follow) && !r.cut && tree.time(g) < arrival - 1e-9 {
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
                self.mark_active(tree, g, r.drone, errand);
            }
        }
        let parent_positions = &self
            .plan
            .get(*path.last().expect("parent"))
            .expect("planned")
            .positions;
        let last = r.step_move(times[path.len() - 1], self.step);
        draft.move_to(i, last.to, last.delay, parent_positions);
        draft.aside.set(i, false);
        draft.loose.set(i, errand);
        if let Some(pixel) = pixel {
            draft.plan.assign(pixel, i);
        }
        draft.own.set(i, true);
    }

    /// The first tick at or after `t`, counting whole steps from the tick `origin`.
    pub(super) fn next_tick(&self, origin: f64, t: f64) -> f64 {
        origin + ((t - origin) / self.step - 1e-9).ceil() * self.step
    }
}

/// Cuts timed waypoints at `t`: the points before it, then where the path is at `t`.
pub(super) fn cut_at(points: &mut Vec<(f64, Vec3)>, t: f64) {
    let Some(&(t0, p0)) = points.first() else {
        return;
    };
    if t <= t0 + 1e-9 {
        points.truncate(1);
        return;
    }
    let keep = points.partition_point(|w| w.0 < t - 1e-9);
    let at = if keep < points.len() {
        let (a, b) = (points[keep - 1], points[keep]);
        if a.1 == b.1 {
            a.1
        } else {
            a.1 + (b.1 - a.1) * ((t - a.0) / (b.0 - a.0)) as f32
        }
    } else {
        points.last().map_or(p0, |w| w.1)
    };
    points.truncate(keep);
    points.push((t, at));
}

//! Drone loss: lost drones leave the plan, back out of the display and hold; the pixels
//! they block go short.

use super::*;

impl Spicomp {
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

    /// Where lost drone `d`, at `positions[d]` now, is one step later on its way out of the
    /// display, or `None` if it holds where it is. A drone lost in the display plane, or
    /// behind it within the clearance (on its way in), backs straight out towards the
    /// audience to one transit gap in front, where no working drone ever flies (hidden drones
    /// wait and travel behind the display): there it blocks no pixel, and it holds there,
    /// dark. From the display plane it moves away from every drone in or behind it, so only a
    /// drone flying at it can conflict; whatever it conflicts with, the lost drone waits. A
    /// drone lost farther back holds where it is (it blocks no pixel there), as does one whose
    /// place in front is within the clearance of a lost drone already there.
    pub(super) fn lost_exit_step(&self, positions: &[Vec3], d: usize) -> Option<Vec3> {
        let transit = self.params.transit?;
        let normal = self.display_normal();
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
    pub(super) fn back_out_lost(&self, parent_positions: &[Vec3], draft: &mut Draft) {
        for d in self.lost.ones() {
            if let Some(to) = self.lost_exit_step(parent_positions, d) {
                draft.move_to(d, to, 0.0, parent_positions);
                draft.own.set(d, true);
                draft.continuing.set(d, true);
            }
        }
    }

    /// Whether drone `d` is lost, or stands near a lost drone (which may be what boxes it in).
    pub(super) fn boxed_by_lost(&self, parent_plan: &FramePlan, draft: &Draft, d: u32) -> bool {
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
    pub(super) fn blocked_by_lost(&self, draft: &Draft) -> FxHashSet<usize> {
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
}

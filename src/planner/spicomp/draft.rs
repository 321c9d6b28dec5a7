//! The drafted frame's own queries and edits: open pixels, free drones, moves.

use super::*;

impl Draft {
    /// A pixel of this frame without a drone, right at `at`.
    pub(super) fn open_pixel_at(&self, at: Vec3) -> Option<usize> {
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
    pub(super) fn awaits_hop(&self, at: Vec3) -> bool {
        self.upcoming.grid.any_near(at, 0.05, |k| {
            self.upcoming.positions[k as usize].distance(at) < 0.05
        })
    }

    /// Whether a drone at `at` would stand within `clearance` of a pixel still without a drone.
    pub(super) fn blocks_open_pixel(&self, at: Vec3, clearance: f32) -> bool {
        self.pixel_grid.any_near(at, clearance, |p| {
            self.plan.drone_of[p as usize] == NO_DRONE
                && self.pixels[p as usize].distance(at) < clearance
        })
    }

    /// Whether drone `i` may still be relocated to a pixel: free, or only backed away from a
    /// sprite (see [`Draft::aside`]; a relocation replaces that move).
    pub(super) fn may_relocate(&self, i: usize, parent_positions: &[Vec3]) -> bool {
        self.plan.pixel_of[i] == NO_PIXEL
            && (self.plan.positions[i] == parent_positions[i] || self.aside.get(i))
            && !self.lost.get(i)
            && !self.benched.get(i)
    }

    /// Whether drone `i` is still unused in this frame (holding, dark, not tracked, not
    /// benched).
    pub(super) fn is_free(&self, i: usize, parent_positions: &[Vec3]) -> bool {
        self.plan.pixel_of[i] == NO_PIXEL
            && self.plan.positions[i] == parent_positions[i]
            && !self.lost.get(i)
            && !self.benched.get(i)
    }

    pub(super) fn move_to(&mut self, i: usize, to: Vec3, delay: f32, parent_positions: &[Vec3]) {
        let now = self.plan.positions[i];
        if now != to {
            self.grid.relocate(now, to, i as u32);
        }
        self.plan.positions[i] = to;
        self.plan.depart[i] = if to == parent_positions[i] {
            0.0
        } else {
            delay
        };
    }

    /// Stops drone `i` where it stood if its move this step serves no pixel (a dodge, a step
    /// back, the conveyor, a late drone's errand): not tracked, carrying none, not lost.
    /// Returns whether it did.
    pub(super) fn stop_if_loose(&mut self, i: usize, parent_positions: &[Vec3]) -> bool {
        let loose = self.loose.get(i)
            && !self.tracked.get(i)
            && self.plan.pixel_of[i] == NO_PIXEL
            && !self.lost.get(i);
        if loose {
            self.release(i, parent_positions);
        }
        loose
    }

    /// Takes a hopper's pixel back and returns it to holding.
    pub(super) fn release(&mut self, i: usize, parent_positions: &[Vec3]) {
        let pixel = self.plan.pixel_of[i];
        if pixel != NO_PIXEL {
            self.plan.drone_of[pixel as usize] = NO_DRONE;
            self.plan.pixel_of[i] = NO_PIXEL;
        }
        self.move_to(i, parent_positions[i], 0.0, parent_positions);
        self.hopper.set(i, false);
        self.own.set(i, false);
        self.aside.set(i, false);
        self.loose.set(i, false);
        self.conveyed.set(i, false);
    }
}

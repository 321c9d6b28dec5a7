//! The backward search (RelocateHidden): every free drone's earliest free state on the
//! branch, the choice of the drone that serves an unassigned pixel, and idle drones sent
//! back to parking when they stand in a relocation's way.

use super::forward::{free_parking_spots, parking_taken};
use super::motion::cut_at;
use super::pathfind::Leg;
use super::*;
use crate::model::Frame;

/// Candidate drones per pixel whose relocation is searched step by step when every fixed path
/// is blocked (the search costs up to a few hundred conflict queries; the fixed paths a few
/// dozen).
const SEARCHED_CANDIDATES: u32 = 3;

/// A pixel no drone can reach in time gets one sent its way only if it arrives within this
/// many ticks of the frame (a drone farther off is the conveyor's to bring)...
const MAX_LATE_TICKS: u32 = 10;
/// ... trying this many of the drones that could be there first...
const LATE_CANDIDATES: usize = 2;
/// ... for at most this many pixels of one frame (a whole new wave is the conveyor's too).
const MAX_LATE_PIXELS: usize = 24;

/// Pixels one frame must relocate drones for above which it is a burst...
const BURST_PIXELS: usize = 8;
/// ... and each of its pixels tries this many candidate drones.
const BURST_CANDIDATES: u32 = 3;

impl Spicomp {
    /// The earliest path index from which each drone is free everywhere below on the planned
    /// tree: dark, and moving only loose if at all, off the branch not on the conveyor (so its
    /// motion after that frame may be rewritten, replacing those moves, without disturbing what
    /// any branch shows).
    pub(super) fn earliest_free(
        &self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
    ) -> Vec<u16> {
        let n = self.drones;
        let mut earliest = vec![0u16; n];
        let mut settled = BitSet::new(n);
        for j in (0..path.len()).rev() {
            let f = path[j];
            let next_on_path = path.get(j + 1).copied().unwrap_or(frame);
            // A move that serves no pixel (loose) may be rewritten on the branch, and but for
            // the conveyor's in the subtrees hanging off it (their bits hold firm activity
            // only): the relocation then flies there too, or holds, in place of those moves.
            let mut busy = self.aux[&f].own.clone();
            busy.difference_with(&self.aux[&f].loose);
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
    pub(super) fn relocate_hidden(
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
        let free = self.free_states(path, &times, &earliest, draft, t_frame);
        let node = tree.node(frame);
        let targets: Vec<Vec3> = pixels
            .iter()
            .map(|&p| node.frame.pixels()[p].position)
            .collect();
        let mut lists: Vec<(usize, Vec<(u32, f32)>)> = pixels
            .iter()
            .copied()
            .zip(reachable_from(&free, &targets, t_frame, vmax))
            .collect();
        lists.sort_by_key(|(p, list)| (list.len(), *p));
        // A burst of pixels (a new wave, a whole sprite) shares the budget: fewer candidate
        // drones each and no step-by-step search, so one frame cannot spend the whole
        // replan before any pixel is tried (the frame then goes short or waits, but the
        // frames before it still get planned).
        let burst = pixels.len() > BURST_PIXELS;
        let candidates = if burst {
            BURST_CANDIDATES.min(self.params.relocation_candidates)
        } else {
            self.params.relocation_candidates
        };
        let mut served = 0;
        for (p, list) in lists {
            let q = node.frame.pixels()[p].position;
            let mut options: Vec<(u32, f32)> = list
                .into_iter()
                .filter(|&(i, _)| draft.may_relocate(i as usize, &parent_positions))
                .collect();
            let mut pushes_left = MAX_PUSHES_PER_PIXEL;
            for attempt_index in 0..candidates {
                let search = attempt_index < SEARCHED_CANDIDATES && !burst;
                let Some((i, _)) = sample_weighted(&mut self.rng, &options, self.params.epsilon)
                else {
                    break;
                };
                options.retain(|&(u, _)| u != i);
                let leg = self.leg_from_earliest(tree, frame, path, &times, &earliest, i, q);
                let j = leg.from_index;
                let attempt = |me: &Self, draft: &Draft, blocker: &mut Option<(u32, usize)>| {
                    me.find_relocation(&leg, draft, search, blocker)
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
                    && self.push_back(tree, frame, path, &times, draft, &earliest, u, at, 0)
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

    /// Pixels no free drone can reach by the frame: the drone that could be there first flies
    /// towards each anyway, as far as it gets by the frame, and waits there dark, so the
    /// frames after find it next to the pixel. Left where it stood, that drone was a step
    /// later for the pixel at every tick: each new frame, planned a second ahead, needed it
    /// a little sooner than it could arrive, and the pixel stayed missing frame after frame.
    /// A moving pixel is met on its way (see [`Course::meeting`]), not chased: sent where an
    /// invaders bomb was, a drone 11 m off fell in behind it at nearly the bomb's speed, and
    /// the bomb fell its whole way dark (debug seed 51, ticks 172–187).
    /// Returns how many pixels got a drone on its way.
    pub(super) fn dispatch_late(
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
        let latest = t_frame + MAX_LATE_TICKS as f64 * self.step;
        let parent_positions = self
            .plan
            .get(parent)
            .expect("parent planned")
            .positions
            .clone();
        let free = self.free_states(path, &times, &earliest, draft, t_frame);
        let picture = PictureBox::of(&tree.node(frame).frame);
        let mut sent = 0;
        for &p in pixels.iter().take(MAX_LATE_PIXELS) {
            let course = Course {
                at: tree.node(frame).frame.pixels()[p].position,
                velocity: track_velocity(tree, frame, p),
                time: t_frame,
            };
            // The drones that could be there first, each by a straight flight to where it
            // would meet the pixel.
            let mut first: Vec<(Meeting, u32)> = free
                .iter()
                .filter(|&&(i, _, _)| draft.may_relocate(i as usize, &parent_positions))
                .map(|&(i, at, ready)| (course.meeting(at, ready, vmax, self.step, &picture), i))
                .filter(|(meeting, _)| meeting.arrival <= latest)
                .collect();
            first.sort_by(|(a, i), (b, k)| a.arrival.total_cmp(&b.arrival).then(i.cmp(k)));
            'drones: for &(meeting, i) in first.iter().take(LATE_CANDIDATES) {
                let Meeting {
                    target,
                    arrival,
                    pixel_there,
                } = meeting;
                let on_time =
                    self.leg_from_earliest(tree, frame, path, &times, &earliest, i, target);
                let (j, start) = (on_time.from_index, on_time.start);
                let soonest = self.next_tick(times[0], arrival).max(t_frame + self.step);
                // The straight flight is the least a path takes; one through the transit
                // plane takes a few ticks more (but none after a moving pixel has passed).
                for extra in 0..3 {
                    let arrive_by = soonest + extra as f64 * self.step;
                    if arrive_by > pixel_there + 1e-6 {
                        break;
                    }
                    let leg = Leg {
                        arrive_by,
                        ..on_time
                    };
                    let mut blocker = None;
                    let found = self.find_relocation(&leg, draft, false, &mut blocker);
                    // A path that has not left by the frame brings the drone no nearer, and
                    // one that sends a planned subtree back for planning again costs more
                    // than a late drone is worth.
                    let worth = |r: &Relocation| {
                        r.points.last().is_some_and(|w| w.1 != start)
                            && !r.off_path.iter().any(|(_, m)| matches!(m, OffPath::Replan))
                    };
                    if let Some(r) = found.filter(worth) {
                        self.apply_relocation(tree, path, &times, draft, j, &r, None);
                        sent += 1;
                        break 'drones;
                    }
                }
            }
        }
        sent
    }

    /// The relocation asked of `drone` from its earliest free state on the branch to `target`
    /// by the frame's time.
    #[allow(clippy::too_many_arguments)]
    fn leg_from_earliest<'a>(
        &self,
        tree: &'a FrameTree,
        frame: FrameId,
        path: &'a [FrameId],
        times: &'a [f64],
        earliest: &[u16],
        drone: u32,
        target: Vec3,
    ) -> Leg<'a> {
        let j = earliest[drone as usize] as usize;
        let plan_j = self.plan.get(path[j]).expect("path planned");
        Leg {
            tree,
            frame,
            path,
            times,
            drone,
            from_index: j,
            start: plan_j.positions[drone as usize],
            ready: times[j] + self.hold_after(plan_j, drone as usize),
            target,
            arrive_by: tree.time(frame),
        }
    }

    /// Every free drone's earliest free state that comes before `t_frame`: the drone, where
    /// it is, and from when it may move.
    fn free_states(
        &self,
        path: &[FrameId],
        times: &[f64],
        earliest: &[u16],
        draft: &Draft,
        t_frame: f64,
    ) -> Vec<(u32, Vec3, f64)> {
        let parent = *path.last().expect("path ends at the parent");
        let parent_positions = &self.plan.get(parent).expect("parent planned").positions;
        (0..self.drones)
            .filter(|&i| draft.may_relocate(i, parent_positions))
            .map(|i| {
                let j = earliest[i] as usize;
                let plan_j = self.plan.get(path[j]).expect("path planned");
                let ready = times[j] + self.hold_after(plan_j, i);
                (i as u32, plan_j.positions[i], ready)
            })
            .filter(|&(_, _, ready)| ready < t_frame)
            .collect()
    }

    /// An idle drone boxed in where a sprite is coming, unable to step aside within the step:
    /// sends it back to parking from its earliest free state, earlier on the branch, if that is
    /// safe. Held in place, it would fail this frame on every tick for good.
    pub(super) fn push_back_boxed(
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
            BOXED_PUSHES,
        )
    }

    /// Sends idle drone `u`, standing in the way of a relocation in the step into path frame
    /// `at` (or the frame being planned), back to the parking plane, if that is safe: from
    /// its earliest free state, else from its state a step before `at` (keeping the moves it
    /// made on its way so far); straight back, or where that place is taken to the nearest
    /// free places beside it. A drone that was lit there may cut its hold short, as a dodge
    /// may (see [`Spicomp::dodge_with_pushes`]). A place too far to reach by the frame is
    /// flown towards, and the frames after go on from where it got. Where another free drone
    /// stands in the way and `pushes` are left, that one is sent back first. Returns whether
    /// it went.
    ///
    /// Straight back from the earliest free state alone, the slot test's drones were boxed
    /// in: each cell going out there has the next cell of its sprite coming on behind it and
    /// the drone of the cell before still on its way to parking behind it.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn push_back(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        times: &[f64],
        draft: &mut Draft,
        earliest: &[u16],
        u: u32,
        at: usize,
        pushes: u32,
    ) -> bool {
        let parent = *path.last().expect("path ends at the parent");
        let parent_positions = &self.plan.get(parent).expect("parent planned").positions;
        let e = earliest[u as usize] as usize;
        if self.params.transit.is_none() || e >= at || !draft.is_free(u as usize, parent_positions)
        {
            return false;
        }
        let mut blocker = None;
        for from_index in [e, at - 1] {
            match self.try_push_back(tree, frame, path, times, draft, u, from_index) {
                Ok(()) => return true,
                Err(b) => blocker = blocker.or(b),
            }
            if at - 1 == e {
                break;
            }
        }
        // Something free stands in the way (most often the drone that went out there before,
        // still on its way to parking): it goes first, then this one tries again.
        if pushes > 0
            && let Some((b, j)) = blocker
            && b != u
            && self.push_back(tree, frame, path, times, draft, earliest, b, j, pushes - 1)
        {
            return self.push_back(tree, frame, path, times, draft, earliest, u, at, 0);
        }
        false
    }

    /// One try of [`Spicomp::push_back`], from path frame `from_index`: the free drone first
    /// in the way of the first path tried, if any, when none is safe.
    #[allow(clippy::too_many_arguments)]
    fn try_push_back(
        &mut self,
        tree: &FrameTree,
        frame: FrameId,
        path: &[FrameId],
        times: &[f64],
        draft: &mut Draft,
        u: u32,
        from_index: usize,
    ) -> Result<(), Option<(u32, usize)>> {
        let transit = self.params.transit.expect("checked by push_back");
        let plan_from = self.plan.get(path[from_index]).expect("path planned");
        let start = plan_from.positions[u as usize];
        let normal = self.display_normal();
        let depth = start.dot(normal);
        if depth < -0.01 || depth >= transit.parking - 0.01 {
            return Err(None); // not between the display and the parking plane
        }
        let clearance = self.clearance();
        let behind = start + normal * (transit.parking - depth);
        let mut targets = vec![behind];
        if parking_taken(draft, u, behind, clearance) {
            let sides = normal.any_orthonormal_pair();
            targets.extend(free_parking_spots(draft, u, behind, sides, clearance));
        }
        let hold = self.hold_after(plan_from, u as usize);
        let holds = if hold > 0.0 {
            vec![hold, hold / 4.0, hold / 16.0]
        } else {
            vec![0.0]
        };
        let t_frame = tree.time(frame);
        let t_from = times[from_index];
        let vmax = self.limits.max_speed as f64 * self.params.reach_margin as f64;
        let street = self.street_depth();
        let mut blocker = None;
        for held in holds {
            for &target in &targets {
                let ready = t_from + held;
                let route = parking_route(start, target, normal, street);
                let mut points = timed_at_full_speed(ready, &route, vmax);
                let arrive = self.next_tick(t_from, points.last().expect("a route").0);
                let cut = arrive > t_frame + 1e-9;
                if cut {
                    cut_at(&mut points, t_frame);
                } else {
                    points.push((t_frame, target));
                }
                let mut r = Relocation {
                    drone: u,
                    start,
                    points: waypoints(&points),
                    off_path: Vec::new(),
                    cut,
                };
                let mut idle_blocker = None;
                let safe = self.relocation_is_safe(
                    tree,
                    frame,
                    path,
                    times,
                    draft,
                    from_index,
                    &r,
                    &mut idle_blocker,
                );
                if let Some(modes) = safe {
                    r.off_path = modes;
                    self.apply_relocation(tree, path, times, draft, from_index, &r, None);
                    return Ok(());
                }
                if blocker.is_none() {
                    blocker = self.first_blocker(path, times, draft, from_index, &r);
                }
            }
        }
        Err(blocker)
    }

    /// The first free drone (with the path index of the step) whose motion on the branch
    /// comes within the clearance of relocation `r`, flown from path frame `from_index` on.
    fn first_blocker(
        &self,
        path: &[FrameId],
        times: &[f64],
        draft: &Draft,
        from_index: usize,
        r: &Relocation,
    ) -> Option<(u32, usize)> {
        let parent = *path.last().expect("path ends at the parent");
        let parent_positions = &self.plan.get(parent).expect("parent planned").positions;
        (from_index + 1..=path.len())
            .find_map(|j| {
                let mv = r.step_move(times[j - 1], self.step);
                let (b, _) = self.branch_step_conflict(path, draft, j, r.drone, &mv)?;
                Some((b, j))
            })
            .filter(|&(b, _)| draft.is_free(b as usize, parent_positions))
    }
}

/// The corners of a way back from `start` (between the display and the parking plane) to
/// `spot` in the parking: straight back where the spot is straight behind; else back to the
/// street (see [`Spicomp::street_depth`]), along it until in front of the spot, and back into
/// it, so the drone passes neither the display's drones nor the parked ones close by.
fn parking_route(start: Vec3, spot: Vec3, normal: Vec3, street: Option<f32>) -> Vec<Vec3> {
    let depth = start.dot(normal);
    let to = spot - start;
    let lateral = to - normal * to.dot(normal);
    if lateral.length() < 0.05 {
        return vec![start, spot];
    }
    let street = street.map_or(depth, |s| s.max(depth));
    let on_street = start + normal * (street - depth);
    vec![start, on_street, on_street + lateral, spot]
}

/// Times `route`'s corners for a flight at `speed` from `ready` on.
fn timed_at_full_speed(ready: f64, route: &[Vec3], speed: f64) -> Vec<(f64, Vec3)> {
    let mut t = ready;
    let mut points = vec![(ready, route[0])];
    for pair in route.windows(2) {
        t += pair[0].distance(pair[1]) as f64 / speed;
        points.push((t, pair[1]));
    }
    waypoints(&points)
}

/// Pixels to serve from which the free drones are first put in a broad phase; for fewer, a
/// scan of every free drone per pixel is cheaper.
const INDEXED_FROM_PIXELS: usize = 16;

/// How many free drones in a row a boxed-in drone's way back may send back first (see
/// [`Spicomp::push_back`]). Two changed nothing in the slot test.
const BOXED_PUSHES: u32 = 1;

/// For each target, the free drones (drone, where it is, from when it may move) that can get
/// there by `t_frame` at `vmax`, with their distances, in drone order.
fn reachable_from(
    free: &[(u32, Vec3, f64)],
    targets: &[Vec3],
    t_frame: f64,
    vmax: f64,
) -> Vec<Vec<(u32, f32)>> {
    let reaches = |&(i, at, ready): &(u32, Vec3, f64), q: Vec3| {
        let d = at.distance(q);
        ((d as f64) <= vmax * (t_frame - ready)).then_some((i, d))
    };
    let earliest_ready = free.iter().map(|f| f.2).fold(f64::INFINITY, f64::min);
    let farthest = (vmax * (t_frame - earliest_ready)) as f32;
    if targets.len() < INDEXED_FROM_PIXELS || farthest.is_nan() || farthest <= 0.0 {
        return targets
            .iter()
            .map(|&q| free.iter().filter_map(|f| reaches(f, q)).collect())
            .collect();
    }
    // A little wider than the farthest reach, so rounding it to f32 cannot leave a drone out
    // (the exact test above decides).
    let radius = farthest * 1.001 + 1e-3;
    let mut grid = SpatialHash::new(radius);
    for (k, f) in free.iter().enumerate() {
        grid.insert(f.1, k as u32);
    }
    targets
        .iter()
        .map(|&q| {
            let mut near = Vec::new();
            grid.for_each_near(q, radius, |k| near.push(k));
            near.sort_unstable();
            near.iter()
                .filter_map(|&k| reaches(&free[k as usize], q))
                .collect()
        })
        .collect()
}

/// A pixel's straight course as its track in the frame tree shows it: where it is at the
/// frame's time and how fast it moves on.
struct Course {
    at: Vec3,
    /// Metres a second (zero for a pixel not on a steady course, see [`track_velocity`]).
    velocity: Vec3,
    time: f64,
}

/// Where a drone sent for a pixel goes, and when it gets there by a straight flight.
#[derive(Clone, Copy, Debug)]
struct Meeting {
    target: Vec3,
    arrival: f64,
    /// When a moving pixel gets to `target` (infinite for one standing still, or where the
    /// drone can only chase it): the drone must be there by then.
    pixel_there: f64,
}

impl Course {
    /// Where a drone free at `from` from time `ready`, flying straight at `speed`, meets the
    /// pixel: the first of the [`MAX_LATE_TICKS`] ticks after the frame (`step` apart) at
    /// which the drone can be where the pixel will be, looking no farther than the course
    /// stays inside `picture`. A pixel standing still, and one the drone cannot meet so, is
    /// flown to where it is at the frame.
    fn meeting(
        &self,
        from: Vec3,
        ready: f64,
        speed: f64,
        step: f64,
        picture: &PictureBox,
    ) -> Meeting {
        let arrival_at = |target: Vec3| ready + from.distance(target) as f64 / speed;
        if self.velocity != Vec3::ZERO {
            for k in 1..=MAX_LATE_TICKS {
                let after = k as f64 * step;
                let target = self.at + self.velocity * after as f32;
                if !picture.contains(target) {
                    break;
                }
                let arrival = arrival_at(target);
                if arrival <= self.time + after {
                    return Meeting {
                        target,
                        arrival,
                        pixel_there: self.time + after,
                    };
                }
            }
        }
        Meeting {
            target: self.at,
            arrival: arrival_at(self.at),
            pixel_there: f64::INFINITY,
        }
    }
}

/// The velocity, metres a second, of pixel `p` of `frame` on a steady course: its track from
/// the parent, where the parent's pixel came the same way from the grandparent's or was new
/// there (a shot just fired). Zero otherwise: a pixel no track carries in, one that has just
/// started or stopped, or a marching sprite's pixel, which steps and then stands.
fn track_velocity(tree: &FrameTree, frame: FrameId, p: usize) -> Vec3 {
    let position = |f: FrameId, k: usize| tree.node(f).frame.pixels()[k].position;
    let Some((parent, from)) = track_back(tree, frame, p) else {
        return Vec3::ZERO;
    };
    let moved = position(frame, p) - position(parent, from);
    if moved == Vec3::ZERO {
        return Vec3::ZERO;
    }
    let steady = match track_back(tree, parent, from) {
        Some((grandparent, before)) => {
            let moved_before = position(parent, from) - position(grandparent, before);
            moved.distance(moved_before) <= STEADY_TOLERANCE * moved.length()
        }
        // New in the parent, but only where the parent has a parent of its own (the root's
        // pixels have no past to tell).
        None => tree.node(parent).parent().is_some(),
    };
    if steady {
        moved / (tree.time(frame) - tree.time(parent)) as f32
    } else {
        Vec3::ZERO
    }
}

/// The frame before `frame` and the pixel of it that pixel `p` of `frame` is tracked from.
fn track_back(tree: &FrameTree, frame: FrameId, p: usize) -> Option<(FrameId, usize)> {
    let node = tree.node(frame);
    let parent = node.parent()?;
    let w = node.tracking.iter().find(|w| w.end as usize == p)?;
    Some((parent, w.start as usize))
}

/// How far a pixel's move may differ from its move the tick before, as a share of it, for its
/// course to count as steady.
const STEADY_TOLERANCE: f32 = 0.1;

/// The box a frame's pixels span: a pixel on its course is met only inside the picture (a
/// bomb's course goes on under the ground it explodes on).
struct PictureBox {
    min: Vec3,
    max: Vec3,
}

impl PictureBox {
    fn of(frame: &Frame) -> PictureBox {
        let positions = frame.pixels().iter().map(|p| p.position);
        PictureBox {
            min: positions.clone().fold(Vec3::INFINITY, Vec3::min),
            max: positions.fold(Vec3::NEG_INFINITY, Vec3::max),
        }
    }

    fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min - 1e-3).all() && p.cmple(self.max + 1e-3).all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_broad_phase_finds_the_drones_a_scan_finds_in_the_same_order() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let free: Vec<(u32, Vec3, f64)> = (0..500)
            .map(|i| {
                let at = Vec3::new(
                    rng.random_range(-40.0..40.0),
                    0.0,
                    rng.random_range(0.0..40.0),
                );
                (i * 3, at, rng.random_range(0.0..1.0))
            })
            .collect();
        let targets: Vec<Vec3> = (0..INDEXED_FROM_PIXELS + 4)
            .map(|_| {
                Vec3::new(
                    rng.random_range(-40.0..40.0),
                    0.0,
                    rng.random_range(0.0..40.0),
                )
            })
            .collect();
        let indexed = reachable_from(&free, &targets, 1.2, 8.0);
        for (q, found) in targets.iter().zip(&indexed) {
            assert_eq!(found, &reachable_from(&free, &[*q], 1.2, 8.0)[0]);
        }
        assert!(
            indexed.iter().any(|found| found.len() > 1),
            "some targets have several drones in reach"
        );
    }

    /// A bomb falling at 7.4 m/s, 11 m from the nearest drone at the frame's time: chased, the
    /// drone would arrive late where the bomb was; met on its way, it is there first, and the
    /// meeting point is on the bomb's course inside the picture. A pixel standing still is
    /// flown to where it stands.
    #[test]
    fn a_moving_pixel_is_met_on_its_course_and_a_still_one_where_it_stands() {
        let picture = PictureBox {
            min: Vec3::new(-40.0, 0.0, 5.0),
            max: Vec3::new(40.0, 0.0, 60.0),
        };
        let from = Vec3::new(-30.0, 4.0, 30.0);
        let bomb = Course {
            at: Vec3::new(-37.0, 0.0, 38.0),
            velocity: Vec3::new(0.0, 0.0, -7.4),
            time: 1.2,
        };
        let (speed, step) = (8.0, 0.1);
        assert!(
            from.distance(bomb.at) as f64 / speed > bomb.time,
            "chasing is late"
        );
        let Meeting {
            target,
            arrival,
            pixel_there,
        } = bomb.meeting(from, 0.0, speed, step, &picture);
        let ticks_on = ((pixel_there - bomb.time) / step).round();
        assert!(
            (1.0..=MAX_LATE_TICKS as f64).contains(&ticks_on),
            "met {ticks_on} ticks on"
        );
        let course_at = |k: f64| bomb.at + bomb.velocity * (k * step) as f32;
        assert!(
            target.distance(course_at(ticks_on)) < 1e-4,
            "on the course: {target}"
        );
        assert!(
            arrival <= pixel_there,
            "there at {arrival}, the bomb at {pixel_there}"
        );
        let too_late = |k: f64| from.distance(course_at(k)) as f64 / speed > bomb.time + k * step;
        assert!(too_late(ticks_on - 1.0), "the first tick it can be met at");
        let still = Course {
            velocity: Vec3::ZERO,
            ..bomb
        };
        let standing = still.meeting(from, 0.0, speed, step, &picture);
        assert_eq!(standing.target, still.at);
        assert!(
            standing.pixel_there.is_infinite(),
            "a still pixel waits for its drone"
        );
        let under_ground = PictureBox {
            min: Vec3::new(-40.0, 0.0, 37.5),
            ..picture
        };
        assert_eq!(
            bomb.meeting(from, 0.0, speed, step, &under_ground).target,
            bomb.at,
            "no meeting outside the picture"
        );
    }

    /// A dot falling a metre a tick is on a steady course from its third frame, and at once
    /// from its second where it was new in the first; a marching sprite's pixel, stepping
    /// after a tick standing, is not; nor is a pixel no track carries in.
    #[test]
    fn a_pixel_is_on_a_steady_course_only_where_it_kept_its_move() {
        use crate::model::{Pixel, Rgb, TrackedPixel};
        let frame = |zs: &[f32]| {
            let pixels = zs
                .iter()
                .enumerate()
                .map(|(i, &z)| Pixel::new(Vec3::new(10.0 * i as f32, 0.0, z), Rgb::new(255, 0, 0)))
                .collect();
            Frame::new(pixels, 1.5).expect("a valid frame")
        };
        let tracked = |pairs: &[(u32, u32)]| -> Vec<TrackedPixel> {
            pairs
                .iter()
                .map(|&(start, end)| TrackedPixel { start, end })
                .collect()
        };
        // Pixel 0 falls from the start, pixel 1 stands a tick and then steps; a new dot (pixel
        // 2) appears in the second frame and falls on.
        let mut tree = FrameTree::new(frame(&[30.0, 30.0]), 0, 0.1);
        let first = tree.root();
        let second = tree
            .add_child(
                first,
                frame(&[29.0, 30.0, 20.0]),
                tracked(&[(0, 0), (1, 1)]),
            )
            .unwrap();
        let third = tree
            .add_child(
                second,
                frame(&[28.0, 29.0, 19.0]),
                tracked(&[(0, 0), (1, 1), (2, 2)]),
            )
            .unwrap();
        let fourth = tree
            .add_child(
                third,
                frame(&[27.0, 28.0, 18.0, 5.0]),
                tracked(&[(0, 0), (1, 1), (2, 2)]),
            )
            .unwrap();
        let falling = Vec3::new(0.0, 0.0, -10.0);
        assert_eq!(
            track_velocity(&tree, second, 0),
            Vec3::ZERO,
            "the root has no past"
        );
        assert!(track_velocity(&tree, third, 0).distance(falling) < 1e-3);
        assert_eq!(
            track_velocity(&tree, third, 1),
            Vec3::ZERO,
            "it stood, then stepped"
        );
        assert!(
            track_velocity(&tree, fourth, 1).distance(falling) < 1e-3,
            "stepped twice"
        );
        assert!(
            track_velocity(&tree, third, 2).distance(falling) < 1e-3,
            "new, then falling"
        );
        assert_eq!(
            track_velocity(&tree, fourth, 3),
            Vec3::ZERO,
            "no track carries it in"
        );
    }
}

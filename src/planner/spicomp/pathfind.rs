//! The motion planner proper: a space-time search for one hidden drone's relocation among
//! everything already planned on its branch. The paper leaves its MotionPlanner open; a
//! fixed path shape (out along the normal, across in a transit plane, in along the normal)
//! gave a drone up for a pixel whenever anything stood on that one path, even a drone 0.85 m
//! away. The search instead moves the drone a step at a time — on at full reach, waiting, or
//! sideways and deeper around what is in the way — over as many ticks as the frame allows.
//!
//! States are the drone's positions at the ticks of the branch; each step is one straight
//! move after a start delay, checked exactly against every drone's motion in that step. The
//! search is depth-first with the moves ordered by preference: to the *staging point* right
//! behind the pixel (one transit gap back, where no drone of the display can come near it),
//! wait there, and come in along the normal in the last two steps, so the last leg is short
//! and meets nothing that crosses the display. Detours come next, then the drone's step in
//! the branch's own plan (safe, so a drone boxed in where it stands can ride it out), then
//! waiting in place and coming straight in. Positions already explored at a tick (to 0.2 m)
//! are not explored again, and a search expands at most [`MAX_EXPANSIONS`] states.

use super::*;

/// Most states one search expands (each expansion checks up to a dozen moves).
const MAX_EXPANSIONS: usize = 48;

/// Most complete paths whose off-branch modes are checked before the search gives up.
const MAX_COMPLETE_PATHS: usize = 3;

/// Resolution of the explored-set, metres.
const CELL: f32 = 0.2;

/// One explored state: the drone at `at` at step boundary `k` (0: the earliest free frame),
/// reached from `parent` with a start delay of `delay` in the step before.
#[derive(Copy, Clone, Debug)]
struct Node {
    k: usize,
    at: Vec3,
    delay: f32,
    parent: usize,
}

/// A state being expanded: its node, its moves (end position, start delay) in order of
/// preference, and the next move to check.
type Expansion = (usize, Vec<(Vec3, f32)>, usize);

/// What one relocation is asked: move `drone` from `start` (free from `ready`, at path index
/// `from_index`) to `target` by `arrive_by`: the frame's time, or later for a drone sent on
/// its way to a pixel it cannot reach in time (see [`Spicomp::dispatch_late`]).
#[derive(Copy, Clone)]
pub(super) struct Leg<'a> {
    pub(super) tree: &'a FrameTree,
    pub(super) frame: FrameId,
    pub(super) path: &'a [FrameId],
    pub(super) times: &'a [f64],
    pub(super) drone: u32,
    pub(super) from_index: usize,
    pub(super) start: Vec3,
    pub(super) ready: f64,
    pub(super) target: Vec3,
    pub(super) arrive_by: f64,
}

impl Spicomp {
    /// Searches the drone's motion step by step from its earliest free state to the target,
    /// and returns the first path that is safe on the branch and has a safe mode in every
    /// planned subtree hanging off it. Where a drone standing idle is in the way, the first
    /// one met is kept in `blocker` (with the path index of the step).
    pub(super) fn search_relocation(
        &self,
        leg: &Leg,
        draft: &Draft,
        blocker: &mut Option<(u32, usize)>,
    ) -> Option<Relocation> {
        let steps = leg.path.len() - leg.from_index;
        let vmax = self.limits.max_speed * self.params.reach_margin;
        let step = self.step as f32;
        let full = vmax * step;
        if leg.start.distance(leg.target) > full * steps as f32 + 1e-4 {
            return None;
        }
        let normal = self.display_normal();
        let staging = leg.target + normal * self.params.transit.map_or(0.0, |t| t.offset);
        let first_delay = (leg.ready - leg.times[leg.from_index]).clamp(0.0, self.step) as f32;
        let mut nodes = vec![Node {
            k: 0,
            at: leg.start,
            delay: 0.0,
            parent: usize::MAX,
        }];
        // Depth-first, each state's moves checked lazily in order of preference: a path that
        // meets nothing costs one conflict query a step.
        let mut stack: Vec<Expansion> = Vec::new();
        let mut seen: FxHashSet<(usize, [i32; 3])> = FxHashSet::default();
        let mut expansions = 0;
        let mut complete = 0;
        let mut open = Some(0usize);
        loop {
            if let Some(n) = open.take() {
                let node = nodes[n];
                if node.k == steps {
                    complete += 1;
                    let r = self.relocation_from(leg, &nodes, n);
                    if let Some(modes) = self.off_path_modes(
                        leg.tree,
                        leg.frame,
                        leg.path,
                        leg.times,
                        draft,
                        leg.from_index,
                        &r,
                    ) {
                        return Some(Relocation {
                            off_path: modes,
                            ..r
                        });
                    }
                    if complete >= MAX_COMPLETE_PATHS {
                        return None;
                    }
                } else {
                    if expansions >= MAX_EXPANSIONS {
                        return None;
                    }
                    expansions += 1;
                    let min_delay = if node.k == 0 { first_delay } else { 0.0 };
                    let left_after = (steps - node.k - 1) as f32;
                    let moves = self.moves(leg, &node, staging, min_delay, left_after);
                    stack.push((n, moves, 0));
                }
            }
            let (n, moves, next) = stack.last_mut()?;
            let node = nodes[*n];
            let Some(&(to, delay)) = moves.get(*next) else {
                stack.pop();
                continue;
            };
            *next += 1;
            let left_after = (steps - node.k - 1) as f32;
            if to.distance(leg.target) > full * left_after + 1e-4 {
                continue;
            }
            let key = (node.k + 1, (to / CELL).round().as_ivec3().to_array());
            if seen.contains(&key) {
                continue;
            }
            let mv = DelayedMove {
                from: node.at,
                to,
                delay,
            };
            let j = leg.from_index + node.k + 1;
            match self.branch_step_conflict(leg.path, draft, j, leg.drone, &mv) {
                None => {
                    seen.insert(key);
                    nodes.push(Node {
                        k: node.k + 1,
                        at: to,
                        delay,
                        parent: *n,
                    });
                    open = Some(nodes.len() - 1);
                }
                Some((u, idle)) => {
                    if idle && u != leg.drone {
                        blocker.get_or_insert((u, j));
                    }
                }
            }
        }
    }

    /// The moves tried from `node`, most preferred first: `(end position, start delay)`.
    fn moves(
        &self,
        leg: &Leg,
        node: &Node,
        staging: Vec3,
        min_delay: f32,
        left_after: f32,
    ) -> Vec<(Vec3, f32)> {
        let step = self.step as f32;
        let vmax = self.limits.max_speed * self.params.reach_margin;
        let reach = vmax * (step - min_delay);
        let full = vmax * step;
        let at = node.at;
        let target = leg.target;
        let mut out: Vec<(Vec3, f32)> = Vec::with_capacity(24);
        let mut push = |to: Vec3, delay: f32| {
            let ok = to.is_finite()
                && to.z >= 1.0
                && to.dot(self.display_normal()) >= -1e-3
                && at.distance(to) <= vmax * (step - delay) + 1e-5;
            if ok {
                out.push((to, delay));
            }
        };
        let toward = |goal: Vec3, length: f32| at + (goal - at).clamp_length_max(length);
        if left_after == 0.0 {
            // The last step ends on the pixel: as early as the hold allows, as late as full
            // speed allows, or in between.
            let d = at.distance(target);
            let late = (step - d / vmax).max(min_delay);
            push(target, min_delay);
            push(target, late);
            push(target, 0.5 * (min_delay + late));
            return out;
        }
        // Steps the last leg needs from the staging point, and whether there is time to go
        // there first.
        let in_steps = (staging.distance(target) / full - 1e-4).ceil();
        let via_staging =
            (at.distance(staging) / full - 1e-4).ceil() + in_steps <= left_after + 1.0;
        let at_staging = at.distance(staging) < 1e-3;
        if via_staging && !at_staging {
            push(toward(staging, reach), min_delay);
        }
        if at_staging && left_after + 1.0 > in_steps {
            push(at, 0.0); // wait behind the pixel
        }
        // Coming in (or straight at the pixel when there is no time for the staging point).
        push(toward(target, reach), min_delay);
        // Around what is in the way: sideways and deeper, towards the goal.
        let goal = if via_staging { staging } else { target };
        let heading = (goal - at).normalize_or_zero();
        let normal = self.display_normal();
        let (side_a, side_b) = self.lateral_axes();
        for dir in [
            heading + normal,
            heading + side_a,
            heading - side_a,
            heading + side_b,
            heading - side_b,
            normal,
        ] {
            let dir = dir.normalize_or_zero();
            if dir != Vec3::ZERO {
                push(at + dir * reach, min_delay);
            }
        }
        // Where the branch's plan has the drone next: that plan is safe, so a drone boxed in
        // where it stands can ride it out (a dark drone inside a marching formation, every
        // other move meeting the lit drones around it) and turn off towards the goal later.
        if let Some((planned_at, planned_to, planned_delay)) = self.planned_step(leg, node.k)
            && planned_at.distance(at) < 1e-3
        {
            push(planned_to, planned_delay.max(min_delay));
        }
        // Waiting where it is, and the full-speed move leaving late.
        push(at, 0.0);
        let late = toward(goal, 0.5 * full);
        push(late, (step - at.distance(late) / vmax).max(min_delay));
        out
    }

    /// The drone's planned step from search step `k` on the branch: where the plan has it at
    /// the start of the step, where at its end, and its start delay; `None` for the last
    /// step, into the frame being planned.
    fn planned_step(&self, leg: &Leg, k: usize) -> Option<(Vec3, Vec3, f32)> {
        let j = leg.from_index + k + 1;
        let next = self.plan.get(*leg.path.get(j)?)?;
        let now = self.plan.get(leg.path[j - 1])?;
        let i = leg.drone as usize;
        Some((now.positions[i], next.positions[i], next.depart[i]))
    }

    /// The relocation that the search path ending at node `end` describes.
    fn relocation_from(&self, leg: &Leg, nodes: &[Node], end: usize) -> Relocation {
        let mut chain = Vec::new();
        let mut n = end;
        while n != usize::MAX {
            chain.push(nodes[n]);
            n = nodes[n].parent;
        }
        chain.reverse();
        let time_at = |k: usize| {
            leg.times
                .get(leg.from_index + k)
                .copied()
                .unwrap_or_else(|| leg.tree.time(leg.frame))
        };
        let mut points = vec![(time_at(0), leg.start)];
        for w in chain.windows(2) {
            let (a, b) = (w[0], w[1]);
            let t0 = time_at(a.k);
            if b.delay > 0.0 && a.at != b.at {
                points.push((t0 + b.delay as f64, a.at));
            }
            points.push((time_at(b.k), b.at));
        }
        Relocation {
            drone: leg.drone,
            start: leg.start,
            points: waypoints(&points),
            off_path: Vec::new(),
            cut: false,
        }
    }
}

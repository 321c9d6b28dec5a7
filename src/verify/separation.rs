//! Continuous-time separation over a whole show.
//!
//! The time axis from the first to the last waypoint of any drone is cut into windows no longer
//! than a tick and no longer than the time a drone at full speed needs to cross the safe
//! distance. In each window every drone's path is clipped to the window; parry's BVH over the
//! swept boxes (grown by half the safe distance) gives the candidate pairs, those whose boxes
//! overlap, and parry's linear shape cast and point projection decide on each piece of the two
//! piecewise-linear paths (breakpoints of both merged; see [`super::approach`]).
//!
//! A pair in which neither drone moves during a window (after the first) is skipped: its
//! distance is constant there and equal to the distance at the end of the previous window, which
//! was already checked. Windows run in parallel, in a few runs of consecutive ones per thread;
//! each run keeps one BVH, refitted from window to window and rebuilt every [`REBUILD`] windows.
//! Contacts of one pair that continue from one window to the next are merged into one.

use super::approach::approach;
use super::geometry::{Cursors, Point, position_from};
use glam::DVec3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};
use rayon::prelude::*;

/// Most windows one sweep uses (longer shows get longer windows; results stay exact).
const MAX_WINDOWS: usize = 1 << 20;
/// Most windows × drones one sweep uses.
const MAX_DRONE_WINDOWS: usize = 200_000_000;
/// A run of windows rebuilds its BVH this often, and refits it in between: the boxes move little
/// from one window to the next, so the tree stays good for a while, and a refit costs a tenth
/// of a build or less (16,000 drones: 0.3–0.5 ms against 7–10 ms).
const REBUILD: usize = 32;
/// Runs of consecutive windows per thread. Each run starts with a BVH build, so fewer and longer
/// runs are cheaper (16,000 drones, 101 windows on 2 threads: 8 runs a thread cost 1.55× the
/// CPU time of 2); more would only balance uneven windows better.
const RUNS_PER_THREAD: usize = 2;
/// Pieces are measured when the cast finds them within the threshold or the closest distance
/// so far, grown by this fraction: enough that rounding in the cast never hides a piece that
/// the projection would find closer (see [`Ctx::window`]).
const REACH_SLACK: f64 = 1e-6;

/// One continuous contact of two drones below the threshold.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) struct Contact {
    /// Lower drone index.
    pub a: u32,
    /// Higher drone index.
    pub b: u32,
    /// Time of the least distance.
    pub t: f64,
    /// The least distance.
    pub distance: f64,
}

/// The closest pair found, `(distance, a, b, t)`.
pub(crate) type Closest = (f64, u32, u32, f64);

/// Whether `c` beats `best`: nearer, then earlier, then the lower pair. A total order, so that
/// the closest pair does not depend on the order in which pairs are met (or on the threads).
fn beats(c: Closest, best: Option<Closest>) -> bool {
    best.is_none_or(|b| (c.0, c.3, c.1, c.2) < (b.0, b.3, b.1, b.2))
}

/// Everything the sweep found.
#[derive(Clone, Debug, Default)]
pub(crate) struct Sweep {
    /// Merged contacts, ordered by pair.
    pub contacts: Vec<Contact>,
    /// The closest pair among all pairs the broad phase let through (every pair within the
    /// safe distance is), if any.
    pub closest: Option<Closest>,
}

#[derive(Copy, Clone, Debug)]
struct Hit {
    a: u32,
    b: u32,
    window: usize,
    distance: f64,
    t: f64,
    starts_in: bool,
    ends_in: bool,
}

/// The paths of all drones clipped to one window: drone `slot`'s points are
/// `pts[offs[slot]..offs[slot + 1]]`.
#[derive(Default)]
struct SubPaths {
    pts: Vec<Point>,
    offs: Vec<usize>,
}

/// Windows read from the paths at once, drone by drone: each drone's path is then read
/// sequentially, and each window's clipped paths lie together (cache misses dominated before).
const BLOCK: usize = 8;

/// Working memory of one run of windows.
#[derive(Default)]
struct Scratch {
    /// Each drone's swept box in the window, grown by half the safe distance.
    boxes: Vec<Aabb>,
    /// Whether the drone moves during the window.
    moving: Vec<bool>,
    /// The BVH over `boxes` (leaf `slot` is drone `live[slot]`) and its workspace.
    bvh: Bvh,
    workspace: BvhWorkspace,
    /// Windows since the BVH was last built from scratch (`None`: never).
    since_build: Option<usize>,
}

impl Scratch {
    /// Brings the BVH up to `boxes`: refits it, or rebuilds it every [`REBUILD`] windows and
    /// at the start of a run.
    fn refresh_bvh(&mut self) {
        match self.since_build {
            Some(k) => {
                for (slot, b) in self.boxes.iter().enumerate() {
                    self.bvh.insert_or_update_partially(*b, slot as u32, 0.0);
                }
                if k.saturating_add(1) < REBUILD {
                    self.bvh.refit_without_opt();
                    self.since_build = Some(k + 1);
                } else {
                    self.bvh
                        .rebuild(&mut self.workspace, BvhBuildStrategy::Binned);
                    self.since_build = Some(0);
                }
            }
            None => {
                self.bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &self.boxes);
                self.since_build = Some(0);
            }
        }
    }
}

/// Parameters of one sweep.
#[derive(Copy, Clone, Debug)]
pub(crate) struct SweepParams {
    /// The safe distance, metres.
    pub safe: f64,
    /// A pair is in contact when closer than this.
    pub threshold: f64,
    /// Speed limit (for sizing windows); non-positive or NaN when unknown.
    pub max_speed: f64,
    /// Seconds per tick; non-positive or NaN when unknown.
    pub step: f64,
}

/// Checks every pair of drones over all time. `paths[i]` is drone `i`'s path (strictly
/// increasing finite times); an empty path leaves the drone out.
pub(crate) fn sweep(paths: &[Vec<Point>], params: SweepParams) -> Sweep {
    let live: Vec<u32> = (0..paths.len() as u32)
        .filter(|&i| !paths[i as usize].is_empty())
        .collect();
    if live.len() < 2 {
        return Sweep::default();
    }
    let t_lo = live
        .iter()
        .map(|&i| paths[i as usize][0].0)
        .fold(f64::INFINITY, f64::min);
    let t_hi = live
        .iter()
        .map(|&i| paths[i as usize].last().map_or(t_lo, |p| p.0))
        .fold(f64::NEG_INFINITY, f64::max);
    let span = (t_hi - t_lo).max(0.0);
    let safe = if params.safe.is_finite() && params.safe > 0.0 {
        params.safe
    } else {
        0.0
    };
    let speed_known = params.max_speed.is_finite() && params.max_speed > 0.0;
    let mut window = if params.step.is_finite() && params.step > 0.0 {
        params.step
    } else {
        f64::INFINITY
    };
    if speed_known && safe > 0.0 {
        window = window.min(safe / params.max_speed);
    }
    // Windows × drones is the sweep's fixed cost; past a few hundred million, longer windows
    // (still exact, with a coarser broad phase) are cheaper.
    let most = MAX_WINDOWS.min((MAX_DRONE_WINDOWS / live.len()).max(1));
    let n_windows = if span > 0.0 && window.is_finite() {
        ((span / window).ceil() as usize).clamp(1, most)
    } else {
        1
    };
    let window = span / n_windows as f64;
    let bound = |k: usize| {
        if k >= n_windows {
            t_hi
        } else {
            t_lo + k as f64 * window
        }
    };
    let ctx = Ctx {
        paths,
        live: &live,
        margin: safe / 2.0,
        threshold: params.threshold,
    };
    // Consecutive windows per task, so that each drone's cursor only steps forward and the
    // task's BVH is refitted from one window to the next.
    let chunk = n_windows
        .div_ceil(rayon::current_num_threads() * RUNS_PER_THREAD)
        .max(1);
    let starts: Vec<usize> = (0..n_windows).step_by(chunk).collect();
    let per_run: Vec<(Vec<Hit>, Option<Closest>)> = starts
        .into_par_iter()
        .map(|k0| {
            let mut scratch = Scratch::default();
            let mut cursors = Cursors::new(live.len());
            let mut subs: Vec<SubPaths> = (0..BLOCK).map(|_| SubPaths::default()).collect();
            let k1 = (k0 + chunk).min(n_windows);
            let mut hits = Vec::new();
            let mut closest = None;
            for b0 in (k0..k1).step_by(BLOCK) {
                let b1 = (b0 + BLOCK).min(k1);
                let bounds: Vec<(f64, f64)> = (b0..b1).map(|k| (bound(k), bound(k + 1))).collect();
                ctx.clip(&mut cursors, &mut subs, &bounds);
                for (j, k) in (b0..b1).enumerate() {
                    ctx.window(&mut scratch, &subs[j], k, &mut hits, &mut closest);
                }
            }
            (hits, closest)
        })
        .collect();
    let mut closest: Option<Closest> = None;
    let mut hits = Vec::new();
    for (h, c) in per_run {
        hits.extend(h);
        if let Some(c) = c
            && beats(c, closest)
        {
            closest = Some(c);
        }
    }
    Sweep {
        contacts: merge(hits),
        closest,
    }
}

/// Merges the hits of one pair whose contact carries over from one checked window to the next.
/// A contact that is still on at a window's end is still on at the next window the pair is
/// checked in (windows in between were skipped only because neither drone moved), so a hit
/// that ends in contact and the pair's next hit, which then starts in contact, are one contact.
fn merge(mut hits: Vec<Hit>) -> Vec<Contact> {
    hits.sort_by_key(|h| (h.a, h.b, h.window));
    let mut out: Vec<Contact> = Vec::new();
    let mut open: Option<(u32, u32, bool)> = None;
    for h in hits {
        let continues = matches!(open, Some((a, b, true)) if a == h.a && b == h.b) && h.starts_in;
        match out.last_mut() {
            Some(last) if continues => {
                if h.distance < last.distance {
                    last.distance = h.distance;
                    last.t = h.t;
                }
            }
            _ => out.push(Contact {
                a: h.a,
                b: h.b,
                t: h.t,
                distance: h.distance,
            }),
        }
        open = Some((h.a, h.b, h.ends_in));
    }
    out
}

struct Ctx<'a> {
    paths: &'a [Vec<Point>],
    live: &'a [u32],
    margin: f64,
    threshold: f64,
}

impl Ctx<'_> {
    /// Clips every drone's path to each window `bounds[j]`, into `subs[j]`.
    fn clip(&self, cursors: &mut Cursors, subs: &mut [SubPaths], bounds: &[(f64, f64)]) {
        for sub in subs.iter_mut() {
            sub.pts.clear();
            sub.offs.clear();
        }
        for (slot, &d) in self.live.iter().enumerate() {
            let path = &self.paths[d as usize];
            for (sub, &(w0, w1)) in subs.iter_mut().zip(bounds) {
                sub.offs.push(sub.pts.len());
                let i0 = cursors.seek(slot, path, w0);
                sub.pts.push((w0, position_from(path, i0, w0)));
                if w1 > w0 {
                    let mut i = if path[i0].0 <= w0 { i0 + 1 } else { i0 };
                    while i < path.len() && path[i].0 < w1 {
                        sub.pts.push(path[i]);
                        i += 1;
                    }
                    let i1 = cursors.seek(slot, path, w1);
                    sub.pts.push((w1, position_from(path, i1, w1)));
                }
            }
        }
        for sub in subs.iter_mut().take(bounds.len()) {
            sub.offs.push(sub.pts.len());
        }
    }

    /// Checks window `k`, whose clipped paths are `sub`: adds its contacts to `hits` and keeps
    /// `closest` the closest pair met so far in the run.
    ///
    /// A piece is measured only when the cast finds the pair within the larger of the threshold
    /// and the closest distance so far (grown by [`REACH_SLACK`]): a piece farther apart than
    /// both can neither be a contact nor beat the closest pair, so `closest` is still the exact
    /// closest pair of all candidates.
    fn window(
        &self,
        s: &mut Scratch,
        sub: &SubPaths,
        k: usize,
        hits: &mut Vec<Hit>,
        closest: &mut Option<Closest>,
    ) {
        let n = self.live.len();
        s.boxes.clear();
        s.moving.clear();
        for slot in 0..n {
            let pts = &sub.pts[sub.offs[slot]..sub.offs[slot + 1]];
            let p0 = pts[0].1;
            let (mut lo, mut hi, mut moving) = (p0, p0, false);
            for &(_, p) in &pts[1..] {
                lo = lo.min(p);
                hi = hi.max(p);
                moving |= p != p0;
            }
            let (lo, hi) = (
                lo - DVec3::splat(self.margin),
                hi + DVec3::splat(self.margin),
            );
            s.boxes.push(Aabb::new(
                Vector::new(lo.x, lo.y, lo.z),
                Vector::new(hi.x, hi.y, hi.z),
            ));
            s.moving.push(moving);
        }
        s.refresh_bvh();

        let first_window = k == 0;
        let Scratch {
            moving,
            bvh,
            workspace,
            ..
        } = s;
        bvh.traverse_bvtt_single_tree::<false>(workspace, &mut |x, y| {
            let (x, y) = (x as usize, y as usize);
            if !(first_window || moving[x] || moving[y]) {
                return;
            }
            let reach =
                closest.map_or(f64::INFINITY, |c| c.0.max(self.threshold)) * (1.0 + REACH_SLACK);
            let pa = &sub.pts[sub.offs[x]..sub.offs[x + 1]];
            let pb = &sub.pts[sub.offs[y]..sub.offs[y + 1]];
            let ap = approach(pa, pb, reach);
            let (da, db) = (self.live[x], self.live[y]);
            let (da, db) = (da.min(db), da.max(db));
            let c = (ap.distance, da, db, ap.t);
            if ap.distance.is_finite() && beats(c, *closest) {
                *closest = Some(c);
            }
            if ap.distance < self.threshold {
                hits.push(Hit {
                    a: da,
                    b: db,
                    window: k,
                    distance: ap.distance,
                    t: ap.t,
                    starts_in: ap.start < self.threshold,
                    ends_in: ap.end < self.threshold,
                });
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> SweepParams {
        SweepParams {
            safe: 1.5,
            threshold: 1.5 - 1e-4,
            max_speed: 8.0,
            step: 0.1,
        }
    }

    fn line(t0: f64, a: DVec3, t1: f64, b: DVec3) -> Vec<Point> {
        vec![(t0, a), (t1, b)]
    }

    #[test]
    fn crossing_drones_make_one_contact_at_the_crossing() {
        let paths = vec![
            line(
                0.0,
                DVec3::new(-4.0, 0.0, 10.0),
                1.0,
                DVec3::new(4.0, 0.0, 10.0),
            ),
            line(
                0.0,
                DVec3::new(4.0, 0.2, 10.0),
                1.0,
                DVec3::new(-4.0, 0.2, 10.0),
            ),
        ];
        let s = sweep(&paths, params());
        assert_eq!(s.contacts.len(), 1, "{:?}", s.contacts);
        let c = s.contacts[0];
        assert_eq!((c.a, c.b), (0, 1));
        assert!(
            (c.t - 0.5).abs() < 1e-9 && (c.distance - 0.2).abs() < 1e-9,
            "{c:?}"
        );
    }

    #[test]
    fn still_pairs_are_checked_once_and_moving_past_still_ones_is_caught() {
        // d0 and d1 sit 1 m apart all show long; d2 flies through d3 which sits still.
        let still = |x: f64| {
            vec![
                (0.0, DVec3::new(x, 0.0, 10.0)),
                (5.0, DVec3::new(x, 0.0, 10.0)),
            ]
        };
        let paths = vec![
            still(0.0),
            still(1.0),
            line(
                0.0,
                DVec3::new(20.0, -4.0, 10.0),
                5.0,
                DVec3::new(20.0, 4.0, 10.0),
            ),
            still(20.3),
        ];
        let s = sweep(&paths, params());
        assert_eq!(s.contacts.len(), 2, "{:?}", s.contacts);
        assert_eq!((s.contacts[0].a, s.contacts[0].b), (0, 1));
        assert_eq!((s.contacts[1].a, s.contacts[1].b), (2, 3));
        assert!((s.contacts[1].t - 2.5).abs() < 1e-9);
        assert!((s.contacts[1].distance - 0.3).abs() < 1e-9);
        assert!((s.closest.unwrap().0 - 0.3).abs() < 1e-9);
    }

    #[test]
    fn a_far_jump_is_a_big_box_and_still_checked() {
        let paths = vec![
            line(
                0.0,
                DVec3::new(0.0, 0.0, 10.0),
                0.1,
                DVec3::new(100.0, 0.0, 10.0),
            ),
            line(
                0.0,
                DVec3::new(50.0, 0.5, 10.0),
                0.1,
                DVec3::new(50.0, 0.5, 10.0),
            ),
        ];
        let s = sweep(&paths, params());
        assert_eq!(s.contacts.len(), 1);
        assert!((s.contacts[0].distance - 0.5).abs() < 1e-9);
    }

    #[test]
    fn contacts_split_when_the_pair_parts_in_between() {
        // d1 oscillates through d0 twice: two contacts.
        let paths = vec![
            line(
                0.0,
                DVec3::new(0.0, 0.0, 10.0),
                4.0,
                DVec3::new(0.0, 0.0, 10.0),
            ),
            vec![
                (0.0, DVec3::new(-4.0, 0.0, 10.0)),
                (1.0, DVec3::new(4.0, 0.0, 10.0)),
                (2.0, DVec3::new(-4.0, 0.0, 10.0)),
            ],
        ];
        let s = sweep(&paths, params());
        assert_eq!(s.contacts.len(), 2, "{:?}", s.contacts);
    }

    #[test]
    fn a_tiny_step_still_finds_the_crossing() {
        let paths = vec![
            line(
                0.0,
                DVec3::new(-4.0, 0.0, 10.0),
                100.0,
                DVec3::new(4.0, 0.0, 10.0),
            ),
            line(
                0.0,
                DVec3::new(4.0, 0.2, 10.0),
                100.0,
                DVec3::new(-4.0, 0.2, 10.0),
            ),
        ];
        let s = sweep(
            &paths,
            SweepParams {
                step: 1e-9,
                ..params()
            },
        );
        assert_eq!(s.contacts.len(), 1);
        assert!((s.contacts[0].t - 50.0).abs() < 1e-6);
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        assert!(sweep(&[], params()).contacts.is_empty());
        let one = vec![vec![(0.0, DVec3::ZERO)], vec![(0.0, DVec3::ZERO)]];
        let bad = SweepParams {
            safe: f64::NAN,
            threshold: f64::NAN,
            max_speed: f64::NAN,
            step: f64::NAN,
        };
        assert!(sweep(&one, bad).contacts.is_empty());
        assert_eq!(sweep(&one, params()).contacts.len(), 1);
        // The largest coordinates a show can hold (f32), and a jump across all of space.
        let big = f32::MAX as f64;
        let far = vec![
            line(0.0, DVec3::splat(-big), 1.0, DVec3::splat(big)),
            line(0.0, DVec3::splat(big), 1.0, DVec3::splat(-big)),
            line(0.0, DVec3::splat(big), 1.0, DVec3::splat(big)),
            line(0.0, DVec3::ZERO, 1.0, DVec3::ZERO),
        ];
        let s = sweep(&far, params());
        assert!(s.contacts.iter().any(|c| (c.a, c.b) == (0, 1)), "{s:?}");
    }
}

//! The independent verifier: judges a flown [`Show`] — drone trajectories, lights and the frames
//! that were meant to be shown — without sharing any decision code with the planner. The distances
//! between drones rest on parry3d (`parry3d-f64`), a collision-detection library, and on no
//! geometry of the planner's: its BVH over the swept boxes for the broad phase, its linear shape
//! cast of two balls and its point-on-segment projection for the closest approach. The module
//! reports every breach it finds as a [`Breach`] in a [`Report`]:
//!
//! * **separation** in continuous time between every pair of drones ([`Breach::Separation`]);
//! * **speed** of every path segment ([`Breach::Speed`]) and **ground** ([`Breach::UnderGround`]);
//! * **rendering** (the paper's Definition 1): at every frame's time each pixel has exactly one
//!   drone at it, lit in the pixel's colour, and no other drone is lit
//!   ([`Breach::MissingPixel`], [`Breach::WrongColor`], [`Breach::CrowdedPixel`],
//!   [`Breach::StrayLight`]);
//! * the **light rule**: a drone that moves while lit carries a pixel of one frame to a pixel of
//!   the next in a straight line at constant velocity ([`Breach::LitStreak`]);
//! * **pixel trajectory tracking** specifications given in [`VerifyOptions::tracking`]
//!   ([`Breach::TrackingLeft`]).
//!
//! Waypoints and light keys may sit at any times; nothing assumes tick alignment. All geometry
//! is done in `f64`. [`verify`] never panics: a malformed show (NaN, times out of order) is
//! reported as [`Breach::Malformed`] and the offending part is left out of the other checks.
//! The rules and tolerances are documented for users in `docs/show-format.md`.

mod approach;
mod breach;
mod geometry;
mod lights;
mod separation;

pub use breach::{Breach, BreachCounts, BreachKind, TrackingFault};

use crate::model::{DroneId, Rgb, Show, TrackedPixel};
use crate::motion::Limits;
use breach::Sink;
use geometry::{Cursors, Point, PointIndex, between, position_at};
use glam::DVec3;
use lights::Key;
use rayon::prelude::*;

/// Tolerances and extra specifications for [`verify`].
#[derive(Clone, Debug, PartialEq)]
pub struct VerifyOptions {
    /// A drone "is at" a pixel (or on a line) within this many metres; a segment "moves" when it
    /// displaces more than this; a waypoint is under ground below `-position_tolerance`.
    pub position_tolerance: f32,
    /// Two drones are far enough apart at `distance >= safe_distance - separation_tolerance`.
    pub separation_tolerance: f32,
    /// Relative speed tolerance: a segment may fly at `max_speed · (1 + speed_tolerance)`.
    pub speed_tolerance: f32,
    /// Metres of a segment's length forgiven by the speed check, for coordinates rounded in a
    /// file (show files keep 0.1 mm, so each end may be off by up to 0.09 mm).
    pub speed_slack: f32,
    /// A light key up to this many seconds after an instant already counts at that instant, and
    /// lit or dark pieces no longer than this are ignored (show files keep 1 µs).
    pub time_tolerance: f64,
    /// Pixel trajectory tracking specifications to check.
    pub tracking: Vec<TrackingSpec>,
    /// Store at most this many breaches of each kind (all are counted).
    pub max_reported: usize,
    /// The first this many frames are context: shown before the stretch of flight judged (and
    /// judged with the stretch before), so their pixels are not judged or counted again.
    pub context_frames: usize,
}

impl Default for VerifyOptions {
    fn default() -> VerifyOptions {
        VerifyOptions {
            position_tolerance: 1e-3,
            separation_tolerance: 1e-4,
            speed_tolerance: 1e-4,
            speed_slack: 2e-4,
            time_tolerance: 1e-6,
            tracking: Vec::new(),
            max_reported: 1000,
            context_frames: 0,
        }
    }
}

/// One pixel trajectory tracking specification ω: the drone showing pixel `start_pixel` of
/// `show.frames[from_tick_index]` must carry it to pixel `end_pixel` of
/// `show.frames[from_tick_index + 1]`, along the straight line between the two pixels at constant
/// velocity, lit all the way.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct TrackingSpec {
    /// Index into `show.frames` of the start frame.
    pub from_tick_index: usize,
    /// Index of the start pixel in that frame.
    pub start_pixel: u32,
    /// Index of the end pixel in the next frame.
    pub end_pixel: u32,
}

impl From<(usize, TrackedPixel)> for TrackingSpec {
    /// A specification ω of the model's frame tree, flown from `show.frames[from_tick_index]`
    /// (as the simulator's flight recorder lists them).
    fn from((from_tick_index, w): (usize, TrackedPixel)) -> TrackingSpec {
        TrackingSpec {
            from_tick_index,
            start_pixel: w.start,
            end_pixel: w.end,
        }
    }
}

/// The verifier's findings.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The breaches, ordered by time (at most [`VerifyOptions::max_reported`] of each kind).
    pub breaches: Vec<Breach>,
    /// How many breaches of each kind there are in all.
    pub counts: BreachCounts,
    /// Number of drones.
    pub drones: usize,
    /// Number of frames.
    pub frames: usize,
    /// Number of frame pixels checked.
    pub pixels_checked: usize,
    /// The closest pair `(distance, a, b, t)` over all time. Exact whenever the distance is under
    /// the safe distance; `f32::INFINITY` (with `d0`, `d0`, `0.0`) when no pair ever came
    /// within the safe distance of each other along every axis, or there are fewer than two
    /// drones.
    pub min_separation: (f32, DroneId, DroneId, f64),
    /// The highest segment speed of any drone, m/s.
    pub max_speed: f32,
    /// Mean, over all correctly rendered frame pixels, of the fraction of `[t_k, t_k + step)`
    /// during which the rendering drone is lit; `0` when no pixel was rendered.
    pub mean_visible_fraction: f64,
    /// Earliest waypoint, light key or frame time.
    pub start_time: f64,
    /// Latest waypoint, light key or frame time.
    pub end_time: f64,
    /// The limits the show was checked against.
    pub limits: Limits,
}

/// Orders breaches by when they happen, then by kind: the order reports list them in.
fn sort_by_time(breaches: &mut [Breach]) {
    breaches.sort_by(|x, y| x.time().total_cmp(&y.time()).then(x.kind().cmp(&y.kind())));
}

impl Report {
    /// Whether no breach was found.
    pub fn is_clean(&self) -> bool {
        self.counts.total() == 0
    }

    /// Adds the report on the next stretch of the same flight, verified with this one's last
    /// frame as context ([`VerifyOptions::context_frames`]); a separation breach at that very
    /// instant would be counted in both. Keeps at most `max_reported` breaches of each kind, in
    /// order of time, as [`verify`] does.
    pub fn append(&mut self, mut later: Report, max_reported: usize) {
        let mut stored = [0usize; BreachKind::ALL.len()];
        for b in &self.breaches {
            stored[b.kind().index()] += 1;
        }
        // The later stretch's first frame is this one's last.
        let offset = self.frames.saturating_sub(1);
        for b in std::mem::take(&mut later.breaches) {
            let n = &mut stored[b.kind().index()];
            if *n < max_reported {
                *n += 1;
                self.breaches.push(b.frames_later(offset));
            }
        }
        sort_by_time(&mut self.breaches);
        self.counts.merge(&later.counts);
        self.drones = self.drones.max(later.drones);
        let weight = |r: &Report| r.pixels_checked as f64;
        let total = weight(self) + weight(&later);
        if total > 0.0 {
            self.mean_visible_fraction = (self.mean_visible_fraction * weight(self)
                + later.mean_visible_fraction * weight(&later))
                / total;
        }
        self.frames += later.frames;
        self.pixels_checked += later.pixels_checked;
        if later.min_separation.0 < self.min_separation.0 {
            self.min_separation = later.min_separation;
        }
        self.max_speed = self.max_speed.max(later.max_speed);
        self.start_time = self.start_time.min(later.start_time);
        self.end_time = self.end_time.max(later.end_time);
    }

    /// One line, e.g. `verdict: OK (0 breaches; min separation 1.523 m, max speed 7.98 m/s)` or
    /// `verdict: 3 breaches (2 separation, 1 missing pixel)`.
    pub fn verdict_line(&self) -> String {
        let total = self.counts.total();
        if total == 0 {
            return format!(
                "verdict: OK (0 breaches; min separation {}, max speed {:.2} m/s)",
                self.min_separation_text(false),
                self.max_speed
            );
        }
        let kinds: Vec<String> = self
            .counts
            .nonzero()
            .map(|(k, n)| format!("{n} {}", k.label()))
            .collect();
        let noun = if total == 1 { "breach" } else { "breaches" };
        format!("verdict: {total} {noun} ({})", kinds.join(", "))
    }

    /// A few lines: drones, frames, duration, pixels, min separation, max speed, visibility.
    pub fn summary(&self) -> String {
        format!(
            "drones: {}\nframes: {} ({} pixels checked)\nduration: {:.3} s (t = {:.3} s to {:.3} s)\nmin separation: {}\nmax speed: {:.2} m/s (limit {} m/s)\nmean visible fraction: {:.3}",
            self.drones,
            self.frames,
            self.pixels_checked,
            (self.end_time - self.start_time).max(0.0),
            self.start_time,
            self.end_time,
            self.min_separation_text(true),
            self.max_speed,
            self.limits.max_speed,
            self.mean_visible_fraction,
        )
    }

    /// The least distance, e.g. `1.523 m` (with `where_`: `1.523 m (d3–d7 at t = 2.350 s)`).
    fn min_separation_text(&self, where_: bool) -> String {
        let (d, a, b, t) = self.min_separation;
        if d.is_finite() {
            if where_ {
                format!("{d:.3} m ({a}–{b} at t = {t:.3} s)")
            } else {
                format!("{d:.3} m")
            }
        } else if self.drones >= 2 {
            format!("≥ {:.3} m", self.limits.safe_distance)
        } else {
            "n/a (fewer than two drones)".to_string()
        }
    }
}

/// A drone's path and lights, cleaned of anything malformed.
struct Prepared {
    path: Vec<Point>,
    lights: Vec<Key>,
}

/// Tolerances, cleaned (non-finite or negative values fall back to the defaults).
#[derive(Copy, Clone)]
struct Tol {
    pos: f64,
    sep: f64,
    speed: f64,
    slack: f64,
    time: f64,
}

impl Tol {
    fn new(o: &VerifyOptions) -> Tol {
        let d = VerifyOptions::default();
        let ok = |v: f32, dflt: f32| {
            if v.is_finite() && v >= 0.0 {
                v as f64
            } else {
                dflt as f64
            }
        };
        Tol {
            pos: ok(o.position_tolerance, d.position_tolerance),
            sep: ok(o.separation_tolerance, d.separation_tolerance),
            speed: ok(o.speed_tolerance, d.speed_tolerance),
            slack: ok(o.speed_slack, d.speed_slack),
            time: if o.time_tolerance.is_finite() && o.time_tolerance >= 0.0 {
                o.time_tolerance
            } else {
                d.time_tolerance
            },
        }
    }
}

fn dvec(p: glam::Vec3) -> DVec3 {
    p.as_dvec3()
}

fn malformed(sink: &mut Sink, message: String) {
    sink.push(Breach::Malformed { message });
}

fn prepare(i: usize, show: &Show, sink: &mut Sink) -> Prepared {
    let d = &show.drones[i];
    let mut path: Vec<Point> = Vec::with_capacity(d.path.waypoints().len());
    for (j, w) in d.path.waypoints().iter().enumerate() {
        if !(w.t.is_finite() && w.position.is_finite()) {
            malformed(sink, format!("d{i} waypoint {j} is not finite"));
        } else if path.last().is_some_and(|p| w.t <= p.0) {
            malformed(
                sink,
                format!("d{i} waypoint {j} at t = {} is out of order", w.t),
            );
        } else {
            path.push((w.t, dvec(w.position)));
        }
    }
    if path.is_empty() {
        malformed(sink, format!("d{i} has no (valid) waypoints"));
    }
    let mut lights: Vec<Key> = Vec::with_capacity(d.lights.len());
    for (j, k) in d.lights.iter().enumerate() {
        if !k.t.is_finite() {
            malformed(sink, format!("d{i} light key {j} is not finite"));
        } else if lights.last().is_some_and(|l| k.t <= l.0) {
            malformed(
                sink,
                format!("d{i} light key {j} at t = {} is out of order", k.t),
            );
        } else {
            lights.push((k.t, k.color));
        }
    }
    Prepared { path, lights }
}

/// Verifies a flown show against its limits, its frames and the tracking specifications in
/// `options`, and reports every breach.
///
/// Complexity: near-linear in drones × windows (one window per tick at most) plus waypoints,
/// light keys and pixels, parallel over windows, frames and drones. Never panics.
///
/// ```
/// use swarmcade::model::{DroneTrack, Show};
/// use swarmcade::motion::Limits;
/// use swarmcade::verify::{VerifyOptions, verify};
/// use glam::Vec3;
///
/// let mut a = DroneTrack::default();
/// a.path.push(0.0, Vec3::new(0.0, 0.0, 10.0)).unwrap();
/// a.path.push(1.0, Vec3::new(4.0, 0.0, 10.0)).unwrap();
/// let mut b = DroneTrack::default();
/// b.path.push(0.0, Vec3::new(4.0, 0.0, 10.0)).unwrap();
/// b.path.push(1.0, Vec3::new(0.0, 0.0, 10.0)).unwrap();
/// let show = Show { step: 0.1, limits: Limits::default(), drones: vec![a, b], frames: vec![] };
/// let report = verify(&show, &VerifyOptions::default());
/// assert!(!report.is_clean());
/// assert!(report.breaches[0].to_string().starts_with("separation: d0 and d1 are 0.000 m apart"));
/// ```
pub fn verify(show: &Show, options: &VerifyOptions) -> Report {
    let tol = Tol::new(options);
    let mut sink = Sink::new(options.max_reported);

    // Inputs.
    let step_ok = show.step.is_finite() && show.step > 0.0;
    if !step_ok {
        malformed(
            &mut sink,
            format!("step {} is not a positive number", show.step),
        );
    }
    let max_speed = show.limits.max_speed as f64;
    let safe = show.limits.safe_distance as f64;
    if !(max_speed.is_finite() && max_speed > 0.0) {
        malformed(
            &mut sink,
            format!("limits.max_speed {max_speed} is not positive"),
        );
    }
    if !(safe.is_finite() && safe >= 0.0) {
        malformed(
            &mut sink,
            format!("limits.safe_distance {safe} is not a distance"),
        );
    }
    let drones: Vec<Prepared> = (0..show.drones.len())
        .map(|i| prepare(i, show, &mut sink))
        .collect();
    // Frames with finite, increasing times: (index into show.frames, t).
    let mut valid_frames: Vec<(usize, f64)> = Vec::with_capacity(show.frames.len());
    for (fi, f) in show.frames.iter().enumerate() {
        if !f.t.is_finite() {
            malformed(&mut sink, format!("frame {fi} has a non-finite time"));
        } else if valid_frames.last().is_some_and(|&(_, t)| f.t <= t) {
            malformed(
                &mut sink,
                format!("frame {fi} at t = {} is out of order", f.t),
            );
        } else {
            valid_frames.push((fi, f.t));
        }
        for (j, p) in f.pixels.iter().enumerate() {
            if !p.position.is_finite() {
                malformed(&mut sink, format!("frame {fi} pixel {j} is not finite"));
            }
        }
    }

    // Speed and ground.
    let (speeds, sinks): (Vec<f64>, Vec<Sink>) = drones
        .par_iter()
        .enumerate()
        .map(|(i, d)| motion_checks(i, d, max_speed, tol, options.max_reported))
        .unzip();
    let top_speed = speeds.into_iter().fold(0.0, f64::max);
    for s in sinks {
        sink.absorb(s);
    }

    // Rendering (Definition 1), stray lights, visibility.
    let cell = (4.0 * tol.pos).max(1.0);
    let indexes: Vec<PointIndex> = valid_frames
        .par_iter()
        .map(|&(fi, _)| {
            let pts = show.frames[fi]
                .pixels
                .iter()
                .map(|p| dvec(p.position))
                .collect();
            PointIndex::new(pts, cell)
        })
        .collect();
    let step = if step_ok { show.step } else { 0.1 };
    // Consecutive frames per task, so that each drone's cursor only steps forward; drones are
    // sampled a block of frames at a time, so that each path is read sequentially.
    let chunk = valid_frames
        .len()
        .div_ceil(rayon::current_num_threads() * 8)
        .max(1);
    let outs: Vec<FrameOut> = valid_frames
        .par_chunks(chunk)
        .zip(indexes.par_chunks(chunk))
        .map(|(frames, indexes)| {
            let mut cursors = Cursors::new(drones.len());
            let mut samples: Vec<Sampled> = (0..SAMPLE_BLOCK).map(|_| Sampled::default()).collect();
            let mut out = Vec::with_capacity(frames.len());
            for (block, block_indexes) in frames
                .chunks(SAMPLE_BLOCK)
                .zip(indexes.chunks(SAMPLE_BLOCK))
            {
                sample(&drones, block, step, tol, &mut cursors, &mut samples);
                for ((&(fi, _), index), sampled) in block.iter().zip(block_indexes).zip(&samples) {
                    out.push(check_frame(
                        show,
                        fi,
                        index,
                        sampled,
                        tol,
                        options.max_reported,
                    ));
                }
            }
            out
        })
        .flatten_iter()
        .collect();
    let mut pixels_checked = 0;
    let (mut rendered, mut visible) = (0usize, 0.0f64);
    let mut drone_at: Vec<Option<Vec<u32>>> = vec![None; show.frames.len()];
    let mut at_pixel: Vec<Vec<u64>> = Vec::with_capacity(valid_frames.len());
    for (out, &(fi, _)) in outs.into_iter().zip(&valid_frames) {
        drone_at[fi] = Some(out.drone_at);
        at_pixel.push(out.at_pixel);
        if fi < options.context_frames {
            continue;
        }
        pixels_checked += out.pixels_checked;
        rendered += out.rendered;
        visible += out.visible;
        sink.absorb(out.sink);
    }
    drop(indexes);

    // The light rule.
    let times: Vec<f64> = valid_frames.iter().map(|&(_, t)| t).collect();
    let rule = LightRule {
        times: &times,
        at_pixel: &at_pixel,
        tol,
    };
    let streaks: Vec<Sink> = drones
        .par_iter()
        .enumerate()
        .map(|(i, d)| {
            let mut s = Sink::new(options.max_reported);
            for (t0, t1) in rule.streaks(i, d) {
                s.push(Breach::LitStreak {
                    drone: DroneId(i as u32),
                    t0,
                    t1,
                });
            }
            s
        })
        .collect();
    for s in streaks {
        sink.absorb(s);
    }

    // Pixel trajectory tracking.
    for spec in &options.tracking {
        if let Some(b) = check_tracking(show, spec, &drone_at, &drones, tol) {
            sink.push(b);
        }
    }

    // Separation.
    let paths: Vec<Vec<Point>> = drones.into_iter().map(|d| d.path).collect();
    let sweep = separation::sweep(
        &paths,
        separation::SweepParams {
            safe,
            threshold: safe - tol.sep,
            max_speed,
            step,
        },
    );
    let mut contacts = sweep.contacts;
    contacts.sort_by(|x, y| x.t.total_cmp(&y.t).then((x.a, x.b).cmp(&(y.a, y.b))));
    for c in contacts {
        sink.push(Breach::Separation {
            a: DroneId(c.a),
            b: DroneId(c.b),
            t: c.t,
            distance: c.distance as f32,
        });
    }
    let min_separation = sweep.closest.map_or(
        (f32::INFINITY, DroneId(0), DroneId(0), 0.0),
        |(d, a, b, t)| (d as f32, DroneId(a), DroneId(b), t),
    );

    let (start_time, end_time) = time_span(show, &paths);
    let mut breaches = sink.breaches;
    sort_by_time(&mut breaches);
    Report {
        breaches,
        counts: sink.counts,
        drones: show.drones.len(),
        frames: show.frames.len().saturating_sub(options.context_frames),
        pixels_checked,
        min_separation,
        max_speed: top_speed as f32,
        mean_visible_fraction: if rendered > 0 {
            visible / rendered as f64
        } else {
            0.0
        },
        start_time,
        end_time,
        limits: show.limits,
    }
}

fn time_span(show: &Show, paths: &[Vec<Point>]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut see = |t: f64| {
        if t.is_finite() {
            lo = lo.min(t);
            hi = hi.max(t);
        }
    };
    for p in paths {
        if let (Some(a), Some(b)) = (p.first(), p.last()) {
            see(a.0);
            see(b.0);
        }
    }
    for d in &show.drones {
        if let (Some(a), Some(b)) = (d.lights.first(), d.lights.last()) {
            see(a.t);
            see(b.t);
        }
    }
    for f in &show.frames {
        see(f.t);
    }
    if lo > hi { (0.0, 0.0) } else { (lo, hi) }
}

/// Speed of every segment and height of every waypoint of one drone; returns its top speed.
fn motion_checks(i: usize, d: &Prepared, max_speed: f64, tol: Tol, max: usize) -> (f64, Sink) {
    let drone = DroneId(i as u32);
    let mut sink = Sink::new(max);
    let mut top = 0.0f64;
    let limit_ok = max_speed.is_finite() && max_speed > 0.0;
    // A too-fast stretch being built: (t0, t1, top speed).
    let mut fast: Option<(f64, f64, f64)> = None;
    for w in d.path.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dt = b.0 - a.0;
        let len = a.1.distance(b.1);
        let speed = len / dt;
        top = top.max(speed);
        let over = limit_ok && len > max_speed * (1.0 + tol.speed) * dt + tol.slack;
        fast = match (fast, over) {
            (Some((t0, t1, v)), true) if t1 >= a.0 => Some((t0, b.0, v.max(speed))),
            (prev, true) => {
                flush_fast(&mut sink, drone, prev);
                Some((a.0, b.0, speed))
            }
            (prev, false) => {
                flush_fast(&mut sink, drone, prev);
                None
            }
        };
    }
    flush_fast(&mut sink, drone, fast);
    // Ground: the deepest waypoint of each run under ground.
    let mut deep: Option<(f64, f64)> = None;
    for &(t, p) in &d.path {
        if p.z < -tol.pos {
            if deep.is_none_or(|(_, z)| p.z < z) {
                deep = Some((t, p.z));
            }
        } else if let Some((t, z)) = deep.take() {
            sink.push(Breach::UnderGround {
                drone,
                t,
                z: z as f32,
            });
        }
    }
    if let Some((t, z)) = deep {
        sink.push(Breach::UnderGround {
            drone,
            t,
            z: z as f32,
        });
    }
    (top, sink)
}

fn flush_fast(sink: &mut Sink, drone: DroneId, fast: Option<(f64, f64, f64)>) {
    if let Some((t0, t1, v)) = fast {
        sink.push(Breach::Speed {
            drone,
            t0,
            t1,
            speed: v as f32,
        });
    }
}

/// What checking one frame found.
struct FrameOut {
    sink: Sink,
    pixels_checked: usize,
    rendered: usize,
    visible: f64,
    /// Pixel → the one drone at it (of its own), or `u32::MAX`.
    drone_at: Vec<u32>,
    /// Bit per drone: within the position tolerance of some pixel.
    at_pixel: Vec<u64>,
}

const NONE: u32 = u32::MAX;

/// Frames sampled at once (see [`sample`]).
const SAMPLE_BLOCK: usize = 8;

/// Every drone at one frame's time.
#[derive(Default)]
struct Sampled {
    /// Position (NaN for a drone without waypoints).
    pos: Vec<DVec3>,
    /// LED colour.
    color: Vec<Rgb>,
    /// Fraction of `[t, t + step)` lit, for drones lit at `t` (0 for the others).
    lit: Vec<f64>,
}

/// Samples every drone at each frame time of `block` into `out[j]`, drone by drone: each
/// drone's path and lights are then read sequentially (cache misses dominated when thousands of
/// paths were read at every frame).
fn sample(
    drones: &[Prepared],
    block: &[(usize, f64)],
    step: f64,
    tol: Tol,
    cursors: &mut Cursors,
    out: &mut [Sampled],
) {
    for s in out.iter_mut() {
        s.pos.clear();
        s.color.clear();
        s.lit.clear();
    }
    for (i, d) in drones.iter().enumerate() {
        for (s, &(_, t)) in out.iter_mut().zip(block) {
            if d.path.is_empty() {
                s.pos.push(DVec3::NAN);
                s.color.push(Rgb::BLACK);
                s.lit.push(0.0);
                continue;
            }
            s.pos.push(cursors.position(i, &d.path, t));
            let color = lights::color_at(&d.lights, t, tol.time);
            s.color.push(color);
            s.lit.push(if color.is_dark() {
                0.0
            } else {
                lights::lit_seconds(&d.lights, t, t + step) / step
            });
        }
    }
}

/// Definition 1 at one frame's time, stray lights, and visibility of the rendered pixels.
fn check_frame(
    show: &Show,
    fi: usize,
    index: &PointIndex,
    sampled: &Sampled,
    tol: Tol,
    max: usize,
) -> FrameOut {
    let frame = &show.frames[fi];
    let (tick, t) = (frame.tick, frame.t);
    let m = frame.pixels.len();
    let mut sink = Sink::new(max);
    let mut count = vec![0u32; m];
    let mut first = vec![NONE; m];
    let mut second = vec![NONE; m];
    let n = sampled.pos.len();
    let mut at_pixel = vec![0u64; n.div_ceil(64)];
    for (i, &q) in sampled.pos.iter().enumerate() {
        let mut at_any = false;
        index.for_each_within(q, tol.pos, |j, _| {
            let j = j as usize;
            at_any = true;
            count[j] += 1;
            if first[j] == NONE {
                first[j] = i as u32;
            } else if second[j] == NONE {
                second[j] = i as u32;
            }
        });
        if at_any {
            at_pixel[i / 64] |= 1 << (i % 64);
        } else {
            let color = sampled.color[i];
            if !color.is_dark() {
                sink.push(Breach::StrayLight {
                    frame_index: fi,
                    tick,
                    t,
                    drone: DroneId(i as u32),
                    position: q.as_vec3(),
                    color,
                });
            }
        }
    }
    let mut used = vec![false; n];
    let mut drone_at = vec![NONE; m];
    let (mut checked, mut rendered, mut visible) = (0, 0, 0.0);
    for (j, p) in frame.pixels.iter().enumerate() {
        if !p.position.is_finite() {
            continue;
        }
        checked += 1;
        let (position, color) = (p.position, p.color);
        let missing = Breach::MissingPixel {
            frame_index: fi,
            tick,
            t,
            pixel: j,
            position,
            color,
        };
        match count[j] {
            0 => sink.push(missing),
            1 if used[first[j] as usize] => sink.push(missing),
            1 => {
                let d = first[j] as usize;
                used[d] = true;
                drone_at[j] = d as u32;
                let shown: Rgb = sampled.color[d];
                if shown != color {
                    sink.push(Breach::WrongColor {
                        frame_index: fi,
                        tick,
                        t,
                        pixel: j,
                        position,
                        color,
                        drone: DroneId(d as u32),
                        shown,
                    });
                } else {
                    rendered += 1;
                    visible += sampled.lit[d];
                }
            }
            _ => sink.push(Breach::CrowdedPixel {
                frame_index: fi,
                tick,
                t,
                pixel: j,
                position,
                a: DroneId(first[j]),
                b: DroneId(second[j]),
            }),
        }
    }
    FrameOut {
        sink,
        pixels_checked: checked,
        rendered,
        visible,
        drone_at,
        at_pixel,
    }
}

/// The light rule over the frames' times.
struct LightRule<'a> {
    /// Times of the valid frames, increasing.
    times: &'a [f64],
    /// Per valid frame, a bit per drone: at some pixel of the frame.
    at_pixel: &'a [Vec<u64>],
    tol: Tol,
}

impl LightRule<'_> {
    /// The stretches `(t0, t1)` in which a drone moves while lit without carrying a tracked
    /// pixel, merged where they touch.
    fn streaks(&self, i: usize, d: &Prepared) -> Vec<(f64, f64)> {
        let eps = self.tol.time;
        let ft = self.times;
        let mut out: Vec<(f64, f64)> = Vec::new();
        let mut pending: Option<(usize, f64, f64)> = None;
        let flush = |p: Option<(usize, f64, f64)>, out: &mut Vec<(f64, f64)>| {
            if let Some((k, a, b)) = p
                && !self.carries(i, d, k)
            {
                out.push((a, b));
            }
        };
        for w in d.path.windows(2) {
            if w[0].1.distance(w[1].1) <= self.tol.pos {
                continue;
            }
            for (l0, l1) in lights::lit_pieces(&d.lights, w[0].0, w[1].0, eps) {
                let (Some(&first), Some(&last)) = (ft.first(), ft.last()) else {
                    out.push((l0, l1));
                    continue;
                };
                if l1.min(first) - l0 > eps {
                    out.push((l0, l1.min(first)));
                }
                if l1 - l0.max(last) > eps {
                    out.push((l0.max(last), l1));
                }
                let (c0, c1) = (l0.max(first), l1.min(last));
                if c1 - c0 <= eps {
                    continue;
                }
                let mut k = ft.partition_point(|&t| t <= c0).saturating_sub(1);
                while k + 1 < ft.len() && ft[k] < c1 {
                    let (o0, o1) = (c0.max(ft[k]), c1.min(ft[k + 1]));
                    if o1 - o0 > eps {
                        pending = match pending {
                            Some((pk, a, b)) if pk == k => Some((k, a.min(o0), b.max(o1))),
                            prev => {
                                flush(prev, &mut out);
                                Some((k, o0, o1))
                            }
                        };
                    }
                    k += 1;
                }
            }
        }
        flush(pending, &mut out);
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f64, f64)> = Vec::with_capacity(out.len());
        for (a, b) in out {
            match merged.last_mut() {
                Some(last) if a <= last.1 + eps => last.1 = last.1.max(b),
                _ => merged.push((a, b)),
            }
        }
        merged
    }

    /// Whether the drone carries a pixel of frame `k` to a pixel of frame `k + 1`: at a pixel
    /// and lit at both times, in a straight line at constant velocity in between.
    fn carries(&self, i: usize, d: &Prepared, k: usize) -> bool {
        let (ta, tb) = (self.times[k], self.times[k + 1]);
        let (pa, pb) = (position_at(&d.path, ta), position_at(&d.path, tb));
        let lit = |t| !lights::color_at(&d.lights, t, self.tol.time).is_dark();
        let at = |k: usize| self.at_pixel[k][i / 64] & (1 << (i % 64)) != 0;
        if !(lit(ta) && lit(tb) && at(k) && at(k + 1)) {
            return false;
        }
        let i0 = d.path.partition_point(|w| w.0 <= ta);
        d.path[i0..]
            .iter()
            .take_while(|w| w.0 < tb)
            .all(|&(t, p)| between((ta, pa), (tb, pb), t).distance(p) <= self.tol.pos)
    }
}

/// Checks one tracking specification; `None` when it was followed.
fn check_tracking(
    show: &Show,
    spec: &TrackingSpec,
    drone_at: &[Option<Vec<u32>>],
    drones: &[Prepared],
    tol: Tol,
) -> Option<Breach> {
    let fi = spec.from_tick_index;
    let breach = |t: f64, drone: Option<DroneId>, fault| {
        let (tick, ft) = show.frames.get(fi).map_or((0, t), |f| (f.tick, f.t));
        Some(Breach::TrackingLeft {
            frame_index: fi,
            tick,
            t: if t.is_finite() { t } else { ft },
            start_pixel: spec.start_pixel,
            end_pixel: spec.end_pixel,
            drone,
            fault,
        })
    };
    let (Some(fa), Some(fb)) = (show.frames.get(fi), show.frames.get(fi.wrapping_add(1))) else {
        return breach(f64::NAN, None, TrackingFault::NoSuchPixel);
    };
    let (Some(ps), Some(pe), Some(Some(owners)), Some(Some(_))) = (
        fa.pixels.get(spec.start_pixel as usize),
        fb.pixels.get(spec.end_pixel as usize),
        drone_at.get(fi),
        drone_at.get(fi + 1),
    ) else {
        return breach(fa.t, None, TrackingFault::NoSuchPixel);
    };
    let d = owners
        .get(spec.start_pixel as usize)
        .copied()
        .unwrap_or(NONE);
    if d == NONE {
        return breach(fa.t, None, TrackingFault::NoDrone);
    }
    let drone = Some(DroneId(d));
    let track = &drones[d as usize];
    let (ta, tb) = (fa.t, fb.t);
    let (ps, pe) = (dvec(ps.position), dvec(pe.position));
    // The earliest fault.
    let mut fault: Option<(f64, TrackingFault)> = None;
    let mut note = |t: f64, f: TrackingFault| {
        if fault.is_none_or(|(ft, _)| t < ft) {
            fault = Some((t, f));
        }
    };
    let i0 = track.path.partition_point(|w| w.0 <= ta);
    for &(t, p) in track.path[i0..].iter().take_while(|w| w.0 < tb) {
        let off = between((ta, ps), (tb, pe), t).distance(p);
        if off > tol.pos {
            note(
                t,
                TrackingFault::OffLine {
                    distance: off as f32,
                },
            );
            break;
        }
    }
    if let Some(t) = lights::first_dark(&track.lights, ta, tb, tol.time) {
        note(t, TrackingFault::Dark);
    }
    let end = position_at(&track.path, tb).distance(pe);
    if end > tol.pos {
        note(
            tb,
            TrackingFault::NotAtEnd {
                distance: end as f32,
            },
        );
    }
    let (t, f) = fault?;
    breach(t, drone, f)
}

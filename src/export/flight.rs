//! Take-off and landing: extends a flown [`Show`] into a complete flight that starts and ends on
//! a ground grid, on the clock an exported file uses.
//!
//! # The scheme
//!
//! Take-off runs four synchronised phases; every drone moves on a straight line at constant
//! speed within a phase, all drones start and end each phase together, and each phase lasts as
//! long as its slowest drone needs. Landing is the same plan, computed for the last formation,
//! flown backwards in time. `d` is the show's safe distance, `q = (x, y)` a target's ground
//! projection.
//!
//! 1. **Climb** from the ground spot straight up to the drone's *transfer layer* altitude `A`.
//! 2. **Slide in x** at altitude `A` to the target's `x`.
//! 3. **Slide in y** at altitude `A` to the target's `y`.
//! 4. **Settle** vertically from `A` to the target altitude.
//!
//! Layers and ground spots are assigned so that each phase is safe for every pair:
//!
//! * *Layers* (greedy in order of target altitude): a drone's layer is one above the highest
//!   layer of any lower drone whose `q` is closer than `d`. So within a layer all targets are at
//!   least `d` apart horizontally, and drones whose targets stack in a column keep their vertical
//!   order. Layers are `layer_spacing ≥ d` apart in altitude.
//! * *Ground rows* (per layer, greedy in order of target `y`): a drone's row is one past the
//!   highest row of any earlier drone of its layer whose target `x` is closer than `d`. Each
//!   layer owns a block of grid rows; within a row, grid columns increase with target `x`.
//!
//! Safety of each phase (for two drones `i`, `j`):
//! 1. Climb: ground spots are `ground_spacing ≥ d` apart and the motion is vertical.
//! 2. Slide in x: different layers are `≥ d` apart in altitude; different rows are
//!    `ground_spacing` apart in `y`; in one row the order in `x` is kept and both the start gap
//!    (`≥ ground_spacing`) and the end gap (`≥ d`, since targets in a row are not x-close) are
//!    `≥ d`, so every gap in between is too.
//! 3. Slide in y: pairs `≥ d` apart in `x` are safe; x-close pairs of one layer are in
//!    different rows, ordered like their target `y`, so the `y` gap keeps its sign and never
//!    drops below the smaller of the start gap (`≥ d`) and the end gap, at which point the
//!    targets' horizontal distance (`≥ d` within a layer) bounds the distance.
//! 4. Settle: pairs `≥ d` apart horizontally are safe; closer pairs are in different layers,
//!    ordered like their target altitudes, so the altitude gap keeps its sign and never drops
//!    below the smaller of the layer gap and the targets' own gap.
//!
//! "Closer than `d`" means closer than `d − 0.1 mm`, so that float noise in a lattice exactly `d`
//! apart does not chain a display's columns together; the phases then keep every pair at least
//! `d − 0.1 mm` apart, and `d` apart wherever the formation itself is.
//!
//! Cost: sorting plus neighbour queries on a uniform grid, O(n log n + n·k) for `k` neighbours
//! within `d` of a drone's ground projection (its column in the display).

use super::ExportError;
use crate::model::{DroneTrack, LightKey, Rgb, Show, ShownFrame};
use crate::motion::{SpatialHash, Trajectory};
use glam::{Vec2, Vec3};
use rustc_hash::FxHashMap;

/// Skybrush's default vertical speed limit, m/s: take-off and landing climb and descend at it.
pub const SKYBRUSH_VERTICAL_SPEED: f32 = 2.0;

/// How take-off and landing are flown.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightOptions {
    /// Distance between neighbouring ground spots, metres; `None` picks
    /// `max(1.25 · safe distance, 2 m)`. Must be at least the safe distance.
    pub ground_spacing: Option<f32>,
    /// Altitude between transfer layers, metres; `None` picks `1.1 · safe distance`. Must be at
    /// least the safe distance.
    pub layer_spacing: Option<f32>,
    /// Speed of the climb and the settle, m/s (capped at the show's speed limit).
    pub vertical_speed: f32,
    /// Speed of the horizontal slides, m/s; `None` uses the show's speed limit (and never more).
    pub horizontal_speed: Option<f32>,
    /// Lowest transfer layer, metres above the ground.
    pub min_transfer_altitude: f32,
    /// LED colour during take-off and landing (black: dark).
    pub transit_color: Rgb,
    /// Seconds the last formation is held before landing starts; `None` holds one tick, so the
    /// last frame is shown for as long as every other.
    pub last_frame_hold: Option<f64>,
}

impl Default for FlightOptions {
    fn default() -> FlightOptions {
        FlightOptions {
            ground_spacing: None,
            layer_spacing: None,
            vertical_speed: SKYBRUSH_VERTICAL_SPEED,
            horizontal_speed: None,
            min_transfer_altitude: 2.0,
            transit_color: Rgb::BLACK,
            last_frame_hold: None,
        }
    }
}

/// Where the parts of a complete flight lie on the exported clock (seconds; the exported clock
/// starts at 0 when the take-off starts). Each is `[start, end]`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Segments {
    /// Take-off: from the ground to the first formation.
    pub takeoff: [f64; 2],
    /// The show itself, including the hold of the last formation.
    pub show: [f64; 2],
    /// Landing: from the last formation to the ground.
    pub landing: [f64; 2],
    /// Exported time minus show time: show time `t` is exported time `t + clock_offset`. For a
    /// show that starts at `t = 0` this is `show[0]`.
    pub clock_offset: f64,
}

impl Segments {
    /// End of the whole flight.
    pub fn end(&self) -> f64 {
        self.landing[1]
    }
}

/// Horizontal distances within this of the safe distance count as the safe distance (float
/// noise): 0.1 mm.
const CLOSE_TOLERANCE: f32 = 1e-4;

/// The ground plan of one transfer between the ground and a formation.
struct Transfer {
    /// Per drone: ground spot, top of the climb, after the x slide, after the y slide, target.
    points: Vec<[Vec3; 5]>,
    /// Durations of the climb, x slide, y slide and settle.
    durations: [f64; 4],
}

struct Resolved {
    ground: f32,
    layer: f32,
    vertical: f32,
    horizontal: f32,
    hold: f64,
}

fn resolve(show: &Show, o: &FlightOptions) -> Result<Resolved, ExportError> {
    let d = show.limits.safe_distance;
    let max_speed = show.limits.max_speed;
    let ground = o.ground_spacing.unwrap_or((1.25 * d).max(2.0));
    let layer = o.layer_spacing.unwrap_or(1.1 * d);
    let check = |name, v: f64, ok: bool, message| {
        if ok && v.is_finite() {
            Ok(())
        } else {
            Err(ExportError::BadOption {
                name,
                value: v,
                message,
            })
        }
    };
    check(
        "ground spacing",
        ground as f64,
        ground >= d,
        "must be at least the safe distance",
    )?;
    check(
        "layer spacing",
        layer as f64,
        layer >= d,
        "must be at least the safe distance",
    )?;
    check(
        "vertical speed",
        o.vertical_speed as f64,
        o.vertical_speed > 0.0,
        "must be positive",
    )?;
    let horizontal = o.horizontal_speed.unwrap_or(max_speed);
    check(
        "horizontal speed",
        horizontal as f64,
        horizontal > 0.0,
        "must be positive",
    )?;
    check(
        "minimum transfer altitude",
        o.min_transfer_altitude as f64,
        o.min_transfer_altitude >= 0.0,
        "must not be negative",
    )?;
    let hold = o.last_frame_hold.unwrap_or(show.step);
    check("last frame hold", hold, hold >= 0.0, "must not be negative")?;
    check(
        "limits.max_speed",
        max_speed as f64,
        max_speed > 0.0,
        "must be positive",
    )?;
    Ok(Resolved {
        ground,
        layer,
        vertical: o.vertical_speed.min(max_speed),
        horizontal: horizontal.min(max_speed),
        hold,
    })
}

/// Plans the transfer from the ground grid to `formation` (see the module docs).
fn plan_transfer(
    formation: &[Vec3],
    safe_distance: f32,
    r: &Resolved,
    min_altitude: f32,
) -> Transfer {
    let n = formation.len();
    let d = safe_distance;
    // Pairs count as close only if clearly closer than `d`, so that rounding noise in a lattice
    // exactly `d` apart does not chain whole rows of a display into separate layers.
    let close = d - CLOSE_TOLERANCE;
    let q = |i: usize| Vec2::new(formation[i].x, formation[i].y);

    // Layers, greedy in order of target altitude.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let (pa, pb) = (formation[a], formation[b]);
        pa.z.total_cmp(&pb.z)
            .then(pa.x.total_cmp(&pb.x))
            .then(pa.y.total_cmp(&pb.y))
            .then(a.cmp(&b))
    });
    let mut layer = vec![0u32; n];
    let mut hash = SpatialHash::new(d.max(1e-3));
    for &i in &order {
        let qi = q(i);
        let mut above: Option<u32> = None;
        hash.for_each_near(qi.extend(0.0), d, |j| {
            let j = j as usize;
            if q(j).distance_squared(qi) < close * close {
                above = Some(above.map_or(layer[j], |m| m.max(layer[j])));
            }
        });
        layer[i] = above.map_or(0, |m| m + 1);
        hash.insert(qi.extend(0.0), i as u32);
    }
    let layers = layer.iter().max().map_or(0, |&m| m as usize + 1);

    // Rows within each layer, greedy in order of target y; x-close drones get different rows.
    let mut by_layer: Vec<Vec<usize>> = vec![Vec::new(); layers];
    for i in 0..n {
        by_layer[layer[i] as usize].push(i);
    }
    let mut row = vec![0u32; n];
    let mut block_start = vec![0u32; layers];
    let mut rows_total = 0u32;
    let bin = |x: f32| (x / d.max(1e-3)).floor() as i64;
    for (l, members) in by_layer.iter_mut().enumerate() {
        members.sort_by(|&a, &b| {
            let (pa, pb) = (formation[a], formation[b]);
            pa.y.total_cmp(&pb.y)
                .then(pa.x.total_cmp(&pb.x))
                .then(a.cmp(&b))
        });
        let mut bins: FxHashMap<i64, Vec<usize>> = FxHashMap::default();
        let mut rows = 0u32;
        for &i in members.iter() {
            let x = formation[i].x;
            let k = bin(x);
            let mut above: Option<u32> = None;
            for b in k - 1..=k + 1 {
                for &j in bins.get(&b).map_or(&[][..], Vec::as_slice) {
                    if (formation[j].x - x).abs() < close {
                        above = Some(above.map_or(row[j], |m| m.max(row[j])));
                    }
                }
            }
            row[i] = above.map_or(0, |m| m + 1);
            rows = rows.max(row[i] + 1);
            bins.entry(k).or_default().push(i);
        }
        block_start[l] = rows_total;
        rows_total += rows;
    }

    // Grid rows and columns: rows centred on the formation's mean y, columns near target x.
    let s = r.ground;
    let mean_y = formation.iter().map(|p| p.y as f64).sum::<f64>() / n.max(1) as f64;
    let r0 = (mean_y / s as f64 - (rows_total.max(1) - 1) as f64 / 2.0).round() as i64;
    let mut by_row: Vec<Vec<usize>> = vec![Vec::new(); rows_total as usize];
    for i in 0..n {
        by_row[(block_start[layer[i] as usize] + row[i]) as usize].push(i);
    }
    let mut ground = vec![Vec3::ZERO; n];
    for (g, members) in by_row.iter_mut().enumerate() {
        members.sort_by(|&a, &b| formation[a].x.total_cmp(&formation[b].x).then(a.cmp(&b)));
        let y = (r0 + g as i64) as f32 * s;
        let mut previous: Option<i64> = None;
        for &i in members.iter() {
            let want = (formation[i].x / s).round() as i64;
            let c = previous.map_or(want, |p| want.max(p + 1));
            previous = Some(c);
            ground[i] = Vec3::new(c as f32 * s, y, 0.0);
        }
    }

    let base = formation
        .iter()
        .map(|p| p.z)
        .fold(f32::INFINITY, f32::min)
        .max(min_altitude);
    let mut points = Vec::with_capacity(n);
    let mut longest = [0f32; 4];
    for i in 0..n {
        let p = formation[i];
        let g = ground[i];
        let a = base + layer[i] as f32 * r.layer;
        let top = Vec3::new(g.x, g.y, a);
        let slid_x = Vec3::new(p.x, g.y, a);
        let slid_y = Vec3::new(p.x, p.y, a);
        longest[0] = longest[0].max(a);
        longest[1] = longest[1].max((p.x - g.x).abs());
        longest[2] = longest[2].max((p.y - g.y).abs());
        longest[3] = longest[3].max((a - p.z).abs());
        points.push([g, top, slid_x, slid_y, p]);
    }
    let speeds = [r.vertical, r.horizontal, r.horizontal, r.vertical];
    // A hair over the exact time so rounding never pushes a drone above its speed.
    let durations = std::array::from_fn(|k| longest[k] as f64 / speeds[k] as f64 * (1.0 + 1e-6));
    Transfer { points, durations }
}

/// Smallest multiple of the show step that is also a whole number of 20 ms light frames (so
/// shifted ticks stay on the light grid); the step itself if none is near.
fn clock_quantum(step: f64) -> f64 {
    if !(step.is_finite() && step > 0.0) {
        return 0.02;
    }
    for k in 1..=50 {
        let frames = step * k as f64 * 50.0;
        if (frames - frames.round()).abs() < 1e-6 && frames.round() >= 1.0 {
            return step * k as f64;
        }
    }
    step
}

fn round_up_to(x: f64, q: f64) -> f64 {
    ((x / q) - 1e-9).ceil().max(0.0) * q
}

/// Earliest and latest event of a show: waypoints, light keys and frames, with the start never
/// after 0.
fn show_span(show: &Show) -> (f64, f64) {
    let mut begin = 0.0f64;
    for d in &show.drones {
        if let Some(w) = d.path.waypoints().first() {
            begin = begin.min(w.t);
        }
        if let Some(k) = d.lights.first() {
            begin = begin.min(k.t);
        }
    }
    if let Some(f) = show.frames.first() {
        begin = begin.min(f.t);
    }
    (begin, show.end_time().max(begin))
}

fn shifted_frames(show: &Show, offset: f64) -> Vec<ShownFrame> {
    let ticks = if show.step > 0.0 {
        (offset / show.step).round() as i64
    } else {
        0
    };
    show.frames
        .iter()
        .map(|f| ShownFrame {
            tick: (f.tick as i64 + ticks).max(0) as u64,
            t: f.t + offset,
            pixels: f.pixels.clone(),
        })
        .collect()
}

fn check_above_ground(formation: &[Vec3], t: f64) -> Result<(), ExportError> {
    match formation.iter().position(|p| p.z < 0.0) {
        Some(drone) => Err(ExportError::BelowGround {
            drone,
            z: formation[drone].z,
            t,
        }),
        None => Ok(()),
    }
}

/// Extends `show` into a complete flight: a take-off from a ground grid to the first formation,
/// the show, a hold of the last formation and a landing on the ground grid, all within the
/// show's limits and never closer than its safe distance (the module docs give the scheme and
/// its proof). The result is on the exported clock: take-off starts at 0 and show time `t` is
/// `t + segments.clock_offset`, a whole number of ticks and of 20 ms light frames. Drones show
/// `options.transit_color` during take-off and landing and are dark after landing.
///
/// Errors: no drones, a drone below the ground in the first or last formation, or an option out
/// of range. Cost: O(n log n) plus copying the show.
pub fn with_takeoff_and_landing(
    show: &Show,
    options: &FlightOptions,
) -> Result<(Show, Segments), ExportError> {
    if show.drones.is_empty() {
        return Err(ExportError::NoDrones);
    }
    let r = resolve(show, options)?;
    let d = show.limits.safe_distance;
    let (begin, end) = show_span(show);
    let first: Vec<Vec3> = show
        .drones
        .iter()
        .map(|t| t.path.position_at(begin))
        .collect();
    let last: Vec<Vec3> = show
        .drones
        .iter()
        .map(|t| t.path.position_at(end))
        .collect();
    check_above_ground(&first, begin)?;
    check_above_ground(&last, end)?;
    let (up, down) = rayon::join(
        || plan_transfer(&first, d, &r, options.min_transfer_altitude),
        || plan_transfer(&last, d, &r, options.min_transfer_altitude),
    );
    let takeoff_time: f64 = up.durations.iter().sum();
    let landing_time: f64 = down.durations.iter().sum();
    let quantum = clock_quantum(show.step);
    let offset = round_up_to(takeoff_time - begin, quantum);
    let show_start = offset + begin;
    let pad = show_start - takeoff_time;
    let landing_start = offset + end + r.hold;
    let landing_end = landing_start + landing_time;
    let transit = options.transit_color;

    let drones = show
        .drones
        .iter()
        .enumerate()
        .map(|(i, track)| {
            let mut path = Trajectory::default();
            let push = |path: &mut Trajectory, t: f64, p: Vec3| {
                path.push_compact(t, p).expect("flight times increase");
            };
            // Take-off.
            let [g, top, sx, sy, target] = up.points[i];
            push(&mut path, 0.0, g);
            let mut t = pad;
            push(&mut path, t, g);
            for (k, p) in [top, sx, sy, target].into_iter().enumerate() {
                if up.durations[k] > 0.0 {
                    t += up.durations[k];
                    push(&mut path, t, p);
                }
            }
            push(&mut path, show_start, target);
            // The show.
            for w in track.path.waypoints() {
                if w.t > begin && w.t <= end {
                    push(&mut path, w.t + offset, w.position);
                }
            }
            push(&mut path, offset + end, last[i]);
            push(&mut path, landing_start, last[i]);
            // Landing: the landing transfer backwards.
            let [g, top, sx, sy, _] = down.points[i];
            let mut t = landing_start;
            for (k, p) in [(3, sy), (2, sx), (1, top), (0, g)] {
                if down.durations[k] > 0.0 {
                    t += down.durations[k];
                    push(&mut path, t, p);
                }
            }
            push(&mut path, landing_end, g);

            let mut lit = DroneTrack {
                path,
                lights: Vec::with_capacity(track.lights.len() + 4),
            };
            lit.set_light(0.0, transit);
            lit.set_light(show_start, track.color_at(begin));
            for k in &track.lights {
                if k.t > begin {
                    lit.set_light(k.t + offset, k.color);
                }
            }
            lit.set_light(landing_start, transit);
            lit.set_light(landing_end, Rgb::BLACK);
            lit
        })
        .collect();
    let flight = Show {
        step: show.step,
        limits: show.limits,
        drones,
        frames: shifted_frames(show, offset),
    };
    Ok((
        flight,
        Segments {
            takeoff: [0.0, show_start],
            show: [show_start, landing_start],
            landing: [landing_start, landing_end],
            clock_offset: offset,
        },
    ))
}

/// The show alone on the exported clock, without take-off or landing: shifted (by whole ticks)
/// so that its earliest event is at or just after 0. The file then starts and ends in the air.
pub fn without_takeoff_and_landing(show: &Show) -> Result<(Show, Segments), ExportError> {
    if show.drones.is_empty() {
        return Err(ExportError::NoDrones);
    }
    let (begin, end) = show_span(show);
    let offset = round_up_to(-begin, clock_quantum(show.step));
    let drones = show
        .drones
        .iter()
        .map(|track| {
            let mut path = Trajectory::default();
            for w in track.path.waypoints() {
                path.push(w.t + offset, w.position)
                    .expect("show times increase");
            }
            DroneTrack {
                path,
                lights: track
                    .lights
                    .iter()
                    .map(|k| LightKey {
                        t: k.t + offset,
                        color: k.color,
                    })
                    .collect(),
            }
        })
        .collect();
    let flight = Show {
        step: show.step,
        limits: show.limits,
        drones,
        frames: shifted_frames(show, offset),
    };
    let (start, stop) = (offset + begin, offset + end);
    Ok((
        flight,
        Segments {
            takeoff: [start, start],
            show: [start, stop],
            landing: [stop, stop],
            clock_offset: offset,
        },
    ))
}

/// The flight an exporter writes: with take-off and landing when `options` is given, else the
/// show alone.
pub fn complete_flight(
    show: &Show,
    options: Option<&FlightOptions>,
) -> Result<(Show, Segments), ExportError> {
    match options {
        Some(o) => with_takeoff_and_landing(show, o),
        None => without_takeoff_and_landing(show),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Limits, min_distance_paths};

    /// A vertical-plane display `w × h` at pitch `pitch` (y = 0) and a parking layer of `parked`
    /// drones a safe distance behind it.
    fn wall(w: usize, h: usize, pitch: f32, parked: usize) -> Vec<Vec3> {
        let mut v = Vec::new();
        for i in 0..w {
            for k in 0..h {
                v.push(Vec3::new(i as f32 * pitch, 0.0, 10.0 + k as f32 * pitch));
            }
        }
        for j in 0..parked {
            let (i, k) = (j % w, j / w);
            v.push(Vec3::new(i as f32 * pitch, 1.5, 10.0 + k as f32 * pitch));
        }
        v
    }

    fn show_at(formation: &[Vec3]) -> Show {
        let drones = formation
            .iter()
            .map(|&p| {
                let mut t = DroneTrack::default();
                t.path.push(0.0, p).unwrap();
                t.path.push(1.0, p + Vec3::new(0.4, 0.0, 0.0)).unwrap();
                t.set_light(0.0, Rgb::WHITE);
                t
            })
            .collect();
        Show {
            step: 0.1,
            limits: Limits::default(),
            drones,
            frames: Vec::new(),
        }
    }

    #[test]
    fn takeoff_and_landing_are_separated_and_within_limits() {
        let show = show_at(&wall(12, 8, 1.5, 40));
        let (flight, seg) = with_takeoff_and_landing(&show, &FlightOptions::default()).unwrap();
        assert!(seg.takeoff[1] > 0.0 && (seg.clock_offset / 0.1).fract().abs() < 1e-9);
        let n = flight.drones.len();
        for i in 0..n {
            let p = &flight.drones[i].path;
            assert_eq!(p.position_at(0.0).z, 0.0);
            assert_eq!(p.position_at(seg.end()).z, 0.0);
            for w in p.waypoints().windows(2) {
                let v = (w[1].position - w[0].position) / (w[1].t - w[0].t) as f32;
                assert!(v.length() <= 8.0 + 1e-3, "drone {i} at {}: {v}", w[0].t);
                let outside_show = w[1].t <= seg.show[0] + 1e-9 || w[0].t >= seg.show[1] - 1e-9;
                if outside_show {
                    assert!(v.z.abs() <= 2.0 + 1e-3, "drone {i} climbs at {}", v.z);
                }
            }
            for j in i + 1..n {
                let q = &flight.drones[j].path;
                for (t0, t1) in [
                    (seg.takeoff[0], seg.takeoff[1]),
                    (seg.landing[0], seg.landing[1]),
                ] {
                    let (t, dist) = min_distance_paths(p, q, t0, t1);
                    assert!(dist >= 1.5 - 1e-4, "d{i} and d{j}: {dist} m at {t}");
                }
            }
        }
        // The show is unchanged on its shifted clock.
        for (a, b) in show.drones.iter().zip(&flight.drones) {
            for k in 0..=10 {
                let t = k as f64 * 0.1;
                assert!(
                    a.path
                        .position_at(t)
                        .distance(b.path.position_at(t + seg.clock_offset))
                        < 1e-4
                );
                assert_eq!(
                    a.color_at(t + 0.001),
                    b.color_at(t + 0.001 + seg.clock_offset)
                );
            }
            assert_eq!(b.color_at(seg.takeoff[1] - 0.01), Rgb::BLACK);
            assert_eq!(b.color_at(seg.landing[0] + 0.01), Rgb::BLACK);
        }
    }

    #[test]
    fn without_takeoff_the_show_is_only_shifted() {
        let show = show_at(&wall(3, 2, 2.0, 0));
        let (flight, seg) = without_takeoff_and_landing(&show).unwrap();
        assert_eq!(seg.clock_offset, 0.0);
        assert_eq!(flight.drones, show.drones);
    }

    #[test]
    fn refuses_drones_below_ground_and_bad_options() {
        let show = show_at(&[Vec3::new(0.0, 0.0, -1.0)]);
        let err = with_takeoff_and_landing(&show, &FlightOptions::default()).unwrap_err();
        assert!(err.to_string().contains("d0"), "{err}");
        let show = show_at(&[Vec3::new(0.0, 0.0, 5.0)]);
        let o = FlightOptions {
            ground_spacing: Some(1.0),
            ..FlightOptions::default()
        };
        let err = with_takeoff_and_landing(&show, &o).unwrap_err().to_string();
        assert!(err.contains("ground spacing"), "{err}");
    }

    #[test]
    fn five_thousand_drones_plan() {
        // How fast is asserted by `benches/export.rs`, not here: a test's verdict must not
        // depend on how busy the machine is.
        let show = show_at(&wall(100, 30, 1.5, 2000));
        let (flight, seg) = with_takeoff_and_landing(&show, &FlightOptions::default()).unwrap();
        assert_eq!(flight.drones.len(), 5000);
        assert!(seg.takeoff[1] < 120.0, "{seg:?}");
    }
}

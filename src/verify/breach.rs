//! What the verifier reports: [`Breach`] (one line each when displayed), its [`BreachKind`] and
//! per-kind [`BreachCounts`].

use crate::model::{DroneId, Rgb};
use glam::Vec3;
use std::fmt;

/// One way a flown show breaks the rules. Its `Display` is one line naming the drones, the time
/// and the distance, speed or pixel.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Breach {
    /// Two drones came closer than the safe distance (one breach per continuous contact, with
    /// the least distance and its time).
    Separation {
        /// The lower-numbered drone.
        a: DroneId,
        /// The other drone.
        b: DroneId,
        /// When they were closest, seconds.
        t: f64,
        /// Their least distance, metres.
        distance: f32,
    },
    /// A drone flew faster than the speed limit (consecutive too-fast segments are merged).
    Speed {
        /// The drone.
        drone: DroneId,
        /// Start of the too-fast stretch.
        t0: f64,
        /// End of the too-fast stretch.
        t1: f64,
        /// The highest speed in it, m/s.
        speed: f32,
    },
    /// A waypoint lies under the ground `z = 0` (the deepest of each run of such waypoints).
    UnderGround {
        /// The drone.
        drone: DroneId,
        /// Time of the waypoint.
        t: f64,
        /// Its height, metres (negative).
        z: f32,
    },
    /// No drone of its own is at a frame pixel at the frame's time.
    MissingPixel {
        /// Index into `show.frames`.
        frame_index: usize,
        /// The frame's tick.
        tick: u64,
        /// The frame's time.
        t: f64,
        /// Index of the pixel in the frame.
        pixel: usize,
        /// Where the pixel is.
        position: Vec3,
        /// Its colour.
        color: Rgb,
    },
    /// The drone at a frame pixel shows another colour (or is dark) at the frame's time.
    WrongColor {
        /// Index into `show.frames`.
        frame_index: usize,
        /// The frame's tick.
        tick: u64,
        /// The frame's time.
        t: f64,
        /// Index of the pixel in the frame.
        pixel: usize,
        /// Where the pixel is.
        position: Vec3,
        /// The pixel's colour.
        color: Rgb,
        /// The drone at the pixel.
        drone: DroneId,
        /// What it shows (black: dark).
        shown: Rgb,
    },
    /// More than one drone is at a frame pixel at the frame's time.
    CrowdedPixel {
        /// Index into `show.frames`.
        frame_index: usize,
        /// The frame's tick.
        tick: u64,
        /// The frame's time.
        t: f64,
        /// Index of the pixel in the frame.
        pixel: usize,
        /// Where the pixel is.
        position: Vec3,
        /// The first drone there.
        a: DroneId,
        /// The second drone there.
        b: DroneId,
    },
    /// A drone is lit at a frame's time but at none of the frame's pixels.
    StrayLight {
        /// Index into `show.frames`.
        frame_index: usize,
        /// The frame's tick.
        tick: u64,
        /// The frame's time.
        t: f64,
        /// The drone.
        drone: DroneId,
        /// Where it is.
        position: Vec3,
        /// The colour it shows.
        color: Rgb,
    },
    /// A drone moved while lit other than by carrying a pixel of frame `k` to a pixel of frame
    /// `k + 1` in a straight line at constant velocity (a visible streak).
    LitStreak {
        /// The drone.
        drone: DroneId,
        /// First moment it moved while lit.
        t0: f64,
        /// Last moment it moved while lit.
        t1: f64,
    },
    /// A pixel trajectory tracking specification was not followed.
    TrackingLeft {
        /// Index into `show.frames` of the specification's start frame.
        frame_index: usize,
        /// Tick of that frame.
        tick: u64,
        /// The time of the fault.
        t: f64,
        /// Start pixel (in `frames[frame_index]`).
        start_pixel: u32,
        /// End pixel (in `frames[frame_index + 1]`).
        end_pixel: u32,
        /// The drone carrying the pixel, when there is one.
        drone: Option<DroneId>,
        /// What went wrong.
        fault: TrackingFault,
    },
    /// The show itself is not well formed (non-finite numbers, times out of order, a drone
    /// without waypoints); the offending part is left out of the other checks.
    Malformed {
        /// What is wrong and where.
        message: String,
    },
}

/// How a tracked pixel left its specified trajectory.
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum TrackingFault {
    /// The specification names a frame or pixel that does not exist.
    NoSuchPixel,
    /// No single drone shows the start pixel.
    NoDrone,
    /// At the end frame's time the drone is this far from the end pixel.
    NotAtEnd {
        /// Metres.
        distance: f32,
    },
    /// The drone is this far from the straight constant-velocity line at the fault's time.
    OffLine {
        /// Metres.
        distance: f32,
    },
    /// The drone went dark on the way.
    Dark,
}

/// The kinds of [`Breach`], in the order reports list them.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum BreachKind {
    /// [`Breach::Separation`].
    Separation,
    /// [`Breach::Speed`].
    Speed,
    /// [`Breach::UnderGround`].
    UnderGround,
    /// [`Breach::MissingPixel`].
    MissingPixel,
    /// [`Breach::WrongColor`].
    WrongColor,
    /// [`Breach::CrowdedPixel`].
    CrowdedPixel,
    /// [`Breach::StrayLight`].
    StrayLight,
    /// [`Breach::LitStreak`].
    LitStreak,
    /// [`Breach::TrackingLeft`].
    TrackingLeft,
    /// [`Breach::Malformed`].
    Malformed,
}

impl BreachKind {
    /// Every kind, in report order.
    pub const ALL: [BreachKind; 10] = [
        BreachKind::Separation,
        BreachKind::Speed,
        BreachKind::UnderGround,
        BreachKind::MissingPixel,
        BreachKind::WrongColor,
        BreachKind::CrowdedPixel,
        BreachKind::StrayLight,
        BreachKind::LitStreak,
        BreachKind::TrackingLeft,
        BreachKind::Malformed,
    ];

    /// A short lower-case name, as in "2 separation, 1 missing pixel".
    pub fn label(self) -> &'static str {
        match self {
            BreachKind::Separation => "separation",
            BreachKind::Speed => "speed",
            BreachKind::UnderGround => "under ground",
            BreachKind::MissingPixel => "missing pixel",
            BreachKind::WrongColor => "wrong colour",
            BreachKind::CrowdedPixel => "crowded pixel",
            BreachKind::StrayLight => "stray light",
            BreachKind::LitStreak => "lit streak",
            BreachKind::TrackingLeft => "tracking left",
            BreachKind::Malformed => "malformed",
        }
    }

    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

impl Breach {
    /// The breach's kind.
    pub fn kind(&self) -> BreachKind {
        match self {
            Breach::Separation { .. } => BreachKind::Separation,
            Breach::Speed { .. } => BreachKind::Speed,
            Breach::UnderGround { .. } => BreachKind::UnderGround,
            Breach::MissingPixel { .. } => BreachKind::MissingPixel,
            Breach::WrongColor { .. } => BreachKind::WrongColor,
            Breach::CrowdedPixel { .. } => BreachKind::CrowdedPixel,
            Breach::StrayLight { .. } => BreachKind::StrayLight,
            Breach::LitStreak { .. } => BreachKind::LitStreak,
            Breach::TrackingLeft { .. } => BreachKind::TrackingLeft,
            Breach::Malformed { .. } => BreachKind::Malformed,
        }
    }

    /// The same breach with its frame index moved on by `frames` (a stretch of flight verified
    /// on its own, placed in the whole flight).
    pub(crate) fn frames_later(mut self, frames: usize) -> Breach {
        match &mut self {
            Breach::MissingPixel { frame_index, .. }
            | Breach::WrongColor { frame_index, .. }
            | Breach::CrowdedPixel { frame_index, .. }
            | Breach::StrayLight { frame_index, .. }
            | Breach::TrackingLeft { frame_index, .. } => *frame_index += frames,
            _ => {}
        }
        self
    }

    /// When the breach happens (its start), seconds; `-∞` for [`Breach::Malformed`].
    pub fn time(&self) -> f64 {
        match *self {
            Breach::Separation { t, .. }
            | Breach::UnderGround { t, .. }
            | Breach::MissingPixel { t, .. }
            | Breach::WrongColor { t, .. }
            | Breach::CrowdedPixel { t, .. }
            | Breach::StrayLight { t, .. }
            | Breach::TrackingLeft { t, .. } => t,
            Breach::Speed { t0, .. } | Breach::LitStreak { t0, .. } => t0,
            Breach::Malformed { .. } => f64::NEG_INFINITY,
        }
    }
}

struct At(Vec3);

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({:.3}, {:.3}, {:.3})", self.0.x, self.0.y, self.0.z)
    }
}

fn frame(f: &mut fmt::Formatter<'_>, index: usize, tick: u64, t: f64) -> fmt::Result {
    write!(f, "frame {index} (tick {tick}, t = {t:.3} s)")
}

fn shown(c: Rgb) -> String {
    if c.is_dark() {
        "is dark".to_string()
    } else {
        format!("shows {c}")
    }
}

impl fmt::Display for Breach {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Breach::Separation { a, b, t, distance } => write!(
                f,
                "separation: {a} and {b} are {distance:.3} m apart at t = {t:.3} s"
            ),
            Breach::Speed {
                drone,
                t0,
                t1,
                speed,
            } => write!(
                f,
                "speed: {drone} flies at {speed:.2} m/s from t = {t0:.3} s to t = {t1:.3} s"
            ),
            Breach::UnderGround { drone, t, z } => {
                write!(
                    f,
                    "under ground: {drone} is at z = {z:.3} m at t = {t:.3} s"
                )
            }
            Breach::MissingPixel {
                frame_index,
                tick,
                t,
                pixel,
                position,
                color,
            } => {
                write!(f, "missing pixel: ")?;
                frame(f, *frame_index, *tick, *t)?;
                write!(
                    f,
                    " pixel {pixel} at {} {color} has no drone",
                    At(*position)
                )
            }
            Breach::WrongColor {
                frame_index,
                tick,
                t,
                pixel,
                position,
                color,
                drone,
                shown: c,
            } => {
                write!(f, "wrong colour: ")?;
                frame(f, *frame_index, *tick, *t)?;
                write!(
                    f,
                    " pixel {pixel} at {} should be {color} but {drone} {}",
                    At(*position),
                    shown(*c)
                )
            }
            Breach::CrowdedPixel {
                frame_index,
                tick,
                t,
                pixel,
                position,
                a,
                b,
            } => {
                write!(f, "crowded pixel: ")?;
                frame(f, *frame_index, *tick, *t)?;
                write!(
                    f,
                    " pixel {pixel} at {} has both {a} and {b}",
                    At(*position)
                )
            }
            Breach::StrayLight {
                frame_index,
                tick,
                t,
                drone,
                position,
                color,
            } => {
                write!(
                    f,
                    "stray light: {drone} is lit {color} at {} at no pixel of ",
                    At(*position)
                )?;
                frame(f, *frame_index, *tick, *t)
            }
            Breach::LitStreak { drone, t0, t1 } => write!(
                f,
                "lit streak: {drone} moves while lit from t = {t0:.3} s to t = {t1:.3} s, not carrying a tracked pixel"
            ),
            Breach::TrackingLeft {
                frame_index,
                tick,
                t,
                start_pixel,
                end_pixel,
                drone,
                fault,
            } => {
                write!(f, "tracking left: pixel {start_pixel} of ")?;
                frame(f, *frame_index, *tick, *t)?;
                write!(f, " → pixel {end_pixel} of frame {}: ", frame_index + 1)?;
                let who = drone.map_or("no drone".to_string(), |d| d.to_string());
                match fault {
                    TrackingFault::NoSuchPixel => write!(f, "no such frame or pixel"),
                    TrackingFault::NoDrone => write!(f, "no single drone shows the start pixel"),
                    TrackingFault::NotAtEnd { distance } => write!(
                        f,
                        "{who} ends {distance:.3} m from the end pixel at t = {t:.3} s"
                    ),
                    TrackingFault::OffLine { distance } => write!(
                        f,
                        "{who} is {distance:.3} m off the straight line at t = {t:.3} s"
                    ),
                    TrackingFault::Dark => write!(f, "{who} goes dark at t = {t:.3} s"),
                }
            }
            Breach::Malformed { message } => write!(f, "malformed show: {message}"),
        }
    }
}

/// How many breaches of each kind were found (all of them, also those not stored).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct BreachCounts {
    by_kind: [usize; BreachKind::ALL.len()],
}

impl BreachCounts {
    /// The count of one kind.
    pub fn get(&self, kind: BreachKind) -> usize {
        self.by_kind[kind.index()]
    }

    /// All breaches.
    pub fn total(&self) -> usize {
        self.by_kind.iter().sum()
    }

    /// `(kind, count)` for every kind with a non-zero count, in report order.
    pub fn nonzero(&self) -> impl Iterator<Item = (BreachKind, usize)> + '_ {
        BreachKind::ALL
            .into_iter()
            .map(|k| (k, self.get(k)))
            .filter(|&(_, n)| n > 0)
    }

    pub(crate) fn add(&mut self, kind: BreachKind, n: usize) {
        self.by_kind[kind.index()] += n;
    }

    pub(crate) fn merge(&mut self, other: &BreachCounts) {
        for (a, b) in self.by_kind.iter_mut().zip(other.by_kind) {
            *a += b;
        }
    }
}

/// Collects breaches: counts all, stores at most `max` per kind.
#[derive(Debug)]
pub(crate) struct Sink {
    max: usize,
    pub(crate) counts: BreachCounts,
    stored: [usize; BreachKind::ALL.len()],
    pub(crate) breaches: Vec<Breach>,
}

impl Sink {
    pub(crate) fn new(max: usize) -> Sink {
        Sink {
            max,
            counts: BreachCounts::default(),
            stored: [0; BreachKind::ALL.len()],
            breaches: Vec::new(),
        }
    }

    pub(crate) fn push(&mut self, breach: Breach) {
        let kind = breach.kind();
        self.counts.add(kind, 1);
        self.store(breach);
    }

    fn store(&mut self, breach: Breach) {
        let k = breach.kind().index();
        if self.stored[k] < self.max {
            self.stored[k] += 1;
            self.breaches.push(breach);
        }
    }

    /// Takes over another sink's counts and (up to the cap) its breaches, after ours.
    pub(crate) fn absorb(&mut self, other: Sink) {
        self.counts.merge(&other.counts);
        for b in other.breaches {
            self.store(b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sink_counts_all_and_stores_the_first_few() {
        let mut s = Sink::new(2);
        for i in 0..5 {
            s.push(Breach::UnderGround {
                drone: DroneId(i),
                t: 0.0,
                z: -1.0,
            });
        }
        let mut other = Sink::new(2);
        other.push(Breach::Malformed {
            message: "x".into(),
        });
        s.absorb(other);
        assert_eq!(s.counts.get(BreachKind::UnderGround), 5);
        assert_eq!(s.counts.total(), 6);
        assert_eq!(s.breaches.len(), 3);
    }

    #[test]
    fn lines_name_drones_time_and_distance() {
        let b = Breach::Separation {
            a: DroneId(3),
            b: DroneId(7),
            t: 2.35,
            distance: 0.4123,
        };
        assert_eq!(
            b.to_string(),
            "separation: d3 and d7 are 0.412 m apart at t = 2.350 s"
        );
    }
}

use super::trajectory::Trajectory;
use glam::Vec3;

/// Closest approach of two linear motions `a(s) = a0 + va·s` and `b(s) = b0 + vb·s` for `s` in
/// `[0, duration]`: returns `(s*, distance)`. Exact (the minimum of a quadratic), O(1).
pub fn closest_approach(a0: Vec3, va: Vec3, b0: Vec3, vb: Vec3, duration: f32) -> (f32, f32) {
    let d0 = a0 - b0;
    let dv = va - vb;
    let vv = dv.length_squared();
    let s = if vv <= f32::EPSILON {
        0.0
    } else {
        (-d0.dot(dv) / vv).clamp(0.0, duration.max(0.0))
    };
    (s, (d0 + dv * s).length())
}

/// One drone's motion over one step: hold at `from` for `delay` seconds, then fly straight to
/// `to`, arriving at the end of the step (`duration` seconds after its start).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct DelayedMove {
    /// Position at the start of the step.
    pub from: Vec3,
    /// Position at the end of the step.
    pub to: Vec3,
    /// Seconds held at `from` before leaving.
    pub delay: f32,
}

impl DelayedMove {
    /// A drone that does not move.
    pub fn hold(at: Vec3) -> DelayedMove {
        DelayedMove {
            from: at,
            to: at,
            delay: 0.0,
        }
    }

    /// Velocity while moving, for a step of `duration` seconds.
    pub fn velocity(&self, duration: f32) -> Vec3 {
        let moving = duration - self.delay;
        if moving <= 0.0 {
            Vec3::ZERO
        } else {
            (self.to - self.from) / moving
        }
    }

    /// Speed while moving.
    pub fn speed(&self, duration: f32) -> f32 {
        let moving = duration - self.delay;
        let d = self.from.distance(self.to);
        if d == 0.0 {
            0.0
        } else if moving <= 0.0 {
            f32::INFINITY
        } else {
            d / moving
        }
    }

    /// Position `s` seconds into the step.
    pub fn at(&self, s: f32, duration: f32) -> Vec3 {
        if s <= self.delay {
            self.from
        } else {
            self.from + self.velocity(duration) * (s - self.delay)
        }
    }
}

/// Minimum distance between two drones making [`DelayedMove`]s over the same step of `duration`
/// seconds, exact: the step is split at both start delays and each piece is a pair of linear
/// motions.
pub fn min_distance_delayed(a: &DelayedMove, b: &DelayedMove, duration: f32) -> f32 {
    let (d1, d2) = if a.delay <= b.delay {
        (a.delay, b.delay)
    } else {
        (b.delay, a.delay)
    };
    let cuts = [
        0.0,
        d1.clamp(0.0, duration),
        d2.clamp(0.0, duration),
        duration,
    ];
    let (va, vb) = (a.velocity(duration), b.velocity(duration));
    let mut best = f32::INFINITY;
    for w in cuts.windows(2) {
        let (s0, s1) = (w[0], w[1]);
        if s1 < s0 || (s1 == s0 && s0 != 0.0) {
            continue;
        }
        let pa = a.at(s0, duration);
        let pb = b.at(s0, duration);
        let ua = if s0 >= a.delay { va } else { Vec3::ZERO };
        let ub = if s0 >= b.delay { vb } else { Vec3::ZERO };
        best = best.min(closest_approach(pa, ua, pb, ub, s1 - s0).1);
    }
    best
}

/// Minimum distance between two trajectories over `[t0, t1]`, exact: both waypoint lists are
/// merged and each piece between consecutive breakpoints is a pair of linear motions.
/// Returns `(time, distance)`.
pub fn min_distance_paths(a: &Trajectory, b: &Trajectory, t0: f64, t1: f64) -> (f64, f32) {
    let mut cuts: Vec<f64> = vec![t0, t1];
    for w in a.waypoints().iter().chain(b.waypoints()) {
        if w.t > t0 && w.t < t1 {
            cuts.push(w.t);
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut best = (t0, f32::INFINITY);
    for w in cuts.windows(2) {
        let (s0, s1) = (w[0], w[1]);
        let dt = (s1 - s0) as f32;
        let (pa, pb) = (a.position_at(s0), b.position_at(s0));
        let (qa, qb) = (a.position_at(s1), b.position_at(s1));
        let (va, vb) = if dt > 0.0 {
            ((qa - pa) / dt, (qb - pb) / dt)
        } else {
            (Vec3::ZERO, Vec3::ZERO)
        };
        let (s, d) = closest_approach(pa, va, pb, vb, dt);
        if d < best.1 {
            best = (s0 + s as f64, d);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Waypoint;

    #[test]
    fn head_on_motions_meet() {
        let (s, d) = closest_approach(Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0), -Vec3::X, 5.0);
        assert!((s - 1.0).abs() < 1e-6 && d < 1e-6);
    }

    #[test]
    fn closest_point_is_clamped_to_the_interval() {
        let (s, d) = closest_approach(
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::new(3.0, 0.0, 0.0),
            -Vec3::X,
            1.0,
        );
        assert_eq!(s, 1.0);
        assert!((d - 2.0).abs() < 1e-6);
    }

    #[test]
    fn a_start_delay_can_avoid_a_crossing() {
        // b crosses a's start point during the first half; a waits, then leaves.
        let a = DelayedMove {
            from: Vec3::ZERO,
            to: Vec3::new(0.0, 0.0, 0.4),
            delay: 0.05,
        };
        let b = DelayedMove {
            from: Vec3::new(-0.4, 0.0, 0.0),
            to: Vec3::new(0.4, 0.0, 0.0),
            delay: 0.0,
        };
        let with_delay = min_distance_delayed(&a, &b, 0.1);
        let a0 = DelayedMove { delay: 0.0, ..a };
        let without = min_distance_delayed(&a0, &b, 0.1);
        assert!(with_delay < 0.01, "{with_delay}");
        assert!(without > with_delay);
    }

    #[test]
    fn delayed_moves_agree_with_trajectories() {
        let a = DelayedMove {
            from: Vec3::ZERO,
            to: Vec3::new(0.6, 0.0, 0.0),
            delay: 0.03,
        };
        let b = DelayedMove {
            from: Vec3::new(1.0, 0.5, 0.0),
            to: Vec3::new(0.2, 0.5, 0.1),
            delay: 0.07,
        };
        let ta = Trajectory::new(vec![
            Waypoint {
                t: 0.0,
                position: a.from,
            },
            Waypoint {
                t: 0.03,
                position: a.from,
            },
            Waypoint {
                t: 0.1,
                position: a.to,
            },
        ])
        .unwrap();
        let tb = Trajectory::new(vec![
            Waypoint {
                t: 0.0,
                position: b.from,
            },
            Waypoint {
                t: 0.07,
                position: b.from,
            },
            Waypoint {
                t: 0.1,
                position: b.to,
            },
        ])
        .unwrap();
        let exact = min_distance_delayed(&a, &b, 0.1);
        let (_, via_paths) = min_distance_paths(&ta, &tb, 0.0, 0.1);
        assert!((exact - via_paths).abs() < 1e-5, "{exact} vs {via_paths}");
    }
}

//! The narrow phase of the separation check, on parry's queries: how close two drones come
//! over one window.
//!
//! Over a window both paths are piecewise linear; with the breakpoints of both merged, each
//! piece is two linear motions. On a piece, parry's linear shape cast of two balls of radius
//! `reach / 2` (`cast_shapes_ball_ball`, a time of impact) tells whether the two centres come
//! within `reach` of each other; only then is the least distance measured, with parry's
//! projection of the origin on the segment that the relative position `a − b` sweeps (it sweeps
//! it at constant speed, so the nearest point is the closest approach and its barycentric
//! coordinate is when). None of this is shared with the planner's geometry (`crate::motion`).

use super::geometry::{Point, between};
use glam::DVec3;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::details::cast_shapes_ball_ball;
use parry3d_f64::query::{PointQueryWithLocation, ShapeCastOptions};
use parry3d_f64::shape::{Ball, Segment, SegmentPointLocation};

/// parry brings its own glam; the verifier's vectors cross over component by component.
fn vector(p: DVec3) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// Whether two drones moving linearly over one piece, one from `a0` to `a1` and the other from
/// `b0` to `b1`, come within `reach` of each other (touching counts). An infinite `reach` is
/// always reached.
pub(crate) fn comes_within(a0: DVec3, a1: DVec3, b0: DVec3, b1: DVec3, reach: f64) -> bool {
    if reach == f64::INFINITY {
        return true;
    }
    if reach.is_nan() || reach < 0.0 {
        return false;
    }
    let ball = Ball::new(reach / 2.0);
    // The piece's duration is the unit of time: velocities are the displacements.
    let options = ShapeCastOptions {
        max_time_of_impact: 1.0,
        target_distance: 0.0,
        stop_at_penetration: true,
        compute_impact_geometry_on_penetration: false,
    };
    let b_from_a = Pose::from_translation(vector(b0 - a0));
    let velocity = vector((b1 - b0) - (a1 - a0));
    cast_shapes_ball_ball(&b_from_a, velocity, &ball, &ball, options).is_some()
}

/// Least distance of the relative motion `r(u) = r0 + (r1 − r0)·u`, `u ∈ [0, 1]`, and the
/// earliest `u` at which it happens.
pub(crate) fn least_distance(r0: DVec3, r1: DVec3) -> (f64, f64) {
    if !(r0.is_finite() && r1.is_finite()) {
        // Coordinates so far apart that their difference overflowed: only the ends are known.
        let (d0, d1) = (r0.length(), r1.length());
        return if d1 < d0 { (d1, 1.0) } else { (d0, 0.0) };
    }
    let segment = Segment::new(vector(r0), vector(r1));
    let (projection, location) = segment.project_local_point_and_get_location(Vector::ZERO, true);
    let u = match location {
        SegmentPointLocation::OnVertex(0) => 0.0,
        SegmentPointLocation::OnVertex(_) => 1.0,
        SegmentPointLocation::OnEdge([_, u]) => u,
    };
    (projection.point.length(), u)
}

/// How close two drones come over one window.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) struct Approach {
    /// Least distance over the pieces that came within the reach; infinite when none did.
    pub distance: f64,
    /// When it happens (the earliest such time).
    pub t: f64,
    /// Distance at the window's start.
    pub start: f64,
    /// Distance at the window's end.
    pub end: f64,
}

/// The closest approach of two piecewise-linear paths that cover the same window (both start
/// at the same time and end at the same time), exact whenever it is within `reach`: pieces on
/// which the drones stay farther apart than `reach` are passed over (see the module docs).
pub(crate) fn approach(a: &[Point], b: &[Point], reach: f64) -> Approach {
    let (Some(&a0), Some(&b0)) = (a.first(), b.first()) else {
        return Approach {
            distance: f64::INFINITY,
            t: 0.0,
            start: f64::INFINITY,
            end: f64::INFINITY,
        };
    };
    let start = a0.1.distance(b0.1);
    let mut best = (if start <= reach { start } else { f64::INFINITY }, a0.0);
    let (mut i, mut j) = (0usize, 0usize);
    let (mut s0, mut pa0, mut pb0) = (a0.0, a0.1, b0.1);
    while i + 1 < a.len() || j + 1 < b.len() {
        let ta = a.get(i + 1).map_or(f64::INFINITY, |p| p.0);
        let tb = b.get(j + 1).map_or(f64::INFINITY, |p| p.0);
        let s1 = ta.min(tb);
        let pa1 = if ta <= s1 {
            a[i + 1].1
        } else if i + 1 < a.len() {
            between(a[i], a[i + 1], s1)
        } else {
            a[i].1
        };
        let pb1 = if tb <= s1 {
            b[j + 1].1
        } else if j + 1 < b.len() {
            between(b[j], b[j + 1], s1)
        } else {
            b[j].1
        };
        if comes_within(pa0, pa1, pb0, pb1, reach) {
            let (d, u) = least_distance(pa0 - pb0, pa1 - pb1);
            if d < best.0 {
                best = (d, s0 + (s1 - s0) * u);
            }
        }
        if ta <= s1 {
            i += 1;
        }
        if tb <= s1 {
            j += 1;
        }
        (s0, pa0, pb0) = (s1, pa1, pb1);
    }
    Approach {
        distance: best.0,
        t: best.1,
        start,
        end: pa0.distance(pb0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::geometry::position_at;
    use proptest::prelude::*;

    fn p(t: f64, x: f64, y: f64, z: f64) -> Point {
        (t, DVec3::new(x, y, z))
    }

    /// The closed form of the closest approach of a linear relative motion, `u* = clamp(−r0·v /
    /// |v|², 0, 1)`: the verifier's own before it rested on parry, kept as a cross-check.
    fn closed_form(r0: DVec3, r1: DVec3) -> (f64, f64) {
        let v = r1 - r0;
        let vv = v.length_squared();
        let u = if vv > 0.0 {
            (-r0.dot(v) / vv).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((r0 + v * u).length(), u)
    }

    #[test]
    fn least_distance_finds_interior_and_end_minima() {
        // Passes the origin at u = 0.5 at distance 1.
        let (d, u) = least_distance(DVec3::new(-1.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 0.0));
        assert!((d - 1.0).abs() < 1e-12 && (u - 0.5).abs() < 1e-12);
        let (d, u) = least_distance(DVec3::new(2.0, 0.0, 0.0), DVec3::new(3.0, 0.0, 0.0));
        assert!((d - 2.0).abs() < 1e-12 && u == 0.0);
        let (d, u) = least_distance(DVec3::new(3.0, 0.0, 0.0), DVec3::new(2.0, 0.0, 0.0));
        assert!((d - 2.0).abs() < 1e-12 && u == 1.0);
        let (d, u) = least_distance(DVec3::ONE, DVec3::ONE);
        assert!((d - 3f64.sqrt()).abs() < 1e-12 && u == 0.0);
        let far = DVec3::new(f64::MAX, 0.0, 0.0);
        let (d, _) = least_distance(far * 2.0, DVec3::ONE);
        assert!((d - 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn the_cast_tells_whether_a_piece_comes_within_reach() {
        // Crossing with a 0.2 m offset half way through the piece.
        let (a0, a1) = (DVec3::new(-4.0, 0.0, 0.0), DVec3::new(4.0, 0.0, 0.0));
        let (b0, b1) = (DVec3::new(4.0, 0.2, 0.0), DVec3::new(-4.0, 0.2, 0.0));
        assert!(comes_within(a0, a1, b0, b1, 0.21));
        assert!(comes_within(a0, a1, b0, b1, 0.2));
        assert!(!comes_within(a0, a1, b0, b1, 0.19));
        // Already within reach at the start, and at rest.
        assert!(comes_within(a0, a0, a0, a0, 0.0));
        assert!(comes_within(a0, a0, b0, b0, f64::INFINITY));
        assert!(!comes_within(a0, a0, b0, b0, 8.0));
        assert!(!comes_within(a0, a1, b0, b1, f64::NAN));
        // Closest after the piece ends: not reached within it.
        let b1 = DVec3::new(3.0, 0.2, 0.0);
        assert!(!comes_within(a0, DVec3::new(-3.0, 0.0, 0.0), b0, b1, 0.5));
    }

    #[test]
    fn approach_merges_breakpoints_of_both_paths() {
        // a waits until t = 0.5 then moves along x; b moves along -x from the start.
        let a = [
            p(0.0, 0.0, 0.0, 0.0),
            p(0.5, 0.0, 0.0, 0.0),
            p(1.0, 1.0, 0.0, 0.0),
        ];
        let b = [p(0.0, 3.0, 1.0, 0.0), p(1.0, 1.0, 1.0, 0.0)];
        let ap = approach(&a, &b, f64::INFINITY);
        let mut best = f64::INFINITY;
        for k in 0..=100_000 {
            let t = k as f64 / 100_000.0;
            best = best.min(position_at(&a, t).distance(position_at(&b, t)));
        }
        assert!((ap.distance - best).abs() < 1e-6, "{ap:?} vs {best}");
        assert!((ap.start - 10f64.sqrt()).abs() < 1e-12);
        assert!((ap.end - 1.0).abs() < 1e-12);
        // Out of reach: only the ends are known.
        let far = approach(&a, &b, 0.5);
        assert_eq!(far.distance, f64::INFINITY);
        assert_eq!((far.start, far.end), (ap.start, ap.end));
        // A window of one instant.
        let one = approach(&a[..1], &b[..1], 4.0);
        assert_eq!(one.distance, one.start);
    }

    fn vec3() -> impl Strategy<Value = DVec3> {
        [-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0].prop_map(DVec3::from)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// parry's projection and the closed form agree on random relative motions, and the
        /// cast says "within reach" exactly when the least distance is (up to rounding).
        #[test]
        fn parry_agrees_with_the_closed_form(
            a0 in vec3(), a1 in vec3(), b0 in vec3(), b1 in vec3(), reach in 0.0f64..6.0,
        ) {
            let (d, u) = least_distance(a0 - b0, a1 - b1);
            let (dc, uc) = closed_form(a0 - b0, a1 - b1);
            prop_assert!((d - dc).abs() < 1e-9, "parry {d}, closed form {dc}");
            // Where the minimum is flat the time is ill-conditioned; compare positions then.
            let at = |u: f64| ((a0 - b0) + ((a1 - b1) - (a0 - b0)) * u).length();
            prop_assert!((at(u) - at(uc)).abs() < 1e-9, "u {u} vs {uc}");
            if (dc - reach).abs() > 1e-9 {
                prop_assert_eq!(comes_within(a0, a1, b0, b1, reach), dc < reach, "{} vs {}", dc, reach);
            }
        }
    }
}

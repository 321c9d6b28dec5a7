use glam::Vec3;
use thiserror::Error;

/// A timed waypoint.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Waypoint {
    /// Seconds on the show clock.
    pub t: f64,
    /// Position at `t`.
    pub position: Vec3,
}

/// Why a list of waypoints is not a trajectory.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// Times must increase strictly.
    #[error("waypoint {index} at t = {t} does not come after the previous one at t = {previous}")]
    NotIncreasing {
        /// Index of the offending waypoint.
        index: usize,
        /// Its time.
        t: f64,
        /// The previous time.
        previous: f64,
    },
    /// A time or coordinate is NaN or infinite.
    #[error("waypoint {index} is not finite")]
    NotFinite {
        /// Index of the offending waypoint.
        index: usize,
    },
}

/// A drone's path: timed waypoints with constant-velocity straight lines between them; the
/// position is held before the first and after the last waypoint. A start delay is simply a
/// repeated position.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Trajectory {
    waypoints: Vec<Waypoint>,
}

impl Trajectory {
    /// Builds a trajectory, checking times are finite and strictly increasing.
    pub fn new(waypoints: Vec<Waypoint>) -> Result<Trajectory, TrajectoryError> {
        for (index, w) in waypoints.iter().enumerate() {
            if !w.t.is_finite() || !w.position.is_finite() {
                return Err(TrajectoryError::NotFinite { index });
            }
            if index > 0 && w.t <= waypoints[index - 1].t {
                return Err(TrajectoryError::NotIncreasing {
                    index,
                    t: w.t,
                    previous: waypoints[index - 1].t,
                });
            }
        }
        Ok(Trajectory { waypoints })
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &[Waypoint] {
        &self.waypoints
    }

    /// Appends a waypoint. One at the same time as the last replaces it; one earlier is refused.
    pub fn push(&mut self, t: f64, position: Vec3) -> Result<(), TrajectoryError> {
        let index = self.waypoints.len();
        match self.waypoints.last_mut() {
            Some(last) if (last.t - t).abs() < 1e-9 => {
                last.position = position;
                Ok(())
            }
            Some(last) if last.t > t => Err(TrajectoryError::NotIncreasing {
                index,
                t,
                previous: last.t,
            }),
            _ => {
                self.waypoints.push(Waypoint { t, position });
                Ok(())
            }
        }
    }

    /// Appends a waypoint, dropping the previous one when it lies on the straight line at
    /// constant velocity between its neighbours (keeps held positions compact).
    pub fn push_compact(&mut self, t: f64, position: Vec3) -> Result<(), TrajectoryError> {
        let n = self.waypoints.len();
        if n >= 2 {
            let a = self.waypoints[n - 2];
            let b = self.waypoints[n - 1];
            if t > b.t {
                let s = ((b.t - a.t) / (t - a.t)) as f32;
                let predicted = a.position + (position - a.position) * s;
                if predicted.distance_squared(b.position) < 1e-10 {
                    self.waypoints.pop();
                }
            }
        }
        self.push(t, position)
    }

    /// Position at time `t`.
    pub fn position_at(&self, t: f64) -> Vec3 {
        let w = &self.waypoints;
        match w.len() {
            0 => Vec3::ZERO,
            _ if t <= w[0].t => w[0].position,
            n if t >= w[n - 1].t => w[n - 1].position,
            _ => {
                let i = w.partition_point(|p| p.t <= t);
                let (a, b) = (w[i - 1], w[i]);
                let s = ((t - a.t) / (b.t - a.t)) as f32;
                a.position.lerp(b.position, s)
            }
        }
    }

    /// Velocity at time `t` (of the segment containing `t`; zero outside the waypoints).
    pub fn velocity_at(&self, t: f64) -> Vec3 {
        let w = &self.waypoints;
        if w.len() < 2 || t < w[0].t || t >= w[w.len() - 1].t {
            return Vec3::ZERO;
        }
        let i = w.partition_point(|p| p.t <= t);
        let (a, b) = (w[i - 1], w[i]);
        (b.position - a.position) / (b.t - a.t) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_between_and_outside_waypoints() {
        let t = Trajectory::new(vec![
            Waypoint {
                t: 1.0,
                position: Vec3::ZERO,
            },
            Waypoint {
                t: 2.0,
                position: Vec3::new(2.0, 0.0, 0.0),
            },
        ])
        .unwrap();
        assert_eq!(t.position_at(0.0), Vec3::ZERO);
        assert_eq!(t.position_at(1.5), Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(t.position_at(9.0), Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(t.velocity_at(1.2), Vec3::new(2.0, 0.0, 0.0));
    }

    #[test]
    fn refuses_time_going_backwards() {
        let bad = Trajectory::new(vec![
            Waypoint {
                t: 1.0,
                position: Vec3::ZERO,
            },
            Waypoint {
                t: 1.0,
                position: Vec3::ONE,
            },
        ]);
        assert!(matches!(
            bad,
            Err(TrajectoryError::NotIncreasing { index: 1, .. })
        ));
    }

    #[test]
    fn compact_push_drops_collinear_points() {
        let mut t = Trajectory::default();
        for k in 0..5 {
            t.push_compact(k as f64, Vec3::new(k as f32, 0.0, 0.0))
                .unwrap();
        }
        assert_eq!(t.waypoints().len(), 2);
        t.push_compact(5.0, Vec3::new(4.0, 0.0, 0.0)).unwrap();
        assert_eq!(t.waypoints().len(), 3);
    }
}

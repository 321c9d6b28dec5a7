use super::pixel::{Pixel, Rgb};
use crate::motion::{Limits, Trajectory};

/// One key of a drone's light schedule: from `t` on (until the next key) the LED shows `color`;
/// black means dark.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LightKey {
    /// Seconds on the show clock.
    pub t: f64,
    /// The colour from `t` on.
    pub color: Rgb,
}

/// What one drone flew: its path and its lights.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DroneTrack {
    /// Timed waypoints, linear between them, held before the first and after the last.
    pub path: Trajectory,
    /// Light keys with strictly increasing times; before the first key the drone is dark.
    pub lights: Vec<LightKey>,
}

impl DroneTrack {
    /// The LED colour at time `t` (black when dark).
    pub fn color_at(&self, t: f64) -> Rgb {
        let i = self.lights.partition_point(|k| k.t <= t);
        if i == 0 {
            Rgb::BLACK
        } else {
            self.lights[i - 1].color
        }
    }

    /// Appends a light key, merging it with the last one when the colour does not change and
    /// replacing the last one when the time is the same.
    pub fn set_light(&mut self, t: f64, color: Rgb) {
        match self.lights.last_mut() {
            Some(last) if last.t >= t - 1e-12 => {
                last.color = color;
                let n = self.lights.len();
                if n >= 2 && self.lights[n - 2].color == color {
                    self.lights.pop();
                }
            }
            Some(last) if last.color == color => {}
            None if color.is_dark() => {}
            _ => self.lights.push(LightKey { t, color }),
        }
    }
}

/// A frame that was meant to be shown at tick `tick`, time `t`.
#[derive(Clone, Debug, PartialEq)]
pub struct ShownFrame {
    /// Tick index.
    pub tick: u64,
    /// Designated time in seconds.
    pub t: f64,
    /// Its pixels (kept unchecked here: judging them is the verifier's job).
    pub pixels: Vec<Pixel>,
}

/// A flown show: every drone's trajectory and lights, and the frames that were to be shown.
/// This is what the simulator produces, the verifier judges, the renderer draws and the show
/// file stores.
#[derive(Clone, Debug, PartialEq)]
pub struct Show {
    /// Seconds per tick.
    pub step: f64,
    /// The limits the show was planned under.
    pub limits: Limits,
    /// One track per drone; drone `i` is named `d{i}` in files.
    pub drones: Vec<DroneTrack>,
    /// The frames shown, in order of time.
    pub frames: Vec<ShownFrame>,
}

impl Show {
    /// Time of the last waypoint, light key or frame.
    pub fn end_time(&self) -> f64 {
        let drones = self.drones.iter().map(|d| {
            let p = d.path.waypoints().last().map_or(0.0, |w| w.t);
            let l = d.lights.last().map_or(0.0, |k| k.t);
            p.max(l)
        });
        let frames = self.frames.last().map_or(0.0, |f| f.t);
        drones.fold(frames, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lights_merge_and_read_back() {
        let mut d = DroneTrack::default();
        d.set_light(0.0, Rgb::BLACK);
        assert!(d.lights.is_empty());
        d.set_light(1.0, Rgb::WHITE);
        d.set_light(1.5, Rgb::WHITE);
        d.set_light(2.0, Rgb::BLACK);
        assert_eq!(d.lights.len(), 2);
        assert_eq!(d.color_at(0.5), Rgb::BLACK);
        assert_eq!(d.color_at(1.0), Rgb::WHITE);
        assert_eq!(d.color_at(2.0), Rgb::BLACK);
        d.set_light(2.0, Rgb::WHITE);
        assert_eq!(d.lights.len(), 1);
    }
}

use serde::{Deserialize, Serialize};

/// Physical limits every plan respects.
///
/// Defaults come from drones that fly real light shows:
/// * `max_speed = 8 m/s`: show drones cap horizontal speed between 3.5 m/s (Drotek LightShow
///   Creator) and 10 m/s (Skybrush Studio's default); 8 m/s is near the top, so that a game can
///   move a tracked sprite ≈ 5 pixels a second. Within one 0.1 s tick a drone moves ≤ 0.8 m.
/// * `safe_distance = 1.5 m`: Drotek LightShow Creator's minimum distance (1 m hard floor), and
///   the spacing shows commonly fly at. Skybrush Studio defaults to a more cautious 3 m.
///
/// Acceleration is not in the paper's model (velocities change instantly at waypoints).
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Maximum speed in m/s.
    pub max_speed: f32,
    /// Minimum distance between any two drones at any time, metres.
    pub safe_distance: f32,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_speed: 8.0,
            safe_distance: 1.5,
        }
    }
}

impl Limits {
    /// Farthest a drone can fly in `seconds`.
    pub fn reach(&self, seconds: f64) -> f32 {
        (self.max_speed as f64 * seconds.max(0.0)) as f32
    }
}

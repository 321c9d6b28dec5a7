//! Synthetic scenes for screenshot tests, benches and checking the window by hand: a smiley on a
//! coloured grid, a random display of any size, and a rotating ring as a [`WindowApp`].

use super::{DroneVisual, WindowApp};
use crate::model::Rgb;
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Spacing of the synthetic displays' pixels, metres.
pub const SPACING: f32 = 2.0;

/// A hue in 0..1 as a saturated colour.
pub fn hue(h: f32) -> Rgb {
    let h = h.rem_euclid(1.0) * 6.0;
    let x = 1.0 - ((h % 2.0) - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    let c = |v: f32| (v * 255.0).round() as u8;
    Rgb::new(c(r), c(g), c(b))
}

/// The fixed test scene: a 30×20 display (600 drones, 2 m apart, 20–58 m up, on the plane
/// y = 0) showing a yellow smiley on a dim rainbow background, plus 40 dark drones parked 6 m
/// behind it. Returns the drones and the display bounds.
pub fn smiley() -> (Vec<DroneVisual>, (Vec3, Vec3)) {
    let (cols, rows) = (30usize, 20usize);
    let mut drones = Vec::with_capacity(cols * rows + 40);
    let cx = (cols as f32 - 1.0) * 0.5;
    let cy = (rows as f32 - 1.0) * 0.5;
    for row in 0..rows {
        for col in 0..cols {
            let (x, y) = (col as f32 - cx, row as f32 - cy);
            // Face: a disc of radius 8.5 columns; eyes; a smile.
            let r = (x * x + y * y).sqrt();
            let eye = ((x.abs() - 3.5).powi(2) + (y - 3.0).powi(2)).sqrt() < 1.3;
            let smile = (r - 5.0).abs() < 0.8 && y < -1.5;
            let face = r < 8.5;
            let color = if face && (eye || smile) {
                Rgb::new(20, 10, 40)
            } else if face {
                Rgb::new(255, 200, 0)
            } else {
                let c = hue(col as f32 / cols as f32 + row as f32 * 0.01);
                Rgb::new(c.0[0] / 3, c.0[1] / 3, c.0[2] / 3)
            };
            let position = Vec3::new(x * SPACING, 0.0, 20.0 + row as f32 * SPACING);
            drones.push(DroneVisual { position, color });
        }
    }
    for i in 0..40 {
        let position = Vec3::new(
            (i as f32 - 19.5) * SPACING,
            6.0,
            20.0 + (i % 2) as f32 * 3.0,
        );
        drones.push(DroneVisual {
            position,
            color: Rgb::BLACK,
        });
    }
    let lo = Vec3::new(-cx * SPACING, 0.0, 20.0);
    let hi = Vec3::new(cx * SPACING, 0.0, 20.0 + (rows - 1) as f32 * SPACING);
    (drones, (lo, hi))
}

/// `n` drones at random on a display plane sized so that they are about [`SPACING`] apart
/// (16:10, from 20 m up), in random colours, one in eight dark. Seeded: the same `n` and `seed`
/// give the same drones. Returns the drones and the display bounds.
pub fn random_display(n: usize, seed: u64) -> (Vec<DroneVisual>, (Vec3, Vec3)) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let width = (n as f32 * SPACING * SPACING * 1.6).sqrt().max(SPACING);
    let height = width / 1.6;
    let drones = (0..n)
        .map(|_| {
            let position = Vec3::new(
                rng.random_range(-0.5..0.5) * width,
                rng.random_range(-0.5..0.5),
                20.0 + rng.random_range(0.0..1.0) * height,
            );
            let color = if rng.random_range(0..8) == 0 {
                Rgb::BLACK
            } else {
                hue(rng.random_range(0.0..1.0))
            };
            DroneVisual { position, color }
        })
        .collect();
    let lo = Vec3::new(-0.5 * width, 0.0, 20.0);
    let hi = Vec3::new(0.5 * width, 0.0, 20.0 + height);
    (drones, (lo, hi))
}

/// A ring of `n` drones, 30 m across, centred 45 m up, turned `angle` radians about the y axis
/// and coloured by angle, with every fourth drone dark.
pub fn ring(n: usize, angle: f32) -> Vec<DroneVisual> {
    (0..n)
        .map(|i| {
            let a = i as f32 / n.max(1) as f32 * std::f32::consts::TAU;
            let b = a + angle;
            let position = Vec3::new(15.0 * b.cos(), 0.0, 45.0 + 15.0 * b.sin());
            let color = if i % 4 == 3 {
                Rgb::BLACK
            } else {
                hue(a / std::f32::consts::TAU + angle * 0.05)
            };
            DroneVisual { position, color }
        })
        .collect()
}

/// A [`WindowApp`] that turns a ring of drones: Space pauses, R restarts, Left/Right change the
/// speed. For checking the window by hand (`swarmcade play` needs a game).
#[derive(Debug, Clone)]
pub struct RingDemo {
    /// Drones in the ring.
    pub drones: usize,
    /// Turning speed, radians per second.
    pub speed: f32,
    /// Whether time stands still.
    pub paused: bool,
    angle: f32,
    last: f64,
    /// Keys received, most recent last (for checking key forwarding).
    pub keys: Vec<String>,
}

impl RingDemo {
    /// A ring of `drones` drones turning at 0.5 rad/s.
    pub fn new(drones: usize) -> RingDemo {
        RingDemo {
            drones,
            speed: 0.5,
            paused: false,
            angle: 0.0,
            last: 0.0,
            keys: Vec::new(),
        }
    }
}

impl WindowApp for RingDemo {
    fn title(&self) -> String {
        "swarmcade — ring demo".into()
    }

    fn scene(&mut self, now: f64) -> (Vec<DroneVisual>, Vec<String>) {
        let dt = (now - self.last).max(0.0) as f32;
        self.last = now;
        if !self.paused {
            self.angle += dt * self.speed;
        }
        let lines = vec![
            format!("ring demo: {} drones", self.drones),
            format!(
                "speed {:.2} rad/s{}",
                self.speed,
                if self.paused { " (paused)" } else { "" }
            ),
            format!("last key {}", self.keys.last().map_or("-", String::as_str)),
        ];
        (ring(self.drones, self.angle), lines)
    }

    fn key(&mut self, key: &str) {
        match key {
            "Space" | "P" => self.paused = !self.paused,
            "R" => self.angle = 0.0,
            "Left" => self.speed -= 0.25,
            "Right" => self.speed += 0.25,
            _ => {}
        }
        self.keys.push(key.to_string());
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        (Vec3::new(-15.0, 0.0, 30.0), Vec3::new(15.0, 0.0, 60.0))
    }
}

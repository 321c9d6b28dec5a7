//! `gun` — the scenario of the public C++ reference implementation of SPICOMP, for comparing
//! the two side by side (`swarmcade experiment gun`, docs/experiments.md).
//!
//! A 13-pixel gun hops (pixel hopping) between 21 fixed waypoints, one per tick, and fires
//! 2-pixel bullets that rise one cell per tick for 10 ticks (at most 3 in flight). Every 4th
//! tick the player decides: fire or wait. The gun first waits [`WARM_UP_TICKS`] at its first
//! waypoint while the hidden drones gather. With the 20-tick buffer of the reference
//! (`--buffer 20`) the frame tree holds 5–6 decision levels: 32–64 leaves.
//!
//! Scaled from the reference: its pixels are 50 units apart and its waypoints lie on a 3 × 3
//! grid 200 units apart, jittered by up to ±100 units; here one canvas cell is one of its pixel
//! spacings, so the waypoints are 4 cells apart, jittered by up to ±2 cells (a fixed table),
//! visited in the reference's order (three laps round eight of the nine grid points). The
//! reference's gun is a 3-layer pyramid (a 3 × 3 ring of 8, a square of 4 above, an apex);
//! the canvas is a plane, so here it is that pyramid's side view stacked upward: the ring, two
//! rows of two, the apex — 13 pixels, the smallest spacing one cell.
//!
//! The canvas is larger than the action so the hidden drones have room to park at the safe
//! distance (a plane behind the display): [`Gun::for_drones`] sizes it for a swarm and a cell
//! spacing, [`Gun::default`] fits 2,000 drones at the default spacing.

use glam::Vec2;
use std::sync::Arc;
use swarmcade::game::{Decision, Entity, Game, KeyBinding, Motion, Sprite, Tag, World};
use swarmcade::model::Rgb;

/// Waypoints the gun visits, in order, one per tick.
pub const WAYPOINTS: usize = 21;
/// Ticks between decisions (fire or wait).
pub const DECIDE_EVERY: u64 = 4;
/// Ticks a bullet lives.
pub const BULLET_TICKS: u32 = 10;
/// Bullets in flight at most.
pub const MAX_BULLETS: usize = 3;
/// Pixels of the gun.
pub const GUN_PIXELS: usize = 13;
/// Ticks the gun waits at its first waypoint before it starts hopping and taking decisions:
/// the reference plans its first 20-frame tree before the show starts, with no speed limit;
/// here the hidden drones get those 2 s to fly to where the first hops need them.
pub const WARM_UP_TICKS: u64 = 20;
/// Cells per tick a bullet rises (the reference's bullet jump: one pixel spacing).
const BULLET_SPEED: f32 = 1.0;
/// Cells between neighbouring points of the waypoint grid (200 / 50 in the reference).
const GRID: f32 = 4.0;
/// Largest jitter of a waypoint, cells (100 / 50 in the reference).
const JITTER: f32 = 2.0;
/// The grid points of each lap, in the reference's order (x, y in grid steps).
const LAPS: [[(i8, i8); 7]; 3] = [
    [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0)],
    [(0, -1), (1, -1), (1, 0), (0, 1), (-1, 1), (-1, 0), (-1, -1)],
    [(0, -1), (1, -1), (1, 0), (0, 1), (-1, 1), (-1, 0), (-1, -1)],
];
/// Columns the action needs: the waypoint spread plus the gun's width, with a margin.
const MIN_COLUMNS: u32 = 24;
/// Rows the action needs: the waypoint spread, the gun's height and the bullets' climb.
const MIN_ROWS: u32 = 36;
/// Fraction of the parking plane the parked drones' safety discs may cover; random placement
/// jams at about 0.55, so this leaves room.
const PARKING_COVER: f32 = 0.3;

const GUN_COLOR: Rgb = Rgb::new(60, 255, 90);
const BULLET_COLOR: Rgb = Rgb::new(255, 150, 40);
const GUN: Tag = Tag::Player;
const BULLET: Tag = Tag::Bullet;

/// The reference implementation's demo.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Gun {
    /// Canvas columns.
    pub columns: u32,
    /// Canvas rows.
    pub rows: u32,
}

impl Default for Gun {
    /// A canvas whose parking plane holds 2,000 drones at the default limits and cell spacing
    /// (√2 × the 1.5 m safe distance).
    fn default() -> Gun {
        let limits = swarmcade::motion::Limits::default();
        let spacing = swarmcade::game::CanvasConfig::for_limits(&limits).spacing;
        Gun::for_drones(2000, spacing, limits.safe_distance)
    }
}

impl Gun {
    /// A square canvas (at least the action's size) whose parking plane, three cells wider
    /// than the display on every side, holds `drones` drones of safe distance `safe` on cells
    /// `spacing` metres apart.
    pub fn for_drones(drones: usize, spacing: f32, safe: f32) -> Gun {
        // Parked drones keep a little over the safe distance apart (the engine uses 1.07 ×).
        let disc = std::f32::consts::PI * (0.5 * 1.07 * safe).powi(2);
        let area = drones as f32 * disc / PARKING_COVER;
        // (side - 1 + 6) cells of `spacing` on each side of the parking plane.
        let side = (area.sqrt() / spacing.max(0.1)).ceil() as u32;
        let side = side.saturating_sub(5);
        Gun {
            columns: side.max(MIN_COLUMNS),
            rows: side.max(MIN_ROWS),
        }
    }

    /// Where the gun's bottom-left cell is at waypoint `k` (0-based, cycling).
    pub fn waypoint(&self, k: usize) -> Vec2 {
        let k = k % WAYPOINTS;
        let (gx, gy) = LAPS[k / 7][k % 7];
        // A fixed jitter table (the reference draws its jitter once per run).
        let mut state = 0x9e37_79b9_u64.wrapping_mul(k as u64 + 1);
        let mut unit = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            ((state >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
        };
        let jitter = Vec2::new(unit(), unit()) * JITTER;
        let centre = Vec2::new(
            (self.columns as f32 / 2.0).floor() - 1.0,
            GRID + JITTER + 1.0 + (self.rows.saturating_sub(MIN_ROWS) / 2) as f32,
        );
        (centre + Vec2::new(gx as f32, gy as f32 + 1.0) * GRID + jitter).round()
    }

    fn gun_sprite() -> Arc<Sprite> {
        Arc::new(Sprite::from_rows(
            &[".#.", "#.#", "#.#", "###", "#.#", "###"],
            |_| GUN_COLOR,
        ))
    }

    fn bullet_sprite() -> Arc<Sprite> {
        Arc::new(Sprite::from_rows(&["#", "#"], |_| BULLET_COLOR))
    }
}

impl Game for Gun {
    fn name(&self) -> &'static str {
        "gun"
    }

    fn title(&self) -> &'static str {
        "Gun"
    }

    fn description(&self) -> &'static str {
        "the reference implementation's demo: a 13-pixel gun hops between 21 waypoints, firing on command"
    }

    fn canvas_size(&self) -> (u32, u32) {
        (self.columns, self.rows)
    }

    fn default_drones(&self) -> usize {
        500
    }

    /// A canvas whose parking holds the swarm.
    fn resized(&self, drones: usize) -> Option<std::sync::Arc<dyn Game>> {
        let limits = swarmcade::motion::Limits::default();
        let spacing = swarmcade::game::CanvasConfig::for_limits(&limits).spacing;
        Some(std::sync::Arc::new(Gun::for_drones(
            drones,
            spacing,
            limits.safe_distance,
        )))
    }

    fn init(&self, world: &mut World) {
        let mut gun = Entity::new(GUN, self.waypoint(0), Self::gun_sprite(), Motion::Hopping);
        gun.state = 0;
        world.spawn(gun.on_layer(1));
    }

    fn decision(&self, world: &World) -> Option<Decision> {
        (world.tick >= WARM_UP_TICKS && world.tick.is_multiple_of(DECIDE_EVERY)).then(|| Decision {
            options: vec!["wait", "fire"],
            default: 0,
        })
    }

    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        let Some(&id) = world.with_tag(GUN).first() else {
            return;
        };
        if world.tick + 1 < WARM_UP_TICKS {
            return;
        }
        if chosen == Some("fire") && world.with_tag(BULLET).len() < MAX_BULLETS {
            let gun = world.get(id).expect("the gun exists");
            // Out of the apex: the bullet's lower pixel sits just above it.
            let at = gun.position + Vec2::new(1.0, 6.0);
            let bullet = Entity::new(BULLET, at, Self::bullet_sprite(), Motion::Hopping)
                .with_velocity(Vec2::new(0.0, BULLET_SPEED))
                .with_lifetime(BULLET_TICKS)
                .despawn_offscreen();
            world.spawn(bullet);
        }
        let gun = world.get_mut(id).expect("the gun exists");
        gun.state = (gun.state + 1) % WAYPOINTS as i64;
        let next = self.waypoint(gun.state as usize);
        gun.position = next;
    }

    fn key_bindings(&self) -> Vec<KeyBinding> {
        vec![KeyBinding {
            key: "Space",
            option: "fire",
        }]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gun_has_13_pixels_and_21_waypoints_on_the_canvas() {
        let gun = Gun::default();
        assert_eq!(Gun::gun_sprite().pixels.len(), GUN_PIXELS);
        let (w, h) = gun.canvas_size();
        for k in 0..WAYPOINTS {
            let p = gun.waypoint(k);
            assert!(p.x >= 0.0 && p.y >= 0.0, "{k}: {p}");
            assert!(
                p.x + 3.0 <= w as f32 && p.y + 6.0 + 12.0 <= h as f32,
                "{k}: {p}"
            );
        }
        // Consecutive waypoints differ: the gun hops every tick.
        for k in 0..WAYPOINTS {
            assert_ne!(gun.waypoint(k), gun.waypoint(k + 1));
        }
    }

    #[test]
    fn at_most_three_bullets_fly() {
        let gun = Gun::default();
        let (c, r) = gun.canvas_size();
        let mut world = World::new(c, r, 1);
        gun.init(&mut world);
        let mut most = 0;
        for _ in 0..80 {
            let option = gun.decision(&world).map(|_| 1);
            swarmcade::game::step_world(&gun, &mut world, option);
            most = most.max(world.with_tag(BULLET).len());
        }
        assert_eq!(most, MAX_BULLETS);
    }
}

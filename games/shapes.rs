//! `shapes` — the paper's benchmark game (§VII): simple geometric shapes circling on random
//! cyclic paths, spawning smaller shapes (one-pixel bullets) when the player says so. As in the
//! paper, every pixel moves by trajectory tracking, the bullets too (they rise at 0.35 cells a
//! tick, just under a drone's reach): only a bullet's first pixel needs a fresh drone, a hidden
//! one brought next to the shape in time. With `options = 1` there are no decisions and shapes
//! fire at random ticks: the linear show of `swarmcade sequence`.
//!
//! Tree size: one decision every `decide_every` ticks with `options` children, so a buffer of H
//! ticks holds about options^(H / decide_every) leaves: 2 options every 3 ticks over 12 ticks
//! is 16 leaves and about 120 frames. Input latency: at most `decide_every` ticks plus one,
//! unless the press waits for its plan (`--press-wait`).

use glam::Vec2;
use std::f32::consts::TAU;
use std::sync::Arc;
use swarmcade::game::{Decision, Entity, Game, KeyBinding, Motion, Sprite, Tag, World};
use swarmcade::model::Rgb;

/// Cells of canvas each shape circles in.
const LANE: u32 = 10;
/// Bullet life in ticks (about 5 cells of flight).
const BULLET_TICKS: u32 = 14;
/// Bullets a shape may have in flight.
const BULLETS_PER_SHAPE: usize = 1;
/// Pixels a shape with its bullets needs, for sizing the scene to a pixel budget.
const PIXELS_PER_SHAPE: usize = 24;

/// The benchmark game.
#[derive(Clone, Debug)]
pub struct Shapes {
    /// Number of shapes.
    pub shapes: usize,
    /// Options at each decision: 1 means no decisions (random fire), 2 is wait / fire, more
    /// options fire from different groups of shapes.
    pub options: usize,
    /// Ticks between decisions.
    pub decide_every: u64,
    /// Chance per shape per tick of firing when there are no decisions.
    pub random_fire: f32,
}

impl Default for Shapes {
    fn default() -> Shapes {
        Shapes::for_pixels(667, 2, 3)
    }
}

const PALETTE: [Rgb; 6] = [
    Rgb::new(255, 80, 80),
    Rgb::new(80, 255, 120),
    Rgb::new(90, 140, 255),
    Rgb::new(255, 220, 60),
    Rgb::new(230, 90, 255),
    Rgb::new(60, 230, 230),
];

impl Shapes {
    /// A scene whose frames hold about `pixels` pixels at most.
    pub fn for_pixels(pixels: usize, options: usize, decide_every: u64) -> Shapes {
        Shapes {
            shapes: (pixels / PIXELS_PER_SHAPE).max(1),
            options: options.max(1),
            decide_every: decide_every.max(1),
            random_fire: 0.06,
        }
    }

    fn lanes(&self) -> (u32, u32) {
        let columns = ((self.shapes as f32 * 1.8).sqrt().ceil() as u32).max(1);
        let rows = (self.shapes as u32).div_ceil(columns);
        (columns, rows)
    }

    fn shape_sprite(kind: u64, color: Rgb) -> Sprite {
        let rows: &[&str] = match kind % 4 {
            0 => &["#####", "#...#", "#...#", "#...#", "#####"],
            1 => &["..#..", "..#..", "#####", "..#..", "..#.."],
            2 => &["..#..", ".###.", "#####"],
            _ => &[".###.", "#...#", "#...#", "#...#", ".###."],
        };
        Sprite::from_rows(rows, |_| color)
    }

    /// Centre of the lane of shape `i`, in cells.
    fn lane_centre(&self, i: usize) -> Vec2 {
        let (columns, _) = self.lanes();
        let (c, r) = (i as u32 % columns, i as u32 / columns);
        Vec2::new(
            (c * LANE) as f32 + LANE as f32 / 2.0 - 2.0,
            (r * LANE) as f32 + 2.0,
        )
    }

    /// Where shape `i` is at tick `t` on its cycle (phase and radii are kept in its state).
    fn orbit(&self, world: &World, i: usize, state: i64, t: u64) -> Vec2 {
        let _ = world;
        let phase = (state & 0xff) as f32 / 256.0;
        let rx = 1.0 + ((state >> 8) & 0x3) as f32 * 0.5;
        let ry = 1.0 + ((state >> 10) & 0x3) as f32 * 0.5;
        let period = 70.0 + ((state >> 12) & 0x1f) as f32;
        let a = TAU * (phase + t as f32 / period);
        self.lane_centre(i) + Vec2::new(rx * a.cos(), ry * a.sin())
    }

    fn fire(&self, world: &mut World, shape_index: usize) {
        let Some(&id) = world.with_tag(Tag::Enemy).get(shape_index) else {
            return;
        };
        let in_flight = world
            .entities()
            .iter()
            .filter(|e| e.tag == Tag::Bullet && e.state == id.0 as i64)
            .count();
        if in_flight >= BULLETS_PER_SHAPE {
            return;
        }
        let shape = world.get(id).expect("shape exists");
        let (_, top) = shape.bounds();
        let x = (shape.bounds().0.x + shape.bounds().1.x) / 2.0;
        let color = shape.sprite.pixels[0].color;
        let sprite = Arc::new(Sprite::dot(color));
        let mut bullet = Entity::new(
            Tag::Bullet,
            Vec2::new(x.round(), top.y + 1.0),
            sprite,
            Motion::Tracked,
        )
        .with_velocity(Vec2::new(0.0, 0.35))
        .with_lifetime(BULLET_TICKS)
        .despawn_offscreen();
        bullet.state = id.0 as i64;
        world.spawn(bullet);
    }
}

/// The options of a decision: wait, then one fire option per group of shapes.
const LABELS: [&str; 6] = ["wait", "fire", "fire 2", "fire 3", "fire 4", "fire 5"];

impl Game for Shapes {
    fn name(&self) -> &'static str {
        "shapes"
    }

    fn title(&self) -> &'static str {
        "Shapes"
    }

    fn description(&self) -> &'static str {
        "the paper's benchmark: shapes circling on cyclic paths fire bullets on command"
    }

    fn canvas_size(&self) -> (u32, u32) {
        let (columns, rows) = self.lanes();
        (columns * LANE, rows * LANE + 4)
    }

    fn default_drones(&self) -> usize {
        1000
    }

    /// The paper's gameplays size the scene to the swarm: a pixel budget of two thirds of the
    /// drones, as `swarmcade tree` uses.
    fn resized(&self, drones: usize) -> Option<std::sync::Arc<dyn Game>> {
        Some(std::sync::Arc::new(Shapes::for_pixels(
            drones * 2 / 3,
            2,
            3,
        )))
    }

    fn init(&self, world: &mut World) {
        for i in 0..self.shapes {
            let kind = world.random_u64();
            let color = PALETTE[(kind >> 8) as usize % PALETTE.len()];
            let state = (world.random_u64() & 0x1_ffff) as i64;
            let sprite = Arc::new(Self::shape_sprite(kind, color));
            let mut e = Entity::new(Tag::Enemy, Vec2::ZERO, sprite, Motion::Tracked).on_layer(1);
            e.state = state;
            e.position = self.orbit(world, i, state, 0);
            world.spawn(e);
        }
    }

    fn decision(&self, world: &World) -> Option<Decision> {
        if self.options < 2 || !world.tick.is_multiple_of(self.decide_every) {
            return None;
        }
        Some(Decision {
            options: LABELS[..self.options.min(LABELS.len())].to_vec(),
            default: 0,
        })
    }

    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        // "fire N" fires from the N-th group of shapes; "wait" (option 0) fires nothing.
        let option = chosen.and_then(|c| LABELS.iter().position(|&l| l == c));
        let shapes = world.with_tag(Tag::Enemy);
        let t = world.tick;
        for (i, &id) in shapes.iter().enumerate() {
            let state = world.get(id).expect("shape").state;
            let next = self.orbit(world, i, state, t + 1);
            let e = world.get_mut(id).expect("shape");
            e.velocity = next - e.position;
        }
        match option {
            Some(o) if o >= 1 => {
                // Each option fires from its own group of shapes, a quarter of them, rotating
                // with every decision so every shape gets its turn.
                let groups = (self.options - 1) * 4;
                let turn = (t / self.decide_every) as usize;
                let group = (o - 1) * 4 + turn % 4;
                for i in (0..shapes.len()).filter(|i| i % groups == group) {
                    self.fire(world, i);
                }
            }
            Some(_) => {}
            None if self.options < 2 => {
                for i in 0..shapes.len() {
                    if world.random_f32() < self.random_fire {
                        self.fire(world, i);
                    }
                }
            }
            None => {}
        }
    }

    fn key_bindings(&self) -> Vec<KeyBinding> {
        vec![
            KeyBinding {
                key: "Space",
                option: "fire",
            },
            KeyBinding {
                key: "2",
                option: "fire 2",
            },
            KeyBinding {
                key: "3",
                option: "fire 3",
            },
        ]
    }
}

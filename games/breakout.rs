//! `breakout` — a paddle at the bottom, a fast one-pixel ball and a wall of bricks to knock
//! out. The ball moves a whole cell per tick, faster than a drone flies, so it uses pixel
//! hopping; the paddle is slow enough for pixel trajectory tracking. Miss the ball three times
//! and the game is over; clear the wall and a new one is built, a row at a time.
//!
//! Tree size: a decision every 4 ticks with 3 options (stay, left, right), so a 12-tick buffer
//! holds 3³ = 27 leaves and at most about 160 frames. Input latency: at most 5 ticks (0.5 s),
//! unless the press waits for its plan (`--press-wait`).

use glam::Vec2;
use std::sync::Arc;
use swarmcade::game::{
    Decision, Entity, Game, KeyBinding, Motion, Sprite, SpritePixel, Tag, World, step_world,
};
use swarmcade::model::Rgb;

const COLUMNS: u32 = 40;
const ROWS: u32 = 28;
/// Column of the right wall (the left wall is column 0, the top wall the last row).
const RIGHT_WALL: f32 = 26.0;
const TOP_WALL: f32 = ROWS as f32 - 1.0;
const PADDLE_Y: f32 = 1.0;
const PADDLE_WIDTH: i32 = 5;
/// Cells per tick: just under what a drone can carry (0.8 m per tick over 2.12 m cells).
const PADDLE_SPEED: f32 = 0.35;
const DECIDE_EVERY: u64 = 4;
/// Rows per tick the ball moves: 1.06 m per tick, faster than a drone flies, so it hops.
const BALL_SPEED: f32 = 0.5;
/// Ticks the ball waits before a serve.
const SERVE_TICKS: i64 = 10;
const SERVE_AT: Vec2 = Vec2::new(13.0, 3.0);
const LIVES: i64 = 3;
const BRICK_WIDTH: i32 = 3;
const BRICKS_PER_ROW: i32 = 6;
const BRICK_ROWS: i64 = 5;
/// Row of the top row of bricks.
const BRICKS_TOP: f32 = 22.0;

const PADDLE: Tag = Tag::Player;
const BALL: Tag = Tag::Bullet;
const BRICK: Tag = Tag::Enemy;
/// The lives display.
const LIVES_SHOWN: Tag = Tag::Custom(1);

/// The game's own state, kept in the world so every branch of the frame tree has its own.
#[derive(Clone, Debug)]
struct State {
    /// Lives left.
    lives: i64,
    /// Brick rows still to build after the wall was cleared.
    rows_to_build: i64,
}

const ROW_COLORS: [Rgb; 5] = [
    Rgb::new(255, 70, 70),
    Rgb::new(255, 160, 40),
    Rgb::new(250, 230, 60),
    Rgb::new(80, 230, 100),
    Rgb::new(70, 150, 255),
];

/// The breakout game.
#[derive(Clone, Debug, Default)]
pub struct Breakout;

fn lives_sprite(lives: i64) -> Arc<Sprite> {
    let row: String = (0..lives).map(|_| "#.").collect();
    Arc::new(Sprite::from_rows(&[&row], |_| Rgb::new(255, 80, 120)))
}

impl Breakout {
    fn spawn_brick_row(world: &mut World, row: i64) {
        let color = ROW_COLORS[row as usize % ROW_COLORS.len()];
        let sprite = Arc::new(Sprite::rect(BRICK_WIDTH, 1, color));
        for i in 0..BRICKS_PER_ROW {
            let at = Vec2::new(
                2.0 + (i * (BRICK_WIDTH + 1)) as f32,
                BRICKS_TOP - row as f32,
            );
            let mut brick = Entity::new(BRICK, at, sprite.clone(), Motion::Tracked);
            brick.state = BRICK_ROWS - row; // points
            world.spawn(brick);
        }
    }

    fn serve(world: &mut World) {
        let sprite = Arc::new(Sprite::dot(Rgb::WHITE));
        let mut ball = Entity::new(BALL, SERVE_AT, sprite, Motion::Hopping).on_layer(2);
        ball.state = SERVE_TICKS;
        world.spawn(ball);
    }

    /// Knocks out the brick covering `cell`, if any; returns whether there was one.
    fn hit_brick(world: &mut World, cell: Vec2) -> bool {
        let hit = world.entities().iter().find(|e| {
            e.tag == BRICK
                && e.position.y == cell.y
                && cell.x >= e.position.x
                && cell.x < e.position.x + BRICK_WIDTH as f32
        });
        match hit.map(|e| (e.id, e.state)) {
            Some((id, points)) => {
                world.despawn(id);
                world.score += points;
                true
            }
            None => false,
        }
    }

    /// The paddle: keeps the direction chosen at the last decision, stopping at the walls.
    fn move_paddle(world: &mut World, chosen: Option<&str>) {
        let Some(paddle) = world.entities_mut().iter_mut().find(|e| e.tag == PADDLE) else {
            return;
        };
        match chosen {
            Some("left") => paddle.state = -1,
            Some("right") => paddle.state = 1,
            Some(_) => paddle.state = 0,
            None => {}
        }
        let x = paddle.position.x + paddle.state as f32 * PADDLE_SPEED;
        let x = x.clamp(1.0, RIGHT_WALL - PADDLE_WIDTH as f32);
        paddle.velocity = Vec2::new(x - paddle.position.x, 0.0);
    }

    /// The ball: a row every other tick and a column every 1⅓, 2 or 4 ticks (by where it
    /// last met the paddle); it bounces off walls, bricks and the paddle.
    fn move_ball(world: &mut World) {
        let Some(ball) = world.first_tagged(BALL) else {
            return;
        };
        let (id, p, mut v, wait) = (ball.id, ball.position, ball.velocity, ball.state);
        if wait > 0 {
            let vx = if world.random_u64().is_multiple_of(2) {
                -BALL_SPEED
            } else {
                BALL_SPEED
            };
            let ball = world.get_mut(id).expect("ball");
            ball.state -= 1;
            ball.velocity = if wait == 1 {
                Vec2::new(vx, BALL_SPEED)
            } else {
                Vec2::ZERO
            };
            return;
        }
        // Bounces are decided on the cells the ball is shown in.
        let here = p.round();
        let next = |v: Vec2| (p + v).round();
        if next(v).x < 1.0 || next(v).x > RIGHT_WALL - 1.0 {
            v.x = -v.x;
        }
        if next(v).y > TOP_WALL - 1.0 {
            v.y = -v.y;
        }
        let to = next(v);
        let side = to.x != here.x && Self::hit_brick(world, Vec2::new(to.x, here.y));
        let above = to.y != here.y && Self::hit_brick(world, Vec2::new(here.x, to.y));
        if !side && !above && to != here && Self::hit_brick(world, to) {
            v = -v;
        }
        if side {
            v.x = -v.x;
        }
        if above {
            v.y = -v.y;
        }
        if v.y < 0.0 && next(v).y <= PADDLE_Y {
            let paddle = world.first_tagged(PADDLE).expect("paddle");
            let centre = paddle.position.x + paddle.velocity.x + (PADDLE_WIDTH - 1) as f32 / 2.0;
            let offset = next(v).x - centre;
            if offset.abs() <= PADDLE_WIDTH as f32 / 2.0 + 0.5 {
                // The paddle's edges send the ball off at a flat angle, its middle steeply.
                let across = match offset.abs() {
                    a if a > 1.5 => 1.5,
                    a if a > 0.5 => 1.0,
                    _ => 0.5,
                };
                let sign = if offset.abs() < 0.5 {
                    v.x.signum()
                } else {
                    offset.signum()
                };
                v = Vec2::new(sign * across, 1.0) * BALL_SPEED;
            }
        }
        if next(v).y < 0.0 {
            world.despawn(id);
            let state = Self::state_mut(world);
            state.lives -= 1;
            let lives = state.lives;
            if let Some(e) = world
                .entities_mut()
                .iter_mut()
                .find(|e| e.tag == LIVES_SHOWN)
            {
                e.sprite = lives_sprite(lives);
            }
            if lives <= 0 {
                world.game_over = true;
            } else {
                Self::serve(world);
            }
            return;
        }
        world.get_mut(id).expect("ball").velocity = v;
    }

    /// A cleared wall is rebuilt, a row every three ticks (so its drones arrive a few at a
    /// time).
    fn rebuild(world: &mut World) {
        let left = Self::state_mut(world).rows_to_build;
        if left == 0 && world.with_tag(BRICK).is_empty() {
            Self::state_mut(world).rows_to_build = BRICK_ROWS;
        } else if left > 0 && world.tick.is_multiple_of(3) {
            Self::spawn_brick_row(world, BRICK_ROWS - left);
            Self::state_mut(world).rows_to_build = left - 1;
        }
    }

    fn state_mut(world: &mut World) -> &mut State {
        world
            .state_mut::<State>()
            .expect("breakout's state, set by init")
    }

    /// Where the ball will next reach the paddle's row, by playing the world forward.
    fn landing(&self, world: &World) -> Option<f32> {
        let mut w = world.clone();
        for _ in 0..80 {
            let ball = w.first_tagged(BALL)?;
            if ball.velocity.y < 0.0 && ball.position.y.round() <= PADDLE_Y + 1.0 {
                return Some((ball.position + ball.velocity).round().x);
            }
            let option = self.decision(&w).map(|_| 0);
            step_world(self, &mut w, option);
        }
        None
    }
}

impl Game for Breakout {
    fn name(&self) -> &'static str {
        "breakout"
    }

    fn title(&self) -> &'static str {
        "Breakout"
    }

    fn description(&self) -> &'static str {
        "knock out the wall of bricks with a fast ball; don't let it past the paddle"
    }

    fn canvas_size(&self) -> (u32, u32) {
        (COLUMNS, ROWS)
    }

    /// γ ≈ 4.8: the ball needs a fresh drone almost every tick wherever it flies, so hidden
    /// drones must be near everywhere. Measured (`run breakout --ticks 300 --autoplay 1`):
    /// 360 drones held 168 ticks, 540 held 32, 720 none.
    fn default_drones(&self) -> usize {
        720
    }

    fn init(&self, world: &mut World) {
        let color = Rgb::new(60, 70, 140);
        let mut cells: Vec<(i32, i32)> = Vec::new();
        for y in (0..ROWS as i32).step_by(2) {
            cells.extend([(0, y), (RIGHT_WALL as i32, y)]);
        }
        cells.extend(
            (2..RIGHT_WALL as i32)
                .step_by(2)
                .map(|x| (x, TOP_WALL as i32)),
        );
        let pixels = cells
            .into_iter()
            .map(|(dx, dy)| SpritePixel { dx, dy, color });
        let wall = Sprite {
            pixels: pixels.collect(),
        };
        world.spawn(Entity::new(
            Tag::Scenery,
            Vec2::ZERO,
            Arc::new(wall),
            Motion::Tracked,
        ));
        for row in 0..BRICK_ROWS {
            Self::spawn_brick_row(world, row);
        }
        let paddle = Arc::new(Sprite::rect(PADDLE_WIDTH, 1, Rgb::new(200, 220, 255)));
        let at = Vec2::new(11.0, PADDLE_Y);
        world.spawn(Entity::new(PADDLE, at, paddle, Motion::Tracked).on_layer(1));
        Self::serve(world);
        world.show_score(Vec2::new(29.0, ROWS as f32 - 7.0), Rgb::new(250, 250, 250));
        world.spawn(Entity::new(
            LIVES_SHOWN,
            Vec2::new(29.0, ROWS as f32 - 10.0),
            lives_sprite(LIVES),
            Motion::Tracked,
        ));
        world.set_state(State {
            lives: LIVES,
            rows_to_build: 0,
        });
    }

    fn decision(&self, world: &World) -> Option<Decision> {
        world.tick.is_multiple_of(DECIDE_EVERY).then(|| Decision {
            options: vec!["stay", "left", "right"],
            default: 0,
        })
    }

    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        Self::move_paddle(world, chosen);
        Self::move_ball(world);
        Self::rebuild(world);
    }

    fn key_bindings(&self) -> Vec<KeyBinding> {
        vec![
            KeyBinding {
                key: "Left",
                option: "left",
            },
            KeyBinding {
                key: "Right",
                option: "right",
            },
            KeyBinding {
                key: "Down",
                option: "stay",
            },
        ]
    }

    /// Moves the paddle under the place where the ball will come down.
    fn autoplay(&self, world: &World, _decision: &Decision, _roll: u64) -> usize {
        let Some(paddle) = world.first_tagged(PADDLE) else {
            return 0;
        };
        let centre = paddle.position.x + (PADDLE_WIDTH - 1) as f32 / 2.0;
        let target = self.landing(world).unwrap_or(RIGHT_WALL / 2.0);
        let gap = target - centre;
        if gap < -0.7 {
            1
        } else if gap > 0.7 {
            2
        } else {
            0
        }
    }
}

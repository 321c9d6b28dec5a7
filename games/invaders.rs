//! `invaders` — a ship at the bottom moves and fires at a formation of invaders that marches
//! from side to side and steps down at each edge, dropping bombs. Hits explode and score
//! (10, 20 or 30 by row); a bomb costs a life; three lives, and the game is over when they are
//! gone or the invaders reach the ship. A cleared formation is followed by a new one flying in
//! from the top; once few invaders are left the game tells the engine where the next wave
//! will appear (`Game::anticipated`), so hidden drones wait there. The ship, the formation and
//! the falling bombs move by pixel trajectory tracking (they are slower than a drone); the fast
//! one-pixel bullet hops.
//!
//! Tree size: a decision every 6 ticks with 3 options (stay, left, right), and a fourth, fire,
//! while the gun is loaded (one shot in flight at a time, about 14 ticks). A 12-tick buffer
//! spans two decisions, so at most 4 × 4 = 16 leaves and about 120 frames (a decision every 4
//! ticks would give up to 54 leaves and over 300 frames, more than plans in a tick).
//! Input latency: at most 7 ticks (0.7 s), unless the press waits for its plan (`--press-wait`).

use glam::Vec2;
use std::sync::Arc;
use swarmcade::game::{
    Decision, Entity, EntityId, Game, KeyBinding, Motion, Sprite, Tag, World, step_world,
};
use swarmcade::model::Rgb;

const COLUMNS: u32 = 40;
const ROWS: u32 = 32;
const DECIDE_EVERY: u64 = 6;
const SHIP_Y: f32 = 1.0;
const SHIP_WIDTH: f32 = 5.0;
/// Cells per tick: just under what a drone can carry (0.8 m per tick over 2.12 m cells).
const SHIP_SPEED: f32 = 0.35;
const BULLET_SPEED: f32 = 2.0;
/// Cells per tick a bomb falls: slower than a drone flies (like the ship), so one drone
/// carries a bomb all the way down (pixel trajectory tracking). Hopping bombs needed a fresh
/// hidden drone in every cell of their fall, twenty a bomb, and drained the parking below the
/// formation.
const BOMB_SPEED: f32 = 0.35;
const MAX_BOMBS: usize = 2;
const BOMB_CHANCE: f32 = 0.04;
const FORMATION: (usize, usize) = (5, 3);
const SPACING: Vec2 = Vec2::new(6.0, 5.0);
/// Row of the bottom of the formation's top row when a wave is in place.
const FORMATION_TOP: f32 = 22.0;
/// Rows a new wave flies down before it starts marching.
const ENTRY: f32 = 12.0;
const ENTRY_SPEED: f32 = 0.3;
/// Invaders left from which the next wave is anticipated (see [`Game::anticipated`]).
const ANTICIPATE_LEFT: usize = 6;
/// An invader this low has reached the ship.
const LANDED: f32 = SHIP_Y + 3.0;
const LIVES: i64 = 3;
const INVULNERABLE_TICKS: u32 = 15;

const SHIP: Tag = Tag::Player;
const INVADER: Tag = Tag::Enemy;
const BULLET: Tag = Tag::Bullet;
const BOMB: Tag = Tag::Custom(1);
const EXPLOSION: Tag = Tag::Custom(2);
/// The lives display.
const LIVES_SHOWN: Tag = Tag::Custom(3);

/// The game's own state, kept in the world so every branch of the frame tree has its own.
#[derive(Clone, Debug)]
struct State {
    /// Lives left.
    lives: i64,
    /// The formation's marching direction, +1 or -1.
    march: f32,
    /// Ticks left of the formation stepping down.
    drop: u32,
    /// Ticks left of a new wave flying in.
    enter: u32,
    /// Ticks left of the ship's protection after a hit.
    shield: u32,
}

const SHIP_COLOR: Rgb = Rgb::new(80, 255, 120);

/// The invaders game.
#[derive(Clone, Debug, Default)]
pub struct Invaders;

fn ship_sprite(color: Rgb) -> Arc<Sprite> {
    Arc::new(Sprite::from_rows(&["..#..", ".###.", "#####"], |_| color))
}

fn lives_sprite(lives: i64) -> Arc<Sprite> {
    let row: String = (0..lives).map(|_| "#.").collect();
    Arc::new(Sprite::from_rows(&[&row], |_| SHIP_COLOR))
}

/// The invader of formation row `row` (0 is the top) and its points.
fn invader_sprite(row: usize) -> (Arc<Sprite>, i64) {
    let (rows, color, points): (&[&str], Rgb, i64) = match row {
        0 => (
            &["..#..", ".###.", "##.##", ".#.#."],
            Rgb::new(255, 90, 230),
            30,
        ),
        1 => (
            &["#...#", ".###.", "#.#.#", ".#.#."],
            Rgb::new(70, 220, 255),
            20,
        ),
        _ => (
            &[".###.", "#####", "#.#.#", "#...#"],
            Rgb::new(255, 220, 60),
            10,
        ),
    };
    (Arc::new(Sprite::from_rows(rows, |_| color)), points)
}

impl Invaders {
    /// A wave's invaders, `lift` rows above their marching place.
    fn wave(lift: f32) -> Vec<Entity> {
        let (columns, rows) = FORMATION;
        let mut wave = Vec::with_capacity(columns * rows);
        for r in 0..rows {
            let (sprite, points) = invader_sprite(r);
            for c in 0..columns {
                let at = Vec2::new(
                    3.0 + c as f32 * SPACING.x,
                    FORMATION_TOP - r as f32 * SPACING.y + lift,
                );
                let mut invader =
                    Entity::new(INVADER, at, sprite.clone(), Motion::Tracked).with_collider();
                invader.state = points;
                wave.push(invader);
            }
        }
        wave
    }

    fn spawn_wave(world: &mut World, lift: f32) {
        for invader in Self::wave(lift) {
            world.spawn(invader);
        }
    }

    fn gun_loaded(world: &World) -> bool {
        world.first_tagged(BULLET).is_none()
    }

    /// The ship keeps the direction chosen at the last decision (fire keeps it too) and stops
    /// at the edges; fire launches a bullet from its nose.
    fn move_ship(world: &mut World, chosen: Option<&str>) {
        let loaded = Self::gun_loaded(world);
        let Some(ship) = world.entities_mut().iter_mut().find(|e| e.tag == SHIP) else {
            return;
        };
        match chosen {
            Some("stay") => ship.state = 0,
            Some("left") => ship.state = -1,
            Some("right") => ship.state = 1,
            _ => {}
        }
        let x = (ship.position.x + ship.state as f32 * SHIP_SPEED)
            .clamp(0.0, COLUMNS as f32 - SHIP_WIDTH);
        ship.velocity = Vec2::new(x - ship.position.x, 0.0);
        if chosen == Some("fire") && loaded {
            // Spawned one step back: the movement system puts it just above the nose.
            let at = Vec2::new((x + 2.0).round(), SHIP_Y + 3.0 - BULLET_SPEED);
            let sprite = Arc::new(Sprite::dot(Rgb::new(255, 255, 200)));
            let bullet = Entity::new(BULLET, at, sprite, Motion::Hopping)
                .with_velocity(Vec2::new(0.0, BULLET_SPEED))
                .with_collider()
                .despawn_offscreen();
            world.spawn(bullet);
        }
    }

    fn state(world: &World) -> &State {
        world
            .state::<State>()
            .expect("invaders' state, set by init")
    }

    fn state_mut(world: &mut World) -> &mut State {
        world
            .state_mut::<State>()
            .expect("invaders' state, set by init")
    }

    /// The formation marches, steps down at the edges and speeds up as it thins out.
    fn march(world: &mut World) {
        let invaders = world.with_tag(INVADER);
        if invaders.is_empty() {
            if world.with_tag(EXPLOSION).is_empty() {
                Self::spawn_wave(world, ENTRY);
                let state = Self::state_mut(world);
                state.enter = (ENTRY / ENTRY_SPEED).round() as u32;
                state.drop = 0;
            }
            return;
        }
        let (columns, rows) = FORMATION;
        let thinned = 1.0 - invaders.len() as f32 / (columns * rows) as f32;
        let speed = 0.1 + 0.2 * thinned;
        let state = Self::state_mut(world);
        let dir = state.march;
        let velocity = if state.enter > 0 {
            state.enter -= 1;
            Vec2::new(0.0, -ENTRY_SPEED)
        } else if state.drop > 0 {
            state.drop -= 1;
            if state.drop == 0 {
                state.march = -dir;
            }
            Vec2::new(0.0, -0.25)
        } else {
            let bounds = invaders
                .iter()
                .map(|&id| world.get(id).expect("invader").bounds());
            let (lo, hi) = bounds.fold((f32::MAX, f32::MIN), |(lo, hi), (a, b)| {
                (lo.min(a.x), hi.max(b.x))
            });
            if (dir > 0.0 && hi + speed > COLUMNS as f32 - 1.0) || (dir < 0.0 && lo - speed < 0.0) {
                Self::state_mut(world).drop = 3;
                Vec2::new(0.0, -0.25)
            } else {
                Vec2::new(dir * speed, 0.0)
            }
        };
        for id in invaders {
            let invader = world.get_mut(id).expect("invader");
            invader.velocity = velocity;
            if invader.position.y <= LANDED {
                world.game_over = true;
            }
        }
    }

    /// Now and then an invader at the bottom of its column drops a bomb.
    fn drop_bombs(world: &mut World) {
        if world.with_tag(BOMB).len() >= MAX_BOMBS || world.random_f32() >= BOMB_CHANCE {
            return;
        }
        let invaders = world.with_tag(INVADER);
        if invaders.is_empty() {
            return;
        }
        let pick = invaders[world.random_u64() as usize % invaders.len()];
        let x = world.get(pick).expect("invader").position.x;
        // The lowest invader in that column drops it.
        let Some(bomber) = world
            .entities()
            .iter()
            .filter(|e| e.tag == INVADER && (e.position.x - x).abs() < 1.0)
            .min_by(|a, b| a.position.y.total_cmp(&b.position.y))
        else {
            return;
        };
        let at = Vec2::new(
            (bomber.position.x + 2.0).round(),
            bomber.position.y.round() - 1.0,
        );
        let sprite = Arc::new(Sprite::dot(Rgb::new(255, 60, 40)));
        let bomb = Entity::new(BOMB, at, sprite, Motion::Tracked)
            .with_velocity(Vec2::new(0.0, -BOMB_SPEED))
            .with_collider()
            .despawn_offscreen();
        world.spawn(bomb);
    }

    fn explode(world: &mut World, id: EntityId) {
        let sprite = Arc::new(Sprite::from_rows(
            &["#.#.#", ".#.#.", "#...#", "..#.."],
            |_| Rgb::new(255, 140, 30),
        ));
        let Some(e) = world.get_mut(id) else {
            return;
        };
        let points = e.state;
        e.tag = EXPLOSION;
        e.sprite = sprite;
        e.velocity = Vec2::ZERO;
        e.collider = false;
        e.lifetime = Some(3);
        world.score += points;
    }

    fn hurt_ship(world: &mut World) {
        let state = Self::state_mut(world);
        if state.shield > 0 {
            return;
        }
        state.lives -= 1;
        state.shield = INVULNERABLE_TICKS;
        let lives = state.lives;
        if let Some(e) = world
            .entities_mut()
            .iter_mut()
            .find(|e| e.tag == LIVES_SHOWN)
        {
            e.sprite = lives_sprite(lives);
        }
        if let Some(ship) = world.entities_mut().iter_mut().find(|e| e.tag == SHIP) {
            ship.sprite = ship_sprite(Rgb::new(90, 90, 90));
        }
        if lives <= 0 {
            world.game_over = true;
        }
    }

    /// Whether choosing `option` now (and staying after) costs a life within `ticks` ticks.
    fn loses_life(&self, world: &World, option: usize, ticks: u32) -> bool {
        let mut w = world.clone();
        let lives = Self::state(world).lives;
        let mut choice = Some(option);
        for _ in 0..ticks {
            let option = self.decision(&w).map(|_| choice.take().unwrap_or(0));
            step_world(self, &mut w, option);
            if Self::state(&w).lives < lives || w.game_over {
                return true;
            }
        }
        false
    }

    fn shield(world: &mut World) {
        let state = Self::state_mut(world);
        if state.shield > 0 {
            state.shield -= 1;
            if state.shield == 0
                && let Some(ship) = world.entities_mut().iter_mut().find(|e| e.tag == SHIP)
            {
                ship.sprite = ship_sprite(SHIP_COLOR);
            }
        }
    }
}

impl Game for Invaders {
    fn name(&self) -> &'static str {
        "invaders"
    }

    fn title(&self) -> &'static str {
        "Sky Invaders"
    }

    fn description(&self) -> &'static str {
        "shoot the marching invaders before they land; dodge their bombs"
    }

    fn canvas_size(&self) -> (u32, u32) {
        (COLUMNS, ROWS)
    }

    fn default_drones(&self) -> usize {
        450
    }

    fn init(&self, world: &mut World) {
        let at = Vec2::new((COLUMNS as f32 - SHIP_WIDTH) / 2.0, SHIP_Y);
        world.spawn(
            Entity::new(SHIP, at, ship_sprite(SHIP_COLOR), Motion::Tracked)
                .with_collider()
                .on_layer(1),
        );
        Self::spawn_wave(world, 0.0);
        world.show_score(Vec2::new(1.0, ROWS as f32 - 6.0), Rgb::new(250, 250, 250));
        let at = Vec2::new(COLUMNS as f32 - 7.0, ROWS as f32 - 2.0);
        world.spawn(Entity::new(
            LIVES_SHOWN,
            at,
            lives_sprite(LIVES),
            Motion::Tracked,
        ));
        world.set_state(State {
            lives: LIVES,
            march: 1.0,
            drop: 0,
            enter: 0,
            shield: 0,
        });
    }

    fn decision(&self, world: &World) -> Option<Decision> {
        if !world.tick.is_multiple_of(DECIDE_EVERY) {
            return None;
        }
        let mut options = vec!["stay", "left", "right"];
        if Self::gun_loaded(world) {
            options.push("fire");
        }
        Some(Decision {
            options,
            default: 0,
        })
    }

    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        Self::shield(world);
        Self::move_ship(world, chosen);
        Self::march(world);
        Self::drop_bombs(world);
    }

    /// The next wave, as it will first show, once no more than [`ANTICIPATE_LEFT`] invaders
    /// of this one are left: it appears whole, a hundred pixels at once, a second after the
    /// last invader falls.
    fn anticipated(&self, world: &World) -> Vec<Entity> {
        if world.game_over || world.with_tag(INVADER).len() > ANTICIPATE_LEFT {
            return Vec::new();
        }
        Self::wave(ENTRY)
    }

    fn on_collision(&self, world: &mut World, a: EntityId, b: EntityId) {
        let tag = |id| world.get(id).map(|e| e.tag);
        let (ta, tb) = (tag(a), tag(b));
        let pair = |x: Tag, y: Tag| {
            if ta == Some(x) && tb == Some(y) {
                Some((a, b))
            } else if ta == Some(y) && tb == Some(x) {
                Some((b, a))
            } else {
                None
            }
        };
        if let Some((bullet, invader)) = pair(BULLET, INVADER) {
            world.despawn(bullet);
            Self::explode(world, invader);
        } else if let Some((bullet, bomb)) = pair(BULLET, BOMB) {
            world.despawn(bullet);
            world.despawn(bomb);
        } else if let Some((_, bomb)) = pair(SHIP, BOMB) {
            world.despawn(bomb);
            Self::hurt_ship(world);
        } else if pair(SHIP, INVADER).is_some() {
            world.game_over = true;
        }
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
            KeyBinding {
                key: "Space",
                option: "fire",
            },
        ]
    }

    /// Lines up under the invader the bullet can reach soonest and fires when lined up,
    /// unless playing the world forward shows that this would run into a bomb.
    fn autoplay(&self, world: &World, decision: &Decision, _roll: u64) -> usize {
        let Some(ship) = world.first_tagged(SHIP) else {
            return 0;
        };
        let centre = ship.position.x + SHIP_WIDTH / 2.0 - 0.5;
        let aim = world
            .entities()
            .iter()
            .filter(|e| e.tag == INVADER)
            .map(|e| {
                let flight = (e.position.y - LANDED) / BULLET_SPEED;
                e.position.x + 2.0 + e.velocity.x * flight
            })
            .min_by(|a, b| (a - centre).abs().total_cmp(&(b - centre).abs()));
        let gap = aim.map_or(0.0, |aim| aim - centre);
        let wanted = if gap.abs() <= 1.5 && decision.options.contains(&"fire") {
            3
        } else if gap < -1.0 {
            1
        } else if gap > 1.0 {
            2
        } else {
            0
        };
        let safe = |option: usize| !self.loses_life(world, option, 2 * DECIDE_EVERY as u32 + 2);
        if safe(wanted) {
            return wanted;
        }
        [0, 1, 2].into_iter().find(|&o| safe(o)).unwrap_or(wanted)
    }
}

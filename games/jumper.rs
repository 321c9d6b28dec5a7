//! `jumper` — the scene of the paper's Fig. 1: a character runs along platforms and jumps to
//! hit a bonus brick, which pops a coin. The level scrolls past (pixel trajectory tracking:
//! the drones of platforms, bricks and goombas glide left) over a floor that stands still with
//! only its pits moving; the character keeps its column and jumps, faster than a drone flies,
//! by pixel hopping, always within the same few cells, so the hidden drones that serve one
//! jump serve them all. Jump over pits and goombas (or stomp on them); each coin
//! and each stomp scores a point. Three lives; a life lost gives a few seconds of floating.
//!
//! Tree size: while the character stands on something there is a decision every tick (run or
//! jump); a jump lasts about 20 ticks without decisions. A 12-tick buffer therefore holds one
//! running path with a jump branching off at every tick: 13 leaves and about 110 frames. Jump
//! is only offered when it changes something (under a low ledge the character would only bump
//! its head: offering that every tick doubled the tree each tick, to thousands of frames).
//! Input latency: at most 2 ticks (0.2 s), unless the press waits for its plan (`--press-wait`).

use glam::Vec2;
use std::sync::Arc;
use swarmcade::game::{
    Decision, Entity, EntityId, Game, KeyBinding, Motion, Sprite, Tag, World, step_world,
};
use swarmcade::model::Rgb;

const COLUMNS: u32 = 48;
const ROWS: u32 = 24;
/// The character's column (its left edge).
const HERO_X: f32 = 8.0;
const HERO_HEIGHT: f32 = 4.0;
/// Cells per tick the level scrolls left (slower than a drone flies, so it is tracked).
const SCROLL: f32 = 0.25;
const JUMP_SPEED: f32 = 1.0;
const GRAVITY: f32 = 0.1;
const MAX_FALL: f32 = 1.0;
/// Height of the bottom of bonus bricks.
const BRICK_Y: f32 = 7.0;
/// Height of raised platforms.
const LEDGE_Y: f32 = 5.0;
const CHUNK: f32 = 14.0;
const PIT: f32 = 3.0;
const LIVES: i64 = 3;
const SHIELD_TICKS: u32 = 30;
/// Ticks of running before the first jump may be chosen, so the opening plan needs no jump.
const GET_SET: u64 = 5;

const HERO: Tag = Tag::Player;
const GROUND: Tag = Tag::Scenery;
const LEDGE: Tag = Tag::Custom(1);
/// A bonus brick; `state` 1 once its coin is out.
const BRICK: Tag = Tag::Pickup;
const GOOMBA: Tag = Tag::Enemy;
const COIN: Tag = Tag::Custom(2);
const SQUASHED: Tag = Tag::Custom(3);
/// The lives display.
const LIVES_SHOWN: Tag = Tag::Custom(4);
/// The bottom row as drawn (the ground itself is invisible).
const FLOOR: Tag = Tag::Custom(5);
const FLOOR_COLOR: Rgb = Rgb::new(190, 100, 40);

const HERO_COLORS: [Rgb; 3] = [
    Rgb::new(255, 60, 40),
    Rgb::new(255, 200, 150),
    Rgb::new(60, 90, 255),
];
const BRICK_GOLD: Rgb = Rgb::new(255, 190, 30);
const BRICK_USED: Rgb = Rgb::new(120, 70, 30);

/// The jumper game.
#[derive(Clone, Debug, Default)]
pub struct Jumper;

/// The game's own state, kept in the world so every branch of the frame tree has its own.
#[derive(Clone, Debug)]
struct State {
    /// Lives left.
    lives: i64,
    /// Ticks of floating left after a life is lost.
    shield: u32,
}

fn state(world: &World) -> &State {
    world.state::<State>().expect("jumper's state, set by init")
}

fn state_mut(world: &mut World) -> &mut State {
    world
        .state_mut::<State>()
        .expect("jumper's state, set by init")
}

/// Cap, face, shirt and legs; grey while floating after a lost life.
fn hero_sprite(ghost: bool) -> Arc<Sprite> {
    Arc::new(Sprite::from_rows(
        &[".r.", "sss", "rrr", "b.b"],
        |c| match (ghost, c) {
            (true, _) => Rgb::new(110, 110, 130),
            (_, 'r') => HERO_COLORS[0],
            (_, 's') => HERO_COLORS[1],
            _ => HERO_COLORS[2],
        },
    ))
}

fn lives_sprite(lives: i64) -> Arc<Sprite> {
    let row: String = (0..lives).map(|_| "#.").collect();
    Arc::new(Sprite::from_rows(&[&row], |_| HERO_COLORS[0]))
}

fn brick_sprite(color: Rgb) -> Arc<Sprite> {
    Arc::new(Sprite::rect(2, 2, color))
}

/// Whether a solid's cells `lo.x..=hi.x` are under the character's feet.
fn under_feet(lo: Vec2, hi: Vec2) -> bool {
    lo.x <= HERO_X + 2.0 && hi.x >= HERO_X
}

impl Jumper {
    fn scenery(world: &mut World, tag: Tag, at: Vec2, sprite: Arc<Sprite>) -> EntityId {
        let e =
            Entity::new(tag, at, sprite, Motion::Tracked).with_velocity(Vec2::new(-SCROLL, 0.0));
        world.spawn(e)
    }

    /// A stretch of ground: it scrolls with the level and holds the character up, but is not
    /// drawn itself (its pixels are dark): the floor shows it (see [`Jumper::paint_floor`]).
    fn ground(world: &mut World, x: f32, length: usize) {
        let sprite = Sprite::rect(length as i32, 1, Rgb::new(0, 0, 0));
        Self::scenery(world, GROUND, Vec2::new(x, 0.0), Arc::new(sprite));
    }

    /// The floor: one pixel per column of the bottom row, lit where ground is under it, dark
    /// over pits. It stands still while the ground scrolls, so only the cells at the edges of
    /// pits change. A scrolling floor needed a fresh drone for every cell coming in at the
    /// right edge and freed one at the left edge, a hundred metres away: the hidden drones
    /// at the right ran out within seconds and the game held most of the time.
    fn paint_floor(world: &mut World) {
        let covered: Vec<(f32, f32)> = world
            .entities()
            .iter()
            .filter(|e| e.tag == GROUND)
            .map(|e| {
                let (lo, hi) = e.bounds();
                (lo.x.round(), hi.x.round())
            })
            .collect();
        let Some(floor) = world.first_tagged_mut(FLOOR) else {
            return;
        };
        let sprite = Arc::make_mut(&mut floor.sprite);
        for (column, pixel) in sprite.pixels.iter_mut().enumerate() {
            let x = column as f32;
            let ground = covered.iter().any(|&(lo, hi)| lo <= x && x <= hi);
            pixel.color = if ground {
                FLOOR_COLOR
            } else {
                Rgb::new(0, 0, 0)
            };
        }
    }

    fn goomba(world: &mut World, x: f32) {
        let sprite = Sprite::from_rows(&[".#.", "###"], |_| Rgb::new(170, 90, 255));
        let id = Self::scenery(world, GOOMBA, Vec2::new(x, 1.0), Arc::new(sprite));
        world.get_mut(id).expect("goomba").collider = true;
    }

    /// The next stretch of level, starting at `x`: ground, maybe a pit before it, and on it
    /// maybe a goomba, a bonus brick or a raised platform (offsets from the ground's start).
    fn spawn_chunk(world: &mut World, x: f32) {
        let (pit, goomba, brick, ledge) = match world.random_u64() % 8 {
            0 => (false, None, None, None),
            1 => (true, None, None, None),
            2 => (false, Some(8.0), None, None),
            3 => (false, None, Some(6.0), None),
            4 => (false, None, None, Some(4.0)),
            5 => (true, Some(9.0), None, None),
            6 => (false, Some(10.0), Some(3.0), None),
            _ => (true, None, Some(5.0), None),
        };
        let x = if pit { x + PIT } else { x };
        Self::ground(world, x, CHUNK as usize);
        if let Some(dx) = goomba {
            Self::goomba(world, x + dx);
        }
        if let Some(dx) = brick {
            Self::scenery(
                world,
                BRICK,
                Vec2::new(x + dx, BRICK_Y),
                brick_sprite(BRICK_GOLD),
            );
        }
        if let Some(dx) = ledge {
            let sprite = Arc::new(Sprite::rect(7, 1, Rgb::new(60, 200, 90)));
            Self::scenery(world, LEDGE, Vec2::new(x + dx, LEDGE_Y), sprite);
        }
    }

    /// Keeps the level built a little past the right edge of the canvas (where it is not
    /// shown yet) and clears away what has scrolled off the left edge.
    fn extend_level(world: &mut World) {
        let gone: Vec<EntityId> = world
            .entities()
            .iter()
            .filter(|e| e.velocity.x == -SCROLL && e.bounds().1.x < -1.0)
            .map(|e| e.id)
            .collect();
        for id in gone {
            world.despawn(id);
        }
        let end = world
            .entities()
            .iter()
            .filter(|e| e.tag == GROUND)
            .map(|e| e.bounds().1.x)
            .fold(f32::MIN, f32::max);
        if end < COLUMNS as f32 + 2.0 {
            Self::spawn_chunk(world, end + 1.0);
        }
    }

    /// `(bottom, top, id, tag)` of every solid under or over the character, where it will be
    /// after this tick's scroll; while floating, the ground line everywhere too.
    fn solids(world: &World) -> Vec<(f32, f32, Option<EntityId>, Tag)> {
        let mut solids: Vec<_> = world
            .entities()
            .iter()
            .filter(|e| matches!(e.tag, GROUND | LEDGE | BRICK))
            .filter_map(|e| {
                let (lo, hi) = e.bounds();
                let step = Vec2::new(e.velocity.x, 0.0);
                under_feet(lo + step, hi + step).then_some((lo.y, hi.y, Some(e.id), e.tag))
            })
            .collect();
        if state(world).shield > 0 {
            solids.push((0.0, 0.0, None, GROUND));
        }
        solids
    }

    fn standing(world: &World) -> bool {
        let Some(hero) = world.first_tagged(HERO) else {
            return false;
        };
        let y = hero.position.y;
        Self::solids(world)
            .iter()
            .any(|&(_, top, _, _)| (y - (top + 1.0)).abs() < 1e-3)
    }

    /// Whether jumping now differs from running on: under a low ledge or a used brick the hero
    /// only bumps its head, and offering that choice every tick would double the frame tree
    /// each tick for nothing.
    fn jump_matters(world: &World) -> bool {
        let outcome = |option| {
            let mut w = world.clone();
            Self::shield(&mut w);
            Self::move_hero(&mut w, Some(option));
            let hero = w.first_tagged(HERO).map(|h| h.velocity);
            (hero, w.score)
        };
        outcome("jump") != outcome("run")
    }

    /// Jumping, falling, landing on solids and bumping into them from below.
    fn move_hero(world: &mut World, chosen: Option<&str>) {
        let standing = Self::standing(world);
        let solids = Self::solids(world);
        let hero = world.first_tagged(HERO).expect("hero");
        let (id, y) = (hero.id, hero.position.y);
        let vy = if standing {
            if chosen == Some("jump") {
                JUMP_SPEED
            } else {
                0.0
            }
        } else {
            (hero.velocity.y - GRAVITY).max(-MAX_FALL)
        };
        let mut next = y + vy;
        let mut bumped = None;
        if vy > 0.0 {
            let head = y + HERO_HEIGHT - 1.0;
            for &(bottom, _, solid, tag) in &solids {
                if head < bottom && next > bottom - HERO_HEIGHT {
                    next = bottom - HERO_HEIGHT;
                    bumped = solid.filter(|_| tag == BRICK);
                }
            }
        } else {
            for &(_, top, _, _) in &solids {
                if y >= top + 1.0 - 1e-3 && next < top + 1.0 {
                    next = top + 1.0;
                }
            }
        }
        world.get_mut(id).expect("hero").velocity = Vec2::new(0.0, next - y);
        if let Some(brick) = bumped {
            Self::pop_coin(world, brick);
        }
        if next < -HERO_HEIGHT {
            // Fell into a pit: back on the ground line, floating for a while.
            Self::lose_life(world);
            world.get_mut(id).expect("hero").velocity = Vec2::new(0.0, 1.0 - y);
        }
    }

    fn pop_coin(world: &mut World, brick: EntityId) {
        let Some(e) = world.get_mut(brick) else {
            return;
        };
        if e.state != 0 {
            return;
        }
        e.state = 1;
        e.sprite = brick_sprite(BRICK_USED);
        let at = e.position + Vec2::new(0.5, 2.0);
        let sprite = Arc::new(Sprite::from_rows(&["#", "#"], |_| Rgb::new(255, 240, 80)));
        let coin = Entity::new(COIN, at, sprite, Motion::Hopping)
            .with_velocity(Vec2::new(-SCROLL, 1.0))
            .with_lifetime(5);
        world.spawn(coin);
        world.score += 1;
    }

    fn lose_life(world: &mut World) {
        let state = state_mut(world);
        if state.shield > 0 {
            return;
        }
        state.lives -= 1;
        state.shield = SHIELD_TICKS;
        let lives = state.lives;
        if let Some(e) = world
            .entities_mut()
            .iter_mut()
            .find(|e| e.tag == LIVES_SHOWN)
        {
            e.sprite = lives_sprite(lives);
        }
        if let Some(hero) = world.entities_mut().iter_mut().find(|e| e.tag == HERO) {
            hero.sprite = hero_sprite(true);
        }
        if lives <= 0 {
            world.game_over = true;
        }
    }

    fn shield(world: &mut World) {
        let state = state_mut(world);
        if state.shield > 0 {
            state.shield -= 1;
            if state.shield == 0
                && let Some(hero) = world.entities_mut().iter_mut().find(|e| e.tag == HERO)
            {
                hero.sprite = hero_sprite(false);
            }
        }
    }

    /// Plays `first` at the next decision and runs after it for `ticks` ticks: the points
    /// gained and whether a life was lost.
    fn outcome(&self, world: &World, first: usize, ticks: u32) -> (i64, bool) {
        let mut w = world.clone();
        let lives = state(world).lives;
        let mut choice = Some(first);
        for _ in 0..ticks {
            let option = self.decision(&w).map(|_| choice.take().unwrap_or(0));
            step_world(self, &mut w, option);
            if state(&w).lives < lives {
                return (w.score - world.score, true);
            }
        }
        (w.score - world.score, false)
    }
}

impl Game for Jumper {
    fn name(&self) -> &'static str {
        "jumper"
    }

    fn title(&self) -> &'static str {
        "Sky Jumper"
    }

    fn description(&self) -> &'static str {
        "run along the platforms, jump the pits and goombas, bump the bricks for coins"
    }

    fn canvas_size(&self) -> (u32, u32) {
        (COLUMNS, ROWS)
    }

    fn default_drones(&self) -> usize {
        // About 4.6 × the most pixels a frame shows: the character's jumps need a block of
        // hidden drones waiting above it in every branch, and with 190 (2.3 ×) the swarm held
        // for over half of a 300-tick run.
        400
    }

    fn init(&self, world: &mut World) {
        Self::ground(world, 0.0, COLUMNS as usize);
        let floor = Sprite::rect(COLUMNS as i32, 1, FLOOR_COLOR);
        world.spawn(Entity::new(
            FLOOR,
            Vec2::ZERO,
            Arc::new(floor),
            Motion::Tracked,
        ));
        Self::scenery(
            world,
            BRICK,
            Vec2::new(24.0, BRICK_Y),
            brick_sprite(BRICK_GOLD),
        );
        let hero = Entity::new(
            HERO,
            Vec2::new(HERO_X, 1.0),
            hero_sprite(false),
            Motion::Hopping,
        );
        world.spawn(hero.with_collider().on_layer(2));
        world.show_score(Vec2::new(1.0, ROWS as f32 - 6.0), Rgb::new(255, 240, 80));
        let at = Vec2::new(COLUMNS as f32 - 7.0, ROWS as f32 - 2.0);
        world.spawn(Entity::new(
            LIVES_SHOWN,
            at,
            lives_sprite(LIVES),
            Motion::Tracked,
        ));
        world.set_state(State {
            lives: LIVES,
            shield: 0,
        });
    }

    fn decision(&self, world: &World) -> Option<Decision> {
        let open = world.tick >= GET_SET && Self::standing(world) && Self::jump_matters(world);
        open.then(|| Decision {
            options: vec!["run", "jump"],
            default: 0,
        })
    }

    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        Self::shield(world);
        Self::move_hero(world, chosen);
        Self::extend_level(world);
        Self::paint_floor(world);
    }

    fn on_collision(&self, world: &mut World, a: EntityId, b: EntityId) {
        let (Some(ea), Some(eb)) = (world.get(a), world.get(b)) else {
            return;
        };
        let (hero, goomba) = match (ea.tag, eb.tag) {
            (HERO, GOOMBA) => (ea, eb),
            (GOOMBA, HERO) => (eb, ea),
            _ => return,
        };
        let (goomba_id, hero_id) = (goomba.id, hero.id);
        let stomp = hero.velocity.y < 0.0 && hero.position.y >= goomba.position.y + 1.0;
        if stomp {
            let e = world.get_mut(goomba_id).expect("goomba");
            e.tag = SQUASHED;
            e.collider = false;
            e.lifetime = Some(4);
            e.sprite = Arc::new(Sprite::rect(3, 1, Rgb::new(120, 60, 180)));
            // Bounce off it.
            world.get_mut(hero_id).expect("hero").velocity.y = 0.6;
            world.score += 1;
        } else {
            Self::lose_life(world);
        }
    }

    fn key_bindings(&self) -> Vec<KeyBinding> {
        vec![
            KeyBinding {
                key: "Space",
                option: "jump",
            },
            KeyBinding {
                key: "Up",
                option: "jump",
            },
            KeyBinding {
                key: "Right",
                option: "run",
            },
        ]
    }

    /// Looks ahead: jumps when running on would cost a life and jumping now would not, or
    /// when jumping now reaches a coin safely.
    fn autoplay(&self, world: &World, _decision: &Decision, _roll: u64) -> usize {
        let (run_points, run_hurts) = self.outcome(world, 0, 14);
        let (jump_points, jump_hurts) = self.outcome(world, 1, 26);
        let jump = !jump_hurts && (run_hurts || jump_points > run_points);
        usize::from(jump)
    }
}

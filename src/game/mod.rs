//! The game authoring API. A game is plain Rust: it implements [`Game`] — an initial
//! [`World`], the options a player has at a decision tick, one fixed-step update given the
//! chosen option, key bindings and a title — and the engine ([`crate::controller`]) does the
//! rest: it branches the world for every option the player may still take, rasterises each
//! branch onto the [`SkyCanvas`] as frames, derives the pixel tracking specifications from
//! sprites that move smoothly, and plans the swarm.
//!
//! The [`World`] is an ECS-like store: entities with optional components (position, velocity,
//! sprite, motion kind, lifetime, collider, tag) and systems run in a fixed order each tick
//! (game update — input and spawning —, movement, collisions, despawn, score). It is
//! deterministic and cheap to clone (sprites are shared), so the engine can branch it freely.

mod canvas;
mod sprite;
mod world;

pub use canvas::{CanvasConfig, SkyCanvas};
pub use sprite::{Sprite, SpriteError, SpritePixel};
pub use world::{Entity, EntityId, Motion, Tag, World};

/// The options a player has at a decision tick.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Decision {
    /// Option labels, e.g. `["stay", "left", "right"]`; the frame tree branches on each.
    pub options: Vec<&'static str>,
    /// Index of the option taken when the player chooses none.
    pub default: usize,
}

/// A key that chooses an option.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct KeyBinding {
    /// Key name as the window reports it: `"Left"`, `"Right"`, `"Up"`, `"Down"`, `"Space"`,
    /// `"Enter"`, a letter `"A"`–`"Z"` or a digit.
    pub key: &'static str,
    /// The option label it chooses.
    pub option: &'static str,
}

/// A game the engine can run. Implementations are deterministic: the same seed and the same
/// options give the same worlds.
pub trait Game: Send + Sync {
    /// Short name used on the command line (`swarmcade run NAME`).
    fn name(&self) -> &'static str;
    /// Title shown to players.
    fn title(&self) -> &'static str;
    /// One line describing the game.
    fn description(&self) -> &'static str;
    /// Size of the sky canvas in pixels (columns, rows).
    fn canvas_size(&self) -> (u32, u32);
    /// Drones the game is meant to be flown with by default.
    fn default_drones(&self) -> usize;
    /// Builds the initial world.
    fn init(&self, world: &mut World);
    /// The options the player has at this world's tick, or `None` when there is no decision.
    fn decision(&self, world: &World) -> Option<Decision>;
    /// Advances the game logic one tick. `chosen` is the option chosen (one of the labels
    /// [`Game::decision`] offered for this world) when this tick was a decision tick, `None`
    /// otherwise. Runs before movement, collisions and despawn.
    fn update(&self, world: &mut World, chosen: Option<&'static str>);
    /// Called by the collision system for every pair of overlapping entities with colliders.
    fn on_collision(&self, _world: &mut World, _a: EntityId, _b: EntityId) {}
    /// Keys and the options they choose.
    fn key_bindings(&self) -> Vec<KeyBinding>;
    /// The autoplay bot's choice at a decision; defaults to a uniformly random option. The
    /// engine also rehearses the game with it before the show to find where hidden drones will
    /// be wanted, so a bot that plays as a player would (keeping the ball in play, shooting
    /// the invaders) parks them where a game in progress needs them.
    fn autoplay(&self, _world: &World, decision: &Decision, roll: u64) -> usize {
        (roll % decision.options.len().max(1) as u64) as usize
    }
    /// Entities the game expects to show soon that the frame tree cannot foresee yet, because
    /// they wait on something the player has still to do — the next wave, once the last
    /// invaders of this one are nearly down. Where they are drawn, the engine keeps hidden
    /// drones waiting (for their pixels off the canvas, at the edge where they will come in),
    /// so that a whole sprite appearing at once finds its drones a step away;
    /// the frame tree sees a second ahead, and fetching a hundred drones from across the sky
    /// takes longer. Asked every few ticks of the world at the end of the planned frames;
    /// the default: nothing anticipated.
    fn anticipated(&self, _world: &World) -> Vec<Entity> {
        Vec::new()
    }
    /// This game with its scene sized for a swarm of `drones`, where the scene scales (the
    /// command line's `--drones N` asks for it); `None`, the default: one scene, flown with
    /// whatever swarm is given.
    fn resized(&self, _drones: usize) -> Option<std::sync::Arc<dyn Game>> {
        None
    }
}

/// Advances `world` one tick: the game's update, then the systems in their fixed order.
/// `option` is the index of the chosen option of this world's [`Game::decision`]; the game's
/// `update` gets the option itself.
pub fn step_world(game: &dyn Game, world: &mut World, option: Option<usize>) {
    let chosen = option.and_then(|i| game.decision(world)?.options.get(i).copied());
    game.update(world, chosen);
    world.run_movement();
    for (a, b) in world.collisions() {
        if world.get(a).is_some() && world.get(b).is_some() {
            game.on_collision(world, a, b);
        }
    }
    world.run_despawn();
    world.run_score_display();
    world.tick += 1;
}

/// Plays the game's autoplay bot on the bare world — no frame tree, no planning, no drones —
/// for up to `ticks` ticks from [`Game::init`] with `seed`, stopping at game over: the quick
/// check of a game's rules and its bot (the bot's roll is the tick). Returns the last world.
pub fn bot_plays(game: &dyn Game, seed: u64, ticks: u64) -> World {
    bot_plays_watched(game, seed, ticks, |_| {})
}

/// [`bot_plays`], showing `watch` the world after [`Game::init`] and after every tick.
pub fn bot_plays_watched(
    game: &dyn Game,
    seed: u64,
    ticks: u64,
    mut watch: impl FnMut(&World),
) -> World {
    let (columns, rows) = game.canvas_size();
    let mut world = World::new(columns, rows, seed);
    game.init(&mut world);
    watch(&world);
    for _ in 0..ticks {
        if world.game_over {
            break;
        }
        let option = game
            .decision(&world)
            .map(|d| game.autoplay(&world, &d, world.tick));
        step_world(game, &mut world, option);
        watch(&world);
    }
    world
}

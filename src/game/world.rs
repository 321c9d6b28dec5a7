use super::sprite::Sprite;
use crate::model::Rgb;
use glam::Vec2;
use std::any::Any;
use std::fmt;
use std::sync::Arc;

/// A game's own typed state, boxed in the world: cloned with it, so it branches with it.
trait StateSlot: Send + Sync {
    fn clone_box(&self) -> Box<dyn StateSlot>;
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn debug(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result;
}

impl<T: Any + Clone + Send + Sync + fmt::Debug> StateSlot for T {
    fn clone_box(&self) -> Box<dyn StateSlot> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn debug(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// The boxed state, cloneable and printable.
struct GameStateBox(Box<dyn StateSlot>);

impl Clone for GameStateBox {
    fn clone(&self) -> GameStateBox {
        GameStateBox(self.0.clone_box())
    }
}

impl fmt::Debug for GameStateBox {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.debug(f)
    }
}

/// Handle of an entity; never reused within a world.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EntityId(pub u32);

/// How an entity's sprite moves on the display.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Motion {
    /// Pixel trajectory tracking: the same drones carry the sprite, lit, along its motion.
    /// Only for sprites slower than a drone (≤ max speed × tick per tick).
    Tracked,
    /// Pixel hopping: each tick other drones, already waiting there, show the sprite at its
    /// new (grid-snapped) place. For anything fast: bullets, balls, jumps.
    Hopping,
}

/// What an entity is, for the game's rules.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Tag {
    /// The player's character.
    Player,
    /// An opponent.
    Enemy,
    /// A projectile.
    Bullet,
    /// Something to collect.
    Pickup,
    /// Walls, platforms, decoration.
    Scenery,
    /// The score display.
    Score,
    /// Anything else, numbered by the game.
    Custom(u16),
}

/// An entity and its components.
#[derive(Clone, Debug)]
pub struct Entity {
    /// Its handle.
    pub id: EntityId,
    /// What it is.
    pub tag: Tag,
    /// Position of the sprite's (0, 0) cell in canvas cells (x right, y up); may be fractional.
    pub position: Vec2,
    /// Cells per tick, applied by the movement system.
    pub velocity: Vec2,
    /// What it looks like (shared between branches of the world).
    pub sprite: Arc<Sprite>,
    /// How its pixels move.
    pub motion: Motion,
    /// Ticks left to live; removed when it reaches zero.
    pub lifetime: Option<u32>,
    /// Whether it takes part in collisions (its sprite's bounding box).
    pub collider: bool,
    /// Removed by the despawn system once its sprite leaves the canvas entirely.
    pub despawn_offscreen: bool,
    /// Draw order: higher layers win where pixels would overlap.
    pub layer: i32,
    /// A free integer for this entity's own state (e.g. its points or a countdown); state of
    /// the whole game belongs in [`World::set_state`].
    pub state: i64,
}

impl Entity {
    /// A new entity template (the world assigns the id when spawned).
    pub fn new(tag: Tag, position: Vec2, sprite: Arc<Sprite>, motion: Motion) -> Entity {
        Entity {
            id: EntityId(u32::MAX),
            tag,
            position,
            velocity: Vec2::ZERO,
            sprite,
            motion,
            lifetime: None,
            collider: false,
            despawn_offscreen: false,
            layer: 0,
            state: 0,
        }
    }

    /// Sets the velocity (builder style).
    pub fn with_velocity(mut self, velocity: Vec2) -> Entity {
        self.velocity = velocity;
        self
    }

    /// Sets the lifetime in ticks.
    pub fn with_lifetime(mut self, ticks: u32) -> Entity {
        self.lifetime = Some(ticks);
        self
    }

    /// Enables collisions.
    pub fn with_collider(mut self) -> Entity {
        self.collider = true;
        self
    }

    /// Removes it once off the canvas.
    pub fn despawn_offscreen(mut self) -> Entity {
        self.despawn_offscreen = true;
        self
    }

    /// Sets the draw layer.
    pub fn on_layer(mut self, layer: i32) -> Entity {
        self.layer = layer;
        self
    }

    /// The cell-space bounding box `(min, max)` of its sprite, inclusive of pixel extents.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let (w, h) = self.sprite.size();
        let lo = self
            .sprite
            .pixels
            .iter()
            .fold(Vec2::splat(f32::MAX), |m, p| {
                m.min(Vec2::new(p.dx as f32, p.dy as f32))
            });
        let lo = if self.sprite.pixels.is_empty() {
            Vec2::ZERO
        } else {
            lo
        };
        (
            self.position + lo,
            self.position + Vec2::new(w as f32, h as f32) - Vec2::ONE,
        )
    }
}

/// The game world: entities, the tick counter, the score and a seeded random source.
#[derive(Clone, Debug)]
pub struct World {
    /// Ticks since the game started.
    pub tick: u64,
    /// The score, shown by the score display if the game made one.
    pub score: i64,
    /// Whether the game is over (the engine stops extending the frame tree).
    pub game_over: bool,
    columns: u32,
    rows: u32,
    entities: Vec<Entity>,
    next_id: u32,
    rng: u64,
    score_display: Option<(EntityId, Rgb, i64)>,
    state: Option<GameStateBox>,
}

impl World {
    /// An empty world on a canvas of `columns × rows` cells, seeded.
    pub fn new(columns: u32, rows: u32, seed: u64) -> World {
        World {
            tick: 0,
            score: 0,
            game_over: false,
            columns,
            rows,
            entities: Vec::new(),
            next_id: 0,
            rng: seed ^ 0x9e37_79b9_7f4a_7c15,
            score_display: None,
            state: None,
        }
    }

    /// Sets the game's own state: any `Clone` type (lives, a phase, a direction, counters).
    /// It is cloned with the world, so each branch of the frame tree has its own, and read
    /// back with [`World::state`] / [`World::state_mut`] of the same type. Replaces any
    /// state set before.
    pub fn set_state<T: Any + Clone + Send + Sync + fmt::Debug>(&mut self, state: T) {
        self.state = Some(GameStateBox(Box::new(state)));
    }

    /// The game's state set with [`World::set_state`], if it is a `T`.
    pub fn state<T: Any>(&self) -> Option<&T> {
        self.state.as_ref()?.0.as_any().downcast_ref()
    }

    /// Mutable access to the game's state, if it is a `T`.
    pub fn state_mut<T: Any>(&mut self) -> Option<&mut T> {
        self.state.as_mut()?.0.as_any_mut().downcast_mut()
    }

    /// Canvas size in cells.
    pub fn canvas(&self) -> (u32, u32) {
        (self.columns, self.rows)
    }

    /// Adds an entity, returning its id.
    pub fn spawn(&mut self, mut entity: Entity) -> EntityId {
        let id = EntityId(self.next_id);
        self.next_id += 1;
        entity.id = id;
        self.entities.push(entity);
        id
    }

    /// Removes an entity (no-op if already gone).
    pub fn despawn(&mut self, id: EntityId) {
        self.entities.retain(|e| e.id != id);
    }

    /// The entity with this id.
    pub fn get(&self, id: EntityId) -> Option<&Entity> {
        self.entities.iter().find(|e| e.id == id)
    }

    /// Mutable access to an entity.
    pub fn get_mut(&mut self, id: EntityId) -> Option<&mut Entity> {
        self.entities.iter_mut().find(|e| e.id == id)
    }

    /// All entities, in spawn order.
    pub fn entities(&self) -> &[Entity] {
        &self.entities
    }

    /// Mutable access to all entities.
    pub fn entities_mut(&mut self) -> &mut [Entity] {
        &mut self.entities
    }

    /// The first entity (in spawn order) with a tag: the one, for a tag a game uses once
    /// (the player, the ball).
    pub fn first_tagged(&self, tag: Tag) -> Option<&Entity> {
        self.entities.iter().find(|e| e.tag == tag)
    }

    /// Mutable access to the first entity with a tag.
    pub fn first_tagged_mut(&mut self, tag: Tag) -> Option<&mut Entity> {
        self.entities.iter_mut().find(|e| e.tag == tag)
    }

    /// Ids of the entities with a tag.
    pub fn with_tag(&self, tag: Tag) -> Vec<EntityId> {
        self.entities
            .iter()
            .filter(|e| e.tag == tag)
            .map(|e| e.id)
            .collect()
    }

    /// A deterministic random number (SplitMix64), advancing the world's random state.
    pub fn random_u64(&mut self) -> u64 {
        self.rng = self.rng.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A deterministic random number in `[0, 1)`.
    pub fn random_f32(&mut self) -> f32 {
        (self.random_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Shows the score in drone pixels ([`Sprite::number`]: 3×5 digits, 4 cells apart), the
    /// bottom-left cell of its first digit at `at` (cells, y up, as every sprite's offset
    /// (0, 0)): on the top rows of a canvas `rows` high, `at.y = rows - 5`. It is redrawn
    /// whenever the score changes.
    pub fn show_score(&mut self, at: Vec2, color: Rgb) {
        let sprite = Arc::new(Sprite::number(self.score, color));
        let id = self.spawn(Entity::new(Tag::Score, at, sprite, Motion::Hopping).on_layer(10));
        self.score_display = Some((id, color, self.score));
    }

    /// Movement system: position += velocity.
    pub fn run_movement(&mut self) {
        for e in &mut self.entities {
            e.position += e.velocity;
        }
    }

    /// Collision system: pairs of entities with colliders whose bounding boxes overlap, ordered
    /// by id.
    pub fn collisions(&self) -> Vec<(EntityId, EntityId)> {
        let colliders: Vec<(EntityId, (Vec2, Vec2))> = self
            .entities
            .iter()
            .filter(|e| e.collider)
            .map(|e| (e.id, e.bounds()))
            .collect();
        let mut pairs = Vec::new();
        for (i, (a, (alo, ahi))) in colliders.iter().enumerate() {
            for (b, (blo, bhi)) in &colliders[i + 1..] {
                let overlap = alo.x <= bhi.x + 0.5
                    && blo.x <= ahi.x + 0.5
                    && alo.y <= bhi.y + 0.5
                    && blo.y <= ahi.y + 0.5;
                if overlap {
                    pairs.push((*a, *b));
                }
            }
        }
        pairs
    }

    /// Despawn system: lifetimes run out, entities flagged to leave the canvas do.
    pub fn run_despawn(&mut self) {
        let (w, h) = (self.columns as f32, self.rows as f32);
        self.entities.retain_mut(|e| {
            if let Some(l) = e.lifetime.as_mut() {
                if *l == 0 {
                    return false;
                }
                *l -= 1;
                if *l == 0 {
                    return false;
                }
            }
            if e.despawn_offscreen {
                let (lo, hi) = e.bounds();
                if hi.x < -0.5 || hi.y < -0.5 || lo.x > w - 0.5 || lo.y > h - 0.5 {
                    return false;
                }
            }
            true
        });
    }

    /// Score system: redraws the score display when the score changed.
    pub fn run_score_display(&mut self) {
        if let Some((id, color, shown)) = self.score_display
            && shown != self.score
        {
            let sprite = Arc::new(Sprite::number(self.score, color));
            if let Some(e) = self.get_mut(id) {
                e.sprite = sprite;
            }
            self.score_display = Some((id, color, self.score));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn systems_move_collide_and_despawn() {
        let mut w = World::new(20, 10, 1);
        let dot = Arc::new(Sprite::dot(Rgb::WHITE));
        let a = w.spawn(
            Entity::new(
                Tag::Bullet,
                Vec2::new(0.0, 0.0),
                dot.clone(),
                Motion::Hopping,
            )
            .with_velocity(Vec2::new(1.0, 0.0))
            .with_collider()
            .despawn_offscreen(),
        );
        let b = w.spawn(
            Entity::new(Tag::Enemy, Vec2::new(2.0, 0.0), dot, Motion::Tracked).with_collider(),
        );
        w.run_movement();
        assert!(w.collisions().is_empty());
        w.run_movement();
        assert_eq!(w.collisions(), vec![(a, b)]);
        w.get_mut(a).unwrap().position.x = 25.0;
        w.run_despawn();
        assert!(w.get(a).is_none() && w.get(b).is_some());
    }

    #[test]
    fn typed_state_branches_with_the_world() {
        #[derive(Clone, Debug, PartialEq)]
        struct Lives(u8);
        let mut w = World::new(4, 4, 9);
        assert_eq!(w.state::<Lives>(), None);
        w.set_state(Lives(3));
        let mut branch = w.clone();
        branch.state_mut::<Lives>().unwrap().0 -= 1;
        assert_eq!(w.state::<Lives>(), Some(&Lives(3)));
        assert_eq!(branch.state::<Lives>(), Some(&Lives(2)));
        assert_eq!(w.state::<u32>(), None, "another type is not the state");
    }

    #[test]
    fn clones_branch_deterministically() {
        let mut w = World::new(4, 4, 9);
        let mut v = w.clone();
        assert_eq!(w.random_u64(), v.random_u64());
    }
}

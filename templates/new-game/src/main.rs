//! `catch`: a basket at the bottom of the sky, stars falling one at a time. Catch a star for a
//! point; miss three and the game is over. A complete swarmcade game in one file — keys, score,
//! typed game state, an autoplay bot — and a `main` that is the whole command line for it:
//! `games`, `play`, `run`, `screenshot`, `record`, `export`, `check`.

use swarmcade::prelude::*;

fn main() -> std::process::ExitCode {
    swarmcade::app::main(vec![Arc::new(Catch)])
}

const COLUMNS: u32 = 16;
const ROWS: u32 = 14;
/// Stars start on this row; the score is shown above it (rows 9 to 13).
const SKY_TOP: f32 = 7.0;
/// The basket's width in cells, and the row it sits on.
const BASKET_WIDTH: i32 = 3;
const BASKET_Y: f32 = 1.0;
/// Cells per tick: slow enough for the same drones to carry the basket (pixel tracking).
const BASKET_SPEED: f32 = 0.35;
/// Rows per tick a star falls: faster than a drone flies, so stars hop from drone to drone.
const STAR_SPEED: f32 = 0.5;
/// A decision (stay, left, right) every this many ticks.
const DECIDE_EVERY: u64 = 3;
const LIVES: u8 = 3;

/// The game's own state, kept in the world so every branch of the frame tree has its own.
#[derive(Clone, Debug)]
struct State {
    /// -1 left, 0 still, 1 right: what the last decision chose.
    heading: f32,
    /// Misses left before the game is over.
    lives: u8,
}

const BASKET: Tag = Tag::Player;
const STAR: Tag = Tag::Pickup;

/// The game.
struct Catch;

impl Catch {
    /// A new star at the top, at most five columns to either side of the basket.
    fn drop_star(world: &mut World) {
        let centre = Self::basket_x(world) + 1.0;
        let offset = (world.random_u64() % 11) as f32 - 5.0;
        let x = (centre + offset).clamp(0.0, COLUMNS as f32 - 1.0);
        let star = Entity::new(
            STAR,
            Vec2::new(x, SKY_TOP),
            Arc::new(Sprite::dot(Rgb::new(255, 220, 90))),
            Motion::Hopping,
        )
        .with_velocity(Vec2::new(0.0, -STAR_SPEED));
        world.spawn(star);
    }

    /// The basket's left cell.
    fn basket_x(world: &World) -> f32 {
        world.first_tagged(BASKET).map_or(0.0, |b| b.position.x)
    }
}

impl Game for Catch {
    fn name(&self) -> &'static str {
        "catch"
    }

    fn title(&self) -> &'static str {
        "Catch"
    }

    fn description(&self) -> &'static str {
        "catch the falling stars in the basket; three misses and it is over"
    }

    fn canvas_size(&self) -> (u32, u32) {
        (COLUMNS, ROWS)
    }

    fn default_drones(&self) -> usize {
        80
    }

    fn init(&self, world: &mut World) {
        world.set_state(State {
            heading: 0.0,
            lives: LIVES,
        });
        let basket = Sprite::from_rows(&["#.#", "###"], |_| Rgb::new(120, 200, 255));
        let at = Vec2::new(6.0, BASKET_Y);
        world.spawn(Entity::new(BASKET, at, Arc::new(basket), Motion::Tracked));
        // Digits are 5 cells tall, placed by their bottom-left cell: the top rows of the sky.
        world.show_score(Vec2::new(0.0, ROWS as f32 - 5.0), Rgb::WHITE);
        Self::drop_star(world);
    }

    fn decision(&self, world: &World) -> Option<Decision> {
        world.tick.is_multiple_of(DECIDE_EVERY).then(|| Decision {
            options: vec!["stay", "left", "right"],
            default: 0,
        })
    }

    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        let Some(state) = world.state_mut::<State>() else {
            return;
        };
        match chosen {
            Some("left") => state.heading = -1.0,
            Some("right") => state.heading = 1.0,
            Some(_) => state.heading = 0.0,
            None => {}
        }
        let heading = state.heading;
        // The basket glides the way it was sent, stopping at the edges.
        if let Some(basket) = world.first_tagged_mut(BASKET) {
            let x = (basket.position.x + heading * BASKET_SPEED)
                .clamp(0.0, (COLUMNS as i32 - BASKET_WIDTH) as f32);
            basket.velocity = Vec2::new(x - basket.position.x, 0.0);
        }
        // A star reaching the basket's row is caught or missed.
        let left = Self::basket_x(world);
        for id in world.with_tag(STAR) {
            let Some(star) = world.get(id) else { continue };
            if star.position.y + star.velocity.y > BASKET_Y + 1.0 {
                continue;
            }
            let x = star.position.x.round();
            world.despawn(id);
            if x >= left.round() && x < left.round() + BASKET_WIDTH as f32 {
                world.score += 1;
            } else if let Some(state) = world.state_mut::<State>() {
                state.lives -= 1;
                if state.lives == 0 {
                    world.game_over = true;
                    return;
                }
            }
            Self::drop_star(world);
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
        ]
    }

    /// Heads for the column of the falling star.
    fn autoplay(&self, world: &World, _decision: &Decision, _roll: u64) -> usize {
        let Some(star) = world.first_tagged(STAR) else {
            return 0;
        };
        let centre = Self::basket_x(world) + (BASKET_WIDTH - 1) as f32 / 2.0;
        let gap = star.position.x - centre;
        if gap < -0.5 {
            1
        } else if gap > 0.5 {
            2
        } else {
            0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarmcade::game::{bot_plays, step_world};

    #[test]
    fn a_caught_star_scores_and_three_misses_end_the_game() {
        // The bot, on the bare world (no drones): it chases every star.
        let world = bot_plays(&Catch, 1, 600);
        assert!(
            world.score >= 10,
            "the bot catches stars (caught {})",
            world.score
        );
        // Standing still misses every star that does not fall into the basket.
        let mut still = World::new(COLUMNS, ROWS, 1);
        Catch.init(&mut still);
        for _ in 0..2000 {
            if still.game_over {
                break;
            }
            step_world(&Catch, &mut still, None);
        }
        assert!(still.game_over, "three misses end the game");
        assert_eq!(still.state::<State>().map(|s| s.lives), Some(0));
    }
}

//! The demo games. Each file is one game written only against swarmcade's public API, as an
//! outside author would; this module only lists them.

pub mod breakout;
pub mod gun;
pub mod invaders;
pub mod jumper;
pub mod shapes;

use std::sync::Arc;
use swarmcade::game::Game;

/// Every game, in the order `swarmcade games` lists them.
pub fn all() -> Vec<Arc<dyn Game>> {
    vec![
        Arc::new(shapes::Shapes::default()),
        Arc::new(invaders::Invaders),
        Arc::new(jumper::Jumper),
        Arc::new(breakout::Breakout),
        Arc::new(gun::Gun::default()),
    ]
}

/// The game called `name`, if there is one.
pub fn by_name(name: &str) -> Option<Arc<dyn Game>> {
    all().into_iter().find(|g| g.name() == name)
}

/// The game called `name`, its scene sized for `drones` where the game scales: `shapes` (the
/// paper's gameplays size the scene to the swarm: a pixel budget of two thirds of the drones,
/// as `swarmcade tree` uses) and `gun` (a canvas whose parking holds the swarm). Other games
/// have one scene.
pub fn sized_for(name: &str, drones: usize) -> Option<Arc<dyn Game>> {
    let limits = swarmcade::motion::Limits::default();
    let spacing = swarmcade::game::CanvasConfig::for_limits(&limits).spacing;
    match name {
        "shapes" => Some(Arc::new(shapes::Shapes::for_pixels(drones * 2 / 3, 2, 3))),
        "gun" => Some(Arc::new(gun::Gun::for_drones(
            drones,
            spacing,
            limits.safe_distance,
        ))),
        _ => by_name(name),
    }
}

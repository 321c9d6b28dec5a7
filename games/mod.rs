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

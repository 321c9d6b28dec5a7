//! What `play`, `screenshot` and `record` share: running a game headless up to a moment, and
//! the audience's view of it.

use super::common::{
    Clock, EngineArgs, FailArgs, InputArgs, SwarmArgs, build_engine, find_game, play_with_failures,
};
use glam::Vec3;
use swarmcade::controller::Engine;
use swarmcade::render::Camera;

/// The box the audience camera frames: the display and the parking behind it.
pub fn view_bounds(engine: &Engine) -> (Vec3, Vec3) {
    let (lo, hi) = engine.canvas().bounds();
    let (_, park_hi) = engine.canvas().parking();
    (lo, Vec3::new(hi.x, park_hi.y, hi.z))
}

/// The default camera: the audience in front of the display.
pub fn audience_camera(engine: &Engine) -> Camera {
    let (lo, hi) = view_bounds(engine);
    Camera::audience(lo, hi)
}

/// Builds a game's engine and plays it headless for `ticks` ticks with the given inputs.
pub fn play_headless(
    game: &str,
    swarm: &SwarmArgs,
    input: &InputArgs,
    engine_args: &EngineArgs,
    failures: &FailArgs,
    ticks: u64,
) -> anyhow::Result<Engine> {
    let game = find_game(game, swarm)?;
    let mut driver = input.driver(game.as_ref())?;
    let mut engine = build_engine(game, swarm, engine_args, ticks, Clock::Deterministic, true)?;
    play_with_failures(&mut engine, &mut driver, failures, ticks, |_, _| {});
    Ok(engine)
}

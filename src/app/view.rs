//! What `play`, `screenshot` and `record` share: running a game headless up to a moment, and
//! the audience's view of it.

use super::common::{
    Clock, EngineArgs, FailArgs, InputArgs, SwarmArgs, build_engine, play_with_failures,
};
use crate::controller::Engine;
use crate::render::Camera;
use glam::Vec3;

/// Seconds after a tick's start at which `screenshot` samples the flight: a little into the
/// step, so drones hopping at the tick have left their old place and the frame shows as the
/// audience sees it.
pub const SCREENSHOT_OFFSET_S: f64 = 0.02;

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
pub(super) fn play_headless(
    app: &super::App,
    game: &str,
    swarm: &SwarmArgs,
    input: &InputArgs,
    engine_args: &EngineArgs,
    failures: &FailArgs,
    ticks: u64,
) -> anyhow::Result<Engine> {
    let game = app.find_game(game, swarm.drones)?;
    let mut driver = input.driver(game.as_ref())?;
    let mut engine = build_engine(game, swarm, engine_args, ticks, Clock::Deterministic, true)?;
    play_with_failures(&mut engine, &mut driver, failures, ticks, |_, _| {});
    Ok(engine)
}

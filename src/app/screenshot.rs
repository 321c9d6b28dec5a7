//! `swarmcade screenshot`: render one moment of a game to a PNG, offscreen.

use super::common::{EngineArgs, FailArgs, InputArgs, SwarmArgs};
use super::view::{audience_camera, play_headless};
use crate::render::{OffscreenRenderer, RenderOptions, Scene, sample_show};
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Options of `swarmcade screenshot`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The game (see `swarmcade games`).
    pub game: String,
    /// The tick to show (0.1 s each).
    #[arg(long, default_value_t = 60)]
    tick: u64,
    #[command(flatten)]
    swarm: SwarmArgs,
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    engine: EngineArgs,
    #[command(flatten)]
    failures: FailArgs,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1280)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Hide the dark (hidden) drones.
    #[arg(long)]
    hide_dark: bool,
    /// The PNG to write.
    #[arg(long)]
    out: PathBuf,
}

/// Runs `swarmcade screenshot`.
pub fn run(app: &super::App, args: Args) -> anyhow::Result<ExitCode> {
    super::common::check_output_folder(&args.out, "--out")?;
    let engine = play_headless(
        app,
        &args.game,
        &args.swarm,
        &args.input,
        &args.engine,
        &args.failures,
        args.tick,
    )?;
    let (show, _) = engine.finished_show();
    let t = args.tick.min(engine.current_tick()) as f64 * show.step + super::SCREENSHOT_OFFSET_S;
    let mut drones = Vec::new();
    sample_show(&show, t, &mut drones);
    let options = RenderOptions {
        show_dark: !args.hide_dark,
        ..RenderOptions::default()
    };
    let mut renderer = OffscreenRenderer::new(args.width, args.height, options)?;
    let image = renderer.render(&Scene::new(&drones, audience_camera(&engine)))?;
    let tmp = args.out.with_extension("partial.png");
    image
        .save(&tmp)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    std::fs::rename(&tmp, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!(
        "wrote {} ({}×{}, {} at tick {}, {} drones)",
        args.out.display(),
        args.width,
        args.height,
        args.game,
        args.tick,
        drones.len()
    );
    Ok(ExitCode::SUCCESS)
}

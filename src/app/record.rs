//! `swarmcade record`: render a game to a video (mp4, gif) or PNG frames, offscreen.

use super::common::{EngineArgs, FailArgs, InputArgs, SwarmArgs};
use super::view::{audience_camera, play_headless};
use crate::export::{SkycOptions, write_skyc};
use crate::render::{RenderOptions, record_video, sample_show};
use std::path::PathBuf;
use std::process::ExitCode;

/// Options of `swarmcade record`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The game (see `swarmcade games`).
    pub game: String,
    /// Length of the video in seconds of show time.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Frames per second.
    #[arg(long, default_value_t = 30)]
    fps: u32,
    #[command(flatten)]
    swarm: SwarmArgs,
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    engine: EngineArgs,
    #[command(flatten)]
    failures: FailArgs,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 1280)]
    width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Draw light trails.
    #[arg(long)]
    trails: bool,
    /// Also export the flown show to Skybrush (.skyc).
    #[arg(long)]
    skyc: Option<PathBuf>,
    /// Output: FILE.mp4 (needs ffmpeg), FILE.gif, or DIR/ for PNG frames.
    #[arg(long)]
    out: PathBuf,
}

/// Runs `swarmcade record`.
pub fn run(app: &super::App, args: Args) -> anyhow::Result<ExitCode> {
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        anyhow::bail!(
            "--seconds {}: give a positive length, e.g. --seconds 10",
            args.seconds
        );
    }
    // A folder of PNG frames (`DIR/`) is created; a video file's folder must exist.
    let frames_folder = args.out.as_os_str().to_string_lossy().ends_with('/') || args.out.is_dir();
    if !frames_folder {
        super::common::check_output_folder(&args.out, "--out")?;
    }
    if let Some(path) = &args.skyc {
        super::common::check_output_folder(path, "--skyc")?;
    }
    let ticks = (args.seconds * 10.0).ceil() as u64 + 1;
    let engine = play_headless(
        app,
        &args.game,
        &args.swarm,
        &args.input,
        &args.engine,
        &args.failures,
        ticks,
    )?;
    let (show, _) = engine.finished_show();
    let camera = audience_camera(&engine);
    let options = RenderOptions {
        trails: args.trails,
        ..RenderOptions::default()
    };
    let summary = record_video(
        &args.out,
        args.seconds,
        args.fps,
        args.width,
        args.height,
        options,
        |t| {
            let mut drones = Vec::new();
            sample_show(&show, t, &mut drones);
            (drones, camera)
        },
    )?;
    println!(
        "wrote {} ({} frames at {} fps, {}×{})",
        summary.path.display(),
        summary.frames,
        summary.fps,
        summary.width,
        summary.height
    );
    if let Some(path) = &args.skyc {
        write_skyc(&show, path, &SkycOptions::default())?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

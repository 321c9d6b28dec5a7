//! `swarmcade sequence`: plan, fly and verify a random linear show (Definition 3: no
//! decisions), the paper's benchmark gameplay without a player.

use crate::games::shapes::Shapes;
use anyhow::bail;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use swarmcade::app::percentiles;
use swarmcade::controller::{Driver, Engine, EngineConfig, probe_max_pixels, run_headless};
use swarmcade::export::write_show;
use swarmcade::motion::Limits;

/// Options of `swarmcade sequence`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of drones; the scene is sized for drones / 1.5 pixels.
    #[arg(long, conflicts_with = "ratio")]
    drones: Option<usize>,
    /// Drones per the most pixels in a frame (γ), for a scene of --pixels pixels.
    #[arg(long)]
    ratio: Option<f64>,
    /// Scene size in pixels when --ratio is given.
    #[arg(long, default_value_t = 667)]
    pixels: usize,
    /// Ticks to plan (0.1 s each).
    #[arg(long, default_value_t = 300)]
    ticks: u64,
    /// Seed of the scene, the hidden drones' start and the planner.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Frame buffer depth in ticks.
    #[arg(long, default_value_t = swarmcade::controller::DEFAULT_BUFFER_DEPTH)]
    buffer: u32,
    /// Turn SPICOMP's backward search off.
    #[arg(long)]
    no_backward: bool,
    /// Write the planned show to this show file.
    #[arg(long)]
    export: Option<PathBuf>,
    /// Print every tick whose replan failed, and why.
    #[arg(long, short)]
    verbose: bool,
}

/// Runs `swarmcade sequence`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let (pixels, drones) = match (args.drones, args.ratio) {
        (Some(n), _) => ((n as f64 / 1.5) as usize, Some(n)),
        (None, Some(r)) if r.is_finite() && r >= 1.0 => (args.pixels, None),
        (None, Some(r)) => bail!("--ratio {r}: γ must be at least 1, e.g. --ratio 1.5"),
        (None, None) => (args.pixels, None),
    };
    if args.buffer == 0 {
        bail!("--buffer 0: the frame buffer needs at least 1 tick (try --buffer 12)");
    }
    if pixels > swarmcade::app::MAX_DRONES || drones.is_some_and(|n| n > swarmcade::app::MAX_DRONES)
    {
        bail!("at most {} drones (and pixels)", swarmcade::app::MAX_DRONES);
    }
    let scene = Shapes::for_pixels(pixels, 1, 1);
    let drones = match drones {
        Some(n) => n,
        None => {
            let probe = args.ticks + args.buffer as u64;
            let max = probe_max_pixels(&scene, args.seed, probe, &Limits::default())?;
            (max as f64 * args.ratio.unwrap_or(1.5)).ceil() as usize
        }
    };
    let mut config = EngineConfig {
        drones,
        buffer_depth: args.buffer.max(1),
        seed: args.seed,
        ..EngineConfig::default()
    };
    config.planner.backward_search = !args.no_backward;
    let mut engine = Engine::new(Arc::new(scene), config)?;
    let verbose = args.verbose;
    run_headless(&mut engine, &mut Driver::Idle, args.ticks, |_, tick| {
        if verbose {
            swarmcade::app::print_troubled_tick(tick);
        }
    });
    summarize(&engine, args.ticks, args.export.as_ref())
}

/// Prints the figures of a flown engine, ending with the one-line summary and verdict.
pub fn summarize(
    engine: &Engine,
    ticks: u64,
    export: Option<&PathBuf>,
) -> anyhow::Result<ExitCode> {
    let report = engine.verify_flight();
    let stats = engine.stats();
    let (median, p99, _) = percentiles(&stats.planning_ms);
    println!(
        "misses {}, paused ticks {}, refused steps {}; visible fraction per pixel {:.2}",
        stats.misses, stats.pauses, stats.rejected_steps, report.mean_visible_fraction
    );
    for breach in report.breaches.iter().take(20) {
        println!("  {breach}");
    }
    if let Some(path) = export {
        let (show, _) = engine.finished_show();
        write_show(&show, path)?;
        println!("wrote {}", path.display());
    }
    println!(
        "drones {} · max pixels {} · ticks {} · planning per tick median {:.2} ms, p99 {:.2} ms · {}",
        engine.planner().drone_count(),
        stats.max_pixels,
        ticks,
        median,
        p99,
        report.verdict_line()
    );
    Ok(if report.is_clean() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

//! `swarmcade run`: play a game headless and report planning figures and the verdict.

use super::common::{
    Clock, EngineArgs, FailArgs, InputArgs, SwarmArgs, build_engine, counts_by_key, percentiles,
    play_with_failures,
};
use crate::export::write_show;
use std::path::PathBuf;
use std::process::ExitCode;

/// Options of `swarmcade run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The game (see `swarmcade games`).
    pub game: String,
    #[command(flatten)]
    swarm: SwarmArgs,
    /// Ticks to play (0.1 s each).
    #[arg(long, default_value_t = 600)]
    ticks: u64,
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    engine: EngineArgs,
    /// Write the flown show to this show file.
    #[arg(long)]
    export: Option<PathBuf>,
    #[command(flatten)]
    failures: FailArgs,
    /// Also export the flown show to Skybrush (.skyc).
    #[arg(long)]
    skyc: Option<PathBuf>,
    /// Print every tick whose replan failed, and why.
    #[arg(long, short)]
    verbose: bool,
}

/// Runs `swarmcade run`.
pub fn run(app: &super::App, args: Args) -> anyhow::Result<ExitCode> {
    if let Some(path) = &args.export {
        super::common::check_output_folder(path, "--export")?;
    }
    if let Some(path) = &args.skyc {
        super::common::check_output_folder(path, "--skyc")?;
    }
    let game = app.find_game(&args.game, args.swarm.drones)?;
    let mut driver = args.input.driver(game.as_ref())?;
    let mut engine = build_engine(
        game.clone(),
        &args.swarm,
        &args.engine,
        args.ticks,
        Clock::Deterministic,
        args.export.is_some() || args.skyc.is_some(),
    )?;
    let drones = engine.planner().drone_count();
    println!(
        "{}: {} drones, buffer {} ticks, {} ticks",
        game.name(),
        drones,
        args.engine.buffer,
        args.ticks
    );
    println!(
        "frame tree at the start: {} frames (limit {})",
        engine.tree().len(),
        args.engine.tree_limit
    );
    println!(
        "{}",
        super::common::hops_line(game.as_ref(), args.swarm.seed, args.ticks.min(600))
    );
    let verbose = args.verbose;
    play_with_failures(
        &mut engine,
        &mut driver,
        &args.failures,
        args.ticks,
        |_, tick| {
            if verbose {
                super::common::print_troubled_tick(tick);
            }
        },
    );
    let world = engine.current_world();
    if engine.is_over() {
        println!("score {}; game over at tick {}", world.score, world.tick);
    } else {
        println!(
            "score {}; the game goes on after tick {}",
            world.score,
            engine.current_tick()
        );
    }
    if let Some(why) = &engine.stats().last_refusal {
        println!("last step refused by the verifier: {why}");
    }
    let report = engine.verify_flight();
    let stats = engine.stats();
    let (median, p99, max) = percentiles(&stats.planning_ms);
    let hidden: Vec<f64> = stats.hidden_drones.iter().map(|&h| h as f64).collect();
    let (hidden_median, _, _) = percentiles(&hidden);
    let (lat_median, _, lat_max) = percentiles(&stats.latencies);
    println!(
        "max pixels in a frame: {} (γ = {:.2})",
        stats.max_pixels,
        drones as f64 / stats.max_pixels.max(1) as f64
    );
    println!(
        "planning per tick: median {median:.2} ms, p99 {p99:.2} ms, max {max:.2} ms; misses {}, paused ticks {}, refused steps {}",
        stats.misses, stats.pauses, stats.rejected_steps
    );
    let (tick_median, tick_p99, tick_max) = percentiles(&stats.tick_ms);
    println!(
        "engine time per tick (the step, the game's new frames and the replan): median {tick_median:.2} ms, p99 {tick_p99:.2} ms, max {tick_max:.2} ms"
    );
    println!(
        "holds: {} ticks held, longest hold {} ticks{}",
        stats.pauses,
        stats.longest_hold,
        if stats.held_by_cause.is_empty() {
            String::new()
        } else {
            format!(" ({})", counts_by_key(&stats.held_by_cause, ", "))
        }
    );
    if !stats.held_by_sprite.is_empty() {
        println!(
            "held ticks by what the frames were short of: {}",
            counts_by_key(&stats.held_by_sprite, "; ")
        );
    }
    println!(
        "frame tree: up to {} frames; hidden drones: median {hidden_median:.0}",
        stats.max_tree_frames
    );
    println!(
        "input latency: {} presses, median {:.2} s, max {:.2} s ({} waited for their plan, {} found no open decision)",
        stats.latencies.len(),
        lat_median,
        lat_max,
        stats.waited_presses,
        stats.dropped_presses
    );
    println!(
        "visible fraction of a tick per pixel: {:.2}",
        report.mean_visible_fraction
    );
    if let Some(path) = &args.export {
        let (show, _) = engine.finished_show();
        write_show(&show, path)?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.skyc {
        let (show, _) = engine.finished_show();
        crate::export::write_skyc(&show, path, &crate::export::SkycOptions::default())?;
        println!("wrote {}", path.display());
    }
    for (tick, lost) in &stats.failures {
        println!(
            "tick {tick}: lost {} drones ({})",
            lost.len(),
            lost.iter()
                .map(|d| format!("d{d}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    if !stats.degraded_frames.is_empty() {
        println!(
            "{} frames let go short of pixels the planner could not serve in time ({} holds to the longest hold)",
            stats.degraded_frames.len(),
            stats.degraded_spells
        );
    }
    for failure in stats.shortfall_per_failure() {
        println!("{}", describe_shortfall(&failure));
    }
    if !stats.short_frames.is_empty() {
        println!(
            "frames short of pixels (ticks:missing): {}",
            short_frame_ranges(&stats.short_frames)
        );
    }
    if !stats.unshowable_pixels.is_empty() {
        let pixels: u32 = stats.unshowable_pixels.iter().map(|&(_, n)| n).sum();
        println!(
            "{pixels} sprite pixels left out of {} frames: no drone could show them right after the frame before",
            stats.unshowable_pixels.len()
        );
    }
    // Missing pixels at the reported short frames are expected; anything else is a breach.
    let short = !stats.short_frames.is_empty();
    let unexpected = engine.unexpected_breaches(&report);
    for breach in unexpected.iter().take(20) {
        println!("  {breach}");
    }
    if short && unexpected.is_empty() {
        println!(
            "{} (all of them pixels missing at the reported short frames)",
            report.verdict_line()
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", report.verdict_line());
    Ok(if report.is_clean() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// One line on what a failure cost the picture.
fn describe_shortfall(f: &crate::controller::FailureShortfall) -> String {
    match f.last_short {
        None => format!(
            "failure at tick {} ({} drones): no frame short of pixels",
            f.tick, f.lost
        ),
        Some(last) => format!(
            "failure at tick {} ({} drones): {} frames short of pixels, at most {} missing; the last at tick {last}",
            f.tick, f.lost, f.short_ticks, f.most_missing
        ),
    }
}

/// Short frames as runs of consecutive ticks missing the same number of pixels:
/// `101-105:3 106:2`.
fn short_frame_ranges(short: &[(u64, usize)]) -> String {
    let mut runs: Vec<(u64, u64, usize)> = Vec::new();
    for &(tick, missing) in short {
        match runs.last_mut() {
            Some((_, end, n)) if *end + 1 == tick && *n == missing => *end = tick,
            _ => runs.push((tick, tick, missing)),
        }
    }
    runs.iter()
        .map(|&(a, b, n)| {
            if a == b {
                format!("{a}:{n}")
            } else {
                format!("{a}-{b}:{n}")
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

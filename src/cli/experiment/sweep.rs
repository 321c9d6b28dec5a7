//! `swarmcade experiment games`: every game at its default drone count, flown headless by its
//! autoplay bot on many seeds, exactly as `swarmcade run GAME --autoplay S --seed S` flies it
//! (deterministic work budget, default longest hold). A hold is the product failing its
//! player, so the figures per game are the held ticks (mean, worst), the longest hold, the
//! frames flown short, the misses, the planning time and the verifier's verdict — over seeds
//! nobody tuned for, not the best case.

use super::Report;
use super::plot::{Figure, Panel, Point, Series};
use super::stats::quantile;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Arc;
use swarmcade::app::{
    DEFAULT_TREE_LIMIT, DEFAULT_TRIAL_MAX, DEFAULT_WORK_BUDGET, counts_by_key, percentiles,
};
use swarmcade::controller::{DEFAULT_LONGEST_HOLD, Driver, Engine, EngineConfig, run_headless};
use swarmcade::game::Game;

/// What one (game, seed) run measured.
#[derive(Clone, Debug, Default)]
struct Run {
    game: &'static str,
    seed: u64,
    drones: usize,
    held: u32,
    longest_hold: u32,
    short_frames: usize,
    most_missing: usize,
    /// Sprite pixels the frames flown left out: no drone could show them right after the
    /// frame before.
    left_out: u32,
    misses: u32,
    p50_ms: f64,
    p99_ms: f64,
    breaches: usize,
    unexpected: usize,
    /// Presses taken, and those that waited for their future to be planned.
    presses: usize,
    waited: u32,
    latency_p50_s: f64,
    latency_max_s: f64,
    score: i64,
    causes: String,
    /// Held ticks by what the frames were short of, summed by key.
    short_of: BTreeMap<String, u32>,
    error: Option<String>,
}

fn fly(game: Arc<dyn Game>, seed: u64, ticks: u64) -> Run {
    let mut run = Run {
        game: game.name(),
        seed,
        ..Run::default()
    };
    // `run GAME --autoplay S --seed S`: the game's own drone count, the headless work budget,
    // the engine's defaults otherwise (buffer, longest hold), the flight not kept.
    let mut config = EngineConfig {
        drones: game.default_drones(),
        seed,
        tree_limit: DEFAULT_TREE_LIMIT,
        keep_flight: false,
        ..EngineConfig::default()
    };
    config.planner.trial_max = DEFAULT_TRIAL_MAX;
    config.planner.work_budget = Some(DEFAULT_WORK_BUDGET);
    let mut engine = match Engine::new(game, config) {
        Ok(engine) => engine,
        Err(e) => {
            run.error = Some(e.to_string());
            return run;
        }
    };
    let mut driver = Driver::Autoplay(seed);
    run_headless(&mut engine, &mut driver, ticks, |_, _| {});
    let report = engine.verify_flight();
    let stats = engine.stats();
    run.drones = engine.planner().drone_count();
    run.held = stats.pauses;
    run.longest_hold = stats.longest_hold;
    run.short_frames = stats.short_frames.len();
    run.most_missing = stats.short_frames.iter().map(|s| s.1).max().unwrap_or(0);
    run.left_out = stats.unshowable_pixels.iter().map(|s| s.1).sum();
    run.misses = stats.misses;
    run.p50_ms = quantile(&stats.planning_ms, 0.5);
    run.p99_ms = quantile(&stats.planning_ms, 0.99);
    // The counts, not the list: the list keeps the first thousand only.
    run.breaches = report.counts.total();
    run.unexpected = engine.unexpected_breaches(&report).len();
    run.presses = stats.latencies.len();
    run.waited = stats.waited_presses;
    (run.latency_p50_s, _, run.latency_max_s) = percentiles(&stats.latencies);
    run.score = engine.current_world().score;
    run.causes = counts_by_key(&stats.held_by_cause, "; ");
    run.short_of = stats.held_by_sprite.clone();
    run
}

/// Flies every game on every seed and tabulates the figures per game.
pub(super) fn games(seeds: &[u64], ticks: u64) -> anyhow::Result<Report> {
    let games = crate::games::all();
    let jobs: Vec<(Arc<dyn Game>, u64)> = games
        .iter()
        .flat_map(|g| seeds.iter().map(move |&s| (g.clone(), s)))
        .collect();
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    let runs: Vec<Run> = jobs
        .into_par_iter()
        .map(|(game, seed)| {
            let run = fly(game, seed, ticks);
            bar.inc(1);
            run
        })
        .collect();
    bar.finish_and_clear();
    let mut runs_csv = String::from(
        "game,seed,drones,held_ticks,longest_hold,short_frames,most_missing,misses,p50_ms,p99_ms,breaches,unexpected_breaches,presses,waited_presses,latency_p50_s,latency_max_s,score,held_by_cause,held_by_sprite,error,left_out_pixels\n",
    );
    for r in &runs {
        let _ = writeln!(
            runs_csv,
            "{},{},{},{},{},{},{},{},{:.2},{:.2},{},{},{},{},{:.2},{:.2},{},\"{}\",\"{}\",\"{}\",{}",
            r.game,
            r.seed,
            r.drones,
            r.held,
            r.longest_hold,
            r.short_frames,
            r.most_missing,
            r.misses,
            r.p50_ms,
            r.p99_ms,
            r.breaches,
            r.unexpected,
            r.presses,
            r.waited,
            r.latency_p50_s,
            r.latency_max_s,
            r.score,
            r.causes,
            counts_by_key(&r.short_of, "; "),
            r.error.as_deref().unwrap_or(""),
            r.left_out
        );
    }
    let mut summary_csv = String::from(
        "game,seeds,held_mean,held_max,longest_hold_max,short_frames_total,short_frames_max,misses_mean,p50_ms_median,p99_ms_max,presses_total,waited_presses_total,latency_max_s,score_mean,runs_with_unexpected_breaches,errors,missing_pixels_total,most_missing_max,left_out_pixels_total\n",
    );
    let mut table = format!(
        "{} seeds ({}..{}), {ticks} ticks each, default drones, work budget, longest hold {DEFAULT_LONGEST_HOLD}, frames due go short on time\n\n\
         | game | drones | held ticks mean | held max | longest hold | frames short (total, worst run) | pixels missing (pixel-frames; most in a frame) | pixels left out | misses mean | planning p50 / p99 (ms) | presses waited (of all), longest latency (s) | score mean | verdict |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        seeds.len(),
        seeds.first().copied().unwrap_or(0),
        seeds.last().map_or(0, |s| s + 1),
    );
    let mut held_series = Vec::new();
    let mut short_of_table = String::from(
        "\nHeld ticks by what the frames were short of (all seeds):\n\n| game | held ticks by sprite |\n|---|---|\n",
    );
    for (k, game) in games.iter().enumerate() {
        let mine: Vec<&Run> = runs.iter().filter(|r| r.game == game.name()).collect();
        let flown: Vec<&&Run> = mine.iter().filter(|r| r.error.is_none()).collect();
        let n = flown.len().max(1) as f64;
        let held_mean = flown.iter().map(|r| r.held as f64).sum::<f64>() / n;
        let held_max = flown.iter().map(|r| r.held).max().unwrap_or(0);
        let longest = flown.iter().map(|r| r.longest_hold).max().unwrap_or(0);
        let short_total: usize = flown.iter().map(|r| r.short_frames).sum();
        let short_max = flown.iter().map(|r| r.short_frames).max().unwrap_or(0);
        // Every breach of a clean run is a pixel missing at a frame it reported short.
        let missing_total: usize = flown.iter().map(|r| r.breaches).sum();
        let most_missing = flown.iter().map(|r| r.most_missing).max().unwrap_or(0);
        let left_out: u32 = flown.iter().map(|r| r.left_out).sum();
        let misses = flown.iter().map(|r| r.misses as f64).sum::<f64>() / n;
        let p50s: Vec<f64> = flown.iter().map(|r| r.p50_ms).collect();
        let p50 = quantile(&p50s, 0.5);
        let p99 = flown.iter().map(|r| r.p99_ms).fold(0.0, f64::max);
        let presses: usize = flown.iter().map(|r| r.presses).sum();
        let waited: u32 = flown.iter().map(|r| r.waited).sum();
        let latency_max = flown.iter().map(|r| r.latency_max_s).fold(0.0, f64::max);
        let score = flown.iter().map(|r| r.score as f64).sum::<f64>() / n;
        let unclean = flown.iter().filter(|r| r.unexpected > 0).count();
        let errors = mine.len() - flown.len();
        let drones = flown.first().map_or(0, |r| r.drones);
        let _ = writeln!(
            summary_csv,
            "{},{},{held_mean:.1},{held_max},{longest},{short_total},{short_max},{misses:.1},{p50:.2},{p99:.2},{presses},{waited},{latency_max:.2},{score:.1},{unclean},{errors},{missing_total},{most_missing},{left_out}",
            game.name(),
            mine.len()
        );
        let verdict = match (unclean, errors) {
            (0, 0) => "OK on every seed".to_string(),
            (u, e) => format!("{u} runs with unexpected breaches, {e} could not start"),
        };
        let _ = writeln!(
            table,
            "| {} | {drones} | {held_mean:.1} | {held_max} | {longest} | {short_total}, {short_max} | {missing_total}; {most_missing} | {left_out} | {misses:.1} | {p50:.1} / {p99:.1} | {waited} ({presses}), {latency_max:.1} | {score:.0} | {verdict} |",
            game.name()
        );
        let mut short_of: BTreeMap<String, u32> = BTreeMap::new();
        for r in &flown {
            for (sprite, n) in &r.short_of {
                *short_of.entry(sprite.clone()).or_default() += n;
            }
        }
        let mut ranked: Vec<(String, u32)> = short_of.into_iter().collect();
        ranked.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
        let ranked: Vec<String> = ranked.iter().map(|(k, n)| format!("{k}: {n}")).collect();
        let _ = writeln!(
            short_of_table,
            "| {} | {} |",
            game.name(),
            if ranked.is_empty() {
                "none held".to_string()
            } else {
                ranked.join("; ")
            }
        );
        held_series.push(Series {
            label: game.name().to_string(),
            color: k,
            points: flown
                .iter()
                .map(|r| Point::bare(r.seed as f64, r.held as f64))
                .collect(),
        });
    }
    table.push_str(&short_of_table);
    Ok(Report {
        runs_csv,
        summary_csv,
        table,
        figure: Figure {
            title: format!("Held ticks of {ticks} per seed, every game at its default drones"),
            x_label: "seed".to_string(),
            log_x: false,
            panels: vec![Panel {
                y_label: "held ticks".to_string(),
                log_y: false,
                series: held_series,
            }],
        },
    })
}

/// The seeds of a sweep.
#[derive(Clone, Debug)]
pub(super) struct Seeds(pub(super) Vec<u64>);

/// Parses `A..B` (B excluded) or a comma-separated list of seeds.
pub(super) fn parse_seeds(text: &str) -> Result<Seeds, String> {
    parse_seed_list(text).map(Seeds)
}

fn parse_seed_list(text: &str) -> Result<Vec<u64>, String> {
    if let Some((a, b)) = text.split_once("..") {
        let a: u64 = a
            .trim()
            .parse()
            .map_err(|_| format!("`{a}` is not a seed"))?;
        let b: u64 = b
            .trim()
            .parse()
            .map_err(|_| format!("`{b}` is not a seed"))?;
        if b <= a {
            return Err(format!(
                "`{text}`: the range is empty (write e.g. 100..120)"
            ));
        }
        return Ok((a..b).collect());
    }
    text.split(',')
        .map(|s| s.trim().parse().map_err(|_| format!("`{s}` is not a seed")))
        .collect()
}

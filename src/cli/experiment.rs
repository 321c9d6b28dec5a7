//! `swarmcade experiment`: reruns the paper's experiments (§VII) and the reference
//! implementation's demo, writes a CSV of every run and a PNG plot in the paper's style.
//!
//! A *gameplay* is one seeded engine flown headless by the autoplay bot: the benchmark game
//! ([`crate::games::shapes::Shapes`], a wait/fire decision every 3 ticks) or the reference's
//! `gun` ([`crate::games::gun::Gun`]). The *time per iteration* is the per-tick replan time
//! (`EngineStats::planning_ms`, the initial plan excluded). The engine's replan budget is raised
//! to `--budget-ms` (1 s) so the planner's own time is measured, and a tick *fails* when its
//! replan returns an error, plans a frame short of pixels its parent showed, or takes longer
//! than `--step-ms` (the step, 100 ms). Gameplays run
//! in parallel, one engine per worker thread.
//!
//! * `drones` (Fig. 4): time per iteration against the number of drones at γ = 1.5, with and
//!   without the backward search. The scene is sized so its busiest frame holds at most
//!   drones / 1.5 pixels (probed by simulating the world), buffer 10 ticks.
//! * `ratio` (Fig. 5): time per iteration against γ, drones per the most pixels in a frame, on
//!   one scene size.
//! * `buffer`: `n_min`, the fewest drones with which a gameplay's every replan succeeds within
//!   the step (at most `--max-failure-rate` of its ticks fail), against the buffer size, found
//!   by bisection on the drone count.
//! * `gun`: the reference implementation's scenario at its drone counts, with the verifier's
//!   verdict, beside the reference's measured times.

mod gameplay;
mod plot;
mod stats;
mod sweep;

use crate::games::gun::Gun;
use crate::games::shapes::Shapes;
use anyhow::{Context, bail};
use gameplay::{Outcome, Player, Setup, play};
use indicatif::{ProgressBar, ProgressStyle};
use plot::{Figure, Panel, Point, Series};
use rayon::prelude::*;
use stats::{mean_ci, quantile};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};
use swarmcade::controller::probe_max_pixels;
use swarmcade::game::{CanvasConfig, Game};
use swarmcade::motion::Limits;

/// Which experiment to run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum Which {
    /// Time per iteration against the number of drones, with and without the backward search
    /// (Fig. 4).
    Drones,
    /// Time per iteration against γ, drones per the most pixels in a frame (Fig. 5).
    Ratio,
    /// The fewest drones that plan every tick in time, against the frame buffer size.
    Buffer,
    /// The public reference implementation's demo (a hopping 13-pixel gun), side by side.
    Gun,
    /// Every game at its default drone count on many seeds (`--seeds`), as `run` flies it:
    /// held ticks, longest hold, frames short, pixels missing, misses, planning time, verdict.
    Games,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Which::Drones => "drones",
            Which::Ratio => "ratio",
            Which::Buffer => "buffer",
            Which::Gun => "gun",
            Which::Games => "games",
        }
    }
}

/// Options of `swarmcade experiment`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The experiment.
    #[arg(value_enum)]
    experiment: Which,
    /// Gameplays (seeds) per cell [default: 50; gun 5; with --quick 2].
    #[arg(long)]
    gameplays: Option<usize>,
    /// A small sweep for CI and tests: fewer gameplays, sizes and ticks (under two minutes on
    /// two cores).
    #[arg(long)]
    quick: bool,
    /// Folder for the CSVs and the plot.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Ticks per gameplay [default: drones, ratio 60; buffer 40; gun 400; less with --quick].
    #[arg(long)]
    ticks: Option<u64>,
    /// Drone counts to sweep (drones, gun), e.g. `1000,2000,4000`.
    #[arg(long, value_delimiter = ',')]
    drones: Vec<usize>,
    /// Values of γ to sweep (ratio), e.g. `1.05,1.5,3`.
    #[arg(long, value_delimiter = ',')]
    ratios: Vec<f64>,
    /// Buffer sizes to sweep (buffer), e.g. `2,6,12`.
    #[arg(long, value_delimiter = ',')]
    buffers: Vec<u32>,
    /// Pixels in the busiest frame of the scene (ratio, buffer) [default: ratio 667, buffer
    /// 200; with --quick 200 and 80].
    #[arg(long)]
    pixels: Option<usize>,
    /// First seed; gameplay i of every cell uses seed + i.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The engine's replan budget per tick, ms: planning stops there, so longer times are
    /// censored at it.
    #[arg(long, default_value_t = 1000.0)]
    budget_ms: f64,
    /// A tick fails when its replan errs, plans a frame short of pixels its parent showed, or
    /// takes longer than this, ms (`T_step`).
    #[arg(long, default_value_t = 100.0)]
    step_ms: f64,
    /// `Trial_max`: planner trials per frame before backtracking.
    #[arg(long, default_value_t = 20)]
    trial_max: u32,
    /// buffer: a gameplay counts as planned in time when at most this fraction of its ticks
    /// fail.
    #[arg(long, default_value_t = 0.0)]
    max_failure_rate: f64,
    /// buffer: the bisection's upper bound on γ; an n_min above it is reported as not found.
    #[arg(long, default_value_t = 4.0)]
    max_ratio: f64,
    /// gun: canvas cell spacing in metres, the reference's pixel spacing scaled [default: the
    /// engine's √2 × safe distance, 2.12 m; the safe distance itself is 1.5 m].
    #[arg(long)]
    spacing: Option<f64>,
    /// Who plays: the autoplay bot deciding at the last moment (full contingency trees), or the
    /// engine's autoplay driver (decides early: trees near a chain).
    #[arg(long, value_enum, default_value = "last-moment")]
    player: Player,
    /// games: the seeds, `A..B` (B excluded) or a list, e.g. `100..120` [default: 100..120].
    #[arg(long, value_parser = sweep::parse_seeds)]
    seeds: Option<sweep::Seeds>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    jobs: Option<usize>,
}

/// The reference implementation's per-tick CPU time (whole-tree replan), measured on a
/// 2-core machine: (drones, ms).
const REFERENCE_MS: [(usize, f64); 5] = [
    (100, 16.0),
    (250, 50.0),
    (500, 100.0),
    (1000, 190.0),
    (2000, 390.0),
];

/// Buffer depth of the drones and ratio experiments: a tree of depth 10 with 2 options every
/// 3 ticks, one new level of leaves per tick.
const TREE_DEPTH: u32 = 10;
/// γ of the drones experiment.
const DRONES_GAMMA: f64 = 1.5;
/// Decisions of the benchmark game: options and cadence.
const OPTIONS: usize = 2;
const DECIDE_EVERY: u64 = 3;
/// Buffer of the gun scenario, as in the reference.
const GUN_BUFFER: u32 = 20;

/// Runs `swarmcade experiment`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if !(args.budget_ms > 0.0 && args.step_ms > 0.0) {
        bail!("--budget-ms and --step-ms must be positive (e.g. --budget-ms 1000 --step-ms 100)");
    }
    if args.gameplays == Some(0) {
        bail!("--gameplays 0: at least one gameplay per cell is needed");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let threads = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .context("cannot start the worker threads")?;
    // A panic inside a gameplay is caught and recorded in the CSV; say it in one line.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("a gameplay panicked (recorded in the CSV): {info}");
    }));
    let started = Instant::now();
    let report = pool.install(|| match args.experiment {
        Which::Drones => drones(&args),
        Which::Ratio => ratio(&args),
        Which::Buffer => buffer(&args),
        Which::Gun => gun(&args),
        Which::Games => sweep::games(
            &args.seeds.clone().map_or((100..120).collect(), |s| s.0),
            args.ticks.unwrap_or(600),
        ),
    })?;
    let name = args.experiment.name();
    let runs = args.out.join(format!("{name}.csv"));
    let summary = args.out.join(format!("{name}-summary.csv"));
    let png = args.out.join(format!("{name}.png"));
    write_file(&runs, &report.runs_csv)?;
    write_file(&summary, &report.summary_csv)?;
    plot::draw(&report.figure, &png)?;
    println!("{}", report.table);
    println!(
        "wrote {}, {} and {} ({:.0} s, {} worker threads)",
        runs.display(),
        summary.display(),
        png.display(),
        started.elapsed().as_secs_f64(),
        threads
    );
    Ok(ExitCode::SUCCESS)
}

/// What an experiment produced.
pub(crate) struct Report {
    pub(crate) runs_csv: String,
    pub(crate) summary_csv: String,
    pub(crate) table: String,
    pub(crate) figure: Figure,
}

fn write_file(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

impl Args {
    /// The values swept: those given on the command line, else the quick or the full sweep.
    fn sweep<T: Clone>(&self, given: &[T], quick: Vec<T>, full: Vec<T>) -> Vec<T> {
        if !given.is_empty() {
            given.to_vec()
        } else if self.quick {
            quick
        } else {
            full
        }
    }

    fn gameplays(&self, full: usize) -> usize {
        self.gameplays.unwrap_or(if self.quick { 2 } else { full })
    }

    fn ticks(&self, full: u64, quick: u64) -> u64 {
        self.ticks
            .unwrap_or(if self.quick { quick } else { full })
            .max(1)
    }

    fn setup(&self, game: Arc<dyn Game>, drones: usize, buffer: u32, seed: u64) -> Setup {
        Setup {
            game,
            drones,
            buffer,
            seed,
            backward: true,
            ticks: 0,
            budget: Duration::from_secs_f64(self.budget_ms / 1e3),
            step_ms: self.step_ms,
            trial_max: self.trial_max.max(1),
            canvas: None,
            verify_flight: false,
            player: self.player,
        }
    }
}

fn progress(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg} [{bar:36.cyan/blue}] {pos}/{len} gameplays, {elapsed} (eta {eta})",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// Plays every setup in parallel (the costliest first), with a progress bar.
fn play_all<M: Send + Sync + Clone>(jobs: Vec<(M, Setup, f64)>, what: &str) -> Vec<(M, Outcome)> {
    let mut jobs = jobs;
    jobs.sort_by(|a, b| b.2.total_cmp(&a.2));
    let bar = progress(jobs.len(), what);
    let out: Vec<(M, Outcome)> = jobs
        .par_iter()
        .with_max_len(1)
        .map(|(meta, setup, _)| {
            let outcome = play(setup);
            bar.inc(1);
            (meta.clone(), outcome)
        })
        .collect();
    bar.finish_and_clear();
    out
}

/// A benchmark scene whose busiest frame (probed over `ticks`) holds at most `target` pixels,
/// and as close to it as the shapes' granularity allows.
fn shapes_for(target: usize, seed: u64, ticks: u64) -> anyhow::Result<(Shapes, usize)> {
    let limits = Limits::default();
    let probe = |budget: usize| -> anyhow::Result<(Shapes, usize)> {
        let scene = Shapes::for_pixels(budget.max(1), OPTIONS, DECIDE_EVERY);
        let m = probe_max_pixels(&scene, seed, ticks, &limits)?;
        Ok((scene, m))
    };
    // Shapes show about half of their pixel budget at most; refine twice, then step down.
    let mut budget = target * 2;
    let mut best: Option<(Shapes, usize)> = None;
    for _ in 0..3 {
        let (scene, m) = probe(budget)?;
        if m <= target && best.as_ref().is_none_or(|(_, b)| m > *b) {
            best = Some((scene, m));
        }
        if m <= target && m * 100 >= target * 95 {
            break;
        }
        budget = ((budget as f64 * target as f64 / m.max(1) as f64) as usize).max(1);
    }
    while best.is_none() {
        budget = (budget * 9 / 10).max(1);
        let (scene, m) = probe(budget)?;
        if m <= target || budget == 1 {
            best = Some((scene, m));
        }
    }
    Ok(best.expect("set above"))
}

/// One row of a CSV, fields quoted where needed.
fn csv_row(fields: &[String]) -> String {
    let mut row = fields
        .iter()
        .map(|f| {
            if f.contains([',', '"', '\n']) {
                format!("\"{}\"", f.replace('"', "\"\"").replace('\n', " "))
            } else {
                f.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(",");
    row.push('\n');
    row
}

const RUN_HEADER: [&str; 24] = [
    "experiment",
    "x",
    "variant",
    "seed",
    "drones",
    "max_pixels",
    "gamma",
    "buffer",
    "ticks",
    "mean_ms",
    "median_ms",
    "p99_ms",
    "max_ms",
    "failed_ticks",
    "failure_rate",
    "error_ticks",
    "slow_ticks",
    "short_ticks",
    "short_reachable_ticks",
    "paused_ticks",
    "refused_steps",
    "max_tree_frames",
    "verdict",
    "error",
];

fn f(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        String::new()
    }
}

fn run_row(experiment: &str, x: f64, variant: &str, seed: u64, buffer: u32, o: &Outcome) -> String {
    let max = o.planning_ms.iter().copied().fold(f64::NAN, f64::max);
    csv_row(&[
        experiment.to_string(),
        format!("{x}"),
        variant.to_string(),
        seed.to_string(),
        o.drones.to_string(),
        o.max_pixels.to_string(),
        f(o.gamma()),
        buffer.to_string(),
        o.ticks.to_string(),
        f(o.mean_ms()),
        f(o.median_ms()),
        f(o.p99_ms()),
        f(max),
        o.failed.to_string(),
        f(o.failure_rate()),
        o.errors.to_string(),
        o.slow.to_string(),
        o.short.to_string(),
        o.short_reachable.to_string(),
        o.paused.to_string(),
        o.refused.to_string(),
        o.max_tree_frames.to_string(),
        o.verdict
            .as_ref()
            .map(|(_, v)| v.clone())
            .unwrap_or_default(),
        o.start_error
            .clone()
            .or_else(|| o.last_error.clone())
            .unwrap_or_default(),
    ])
}

/// Aggregates of one cell (one x, one variant) over its gameplays.
struct Cell {
    x: f64,
    variant: String,
    gameplays: usize,
    started: usize,
    drones: f64,
    gamma: f64,
    /// Mean over gameplays of the mean time per iteration, with its 95 % interval.
    mean_ms: stats::MeanCi,
    /// Pooled over every tick of the cell.
    median_ms: f64,
    p99_ms: f64,
    /// Mean over gameplays of the failure rate, with its 95 % interval.
    failure: stats::MeanCi,
    paused: usize,
    ticks: usize,
    tree_frames: f64,
}

fn cell(x: f64, variant: &str, outcomes: &[&Outcome]) -> Cell {
    let started: Vec<&&Outcome> = outcomes
        .iter()
        .filter(|o| o.start_error.is_none())
        .collect();
    let means: Vec<f64> = started
        .iter()
        .map(|o| o.mean_ms())
        .filter(|v| v.is_finite())
        .collect();
    let pooled: Vec<f64> = started
        .iter()
        .flat_map(|o| o.planning_ms.iter().copied())
        .collect();
    let failures: Vec<f64> = outcomes.iter().map(|o| o.failure_rate()).collect();
    let avg = |v: Vec<f64>| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    Cell {
        x,
        variant: variant.to_string(),
        gameplays: outcomes.len(),
        started: started.len(),
        drones: avg(outcomes.iter().map(|o| o.drones as f64).collect()),
        gamma: avg(started.iter().map(|o| o.gamma()).collect()),
        mean_ms: mean_ci(&means),
        median_ms: quantile(&pooled, 0.5),
        p99_ms: quantile(&pooled, 0.99),
        failure: mean_ci(&failures),
        paused: started.iter().map(|o| o.paused).sum(),
        ticks: started.iter().map(|o| o.ticks).sum(),
        tree_frames: avg(started.iter().map(|o| o.mean_tree_frames).collect()),
    }
}

const SUMMARY_HEADER: [&str; 16] = [
    "x",
    "variant",
    "gameplays",
    "started",
    "drones",
    "gamma",
    "mean_ms",
    "mean_ms_ci95",
    "median_ms",
    "p99_ms",
    "failure_rate",
    "failure_rate_ci95",
    "paused_ticks",
    "ticks",
    "mean_tree_frames",
    "note",
];

fn summary_row(c: &Cell, note: &str) -> String {
    csv_row(&[
        format!("{}", c.x),
        c.variant.clone(),
        c.gameplays.to_string(),
        c.started.to_string(),
        f(c.drones),
        f(c.gamma),
        f(c.mean_ms.mean),
        f(c.mean_ms.half_width),
        f(c.median_ms),
        f(c.p99_ms),
        f(c.failure.mean),
        f(c.failure.half_width),
        c.paused.to_string(),
        c.ticks.to_string(),
        f(c.tree_frames),
        note.to_string(),
    ])
}

fn header(fields: &[&str]) -> String {
    csv_row(&fields.iter().map(|s| s.to_string()).collect::<Vec<_>>())
}

/// The time and failure panels of cells grouped by variant.
fn time_figure(
    title: &str,
    x_label: &str,
    log_x: bool,
    cells: &[Cell],
    variants: &[&str],
) -> Figure {
    fn by<'a>(cells: &'a [Cell], v: &'a str) -> impl Iterator<Item = &'a Cell> + 'a {
        cells.iter().filter(move |c| c.variant == v)
    }
    let time = variants
        .iter()
        .enumerate()
        .map(|(i, v)| Series {
            label: variant_label(v).to_string(),
            color: i,
            points: by(cells, v)
                .filter(|c| c.mean_ms.n > 0)
                .map(|c| Point {
                    x: c.x,
                    y: c.mean_ms.mean,
                    lo: c.mean_ms.lo().max(0.0),
                    hi: c.mean_ms.hi(),
                })
                .collect(),
        })
        .collect();
    let failure = variants
        .iter()
        .enumerate()
        .map(|(i, v)| Series {
            label: variant_label(v).to_string(),
            color: i,
            points: by(cells, v)
                .map(|c| Point {
                    x: c.x,
                    y: 100.0 * c.failure.mean,
                    lo: (100.0 * c.failure.lo()).max(0.0),
                    hi: (100.0 * c.failure.hi()).min(100.0),
                })
                .collect(),
        })
        .collect();
    Figure {
        title: title.to_string(),
        x_label: x_label.to_string(),
        log_x,
        panels: vec![
            Panel {
                y_label: "time per iteration (ms)".into(),
                log_y: false,
                series: time,
            },
            Panel {
                y_label: "failed ticks (%)".into(),
                log_y: false,
                series: failure,
            },
        ],
    }
}

fn variant_label(v: &str) -> &str {
    match v {
        "backward" => "with backward search",
        "forward" => "without backward search",
        other => other,
    }
}

/// Markdown table of cells.
fn cell_table(x_name: &str, cells: &[Cell]) -> String {
    let mut t = format!(
        "| {x_name} | variant | drones | γ | mean ms (95% CI) | median ms | p99 ms | failed ticks | paused | gameplays started |\n|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for c in cells {
        let _ = writeln!(
            t,
            "| {} | {} | {:.0} | {:.2} | {:.1} ± {:.1} | {:.1} | {:.1} | {:.1}% | {} | {}/{} |",
            c.x,
            c.variant,
            c.drones,
            c.gamma,
            c.mean_ms.mean,
            c.mean_ms.half_width,
            c.median_ms,
            c.p99_ms,
            100.0 * c.failure.mean,
            c.paused,
            c.started,
            c.gameplays
        );
    }
    t
}

/// Fig. 4: time per iteration against drones, with and without the backward search.
fn drones(args: &Args) -> anyhow::Result<Report> {
    let sizes = args.sweep(
        &args.drones,
        vec![500, 1000, 2000],
        vec![1000, 2000, 4000, 8000, 16000],
    );
    let gameplays = args.gameplays(50);
    let ticks = args.ticks(60, 40);
    let mut jobs = Vec::new();
    for &n in &sizes {
        let target = ((n as f64 / DRONES_GAMMA).floor() as usize).max(1);
        for g in 0..gameplays {
            let seed = args.seed + g as u64;
            let (scene, _) = shapes_for(target, seed, ticks + TREE_DEPTH as u64 + 12)?;
            let game: Arc<dyn Game> = Arc::new(scene);
            for backward in [true, false] {
                let mut setup = args.setup(game.clone(), n, TREE_DEPTH, seed);
                setup.backward = backward;
                setup.ticks = ticks;
                let variant = if backward { "backward" } else { "forward" };
                jobs.push(((n, variant, seed), setup, n as f64));
            }
        }
    }
    let results = play_all(jobs, "drones");
    let mut runs = header(&RUN_HEADER);
    let mut cells = Vec::new();
    for &n in &sizes {
        for variant in ["backward", "forward"] {
            let mut mine: Vec<&(_, Outcome)> = results
                .iter()
                .filter(|((m, v, _), _)| *m == n && *v == variant)
                .collect();
            mine.sort_by_key(|((_, _, s), _)| *s);
            for ((_, _, seed), o) in &mine {
                runs.push_str(&run_row("drones", n as f64, variant, *seed, TREE_DEPTH, o));
            }
            let outcomes: Vec<&Outcome> = mine.iter().map(|(_, o)| o).collect();
            cells.push(cell(n as f64, variant, &outcomes));
        }
    }
    let mut summary = header(&SUMMARY_HEADER);
    for c in &cells {
        summary.push_str(&summary_row(c, ""));
    }
    let title = format!(
        "SPICOMP time per iteration vs drones (γ = 1.5, buffer {TREE_DEPTH}, {gameplays} gameplays × {ticks} ticks)"
    );
    let figure = time_figure(&title, "drones", true, &cells, &["backward", "forward"]);
    let mut table = cell_table("drones", &cells);
    if let (Some(b), Some(fw)) = (
        cells.iter().rev().find(|c| c.variant == "backward"),
        cells.iter().rev().find(|c| c.variant == "forward"),
    ) {
        let _ = writeln!(
            table,
            "\nat {} drones: with backward search {:.1} ms, without {:.1} ms per iteration (mean); the backward search is {}",
            b.x,
            b.mean_ms.mean,
            fw.mean_ms.mean,
            if b.mean_ms.mean < fw.mean_ms.mean {
                "faster"
            } else {
                "not faster"
            }
        );
    }
    Ok(Report {
        runs_csv: runs,
        summary_csv: summary,
        table,
        figure,
    })
}

/// Fig. 5: time per iteration against γ.
fn ratio(args: &Args) -> anyhow::Result<Report> {
    let ratios = args.sweep(
        &args.ratios,
        vec![1.05, 1.5, 3.0],
        vec![1.05, 1.1, 1.2, 1.35, 1.5, 1.75, 2.0, 2.5, 3.0],
    );
    if let Some(r) = ratios.iter().find(|r| !(r.is_finite() && **r >= 1.0)) {
        bail!("--ratios {r}: γ must be at least 1 (one drone per pixel)");
    }
    let target = args.pixels.unwrap_or(if args.quick { 200 } else { 667 });
    let gameplays = args.gameplays(50);
    let ticks = args.ticks(60, 40);
    let mut jobs = Vec::new();
    for g in 0..gameplays {
        let seed = args.seed + g as u64;
        let (scene, pixels) = shapes_for(target, seed, ticks + TREE_DEPTH as u64 + 12)?;
        let game: Arc<dyn Game> = Arc::new(scene);
        for &r in &ratios {
            let n = (pixels as f64 * r).ceil() as usize;
            let mut setup = args.setup(game.clone(), n, TREE_DEPTH, seed);
            setup.ticks = ticks;
            // Lower γ is slower: schedule it first.
            jobs.push(((r, seed), setup, 1.0 / r));
        }
    }
    let results = play_all(jobs, "ratio");
    let mut runs = header(&RUN_HEADER);
    let mut cells = Vec::new();
    for &r in &ratios {
        let mut mine: Vec<&((f64, u64), Outcome)> =
            results.iter().filter(|((x, _), _)| *x == r).collect();
        mine.sort_by_key(|((_, s), _)| *s);
        for ((_, seed), o) in &mine {
            runs.push_str(&run_row("ratio", r, "backward", *seed, TREE_DEPTH, o));
        }
        let outcomes: Vec<&Outcome> = mine.iter().map(|(_, o)| o).collect();
        let mut c = cell(r, "backward", &outcomes);
        c.gamma = r;
        cells.push(c);
    }
    let mut summary = header(&SUMMARY_HEADER);
    for c in &cells {
        summary.push_str(&summary_row(
            c,
            &format!("scene of at most {target} pixels"),
        ));
    }
    let title = format!(
        "SPICOMP time per iteration vs γ (≤ {target} pixels, buffer {TREE_DEPTH}, {gameplays} gameplays × {ticks} ticks)"
    );
    let figure = time_figure(
        &title,
        "γ = drones / max pixels in a frame",
        false,
        &cells,
        &["backward"],
    );
    Ok(Report {
        runs_csv: runs,
        summary_csv: summary,
        table: cell_table("γ", &cells),
        figure,
    })
}

/// The outcome of one n_min search.
#[derive(Clone, Debug)]
struct Search {
    buffer: u32,
    seed: u64,
    pixels: usize,
    /// The fewest drones found to plan in time; `None` when even γ = max_ratio failed.
    n_min: Option<usize>,
    probes: Vec<Outcome>,
}

/// n_min against the buffer size.
fn buffer(args: &Args) -> anyhow::Result<Report> {
    let buffers = args.sweep(
        &args.buffers,
        vec![2, 6, 12],
        vec![2, 4, 6, 8, 10, 12, 14, 16, 18, 20],
    );
    if buffers.contains(&0) {
        bail!("--buffers: a buffer needs at least 1 tick");
    }
    if !(args.max_ratio.is_finite() && args.max_ratio > 1.0) {
        bail!("--max-ratio {}: must be over 1 (e.g. 4)", args.max_ratio);
    }
    let target = args.pixels.unwrap_or(if args.quick { 80 } else { 200 });
    let gameplays = args.gameplays(50);
    let ticks = args.ticks(40, 30);
    let max_buffer = *buffers.iter().max().expect("not empty");
    let mut scenes = Vec::new();
    for g in 0..gameplays {
        let seed = args.seed + g as u64;
        let (scene, pixels) = shapes_for(target, seed, ticks + max_buffer as u64 + 12)?;
        scenes.push((seed, Arc::new(scene) as Arc<dyn Game>, pixels));
    }
    let mut tasks: Vec<(u32, u64, Arc<dyn Game>, usize)> = Vec::new();
    for &b in &buffers {
        for (seed, game, pixels) in &scenes {
            tasks.push((b, *seed, game.clone(), *pixels));
        }
    }
    // Deep buffers grow the largest trees: schedule them first.
    tasks.sort_by_key(|t| std::cmp::Reverse(t.0));
    let bar = progress(tasks.len(), "buffer (n_min searches)");
    let searches: Vec<Search> = tasks
        .par_iter()
        .with_max_len(1)
        .map(|(b, seed, game, pixels)| {
            let s = search_n_min(args, game.clone(), *b, *seed, *pixels, ticks);
            bar.inc(1);
            s
        })
        .collect();
    bar.finish_and_clear();
    let mut runs = header(&RUN_HEADER);
    let mut nmin_csv = csv_row(
        &[
            "buffer",
            "seed",
            "max_pixels",
            "n_min",
            "gamma_min",
            "probes",
        ]
        .map(String::from),
    );
    let mut by_buffer: Vec<(u32, Vec<&Search>)> = Vec::new();
    for &b in &buffers {
        let mut mine: Vec<&Search> = searches.iter().filter(|s| s.buffer == b).collect();
        mine.sort_by_key(|s| s.seed);
        for s in &mine {
            for o in &s.probes {
                runs.push_str(&run_row("buffer", b as f64, "probe", s.seed, b, o));
            }
            nmin_csv.push_str(&csv_row(&[
                b.to_string(),
                s.seed.to_string(),
                s.pixels.to_string(),
                s.n_min.map(|n| n.to_string()).unwrap_or_default(),
                s.n_min
                    .map(|n| f(n as f64 / s.pixels.max(1) as f64))
                    .unwrap_or_default(),
                s.probes.len().to_string(),
            ]));
        }
        by_buffer.push((b, mine));
    }
    let mut summary = csv_row(
        &[
            "buffer",
            "searches",
            "found",
            "n_min_mean",
            "n_min_ci95",
            "gamma_min_mean",
            "gamma_min_ci95",
            "pixels_mean",
            "failure_rate_at_max_ratio",
            "failure_rate_at_max_ratio_ci95",
            "tree_frames_at_max_ratio",
        ]
        .map(String::from),
    );
    let mut table = format!(
        "| buffer (ticks) | n_min (95% CI) | γ_min (95% CI) | found / searches | failed ticks at γ = {} | frame tree (mean frames) |\n|---|---|---|---|---|---|\n",
        args.max_ratio
    );
    let mut n_points = Vec::new();
    let mut g_points = Vec::new();
    let mut found_points = Vec::new();
    let mut top_points = Vec::new();
    for (b, mine) in &by_buffer {
        let found: Vec<&&Search> = mine.iter().filter(|s| s.n_min.is_some()).collect();
        let n = mean_ci(
            &found
                .iter()
                .map(|s| s.n_min.expect("found") as f64)
                .collect::<Vec<_>>(),
        );
        let g = mean_ci(
            &found
                .iter()
                .map(|s| s.n_min.expect("found") as f64 / s.pixels.max(1) as f64)
                .collect::<Vec<_>>(),
        );
        let pixels = mine.iter().map(|s| s.pixels as f64).sum::<f64>() / mine.len().max(1) as f64;
        // The first probe of each search flies the most drones (γ = max_ratio).
        let top: Vec<&Outcome> = mine.iter().filter_map(|s| s.probes.first()).collect();
        let top_failure = mean_ci(&top.iter().map(|o| o.failure_rate()).collect::<Vec<_>>());
        let top_tree =
            top.iter().map(|o| o.mean_tree_frames).sum::<f64>() / top.len().max(1) as f64;
        summary.push_str(&csv_row(&[
            b.to_string(),
            mine.len().to_string(),
            found.len().to_string(),
            f(n.mean),
            f(n.half_width),
            f(g.mean),
            f(g.half_width),
            f(pixels),
            f(top_failure.mean),
            f(top_failure.half_width),
            f(top_tree),
        ]));
        let (n_text, g_text) = if n.n > 0 {
            (
                format!("{:.0} ± {:.0}", n.mean, n.half_width),
                format!("{:.2} ± {:.2}", g.mean, g.half_width),
            )
        } else {
            (
                format!("none up to γ = {}", args.max_ratio),
                "–".to_string(),
            )
        };
        let _ = writeln!(
            table,
            "| {b} | {n_text} | {g_text} | {}/{} | {:.1}% ± {:.1} | {top_tree:.0} |",
            found.len(),
            mine.len(),
            100.0 * top_failure.mean,
            100.0 * top_failure.half_width,
        );
        top_points.push(Point {
            x: *b as f64,
            y: 100.0 * top_failure.mean,
            lo: (100.0 * top_failure.lo()).max(0.0),
            hi: (100.0 * top_failure.hi()).min(100.0),
        });
        if n.n > 0 {
            n_points.push(Point {
                x: *b as f64,
                y: n.mean,
                lo: n.lo(),
                hi: n.hi(),
            });
            g_points.push(Point {
                x: *b as f64,
                y: g.mean,
                lo: g.lo(),
                hi: g.hi(),
            });
        }
        found_points.push(Point::bare(
            *b as f64,
            100.0 * (1.0 - found.len() as f64 / mine.len().max(1) as f64),
        ));
    }
    summary.push('\n');
    summary.push_str(&nmin_csv);
    let figure = Figure {
        title: format!(
            "n_min vs frame buffer size (≤ {target} pixels, {gameplays} gameplays × {ticks} ticks, ≤ {:.0}% failed ticks)",
            100.0 * args.max_failure_rate
        ),
        x_label: "frame buffer size (ticks)".into(),
        log_x: false,
        panels: vec![
            Panel {
                y_label: "n_min (drones)".into(),
                log_y: false,
                series: vec![Series {
                    label: "n_min".into(),
                    color: 0,
                    points: n_points,
                }],
            },
            Panel {
                y_label: "γ_min".into(),
                log_y: false,
                series: vec![Series {
                    label: "n_min / max pixels".into(),
                    color: 2,
                    points: g_points,
                }],
            },
            Panel {
                y_label: "%".into(),
                log_y: false,
                series: vec![
                    Series {
                        label: format!("searches without n_min up to γ = {}", args.max_ratio),
                        color: 1,
                        points: found_points,
                    },
                    Series {
                        label: format!("failed ticks at γ = {}", args.max_ratio),
                        color: 3,
                        points: top_points,
                    },
                ],
            },
        ],
    };
    Ok(Report {
        runs_csv: runs,
        summary_csv: summary,
        table,
        figure,
    })
}

/// Bisection on the drone count between one drone per pixel and `max_ratio` per pixel, to
/// about 4 %.
fn search_n_min(
    args: &Args,
    game: Arc<dyn Game>,
    buffer: u32,
    seed: u64,
    pixels: usize,
    ticks: u64,
) -> Search {
    let mut probes = Vec::new();
    let mut try_drones = |n: usize| -> bool {
        let mut setup = args.setup(game.clone(), n, buffer, seed);
        setup.ticks = ticks;
        let o = play(&setup);
        let ok = o.start_error.is_none() && o.failure_rate() <= args.max_failure_rate;
        probes.push(o);
        ok
    };
    let mut lo = pixels.saturating_sub(1).max(1);
    let mut hi = (pixels as f64 * args.max_ratio).ceil() as usize;
    let n_min = if !try_drones(hi) {
        None
    } else {
        while hi - lo > 1 && (hi as f64) > lo as f64 * 1.04 {
            let mid = (lo + hi) / 2;
            if try_drones(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi)
    };
    Search {
        buffer,
        seed,
        pixels,
        n_min,
        probes,
    }
}

/// The reference implementation's demo at its drone counts.
fn gun(args: &Args) -> anyhow::Result<Report> {
    let sizes = args.sweep(
        &args.drones,
        vec![100, 500, 2000],
        REFERENCE_MS.iter().map(|r| r.0).collect(),
    );
    let limits = Limits::default();
    let spacing = args
        .spacing
        .map(|s| s as f32)
        .unwrap_or(CanvasConfig::for_limits(&limits).spacing);
    if spacing < limits.safe_distance {
        bail!(
            "--spacing {spacing}: the canvas spacing must be at least the safe distance ({} m)",
            limits.safe_distance
        );
    }
    let canvas = CanvasConfig {
        spacing,
        ..CanvasConfig::for_limits(&limits)
    };
    let gameplays = args.gameplays(5);
    let ticks = args.ticks(400, 100);
    let mut jobs = Vec::new();
    for &n in &sizes {
        let game: Arc<dyn Game> = Arc::new(Gun::for_drones(n, spacing, limits.safe_distance));
        for g in 0..gameplays {
            let seed = args.seed + g as u64;
            let mut setup = args.setup(game.clone(), n, GUN_BUFFER, seed);
            setup.ticks = ticks;
            setup.canvas = Some(canvas);
            setup.verify_flight = true;
            jobs.push(((n, seed), setup, n as f64));
        }
    }
    let results = play_all(jobs, "gun");
    let mut runs = header(&RUN_HEADER);
    let mut summary = csv_row(
        &[
            "drones",
            "gameplays",
            "started",
            "median_ms",
            "p99_ms",
            "max_ms",
            "mean_ms",
            "failure_rate",
            "paused_ticks",
            "ticks",
            "clean_verdicts",
            "mean_tree_frames",
            "max_tree_frames",
            "reference_ms",
            "canvas",
        ]
        .map(String::from),
    );
    let mut table = String::from(
        "| drones | reference ms/tick (whole-tree replan, no checks) | ours median ms | ours p99 ms | failed ticks | paused ticks | verifier: clean / gameplays | tree frames (mean, max) |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut median = Vec::new();
    let mut p99 = Vec::new();
    let mut reference = Vec::new();
    let mut failure = Vec::new();
    for &n in &sizes {
        let mut mine: Vec<&((usize, u64), Outcome)> =
            results.iter().filter(|((m, _), _)| *m == n).collect();
        mine.sort_by_key(|((_, s), _)| *s);
        for ((_, seed), o) in &mine {
            runs.push_str(&run_row("gun", n as f64, "backward", *seed, GUN_BUFFER, o));
        }
        let outcomes: Vec<&Outcome> = mine.iter().map(|(_, o)| o).collect();
        let c = cell(n as f64, "backward", &outcomes);
        let pooled: Vec<f64> = outcomes
            .iter()
            .flat_map(|o| o.planning_ms.iter().copied())
            .collect();
        let max = pooled.iter().copied().fold(f64::NAN, f64::max);
        let clean = outcomes
            .iter()
            .filter(|o| o.verdict.as_ref().is_some_and(|v| v.0))
            .count();
        let max_tree = outcomes
            .iter()
            .map(|o| o.max_tree_frames)
            .max()
            .unwrap_or(0);
        let reference_ms = REFERENCE_MS.iter().find(|r| r.0 == n).map(|r| r.1);
        let (columns, rows) = Gun::for_drones(n, spacing, limits.safe_distance).canvas_size();
        summary.push_str(&csv_row(&[
            n.to_string(),
            c.gameplays.to_string(),
            c.started.to_string(),
            f(c.median_ms),
            f(c.p99_ms),
            f(max),
            f(c.mean_ms.mean),
            f(c.failure.mean),
            c.paused.to_string(),
            c.ticks.to_string(),
            clean.to_string(),
            f(c.tree_frames),
            max_tree.to_string(),
            reference_ms.map(f).unwrap_or_default(),
            format!("{columns}x{rows} cells at {spacing:.2} m"),
        ]));
        let _ = writeln!(
            table,
            "| {n} | {} | {:.2} | {:.2} | {:.1}% | {} | {clean}/{} | {:.0}, {max_tree} |",
            reference_ms
                .map(|r| format!("{r:.0}"))
                .unwrap_or("–".into()),
            c.median_ms,
            c.p99_ms,
            100.0 * c.failure.mean,
            c.paused,
            c.gameplays,
            c.tree_frames,
        );
        if c.started > 0 {
            median.push(Point::bare(n as f64, c.median_ms.max(1e-3)));
            p99.push(Point::bare(n as f64, c.p99_ms.max(1e-3)));
        }
        if let Some(r) = reference_ms {
            reference.push(Point::bare(n as f64, r));
        }
        failure.push(Point {
            x: n as f64,
            y: 100.0 * c.failure.mean,
            lo: (100.0 * c.failure.lo()).max(0.0),
            hi: (100.0 * c.failure.hi()).min(100.0),
        });
    }
    let figure = Figure {
        title: format!(
            "gun scenario ({} px): per-tick time vs drones (buffer {GUN_BUFFER}, {gameplays} gameplays × {ticks} ticks)",
            crate::games::gun::GUN_PIXELS
        ),
        x_label: "drones".into(),
        log_x: true,
        panels: vec![
            Panel {
                y_label: "ms per tick".into(),
                log_y: true,
                series: vec![
                    Series {
                        label: "reference C++ (whole tree each tick, CPU)".into(),
                        color: 4,
                        points: reference,
                    },
                    Series {
                        label: "swarmcade median".into(),
                        color: 0,
                        points: median,
                    },
                    Series {
                        label: "swarmcade p99".into(),
                        color: 1,
                        points: p99,
                    },
                ],
            },
            Panel {
                y_label: "failed ticks (%)".into(),
                log_y: false,
                series: vec![Series {
                    label: "swarmcade".into(),
                    color: 0,
                    points: failure,
                }],
            },
        ],
    };
    Ok(Report {
        runs_csv: runs,
        summary_csv: summary,
        table,
        figure,
    })
}

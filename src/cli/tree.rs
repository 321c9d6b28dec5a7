//! `swarmcade tree`: plan a random frame tree at once with SPICOMP and verify every branch.

use crate::games::shapes::Shapes;
use anyhow::{Context, bail};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;
use swarmcade::controller::{Engine, EngineConfig};
use swarmcade::export::write_show;
use swarmcade::sim::{branch_show, branch_tracking};
use swarmcade::verify::{VerifyOptions, verify};

/// Options of `swarmcade tree`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of drones; the scene is sized for drones / 1.5 pixels.
    #[arg(long, default_value_t = 1000)]
    drones: usize,
    /// Depth of the tree in game ticks (after the lead-in, while the opening frame holds).
    #[arg(long, default_value_t = 10)]
    depth: u32,
    /// Options at each decision frame.
    #[arg(long, default_value_t = 2)]
    options: usize,
    /// Ticks between decision frames.
    #[arg(long, default_value_t = 3)]
    decide_every: u64,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Turn SPICOMP's backward search off.
    #[arg(long)]
    no_backward: bool,
    /// Largest tree accepted.
    #[arg(long, default_value_t = 4000)]
    tree_limit: usize,
    /// Write the chosen branch as a show file.
    #[arg(long)]
    export: Option<PathBuf>,
    /// Options taken at successive decision frames, 0-based, e.g. `1,0,1` (default options
    /// past the list).
    #[arg(long, value_delimiter = ',')]
    branch: Vec<usize>,
}

const LEAD_IN: u64 = 10;

/// Runs `swarmcade tree`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.options == 0 || args.options > 6 {
        bail!("--options {}: choose 1 to 6 options", args.options);
    }
    if args.decide_every == 0 {
        bail!("--decide-every 0: decisions need at least 1 tick between them (try 3)");
    }
    if let Some(&o) = args.branch.iter().find(|&&o| o >= args.options) {
        bail!(
            "--branch: option {o} does not exist (options are 0 to {})",
            args.options - 1
        );
    }
    if args.drones > swarmcade::app::MAX_DRONES {
        bail!(
            "--drones {}: at most {} drones",
            args.drones,
            swarmcade::app::MAX_DRONES
        );
    }
    let scene = Shapes::for_pixels(args.drones * 2 / 3, args.options, args.decide_every);
    let mut config = EngineConfig {
        drones: args.drones,
        buffer_depth: LEAD_IN as u32 + args.depth,
        seed: args.seed,
        tree_limit: args.tree_limit,
        lead_in_ticks: LEAD_IN,
        ..EngineConfig::default()
    };
    config.planner.backward_search = !args.no_backward;
    let started = Instant::now();
    let engine = Engine::new(Arc::new(scene), config).context("cannot plan the tree")?;
    if let Some(error) = engine.opening_error() {
        bail!("cannot plan the tree: {error}");
    }
    let planning = started.elapsed();
    let tree = engine.tree();
    let plan = engine.planner().contingency_plan();
    let branches = tree.branches();
    let limits = *engine.planner().limits();
    let hold = engine.config().planner.hold_fraction as f64 * engine.config().step;
    let verify_branch = |branch: &[swarmcade::model::FrameId]| {
        let show = branch_show(tree, plan, branch, limits, hold)?;
        let tracking = branch_tracking(tree, branch);
        let options = VerifyOptions {
            tracking,
            ..VerifyOptions::default()
        };
        Some((verify(&show, &options), show))
    };
    let mut breaches = 0;
    for (i, branch) in branches.iter().enumerate() {
        let Some((report, _)) = verify_branch(branch) else {
            bail!("branch {i} is not fully planned");
        };
        if !report.is_clean() {
            breaches += report.counts.total();
            println!("branch {i}: {}", report.verdict_line());
            for b in report.breaches.iter().take(5) {
                println!("  {b}");
            }
        }
    }
    println!(
        "frame tree: {} frames, {} branches, depth {} ticks ({} held lead-in), {} options every {} ticks",
        tree.len(),
        branches.len(),
        tree.depth(),
        LEAD_IN,
        args.options,
        args.decide_every
    );
    if let Some(path) = &args.export {
        let chosen = tree.branch_with_choices(&args.branch);
        let (_, show) = verify_branch(&chosen).context("the chosen branch is not planned")?;
        write_show(&show, path)?;
        println!("wrote branch {:?} to {}", args.branch, path.display());
    }
    let verdict = if breaches == 0 {
        "verdict: OK (every branch verified, 0 breaches)".to_string()
    } else {
        format!("verdict: {breaches} breaches")
    };
    println!(
        "drones {} · frames {} · branches {} · planning {:.1} ms · {}",
        args.drones,
        tree.len(),
        branches.len(),
        planning.as_secs_f64() * 1e3,
        verdict
    );
    Ok(if breaches == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

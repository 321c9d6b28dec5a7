//! SPICOMP's planning time on the benchmark game (`games/shapes.rs`) at a nominal γ = 1.5
//! (a pixel budget of drones / 1.5; the measured γ, about 3, is printed).
//!
//! * `frame_transformation/N`: one frame transformation — the deepest frame of a linear show
//!   (no decisions, a 12-tick buffer) is unplanned and `Spicomp::plan` plans it again, at
//!   500 … 16,000 drones.
//! * `new_leaf_level/N`: one new level of leaves of a depth-10 contingency tree with 2 options
//!   every 3 ticks (16 leaves), as each tick of a game adds, at 1,000 and 2,000 drones.
//!
//! Each iteration plans a clone of the planner, so every sample solves the same problem.
//! `cargo bench --no-default-features --bench planner`.

// criterion's macros generate undocumented functions.
#![allow(missing_docs)]

#[path = "../games/shapes.rs"]
#[allow(dead_code)]
mod shapes;

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use shapes::Shapes;
use std::sync::Arc;
use std::time::Duration;
use swarmcade::controller::{Driver, Engine, EngineConfig, run_headless};
use swarmcade::model::{FrameId, FrameTree};
use swarmcade::planner::Spicomp;

const GAMMA: f64 = 1.5;

/// The benchmark scene for `drones` at a nominal γ = 1.5: a pixel budget of drones / 1.5.
/// Shapes show about half their budget at most, so the γ measured on the buffered frames is
/// about 3 (printed with each problem).
fn scene(drones: usize, options: usize, decide_every: u64) -> Shapes {
    Shapes::for_pixels((drones as f64 / GAMMA) as usize, options, decide_every)
}

/// A planner and a tree in which the frames `unplan` picks have no plan.
fn problem(
    drones: usize,
    game: Shapes,
    depth: u32,
    warm_ticks: u64,
    unplan: impl Fn(&FrameTree) -> Vec<FrameId>,
) -> (Spicomp, FrameTree) {
    let game = Arc::new(game);
    // The first seed whose opening frames can be planned (the planner is a sampler).
    let mut engine = (1..=16)
        .find_map(|seed| {
            let config = EngineConfig {
                drones,
                buffer_depth: depth,
                seed,
                tick_budget: Duration::from_secs(30),
                ..EngineConfig::default()
            };
            Engine::new(game.clone(), config).ok()
        })
        .expect("one of 16 seeds starts the engine");
    // Fly until the tick after `warm_ticks` at which every buffered frame is planned (the
    // state a new frame arrives in), or give up after 60 more ticks and bench what there is.
    run_headless(&mut engine, &mut Driver::Idle, warm_ticks, |_, _| {});
    for _ in 0..60 {
        if engine.planner().unplanned(engine.tree()) == 0 {
            break;
        }
        engine.tick();
    }
    let tree = engine.tree().clone();
    let mut planner = engine.planner().clone();
    for f in unplan(&tree) {
        planner.unplan_subtree(&tree, f);
    }
    let pixels = engine.stats().max_pixels;
    eprintln!(
        "{drones} drones: {} frames, {} unplanned, max {pixels} pixels (γ = {:.2})",
        tree.len(),
        planner.unplanned(&tree),
        drones as f64 / pixels.max(1) as f64
    );
    if let Err(e) = planner.clone().plan(&tree) {
        eprintln!("note: at {drones} drones the benchmarked plan fails: {e}");
    }
    (planner, tree)
}

fn deepest_leaves(tree: &FrameTree) -> Vec<FrameId> {
    let leaves = tree.leaves();
    let depth = leaves.iter().map(|&l| tree.node(l).tick).max().unwrap_or(0);
    leaves
        .into_iter()
        .filter(|&l| tree.node(l).tick == depth)
        .collect()
}

fn frame_transformation(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame_transformation");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for n in [500usize, 1_000, 2_000, 5_000, 16_000] {
        let game = scene(n, 1, 1);
        let (planner, tree) = problem(n, game, 12, 16, |t| deepest_leaves(t)[..1].to_vec());
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            // By reference, so dropping the planned clone is not timed.
            b.iter_batched_ref(|| planner.clone(), |p| p.plan(&tree), BatchSize::LargeInput)
        });
    }
    group.finish();
}

fn new_leaf_level(c: &mut Criterion) {
    let mut group = c.benchmark_group("new_leaf_level");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for n in [1_000usize, 2_000] {
        let game = scene(n, 2, 3);
        let (planner, tree) = problem(n, game, 10, 16, deepest_leaves);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            // By reference, so dropping the planned clone is not timed.
            b.iter_batched_ref(|| planner.clone(), |p| p.plan(&tree), BatchSize::LargeInput)
        });
    }
    group.finish();
}

criterion_group!(benches, frame_transformation, new_leaf_level);
criterion_main!(benches);

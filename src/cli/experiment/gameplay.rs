//! One gameplay of an experiment: a seeded engine flown headless by the autoplay bot, and the
//! per-tick figures the plots are made of.

use super::stats::quantile;
use std::sync::Arc;
use std::time::{Duration, Instant};
use swarmcade::controller::{Driver, Engine, EngineConfig};
use swarmcade::game::{CanvasConfig, Game};

/// Who plays a gameplay.
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Player {
    /// The game's autoplay bot decides each decision frame at the last moment, when it is the
    /// frame shown: until then every option stays in the frame tree (the full contingency
    /// tree the planner must cover, as in the paper).
    LastMoment,
    /// The engine's autoplay driver (`swarmcade run --autoplay`): it presses at random moments,
    /// deciding decision frames up to a buffer ahead, so trees stay close to a chain.
    Autoplay,
}

/// How one gameplay is set up.
#[derive(Clone)]
pub struct Setup {
    /// The game (already sized for the experiment).
    pub game: Arc<dyn Game>,
    /// Number of drones.
    pub drones: usize,
    /// Frame buffer depth, ticks.
    pub buffer: u32,
    /// Seed of the world, the hidden drones' start, the planner and the autoplay bot.
    pub seed: u64,
    /// SPICOMP's backward search on (the paper's comparison turns it off).
    pub backward: bool,
    /// Ticks to play.
    pub ticks: u64,
    /// The engine's replan budget per tick: planning stops there (times are censored at it).
    pub budget: Duration,
    /// A tick whose replan takes longer than this (the step, `T_step`) counts as a failure.
    pub step_ms: f64,
    /// `Trial_max`.
    pub trial_max: u32,
    /// Canvas override (`None`: the engine's default for the limits).
    pub canvas: Option<CanvasConfig>,
    /// Verify the whole flight at the end with the independent verifier.
    pub verify_flight: bool,
    /// Who plays.
    pub player: Player,
}

/// What one gameplay measured.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Drones flown.
    pub drones: usize,
    /// Most pixels in any buffered frame (γ = drones / this).
    pub max_pixels: usize,
    /// Ticks played.
    pub ticks: usize,
    /// Replan time of every tick, milliseconds (the initial plan excluded).
    pub planning_ms: Vec<f64>,
    /// Ticks whose replan failed, took longer than the step or planned a frame short of
    /// pixels its parent showed.
    pub failed: usize,
    /// Ticks whose replan planned a frame short of pixels its parent showed.
    pub short: usize,
    /// Of those, ticks with a frame short of a pixel some drone could have reached in time
    /// (the others were short only of pixels no drone could reach).
    pub short_reachable: usize,
    /// Ticks whose replan returned an error (out of budget included).
    pub errors: usize,
    /// Ticks whose replan took longer than the step.
    pub slow: usize,
    /// Ticks the swarm held because the buffer ran dry.
    pub paused: usize,
    /// Steps the verifier refused before flight.
    pub refused: usize,
    /// Largest frame tree.
    pub max_tree_frames: usize,
    /// Mean frame tree size over the ticks.
    pub mean_tree_frames: f64,
    /// The engine could not start (no initial plan, no room to park...): every tick failed.
    pub start_error: Option<String>,
    /// The last planner error seen.
    pub last_error: Option<String>,
    /// The verifier's verdict on the whole flight: clean, and its one-line verdict.
    pub verdict: Option<(bool, String)>,
    /// Wall-clock seconds of the whole gameplay, setup included.
    pub wall_s: f64,
}

impl Outcome {
    /// Fraction of ticks that failed (1 when the engine could not start).
    pub fn failure_rate(&self) -> f64 {
        if self.start_error.is_some() {
            1.0
        } else {
            self.failed as f64 / self.ticks.max(1) as f64
        }
    }

    /// Mean replan time per tick, ms.
    pub fn mean_ms(&self) -> f64 {
        if self.planning_ms.is_empty() {
            return f64::NAN;
        }
        self.planning_ms.iter().sum::<f64>() / self.planning_ms.len() as f64
    }

    /// Median replan time per tick, ms.
    pub fn median_ms(&self) -> f64 {
        quantile(&self.planning_ms, 0.5)
    }

    /// 99th percentile of the replan time per tick, ms.
    pub fn p99_ms(&self) -> f64 {
        quantile(&self.planning_ms, 0.99)
    }

    /// γ, drones per most pixels in a frame.
    pub fn gamma(&self) -> f64 {
        self.drones as f64 / self.max_pixels.max(1) as f64
    }
}

/// Plays one gameplay. A start failure is recorded in [`Outcome::start_error`], and so is a
/// panic inside the engine (with its message), so one broken gameplay never ends a sweep.
pub fn play(setup: &Setup) -> Outcome {
    let started = Instant::now();
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| play_inner(setup))) {
        Ok(outcome) => outcome,
        Err(panic) => {
            let message = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Outcome {
                drones: setup.drones,
                start_error: Some(format!("the engine panicked: {message}")),
                wall_s: started.elapsed().as_secs_f64(),
                ..Outcome::default()
            }
        }
    }
}

fn play_inner(setup: &Setup) -> Outcome {
    let started = Instant::now();
    let mut config = EngineConfig {
        drones: setup.drones,
        buffer_depth: setup.buffer,
        seed: setup.seed,
        canvas: setup.canvas,
        tick_budget: setup.budget,
        // Every press taken at once, as in the paper: these experiments measure the planner on
        // the tree the player's choices leave, not the controller's waits.
        press_wait: 0.0,
        ..EngineConfig::default()
    };
    config.planner.backward_search = setup.backward;
    config.planner.trial_max = setup.trial_max;
    let mut outcome = Outcome {
        drones: setup.drones,
        ..Outcome::default()
    };
    let mut engine = match Engine::new(setup.game.clone(), config) {
        Ok(engine) => engine,
        Err(e) => {
            outcome.start_error = Some(error_chain(&e));
            outcome.wall_s = started.elapsed().as_secs_f64();
            return outcome;
        }
    };
    let mut driver = Driver::Autoplay(setup.seed ^ 0xa5a5);
    let mut roll_state = setup.seed ^ 0x1a7e_5eed;
    let mut tree_sum = 0usize;
    for _ in 0..setup.ticks {
        if engine.is_over() {
            break;
        }
        match setup.player {
            Player::Autoplay => {
                let now = engine.current_tick();
                driver.before_tick(&mut engine, now);
            }
            Player::LastMoment => {
                let tree = engine.tree();
                let open = tree
                    .node(tree.root())
                    .decision
                    .as_ref()
                    .is_some_and(|d| d.chosen.is_none());
                if open && let Some(option) = engine.autoplay_choice(splitmix(&mut roll_state)) {
                    engine.press(option);
                }
            }
        }
        let tick = engine.tick();
        let ms = tick.planning.as_secs_f64() * 1e3;
        outcome.planning_ms.push(ms);
        outcome.ticks += 1;
        let slow = ms > setup.step_ms;
        if tick.error.is_some() {
            outcome.errors += 1;
            outcome.last_error.clone_from(&tick.error);
        }
        if slow {
            outcome.slow += 1;
        }
        if tick.frames_planned_short > 0 {
            outcome.short += 1;
        }
        if tick.frames_short_reachable > 0 {
            outcome.short_reachable += 1;
        }
        if slow || tick.error.is_some() || tick.frames_planned_short > 0 {
            outcome.failed += 1;
        }
        if tick.paused {
            outcome.paused += 1;
        }
        tree_sum += tick.tree_frames;
    }
    let stats = engine.stats();
    outcome.max_pixels = stats.max_pixels;
    outcome.refused = stats.rejected_steps as usize;
    outcome.max_tree_frames = stats.max_tree_frames;
    outcome.mean_tree_frames = tree_sum as f64 / outcome.ticks.max(1) as f64;
    if setup.verify_flight {
        let report = engine.verify_flight();
        outcome.verdict = Some((report.is_clean(), report.verdict_line()));
    }
    outcome.wall_s = started.elapsed().as_secs_f64();
    outcome
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// An error and its causes on one line.
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let c_text = c.to_string();
        if !s.contains(&c_text) {
            s.push_str(": ");
            s.push_str(&c_text);
        }
        cause = c.source();
    }
    s
}

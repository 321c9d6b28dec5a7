//! `swarmcade play`: a game in a window, driven by the keyboard, the engine ticking in real
//! time and the renderer drawing every drone where its trajectory has it at that instant.

use super::common::{Clock, EngineArgs, FailArgs, SwarmArgs, build_engine, percentiles};
use super::view::view_bounds;
use crate::controller::Engine;
use crate::game::Game;
use crate::render::{DroneVisual, RenderOptions, WindowApp, run_window, sample_show};
use glam::Vec3;
use std::process::ExitCode;
use std::sync::Arc;

/// Options of `swarmcade play`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The game (see `swarmcade games`).
    pub game: String,
    #[command(flatten)]
    swarm: SwarmArgs,
    #[command(flatten)]
    engine: EngineArgs,
    #[command(flatten)]
    failures: FailArgs,
    /// When the window closes, export the flown show to Skybrush (.skyc).
    #[arg(long)]
    skyc: Option<std::path::PathBuf>,
}

/// The running game as the window sees it.
struct PlayApp {
    game: Arc<dyn Game>,
    swarm: SwarmArgs,
    engine_args: EngineArgs,
    engine: Engine,
    failures: FailArgs,
    /// Show time at the last call, and the wall-clock time it corresponds to.
    show_time: f64,
    last_now: Option<f64>,
    paused: bool,
    drones: Vec<DroneVisual>,
    skyc: Option<std::path::PathBuf>,
}

impl Drop for PlayApp {
    /// The window closed: export what was flown, if asked to.
    fn drop(&mut self) {
        if let Some(path) = &self.skyc {
            let (show, _) = self.engine.finished_show();
            let options = crate::export::SkycOptions::default();
            match crate::export::write_skyc(&show, path, &options) {
                Ok(_) => println!("wrote {}", path.display()),
                Err(e) => eprintln!("error: {e}"),
            }
        }
    }
}

impl PlayApp {
    fn restart(&mut self) {
        if let Ok(engine) = build_engine(
            self.game.clone(),
            &self.swarm,
            &self.engine_args,
            600,
            Clock::Live,
            true,
        ) {
            self.engine = engine;
            self.show_time = 0.0;
        }
    }
}

impl WindowApp for PlayApp {
    fn title(&self) -> String {
        format!("swarmcade — {}", self.game.title())
    }

    fn scene(&mut self, now: f64) -> (Vec<DroneVisual>, Vec<String>) {
        let dt = self
            .last_now
            .map_or(0.0, |last| (now - last).clamp(0.0, 0.25));
        self.last_now = Some(now);
        if !self.paused {
            self.show_time += dt;
        }
        let step = self.engine.config().step;
        // Keep the flight one step ahead of the clock, so the step being drawn is planned.
        while !self.paused
            && !self.engine.is_over()
            && self.engine.current_tick() as f64 * step <= self.show_time
        {
            let due = self.failures.due(self.engine.current_tick());
            if due > 0 {
                self.engine.fail_drones(due);
            }
            self.engine.tick();
        }
        sample_show(self.engine.show(), self.show_time, &mut self.drones);
        let stats = self.engine.stats();
        let (median, p99, _) = percentiles(&stats.planning_ms);
        let last = stats.planning_ms.last().copied().unwrap_or(0.0);
        let (latency, _, _) = percentiles(&stats.latencies);
        let mut lines = vec![
            format!(
                "{}  score {}",
                self.game.title(),
                self.engine.current_world().score
            ),
            format!("planning {last:.1} ms (median {median:.1}, p99 {p99:.1})"),
            format!(
                "misses {}  held ticks {}  tree {} frames",
                stats.misses,
                stats.pauses,
                self.engine.tree().len()
            ),
            format!(
                "hidden drones {}  input latency {latency:.2} s",
                stats.hidden_drones.last().copied().unwrap_or(0)
            ),
        ];
        let keys: Vec<String> = self
            .game
            .key_bindings()
            .iter()
            .map(|b| format!("{} {}", b.key, b.option))
            .collect();
        lines.push(format!("keys: {}  P pause  R restart", keys.join("  ")));
        if self.paused {
            lines.push("paused".into());
        }
        (self.drones.clone(), lines)
    }

    fn key(&mut self, key: &str) {
        match key {
            "P" => self.paused = !self.paused,
            "R" => self.restart(),
            _ => {
                let at = self.show_time;
                self.engine.press_key(key, at);
            }
        }
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        view_bounds(&self.engine)
    }
}

/// Runs `swarmcade play`.
pub fn run(app: &super::App, args: Args) -> anyhow::Result<ExitCode> {
    // A wrong name is the first thing to say, display or not.
    let game = app.find_game(&args.game, args.swarm.drones)?;
    if !crate::render::display_available() {
        anyhow::bail!(crate::render::RenderError::NoDisplay);
    }
    let mut args = args;
    // A player would rather see a pixel missing for a moment than a frozen game.
    args.engine.degrade_after.get_or_insert(5);
    let engine = build_engine(
        game.clone(),
        &args.swarm,
        &args.engine,
        600,
        Clock::Live,
        true,
    )?;
    let app = PlayApp {
        game,
        swarm: args.swarm,
        engine_args: args.engine,
        engine,
        failures: args.failures,
        show_time: 0.0,
        last_now: None,
        paused: false,
        drones: Vec::new(),
        skyc: args.skyc,
    };
    run_window(Box::new(app), RenderOptions::default())?;
    Ok(ExitCode::SUCCESS)
}

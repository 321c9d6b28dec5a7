//! `play`: a game in a window, driven by the keyboard. The engine runs on its own thread at
//! the tick rate (a replan never stops the drawing); the window draws, at the display's rate,
//! every drone where the latest flown trajectories have it at that instant.

use super::common::{Clock, EngineArgs, FailArgs, SwarmArgs, build_engine, percentiles};
use super::view::view_bounds;
use crate::controller::Engine;
use crate::game::Game;
use crate::model::{DroneTrack, Show};
use crate::motion::Trajectory;
use crate::render::{DroneVisual, RenderOptions, WindowApp, run_window, sample_show};
use glam::Vec3;
use std::process::ExitCode;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Options of `play`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The game (see `games`).
    pub game: String,
    #[command(flatten)]
    swarm: SwarmArgs,
    #[command(flatten)]
    engine: EngineArgs,
    #[command(flatten)]
    failures: FailArgs,
    /// When the window closes, export the flown show to Skybrush (.skyc). Only then is the
    /// whole flight kept in memory; otherwise memory stays flat however long the game.
    #[arg(long)]
    skyc: Option<std::path::PathBuf>,
}

/// Show time against the wall clock; paused, it stands still.
#[derive(Copy, Clone, Debug)]
struct ShowClock {
    /// Show time at `since`.
    base: f64,
    since: Instant,
    paused: bool,
}

impl ShowClock {
    fn start() -> ShowClock {
        ShowClock {
            base: 0.0,
            since: Instant::now(),
            paused: false,
        }
    }

    fn now(&self) -> f64 {
        if self.paused {
            self.base
        } else {
            self.base + self.since.elapsed().as_secs_f64()
        }
    }

    fn toggle_pause(&mut self) {
        self.base = self.now();
        self.since = Instant::now();
        self.paused = !self.paused;
    }
}

/// What the engine thread last flew, for the window to draw.
struct Flown {
    /// The recent flight: every drone's trajectory and lights over the last second or so.
    show: Show,
    /// Show time up to which the flight is planned (the window draws no further).
    until: f64,
    /// The engine's overlay lines.
    lines: Vec<String>,
}

/// What the two threads share.
struct Shared {
    clock: ShowClock,
    flown: Option<Flown>,
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A panicked engine thread leaves the data as it was: still fine to read.
    shared.lock().unwrap_or_else(|e| e.into_inner())
}

/// From the window to the engine thread.
enum ToEngine {
    Key(String),
    Pause,
    Restart,
}

/// How a game went, for the line printed on exit.
struct Summary {
    score: i64,
    tick: u64,
    over: bool,
    held: u32,
    misses: u32,
    latency_median: f64,
    presses: usize,
    /// Presses that waited for the plan to cover their future.
    waited: u32,
}

/// Durations in a fixed histogram (0.1 ms buckets up to 1 s): flat memory, any length.
struct MsHistogram {
    buckets: Vec<u32>,
    count: u64,
}

impl MsHistogram {
    const BUCKET_MS: f64 = 0.1;

    fn new() -> MsHistogram {
        MsHistogram {
            buckets: vec![0; 10_001],
            count: 0,
        }
    }

    fn add(&mut self, ms: f64) {
        let i = ((ms / Self::BUCKET_MS) as usize).min(self.buckets.len() - 1);
        self.buckets[i] += 1;
        self.count += 1;
    }

    /// The 99th percentile in ms (the upper edge of its bucket).
    fn p99_ms(&self) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let want = (self.count as f64 * 0.99).ceil() as u64;
        let mut seen = 0u64;
        for (i, &n) in self.buckets.iter().enumerate() {
            seen += n as u64;
            if seen >= want {
                return (i + 1) as f64 * Self::BUCKET_MS;
            }
        }
        self.buckets.len() as f64 * Self::BUCKET_MS
    }
}

/// The window's frames: the time from one frame to the next, and the part of it spent
/// drawing (acquire, encode, submit, present). A frame time well above the drawing time means
/// the window waited on something else, such as a replan.
struct FrameTimes {
    intervals: MsHistogram,
    drawing: MsHistogram,
    last: Option<Instant>,
}

impl FrameTimes {
    fn new() -> FrameTimes {
        FrameTimes {
            intervals: MsHistogram::new(),
            drawing: MsHistogram::new(),
            last: None,
        }
    }

    /// A frame starts at `now`.
    fn frame_started(&mut self, now: Instant) {
        if let Some(last) = self.last {
            self.intervals
                .add(now.duration_since(last).as_secs_f64() * 1e3);
        }
        self.last = Some(now);
    }

    /// One line: "frame time p99 17.2 ms, drawing p99 16.9 ms".
    fn describe(&self) -> String {
        format!(
            "frame time p99 {:.1} ms, drawing p99 {:.1} ms",
            self.intervals.p99_ms(),
            self.drawing.p99_ms()
        )
    }
}

/// The window side: draws what the engine thread flew, forwards keys to it.
struct PlayApp {
    title: String,
    shared: Arc<Mutex<Shared>>,
    to_engine: Sender<ToEngine>,
    bounds: (Vec3, Vec3),
    drones: Vec<DroneVisual>,
    frames: Arc<Mutex<FrameTimes>>,
}

impl WindowApp for PlayApp {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn scene(&mut self, _now: f64) -> (Vec<DroneVisual>, Vec<String>) {
        let frame_times = {
            let mut frames = self.frames.lock().unwrap_or_else(|e| e.into_inner());
            frames.frame_started(Instant::now());
            frames.describe()
        };
        let shared = lock(&self.shared);
        let mut lines = Vec::new();
        if let Some(flown) = &shared.flown {
            // Never past what is flown: a late engine holds the picture, it does not guess.
            let t = shared.clock.now().min(flown.until);
            sample_show(&flown.show, t, &mut self.drones);
            lines.extend(flown.lines.iter().cloned());
        }
        lines.push(format!(
            "{frame_times} (a 60 Hz display refreshes every 16.7 ms)"
        ));
        if shared.clock.paused {
            lines.push("paused (P to go on)".into());
        }
        (self.drones.clone(), lines)
    }

    fn drawn(&mut self, seconds: f64) {
        let mut frames = self.frames.lock().unwrap_or_else(|e| e.into_inner());
        frames.drawing.add(seconds * 1e3);
    }

    fn key(&mut self, key: &str) {
        let message = match key {
            "P" => ToEngine::Pause,
            "R" => ToEngine::Restart,
            _ => ToEngine::Key(key.to_string()),
        };
        // The engine thread gone (it failed) is reported when the window closes.
        let _ = self.to_engine.send(message);
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }
}

/// The recent stretch of a show: from the last waypoint and light key at or before `from` on.
fn recent(show: &Show, from: f64) -> Show {
    let drones = show
        .drones
        .iter()
        .map(|d| {
            let waypoints = d.path.waypoints();
            let first = waypoints.partition_point(|w| w.t <= from).saturating_sub(1);
            let path =
                Trajectory::new(waypoints[first..].to_vec()).unwrap_or_else(|_| d.path.clone());
            let key = d.lights.partition_point(|k| k.t <= from).saturating_sub(1);
            DroneTrack {
                path,
                lights: d.lights[key..].to_vec(),
            }
        })
        .collect();
    Show {
        step: show.step,
        limits: show.limits,
        drones,
        frames: Vec::new(),
    }
}

/// The engine's overlay lines, each figure with what is normal for it.
fn overlay_lines(engine: &Engine, title: &str) -> Vec<String> {
    let stats = engine.stats();
    let (median, p99, _) = percentiles(&stats.planning_ms);
    let (latency, _, _) = percentiles(&stats.latencies);
    let keys: Vec<String> = engine
        .game()
        .key_bindings()
        .iter()
        .map(|b| format!("{} {}", b.key, b.option))
        .collect();
    vec![
        format!(
            "{title}  score {}  tick {}",
            engine.current_world().score,
            engine.current_tick()
        ),
        format!(
            "planning median {median:.1} ms, p99 {p99:.1} ms (within the 100 ms tick is on time)"
        ),
        format!(
            "late replans {}  held ticks {} (the swarm waits safely; 0 is best)",
            stats.misses, stats.pauses
        ),
        format!(
            "input latency {latency:.2} s (press to picture; the game's decision cadence, 0.1-0.7 s)"
        ),
        format!(
            "tree {} frames  hidden drones {}",
            engine.tree().len(),
            stats.hidden_drones.last().copied().unwrap_or(0)
        ),
        format!("keys: {}  P pause  R restart", keys.join("  ")),
    ]
}

/// Everything the engine thread needs to (re)start the game.
struct EngineSetup {
    game: Arc<dyn Game>,
    swarm: SwarmArgs,
    engine: EngineArgs,
    failures: FailArgs,
    skyc: Option<std::path::PathBuf>,
}

impl EngineSetup {
    fn build(&self) -> anyhow::Result<Engine> {
        build_engine(
            self.game.clone(),
            &self.swarm,
            &self.engine,
            600,
            Clock::Live,
            self.skyc.is_some(),
        )
    }
}

/// The engine thread: ticks at the tick rate, one tick ahead of the show clock so the step
/// being drawn is always flown, and publishes the recent flight after every tick. Returns when
/// the window hangs up.
fn run_engine(
    setup: EngineSetup,
    mut engine: Engine,
    shared: Arc<Mutex<Shared>>,
    from_window: Receiver<ToEngine>,
) -> (Engine, Summary) {
    let title = setup.game.title();
    let step = engine.config().step;
    let publish = |engine: &Engine, shared: &Mutex<Shared>| {
        let until = engine.current_tick() as f64 * step;
        let flown = Flown {
            show: recent(engine.show(), until - 1.0),
            until,
            lines: overlay_lines(engine, title),
        };
        lock(shared).flown = Some(flown);
    };
    publish(&engine, &shared);
    loop {
        let clock = lock(&shared).clock;
        let wait = if clock.paused || engine.is_over() {
            Duration::from_millis(100)
        } else {
            let due = (engine.current_tick() as f64 - 1.0) * step;
            Duration::from_secs_f64((due - clock.now()).clamp(0.0, step))
        };
        match from_window.recv_timeout(wait) {
            Ok(ToEngine::Key(key)) => {
                engine.press_key(&key, clock.now());
            }
            Ok(ToEngine::Pause) => lock(&shared).clock.toggle_pause(),
            Ok(ToEngine::Restart) => match setup.build() {
                Ok(fresh) => {
                    engine = fresh;
                    lock(&shared).clock = ShowClock::start();
                    publish(&engine, &shared);
                }
                Err(e) => eprintln!("error: cannot restart: {e}"),
            },
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        loop {
            let clock = lock(&shared).clock;
            if clock.paused
                || engine.is_over()
                || (engine.current_tick() as f64 - 1.0) * step > clock.now()
            {
                break;
            }
            let due = setup.failures.due(engine.current_tick());
            if due > 0 {
                engine.fail_drones(due);
            }
            engine.tick();
            publish(&engine, &shared);
        }
    }
    let stats = engine.stats();
    let (latency_median, _, _) = percentiles(&stats.latencies);
    let summary = Summary {
        score: engine.current_world().score,
        tick: engine.current_tick(),
        over: engine.is_over(),
        held: stats.pauses,
        misses: stats.misses,
        latency_median,
        presses: stats.latencies.len(),
        waited: stats.waited_presses,
    };
    (engine, summary)
}

/// Runs `play`.
pub fn run(app: &super::App, args: Args) -> anyhow::Result<ExitCode> {
    // A wrong name is the first thing to say, display or not.
    let game = app.find_game(&args.game, args.swarm.drones)?;
    if !crate::render::display_available() {
        anyhow::bail!(crate::render::RenderError::NoDisplay);
    }
    // The longest hold is the engine's default (`--degrade-after`): a player would rather see
    // a pixel missing for a moment than a frozen game.
    let engine_args = args.engine;
    let setup = EngineSetup {
        game: game.clone(),
        swarm: args.swarm,
        engine: engine_args,
        failures: args.failures,
        skyc: args.skyc.clone(),
    };
    let engine = setup.build()?;
    let bounds = view_bounds(&engine);
    let shared = Arc::new(Mutex::new(Shared {
        clock: ShowClock::start(),
        flown: None,
    }));
    let (to_engine, from_window) = mpsc::channel();
    let frames = Arc::new(Mutex::new(FrameTimes::new()));
    let engine_thread = {
        let shared = shared.clone();
        std::thread::Builder::new()
            .name("engine".into())
            .spawn(move || run_engine(setup, engine, shared, from_window))?
    };
    let window = PlayApp {
        title: format!("swarmcade — {}", game.title()),
        shared,
        to_engine,
        bounds,
        drones: Vec::new(),
        frames: frames.clone(),
    };
    // Closing the window drops the app and with it the channel: the engine thread ends.
    let shown = run_window(Box::new(window), RenderOptions::default());
    let (engine, summary) = engine_thread
        .join()
        .map_err(|_| anyhow::anyhow!("the engine thread panicked"))?;
    shown?;
    let frames = frames.lock().unwrap_or_else(|e| e.into_inner());
    println!(
        "{}: score {}, {} at tick {}; held ticks {}, late replans {}; input latency median {:.2} s over {} presses ({} waited for their plan); {} over {} frames",
        game.name(),
        summary.score,
        if summary.over { "game over" } else { "quit" },
        summary.tick,
        summary.held,
        summary.misses,
        summary.latency_median,
        summary.presses,
        summary.waited,
        frames.describe(),
        frames.intervals.count
    );
    if let Some(path) = &args.skyc {
        let (show, _) = engine.finished_show();
        crate::export::write_skyc(&show, path, &crate::export::SkycOptions::default())?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn p99_is_the_upper_edge_of_the_bucket_holding_the_99th_percentile() {
        let mut h = MsHistogram::new();
        assert_eq!(h.p99_ms(), 0.0);
        for _ in 0..99 {
            h.add(16.66);
        }
        h.add(250.0);
        assert!((h.p99_ms() - 16.7).abs() < 1e-9, "{}", h.p99_ms());
        h.add(250.0);
        assert!((h.p99_ms() - 250.1).abs() < 1e-9, "{}", h.p99_ms());
        h.add(5_000.0);
        assert_eq!(
            h.buckets[h.buckets.len() - 1],
            1,
            "beyond 1 s goes in the last bucket"
        );
    }

    #[test]
    fn frame_times_are_intervals_between_frame_starts() {
        let mut frames = FrameTimes::new();
        let start = Instant::now();
        for i in 0..4 {
            frames.frame_started(start + Duration::from_millis(20 * i));
            frames.drawing.add(12.0);
        }
        assert_eq!(frames.intervals.count, 3, "the first frame has no interval");
        assert_eq!(
            frames.describe(),
            "frame time p99 20.1 ms, drawing p99 12.1 ms"
        );
    }
}

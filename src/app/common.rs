//! Options several commands share, spelled the same everywhere, and the helpers behind them.

use anyhow::{Context, bail};

use crate::controller::{Driver, Engine, EngineConfig, InputScript, probe_max_pixels};
use crate::game::Game;
use crate::motion::Limits;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// How many drones: a count, or a ratio to the most pixels in a frame.
#[derive(clap::Args, Debug, Clone)]
pub struct SwarmArgs {
    /// Number of drones (default: the game's own).
    #[arg(long, conflicts_with = "ratio")]
    pub drones: Option<usize>,
    /// Drones per the most pixels in a frame (the paper's γ), instead of --drones.
    #[arg(long)]
    pub ratio: Option<f64>,
    /// Seed: the same seed and inputs give the same show.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Who plays.
#[derive(clap::Args, Debug, Clone)]
pub struct InputArgs {
    /// A script of `TICK OPTION` lines (`#` comments).
    #[arg(long, conflicts_with = "autoplay")]
    pub inputs: Option<PathBuf>,
    /// Let the game's bot play, with this seed.
    #[arg(long)]
    pub autoplay: Option<u64>,
    /// How often the bot acts on each of its two chances before a decision, N/M: at the
    /// default 1/2 about a quarter of its choices go unmade (the decision's default, as a
    /// hesitating player's); 1/1 makes every choice.
    #[arg(long, default_value = "1/2", requires = "autoplay")]
    pub autoplay_odds: crate::controller::PressOdds,
}

/// Engine tuning.
#[derive(clap::Args, Debug, Clone)]
pub struct EngineArgs {
    /// Frame buffer depth in ticks.
    #[arg(long, default_value_t = crate::controller::DEFAULT_BUFFER_DEPTH)]
    pub buffer: u32,
    /// Largest frame tree accepted.
    #[arg(long, default_value_t = DEFAULT_TREE_LIMIT)]
    pub tree_limit: usize,
    /// Planner trials per frame before backtracking (Trial_max).
    #[arg(long, default_value_t = DEFAULT_TRIAL_MAX)]
    pub trial_max: u32,
    /// Turn SPICOMP's backward search (RelocateHidden) off.
    #[arg(long)]
    pub no_backward: bool,
    /// Replan budget per tick in wall-clock milliseconds: the planner stops there, as in a
    /// live show (the default of `play`, 100 ms). The show then depends on the machine's speed.
    #[arg(long)]
    pub budget_ms: Option<f64>,
    /// Replan budget per tick in conflict queries, the planner's unit of work (about 1.1 µs
    /// each on a 2-core laptop-class machine): the same seed and inputs give the same show on
    /// any machine under any load; a replan that takes longer than the tick counts as a miss.
    /// The default of the headless commands (run, screenshot, record): 60000.
    #[arg(long, conflicts_with_all = ["budget_ms", "trial_budget"])]
    pub work_budget: Option<u64>,
    /// Replan budget per tick in planner trials (deterministic too, but a trial costs from
    /// microseconds to milliseconds).
    #[arg(long, conflicts_with = "budget_ms")]
    pub trial_budget: Option<u32>,
    /// The longest hold, in ticks: when the planner falls behind the swarm holds at most this
    /// long, then the frame it is stuck on goes short of the pixels the planner cannot serve
    /// (that frame alone; reported, safe) so the game goes on. 0: hold as long as it takes
    /// (no frame goes short, not even on time: every flown frame complete, however long the
    /// game freezes).
    #[arg(long, default_value_t = crate::controller::DEFAULT_LONGEST_HOLD)]
    pub degrade_after: u32,
    /// Hold before a frame goes short: by default a frame due next tick that the planner
    /// cannot serve whole goes short at once (reported) and the swarm holds only where not
    /// even that is planned; with this flag it holds first, up to `--degrade-after` ticks.
    #[arg(long)]
    pub hold_before_short: bool,
    /// Longest a press waits, in seconds, for the plan to cover the future it chooses: while
    /// that future runs out of plan sooner than the default's, the game goes on with the
    /// decision's default and the press waits for the plan (or this long), instead of the
    /// swarm holding when the unplanned frame comes. 0: every press taken at once.
    #[arg(long, default_value_t = crate::controller::DEFAULT_PRESS_WAIT)]
    pub press_wait: f64,
}

impl InputArgs {
    /// The driver these options ask for, checked against the game's options.
    pub fn driver(&self, game: &dyn Game) -> anyhow::Result<Driver> {
        if let Some(path) = &self.inputs {
            let script = InputScript::read(path)?;
            let mut world = crate::game::World::new(1, 1, 0);
            let (c, r) = game.canvas_size();
            world = crate::game::World::new(c, r, world.random_u64());
            game.init(&mut world);
            let mut valid: Vec<&str> = Vec::new();
            for t in 0..64 {
                if let Some(d) = game.decision(&world) {
                    for o in d.options {
                        if !valid.contains(&o) {
                            valid.push(o);
                        }
                    }
                }
                crate::game::step_world(game, &mut world, None);
                let _ = t;
            }
            if !valid.is_empty() {
                script.check_options(&valid, &path.display().to_string())?;
            }
            Ok(Driver::Script(script))
        } else if let Some(seed) = self.autoplay {
            Ok(
                if self.autoplay_odds == crate::controller::PressOdds::HESITANT {
                    Driver::Autoplay(seed)
                } else {
                    Driver::AutoplayWith {
                        state: seed,
                        odds: self.autoplay_odds,
                    }
                },
            )
        } else {
            Ok(Driver::Idle)
        }
    }
}

/// Drone failures to inject: `--fail "TICK:COUNT[,TICK:COUNT…]"`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct FailArgs {
    /// Lose drones mid-show: at tick TICK, COUNT random drones (lit or dark) stop and hold
    /// where they are, e.g. `--fail 100:5,400:20`.
    #[arg(long, value_parser = parse_failures)]
    pub fail: Option<Failures>,
}

/// Parsed `--fail` schedule: `(tick, drones)` pairs.
#[derive(Debug, Clone, Default)]
pub struct Failures(pub Vec<(u64, usize)>);

impl FailArgs {
    /// The failures due at `tick`, if any.
    pub fn due(&self, tick: u64) -> usize {
        self.fail
            .iter()
            .flat_map(|f| f.0.iter())
            .filter(|(t, _)| *t == tick)
            .map(|(_, n)| n)
            .sum()
    }
}

fn parse_failures(text: &str) -> Result<Failures, String> {
    text.split(',')
        .map(|item| {
            let (tick, count) = item
                .trim()
                .split_once(':')
                .ok_or_else(|| format!("`{item}` is not TICK:COUNT, e.g. 100:5"))?;
            let tick = tick
                .parse()
                .map_err(|_| format!("`{tick}` in `{item}` is not a tick number"))?;
            let count = count
                .parse()
                .map_err(|_| format!("`{count}` in `{item}` is not a drone count"))?;
            Ok((tick, count))
        })
        .collect::<Result<Vec<_>, String>>()
        .map(Failures)
}

/// Plays `ticks` ticks headless, injecting failures when due; `each` runs after every tick.
pub fn play_with_failures(
    engine: &mut Engine,
    driver: &mut Driver,
    failures: &FailArgs,
    ticks: u64,
    mut each: impl FnMut(&Engine, &crate::controller::TickReport),
) {
    for _ in 0..ticks {
        if engine.is_over() {
            break;
        }
        let tick = engine.current_tick();
        let due = failures.due(tick);
        if due > 0 {
            engine.fail_drones(due);
        }
        driver.before_tick(engine, tick);
        let report = engine.tick();
        each(engine, &report);
    }
}

/// Prints a tick whose replan failed or that held, and why (the `--verbose` line).
pub fn print_troubled_tick(tick: &crate::controller::TickReport) {
    if tick.missed || tick.paused {
        println!(
            "tick {}: {:.1} ms{}{}",
            tick.tick,
            tick.planning.as_secs_f64() * 1e3,
            if tick.paused {
                ", held (buffer dry)"
            } else {
                ""
            },
            tick.error
                .as_deref()
                .map(|e| format!(", {e}"))
                .unwrap_or_default()
        );
    }
}

/// The largest swarm accepted (the largest show flown had about 15,900 drones).
pub const MAX_DRONES: usize = 100_000;

/// Conflict queries per tick's replan for the headless commands: about 70 ms of planning on
/// this project's 2-core machine, inside the 100 ms tick (see docs/experiments.md).
pub const DEFAULT_WORK_BUDGET: u64 = 60_000;

/// The largest frame tree accepted by default (`--tree-limit`).
pub const DEFAULT_TREE_LIMIT: usize = 4000;

/// Planner trials per frame before backtracking by default (`--trial-max`, Trial_max).
pub const DEFAULT_TRIAL_MAX: u32 = 20;

/// What stops each tick's replan when neither `--budget-ms` nor `--trial-budget` says.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Clock {
    /// The wall clock (100 ms), as a live show must: `play`.
    #[cfg_attr(not(feature = "render"), allow(dead_code))]
    Live,
    /// [`DEFAULT_WORK_BUDGET`] conflict queries, so the same seed and inputs give the same
    /// show.
    Deterministic,
}

/// Builds the engine for a game from the shared options. `keep_flight`: keep the whole flown
/// show (to export it); otherwise memory stays flat however long the run.
pub fn build_engine(
    game: Arc<dyn Game>,
    swarm: &SwarmArgs,
    engine: &EngineArgs,
    ticks: u64,
    clock: Clock,
    keep_flight: bool,
) -> anyhow::Result<Engine> {
    let limits = Limits::default();
    let drones = match (swarm.drones, swarm.ratio) {
        (Some(n), _) => n,
        (None, Some(ratio)) => {
            if !(ratio.is_finite() && ratio >= 1.0) {
                bail!(
                    "--ratio {ratio}: γ must be at least 1 (one drone per pixel), e.g. --ratio 1.5"
                );
            }
            let pixels = probe_max_pixels(
                game.as_ref(),
                swarm.seed,
                ticks + engine.buffer as u64,
                &limits,
            )?;
            let wanted = (pixels as f64 * ratio).ceil();
            if wanted > MAX_DRONES as f64 {
                bail!(
                    "--ratio {ratio}: {pixels} pixels × {ratio} is more drones than this engine flies ({MAX_DRONES}); use --ratio {:.1} or less",
                    (MAX_DRONES as f64 / pixels.max(1) as f64 * 10.0).floor() / 10.0
                );
            }
            wanted as usize
        }
        (None, None) => game.default_drones(),
    };
    if engine.buffer == 0 {
        bail!("--buffer 0: the frame buffer needs at least 1 tick (try --buffer 12)");
    }
    if let Some(ms) = engine.budget_ms
        && !(ms.is_finite() && ms > 0.0 && ms <= 60_000.0)
    {
        bail!("--budget-ms {ms}: give a time budget from 0 to 60000 ms (the tick is 100 ms)");
    }
    if drones > MAX_DRONES {
        bail!(
            "{drones} drones is more than this engine flies ({MAX_DRONES}); use --drones {MAX_DRONES} or fewer"
        );
    }
    let mut config = EngineConfig {
        drones,
        buffer_depth: engine.buffer,
        seed: swarm.seed,
        tree_limit: engine.tree_limit,
        ..EngineConfig::default()
    };
    config.planner.trial_max = engine.trial_max.max(1);
    if let Some(ms) = engine.budget_ms {
        config.tick_budget = Duration::from_secs_f64(ms / 1e3);
    } else if let Some(trials) = engine.trial_budget {
        config.planner.trial_budget = Some(trials.max(1));
    } else if let Some(queries) = engine.work_budget {
        config.planner.work_budget = Some(queries.max(1));
    } else if clock == Clock::Deterministic {
        config.planner.work_budget = Some(DEFAULT_WORK_BUDGET);
    }
    config.planner.backward_search = !engine.no_backward;
    config.degrade_after_held = (engine.degrade_after > 0).then_some(engine.degrade_after);
    config.short_when_due = !engine.hold_before_short;
    config.press_wait = engine.press_wait.max(0.0);
    config.keep_flight = keep_flight;
    Engine::new(game, config).context("cannot start the game")
}

/// `key: n` for each entry of a count by key (held ticks by cause, say), joined by
/// `separator`.
pub fn counts_by_key(counts: &std::collections::BTreeMap<String, u32>, separator: &str) -> String {
    counts
        .iter()
        .map(|(key, n)| format!("{key}: {n}"))
        .collect::<Vec<_>>()
        .join(separator)
}

/// Median, 99th percentile and maximum of a list of figures.
pub fn percentiles(values: &[f64]) -> (f64, f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), v[v.len() - 1])
}

/// Checks, before any work, that the folder an output file goes in exists: the error names the
/// missing folder and the option, not a temporary file written on the way.
pub fn check_output_folder(path: &std::path::Path, option: &str) -> anyhow::Result<()> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => return Ok(()),
    };
    if folder.exists() && !folder.is_dir() {
        bail!(
            "{option} {}: {} is a file, not a folder",
            path.display(),
            folder.display()
        );
    }
    if !folder.is_dir() {
        bail!(
            "{option} {}: the folder {} does not exist (create it first)",
            path.display(),
            folder.display()
        );
    }
    Ok(())
}

/// What a game asks of the planner, for the start of `run`: the hopping pixels per tick (each
/// needs a hidden drone waiting where it lands), which sprites hop, found by playing the bot on
/// the bare world for up to `ticks` ticks with `seed`.
pub fn hops_line(game: &dyn Game, seed: u64, ticks: u64) -> String {
    use crate::game::{Motion, World, bot_plays_watched};
    use std::collections::BTreeMap;
    let cells = |w: &World| -> BTreeMap<crate::game::EntityId, (glam::Vec2, usize, String)> {
        w.entities()
            .iter()
            .filter(|e| e.motion == Motion::Hopping && !e.sprite.pixels.is_empty())
            .map(|e| {
                (
                    e.id,
                    (
                        e.position.round(),
                        e.sprite.pixels.len(),
                        format!("{:?}", e.tag),
                    ),
                )
            })
            .collect()
    };
    let mut before: Option<BTreeMap<_, _>> = None;
    let mut per_tick: Vec<f64> = Vec::new();
    let mut by_sprite: BTreeMap<String, usize> = BTreeMap::new();
    bot_plays_watched(game, seed, ticks, |world| {
        let now = cells(world);
        if let Some(before) = &before {
            let mut hops = 0;
            for (id, (at, pixels, tag)) in &now {
                if before.get(id).is_none_or(|(was, _, _)| was != at) {
                    hops += pixels;
                    *by_sprite.entry(tag.clone()).or_default() += pixels;
                }
            }
            per_tick.push(hops as f64);
        }
        before = Some(now);
    });
    let (median, _, max) = percentiles(&per_tick);
    let mut sprites: Vec<(String, usize)> = by_sprite.into_iter().collect();
    sprites.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let named: Vec<String> = sprites
        .iter()
        .map(|(tag, n)| format!("{tag} {n}"))
        .collect();
    format!(
        "hopping pixels per tick (the bot on the bare world, {} ticks): median {median:.0}, max {max:.0}{}",
        per_tick.len(),
        if named.is_empty() {
            "; no sprite hops".to_string()
        } else {
            format!("; hops by sprite tag: {}", named.join(", "))
        }
    )
}

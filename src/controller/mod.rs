//! The frame controller (the paper's Algorithm 1) and the game controller that feeds it.
//!
//! [`Engine`] owns a game, the frame buffer (a [`FrameTree`] of rasterised worlds, `H` ticks
//! deep), the plan buffer (a [`Spicomp`] planner and its contingency plan) and the flight so
//! far. Each [`Engine::tick`]: apply the player's decisions (pruning the subtrees they rule
//! out; a press whose future the plan does not cover yet waits for it, a fraction of a
//! second at most, rather than leading the swarm into a hold), verify and execute the step
//! from the root to its chosen child, advance the root,
//! extend every leaf by one tick (branching at decision frames), and replan within the tick
//! budget. A failed or late replan never stops the show: the plan in hand covers every frame
//! already buffered, and the next tick tries again. If the buffer runs dry the swarm holds its
//! formation (the game pauses) until planning catches up. A step the verifier does not accept
//! is never flown.

mod script;

pub use script::{Driver, InputScript, PressOdds, ScriptError, run_headless};

use crate::game::{CanvasConfig, Decision, Game, SkyCanvas, Tag, World, step_world};
use crate::model::{DecisionVariable, Frame, FrameError, FrameId, FramePlan, FrameTree, Show};
use crate::motion::{Limits, SpatialHash};
use crate::planner::{ParkingVolume, PlanError, PlannerParams, Spicomp, initial_formation};
use crate::sim::FlightRecorder;
use crate::verify::{VerifyOptions, verify};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;

type PixelKey = (u32, u32, bool);

/// One leaf's share of a round of tree growth (see `Engine::fill_buffer`).
enum Growth {
    /// In the lead-in: the opening frame repeats.
    HoldOpening {
        leaf: FrameId,
        world: World,
        keys: Vec<PixelKey>,
    },
    /// A child per option (one where there is no decision).
    Branch {
        leaf: FrameId,
        world: World,
        keys: Vec<PixelKey>,
        options: Vec<Option<usize>>,
        decision: Option<DecisionVariable>,
    },
}

/// A grown child frame: its world, frame, pixel keys, tracking from the parent, and how
/// many sprite pixels it leaves out as unshowable (see [`SkyCanvas::unshowable`]).
type GrownChild = Result<
    (
        World,
        Frame,
        Vec<PixelKey>,
        Vec<crate::model::TrackedPixel>,
        u32,
    ),
    EngineError,
>;

/// How an engine is set up.
#[derive(Clone, Debug)]
pub struct EngineConfig {
    /// Number of drones.
    pub drones: usize,
    /// Frame buffer depth `H` in ticks.
    pub buffer_depth: u32,
    /// Seed for the game world, the hidden drones' start and the planner.
    pub seed: u64,
    /// Seconds per tick, `T_step`.
    pub step: f64,
    /// Physical limits.
    pub limits: Limits,
    /// The sky canvas; `None` for [`CanvasConfig::for_limits`].
    pub canvas: Option<CanvasConfig>,
    /// Planner parameters (its seed is derived from `seed`; its time budget from
    /// `tick_budget`).
    pub planner: PlannerParams,
    /// Wall-clock time the replan may take each tick: the planner stops there, unless
    /// `planner.trial_budget` or `planner.work_budget` is set (then those alone stop it, so the same seed
    /// and inputs give the same show on any machine, and a replan over this time only counts
    /// as a miss).
    pub tick_budget: Duration,
    /// Largest frame tree the engine accepts.
    pub tree_limit: usize,
    /// Verify every step with the independent verifier before flying it.
    pub verify_steps: bool,
    /// Ticks the opening frame is held before the game starts, while hidden drones take their
    /// places (they start at random safe places).
    pub lead_in_ticks: u64,
    /// The longest hold: when the buffer runs dry the swarm holds for at most this many ticks
    /// (the frame tree is pushed back by as many held copies, and hidden drones reposition
    /// over them); the frame it is stuck on is then let go short of the pixels the planner
    /// still cannot serve, that frame alone, reported ([`EngineStats::degraded_frames`]), so
    /// the game goes on, degraded for one frame but safe. With [`EngineConfig::short_when_due`]
    /// the buffer runs dry only where not even a short plan of the due frame was found (the
    /// work budget spent first). `None`: hold as long as it takes (every flown frame then
    /// complete, however long the game freezes).
    pub degrade_after_held: Option<u32>,
    /// A frame due next tick that the planner cannot serve whole goes short of the pixels no
    /// drone reaches in time (on its first trial of the call, reported as degraded), so the
    /// swarm holds only where not even that plan is found. Off, it holds first, up to the
    /// longest hold. Only with `degrade_after_held` set.
    pub short_when_due: bool,
    /// Longest a press waits, seconds, for the plan to cover the future it chooses: while
    /// that future runs out of plan sooner than the default's (see `Engine::press_waits`),
    /// the press waits (at most this long, then it is taken whatever the plan) instead of the
    /// swarm holding when the unplanned frame comes. 0: every press taken at once.
    pub press_wait: f64,
    /// Keep the whole flown show (for export). Off, the flight is verified and let go every
    /// [`SETTLE_FRAMES`] frames, so memory stays flat over a long show;
    /// [`Engine::finished_show`] then holds only the stretch since the last settling, while
    /// [`Engine::verify_flight`] still judges the whole flight.
    pub keep_flight: bool,
}

/// Frames of flight kept before they are verified and let go, when the flight is not kept
/// (10 s: at 16,000 drones a minute of flight is over 150 MB).
pub const SETTLE_FRAMES: usize = 100;

impl Default for EngineConfig {
    fn default() -> EngineConfig {
        EngineConfig {
            drones: 1000,
            buffer_depth: DEFAULT_BUFFER_DEPTH,
            seed: 0,
            step: 0.1,
            limits: Limits::default(),
            canvas: None,
            planner: PlannerParams {
                short_when_unreachable: true,
                ..PlannerParams::default()
            },
            tick_budget: Duration::from_millis(100),
            tree_limit: 4000,
            verify_steps: true,
            lead_in_ticks: 10,
            degrade_after_held: Some(DEFAULT_LONGEST_HOLD),
            short_when_due: true,
            press_wait: DEFAULT_PRESS_WAIT,
            keep_flight: true,
        }
    }
}

/// Default longest hold in ticks: a hold is the game freezing for its player, so after this
/// long the frame it is stuck on goes short instead. Longer holds rarely bought the drones
/// they waited for: at 5 ticks, 5 holds in 6 ended at the limit, short anyway, and the
/// 20-seed sweep held 715 ticks and missed 14,226 pixel-frames against 163 and 13,260 at 1.
pub const DEFAULT_LONGEST_HOLD: u32 = 1;

/// Default longest wait of a press for a planned future, seconds: a little over the 0.6 s
/// between the invaders' decisions, so a press waits past one decision at most. Shorter
/// waits leave holds: the gun on seeds 200–209 held 65 ticks at 0.4 s, 5 at 0.7 s.
pub const DEFAULT_PRESS_WAIT: f64 = 0.7;

/// Default frame buffer depth in ticks (1.2 s at 0.1 s ticks): deep enough that hidden drones
/// can cross a typical display region before the frame that needs them, shallow enough that
/// trees of binary decisions every 3–4 ticks stay in the hundreds of frames.
pub const DEFAULT_BUFFER_DEPTH: u32 = 12;

/// Why an engine could not start or go on.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum EngineError {
    /// The game produced an invalid frame.
    #[error("the game's frame at tick {tick} is invalid")]
    Frame {
        /// Tick of the frame.
        tick: u64,
        /// What is wrong with it.
        source: FrameError,
    },
    /// The canvas spacing is under the safe distance.
    #[error(
        "canvas spacing {spacing:.2} m is under the safe distance {safe:.2} m; use at least {safe:.2} m (√2 × safe distance = {capt:.2} m is the default)"
    )]
    SpacingTooSmall {
        /// The spacing given.
        spacing: f32,
        /// The safe distance.
        safe: f32,
        /// The recommended spacing.
        capt: f32,
    },
    /// Fewer drones than the game shows pixels.
    #[error(
        "{drones} drones cannot show this game: its frames need up to {pixels} pixels (use --drones {suggested} or more)"
    )]
    TooFewDrones {
        /// Drones given.
        drones: usize,
        /// Most pixels in a buffered frame.
        pixels: usize,
        /// A workable count (1.5 × pixels).
        suggested: usize,
    },
    /// The frame tree would exceed the configured limit.
    #[error(
        "the frame tree for a {depth}-tick buffer goes over the limit of {limit} frames (it reached {frames}); a {suggested_depth}-tick buffer fits: use --buffer {suggested_depth} or less, decide less often, or raise the limit"
    )]
    TreeTooLarge {
        /// Frames it would have.
        frames: usize,
        /// The limit.
        limit: usize,
        /// The buffer depth asked for.
        depth: u32,
        /// A buffer depth that fits.
        suggested_depth: u32,
    },
    /// The speed limit cannot follow one of the game's tracked sprites.
    #[error(
        "a tracked sprite moves {distance:.2} m per tick but drones fly at most {reach:.2} m per tick; raise the speed limit to {needed:.1} m/s or slow the sprite"
    )]
    TooSlowForSprites {
        /// Metres per tick the sprite moves.
        distance: f32,
        /// Metres per tick a drone flies.
        reach: f32,
        /// Speed needed, m/s.
        needed: f32,
    },
    /// The first plan could not be made.
    #[error("no plan for the opening frames")]
    InitialPlan(#[source] PlanError),
    /// The initial formation could not be made.
    #[error("no initial formation")]
    Formation(#[source] PlanError),
}

/// The most pixels the game shows in a frame over `ticks` ticks, estimated by simulating the
/// world alone (no planning), taking the last (usually the busiest) option at every decision.
/// Used to size the swarm from a ratio γ = drones / max pixels.
pub fn probe_max_pixels(
    game: &dyn Game,
    seed: u64,
    ticks: u64,
    limits: &Limits,
) -> Result<usize, EngineError> {
    let (columns, rows) = game.canvas_size();
    let canvas = SkyCanvas::new(columns, rows, CanvasConfig::for_limits(limits), limits);
    let mut world = World::new(columns, rows, seed);
    game.init(&mut world);
    let mut max = 0;
    for tick in 0..=ticks {
        let (frame, _) = canvas
            .rasterize(&world)
            .map_err(|source| EngineError::Frame { tick, source })?;
        max = max.max(frame.len());
        if world.game_over {
            break;
        }
        let option = game
            .decision(&world)
            .map(|d| d.options.len().saturating_sub(1));
        step_world(game, &mut world, option);
    }
    Ok(max)
}

/// Pixels short in one frame from which [`EngineStats::held_by_sprite`] calls it a burst.
pub const BURST_SHORT: usize = 20;

/// Rehearsals [`rehearse_demand`] plays, each with other rolls of the game's bot (a bot that
/// ignores its rolls plays them all alike)...
const REHEARSALS: u64 = 4;
/// ... and this many ticks long: 60 s each, so the demand they find covers most of the places
/// a game uses, not only those of its first seconds (at 6 s, the conveyor left bare the places
/// the rehearsal had not seen; see docs/experiments.md §6). At 30 s they missed an invaders
/// game's second wave, and with the conveyor's floor thinned where no demand is foreseen
/// (see the planner's supply) the debug seeds' invaders went 239 frames short, not 151.
const REHEARSAL_TICKS: u64 = 600;
/// The demand a pixel seen in a rehearsal adds for the planner's supply: one unit per 30 s
/// rehearsed, so a longer rehearsal sees more of the game without outweighing the demand the
/// show itself brings (the pixels left unserved and those the forecast finds). At one unit
/// each with 60 s rehearsals, the debug seeds' invaders went 150 frames short, not 111.
const REHEARSED_WEIGHT: f32 = 300.0 / REHEARSAL_TICKS as f32;
/// Ticks between two forecasts past the buffer (see [`Forecast`])...
const FORECAST_EVERY: u64 = 5;
/// ... and how far past it each looks.
const FORECAST_TICKS: u64 = 20;

/// Where the game will need fresh drones: every position where a pixel appears that no tracked
/// pixel carries in and no pixel of the frame before stands within a step's reach of — a
/// bullet's next hop, a spark, a new sprite — over a few short rehearsals of the game played
/// by its autoplay bot (its rolls seeded). Hidden drones are parked near these places (see
/// [`initial_formation`]): a relocation takes several ticks, and the drones near a busy place
/// are used up in seconds if they are spread over the whole sky.
///
/// The bot, not options at random: at random, the breakout paddle lost the ball within
/// seconds and the invaders' ship died early, so the rehearsals never saw the bricks or the
/// later waves, and drones were parked where a game in progress seldom goes (debug seeds
/// 200–219: invaders 206 frames short at random, 121 with the bot; docs/experiments.md §6).
fn rehearse_demand(
    game: &dyn Game,
    world: &World,
    canvas: &SkyCanvas,
    reach: f32,
    seed: u64,
) -> Result<Vec<glam::Vec3>, EngineError> {
    // The rehearsals are independent: they run on every core, their demand joined in order.
    // (The first failure in rehearsal order is the error, whichever thread met it first.)
    let rehearsals: Vec<Result<Vec<glam::Vec3>, EngineError>> = (0..REHEARSALS)
        .into_par_iter()
        .map(|rehearsal| rehearse(game, world, canvas, reach, seed, rehearsal))
        .collect();
    let rehearsals: Vec<Vec<glam::Vec3>> = rehearsals.into_iter().collect::<Result<_, _>>()?;
    Ok(cap_repeats(rehearsals.concat()))
}

/// The demand one rehearsal of [`rehearse_demand`] finds.
fn rehearse(
    game: &dyn Game,
    world: &World,
    canvas: &SkyCanvas,
    reach: f32,
    seed: u64,
    rehearsal: u64,
) -> Result<Vec<glam::Vec3>, EngineError> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7e4e_a25e ^ rehearsal);
    fresh_pixels(game, world, canvas, reach, REHEARSAL_TICKS, |world, d| {
        game.autoplay(world, d, rng.random())
    })
}

/// The game played on past the frame tree along its default options, to see where fresh
/// drones will be needed before those frames enter the tree: the frame tree sees 1.2 s ahead,
/// and a hidden drone 10 m away needs longer than that to get there. The planner's supply
/// sends idle hidden drones towards what the forecast finds (as towards pixels it failed to
/// serve), and keeps drones waiting where the game anticipates sprites no option played on
/// the default shows (see [`Game::anticipated`]).
struct Forecast {
    game: Arc<dyn Game>,
    world: World,
    canvas: SkyCanvas,
    reach: f32,
}

/// What a [`Forecast`] finds: pixels needing fresh drones past the frame tree, and where the
/// pixels the game anticipates will be.
struct ForecastDemand {
    fresh: Vec<glam::Vec3>,
    anticipated: Vec<glam::Vec3>,
}

impl Forecast {
    fn run(&self) -> Result<ForecastDemand, EngineError> {
        let fresh = fresh_pixels(
            self.game.as_ref(),
            &self.world,
            &self.canvas,
            self.reach,
            FORECAST_TICKS,
            |_, d| d.default,
        )?;
        Ok(ForecastDemand {
            fresh,
            anticipated: self.anticipated_pixels()?,
        })
    }

    /// The pixels of the game's anticipated entities, drawn alone on the canvas, and where
    /// those drawn off it will come into view (see [`SkyCanvas::entry_positions`]).
    fn anticipated_pixels(&self) -> Result<Vec<glam::Vec3>, EngineError> {
        let entities = self.game.anticipated(&self.world);
        if entities.is_empty() {
            return Ok(Vec::new());
        }
        let (columns, rows) = self.world.canvas();
        let mut scratch = World::new(columns, rows, 0);
        scratch.tick = self.world.tick;
        for entity in entities {
            scratch.spawn(entity);
        }
        let (frame, _) = self
            .canvas
            .rasterize(&scratch)
            .map_err(|source| EngineError::Frame {
                tick: scratch.tick,
                source,
            })?;
        let mut pixels: Vec<glam::Vec3> = frame.pixels().iter().map(|p| p.position).collect();
        pixels.extend(self.canvas.entry_positions(&scratch));
        Ok(pixels)
    }
}

/// Where pixels needing a fresh drone appear over `ticks` ticks of the game played on from
/// `world` with the options `choose` picks.
fn fresh_pixels(
    game: &dyn Game,
    world: &World,
    canvas: &SkyCanvas,
    reach: f32,
    ticks: u64,
    mut choose: impl FnMut(&World, &Decision) -> usize,
) -> Result<Vec<glam::Vec3>, EngineError> {
    let mut demand = Vec::new();
    let mut world = world.clone();
    let (mut frame, mut keys) = canvas
        .rasterize(&world)
        .map_err(|source| EngineError::Frame { tick: 0, source })?;
    for tick in 1..=ticks {
        if world.game_over {
            break;
        }
        let option = game.decision(&world).map(|d| choose(&world, &d));
        step_world(game, &mut world, option);
        let (next, next_keys) = canvas
            .rasterize(&world)
            .map_err(|source| EngineError::Frame { tick, source })?;
        let carried: FxHashSet<u32> =
            SkyCanvas::tracking((&frame, &keys), (&next, &next_keys), reach, reach)
                .into_iter()
                .map(|w| w.end)
                .collect();
        // A pixel with one of the frame before within reach is served by the drone there
        // (a score redrawn in place, a sprite re-spawned where it was): no demand.
        let mut before = SpatialHash::new(reach.max(0.1));
        for (k, p) in frame.pixels().iter().enumerate() {
            before.insert(p.position, k as u32);
        }
        let near_before = |at: glam::Vec3| {
            let mut near = false;
            before.for_each_near(at, reach, |k| {
                near |= frame.pixels()[k as usize].position.distance(at) <= reach;
            });
            near
        };
        demand.extend(
            next.pixels()
                .iter()
                .enumerate()
                .filter(|(j, p)| !carried.contains(&(*j as u32)) && !near_before(p.position))
                .map(|(_, p)| p.position),
        );
        (frame, keys) = (next, next_keys);
    }
    Ok(demand)
}

/// Most times one place counts in the demand: a place wanted every tick (a character's jump
/// cells) would otherwise draw nearly every demand-parked drone, and a place wanted now and
/// then (a scrolling level's entry edge) none.
const DEMAND_REPEATS: u32 = 4;

/// Keeps each place (to the centimetre) at most [`DEMAND_REPEATS`] times, in first-seen order.
fn cap_repeats(demand: Vec<glam::Vec3>) -> Vec<glam::Vec3> {
    let mut seen: FxHashMap<(i32, i32, i32), u32> = FxHashMap::default();
    demand
        .into_iter()
        .filter(|p| {
            let key = (p * 100.0).round().as_ivec3();
            let count = seen.entry((key.x, key.y, key.z)).or_default();
            *count += 1;
            *count <= DEMAND_REPEATS
        })
        .collect()
}

/// The independent verifier's report on one stretch of flight; after the first, a stretch's
/// first frame was judged with the stretch before.
fn verify_stretch(
    show: &Show,
    tracking: Vec<crate::verify::TrackingSpec>,
    follows_another: bool,
) -> crate::verify::Report {
    verify(
        show,
        &VerifyOptions {
            tracking,
            context_frames: follows_another as usize,
            ..VerifyOptions::default()
        },
    )
}

/// The report on a flight: `later`'s stretch appended to the report on the stretches before
/// it, if any.
fn joined(
    before: Option<crate::verify::Report>,
    later: crate::verify::Report,
) -> crate::verify::Report {
    match before {
        Some(mut whole) => {
            whole.append(later, VerifyOptions::default().max_reported);
            whole
        }
        None => later,
    }
}

/// What one tick did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TickReport {
    /// Tick of the frame now shown (the new root).
    pub tick: u64,
    /// Wall-clock time of the replan.
    pub planning: Duration,
    /// The replan failed or overran the tick budget.
    pub missed: bool,
    /// The buffer ran dry: the swarm held its formation this tick.
    pub paused: bool,
    /// Frames in the frame tree after the tick.
    pub tree_frames: usize,
    /// Frames without a plan after the tick.
    pub unplanned: usize,
    /// Dark drones at the new root.
    pub hidden_drones: usize,
    /// The planner's error, if it failed.
    pub error: Option<String>,
    /// Frames the replan planned short of pixels their parent showed (see
    /// [`crate::planner::Spicomp::shortfalls`]).
    pub frames_planned_short: u32,
    /// Of those, the frames short of a pixel some drone could have reached in time (see
    /// [`crate::planner::Spicomp::reachable_shortfalls`]).
    pub frames_short_reachable: u32,
}

/// Running figures over a whole game.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EngineStats {
    /// Replan time of every tick, milliseconds.
    pub planning_ms: Vec<f64>,
    /// The whole of every tick's work, milliseconds: the step flown and checked, the game's
    /// new frames and the replan (what a live show must fit in the tick).
    pub tick_ms: Vec<f64>,
    /// Ticks whose replan failed or overran.
    pub misses: u32,
    /// Ticks the swarm held because the buffer ran dry.
    pub pauses: u32,
    /// Steps the verifier refused (never flown).
    pub rejected_steps: u32,
    /// Ticks the tree limit stopped the buffer from growing.
    pub limited_ticks: u32,
    /// Input latency of each applied press, seconds: from the press to the first frame that
    /// shows its effect.
    pub latencies: Vec<f64>,
    /// Presses that found no decision left to make.
    pub dropped_presses: u32,
    /// Presses that waited for the plan to cover the future they choose (see
    /// [`EngineConfig::press_wait`]).
    pub waited_presses: u32,
    /// Largest frame tree seen.
    pub max_tree_frames: usize,
    /// Hidden (dark) drones at each tick's root.
    pub hidden_drones: Vec<usize>,
    /// Most pixels in any frame buffered so far.
    pub max_pixels: usize,
    /// Why the verifier refused the last refused step.
    pub last_refusal: Option<String>,
    /// Drones lost mid-show: `(tick, drones)` per failure.
    pub failures: Vec<(u64, Vec<u32>)>,
    /// Frames flown short of pixels (after a drone loss, or degraded after holding too long):
    /// `(tick, missing pixels)`.
    pub short_frames: Vec<(u64, usize)>,
    /// Frames flown without sprite pixels no drone could show right after the frame before
    /// (each lay next to a pixel of that frame going out, whose drone holds it lit too long to
    /// let another drone come): `(tick, pixels left out)`.
    pub unshowable_pixels: Vec<(u64, u32)>,
    /// Times the controller, having held too long, let frames go short to keep the game going.
    pub degraded_spells: u32,
    /// Ticks of the short frames (also in `short_frames`) let go short after holding too long,
    /// not after a failure.
    pub degraded_frames: Vec<u64>,
    /// The most ticks held in a row.
    pub longest_hold: u32,
    /// Held ticks by the cause that left the buffer dry (the kind of the replan failure
    /// before, see [`PlanError::kind`]).
    pub held_by_cause: std::collections::BTreeMap<String, u32>,
    /// Held ticks by what the frames were short of: the tag of the sprite of the pixel the
    /// latest unreachable-pixel failure named (`Enemy`, `Bullet`, …), marked as a burst where
    /// that frame was short of [`BURST_SHORT`] pixels or more (a new wave, a whole sprite
    /// appearing), or `none` where no frame had been short since the swarm last flew a frame
    /// it did not hold on. A hold's every tick counts under the same key, the copies flown after
    /// its stuck frame got a plan included.
    pub held_by_sprite: std::collections::BTreeMap<String, u32>,
    /// The pixels each short frame was flown without: `(tick, pixel indices into that frame)`,
    /// one entry per entry of `short_frames`. [`Engine::unexpected_breaches`] excuses a missing
    /// or wrong-colour pixel only if it is listed here.
    pub short_pixels: Vec<(u64, Vec<u32>)>,
}

/// What one drone failure cost the picture: the frames flown short of pixels from its tick
/// until the next failure (or the end).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FailureShortfall {
    /// Tick of the failure.
    pub tick: u64,
    /// Drones lost then.
    pub lost: usize,
    /// Frames flown short of pixels after it.
    pub short_ticks: usize,
    /// Most pixels missing from one of those frames.
    pub most_missing: usize,
    /// Tick of the last of those frames (`None`: none was short).
    pub last_short: Option<u64>,
}

impl EngineStats {
    /// The short frames each failure caused: those after its tick and before the next
    /// failure's, except frames let go short after holding too long (`degraded_frames`).
    pub fn shortfall_per_failure(&self) -> Vec<FailureShortfall> {
        let mut ticks: Vec<u64> = self.failures.iter().map(|(t, _)| *t).collect();
        ticks.dedup();
        let degraded: FxHashSet<u64> = self.degraded_frames.iter().copied().collect();
        ticks
            .iter()
            .enumerate()
            .map(|(k, &tick)| {
                let until = ticks.get(k + 1).copied().unwrap_or(u64::MAX);
                let short: Vec<(u64, usize)> = self
                    .short_frames
                    .iter()
                    .copied()
                    .filter(|&(t, _)| t > tick && t <= until && !degraded.contains(&t))
                    .collect();
                FailureShortfall {
                    tick,
                    lost: self
                        .failures
                        .iter()
                        .filter(|(t, _)| *t == tick)
                        .map(|(_, d)| d.len())
                        .sum(),
                    short_ticks: short.len(),
                    most_missing: short.iter().map(|&(_, n)| n).max().unwrap_or(0),
                    last_short: short.last().map(|&(t, _)| t),
                }
            })
            .collect()
    }
}

struct Pending {
    label: String,
    at: f64,
    /// Whether it has waited for its future to be planned.
    waited: bool,
}

/// How far ahead of a held formation the first frame the planner could not reach is kept at
/// most: time enough (5 s, 40 m at 8 m/s) to bring a hidden drone from parking to almost any
/// pixel, even after losses have thinned the swarm (30 ticks left a 300-drone loss holding).
const HOLD_LEAD_TICKS: u32 = 50;

/// Held copies inserted when the buffer first runs dry (short stalls stay short; the lead
/// grows towards [`HOLD_LEAD_TICKS`] while the planner keeps failing).
const FIRST_HOLD_TICKS: u32 = 4;

/// Fresh starts of the opening plan, with other seeds, after the first falls short.
const OPENING_RESTARTS: u32 = 4;

/// A game being flown: Algorithm 1 around a [`Game`].
pub struct Engine {
    game: Arc<dyn Game>,
    config: EngineConfig,
    canvas: SkyCanvas,
    tree: FrameTree,
    worlds: FxHashMap<FrameId, (World, Vec<PixelKey>)>,
    planner: Spicomp,
    recorder: FlightRecorder,
    /// The verifier's report on the stretches of flight already let go (see
    /// [`EngineConfig::keep_flight`]).
    settled: Option<crate::verify::Report>,
    pending: Vec<Pending>,
    stats: EngineStats,
    /// Planning is forced to fail while this is non-zero (a test hook for resilience).
    forced_failures: u32,
    /// Ticks held in a row because the buffer ran dry.
    held_in_a_row: u32,
    /// Frames up to this tick may go short: the controller held too long.
    degraded_until: Option<u64>,
    /// Held copies of a frame inserted while the buffer was dry.
    held_copies: rustc_hash::FxHashSet<FrameId>,
    /// Sprite pixels each frame of the tree leaves out as unshowable, where it leaves any.
    unshowable: FxHashMap<FrameId, u32>,
    /// Why the opening frames could not all be planned, if they could not.
    opening_error: Option<PlanError>,
    /// The kind of the last replan's failure (`None` after a replan that planned everything).
    last_failure: Option<&'static str>,
    /// Whether the last replan stopped because its budget ran out.
    last_replan_out_of_budget: bool,
    /// What the latest short frame was short of, since the swarm last flew a frame it did not
    /// hold on (see [`EngineStats::held_by_sprite`]).
    last_short_sprite: Option<String>,
}

impl Engine {
    /// Starts a game: builds the world, buffers `H` ticks of frames, places the swarm and makes
    /// the first plan (without a time limit: this happens before the show starts).
    pub fn new(game: Arc<dyn Game>, config: EngineConfig) -> Result<Engine, EngineError> {
        let limits = config.limits;
        let canvas_config = config.canvas.unwrap_or(CanvasConfig::for_limits(&limits));
        if canvas_config.spacing < limits.safe_distance {
            return Err(EngineError::SpacingTooSmall {
                spacing: canvas_config.spacing,
                safe: limits.safe_distance,
                capt: limits.safe_distance * std::f32::consts::SQRT_2,
            });
        }
        let (columns, rows) = game.canvas_size();
        let canvas = SkyCanvas::new(columns, rows, canvas_config, &limits);
        let mut world = World::new(columns, rows, config.seed);
        game.init(&mut world);
        let (frame, keys) = canvas
            .rasterize(&world)
            .map_err(|source| EngineError::Frame { tick: 0, source })?;
        let tree = FrameTree::new(frame, 0, config.step);
        let root = tree.root();
        let (parking_min, parking_max) = canvas.parking();
        let demand = rehearse_demand(
            game.as_ref(),
            &world,
            &canvas,
            limits.reach(config.step),
            config.seed,
        )?;
        let root_plan = initial_formation(
            &tree.node(root).frame,
            &demand,
            config.drones,
            &limits,
            ParkingVolume {
                min: parking_min,
                max: parking_max,
                cluster: canvas.config().parking_cluster,
            },
            // Parked drones keep a little over the planner's clearance apart, so a drone can
            // leave the parking plane straight back without brushing its neighbours.
            limits.safe_distance * 1.07,
            config.seed,
        );
        let root_plan = match root_plan {
            Ok(plan) => plan,
            Err(PlanError::TooFewDrones { pixels, drones, .. }) => {
                return Err(EngineError::TooFewDrones {
                    drones,
                    pixels,
                    suggested: pixels * 3 / 2,
                });
            }
            Err(e) => return Err(EngineError::Formation(e)),
        };
        let mut params = config.planner.clone();
        params.seed = config.seed ^ 0x0051_c04b;
        // A frame goes short at once of pixels no drone can reach only where frames may go
        // short at all: not when holding first, nor when every frame must be flown whole.
        params.short_when_unreachable &=
            config.short_when_due && config.degrade_after_held.is_some();
        params.transit = Some(crate::planner::TransitPlane {
            normal: glam::Vec3::Y,
            offset: canvas.transit_offset(),
            lanes: canvas.config().transit_lanes,
            lane_spacing: 2.0 * canvas.transit_offset(),
            parking: canvas.parking().0.y,
        });
        params.time_budget = None;
        params.trial_budget = None;
        params.work_budget = None;
        let mut planner = Spicomp::new(&tree, root_plan.clone(), limits, params.clone());
        planner.set_demand(&demand, REHEARSED_WEIGHT);
        let hold = config.planner.hold_fraction as f64 * config.step;
        let recorder = FlightRecorder::new(
            &tree.node(root).frame,
            &root_plan,
            0,
            config.step,
            limits,
            hold,
        );
        let mut worlds = FxHashMap::default();
        worlds.insert(root, (world, keys));
        let mut engine = Engine {
            game,
            canvas,
            tree,
            worlds,
            planner,
            recorder,
            settled: None,
            pending: Vec::new(),
            stats: EngineStats::default(),
            forced_failures: 0,
            held_in_a_row: 0,
            degraded_until: None,
            held_copies: Default::default(),
            unshowable: FxHashMap::default(),
            opening_error: None,
            last_failure: None,
            last_replan_out_of_budget: false,
            last_short_sprite: None,
            config,
        };
        engine.fill_buffer(true)?;
        engine.check_drone_count()?;
        engine.plan_opening(root_plan, params)?;
        let mut params = engine.planner.params().clone();
        let deterministic = engine.config.planner.trial_budget.is_some()
            || engine.config.planner.work_budget.is_some();
        params.time_budget = (!deterministic).then_some(engine.config.tick_budget);
        params.trial_budget = engine.config.planner.trial_budget;
        params.work_budget = engine.config.planner.work_budget;
        engine.planner.set_params(params);
        Ok(engine)
    }

    /// Plans the opening frames before the show starts. A sampling planner that falls short
    /// by a pixel may well succeed with other samples, so a failed opening is planned again
    /// from scratch with other seeds (deterministically) a few times. Errors no sample can
    /// fix (too few drones, sprites too fast) refuse the game; if every restart falls short
    /// the show starts anyway with what was planned (it holds where the plan runs out) and
    /// [`Engine::opening_error`] says why.
    fn plan_opening(
        &mut self,
        root_plan: FramePlan,
        params: PlannerParams,
    ) -> Result<(), EngineError> {
        let limits = self.config.limits;
        let mut best: Option<(usize, Spicomp, PlanError)> = None;
        for restart in 0..=OPENING_RESTARTS {
            if restart > 0 {
                let reseeded = PlannerParams {
                    seed: params.seed.wrapping_add(restart as u64 * 0x9e37_79b9),
                    ..params.clone()
                };
                let (demand, weight) = self.planner.demand_points();
                let demand = demand.to_vec();
                self.planner = Spicomp::new(&self.tree, root_plan.clone(), limits, reseeded);
                self.planner.set_demand(&demand, weight);
            }
            match self.planner.plan(&self.tree) {
                Ok(_) => return Ok(()),
                Err(
                    e @ (PlanError::Unreachable { .. }
                    | PlanError::Boxed { .. }
                    | PlanError::OutOfTime { .. }
                    | PlanError::OutOfTrials { .. }
                    | PlanError::OutOfWork { .. }),
                ) => {
                    let unplanned = self.planner.unplanned(&self.tree);
                    if best.as_ref().is_none_or(|b| unplanned < b.0) {
                        best = Some((unplanned, self.planner.clone(), e));
                    }
                }
                Err(e) => return Err(EngineError::InitialPlan(e)),
            }
        }
        if let Some((_, planner, error)) = best {
            self.planner = planner;
            self.opening_error = Some(error);
        }
        Ok(())
    }

    /// Why the opening frames could not all be planned before the show, if they could not.
    pub fn opening_error(&self) -> Option<&PlanError> {
        self.opening_error.as_ref()
    }

    fn check_drone_count(&mut self) -> Result<(), EngineError> {
        let pixels = self.stats.max_pixels;
        if pixels > self.config.drones {
            return Err(EngineError::TooFewDrones {
                drones: self.config.drones,
                pixels,
                suggested: (pixels * 3).div_ceil(2),
            });
        }
        Ok(())
    }

    /// The game.
    pub fn game(&self) -> &dyn Game {
        self.game.as_ref()
    }

    /// The configuration.
    pub fn config(&self) -> &EngineConfig {
        &self.config
    }

    /// The sky canvas.
    pub fn canvas(&self) -> &SkyCanvas {
        &self.canvas
    }

    /// The frame buffer.
    pub fn tree(&self) -> &FrameTree {
        &self.tree
    }

    /// The planner and its plan buffer.
    pub fn planner(&self) -> &Spicomp {
        &self.planner
    }

    /// The show flown so far.
    pub fn show(&self) -> &Show {
        self.recorder.show()
    }

    /// Ends the flight and returns the show (lights out after the last frame).
    pub fn into_show(mut self) -> Show {
        self.recorder.finish();
        self.recorder.into_show()
    }

    /// The show flown so far, finished (lights out), with the tracking specifications of its
    /// steps for the verifier.
    pub fn finished_show(&self) -> (Show, Vec<crate::verify::TrackingSpec>) {
        let mut recorder = self.recorder.clone();
        recorder.finish();
        let tracking = recorder.tracking_specs();
        (recorder.into_show(), tracking)
    }

    /// The breaches of a flight report other than the pixels missing (or left dark under a
    /// lost drone) that this engine reports it flew short: a missing or wrong-colour pixel is
    /// excused only if that very pixel of that very frame is in
    /// [`EngineStats::short_pixels`].
    pub fn unexpected_breaches<'r>(
        &self,
        report: &'r crate::verify::Report,
    ) -> Vec<&'r crate::verify::Breach> {
        let short: FxHashSet<(u64, u32)> = self
            .stats
            .short_pixels
            .iter()
            .flat_map(|(t, pixels)| pixels.iter().map(move |&p| (*t, p)))
            .collect();
        report
            .breaches
            .iter()
            .filter(|b| {
                !matches!(b,
                    crate::verify::Breach::MissingPixel { tick, pixel, .. }
                    | crate::verify::Breach::WrongColor { tick, pixel, .. }
                        if short.contains(&(*tick, *pixel as u32)))
            })
            .collect()
    }

    /// Verifies the whole flight so far with the independent verifier.
    pub fn verify_flight(&self) -> crate::verify::Report {
        let (show, tracking) = self.finished_show();
        let latest = verify_stretch(&show, tracking, self.settled.is_some());
        joined(self.settled.clone(), latest)
    }

    /// When the flight is not kept, verifies the frames recorded so far and lets them go once
    /// there are [`SETTLE_FRAMES`] of them.
    fn settle_flight(&mut self) {
        if self.config.keep_flight || self.recorder.frames() < SETTLE_FRAMES {
            return;
        }
        let (show, tracking) = self.recorder.take_settled();
        let report = verify_stretch(&show, tracking, self.settled.is_some());
        self.settled = Some(joined(self.settled.take(), report));
    }

    /// Figures so far.
    pub fn stats(&self) -> &EngineStats {
        &self.stats
    }

    /// Tick of the frame shown now.
    pub fn current_tick(&self) -> u64 {
        self.tree.node(self.tree.root()).tick
    }

    /// The world behind the frame shown now.
    pub fn current_world(&self) -> &World {
        &self.worlds[&self.tree.root()].0
    }

    /// Whether the game has ended (the frame shown is terminal).
    pub fn is_over(&self) -> bool {
        self.tree.live_children(self.tree.root()).next().is_none()
    }

    /// Loses `count` drones now (chosen at random with the engine's seed, lit or dark). A lost
    /// drone goes dark; one in the display plane backs straight out towards the audience, clear
    /// of every pixel, and holds there, one elsewhere holds where it is; the others keep clear
    /// of it from then on. The pixels it carried or stood on are taken over as soon as another
    /// drone can reach them (until then the frames go short, see
    /// [`EngineStats::shortfall_per_failure`]). Returns the drones lost.
    pub fn fail_drones(&mut self, count: usize) -> Vec<u32> {
        let tick = self.current_tick();
        let mut working: Vec<u32> = (0..self.planner.drone_count() as u32)
            .filter(|&d| !self.planner.is_lost(d))
            .collect();
        let mut state = self.config.seed ^ tick.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0xfa11;
        let mut lost = Vec::new();
        for _ in 0..count.min(working.len()) {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let i = (state >> 33) as usize % working.len();
            lost.push(working.swap_remove(i));
        }
        lost.sort_unstable();
        let grace = tick + self.failure_grace();
        self.planner.lose_drones(&self.tree, &lost, grace);
        for &d in &lost {
            self.recorder.mark_lost(d);
        }
        self.stats.failures.push((tick, lost.clone()));
        lost
    }

    /// Makes the next `ticks` replans fail (for testing that the show stays safe and resumes).
    pub fn force_planning_failures(&mut self, ticks: u32) {
        self.forced_failures = ticks;
    }

    /// A test hook for the step check: corrupts the plan of the frame the next tick will fly,
    /// moving the drone of its first shown pixel onto the place planned for that drone's
    /// nearest neighbour (a collision, a jump over the speed limit and a pixel left, as a
    /// broken planner might plan). Returns `(moved, onto)`, or `None` when that frame has no
    /// plan yet or shows nothing. With [`EngineConfig::verify_steps`] on, the next tick must
    /// refuse the step, unplan it and hold meanwhile; with it off, the corruption is flown.
    pub fn corrupt_next_step(&mut self) -> Option<(u32, u32)> {
        let next = self
            .tree
            .next_effective(self.tree.root())
            .filter(|&n| self.tree.contains(n))?;
        let mut plan = self.planner.frame_plan(next)?.clone();
        let moved = plan
            .drone_of
            .iter()
            .copied()
            .find(|&d| d != crate::model::NO_DRONE)?;
        let at = plan.positions[moved as usize];
        let onto = (0..plan.drone_count() as u32)
            .filter(|&d| d != moved)
            .min_by(|&a, &b| {
                let da = plan.positions[a as usize].distance(at);
                let db = plan.positions[b as usize].distance(at);
                da.total_cmp(&db)
            })?;
        plan.positions[moved as usize] = plan.positions[onto as usize];
        self.planner.set_frame_plan(next, plan);
        Some((moved, onto))
    }

    /// The player chooses `option` (a label of the game's options) now; it takes effect at the
    /// first decision frame still open, from the next tick on.
    pub fn press(&mut self, option: &str) {
        let at = self.current_tick() as f64 * self.config.step;
        self.press_at(option, at);
    }

    /// Like [`Engine::press`] with the press's time on the show clock (for latency).
    pub fn press_at(&mut self, option: &str, at: f64) {
        self.pending.push(Pending {
            label: option.to_string(),
            at,
            waited: false,
        });
    }

    /// Presses the option bound to `key`, if any. Returns whether a binding matched.
    pub fn press_key(&mut self, key: &str, at: f64) -> bool {
        let binding = self
            .game
            .key_bindings()
            .into_iter()
            .find(|b| b.key.eq_ignore_ascii_case(key));
        match binding {
            Some(b) => {
                self.press_at(b.option, at);
                true
            }
            None => false,
        }
    }

    /// The autoplay bot's choice for the next open decision, as an option label.
    pub fn autoplay_choice(&self, roll: u64) -> Option<&'static str> {
        let (frame, _) = self.next_open_decision()?;
        let world = &self.worlds.get(&frame)?.0;
        let options = self.game.decision(world)?;
        let choice = self.game.autoplay(world, &options, roll);
        options.options.get(choice).copied()
    }

    /// Tick of the next decision still open on the path that will be flown.
    pub fn open_decision_tick(&self) -> Option<u64> {
        self.next_open_decision()
            .map(|(frame, _)| self.tree.node(frame).tick)
    }

    /// The first decision frame on the path that will be flown whose variable is still nil.
    fn next_open_decision(&self) -> Option<(FrameId, &DecisionVariable)> {
        let mut cur = self.tree.root();
        loop {
            let node = self.tree.node(cur);
            if let Some(d) = &node.decision
                && d.chosen.is_none()
            {
                return Some((cur, d));
            }
            cur = self.tree.next_effective(cur)?;
            if !self.tree.contains(cur) {
                return None;
            }
        }
    }

    /// One tick of Algorithm 1.
    pub fn tick(&mut self) -> TickReport {
        let started = Instant::now();
        self.apply_decisions();
        let root = self.tree.root();
        let next = self
            .tree
            .next_effective(root)
            .filter(|&n| self.tree.contains(n));
        // A held copy the planner has not reached holds the swarm still, so a hold never
        // outlasts its copies.
        if let Some(copy) =
            next.filter(|&n| self.held_copies.contains(&n) && self.planner.frame_plan(n).is_none())
        {
            let mut still = self.planner.frame_plan(root).expect("root planned").clone();
            still.depart.fill(0.0);
            self.planner.set_frame_plan(copy, still);
        }
        let paused = match next {
            Some(next) if self.planner.frame_plan(next).is_some() && self.step_verifies(next) => {
                let held = self.held_copies.contains(&next);
                self.fly(root, next);
                if held {
                    self.note_held_tick();
                    self.keep_hold_lead();
                } else {
                    self.held_in_a_row = 0;
                    // A hold's every tick, to the last copy, counts under what it was short of.
                    self.last_short_sprite = None;
                }
                held
            }
            Some(_) | None if !self.is_over() => {
                self.hold();
                self.note_held_tick();
                true
            }
            _ => false,
        };
        if !paused {
            self.fill_buffer(false).ok();
        }
        // The forecast plays the game on while the planner replans (on another core where
        // there is one); the planner takes it after this replan, whatever the threads.
        let forecast = self.forecast_job();
        let (forecast, report) =
            rayon::join(|| forecast.map(|job| job.run()), || self.replan(paused));
        if let Some(Ok(demand)) = forecast {
            self.planner.note_forecast(&demand.fresh);
            self.planner.anticipate(&demand.anticipated);
        }
        self.stats
            .planning_ms
            .push(report.planning.as_secs_f64() * 1e3);
        if report.missed {
            self.stats.misses += 1;
        }
        if paused {
            self.stats.pauses += 1;
        }
        self.stats.max_tree_frames = self.stats.max_tree_frames.max(report.tree_frames);
        self.stats.hidden_drones.push(report.hidden_drones);
        self.stats
            .tick_ms
            .push(started.elapsed().as_secs_f64() * 1e3);
        report
    }

    /// Every [`FORECAST_EVERY`] ticks, a forecast from the end of the buffer's default branch
    /// (see [`Forecast`]).
    fn forecast_job(&self) -> Option<Forecast> {
        let now = self.tree.node(self.tree.root()).tick;
        if !now.is_multiple_of(FORECAST_EVERY) {
            return None;
        }
        let mut frontier = self.tree.root();
        while let Some(next) = self
            .tree
            .next_effective(frontier)
            .filter(|&n| self.worlds.contains_key(&n))
        {
            frontier = next;
        }
        let (world, _) = self.worlds.get(&frontier)?;
        Some(Forecast {
            game: self.game.clone(),
            world: world.clone(),
            canvas: self.canvas.clone(),
            reach: self.config.limits.reach(self.config.step),
        })
    }

    /// Applies the presses since the last tick to the open decision frames, pruning the
    /// subtrees they rule out. Presses are taken in order: one that waits for its future to
    /// be planned keeps the ones after it waiting too, so a later press never overtakes it.
    fn apply_decisions(&mut self) {
        let mut pending = std::mem::take(&mut self.pending).into_iter();
        while let Some(mut press) = pending.next() {
            let mut cur = Some(self.tree.root());
            let mut applied = false;
            while let Some(f) = cur.filter(|&f| self.tree.contains(f)) {
                let node = self.tree.node(f);
                if let Some(d) = &node.decision
                    && d.chosen.is_none()
                    && let Some(option) = d.options.iter().position(|o| *o == press.label)
                {
                    if self.press_waits(f, option, &press) {
                        if !press.waited {
                            press.waited = true;
                            self.stats.waited_presses += 1;
                        }
                        self.pending.push(press);
                        self.pending.extend(pending);
                        return;
                    }
                    let effect_tick = node.tick + 1;
                    if let Ok(removed) = self.tree.decide(f, option) {
                        self.forget(&removed);
                    }
                    let latency = effect_tick as f64 * self.config.step - press.at;
                    self.stats.latencies.push(latency.max(0.0));
                    applied = true;
                    break;
                }
                cur = self.tree.next_effective(f);
            }
            if !applied {
                self.stats.dropped_presses += 1;
            }
        }
    }

    /// Whether a press of `option` at the open decision `frame` waits: the future it chooses
    /// runs out of whole plan sooner than the default's does (a frame unplanned or planned
    /// short in any of its branches, earlier than the first one down the defaults, or the
    /// default's planned whole), the press has not waited its longest yet, and the last
    /// replan did not run out of budget. Waiting then flies on the default, with more of its
    /// plan in hand, while the planner works on the pressed future. A planner out of budget is
    /// behind on every branch (16,000-drone shapes): there every press waited its longest and
    /// the swarm held more (seed 7, 300 ticks: 10 -> 25 held ticks), so presses are taken at
    /// once.
    fn press_waits(&self, frame: FrameId, option: usize, press: &Pending) -> bool {
        let Some(decision) = &self.tree.node(frame).decision else {
            return false;
        };
        let waited = self.current_tick() as f64 * self.config.step - press.at;
        option != decision.default
            && waited < self.config.press_wait
            && !self.last_replan_out_of_budget
            && self.first_unplanned_in_subtree(self.tree.next(frame, option))
                < self.first_unplanned_on_path(self.tree.next(frame, decision.default))
    }

    /// Whether frame `f` has a plan that serves every one of its pixels. A frame planned short
    /// of pixels no drone could reach in time (see
    /// [`crate::planner::PlannerParams::short_when_unreachable`]) counts as unplanned for the
    /// press that would choose it: waiting for it, the press gives the planner a later,
    /// reachable version of the frame instead of a picture short.
    fn planned_whole(&self, f: FrameId) -> bool {
        self.planner
            .frame_plan(f)
            .is_some_and(|plan| plan.unassigned_pixels().next().is_none())
    }

    /// Tick of the earliest frame not planned whole at or below `first` (u64::MAX if none).
    fn first_unplanned_in_subtree(&self, first: Option<FrameId>) -> u64 {
        let mut earliest = u64::MAX;
        let mut stack: Vec<FrameId> = first.into_iter().collect();
        while let Some(f) = stack.pop() {
            if !self.planned_whole(f) {
                earliest = earliest.min(self.tree.node(f).tick);
                continue;
            }
            stack.extend(self.tree.live_children(f));
        }
        earliest
    }

    /// Tick of the earliest frame not planned whole from `first` down the defaults (u64::MAX
    /// if none).
    fn first_unplanned_on_path(&self, first: Option<FrameId>) -> u64 {
        let mut next = first;
        while let Some(f) = next.filter(|&f| self.tree.contains(f)) {
            if !self.planned_whole(f) {
                return self.tree.node(f).tick;
            }
            next = self.tree.next_effective(f);
        }
        u64::MAX
    }

    /// Counts a tick the swarm held, under the cause that left the buffer dry (the last
    /// replan's failure). Two ticks before the held copies run out, the frame the swarm is
    /// stuck on, if still unplanned, may go short of the pixels the planner cannot serve (and
    /// the frames of the next longest-hold ticks after it), so the hold ends at the longest
    /// hold (degraded, reported, safe).
    fn note_held_tick(&mut self) {
        self.held_in_a_row += 1;
        self.stats.longest_hold = self.stats.longest_hold.max(self.held_in_a_row);
        let cause = self.last_failure.unwrap_or("unplanned");
        *self
            .stats
            .held_by_cause
            .entry(cause.to_string())
            .or_default() += 1;
        let short_of = self.last_short_sprite.as_deref().unwrap_or("none");
        *self
            .stats
            .held_by_sprite
            .entry(short_of.to_string())
            .or_default() += 1;
        let Some(limit) = self.config.degrade_after_held else {
            return;
        };
        let (_, copies_left, stuck) = self.held_copies_ahead();
        let Some(stuck) = stuck else {
            return;
        };
        let out_of_time = copies_left <= 2 || self.held_in_a_row + 2 >= limit;
        if out_of_time && self.planner.frame_plan(stuck).is_none() {
            // The stuck frame, and the few after it (as many as the longest hold): a pixel no
            // drone reaches in time now is rarely reached one tick later, and holding again
            // at once would freeze the game for good in a spell after spell.
            let until = self.tree.node(stuck).tick + limit as u64;
            if self.degraded_until.is_none_or(|u| u < until) {
                self.stats.degraded_spells += 1;
            }
            self.planner.allow_short_until(until);
            self.degraded_until = Some(self.degraded_until.map_or(until, |u| u.max(until)));
        }
    }

    /// The sprite an unreachable-pixel error's pixel belongs to: the entity's id and tag,
    /// the sprite pixel, and how many pixels its frame was short of.
    fn short_pixel_sprite(&self, error: &PlanError) -> Option<(u32, Tag, u32, usize)> {
        let &PlanError::Unreachable {
            frame,
            pixel,
            short,
            ..
        } = error
        else {
            return None;
        };
        let (world, keys) = self.worlds.get(&frame)?;
        let &(entity, sprite_pixel, _) = keys.get(pixel)?;
        let tag = world.get(crate::game::EntityId(entity))?.tag;
        Some((entity, tag, sprite_pixel, short))
    }

    /// Which sprite the pixel of an unreachable-pixel error belongs to, for the reader of
    /// `run -v`: the entity's tag and id, and the sprite pixel.
    fn sprite_of_short_pixel(&self, error: &PlanError) -> Option<String> {
        let (entity, tag, sprite_pixel, _) = self.short_pixel_sprite(error)?;
        Some(format!(
            "pixel {sprite_pixel} of entity {entity}, a {tag:?}"
        ))
    }

    /// The tag of the sprite an unreachable-pixel error's pixel belongs to, marked as a burst
    /// where its frame was short of [`BURST_SHORT`] pixels or more.
    fn what_was_short(&self, error: &PlanError) -> Option<String> {
        let (_, tag, _, short) = self.short_pixel_sprite(error)?;
        Some(if short >= BURST_SHORT {
            format!("{tag:?}, {BURST_SHORT}+ pixels")
        } else {
            format!("{tag:?}")
        })
    }

    /// The held copies ahead of the root on the path to be flown: the last of them, how
    /// many, and the first frame after them (the one the swarm is stuck on), if any.
    fn held_copies_ahead(&self) -> (FrameId, u32, Option<FrameId>) {
        let mut last_copy = self.tree.root();
        let mut copies = 0;
        loop {
            match self.tree.next_effective(last_copy) {
                Some(f) if self.held_copies.contains(&f) => {
                    last_copy = f;
                    copies += 1;
                }
                other => return (last_copy, copies, other),
            }
        }
    }

    /// Ticks after a failure in which frames may be planned short of the pixels its drones
    /// carried.
    fn failure_grace(&self) -> u64 {
        self.config.buffer_depth as u64 + 10
    }

    /// Lets the frames due next tick go short ([`EngineConfig::short_when_due`]): a hold for
    /// them would freeze the game and, as measured, rarely brings the missing drones in. They
    /// go short on their first trial of the call, and the search does not backtrack into
    /// them: at 16,000 drones a full first trial of a frame short of a hundred pixels spent
    /// the replan's budget before the short plan was made, and the swarm held (shapes seed 3:
    /// 19 held ticks, none so). Such frames are reported as degraded.
    fn let_the_due_frames_go_short(&mut self) {
        let due = self.tree.node(self.tree.root()).tick + 1;
        self.planner.allow_short_until(due);
        self.degraded_until = Some(self.degraded_until.map_or(due, |u| u.max(due)));
    }

    /// Records a frame flown short of the pixels `missing`, and whether it was let go short
    /// after holding too long rather than after a failure.
    fn note_short_frame(&mut self, tick: u64, missing: Vec<u32>) {
        self.stats.short_frames.push((tick, missing.len()));
        self.stats.short_pixels.push((tick, missing));
        let grace = self.failure_grace();
        let after_failure = self
            .stats
            .failures
            .iter()
            .any(|&(t, _)| tick > t && tick <= t + grace);
        if self.degraded_until.is_some_and(|u| tick <= u) && !after_failure {
            self.stats.degraded_frames.push(tick);
        }
    }

    fn forget(&mut self, removed: &[FrameId]) {
        self.planner.forget(removed);
        for f in removed {
            self.worlds.remove(f);
            self.held_copies.remove(f);
            self.unshowable.remove(f);
        }
    }

    /// Checks the step from the root to `next` with the independent verifier.
    fn step_verifies(&mut self, next: FrameId) -> bool {
        if !self.config.verify_steps {
            return true;
        }
        let root = self.tree.root();
        let (Some(root_plan), Some(next_plan)) =
            (self.planner.frame_plan(root), self.planner.frame_plan(next))
        else {
            return false;
        };
        let root_node = self.tree.node(root);
        let next_node = self.tree.node(next);
        let mut step = FlightRecorder::new(
            &root_node.frame,
            root_plan,
            root_node.tick,
            self.config.step,
            self.config.limits,
            self.hold_time(),
        );
        for (_, lost) in &self.stats.failures {
            for &d in lost {
                step.mark_lost(d);
            }
        }
        step.record_step(
            (&root_node.frame, root_plan),
            (&next_node.frame, next_plan),
            next_node.tick,
            &next_node.tracking,
        );
        // The recorder keeps the tracking the step asks of the flight (no drone at either end,
        // or a lost one: not carried, checked as a short pixel below), as for the whole show.
        let options = VerifyOptions {
            tracking: step.tracking_specs(),
            ..VerifyOptions::default()
        };
        let report = verify(step.show(), &options);
        // A frame planned short after a drone loss misses the pixels it has no drone for; that
        // is expected (and reported), anything else is not.
        let unassigned = |frame_index: usize, pixel: usize| {
            let plan = if frame_index == 0 {
                root_plan
            } else {
                next_plan
            };
            plan.drone_of.get(pixel) == Some(&crate::model::NO_DRONE)
        };
        let expected = |b: &crate::verify::Breach| match b {
            crate::verify::Breach::MissingPixel {
                frame_index, pixel, ..
            }
            | crate::verify::Breach::WrongColor {
                frame_index, pixel, ..
            } => unassigned(*frame_index, *pixel),
            _ => false,
        };
        if report.breaches.iter().all(expected) && report.breaches.len() == report.counts.total() {
            true
        } else {
            self.stats.rejected_steps += 1;
            // The first breach the step was refused for, not an expected missing pixel.
            let refused_for = report.breaches.iter().find(|b| !expected(b));
            self.stats.last_refusal = refused_for
                .or(report.breaches.first())
                .map(|b| b.to_string());
            self.planner.unplan_subtree(&self.tree, next);
            false
        }
    }

    fn hold_time(&self) -> f64 {
        self.config.planner.hold_fraction as f64 * self.config.step
    }

    /// Executes the step from the root to `next` and makes `next` the root.
    fn fly(&mut self, root: FrameId, next: FrameId) {
        let missing: Vec<u32> = self.planner.frame_plan(next).map_or(Vec::new(), |p| {
            p.unassigned_pixels().map(|p| p as u32).collect()
        });
        if !missing.is_empty() {
            self.note_short_frame(self.tree.node(next).tick, missing);
        }
        if let Some(left_out) = self.unshowable.remove(&next) {
            let tick = self.tree.node(next).tick;
            self.stats.unshowable_pixels.push((tick, left_out));
        }
        let root_node = self.tree.node(root);
        let next_node = self.tree.node(next);
        self.recorder.record_step(
            (
                &root_node.frame,
                self.planner.frame_plan(root).expect("root planned"),
            ),
            (
                &next_node.frame,
                self.planner.frame_plan(next).expect("next planned"),
            ),
            next_node.tick,
            &next_node.tracking,
        );
        if let Ok(removed) = self.tree.advance_root(next) {
            self.forget(&removed);
        }
        self.settle_flight();
    }

    /// The buffer ran dry: the swarm holds the current formation, and the frame tree is pushed
    /// back by a few held copies of the current frame, so the planner gets that much more time
    /// to reach the frames it could not plan.
    fn hold(&mut self) {
        let root = self.tree.root();
        let plan = self.planner.frame_plan(root).expect("root planned").clone();
        let held = FramePlan {
            depart: vec![0.0; plan.drone_count()],
            ..plan.clone()
        };
        // Push the tree back unless the next frames are already held copies of this one.
        let next_is_copy = self
            .tree
            .live_children(root)
            .next()
            .is_some_and(|c| self.tree.node(c).frame == self.tree.node(root).frame);
        // A hold that ends at the longest hold gets that many copies at once: time for the
        // hidden drones to reposition over them before the stuck frame comes.
        let spell = self
            .config
            .degrade_after_held
            .map_or(FIRST_HOLD_TICKS, |limit| limit.max(1));
        let copies = if next_is_copy { 1 } else { spell };
        let chain = self
            .tree
            .insert_hold_chain(root, copies)
            .expect("the root is in the tree");
        let world = self.worlds[&root].clone();
        for &f in &chain {
            self.worlds.insert(f, world.clone());
            self.held_copies.insert(f);
        }
        let first = chain[0];
        let missing: Vec<u32> = held.unassigned_pixels().map(|p| p as u32).collect();
        if !missing.is_empty() {
            let tick = self.tree.node(first).tick;
            self.note_short_frame(tick, missing);
        }
        self.planner.set_frame_plan(first, held);
        let frame: Frame = self.tree.node(root).frame.clone();
        let node = self.tree.node(first);
        self.recorder.record_step(
            (&frame, &plan),
            (&node.frame, self.planner.frame_plan(first).expect("set")),
            node.tick,
            &node.tracking,
        );
        if let Ok(removed) = self.tree.advance_root(first) {
            self.forget(&removed);
        }
        self.settle_flight();
    }

    /// While the swarm holds and the frame after the held copies still has no plan, keeps
    /// that frame [`HOLD_LEAD_TICKS`] ahead, so the planner is not left ever less time to bring
    /// hidden drones to it (a relocation from parking takes several ticks).
    fn keep_hold_lead(&mut self) {
        if self.config.degrade_after_held.is_some() {
            return; // the hold ends at the longest hold: no lead to keep
        }
        let (last_copy, copies, first_real) = self.held_copies_ahead();
        let Some(first_real) = first_real else {
            return;
        };
        if copies >= HOLD_LEAD_TICKS || self.planner.frame_plan(first_real).is_some() {
            return;
        }
        // Two more for the one just flown: the lead grows while the planner keeps failing.
        let more = (HOLD_LEAD_TICKS - copies).min(2);
        if let Ok(chain) = self.tree.insert_hold_chain(last_copy, more) {
            let world = self.worlds[&last_copy].clone();
            for f in chain {
                self.worlds.insert(f, world.clone());
                self.held_copies.insert(f);
            }
        }
    }

    /// Extends every leaf to the buffer depth, branching at decision frames.
    fn fill_buffer(&mut self, initial: bool) -> Result<(), EngineError> {
        let depth = self.config.buffer_depth as u64;
        loop {
            let root_tick = self.current_tick();
            let leaves: Vec<FrameId> = self
                .tree
                .leaves()
                .into_iter()
                .filter(|&l| self.tree.node(l).tick < root_tick + depth)
                .filter(|l| self.worlds.get(l).is_some_and(|(w, _)| !w.game_over))
                .collect();
            if leaves.is_empty() {
                return Ok(());
            }
            let (jobs, limited) = self.growth_jobs(&leaves, initial)?;
            // The game's steps and rasterisations, the bulk of the work at thousands of
            // pixels, are independent per new frame: they run on every core, and the tree
            // grows from their results in the order they were asked for (so the same frame
            // ids, whatever the thread count).
            let grower = Grower {
                game: self.game.as_ref(),
                canvas: &self.canvas,
                tree: &self.tree,
                reach: self.config.limits.reach(self.config.step),
                step: self.config.step,
                hop: self
                    .config
                    .limits
                    .reach(self.config.step - self.hold_time())
                    * self.config.planner.reach_margin,
                clearance: self.config.limits.safe_distance + self.config.planner.clearance_margin,
                initial,
            };
            let grown: Vec<Vec<GrownChild>> = jobs
                .par_iter()
                .map(|job| match job {
                    Growth::Branch {
                        leaf,
                        world,
                        keys,
                        options,
                        ..
                    } => options
                        .iter()
                        .map(|&option| grower.grow(*leaf, world, keys, option))
                        .collect(),
                    Growth::HoldOpening { .. } => Vec::new(),
                })
                .collect();
            for (job, children) in jobs.into_iter().zip(grown) {
                match job {
                    Growth::HoldOpening { leaf, world, keys } => {
                        self.hold_opening_frame(leaf, world, keys)
                    }
                    Growth::Branch { leaf, decision, .. } => {
                        self.attach_children(leaf, children, decision)?
                    }
                }
            }
            if limited {
                self.stats.limited_ticks += 1;
                return Ok(());
            }
        }
    }

    /// What one round of growth does to each leaf, in order, and whether the tree limit
    /// stopped the round short.
    fn growth_jobs(
        &self,
        leaves: &[FrameId],
        initial: bool,
    ) -> Result<(Vec<Growth>, bool), EngineError> {
        let mut jobs = Vec::new();
        let mut adding = 0;
        for &leaf in leaves {
            let (world, keys) = self.worlds[&leaf].clone();
            if self.tree.node(leaf).tick < self.config.lead_in_ticks {
                jobs.push(Growth::HoldOpening { leaf, world, keys });
                adding += 1;
                continue;
            }
            let decision = self.game.decision(&world).filter(|d| d.options.len() > 1);
            let options: Vec<Option<usize>> = match &decision {
                Some(d) => (0..d.options.len()).map(Some).collect(),
                None => vec![None],
            };
            let would_be = self.tree.len() + adding + options.len();
            if would_be > self.config.tree_limit {
                if initial {
                    return Err(self.tree_too_large(would_be));
                }
                return Ok((jobs, true));
            }
            adding += options.len();
            jobs.push(Growth::Branch {
                leaf,
                world,
                keys,
                options,
                decision: decision.map(|d| {
                    let labels = d.options.iter().map(|s| s.to_string()).collect();
                    DecisionVariable::new(labels, d.default)
                }),
            });
        }
        Ok((jobs, false))
    }

    /// Adds the grown children of `leaf` to the tree (the first failure, in option order,
    /// is the error), with the leaf's decision.
    fn attach_children(
        &mut self,
        leaf: FrameId,
        children: Vec<GrownChild>,
        decision: Option<DecisionVariable>,
    ) -> Result<(), EngineError> {
        for grown in children {
            let (child_world, frame, child_keys, tracking, left_out) = grown?;
            self.stats.max_pixels = self.stats.max_pixels.max(frame.len());
            let child = self
                .tree
                .add_child(leaf, frame, tracking)
                .expect("tracking built from these frames");
            if left_out > 0 {
                self.unshowable.insert(child, left_out);
            }
            self.worlds.insert(child, (child_world, child_keys));
        }
        if let Some(d) = decision {
            self.tree
                .set_decision(leaf, d)
                .expect("one child per option");
        }
        Ok(())
    }

    /// During the lead-in the opening frame repeats, every pixel kept by its drone.
    fn hold_opening_frame(&mut self, leaf: FrameId, world: World, keys: Vec<PixelKey>) {
        let frame = self.tree.node(leaf).frame.clone();
        let tracking = (0..frame.len() as u32)
            .map(|i| crate::model::TrackedPixel { start: i, end: i })
            .collect();
        let child = self
            .tree
            .add_child(leaf, frame, tracking)
            .expect("identity tracking is valid");
        self.worlds.insert(child, (world, keys));
    }

    /// The refusal of a game whose tree passed the limit while `would_be` frames were asked
    /// for. The buffer is built a level at a time, so every leaf is at least as deep as the
    /// shallowest one: a buffer that deep is contained in what was built, within the limit.
    fn tree_too_large(&self, would_be: usize) -> EngineError {
        let root_tick = self.current_tick();
        let fully_built = self
            .tree
            .leaves()
            .into_iter()
            .map(|l| self.tree.node(l).tick.saturating_sub(root_tick))
            .min()
            .unwrap_or(1) as u32;
        EngineError::TreeTooLarge {
            frames: would_be,
            limit: self.config.tree_limit,
            depth: self.config.buffer_depth,
            suggested_depth: fully_built
                .clamp(1, self.config.buffer_depth.saturating_sub(1).max(1)),
        }
    }

    /// Replans the unplanned frames within the tick budget.
    fn replan(&mut self, paused: bool) -> TickReport {
        let start = Instant::now();
        let (mut frames_planned_short, mut frames_short_reachable) = (0, 0);
        let result = if self.forced_failures > 0 {
            self.forced_failures -= 1;
            self.last_failure = Some("forced");
            self.last_replan_out_of_budget = false;
            Err("planning failure forced for testing".to_string())
        } else {
            if self.config.short_when_due && self.config.degrade_after_held.is_some() {
                self.let_the_due_frames_go_short();
            }
            let result = self.planner.plan(&self.tree);
            frames_planned_short = self.planner.shortfalls();
            frames_short_reachable = self.planner.reachable_shortfalls();
            self.last_failure = result.as_ref().err().map(PlanError::kind);
            self.last_replan_out_of_budget = result.as_ref().is_err_and(PlanError::is_budget_spent);
            if let Err(e) = &result
                && let Some(short_of) = self.what_was_short(e)
            {
                self.last_short_sprite = Some(short_of);
            }
            result.map_err(|e| match self.sprite_of_short_pixel(&e) {
                Some(sprite) => format!("{e} ({sprite})"),
                None => e.to_string(),
            })
        };
        let planning = start.elapsed();
        let root = self.tree.root();
        let root_pixels = self.tree.node(root).frame.len();
        TickReport {
            tick: self.current_tick(),
            planning,
            missed: result.is_err() || planning > self.config.tick_budget,
            paused,
            tree_frames: self.tree.len(),
            unplanned: self.planner.unplanned(&self.tree),
            hidden_drones: self.planner.drone_count() - root_pixels,
            error: result.err(),
            frames_planned_short,
            frames_short_reachable,
        }
    }
}

fn check_tracking_speed(
    parent: &Frame,
    child: &Frame,
    tracking: &[crate::model::TrackedPixel],
    reach: f32,
    step: f64,
) -> Result<(), EngineError> {
    for w in tracking {
        let distance = parent.pixels()[w.start as usize]
            .position
            .distance(child.pixels()[w.end as usize].position);
        if distance > reach * 1.0001 {
            return Err(EngineError::TooSlowForSprites {
                distance,
                reach,
                needed: distance / step as f32,
            });
        }
    }
    Ok(())
}

/// What growing a child frame reads, shared by the threads that grow them.
struct Grower<'a> {
    game: &'a dyn Game,
    canvas: &'a SkyCanvas,
    tree: &'a FrameTree,
    reach: f32,
    step: f64,
    /// How far a drone that showed a pixel can fly in what is left of the step after its hold.
    hop: f32,
    /// The planner's clearance between drones.
    clearance: f32,
    /// Building the opening tree: tracking too fast for the drones is refused.
    initial: bool,
}

/// Rounds of [`Grower::grow`] leaving unshowable pixels out of a frame.
const UNSHOWABLE_ROUNDS: usize = 3;

impl Grower<'_> {
    /// The child of `leaf` for `option`: the game stepped, its frame, and the tracking from
    /// the leaf's frame (checked for speed in the opening tree).
    fn grow(
        &self,
        leaf: FrameId,
        world: &World,
        keys: &[PixelKey],
        option: Option<usize>,
    ) -> GrownChild {
        let tick = self.tree.node(leaf).tick + 1;
        let mut child_world = world.clone();
        step_world(self.game, &mut child_world, option);
        let (mut frame, mut child_keys) = self
            .canvas
            .rasterize(&child_world)
            .map_err(|source| EngineError::Frame { tick, source })?;
        let parent_frame = &self.tree.node(leaf).frame;
        if self.initial {
            let matched = SkyCanvas::tracking(
                (parent_frame, keys),
                (&frame, &child_keys),
                f32::INFINITY,
                0.0,
            );
            check_tracking_speed(parent_frame, &frame, &matched, self.reach, self.step)?;
        }
        let reach = self.reach;
        let track = |frame: &Frame, child_keys: &[PixelKey]| {
            let mut tracking =
                SkyCanvas::tracking((parent_frame, keys), (frame, child_keys), reach, reach);
            self.canvas
                .separate_passes(parent_frame, frame, &mut tracking);
            tracking
        };
        let mut tracking = track(&frame, &child_keys);
        // Pixels no drone can show right after the parent are left out of the frame; a pixel
        // they hid comes back and may be one such in its turn, so a few rounds.
        let mut hidden: FxHashSet<(u32, u32)> = FxHashSet::default();
        let mut left_out = 0;
        for _ in 0..UNSHOWABLE_ROUNDS {
            let unshowable =
                SkyCanvas::unshowable(parent_frame, &frame, &tracking, self.hop, self.clearance);
            if unshowable.is_empty() {
                break;
            }
            left_out += unshowable.len() as u32;
            hidden.extend(unshowable.iter().map(|&j| {
                let k = child_keys[j as usize];
                (k.0, k.1)
            }));
            (frame, child_keys) = self
                .canvas
                .rasterize_hiding(&child_world, &hidden)
                .map_err(|source| EngineError::Frame { tick, source })?;
            tracking = track(&frame, &child_keys);
        }
        Ok((child_world, frame, child_keys, tracking, left_out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{Decision, Entity, KeyBinding, Motion, Sprite, Tag};
    use crate::model::Rgb;

    /// A 2 × 2 block gliding right, no decisions.
    struct Glider;

    impl Game for Glider {
        fn name(&self) -> &'static str {
            "glider"
        }
        fn title(&self) -> &'static str {
            "Glider"
        }
        fn description(&self) -> &'static str {
            "a block that glides"
        }
        fn canvas_size(&self) -> (u32, u32) {
            (16, 8)
        }
        fn default_drones(&self) -> usize {
            30
        }
        fn init(&self, world: &mut World) {
            let sprite = Arc::new(Sprite::rect(2, 2, Rgb::new(255, 255, 0)));
            world.spawn(
                Entity::new(
                    Tag::Player,
                    glam::Vec2::new(2.0, 3.0),
                    sprite,
                    Motion::Tracked,
                )
                .with_velocity(glam::Vec2::new(0.2, 0.0)),
            );
        }
        fn decision(&self, _world: &World) -> Option<Decision> {
            None
        }
        fn update(&self, _world: &mut World, _chosen: Option<&'static str>) {}
        fn key_bindings(&self) -> Vec<KeyBinding> {
            Vec::new()
        }
    }

    /// A game lost at the first decision its player gets wrong (one every tick, "dodge" the
    /// right one), in which a dot lights up at tick 30: only a player who keeps it going sees it.
    struct Gauntlet;

    impl Game for Gauntlet {
        fn name(&self) -> &'static str {
            "gauntlet"
        }
        fn title(&self) -> &'static str {
            "Gauntlet"
        }
        fn description(&self) -> &'static str {
            "dodge every tick, or lose"
        }
        fn canvas_size(&self) -> (u32, u32) {
            (16, 8)
        }
        fn default_drones(&self) -> usize {
            30
        }
        fn init(&self, _world: &mut World) {}
        fn decision(&self, _world: &World) -> Option<Decision> {
            Some(Decision {
                options: vec!["wait", "dodge"],
                default: 0,
            })
        }
        fn update(&self, world: &mut World, chosen: Option<&'static str>) {
            if chosen != Some("dodge") {
                world.game_over = true;
            } else if world.tick == 30 {
                let dot = Arc::new(Sprite::dot(Rgb::new(255, 255, 255)));
                world.spawn(Entity::new(
                    Tag::Player,
                    glam::Vec2::new(8.0, 4.0),
                    dot,
                    Motion::Tracked,
                ));
            }
        }
        fn key_bindings(&self) -> Vec<KeyBinding> {
            Vec::new()
        }
        fn autoplay(&self, _world: &World, _decision: &Decision, _roll: u64) -> usize {
            1
        }
    }

    /// The rehearsals play as the game's bot does: options at random lose this game within a
    /// few ticks (any of the four rehearsals lasting to tick 30: a chance of about 2^-29), so
    /// only the bot's rehearsals find where the dot will want a drone.
    #[test]
    fn the_rehearsals_play_as_the_bot_and_see_what_a_game_in_progress_shows() {
        let limits = Limits::default();
        let canvas = SkyCanvas::new(16, 8, CanvasConfig::for_limits(&limits), &limits);
        let mut world = World::new(16, 8, 1);
        Gauntlet.init(&mut world);
        let demand = rehearse_demand(&Gauntlet, &world, &canvas, limits.reach(0.1), 1)
            .expect("the rehearsals draw every frame");
        assert!(!demand.is_empty(), "the dot of tick 30 is rehearsed");
        let mut lit = world.clone();
        while lit.tick < 31 {
            step_world(&Gauntlet, &mut lit, Some(1));
        }
        let (frame, _) = canvas.rasterize(&lit).expect("draws");
        let dot = frame.pixels()[0].position;
        assert!(
            demand.iter().all(|p| p.distance(dot) < 1e-3),
            "all the demand is the dot's: {demand:?} against {dot}"
        );
    }

    fn glider() -> Engine {
        let mut config = EngineConfig {
            drones: 30,
            seed: 1,
            ..EngineConfig::default()
        };
        config.planner.work_budget = Some(60_000);
        let mut engine = Engine::new(Arc::new(Glider), config).expect("the glider starts");
        for _ in 0..15 {
            engine.tick();
        }
        engine
    }

    #[test]
    fn a_dry_buffer_is_pushed_back_by_the_longest_hold_of_copies_of_the_frame_shown() {
        let mut engine = glider();
        let root = engine.tree.root();
        let shown = engine.tree.node(root).frame.clone();
        let next = engine.tree.next_effective(root).unwrap();
        let next_tick = engine.tree.node(next).tick;
        engine.planner.unplan_subtree(&engine.tree, next);
        engine.force_planning_failures(1);
        let report = engine.tick();
        assert!(report.paused, "the buffer was dry");
        let (_, copies, stuck) = engine.held_copies_ahead();
        assert_eq!(
            copies + 1,
            DEFAULT_LONGEST_HOLD,
            "one copy flown, the rest ahead"
        );
        assert_eq!(
            stuck,
            Some(next),
            "the frame it is stuck on comes after the copies"
        );
        assert_eq!(
            engine.tree.node(next).tick,
            next_tick + DEFAULT_LONGEST_HOLD as u64,
            "and is shown as many ticks later"
        );
        let mut f = engine.tree.root();
        while let Some(c) = engine
            .tree
            .next_effective(f)
            .filter(|c| engine.held_copies.contains(c))
        {
            assert_eq!(
                engine.tree.node(c).frame,
                shown,
                "every copy shows the frame shown"
            );
            f = c;
        }
    }

    #[test]
    fn a_copy_the_planner_has_not_reached_holds_the_swarm_still() {
        let mut engine = glider();
        let next = engine.tree.next_effective(engine.tree.root()).unwrap();
        engine.planner.unplan_subtree(&engine.tree, next);
        engine.force_planning_failures(DEFAULT_LONGEST_HOLD + 2);
        let mut held = 0;
        for _ in 0..DEFAULT_LONGEST_HOLD {
            let before = engine
                .planner
                .frame_plan(engine.tree.root())
                .unwrap()
                .positions
                .clone();
            held += engine.tick().paused as u32;
            let after = &engine
                .planner
                .frame_plan(engine.tree.root())
                .unwrap()
                .positions;
            assert_eq!(&before, after, "nothing moves while no copy is planned");
        }
        assert_eq!(held, DEFAULT_LONGEST_HOLD);
        assert_eq!(engine.stats().longest_hold, DEFAULT_LONGEST_HOLD);
    }

    /// A block that steps right while "go" is chosen (a decision every 2 ticks).
    struct Switch;

    impl Game for Switch {
        fn name(&self) -> &'static str {
            "switch"
        }
        fn title(&self) -> &'static str {
            "Switch"
        }
        fn description(&self) -> &'static str {
            "a block that moves when told"
        }
        fn canvas_size(&self) -> (u32, u32) {
            (16, 8)
        }
        fn default_drones(&self) -> usize {
            30
        }
        fn init(&self, world: &mut World) {
            let sprite = Arc::new(Sprite::rect(2, 2, Rgb::new(255, 255, 0)));
            let at = glam::Vec2::new(2.0, 3.0);
            world.spawn(Entity::new(Tag::Player, at, sprite, Motion::Tracked));
        }
        fn decision(&self, world: &World) -> Option<Decision> {
            world.tick.is_multiple_of(2).then(|| Decision {
                options: vec!["stay", "go"],
                default: 0,
            })
        }
        fn update(&self, world: &mut World, chosen: Option<&'static str>) {
            let id = world.with_tag(Tag::Player)[0];
            let e = world.get_mut(id).expect("the block");
            e.velocity = match chosen {
                Some("go") => glam::Vec2::new(0.3, 0.0),
                Some(_) => glam::Vec2::ZERO,
                None => e.velocity,
            };
        }
        fn key_bindings(&self) -> Vec<KeyBinding> {
            Vec::new()
        }
    }

    /// The switch after a few ticks, with "go" pressed and its future unplanned while the
    /// default's stays planned.
    fn switch_with_unplanned_go(press_wait: f64) -> (Engine, FrameId) {
        let mut config = EngineConfig {
            drones: 30,
            seed: 1,
            press_wait,
            ..EngineConfig::default()
        };
        config.planner.work_budget = Some(60_000);
        let mut engine = Engine::new(Arc::new(Switch), config).expect("the switch starts");
        for _ in 0..15 {
            engine.tick();
        }
        let (decision, _) = engine.next_open_decision().expect("an open decision");
        let go = engine.tree.next(decision, 1).expect("go's future");
        engine.planner.unplan_subtree(&engine.tree, go);
        engine.press("go");
        (engine, decision)
    }

    #[test]
    fn a_press_waits_for_its_future_to_be_planned_then_is_taken() {
        let (mut engine, decision) = switch_with_unplanned_go(DEFAULT_PRESS_WAIT);
        engine.apply_decisions();
        let chosen = |e: &Engine| e.tree.node(decision).decision.as_ref().unwrap().chosen;
        assert_eq!(chosen(&engine), None, "the decision is still open");
        assert_eq!(engine.pending.len(), 1, "the press waits");
        assert_eq!(engine.stats().waited_presses, 1);
        engine.apply_decisions();
        assert_eq!(engine.stats().waited_presses, 1, "a press waits once");
        engine
            .planner
            .plan(&engine.tree)
            .expect("go's future plans");
        engine.apply_decisions();
        assert_eq!(chosen(&engine), Some(1), "once planned, go is taken");
        assert!(engine.pending.is_empty());
    }

    #[test]
    fn a_press_is_taken_at_once_without_a_wait_or_after_waiting_its_longest() {
        let (mut engine, decision) = switch_with_unplanned_go(0.0);
        engine.apply_decisions();
        let chosen = engine.tree.node(decision).decision.as_ref().unwrap().chosen;
        assert_eq!(chosen, Some(1), "no wait: taken into the unplanned future");
        assert_eq!(engine.stats().waited_presses, 0);

        let (mut engine, decision) = switch_with_unplanned_go(DEFAULT_PRESS_WAIT);
        engine.pending[0].at -= DEFAULT_PRESS_WAIT;
        engine.apply_decisions();
        let chosen = engine.tree.node(decision).decision.as_ref().unwrap().chosen;
        assert_eq!(
            chosen,
            Some(1),
            "waited its longest: taken whatever the plan"
        );
    }
}

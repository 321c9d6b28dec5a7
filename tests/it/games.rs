//! Integration tests: the demo games in `games/`, compiled here exactly as the binary compiles
//! them (only swarmcade's public API). A scripted press changes the shown frames as the game
//! says, the flown show passes the verifier, and the bots play sensibly.

#[path = "../../games/mod.rs"]
#[allow(dead_code)]
pub(crate) mod catalog;

use glam::{Vec2, Vec3};
use std::sync::Arc;
use swarmcade::controller::{Engine, EngineConfig};
use swarmcade::game::{Game, World};
use swarmcade::model::{Pixel, Rgb};

fn game(name: &str) -> Arc<dyn Game> {
    catalog::all()
        .into_iter()
        .find(|g| g.name() == name)
        .unwrap_or_else(|| panic!("no game {name}"))
}

/// A demo game at its default drone count with the replan time budget lifted, so what the
/// planner finds (and so the show) cannot depend on how busy the machine is.
pub(crate) fn unhurried_engine(name: &str, seed: u64) -> Engine {
    let game = game(name);
    let config = EngineConfig {
        drones: game.default_drones(),
        seed,
        tick_budget: std::time::Duration::from_secs(60),
        ..EngineConfig::default()
    };
    Engine::new(game, config).expect("the game starts")
}

/// A demo game at its default drone count under the headless commands' work budget (the same
/// show on every run), with `tweak` applied to the configuration.
fn budgeted_engine(name: &str, seed: u64, tweak: impl FnOnce(&mut EngineConfig)) -> Engine {
    let game = game(name);
    let mut config = EngineConfig {
        drones: game.default_drones(),
        seed,
        ..EngineConfig::default()
    };
    config.planner.work_budget = Some(60_000);
    tweak(&mut config);
    Engine::new(game, config).expect("the game starts")
}

/// A demo game at its default drone count under the headless commands' work budget, so the
/// pressed and the idle flight it is compared with do not depend on how busy the machine is.
fn engine(game: &Arc<dyn Game>) -> Engine {
    let mut config = EngineConfig {
        drones: game.default_drones(),
        seed: 1,
        ..EngineConfig::default()
    };
    config.planner.work_budget = Some(60_000);
    Engine::new(game.clone(), config).expect("the game starts")
}

/// Flies `ticks` ticks, pressing `press` (if any) just before the engine's tick `at`.
fn fly(game: &Arc<dyn Game>, press: Option<(&str, u64)>, ticks: u64) -> Engine {
    let mut engine = engine(game);
    for _ in 0..ticks {
        if let Some((option, at)) = press
            && engine.current_tick() == at
        {
            engine.press(option);
        }
        engine.tick();
    }
    assert_only_reported_breaches(&engine);
    engine
}

/// The flight is safe always, and complete except for the frames the engine reports it flew
/// short (after a drone loss, or degraded after holding too long).
fn assert_only_reported_breaches(engine: &Engine) {
    let report = engine.verify_flight();
    let unexpected = engine.unexpected_breaches(&report);
    assert!(
        unexpected.is_empty(),
        "unexpected breach: {}",
        unexpected[0]
    );
}

/// Canvas cell of a shown pixel.
fn cell(engine: &Engine, p: &Pixel) -> Vec2 {
    let origin: Vec3 = engine.canvas().to_sky(Vec2::ZERO);
    let spacing = engine.canvas().config().spacing;
    Vec2::new(
        (p.position.x - origin.x) / spacing,
        (p.position.z - origin.z) / spacing,
    )
}

/// The frames the audience sees, in order: those shown so far, then those buffered on the
/// path that will be flown (the options decided, defaults elsewhere). A dry buffer only
/// delays the buffered ones; it never changes them.
fn seen_and_coming(engine: &Engine) -> Vec<Vec<Pixel>> {
    let mut frames: Vec<Vec<Pixel>> = engine
        .show()
        .frames
        .iter()
        .map(|f| f.pixels.clone())
        .collect();
    let tree = engine.tree();
    let mut at = tree.root();
    while let Some(next) = tree.next_effective(at).filter(|&n| tree.contains(n)) {
        frames.push(tree.node(next).frame.pixels().to_vec());
        at = next;
    }
    frames
}

/// Cells of the pixels of colour `color` in each frame seen or coming.
fn cells_of(engine: &Engine, color: Rgb) -> Vec<Vec<Vec2>> {
    let cells = |f: &Vec<Pixel>| {
        f.iter()
            .filter(|p| p.color == color)
            .map(|p| cell(engine, p))
            .collect()
    };
    seen_and_coming(engine).iter().map(cells).collect()
}

/// The press took effect within `ticks` ticks (the engine measures press to first frame).
fn assert_latency(engine: &Engine, ticks: f64) {
    let latencies = &engine.stats().latencies;
    assert_eq!(latencies.len(), 1, "the press was applied");
    assert!(
        latencies[0] <= ticks * 0.1 + 1e-9,
        "latency {} s",
        latencies[0]
    );
}

const LEAD_IN: u64 = 10;

#[test]
fn games_are_listed_with_titles_and_keys() {
    let names: Vec<&str> = catalog::all().iter().map(|g| g.name()).collect();
    for name in ["invaders", "jumper", "breakout"] {
        assert!(names.contains(&name), "{name} missing from {names:?}");
        let g = game(name);
        assert!(!g.title().is_empty() && !g.description().is_empty());
        assert!(!g.key_bindings().is_empty());
    }
}

#[test]
fn invaders_fire_shows_a_bullet_above_the_ship() {
    let g = game("invaders");
    let bullet = Rgb::new(255, 255, 200);
    let press = LEAD_IN + 2;
    let fired = fly(&g, Some(("fire", press)), press + 12);
    let idle = fly(&g, None, press + 12);
    assert_latency(&fired, 7.0);
    assert!(
        cells_of(&idle, bullet).iter().all(|c| c.is_empty()),
        "no shot without a press"
    );
    let shots = cells_of(&fired, bullet);
    let first = shots
        .iter()
        .position(|c| !c.is_empty())
        .expect("a bullet appears");
    let at = shots[first][0];
    assert!(
        at.y >= 3.5 && (at.x - 19.5).abs() < 3.0,
        "bullet at {at} is above the ship"
    );
    // It flies up.
    let later = shots[first + 1..]
        .iter()
        .find(|c| !c.is_empty() && c[0] != at);
    assert!(later.expect("still flying")[0].y > at.y);
}

#[test]
fn jumper_jump_makes_the_character_rise() {
    let g = game("jumper");
    let legs = Rgb::new(60, 90, 255);
    let press = LEAD_IN + 8;
    let jumped = fly(&g, Some(("jump", press)), press + 12);
    let ran = fly(&g, None, press + 12);
    assert_latency(&jumped, 2.0);
    let height = |e: &Engine| -> Vec<f32> {
        cells_of(e, legs)
            .iter()
            .map(|c| c.iter().map(|p| p.y).fold(f32::MIN, f32::max))
            .collect()
    };
    let (up, flat) = (height(&jumped), height(&ran));
    assert!(
        flat.iter().all(|&y| (y - 1.0).abs() < 0.01),
        "runs on the ground: {flat:?}"
    );
    let peak = up.iter().cloned().fold(f32::MIN, f32::max);
    assert!(peak >= 4.0, "rises at least 3 cells: {up:?}");
}

#[test]
fn breakout_left_moves_the_paddle_left() {
    let g = game("breakout");
    let paddle = Rgb::new(200, 220, 255);
    let press = LEAD_IN + 2;
    let moved = fly(&g, Some(("left", press)), press + 12);
    let stayed = fly(&g, None, press + 12);
    assert_latency(&moved, 5.0);
    let mean_x = |e: &Engine| -> Vec<f32> {
        cells_of(e, paddle)
            .iter()
            .map(|c| c.iter().map(|p| p.x).sum::<f32>() / c.len().max(1) as f32)
            .collect()
    };
    let (a, b) = (mean_x(&moved), mean_x(&stayed));
    assert!(
        b.iter().all(|&x| (x - 13.0).abs() < 0.01),
        "the idle paddle stays: {b:?}"
    );
    let least = a.iter().cloned().fold(f32::MAX, f32::min);
    assert!(least < 13.0 - 1.0, "the paddle moved left: {a:?}");
    // Tracked: never more than a drone's reach (0.8 m = 0.38 cells) per tick.
    assert!(a.windows(2).all(|w| (w[1] - w[0]).abs() < 0.38), "{a:?}");
}

/// Plays a game's bot on the bare world (no planning) for `ticks` ticks.
fn bot_plays(name: &str, ticks: u64) -> World {
    swarmcade::game::bot_plays(game(name).as_ref(), 7, ticks)
}

#[test]
fn bots_play_sensibly() {
    for name in ["invaders", "jumper", "breakout"] {
        let world = bot_plays(name, 600);
        assert!(world.score > 0, "{name}: the bot scores");
        assert!(
            !world.game_over,
            "{name}: the bot survives 60 s (score {})",
            world.score
        );
    }
}

/// The benchmark contingency tree of issue 3 (`swarmcade tree --drones 1000 --depth 10
/// --options 2 --decide-every 3`): planned whole before the show, on every branch it passes
/// the verifier. Relocations still under way where one branch's planned frames end must carry
/// on into frames planned later; when they did not, every seed fell one pixel short.
#[test]
fn the_benchmark_tree_plans_and_verifies_on_every_branch() {
    use swarmcade::sim::{branch_show, branch_tracking};
    use swarmcade::verify::{VerifyOptions, verify};
    for seed in [1, 5] {
        let scene = catalog::shapes::Shapes::for_pixels(666, 2, 3);
        let config = EngineConfig {
            drones: 1000,
            buffer_depth: 20,
            lead_in_ticks: 10,
            seed,
            ..EngineConfig::default()
        };
        let engine = Engine::new(Arc::new(scene), config).expect("the scene starts");
        assert!(
            engine.opening_error().is_none(),
            "seed {seed}: {:?}",
            engine.opening_error()
        );
        let tree = engine.tree();
        let plan = engine.planner().contingency_plan();
        let limits = *engine.planner().limits();
        let hold = engine.config().planner.hold_fraction as f64 * engine.config().step;
        let branches = tree.branches();
        assert!(branches.len() >= 16, "the tree branches");
        for branch in branches {
            let show = branch_show(tree, plan, &branch, limits, hold).expect("fully planned");
            let tracking = branch_tracking(tree, &branch);
            let options = VerifyOptions {
                tracking,
                ..VerifyOptions::default()
            };
            let report = verify(&show, &options);
            assert!(report.is_clean(), "seed {seed}: {}", report.verdict_line());
        }
    }
}

/// Under a trial or work budget (instead of the wall-clock one) the same seed and inputs give
/// the same show however loaded the machine is, even when the budget cuts the planner short.
#[test]
fn a_trial_budget_makes_play_deterministic() {
    budget_makes_play_deterministic(|params| params.trial_budget = Some(10), "trial budget");
}

#[test]
fn a_work_budget_makes_play_deterministic() {
    budget_makes_play_deterministic(|params| params.work_budget = Some(1500), "work budget");
}

fn budget_makes_play_deterministic(
    set_budget: impl Fn(&mut swarmcade::planner::PlannerParams),
    message: &str,
) {
    use swarmcade::controller::{Driver, run_headless};
    let fly = || {
        let mut config = EngineConfig {
            drones: 600,
            seed: 3,
            // A wall clock this generous never binds: only the budget under test does.
            tick_budget: std::time::Duration::from_secs(3600),
            ..EngineConfig::default()
        };
        set_budget(&mut config.planner);
        let scene = catalog::shapes::Shapes::for_pixels(400, 2, 3);
        let mut engine = Engine::new(Arc::new(scene), config).expect("the scene starts");
        let mut cut_short = 0;
        run_headless(&mut engine, &mut Driver::Autoplay(3), 60, |_, report| {
            cut_short += report.error.as_ref().is_some_and(|e| e.contains(message)) as u32;
        });
        (engine.finished_show().0, cut_short)
    };
    let (a, cut_a) = fly();
    let (b, cut_b) = fly();
    assert!(cut_a > 0, "the budget binds");
    assert_eq!(cut_a, cut_b);
    assert!(a == b, "the same show twice");
}

/// The engine's parallel parts (the game's new frames, the step check, the verifier) change
/// how fast a show is made, never which show: the same seed and inputs give the same show on
/// 1, 2 and 16 threads, branching game and all.
#[test]
fn the_show_is_the_same_on_any_number_of_threads() {
    use swarmcade::controller::{Driver, run_headless};
    // Invaders at its default count; shapes at 5,000 drones, enough for the planner's
    // conflict sweep to split into chunks on the pool.
    for (name, drones, ticks) in [("invaders", None, 80), ("shapes", Some(5_000), 25)] {
        let fly = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool");
            pool.install(|| {
                let mut engine = match drones {
                    None => budgeted_engine(name, 5, |_| {}),
                    Some(drones) => {
                        let game = game(name).resized(drones).expect("shapes resizes");
                        let mut config = EngineConfig {
                            drones,
                            seed: 5,
                            ..EngineConfig::default()
                        };
                        config.planner.work_budget = Some(60_000);
                        Engine::new(game, config).expect("the game starts")
                    }
                };
                run_headless(&mut engine, &mut Driver::Autoplay(5), ticks, |_, _| {});
                engine.finished_show().0
            })
        };
        let one = fly(1);
        assert!(fly(2) == one, "{name}: 2 threads fly another show than 1");
        assert!(fly(16) == one, "{name}: 16 threads fly another show than 1");
    }
}

/// After a loss, a sprite pixel whose way is blocked by the lost drone goes short for a frame.
/// The step check used to demand that its drone carry it on all the same, refused every such
/// step and held the show (273 refused steps in 1,200 ticks of the reliability issue's run).
#[test]
fn steps_with_pixels_short_after_a_loss_are_flown_not_refused() {
    use swarmcade::controller::{Driver, run_headless};
    let mut engine = unhurried_engine("invaders", 0);
    let mut driver = Driver::Autoplay(4);
    run_headless(&mut engine, &mut driver, 100, |_, _| {});
    engine.fail_drones(20);
    run_headless(&mut engine, &mut driver, 60, |_, _| {});
    let stats = engine.stats();
    assert_eq!(stats.rejected_steps, 0, "refused: {:?}", stats.last_refusal);
    assert_only_reported_breaches(&engine);
}

/// With hidden drones to spare, the pixels lost drones carried, and those they stood on, are
/// shown again within a few ticks: a lost drone backs out of the display instead of hovering
/// on its pixels for the rest of the show (which kept five pixels short for 700 ticks in the
/// reliability issue's run).
#[test]
fn after_a_loss_frames_are_short_for_a_few_ticks_only() {
    use swarmcade::controller::{Driver, run_headless};
    let mut engine = budgeted_engine("invaders", 0, |_| {});
    let mut driver = Driver::Autoplay(4);
    run_headless(&mut engine, &mut driver, 100, |_, _| {});
    engine.fail_drones(5);
    run_headless(&mut engine, &mut driver, 100, |_, _| {});
    engine.fail_drones(20);
    run_headless(&mut engine, &mut driver, 100, |_, _| {});
    let shortfall = engine.stats().shortfall_per_failure();
    assert_eq!(shortfall.len(), 2);
    for failure in &shortfall {
        assert!(
            failure.short_ticks <= 20,
            "{} frames short after the failure at tick {} ({:?})",
            failure.short_ticks,
            failure.tick,
            engine.stats().short_frames
        );
    }
    assert_only_reported_breaches(&engine);
}

/// Some frames were let go short (`some`: what that means here), and every one of them is
/// among the short frames the engine reports.
fn assert_degraded_frames_reported(stats: &swarmcade::controller::EngineStats, some: &str) {
    assert!(!stats.degraded_frames.is_empty(), "{some}");
    for t in &stats.degraded_frames {
        assert!(
            stats.short_frames.iter().any(|(s, _)| s == t),
            "tick {t} reported short"
        );
    }
}

/// Held too long, the controller lets the frames up to the end of the buffer go short — out to
/// the frame the planner is stuck on, which held copies push well past the buffer depth (the
/// allowance used to stop short of it, so a show held for good despite `--degrade-after`).
/// Those frames are reported apart from failures' and are the only breaches.
#[test]
fn holding_too_long_lets_the_stuck_frame_go_short_and_the_game_goes_on() {
    use swarmcade::controller::{Driver, run_headless};
    // Presses taken at once and too few drones to spare (a wave lights 192 pixels), so this
    // game holds long enough to test what ends a hold (at its default count the planner no
    // longer holds it 20 ticks in a row).
    let mut engine = budgeted_engine("invaders", 0, |c| {
        c.drones = 230;
        c.degrade_after_held = Some(20);
        c.short_when_due = false;
        c.press_wait = 0.0;
    });
    let mut driver = Driver::Autoplay(2);
    run_headless(&mut engine, &mut driver, 700, |_, _| {});
    let stats = engine.stats();
    assert!(stats.degraded_spells > 0, "the show held too long");
    assert_degraded_frames_reported(stats, "frames were let go short");
    assert!(
        stats.pauses < 300,
        "{} of 700 ticks held (310 before the allowance reached the stuck frame)",
        stats.pauses
    );
    assert_only_reported_breaches(&engine);
}

/// A flight that is not kept is verified in stretches and let go (flat memory over a long
/// show), and the verdict on it is the one on the whole flight kept: the same breaches (here
/// the short frames after a loss, in the first stretch), the same closest pair.
#[test]
fn a_flight_verified_in_stretches_gets_the_verdict_of_the_whole() {
    use swarmcade::controller::{Driver, SETTLE_FRAMES, run_headless};
    let fly = |keep_flight: bool| {
        let mut engine = budgeted_engine("invaders", 2, |c| c.keep_flight = keep_flight);
        let mut driver = Driver::Autoplay(4);
        run_headless(&mut engine, &mut driver, 80, |_, _| {});
        engine.fail_drones(20);
        run_headless(
            &mut engine,
            &mut driver,
            SETTLE_FRAMES as u64 + 60,
            |_, _| {},
        );
        let kept_frames = engine.finished_show().0.frames.len();
        (engine.verify_flight(), kept_frames)
    };
    let (whole, all_frames) = fly(true);
    let (stretches, last_stretch) = fly(false);
    assert!(
        whole.counts.total() > 0,
        "the loss leaves some frames short"
    );
    assert_eq!(stretches.counts, whole.counts);
    assert_eq!(stretches.breaches, whole.breaches);
    assert_eq!(stretches.frames, whole.frames);
    // The same pair at the same instant; its distance and time to rounding only, since each
    // stretch measures time from its own start.
    let (d, a, b, t) = stretches.min_separation;
    let (d0, a0, b0, t0) = whole.min_separation;
    assert_eq!((a, b), (a0, b0), "the closest pair");
    assert!(
        (d - d0).abs() < 1e-4 && (t - t0).abs() < 1e-4,
        "closest approach {d} m at {t} s in stretches, {d0} m at {t0} s over the whole"
    );
    assert!(
        last_stretch < all_frames / 2,
        "{last_stretch} of {all_frames} frames kept"
    );
}

/// A hold is the game freezing for its player: it ends at the longest hold, the frame it was
/// stuck on let go short and reported, never flown unsafe. Held as long as it takes
/// (`degrade_after_held: None`), the same game holds longer. (Holding before a frame goes
/// short, so that this game holds at all.)
#[test]
fn no_hold_outlasts_the_longest_hold() {
    use swarmcade::controller::{DEFAULT_LONGEST_HOLD, Driver, run_headless};
    let fly = |limit: Option<u32>| {
        // Presses taken at once: a press that waits for its plan holds less, and this test
        // is about the holds.
        // Seed 1: since the forecast's pixels each want a drone, seed 8 no longer holds.
        let mut engine = budgeted_engine("invaders", 1, |c| {
            c.degrade_after_held = limit;
            c.short_when_due = false;
            c.press_wait = 0.0;
        });
        run_headless(&mut engine, &mut Driver::Autoplay(1), 300, |_, _| {});
        engine
    };
    let capped = fly(Some(DEFAULT_LONGEST_HOLD));
    let stats = capped.stats();
    assert!(
        stats.pauses > 0,
        "this game holds at all (else the test guards nothing)"
    );
    assert!(
        stats.longest_hold <= DEFAULT_LONGEST_HOLD,
        "longest hold {} ticks",
        stats.longest_hold
    );
    assert_eq!(
        stats.held_by_cause.values().sum::<u32>(),
        stats.pauses,
        "every held tick has a cause"
    );
    assert_eq!(
        stats.held_by_sprite.values().sum::<u32>(),
        stats.pauses,
        "every held tick is counted by what was short"
    );
    assert!(
        stats.held_by_sprite.keys().any(|k| k != "none"),
        "some hold is traced to the sprite its frame was short of: {:?}",
        stats.held_by_sprite
    );
    assert_only_reported_breaches(&capped);
    let unbounded = fly(None);
    assert!(
        unbounded.stats().longest_hold > DEFAULT_LONGEST_HOLD,
        "held as long as it takes, the longest hold is {}",
        unbounded.stats().longest_hold
    );
}

/// A frame due next tick that the planner cannot serve whole goes short on time (reported,
/// the only breaches) rather than freezing the game: the run that holds above, flown with the
/// default, holds less and flies frames let go short instead.
#[test]
fn a_frame_that_cannot_be_served_whole_goes_short_on_time_instead_of_holding() {
    use swarmcade::controller::{Driver, run_headless};
    let fly = |short_when_due: bool| {
        let mut engine = budgeted_engine("invaders", 1, |c| {
            c.short_when_due = short_when_due;
            c.press_wait = 0.0;
        });
        run_headless(&mut engine, &mut Driver::Autoplay(1), 300, |_, _| {});
        engine
    };
    let holding = fly(false);
    let on_time = fly(true);
    let (held_first, held_on_time) = (holding.stats().pauses, on_time.stats().pauses);
    assert!(held_first > 0, "this game holds at all when it holds first");
    assert!(
        held_on_time < held_first,
        "held {held_on_time} ticks going short on time, {held_first} holding first"
    );
    assert_degraded_frames_reported(on_time.stats(), "some frame went short on time");
    assert_only_reported_breaches(&on_time);
}

/// A drone let go of the tracked pixel it could not carry past the drone in its way stays
/// dark where it stands for that frame. Handed its pixel back as a hop it moved lit off the
/// pixel's straight line, the step check refused that step every tick, and this show held
/// from tick 319 to the end (282 ticks).
#[test]
fn a_drone_let_go_of_its_tracked_pixel_is_not_handed_it_back() {
    use swarmcade::controller::{Driver, run_headless};
    let mut engine = budgeted_engine("shapes", 111, |_| {});
    run_headless(&mut engine, &mut Driver::Autoplay(111), 340, |_, _| {});
    let stats = engine.stats();
    assert_eq!(
        stats.rejected_steps, 0,
        "a step refused: {:?}",
        stats.last_refusal
    );
    assert!(stats.pauses <= 1, "{} ticks held", stats.pauses);
}

/// A dark drone that dodged one threat into an idle drone boxed in where it stands stops
/// instead, in a frame that may go short, and the threat is repaired again. Only the idle one
/// was asked to give way, the frame due failed on every trial, and this show held from tick
/// 485 to the end (116 ticks) whatever the longest hold.
#[test]
fn a_drone_that_dodged_into_a_boxed_in_one_stops_instead() {
    use swarmcade::controller::{Driver, run_headless};
    let mut engine = budgeted_engine("jumper", 104, |_| {});
    run_headless(&mut engine, &mut Driver::Autoplay(104), 500, |_, _| {});
    let stats = engine.stats();
    assert!(
        stats.longest_hold <= 1,
        "held {} ticks in a row",
        stats.longest_hold
    );
    assert_only_reported_breaches(&engine);
}

/// An idle drone gone dark inside a descending sprite, lit drones 1.7–2.6 m away on every
/// side and a tracked pixel coming down at it, finds the narrow gap a little back and between
/// two of them. The fixed dodge directions all missed it: frame 454 failed, the drone boxed
/// in, on every tick from 442 to 452, and 31 frames from tick 438 went short of up to 12
/// pixels. Since the opening's hidden shares changed (twenty-seventh session) the show differs
/// and the boxed-in drone comes at frame 57 (d345 by d140, every tick from 45 to 56 with the
/// gap search off, and the frame goes short); flown to tick 444, before a new wave that goes
/// short at 445 of drones in the top row, another cause.
#[test]
fn a_boxed_in_idle_drone_finds_the_gap_between_its_neighbours() {
    assert_flies_whole("invaders", 223, 444);
}

/// A dark drone inside the marching formation, lit drones 1.5–1.7 m above and below it, is the
/// only one that can reach a pixel of the invader next to it in time. Every move the relocation
/// search tried from where it stands met the lit drones in the first two steps, even waiting;
/// the branch's own plan for it (it rides the formation's step) was safe but not among them.
/// With it the search rides that plan a step and turns off towards the pixel: frames 438–440
/// went short of two pixels without it.
#[test]
fn a_relocation_boxed_in_a_marching_formation_rides_its_plan_out() {
    assert_none_short_during("invaders", 41, 441, 438..=440);
}

/// An invaders bomb dropped at the display's edge with no drone near falls dark at first; the
/// drone sent for it meets it on its way down. Sent to where the bomb was each tick, the
/// drone 11 m off fell in behind it at nearly the bomb's speed, and frames 172–187 all went
/// short of the bomb.
#[test]
fn a_falling_bomb_left_dark_is_met_on_its_way_down() {
    assert_none_short_during("invaders", 51, 190, 175..=187);
}

/// The jumper's platforms scroll in at the right edge and free their drones at the left: the
/// conveyor must carry the stock across, and a floor of one idle drone in every bin of the sky
/// held it in place instead, far from any demand (here frames 286–294 went short of a
/// platform's pixel at the right edge). Where no demand is foreseen the floor now keeps a drone
/// in every other bin only, and the rest flow where the platforms come in.
#[test]
fn the_jumpers_stock_flows_to_where_the_platforms_come_in() {
    assert_flies_whole("jumper", 208, 300);
}

/// Flies `game` as `run GAME --autoplay SEED --seed SEED --ticks TICKS` does and checks that no
/// frame went short and the flight is clean.
fn assert_flies_whole(game: &str, seed: u64, ticks: u64) {
    assert_none_short_during(game, seed, ticks, 0..=u64::MAX);
}

/// Flies `game` as `run GAME --autoplay SEED --seed SEED --ticks TICKS` does and checks that no
/// frame of the ticks `during` went short and the flight is clean.
fn assert_none_short_during(
    game: &str,
    seed: u64,
    ticks: u64,
    during: std::ops::RangeInclusive<u64>,
) {
    use swarmcade::controller::{Driver, run_headless};
    let mut engine = budgeted_engine(game, seed, |_| {});
    run_headless(&mut engine, &mut Driver::Autoplay(seed), ticks, |_, _| {});
    let short = &engine.stats().short_frames;
    assert!(
        !short.iter().any(|(tick, _)| during.contains(tick)),
        "frames short (tick, missing): {short:?}"
    );
    assert_only_reported_breaches(&engine);
}

/// A drone relocating for a pixel in another branch that lights a pixel it passes on the way
/// holds there before flying on: flown on at once, it left that pixel dark at its own frame's
/// time, a step the verifier refused (the swarm held a tick at 104 here). With the step check
/// off that step is flown, and the flight's verdict shows it.
#[test]
fn a_relocating_drone_that_lights_a_pixel_on_its_way_holds_there() {
    use swarmcade::controller::{Driver, run_headless};
    let mut engine = budgeted_engine("invaders", 106, |c| c.verify_steps = false);
    run_headless(&mut engine, &mut Driver::Autoplay(106), 120, |_, _| {});
    assert_only_reported_breaches(&engine);
}

/// With the step check off nothing filters the planner's steps: every demo game (the shapes
/// scene on several seeds: random frame trees), played by its bot through a drone loss, must
/// come out clean but for the pixels the engine reports it flew short.
#[test]
fn games_flown_without_the_step_check_are_clean() {
    use swarmcade::controller::{Driver, run_headless};
    let runs = [
        ("shapes", 1),
        ("shapes", 2),
        ("shapes", 3),
        ("invaders", 0),
        ("jumper", 0),
        ("breakout", 0),
        ("gun", 0),
    ];
    for (name, seed) in runs {
        let mut engine = budgeted_engine(name, seed, |c| c.verify_steps = false);
        let mut driver = Driver::Autoplay(seed + 4);
        run_headless(&mut engine, &mut driver, 60, |_, _| {});
        engine.fail_drones(10);
        run_headless(&mut engine, &mut driver, 40, |_, _| {});
        assert!(
            engine.current_tick() > 60,
            "{name} {seed}: the game went on"
        );
        let report = engine.verify_flight();
        let unexpected = engine.unexpected_breaches(&report);
        assert!(
            unexpected.is_empty(),
            "{name} seed {seed}, step check off: unexpected breach: {}",
            unexpected[0]
        );
    }
}

/// The verifier's missing (or wrong-colour) pixels are, one for one, the pixels the engine
/// reports it let go short: none it did not report, and none reported that the verifier found
/// shown.
#[test]
fn the_pixels_reported_short_are_the_pixels_the_verifier_finds_missing() {
    use std::collections::BTreeSet;
    use swarmcade::controller::{Driver, run_headless};
    use swarmcade::verify::{Breach, VerifyOptions, verify};
    let mut engine = budgeted_engine("invaders", 0, |_| {});
    let mut driver = Driver::Autoplay(4);
    run_headless(&mut engine, &mut driver, 100, |_, _| {});
    engine.fail_drones(20);
    run_headless(&mut engine, &mut driver, 60, |_, _| {});
    let (show, tracking) = engine.finished_show();
    let report = verify(
        &show,
        &VerifyOptions {
            tracking,
            max_reported: usize::MAX,
            ..VerifyOptions::default()
        },
    );
    assert_eq!(report.breaches.len(), report.counts.total(), "all listed");
    let found: BTreeSet<(u64, u32)> = report
        .breaches
        .iter()
        .filter_map(|b| match b {
            Breach::MissingPixel { tick, pixel, .. } | Breach::WrongColor { tick, pixel, .. } => {
                Some((*tick, *pixel as u32))
            }
            _ => None,
        })
        .collect();
    assert_eq!(found.len(), report.counts.total(), "only pixels short");
    let stats = engine.stats();
    let reported: BTreeSet<(u64, u32)> = stats
        .short_pixels
        .iter()
        .flat_map(|(t, pixels)| pixels.iter().map(move |&p| (*t, p)))
        .collect();
    assert!(!reported.is_empty(), "the loss left pixels short");
    assert_eq!(found, reported);
    let per_frame: Vec<(u64, usize)> = stats
        .short_pixels
        .iter()
        .map(|(t, p)| (*t, p.len()))
        .collect();
    assert_eq!(
        per_frame, stats.short_frames,
        "one list of pixels per short frame"
    );
}

/// On a frame flown short after a loss, a pixel the engine did not report short that goes
/// missing all the same (a broken step, let through with the step check off) is a breach: the
/// excuse is for the reported pixels, not for the whole tick.
#[test]
fn a_pixel_missing_on_a_short_frame_but_not_reported_short_is_unexpected() {
    use swarmcade::controller::{Driver, run_headless};
    use swarmcade::verify::Breach;
    let mut engine = budgeted_engine("invaders", 0, |c| c.verify_steps = false);
    let mut driver = Driver::Autoplay(4);
    run_headless(&mut engine, &mut driver, 100, |_, _| {});
    engine.fail_drones(20);
    let next_is_short = |e: &Engine| {
        let tree = e.tree();
        tree.next_effective(tree.root())
            .and_then(|n| e.planner().frame_plan(n))
            .is_some_and(|p| p.unassigned_pixels().next().is_some())
    };
    let mut waited = 0;
    while !next_is_short(&engine) {
        run_headless(&mut engine, &mut driver, 1, |_, _| {});
        waited += 1;
        assert!(waited < 30, "a frame after the loss is short");
    }
    let tree = engine.tree();
    let next = tree.next_effective(tree.root()).unwrap();
    let plan = engine.planner().frame_plan(next).unwrap();
    let left = plan
        .drone_of
        .iter()
        .position(|&d| d != swarmcade::model::NO_DRONE)
        .unwrap();
    let (moved, _) = engine.corrupt_next_step().expect("planned");
    assert_eq!(plan_pixel(&engine, next, moved), Some(left));
    let tick = engine.tree().node(next).tick;
    engine.tick();
    let short = engine.stats().short_pixels.last().unwrap();
    assert_eq!(short.0, tick, "the corrupted frame is reported short");
    assert!(
        !short.1.contains(&(left as u32)),
        "but not of the pixel left"
    );
    let report = engine.verify_flight();
    let unexpected = engine.unexpected_breaches(&report);
    assert!(
        unexpected.iter().any(|b| matches!(b,
            Breach::MissingPixel { tick: t, pixel, .. } | Breach::WrongColor { tick: t, pixel, .. }
                if *t == tick && *pixel == left)),
        "pixel {left} of tick {tick} is unexpected: {:?}",
        unexpected.iter().map(|b| b.to_string()).collect::<Vec<_>>()
    );
}

fn plan_pixel(engine: &Engine, frame: swarmcade::model::FrameId, drone: u32) -> Option<usize> {
    let p = engine.planner().frame_plan(frame)?.pixel_of[drone as usize];
    (p != swarmcade::model::NO_PIXEL).then_some(p as usize)
}

/// A shot whose last hops no hidden drone can reach in time no longer costs the picture: the
/// press waits (a fraction of a second) for the plan to cover it, and the same game, played
/// by the same bot, holds or goes short of fewer pixels than with every press taken at once.
#[test]
fn a_press_that_waits_for_its_plan_spares_the_swarm_a_hold() {
    use swarmcade::controller::{Driver, run_headless};
    // Seeds 249 and 255, flown here before, no longer go short with every press taken at once
    // (255 since the opening's hidden shares changed, twenty-seventh session).
    let fly = |press_wait: f64| {
        let mut engine = budgeted_engine("gun", 260, |c| c.press_wait = press_wait);
        run_headless(&mut engine, &mut Driver::Autoplay(260), 300, |_, _| {});
        engine
    };
    // Held ticks and pixels flown short: what the shot's unplanned hops cost the player.
    let cost = |engine: &Engine| {
        let stats = engine.stats();
        stats.pauses as usize + stats.short_frames.iter().map(|(_, n)| n).sum::<usize>()
    };
    let at_once = fly(0.0);
    let waiting = fly(swarmcade::controller::DEFAULT_PRESS_WAIT);
    assert!(
        cost(&at_once) > 0,
        "taken at once, the shots hold the swarm or go short (else the test guards nothing)"
    );
    assert_eq!(at_once.stats().waited_presses, 0);
    assert!(waiting.stats().waited_presses > 0, "some press waited");
    assert!(
        cost(&waiting) < cost(&at_once),
        "held or short {} with presses waiting, {} without",
        cost(&waiting),
        cost(&at_once)
    );
    for engine in [&at_once, &waiting] {
        let report = engine.verify_flight();
        assert!(engine.unexpected_breaches(&report).is_empty());
    }
}

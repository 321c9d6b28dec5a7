//! Integration tests: the frame controller (Algorithm 1) — decisions reach the shown frames
//! within the reported latency, and failed replans never make the show unsafe.

use glam::Vec2;
use std::sync::Arc;
use swarmcade::controller::{Driver, Engine, EngineConfig, InputScript, run_headless};
use swarmcade::game::{
    CanvasConfig, Decision, Entity, Game, KeyBinding, Motion, Sprite, Tag, World,
};
use swarmcade::model::{DroneId, Rgb};
use swarmcade::motion::Limits;

/// A tiny game: a 2×2 block that slides right while "go" is held (one decision every 2 ticks).
struct Slider;

impl Game for Slider {
    fn name(&self) -> &'static str {
        "slider"
    }
    fn title(&self) -> &'static str {
        "Slider"
    }
    fn description(&self) -> &'static str {
        "a block that moves when told"
    }
    fn canvas_size(&self) -> (u32, u32) {
        (16, 8)
    }
    fn default_drones(&self) -> usize {
        40
    }
    fn init(&self, world: &mut World) {
        let sprite = Arc::new(Sprite::rect(2, 2, Rgb::new(255, 255, 0)));
        world.spawn(Entity::new(
            Tag::Player,
            Vec2::new(2.0, 3.0),
            sprite,
            Motion::Tracked,
        ));
    }
    fn decision(&self, world: &World) -> Option<Decision> {
        world.tick.is_multiple_of(2).then(|| Decision {
            options: vec!["stay", "go"],
            default: 0,
        })
    }
    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        let id = world.with_tag(Tag::Player)[0];
        let e = world.get_mut(id).unwrap();
        e.velocity = match chosen {
            Some("go") => Vec2::new(0.3, 0.0),
            Some(_) => Vec2::ZERO,
            None => e.velocity,
        };
    }
    fn key_bindings(&self) -> Vec<KeyBinding> {
        vec![KeyBinding {
            key: "Right",
            option: "go",
        }]
    }
}

/// `game` on `config` under the tests' work budget of 60,000 conflict queries a tick (not the
/// wall clock), so the same seed and presses give the same show however loaded the machine is.
fn budgeted_engine<G: Game + 'static>(game: G, mut config: EngineConfig) -> Engine {
    config.planner.work_budget = Some(60_000);
    let name = std::any::type_name::<G>();
    Engine::new(Arc::new(game), config).unwrap_or_else(|e| panic!("{name} does not plan: {e}"))
}

/// The slider under the tests' work budget.
fn engine(seed: u64) -> Engine {
    engine_with(seed, |_| {})
}

fn engine_with(seed: u64, tweak: impl FnOnce(&mut EngineConfig)) -> Engine {
    let mut config = EngineConfig {
        drones: 40,
        seed,
        buffer_depth: 8,
        lead_in_ticks: 4,
        ..EngineConfig::default()
    };
    tweak(&mut config);
    budgeted_engine(Slider, config)
}

fn leftmost_x(engine: &Engine, tick: u64) -> f32 {
    let frame = engine
        .show()
        .frames
        .iter()
        .find(|f| f.tick == tick)
        .expect("frame shown");
    frame
        .pixels
        .iter()
        .map(|p| p.position.x)
        .fold(f32::MAX, f32::min)
}

#[test]
fn a_press_changes_the_frames_shown_within_the_latency() {
    let mut pressed = engine(1);
    let mut idle = engine(1);
    let press_tick = 8;
    for _ in 0..20 {
        if pressed.current_tick() == press_tick {
            pressed.press("go");
        }
        pressed.tick();
        idle.tick();
    }
    let latency = pressed.stats().latencies[0];
    assert!(latency > 0.0 && latency <= 0.3 + 1e-9, "latency {latency}");
    let effect_tick = press_tick + (latency / 0.1).round() as u64;
    // Before the effect both shows agree; at and after it the pressed one has moved right.
    assert_eq!(
        leftmost_x(&pressed, effect_tick - 1),
        leftmost_x(&idle, effect_tick - 1)
    );
    assert!(leftmost_x(&pressed, effect_tick) > leftmost_x(&idle, effect_tick) + 0.1);
    assert!(pressed.verify_flight().is_clean());
    assert!(idle.verify_flight().is_clean());
}

#[test]
fn key_bindings_and_scripts_drive_the_same_option() {
    let mut by_key = engine(2);
    let mut by_script = engine(2);
    let script = InputScript::parse("8 go\n", "test").unwrap();
    let mut driver = Driver::Script(script);
    run_headless(&mut by_script, &mut driver, 16, |_, _| {});
    for _ in 0..16 {
        if by_key.current_tick() == 8 {
            assert!(by_key.press_key("right", 0.8));
        }
        by_key.tick();
    }
    assert_eq!(by_key.show().frames, by_script.show().frames);
}

#[test]
fn failed_replans_keep_the_show_safe_and_it_resumes() {
    let mut e = engine(3);
    for _ in 0..6 {
        e.tick();
    }
    e.force_planning_failures(12);
    for _ in 0..40 {
        e.tick();
    }
    let stats = e.stats();
    assert!(stats.misses >= 12, "forced failures count as misses");
    assert!(stats.pauses > 0, "the buffer ran dry and the swarm held");
    assert_eq!(e.planner().unplanned(e.tree()), 0, "planning caught up");
    let report = e.verify_flight();
    assert!(report.is_clean(), "{}", report.verdict_line());
    // The game went on after the pause: the last frames are of a later tick than the failures.
    assert!(e.current_tick() >= 40);
}

#[test]
fn the_same_seed_gives_the_same_show() {
    let mut a = engine(9);
    let mut b = engine(9);
    let mut da = Driver::Autoplay(5);
    let mut db = Driver::Autoplay(5);
    run_headless(&mut a, &mut da, 30, |_, _| {});
    run_headless(&mut b, &mut db, 30, |_, _| {});
    assert_eq!(a.finished_show().0, b.finished_show().0);
}

/// A drone lost in the display plane backs straight out towards the audience (−y) by the
/// transit gap and holds there; one lost anywhere else holds where it is. Either way it is
/// dark from the loss on, and keeps its place across the display (x, z).
#[test]
fn lost_drones_back_out_of_the_display_or_hold_and_the_show_stays_safe() {
    let mut e = engine(4);
    for _ in 0..10 {
        e.tick();
    }
    let lost = e.fail_drones(6);
    assert_eq!(lost.len(), 6);
    let at = e.current_tick() as f64 * 0.1;
    for _ in 0..40 {
        e.tick();
    }
    let (show, _) = e.finished_show();
    let gap = CanvasConfig::for_limits(&Limits::default()).transit_gap;
    let mut backed_out = 0;
    for &d in &lost {
        let track = &show.drones[d as usize];
        let here = track.path.position_at(at);
        let later = track.path.position_at(at + 3.9);
        assert!(
            (here.x - later.x).abs() < 1e-4 && (here.z - later.z).abs() < 1e-4,
            "d{d} keeps its place across the display: {here} -> {later}"
        );
        if here.y.abs() < 0.011 {
            assert!(
                (later.y + gap).abs() < 1e-3,
                "d{d} backs out of the display to y = -{gap}: {here} -> {later}"
            );
            backed_out += 1;
        } else {
            assert!(here.distance(later) < 1e-4, "d{d} holds where it was lost");
        }
        assert!(track.color_at(at + 0.5).is_dark(), "d{d} is dark once lost");
    }
    assert!(backed_out > 0, "some lost drone was in the display plane");
    let report = e.verify_flight();
    let unexpected = e.unexpected_breaches(&report);
    assert!(
        unexpected.is_empty(),
        "unexpected breach: {}",
        unexpected[0]
    );
}

/// With the step check off nothing filters the planner's steps: the flights it plans, presses,
/// failed replans and a drone loss included, must pass the verifier on their own.
#[test]
fn with_the_step_check_off_the_planners_own_flights_are_clean() {
    for seed in 0..4 {
        let mut e = engine_with(seed, |c| c.verify_steps = false);
        let mut driver = Driver::Autoplay(seed);
        run_headless(&mut e, &mut driver, 12, |_, _| {});
        e.force_planning_failures(10);
        run_headless(&mut e, &mut driver, 20, |_, _| {});
        e.fail_drones(4);
        run_headless(&mut e, &mut driver, 30, |_, _| {});
        assert!(e.stats().pauses > 0, "seed {seed}: the swarm held");
        let report = e.verify_flight();
        let unexpected = e.unexpected_breaches(&report);
        assert!(
            unexpected.is_empty(),
            "seed {seed}: unexpected breach: {}",
            unexpected[0]
        );
    }
}

/// The step check refuses a step that would collide: the tick holds instead of flying it, the
/// step is replanned, and the flown show stays clean. The same corruption with the check off is
/// flown, and the verifier sees the collision: the corruption is a real one.
#[test]
fn the_step_check_refuses_an_unsafe_step_and_the_show_holds() {
    let corrupted_flight = |verify_steps: bool| {
        let mut e = engine_with(5, |c| c.verify_steps = verify_steps);
        for _ in 0..10 {
            e.tick();
        }
        let (moved, onto) = e.corrupt_next_step().expect("the next step is planned");
        let refused_before = e.stats().rejected_steps;
        let report = e.tick();
        (e, report, refused_before, moved, onto)
    };
    let (mut e, report, refused_before, moved, _) = corrupted_flight(true);
    assert_eq!(e.stats().rejected_steps, refused_before + 1, "refused");
    assert!(report.paused, "the swarm held instead of flying the step");
    let refusal = e.stats().last_refusal.clone().expect("a reason");
    assert!(
        refusal.contains(&format!("{} ", DroneId(moved))),
        "the refusal names the moved drone: {refusal}"
    );
    for _ in 0..20 {
        e.tick();
    }
    assert!(e.current_tick() > 20, "the show went on");
    let flight = e.verify_flight();
    assert!(flight.is_clean(), "{}", flight.verdict_line());

    let (unchecked, report, _, moved, onto) = corrupted_flight(false);
    assert!(!report.paused, "without the check the step is flown");
    let flight = unchecked.verify_flight();
    let (a, b) = (DroneId(moved.min(onto)), DroneId(moved.max(onto)));
    assert!(
        flight.breaches.iter().any(|breach| matches!(breach,
            swarmcade::verify::Breach::Separation { a: x, b: y, .. } if (*x, *y) == (a, b))),
        "the verifier sees the collision: {}",
        flight.verdict_line()
    );
}

/// While the swarm holds (the buffer ran dry), every lit drone keeps its place and its light
/// from the last frame to the held one and every dark drone stays dark (on the tick the buffer
/// is dry, every drone keeps its place; on a held copy the planner has planned, dark drones
/// may fly on towards the frames it is stuck on), the game's world does not step, and the
/// frames buffered when the hold began are the ones flown, unchanged, once it ends.
#[test]
fn a_hold_keeps_every_drone_still_and_lit_and_the_game_and_its_buffer_waiting() {
    let mut e = engine(6);
    // Keep the block moving until the hold (no press after: the path ahead stays as it was),
    // so a hold that flew on, or let the world step, would show.
    let go = |e: &mut Engine| {
        if e.open_decision_tick().is_some() {
            e.press("go");
        }
    };
    for _ in 0..8 {
        go(&mut e);
        e.tick();
    }
    e.force_planning_failures(14);
    let coming = |e: &Engine| {
        let tree = e.tree();
        let mut frames = Vec::new();
        let mut at = tree.root();
        while let Some(next) = tree.next_effective(at).filter(|&n| tree.contains(n)) {
            frames.push(tree.node(next).frame.pixels().to_vec());
            at = next;
        }
        frames
    };
    let mut buffered_at_hold: Option<Vec<Vec<swarmcade::model::Pixel>>> = None;
    let mut flown_after_hold = Vec::new();
    let mut held_ticks = 0;
    let mut dry_holds = 0;
    for _ in 0..50 {
        if buffered_at_hold.is_none() {
            go(&mut e);
        }
        let buffered = coming(&e);
        // The buffer is dry: this tick holds the formation itself (no planned held copy).
        let dry = e
            .tree()
            .next_effective(e.tree().root())
            .is_none_or(|n| e.planner().frame_plan(n).is_none());
        let world_tick = e.current_world().tick;
        let world_score = e.current_world().score;
        let report = e.tick();
        let show = e.show();
        let (before, now) = (
            &show.frames[show.frames.len() - 2],
            &show.frames[show.frames.len() - 1],
        );
        if report.paused {
            held_ticks += 1;
            buffered_at_hold.get_or_insert(buffered);
            assert_eq!(
                e.current_world().tick,
                world_tick,
                "tick {}: the world stepped",
                now.tick
            );
            assert_eq!(e.current_world().score, world_score);
            let (t0, t1) = (before.tick as f64 * show.step, now.tick as f64 * show.step);
            dry_holds += dry as u32;
            for (d, track) in show.drones.iter().enumerate() {
                let (at, lit) = (track.path.position_at(t0), track.color_at(t0));
                for k in 1..=8 {
                    let t = t0 + (t1 - t0) * k as f64 / 8.0;
                    // A dark drone may fly on a planned held copy (the planner uses the hold
                    // to bring hidden drones on); what the audience sees stands still.
                    assert!(
                        (lit.is_dark() && !dry) || track.path.position_at(t).distance(at) < 1e-4,
                        "tick {}: d{d} moved while holding: {at} at t = {t0:.2} s, {} at {t:.3} s",
                        now.tick,
                        track.path.position_at(t)
                    );
                    assert_eq!(
                        track.color_at(t),
                        lit,
                        "tick {}: d{d}'s light changed",
                        now.tick
                    );
                }
            }
        } else {
            assert_eq!(
                e.current_world().tick,
                world_tick + 1,
                "the world steps when flying"
            );
            if buffered_at_hold.is_some() {
                flown_after_hold.push(now.pixels.clone());
            }
        }
    }
    assert!(held_ticks >= 3, "the swarm held ({held_ticks} ticks)");
    assert!(dry_holds >= 1, "the buffer ran dry ({dry_holds} ticks)");
    let buffered = buffered_at_hold.expect("a hold");
    assert!(buffered.len() >= 4, "frames were buffered at the hold");
    assert!(
        flown_after_hold.len() >= buffered.len(),
        "the show went on past the buffered frames"
    );
    for (k, frame) in buffered.iter().enumerate() {
        assert_eq!(
            &flown_after_hold[k], frame,
            "buffered frame {k} changed by the hold"
        );
    }
    assert!(
        buffered.windows(2).any(|w| w[0] != w[1]),
        "the buffered frames move (the check can tell them apart)"
    );
    let report = e.verify_flight();
    assert!(report.is_clean(), "{}", report.verdict_line());
}

/// The slider with a wall it anticipates in the top right corner (`Game::anticipated`), never
/// shown: the game would show it whole once the player did something the frame tree cannot
/// foresee yet.
struct Herald {
    anticipates: bool,
    /// The anticipated wall: its bottom left cell, its width and its height in cells.
    wall: (Vec2, i32, i32),
}

impl Herald {
    /// The anticipated wall's cells: columns 21–28, rows 11–13.
    const WALL: (Vec2, i32, i32) = (Vec2::new(21.0, 11.0), 8, 3);
    /// A wall still mostly above the 16-row canvas: rows 15–20, so its top five rows would
    /// fly in at the top edge.
    const ENTERING_WALL: (Vec2, i32, i32) = (Vec2::new(21.0, 15.0), 8, 6);
}

impl Game for Herald {
    fn name(&self) -> &'static str {
        "herald"
    }
    fn title(&self) -> &'static str {
        "Herald"
    }
    fn description(&self) -> &'static str {
        "a block, and a wall to come"
    }
    fn canvas_size(&self) -> (u32, u32) {
        (32, 16)
    }
    fn default_drones(&self) -> usize {
        120
    }
    fn init(&self, world: &mut World) {
        Slider.init(world)
    }
    fn decision(&self, world: &World) -> Option<Decision> {
        Slider.decision(world)
    }
    fn update(&self, world: &mut World, chosen: Option<&'static str>) {
        Slider.update(world, chosen)
    }
    fn key_bindings(&self) -> Vec<KeyBinding> {
        Slider.key_bindings()
    }
    fn anticipated(&self, _world: &World) -> Vec<Entity> {
        if !self.anticipates {
            return Vec::new();
        }
        let (at, w, h) = self.wall;
        let sprite = Arc::new(Sprite::rect(w, h, Rgb::new(255, 80, 80)));
        vec![Entity::new(Tag::Enemy, at, sprite, Motion::Tracked)]
    }
}

/// Dark drones behind the herald's wall on the canvas, or behind the canvas's top edge where
/// it is above it (within a cell, seen along the display normal, up to the parking's margin
/// above the top), after 8 s of the game with nobody playing.
fn dark_drones_behind_the_wall(herald: Herald) -> usize {
    let (at, w, h) = herald.wall;
    let config = EngineConfig {
        drones: 120,
        seed: 5,
        buffer_depth: 8,
        lead_in_ticks: 4,
        ..EngineConfig::default()
    };
    let mut e = budgeted_engine(herald, config);
    for _ in 0..80 {
        e.tick();
    }
    let lo = e.canvas().to_sky(at - Vec2::ONE);
    let hi = e.canvas().to_sky(at + Vec2::new(w as f32, h as f32));
    let show = e.show();
    let t = show.end_time();
    show.drones
        .iter()
        .filter(|d| d.color_at(t).is_dark())
        .map(|d| d.path.position_at(t))
        .filter(|p| p.x >= lo.x && p.x <= hi.x && p.z >= lo.z && p.z <= hi.z)
        .count()
}

#[test]
fn hidden_drones_wait_behind_what_the_game_anticipates() {
    let wall = (Herald::WALL.1 * Herald::WALL.2) as usize;
    let anticipated = dark_drones_behind_the_wall(Herald {
        anticipates: true,
        wall: Herald::WALL,
    });
    let unannounced = dark_drones_behind_the_wall(Herald {
        anticipates: false,
        wall: Herald::WALL,
    });
    assert!(
        anticipated >= wall * 3 / 4,
        "{anticipated} dark drones wait behind the {wall}-pixel wall announced"
    );
    assert!(
        anticipated >= unannounced + wall / 2,
        "announced {anticipated}, unannounced {unannounced} dark drones behind the wall"
    );
}

/// A sprite anticipated above the display will fly in at its top edge, every row needing its
/// fresh drones there: hidden drones wait behind the edge for the rows still above it, not only
/// for the row already on the canvas (18 here; 7 when the rows above were left out).
#[test]
fn hidden_drones_wait_at_the_edge_where_an_anticipated_sprite_will_fly_in() {
    let (_, w, h) = Herald::ENTERING_WALL;
    let (wall, on_canvas) = ((w * h) as usize, w as usize);
    let waiting = dark_drones_behind_the_wall(Herald {
        anticipates: true,
        wall: Herald::ENTERING_WALL,
    });
    assert!(
        waiting >= 2 * on_canvas,
        "{waiting} dark drones wait for the {wall}-pixel wall, {on_canvas} of its pixels on the canvas"
    );
}

/// A tracked platform cell that goes out at tick 12, half a cell (1.06 m) from where a hopping
/// hero cell appears at once: the cell's drone holds it lit for most of that step, so no drone
/// can show the hero's cell in that frame.
struct Landing;

impl Game for Landing {
    fn name(&self) -> &'static str {
        "landing"
    }
    fn title(&self) -> &'static str {
        "Landing"
    }
    fn description(&self) -> &'static str {
        "a cell going out where another comes"
    }
    fn canvas_size(&self) -> (u32, u32) {
        (16, 8)
    }
    fn default_drones(&self) -> usize {
        30
    }
    fn init(&self, world: &mut World) {
        let cell = Arc::new(Sprite::rect(1, 1, Rgb::new(0, 200, 255)));
        world.spawn(Entity::new(
            Tag::Enemy,
            Vec2::new(8.5, 3.0),
            cell,
            Motion::Tracked,
        ));
    }
    fn decision(&self, _: &World) -> Option<Decision> {
        None
    }
    fn update(&self, world: &mut World, _: Option<&'static str>) {
        if world.tick == 12 {
            for id in world.with_tag(Tag::Enemy) {
                world.despawn(id);
            }
            let hero = Arc::new(Sprite::rect(1, 1, Rgb::new(255, 80, 80)));
            world.spawn(Entity::new(
                Tag::Player,
                Vec2::new(8.0, 3.0),
                hero,
                Motion::Hopping,
            ));
        }
    }
    fn key_bindings(&self) -> Vec<KeyBinding> {
        Vec::new()
    }
}

/// The frame in which the hero's cell appears leaves it out, the next shows it, the flight
/// is clean and the engine reports the one pixel left out.
#[test]
fn a_pixel_no_drone_can_show_after_the_frame_before_is_left_out_and_reported() {
    let config = EngineConfig {
        drones: 30,
        seed: 3,
        buffer_depth: 6,
        lead_in_ticks: 4,
        ..EngineConfig::default()
    };
    let mut engine = budgeted_engine(Landing, config);
    run_headless(&mut engine, &mut Driver::Idle, 30, |_, _| {});
    let stats = engine.stats();
    assert_eq!(
        stats.unshowable_pixels.len(),
        1,
        "{:?}",
        stats.unshowable_pixels
    );
    assert_eq!(stats.unshowable_pixels[0].1, 1);
    assert!(stats.short_frames.is_empty(), "{:?}", stats.short_frames);
    assert!(engine.verify_flight().is_clean());
}

/// A bar of tracked cells falling into the slot of a U drawn over it: each cell goes out in
/// the slot, hidden by the U's bottom, and its drone, dark among the U's lit cells, can leave
/// only backwards, to the same place in the parking as the cell before.
struct Slot;

impl Game for Slot {
    fn name(&self) -> &'static str {
        "slot"
    }
    fn title(&self) -> &'static str {
        "Slot"
    }
    fn description(&self) -> &'static str {
        "a bar falling into a slot of a sprite drawn over it"
    }
    fn canvas_size(&self) -> (u32, u32) {
        (16, 20)
    }
    fn default_drones(&self) -> usize {
        60
    }
    fn init(&self, world: &mut World) {
        let u = Arc::new(Sprite::from_rows(&["#.#", "#.#", "###"], |_| {
            Rgb::new(250, 250, 250)
        }));
        world.spawn(Entity::new(Tag::Score, Vec2::new(6.0, 6.0), u, Motion::Hopping).on_layer(10));
        let bar = Arc::new(Sprite::rect(1, 8, Rgb::new(255, 90, 230)));
        world.spawn(
            Entity::new(Tag::Enemy, Vec2::new(7.0, 11.0), bar, Motion::Tracked)
                .with_velocity(Vec2::new(0.0, -0.3)),
        );
    }
    fn decision(&self, _: &World) -> Option<Decision> {
        None
    }
    fn update(&self, _: &mut World, _: Option<&'static str>) {}
    fn key_bindings(&self) -> Vec<KeyBinding> {
        Vec::new()
    }
}

/// The drones of the bar's cells going out in the slot make way for one another in the
/// parking behind it: no frame goes short and none holds. Each drone leaves its cell at once,
/// with the next cell coming on behind it, and the drone before it still on its way to
/// parking makes way first (`Spicomp::push_back`). Seeds 1, 2, 3 and 5 each boxed a drone in
/// the slot before that (frames 29–32 or 39–42 short); of seeds 1–12, seed 8 still goes short.
#[test]
fn drones_going_out_one_after_another_in_a_slot_each_find_parking() {
    for seed in [1, 2, 3, 5] {
        let config = EngineConfig {
            drones: 60,
            seed,
            ..EngineConfig::default()
        };
        let mut engine = budgeted_engine(Slot, config);
        run_headless(&mut engine, &mut Driver::Idle, 70, |_, _| {});
        let stats = engine.stats();
        assert!(
            stats.short_frames.is_empty(),
            "seed {seed}: {:?}",
            stats.short_frames
        );
        assert_eq!(
            stats.longest_hold, 0,
            "seed {seed}: {:?}",
            stats.held_by_cause
        );
        assert!(engine.verify_flight().is_clean(), "seed {seed}");
    }
}

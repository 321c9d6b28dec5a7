//! Integration tests: the frame controller (Algorithm 1) — decisions reach the shown frames
//! within the reported latency, and failed replans never make the show unsafe.

use glam::Vec2;
use std::sync::Arc;
use swarmcade::controller::{Driver, Engine, EngineConfig, InputScript, run_headless};
use swarmcade::game::{
    CanvasConfig, Decision, Entity, Game, KeyBinding, Motion, Sprite, Tag, World,
};
use swarmcade::model::Rgb;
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

fn engine(seed: u64) -> Engine {
    let config = EngineConfig {
        drones: 40,
        seed,
        buffer_depth: 8,
        lead_in_ticks: 4,
        ..EngineConfig::default()
    };
    Engine::new(Arc::new(Slider), config).expect("the slider plans")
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

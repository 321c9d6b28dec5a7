//! Integration tests: verify. Hand-built shows with planted breaches, property tests against a
//! dense-sampling oracle, and `swarmcade check` end to end.

use glam::Vec3;
use proptest::prelude::*;
use std::path::PathBuf;
use std::process::Command;
use swarmcade::model::{DroneId, DroneTrack, Pixel, Rgb, Show, ShownFrame};
use swarmcade::motion::Limits;
use swarmcade::verify::{
    Breach, BreachKind, Report, TrackingFault, TrackingSpec, VerifyOptions, verify,
};

const RED: Rgb = Rgb::new(255, 0, 0);
const GREEN: Rgb = Rgb::new(0, 255, 0);
const BLUE: Rgb = Rgb::new(0, 0, 255);

fn track(points: &[(f64, [f32; 3])], lights: &[(f64, Rgb)]) -> DroneTrack {
    let mut d = DroneTrack::default();
    for &(t, p) in points {
        d.path.push(t, Vec3::from(p)).unwrap();
    }
    for &(t, c) in lights {
        d.set_light(t, c);
    }
    d
}

fn frame(tick: u64, pixels: &[([f32; 3], Rgb)]) -> ShownFrame {
    ShownFrame {
        tick,
        t: tick as f64 * 0.1,
        pixels: pixels
            .iter()
            .map(|&(p, c)| Pixel::new(Vec3::from(p), c))
            .collect(),
    }
}

/// Four ticks of a tiny game: d0 carries a red tracked pixel along x at 5 m/s, d1 hops a green
/// pixel (lit 60% of a tick, then moves dark), d2 is a hidden drone, d3 holds a blue pixel.
fn clean_show() -> Show {
    let d0 = track(
        &[(0.0, [0.0, 0.0, 10.0]), (0.3, [1.5, 0.0, 10.0])],
        &[(0.0, RED)],
    );
    let d1 = track(
        &[
            (0.0, [5.0, 0.0, 10.0]),
            (0.16, [5.0, 0.0, 10.0]),
            (0.3, [5.0, 0.0, 11.0]),
        ],
        &[
            (0.1, GREEN),
            (0.16, Rgb::BLACK),
            (0.3, GREEN),
            (0.36, Rgb::BLACK),
        ],
    );
    let d2 = track(&[(0.0, [10.0, 5.0, 10.0])], &[]);
    let d3 = track(&[(0.0, [-5.0, 0.0, 10.0])], &[(0.0, BLUE)]);
    let red = |k: u64| ([0.5 * k as f32, 0.0, 10.0], RED);
    let blue = ([-5.0, 0.0, 10.0], BLUE);
    Show {
        step: 0.1,
        limits: Limits::default(),
        drones: vec![d0, d1, d2, d3],
        frames: vec![
            frame(0, &[red(0), blue]),
            frame(1, &[red(1), blue, ([5.0, 0.0, 10.0], GREEN)]),
            frame(2, &[red(2), blue]),
            frame(3, &[red(3), blue, ([5.0, 0.0, 11.0], GREEN)]),
        ],
    }
}

fn tracked() -> Vec<TrackingSpec> {
    (0..3)
        .map(|k| TrackingSpec {
            from_tick_index: k,
            start_pixel: 0,
            end_pixel: 0,
        })
        .collect()
}

fn check(show: &Show) -> Report {
    verify(show, &VerifyOptions::default())
}

fn of_kind(r: &Report, kind: BreachKind) -> Vec<&Breach> {
    r.breaches.iter().filter(|b| b.kind() == kind).collect()
}

fn lines(r: &Report) -> String {
    r.breaches
        .iter()
        .map(|b| b.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn clean_show_passes_with_its_figures() {
    let show = clean_show();
    let options = VerifyOptions {
        tracking: tracked(),
        ..VerifyOptions::default()
    };
    let r = verify(&show, &options);
    assert!(r.is_clean(), "{}", lines(&r));
    assert_eq!((r.drones, r.frames, r.pixels_checked), (4, 4, 10));
    // 8 pixels lit all tick long, 2 hops lit 60% of it.
    assert!(
        (r.mean_visible_fraction - 9.2 / 10.0).abs() < 1e-9,
        "{}",
        r.mean_visible_fraction
    );
    assert!((r.max_speed - 7.142857).abs() < 1e-3, "{}", r.max_speed);
    // No pair ever comes within the safe distance, so the least distance is only bounded.
    assert_eq!(
        r.verdict_line(),
        "verdict: OK (0 breaches; min separation ≥ 1.500 m, max speed 7.14 m/s)"
    );
    assert!(r.summary().contains("drones: 4"), "{}", r.summary());
}

#[test]
fn crossing_drones_are_named_with_time_and_distance() {
    let mut show = clean_show();
    show.drones.push(track(
        &[(0.0, [20.0, -1.0, 10.0]), (0.3, [20.0, 1.0, 10.0])],
        &[],
    ));
    show.drones.push(track(
        &[(0.0, [19.0, 0.0, 10.2]), (0.3, [21.0, 0.0, 10.2])],
        &[],
    ));
    let r = check(&show);
    let seps = of_kind(&r, BreachKind::Separation);
    assert_eq!(seps.len(), 1, "{}", lines(&r));
    match seps[0] {
        &Breach::Separation { a, b, t, distance } => {
            assert_eq!((a, b), (DroneId(4), DroneId(5)));
            assert!((t - 0.15).abs() < 1e-6, "{t}");
            assert!((distance - 0.2).abs() < 1e-5, "{distance}");
        }
        other => panic!("{other:?}"),
    }
    let line = seps[0].to_string();
    assert!(line.contains("d4 and d5") && line.contains("0.200 m") && line.contains("t = 0.150 s"));
    assert_eq!(r.counts.total(), 1);
    assert_eq!(r.verdict_line(), "verdict: 1 breach (1 separation)");
    assert!((r.min_separation.0 - 0.2).abs() < 1e-5);
}

/// Two drones crossing at 7 m/s each on one long segment apiece (waypoints at 0 s and 2 s only),
/// passing `gap` apart, diagonally in y and z so that their boxes overlap on every axis, at
/// t = 1.05 s: in the middle of a segment and of a 0.1 s window. At the window's ends, and at
/// every waypoint, they are more than the safe distance apart, so only the continuous check can
/// see the pass.
fn crossing_at(gap: f32) -> Show {
    let off = gap / 2f32.sqrt();
    let a = track(&[(0.0, [-7.35, 0.0, 10.0]), (2.0, [6.65, 0.0, 10.0])], &[]);
    let b = track(
        &[
            (0.0, [7.35, off, 10.0 + off]),
            (2.0, [-6.65, off, 10.0 + off]),
        ],
        &[],
    );
    Show {
        step: 0.1,
        limits: Limits::default(),
        drones: vec![a, b],
        frames: vec![],
    }
}

#[test]
fn a_near_miss_in_the_middle_of_a_segment_is_caught() {
    let show = crossing_at(0.9 * 1.5);
    // Sampled at the window's ends the pair looks clear (1.52 m).
    for t in [1.0, 1.1] {
        let d = show.drones[0]
            .path
            .position_at(t)
            .distance(show.drones[1].path.position_at(t));
        assert!(d > 1.5, "{t}: {d}");
    }
    let r = check(&show);
    let seps = of_kind(&r, BreachKind::Separation);
    assert_eq!(seps.len(), 1, "{}", lines(&r));
    match *seps[0] {
        Breach::Separation { a, b, t, distance } => {
            assert_eq!((a, b), (DroneId(0), DroneId(1)));
            assert!((t - 1.05).abs() < 1e-6, "{t}");
            assert!((distance - 1.35).abs() < 1e-5, "{distance}");
        }
        ref other => panic!("{other:?}"),
    }
    assert_eq!(r.counts.total(), 1, "{}", lines(&r));
}

#[test]
fn a_pass_just_outside_the_safe_distance_is_clean_and_measured() {
    let r = check(&crossing_at(1.1 * 1.5));
    assert!(r.is_clean(), "{}", lines(&r));
    // The boxes overlap, so the pair was measured: the closest approach is exact.
    let (d, a, b, t) = r.min_separation;
    assert_eq!((a, b), (DroneId(0), DroneId(1)));
    assert!(
        (d - 1.65).abs() < 1e-5 && (t - 1.05).abs() < 1e-6,
        "{d} at {t}"
    );
}

#[test]
fn too_fast_segment_is_a_speed_breach() {
    let mut show = clean_show();
    show.drones[2] = track(&[(0.0, [10.0, 5.0, 10.0]), (0.1, [12.0, 5.0, 10.0])], &[]);
    let r = check(&show);
    let v = of_kind(&r, BreachKind::Speed);
    assert_eq!(v.len(), 1, "{}", lines(&r));
    assert!(
        matches!(v[0], &Breach::Speed { drone: DroneId(2), speed, .. } if (speed - 20.0).abs() < 1e-3)
    );
    assert!(v[0].to_string().contains("d2 flies at 20.00 m/s"));
    assert_eq!(r.counts.total(), 1, "{}", lines(&r));
}

#[test]
fn missing_pixel_wrong_colour_and_crowded_pixel_are_named() {
    let mut show = clean_show();
    show.frames[2]
        .pixels
        .push(Pixel::new(Vec3::new(30.0, 0.0, 10.0), RED));
    show.frames[1].pixels[1].color = Rgb::WHITE;
    let r = check(&show);
    let missing = of_kind(&r, BreachKind::MissingPixel);
    assert!(matches!(
        missing[..],
        [&Breach::MissingPixel {
            frame_index: 2,
            pixel: 2,
            ..
        }]
    ));
    assert!(
        missing[0]
            .to_string()
            .contains("pixel 2 at (30.000, 0.000, 10.000)")
    );
    let wrong = of_kind(&r, BreachKind::WrongColor);
    assert!(matches!(
        wrong[..],
        [&Breach::WrongColor {
            frame_index: 1,
            pixel: 1,
            drone: DroneId(3),
            shown: BLUE,
            ..
        }]
    ));
    assert_eq!(r.counts.total(), 2, "{}", lines(&r));

    let mut show = clean_show();
    show.drones[2] = track(&[(0.0, [-5.0, 0.0, 10.0005])], &[]);
    let r = check(&show);
    let crowded = of_kind(&r, BreachKind::CrowdedPixel);
    assert_eq!(crowded.len(), 4, "{}", lines(&r));
    assert!(
        crowded[0].to_string().contains("has both d2 and d3"),
        "{}",
        crowded[0]
    );
    assert_eq!(r.counts.get(BreachKind::Separation), 1);
}

#[test]
fn stray_light_and_lit_streak_are_caught() {
    let mut show = clean_show();
    show.drones[2] = track(
        &[(0.0, [10.0, 5.0, 10.0])],
        &[(0.0, Rgb::WHITE), (0.05, Rgb::BLACK)],
    );
    let r = check(&show);
    let stray = of_kind(&r, BreachKind::StrayLight);
    assert!(
        matches!(
            stray[..],
            [&Breach::StrayLight {
                frame_index: 0,
                drone: DroneId(2),
                ..
            }]
        ),
        "{}",
        lines(&r)
    );
    assert_eq!(r.counts.total(), 1);

    // d1 forgets to go dark before it moves: a streak from 0.16 s to 0.3 s.
    let mut show = clean_show();
    show.drones[1].lights.retain(|k| (k.t - 0.16).abs() > 1e-9);
    let r = check(&show);
    let streaks = of_kind(&r, BreachKind::LitStreak);
    assert_eq!(streaks.len(), 1, "{}", lines(&r));
    match streaks[0] {
        &Breach::LitStreak { drone, t0, t1 } => {
            assert_eq!(drone, DroneId(1));
            assert!(
                (t0 - 0.16).abs() < 1e-9 && (t1 - 0.3).abs() < 1e-9,
                "{t0} {t1}"
            );
        }
        other => panic!("{other:?}"),
    }
    // It is also lit at frame 2's time where it shows no pixel.
    assert_eq!(r.counts.get(BreachKind::StrayLight), 1, "{}", lines(&r));

    // Moving while lit after the last frame is a streak too.
    let mut show = clean_show();
    show.drones[0]
        .path
        .push(0.5, Vec3::new(2.5, 0.0, 10.0))
        .unwrap();
    let r = check(&show);
    assert!(
        matches!(
            of_kind(&r, BreachKind::LitStreak)[..],
            [&Breach::LitStreak {
                drone: DroneId(0),
                ..
            }]
        ),
        "{}",
        lines(&r)
    );
}

#[test]
fn a_tracked_pixel_that_bends_is_a_streak_and_leaves_its_trajectory() {
    let mut show = clean_show();
    show.drones[0] = track(
        &[
            (0.0, [0.0, 0.0, 10.0]),
            (0.05, [0.25, 0.0, 10.2]),
            (0.1, [0.5, 0.0, 10.0]),
            (0.3, [1.5, 0.0, 10.0]),
        ],
        &[(0.0, RED)],
    );
    let options = VerifyOptions {
        tracking: tracked(),
        ..VerifyOptions::default()
    };
    let r = verify(&show, &options);
    let left = of_kind(&r, BreachKind::TrackingLeft);
    assert_eq!(left.len(), 1, "{}", lines(&r));
    assert!(
        matches!(left[0], &Breach::TrackingLeft { frame_index: 0, drone: Some(DroneId(0)), fault: TrackingFault::OffLine { distance }, t, .. } if (distance - 0.2).abs() < 1e-5 && (t - 0.05).abs() < 1e-9)
    );
    assert_eq!(r.counts.get(BreachKind::LitStreak), 1, "{}", lines(&r));
}

#[test]
fn tracking_specs_catch_wrong_ends_dark_gaps_and_bad_indices() {
    let mut show = clean_show();
    // d0 blinks dark for 20 ms on the way: not a streak (straight, lit at both ends) but it
    // leaves the tracked pixel.
    show.drones[0].lights = Vec::new();
    for &(t, c) in &[(0.0, RED), (0.14, Rgb::BLACK), (0.16, RED)] {
        show.drones[0].set_light(t, c);
    }
    let specs = vec![
        TrackingSpec {
            from_tick_index: 0,
            start_pixel: 0,
            end_pixel: 1,
        },
        TrackingSpec {
            from_tick_index: 1,
            start_pixel: 0,
            end_pixel: 0,
        },
        TrackingSpec {
            from_tick_index: 3,
            start_pixel: 0,
            end_pixel: 0,
        },
        TrackingSpec {
            from_tick_index: 0,
            start_pixel: 9,
            end_pixel: 0,
        },
    ];
    let r = verify(
        &show,
        &VerifyOptions {
            tracking: specs,
            ..VerifyOptions::default()
        },
    );
    let left = of_kind(&r, BreachKind::TrackingLeft);
    assert_eq!(left.len(), 4, "{}", lines(&r));
    assert!(left.iter().any(|b| matches!(b, Breach::TrackingLeft { fault: TrackingFault::NotAtEnd { distance }, .. } if (distance - 5.5).abs() < 1e-4)));
    assert!(left.iter().any(|b| matches!(b, Breach::TrackingLeft { fault: TrackingFault::Dark, t, .. } if (t - 0.14).abs() < 1e-9)));
    assert_eq!(
        left.iter()
            .filter(|b| matches!(
                b,
                Breach::TrackingLeft {
                    fault: TrackingFault::NoSuchPixel,
                    ..
                }
            ))
            .count(),
        2
    );
    assert_eq!(r.counts.total(), 4, "{}", lines(&r));
}

#[test]
fn under_ground_is_caught() {
    let mut show = clean_show();
    show.drones[2] = track(
        &[
            (0.0, [10.0, 5.0, 1.0]),
            (1.0, [10.0, 5.0, -0.5]),
            (2.0, [10.0, 5.0, 1.0]),
        ],
        &[],
    );
    let r = check(&show);
    let under = of_kind(&r, BreachKind::UnderGround);
    assert!(
        matches!(under[..], [&Breach::UnderGround { drone: DroneId(2), z, t }] if z == -0.5 && t == 1.0),
        "{}",
        lines(&r)
    );
    assert!(
        under[0]
            .to_string()
            .contains("d2 is at z = -0.500 m at t = 1.000 s")
    );
}

#[test]
fn malformed_and_degenerate_shows_do_not_panic() {
    let empty = Show {
        step: 0.1,
        limits: Limits::default(),
        drones: vec![],
        frames: vec![],
    };
    let r = check(&empty);
    assert!(r.is_clean());
    assert!(r.verdict_line().contains("n/a"), "{}", r.verdict_line());

    let mut show = clean_show();
    show.step = f64::NAN;
    show.limits.max_speed = f32::NAN;
    show.drones.push(DroneTrack::default());
    show.drones[2].path.push(f64::NAN, Vec3::ZERO).unwrap();
    show.drones[3].lights.push(swarmcade::model::LightKey {
        t: -1.0,
        color: RED,
    });
    show.frames.swap(1, 2);
    show.frames[0].pixels.push(Pixel::new(Vec3::NAN, RED));
    show.frames[3].t = f64::INFINITY;
    let r = check(&show);
    assert!(r.counts.get(BreachKind::Malformed) >= 6, "{}", lines(&r));
    let mut options = VerifyOptions {
        position_tolerance: f32::NAN,
        separation_tolerance: -1.0,
        max_reported: 0,
        ..VerifyOptions::default()
    };
    options.tracking.push(TrackingSpec {
        from_tick_index: usize::MAX,
        start_pixel: 0,
        end_pixel: 0,
    });
    let r = verify(&show, &options);
    assert!(r.breaches.is_empty() && !r.is_clean());
}

#[test]
fn stored_breaches_are_capped_but_all_counted() {
    let mut show = clean_show();
    for k in 0..4 {
        for i in 0..10 {
            show.frames[k]
                .pixels
                .push(Pixel::new(Vec3::new(40.0 + 2.0 * i as f32, 0.0, 10.0), RED));
        }
    }
    let r = verify(
        &show,
        &VerifyOptions {
            max_reported: 5,
            ..VerifyOptions::default()
        },
    );
    assert_eq!(r.counts.get(BreachKind::MissingPixel), 40);
    assert_eq!(r.breaches.len(), 5);
    assert_eq!(r.verdict_line(), "verdict: 40 breaches (40 missing pixel)");
}

// ---- Property tests --------------------------------------------------------------------------

/// A show of `drones` without frames, at speeds no test here reaches, safe distance 1.5 m.
fn fast_show(drones: Vec<DroneTrack>) -> Show {
    Show {
        step: 0.1,
        limits: Limits {
            max_speed: 100.0,
            safe_distance: 1.5,
        },
        drones,
        frames: vec![],
    }
}

/// Least distance over all pairs by sampling every millisecond.
fn brute_min(show: &Show) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for d in &show.drones {
        let w = d.path.waypoints();
        lo = lo.min(w[0].t);
        hi = hi.max(w[w.len() - 1].t);
    }
    let steps = ((hi - lo) / 1e-3).ceil() as usize;
    let mut best = f64::INFINITY;
    for k in 0..=steps {
        let t = (lo + k as f64 * 1e-3).min(hi);
        let p: Vec<Vec3> = show.drones.iter().map(|d| d.path.position_at(t)).collect();
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                best = best.min(p[i].as_dvec3().distance(p[j].as_dvec3()));
            }
        }
    }
    best
}

/// Least distance of each pair `(a, b, distance)` by sampling every 0.1 ms.
fn brute_pairs(show: &Show) -> Vec<(usize, usize, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for d in &show.drones {
        let w = d.path.waypoints();
        lo = lo.min(w[0].t);
        hi = hi.max(w[w.len() - 1].t);
    }
    let n = show.drones.len();
    let mut best = vec![f64::INFINITY; n * n];
    let steps = ((hi - lo) / 1e-4).ceil() as usize;
    for k in 0..=steps {
        let t = (lo + k as f64 * 1e-4).min(hi);
        let p: Vec<Vec3> = show.drones.iter().map(|d| d.path.position_at(t)).collect();
        for i in 0..n {
            for j in i + 1..n {
                let d = p[i].as_dvec3().distance(p[j].as_dvec3());
                best[i * n + j] = best[i * n + j].min(d);
            }
        }
    }
    (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .map(|(i, j)| (i, j, best[i * n + j]))
        .collect()
}

/// A drone on 2 to 6 waypoints at random times (gaps of 30 ms to 0.7 s), in a 6 × 3 × 4 m box.
fn wavy_drone() -> impl Strategy<Value = Vec<(f64, [f32; 3])>> {
    let point = || [0.0f32..6.0, 0.0f32..3.0, 5.0f32..9.0];
    (
        0.0f64..0.5,
        prop::collection::vec((0.03f64..0.7, point()), 2..7),
    )
        .prop_map(|(t0, steps)| {
            let mut t = t0;
            steps
                .into_iter()
                .map(|(dt, p)| {
                    let at = (t, p);
                    t += dt;
                    at
                })
                .collect()
        })
}

fn line_drone() -> impl Strategy<Value = (f64, f64, [f32; 3], [f32; 3])> {
    let point = || [0.0f32..10.0, 0.0f32..4.0, 5.0f32..12.0];
    (0.0f64..1.0, 0.5f64..2.0, point(), point())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn separation_verdict_agrees_with_dense_sampling(lines in prop::collection::vec(line_drone(), 2..6)) {
        let drones = lines
            .iter()
            .map(|&(t0, dt, a, b)| track(&[(t0, a), (t0 + dt, b)], &[]))
            .collect();
        let show = fast_show(drones);
        let r = check(&show);
        let brute = brute_min(&show);
        // Drones fly at most 10·√3/0.5 ≈ 35 m/s, so sampling every 1 ms misses at most
        // ≈ 35 mm of the true least distance; the verifier's exact figure is never above it.
        let slack = 0.04;
        let thr = 1.5 - 1e-4;
        let found = r.counts.get(BreachKind::Separation) > 0;
        if brute < thr - slack {
            prop_assert!(found, "brute {brute}, report {:?}", r.min_separation);
        }
        if brute > thr + 1e-9 && found {
            prop_assert!(brute - (r.min_separation.0 as f64) < slack, "brute {brute}, report {:?}", r.min_separation);
        }
        if brute < 1.5 {
            let exact = r.min_separation.0 as f64;
            prop_assert!(exact <= brute + 1e-5 && exact >= brute - slack, "brute {brute}, exact {exact}");
        }
    }

    /// Random piecewise-linear shows (2 to 6 waypoints per drone, at any times, not ticks):
    /// every contact the verifier reports is real, every pair that the 1 ms sampling finds
    /// too close is reported, and the closest pair's distance agrees with the sampling.
    #[test]
    fn separation_agrees_with_dense_sampling_on_piecewise_paths(
        paths in prop::collection::vec(wavy_drone(), 2..6),
    ) {
        let drones: Vec<DroneTrack> = paths.iter().map(|p| track(p, &[])).collect();
        let show = fast_show(drones);
        let r = check(&show);
        let near = brute_pairs(&show);
        // Drones fly at most ≈ 6·√3/0.03 ≈ 350 m/s, so sampling every 0.1 ms misses at most
        // ≈ 35 mm of a pair's least distance.
        let slack = 0.04;
        let thr = 1.5 - 1e-4;
        let reported = |a: usize, b: usize| {
            r.breaches.iter().any(|x| matches!(*x, Breach::Separation { a: ra, b: rb, .. }
                if (ra.0 as usize, rb.0 as usize) == (a, b)))
        };
        for &(a, b, brute) in &near {
            if brute < thr - slack {
                prop_assert!(reported(a, b), "d{a}–d{b} sampled {brute}: {}", lines(&r));
            }
        }
        for x in &r.breaches {
            let Breach::Separation { a, b, t, distance } = *x else { continue };
            let (pa, pb) = (&show.drones[a.0 as usize].path, &show.drones[b.0 as usize].path);
            let at = pa.position_at(t).distance(pb.position_at(t));
            prop_assert!((at - distance).abs() < 1e-4, "{x}: {at} at t");
            prop_assert!((distance as f64) < thr, "{x}");
            let brute = near.iter().find(|n| (n.0, n.1) == (a.0 as usize, b.0 as usize)).unwrap().2;
            prop_assert!(distance as f64 >= brute - slack, "{x}: sampled {brute}");
        }
        let brute = near.iter().map(|n| n.2).fold(f64::INFINITY, f64::min);
        if brute < 1.5 {
            let exact = r.min_separation.0 as f64;
            prop_assert!(exact <= brute + 1e-5 && exact >= brute - slack, "sampled {brute}, exact {exact}");
        }
    }

    #[test]
    fn a_planted_collision_is_always_caught(
        cols in 2usize..6,
        rows in 1usize..5,
        v in [-3.0f32..3.0, -1.0f32..1.0, -2.0f32..2.0],
        extra in prop::collection::vec(0.05f64..1.95, 30),
        pick in (0usize..1000, 0usize..1000),
        tc in 0.3f64..1.7,
        offset in [-0.5f32..0.5, -0.5f32..0.5, -0.5f32..0.5],
    ) {
        let v = Vec3::from(v);
        let n = cols * rows;
        let mut drones: Vec<DroneTrack> = (0..n)
            .map(|i| {
                let p = Vec3::new(2.0 * (i % cols) as f32, 0.0, 10.0 + 2.0 * (i / cols) as f32);
                let s = extra[i % extra.len()];
                track(&[(0.0, p.into()), (s, (p + v * s as f32).into()), (2.0, (p + v * 2.0).into())], &[])
            })
            .collect();
        let mut show = Show { step: 0.1, limits: Limits::default(), drones: drones.clone(), frames: vec![] };
        let clean = check(&show);
        prop_assert!(clean.is_clean(), "{}", lines(&clean));
        let a = pick.0 % n;
        let b = (a + 1 + pick.1 % (n - 1)) % n;
        let at = drones[a].path.position_at(tc) + Vec3::from(offset);
        let dir = Vec3::new(1.0, 0.3, -0.4);
        drones[b] = track(&[(tc - 0.25, (at - dir).into()), (tc + 0.25, (at + dir).into())], &[]);
        show.drones = drones;
        let r = check(&show);
        let (lo, hi) = (DroneId(a.min(b) as u32), DroneId(a.max(b) as u32));
        let hit = r.breaches.iter().any(|x| matches!(x, &Breach::Separation { a, b, distance, .. }
            if a == lo && b == hi && distance <= Vec3::from(offset).length() + 1e-3));
        prop_assert!(hit, "{} / {}", lines(&r), r.verdict_line());
    }
}

// ---- Plans the engine flies -------------------------------------------------------------------

/// A chain of frames: a 12-pixel red sprite tracked rightwards at 5 m/s, and from tick 20 six
/// green "bullets" hopping to random rows each tick; planned by SPICOMP, flown by the recorder.
fn engine_show(seed: u64, ticks: u64) -> (Show, Vec<TrackingSpec>) {
    use rand::{Rng, SeedableRng};
    use swarmcade::model::{Frame, FrameTree, TrackedPixel};
    use swarmcade::planner::{ParkingVolume, PlannerParams, Spicomp, initial_formation};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let limits = Limits::default();
    let mut frame = |k: u64| {
        let mut p: Vec<Pixel> = (0..12)
            .map(|j| {
                let at = Vec3::new(
                    0.5 * k as f32 + 2.2 * (j % 4) as f32,
                    0.0,
                    10.0 + 2.2 * (j / 4) as f32,
                );
                Pixel::new(at, RED)
            })
            .collect();
        for j in 0..if k < 20 { 0 } else { 6 } {
            let z = 10.0 + 2.5 * rng.random_range(0..6) as f32;
            p.push(Pixel::new(Vec3::new(60.0 + 2.5 * j as f32, 0.0, z), GREEN));
        }
        Frame::new(p, limits.safe_distance).unwrap()
    };
    let root = frame(0);
    let mut tree = FrameTree::new(root.clone(), 0, 0.1);
    let mut at = tree.root();
    let carried: Vec<TrackedPixel> = (0..12).map(|j| TrackedPixel { start: j, end: j }).collect();
    for k in 1..=ticks {
        at = tree.add_child(at, frame(k), carried.clone()).unwrap();
    }
    let parking = ParkingVolume {
        min: Vec3::new(50.0, 3.0, 6.0),
        max: Vec3::new(80.0, 9.0, 26.0),
        cluster: 0.0,
    };
    let s0 = initial_formation(&root, &[], 100, &limits, parking, 2.2, seed).unwrap();
    let params = PlannerParams {
        seed,
        ..PlannerParams::default()
    };
    let hold = 0.1 * params.hold_fraction as f64;
    let mut planner = Spicomp::new(&tree, s0, limits, params);
    planner.plan(&tree).unwrap();
    let branch = tree.branches().remove(0);
    let show =
        swarmcade::sim::branch_show(&tree, planner.contingency_plan(), &branch, limits, hold)
            .unwrap();
    let specs = (0..ticks as usize)
        .flat_map(|k| {
            (0..12).map(move |j| TrackingSpec::from((k, TrackedPixel { start: j, end: j })))
        })
        .collect();
    (show, specs)
}

#[test]
fn shows_the_engine_flies_pass_also_through_a_file() {
    for seed in 1..=3 {
        let (show, tracking) = engine_show(seed, 80);
        let r = verify(
            &show,
            &VerifyOptions {
                tracking,
                ..VerifyOptions::default()
            },
        );
        assert!(
            r.is_clean(),
            "seed {seed}: {}\n{}",
            r.verdict_line(),
            lines(&r)
        );
        assert_eq!(r.pixels_checked, 12 * 81 + 6 * 61);
        assert!(
            r.mean_visible_fraction > 0.85,
            "{}",
            r.mean_visible_fraction
        );
        let back = swarmcade::export::show_from_json(&swarmcade::export::show_to_json(&show), "x")
            .unwrap();
        let r = check(&back);
        assert!(
            r.is_clean(),
            "seed {seed} from file: {}\n{}",
            r.verdict_line(),
            lines(&r)
        );
    }
}

// ---- `swarmcade check` end to end --------------------------------------------------------------

fn temp_file(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("swarmcade-verify-{}-{}", std::process::id(), name));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("{name}.json"))
}

fn swarmcade_check(path: &PathBuf) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_swarmcade"))
        .arg("check")
        .arg(path)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Eight drones 2 m apart in a row; d7 flies down onto d3 and stops 0.3 m above it.
fn row_with_collision() -> Show {
    let mut drones: Vec<DroneTrack> = (0..8)
        .map(|i| {
            track(
                &[
                    (0.0, [2.0 * i as f32, 0.0, 10.0]),
                    (2.0, [2.0 * i as f32, 0.0, 10.0]),
                ],
                &[],
            )
        })
        .collect();
    drones[7] = track(
        &[
            (0.0, [6.0, 0.0, 20.0]),
            (1.5, [6.0, 0.0, 10.3]),
            (2.0, [6.0, 0.0, 10.3]),
        ],
        &[],
    );
    Show {
        step: 0.1,
        limits: Limits::default(),
        drones,
        frames: vec![],
    }
}

#[test]
fn check_cli_fails_on_a_planted_collision_naming_drones_time_and_distance() {
    let path = temp_file("collision");
    swarmcade::export::write_show(&row_with_collision(), &path).unwrap();
    let (code, stdout, stderr) = swarmcade_check(&path);
    assert_eq!(code, Some(1), "{stdout}{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("separation:"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains("d3") && line.contains("d7"), "{line}");
    assert!(
        line.contains("0.300 m") && line.contains("t = 1.500 s"),
        "{line}"
    );
    assert_eq!(
        stdout.lines().last(),
        Some("verdict: 1 breach (1 separation)"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn check_cli_passes_a_clean_show() {
    let path = temp_file("clean");
    swarmcade::export::write_show(&clean_show(), &path).unwrap();
    let (code, stdout, stderr) = swarmcade_check(&path);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains("drones: 4") && stdout.contains("mean visible fraction: 0.920"),
        "{stdout}"
    );
    assert!(
        stdout.lines().last().unwrap().starts_with("verdict: OK"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn check_cli_reports_a_malformed_file_in_one_line() {
    let path = temp_file("malformed");
    std::fs::write(
        &path,
        "{\"format\": \"swarmcade.show\",\n \"version\": 1,\n oops }\n",
    )
    .unwrap();
    let (code, stdout, stderr) = swarmcade_check(&path);
    assert_eq!(code, Some(2), "{stdout}{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(&path.display().to_string()) && stderr.contains("line 3"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
    let (code, _, stderr) = swarmcade_check(&path.with_file_name("does-not-exist.json"));
    assert_eq!(code, Some(2));
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

// ---- Timing (run with `--ignored --nocapture` in release) -----------------------------------

/// A clean show: `n` drones on a 1.6 m grid in the x–z plane, all drifting together along a
/// wavy path with a waypoint each tick; every other drone carries a lit tracked pixel.
fn big_show(n: usize, ticks: usize) -> Show {
    let side = (n as f64).sqrt().ceil() as usize;
    let offset = |k: usize| {
        let t = k as f32 * 0.1;
        Vec3::new(2.0 * (t * 0.7).sin(), 1.5 * (t * 0.5).cos(), 0.5 * t.sin())
    };
    let mut drones = Vec::with_capacity(n);
    let mut frames: Vec<ShownFrame> = (0..=ticks)
        .map(|k| ShownFrame {
            tick: k as u64,
            t: k as f64 * 0.1,
            pixels: Vec::new(),
        })
        .collect();
    for i in 0..n {
        let home = Vec3::new(1.6 * (i % side) as f32, 0.0, 10.0 + 1.6 * (i / side) as f32);
        let mut d = DroneTrack::default();
        for (k, f) in frames.iter_mut().enumerate() {
            let p = home + offset(k);
            d.path.push(f.t, p).unwrap();
            if i % 2 == 0 {
                f.pixels.push(Pixel::new(d.path.position_at(f.t), RED));
            }
        }
        if i % 2 == 0 {
            d.set_light(0.0, RED);
        }
        drones.push(d);
    }
    Show {
        step: 0.1,
        limits: Limits::default(),
        drones,
        frames,
    }
}

#[test]
#[ignore = "timing; run in release with --ignored --nocapture"]
fn time_verify_big_shows() {
    for &(n, ticks) in &[(1000, 300), (4000, 600), (16000, 600)] {
        let show = big_show(n, ticks);
        let t = std::time::Instant::now();
        let r = check(&show);
        let dt = t.elapsed();
        println!(
            "verify {n} drones × {ticks} ticks: {:.1} ms — {}",
            dt.as_secs_f64() * 1e3,
            r.verdict_line()
        );
        assert!(r.is_clean(), "{}", lines(&r));
    }
}

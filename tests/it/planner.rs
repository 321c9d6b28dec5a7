//! Integration tests: the planner's plans pass the independent verifier on every branch, or the
//! planner says clearly why not.

use glam::Vec3;
use proptest::prelude::*;
use swarmcade::model::{DecisionVariable, Frame, FrameId, FrameTree, Pixel, Rgb, TrackedPixel};
use swarmcade::motion::Limits;
use swarmcade::planner::{
    ParkingVolume, PlanError, PlannerParams, Spicomp, TransitPlane, initial_formation,
};
use swarmcade::sim::{branch_show, branch_tracking};
use swarmcade::verify::{BreachKind, Report, VerifyOptions, verify};

const SPACING: f32 = 2.12;

/// A sprite of `w × h` pixels at cell offset `at`, plus hopping dots at `dots`.
fn frame(at: (f32, f32), w: u32, h: u32, dots: &[(i32, i32)]) -> Frame {
    let mut pixels = Vec::new();
    for i in 0..w {
        for j in 0..h {
            let p = Vec3::new(
                (at.0 + i as f32) * SPACING,
                0.0,
                20.0 + (at.1 + j as f32) * SPACING,
            );
            pixels.push(Pixel::new(p, Rgb::new(255, 100, 0)));
        }
    }
    for &(x, z) in dots {
        let p = Vec3::new(x as f32 * SPACING, 0.0, 20.0 + z as f32 * SPACING);
        if pixels.iter().all(|q| q.position.distance(p) >= 1.5) {
            pixels.push(Pixel::new(p, Rgb::new(0, 200, 255)));
        }
    }
    Frame::new(pixels, 1.5).expect("valid frame")
}

/// `sprite` with one more pixel, a dot at `at` anywhere (not on the canvas grid).
fn with_dot_at(sprite: &Frame, at: Vec3) -> Frame {
    let mut pixels = sprite.pixels().to_vec();
    pixels.push(Pixel::new(at, Rgb::new(0, 200, 255)));
    Frame::new(pixels, 1.5).expect("valid frame")
}

fn rigid_tracking(count: u32) -> Vec<TrackedPixel> {
    (0..count)
        .map(|i| TrackedPixel { start: i, end: i })
        .collect()
}

/// A random frame tree: a sprite drifting, with decisions that either spawn a hopping dot
/// trail or not. The first `lead` ticks hold the opening frame.
fn random_tree(seed: u64, depth: u32, lead: u32) -> FrameTree {
    let (w, h) = (3, 2);
    let sprite = w * h;
    let mut tree = FrameTree::new(frame((0.0, 2.0), w, h, &[]), 0, 0.1);
    // Each leaf with its sprite's x and its dots.
    type Leaf = (FrameId, f32, Vec<(i32, i32)>);
    let mut frontier: Vec<Leaf> = vec![(tree.root(), 0.0, vec![])];
    let mut state = seed;
    let mut roll = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as u32
    };
    for tick in 0..lead + depth {
        let mut next = Vec::new();
        for (leaf, x, dots) in frontier {
            let decide = tick >= lead && (tick - lead).is_multiple_of(3);
            let options = if decide { 2 } else { 1 };
            for o in 0..options {
                let nx = if tick >= lead { x + 0.2 } else { x };
                let mut nd: Vec<(i32, i32)> = dots
                    .iter()
                    .map(|&(a, b)| (a, b + 1))
                    .filter(|d| d.1 < 9)
                    .collect();
                if o == 1 {
                    nd.push(((nx.round() as i32) + (roll() % 3) as i32, 5));
                }
                let f = frame((nx, 2.0), w, h, &nd);
                let child = tree.add_child(leaf, f, rigid_tracking(sprite)).unwrap();
                next.push((child, nx, nd));
            }
            if decide {
                tree.set_decision(
                    leaf,
                    DecisionVariable::new(vec!["wait".into(), "fire".into()], 0),
                )
                .unwrap();
            }
        }
        frontier = next;
    }
    tree
}

fn planner_for(tree: &FrameTree, drones: usize, seed: u64) -> Result<Spicomp, PlanError> {
    planner_with(tree, drones, seed, |_| {})
}

/// [`planner_for`] with its parameters changed by `tweak`.
fn planner_with(
    tree: &FrameTree,
    drones: usize,
    seed: u64,
    tweak: impl FnOnce(&mut PlannerParams),
) -> Result<Spicomp, PlanError> {
    let limits = Limits::default();
    let root = initial_formation(
        &tree.node(tree.root()).frame,
        &[],
        drones,
        &limits,
        ParkingVolume {
            min: Vec3::new(-4.0, 3.1, 18.0),
            max: Vec3::new(16.0, 3.1, 40.0),
            cluster: 0.0,
        },
        1.6,
        seed,
    )?;
    let mut params = PlannerParams {
        seed,
        transit: Some(TransitPlane {
            normal: Vec3::Y,
            offset: 1.55,
            lanes: 1,
            lane_spacing: 3.1,
            parking: 3.1,
        }),
        ..PlannerParams::default()
    };
    tweak(&mut params);
    Ok(Spicomp::new(tree, root, limits, params))
}

/// The verifier's report on one root-to-leaf branch of a planned tree, the branch's tracking
/// checked too.
fn verify_branch(tree: &FrameTree, planner: &Spicomp, branch: &[FrameId]) -> Report {
    let show = branch_show(
        tree,
        planner.contingency_plan(),
        branch,
        *planner.limits(),
        0.06,
    )
    .expect("every frame planned");
    let options = VerifyOptions {
        tracking: branch_tracking(tree, branch),
        ..VerifyOptions::default()
    };
    verify(&show, &options)
}

/// Verifies every root-to-leaf branch of a planned tree; returns the number of breaches.
fn breaches_on_every_branch(tree: &FrameTree, planner: &Spicomp) -> usize {
    let mut total = 0;
    for branch in tree.branches() {
        let report = verify_branch(tree, planner, &branch);
        for b in report.breaches.iter().take(3) {
            eprintln!("breach: {b}");
        }
        total += report.counts.total();
    }
    total
}

/// Of the seeded trees (seeds 0..8), at least this many plan with the backward search.
/// Measured: 8 of 8 (16 Dec 2026, before the planner rebuild; planning is deterministic,
/// no time budget); the floor leaves one seed of slack for a planner that samples otherwise,
/// and a planner that plans fewer fails.
const SEEDED_TREES_PLANNED: usize = 7;
/// The same trees planned forward-only. Measured: 5 of 8.
const SEEDED_TREES_PLANNED_FORWARD_ONLY: usize = 4;

/// A planning failure on these trees is one the planner explains: a frame (named by its tick)
/// that no drone could reach, or an idle drone boxed in. Anything else is a bug, not a sample
/// that fell short.
fn assert_explained(seed: u64, e: &PlanError) {
    assert!(
        matches!(e, PlanError::Unreachable { .. } | PlanError::Boxed { .. }),
        "seed {seed}: not a planning shortfall: {e}"
    );
    assert!(e.to_string().contains("tick"), "seed {seed}: {e}");
}

#[test]
fn planned_trees_verify_on_every_branch() {
    // Several seeded trees: most plan (the rest fail with a typed error), and every one that
    // plans passes the verifier on every branch.
    let mut planned = 0;
    for seed in 0..8 {
        let tree = random_tree(seed, 7, 10);
        assert!(tree.branches().len() >= 4, "the tree branches");
        let mut planner = planner_for(&tree, 80, seed).unwrap();
        match planner.plan(&tree) {
            Ok(_) => {
                assert_eq!(planner.unplanned(&tree), 0);
                assert_eq!(breaches_on_every_branch(&tree, &planner), 0, "seed {seed}");
                planned += 1;
            }
            Err(e) => assert_explained(seed, &e),
        }
    }
    eprintln!("{planned} of 8 seeded trees planned");
    assert!(
        planned >= SEEDED_TREES_PLANNED,
        "only {planned} of 8 trees planned (at least {SEEDED_TREES_PLANNED} did)"
    );
}

#[test]
fn without_the_backward_search_the_forward_search_brings_hidden_drones_and_trees_verify() {
    // The paper's comparison variant: no RelocateHidden, so hidden drones reach the dots only
    // by being steered towards them, step by step, while the frames above them are planned.
    let mut planned = 0;
    for seed in 0..8 {
        let tree = random_tree(seed, 7, 10);
        let mut planner = planner_for(&tree, 80, seed).unwrap();
        let mut params = planner.params().clone();
        params.backward_search = false;
        planner.set_params(params);
        match planner.plan(&tree) {
            Ok(report) => {
                assert_eq!(report.relocations, 0, "seed {seed}: no backward search");
                assert!(
                    report.steered > 0,
                    "seed {seed}: the dots need steered drones"
                );
                assert_eq!(breaches_on_every_branch(&tree, &planner), 0, "seed {seed}");
                planned += 1;
            }
            Err(e) => assert_explained(seed, &e),
        }
    }
    eprintln!("{planned} of 8 seeded trees planned forward-only");
    assert!(
        planned >= SEEDED_TREES_PLANNED_FORWARD_ONLY,
        "only {planned} of 8 trees planned forward-only (at least {SEEDED_TREES_PLANNED_FORWARD_ONLY} did)"
    );
}

#[test]
fn replanning_an_unchanged_tree_reuses_the_plan() {
    let tree = random_tree(3, 5, 10);
    let mut planner = planner_for(&tree, 60, 3).unwrap();
    planner.plan(&tree).unwrap();
    let again = planner.plan(&tree).unwrap();
    assert_eq!(again.planned_frames, 0);
    assert_eq!(again.trials, 0);
}

#[test]
fn too_few_drones_is_a_clear_error() {
    let tree = random_tree(1, 2, 0);
    let Err(err) = planner_for(&tree, 3, 1) else {
        panic!("3 drones cannot show 6 pixels");
    };
    assert!(err.to_string().contains("only 3 drones"), "{err}");
}

#[test]
fn an_unreachable_pixel_names_the_pixel_and_the_nearest_drone() {
    // A dot appears at once far from every drone: nothing can reach it in one tick.
    let mut tree = FrameTree::new(frame((0.0, 0.0), 2, 1, &[]), 0, 0.1);
    let root = tree.root();
    tree.add_child(root, frame((0.0, 0.0), 2, 1, &[(8, 8)]), rigid_tracking(2))
        .unwrap();
    let mut planner = planner_for(&tree, 10, 1).unwrap();
    let err = planner.plan(&tree).unwrap_err();
    match &err {
        PlanError::Unreachable {
            pixel,
            short,
            nearest_distance,
            ..
        } => {
            assert_eq!((*pixel, *short), (2, 1));
            assert!(*nearest_distance > 0.8);
        }
        other => panic!("unexpected {other}"),
    }
    assert!(err.to_string().contains("pixel 2"), "{err}");
}

/// A frame let go short of a pixel no drone reaches in time (the longest hold's allowance)
/// does not block the frames after it: the pixel stays missing while it cannot be reached,
/// and a frame far enough ahead shows it. A pixel that is new in a frame after the allowance
/// must still be shown.
#[test]
fn a_pixel_let_go_short_stays_short_only_until_a_drone_can_reach_it() {
    let chain = |dot_late: bool| {
        let mut tree = FrameTree::new(frame((0.0, 0.0), 2, 1, &[]), 0, 0.1);
        let mut leaf = tree.root();
        for tick in 1..=16 {
            let mut dots = vec![(8, 8)];
            if dot_late && tick >= 2 {
                dots.push((-2, 8)); // new at tick 2, after the allowance, no neighbour missing
            }
            let tracking = if tick == 1 {
                rigid_tracking(2)
            } else if dot_late && tick == 2 {
                rigid_tracking(3)
            } else {
                rigid_tracking(if dot_late { 4 } else { 3 })
            };
            leaf = tree
                .add_child(leaf, frame((0.0, 0.0), 2, 1, &dots), tracking)
                .unwrap();
        }
        tree
    };
    let tree = chain(false);
    let mut planner = planner_for(&tree, 10, 1).unwrap();
    planner.allow_short_until(1);
    planner
        .plan(&tree)
        .expect("the frames after the short one are planned");
    let path = tree.path_from_root(tree.leaves()[0]);
    let shown: Vec<bool> = path[1..]
        .iter()
        .map(|&f| planner.frame_plan(f).unwrap().drone_of[2] != swarmcade::model::NO_DRONE)
        .collect();
    assert!(!shown[0], "the dot is short at tick 1");
    assert!(shown[15], "the dot is shown by tick 16: {shown:?}");
    let once_shown = shown.iter().position(|&s| s).unwrap();
    assert!(
        shown[once_shown..].iter().all(|&s| s),
        "shown for good: {shown:?}"
    );
    // Nothing else is wrong: the only breaches are the dot's frames unshown (each a missing
    // pixel and a tracked pixel left without its drone).
    let counts = verify_branch(&tree, &planner, &tree.branches()[0]).counts;
    let missing = counts.get(BreachKind::MissingPixel);
    let unshown = shown.iter().filter(|&&s| !s).count();
    assert_eq!(missing, unshown, "{counts:?}");
    assert_eq!(
        counts.total(),
        missing + counts.get(BreachKind::TrackingLeft)
    );

    let tree = chain(true);
    let mut planner = planner_for(&tree, 10, 1).unwrap();
    planner.allow_short_until(1);
    match planner.plan(&tree) {
        Err(PlanError::Unreachable { tick: 2, .. }) => {}
        other => panic!("the new dot at tick 2 must be served: {other:?}"),
    }
}

/// A live show lets a frame go short at once of a pixel no drone could reach by its time even
/// flying straight (`short_when_unreachable`): the call succeeds, counts the frame short (of no
/// pixel a drone could have reached), and the frames after it are planned, the dot shown as
/// soon as a drone can be there and for good after; the flight's only breaches are the dot's
/// frames unshown. Without it the same tree is an error naming the frame, and nothing below it
/// is planned.
#[test]
fn a_frame_no_drone_can_make_whole_goes_short_at_once_in_a_live_show() {
    let mut tree = FrameTree::new(frame((0.0, 0.0), 2, 1, &[]), 0, 0.1);
    let mut leaf = tree.root();
    for tick in 1..=16 {
        let tracking = rigid_tracking(if tick == 1 { 2 } else { 3 });
        leaf = tree
            .add_child(leaf, frame((0.0, 0.0), 2, 1, &[(8, 8)]), tracking)
            .unwrap();
    }
    let mut strict = planner_for(&tree, 10, 1).unwrap();
    match strict.plan(&tree) {
        Err(PlanError::Unreachable { tick: 1, .. }) => {}
        other => panic!("by default the frame at tick 1 fails: {other:?}"),
    }
    assert!(
        strict.frame_plan(leaf).is_none(),
        "nothing below it planned"
    );

    let mut live = planner_with(&tree, 10, 1, |p| p.short_when_unreachable = true).unwrap();
    live.plan(&tree)
        .expect("the frame goes short, the rest is planned");
    assert!(live.shortfalls() >= 1, "the short frame is counted");
    assert_eq!(
        live.reachable_shortfalls(),
        0,
        "short only of a pixel no drone could reach"
    );
    let path = tree.path_from_root(leaf);
    let shown: Vec<bool> = path[1..]
        .iter()
        .map(|&f| live.frame_plan(f).unwrap().drone_of[2] != swarmcade::model::NO_DRONE)
        .collect();
    assert!(!shown[0], "no drone reaches the dot by tick 1");
    let first = shown.iter().position(|&s| s).expect("the dot is shown");
    assert!(first <= 5, "shown from tick {}: {shown:?}", first + 1);
    assert!(shown[first..].iter().all(|&s| s), "for good: {shown:?}");
    let counts = verify_branch(&tree, &live, &tree.branches()[0]).counts;
    let missing = counts.get(BreachKind::MissingPixel);
    assert_eq!(missing, first, "{counts:?}");
    assert_eq!(
        counts.total(),
        missing + counts.get(BreachKind::TrackingLeft)
    );
}

/// An idle dark drone standing in the display plane right next to where a pixel appears is
/// the drone that serves it, when no other can get there in time: it is not first stepped
/// out of the pixel's way and then left out of the candidates (every other drone here is
/// parked over 8 m away).
#[test]
fn the_idle_drone_next_to_a_new_pixel_serves_it() {
    let sprite = frame((0.0, 0.0), 2, 1, &[]);
    let with_dot = |x: f32| with_dot_at(&sprite, Vec3::new(x, 0.0, 28.0));
    let (a, b) = (24.0, 25.3); // 1.3 m apart: closer than the safe distance
    let mut tree = FrameTree::new(with_dot(a), 0, 0.1);
    let mut leaf = tree.root();
    for tick in 1..=4 {
        let f = if tick < 4 {
            sprite.clone()
        } else {
            with_dot(b)
        };
        leaf = tree.add_child(leaf, f, rigid_tracking(2)).unwrap();
    }
    let mut planner = planner_for(&tree, 10, 1).unwrap();
    let lit_at_a = planner.frame_plan(tree.root()).unwrap().drone_of[2];
    planner
        .plan(&tree)
        .expect("the drone next to the new pixel serves it");
    assert_eq!(planner.frame_plan(leaf).unwrap().drone_of[2], lit_at_a);
    assert_eq!(breaches_on_every_branch(&tree, &planner), 0);
}

/// A dark drone that backs away from the pixel it has just left, out of a sprite's way, is
/// still the drone for that pixel when it lights again a tick later: the frame tree did not
/// show it coming when the drone started back, and no parked drone is near enough.
#[test]
fn a_drone_backing_away_from_a_pixel_comes_back_for_it() {
    let sprite = frame((0.0, 0.0), 2, 1, &[]);
    let with_dot = frame((0.0, 0.0), 2, 1, &[(2, 0)]);
    let mut tree = FrameTree::new(with_dot.clone(), 0, 0.1);
    let mut gone = tree.root();
    for _ in 0..2 {
        gone = tree
            .add_child(gone, sprite.clone(), rigid_tracking(2))
            .unwrap();
    }
    let mut planner = planner_for(&tree, 10, 1).unwrap();
    let dot_drone = planner.frame_plan(tree.root()).unwrap().drone_of[2] as usize;
    planner.plan(&tree).expect("the dot goes dark");
    let at_dot = planner.frame_plan(tree.root()).unwrap().positions[dot_drone];
    let backed = planner.frame_plan(gone).unwrap().positions[dot_drone];
    assert!(
        backed.distance(at_dot) > 1.0,
        "the dark drone backs away from the sprite (the case this test is about)"
    );
    let back = tree.add_child(gone, with_dot, rigid_tracking(2)).unwrap();
    planner
        .plan(&tree)
        .expect("the drone that backed away comes back for the dot");
    assert_eq!(
        planner.frame_plan(back).unwrap().drone_of[2],
        dot_drone as u32
    );
    assert_eq!(breaches_on_every_branch(&tree, &planner), 0);
}

/// A dot that appears where no drone can reach it in time (the tree sees a second ahead, the
/// nearest parked drone is farther than a second's flight) is shown soon after its first frame
/// goes short, and for good: the drone that could be there first sets off as that frame is
/// planned without it. Left standing, that drone was a step later for each new frame planned
/// a second ahead, and the dot stayed missing frame after frame.
#[test]
fn a_pixel_no_drone_reaches_in_time_is_shown_soon_after_it_appears() {
    const HORIZON: u64 = 10;
    const DOT_FROM: u64 = HORIZON;
    let frame_at = |tick: u64| {
        let dots: &[(i32, i32)] = if tick >= DOT_FROM { &[(12, 8)] } else { &[] };
        frame((0.0, 0.0), 2, 1, dots)
    };
    let next = |tick: u64| {
        let tracked = if tick > DOT_FROM { 3 } else { 2 };
        (frame_at(tick), rigid_tracking(tracked))
    };
    let (mut tree, leaf) = chain_tree(HORIZON, &next);
    let mut planner = planner_for(&tree, 10, 1).unwrap();
    let soonest = match planner.plan(&tree) {
        Err(PlanError::Unreachable {
            tick: DOT_FROM,
            nearest_arrival,
            ..
        }) => nearest_arrival,
        other => panic!("no drone reaches the dot in time (the case of this test): {other:?}"),
    };
    let shown = fly_live(&mut tree, &mut planner, leaf, 40, DOT_FROM, HORIZON, &next);
    // The drone leaves as the dot's first frame is planned short, a tick before it is shown:
    // it shows the dot within two ticks of a straight flight from there (the path in and out
    // of the transit plane is longer), and from then on.
    let bound = (soonest / 0.1).ceil() as usize + 2;
    let first = shown.iter().position(|&s| s);
    assert!(
        first.is_some_and(|k| k <= bound && shown[k..].iter().all(|&s| s)),
        "the dot, from the tick it appears (a drone could be there {soonest:.2} s in): {shown:?}"
    );
}

/// A dark drone that steps back from the display in one branch (a loose move: it serves no
/// pixel) is still free for a pixel of the other branch that it alone can reach, setting off
/// before the fork: counted busy for its step back in the sibling branch, it could leave only
/// after the fork, too late (the full contingency trees of `experiment drones` lost most of
/// their bullets this way).
#[test]
fn a_drone_stepping_back_in_one_branch_serves_the_other_from_before_the_fork() {
    let sprite = frame((-4.0, 0.0), 2, 1, &[]);
    // 3 m from the sprite; the dot comes back 3.2 m farther out, nearly 10 m from the parking.
    let (first, again) = (Vec3::new(-10.6, 0.0, 22.1), Vec3::new(-13.8, 0.0, 22.1));
    let mut tree = FrameTree::new(with_dot_at(&sprite, first), 0, 0.1);
    let fork = tree
        .add_child(tree.root(), sprite.clone(), rigid_tracking(2))
        .unwrap();
    let (mut a, mut b) = (fork, fork);
    for tick in 2..=5 {
        a = tree
            .add_child(a, sprite.clone(), rigid_tracking(2))
            .unwrap();
        let f = if tick < 5 {
            sprite.clone()
        } else {
            with_dot_at(&sprite, again)
        };
        b = tree.add_child(b, f, rigid_tracking(2)).unwrap();
    }
    tree.set_decision(fork, DecisionVariable::new(vec!["a".into(), "b".into()], 0))
        .unwrap();
    let mut planner = planner_for(&tree, 10, 1).unwrap();
    let dot_drone = planner.frame_plan(tree.root()).unwrap().drone_of[2];
    planner
        .plan(&tree)
        .expect("the drone that lit the dot shows it again in branch b");
    assert_eq!(planner.frame_plan(b).unwrap().drone_of[2], dot_drone);
    assert_eq!(breaches_on_every_branch(&tree, &planner), 0);
}

/// A chain of frames from tick 0 to `ticks` (`next(tick)`: the frame and its tracking from the
/// frame before) and its leaf.
fn chain_tree(
    ticks: u64,
    next: &impl Fn(u64) -> (Frame, Vec<TrackedPixel>),
) -> (FrameTree, FrameId) {
    let mut tree = FrameTree::new(next(0).0, 0, 0.1);
    let mut leaf = tree.root();
    for tick in 1..=ticks {
        let (frame, tracking) = next(tick);
        leaf = tree.add_child(leaf, frame, tracking).unwrap();
    }
    (tree, leaf)
}

/// The controller's loop over `ticks` ticks: fly the next frame (short on time if it has no
/// plan), drop the past, see one tick further (`next(tick)`: the frame at `tick` and its
/// tracking). Returns, for each flown frame from tick `dot_from` on, whether its pixel 2 (the
/// dot of these tests) had a drone.
fn fly_live(
    tree: &mut FrameTree,
    planner: &mut Spicomp,
    mut leaf: FrameId,
    ticks: usize,
    dot_from: u64,
    horizon: u64,
    next: &impl Fn(u64) -> (Frame, Vec<TrackedPixel>),
) -> Vec<bool> {
    let mut shown = Vec::new();
    for _ in 0..ticks {
        let due = tree.live_children(tree.root()).next().unwrap();
        let tick = tree.node(due).tick;
        if planner.frame_plan(due).is_none() {
            planner.allow_short_until(tick);
            let _ = planner.plan(tree);
        }
        let plan = planner.frame_plan(due).expect("the due frame is planned");
        if tick >= dot_from {
            shown.push(plan.drone_of[2] != swarmcade::model::NO_DRONE);
        }
        let removed = tree.advance_root(due).unwrap();
        planner.forget(&removed);
        let (frame, tracking) = next(tick + horizon);
        leaf = tree.add_child(leaf, frame, tracking).unwrap();
        let _ = planner.plan(tree);
    }
    shown
}

/// A dot that appears out of every drone's reach and then glides away from them (a brick
/// scrolling in at the far edge) is caught: the drone sent its way when the first frame went
/// short may still be rerouted to where the dot will be. Tied to that first errand, it flew
/// each tick to where the dot had been and trailed it, a step behind, frame after frame.
#[test]
fn a_gliding_pixel_out_of_reach_is_caught_where_it_will_be() {
    const HORIZON: u64 = 10;
    const DOT_FROM: u64 = HORIZON;
    // 0.53 m a tick away from the parked drones (x up to 16 m), from 25.4 m.
    let dot_at = |tick: u64| 12.0 * SPACING + 0.25 * SPACING * (tick - DOT_FROM) as f32;
    let frame_at = |tick: u64| {
        let mut pixels = frame((0.0, 0.0), 2, 1, &[]).pixels().to_vec();
        if tick >= DOT_FROM {
            let p = Vec3::new(dot_at(tick), 0.0, 20.0 + 8.0 * SPACING);
            pixels.push(Pixel::new(p, Rgb::new(0, 200, 255)));
        }
        Frame::new(pixels, 1.5).expect("valid frame")
    };
    let next = |tick: u64| {
        let tracked = if tick > DOT_FROM { 3 } else { 2 };
        (frame_at(tick), rigid_tracking(tracked))
    };
    let (mut tree, leaf) = chain_tree(HORIZON, &next);
    let mut planner = planner_with(&tree, 10, 1, |p| p.short_when_unreachable = true).unwrap();
    planner
        .plan(&tree)
        .expect("the dot's first frame goes short");
    let shown = fly_live(&mut tree, &mut planner, leaf, 40, DOT_FROM, HORIZON, &next);
    // Flying straight from the parking plane, a drone meets the dot about 8 ticks in.
    let first = shown.iter().position(|&s| s);
    assert!(
        first.is_some_and(|k| k <= 14 && shown[k..].iter().all(|&s| s)),
        "the dot, from the tick it appears: {shown:?}"
    );
    // And what is planned ahead of the show by then is clean.
    assert_eq!(breaches_on_every_branch(&tree, &planner), 0);
}

/// A random small tree, its swarm and its seed, drawn as the property test draws them.
fn small_case(seed: u64, depth: u32, drones: usize) -> (FrameTree, Spicomp) {
    let tree = random_tree(seed, depth, 4);
    // 20 drones or more always cover the 6-pixel opening: no case is skipped.
    let planner = planner_for(&tree, drones, seed).expect("an initial formation");
    (tree, planner)
}

/// Either every branch verifies, or the planner explains why it failed: never an unverified
/// plan. Returns whether it planned.
fn plans_and_verifies(seed: u64, depth: u32, drones: usize) -> Result<bool, TestCaseError> {
    let (tree, mut planner) = small_case(seed, depth, drones);
    match planner.plan(&tree) {
        Ok(_) => {
            prop_assert_eq!(planner.unplanned(&tree), 0);
            prop_assert_eq!(breaches_on_every_branch(&tree, &planner), 0);
            Ok(true)
        }
        Err(e) => {
            prop_assert!(
                matches!(e, PlanError::Unreachable { .. } | PlanError::Boxed { .. }),
                "not a planning shortfall: {}",
                e
            );
            Ok(false)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    /// Random small trees: either every branch verifies, or the planner returns an error that
    /// explains the shortfall — never an unverified plan.
    #[test]
    fn plans_verify_or_fail_clearly(seed in 0u64..10_000, depth in 2u32..6, drones in 20usize..80) {
        plans_and_verifies(seed, depth, drones)?;
    }
}

/// Cases of the property test's distribution drawn from a fixed seed, so the share that
/// plans is a number a regression moves.
const SMALL_CASES: usize = 64;
/// Of them, at least this many plan. Measured: 55 of 64, 86 % (16 Dec 2026, before the
/// planner rebuild); the floor, 52 (81 %), leaves three cases of slack.
const SMALL_CASES_PLANNED: usize = 52;

/// Random small trees plan at least as often as they did when the floor was measured, and
/// every one that plans verifies.
#[test]
fn random_small_trees_plan_at_the_measured_rate() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_0019);
    let mut planned = 0;
    let mut failed = Vec::new();
    for _ in 0..SMALL_CASES {
        let seed = rng.random_range(0u64..10_000);
        let depth = rng.random_range(2u32..6);
        let drones = rng.random_range(20usize..80);
        match plans_and_verifies(seed, depth, drones) {
            Ok(true) => planned += 1,
            Ok(false) => failed.push((seed, depth, drones)),
            Err(e) => panic!("seed {seed}, depth {depth}, {drones} drones: {e}"),
        }
    }
    eprintln!(
        "{planned} of {SMALL_CASES} small trees planned; failed (seed, depth, drones): {failed:?}"
    );
    assert!(
        planned >= SMALL_CASES_PLANNED,
        "only {planned} of {SMALL_CASES} small trees planned (at least {SMALL_CASES_PLANNED} did); failed: {failed:?}"
    );
}

/// Hidden drones wait near where pixels will appear: with demand in the far corner of the sky,
/// a good share parks there; without it, near the opening's pixels or anywhere.
#[test]
fn hidden_drones_park_near_the_demand_they_are_given() {
    let limits = Limits::default();
    let root = frame((0.0, 0.0), 3, 3, &[]);
    let parking = ParkingVolume {
        min: Vec3::new(-10.0, 3.1, 10.0),
        max: Vec3::new(110.0, 3.1, 130.0),
        cluster: 8.0,
    };
    let corner = Vec3::new(100.0, 0.0, 120.0);
    let demand = vec![corner; 50];
    let near_corner = |plan: &swarmcade::model::FramePlan| {
        plan.positions[root.len()..]
            .iter()
            .filter(|p| Vec3::new(p.x, 0.0, p.z).distance(corner) < 8.5)
            .count()
    };
    let drones = 309;
    let with = initial_formation(&root, &demand, drones, &limits, parking, 1.6, 7).unwrap();
    let without = initial_formation(&root, &[], drones, &limits, parking, 1.6, 7).unwrap();
    let hidden = drones - root.len();
    // A third of the hidden drones is sent to the corner, as many as there is room for within
    // the cluster distance; spread uniformly, the corner's share of the sky is about 1 in 70.
    assert!(
        near_corner(&with) >= hidden / 6,
        "{} of {hidden}",
        near_corner(&with)
    );
    assert!(
        near_corner(&without) < hidden / 20,
        "{}",
        near_corner(&without)
    );
}

/// A live show plans a frame short at its next attempt once all its trials have failed, even
/// where a drone flying straight at full speed could just make its pixel: the frames below
/// are planned in the same call, not left unplanned call after call. The planner flies at
/// `reach_margin` of full speed, so the dot here, 4.78 m from the nearest dark drone and due
/// in 0.6 s (0.598 s at full speed), is served by no trial and is not hopeless either. Without
/// the live show's rule the frame fails every call.
#[test]
fn a_frame_that_failed_once_is_planned_short_at_its_next_attempt_in_a_live_show() {
    const DOT_AT_TICK: u64 = 6;
    let sprite = frame((0.0, 0.0), 2, 1, &[]);
    let probe = FrameTree::new(sprite.clone(), 0, 0.1);
    let opening = planner_for(&probe, 10, 1).unwrap();
    let opening = opening.frame_plan(probe.root()).unwrap();
    let dark = (0..opening.positions.len()).filter(|&i| !opening.drone_of.contains(&(i as u32)));
    let farthest_right = dark
        .map(|i| opening.positions[i])
        .max_by(|a, b| a.x.total_cmp(&b.x))
        .unwrap();
    // In the display plane, to the right of that drone: nothing else is nearer.
    let distance = 0.996 * Limits::default().reach(0.1 * DOT_AT_TICK as f64);
    let sideways = (distance * distance - farthest_right.y * farthest_right.y).sqrt();
    let dot = Vec3::new(farthest_right.x + sideways, 0.0, farthest_right.z);
    let next = |tick: u64| {
        let f = if tick >= DOT_AT_TICK {
            with_dot_at(&sprite, dot)
        } else {
            sprite.clone()
        };
        (f, rigid_tracking(if tick > DOT_AT_TICK { 3 } else { 2 }))
    };
    let (tree, leaf) = chain_tree(DOT_AT_TICK + 8, &next);

    let mut strict = planner_for(&tree, 10, 1).unwrap();
    for call in 1..=2 {
        match strict.plan(&tree) {
            Err(PlanError::Unreachable {
                tick: DOT_AT_TICK, ..
            }) => {}
            other => panic!("call {call}: the dot's frame fails: {other:?}"),
        }
        assert!(
            strict.frame_plan(leaf).is_none(),
            "nothing below it planned"
        );
    }

    let mut live = planner_with(&tree, 10, 1, |p| p.short_when_unreachable = true).unwrap();
    let report = live
        .plan(&tree)
        .expect("the dot's frame goes short on its second attempt, the rest is planned");
    assert!(report.backtracks >= 1, "it failed once first: {report:?}");
    assert_eq!(live.unplanned(&tree), 0);
    assert_eq!(live.shortfalls(), 1);
    assert_eq!(
        live.reachable_shortfalls(),
        1,
        "short of a pixel a drone could have reached"
    );
    let path = tree.path_from_root(leaf);
    let shown: Vec<bool> = path[DOT_AT_TICK as usize..]
        .iter()
        .map(|&f| live.frame_plan(f).unwrap().drone_of[2] != swarmcade::model::NO_DRONE)
        .collect();
    assert!(!shown[0], "the dot's first frame is short");
    assert!(
        shown[1..].iter().all(|&s| s),
        "and shown from the next: {shown:?}"
    );
    let counts = verify_branch(&tree, &live, &tree.branches()[0]).counts;
    assert_eq!(counts.get(BreachKind::MissingPixel), 1, "{counts:?}");
    assert_eq!(
        counts.total(),
        1 + counts.get(BreachKind::TrackingLeft),
        "{counts:?}"
    );
}

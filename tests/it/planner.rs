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
use swarmcade::verify::{VerifyOptions, verify};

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
    let params = PlannerParams {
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
    Ok(Spicomp::new(tree, root, limits, params))
}

/// Verifies every root-to-leaf branch of a planned tree; returns the number of breaches.
fn breaches_on_every_branch(tree: &FrameTree, planner: &Spicomp) -> usize {
    let mut total = 0;
    for branch in tree.branches() {
        let show = branch_show(
            tree,
            planner.contingency_plan(),
            &branch,
            *planner.limits(),
            0.06,
        )
        .expect("every frame planned");
        let tracking = branch_tracking(tree, &branch);
        let report = verify(
            &show,
            &VerifyOptions {
                tracking,
                ..VerifyOptions::default()
            },
        );
        for b in report.breaches.iter().take(3) {
            eprintln!("breach: {b}");
        }
        total += report.counts.total();
    }
    total
}

#[test]
fn planned_trees_verify_on_every_branch() {
    // Several seeded trees: most plan (the rest fail with a typed error, covered below), and
    // every one that plans passes the verifier on every branch.
    let mut planned = 0;
    for seed in 0..8 {
        let tree = random_tree(seed, 7, 10);
        assert!(tree.branches().len() >= 4, "the tree branches");
        let mut planner = planner_for(&tree, 80, seed).unwrap();
        if planner.plan(&tree).is_ok() {
            assert_eq!(planner.unplanned(&tree), 0);
            assert_eq!(breaches_on_every_branch(&tree, &planner), 0, "seed {seed}");
            planned += 1;
        }
    }
    assert!(planned >= 2, "only {planned} of 8 trees planned");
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
        if let Ok(report) = planner.plan(&tree) {
            assert_eq!(report.relocations, 0, "seed {seed}: no backward search");
            assert!(
                report.steered > 0,
                "seed {seed}: the dots need steered drones"
            );
            assert_eq!(breaches_on_every_branch(&tree, &planner), 0, "seed {seed}");
            planned += 1;
        }
    }
    assert!(
        planned >= 2,
        "only {planned} of 8 trees planned forward-only"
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    /// Random small trees: either every branch verifies, or the planner returns an error —
    /// never an unverified plan.
    #[test]
    fn plans_verify_or_fail_clearly(seed in 0u64..10_000, depth in 2u32..6, drones in 20usize..80) {
        let tree = random_tree(seed, depth, 4);
        let Ok(mut planner) = planner_for(&tree, drones, seed) else {
            return Ok(());
        };
        match planner.plan(&tree) {
            Ok(_) => prop_assert_eq!(breaches_on_every_branch(&tree, &planner), 0),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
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

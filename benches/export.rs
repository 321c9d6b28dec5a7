//! Export speed at 5,000 drones: take-off and landing planned, and the Skybrush file written,
//! for a 10 s show on a 100 × 30 wall with 2,000 drones parked behind it. Speed is asserted
//! here, not in the tests (whose verdicts must not depend on how busy the machine is): the
//! take-off and landing must plan in under [`FLIGHT_BUDGET`] (best of [`RUNS`]), as the
//! tests used to demand. `cargo bench --no-default-features --bench export`.

use glam::Vec3;
use std::time::{Duration, Instant};
use swarmcade::export::{FlightOptions, SkycOptions, skyc_bytes, with_takeoff_and_landing};
use swarmcade::model::{DroneTrack, Rgb, Show};
use swarmcade::motion::Limits;

/// Best-of-runs time the take-off and landing of 5,000 drones may take.
const FLIGHT_BUDGET: Duration = Duration::from_secs(1);
/// Timed runs.
const RUNS: usize = 3;

/// A `w × h` wall at `pitch`, with `parked` drones 2 m behind it.
fn wall(w: usize, h: usize, pitch: f32, parked: usize) -> Vec<Vec3> {
    let mut v = Vec::new();
    for i in 0..w {
        for k in 0..h {
            v.push(Vec3::new(i as f32 * pitch, 0.0, 8.0 + k as f32 * pitch));
        }
    }
    for j in 0..parked {
        let (i, k) = (j % w, j / w);
        v.push(Vec3::new(
            i as f32 * pitch + 0.5,
            2.0,
            8.0 + k as f32 * pitch,
        ));
    }
    v
}

/// Every drone sways gently for `ticks` ticks, lit white.
fn show(formation: &[Vec3], ticks: u64) -> Show {
    let step = 0.1;
    let drones = formation
        .iter()
        .map(|&p| {
            let mut d = DroneTrack::default();
            for k in 0..=ticks {
                let sway = Vec3::new((k as f32 * 0.3).sin() * 0.6, 0.0, 0.0);
                d.path.push_compact(k as f64 * step, p + sway).unwrap();
            }
            d.set_light(0.0, Rgb::WHITE);
            d
        })
        .collect();
    Show {
        step,
        limits: Limits::default(),
        drones,
        frames: Vec::new(),
    }
}

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut best = Duration::MAX;
    let mut last = None;
    for _ in 0..runs {
        let started = Instant::now();
        let out = f();
        best = best.min(started.elapsed());
        last = Some(out);
    }
    (best, last.expect("at least one run"))
}

fn main() {
    // `cargo test --benches` runs a bench binary with no `--bench`: build it, time nothing.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let show = show(&wall(100, 30, 1.5, 2000), 100);
    let (flight_time, flight) = best_of(RUNS, || {
        with_takeoff_and_landing(&show, &FlightOptions::default()).expect("plans")
    });
    assert_eq!(flight.0.drones.len(), 5000);
    let (skyc_time, (bytes, _)) = best_of(RUNS, || {
        skyc_bytes(&show, &SkycOptions::default()).expect("exports")
    });
    println!(
        "export/5000: take-off + landing {flight_time:?}, skyc {:.1} MB in {skyc_time:?} (best of {RUNS})",
        bytes.len() as f64 / 1e6
    );
    assert!(
        flight_time < FLIGHT_BUDGET,
        "take-off and landing of 5,000 drones took {flight_time:?}, over the {FLIGHT_BUDGET:?} budget"
    );
}

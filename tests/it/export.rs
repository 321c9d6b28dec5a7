//! Integration tests: export to Skybrush `.skyc` and CSV zips, read back and compared with the
//! show; take-off and landing safety; the `swarmcade export` command line.

use glam::Vec3;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use swarmcade::export::{
    CsvOptions, ExportError, FlightOptions, SkycOptions, decode_lights, skybrush_to_world,
    with_takeoff_and_landing, write_csv_zip, write_show, write_skyc,
};
use swarmcade::model::{DroneTrack, Rgb, Show};
use swarmcade::motion::{Limits, min_distance_paths};

/// A fresh, empty directory under the system's temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("swarmcade-export-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A vertical display `w × h` at `pitch` in the x–z plane (y = 0) and `parked` hidden drones in
/// a parking layer 2 m behind it.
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

const PALETTE: [Rgb; 5] = [
    Rgb::new(255, 0, 0),
    Rgb::new(0, 255, 0),
    Rgb::new(0, 0, 255),
    Rgb::BLACK,
    Rgb::new(255, 180, 20),
];

/// A synthetic show on `formation`: `ticks` ticks of 0.1 s; the whole swarm sways (a rigid
/// motion, so it stays separated), some drones start their step 0.03 s late, lights change on
/// ticks and 0.06 s into ticks.
fn synthetic_show(formation: &[Vec3], ticks: u64) -> Show {
    let step = 0.1;
    let sway = |k: u64| {
        Vec3::new(
            (k as f32 * 0.3).sin() * 0.6,
            0.0,
            (k as f32 * 0.2).cos() * 0.3,
        )
    };
    let drones = formation
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let mut d = DroneTrack::default();
            d.path.push(0.0, p + sway(0)).unwrap();
            for k in 1..=ticks {
                let t = k as f64 * step;
                if i % 3 == 0 && k % 4 == 0 {
                    // A start delay: hold 0.03 s, then fly the step in 0.07 s.
                    d.path.push(t - 0.07, p + sway(k - 1)).unwrap();
                }
                d.path.push_compact(t, p + sway(k)).unwrap();
            }
            for k in 0..ticks {
                let t = k as f64 * step;
                if (i as u64 + k).is_multiple_of(7) {
                    d.set_light(t, PALETTE[(i + k as usize) % 5]);
                }
                if (i as u64 + k).is_multiple_of(11) {
                    d.set_light(t + 0.06, PALETTE[(i * 3 + k as usize) % 5]);
                }
            }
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

fn unzip(path: &Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(path).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    (0..zip.len())
        .map(|i| {
            let mut entry = zip.by_index(i).unwrap();
            let mut bytes = Vec::new();
            entry.read_to_end(&mut bytes).unwrap();
            (entry.name().to_string(), bytes)
        })
        .collect()
}

/// A Skybrush trajectory read back: times (relative to `takeoffTime`) and positions.
struct Points {
    takeoff: f64,
    points: Vec<(f64, [f64; 3])>,
}

impl Points {
    fn parse(v: &serde_json::Value) -> Points {
        assert_eq!(v["version"], 1);
        let takeoff = v["takeoffTime"].as_f64().unwrap();
        let points: Vec<(f64, [f64; 3])> = v["points"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                let p = p.as_array().unwrap();
                assert_eq!(p.len(), 3);
                assert!(p[2].as_array().unwrap().is_empty(), "straight lines only");
                let xyz = p[1].as_array().unwrap();
                (
                    p[0].as_f64().unwrap(),
                    std::array::from_fn(|k| xyz[k].as_f64().unwrap()),
                )
            })
            .collect();
        for w in points.windows(2) {
            assert!(
                w[1].0 > w[0].0,
                "times increase strictly: {} then {}",
                w[0].0,
                w[1].0
            );
        }
        Points { takeoff, points }
    }

    /// Position at `t` on the file's clock, in our world axes.
    fn at(&self, t: f64) -> Vec3 {
        let t = t - self.takeoff;
        let p = &self.points;
        let xyz = if t <= p[0].0 {
            p[0].1
        } else if t >= p[p.len() - 1].0 {
            p[p.len() - 1].1
        } else {
            let i = p.partition_point(|q| q.0 <= t);
            let (a, b) = (p[i - 1], p[i]);
            let s = (t - a.0) / (b.0 - a.0);
            std::array::from_fn(|k| a.1[k] + (b.1[k] - a.1[k]) * s)
        };
        skybrush_to_world(xyz)
    }
}

fn base64_decode(text: &str) -> Vec<u8> {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD
        .decode(text)
        .unwrap()
}

#[test]
fn skyc_round_trip_matches_the_show_at_every_tick() {
    let show = synthetic_show(&wall(5, 4, 2.0, 6), 60);
    let dir = temp_dir("skyc");
    let path = dir.join("show.skyc");
    let options = SkycOptions {
        title: Some("round \"trip\"".into()),
        ..SkycOptions::default()
    };
    let summary = write_skyc(&show, &path, &options).unwrap();
    let entries = unzip(&path);
    assert_eq!(entries.len(), 1);
    assert_eq!(entries[0].0, "show.json");
    let json: serde_json::Value = serde_json::from_slice(&entries[0].1).unwrap();
    assert_eq!(json["version"], 1);
    assert_eq!(json["environment"]["type"], "outdoor");
    assert_eq!(json["meta"]["title"], "round \"trip\"");
    let segments = &json["meta"]["segments"];
    let show_start = segments["show"][0].as_f64().unwrap();
    assert!((show_start - summary.segments.clock_offset).abs() < 1e-6);
    assert_eq!(segments["takeoff"][0].as_f64().unwrap(), 0.0);
    assert!(show_start > 0.0, "take-off is on by default");
    let validation = &json["settings"]["validation"];
    assert_eq!(validation["minDistance"].as_f64().unwrap(), 1.5);
    assert!(validation["maxVelocityXY"].as_f64().unwrap() >= 8.0);
    assert!(validation["maxVelocityZ"].as_f64().unwrap() >= 2.0);
    let max_altitude = validation["maxAltitude"].as_f64().unwrap();
    let drones = json["swarm"]["drones"].as_array().unwrap();
    assert_eq!(drones.len(), show.drones.len());

    for (i, (drone, track)) in drones.iter().zip(&show.drones).enumerate() {
        assert_eq!(drone["type"], "generic");
        let settings = &drone["settings"];
        assert_eq!(settings["name"], format!("d{i}"));
        let points = Points::parse(&settings["trajectory"]);
        let home: Vec<f64> = settings["home"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(home[2], 0.0, "d{i} starts on the ground");
        assert_eq!(
            points.at(0.0),
            skybrush_to_world([home[0], home[1], home[2]])
        );
        assert_eq!(points.at(summary.duration).z, 0.0, "d{i} lands");
        assert!(points.points.iter().all(|p| p.1[2] <= max_altitude));
        assert_eq!(settings["lights"]["version"], 1);
        let program =
            decode_lights(&base64_decode(settings["lights"]["data"].as_str().unwrap())).unwrap();

        for k in 0..=60u32 {
            let t = k as f64 * 0.1;
            let file_t = t + show_start;
            let (want, got) = (track.path.position_at(t), points.at(file_t));
            assert!(
                want.distance(got) < 0.01,
                "d{i} at t = {t}: {want} vs {got}"
            );
            // Halfway to the next tick too: straight lines between points.
            let (want, got) = (track.path.position_at(t + 0.05), points.at(file_t + 0.05));
            assert!(
                want.distance(got) < 0.01,
                "d{i} at t = {t} + 0.05: {want} vs {got}"
            );
            assert_eq!(
                program.color_at(file_t + 0.001),
                track.color_at(t + 0.001),
                "d{i} colour at t = {t} + 1 ms"
            );
        }
        // Midpoints between light changes (all longer than the 20 ms quantisation).
        let mut changes: Vec<f64> = track.lights.iter().map(|k| k.t).collect();
        changes.push(6.0);
        for w in changes.windows(2) {
            let mid = (w[0] + w[1]) / 2.0;
            assert_eq!(
                program.color_at(mid + show_start),
                track.color_at(mid),
                "d{i} at {mid}"
            );
        }
        // Dark during take-off and landing.
        assert_eq!(program.color_at(show_start - 0.5), Rgb::BLACK);
        assert_eq!(
            program.color_at(summary.segments.landing[0] + 0.5),
            Rgb::BLACK
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn skyc_without_takeoff_keeps_the_show_clock() {
    let show = synthetic_show(&wall(3, 3, 2.0, 0), 20);
    let dir = temp_dir("skyc-no-takeoff");
    let path = dir.join("air.skyc");
    let options = SkycOptions {
        title: None,
        flight: None,
    };
    let summary = write_skyc(&show, &path, &options).unwrap();
    assert_eq!(summary.segments.clock_offset, 0.0);
    let json: serde_json::Value = serde_json::from_slice(&unzip(&path)[0].1).unwrap();
    assert_eq!(json["meta"]["segments"]["show"][0].as_f64().unwrap(), 0.0);
    let d0 = Points::parse(&json["swarm"]["drones"][0]["settings"]["trajectory"]);
    assert!(d0.at(1.0).distance(show.drones[0].path.position_at(1.0)) < 0.01);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn csv_zip_reproduces_positions_and_colours_at_its_sample_times() {
    let show = synthetic_show(&wall(4, 3, 2.0, 4), 40);
    let dir = temp_dir("csv");
    let path = dir.join("show.zip");
    let options = CsvOptions {
        sample_rate: 10.0,
        ..CsvOptions::default()
    };
    let summary = write_csv_zip(&show, &path, &options).unwrap();
    let offset = summary.segments.clock_offset;
    let (show_start, show_end) = (summary.segments.show[0], summary.segments.show[1]);
    let mut entries = unzip(&path);
    entries.sort_by_key(|e| e.0[1..e.0.len() - 4].parse::<usize>().unwrap());
    assert_eq!(entries.len(), show.drones.len());
    let mut rows_total = 0;
    for (i, ((name, bytes), track)) in entries.iter().zip(&show.drones).enumerate() {
        assert_eq!(name, &format!("d{i}.csv"));
        let text = std::str::from_utf8(bytes).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            "Time [msec],x [m],y [m],z [m],Red,Green,Blue"
        );
        let rows: Vec<(u64, Vec3, Rgb)> = lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                assert_eq!(f.len(), 7, "{l}");
                let c = |k: usize| f[k].parse::<f64>().unwrap();
                let u = |k: usize| f[k].parse::<u8>().unwrap();
                (
                    f[0].parse().unwrap(),
                    skybrush_to_world([c(1), c(2), c(3)]),
                    Rgb::new(u(4), u(5), u(6)),
                )
            })
            .collect();
        rows_total += rows.len();
        assert_eq!(rows[0].0, 0);
        assert_eq!(rows[0].1.z, 0.0, "d{i} starts on the ground");
        assert_eq!(rows.last().unwrap().1.z, 0.0, "d{i} ends on the ground");
        for w in rows.windows(2) {
            assert!(w[1].0 > w[0].0);
        }
        let mut ticks_seen = 0;
        for &(ms, p, color) in &rows {
            let file_t = ms as f64 / 1e3;
            if file_t < show_start - 1e-9 || file_t > show_end - 0.1 + 1e-9 {
                continue;
            }
            let t = file_t - offset;
            let want = track.path.position_at(t);
            assert!(want.distance(p) < 0.01, "d{i} at {ms} ms: {want} vs {p}");
            assert_eq!(color, track.color_at(t + 1e-7), "d{i} colour at {ms} ms");
            if ms % 100 == 0 {
                ticks_seen += 1;
            }
        }
        assert!(ticks_seen >= 41, "every tick is a row (sampled at 10 Hz)");
        // Between rows, linear interpolation gives the path and the colour of the earlier row
        // holds.
        for k in 0..400u32 {
            let t = k as f64 * 0.01 + 0.005;
            let file_t = t + offset;
            let j = rows.partition_point(|r| (r.0 as f64) / 1e3 <= file_t);
            let (a, b) = (rows[j - 1], rows[j]);
            let s = (file_t - a.0 as f64 / 1e3) / ((b.0 - a.0) as f64 / 1e3);
            let p = a.1.lerp(b.1, s as f32);
            assert!(
                track.path.position_at(t).distance(p) < 0.01,
                "d{i} at t = {t}"
            );
            assert_eq!(a.2, track.color_at(t), "d{i} colour at t = {t}");
        }
    }
    assert_eq!(rows_total, summary.points);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn refuses_more_than_five_thousand_drones_and_writes_nothing() {
    let show = synthetic_show(&vec![Vec3::new(0.0, 0.0, 10.0); 5001], 1);
    let dir = temp_dir("too-many");
    let path = dir.join("big.skyc");
    let err = write_skyc(&show, &path, &SkycOptions::default()).unwrap_err();
    assert!(matches!(
        err,
        ExportError::TooManyDrones {
            drones: 5001,
            max: 5000
        }
    ));
    assert_eq!(
        err.to_string(),
        "Skybrush's Viewer accepts at most 5,000 drones per file; this show has 5001"
    );
    assert!(!path.exists());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no partial file"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The smallest distance between any two drones over `[t0, t1]`, exact for straight-line
/// paths, with the pair and the time.
fn min_pairwise(show: &Show, t0: f64, t1: f64) -> (f32, usize, usize, f64) {
    let mut best = (f32::INFINITY, 0, 0, 0.0);
    for i in 0..show.drones.len() {
        for j in i + 1..show.drones.len() {
            let (t, d) = min_distance_paths(&show.drones[i].path, &show.drones[j].path, t0, t1);
            if d < best.0 {
                best = (d, i, j, t);
            }
        }
    }
    best
}

#[test]
fn takeoff_and_landing_of_a_display_with_a_parking_layer_are_safe() {
    // 240 lit drones in a vertical plane, 120 parked a safe distance behind, pitch = the safe
    // distance (the tightest a show is allowed).
    let formation = wall(20, 12, 1.5, 120);
    let show = synthetic_show(&formation, 30);
    let options = FlightOptions::default();
    let (flight, seg) = with_takeoff_and_landing(&show, &options).unwrap();
    let n = flight.drones.len();
    assert_eq!(n, 360);
    for phase in [seg.takeoff, seg.landing] {
        let (d, i, j, t) = min_pairwise(&flight, phase[0], phase[1]);
        assert!(d >= 1.5 - 1e-4, "d{i} and d{j} are {d} m apart at t = {t}");
    }
    for (i, track) in flight.drones.iter().enumerate() {
        let w = track.path.waypoints();
        assert_eq!(w[0].t, 0.0);
        assert_eq!(w[0].position.z, 0.0, "d{i} takes off from the ground");
        assert_eq!(w[w.len() - 1].position.z, 0.0, "d{i} lands");
        assert!((w[w.len() - 1].t - seg.landing[1]).abs() < 1e-9);
        for s in w.windows(2) {
            let v = (s[1].position - s[0].position) / (s[1].t - s[0].t) as f32;
            assert!(
                v.length() <= 8.0 + 1e-3,
                "d{i} flies {} m/s at {}",
                v.length(),
                s[0].t
            );
            if s[1].t <= seg.show[0] + 1e-9 || s[0].t >= seg.show[1] - 1e-9 {
                assert!(v.z.abs() <= 2.0 + 1e-3, "d{i} climbs at {} m/s", v.z);
                assert!(
                    v.z == 0.0 || v.truncate().length() < 1e-6,
                    "vertical or level"
                );
            }
        }
        // Dark outside the show.
        assert_eq!(track.color_at(seg.show[0] - 1.0), Rgb::BLACK);
        assert_eq!(track.color_at(seg.landing[0] + 0.01), Rgb::BLACK);
        assert_eq!(track.color_at(seg.landing[1] + 1.0), Rgb::BLACK);
    }
    // Ground spots: on a grid of 2 m, all distinct, for take-off and for landing.
    for at in [0.0, seg.landing[1]] {
        let mut spots: Vec<(i64, i64)> = flight
            .drones
            .iter()
            .map(|d| {
                let p = d.path.position_at(at);
                let (x, y) = (p.x / 2.0, p.y / 2.0);
                assert!((x - x.round()).abs() < 1e-4 && (y - y.round()).abs() < 1e-4);
                (x.round() as i64, y.round() as i64)
            })
            .collect();
        spots.sort();
        spots.dedup();
        assert_eq!(spots.len(), n);
    }
    println!(
        "360 drones: take-off {:.1} s, landing {:.1} s",
        seg.takeoff[1] - seg.takeoff[0],
        seg.landing[1] - seg.landing[0]
    );
}

#[test]
fn the_complete_flight_passes_the_verifier() {
    use swarmcade::model::{Pixel, ShownFrame};
    use swarmcade::verify::{VerifyOptions, verify};
    // The display (y = 0) lit white and shown as frames for 3 s; the parking layer dark.
    let formation = wall(16, 10, 1.5, 80);
    let drones: Vec<DroneTrack> = formation
        .iter()
        .map(|&p| {
            let mut d = DroneTrack::default();
            d.path.push(0.0, p).unwrap();
            d.path.push(3.0, p).unwrap();
            if p.y == 0.0 {
                d.set_light(0.0, Rgb::WHITE);
            }
            d
        })
        .collect();
    let lit: Vec<Pixel> = formation
        .iter()
        .filter(|p| p.y == 0.0)
        .map(|&p| Pixel::new(p, Rgb::WHITE))
        .collect();
    let frames = (0..=30)
        .map(|k| ShownFrame {
            tick: k,
            t: k as f64 * 0.1,
            pixels: lit.clone(),
        })
        .collect();
    let show = Show {
        step: 0.1,
        limits: Limits::default(),
        drones,
        frames,
    };
    assert!(verify(&show, &VerifyOptions::default()).is_clean());
    let (flight, _) = with_takeoff_and_landing(&show, &FlightOptions::default()).unwrap();
    let report = verify(&flight, &VerifyOptions::default());
    assert!(
        report.is_clean(),
        "{}\n{}\n{:?}",
        report.verdict_line(),
        report.summary(),
        &report.breaches[..report.breaches.len().min(5)]
    );
}

#[test]
fn takeoff_is_safe_for_stacked_and_irregular_formations() {
    // Columns of drones straight above each other, a tight diagonal lattice and random points
    // (kept at least the safe distance apart).
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut random: Vec<Vec3> = Vec::new();
    while random.len() < 150 {
        let p = Vec3::new(
            rng.random_range(0.0..25.0),
            rng.random_range(-4.0..4.0),
            rng.random_range(3.0..20.0),
        );
        if random.iter().all(|q| q.distance(p) >= 1.5) {
            random.push(p);
        }
    }
    let mut diagonal = Vec::new();
    for i in 0..12 {
        for k in 0..10 {
            let x = i as f32 * 1.6 + if k % 2 == 0 { 0.0 } else { 0.8 };
            diagonal.push(Vec3::new(x, 0.0, 5.0 + k as f32 * 1.3));
        }
    }
    let stacked: Vec<Vec3> = (0..60)
        .map(|k| Vec3::new((k % 3) as f32 * 3.0, 0.0, 4.0 + (k / 3) as f32 * 1.5))
        .collect();
    for formation in [random, diagonal, stacked] {
        for (i, p) in formation.iter().enumerate() {
            for q in &formation[i + 1..] {
                assert!(p.distance(*q) >= 1.5 - 1e-5);
            }
        }
        let show = synthetic_show(&formation, 5);
        let (flight, seg) = with_takeoff_and_landing(&show, &FlightOptions::default()).unwrap();
        for phase in [seg.takeoff, seg.landing] {
            let (d, i, j, t) = min_pairwise(&flight, phase[0], phase[1]);
            assert!(d >= 1.5 - 1e-4, "d{i} and d{j} are {d} m apart at t = {t}");
        }
    }
}

#[test]
fn exports_five_thousand_drones() {
    let formation = wall(100, 30, 1.5, 2000);
    let show = synthetic_show(&formation, 100);
    let dir = temp_dir("5000");
    let started = std::time::Instant::now();
    let (flight, seg) = with_takeoff_and_landing(&show, &FlightOptions::default()).unwrap();
    let flight_time = started.elapsed();
    assert_eq!(flight.drones.len(), 5000);
    let started = std::time::Instant::now();
    let skyc = write_skyc(&show, &dir.join("big.skyc"), &SkycOptions::default()).unwrap();
    let skyc_time = started.elapsed();
    let started = std::time::Instant::now();
    let csv = write_csv_zip(&show, &dir.join("big.zip"), &CsvOptions::default()).unwrap();
    let csv_time = started.elapsed();
    println!(
        "5000 drones, 10 s show: take-off + landing planned in {flight_time:?} (take-off {:.1} s, landing {:.1} s); \
         skyc {:.1} MB, {} points in {skyc_time:?}; csv zip {:.1} MB, {} rows in {csv_time:?}",
        seg.takeoff[1],
        seg.landing[1] - seg.landing[0],
        skyc.bytes as f64 / 1e6,
        skyc.points,
        csv.bytes as f64 / 1e6,
        csv.points,
    );
    // How fast is `benches/export.rs`'s to assert: a test's verdict must not depend on how
    // busy the machine is.
    assert!(
        seg.takeoff[1] > 0.0 && seg.landing[1] > seg.landing[0],
        "{seg:?}"
    );
    assert!(skyc.points > 0 && csv.points > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

fn swarmcade(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_swarmcade"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cli_exports_skyc_and_csv() {
    let dir = temp_dir("cli");
    let show = synthetic_show(&wall(4, 3, 2.0, 2), 30);
    let input = dir.join("run.json");
    write_show(&show, &input).unwrap();
    let skyc = dir.join("show.skyc");
    let out = swarmcade(&[
        "export",
        input.to_str().unwrap(),
        "--format",
        "skyc",
        "--out",
        skyc.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("14 drones") && stdout.contains("take-off"),
        "{stdout}"
    );
    let json: serde_json::Value = serde_json::from_slice(&unzip(&skyc)[0].1).unwrap();
    assert_eq!(json["meta"]["title"], "run");
    assert_eq!(json["swarm"]["drones"].as_array().unwrap().len(), 14);

    let csv = dir.join("show.zip");
    let out = swarmcade(&[
        "export",
        input.to_str().unwrap(),
        "--format",
        "csv",
        "--out",
        csv.to_str().unwrap(),
        "--no-takeoff",
        "--sample-rate",
        "5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let entries = unzip(&csv);
    assert_eq!(entries.len(), 14);
    let text = String::from_utf8(entries[0].1.clone()).unwrap();
    let first = text.lines().nth(1).unwrap();
    assert!(first.starts_with("0,"), "{first}");

    // Errors: one line, exit status 2, no output file.
    let missing = dir.join("missing.json");
    let bad = dir.join("bad.skyc");
    let out = swarmcade(&[
        "export",
        missing.to_str().unwrap(),
        "--format",
        "skyc",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("missing.json"), "{stderr}");
    assert!(!bad.exists());
    let out = swarmcade(&[
        "export",
        input.to_str().unwrap(),
        "--format",
        "csv",
        "--out",
        csv.to_str().unwrap(),
        "--sample-rate",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("sample rate"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `swarmcade run` budgets replans in planner trials by default, so the same seed and inputs
/// export the same show file byte for byte, however busy the machine is.
#[test]
fn run_exports_the_same_file_for_the_same_seed() {
    let dir = temp_dir("same-seed");
    let files: Vec<Vec<u8>> = ["a.json", "b.json"]
        .iter()
        .map(|name| {
            let path = dir.join(name);
            let out = swarmcade(&[
                "run",
                "shapes",
                "--drones",
                "500",
                "--ticks",
                "60",
                "--autoplay",
                "3",
                "--export",
                path.to_str().unwrap(),
            ]);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            std::fs::read(&path).unwrap()
        })
        .collect();
    assert!(files[0].len() > 1000, "a show was written");
    assert!(
        files[0] == files[1],
        "the same seed gave different show files"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

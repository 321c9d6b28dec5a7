//! Skybrush `.skyc` export: a ZIP holding `show.json` (`docs/export.md` describes the mapping).

use super::flight::{Segments, complete_flight};
use super::lights::encode_lights;
use super::show_file::write_atomically;
use super::{ExportError, FlightOptions, SKYBRUSH_MAX_DRONES};
use crate::model::{DroneTrack, Show};
use base64::Engine as _;
use glam::Vec3;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Our world axes to Skybrush's: Skybrush X points to the audience (our −y), Skybrush Y to the
/// left of the display as it faces the audience (our +x, the audience's right), Z up in both.
/// A rotation about the vertical axis, so distances, speeds and altitudes are unchanged.
pub fn world_to_skybrush(p: Vec3) -> [f64; 3] {
    [-(p.y as f64), p.x as f64, p.z as f64]
}

/// The inverse of [`world_to_skybrush`]: Skybrush coordinates back to our world axes.
pub fn skybrush_to_world(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[1] as f32, -p[0] as f32, p[2] as f32)
}

/// How a `.skyc` file is written.
#[derive(Clone, Debug, PartialEq)]
pub struct SkycOptions {
    /// `meta.title`; `None` writes "swarmcade show".
    pub title: Option<String>,
    /// Take-off and landing; `None` exports the show alone (it then starts in the air).
    pub flight: Option<FlightOptions>,
}

impl Default for SkycOptions {
    fn default() -> SkycOptions {
        SkycOptions {
            title: None,
            flight: Some(FlightOptions::default()),
        }
    }
}

/// What an export wrote.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ExportSummary {
    /// Drones in the file.
    pub drones: usize,
    /// Seconds from the start of take-off to the end of landing.
    pub duration: f64,
    /// Take-off, show and landing on the file's clock.
    pub segments: Segments,
    /// Size of the written file in bytes.
    pub bytes: usize,
    /// Trajectory points (`.skyc`) or CSV rows written, all drones together.
    pub points: usize,
    /// Light program bytes (`.skyc`; 0 for CSV), all drones together.
    pub light_bytes: usize,
    /// Highest altitude flown, metres.
    pub max_altitude: f64,
    /// Highest horizontal speed flown, m/s.
    pub max_speed_xy: f64,
    /// Highest vertical speed flown, m/s.
    pub max_speed_z: f64,
}

/// Position resolution in files: 1 mm.
const MM: f64 = 1e3;
/// Time resolution in files: 1 µs.
const US: f64 = 1e6;
/// A waypoint is dropped when the straight line between its kept neighbours passes within this
/// of it (and of every other point dropped with it).
const COMPACT_TOLERANCE: f64 = 0.5e-3;
/// At most this many consecutive points are dropped, bounding the compaction's cost.
const COMPACT_RUN: usize = 64;

pub(crate) fn round(x: f64, per_unit: f64) -> f64 {
    let r = (x * per_unit).round() / per_unit;
    if r == 0.0 { 0.0 } else { r }
}

/// One trajectory point as written: time and Skybrush position, rounded.
#[derive(Copy, Clone)]
struct Point {
    t: f64,
    p: [f64; 3],
}

fn lerp(a: &Point, b: &Point, t: f64) -> [f64; 3] {
    let s = (t - a.t) / (b.t - a.t);
    std::array::from_fn(|k| a.p[k] + (b.p[k] - a.p[k]) * s)
}

/// The drone's points in Skybrush axes, rounded, strictly increasing in time, with points that
/// lie on the straight line between their neighbours dropped.
fn points_of(track: &DroneTrack) -> Vec<Point> {
    let mut raw: Vec<Point> = Vec::with_capacity(track.path.waypoints().len());
    for w in track.path.waypoints() {
        let p = world_to_skybrush(w.position).map(|c| round(c, MM));
        let t = round(w.t, US);
        match raw.last_mut() {
            Some(last) if t <= last.t => last.p = p,
            _ => raw.push(Point { t, p }),
        }
    }
    if raw.len() <= 2 {
        return raw;
    }
    let mut kept = vec![raw[0]];
    let mut anchor = 0usize;
    let mut candidate = 1usize;
    for next in 2..raw.len() {
        // Can the run anchor..=next be one straight segment?
        let (a, b) = (&raw[anchor], &raw[next]);
        let straight = next - anchor - 1 <= COMPACT_RUN
            && raw[anchor + 1..next].iter().all(|m| {
                let on = lerp(a, b, m.t);
                (0..3).all(|k| (on[k] - m.p[k]).abs() <= COMPACT_TOLERANCE)
            });
        if !straight {
            kept.push(raw[candidate]);
            anchor = candidate;
        }
        candidate = next;
    }
    kept.push(raw[candidate]);
    kept
}

#[derive(Copy, Clone, Default)]
struct Stats {
    max_z: f64,
    max_xy: f64,
    max_z_speed: f64,
}

impl Stats {
    fn merge(self, o: Stats) -> Stats {
        Stats {
            max_z: self.max_z.max(o.max_z),
            max_xy: self.max_xy.max(o.max_xy),
            max_z_speed: self.max_z_speed.max(o.max_z_speed),
        }
    }
}

fn stats_of(points: &[Point]) -> Stats {
    let mut s = Stats::default();
    for p in points {
        s.max_z = s.max_z.max(p.p[2]);
    }
    for w in points.windows(2) {
        let dt = w[1].t - w[0].t;
        let dx = w[1].p[0] - w[0].p[0];
        let dy = w[1].p[1] - w[0].p[1];
        let dz = w[1].p[2] - w[0].p[2];
        s.max_xy = s.max_xy.max((dx * dx + dy * dy).sqrt() / dt);
        s.max_z_speed = s.max_z_speed.max(dz.abs() / dt);
    }
    s
}

fn json_f64(out: &mut String, x: f64) {
    // Rust prints finite f64s as plain decimals (never exponents), which is valid JSON.
    let _ = write!(out, "{x}");
}

fn json_point(out: &mut String, p: [f64; 3]) {
    out.push('[');
    json_f64(out, p[0]);
    out.push(',');
    json_f64(out, p[1]);
    out.push(',');
    json_f64(out, p[2]);
    out.push(']');
}

/// One drone's JSON object, its statistics, point count and light program size.
fn drone_json(i: usize, track: &DroneTrack, end: f64) -> (String, Stats, usize, usize) {
    let points = points_of(track);
    let stats = stats_of(&points);
    let program = encode_lights(&track.lights, end);
    let data = base64::engine::general_purpose::STANDARD.encode(&program);
    let mut out = String::with_capacity(points.len() * 32 + data.len() + 160);
    let _ = write!(
        out,
        "{{\"type\":\"generic\",\"settings\":{{\"name\":\"d{i}\",\"home\":"
    );
    json_point(&mut out, points.first().map_or([0.0; 3], |p| p.p));
    out.push_str(",\"trajectory\":{\"version\":1,\"points\":[");
    for (k, p) in points.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        out.push('[');
        json_f64(&mut out, p.t);
        out.push(',');
        json_point(&mut out, p.p);
        out.push_str(",[]]");
    }
    out.push_str("],\"takeoffTime\":0},\"lights\":{\"version\":1,\"data\":\"");
    out.push_str(&data);
    out.push_str("\"}}}");
    (out, stats, points.len(), program.len())
}

fn ceil_to(x: f64, per_unit: f64) -> f64 {
    (x * per_unit - 1e-9).ceil() / per_unit
}

/// The `.skyc` file of `show` as bytes (what [`write_skyc`] writes), with its summary. Refuses
/// shows of more than [`SKYBRUSH_MAX_DRONES`] drones. Drones are encoded in parallel.
pub fn skyc_bytes(
    show: &Show,
    options: &SkycOptions,
) -> Result<(Vec<u8>, ExportSummary), ExportError> {
    if show.drones.len() > SKYBRUSH_MAX_DRONES {
        return Err(ExportError::TooManyDrones {
            drones: show.drones.len(),
            max: SKYBRUSH_MAX_DRONES,
        });
    }
    let (flight, segments) = complete_flight(show, options.flight.as_ref())?;
    let end = segments.end();
    let encoded: Vec<(String, Stats, usize, usize)> = flight
        .drones
        .par_iter()
        .enumerate()
        .map(|(i, track)| drone_json(i, track, end))
        .collect();
    let stats = encoded
        .iter()
        .fold(Stats::default(), |acc, e| acc.merge(e.1));
    let points = encoded.iter().map(|e| e.2).sum();
    let light_bytes = encoded.iter().map(|e| e.3).sum();
    let max_velocity_xy = ceil_to(stats.max_xy.max(show.limits.max_speed as f64), 100.0);
    let vertical = options
        .flight
        .as_ref()
        .map_or(0.0, |f| f.vertical_speed.min(show.limits.max_speed) as f64);
    let max_velocity_z = ceil_to(stats.max_z_speed.max(vertical), 100.0);
    let max_altitude = ceil_to(stats.max_z, 10.0);

    let title = options.title.as_deref().unwrap_or("swarmcade show");
    let mut json =
        String::with_capacity(encoded.iter().map(|e| e.0.len() + 1).sum::<usize>() + 512);
    json.push_str("{\"version\":1,\"environment\":{\"type\":\"outdoor\"},\"meta\":{\"title\":");
    json.push_str(&serde_json::to_string(title).expect("a string serialises"));
    json.push_str(",\"segments\":{");
    for (k, (name, [a, b])) in [
        ("takeoff", segments.takeoff),
        ("show", segments.show),
        ("landing", segments.landing),
    ]
    .into_iter()
    .enumerate()
    {
        if k > 0 {
            json.push(',');
        }
        let _ = write!(json, "\"{name}\":[");
        json_f64(&mut json, round(a, US));
        json.push(',');
        json_f64(&mut json, round(b, US));
        json.push(']');
    }
    json.push_str("}},\"settings\":{\"validation\":{\"maxAltitude\":");
    json_f64(&mut json, max_altitude);
    json.push_str(",\"maxVelocityXY\":");
    json_f64(&mut json, max_velocity_xy);
    json.push_str(",\"maxVelocityZ\":");
    json_f64(&mut json, max_velocity_z);
    json.push_str(",\"minDistance\":");
    json_f64(&mut json, round(show.limits.safe_distance as f64, MM));
    json.push_str("}},\"swarm\":{\"drones\":[");
    for (k, e) in encoded.iter().enumerate() {
        if k > 0 {
            json.push(',');
        }
        json.push_str(&e.0);
    }
    json.push_str("]}}");
    drop(encoded);

    let json = std::sync::Mutex::new(Some(json.into_bytes()));
    let bytes = zip_entries(1, 6, |_| {
        let contents = json
            .lock()
            .expect("not poisoned")
            .take()
            .unwrap_or_default();
        ("show.json".to_string(), contents)
    })?;
    let summary = ExportSummary {
        drones: flight.drones.len(),
        duration: end,
        segments,
        bytes: bytes.len(),
        points,
        light_bytes,
        max_altitude: stats.max_z,
        max_speed_xy: stats.max_xy,
        max_speed_z: stats.max_z_speed,
    };
    Ok((bytes, summary))
}

fn zip_error(entry: &str) -> impl Fn(zip::result::ZipError) -> ExportError + '_ {
    move |source| ExportError::Zip {
        entry: entry.to_string(),
        source,
    }
}

/// A deflated ZIP archive of `count` entries, entry `i` being `entry(i)` (name, contents), in
/// memory. Entries are made and compressed in parallel, a chunk of them per task, and the
/// compressed chunks merged without recompressing, so memory holds one chunk's text per thread.
/// `level` is the deflate level, 1 (fast) to 9 (small).
pub(crate) fn zip_entries<F>(count: usize, level: i64, entry: F) -> Result<Vec<u8>, ExportError>
where
    F: Fn(usize) -> (String, Vec<u8>) + Sync,
{
    const CHUNK: usize = 32;
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .compression_level(Some(level))
        .large_file(false);
    let chunks: Vec<Vec<u8>> = (0..count.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
            for i in c * CHUNK..((c + 1) * CHUNK).min(count) {
                let (name, contents) = entry(i);
                let err = zip_error(&name);
                zip.start_file(name.as_str(), options).map_err(&err)?;
                zip.write_all(&contents)
                    .map_err(|e| err(zip::result::ZipError::Io(e)))?;
            }
            Ok(zip.finish().map_err(zip_error("a chunk"))?.into_inner())
        })
        .collect::<Result<_, ExportError>>()?;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for chunk in chunks {
        let archive =
            zip::ZipArchive::new(std::io::Cursor::new(chunk)).map_err(zip_error("a chunk"))?;
        zip.merge_archive(archive).map_err(zip_error("a chunk"))?;
    }
    let cursor = zip.finish().map_err(zip_error("the central directory"))?;
    Ok(cursor.into_inner())
}

/// Writes `show` as a Skybrush `.skyc` file at `path`, atomically (a temporary file beside it,
/// then a rename; nothing is left behind on error). With `options.flight` set (the default) the
/// file is a complete flight: take-off, show, landing ([`super::with_takeoff_and_landing`]).
/// Refuses shows of more than [`SKYBRUSH_MAX_DRONES`] drones, the most Skybrush's Viewer loads.
pub fn write_skyc(
    show: &Show,
    path: &Path,
    options: &SkycOptions,
) -> Result<ExportSummary, ExportError> {
    let (bytes, summary) = skyc_bytes(show, options)?;
    write_atomically(path, &bytes)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Rgb;
    use crate::motion::Limits;

    #[test]
    fn axes_are_a_rotation_and_invert() {
        let p = Vec3::new(1.0, 2.0, 3.0);
        assert_eq!(world_to_skybrush(p), [-2.0, 1.0, 3.0]);
        assert_eq!(skybrush_to_world(world_to_skybrush(p)), p);
        // Right-handed: X × Y = Z in both frames.
        let x = skybrush_to_world([1.0, 0.0, 0.0]);
        let y = skybrush_to_world([0.0, 1.0, 0.0]);
        assert_eq!(x.cross(y), skybrush_to_world([0.0, 0.0, 1.0]));
    }

    #[test]
    fn compaction_drops_only_collinear_points() {
        let mut d = DroneTrack::default();
        for k in 0..10 {
            d.path
                .push(k as f64 * 0.1, Vec3::new(k as f32 * 0.5, 0.0, 5.0))
                .unwrap();
        }
        d.path.push(1.0, Vec3::new(4.5, 0.0, 6.0)).unwrap();
        d.path.push(1.1, Vec3::new(4.5, 0.0, 6.0)).unwrap();
        let points = points_of(&d);
        assert_eq!(points.len(), 4);
        assert_eq!(points[1].t, 0.9);
    }

    #[test]
    fn refuses_more_than_five_thousand_drones() {
        let mut d = DroneTrack::default();
        d.path.push(0.0, Vec3::new(0.0, 0.0, 5.0)).unwrap();
        d.set_light(0.0, Rgb::WHITE);
        let show = Show {
            step: 0.1,
            limits: Limits::default(),
            drones: vec![d; 16_000],
            frames: Vec::new(),
        };
        let err = skyc_bytes(&show, &SkycOptions::default()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "Skybrush's Viewer accepts at most 5,000 drones per file; this show has 16000"
        );
    }
}

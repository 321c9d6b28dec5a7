//! CSV export: a ZIP of one `<drone name>.csv` per drone, the layout Skybrush Studio's CSV export
//! and many show tools read (`docs/export.md`).

use super::flight::complete_flight;
use super::show_file::write_atomically;
use super::skyc::{ExportSummary, round, world_to_skybrush, zip_entries};
use super::{ExportError, FlightOptions};
use crate::model::{DroneTrack, Show};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The header line of every CSV file.
pub const CSV_HEADER: &str = "Time [msec],x [m],y [m],z [m],Red,Green,Blue";

/// How a CSV zip is written.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvOptions {
    /// Regular samples per second (besides a row at every waypoint and light change), 0.1 to
    /// 1000.
    pub sample_rate: f64,
    /// Take-off and landing; `None` exports the show alone.
    pub flight: Option<FlightOptions>,
}

impl Default for CsvOptions {
    fn default() -> CsvOptions {
        CsvOptions {
            sample_rate: 10.0,
            flight: Some(FlightOptions::default()),
        }
    }
}

/// Whole milliseconds at or after `t`, and at or before it (times within 1 ns of a millisecond
/// count as on it).
fn ms_ceil(t: f64) -> u64 {
    (t * 1e3 - 1e-6).ceil().max(0.0) as u64
}

fn ms_floor(t: f64) -> u64 {
    (t * 1e3 + 1e-6).floor().max(0.0) as u64
}

/// The row times of one drone, in milliseconds: regular samples, both whole milliseconds around
/// every waypoint and the first whole millisecond of every light change.
fn row_times(track: &DroneTrack, end: f64, sample_rate: f64) -> Vec<u64> {
    let end_ms = ms_ceil(end);
    let period = 1e3 / sample_rate;
    let samples = (end_ms as f64 / period).floor() as u64;
    let mut times: Vec<u64> = (0..=samples)
        .map(|k| (k as f64 * period).round() as u64)
        .collect();
    for w in track.path.waypoints() {
        times.push(ms_floor(w.t));
        times.push(ms_ceil(w.t));
    }
    times.extend(track.lights.iter().map(|k| ms_ceil(k.t)));
    times.push(end_ms);
    times.retain(|&t| t <= end_ms);
    times.sort_unstable();
    times.dedup();
    times
}

fn drone_csv(track: &DroneTrack, end: f64, sample_rate: f64) -> (String, usize) {
    let times = row_times(track, end, sample_rate);
    let mut out = String::with_capacity(times.len() * 36 + 64);
    out.push_str(CSV_HEADER);
    out.push('\n');
    for &ms in &times {
        let t = ms as f64 / 1e3;
        let p = world_to_skybrush(track.path.position_at(t)).map(|c| round(c, 1e3));
        // A change at t counts from t on; nudge past float noise in the key's time.
        let [r, g, b] = track.color_at(t + 1e-7).0;
        let _ = writeln!(out, "{ms},{:.3},{:.3},{:.3},{r},{g},{b}", p[0], p[1], p[2]);
    }
    (out, times.len())
}

/// The CSV zip of `show` as bytes (what [`write_csv_zip`] writes), with its summary. Files are
/// `d0.csv`, `d1.csv`, …; rows are whole milliseconds on the exported clock (take-off starts at
/// 0), positions in metres on Skybrush's axes ([`world_to_skybrush`]), colours 0–255.
pub fn csv_zip_bytes(
    show: &Show,
    options: &CsvOptions,
) -> Result<(Vec<u8>, ExportSummary), ExportError> {
    let rate = options.sample_rate;
    if !(rate.is_finite() && (0.1..=1000.0).contains(&rate)) {
        return Err(ExportError::BadOption {
            name: "sample rate",
            value: rate,
            message: "must be from 0.1 to 1000 samples per second",
        });
    }
    let (flight, segments) = complete_flight(show, options.flight.as_ref())?;
    let end = segments.end();
    let rows: Vec<std::sync::atomic::AtomicUsize> = (0..flight.drones.len())
        .map(|_| std::sync::atomic::AtomicUsize::new(0))
        .collect();
    // Deflate level 1: CSV text compresses 8:1 even so, three times faster than level 6.
    let bytes = zip_entries(flight.drones.len(), 1, |i| {
        let (text, n) = drone_csv(&flight.drones[i], end, rate);
        rows[i].store(n, std::sync::atomic::Ordering::Relaxed);
        (format!("d{i}.csv"), text.into_bytes())
    })?;
    let points = rows.into_iter().map(|r| r.into_inner()).sum();
    let (max_altitude, max_speed_xy, max_speed_z) = motion_maxima(&flight);
    let size = bytes.len();
    Ok((
        bytes,
        ExportSummary {
            drones: flight.drones.len(),
            duration: end,
            segments,
            bytes: size,
            points,
            light_bytes: 0,
            max_altitude,
            max_speed_xy,
            max_speed_z,
        },
    ))
}

fn motion_maxima(flight: &Show) -> (f64, f64, f64) {
    flight
        .drones
        .par_iter()
        .map(|d| {
            let w = d.path.waypoints();
            let mut m = (0.0f64, 0.0f64, 0.0f64);
            for p in w {
                m.0 = m.0.max(p.position.z as f64);
            }
            for s in w.windows(2) {
                let v = (s[1].position - s[0].position) / (s[1].t - s[0].t) as f32;
                m.1 = m.1.max(v.truncate().length() as f64);
                m.2 = m.2.max(v.z.abs() as f64);
            }
            m
        })
        .reduce(
            || (0.0, 0.0, 0.0),
            |a, b| (a.0.max(b.0), a.1.max(b.1), a.2.max(b.2)),
        )
}

/// Writes `show` as a ZIP of per-drone CSV files at `path`, atomically (nothing is left behind
/// on error). With `options.flight` set (the default) the files hold the complete flight.
pub fn write_csv_zip(
    show: &Show,
    path: &Path,
    options: &CsvOptions,
) -> Result<ExportSummary, ExportError> {
    let (bytes, summary) = csv_zip_bytes(show, options)?;
    write_atomically(path, &bytes)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{LightKey, Rgb};
    use glam::Vec3;

    #[test]
    fn rows_fall_on_samples_waypoints_and_light_changes() {
        let mut d = DroneTrack::default();
        d.path.push(0.0, Vec3::new(0.0, 0.0, 5.0)).unwrap();
        d.path.push(0.3335, Vec3::new(1.0, 0.0, 5.0)).unwrap();
        d.lights.push(LightKey {
            t: 0.1 + 0.2,
            color: Rgb::WHITE,
        });
        let times = row_times(&d, 1.0, 4.0);
        assert_eq!(times, vec![0, 250, 300, 333, 334, 500, 750, 1000]);
        let (text, rows) = drone_csv(&d, 1.0, 4.0);
        assert_eq!(rows, 8);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], CSV_HEADER);
        assert_eq!(lines[2], "250,0.000,0.750,5.000,0,0,0");
        assert_eq!(lines[3], "300,0.000,0.900,5.000,255,255,255");
    }
}

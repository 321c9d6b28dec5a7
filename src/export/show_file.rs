//! The `swarmcade.show` JSON format, version 1.

use crate::model::{DroneTrack, LightKey, Pixel, Rgb, Show, ShownFrame};
use crate::motion::{Limits, Trajectory, TrajectoryError, Waypoint};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The `format` field every show file carries.
pub const FORMAT_NAME: &str = "swarmcade.show";
/// The version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Why a show file could not be read or written. Every variant names where the problem is.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ShowFileError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not JSON, or JSON of the wrong shape.
    #[error("{path}: line {line}, column {column}: {message}")]
    Syntax {
        /// The file (or `<input>`).
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde's description.
        message: String,
    },
    /// Well-formed JSON whose content breaks the format.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The file (or `<input>`).
        path: String,
        /// JSON path of the offending field, e.g. `drones[3].path[7]`.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLimits {
    max_speed: f64,
    safe_distance: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDrone {
    id: String,
    path: Vec<[f64; 4]>,
    #[serde(default)]
    light: Vec<[f64; 4]>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileFrame {
    tick: u64,
    t: f64,
    pixels: Vec<[f64; 6]>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileShow {
    format: String,
    version: u32,
    step: f64,
    limits: FileLimits,
    drones: Vec<FileDrone>,
    frames: Vec<FileFrame>,
}

/// Serialises a show to the version-1 JSON text.
pub fn show_to_json(show: &Show) -> String {
    let file = FileShow {
        format: FORMAT_NAME.to_string(),
        version: FORMAT_VERSION,
        step: show.step,
        limits: FileLimits {
            max_speed: show.limits.max_speed as f64,
            safe_distance: show.limits.safe_distance as f64,
        },
        drones: show
            .drones
            .iter()
            .enumerate()
            .map(|(i, d)| FileDrone {
                id: format!("d{i}"),
                path: d
                    .path
                    .waypoints()
                    .iter()
                    .map(|w| {
                        [
                            round(w.t, 1e6),
                            round(w.position.x as f64, 1e4),
                            round(w.position.y as f64, 1e4),
                            round(w.position.z as f64, 1e4),
                        ]
                    })
                    .collect(),
                light: d
                    .lights
                    .iter()
                    .map(|k| {
                        let [r, g, b] = k.color.0;
                        [round(k.t, 1e6), r as f64, g as f64, b as f64]
                    })
                    .collect(),
            })
            .collect(),
        frames: show
            .frames
            .iter()
            .map(|f| FileFrame {
                tick: f.tick,
                t: round(f.t, 1e6),
                pixels: f
                    .pixels
                    .iter()
                    .map(|p| {
                        let [r, g, b] = p.color.0;
                        [
                            round(p.position.x as f64, 1e4),
                            round(p.position.y as f64, 1e4),
                            round(p.position.z as f64, 1e4),
                            r as f64,
                            g as f64,
                            b as f64,
                        ]
                    })
                    .collect(),
            })
            .collect(),
    };
    serde_json::to_string(&file).expect("show serialises")
}

/// Rounds to a fixed resolution (0.1 mm, 1 µs) so files are compact and stable.
fn round(x: f64, per_unit: f64) -> f64 {
    (x * per_unit).round() / per_unit
}

/// Parses and validates version-1 JSON text. `origin` names the source in error messages.
pub fn show_from_json(text: &str, origin: &str) -> Result<Show, ShowFileError> {
    let file: FileShow = serde_json::from_str(text).map_err(|e| ShowFileError::Syntax {
        path: origin.to_string(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let invalid = |field: String, message: String| ShowFileError::Invalid {
        path: origin.to_string(),
        field,
        message,
    };
    if file.format != FORMAT_NAME {
        return Err(invalid(
            "format".into(),
            format!("expected \"{FORMAT_NAME}\", found \"{}\"", file.format),
        ));
    }
    if file.version != FORMAT_VERSION {
        return Err(invalid(
            "version".into(),
            format!(
                "this build reads version {FORMAT_VERSION}, the file is version {}",
                file.version
            ),
        ));
    }
    if !(file.step.is_finite() && file.step > 0.0) {
        return Err(invalid(
            "step".into(),
            format!("expected a positive number of seconds, found {}", file.step),
        ));
    }
    let limits = &file.limits;
    for (name, v) in [
        ("limits.max_speed", limits.max_speed),
        ("limits.safe_distance", limits.safe_distance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(
                name.into(),
                format!("expected a positive number, found {v}"),
            ));
        }
    }
    let mut drones = Vec::with_capacity(file.drones.len());
    let mut ids = rustc_hash::FxHashSet::default();
    for (i, d) in file.drones.iter().enumerate() {
        if !ids.insert(d.id.as_str()) {
            return Err(invalid(
                format!("drones[{i}].id"),
                format!("drone id \"{}\" is used twice", d.id),
            ));
        }
        drones.push(read_drone(d, i).map_err(|(f, m)| invalid(f, m))?);
    }
    let mut frames = Vec::with_capacity(file.frames.len());
    for (i, f) in file.frames.iter().enumerate() {
        if !f.t.is_finite() {
            return Err(invalid(
                format!("frames[{i}].t"),
                "not a finite time".into(),
            ));
        }
        if i > 0 && f.t <= file.frames[i - 1].t {
            return Err(invalid(
                format!("frames[{i}].t"),
                format!(
                    "frames must be in order of time: {} after {}",
                    f.t,
                    file.frames[i - 1].t
                ),
            ));
        }
        let mut pixels = Vec::with_capacity(f.pixels.len());
        for (j, p) in f.pixels.iter().enumerate() {
            let field = || format!("frames[{i}].pixels[{j}]");
            let position = finite_position(p[0], p[1], p[2])
                .ok_or_else(|| invalid(field(), "position is not finite".into()))?;
            let color = color(p[3], p[4], p[5]).map_err(|m| invalid(field(), m))?;
            pixels.push(Pixel::new(position, color));
        }
        frames.push(ShownFrame {
            tick: f.tick,
            t: f.t,
            pixels,
        });
    }
    Ok(Show {
        step: file.step,
        limits: Limits {
            max_speed: limits.max_speed as f32,
            safe_distance: limits.safe_distance as f32,
        },
        drones,
        frames,
    })
}

fn read_drone(d: &FileDrone, i: usize) -> Result<DroneTrack, (String, String)> {
    if d.path.is_empty() {
        return Err((
            format!("drones[{i}].path"),
            "a drone needs at least one waypoint".into(),
        ));
    }
    let waypoints: Vec<Waypoint> = d
        .path
        .iter()
        .map(|w| Waypoint {
            t: w[0],
            position: Vec3::new(w[1] as f32, w[2] as f32, w[3] as f32),
        })
        .collect();
    let path = Trajectory::new(waypoints).map_err(|e| match e {
        TrajectoryError::NotIncreasing { index, t, previous } => (
            format!("drones[{i}].path[{index}]"),
            format!("t = {t} must be after the previous waypoint's t = {previous}"),
        ),
        TrajectoryError::NotFinite { index } => (
            format!("drones[{i}].path[{index}]"),
            "time or position is not finite".into(),
        ),
    })?;
    let mut lights = Vec::with_capacity(d.light.len());
    for (j, k) in d.light.iter().enumerate() {
        let field = || format!("drones[{i}].light[{j}]");
        if !k[0].is_finite() {
            return Err((field(), "time is not finite".into()));
        }
        if j > 0 && k[0] <= d.light[j - 1][0] {
            return Err((
                field(),
                format!(
                    "t = {} must be after the previous key's t = {}",
                    k[0],
                    d.light[j - 1][0]
                ),
            ));
        }
        let color = color(k[1], k[2], k[3]).map_err(|m| (field(), m))?;
        lights.push(LightKey { t: k[0], color });
    }
    Ok(DroneTrack { path, lights })
}

fn finite_position(x: f64, y: f64, z: f64) -> Option<Vec3> {
    let p = Vec3::new(x as f32, y as f32, z as f32);
    p.is_finite().then_some(p)
}

fn color(r: f64, g: f64, b: f64) -> Result<Rgb, String> {
    let channel = |v: f64| -> Result<u8, String> {
        if v.fract() == 0.0 && (0.0..=255.0).contains(&v) {
            Ok(v as u8)
        } else {
            Err(format!(
                "colour channel {v} is not an integer from 0 to 255"
            ))
        }
    };
    Ok(Rgb([channel(r)?, channel(g)?, channel(b)?]))
}

/// Reads and validates a show file.
pub fn read_show(path: &Path) -> Result<Show, ShowFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ShowFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    show_from_json(&text, &path.display().to_string())
}

/// Writes a show file atomically: to a temporary file beside it, then renamed, so a failed
/// write never leaves a partial file behind.
pub fn write_show(show: &Show, path: &Path) -> Result<(), ShowFileError> {
    write_atomically(path, show_to_json(show).as_bytes())
}

/// Writes `bytes` to `path` through a temporary sibling and a rename.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ShowFileError> {
    let io = |source| ShowFileError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "show".into());
    let tmp = path.with_file_name(format!(".{name}.partial"));
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny_show() -> Show {
        let mut d = DroneTrack::default();
        d.path.push(0.0, Vec3::new(0.0, 0.0, 10.0)).unwrap();
        d.path.push(0.1, Vec3::new(0.5, 0.0, 10.0)).unwrap();
        d.set_light(0.0, Rgb::new(255, 0, 0));
        Show {
            step: 0.1,
            limits: Limits::default(),
            drones: vec![d],
            frames: vec![ShownFrame {
                tick: 0,
                t: 0.0,
                pixels: vec![Pixel::new(Vec3::new(0.0, 0.0, 10.0), Rgb::new(255, 0, 0))],
            }],
        }
    }

    #[test]
    fn round_trips() {
        let show = tiny_show();
        let back = show_from_json(&show_to_json(&show), "t").unwrap();
        assert_eq!(back, show);
    }

    #[test]
    fn errors_name_the_field() {
        let text = show_to_json(&tiny_show()).replace("[0.1,0.5,0.0,10.0]", "[0.0,0.5,0.0,10.0]");
        let err = show_from_json(&text, "x.json").unwrap_err().to_string();
        assert!(err.contains("drones[0].path[1]"), "{err}");
        let err = show_from_json("{\"format\":1", "x.json")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("x.json: line 1"), "{err}");
        let text = show_to_json(&tiny_show()).replace("\"version\":1", "\"version\":2");
        assert!(
            show_from_json(&text, "x")
                .unwrap_err()
                .to_string()
                .contains("version")
        );
    }
}

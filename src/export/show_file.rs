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
                    .scan(f64::NEG_INFINITY, |last, w| {
                        Some([
                            file_time(w.t, last),
                            round(w.position.x as f64, 1e4),
                            round(w.position.y as f64, 1e4),
                            round(w.position.z as f64, 1e4),
                        ])
                    })
                    .collect(),
                light: d
                    .lights
                    .iter()
                    .scan(f64::NEG_INFINITY, |last, k| {
                        let [r, g, b] = k.color.0;
                        Some([file_time(k.t, last), r as f64, g as f64, b as f64])
                    })
                    .collect(),
            })
            .collect(),
        frames: show
            .frames
            .iter()
            .scan(f64::NEG_INFINITY, |last, f| {
                Some(FileFrame {
                    tick: f.tick,
                    t: file_time(f.t, last),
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
            })
            .collect(),
    };
    serde_json::to_string(&file).expect("show serialises")
}

/// A time as written: rounded to 1 µs, but always after `last` (the time written before it),
/// so that times closer than 1 µs stay in order and the file reads back.
fn file_time(t: f64, last: &mut f64) -> f64 {
    let mut written = round(t, 1e6);
    if written <= *last {
        written = round(*last + 1e-6, 1e6);
        if written <= *last {
            written = last.next_up();
        }
    }
    *last = written;
    written
}

/// Rounds to a fixed resolution (0.1 mm, 1 µs) so files are compact and stable.
/// Numbers too large to scale (|x| past about 1e302) have no digits below that resolution
/// and are written as they are.
fn round(x: f64, per_unit: f64) -> f64 {
    let scaled = x * per_unit;
    if scaled.is_finite() {
        scaled.round() / per_unit
    } else {
        x
    }
}

/// Least `step` a reader accepts, seconds: files round times to 1 µs, and the verifier's work
/// grows with the number of ticks.
const MIN_STEP: f64 = 1e-3;
/// Greatest `limits.max_speed` a reader accepts, m/s (no drone flies near it).
const MAX_SPEED: f64 = 1000.0;
/// Least and greatest `limits.safe_distance` a reader accepts, metres: files round coordinates
/// to 0.1 mm, and no swarm keeps its drones 100 m apart.
const SAFE_DISTANCE_RANGE: (f64, f64) = (0.01, 100.0);

/// Parses and validates version-1 JSON text. `origin` names the source in error messages.
///
/// Every error names `origin` and either the line and column (text that is not JSON) or the
/// offending field as a JSON path, e.g. `drones[3].path[7]`, with what was expected.
pub fn show_from_json(text: &str, origin: &str) -> Result<Show, ShowFileError> {
    let file: FileShow =
        serde_json::from_str(text).map_err(|e| explain_parse_error(text, origin, &e))?;
    let invalid = |field: String, message: String| ShowFileError::Invalid {
        path: origin.to_string(),
        field,
        message,
    };
    if file.format != FORMAT_NAME {
        return Err(invalid(
            "format".into(),
            format!("expected \"{FORMAT_NAME}\", found {}", quoted(&file.format)),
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
    if !(file.step.is_finite() && file.step >= MIN_STEP) {
        return Err(invalid(
            "step".into(),
            format!(
                "expected seconds per tick, at least {MIN_STEP}, found {}",
                num(file.step)
            ),
        ));
    }
    let limits = &file.limits;
    if !(limits.max_speed > 0.0 && limits.max_speed <= MAX_SPEED) {
        return Err(invalid(
            "limits.max_speed".into(),
            format!(
                "expected a speed in m/s above 0 and at most {MAX_SPEED}, found {}",
                num(limits.max_speed)
            ),
        ));
    }
    let (lo, hi) = SAFE_DISTANCE_RANGE;
    if !(limits.safe_distance >= lo && limits.safe_distance <= hi) {
        return Err(invalid(
            "limits.safe_distance".into(),
            format!(
                "expected a distance in metres from {lo} to {hi}, found {}",
                num(limits.safe_distance)
            ),
        ));
    }
    let mut drones = Vec::with_capacity(file.drones.len());
    let mut ids = rustc_hash::FxHashSet::default();
    for (i, d) in file.drones.iter().enumerate() {
        if !ids.insert(d.id.as_str()) {
            return Err(invalid(
                format!("drones[{i}].id"),
                format!("drone id {} is used twice", quoted(&d.id)),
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
                    "frames must be in order of time: t = {} comes after t = {}",
                    num(f.t),
                    num(file.frames[i - 1].t)
                ),
            ));
        }
        let mut pixels = Vec::with_capacity(f.pixels.len());
        for (j, p) in f.pixels.iter().enumerate() {
            let field = || format!("frames[{i}].pixels[{j}]");
            let position = finite_position(p[0], p[1], p[2]).ok_or_else(|| {
                let [x, y, z] = [p[0], p[1], p[2]].map(num);
                let message = format!("position ({x}, {y}, {z}) is not finite (or past ±3.4e38)");
                invalid(field(), message)
            })?;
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

/// Turns serde's error into one that names the field (for JSON of the wrong shape) or the line,
/// column and nearby text (for text that is not JSON), without repeating serde's location.
fn explain_parse_error(text: &str, origin: &str, e: &serde_json::Error) -> ShowFileError {
    use serde_json::error::Category;
    let path = origin.to_string();
    if text.trim().is_empty() {
        return ShowFileError::Syntax {
            path,
            line: 1,
            column: 1,
            message: "the file is empty; expected a swarmcade.show JSON object".into(),
        };
    }
    if e.classify() == Category::Data
        && let Ok(value) = serde_json::from_str::<serde_json::Value>(text)
        && let Err((field, message)) = check_shape(&value)
    {
        return ShowFileError::Invalid {
            path,
            field,
            message,
        };
    }
    // serde_json's message ends with " at line L column C", which the error says already.
    let full = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    // One line, whatever the file holds: serde quotes keys and strings unescaped.
    let mut message: String = full
        .strip_suffix(&suffix)
        .unwrap_or(&full)
        .chars()
        .flat_map(|c| match c.is_control() {
            true => c.escape_default().collect::<Vec<_>>(),
            false => vec![c],
        })
        .collect();
    match e.classify() {
        Category::Eof => message.push_str(": the file ends early (is it truncated?)"),
        Category::Syntax => {
            let near = nearby(text, e.line(), e.column());
            let token = at_error(text, e.line(), e.column()).trim_start();
            let lower = token.get(..4).unwrap_or(token).to_ascii_lowercase();
            if ["nan", "-nan", "inf", "-inf", "+inf"]
                .iter()
                .any(|w| lower.starts_with(w))
            {
                message.push_str(
                    ": NaN and Infinity are not JSON numbers; the format needs finite numbers",
                );
            }
            if !near.is_empty() {
                message.push_str(&format!(" (near `{near}`)"));
            }
        }
        _ => {}
    }
    ShowFileError::Syntax {
        path,
        line: e.line().max(1),
        // serde_json says column 0 for an error at a line's end (its newline).
        column: e.column().max(1),
        message,
    }
}

/// The text around line `line`, column `column` (1-based, in bytes, as serde_json counts) on
/// one line: up to ten characters before and ten from there on.
fn nearby(text: &str, line: usize, column: usize) -> String {
    let Some(row) = text.split('\n').nth(line.saturating_sub(1)) else {
        return String::new();
    };
    let boundary = |mut at: usize| {
        at = at.min(row.len());
        while !row.is_char_boundary(at) {
            at -= 1;
        }
        at
    };
    let at = boundary(column.saturating_sub(1));
    let from = boundary(at.saturating_sub(10));
    let to = boundary(at + 10);
    row[from..to]
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect::<String>()
        .trim()
        .to_string()
}

/// Text from line `line`, column `column` on (where serde_json stopped).
fn at_error(text: &str, line: usize, column: usize) -> &str {
    let row = text.split('\n').nth(line.saturating_sub(1)).unwrap_or("");
    let mut at = column.saturating_sub(1).min(row.len());
    while !row.is_char_boundary(at) {
        at -= 1;
    }
    &row[at..]
}

/// A string from the file, quoted and escaped, cut at 40 characters.
fn quoted(s: &str) -> String {
    match s.char_indices().nth(40) {
        Some((cut, _)) => format!("{:?}…", &s[..cut]),
        None => format!("{s:?}"),
    }
}

/// A number as people read it: plain when moderate, in exponent form when tiny or huge.
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e12).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

type Shape = Result<(), (String, String)>;

/// What a JSON value is, for "expected …, found …".
fn kind(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {}", quoted(s)),
        Value::Array(a) => format!("an array of {} values", a.len()),
        Value::Object(_) => "an object".into(),
    }
}

/// Checks the JSON value against the layout of a show file (types, required and unknown
/// fields), naming the first field that does not fit. Content rules (order of times, colour
/// ranges, …) are checked after parsing; this only explains why parsing failed.
fn check_shape(v: &serde_json::Value) -> Shape {
    let top = object(
        v,
        "",
        &["format", "version", "step", "limits", "drones", "frames"],
        &[],
    )?;
    string(&top["format"], "format")?;
    whole(&top["version"], "version", u32::MAX as u64)?;
    number(&top["step"], "step")?;
    let limits = object(
        &top["limits"],
        "limits",
        &["max_speed", "safe_distance"],
        &[],
    )?;
    number(&limits["max_speed"], "limits.max_speed")?;
    number(&limits["safe_distance"], "limits.safe_distance")?;
    for (i, d) in array(&top["drones"], "drones")?.iter().enumerate() {
        let field = format!("drones[{i}]");
        let d = object(d, &field, &["id", "path"], &["light"])?;
        string(&d["id"], &format!("{field}.id"))?;
        for (j, w) in array(&d["path"], &format!("{field}.path"))?
            .iter()
            .enumerate()
        {
            numbers(w, &format!("{field}.path[{j}]"), "[t, x, y, z]", 4)?;
        }
        if let Some(light) = d.get("light") {
            for (j, k) in array(light, &format!("{field}.light"))?.iter().enumerate() {
                numbers(k, &format!("{field}.light[{j}]"), "[t, r, g, b]", 4)?;
            }
        }
    }
    for (i, f) in array(&top["frames"], "frames")?.iter().enumerate() {
        let field = format!("frames[{i}]");
        let f = object(f, &field, &["tick", "t", "pixels"], &[])?;
        whole(&f["tick"], &format!("{field}.tick"), u64::MAX)?;
        number(&f["t"], &format!("{field}.t"))?;
        for (j, p) in array(&f["pixels"], &format!("{field}.pixels"))?
            .iter()
            .enumerate()
        {
            numbers(p, &format!("{field}.pixels[{j}]"), "[x, y, z, r, g, b]", 6)?;
        }
    }
    Ok(())
}

/// The JSON path of `key` in `parent`: `parent.key`, or `parent["key"]` for a key that is not
/// a plain name (empty, spaces, quotes, …).
fn join(parent: &str, key: &str) -> String {
    let plain = key
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && key.len() <= 40;
    match (plain, parent.is_empty()) {
        (true, true) => key.to_string(),
        (true, false) => format!("{parent}.{key}"),
        (false, _) => {
            let shown: String = key.chars().take(40).collect();
            format!("{parent}[{shown:?}]")
        }
    }
}

/// `v` as an object with every `required` key, no keys outside `required` and `optional`.
fn object<'a>(
    v: &'a serde_json::Value,
    field: &str,
    required: &[&str],
    optional: &[&str],
) -> Result<&'a serde_json::Map<String, serde_json::Value>, (String, String)> {
    let name = if field.is_empty() {
        "(the file)"
    } else {
        field
    };
    let Some(map) = v.as_object() else {
        return Err((
            name.into(),
            format!("expected an object, found {}", kind(v)),
        ));
    };
    let fields = || {
        required
            .iter()
            .chain(optional)
            .copied()
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Some(key) = map
        .keys()
        .find(|k| !required.contains(&k.as_str()) && !optional.contains(&k.as_str()))
    {
        return Err((
            join(field, key),
            format!("unknown field (expected only {})", fields()),
        ));
    }
    if let Some(key) = required.iter().find(|k| !map.contains_key(**k)) {
        return Err((join(field, key), "missing; it is required".into()));
    }
    Ok(map)
}

fn array<'a>(
    v: &'a serde_json::Value,
    field: &str,
) -> Result<&'a [serde_json::Value], (String, String)> {
    v.as_array().map(Vec::as_slice).ok_or_else(|| {
        (
            field.into(),
            format!("expected an array, found {}", kind(v)),
        )
    })
}

fn string(v: &serde_json::Value, field: &str) -> Shape {
    match v.is_string() {
        true => Ok(()),
        false => Err((
            field.into(),
            format!("expected a string, found {}", kind(v)),
        )),
    }
}

fn number(v: &serde_json::Value, field: &str) -> Shape {
    match v.is_number() {
        true => Ok(()),
        false => Err((
            field.into(),
            format!("expected a number, found {}", kind(v)),
        )),
    }
}

fn whole(v: &serde_json::Value, field: &str, max: u64) -> Shape {
    match v.as_u64() {
        Some(n) if n <= max => Ok(()),
        _ => Err((
            field.into(),
            format!("expected a whole number from 0 to {max}, found {}", kind(v)),
        )),
    }
}

/// `v` as an array of exactly `n` numbers, laid out as `layout`.
fn numbers(v: &serde_json::Value, field: &str, layout: &str, n: usize) -> Shape {
    let values = array(v, field).map_err(|(f, _)| {
        (
            f,
            format!("expected {layout} ({n} numbers), found {}", kind(v)),
        )
    })?;
    if values.len() != n {
        return Err((
            field.into(),
            format!(
                "expected {layout} ({n} numbers), found {} values",
                values.len()
            ),
        ));
    }
    for (k, x) in values.iter().enumerate() {
        number(x, &format!("{field}[{k}]"))?;
    }
    Ok(())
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
            format!(
                "t = {} must be after the previous waypoint's t = {}",
                num(t),
                num(previous)
            ),
        ),
        TrajectoryError::NotFinite { index } => (
            format!("drones[{i}].path[{index}]"),
            "time or position is not a finite number (or beyond ±3.4e38)".into(),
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
                    num(k[0]),
                    num(d.light[j - 1][0])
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
                "colour channel {} is not an integer from 0 to 255",
                num(v)
            ))
        }
    };
    Ok(Rgb([channel(r)?, channel(g)?, channel(b)?]))
}

/// Reads and validates a show file.
pub fn read_show(path: &Path) -> Result<Show, ShowFileError> {
    let origin = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| ShowFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let at = e.utf8_error().valid_up_to();
        let (line, column) = line_column(bytes, at);
        ShowFileError::Syntax {
            path: origin.clone(),
            line,
            column,
            message: "not UTF-8 text: a show file is JSON (is this a show file?)".into(),
        }
    })?;
    show_from_json(&text, &origin)
}

/// 1-based line and column of byte `at`.
fn line_column(bytes: &[u8], at: usize) -> (usize, usize) {
    let before = &bytes[..at.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    (line, before.len() - start + 1)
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
    std::fs::write(&tmp, bytes).map_err(|e| {
        // A write that failed half-way (disk full) must not leave its partial file behind.
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })?;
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

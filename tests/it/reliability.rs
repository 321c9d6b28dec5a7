//! Integration tests: reliability. Bad input everywhere input enters (command-line arguments,
//! input scripts, show files, PNG sprites) gives one clear error line naming the file, line or
//! field, a non-zero exit, no panic and no partial output file; impossible requests (too few
//! drones, too fine a canvas, too large a tree, too slow a swarm) are refused before anything
//! is planned, with the number that is wrong and a number that would work. The `fuzz` module
//! holds the proptest fuzzers (`PROPTEST_CASES` sets their case count; see
//! docs/reliability.md).

use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;
use swarmcade::controller::{Engine, EngineConfig, EngineError, InputScript, ScriptError};
use swarmcade::export::{ShowFileError, read_show, show_from_json, show_to_json, write_show};
use swarmcade::game::{CanvasConfig, Decision, Entity, Game, KeyBinding, Motion, Sprite, Tag};
use swarmcade::game::{SpriteError, World};
use swarmcade::model::{DroneTrack, Pixel, Rgb, Show, ShownFrame};
use swarmcade::motion::Limits;

// ---------------------------------------------------------------------------------------------
// Helpers

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "swarmcade-reliability-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary in `dir`.
fn swarmcade(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarmcade"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the swarmcade binary runs")
}

/// Asserts the command was refused the way every refusal must look: exit status 2, stderr one
/// line starting with `error:` that contains every one of `expected`, and no panic. Returns
/// the line.
#[track_caller]
fn refused(dir: &Path, args: &[&str], expected: &[&str]) -> String {
    let out = swarmcade(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "swarmcade {args:?}: exit status {:?}, stderr:\n{stderr}",
        out.status
    );
    assert!(!stderr.contains("panicked"), "swarmcade {args:?}: {stderr}");
    let line = stderr.trim_end();
    assert!(
        line.starts_with("error: ") && !line.contains('\n'),
        "swarmcade {args:?}: not one `error:` line:\n{stderr}"
    );
    for e in expected {
        assert!(
            line.contains(e),
            "swarmcade {args:?}: `{e}` missing from\n{line}"
        );
    }
    line.to_string()
}

/// Asserts clap refused the arguments: exit status 2, `error:` first, no panic. (Clap's usage
/// errors add a usage hint on further lines; that is clap's format, kept on purpose.)
#[track_caller]
fn refused_by_clap(dir: &Path, args: &[&str], expected: &str) {
    let out = swarmcade(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "swarmcade {args:?}: {stderr}");
    assert!(
        stderr.starts_with("error: "),
        "swarmcade {args:?}: {stderr}"
    );
    assert!(stderr.contains(expected), "swarmcade {args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "swarmcade {args:?}: {stderr}");
}

/// Names of the files in `dir`, sorted (hidden ones included: a `.NAME.partial` left behind
/// would show here).
fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A small clean show: drone 0 holds a red pixel for four ticks; drone 1, dark, flies past
/// behind it; drone 2 shows a green pixel from tick 2 on.
fn small_show() -> Show {
    let mut d0 = DroneTrack::default();
    d0.path.push(0.0, Vec3::new(0.0, 0.0, 10.0)).unwrap();
    d0.path.push(0.3, Vec3::new(0.0, 0.0, 10.0)).unwrap();
    d0.set_light(0.0, Rgb::new(255, 0, 0));
    let mut d1 = DroneTrack::default();
    d1.path.push(0.0, Vec3::new(-2.0, 3.0, 10.0)).unwrap();
    d1.path.push(0.3, Vec3::new(0.0, 3.0, 10.0)).unwrap();
    let mut d2 = DroneTrack::default();
    d2.path.push(0.0, Vec3::new(4.0, 0.0, 10.0)).unwrap();
    d2.set_light(0.2, Rgb::new(0, 255, 0));
    let red = Pixel::new(Vec3::new(0.0, 0.0, 10.0), Rgb::new(255, 0, 0));
    let green = Pixel::new(Vec3::new(4.0, 0.0, 10.0), Rgb::new(0, 255, 0));
    Show {
        step: 0.1,
        limits: Limits::default(),
        drones: vec![d0, d1, d2],
        frames: (0..4)
            .map(|k| ShownFrame {
                tick: k,
                t: k as f64 * 0.1,
                pixels: if k >= 2 { vec![red, green] } else { vec![red] },
            })
            .collect(),
    }
}

/// The small show as JSON, edited by `edit`.
fn edited(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&show_to_json(&small_show())).unwrap();
    edit(&mut v);
    serde_json::to_string(&v).unwrap()
}

// ---------------------------------------------------------------------------------------------
// `swarmcade check` and the show-file reader

#[test]
fn small_show_is_clean() {
    let dir = scratch("clean");
    write_show(&small_show(), &dir.join("ok.show")).unwrap();
    let out = swarmcade(&dir, &["check", "ok.show"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.trim_end().ends_with(')') && stdout.contains("verdict: OK"));
}

#[test]
fn check_refuses_bad_show_files_naming_the_file_and_field() {
    let dir = scratch("check");
    let write = |name: &str, text: &[u8]| std::fs::write(dir.join(name), text).unwrap();
    let good = show_to_json(&small_show());
    write("empty.show", b"");
    write("truncated.show", &good.as_bytes()[..good.len() / 2]);
    write("text.show", b"hello, world\n");
    write("binary.show", b"\x89PNG\r\n\x1a\n\xff\xfe");
    write("array.show", b"[1, 2, 3]");
    write(
        "format.show",
        good.replace("swarmcade.show", "skybrush").as_bytes(),
    );
    write(
        "version.show",
        good.replace("\"version\":1", "\"version\":9").as_bytes(),
    );
    write(
        "nan.show",
        good.replace("\"step\":0.1", "\"step\":NaN").as_bytes(),
    );
    write(
        "overflow.show",
        good.replace("\"step\":0.1", "\"step\":1e999").as_bytes(),
    );
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "negative-step",
            edited(|v| v["step"] = (-0.1).into()),
            vec!["step: ", "-0.1"],
        ),
        (
            "tiny-step",
            edited(|v| v["step"] = 1e-300.into()),
            vec!["step: ", "at least 0.001", "1e-300"],
        ),
        (
            "zero-speed",
            edited(|v| v["limits"]["max_speed"] = 0.into()),
            vec!["limits.max_speed: ", "found 0"],
        ),
        (
            "huge-speed",
            edited(|v| v["limits"]["max_speed"] = 1e12.into()),
            vec!["limits.max_speed: ", "at most 1000"],
        ),
        (
            "tiny-safe",
            edited(|v| v["limits"]["safe_distance"] = 1e-30.into()),
            vec!["limits.safe_distance: ", "0.01 to 100"],
        ),
        (
            "string-step",
            edited(|v| v["step"] = "0.1".into()),
            vec!["step: expected a number, found the string \"0.1\""],
        ),
        (
            "null-step",
            edited(|v| v["step"] = serde_json::Value::Null),
            vec!["step: expected a number, found null"],
        ),
        (
            "unknown-field",
            edited(|v| v["colour"] = 1.into()),
            vec!["colour: unknown field", "format, version"],
        ),
        (
            "unknown-nested",
            edited(|v| v["drones"][1]["speed"] = 1.into()),
            vec!["drones[1].speed: unknown field"],
        ),
        (
            "missing-field",
            edited(|v| {
                v.as_object_mut().unwrap().remove("drones");
            }),
            vec!["drones: missing"],
        ),
        (
            "missing-nested",
            edited(|v| {
                v["frames"][2].as_object_mut().unwrap().remove("t");
            }),
            vec!["frames[2].t: missing"],
        ),
        (
            "short-waypoint",
            edited(|v| v["drones"][0]["path"][1] = serde_json::json!([0.3, 1.0])),
            vec!["drones[0].path[1]: expected [t, x, y, z] (4 numbers), found 2 values"],
        ),
        (
            "string-in-pixel",
            edited(|v| v["frames"][1]["pixels"][0][4] = "red".into()),
            vec!["frames[1].pixels[0][4]: expected a number"],
        ),
        (
            "negative-tick",
            edited(|v| v["frames"][0]["tick"] = (-1).into()),
            vec!["frames[0].tick: expected a whole number"],
        ),
        (
            "fractional-version",
            edited(|v| v["version"] = 1.5.into()),
            vec!["version: expected a whole number"],
        ),
        (
            "duplicate-time",
            edited(|v| v["drones"][0]["path"][1][0] = 0.0.into()),
            vec!["drones[0].path[1]: ", "t = 0 must be after"],
        ),
        (
            "negative-time-step",
            edited(|v| v["drones"][1]["path"][1][0] = (-5.0).into()),
            vec!["drones[1].path[1]: ", "t = -5"],
        ),
        (
            "huge-position",
            edited(|v| v["drones"][1]["path"][0][1] = 1e300.into()),
            vec!["drones[1].path[0]: ", "not a finite number"],
        ),
        (
            "light-order",
            edited(|v| {
                v["drones"][0]["light"] = serde_json::json!([[0.2, 1, 1, 1], [0.1, 2, 2, 2]])
            }),
            vec!["drones[0].light[1]: ", "t = 0.1 must be after"],
        ),
        (
            "colour-256",
            edited(|v| v["frames"][0]["pixels"][0][3] = 256.into()),
            vec!["frames[0].pixels[0]: colour channel 256 is not an integer from 0 to 255"],
        ),
        (
            "colour-fraction",
            edited(|v| v["drones"][2]["light"][0][2] = 0.5.into()),
            vec!["drones[2].light[0]: colour channel 0.5"],
        ),
        (
            "duplicate-id",
            edited(|v| v["drones"][2]["id"] = "d0".into()),
            vec!["drones[2].id: drone id \"d0\" is used twice"],
        ),
        (
            "no-waypoints",
            edited(|v| v["drones"][1]["path"] = serde_json::json!([])),
            vec!["drones[1].path: a drone needs at least one waypoint"],
        ),
        (
            "frame-order",
            edited(|v| v["frames"][3]["t"] = 0.1.into()),
            vec!["frames[3].t: frames must be in order of time"],
        ),
    ];
    for (name, text, _) in &cases {
        write(&format!("{name}.show"), text.as_bytes());
    }
    refused(
        &dir,
        &["check", "no-such.show"],
        &["no-such.show: No such file"],
    );
    std::fs::create_dir_all(dir.join("folder.show")).unwrap();
    refused(
        &dir,
        &["check", "folder.show"],
        &["folder.show: Is a directory"],
    );
    refused(
        &dir,
        &["check", "empty.show"],
        &["empty.show: line 1, column 1: the file is empty"],
    );
    refused(
        &dir,
        &["check", "truncated.show"],
        &["truncated.show: line 1, column ", "truncated"],
    );
    refused(
        &dir,
        &["check", "text.show"],
        &["text.show: line 1, column 1: expected value", "near `hello"],
    );
    refused(
        &dir,
        &["check", "binary.show"],
        &["binary.show: line 1, column ", "not UTF-8"],
    );
    refused(
        &dir,
        &["check", "array.show"],
        &["array.show: (the file): expected an object"],
    );
    refused(
        &dir,
        &["check", "format.show"],
        &["format.show: format: expected \"swarmcade.show\", found \"skybrush\""],
    );
    refused(
        &dir,
        &["check", "version.show"],
        &["version.show: version: this build reads version 1, the file is version 9"],
    );
    refused(
        &dir,
        &["check", "nan.show"],
        &[
            "nan.show: line 1, column ",
            "NaN and Infinity are not JSON numbers",
        ],
    );
    refused(
        &dir,
        &["check", "overflow.show"],
        &[
            "overflow.show: line 1, column ",
            "number out of range",
            "1e999",
        ],
    );
    for (name, _, expected) in &cases {
        let file = format!("{name}.show");
        let mut want = vec![file.as_str()];
        want.extend(expected);
        refused(&dir, &["check", &file], &want);
    }
}

#[test]
fn check_exits_1_on_a_breach_and_2_on_an_unreadable_file() {
    let dir = scratch("breach");
    let mut show = small_show();
    // Drone 1 flies through drone 0.
    show.drones[1] = {
        let mut d = DroneTrack::default();
        d.path.push(0.0, Vec3::new(-0.5, 0.0, 10.0)).unwrap();
        d.path.push(0.3, Vec3::new(0.5, 0.0, 10.0)).unwrap();
        d
    };
    write_show(&show, &dir.join("breach.show")).unwrap();
    let out = swarmcade(&dir, &["check", "breach.show"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("separation: d0 and d1"), "{stdout}");
    assert!(out.stderr.is_empty());
}

#[test]
fn the_library_reader_names_origin_and_field() {
    let err = show_from_json(
        &edited(|v| v["limits"]["safe_distance"] = (-1.5).into()),
        "in.show",
    )
    .unwrap_err();
    assert!(
        matches!(&err, ShowFileError::Invalid { field, .. } if field == "limits.safe_distance")
    );
    assert_eq!(
        err.to_string(),
        "in.show: limits.safe_distance: expected a distance in metres from 0.01 to 100, found -1.5"
    );
    let err = read_show(Path::new("/no/such/dir/x.show")).unwrap_err();
    assert!(matches!(err, ShowFileError::Io { .. }));
    assert!(err.to_string().starts_with("/no/such/dir/x.show: "));
}

// ---------------------------------------------------------------------------------------------
// `swarmcade run`, `sequence`, `tree`, `export`: arguments, input scripts and outputs

#[test]
fn run_refuses_bad_arguments_up_front() {
    let dir = scratch("run-args");
    refused(&dir, &["run", "pong"], &["no game called `pong`", "shapes"]);
    refused(
        &dir,
        &["run", "shapes", "--drones", "0"],
        &["0 drones", "pixels", "--drones "],
    );
    refused(
        &dir,
        &["run", "shapes", "--drones", "5"],
        &["5 drones", "pixels", "--drones "],
    );
    refused(
        &dir,
        &["run", "shapes", "--ratio", "0.5"],
        &["--ratio 0.5", "at least 1"],
    );
    refused(&dir, &["run", "shapes", "--ratio", "NaN"], &["--ratio NaN"]);
    refused(
        &dir,
        &["run", "shapes", "--buffer", "0"],
        &["--buffer 0", "at least 1"],
    );
    refused(
        &dir,
        &["run", "shapes", "--buffer", "60", "--tree-limit", "100"],
        &["frame tree", "limit of 100", "--buffer "],
    );
    refused_by_clap(&dir, &["run", "shapes", "--drones", "-3"], "'-3'");
    refused_by_clap(
        &dir,
        &["run", "shapes", "--drones", "many"],
        "invalid value 'many' for '--drones <DRONES>'",
    );
    refused_by_clap(
        &dir,
        &["run", "shapes", "--ticks", "1e3"],
        "invalid value '1e3' for '--ticks <TICKS>'",
    );
    refused_by_clap(&dir, &["run"], "<GAME>");
    refused_by_clap(&dir, &["fly"], "unrecognized subcommand 'fly'");
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
}

#[test]
fn run_with_zero_ticks_is_fine() {
    let dir = scratch("run-zero");
    let out = swarmcade(&dir, &["run", "shapes", "--ticks", "0"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn run_refuses_bad_input_scripts_naming_the_line() {
    let dir = scratch("run-inputs");
    let write = |name: &str, text: &[u8]| std::fs::write(dir.join(name), text).unwrap();
    write("letters.txt", b"10 fire\nabc fire\n");
    write("alone.txt", b"# a comment\n7\n");
    write("order.txt", b"5 fire\n3 fire\n");
    write("negative.txt", b"-5 fire\n");
    write("huge.txt", b"99999999999999999999999 fire\n");
    write(
        "unknown.txt",
        b"# fire twice, then jump\n10 fire\n\n20 fire\n30 jump\n",
    );
    write("binary.txt", b"10 fire\n\xff\xfe\n");
    refused(
        &dir,
        &["run", "shapes", "--inputs", "missing.txt"],
        &["missing.txt: No such file"],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "."],
        &[".: Is a directory"],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "letters.txt"],
        &["letters.txt:2: `abc` is not a tick number", "`TICK OPTION`"],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "alone.txt"],
        &["alone.txt:2: `7` has no option after the tick"],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "order.txt"],
        &["order.txt:2: tick 3 comes after tick 5"],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "negative.txt"],
        &["negative.txt:1: `-5` is not a tick number"],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "huge.txt"],
        &["huge.txt:1: tick 99999999999999999999999 is too large"],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "unknown.txt"],
        &[
            "unknown.txt:5: `jump` is not an option of this game (options: ",
            "fire",
        ],
    );
    refused(
        &dir,
        &["run", "shapes", "--inputs", "binary.txt"],
        &["binary.txt: line 2 is not UTF-8"],
    );
}

#[test]
fn failed_exports_leave_no_file_behind() {
    let dir = scratch("exports");
    std::fs::write(dir.join("plain"), b"a file, not a folder").unwrap();
    std::fs::create_dir_all(dir.join("folder")).unwrap();
    let run = ["run", "shapes", "--ticks", "3", "--export"];
    let with = |out: &'static str| [&run[..], &[out]].concat();
    refused(
        &dir,
        &with("missing/x.show"),
        &["--export missing/x.show: the folder missing does not exist"],
    );
    refused(
        &dir,
        &with("plain/x.show"),
        &["--export plain/x.show: plain is a file, not a folder"],
    );
    refused(&dir, &with("folder"), &["folder: Is a directory"]);
    // Videos and screenshots name the missing folder (not a temporary file), before any work;
    // a wrong game name is said first, display or not. (A build without the renderer refuses
    // all three commands outright.)
    if cfg!(feature = "render") {
        refused(
            &dir,
            &[
                "record",
                "shapes",
                "--seconds",
                "1",
                "--out",
                "missing/x.mp4",
            ],
            &["--out missing/x.mp4: the folder missing does not exist"],
        );
        refused(
            &dir,
            &[
                "screenshot",
                "shapes",
                "--tick",
                "1",
                "--out",
                "missing/x.png",
            ],
            &["--out missing/x.png: the folder missing does not exist"],
        );
        refused(
            &dir,
            &["play", "nosuchgame"],
            &["no game called `nosuchgame` (games: shapes, invaders"],
        );
    }
    refused(
        &dir,
        &[
            "sequence",
            "--drones",
            "60",
            "--ticks",
            "3",
            "--export",
            "missing/s.show",
        ],
        &["missing/s.show"],
    );
    refused(
        &dir,
        &[
            "tree",
            "--drones",
            "60",
            "--depth",
            "2",
            "--export",
            "missing/t.show",
        ],
        &["missing/t.show"],
    );
    assert_eq!(files_in(&dir), ["folder", "plain"]);
    assert!(files_in(&dir.join("folder")).is_empty());
}

#[test]
fn export_refuses_bad_shows_and_outputs() {
    let dir = scratch("export");
    write_show(&small_show(), &dir.join("ok.show")).unwrap();
    std::fs::write(dir.join("bad.show"), edited(|v| v["step"] = 0.into())).unwrap();
    std::fs::write(dir.join("plain"), b"x").unwrap();
    let before = files_in(&dir);
    refused(
        &dir,
        &[
            "export",
            "missing.show",
            "--format",
            "skyc",
            "--out",
            "o.skyc",
        ],
        &["missing.show: No such file"],
    );
    refused(
        &dir,
        &["export", "bad.show", "--format", "skyc", "--out", "o.skyc"],
        &["bad.show: step: "],
    );
    refused(
        &dir,
        &[
            "export",
            "ok.show",
            "--format",
            "csv",
            "--out",
            "missing/o.zip",
        ],
        &["missing/o.zip: No such file"],
    );
    refused(
        &dir,
        &[
            "export",
            "ok.show",
            "--format",
            "skyc",
            "--out",
            "plain/o.skyc",
        ],
        &["plain/o.skyc: Not a directory"],
    );
    refused(
        &dir,
        &[
            "export",
            "ok.show",
            "--format",
            "csv",
            "--out",
            "o.zip",
            "--sample-rate",
            "0",
        ],
        &["sample rate = 0", "0.1 to 1000"],
    );
    refused(
        &dir,
        &[
            "export",
            "ok.show",
            "--format",
            "csv",
            "--out",
            "o.zip",
            "--sample-rate",
            "NaN",
        ],
        &["sample rate = NaN"],
    );
    refused_by_clap(
        &dir,
        &["export", "ok.show", "--format", "kml", "--out", "o.kml"],
        "[possible values: skyc, csv]",
    );
    assert_eq!(files_in(&dir), before);
}

#[test]
fn sequence_and_tree_refuse_silly_numbers() {
    let dir = scratch("silly");
    refused(
        &dir,
        &["sequence", "--drones", "0"],
        &["0 drones", "--drones "],
    );
    refused(
        &dir,
        &["sequence", "--drones", "1"],
        &["1 drones", "--drones "],
    );
    refused(&dir, &["sequence", "--ratio", "0.5"], &["--ratio 0.5"]);
    refused(
        &dir,
        &["tree", "--options", "0"],
        &["--options 0", "1 to 6"],
    );
    refused(
        &dir,
        &["tree", "--options", "7"],
        &["--options 7", "1 to 6"],
    );
    refused(&dir, &["tree", "--drones", "1"], &["1 drones", "--drones "]);
    refused(
        &dir,
        &["tree", "--drones", "60", "--depth", "200"],
        &["frame tree", "over the limit of 4000"],
    );
    refused_by_clap(&dir, &["tree", "--depth", "-1"], "'-1'");
}

/// The tree limit's suggestion must be a buffer depth that fits (today it repeats the depth
/// asked for; see docs/reliability.md, "Open problems").
#[test]
fn tree_limit_suggests_a_depth_that_fits() {
    let dir = scratch("tree-suggest");
    let line = refused(
        &dir,
        &["run", "shapes", "--buffer", "60", "--tree-limit", "100"],
        &["--buffer "],
    );
    let suggested: String = line
        .rsplit("--buffer ")
        .next()
        .unwrap()
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    let suggested: u32 = suggested.parse().unwrap();
    assert!(suggested < 60, "{line}");
    let out = swarmcade(
        &dir,
        &[
            "run",
            "shapes",
            "--ticks",
            "2",
            "--tree-limit",
            "100",
            "--buffer",
            &suggested.to_string(),
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Arguments that today panic, abort or get past the checks (see docs/reliability.md, "Open
/// problems"); each must become one `error:` line.
#[test]
fn arguments_that_should_be_refused_up_front() {
    let dir = scratch("open-args");
    refused(
        &dir,
        &["run", "shapes", "--ticks", "1", "--budget-ms", "1e300"],
        &["--budget-ms"],
    );
    refused(
        &dir,
        &["run", "shapes", "--ticks", "1", "--ratio", "1e12"],
        &["--ratio"],
    );
    refused(
        &dir,
        &["tree", "--drones", "60", "--decide-every", "0"],
        &["--decide-every 0"],
    );
    refused(
        &dir,
        &["tree", "--drones", "60", "--depth", "2", "--branch", "9"],
        &["--branch"],
    );
}

// ---------------------------------------------------------------------------------------------
// Impossible requests, through the library: refused up front with the numbers

/// A tiny game: a 2×2 block that moves `speed` cells per tick to the right, with a two-way
/// decision every `decide_every` ticks (0: none).
struct Block {
    speed: f32,
    decide_every: u64,
}

impl Game for Block {
    fn name(&self) -> &'static str {
        "block"
    }
    fn title(&self) -> &'static str {
        "Block"
    }
    fn description(&self) -> &'static str {
        "a block that slides"
    }
    fn canvas_size(&self) -> (u32, u32) {
        (40, 8)
    }
    fn default_drones(&self) -> usize {
        12
    }
    fn init(&self, world: &mut World) {
        let sprite = Arc::new(Sprite::rect(2, 2, Rgb::new(255, 200, 0)));
        let mut block = Entity::new(Tag::Player, Vec2::new(2.0, 3.0), sprite, Motion::Tracked);
        block.velocity = Vec2::new(self.speed, 0.0);
        world.spawn(block);
    }
    fn decision(&self, world: &World) -> Option<Decision> {
        (self.decide_every > 0 && world.tick.is_multiple_of(self.decide_every)).then(|| Decision {
            options: vec!["on", "off"],
            default: 0,
        })
    }
    fn update(&self, _world: &mut World, _chosen: Option<&'static str>) {}
    fn key_bindings(&self) -> Vec<KeyBinding> {
        Vec::new()
    }
}

fn block(speed: f32, decide_every: u64) -> Arc<dyn Game> {
    Arc::new(Block {
        speed,
        decide_every,
    })
}

fn config(drones: usize) -> EngineConfig {
    EngineConfig {
        drones,
        buffer_depth: 4,
        lead_in_ticks: 2,
        ..EngineConfig::default()
    }
}

#[test]
fn too_few_drones_says_how_many_would_do() {
    let err = Engine::new(block(0.1, 0), config(3))
        .err()
        .expect("3 drones for 4 pixels");
    let EngineError::TooFewDrones {
        drones,
        pixels,
        suggested,
    } = err
    else {
        panic!("unexpected {err}");
    };
    assert_eq!((drones, pixels), (3, 4));
    assert!(suggested >= pixels);
    let message = err_text(Engine::new(block(0.1, 0), config(3)));
    assert!(
        message.contains("3 drones") && message.contains("4 pixels"),
        "{message}"
    );
    assert!(
        message.contains(&format!("--drones {suggested}")),
        "{message}"
    );
    Engine::new(block(0.1, 0), config(suggested)).expect("the suggested count works");
}

#[test]
fn spacing_under_the_safe_distance_is_refused() {
    let limits = Limits::default();
    let canvas = CanvasConfig {
        spacing: 1.0,
        ..CanvasConfig::for_limits(&limits)
    };
    let cfg = EngineConfig {
        canvas: Some(canvas),
        ..config(12)
    };
    match Engine::new(block(0.1, 0), cfg.clone()) {
        Err(EngineError::SpacingTooSmall { spacing, safe, .. }) => {
            assert_eq!((spacing, safe), (1.0, 1.5));
        }
        other => panic!("unexpected {:?}", other.err()),
    }
    let message = err_text(Engine::new(block(0.1, 0), cfg.clone()));
    assert!(
        message.contains("1.00 m") && message.contains("1.50 m"),
        "{message}"
    );
    let at_safe = EngineConfig {
        canvas: Some(CanvasConfig {
            spacing: 1.5,
            ..canvas
        }),
        ..cfg
    };
    assert!(!matches!(
        Engine::new(block(0.1, 0), at_safe),
        Err(EngineError::SpacingTooSmall { .. })
    ));
}

#[test]
fn a_tree_past_its_limit_is_refused() {
    let cfg = EngineConfig {
        buffer_depth: 12,
        tree_limit: 40,
        ..config(12)
    };
    let err = Engine::new(block(0.1, 1), cfg)
        .err()
        .expect("a binary tree 10 deep");
    let EngineError::TreeTooLarge {
        frames,
        limit,
        depth,
        suggested_depth,
    } = err
    else {
        panic!("unexpected {err}");
    };
    assert_eq!((limit, depth), (40, 12));
    assert!(
        frames > 0 && suggested_depth <= depth,
        "{frames} {suggested_depth}"
    );
    assert!(err_text_of(&err).contains("limit of 40"));
}

/// The suggested depth must fit (today it does not always; see "Open problems").
#[test]
fn a_tree_past_its_limit_suggests_a_depth_that_fits() {
    let cfg = EngineConfig {
        buffer_depth: 12,
        tree_limit: 40,
        ..config(12)
    };
    let Err(EngineError::TreeTooLarge {
        frames,
        limit,
        suggested_depth,
        ..
    }) = Engine::new(block(0.1, 1), cfg.clone())
    else {
        panic!("expected TreeTooLarge");
    };
    assert!(
        frames > limit,
        "{frames} frames reported for a limit of {limit}"
    );
    let fits = EngineConfig {
        buffer_depth: suggested_depth,
        ..cfg
    };
    Engine::new(block(0.1, 1), fits).expect("the suggested depth fits");
}

#[test]
fn a_speed_limit_too_low_for_a_tracked_sprite_says_what_would_do() {
    // The block moves 0.3 cells (0.64 m) a tick; at 1 m/s a drone flies 0.1 m a tick.
    let slow = EngineConfig {
        limits: Limits {
            max_speed: 1.0,
            ..Limits::default()
        },
        ..config(12)
    };
    let err = Engine::new(block(0.3, 0), slow.clone())
        .err()
        .expect("too slow");
    let EngineError::TooSlowForSprites {
        distance,
        reach,
        needed,
    } = err
    else {
        panic!("unexpected {err}");
    };
    assert!(
        (reach - 0.1).abs() < 1e-4 && distance > reach,
        "{distance} {reach}"
    );
    assert!((needed - distance / 0.1).abs() < 1e-3, "{needed}");
    let message = err_text_of(&err);
    assert!(message.contains(&format!("{needed:.1} m/s")), "{message}");
    let fast_enough = EngineConfig {
        limits: Limits {
            max_speed: (needed * 10.0).ceil() / 10.0 + 0.1,
            ..Limits::default()
        },
        ..slow
    };
    Engine::new(block(0.3, 0), fast_enough).expect("the suggested speed works");
}

fn err_text(r: Result<Engine, EngineError>) -> String {
    err_text_of(&r.err().expect("an error"))
}

/// The error and its causes on one line, as `main` prints them.
fn err_text_of(e: &EngineError) -> String {
    let mut text = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        text.push_str(&format!(": {s}"));
        source = s.source();
    }
    text
}

// ---------------------------------------------------------------------------------------------
// PNG sprites and scripts through the library

#[test]
fn bad_png_sprites_name_the_file() {
    let dir = scratch("sprites");
    let expect = |name: &str, bytes: &[u8], what: &str| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = Sprite::from_png(&path).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains(path.to_str().unwrap()) && text.contains(what),
            "{text}"
        );
        assert!(!text.contains('\n'), "{text}");
        err
    };
    expect("empty.png", b"", "not a readable PNG");
    expect("text.png", b"hello", "not a readable PNG");
    let mut png = Vec::new();
    image::RgbaImage::new(4, 4)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    expect("truncated.png", &png[..png.len() / 2], "not a readable PNG");
    // A header that claims 100 000 × 100 000 pixels is refused before decoding anything.
    let mut huge = png.clone();
    huge[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    huge[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = crc32(&huge[12..29]);
    huge[29..33].copy_from_slice(&crc.to_be_bytes());
    let err = expect(
        "huge.png",
        &huge,
        "100000×100000 pixels; sprites may be at most 64×64",
    );
    assert!(matches!(err, SpriteError::TooLarge { .. }));
    let missing = Sprite::from_png(&dir.join("missing.png")).unwrap_err();
    assert!(matches!(missing, SpriteError::Io { .. }), "{missing}");
}

/// CRC-32 (ISO-HDLC), for forging a PNG header.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn script_errors_are_typed() {
    let e = InputScript::parse("1 a\n\n# x\nfoo bar\n", "s.txt").unwrap_err();
    assert!(matches!(e, ScriptError::Syntax { line: 4, .. }), "{e}");
    let s = InputScript::parse("1 a\n\n# x\n2 b\n", "s.txt").unwrap();
    let e = s.check_options(&["a"], "s.txt").unwrap_err();
    assert!(
        matches!(e, ScriptError::UnknownOption { line: 4, .. }),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// Fuzzers

/// Proptest fuzzers: whatever the input, the parsers and `Frame::new` give `Ok` or a typed
/// error, never a panic, and errors say where. Case counts are small so CI stays fast; set
/// `PROPTEST_CASES` for a longer run.
mod fuzz {
    use super::*;
    use proptest::prelude::*;
    use swarmcade::model::{Frame, FrameError};

    /// `PROPTEST_CASES` when set, else `default`.
    fn cases(default: u32) -> ProptestConfig {
        let cases = std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default);
        ProptestConfig {
            cases,
            failure_persistence: None,
            ..ProptestConfig::default()
        }
    }

    /// Checks one reader result: an error is one line naming the origin and a line or a
    /// field; a show that was accepted writes out and reads back.
    fn judge(result: Result<Show, ShowFileError>) -> Result<(), TestCaseError> {
        match result {
            Ok(show) => {
                let again = show_from_json(&show_to_json(&show), "again");
                prop_assert!(
                    again.is_ok(),
                    "accepted, written, refused: {}",
                    again.unwrap_err()
                );
            }
            Err(e) => {
                let text = e.to_string();
                prop_assert!(!text.contains('\n'), "{}", text);
                prop_assert!(text.starts_with("fuzz.show: "), "{}", text);
                match &e {
                    ShowFileError::Syntax { line, column, .. } => {
                        prop_assert!(*line >= 1 && *column >= 1, "{}", text);
                        let at = format!("line {line}, column {column}: ");
                        prop_assert!(text.contains(&at), "{}", text);
                    }
                    ShowFileError::Invalid { field, message, .. } => {
                        prop_assert!(!field.is_empty() && !message.is_empty(), "{}", text);
                    }
                    other => prop_assert!(false, "unexpected {other:?}"),
                }
            }
        }
        Ok(())
    }

    /// Tokens a mutation may put in place of a number.
    const ODD_NUMBERS: &[&str] = &[
        "NaN",
        "-Infinity",
        "-1",
        "0",
        "-0",
        "1e308",
        "1e999",
        "-1e-300",
        "18446744073709551616",
        "4294967296",
        "256",
        "1.5",
        "\"7\"",
        "null",
        "true",
        "[]",
        "{}",
        "[1,2]",
        "0.0000001",
    ];

    #[derive(Debug, Clone)]
    enum Mutation {
        /// Replace the byte at (position mod length) with this printable character.
        Flip(usize, char),
        /// Cut the text at (position mod length).
        Truncate(usize),
        /// Delete up to n bytes at (position mod length).
        Delete(usize, usize),
        /// Insert a character at (position mod length).
        Insert(usize, char),
        /// Replace the k-th number in the text with an odd token.
        Number(usize, usize),
        /// Remove the k-th object key (counting depth-first).
        DropKey(usize),
    }

    fn mutation() -> impl Strategy<Value = Mutation> {
        let c =
            prop::sample::select(&b"{}[],:\"0123456789.-eE nultrfaNI\\x"[..]).prop_map(char::from);
        prop_oneof![
            (any::<usize>(), c.clone()).prop_map(|(p, c)| Mutation::Flip(p, c)),
            any::<usize>().prop_map(Mutation::Truncate),
            (any::<usize>(), 1usize..20).prop_map(|(p, n)| Mutation::Delete(p, n)),
            (any::<usize>(), c).prop_map(|(p, c)| Mutation::Insert(p, c)),
            (any::<usize>(), 0..ODD_NUMBERS.len()).prop_map(|(k, t)| Mutation::Number(k, t)),
            any::<usize>().prop_map(Mutation::DropKey),
        ]
    }

    fn apply(text: &str, m: &Mutation) -> String {
        let mut bytes = text.as_bytes().to_vec();
        let at = |p: usize, len: usize| if len == 0 { 0 } else { p % len };
        match *m {
            Mutation::Flip(p, c) if !bytes.is_empty() => {
                let i = at(p, bytes.len());
                bytes[i] = c as u8;
            }
            Mutation::Truncate(p) => bytes.truncate(at(p, bytes.len() + 1)),
            Mutation::Delete(p, n) if !bytes.is_empty() => {
                let i = at(p, bytes.len());
                bytes.drain(i..(i + n).min(bytes.len()));
            }
            Mutation::Insert(p, c) => {
                let i = at(p, bytes.len() + 1);
                bytes.insert(i, c as u8);
            }
            Mutation::Number(k, t) => {
                let spans = number_spans(&bytes);
                if !spans.is_empty() {
                    let (a, b) = spans[k % spans.len()];
                    bytes.splice(a..b, ODD_NUMBERS[t].bytes());
                }
            }
            Mutation::DropKey(k) => {
                if let Ok(mut v) = serde_json::from_slice::<serde_json::Value>(&bytes) {
                    let mut n = 0;
                    let count = key_count(&v).max(1);
                    drop_key(&mut v, k % count, &mut n);
                    bytes = serde_json::to_vec(&v).unwrap();
                }
            }
            _ => {}
        }
        // Mutations only write ASCII over ASCII, so the text stays UTF-8.
        String::from_utf8(bytes).expect("ASCII edits keep UTF-8")
    }

    /// Byte ranges of the number literals in JSON text (outside strings).
    fn number_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
        let mut spans = Vec::new();
        let (mut i, mut in_string) = (0, false);
        while i < bytes.len() {
            let b = bytes[i];
            if in_string {
                if b == b'\\' {
                    i += 1;
                } else if b == b'"' {
                    in_string = false;
                }
                i += 1;
            } else if b == b'"' {
                in_string = true;
                i += 1;
            } else if b == b'-' || b.is_ascii_digit() {
                let start = i;
                while i < bytes.len() && (bytes[i].is_ascii_digit() || b".eE+-".contains(&bytes[i]))
                {
                    i += 1;
                }
                spans.push((start, i));
            } else {
                i += 1;
            }
        }
        spans
    }

    fn key_count(v: &serde_json::Value) -> usize {
        match v {
            serde_json::Value::Object(m) => m.len() + m.values().map(key_count).sum::<usize>(),
            serde_json::Value::Array(a) => a.iter().map(key_count).sum(),
            _ => 0,
        }
    }

    fn drop_key(v: &mut serde_json::Value, k: usize, n: &mut usize) -> bool {
        match v {
            serde_json::Value::Object(m) => {
                let keys: Vec<String> = m.keys().cloned().collect();
                for key in keys {
                    if *n == k {
                        m.remove(&key);
                        return true;
                    }
                    *n += 1;
                    if drop_key(m.get_mut(&key).unwrap(), k, n) {
                        return true;
                    }
                }
                false
            }
            serde_json::Value::Array(a) => a.iter_mut().any(|x| drop_key(x, k, n)),
            _ => false,
        }
    }

    /// Coordinates a fuzzed pixel may get.
    const ODD_COORDINATES: &[f32] = &[f32::NAN, f32::INFINITY, -f32::INFINITY, 3e38, -3e38, 1e-30];

    /// A scratch file for this test thread (tests run in parallel).
    fn fuzz_file(extension: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("swarmcade-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let thread = format!("{:?}", std::thread::current().id()).replace(['(', ')'], "");
        dir.join(format!("{thread}.{extension}"))
    }

    proptest! {
        #![proptest_config(cases(256))]

        /// Random bytes (as lossy text) are refused with a located error, never a panic.
        #[test]
        fn show_reader_survives_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
            judge(show_from_json(&String::from_utf8_lossy(&bytes), "fuzz.show"))?;
        }

        /// A valid show file with a few random edits: flipped, inserted or deleted characters,
        /// a cut, numbers swapped for NaN, huge, negative or mistyped values, dropped fields.
        #[test]
        fn show_reader_survives_mutated_show_files(
            mutations in prop::collection::vec(mutation(), 1..4),
        ) {
            let mut text = show_to_json(&small_show());
            for m in &mutations {
                text = apply(&text, m);
            }
            judge(show_from_json(&text, "fuzz.show"))?;
        }

        /// The same through the file reader (invalid UTF-8 included).
        #[test]
        fn show_file_reader_survives_byte_edits(
            edits in prop::collection::vec((any::<usize>(), any::<u8>()), 1..4),
        ) {
            let mut bytes = show_to_json(&small_show()).into_bytes();
            for (p, b) in edits {
                let i = p % bytes.len();
                bytes[i] = b;
            }
            let path = fuzz_file("show");
            std::fs::write(&path, &bytes).unwrap();
            let result = read_show(&path);
            let shown = path.display().to_string();
            match &result {
                Err(e) => {
                    let text = e.to_string();
                    let named = text.starts_with(&format!("{shown}: "));
                    prop_assert!(named && !text.contains('\n'), "{}", text);
                }
                Ok(show) => prop_assert!(show_from_json(&show_to_json(show), "again").is_ok()),
            }
        }

        /// Random scripts: `Ok` with non-decreasing ticks, or an error naming `origin:line`.
        #[test]
        fn script_parser_survives_random_scripts(
            lines in prop::collection::vec(
                prop_oneof![
                    (0u64..100, "[a-z]{1,6}").prop_map(|(t, o)| format!("{t} {o}")),
                    "[ -~\t]{0,16}",
                    any::<u64>().prop_map(|t| format!("{t}\tfire # c")),
                    Just("#".to_string()),
                    Just("-1 fire".to_string()),
                    Just("\u{feff}5 fire".to_string()),
                ],
                0..12,
            ),
            crlf in any::<bool>(),
        ) {
            let text = lines.join(if crlf { "\r\n" } else { "\n" });
            match InputScript::parse(&text, "fuzz.txt") {
                Ok(script) => {
                    prop_assert!(script.presses.windows(2).all(|w| w[0].0 <= w[1].0));
                    for (_, option) in &script.presses {
                        prop_assert!(!option.is_empty() && !option.contains('#'), "{:?}", option);
                        prop_assert_eq!(option.trim(), option.as_str());
                    }
                    // Pressing an option the script never names is reported on a real line.
                    if let Err(e) = script.check_options(&["zzzzzzz"], "fuzz.txt") {
                        let ScriptError::UnknownOption { line, .. } = e else {
                            return Err(TestCaseError::fail(format!("unexpected {e}")));
                        };
                        prop_assert!(line >= 1 && line <= lines.len());
                    }
                }
                Err(e) => {
                    let text = e.to_string();
                    prop_assert!(text.starts_with("fuzz.txt:"), "{}", text);
                    let ScriptError::Syntax { line, .. } = e else {
                        return Err(TestCaseError::fail(format!("unexpected {text}")));
                    };
                    prop_assert!(line >= 1 && line <= lines.len(), "{}", text);
                }
            }
        }

        /// Random pixel sets: `Frame::new` is `Ok` exactly when every position is finite and
        /// every pair is at least the safe distance apart, and the error names a real pair.
        #[test]
        fn frame_new_agrees_with_brute_force(
            cells in prop::collection::vec((-6i32..6, -3i32..3, -6i32..6, 0u8..4), 0..40),
            spacing in prop_oneof![Just(1.5f32), Just(2.12), 0.5f32..3.0],
            safe in prop_oneof![Just(1.5f32), 0.1f32..3.0],
            odd in prop::option::of((0usize..40, prop::sample::select(ODD_COORDINATES))),
        ) {
            let mut pixels: Vec<Pixel> = cells
                .iter()
                .map(|&(x, y, z, jitter)| {
                    let p = Vec3::new(x as f32, y as f32, z as f32) * spacing
                        + Vec3::splat(jitter as f32 * 0.11);
                    Pixel::new(p, Rgb::WHITE)
                })
                .collect();
            if let Some((i, v)) = odd && !pixels.is_empty() {
                let i = i % pixels.len();
                pixels[i].position.x = v;
            }
            let result = Frame::new(pixels.clone(), safe);
            let finite = pixels.iter().all(|p| p.position.is_finite());
            let close = (0..pixels.len()).any(|i| {
                (0..i).any(|j| pixels[i].position.distance(pixels[j].position) < safe)
            });
            match result {
                Ok(frame) => {
                    prop_assert!(finite && !close);
                    prop_assert_eq!(frame.pixels(), &pixels[..]);
                }
                Err(FrameError::NotFinite { index, .. }) => {
                    prop_assert!(!pixels[index].position.is_finite());
                }
                Err(FrameError::TooClose { first, second, distance, .. }) => {
                    prop_assert!(finite && first != second);
                    let d = pixels[first].position.distance(pixels[second].position);
                    prop_assert!(d < safe && (d - distance).abs() < 1e-5);
                }
                Err(other) => prop_assert!(false, "unexpected {other:?}"),
            }
        }

        /// Random and damaged PNG bytes: a sprite or a typed error naming the file.
        #[test]
        fn png_loader_survives_damaged_images(
            edits in prop::collection::vec((any::<usize>(), any::<u8>()), 0..4),
            cut in prop::option::of(any::<usize>()),
            side in 1u32..8,
        ) {
            let mut img = image::RgbaImage::new(side, side);
            img.put_pixel(0, 0, image::Rgba([255, 0, 0, 255]));
            let mut png = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
            for (p, b) in edits {
                let i = p % png.len();
                png[i] = b;
            }
            if let Some(c) = cut {
                png.truncate(c % (png.len() + 1));
            }
            let path = fuzz_file("png");
            std::fs::write(&path, &png).unwrap();
            match Sprite::from_png(&path) {
                Ok(sprite) => {
                    let (w, h) = sprite.size();
                    prop_assert!(w <= Sprite::MAX_SIDE as i32 && h <= Sprite::MAX_SIDE as i32);
                }
                Err(e) => {
                    let text = e.to_string();
                    prop_assert!(text.contains(&path.display().to_string()), "{}", text);
                }
            }
        }
    }
}

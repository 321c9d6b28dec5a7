//! The starter crate (`templates/new-game`), copied out of the repository as a new author
//! would copy it, its swarmcade path pointed at this checkout: it builds, its own `cargo test`
//! (a screenshot test) passes, and its binary serves its game through swarmcade's command line
//! — `games`, `run --export`, `check`, `screenshot`, `record`.
//!
//! It shares this checkout's target folder (`CARGO_TARGET_DIR`), so only the starter itself is
//! compiled, not swarmcade and its dependencies again.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name();
        if name == "target" {
            continue;
        }
        let path = entry.path();
        if path.is_dir() {
            copy_dir(&path, &to.join(&name));
        } else {
            std::fs::copy(&path, to.join(&name)).unwrap();
        }
    }
}

fn ok(what: &str, out: Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The target folder this test binary was built in: `…/target` of `…/target/release/deps/it-…`.
fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.ancestors()
        .nth(3)
        .expect("the test binary lies in target/PROFILE/deps")
        .to_path_buf()
}

#[test]
fn the_starter_crate_copied_out_builds_tests_and_flies() {
    let checkout = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("swarmcade-new-game-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&checkout.join("templates/new-game"), &dir);
    let manifest = dir.join("Cargo.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    assert!(
        text.contains(r#"path = "../..""#),
        "the starter depends on ../.."
    );
    let text = text.replace(
        r#"path = "../..""#,
        &format!("path = {:?}", checkout.display().to_string()),
    );
    std::fs::write(&manifest, text).unwrap();

    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target = target_dir();
    let cargo_in = |args: &[&str]| {
        Command::new(&cargo)
            .args(args)
            .current_dir(&dir)
            .env("CARGO_TARGET_DIR", &target)
            .output()
            .unwrap()
    };
    let started = std::time::Instant::now();
    ok("cargo build --release", cargo_in(&["build", "--release"]));
    let built = started.elapsed();
    // Its own test: the screenshot at tick 30 matches the reference it ships.
    ok("cargo test --release", cargo_in(&["test", "--release"]));
    eprintln!(
        "starter: built in {:.1} s, tested in {:.1} s",
        built.as_secs_f64(),
        (started.elapsed() - built).as_secs_f64()
    );

    let bin = target
        .join("release")
        .join(format!("new-game{}", std::env::consts::EXE_SUFFIX));
    let game = |args: &[&str]| {
        Command::new(&bin)
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let games = ok("new-game games", game(&["games"]));
    assert!(games.starts_with("catch"), "{games}");
    assert!(
        games.contains("keys: Left left, Right right, Down stay"),
        "{games}"
    );

    let run = ok(
        "new-game run",
        game(&[
            "run",
            "catch",
            "--autoplay",
            "1",
            "--ticks",
            "150",
            "--export",
            "show.json",
        ]),
    );
    assert!(run.contains("score "), "{run}");
    // Safe: clean, or short only of pixels the run reported short (the planner lets a frame go
    // short rather than freeze the game), and the checker finds nothing else wrong.
    let verdict = run.lines().last().unwrap_or("");
    assert!(
        verdict.starts_with("verdict: OK")
            || verdict.ends_with("(all of them pixels missing at the reported short frames)"),
        "{run}"
    );
    let check = game(&["check", "show.json"]);
    let check = String::from_utf8_lossy(&check.stdout).into_owned();
    let checked = check.lines().last().unwrap_or("");
    // "verdict: 1 breach (1 missing pixel)" or "verdict: 7 breaches (7 missing pixel)".
    let only_missing = checked
        .strip_prefix("verdict: ")
        .and_then(|v| v.split_once(' '))
        .is_some_and(|(n, rest)| {
            rest == format!("breach ({n} missing pixel)")
                || rest == format!("breaches ({n} missing pixel)")
        });
    assert!(
        checked.starts_with("verdict: OK") || only_missing,
        "{check}"
    );

    ok(
        "new-game screenshot",
        game(&[
            "screenshot",
            "catch",
            "--tick",
            "20",
            "--autoplay",
            "1",
            "--out",
            "shot.png",
        ]),
    );
    assert!(dir.join("shot.png").metadata().unwrap().len() > 1000);
    let record = ok(
        "new-game record",
        game(&[
            "record",
            "catch",
            "--seconds",
            "1",
            "--fps",
            "10",
            "--autoplay",
            "1",
            "--width",
            "320",
            "--height",
            "180",
            "--out",
            "clip.gif",
        ]),
    );
    assert!(record.contains("wrote clip.gif"), "{record}");
    let _ = std::fs::remove_dir_all(&dir);
}

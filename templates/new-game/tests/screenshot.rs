//! The game's screenshot test: `screenshot` renders it offscreen at tick 30, the bot playing,
//! and the image must match the reference PNG shipped next to this file (within the tolerance
//! for software GPU drivers). After a change to the look, bless a new reference with
//! `UPDATE_SNAPSHOTS=1 cargo test --release` and look at it before committing it.

use std::path::Path;
use std::process::Command;
use swarmcade::render::snapshot::{Tolerance, assert_snapshot, read_png};

#[test]
fn catch_at_tick_30_looks_as_it_did() {
    let out = std::env::temp_dir().join(format!("catch-shot-{}.png", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_new-game"))
        .args(["screenshot", "catch", "--tick", "30", "--autoplay", "1"])
        .args(["--width", "320", "--height", "180", "--out"])
        .arg(&out)
        .output()
        .expect("the game's binary runs");
    assert!(
        run.status.success(),
        "screenshot failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let shot = read_png(&out).expect("the screenshot is a PNG");
    let _ = std::fs::remove_file(&out);
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/catch-tick-30.png");
    assert_snapshot(reference, &shot, Tolerance::SOFTWARE);
}

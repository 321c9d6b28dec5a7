//! Renderer tests: screenshot tests against reference PNGs under `tests/snapshots/`, readback,
//! the dark-drone toggle, videos (GIF, PNG frames, mp4 when `ffmpeg` is installed), errors, and a
//! hand check of the window under Xvfb (ignored by default).
//!
//! Screenshot tolerance: [`Tolerance::SOFTWARE`] — more than 16 counts in at most 0.5 % of the
//! pixels. The references were made with Mesa lavapipe (Vulkan); llvmpipe (GL) and other Mesa
//! versions round blending, `exp`/`pow` and bilinear filtering differently, by a few counts over
//! the glows and by more in a few dozen edge pixels; a real change of the look moves far more.
//! Bless new references with `UPDATE_SNAPSHOTS=1 cargo test --release --test it render`.

use glam::Vec3;
use image::RgbaImage;
use std::path::{Path, PathBuf};
use swarmcade::model::Rgb;
use swarmcade::render::snapshot::{Tolerance, assert_snapshot};
use swarmcade::render::{
    Camera, DroneVisual, OffscreenRenderer, RenderError, RenderOptions, Scene, VideoFormat, demo,
    record_video,
};

fn snapshot_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(format!("{name}.png"))
}

/// A renderer, or a failure that says which packages to install.
fn renderer(width: u32, height: u32, options: RenderOptions) -> OffscreenRenderer {
    OffscreenRenderer::new(width, height, options).unwrap_or_else(|e| panic!("{e}"))
}

fn smiley_camera() -> (Vec<DroneVisual>, Camera) {
    let (drones, (lo, hi)) = demo::smiley();
    (drones, Camera::audience(lo, hi))
}

fn render(r: &mut OffscreenRenderer, drones: &[DroneVisual], camera: Camera) -> RgbaImage {
    r.render(&Scene::new(drones, camera))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn differing_pixels(a: &RgbaImage, b: &RgbaImage, channel: u8) -> usize {
    swarmcade::render::snapshot::compare(a, b, channel)
        .0
        .differing
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_dir_all(&p);
    let _ = std::fs::remove_file(&p);
    p
}

#[test]
fn smiley_from_the_audience() {
    let (drones, camera) = smiley_camera();
    let mut r = renderer(320, 180, RenderOptions::default());
    let image = render(&mut r, &drones, camera);
    assert_snapshot(
        snapshot_path("smiley_audience"),
        &image,
        Tolerance::SOFTWARE,
    );
}

#[test]
fn smiley_orbit_without_dark_drones_or_bloom_with_overlay() {
    let (drones, (lo, hi)) = demo::smiley();
    let camera = Camera::orbit((lo + hi) * 0.5, 70.0, 35.0, 12.0);
    let options = RenderOptions {
        show_dark: false,
        bloom: false,
        ..RenderOptions::default()
    };
    let mut r = renderer(320, 180, options);
    let overlay = ["fps 60.0".to_string(), "misses 0  tree 12".to_string()];
    let image = r
        .render(&Scene {
            drones: &drones,
            camera,
            overlay: &overlay,
        })
        .unwrap();
    assert_snapshot(
        snapshot_path("smiley_orbit_plain"),
        &image,
        Tolerance::SOFTWARE,
    );
}

#[test]
fn ring_with_trails_is_deterministic() {
    let options = RenderOptions {
        trails: true,
        ..RenderOptions::default()
    };
    let camera = Camera::audience(Vec3::new(-15.0, 0.0, 30.0), Vec3::new(15.0, 0.0, 60.0));
    let run = || {
        let mut r = renderer(320, 180, options);
        r.set_frame_interval(1.0 / 30.0);
        let mut last = None;
        for i in 0..12 {
            last = Some(render(&mut r, &demo::ring(60, i as f32 * 0.05), camera));
        }
        last.unwrap()
    };
    let a = run();
    assert_eq!(a, run(), "the same frames must give the same image");
    assert_snapshot(snapshot_path("ring_trails"), &a, Tolerance::SOFTWARE);
}

#[test]
fn odd_width_reads_back_unsheared() {
    // 301 × 4 bytes = 1204 bytes per row, padded to 1280 in the copy.
    let (w, h) = (301, 97);
    let mut r = renderer(w, h, RenderOptions::default());
    let camera = Camera::orbit(Vec3::new(0.0, 0.0, 40.0), 60.0, 0.0, 0.0);
    let drone = [DroneVisual {
        position: Vec3::new(0.0, 0.0, 40.0),
        color: Rgb::new(255, 0, 0),
    }];
    let image = render(&mut r, &drone, camera);
    assert_eq!(image.dimensions(), (w, h));
    let (mut best, mut at) = (0u32, (0, 0));
    for (x, y, p) in image.enumerate_pixels() {
        let v = p.0[0] as u32 + p.0[1] as u32 + p.0[2] as u32;
        if v > best {
            (best, at) = (v, (x, y));
        }
    }
    assert!(best > 300, "the LED should be bright, got {best}");
    assert!(
        at.0.abs_diff(w / 2) <= 2 && at.1.abs_diff(h / 2) <= 2,
        "LED at {at:?}"
    );
    // Left and right halves mirror each other (a wrong row pitch would shear the image).
    let (l, rr) = (
        image.get_pixel(w / 2 - 5, h / 2),
        image.get_pixel(w / 2 + 5, h / 2),
    );
    assert!(l.0[0].abs_diff(rr.0[0]) < 8, "{l:?} vs {rr:?}");
}

#[test]
fn dark_drone_toggle_changes_the_image() {
    let (drones, camera) = smiley_camera();
    let mut r = renderer(320, 180, RenderOptions::default());
    let shown = render(&mut r, &drones, camera);
    r.set_options(RenderOptions {
        show_dark: false,
        ..r.options()
    });
    let hidden = render(&mut r, &drones, camera);
    let only_lit: Vec<DroneVisual> = drones
        .iter()
        .copied()
        .filter(|d| !d.color.is_dark())
        .collect();
    let without = render(&mut r, &only_lit, camera);
    assert!(
        differing_pixels(&shown, &hidden, 2) > 20,
        "dark drones should be visible"
    );
    assert_eq!(
        differing_pixels(&hidden, &without, 0),
        0,
        "hidden means not drawn"
    );
}

#[test]
fn empty_scene_draws_the_sky_and_bad_input_is_an_error() {
    let mut r = renderer(64, 36, RenderOptions::default());
    let camera = Camera::audience(Vec3::new(-20.0, 0.0, 20.0), Vec3::new(20.0, 0.0, 60.0));
    let sky = render(&mut r, &[], camera);
    assert_eq!(sky.dimensions(), (64, 36));
    let bad = Camera {
        eye: Vec3::splat(f32::NAN),
        ..camera
    };
    assert!(matches!(
        r.render(&Scene::new(&[], bad)),
        Err(RenderError::InvalidCamera { .. })
    ));
    let nan_drone = [DroneVisual {
        position: Vec3::new(f32::NAN, 0.0, 1.0),
        color: Rgb::WHITE,
    }];
    assert_eq!(
        render(&mut r, &nan_drone, camera),
        sky,
        "non-finite drones are skipped"
    );
    assert!(matches!(
        OffscreenRenderer::new(0, 10, RenderOptions::default()),
        Err(RenderError::InvalidSize { .. })
    ));
    assert!(matches!(
        OffscreenRenderer::new(10, 100_000, RenderOptions::default()),
        Err(RenderError::InvalidSize { .. })
    ));
}

/// The renderer runs the bloom and the composite only on the part of the frame drones can
/// change and fills the rest with the cached, tone-mapped background. Both must give what
/// drawing everything gives: a lone drone alone, and with drones out of view on all four sides
/// (which make the whole frame "lit"); the sky with nothing drawn, and with only those drones.
#[test]
fn drawing_only_where_drones_light_changes_no_pixel() {
    let camera = Camera::orbit(Vec3::new(0.0, 0.0, 40.0), 60.0, 0.0, 5.0);
    let lone = DroneVisual {
        position: Vec3::new(3.0, 0.0, 42.0),
        color: Rgb::new(255, 190, 60),
    };
    let beside: Vec<DroneVisual> = [(-90.0, 40.0), (90.0, 40.0), (0.0, 95.0), (0.0, -15.0)]
        .into_iter()
        .map(|(x, z)| DroneVisual {
            position: Vec3::new(x, 0.0, z),
            color: Rgb::WHITE,
        })
        .collect();
    let with_lone: Vec<DroneVisual> = beside.iter().copied().chain([lone]).collect();
    let mut r = renderer(640, 360, RenderOptions::default());
    // The whole-frame renders first, so stale pixels would show in the partial ones.
    let whole = render(&mut r, &with_lone, camera);
    let sky_whole = render(&mut r, &beside, camera);
    let part = render(&mut r, &[lone], camera);
    let sky = render(&mut r, &[], camera);
    assert!(differing_pixels(&whole, &sky, 8) > 100, "the drone glows");
    assert_eq!(differing_pixels(&part, &whole, 1), 0, "around a lone drone");
    assert_eq!(differing_pixels(&sky, &sky_whole, 1), 0, "the sky");
}

fn ring_at(t: f64) -> (Vec<DroneVisual>, Camera) {
    let camera = Camera::audience(Vec3::new(-15.0, 0.0, 30.0), Vec3::new(15.0, 0.0, 60.0));
    (demo::ring(48, t as f32), camera)
}

#[test]
fn video_to_png_frames_is_deterministic() {
    let dir = scratch("frames");
    let out = PathBuf::from(format!("{}/", dir.display()));
    let s = record_video(&out, 0.5, 10, 96, 54, RenderOptions::default(), ring_at).unwrap();
    assert_eq!((s.frames, s.format), (5, VideoFormat::PngFrames));
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        (0..5)
            .map(|i| format!("frame_{i:05}.png"))
            .collect::<Vec<_>>()
    );
    let first = std::fs::read(dir.join("frame_00003.png")).unwrap();
    let again = scratch("frames_again");
    record_video(&again, 0.5, 10, 96, 54, RenderOptions::default(), ring_at).unwrap_err();
    std::fs::create_dir_all(&again).unwrap();
    record_video(&again, 0.5, 10, 96, 54, RenderOptions::default(), ring_at).unwrap();
    assert_eq!(first, std::fs::read(again.join("frame_00003.png")).unwrap());
}

#[test]
fn video_to_gif() {
    let out = scratch("ring.gif");
    let s = record_video(&out, 0.6, 10, 96, 54, RenderOptions::default(), ring_at).unwrap();
    assert_eq!(s.frames, 6);
    let file = std::io::BufReader::new(std::fs::File::open(&out).unwrap());
    let decoder = image::codecs::gif::GifDecoder::new(file).unwrap();
    let frames = image::AnimationDecoder::into_frames(decoder)
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len(), 6);
    assert_eq!(frames[0].buffer().dimensions(), (96, 54));
    let partial = out.with_file_name(".ring.gif.partial");
    assert!(!partial.exists());
}

#[test]
fn video_errors_leave_nothing_behind() {
    let out = scratch("bad.avi");
    assert!(matches!(
        record_video(&out, 1.0, 10, 32, 32, RenderOptions::default(), ring_at),
        Err(RenderError::UnknownFormat { .. })
    ));
    let out = scratch("zero.gif");
    assert!(matches!(
        record_video(&out, 0.0, 10, 32, 32, RenderOptions::default(), ring_at),
        Err(RenderError::InvalidRecording { .. })
    ));
    let bad_camera = |_t: f64| {
        let (d, c) = ring_at(0.0);
        (d, Camera { target: c.eye, ..c })
    };
    assert!(matches!(
        record_video(&out, 0.5, 10, 32, 32, RenderOptions::default(), bad_camera),
        Err(RenderError::InvalidCamera { .. })
    ));
    assert!(!out.exists() && !out.with_file_name(".zero.gif.partial").exists());
}

fn has_program(name: &str) -> bool {
    std::process::Command::new(name)
        .arg("-version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok()
}

/// Whether the tests run in CI (the `CI` environment variable, as CI services set it), where
/// a missing tool must fail the tests that need it rather than skip them.
fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false")
}

#[test]
fn video_to_mp4_when_ffmpeg_is_installed() {
    let out = scratch("ring.mp4");
    let result = record_video(&out, 1.0, 12, 161, 91, RenderOptions::default(), ring_at);
    if !has_program("ffmpeg") {
        let e = result.unwrap_err();
        assert!(matches!(e, RenderError::FfmpegMissing));
        assert!(e.to_string().contains("apt-get install ffmpeg"), "{e}");
        // CI must test the mp4 path: there a missing ffmpeg is a failure, not a skip.
        assert!(
            !in_ci(),
            "CI is set but ffmpeg is not installed, so mp4 recording went untested: \
             install it (apt-get install ffmpeg; scripts/test does this as root)"
        );
        eprintln!(
            "WARNING: video_to_mp4_when_ffmpeg_is_installed: ffmpeg is not installed, the mp4 \
             path is NOT tested (apt-get install ffmpeg); in CI this fails"
        );
        return;
    }
    assert_eq!(result.unwrap().frames, 12);
    assert!(
        has_program("ffprobe") || !in_ci(),
        "CI is set but ffprobe (part of the ffmpeg package) is missing: apt-get install ffmpeg"
    );
    if has_program("ffprobe") {
        let probe = std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args([
                "-show_entries",
                "stream=nb_read_frames,width,height",
                "-of",
                "csv=p=0",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&probe.stdout);
        // Odd sides are padded to even for yuv420p.
        assert_eq!(text.trim(), "162,92,12");
    }
}

#[test]
fn no_display_is_a_clear_error() {
    assert!(!swarmcade::render::display_in(|_| None));
    assert_eq!(
        RenderError::NoDisplay.to_string(),
        "no display: set DISPLAY or WAYLAND_DISPLAY, or render offscreen with `swarmcade record`"
    );
    if !swarmcade::render::display_available() {
        let app = Box::new(demo::RingDemo::new(10));
        assert!(matches!(
            swarmcade::render::run_window(app, RenderOptions::default()),
            Err(RenderError::NoDisplay)
        ));
    }
}

/// By hand, under a virtual X server:
/// `xvfb-run -a -s "-screen 0 1280x800x24" cargo test --release --test it render::window -- --ignored`
/// (send keys with `xdotool`, take a screenshot with `import -window root`; Escape quits).
#[test]
#[ignore = "opens a window: run by hand under xvfb-run"]
fn window_ring_demo() {
    let app = Box::new(demo::RingDemo::new(120));
    swarmcade::render::run_window(app, RenderOptions::default()).unwrap_or_else(|e| panic!("{e}"));
}

/// Writes a few 1280×720 frames to `target/tmp/render/look/` to look at by hand.
#[test]
#[ignore = "writes images for a person to look at"]
fn look() {
    let dir = scratch("look");
    std::fs::create_dir_all(&dir).unwrap();
    let mut r = renderer(1280, 720, RenderOptions::default());
    let (drones, camera) = smiley_camera();
    render(&mut r, &drones, camera)
        .save(dir.join("smiley.png"))
        .unwrap();
    let (lo, hi) = demo::smiley().1;
    let close = Camera::orbit((lo + hi) * 0.5, 45.0, 30.0, 10.0);
    render(&mut r, &drones, close)
        .save(dir.join("smiley_close.png"))
        .unwrap();
    let (drones, (lo, hi)) = demo::random_display(16_000, 7);
    render(&mut r, &drones, Camera::audience(lo, hi))
        .save(dir.join("random16k.png"))
        .unwrap();
    println!("{}", r.adapter());
}

/// Rough cost of the passes on this machine: `cargo test --release --test it render::timing -- --ignored --nocapture`.
#[test]
#[ignore = "timing, for a person to read"]
fn timing() {
    let mut r = renderer(1280, 720, RenderOptions::default());
    for (label, n, bloom) in [
        ("16k bloom", 16_000, true),
        ("16k plain", 16_000, false),
        ("0 bloom", 0, true),
        ("0 plain", 0, false),
        ("1k bloom", 1000, true),
    ] {
        let (drones, (lo, hi)) = demo::random_display(n.max(1), 42);
        let drones = &drones[..n];
        r.set_options(RenderOptions {
            bloom,
            ..RenderOptions::default()
        });
        let scene = Scene::new(drones, Camera::audience(lo, hi));
        r.draw(&scene).unwrap();
        let t = std::time::Instant::now();
        for _ in 0..10 {
            r.draw(&scene).unwrap();
        }
        println!("{label}: {:.1} ms/frame", t.elapsed().as_secs_f64() * 100.0);
    }
}

/// A demo game (compiled once for the whole test binary, in `games.rs`) played headless by its
/// bot for `ticks` ticks, as the audience sees it then. The tick budget is lifted so the
/// planner's result (and so the picture) cannot depend on how busy the machine is.
fn game_view(name: &str, ticks: u64) -> (Vec<DroneVisual>, Camera) {
    use swarmcade::controller::{Driver, run_headless};
    let mut engine = crate::games::unhurried_engine(name, 2);
    run_headless(&mut engine, &mut Driver::Autoplay(2), ticks, |_, _| {});
    let (show, _) = engine.finished_show();
    let mut drones = Vec::new();
    swarmcade::render::sample_show(
        &show,
        engine.current_tick() as f64 * show.step + 0.02,
        &mut drones,
    );
    let (lo, hi) = engine.canvas().bounds();
    let (_, park) = engine.canvas().parking();
    let camera = Camera::audience(lo, glam::Vec3::new(hi.x, park.y, hi.z));
    (drones, camera)
}

/// Two games at a fixed moment. Tolerance: `Tolerance::SOFTWARE` (channels within 16 counts in
/// all but 0.5 % of pixels), the measured spread between lavapipe and llvmpipe.
#[test]
fn game_screenshots_match_their_references() {
    for (name, ticks) in [("breakout", 40), ("invaders", 30)] {
        let (drones, camera) = game_view(name, ticks);
        let mut r = renderer(320, 180, RenderOptions::default());
        let image = r.render(&Scene::new(&drones, camera)).expect("renders");
        assert_snapshot(
            snapshot_path(&format!("game_{name}")),
            &image,
            Tolerance::SOFTWARE,
        );
    }
}

//! The renderer: draws a flown [`crate::model::Show`] (or any list of drone positions and
//! colours) as a night-time drone show with wgpu, in a window, offscreen into an image, or into a
//! video. It owns the look (HDR LED sprites, bloom at reduced resolution, ACES tone mapping, a
//! procedural night sky, ground and horizon, optional light trails, a bitmap-font stats
//! overlay), the cameras, the winit window loop with its window-level keys, the offscreen path
//! with readback, video recording (mp4 through the system `ffmpeg`, GIF, PNG frames) and the
//! screenshot-test helper [`snapshot`]. The window and the offscreen path draw through the same
//! code (one internal frame renderer, see `frame.rs`); all drones go in one instanced draw and the
//! only per-drone CPU work is packing one 16-byte instance per drone into one buffer write.
//!
//! The renderer never calls back into the game: a [`WindowApp`] (or the caller of
//! [`OffscreenRenderer::render`]) hands it a list of [`DroneVisual`]s for the instant to draw,
//! usually from [`sample_show`] in continuous time, so motion between the game's 0.1 s ticks is
//! smooth and lights switch exactly when the plan says.
//!
//! Software rendering works: Vulkan through Mesa lavapipe is tried first when `WGPU_BACKEND` is
//! unset, then GL through llvmpipe. See `docs/rendering.md`.

mod bloom;
mod camera;
pub mod demo;
mod error;
mod font;
mod frame;
mod gpu;
mod offscreen;
mod region;
pub mod snapshot;
mod video;
mod window;

pub use camera::Camera;
pub use error::RenderError;
pub use offscreen::OffscreenRenderer;
pub use video::{RecordSummary, VideoFormat, record_video};
pub use window::{DISPLAY_HINT, WindowApp, display_available, display_in, run_window};

use crate::model::{Rgb, Show};
use glam::Vec3;

/// One drone as the renderer draws it at one instant: where it is and what its LED shows.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct DroneVisual {
    /// World position in metres (z up, ground at z = 0).
    pub position: Vec3,
    /// LED colour; [`Rgb::BLACK`] is a dark drone (drawn faintly or hidden, see
    /// [`RenderOptions::show_dark`]).
    pub color: Rgb,
}

/// Fills `out` with every drone of `show` at time `t` on the show clock: its position on its
/// flown trajectory at that instant and its LED colour from the light schedule. `out` is cleared
/// first, so one buffer can be reused frame after frame. Linear in the number of drones.
pub fn sample_show(show: &Show, t: f64, out: &mut Vec<DroneVisual>) {
    out.clear();
    out.extend(show.drones.iter().map(|d| DroneVisual {
        position: d.path.position_at(t),
        color: d.color_at(t),
    }));
}

/// How the scene looks. The same options drive the window, screenshots and videos.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Draw dark drones as faint grey bodies (`true`) or not at all (`false`).
    pub show_dark: bool,
    /// Spread bright LEDs into a glow (bloom at a quarter and an eighth of the resolution).
    pub bloom: bool,
    /// Light trails: an accumulation texture at half resolution that fades with
    /// [`trail_seconds`](Self::trail_seconds). Deterministic offscreen: the fade per frame comes
    /// from the frame interval the caller sets, not from the wall clock.
    pub trails: bool,
    /// Time constant of the trails' fade, seconds.
    pub trail_seconds: f32,
    /// Radius of an LED sprite in metres. Drones fly 1.5–2.2 m apart; the default 0.8 m keeps
    /// neighbouring pixels distinct while their halos touch.
    pub sprite_radius: f32,
    /// Smallest sprite radius in pixels, so that far or small renders keep visible dots.
    pub min_sprite_px: f32,
    /// Multiplies every LED's brightness.
    pub led_intensity: f32,
    /// Exposure before tone mapping.
    pub exposure: f32,
    /// Strength of the bloom.
    pub bloom_strength: f32,
}

impl Default for RenderOptions {
    fn default() -> RenderOptions {
        RenderOptions {
            show_dark: true,
            bloom: true,
            trails: false,
            trail_seconds: 0.6,
            sprite_radius: 0.8,
            min_sprite_px: 2.0,
            led_intensity: 1.0,
            exposure: 1.0,
            bloom_strength: 1.0,
        }
    }
}

/// What to draw in one frame.
#[derive(Clone, Debug)]
pub struct Scene<'a> {
    /// Every drone at the instant drawn.
    pub drones: &'a [DroneVisual],
    /// The view.
    pub camera: Camera,
    /// Lines of text drawn in the bottom-left corner (the stats overlay); empty draws none.
    pub overlay: &'a [String],
}

impl<'a> Scene<'a> {
    /// A scene of `drones` seen through `camera`, without overlay.
    pub fn new(drones: &'a [DroneVisual], camera: Camera) -> Scene<'a> {
        Scene {
            drones,
            camera,
            overlay: &[],
        }
    }
}

/// The axis-aligned bounds of `drones` (min, max), or `None` when there are none or none is
/// finite. Handy for [`Camera::audience`] when a caller has no display bounds of its own.
pub fn bounds_of(drones: &[DroneVisual]) -> Option<(Vec3, Vec3)> {
    let mut it = drones.iter().map(|d| d.position).filter(|p| p.is_finite());
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

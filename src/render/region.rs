//! The part of a frame the drones can change. Outside it a frame is the background alone, which
//! the renderer tone-maps once and caches, so the passes that cost per pixel — the background
//! copy under the drones, the bloom and the composite — run only inside it. On CPU drivers
//! those passes cost per pixel whatever they draw: the bench's 16,000-drone display fills about
//! 70 % of a 1280×720 frame, a game's display seen from the audience much less.

use glam::{Mat4, Vec3};

/// A rectangle of pixels, never empty: top-left corner and size.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) struct PixelRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// Where drones can change a frame.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Lit {
    /// Nowhere: no drone is drawn, or none is in view.
    Nothing,
    /// Only inside this rectangle.
    Part(PixelRect),
    /// Anywhere (a drone near or behind the eye, or trails, which can be anywhere).
    Whole,
}

/// How far (pixels of the full image) the bloom carries light from a lit pixel, from the
/// kernels in `shaders/bloom.wgsl`: the bright pass's 4-pixel texels (4), then either the near
/// blur's ±4 quarter texels (16) and the wide horizontal blur's ±7.5 quarter texels (30), or the
/// wide vertical blur's ±6 eighth texels (48) after its two-row box (4); then the merge's
/// bilinear eighth texel (8) and the composite's bilinear quarter texel (4). At most 64, plus
/// room for rounding the rectangle out to eighth texels.
pub(crate) const BLOOM_REACH_PX: f32 = 80.0;

/// Clip-space w at or below which the drone shader hides a drone (behind or at the eye).
const NEAR_W: f32 = 0.05;

/// The rectangle's edges fall on multiples of this many pixels (inside the image): whole
/// texels of the bloom's eighth-resolution targets, so that the bloom's bright pass reads only
/// pixels of the HDR target that this frame wrote (outside, it holds older frames).
const ALIGN: f32 = 8.0;

/// The pixels of a `width`×`height` image that drones inside `bounds` (world min, max) can
/// change, seen through `view_proj`. `pad(w)` is how far a drone at clip-space depth `w` reaches
/// around its centre, in pixels (its sprite radius plus the bloom's reach); it must not grow
/// with `w`, so the nearest corner of the box gives the widest pad.
pub(crate) fn lit(
    bounds: Option<(Vec3, Vec3)>,
    view_proj: Mat4,
    (width, height): (u32, u32),
    pad: impl Fn(f32) -> f32,
) -> Lit {
    let Some((lo, hi)) = bounds else {
        return Lit::Nothing;
    };
    let (mut min, mut max) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    let mut nearest = f32::INFINITY;
    for i in 0..8 {
        let corner = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let clip = view_proj * corner.extend(1.0);
        // A box that reaches the eye projects to no bounded rectangle; NaN (a degenerate
        // camera) gives no rectangle either: draw everything then.
        if clip.is_nan() || clip.w <= NEAR_W {
            return Lit::Whole;
        }
        let px = [
            (clip.x / clip.w + 1.0) * 0.5 * width as f32,
            (1.0 - clip.y / clip.w) * 0.5 * height as f32,
        ];
        for k in 0..2 {
            min[k] = min[k].min(px[k]);
            max[k] = max[k].max(px[k]);
        }
        nearest = nearest.min(clip.w);
    }
    let p = pad(nearest);
    let down = |v: f32| ((v / ALIGN).floor() * ALIGN).max(0.0);
    let up = |v: f32, limit: u32| ((v / ALIGN).ceil() * ALIGN).min(limit as f32);
    let (x0, y0) = (down(min[0] - p), down(min[1] - p));
    let (x1, y1) = (up(max[0] + p, width), up(max[1] + p, height));
    if x1.is_nan() || y1.is_nan() || x0.is_nan() || y0.is_nan() {
        return Lit::Whole;
    }
    // Entirely beside or above the image.
    if x1 <= x0 || y1 <= y0 {
        return Lit::Nothing;
    }
    let rect = PixelRect {
        x: x0 as u32,
        y: y0 as u32,
        width: (x1 - x0) as u32,
        height: (y1 - y0) as u32,
    };
    if rect == PixelRect::whole(width, height) {
        Lit::Whole
    } else {
        Lit::Part(rect)
    }
}

impl PixelRect {
    /// The whole of a `width`×`height` image.
    pub(crate) fn whole(width: u32, height: u32) -> PixelRect {
        PixelRect {
            x: 0,
            y: 0,
            width,
            height,
        }
    }

    /// The texels of a target with `1 / div` of the resolution, `width`×`height` texels, that
    /// the rectangle touches (rounded outwards).
    pub(crate) fn scaled_out(self, div: u32, width: u32, height: u32) -> PixelRect {
        let x0 = (self.x / div).min(width.saturating_sub(1));
        let y0 = (self.y / div).min(height.saturating_sub(1));
        let x1 = (self.x + self.width)
            .div_ceil(div)
            .clamp(x0 + 1, width.max(1));
        let y1 = (self.y + self.height)
            .div_ceil(div)
            .clamp(y0 + 1, height.max(1));
        PixelRect {
            x: x0,
            y: y0,
            width: x1 - x0,
            height: y1 - y0,
        }
    }

    /// The parts of a `width`×`height` image outside the rectangle (inside the image): up to
    /// four bands, top and bottom full width, left and right beside the rectangle.
    pub(crate) fn around(self, width: u32, height: u32) -> impl Iterator<Item = PixelRect> {
        let (right, bottom) = (self.x + self.width, self.y + self.height);
        let bands = [
            (0, 0, width, self.y),
            (0, bottom, width, height.saturating_sub(bottom)),
            (0, self.y, self.x, self.height),
            (right, self.y, width.saturating_sub(right), self.height),
        ];
        bands
            .into_iter()
            .filter(|&(_, _, w, h)| w > 0 && h > 0)
            .map(|(x, y, width, height)| PixelRect {
                x,
                y,
                width,
                height,
            })
    }

    /// Limits `pass` to the rectangle.
    pub(crate) fn scissor(self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_scissor_rect(self.x, self.y, self.width, self.height);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera 100 m in front of the origin, looking at it along +y.
    fn view_proj() -> Mat4 {
        crate::render::Camera::orbit(Vec3::ZERO, 100.0, 0.0, 0.0).view_proj(16.0 / 9.0)
    }

    #[test]
    fn no_drones_light_nothing() {
        assert_eq!(lit(None, view_proj(), (1280, 720), |_| 10.0), Lit::Nothing);
    }

    #[test]
    fn a_small_display_lights_a_padded_rectangle_around_its_projection() {
        let b = Some((Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0)));
        let Lit::Part(r) = lit(b, view_proj(), (1280, 720), |_| 10.0) else {
            panic!("expected a part of the image")
        };
        // Centred (to the 8-pixel grid), and the 2 m box is a few pixels across plus 10 pixels
        // of pad on each side.
        let (cx, cy) = (r.x + r.width / 2, r.y + r.height / 2);
        assert!(cx.abs_diff(640) <= 8 && cy.abs_diff(360) <= 8, "{r:?}");
        assert!(
            r.width > 20 && r.width < 60 && r.height > 20 && r.height < 60,
            "{r:?}"
        );
        // Edges on whole eighth-resolution texels.
        assert!(
            [r.x, r.y, r.width, r.height].iter().all(|v| v % 8 == 0),
            "{r:?}"
        );
    }

    #[test]
    fn a_box_reaching_the_eye_lights_everything_and_one_out_of_view_nothing() {
        let through_eye = Some((Vec3::new(-1.0, -200.0, -1.0), Vec3::new(1.0, 0.0, 1.0)));
        assert_eq!(
            lit(through_eye, view_proj(), (1280, 720), |_| 1.0),
            Lit::Whole
        );
        let far_left = Some((Vec3::new(-500.0, 0.0, 0.0), Vec3::new(-400.0, 0.0, 1.0)));
        assert_eq!(
            lit(far_left, view_proj(), (1280, 720), |_| 1.0),
            Lit::Nothing
        );
    }

    #[test]
    fn a_rectangle_and_its_surroundings_tile_the_image() {
        let r = PixelRect {
            x: 100,
            y: 50,
            width: 300,
            height: 200,
        };
        let mut covered = vec![0u8; 640 * 360];
        for band in r.around(640, 360).chain([r]) {
            for y in band.y..band.y + band.height {
                for x in band.x..band.x + band.width {
                    covered[(y * 640 + x) as usize] += 1;
                }
            }
        }
        assert!(covered.iter().all(|&c| c == 1));
        assert_eq!(PixelRect::whole(640, 360).around(640, 360).count(), 0);
    }

    #[test]
    fn scaling_rounds_outwards_and_stays_inside_the_target() {
        let r = PixelRect {
            x: 5,
            y: 3,
            width: 10,
            height: 2,
        };
        let q = r.scaled_out(4, 80, 45);
        assert_eq!((q.x, q.y, q.width, q.height), (1, 0, 3, 2));
        let edge = PixelRect {
            x: 318,
            y: 178,
            width: 2,
            height: 2,
        };
        let e = edge.scaled_out(8, 40, 23);
        assert_eq!((e.x, e.y, e.width, e.height), (39, 22, 1, 1));
    }
}

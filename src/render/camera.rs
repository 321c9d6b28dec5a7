use super::RenderError;
use glam::{Mat4, Vec3, Vec4};

/// Aspect ratio (width / height) the cameras frame for. Narrower images widen the vertical field
/// of view so the same horizontal extent stays in view; wider ones show more on the sides.
pub const REFERENCE_ASPECT: f32 = 16.0 / 9.0;

/// Eye height of the audience camera, metres.
const AUDIENCE_EYE_Z: f32 = 1.7;

/// A perspective view: an eye looking at a target, z up.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Camera {
    /// Eye position, metres.
    pub eye: Vec3,
    /// The point looked at, metres.
    pub target: Vec3,
    /// Vertical field of view in degrees at the reference aspect ratio (`REFERENCE_ASPECT`).
    pub fov_y_deg: f32,
}

impl Camera {
    /// The audience's view: standing on the ground in front of the display (at −y), looking
    /// along +y and up at it, with the display filling most of the picture and the horizon
    /// near the bottom edge. `bounds_min`/`bounds_max` are the display's bounds (any order).
    pub fn audience(bounds_min: Vec3, bounds_max: Vec3) -> Camera {
        let lo = bounds_min.min(bounds_max);
        let hi = bounds_min.max(bounds_max);
        let fov_y_deg = 50.0_f32;
        let half = (fov_y_deg.to_radians() * 0.5).tan();
        // The horizon sits 15 % above the bottom edge; the display's top 10 % below the top.
        let pitch = (0.7 * half).atan();
        let top_elevation = pitch + (0.8 * half).atan();
        let d_top = (hi.z - AUDIENCE_EYE_Z) / top_elevation.tan();
        let d_wide = (hi.x - lo.x) * 0.5 / (0.85 * half * REFERENCE_ASPECT);
        let distance = d_top.max(d_wide).max(10.0);
        let eye = Vec3::new((lo.x + hi.x) * 0.5, lo.y - distance, AUDIENCE_EYE_Z);
        let target = eye + Vec3::new(0.0, pitch.cos(), pitch.sin()) * distance;
        Camera {
            eye,
            target,
            fov_y_deg,
        }
    }

    /// An orbit view around `target`: `distance` metres away, turned `yaw_deg` degrees
    /// counter-clockwise (seen from above) from the audience side (−y), `pitch_deg` degrees
    /// above the horizontal.
    pub fn orbit(target: Vec3, distance: f32, yaw_deg: f32, pitch_deg: f32) -> Camera {
        let (yaw, pitch) = (yaw_deg.to_radians(), pitch_deg.to_radians());
        let dir = Vec3::new(
            yaw.sin() * pitch.cos(),
            -yaw.cos() * pitch.cos(),
            pitch.sin(),
        );
        Camera {
            eye: target + dir * distance,
            target,
            fov_y_deg: 50.0,
        }
    }

    /// The camera as orbit parameters `(distance, yaw_deg, pitch_deg)` around its target, so
    /// that `Camera::orbit(c.target, d, yaw, pitch)` gives `c` back.
    pub fn orbit_params(&self) -> (f32, f32, f32) {
        let v = self.eye - self.target;
        let distance = v.length();
        if distance <= f32::EPSILON {
            return (0.0, 0.0, 0.0);
        }
        let pitch = (v.z / distance).clamp(-1.0, 1.0).asin();
        let yaw = v.x.atan2(-v.y);
        (distance, yaw.to_degrees(), pitch.to_degrees())
    }

    /// Checks that the camera can make a view: finite, eye off the target, sane field of view.
    pub fn validate(&self) -> Result<(), RenderError> {
        let ok = self.eye.is_finite()
            && self.target.is_finite()
            && self.eye.distance(self.target) > 1e-4
            && self.fov_y_deg.is_finite()
            && self.fov_y_deg > 1.0
            && self.fov_y_deg < 170.0;
        if ok {
            Ok(())
        } else {
            Err(RenderError::InvalidCamera {
                eye: self.eye.to_array(),
                target: self.target.to_array(),
            })
        }
    }

    /// The vertical field of view, radians, used for an image of `aspect` (width / height).
    pub fn fov_y_for(&self, aspect: f32) -> f32 {
        let fov = self.fov_y_deg.to_radians();
        if aspect < REFERENCE_ASPECT && aspect > 0.0 {
            2.0 * ((fov * 0.5).tan() * REFERENCE_ASPECT / aspect)
                .atan()
                .min(1.45)
        } else {
            fov
        }
    }

    /// View and projection (wgpu clip space, depth 0..1) for an image of `aspect`.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let forward = (self.target - self.eye).normalize_or_zero();
        let up = if forward.cross(Vec3::Z).length_squared() < 1e-8 {
            Vec3::Y
        } else {
            Vec3::Z
        };
        let far = (self.eye.distance(self.target) * 20.0).max(5000.0);
        perspective(self.fov_y_for(aspect), aspect, 0.25, far) * look_at(self.eye, self.target, up)
    }
}

/// Right-handed view matrix: the eye at the origin looking down −z.
fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// Right-handed perspective projection to wgpu's clip space (depth 0 at `near`, 1 at `far`).
fn perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let h = 1.0 / (fov_y * 0.5).tan();
    let w = h / aspect;
    let r = far / (near - far);
    Mat4::from_cols(
        Vec4::new(w, 0.0, 0.0, 0.0),
        Vec4::new(0.0, h, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, -1.0),
        Vec4::new(0.0, 0.0, r * near, 0.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn audience_frames_the_display() {
        let cam = Camera::audience(Vec3::new(-45.0, 0.0, 20.0), Vec3::new(45.0, 0.0, 80.0));
        assert!(cam.eye.y < -50.0 && cam.eye.z < 3.0);
        let vp = cam.view_proj(REFERENCE_ASPECT);
        for corner in [
            Vec3::new(-45.0, 0.0, 20.0),
            Vec3::new(45.0, 0.0, 80.0),
            Vec3::new(-45.0, 0.0, 80.0),
        ] {
            let c = vp.project_point3(corner);
            assert!(c.x.abs() < 1.0 && c.y.abs() < 1.0, "{corner} → {c}");
        }
        // The horizon is in view, below the display.
        let far_ground = vp.project_point3(Vec3::new(0.0, 4000.0, 0.0));
        assert!(far_ground.y > -1.0 && far_ground.y < -0.5, "{far_ground}");
    }

    #[test]
    fn orbit_round_trips() {
        let c = Camera::orbit(Vec3::new(1.0, 2.0, 30.0), 80.0, 30.0, 20.0);
        let (d, yaw, pitch) = c.orbit_params();
        let back = Camera::orbit(c.target, d, yaw, pitch);
        assert!(back.eye.distance(c.eye) < 1e-3);
        assert!(Camera::orbit(Vec3::ZERO, 0.0, 0.0, 0.0).validate().is_err());
    }
}

use super::pixel::Pixel;
use crate::motion::SpatialHash;
use glam::Vec3;
use thiserror::Error;

/// Why a set of pixels is not a frame.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FrameError {
    /// Two pixels are closer than the safe distance (or at the same position), so no two drones
    /// could show them at once.
    #[error(
        "pixels {first} at {first_pos} and {second} at {second_pos} are {distance:.3} m apart, under the safe distance {safe_distance} m"
    )]
    TooClose {
        /// Index of the first pixel.
        first: usize,
        /// Index of the second pixel.
        second: usize,
        /// Position of the first pixel.
        first_pos: Vec3,
        /// Position of the second pixel.
        second_pos: Vec3,
        /// Their distance.
        distance: f32,
        /// The safe distance they violate.
        safe_distance: f32,
    },
    /// A pixel position is not a finite number.
    #[error("pixel {index} has a non-finite position {position}")]
    NotFinite {
        /// Index of the pixel.
        index: usize,
        /// Its position.
        position: Vec3,
    },
}

/// A frame `f`: a set of pixels shown at the same instant, pairwise at least the safe distance
/// apart (so that every pixel can be held by its own drone).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    pixels: Vec<Pixel>,
}

/// The first pixel whose position is not finite, as an error.
fn check_finite(pixels: &[Pixel]) -> Result<(), FrameError> {
    match pixels
        .iter()
        .enumerate()
        .find(|(_, p)| !p.position.is_finite())
    {
        Some((index, p)) => Err(FrameError::NotFinite {
            index,
            position: p.position,
        }),
        None => Ok(()),
    }
}

impl Frame {
    /// Builds a frame, checking that positions are finite and pairwise at least `safe_distance`
    /// apart; the error names the first two offending pixels. Runs in near-linear time.
    pub fn new(pixels: Vec<Pixel>, safe_distance: f32) -> Result<Frame, FrameError> {
        check_finite(&pixels)?;
        let mut grid = SpatialHash::new(safe_distance.max(1e-3));
        for (i, p) in pixels.iter().enumerate() {
            let mut clash = None;
            grid.for_each_near(p.position, safe_distance, |j| {
                let d = pixels[j as usize].position.distance(p.position);
                if d < safe_distance && clash.is_none() {
                    clash = Some((j as usize, d));
                }
            });
            if let Some((j, distance)) = clash {
                return Err(FrameError::TooClose {
                    first: j,
                    second: i,
                    first_pos: pixels[j].position,
                    second_pos: p.position,
                    distance,
                    safe_distance,
                });
            }
            grid.insert(p.position, i as u32);
        }
        Ok(Frame { pixels })
    }

    /// A frame from pixels the caller already keeps more than the safe distance apart (the
    /// canvas's rasteriser hides every pixel closer than that to one drawn before it), so only
    /// finiteness is checked: the pairwise check of [`Frame::new`] was a seventh of all the
    /// CPU time of a 16,000-drone game.
    pub(crate) fn from_separated(pixels: Vec<Pixel>) -> Result<Frame, FrameError> {
        check_finite(&pixels)?;
        Ok(Frame { pixels })
    }

    /// The empty frame (nothing lit).
    pub fn empty() -> Frame {
        Frame { pixels: Vec::new() }
    }

    /// The pixels, in the order they were given.
    pub fn pixels(&self) -> &[Pixel] {
        &self.pixels
    }

    /// Number of pixels `m`.
    pub fn len(&self) -> usize {
        self.pixels.len()
    }

    /// Whether the frame has no pixels.
    pub fn is_empty(&self) -> bool {
        self.pixels.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Rgb;

    fn px(x: f32, z: f32) -> Pixel {
        Pixel::new(Vec3::new(x, 0.0, z), Rgb::WHITE)
    }

    #[test]
    fn accepts_pixels_at_safe_distance() {
        let f = Frame::new(vec![px(0.0, 10.0), px(1.5, 10.0), px(0.0, 11.5)], 1.5).unwrap();
        assert_eq!(f.len(), 3);
    }

    #[test]
    fn names_the_two_pixels_too_close() {
        let err = Frame::new(vec![px(0.0, 10.0), px(5.0, 10.0), px(5.5, 10.5)], 1.5).unwrap_err();
        match err {
            FrameError::TooClose { first, second, .. } => assert_eq!((first, second), (1, 2)),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn rejects_duplicate_positions_and_nan() {
        assert!(Frame::new(vec![px(1.0, 10.0), px(1.0, 10.0)], 1.5).is_err());
        assert!(matches!(
            Frame::new(vec![px(f32::NAN, 1.0)], 1.5),
            Err(FrameError::NotFinite { index: 0, .. })
        ));
    }
}

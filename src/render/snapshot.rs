//! Screenshot tests: compare a rendered image with a reference PNG under an explicit tolerance.
//!
//! On failure the actual image and a diff image are written next to the reference as
//! `<name>.actual.png` and `<name>.diff.png` (ignored by git). A missing reference is a failure
//! that says how to create it; `UPDATE_SNAPSHOTS=1` writes (blesses) the reference instead of
//! comparing.

use image::{Rgba, RgbaImage};
use std::path::{Path, PathBuf};

/// How different two images may be and still match: at most `max_fraction` of the pixels may
/// differ by more than `channel` counts (0–255) in any channel.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest per-channel difference that still counts as equal.
    pub channel: u8,
    /// Largest fraction of pixels allowed to differ by more than `channel`.
    pub max_fraction: f64,
}

impl Tolerance {
    /// The tolerance for software drivers: more than 16 counts in at most 0.5 % of pixels.
    /// lavapipe and llvmpipe (and different LLVM versions) round blending, `exp`/`pow` and
    /// bilinear filtering differently; they differ by a few counts over wide areas of the glow
    /// and by more in a few dozen edge pixels of a frame. A change of the look (a moved drone,
    /// a different colour, bloom on or off) changes far more than 0.5 % of the pixels of a
    /// small test image by far more than 16 counts.
    pub const SOFTWARE: Tolerance = Tolerance {
        channel: 16,
        max_fraction: 0.005,
    };

    /// Exact equality.
    pub const EXACT: Tolerance = Tolerance {
        channel: 0,
        max_fraction: 0.0,
    };
}

/// How two images of the same size differ.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Difference {
    /// Pixels differing by more than the tolerance's `channel`.
    pub differing: usize,
    /// Pixels compared.
    pub total: usize,
    /// Largest per-channel difference seen.
    pub max_channel: u8,
}

impl Difference {
    /// The fraction of pixels that differ.
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            self.differing as f64 / self.total as f64
        }
    }

    /// Whether this difference is within `tolerance`.
    pub fn within(&self, tolerance: Tolerance) -> bool {
        self.fraction() <= tolerance.max_fraction
    }
}

/// Compares `actual` with `reference` (same size) and returns the difference and a diff image:
/// differing pixels in red (brighter = larger difference), the rest a dim copy of the reference.
pub fn compare(actual: &RgbaImage, reference: &RgbaImage, channel: u8) -> (Difference, RgbaImage) {
    let (w, h) = actual.dimensions();
    let mut diff = RgbaImage::new(w, h);
    let mut differing = 0;
    let mut max_channel = 0u8;
    for ((a, r), d) in actual
        .pixels()
        .zip(reference.pixels())
        .zip(diff.pixels_mut())
    {
        let m = (0..4).map(|i| a.0[i].abs_diff(r.0[i])).max().unwrap_or(0);
        max_channel = max_channel.max(m);
        *d = if m > channel {
            differing += 1;
            Rgba([128u8.saturating_add(m / 2), 0, 0, 255])
        } else {
            let l = ((r.0[0] as u16 + r.0[1] as u16 + r.0[2] as u16) / 12) as u8;
            Rgba([l, l, l, 255])
        };
    }
    let total = (w as usize) * (h as usize);
    (
        Difference {
            differing,
            total,
            max_channel,
        },
        diff,
    )
}

/// Why a snapshot did not match.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotError {
    /// There is no reference image yet.
    #[error(
        "no reference image {}: run with UPDATE_SNAPSHOTS=1 to create it (the actual image is at {})",
        reference.display(), actual.display()
    )]
    Missing {
        /// Where the reference should be.
        reference: PathBuf,
        /// Where the actual image was written.
        actual: PathBuf,
    },
    /// The sizes differ.
    #[error(
        "{}: reference is {}×{}, actual is {}×{} (actual written to {})",
        reference.display(), expected.0, expected.1, got.0, got.1, actual.display()
    )]
    Size {
        /// The reference.
        reference: PathBuf,
        /// Reference size.
        expected: (u32, u32),
        /// Actual size.
        got: (u32, u32),
        /// Where the actual image was written.
        actual: PathBuf,
    },
    /// Too many pixels differ.
    #[error(
        "{}: {} of {} pixels ({:.3} %) differ by more than {} counts (max {}), allowed {:.3} %; \
         see {} and {} (bless with UPDATE_SNAPSHOTS=1 if the change is intended)",
        reference.display(), difference.differing, difference.total,
        difference.fraction() * 100.0, tolerance.channel, difference.max_channel,
        tolerance.max_fraction * 100.0, actual.display(), diff.display()
    )]
    Mismatch {
        /// The reference.
        reference: PathBuf,
        /// How much differs.
        difference: Difference,
        /// The tolerance applied.
        tolerance: Tolerance,
        /// Where the actual image was written.
        actual: PathBuf,
        /// Where the diff image was written.
        diff: PathBuf,
    },
    /// Reading or writing an image failed.
    #[error("{}: {detail}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        detail: String,
    },
}

/// What a successful check did.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum SnapshotOutcome {
    /// The image matched the reference within the tolerance.
    Matched(Difference),
    /// `UPDATE_SNAPSHOTS` was set: the reference was (re)written.
    Blessed,
}

/// `dir/name.png` → `dir/name.<suffix>.png`.
fn sibling(reference: &Path, suffix: &str) -> PathBuf {
    let stem = reference
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "snapshot".into());
    reference.with_file_name(format!("{stem}.{suffix}.png"))
}

fn save(image: &RgbaImage, path: &Path) -> Result<(), SnapshotError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| SnapshotError::Image {
            path: dir.to_path_buf(),
            detail: e.to_string(),
        })?;
    }
    image.save(path).map_err(|e| SnapshotError::Image {
        path: path.to_path_buf(),
        detail: e.to_string(),
    })
}

/// Reads a PNG (a screenshot a command wrote, say) to compare with [`check_snapshot`].
pub fn read_png(path: &Path) -> Result<RgbaImage, SnapshotError> {
    Ok(image::open(path)
        .map_err(|e| SnapshotError::Image {
            path: path.to_path_buf(),
            detail: e.to_string(),
        })?
        .to_rgba8())
}

/// Whether `UPDATE_SNAPSHOTS` asks to bless references (set and not "0").
pub fn updating() -> bool {
    std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v != "0" && !v.is_empty())
}

/// Checks `actual` against the reference PNG at `reference` (see the module docs).
pub fn check_snapshot(
    reference: &Path,
    actual: &RgbaImage,
    tolerance: Tolerance,
) -> Result<SnapshotOutcome, SnapshotError> {
    let actual_path = sibling(reference, "actual");
    let diff_path = sibling(reference, "diff");
    if updating() {
        save(actual, reference)?;
        let _ = std::fs::remove_file(&actual_path);
        let _ = std::fs::remove_file(&diff_path);
        return Ok(SnapshotOutcome::Blessed);
    }
    if !reference.exists() {
        save(actual, &actual_path)?;
        return Err(SnapshotError::Missing {
            reference: reference.to_path_buf(),
            actual: actual_path,
        });
    }
    let expected = read_png(reference)?;
    if expected.dimensions() != actual.dimensions() {
        save(actual, &actual_path)?;
        return Err(SnapshotError::Size {
            reference: reference.to_path_buf(),
            expected: expected.dimensions(),
            got: actual.dimensions(),
            actual: actual_path,
        });
    }
    let (difference, diff) = compare(actual, &expected, tolerance.channel);
    if difference.within(tolerance) {
        let _ = std::fs::remove_file(&actual_path);
        let _ = std::fs::remove_file(&diff_path);
        Ok(SnapshotOutcome::Matched(difference))
    } else {
        save(actual, &actual_path)?;
        save(&diff, &diff_path)?;
        Err(SnapshotError::Mismatch {
            reference: reference.to_path_buf(),
            difference,
            tolerance,
            actual: actual_path,
            diff: diff_path,
        })
    }
}

/// [`check_snapshot`] for tests: panics with the error's message (which names the actual and
/// diff images, or how to create a missing reference).
#[track_caller]
pub fn assert_snapshot(reference: impl AsRef<Path>, actual: &RgbaImage, tolerance: Tolerance) {
    if let Err(e) = check_snapshot(reference.as_ref(), actual, tolerance) {
        panic!("snapshot mismatch: {e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_counts_pixels_beyond_the_channel_tolerance() {
        let a = RgbaImage::from_pixel(10, 10, Rgba([10, 10, 10, 255]));
        let mut b = a.clone();
        b.put_pixel(0, 0, Rgba([30, 10, 10, 255]));
        b.put_pixel(1, 0, Rgba([20, 10, 10, 255]));
        let (d, diff) = compare(&a, &b, 16);
        assert_eq!((d.differing, d.total, d.max_channel), (1, 100, 20));
        assert!(d.within(Tolerance {
            channel: 16,
            max_fraction: 0.01
        }));
        assert!(!d.within(Tolerance::EXACT));
        assert_eq!(diff.get_pixel(0, 0).0[0], 138);
    }

    #[test]
    fn sibling_names() {
        assert_eq!(
            sibling(Path::new("tests/snapshots/smiley.png"), "diff"),
            PathBuf::from("tests/snapshots/smiley.diff.png")
        );
    }
}

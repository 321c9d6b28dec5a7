use crate::model::Rgb;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// One pixel of a sprite, at an integer cell offset from the entity's position.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct SpritePixel {
    /// Column offset (right is positive).
    pub dx: i32,
    /// Row offset (up is positive).
    pub dy: i32,
    /// Colour.
    pub color: Rgb,
}

/// A picture made of coloured pixels on the canvas grid.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Sprite {
    /// The pixels.
    pub pixels: Vec<SpritePixel>,
}

/// Why a sprite file could not be loaded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SpriteError {
    /// The file is missing or unreadable.
    #[error("sprite {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not a PNG image, or a corrupt one.
    #[error("sprite {path}: not a readable PNG image: {message}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// Larger than sprites may be.
    #[error("sprite {path} is {width}×{height} pixels; sprites may be at most {max}×{max}")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The limit.
        max: u32,
    },
}

impl Sprite {
    /// Largest sprite image side accepted from a file.
    pub const MAX_SIDE: u32 = 64;

    /// A sprite from rows of characters (top row first): `.` or space is empty, any other
    /// character is a pixel coloured by `palette`. The bottom-left cell is offset (0, 0).
    pub fn from_rows(rows: &[&str], palette: impl Fn(char) -> Rgb) -> Sprite {
        let height = rows.len() as i32;
        let mut pixels = Vec::new();
        for (r, row) in rows.iter().enumerate() {
            for (c, ch) in row.chars().enumerate() {
                if ch != '.' && ch != ' ' {
                    pixels.push(SpritePixel {
                        dx: c as i32,
                        dy: height - 1 - r as i32,
                        color: palette(ch),
                    });
                }
            }
        }
        Sprite { pixels }
    }

    /// A filled rectangle.
    pub fn rect(width: i32, height: i32, color: Rgb) -> Sprite {
        let pixels = (0..height)
            .flat_map(|dy| (0..width).map(move |dx| SpritePixel { dx, dy, color }))
            .collect();
        Sprite { pixels }
    }

    /// A single pixel.
    pub fn dot(color: Rgb) -> Sprite {
        Sprite {
            pixels: vec![SpritePixel {
                dx: 0,
                dy: 0,
                color,
            }],
        }
    }

    /// Loads a PNG: each pixel with alpha ≥ 128 becomes a sprite pixel in its colour (a fully
    /// black opaque pixel is shown as a very dark grey, since black means dark).
    pub fn from_png(path: &Path) -> Result<Sprite, SpriteError> {
        let bytes = std::fs::read(path).map_err(|source| SpriteError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let decode = |e: image::ImageError| SpriteError::Decode {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let reader = || {
            image::ImageReader::with_format(std::io::Cursor::new(&bytes), image::ImageFormat::Png)
        };
        // The size is read from the header first, so a huge (or hostile) image is refused
        // before anything is decoded.
        let (width, height) = reader().into_dimensions().map_err(decode)?;
        if width > Self::MAX_SIDE || height > Self::MAX_SIDE {
            return Err(SpriteError::TooLarge {
                path: path.to_path_buf(),
                width,
                height,
                max: Self::MAX_SIDE,
            });
        }
        let image = reader().decode().map_err(decode)?.to_rgba8();
        let height = image.height();
        let mut pixels = Vec::new();
        for (x, y, p) in image.enumerate_pixels() {
            let [r, g, b, a] = p.0;
            if a >= 128 {
                let color = if [r, g, b] == [0, 0, 0] {
                    Rgb::new(8, 8, 8)
                } else {
                    Rgb::new(r, g, b)
                };
                pixels.push(SpritePixel {
                    dx: x as i32,
                    dy: (height - 1 - y) as i32,
                    color,
                });
            }
        }
        Ok(Sprite { pixels })
    }

    /// A number drawn in a 3×5 digit font, digits 4 cells apart.
    pub fn number(value: i64, color: Rgb) -> Sprite {
        const DIGITS: [[&str; 5]; 10] = [
            ["###", "#.#", "#.#", "#.#", "###"],
            [".#.", "##.", ".#.", ".#.", "###"],
            ["###", "..#", "###", "#..", "###"],
            ["###", "..#", ".##", "..#", "###"],
            ["#.#", "#.#", "###", "..#", "..#"],
            ["###", "#..", "###", "..#", "###"],
            ["###", "#..", "###", "#.#", "###"],
            ["###", "..#", ".#.", ".#.", ".#."],
            ["###", "#.#", "###", "#.#", "###"],
            ["###", "#.#", "###", "..#", "###"],
        ];
        let text = value.max(0).to_string();
        let mut pixels = Vec::new();
        for (k, ch) in text.chars().enumerate() {
            let d = ch.to_digit(10).unwrap_or(0) as usize;
            let glyph = Sprite::from_rows(&DIGITS[d], |_| color);
            pixels.extend(glyph.pixels.into_iter().map(|p| SpritePixel {
                dx: p.dx + 4 * k as i32,
                ..p
            }));
        }
        Sprite { pixels }
    }

    /// Width and height in cells (0 for an empty sprite).
    pub fn size(&self) -> (i32, i32) {
        let w = self.pixels.iter().map(|p| p.dx + 1).max().unwrap_or(0);
        let h = self.pixels.iter().map(|p| p.dy + 1).max().unwrap_or(0);
        (w, h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_map_bottom_left_to_origin() {
        let s = Sprite::from_rows(&["#.", ".#"], |_| Rgb::WHITE);
        assert_eq!(s.pixels.len(), 2);
        assert!(s.pixels.contains(&SpritePixel {
            dx: 0,
            dy: 1,
            color: Rgb::WHITE
        }));
        assert!(s.pixels.contains(&SpritePixel {
            dx: 1,
            dy: 0,
            color: Rgb::WHITE
        }));
        assert_eq!(s.size(), (2, 2));
    }

    #[test]
    fn numbers_have_their_digits() {
        assert_eq!(Sprite::number(8, Rgb::WHITE).pixels.len(), 13);
        assert_eq!(Sprite::number(10, Rgb::WHITE).size(), (7, 5));
    }

    #[test]
    fn png_errors_name_the_file() {
        let err = Sprite::from_png(Path::new("/no/such/sprite.png")).unwrap_err();
        assert!(err.to_string().contains("/no/such/sprite.png"));
        let dir = std::env::temp_dir().join(format!("swarmcade-sprite-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.png");
        std::fs::write(&bad, b"not a png").unwrap();
        assert!(matches!(
            Sprite::from_png(&bad),
            Err(SpriteError::Decode { .. })
        ));
        let big = dir.join("big.png");
        image::RgbaImage::new(80, 2).save(&big).unwrap();
        assert!(matches!(
            Sprite::from_png(&big),
            Err(SpriteError::TooLarge { .. })
        ));
        let ok = dir.join("ok.png");
        let mut img = image::RgbaImage::new(2, 1);
        img.put_pixel(1, 0, image::Rgba([255, 0, 0, 255]));
        img.save(&ok).unwrap();
        let s = Sprite::from_png(&ok).unwrap();
        assert_eq!(
            s.pixels,
            vec![SpritePixel {
                dx: 1,
                dy: 0,
                color: Rgb::new(255, 0, 0)
            }]
        );
    }
}

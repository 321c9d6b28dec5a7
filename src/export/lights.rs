//! Skybrush light programs: the bytecode a `.skyc` file stores per drone (base64 in
//! `lights.data`), its encoder from our [`LightKey`]s and a decoder that evaluates a program at
//! any time.
//!
//! A program runs on the show clock in frames of 20 ms ([`FRAMES_PER_SECOND`] = 50). Durations
//! and times are unsigned LEB128 integers counting frames. Opcodes read and written here:
//!
//! | bytes            | meaning                                              |
//! |------------------|------------------------------------------------------|
//! | `00`             | end (the last colour stays)                          |
//! | `02 d`           | sleep `d` frames (keep the colour)                   |
//! | `03 t`           | wait until frame `t` (keep the colour)               |
//! | `04 r g b d`     | set the colour and hold it `d` frames                |
//! | `06 d`           | black, held `d` frames                               |
//! | `08 r g b d`     | fade linearly from the current colour over `d` frames |
//!
//! The encoder writes only `04`, `06` and `00`: our lights are steps, not fades.

use super::ExportError;
use crate::model::{LightKey, Rgb};

/// Light program frames per second: times are quantised to 20 ms.
pub const FRAMES_PER_SECOND: u32 = 50;

const OP_END: u8 = 0x00;
const OP_SLEEP: u8 = 0x02;
const OP_WAIT_UNTIL: u8 = 0x03;
const OP_SET_COLOR: u8 = 0x04;
const OP_SET_BLACK: u8 = 0x06;
const OP_FADE_TO_COLOR: u8 = 0x08;

/// Appends `value` as unsigned LEB128: seven bits per byte, least significant first, the high bit
/// set on every byte but the last.
pub fn write_leb128(out: &mut Vec<u8>, mut value: u64) {
    loop {
        let byte = (value & 0x7f) as u8;
        value >>= 7;
        if value == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// Reads an unsigned LEB128 integer at `*pos`, advancing `*pos` past it.
pub fn read_leb128(bytes: &[u8], pos: &mut usize) -> Result<u64, ExportError> {
    let start = *pos;
    let mut value: u64 = 0;
    let mut shift = 0u32;
    loop {
        let Some(&byte) = bytes.get(*pos) else {
            return Err(bad(start, "the program ends inside a number"));
        };
        *pos += 1;
        if shift >= 64 || (shift == 63 && byte & 0x7f > 1) {
            return Err(bad(start, "number does not fit 64 bits"));
        }
        value |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return Ok(value);
        }
        shift += 7;
    }
}

fn bad(offset: usize, message: impl Into<String>) -> ExportError {
    ExportError::BadLightProgram {
        offset,
        message: message.into(),
    }
}

/// The light frame nearest to `t` seconds (times before 0 give frame 0). Quantising moves a
/// change by at most half a frame, 10 ms.
pub fn frame_at(t: f64) -> u64 {
    (t * FRAMES_PER_SECOND as f64).round().max(0.0) as u64
}

/// Encodes light keys (times in seconds on the show clock) as a program that runs until `end`
/// seconds: each key's time is rounded to the nearest 20 ms frame; of several keys falling in the
/// same frame the last wins; the drone is dark before the first key. Set-and-hold runs (`04`),
/// dark runs (`06`), then `00`.
pub fn encode_lights(keys: &[LightKey], end: f64) -> Vec<u8> {
    // Quantise, let the later of two keys in one frame win and merge equal neighbours.
    let mut steps: Vec<(u64, Rgb)> = Vec::with_capacity(keys.len() + 1);
    steps.push((0, Rgb::BLACK));
    for k in keys {
        let f = frame_at(k.t);
        match steps.last_mut() {
            Some(last) if last.0 >= f => last.1 = k.color,
            _ => steps.push((f, k.color)),
        }
        let n = steps.len();
        if n >= 2 && steps[n - 2].1 == steps[n - 1].1 {
            steps.pop();
        }
    }
    let end_frame = frame_at(end);
    let mut out = Vec::with_capacity(steps.len() * 6 + 1);
    for (i, &(start, color)) in steps.iter().enumerate() {
        let next = steps.get(i + 1).map_or(end_frame.max(start), |s| s.0);
        let hold = next - start;
        if i == 0 && color.is_dark() && hold == 0 {
            continue;
        }
        if color.is_dark() {
            out.push(OP_SET_BLACK);
        } else {
            out.push(OP_SET_COLOR);
            out.extend_from_slice(&color.0);
        }
        write_leb128(&mut out, hold);
    }
    out.push(OP_END);
    out
}

/// One piece of a decoded light program: from frame `start` for `frames` frames the colour goes
/// linearly from `from` to `to` (equal for a hold).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct LightSegment {
    /// First frame.
    pub start: u64,
    /// Length in frames (0 for an instant colour change).
    pub frames: u64,
    /// Colour at `start`.
    pub from: Rgb,
    /// Colour at `start + frames` (and after, until the next segment).
    pub to: Rgb,
}

/// A decoded light program that can be evaluated at any time.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct LightProgram {
    segments: Vec<LightSegment>,
}

impl LightProgram {
    /// The pieces in order of time.
    pub fn segments(&self) -> &[LightSegment] {
        &self.segments
    }

    /// The frame at which the program ends.
    pub fn end_frame(&self) -> u64 {
        self.segments.last().map_or(0, |s| s.start + s.frames)
    }

    /// The colour at `t` seconds on the show clock: black before the program starts, the last
    /// colour after it ends, fades interpolated per channel and rounded.
    pub fn color_at(&self, t: f64) -> Rgb {
        let f = t * FRAMES_PER_SECOND as f64;
        let i = self.segments.partition_point(|s| (s.start as f64) <= f);
        if i == 0 {
            return Rgb::BLACK;
        }
        let s = &self.segments[i - 1];
        let into = f - s.start as f64;
        if s.frames == 0 || into >= s.frames as f64 || s.from == s.to {
            return s.to;
        }
        let u = into / s.frames as f64;
        let mut c = [0u8; 3];
        for (k, out) in c.iter_mut().enumerate() {
            let (a, b) = (s.from.0[k] as f64, s.to.0[k] as f64);
            *out = (a + (b - a) * u).round().clamp(0.0, 255.0) as u8;
        }
        Rgb(c)
    }
}

/// Decodes a light program (the opcodes in the module docs). Unknown opcodes and truncated
/// programs are errors naming the byte offset; a program without `00` ends at its last byte.
pub fn decode_lights(bytes: &[u8]) -> Result<LightProgram, ExportError> {
    let mut segments = Vec::new();
    let mut pos = 0usize;
    let mut frame: u64 = 0;
    let mut color = Rgb::BLACK;
    let rgb = |pos: &mut usize| -> Result<Rgb, ExportError> {
        let c = bytes
            .get(*pos..*pos + 3)
            .ok_or_else(|| bad(*pos, "the program ends inside a colour"))?;
        *pos += 3;
        Ok(Rgb([c[0], c[1], c[2]]))
    };
    while pos < bytes.len() {
        let at = pos;
        let op = bytes[pos];
        pos += 1;
        let (from, to, frames) = match op {
            OP_END => break,
            OP_SLEEP => (color, color, read_leb128(bytes, &mut pos)?),
            OP_WAIT_UNTIL => {
                let until = read_leb128(bytes, &mut pos)?;
                (color, color, until.saturating_sub(frame))
            }
            OP_SET_COLOR => {
                let c = rgb(&mut pos)?;
                (c, c, read_leb128(bytes, &mut pos)?)
            }
            OP_SET_BLACK => (Rgb::BLACK, Rgb::BLACK, read_leb128(bytes, &mut pos)?),
            OP_FADE_TO_COLOR => {
                let c = rgb(&mut pos)?;
                (color, c, read_leb128(bytes, &mut pos)?)
            }
            other => return Err(bad(at, format!("unknown opcode {other:#04x}"))),
        };
        segments.push(LightSegment {
            start: frame,
            frames,
            from,
            to,
        });
        frame = frame
            .checked_add(frames)
            .ok_or_else(|| bad(at, "time overflows"))?;
        color = to;
    }
    Ok(LightProgram { segments })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leb(v: u64) -> Vec<u8> {
        let mut out = Vec::new();
        write_leb128(&mut out, v);
        out
    }

    #[test]
    fn leb128_known_values_and_round_trip() {
        assert_eq!(leb(0), [0x00]);
        assert_eq!(leb(50), [0x32]);
        assert_eq!(leb(127), [0x7f]);
        assert_eq!(leb(128), [0x80, 0x01]);
        assert_eq!(leb(300), [0xac, 0x02]);
        assert_eq!(leb(624_485), [0xe5, 0x8e, 0x26]);
        for v in [0, 1, 127, 128, 16_383, 16_384, 1 << 40, u64::MAX] {
            let bytes = leb(v);
            let mut pos = 0;
            assert_eq!(read_leb128(&bytes, &mut pos).unwrap(), v);
            assert_eq!(pos, bytes.len());
        }
        let mut pos = 0;
        assert!(read_leb128(&[0x80], &mut pos).is_err());
    }

    #[test]
    fn the_issue_example_decodes_to_red_then_a_fade_to_blue() {
        let bytes = [
            0x04, 0xFF, 0x00, 0x00, 0x32, 0x08, 0x00, 0x00, 0xFF, 0x64, 0x00,
        ];
        let p = decode_lights(&bytes).unwrap();
        assert_eq!(p.end_frame(), 150);
        let red = Rgb::new(255, 0, 0);
        let blue = Rgb::new(0, 0, 255);
        assert_eq!(p.color_at(0.0), red);
        assert_eq!(p.color_at(0.99), red);
        assert_eq!(p.color_at(1.0), red); // the fade starts from red
        assert_eq!(p.color_at(2.0), Rgb::new(128, 0, 128));
        assert_eq!(p.color_at(3.0), blue);
        assert_eq!(p.color_at(10.0), blue);
        assert_eq!(
            p.segments(),
            &[
                LightSegment {
                    start: 0,
                    frames: 50,
                    from: red,
                    to: red
                },
                LightSegment {
                    start: 50,
                    frames: 100,
                    from: red,
                    to: blue
                },
            ]
        );
    }

    #[test]
    fn encoder_writes_set_and_hold_runs() {
        let red = Rgb::new(255, 0, 0);
        let blue = Rgb::new(0, 0, 255);
        let keys = [
            LightKey { t: 0.0, color: red },
            LightKey {
                t: 1.0,
                color: blue,
            },
        ];
        let bytes = encode_lights(&keys, 3.0);
        assert_eq!(bytes[..5], [0x04, 0xFF, 0x00, 0x00, 0x32]);
        assert_eq!(
            bytes,
            [0x04, 0xFF, 0, 0, 0x32, 0x04, 0, 0, 0xFF, 0x64, 0x00]
        );
        // Dark first, a dark run in the middle, keys off the 20 ms grid.
        let keys = [
            LightKey { t: 0.5, color: red },
            LightKey {
                t: 0.761,
                color: Rgb::BLACK,
            },
            LightKey {
                t: 1.009,
                color: blue,
            },
        ];
        let bytes = encode_lights(&keys, 2.0);
        assert_eq!(
            bytes,
            [
                0x06, 25, 0x04, 0xFF, 0, 0, 13, 0x06, 12, 0x04, 0, 0, 0xFF, 50, 0x00
            ]
        );
        let p = decode_lights(&bytes).unwrap();
        assert_eq!(p.color_at(0.49), Rgb::BLACK);
        assert_eq!(p.color_at(0.51), red);
        assert_eq!(p.color_at(0.77), Rgb::BLACK);
        assert_eq!(p.color_at(1.01), blue);
        assert_eq!(p.color_at(5.0), blue);
    }

    #[test]
    fn keys_in_one_frame_keep_the_last_and_unknown_opcodes_are_refused() {
        let red = Rgb::new(255, 0, 0);
        let keys = [
            LightKey {
                t: 0.100,
                color: red,
            },
            LightKey {
                t: 0.105,
                color: Rgb::WHITE,
            },
        ];
        let p = decode_lights(&encode_lights(&keys, 1.0)).unwrap();
        assert_eq!(p.color_at(0.5), Rgb::WHITE);
        let err = decode_lights(&[0x04, 1, 2, 3, 4, 0x42])
            .unwrap_err()
            .to_string();
        assert!(err.contains("byte 5") && err.contains("0x42"), "{err}");
        assert!(decode_lights(&[0x04, 1, 2]).is_err());
        // Wait-until and sleep keep the colour.
        let p = decode_lights(&[0x04, 9, 9, 9, 0, 0x03, 100, 0x02, 50, 0x06, 0]).unwrap();
        assert_eq!(p.color_at(2.5), Rgb::new(9, 9, 9));
        assert_eq!(p.color_at(3.0), Rgb::BLACK);
    }
}

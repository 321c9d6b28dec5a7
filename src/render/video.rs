//! Recording videos offscreen at a fixed frame rate: mp4 through the system `ffmpeg`, GIF with
//! the `image` crate's encoder, or a folder of PNG frames.

use super::offscreen::OffscreenRenderer;
use super::{Camera, DroneVisual, RenderError, RenderOptions, Scene};
use image::RgbaImage;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

/// Most frames one recording may have (an hour at 60 fps).
const MAX_FRAMES: f64 = 216_000.0;

/// What [`record_video`] writes.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum VideoFormat {
    /// H.264 (or MPEG-4 part 2 where `ffmpeg` lacks libx264) in an mp4 file, via `ffmpeg`.
    Mp4,
    /// An animated GIF that loops.
    Gif,
    /// A folder of `frame_00000.png`, `frame_00001.png`, ….
    PngFrames,
}

impl VideoFormat {
    /// The format for `path`: a path ending in `/` or an existing folder means PNG frames,
    /// otherwise the extension decides (`.mp4`, `.gif`).
    pub fn for_path(path: &Path) -> Result<VideoFormat, RenderError> {
        let s = path.as_os_str().to_string_lossy();
        if s.ends_with('/') || s.ends_with(std::path::MAIN_SEPARATOR) || path.is_dir() {
            return Ok(VideoFormat::PngFrames);
        }
        match path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
        {
            Some(e) if e == "mp4" => Ok(VideoFormat::Mp4),
            Some(e) if e == "gif" => Ok(VideoFormat::Gif),
            _ => Err(RenderError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// What a recording produced.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordSummary {
    /// The file or folder written.
    pub path: PathBuf,
    /// Its format.
    pub format: VideoFormat,
    /// Frames written.
    pub frames: u32,
    /// Frames per second.
    pub fps: u32,
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// The adapter that drew them.
    pub adapter: String,
}

/// Frames in a recording of `seconds` at `fps`: `round(seconds × fps)`, at least 1.
pub fn frame_count(seconds: f64, fps: u32) -> Result<u32, RenderError> {
    let n = (seconds * fps as f64).round();
    if !(seconds.is_finite() && seconds > 0.0 && fps > 0) || n > MAX_FRAMES {
        return Err(RenderError::InvalidRecording { seconds, fps });
    }
    Ok(n.max(1.0) as u32)
}

/// Renders `seconds` of video at `fps` frames per second, `width`×`height`, into `out` (format
/// by [`VideoFormat::for_path`]). Frame `i` shows `scene_at(i / fps)`; nothing reads the wall
/// clock, so the same call gives the same frames. A progress bar goes to stderr when it is a
/// terminal. On error nothing is left at `out` (files are written under a temporary name and
/// renamed at the end; PNG frames already written are removed).
pub fn record_video(
    out: &Path,
    seconds: f64,
    fps: u32,
    width: u32,
    height: u32,
    options: RenderOptions,
    mut scene_at: impl FnMut(f64) -> (Vec<DroneVisual>, Camera),
) -> Result<RecordSummary, RenderError> {
    let frames = frame_count(seconds, fps)?;
    let format = VideoFormat::for_path(out)?;
    let encoder = match format {
        VideoFormat::Mp4 => Some(ffmpeg_encoder()?),
        _ => None,
    };
    let mut renderer = OffscreenRenderer::new(width, height, options)?;
    renderer.set_frame_interval(1.0 / fps as f64);
    let mut sink = Sink::open(out, format, encoder, fps, width, height)?;

    let bar = indicatif::ProgressBar::new(frames as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames, {eta} left")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!("recording {}", out.display()));
    let mut run = || -> Result<(), RenderError> {
        for i in 0..frames {
            let (drones, camera) = scene_at(i as f64 / fps as f64);
            let image = renderer.render(&Scene::new(&drones, camera))?;
            sink.push(i, &image)?;
            bar.inc(1);
        }
        Ok(())
    };
    let result = run();
    bar.finish_and_clear();
    match result {
        Ok(()) => sink.finish()?,
        Err(e) => {
            sink.abort();
            return Err(e);
        }
    }
    Ok(RecordSummary {
        path: out.to_path_buf(),
        format,
        frames,
        fps,
        width,
        height,
        adapter: renderer.adapter(),
    })
}

/// The video encoder `ffmpeg` offers: libx264 when it has it, else mpeg4.
/// [`RenderError::FfmpegMissing`] when there is no `ffmpeg` on the PATH.
fn ffmpeg_encoder() -> Result<&'static str, RenderError> {
    let output = Command::new("ffmpeg")
        .args(["-hide_banner", "-encoders"])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output();
    match output {
        Ok(o) if String::from_utf8_lossy(&o.stdout).contains(" libx264 ") => Ok("libx264"),
        Ok(_) => Ok("mpeg4"),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(RenderError::FfmpegMissing),
        Err(e) => Err(RenderError::io("ffmpeg", e)),
    }
}

/// Where frames go.
enum Sink {
    Png {
        dir: PathBuf,
        written: Vec<PathBuf>,
    },
    Gif {
        encoder: Box<image::codecs::gif::GifEncoder<BufWriter<File>>>,
        delay: image::Delay,
        partial: PathBuf,
        out: PathBuf,
    },
    Ffmpeg {
        child: Child,
        stdin: Option<ChildStdin>,
        stderr: Option<std::thread::JoinHandle<String>>,
        partial: PathBuf,
        out: PathBuf,
    },
}

/// `dir/name.ext` → `dir/.name.ext.partial`.
fn partial_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "video".into());
    out.with_file_name(format!(".{name}.partial"))
}

fn image_error(path: &Path, e: impl std::fmt::Display) -> RenderError {
    RenderError::Image {
        path: path.to_path_buf(),
        detail: e.to_string(),
    }
}

impl Sink {
    fn open(
        out: &Path,
        format: VideoFormat,
        encoder: Option<&str>,
        fps: u32,
        width: u32,
        height: u32,
    ) -> Result<Sink, RenderError> {
        match format {
            VideoFormat::PngFrames => {
                std::fs::create_dir_all(out).map_err(|e| RenderError::io(out, e))?;
                Ok(Sink::Png {
                    dir: out.to_path_buf(),
                    written: Vec::new(),
                })
            }
            VideoFormat::Gif => {
                let partial = partial_path(out);
                let file = File::create(&partial).map_err(|e| RenderError::io(&partial, e))?;
                let mut encoder =
                    image::codecs::gif::GifEncoder::new_with_speed(BufWriter::new(file), 10);
                if let Err(e) = encoder.set_repeat(image::codecs::gif::Repeat::Infinite) {
                    let _ = std::fs::remove_file(&partial);
                    return Err(image_error(out, e));
                }
                Ok(Sink::Gif {
                    encoder: Box::new(encoder),
                    delay: image::Delay::from_numer_denom_ms(1000, fps),
                    partial,
                    out: out.to_path_buf(),
                })
            }
            VideoFormat::Mp4 => {
                let partial = partial_path(out);
                let size = format!("{width}x{height}");
                let rate = fps.to_string();
                let mut cmd = Command::new("ffmpeg");
                cmd.args(["-hide_banner", "-loglevel", "error", "-nostdin", "-y"])
                    .args([
                        "-f",
                        "rawvideo",
                        "-pix_fmt",
                        "rgba",
                        "-s",
                        &size,
                        "-framerate",
                        &rate,
                    ])
                    .args(["-i", "-"])
                    // yuv420p needs even sides.
                    .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
                    .args(["-c:v", encoder.unwrap_or("libx264"), "-pix_fmt", "yuv420p"]);
                if encoder == Some("libx264") {
                    cmd.args(["-preset", "medium", "-crf", "18"]);
                } else {
                    cmd.args(["-q:v", "3"]);
                }
                cmd.args([
                    "-fflags",
                    "+bitexact",
                    "-flags:v",
                    "+bitexact",
                    "-map_metadata",
                    "-1",
                ])
                .args(["-f", "mp4"])
                .arg(&partial)
                .stdin(Stdio::piped())
                .stdout(Stdio::null())
                .stderr(Stdio::piped());
                // `-nostdin` stops ffmpeg reading keys from the terminal; `-i -` still reads frames.
                let mut child = cmd.spawn().map_err(|e| {
                    if e.kind() == std::io::ErrorKind::NotFound {
                        RenderError::FfmpegMissing
                    } else {
                        RenderError::io("ffmpeg", e)
                    }
                })?;
                let stdin = child.stdin.take();
                let stderr = child.stderr.take().map(|mut s| {
                    std::thread::spawn(move || {
                        let mut text = String::new();
                        let _ = s.read_to_string(&mut text);
                        text
                    })
                });
                Ok(Sink::Ffmpeg {
                    child,
                    stdin,
                    stderr,
                    partial,
                    out: out.to_path_buf(),
                })
            }
        }
    }

    fn push(&mut self, index: u32, image: &RgbaImage) -> Result<(), RenderError> {
        match self {
            Sink::Png { dir, written } => {
                let path = dir.join(format!("frame_{index:05}.png"));
                image.save(&path).map_err(|e| image_error(&path, e))?;
                written.push(path);
                Ok(())
            }
            Sink::Gif {
                encoder,
                delay,
                partial,
                ..
            } => {
                let frame = image::Frame::from_parts(image.clone(), 0, 0, *delay);
                encoder
                    .encode_frame(frame)
                    .map_err(|e| image_error(partial, e))
            }
            Sink::Ffmpeg { stdin, .. } => {
                let pipe = stdin.as_mut().ok_or_else(|| RenderError::Ffmpeg {
                    status: "closed".into(),
                    stderr: "ffmpeg's input is closed".into(),
                })?;
                if pipe.write_all(image.as_raw()).is_err() {
                    // ffmpeg stopped reading: report why.
                    return Err(self.ffmpeg_failure());
                }
                Ok(())
            }
        }
    }

    /// Waits for ffmpeg and turns what it said into an error.
    fn ffmpeg_failure(&mut self) -> RenderError {
        if let Sink::Ffmpeg {
            child,
            stdin,
            stderr,
            ..
        } = self
        {
            drop(stdin.take());
            let status = child
                .wait()
                .map(|s| s.to_string())
                .unwrap_or_else(|e| e.to_string());
            let text = stderr
                .take()
                .and_then(|h| h.join().ok())
                .unwrap_or_default();
            let tail: String = text
                .lines()
                .rev()
                .take(5)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<Vec<_>>()
                .join(" | ");
            return RenderError::Ffmpeg {
                status,
                stderr: tail,
            };
        }
        RenderError::Ffmpeg {
            status: "unknown".into(),
            stderr: String::new(),
        }
    }

    fn finish(mut self) -> Result<(), RenderError> {
        match &mut self {
            Sink::Png { .. } => Ok(()),
            Sink::Gif { .. } => {
                let Sink::Gif {
                    encoder,
                    partial,
                    out,
                    ..
                } = self
                else {
                    unreachable!()
                };
                // Dropping the encoder writes the GIF trailer and flushes the file.
                drop(encoder);
                std::fs::rename(&partial, &out).map_err(|e| {
                    let _ = std::fs::remove_file(&partial);
                    RenderError::io(&out, e)
                })
            }
            Sink::Ffmpeg { stdin, child, .. } => {
                drop(stdin.take());
                let ok = child.wait().map(|s| s.success()).unwrap_or(false);
                if !ok {
                    let e = self.ffmpeg_failure();
                    self.abort();
                    return Err(e);
                }
                if let Sink::Ffmpeg { partial, out, .. } = &self {
                    std::fs::rename(partial, out).map_err(|e| {
                        let _ = std::fs::remove_file(partial);
                        RenderError::io(out, e)
                    })?;
                }
                Ok(())
            }
        }
    }

    /// Removes whatever was written.
    fn abort(self) {
        match self {
            Sink::Png { written, .. } => {
                for p in written {
                    let _ = std::fs::remove_file(p);
                }
            }
            Sink::Gif {
                encoder, partial, ..
            } => {
                drop(encoder);
                let _ = std::fs::remove_file(partial);
            }
            Sink::Ffmpeg {
                mut child,
                stdin,
                partial,
                ..
            } => {
                drop(stdin);
                let _ = child.kill();
                let _ = child.wait();
                let _ = std::fs::remove_file(partial);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_and_frame_counts() {
        assert_eq!(
            VideoFormat::for_path(Path::new("a.mp4")).unwrap(),
            VideoFormat::Mp4
        );
        assert_eq!(
            VideoFormat::for_path(Path::new("a.GIF")).unwrap(),
            VideoFormat::Gif
        );
        assert_eq!(
            VideoFormat::for_path(Path::new("frames/")).unwrap(),
            VideoFormat::PngFrames
        );
        assert!(VideoFormat::for_path(Path::new("a.avi")).is_err());
        assert_eq!(frame_count(2.0, 30).unwrap(), 60);
        assert_eq!(frame_count(0.001, 30).unwrap(), 1);
        assert!(frame_count(0.0, 30).is_err());
        assert!(frame_count(1.0, 0).is_err());
        assert!(frame_count(f64::NAN, 30).is_err());
    }
}

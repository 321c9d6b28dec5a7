use std::path::PathBuf;

/// Why the renderer could not draw, record or open a window.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No GPU adapter on any backend tried (usually: Mesa's software drivers are missing).
    #[error(
        "no GPU adapter found (tried {tried}): install Mesa's software drivers \
         (apt-get install mesa-vulkan-drivers libvulkan1) or set WGPU_BACKEND=gl"
    )]
    NoAdapter {
        /// The backends tried, e.g. "vulkan, gl".
        tried: String,
    },
    /// The adapter refused to create a device.
    #[error("the {adapter} adapter could not create a device: {detail}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// wgpu's message.
        detail: String,
    },
    /// wgpu reported an error while drawing (a bug in the renderer, or a lost device).
    #[error("GPU error: {detail}")]
    Gpu {
        /// wgpu's message.
        detail: String,
    },
    /// Neither `DISPLAY` nor `WAYLAND_DISPLAY` is set: there is no screen to open a window on.
    #[error(
        "no display: set DISPLAY or WAYLAND_DISPLAY, or render offscreen with `swarmcade record`"
    )]
    NoDisplay,
    /// The windowing system failed.
    #[error("window: {detail}")]
    Window {
        /// winit's or wgpu's message.
        detail: String,
    },
    /// A width or height of zero, or one beyond what the adapter supports.
    #[error("image size {width}×{height} is not drawable (each side must be 1..={max})")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// The adapter's largest texture side.
        max: u32,
    },
    /// A camera with a non-finite eye or target, or with the eye on the target.
    #[error("camera is degenerate (eye {eye:?}, target {target:?})")]
    InvalidCamera {
        /// Eye position.
        eye: [f32; 3],
        /// Look-at point.
        target: [f32; 3],
    },
    /// Recording parameters that give no frames (zero or non-finite duration, zero fps).
    #[error("cannot record {seconds} s at {fps} fps: both must be positive")]
    InvalidRecording {
        /// Requested duration.
        seconds: f64,
        /// Requested frame rate.
        fps: u32,
    },
    /// The output path's extension is neither .mp4, .gif nor a folder.
    #[error(
        "cannot tell the video format of {path}: use FILE.mp4, FILE.gif or a folder (DIR/) for PNG frames"
    )]
    UnknownFormat {
        /// The output path.
        path: PathBuf,
    },
    /// mp4 output needs the system `ffmpeg`, and it is not on the PATH.
    #[error(
        "mp4 output needs the `ffmpeg` program, which was not found: install it \
         (apt-get install ffmpeg), or record to FILE.gif or a folder of PNG frames (DIR/)"
    )]
    FfmpegMissing,
    /// `ffmpeg` ran but failed.
    #[error("ffmpeg failed ({status}): {stderr}")]
    Ffmpeg {
        /// Its exit status.
        status: String,
        /// The end of what it printed.
        stderr: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Encoding or decoding an image (PNG, GIF) failed.
    #[error("{}: {detail}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The codec's message.
        detail: String,
    },
}

impl RenderError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> RenderError {
        RenderError::Io {
            path: path.into(),
            source,
        }
    }
}

use super::frame::FrameRenderer;
use super::gpu::Gpu;
use super::{RenderError, RenderOptions, Scene};

/// The format of offscreen images: 8-bit sRGB, as PNG stores it.
const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Renders scenes headless into images, through the same frame renderer as the window: for
/// screenshots, screenshot tests, videos and benches. Software drivers (lavapipe, llvmpipe)
/// work.
///
/// ```no_run
/// use swarmcade::model::Rgb;
/// use swarmcade::render::{Camera, DroneVisual, OffscreenRenderer, RenderOptions, Scene};
/// use glam::Vec3;
///
/// let drones = [DroneVisual { position: Vec3::new(0.0, 0.0, 40.0), color: Rgb::new(255, 40, 40) }];
/// let camera = Camera::audience(Vec3::new(-20.0, 0.0, 20.0), Vec3::new(20.0, 0.0, 60.0));
/// let mut renderer = OffscreenRenderer::new(640, 360, RenderOptions::default())?;
/// let image = renderer.render(&Scene::new(&drones, camera))?;
/// image.save("shot.png").unwrap();
/// # Ok::<(), swarmcade::render::RenderError>(())
/// ```
pub struct OffscreenRenderer {
    gpu: Gpu,
    frame: FrameRenderer,
    width: u32,
    height: u32,
    target: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

/// Rejects a size of zero or one beyond `max`.
pub(crate) fn check_size(width: u32, height: u32, max: u32) -> Result<(), RenderError> {
    if width == 0 || height == 0 || width > max || height > max {
        Err(RenderError::InvalidSize { width, height, max })
    } else {
        Ok(())
    }
}

impl OffscreenRenderer {
    /// A renderer of `width`×`height` images on the first adapter found (see
    /// [`RenderError::NoAdapter`] when there is none).
    pub fn new(
        width: u32,
        height: u32,
        options: RenderOptions,
    ) -> Result<OffscreenRenderer, RenderError> {
        check_size(
            width,
            height,
            wgpu::Limits::default().max_texture_dimension_2d,
        )?;
        let gpu = Gpu::headless()?;
        check_size(width, height, gpu.device.limits().max_texture_dimension_2d)?;
        let frame = FrameRenderer::new(&gpu, OUTPUT_FORMAT, width, height, options);
        let (target, view, readback, padded_row) = Self::output(&gpu.device, width, height);
        gpu.take_error()?;
        Ok(OffscreenRenderer {
            gpu,
            frame,
            width,
            height,
            target,
            view,
            readback,
            padded_row,
        })
    }

    fn output(
        device: &wgpu::Device,
        width: u32,
        height: u32,
    ) -> (wgpu::Texture, wgpu::TextureView, wgpu::Buffer, u32) {
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen output"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OUTPUT_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = target.create_view(&wgpu::TextureViewDescriptor::default());
        // Rows of a texture-to-buffer copy are padded to 256 bytes.
        let padded_row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        (target, view, readback, padded_row)
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The adapter drawing, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) on Vulkan".
    pub fn adapter(&self) -> String {
        self.gpu.describe_adapter()
    }

    /// The options in use.
    pub fn options(&self) -> RenderOptions {
        self.frame.options()
    }

    /// Changes the options for the next frames.
    pub fn set_options(&mut self, options: RenderOptions) {
        self.frame.set_options(options);
    }

    /// Sets the seconds between successive frames (default 1/30), which the light trails fade
    /// by. Offscreen frames never read the wall clock, so a sequence of renders is
    /// deterministic.
    pub fn set_frame_interval(&mut self, seconds: f64) {
        self.frame.set_frame_interval(seconds);
    }

    /// Clears the light trails: the next frame starts them from nothing.
    pub fn reset_trails(&mut self) {
        self.frame.reset_trails();
    }

    /// Renders `scene` and waits for the GPU, without reading the image back (for benches and
    /// warming up).
    pub fn draw(&mut self, scene: &Scene<'_>) -> Result<(), RenderError> {
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        self.frame
            .encode(&self.gpu, &mut encoder, &self.view, scene)?;
        self.gpu.queue.submit([encoder.finish()]);
        self.wait()?;
        self.gpu.take_error()
    }

    fn wait(&self) -> Result<(), RenderError> {
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Gpu {
                detail: e.to_string(),
            })
    }

    /// Renders `scene` into an image.
    pub fn render(&mut self, scene: &Scene<'_>) -> Result<image::RgbaImage, RenderError> {
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        self.frame
            .encode(&self.gpu, &mut encoder, &self.view, scene)?;
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.target,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        self.gpu.take_error()?;
        match rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                return Err(RenderError::Gpu {
                    detail: e.to_string(),
                });
            }
            Err(_) => {
                return Err(RenderError::Gpu {
                    detail: "the readback buffer was never mapped".into(),
                });
            }
        }
        let row = (self.width * 4) as usize;
        let mut pixels = Vec::with_capacity(row * self.height as usize);
        {
            let mapped = self
                .readback
                .get_mapped_range(..)
                .map_err(|e| RenderError::Gpu {
                    detail: e.to_string(),
                })?;
            for chunk in mapped.chunks_exact(self.padded_row as usize) {
                pixels.extend_from_slice(&chunk[..row]);
            }
        }
        self.readback.unmap();
        image::RgbaImage::from_raw(self.width, self.height, pixels).ok_or_else(|| {
            RenderError::Gpu {
                detail: "readback returned the wrong number of bytes".into(),
            }
        })
    }
}

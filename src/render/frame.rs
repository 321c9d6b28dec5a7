//! The frame renderer both the window and the offscreen path draw through: pipelines, the
//! intermediate targets and the passes of one frame.
//!
//! Passes, in order:
//! 0. background (only when the camera, size or exposure changed) → a cached HDR texture:
//!    procedural sky, stars, ground and horizon, and a tone-mapped copy in the output format;
//!    each frame copies the HDR one into the HDR target (a memcpy) where drones can light;
//! 1. drones → HDR (Rgba16Float, full resolution): one instanced draw, premultiplied alpha (LED
//!    glow adds, dark bodies cover the sky);
//! 2. trails (optional) → a half-resolution accumulation texture: fade by
//!    `exp(-dt / trail_seconds)`, then the LEDs again, glow only;
//! 3. bloom (optional, `bloom.rs`): bright pass HDR → quarter resolution, blur there and at an
//!    eighth, both levels merged into one quarter-resolution RGBA8 texture, in five passes;
//! 4. composite → output: HDR plus bloom and trails, exposure, ACES tone mapping, sRGB; where no
//!    drone can light (`region.rs`) the tone-mapped background instead;
//! 5. overlay (when there is text): glyph quads over the output.
//!
//! The per-pixel passes (the copy, the bloom, the composite) run only on the part of the frame
//! that drones can change, `region::lit`: on CPU drivers they cost per pixel drawn.

use super::bloom::{self, BloomLayouts, BloomPipelines, BloomTargets};
use super::font::{self, GlyphInstance};
use super::gpu::Gpu;
use super::region::{self, BLOOM_REACH_PX, Lit, PixelRect};
use super::{RenderError, RenderOptions, Scene};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// Format of the HDR scene, trail and bloom targets.
pub(super) const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The uniform block `Globals` of `shaders/common.wgsl`.
#[repr(C)]
#[derive(Copy, Clone, Debug, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    inv_view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    viewport: [f32; 4],
    sprite: [f32; 4],
    post: [f32; 4],
    flags: [f32; 4],
}

/// One drone as the drone shader reads it: 16 bytes. The shader reads it as a `vec4<u32>`: the
/// position's bits and the colour's four bytes; alpha 0 marks padding.
#[repr(C)]
#[derive(Copy, Clone, Debug, Pod, Zeroable)]
struct GpuDrone {
    position: [f32; 3],
    color: [u8; 4],
}

/// Drones per instance of the one instanced draw (the eight `@location`s of `DroneBatch` in
/// `shaders/drones.wgsl`). CPU drivers run the vertex pipeline once per instance; one drone per
/// instance made that overhead a fifth of the drones' cost on lavapipe.
const DRONES_PER_INSTANCE: usize = 8;

/// A drone that is not there: pads the last instance.
const ABSENT: GpuDrone = GpuDrone {
    position: [0.0; 3],
    color: [0; 4],
};

/// Which variant of a shader to build: constants prepended to the source, so the driver drops
/// the dead side of each branch (CPU drivers execute both sides of a branch otherwise).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
struct Variant {
    bloom: bool,
    trails: bool,
    srgb_by_hand: bool,
}

impl Variant {
    fn index(self) -> usize {
        usize::from(self.bloom) | usize::from(self.trails) << 1
    }
}

/// A shader module's source: the variant's constants, the shared block, the pass's own file.
fn shader(device: &wgpu::Device, label: &str, body: &str, v: Variant) -> wgpu::ShaderModule {
    const COMMON: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/common.wgsl"));
    let source = format!(
        "const BLOOM: bool = {};\nconst TRAILS: bool = {};\nconst SRGB_BY_HAND: bool = {};\n{COMMON}\n{body}",
        v.bloom, v.trails, v.srgb_by_hand
    );
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// One intermediate render target.
pub(super) struct Target {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    /// Bind group (group 1) to sample it as a bloom source.
    pub source: wgpu::BindGroup,
}

/// All size-dependent targets.
struct Targets {
    width: u32,
    height: u32,
    background: Target,
    /// The background tone-mapped, in the output format: what pixels no drone lights show.
    background_ldr: Target,
    hdr: Target,
    trail: Target,
    bloom: BloomTargets,
    composite: wgpu::BindGroup,
    /// The composite's bindings with the background in place of the HDR scene, to make
    /// `background_ldr`.
    composite_background: wgpu::BindGroup,
}

/// What the size-dependent targets are made with.
struct TargetCtx<'a> {
    device: &'a wgpu::Device,
    source_layout: &'a wgpu::BindGroupLayout,
    composite_layout: &'a wgpu::BindGroupLayout,
    sampler: &'a wgpu::Sampler,
    output_format: wgpu::TextureFormat,
}

/// What one frame's upload left to draw.
struct Uploaded {
    /// Instances of the drone draw.
    drone_instances: u32,
    /// World bounds of the drones the main pass draws (dark ones only when shown).
    bounds: Option<(Vec3, Vec3)>,
    glyphs: u32,
}

/// Pipelines and buffers that do not depend on the image size.
pub(crate) struct FrameRenderer {
    output_format: wgpu::TextureFormat,
    options: RenderOptions,
    source_layout: wgpu::BindGroupLayout,
    composite_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    globals: wgpu::Buffer,
    globals_bg: wgpu::BindGroup,
    trail_globals: wgpu::Buffer,
    trail_globals_bg: wgpu::BindGroup,
    drone_pipeline: wgpu::RenderPipeline,
    decay_pipeline: wgpu::RenderPipeline,
    bloom: BloomPipelines,
    background_pipeline: wgpu::RenderPipeline,
    /// Copies the tone-mapped background where no drone lights (`shaders/fill.wgsl`).
    fill_pipeline: wgpu::RenderPipeline,
    /// Composite pipelines by [`Variant::index`], built when first needed.
    composite_pipelines: [Option<wgpu::RenderPipeline>; 4],
    composite_layout_pl: wgpu::PipelineLayout,
    overlay_pipeline: wgpu::RenderPipeline,
    drones: wgpu::Buffer,
    glyphs: wgpu::Buffer,
    targets: Targets,
    staging: Vec<GpuDrone>,
    glyph_staging: Vec<GlyphInstance>,
    /// Seconds between frames, for the trails' fade.
    frame_interval: f64,
    /// The camera matrix and exposure (bits) the background textures were drawn for.
    background_for: Option<([f32; 16], u32)>,
    /// The trail texture holds nothing yet (first frame, resize, or trails just turned on).
    trails_fresh: bool,
}

fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

/// Premultiplied-alpha "over".
const OVER: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
};

/// `dst * src_alpha`: fades what is there by the shader's alpha.
const FADE: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::Zero,
        dst_factor: wgpu::BlendFactor::SrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::Zero,
        dst_factor: wgpu::BlendFactor::SrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
};

/// What a render pipeline with one colour target is made of.
pub(super) struct PipelineSpec<'a> {
    pub label: &'a str,
    pub layout: &'a wgpu::PipelineLayout,
    pub module: &'a wgpu::ShaderModule,
    pub vs: &'a str,
    pub fs: &'a str,
    pub buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub topology: wgpu::PrimitiveTopology,
    pub format: wgpu::TextureFormat,
    pub blend: Option<wgpu::BlendState>,
}

pub(super) fn pipeline(device: &wgpu::Device, spec: PipelineSpec<'_>) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(spec.layout),
        vertex: wgpu::VertexState {
            module: spec.module,
            entry_point: Some(spec.vs),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: spec.topology,
            ..Default::default()
        },
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: spec.module,
            entry_point: Some(spec.fs),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: spec.format,
                blend: spec.blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn instance_buffer(device: &wgpu::Device, label: &str, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(256),
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl FrameRenderer {
    /// Pipelines for drawing into `output_format`, and targets for `width`×`height` (both
    /// already checked to be drawable).
    pub(crate) fn new(
        gpu: &Gpu,
        output_format: wgpu::TextureFormat,
        width: u32,
        height: u32,
        options: RenderOptions,
    ) -> FrameRenderer {
        let device = &gpu.device;
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(size_of::<Globals>() as u64),
                },
                count: None,
            }],
        });
        let source_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("source"),
            entries: &[texture_entry(0), sampler_entry(1)],
        });
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("composite"),
            entries: &[
                texture_entry(0),
                texture_entry(1),
                texture_entry(2),
                sampler_entry(3),
            ],
        });
        let uniform = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size_of::<Globals>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let globals = uniform("globals");
        let trail_globals = uniform("trail globals");
        let globals_group = |buffer: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("globals"),
                layout: &globals_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: buffer.as_entire_binding(),
                }],
            })
        };
        let globals_bg = globals_group(&globals);
        let trail_globals_bg = globals_group(&trail_globals);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("linear clamp"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });

        let layout = |groups: &[Option<&wgpu::BindGroupLayout>]| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: groups,
                immediate_size: 0,
            })
        };
        let plain_layout = layout(&[Some(&globals_layout)]);
        let source_pl = layout(&[Some(&globals_layout), Some(&source_layout)]);
        let composite_pl = layout(&[Some(&globals_layout), Some(&composite_layout)]);
        let merge_pl = layout(&[
            Some(&globals_layout),
            Some(&source_layout),
            Some(&source_layout),
        ]);

        let base = Variant {
            srgb_by_hand: !output_format.is_srgb(),
            ..Variant::default()
        };
        let drones_sm = shader(
            device,
            "drones",
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/drones.wgsl")),
            base,
        );
        let bloom_sm = shader(
            device,
            "bloom",
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/bloom.wgsl")),
            base,
        );
        let sky_sm = shader(
            device,
            "sky",
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/sky.wgsl")),
            base,
        );
        let overlay_sm = shader(
            device,
            "overlay",
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/overlay.wgsl")),
            base,
        );

        let drone_attrs = wgpu::vertex_attr_array![
            0 => Uint32x4, 1 => Uint32x4, 2 => Uint32x4, 3 => Uint32x4,
            4 => Uint32x4, 5 => Uint32x4, 6 => Uint32x4, 7 => Uint32x4,
        ];
        let drone_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: (DRONES_PER_INSTANCE * size_of::<GpuDrone>()) as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &drone_attrs,
        })];
        let glyph_attrs = wgpu::vertex_attr_array![0 => Float32x4, 1 => Uint32x2, 2 => Unorm8x4];
        let glyph_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: size_of::<GlyphInstance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &glyph_attrs,
        })];
        let fullscreen = |label, layout, module, fs, format, blend| {
            pipeline(
                device,
                PipelineSpec {
                    label,
                    layout,
                    module,
                    vs: "vs_fullscreen",
                    fs,
                    buffers: &[],
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    format,
                    blend,
                },
            )
        };
        let drone_pipeline = pipeline(
            device,
            PipelineSpec {
                label: "drones",
                layout: &plain_layout,
                module: &drones_sm,
                vs: "vs_drone",
                fs: "fs_drone",
                buffers: &drone_buffers,
                topology: wgpu::PrimitiveTopology::TriangleList,
                format: HDR_FORMAT,
                blend: Some(OVER),
            },
        );
        let overlay_pipeline = pipeline(
            device,
            PipelineSpec {
                label: "overlay",
                layout: &plain_layout,
                module: &overlay_sm,
                vs: "vs_glyph",
                fs: "fs_glyph",
                buffers: &glyph_buffers,
                topology: wgpu::PrimitiveTopology::TriangleStrip,
                format: output_format,
                blend: Some(OVER),
            },
        );
        let decay_pipeline = fullscreen(
            "trail decay",
            &plain_layout,
            &drones_sm,
            "fs_decay",
            HDR_FORMAT,
            Some(FADE),
        );
        let bloom = BloomPipelines::new(
            device,
            &BloomLayouts {
                source: &source_pl,
                merge: &merge_pl,
                module: &bloom_sm,
            },
        );
        let background_pipeline = fullscreen(
            "background",
            &plain_layout,
            &sky_sm,
            "fs_background",
            HDR_FORMAT,
            None,
        );
        let fill_sm = shader(
            device,
            "fill",
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/fill.wgsl")),
            base,
        );
        let fill_pipeline =
            fullscreen("fill", &source_pl, &fill_sm, "fs_fill", output_format, None);

        let targets = Self::make_targets(
            &TargetCtx {
                device,
                source_layout: &source_layout,
                composite_layout: &composite_layout,
                sampler: &sampler,
                output_format,
            },
            width,
            height,
        );
        FrameRenderer {
            output_format,
            options,
            source_layout,
            composite_layout,
            sampler,
            globals,
            globals_bg,
            trail_globals,
            trail_globals_bg,
            drone_pipeline,
            decay_pipeline,
            bloom,
            background_pipeline,
            fill_pipeline,
            composite_pipelines: [None, None, None, None],
            composite_layout_pl: composite_pl,
            overlay_pipeline,
            drones: instance_buffer(device, "drones", 1024 * size_of::<GpuDrone>() as u64),
            glyphs: instance_buffer(device, "glyphs", 512 * size_of::<GlyphInstance>() as u64),
            targets,
            staging: Vec::new(),
            glyph_staging: Vec::new(),
            frame_interval: 1.0 / 30.0,
            background_for: None,
            trails_fresh: true,
        }
    }

    fn make_targets(ctx: &TargetCtx<'_>, width: u32, height: u32) -> Targets {
        let TargetCtx {
            device,
            source_layout,
            composite_layout,
            sampler,
            output_format,
        } = *ctx;
        let target = |label: &str, div: u32, format, extra: wgpu::TextureUsages| {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: width.div_ceil(div).max(1),
                    height: height.div_ceil(div).max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | extra,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            let source = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: source_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(sampler),
                    },
                ],
            });
            Target {
                texture,
                view,
                source,
            }
        };
        let none = wgpu::TextureUsages::empty();
        let background = target("background", 1, HDR_FORMAT, wgpu::TextureUsages::COPY_SRC);
        let background_ldr = target("background ldr", 1, output_format, none);
        let hdr = target("hdr", 1, HDR_FORMAT, wgpu::TextureUsages::COPY_DST);
        let trail = target("trail", 2, HDR_FORMAT, none);
        let bloom = BloomTargets::new((width, height), |label, div, format| {
            target(label, div, format, none)
        });
        let composite_group = |label, scene: &wgpu::TextureView| {
            let views = [scene, &bloom.out.view, &trail.view];
            let mut entries: Vec<wgpu::BindGroupEntry> = views
                .iter()
                .enumerate()
                .map(|(i, v)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: wgpu::BindingResource::TextureView(v),
                })
                .collect();
            entries.push(wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::Sampler(sampler),
            });
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: composite_layout,
                entries: &entries,
            })
        };
        let composite = composite_group("composite", &hdr.view);
        let composite_background = composite_group("composite background", &background.view);
        Targets {
            width,
            height,
            background,
            background_ldr,
            hdr,
            trail,
            bloom,
            composite,
            composite_background,
        }
    }

    /// The options in use.
    pub(crate) fn options(&self) -> RenderOptions {
        self.options
    }

    /// Changes the options; turning trails on starts them empty.
    pub(crate) fn set_options(&mut self, options: RenderOptions) {
        if options.trails && !self.options.trails {
            self.trails_fresh = true;
        }
        self.options = options;
    }

    /// Sets the seconds between frames, which the trails fade by.
    pub(crate) fn set_frame_interval(&mut self, seconds: f64) {
        if seconds.is_finite() && seconds > 0.0 {
            self.frame_interval = seconds;
        }
    }

    /// Forgets the trails (the next frame starts them empty).
    pub(crate) fn reset_trails(&mut self) {
        self.trails_fresh = true;
    }

    /// Resizes the intermediate targets (both sides already checked to be drawable).
    pub(crate) fn resize(&mut self, device: &wgpu::Device, width: u32, height: u32) {
        if (width, height) != (self.targets.width, self.targets.height) {
            self.targets = Self::make_targets(
                &TargetCtx {
                    device,
                    source_layout: &self.source_layout,
                    composite_layout: &self.composite_layout,
                    sampler: &self.sampler,
                    output_format: self.output_format,
                },
                width,
                height,
            );
            self.trails_fresh = true;
            self.background_for = None;
        }
    }

    fn globals(&self, scene: &Scene<'_>, width: u32, height: u32, trail_pass: bool) -> Globals {
        let o = &self.options;
        let aspect = width as f32 / height as f32;
        let view_proj = scene.camera.view_proj(aspect);
        let focal_px = (scene.camera.fov_y_for(aspect) * 0.5).tan().recip() * height as f32 * 0.5;
        let srgb_by_hand = !self.output_format.is_srgb();
        let decay = if o.trail_seconds > 0.0 {
            (-(self.frame_interval / o.trail_seconds as f64)).exp() as f32
        } else {
            0.0
        };
        let bloom = if o.bloom { o.bloom_strength } else { 0.0 };
        let trails = if o.trails { 0.55 } else { 0.0 };
        Globals {
            view_proj: view_proj.to_cols_array_2d(),
            inv_view_proj: view_proj.inverse().to_cols_array_2d(),
            eye: scene.camera.eye.extend(1.0).to_array(),
            viewport: [
                width as f32,
                height as f32,
                1.0 / width as f32,
                1.0 / height as f32,
            ],
            sprite: [
                o.sprite_radius.max(0.0),
                o.min_sprite_px.max(0.0),
                if o.show_dark { 1.0 } else { 0.0 },
                focal_px,
            ],
            post: [o.exposure.max(0.0), bloom.max(0.0), 0.0, trails],
            flags: [
                if trail_pass { 1.0 } else { 0.0 },
                if srgb_by_hand { 1.0 } else { 0.0 },
                decay,
                o.led_intensity.max(0.0) * if trail_pass { 0.35 } else { 1.0 },
            ],
        }
    }

    /// Encodes one frame of `scene` into `output` (a view of a texture in
    /// the output format given to [`new`](Self::new), with the size of the targets).
    pub(crate) fn encode(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        scene: &Scene<'_>,
    ) -> Result<(), RenderError> {
        scene.camera.validate()?;
        let device = &gpu.device;
        let up = self.upload(gpu, scene);
        let variant = Variant {
            bloom: self.options.bloom,
            trails: self.options.trails,
            srgb_by_hand: !self.output_format.is_srgb(),
        };
        self.build_composite(device, variant);
        self.encode_background(device, encoder, scene);
        let lit = self.lit(scene, up.bounds);
        self.copy_background(encoder, lit);
        let t = &self.targets;
        // 1. Drones into the HDR target.
        {
            let mut pass = begin(encoder, "drones", &t.hdr.view, None);
            if up.drone_instances > 0 {
                pass.set_pipeline(&self.drone_pipeline);
                pass.set_bind_group(0, &self.globals_bg, &[]);
                pass.set_vertex_buffer(0, self.drones.slice(..));
                pass.draw(0..drone_vertices(), 0..up.drone_instances);
            }
        }
        // 2. Trails: fade what is there, add the LEDs.
        if self.options.trails {
            self.encode_trails(encoder, up.drone_instances);
        }
        let t = &self.targets;
        // 3. Bloom at a quarter and an eighth of the resolution, where drones light.
        if self.options.bloom && lit != Lit::Nothing {
            let part = match lit {
                Lit::Part(r) => Some(r),
                _ => None,
            };
            bloom::encode(
                encoder,
                &self.bloom,
                &t.bloom,
                &self.globals_bg,
                &t.hdr,
                part,
            );
        }
        // 4. Composite and tone map; 5. overlay.
        let mut pass = begin(encoder, "composite", output, None);
        pass.set_bind_group(0, &self.globals_bg, &[]);
        self.draw_composite(&mut pass, variant, lit);
        if up.glyphs > 0 {
            PixelRect::whole(t.width, t.height).scissor(&mut pass);
            pass.set_pipeline(&self.overlay_pipeline);
            pass.set_vertex_buffer(0, self.glyphs.slice(..));
            pass.draw(0..4, 0..up.glyphs);
        }
        Ok(())
    }

    /// Writes the frame's uniforms, drone instances and glyphs.
    fn upload(&mut self, gpu: &Gpu, scene: &Scene<'_>) -> Uploaded {
        let (width, height) = (self.targets.width, self.targets.height);
        let (queue, device) = (&gpu.queue, &gpu.device);
        let globals = self.globals(scene, width, height, false);
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        if self.options.trails {
            let t = self.globals(
                scene,
                width.div_ceil(2).max(1),
                height.div_ceil(2).max(1),
                true,
            );
            queue.write_buffer(&self.trail_globals, 0, bytemuck::bytes_of(&t));
        }
        let bounds = self.pack_drones(scene);
        let drone_bytes: &[u8] = bytemuck::cast_slice(&self.staging);
        if drone_bytes.len() as u64 > self.drones.size() {
            self.drones = instance_buffer(
                device,
                "drones",
                (drone_bytes.len() as u64).next_power_of_two(),
            );
        }
        if !drone_bytes.is_empty() {
            queue.write_buffer(&self.drones, 0, drone_bytes);
        }
        font::layout(scene.overlay, width, height, &mut self.glyph_staging);
        let glyph_bytes: &[u8] = bytemuck::cast_slice(&self.glyph_staging);
        if glyph_bytes.len() as u64 > self.glyphs.size() {
            self.glyphs = instance_buffer(
                device,
                "glyphs",
                (glyph_bytes.len() as u64).next_power_of_two(),
            );
        }
        if !glyph_bytes.is_empty() {
            queue.write_buffer(&self.glyphs, 0, glyph_bytes);
        }
        Uploaded {
            drone_instances: (self.staging.len() / DRONES_PER_INSTANCE) as u32,
            bounds,
            glyphs: self.glyph_staging.len() as u32,
        }
    }

    /// Packs the drones into `staging`, padded to whole instances: the only per-drone CPU
    /// work, 16 bytes each and their bounds. Returns the bounds of those the main pass draws.
    fn pack_drones(&mut self, scene: &Scene<'_>) -> Option<(Vec3, Vec3)> {
        let show_dark = self.options.show_dark;
        let mut bounds: Option<(Vec3, Vec3)> = None;
        self.staging.clear();
        for d in scene.drones.iter().filter(|d| d.position.is_finite()) {
            self.staging.push(GpuDrone {
                position: d.position.to_array(),
                color: [d.color.0[0], d.color.0[1], d.color.0[2], 255],
            });
            if show_dark || !d.color.is_dark() {
                let p = d.position;
                bounds = Some(bounds.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))));
            }
        }
        let padded = self.staging.len().next_multiple_of(DRONES_PER_INSTANCE);
        self.staging.resize(padded, ABSENT);
        bounds
    }

    /// Where the drones within `bounds` can change this frame: their projection widened by
    /// the largest sprite radius and, with bloom, by the bloom's reach. Trails can be
    /// anywhere, so with trails on it is the whole frame.
    fn lit(&self, scene: &Scene<'_>, bounds: Option<(Vec3, Vec3)>) -> Lit {
        let (width, height) = (self.targets.width, self.targets.height);
        if self.options.trails {
            return Lit::Whole;
        }
        let aspect = width as f32 / height as f32;
        let focal_px = (scene.camera.fov_y_for(aspect) * 0.5).tan().recip() * height as f32 * 0.5;
        let o = &self.options;
        let reach = if o.bloom { BLOOM_REACH_PX } else { 0.0 };
        // The sprite's radius as the drone shader sizes it, and a pixel for rasterisation.
        let pad = |w: f32| {
            (o.sprite_radius.max(0.0) * focal_px / w).max(o.min_sprite_px.max(0.0)) + 1.0 + reach
        };
        region::lit(bounds, scene.camera.view_proj(aspect), (width, height), pad)
    }

    /// Builds the composite pipeline for `variant` if it is not there yet.
    fn build_composite(&mut self, device: &wgpu::Device, variant: Variant) {
        if self.composite_pipelines[variant.index()].is_some() {
            return;
        }
        let module = shader(
            device,
            "composite",
            include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/shaders/composite.wgsl"
            )),
            variant,
        );
        self.composite_pipelines[variant.index()] = Some(pipeline(
            device,
            PipelineSpec {
                label: "composite",
                layout: &self.composite_layout_pl,
                module: &module,
                vs: "vs_fullscreen",
                fs: "fs_composite",
                buffers: &[],
                topology: wgpu::PrimitiveTopology::TriangleList,
                format: self.output_format,
                blend: None,
            },
        ));
    }

    fn composite(&self, variant: Variant) -> &wgpu::RenderPipeline {
        match &self.composite_pipelines[variant.index()] {
            Some(p) => p,
            None => unreachable!("build_composite runs first"),
        }
    }

    /// Pass 0: the background, HDR and tone-mapped, when the view or the exposure changed.
    fn encode_background(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene<'_>,
    ) {
        let (width, height) = (self.targets.width, self.targets.height);
        let view_key = scene
            .camera
            .view_proj(width as f32 / height as f32)
            .to_cols_array();
        let key = (view_key, self.options.exposure.to_bits());
        if self.background_for == Some(key) {
            return;
        }
        // The tone-mapped copy is the composite of the background alone.
        let plain = Variant {
            srgb_by_hand: !self.output_format.is_srgb(),
            ..Variant::default()
        };
        self.build_composite(device, plain);
        let t = &self.targets;
        let clear = Some(wgpu::Color::BLACK);
        let mut pass = begin(encoder, "background", &t.background.view, clear);
        pass.set_pipeline(&self.background_pipeline);
        pass.set_bind_group(0, &self.globals_bg, &[]);
        pass.draw(0..3, 0..1);
        drop(pass);
        let mut pass = begin(encoder, "background ldr", &t.background_ldr.view, clear);
        pass.set_pipeline(self.composite(plain));
        pass.set_bind_group(0, &self.globals_bg, &[]);
        pass.set_bind_group(1, &t.composite_background, &[]);
        pass.draw(0..3, 0..1);
        drop(pass);
        self.background_for = Some(key);
    }

    /// The HDR background under the drones, where they can light (the rest of the HDR target
    /// is never read).
    fn copy_background(&self, encoder: &mut wgpu::CommandEncoder, lit: Lit) {
        let t = &self.targets;
        let r = match lit {
            Lit::Nothing => return,
            Lit::Part(r) => r,
            Lit::Whole => PixelRect::whole(t.width, t.height),
        };
        let at = |texture| wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: r.x,
                y: r.y,
                z: 0,
            },
            aspect: wgpu::TextureAspect::All,
        };
        encoder.copy_texture_to_texture(
            at(&t.background.texture),
            at(&t.hdr.texture),
            wgpu::Extent3d {
                width: r.width,
                height: r.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Pass 2, trails: fade what is there, add the LEDs.
    fn encode_trails(&mut self, encoder: &mut wgpu::CommandEncoder, drone_instances: u32) {
        let fresh = self.trails_fresh;
        let t = &self.targets;
        let clear = fresh.then_some(wgpu::Color::TRANSPARENT);
        let mut pass = begin(encoder, "trails", &t.trail.view, clear);
        pass.set_bind_group(0, &self.trail_globals_bg, &[]);
        if !fresh {
            pass.set_pipeline(&self.decay_pipeline);
            pass.draw(0..3, 0..1);
        }
        if drone_instances > 0 {
            pass.set_pipeline(&self.drone_pipeline);
            pass.set_vertex_buffer(0, self.drones.slice(..));
            pass.draw(0..drone_vertices(), 0..drone_instances);
        }
        drop(pass);
        self.trails_fresh = false;
    }

    /// Pass 4: the composite where drones can light and the tone-mapped background elsewhere,
    /// with the globals already bound. Leaves the scissor set.
    fn draw_composite(&self, pass: &mut wgpu::RenderPass<'_>, variant: Variant, lit: Lit) {
        let t = &self.targets;
        let whole = PixelRect::whole(t.width, t.height);
        let (inside, outside) = match lit {
            Lit::Nothing => (None, Some(whole)),
            Lit::Part(r) => (Some(r), None),
            Lit::Whole => (Some(whole), None),
        };
        let around = inside.into_iter().flat_map(|r| r.around(t.width, t.height));
        pass.set_pipeline(&self.fill_pipeline);
        pass.set_bind_group(1, &t.background_ldr.source, &[]);
        for band in outside.into_iter().chain(around) {
            band.scissor(pass);
            pass.draw(0..3, 0..1);
        }
        if let Some(r) = inside {
            r.scissor(pass);
            pass.set_pipeline(self.composite(variant));
            pass.set_bind_group(1, &t.composite, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}

/// Vertices of one instance of the drone draw: a triangle per drone.
fn drone_vertices() -> u32 {
    3 * DRONES_PER_INSTANCE as u32
}

/// A render pass on one colour target, cleared to `clear` or loading what is there.
pub(super) fn begin<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    view: &wgpu::TextureView,
    clear: Option<wgpu::Color>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: match clear {
                    Some(c) => wgpu::LoadOp::Clear(c),
                    None => wgpu::LoadOp::Load,
                },
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

const _: () = assert!(size_of::<GpuDrone>() == 16);
const _: () = assert!(
    DRONES_PER_INSTANCE == 8,
    "the shader's DroneBatch has eight drones"
);
const _: () = assert!(size_of::<GlyphInstance>() == 28);

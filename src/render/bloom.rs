//! The bloom: bright parts of the HDR scene spread into a soft glow at reduced resolution, in
//! five passes (`shaders/bloom.wgsl` says what each does): a bright pass to a quarter of the
//! resolution, a horizontal blur there, the same blur to an eighth, a vertical blur there, and
//! a merge that blurs the quarter vertically and adds both levels into one quarter-resolution
//! texture for the composite.
//!
//! Why this shape: on CPU drivers every pass is a hand-over between the driver's threads, and
//! the composite samples the result once per output pixel. Folding the downsample into the
//! eighth's horizontal blur and the near level's vertical blur into the merge took the chain
//! from seven passes to five, and the merged texture is RGBA8 (square-root encoded, see
//! `BLOOM_RANGE` in `shaders/common.wgsl`) because llvmpipe filters 8-bit textures on a fast
//! path. Under valgrind on lavapipe, a 1280×720 frame without drones went from 148 M to 126 M
//! instructions; the look stayed within a few counts (the wide glow is as round and as large).

use super::frame::{HDR_FORMAT, PipelineSpec, Target, begin, pipeline};
use super::region::PixelRect;

/// Format of the merged bloom the composite samples.
const OUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The five pipelines.
pub(super) struct BloomPipelines {
    bright: wgpu::RenderPipeline,
    near_h: wgpu::RenderPipeline,
    wide_h: wgpu::RenderPipeline,
    wide_v: wgpu::RenderPipeline,
    merge: wgpu::RenderPipeline,
}

/// The layouts and the shader module the bloom pipelines are built from.
pub(super) struct BloomLayouts<'a> {
    /// Globals (group 0) and one source (group 1).
    pub source: &'a wgpu::PipelineLayout,
    /// Globals and two sources (groups 1 and 2), for the merge.
    pub merge: &'a wgpu::PipelineLayout,
    /// `shaders/bloom.wgsl` after the common block.
    pub module: &'a wgpu::ShaderModule,
}

impl BloomPipelines {
    pub(super) fn new(device: &wgpu::Device, l: &BloomLayouts<'_>) -> BloomPipelines {
        let make = |label, layout, fs, format| {
            pipeline(
                device,
                PipelineSpec {
                    label,
                    layout,
                    module: l.module,
                    vs: "vs_fullscreen",
                    fs,
                    buffers: &[],
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    format,
                    blend: None,
                },
            )
        };
        BloomPipelines {
            bright: make("bloom bright", l.source, "fs_bright", HDR_FORMAT),
            near_h: make("bloom near h", l.source, "fs_near_h", HDR_FORMAT),
            wide_h: make("bloom wide h", l.source, "fs_wide_h", HDR_FORMAT),
            wide_v: make("bloom wide v", l.source, "fs_wide_v", HDR_FORMAT),
            merge: make("bloom merge", l.merge, "fs_merge", OUT_FORMAT),
        }
    }
}

/// The bloom's size-dependent targets.
pub(super) struct BloomTargets {
    /// Full-resolution width and height.
    size: (u32, u32),
    /// Quarter resolution: the bright pass.
    bright: Target,
    /// Quarter: the bright pass blurred horizontally.
    near_h: Target,
    /// Eighth: the wide level blurred horizontally.
    wide_h: Target,
    /// Eighth: the wide level finished.
    wide: Target,
    /// Quarter, [`OUT_FORMAT`]: what the composite samples.
    pub out: Target,
}

impl BloomTargets {
    /// Targets for a `width`×`height` image; `target(label, divisor, format)` makes one.
    pub(super) fn new(
        (width, height): (u32, u32),
        mut target: impl FnMut(&str, u32, wgpu::TextureFormat) -> Target,
    ) -> BloomTargets {
        BloomTargets {
            size: (width, height),
            bright: target("bloom bright", 4, HDR_FORMAT),
            near_h: target("bloom near h", 4, HDR_FORMAT),
            wide_h: target("bloom wide h", 8, HDR_FORMAT),
            wide: target("bloom wide", 8, HDR_FORMAT),
            out: target("bloom out", 4, OUT_FORMAT),
        }
    }
}

/// Encodes the five passes, from the HDR scene `hdr` into `t.out`, over the whole image or
/// only over `part` of it (in full-resolution pixels; see `region.rs`).
pub(super) fn encode(
    encoder: &mut wgpu::CommandEncoder,
    p: &BloomPipelines,
    t: &BloomTargets,
    globals: &wgpu::BindGroup,
    hdr: &Target,
    part: Option<PixelRect>,
) {
    let steps = [
        ("bloom bright", &p.bright, hdr, &t.bright, 4),
        ("bloom near h", &p.near_h, &t.bright, &t.near_h, 4),
        ("bloom wide h", &p.wide_h, &t.near_h, &t.wide_h, 8),
        ("bloom wide v", &p.wide_v, &t.wide_h, &t.wide, 8),
    ];
    for (label, pipeline, src, dst, div) in steps {
        let mut pass = t.begin(encoder, label, dst, div, part);
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, globals, &[]);
        pass.set_bind_group(1, &src.source, &[]);
        pass.draw(0..3, 0..1);
    }
    let mut pass = t.begin(encoder, "bloom merge", &t.out, 4, part);
    pass.set_pipeline(&p.merge);
    pass.set_bind_group(0, globals, &[]);
    pass.set_bind_group(1, &t.near_h.source, &[]);
    pass.set_bind_group(2, &t.wide.source, &[]);
    pass.draw(0..3, 0..1);
}

impl BloomTargets {
    /// A pass drawing into `dst` (1/`div` of the resolution). Over the whole image a
    /// full-screen triangle covers every texel: nothing to clear. Over a part, the pass draws
    /// only there and clears the rest to black, which is what the blurs and the composite read
    /// beside the part (no bloom reaches past it).
    fn begin<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        label: &str,
        dst: &Target,
        div: u32,
        part: Option<PixelRect>,
    ) -> wgpu::RenderPass<'e> {
        let Some(r) = part else {
            return begin(encoder, label, &dst.view, None);
        };
        let mut pass = begin(encoder, label, &dst.view, Some(wgpu::Color::BLACK));
        let (w, h) = self.size;
        r.scaled_out(div, w.div_ceil(div).max(1), h.div_ceil(div).max(1))
            .scissor(&mut pass);
        pass
    }
}

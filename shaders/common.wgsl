// Shared by every pass: the per-view uniform block and the full-screen triangle.
// Prepended to each pass's shader by the renderer (src/render/frame.rs), after the constants
// BLOOM, TRAILS and SRGB_BY_HAND (bool) that select a pipeline variant.

struct Globals {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    // xyz: eye position in world metres.
    eye: vec4<f32>,
    // width, height, 1/width, 1/height of the pass's target in pixels.
    viewport: vec4<f32>,
    // x: sprite radius in metres, y: minimum sprite radius in pixels,
    // z: 1 = show dark drones faintly, 0 = hide them, w: focal length in pixels.
    sprite: vec4<f32>,
    // x: exposure, y: near bloom weight, z: wide bloom weight, w: trail weight.
    post: vec4<f32>,
    // x: 1 = trail accumulation pass (glow only, no bodies), y: 1 = encode sRGB by hand,
    // z: trail decay factor for this frame, w: LED intensity.
    flags: vec4<f32>,
}

@group(0) @binding(0) var<uniform> g: Globals;

// The composite samples the bloom from an RGBA8 texture holding sqrt(bloom / BLOOM_RANGE):
// llvmpipe filters 8-bit textures on a fast path (the 16-bit float sample was the costliest step
// of the composite), the square root keeps the dark tail fine (a step of ≈ 0.001 near black,
// under one output count), and the blurred bloom exceeds 4 only under cores that are white
// after tone mapping anyway.
const BLOOM_RANGE: f32 = 4.0;

struct FullscreenOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

// One triangle that covers the screen; uv (0,0) top left, (1,1) bottom right.
@vertex
fn vs_fullscreen(@builtin(vertex_index) vi: u32) -> FullscreenOut {
    let x = f32((vi << 1u) & 2u);
    let y = f32(vi & 2u);
    var out: FullscreenOut;
    out.clip = vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
    out.uv = vec2<f32>(x, y);
    return out;
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

// Bloom at reduced resolution: a bright pass straight from the full-resolution HDR image to a
// quarter-resolution target, separable Gaussian blurs there and at an eighth, and the
// composite pass adds both levels back. Every tap is a bilinear sample that averages 2×2 texels.

@group(1) @binding(0) var src: texture_2d<f32>;
@group(1) @binding(1) var samp: sampler;

const THRESHOLD: f32 = 0.8;
const KNEE: f32 = 0.5;

fn box4(uv: vec2<f32>) -> vec3<f32> {
    let t = 1.0 / vec2<f32>(textureDimensions(src));
    var c = textureSampleLevel(src, samp, uv + vec2<f32>(-t.x, -t.y), 0.0).rgb;
    c += textureSampleLevel(src, samp, uv + vec2<f32>(t.x, -t.y), 0.0).rgb;
    c += textureSampleLevel(src, samp, uv + vec2<f32>(-t.x, t.y), 0.0).rgb;
    c += textureSampleLevel(src, samp, uv + vec2<f32>(t.x, t.y), 0.0).rgb;
    return c * 0.25;
}

// Full resolution → quarter: 4×4 box filter and a soft threshold on brightness.
@fragment
fn fs_bright(in: FullscreenOut) -> @location(0) vec4<f32> {
    let c = box4(in.uv);
    let luma = max(max(c.r, c.g), c.b);
    let soft = clamp(luma - THRESHOLD + KNEE, 0.0, 2.0 * KNEE);
    let weight = max(soft * soft / (4.0 * KNEE + 1e-4), luma - THRESHOLD) / max(luma, 1e-4);
    return vec4<f32>(c * max(weight, 0.0), 1.0);
}

// Quarter → eighth: 4×4 box filter.
@fragment
fn fs_down(in: FullscreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(box4(in.uv), 1.0);
}

// 9-tap Gaussian (σ ≈ 2 texels) as 5 bilinear taps along `dir`.
fn blur(uv: vec2<f32>, dir: vec2<f32>) -> vec4<f32> {
    let t = dir / vec2<f32>(textureDimensions(src));
    var c = textureSampleLevel(src, samp, uv, 0.0).rgb * 0.2270270;
    c += textureSampleLevel(src, samp, uv + t * 1.3846154, 0.0).rgb * 0.3162162;
    c += textureSampleLevel(src, samp, uv - t * 1.3846154, 0.0).rgb * 0.3162162;
    c += textureSampleLevel(src, samp, uv + t * 3.2307692, 0.0).rgb * 0.0702703;
    c += textureSampleLevel(src, samp, uv - t * 3.2307692, 0.0).rgb * 0.0702703;
    return vec4<f32>(c, 1.0);
}

// Quarter + eighth → one texture the composite samples once: `src` is the blurred eighth,
// `base` the blurred quarter.
@group(2) @binding(0) var base: texture_2d<f32>;

@fragment
fn fs_merge(in: FullscreenOut) -> @location(0) vec4<f32> {
    let near = textureLoad(base, vec2<i32>(in.clip.xy), 0).rgb;
    let wide = textureSampleLevel(src, samp, in.uv, 0.0).rgb;
    return vec4<f32>(near * 0.7 + wide * 0.9, 1.0);
}

@fragment
fn fs_blur_h(in: FullscreenOut) -> @location(0) vec4<f32> {
    return blur(in.uv, vec2<f32>(1.0, 0.0));
}

@fragment
fn fs_blur_v(in: FullscreenOut) -> @location(0) vec4<f32> {
    return blur(in.uv, vec2<f32>(0.0, 1.0));
}

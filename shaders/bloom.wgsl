// Bloom at reduced resolution in five passes (src/render/bloom.rs; each pass is a hand-over
// between threads on CPU drivers, so they are few):
// 1. fs_bright  full-resolution HDR → quarter: 4×4 box and a soft threshold on brightness;
// 2. fs_near_h  quarter → quarter: horizontal Gaussian (σ ≈ 2 texels);
// 3. fs_wide_h  that → eighth: the same Gaussian at eighth-texel spacing; each bilinear tap also
//               averages two quarter rows, the vertical half of the 2×2 downsample;
// 4. fs_wide_v  eighth → eighth: vertical Gaussian, σ ≈ 2.25 texels (the horizontal direction
//               already has the near level's blur in it);
// 5. fs_merge   → quarter: the near level's vertical Gaussian plus the wide level, encoded for
//               the composite (see BLOOM_RANGE in common.wgsl).
// Every tap is a bilinear sample that averages two texels along the blur.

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

// 9-tap Gaussian (σ ≈ 2 texels of `src`) as 5 bilinear taps along `dir`, in texels of `src`.
fn blur(uv: vec2<f32>, dir: vec2<f32>) -> vec3<f32> {
    let t = dir / vec2<f32>(textureDimensions(src));
    var c = textureSampleLevel(src, samp, uv, 0.0).rgb * 0.2270270;
    c += textureSampleLevel(src, samp, uv + t * 1.3846154, 0.0).rgb * 0.3162162;
    c += textureSampleLevel(src, samp, uv - t * 1.3846154, 0.0).rgb * 0.3162162;
    c += textureSampleLevel(src, samp, uv + t * 3.2307692, 0.0).rgb * 0.0702703;
    c += textureSampleLevel(src, samp, uv - t * 3.2307692, 0.0).rgb * 0.0702703;
    return c;
}

@fragment
fn fs_near_h(in: FullscreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(blur(in.uv, vec2<f32>(1.0, 0.0)), 1.0);
}

// Run at eighth resolution on the quarter texture: two quarter texels per eighth texel.
@fragment
fn fs_wide_h(in: FullscreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(blur(in.uv, vec2<f32>(2.0, 0.0)), 1.0);
}

// 13-tap Gaussian (σ ≈ 2.25 texels) as 7 bilinear taps, vertical. Wider than `blur` because
// the wide level's horizontal direction already holds the near level's blur and this one does
// not: so the wide glow stays round, and as large as when it was made from the near level
// blurred both ways.
@fragment
fn fs_wide_v(in: FullscreenOut) -> @location(0) vec4<f32> {
    let t = vec2<f32>(0.0, 1.0) / vec2<f32>(textureDimensions(src));
    var c = textureSampleLevel(src, samp, in.uv, 0.0).rgb * 0.1749493;
    c += textureSampleLevel(src, samp, in.uv + t * 1.4289747, 0.0).rgb * 0.2785152;
    c += textureSampleLevel(src, samp, in.uv - t * 1.4289747, 0.0).rgb * 0.2785152;
    c += textureSampleLevel(src, samp, in.uv + t * 3.3390755, 0.0).rgb * 0.1122249;
    c += textureSampleLevel(src, samp, in.uv - t * 3.3390755, 0.0).rgb * 0.1122249;
    c += textureSampleLevel(src, samp, in.uv + t * 5.2594560, 0.0).rgb * 0.0217853;
    c += textureSampleLevel(src, samp, in.uv - t * 5.2594560, 0.0).rgb * 0.0217853;
    return vec4<f32>(c, 1.0);
}

// Both levels into the one texture the composite samples: `src` is the horizontally blurred
// quarter (its vertical blur happens here), `wide` the finished eighth.
@group(2) @binding(0) var wide: texture_2d<f32>;

@fragment
fn fs_merge(in: FullscreenOut) -> @location(0) vec4<f32> {
    let near = blur(in.uv, vec2<f32>(0.0, 1.0));
    let far = textureSampleLevel(wide, samp, in.uv, 0.0).rgb;
    return vec4<f32>(sqrt((near * 0.7 + far * 0.9) / BLOOM_RANGE), 1.0);
}

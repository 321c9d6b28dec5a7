// Composite: the HDR scene (background and drones) plus bloom and light trails, then exposure
// and ACES tone mapping to the output format.

@group(1) @binding(0) var hdr: texture_2d<f32>;
@group(1) @binding(1) var bloom: texture_2d<f32>;
@group(1) @binding(2) var trail: texture_2d<f32>;
@group(1) @binding(3) var samp: sampler;

fn aces(x: vec3<f32>) -> vec3<f32> {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), vec3<f32>(0.0), vec3<f32>(1.0));
}

@fragment
fn fs_composite(in: FullscreenOut) -> @location(0) vec4<f32> {
    var c = textureLoad(hdr, vec2<i32>(in.clip.xy), 0).rgb;
    // BLOOM, TRAILS and SRGB_BY_HAND are constants the renderer prepends (one pipeline per
    // combination): CPU drivers run both sides of a branch, constants remove the dead side.
    if (BLOOM) {
        let e = textureSampleLevel(bloom, samp, in.uv, 0.0).rgb;
        c += e * e * (BLOOM_RANGE * g.post.y);
    }
    if (TRAILS) {
        c += textureSampleLevel(trail, samp, in.uv, 0.0).rgb * g.post.w;
    }
    var out = aces(c * g.post.x);
    if (SRGB_BY_HAND) {
        out = linear_to_srgb(out);
    }
    return vec4<f32>(out, 1.0);
}

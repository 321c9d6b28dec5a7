// Pixels no drone can light (src/render/region.rs): the cached, tone-mapped background, copied
// as it is.

@group(1) @binding(0) var ldr: texture_2d<f32>;

@fragment
fn fs_fill(in: FullscreenOut) -> @location(0) vec4<f32> {
    return textureLoad(ldr, vec2<i32>(in.clip.xy), 0);
}

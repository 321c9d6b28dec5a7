// Stats overlay: text from a built-in 5×7 bitmap font, one instanced quad per glyph (and one for
// the translucent panel behind it). A glyph's 35 bits travel in the instance; no texture.

struct GlyphIn {
    // x, y, width, height in pixels from the top left.
    @location(0) rect: vec4<f32>,
    // Column-major bits, bit (column * 7 + row); bits.y bit 31 set = filled rectangle.
    @location(1) bits: vec2<u32>,
    @location(2) color: vec4<f32>,
}

struct GlyphOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) bits: vec2<u32>,
    @location(2) @interpolate(flat) color: vec4<f32>,
}

@vertex
fn vs_glyph(@builtin(vertex_index) vi: u32, glyph: GlyphIn) -> GlyphOut {
    let corner = vec2<f32>(f32(vi & 1u), f32((vi >> 1u) & 1u));
    let px = glyph.rect.xy + corner * glyph.rect.zw;
    var out: GlyphOut;
    out.clip = vec4<f32>(px.x * g.viewport.z * 2.0 - 1.0, 1.0 - px.y * g.viewport.w * 2.0, 0.0, 1.0);
    out.uv = corner;
    out.bits = glyph.bits;
    out.color = glyph.color;
    return out;
}

@fragment
fn fs_glyph(in: GlyphOut) -> @location(0) vec4<f32> {
    var on = true;
    if ((in.bits.y & 0x80000000u) == 0u) {
        let col = min(u32(in.uv.x * 5.0), 4u);
        let row = min(u32(in.uv.y * 7.0), 6u);
        let bit = col * 7u + row;
        var word = in.bits.x;
        var shift = bit;
        if (bit >= 28u) {
            word = in.bits.y;
            shift = bit - 28u;
        }
        on = ((word >> shift) & 1u) == 1u;
    }
    let a = select(0.0, in.color.a, on);
    // Colours are sRGB already; the output target may encode sRGB, so undo it there.
    var rgb = in.color.rgb;
    if (!SRGB_BY_HAND) {
        rgb = srgb_to_linear(rgb);
    }
    return vec4<f32>(rgb * a, a);
}

// Drone sprites: every drone in one instanced draw, one triangle (3 vertices) per drone around a
// disc; one triangle instead of a quad halves the triangle setup, which dominates on CPU drivers.
//
// Eight drones per instance (`DRONES_PER_INSTANCE` in frame.rs): CPU drivers run the vertex
// pipeline once per instance, and with one drone per instance that overhead was a fifth of the
// drones' cost on lavapipe. Each drone is 16 bytes, `vec4<u32>`: the position's three f32 bits
// and the sRGB colour as RGBA8; alpha 0 marks an absent drone that pads the last instance.
//
// A lit drone is an LED: a hot core and a soft halo in HDR colour (the bloom pass spreads it
// further). A dark drone is a small grey body, drawn faintly or not at all (g.sprite.z).
// Output is premultiplied alpha: rgb is added light, alpha is how much of the sky behind the
// body hides (the background is copied under the drones), so glows add and bodies occlude.

struct DroneBatch {
    @location(0) d0: vec4<u32>,
    @location(1) d1: vec4<u32>,
    @location(2) d2: vec4<u32>,
    @location(3) d3: vec4<u32>,
    @location(4) d4: vec4<u32>,
    @location(5) d5: vec4<u32>,
    @location(6) d6: vec4<u32>,
    @location(7) d7: vec4<u32>,
}

fn drone_in(b: DroneBatch, i: u32) -> vec4<u32> {
    var all = array<vec4<u32>, 8>(b.d0, b.d1, b.d2, b.d3, b.d4, b.d5, b.d6, b.d7);
    return all[i];
}

struct DroneOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) color: vec4<f32>,
}

@vertex
fn vs_drone(@builtin(vertex_index) index: u32, batch: DroneBatch) -> DroneOut {
    var out: DroneOut;
    let drone = drone_in(batch, index / 3u);
    let position = bitcast<vec3<f32>>(drone.xyz);
    let color = unpack4x8unorm(drone.w);
    let vi = index % 3u;
    // An equilateral triangle whose inscribed circle is the unit disc (corners at 2 units).
    var corner = vec2<f32>(0.0, 2.0);
    if (vi == 1u) {
        corner = vec2<f32>(-1.7320508, -1.0);
    } else if (vi == 2u) {
        corner = vec2<f32>(1.7320508, -1.0);
    }
    out.uv = corner;
    let lit = max(max(color.r, color.g), color.b) > 0.0;
    let center = g.view_proj * vec4<f32>(position, 1.0);
    // Hidden dark drones, dark drones in the trail pass, drones behind the eye and padding: a
    // point outside the clip volume, so the triangle has no area.
    // `&` and `|`, not `&&` and `||`: naga turns the short-circuit operators into branches, and
    // lavapipe (Mesa 22) recompiles a shader whose branch condition reads only uniforms, with
    // their values inlined, every time the uniform buffer is written, that is every frame
    // (≈ 5 ms of LLVM a frame on the project's machine).
    let hide_dark = !lit & ((g.sprite.z < 0.5) | (g.flags.x > 0.5));
    if (hide_dark | (center.w <= 0.05) | (color.a == 0.0)) {
        out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        out.color = vec4<f32>(0.0);
        return out;
    }
    var radius_m = g.sprite.x;
    var min_px = g.sprite.y;
    if (!lit) {
        radius_m = radius_m * 0.4;
        min_px = min_px * 0.6;
    }
    let radius_px = max(radius_m * g.sprite.w / center.w, min_px);
    let offset = corner * radius_px * 2.0 * g.viewport.zw;
    out.clip = vec4<f32>(center.xy + offset * center.w, center.z, center.w);
    // sRGB → linear by a cubic fit (exact at 0 and 1; vertex work runs on one thread on CPU
    // drivers, so no pow here).
    let c = color.rgb;
    let linear = c * (c * (c * 0.305306 + 0.682171) + 0.012523);
    out.color = vec4<f32>(linear, select(0.0, 1.0, lit));
    return out;
}

@fragment
fn fs_drone(in: DroneOut) -> @location(0) vec4<f32> {
    let d2 = dot(in.uv, in.uv);
    // CPU drivers run both sides of a branch, so both looks are computed and one is selected.
    // LED: tight hot core plus a halo that fades to zero at the triangle's inscribed circle;
    // exp(-24 d²) is exp(-6 d²)⁴, one exp instead of two.
    let halo = exp(-d2 * 6.0);
    let core = (halo * halo) * (halo * halo);
    // The hot centre whitens in proportion to the LED's own brightness.
    let peak = max(max(in.color.r, in.color.g), in.color.b);
    let glow = core * 6.0 + halo * max(1.0 - d2, 0.0) * 0.9;
    let light = (in.color.rgb * glow + vec3<f32>(core * core * 1.2 * peak)) * g.flags.w;
    // Dark drone: an anti-aliased grey disc that hides what is behind it.
    let body = 1.0 - smoothstep(0.45, 1.0, sqrt(d2));
    let grey = vec3<f32>(0.035, 0.037, 0.045);
    return select(vec4<f32>(grey * body, body * 0.9), vec4<f32>(light, 0.0), in.color.a > 0.5);
}

// Trail decay: multiplies the accumulation texture by the blend constant's factor
// (the pipeline blends dst * src_alpha).
@fragment
fn fs_decay(in: FullscreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, g.flags.z);
}

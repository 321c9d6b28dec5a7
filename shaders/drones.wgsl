// Drone sprites: every drone in one instanced draw of one triangle (3 vertices) around a disc;
// one triangle instead of a quad halves the triangle setup, which dominates on CPU drivers.
//
// A lit drone is an LED: a hot core and a soft halo in HDR colour (the bloom pass spreads it
// further). A dark drone is a small grey body, drawn faintly or not at all (g.sprite.z).
// Output is premultiplied alpha: rgb is added light, alpha is how much of the sky behind the
// body hides (the composite pass draws the sky under it), so glows add and bodies occlude.

struct DroneIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
}

struct DroneOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) color: vec4<f32>,
}

@vertex
fn vs_drone(@builtin(vertex_index) vi: u32, drone: DroneIn) -> DroneOut {
    var out: DroneOut;
    // An equilateral triangle whose inscribed circle is the unit disc (corners at 2 units).
    var corner = vec2<f32>(0.0, 2.0);
    if (vi == 1u) {
        corner = vec2<f32>(-1.7320508, -1.0);
    } else if (vi == 2u) {
        corner = vec2<f32>(1.7320508, -1.0);
    }
    out.uv = corner;
    let lit = max(max(drone.color.r, drone.color.g), drone.color.b) > 0.0;
    let center = g.view_proj * vec4<f32>(drone.position, 1.0);
    // Hidden dark drones, dark drones in the trail pass and drones behind the eye: a point
    // outside the clip volume, so the triangle has no area.
    // `&` and `|`, not `&&` and `||`: naga turns the short-circuit operators into branches, and
    // lavapipe (Mesa 22) recompiles a shader whose branch condition reads only uniforms, with
    // their values inlined, every time the uniform buffer is written, that is every frame
    // (≈ 5 ms of LLVM a frame on the project's machine).
    let hide_dark = !lit & ((g.sprite.z < 0.5) | (g.flags.x > 0.5));
    if (hide_dark | (center.w <= 0.05)) {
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
    let c = drone.color.rgb;
    let linear = c * (c * (c * 0.305306 + 0.682171) + 0.012523);
    out.color = vec4<f32>(linear, select(0.0, 1.0, lit));
    return out;
}

@fragment
fn fs_drone(in: DroneOut) -> @location(0) vec4<f32> {
    let d2 = dot(in.uv, in.uv);
    let edge = max(1.0 - d2, 0.0);
    if (in.color.a > 0.5) {
        // LED: tight hot core plus a halo that fades to zero at the quad's edge.
        let core = exp(-d2 * 24.0);
        let halo = exp(-d2 * 6.0) * edge;
        let intensity = g.flags.w;
        // The hot centre whitens in proportion to the LED's own brightness.
        let peak = max(max(in.color.r, in.color.g), in.color.b);
        let light = (in.color.rgb * (core * 6.0 + halo * 0.9) + vec3<f32>(core * core * 1.2 * peak))
            * intensity;
        return vec4<f32>(light, 0.0);
    }
    // Dark drone: an anti-aliased grey disc that hides what is behind it.
    let r = sqrt(d2);
    let body = 1.0 - smoothstep(0.45, 1.0, r);
    let grey = vec3<f32>(0.035, 0.037, 0.045);
    return vec4<f32>(grey * body, body * 0.9);
}

// Trail decay: multiplies the accumulation texture by the blend constant's factor
// (the pipeline blends dst * src_alpha).
@fragment
fn fs_decay(in: FullscreenOut) -> @location(0) vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, g.flags.z);
}

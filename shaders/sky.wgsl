// The night behind the drones: a sky gradient with a glow at the horizon and stars, and a dark
// ground with a faint survey grid fading into haze. Drawn into a cached HDR texture only when the
// camera or the image size changes; each frame copies it under the drones.

const ZENITH: vec3<f32> = vec3<f32>(0.0012, 0.0022, 0.0075);
const HORIZON: vec3<f32> = vec3<f32>(0.020, 0.024, 0.038);
const GLOW: vec3<f32> = vec3<f32>(0.040, 0.032, 0.032);
const GROUND: vec3<f32> = vec3<f32>(0.0045, 0.0052, 0.0065);
const GRID: vec3<f32> = vec3<f32>(0.010, 0.012, 0.017);

fn hash3(p: vec3<f32>) -> f32 {
    var q = fract(p * vec3<f32>(0.1031, 0.1030, 0.0973));
    q += dot(q, q.yxz + 33.33);
    return fract((q.x + q.y) * q.z);
}

fn sky(dir: vec3<f32>) -> vec3<f32> {
    let elev = clamp(dir.z, 0.0, 1.0);
    var c = mix(HORIZON, ZENITH, pow(elev, 0.45));
    c += GLOW * exp(-elev * 40.0);
    // Stars: one chance in ~700 per cell of a 3D grid on the unit sphere.
    let cell = floor(dir * 420.0);
    let h = hash3(cell);
    let star = select(0.0, (h - 0.9986) * 714.0, h > 0.9986);
    return c + vec3<f32>(0.9, 0.95, 1.0) * star * star * 0.4 * smoothstep(0.02, 0.15, elev);
}

fn ground(eye: vec3<f32>, dir: vec3<f32>) -> vec3<f32> {
    let dz = min(dir.z, -1e-4);
    let t = min(-eye.z / dz, 1.0e5);
    let p = eye.xy + dir.xy * t;
    // Faint survey grid every 10 m, anti-aliased, fading with distance.
    let cells = p / 10.0;
    let fw = max(fwidth(cells), vec2<f32>(1e-5));
    let d = abs(fract(cells + 0.5) - 0.5) / fw;
    let line = 1.0 - clamp(min(d.x, d.y) - 0.5, 0.0, 1.0);
    let near = exp(-t / 220.0);
    let dense = clamp(1.0 - (fw.x + fw.y) * 4.0, 0.0, 1.0);
    let c = GROUND + GRID * line * near * dense;
    // Haze towards the horizon.
    return mix(c, HORIZON * 0.55, 1.0 - exp(-t / 700.0));
}

@fragment
fn fs_background(in: FullscreenOut) -> @location(0) vec4<f32> {
    let ndc = vec2<f32>(in.uv.x * 2.0 - 1.0, 1.0 - in.uv.y * 2.0);
    let near_h = g.inv_view_proj * vec4<f32>(ndc, 0.0, 1.0);
    let far_h = g.inv_view_proj * vec4<f32>(ndc, 1.0, 1.0);
    let dir = normalize(far_h.xyz / far_h.w - near_h.xyz / near_h.w);
    let gr = ground(g.eye.xyz, dir);
    let sk = sky(dir);
    return vec4<f32>(select(sk, gr, dir.z < 0.0 && g.eye.z > 0.0), 1.0);
}

// Shared by the FIV passes (prepended to fiv_gbuffer.wgsl and fiv_shade.wgsl; WGSL has no
// includes). Every function here is a line-for-line twin of the CPU reference named beside it,
// so the CPU renderer can check this one. Host mirrors of the structs: src/render/gpu/layout.rs
// (a unit test checks their sizes against naga's layout).

// Generated from the Rust definitions and appended (render::gpu::constants):
// EMPTY_DEPTH (light_shadow: where no caster covers a shadow-map texel), the instance flags
// FLAG_* (render/gpu/layout.rs), the PCSS constants, the support table's steps, the CPU
// twin's shadow-tile limits and GROUND_UPWARD.
const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;

struct Frame {
    origin: vec3f,
    width: u32,
    forward: vec3f,
    height: u32,
    right: vec3f,
    tan_half_x: f32,
    up: vec3f,
    tan_half_y: f32,
    // Rows of the world → map rotation (the inverse of the scene's rotation_y).
    world_to_map: array<vec4f, 3>,
    // FIV_tot, one vec4 per colour channel (w unused).
    fiv_total: array<vec4f, 3>,
    irradiance_n: u32,
    occluder_count: u32,
    // 0 = RawDot, 1 = CapClip, 2 = CapFit.
    partial_mode: u32,
    // 0 = None, 1 = CapOverlap, 2 = Multiplicative.
    overlap_mode: u32,
    env_intensity: f32,
    near: f32,
    light_count: u32,
    // 0 = the frame, 1 = the FIV path alone, 2 = the lights alone (render::LightTerms).
    terms: u32,
    // 1 once the shadow maps' pyramids are built (render::gpu::shadow_pyramid).
    shadow_pyramid: u32,
    // FivSettings::shadow_step and shadow_tolerance (the occluders' shadows blended between
    // block corners; 1: every pixel shaded).
    shadow_step: u32,
    shadow_tolerance: f32,
    // 1: count the points whose occluders are looked up (`shade_count`).
    count_shaded: u32,
}

// An extracted disc light and its shadow map's frame (layout::LightRecord,
// shading::light_shadow::ShadowFrame).
struct Light {
    direction: vec3f,
    sin2: f32,
    radiance: vec3f,
    has_map: u32,
    to_light: vec3f,
    texel: f32,
    u: vec3f,
    near: f32,
    v: vec3f,
    range: f32,
    origin: vec2f,
    tan_radius: f32,
    bias: f32,
    size: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// One placed mesh. Affine rows: world = (dot(m[0], p1), dot(m[1], p1), dot(m[2], p1)).
struct Instance {
    model: array<vec4f, 3>,
    normal_matrix: array<vec4f, 3>,
    rotation: array<vec4f, 3>,
    // The scene's albedo override (with FLAG_ALBEDO_OVERRIDE), else unused.
    albedo: vec3f,
    flags: u32,
    // First vec4 of this instance's self-shadow FIVs (3 per vertex) and the mesh's first vertex.
    self_offset: u32,
    base_vertex: u32,
    // The back's self-shadow FIVs (with FLAG_SELF_BACK: a two-sided surface seen from behind).
    self_back_offset: u32,
    _pad0: u32,
}

// One shadow-casting instance (PlacedGrid on the CPU).
struct Occluder {
    // Rows of R⁻¹ and R; xyz of translation, w the uniform scale.
    inverse_rotation: array<vec4f, 3>,
    rotation: array<vec4f, 3>,
    translation: vec3f,
    scale: f32,
    world_center: vec3f,
    world_radius: f32,
    grid: u32,
    instance: u32,
    // PlacedGrid::reach: the grid shells a lookup uses, and the world radius past which the
    // occluder casts nothing.
    reach_shells: u32,
    reach: f32,
}

// A baked grid (FivGrid + GridSpec on the CPU). Data: one line of 12 values a sample from
// data_offset (in vec4 units; layout::pack_grid): the FIV's 9, then the blocked radiance's 3
// where the grid has it (with_mass), else the sample's weight and two zeros. Invalid samples
// are zeros; with the blocked radiance, their last value is -0.0 (its sign bit is the flag).
struct Grid {
    center: vec3f,
    radius: f32,
    n_theta: u32,
    n_phi: u32,
    n_rho: u32,
    // 0 = Linear, 1 = Geometric, 2 = InverseDistance.
    spacing: u32,
    rho_min_factor: f32,
    rho_max_factor: f32,
    data_offset: u32,
    // 1: the lines carry the blocked radiance.
    with_mass: u32,
    // 1: the values are f16 pairs (a line is 6 words, two lines three vec4s), 0: f32 (3 vec4s).
    half: u32,
    // The radial index is rho_scale · f(ρ) + rho_offset, f the spacing's (ρ, ln ρ, 1/ρ).
    rho_scale: f32,
    rho_offset: f32,
    // Where the occluder's support table starts in the grid data (vec4 units, f32 values).
    support_offset: u32,
}

fn rotate_rows(m: array<vec4f, 3>, v: vec3f) -> vec3f {
    return vec3f(dot(m[0].xyz, v), dot(m[1].xyz, v), dot(m[2].xyz, v));
}

// env::cubemap::direction_to_face: (face, u, v).
fn direction_to_face(d: vec3f) -> vec3f {
    let a = abs(d);
    if a.x >= a.y && a.x >= a.z {
        if d.x > 0.0 {
            return vec3f(0.0, -d.z / a.x, -d.y / a.x);
        }
        return vec3f(1.0, d.z / a.x, -d.y / a.x);
    }
    if a.y >= a.z {
        if d.y > 0.0 {
            return vec3f(2.0, d.x / a.y, d.z / a.y);
        }
        return vec3f(3.0, d.x / a.y, -d.z / a.y);
    }
    if d.z > 0.0 {
        return vec3f(4.0, d.x / a.z, -d.y / a.z);
    }
    return vec3f(5.0, -d.x / a.z, -d.y / a.z);
}

// Texel coordinate of a face coordinate, clamped to the edge texels' centres.
fn cube_texel(c: f32, n: u32) -> f32 {
    return clamp((c + 1.0) * 0.5 * f32(n) - 0.5, 0.0, f32(n - 1u));
}

// env::EnvLighting::background: the full-resolution map along world direction d, bilinear,
// wrapping in u and clamping in v (LatLongMap::sample).
fn background_radiance(map: texture_2d<f32>, world_to_map: array<vec4f, 3>, intensity: f32, d: vec3f) -> vec3f {
    let m = rotate_rows(world_to_map, d);
    var u = atan2(m.x, -m.z) / TAU;
    if u < 0.0 {
        u += 1.0;
    }
    if u >= 1.0 {
        u = 0.0;
    }
    let v = acos(clamp(m.y, -1.0, 1.0)) / PI;
    let size = textureDimensions(map);
    let x = u * f32(size.x) - 0.5;
    let y = clamp(v * f32(size.y) - 0.5, 0.0, f32(size.y - 1u));
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let w = i32(size.x);
    let i0 = ((i32(x0) % w) + w) % w;
    let i1 = ((i32(x0) + 1) % w + w) % w;
    let j0 = i32(y0);
    let j1 = min(j0 + 1, i32(size.y) - 1);
    let top = mix(textureLoad(map, vec2i(i0, j0), 0).xyz, textureLoad(map, vec2i(i1, j0), 0).xyz, fx);
    let bottom = mix(textureLoad(map, vec2i(i0, j1), 0).xyz, textureLoad(map, vec2i(i1, j1), 0).xyz, fx);
    return mix(top, bottom, fy) * intensity;
}

// approx::atan2v, the CPU twin's atan2 (the same polynomial, ATAN_C*, generated from its
// Rust definition): WGSL lets a device's atan2 be 4096 ulp out, and lavapipe's is 1e-4 rad
// out, so the twins would otherwise part by that much wherever an angle is taken.
fn fiv_atan2(y: vec3f, x: vec3f) -> vec3f {
    let ax = abs(x);
    let ay = abs(y);
    let big = max(ax, ay);
    let small = min(ax, ay);
    let origin = big == vec3f(0.0);
    var t = small / select(big, vec3f(1.0), origin);
    let reduced = t > vec3f(ATAN_REDUCE);
    t = select(t, (small - big) / (small + big), reduced);
    let base = select(vec3f(0.0), vec3f(FRAC_PI_4), reduced);
    let z = t * t;
    let poly = (((ATAN_C0 * z + ATAN_C1) * z + ATAN_C2) * z + ATAN_C3) * z;
    var a = base + (poly * t + t);
    a = select(a, FRAC_PI_2 - a, ay > ax);
    a = select(a, PI - a, x < vec3f(0.0));
    a = select(a, -a, y < vec3f(0.0));
    return select(a, vec3f(0.0), origin);
}

// approx::acosv.
fn fiv_acos(x: vec3f) -> vec3f {
    let c = clamp(x, vec3f(-1.0), vec3f(1.0));
    return fiv_atan2(sqrt((1.0 - c) * (1.0 + c)), c);
}

// shading::occlusion::clamped_cap_integral.
fn clamped_cap_integral(c: f32, s2: f32) -> f32 {
    if s2 >= 1.0 {
        return 0.5 * PI * (1.0 + c);
    }
    if c * c > s2 {
        return PI * s2 * max(c, 0.0);
    }
    let st = sqrt(max(1.0 - c * c, 0.0));
    let x = sqrt(1.0 / s2 - 1.0);
    var y = 0.0;
    if st > 0.0 {
        y = clamp(-x * c / st, -1.0, 1.0);
    }
    let e = st * sqrt(max(1.0 - y * y, 0.0));
    return max((c * fiv_acos(vec3f(y)).x - x * e) * s2 + fiv_atan2(vec3f(e), vec3f(x)).x, 0.0);
}

// shading::occlusion::OverlapCap: a cap (axis, sin²α) with what the pair loop needs of it,
// worked out once per occluder instead of once per pair: row 0 is (axis, solid angle), row 1
// (cos α, sin α, cos α/2, sin α/2). sin²(α/2) = sin²α / (2(1 + cos α)): no cancellation for
// small caps.
fn overlap_cap(cap: vec4f) -> array<vec4f, 2> {
    let s2 = clamp(cap.w, 0.0, 1.0);
    let c = sqrt(max(1.0 - cap.w, 0.0));
    let half_sin2 = s2 / (2.0 * (1.0 + c));
    return array<vec4f, 2>(
        vec4f(cap.xyz, 2.0 * TAU * half_sin2),
        vec4f(c, sqrt(s2), sqrt(max(1.0 - half_sin2, 0.0)), sqrt(half_sin2)),
    );
}

// OverlapCap::intersection (Oat & Sander 2007): each acos x as 2 atan2(√(1 − x), √(1 + x)),
// and 1 ± x as products of sin((γ ± (α_a ∓ α_b))/2), sums of products of the half-angles'
// sines and cosines: no asin or sin a pair, and no acos of cosines near 1 (which lost most of
// the lens of two small caps nearly on one axis).
fn overlap_intersection(a: array<vec4f, 2>, b: array<vec4f, 2>) -> f32 {
    let ta = a[1];
    let tb = b[1];
    // Disjoint caps: cos γ ≤ cos(α_a + α_b). Most pairs of distant occluders end here.
    if dot(a[0].xyz, b[0].xyz) <= ta.x * tb.x - ta.y * tb.y {
        return 0.0;
    }
    // γ/2, (α_a − α_b)/2 and (α_a + α_b)/2 all lie in [−π/2, π/2].
    let sg = min(0.5 * length(a[0].xyz - b[0].xyz), 1.0);
    let cg = sqrt(max(1.0 - sg * sg, 0.0));
    let sd = ta.w * tb.z - ta.z * tb.w;
    let cd = ta.z * tb.z + ta.w * tb.w;
    let ss = ta.w * tb.z + ta.z * tb.w;
    let cs = ta.z * tb.z - ta.w * tb.w;
    if sg >= ss {
        return 0.0; // γ ≥ α_a + α_b
    }
    let smaller_cap = min(a[0].w, b[0].w);
    if sg <= abs(sd) {
        return smaller_cap; // one inside the other
    }
    let p = max(sg * cd + cg * sd, 0.0);
    let q = max(sg * cd - cg * sd, 0.0);
    let r = max(ss * cg + cs * sg, 0.0);
    let t = max(ss * cg - cs * sg, 0.0);
    let acos3 = 2.0 * fiv_atan2(sqrt(vec3f(p * q, q * t, p * t)), sqrt(vec3f(r * t, r * p, r * q)));
    let omega = 2.0 * (PI - acos3.x - ta.x * acos3.y - tb.x * acos3.z);
    return clamp(omega, 0.0, smaller_cap);
}

// A unit vector as two numbers in [-1, 1] (octahedral mapping), and back.
fn octahedron_encode(n: vec3f) -> vec2f {
    let p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if n.z >= 0.0 {
        return p;
    }
    return (vec2f(1.0) - abs(p.yx)) * select(vec2f(-1.0), vec2f(1.0), p >= vec2f(0.0));
}

fn octahedron_decode(e: vec2f) -> vec3f {
    var n = vec3f(e, 1.0 - abs(e.x) - abs(e.y));
    if n.z < 0.0 {
        n = vec3f((vec2f(1.0) - abs(n.yx)) * select(vec2f(-1.0), vec2f(1.0), n.xy >= vec2f(0.0)), n.z);
    }
    return normalize(n);
}

// Pass 1 of a FIV frame: rasterize every instance into a G-buffer (algorithms.md §1.11).
// Targets: 0 = world position, w = instance + 1 (0 where nothing was drawn);
//          1 = the shading normal turned towards the viewer, w = 1 if the surface reflects
//              (0 for the back of a one-sided surface, which is black, as on the CPU);
//          2 = the unshadowed irradiance: E(N) from the irradiance cube map, or for a
//              self-shadowing instance max(0, (FIV_tot − FIV_self)·N);
//          3 = the albedo (shading::material::surface_albedo): the instance's override, or
//              base colour × vertex colour × texture, the texture's level of detail from the
//              UV footprint of one pixel, as the CPU twin computes it from ray differentials.
//          The triangle's own normal (towards the viewer), octahedron-encoded in 2.w and 3.w:
//          where a light's shadow map is compared, the surface's plane, not its shading normal.
// Depth is reversed and infinite (near / z), so precision follows the camera's distance.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(2) var<storage, read> self_fivs: array<vec4f>;
@group(0) @binding(3) var<storage, read> irradiance: array<vec4f>;

// One material (layout::MaterialRecord); group 1 changes between draws.
struct Material {
    base_color: vec3f,
    textured: u32,
}
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var material_texture: texture_2d<f32>;
@group(1) @binding(2) var material_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3f,
    @location(1) normal: vec3f,
    @location(2) uv: vec2f,
    @location(3) color: vec3f,
}

struct VertexOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,
    @location(1) normal: vec3f,
    @location(2) self_r: vec3f,
    @location(3) self_g: vec3f,
    @location(4) self_b: vec3f,
    @location(5) @interpolate(flat) instance: u32,
    @location(6) uv: vec2f,
    @location(7) color: vec3f,
    @location(8) back_r: vec3f,
    @location(9) back_g: vec3f,
    @location(10) back_b: vec3f,
}

@vertex
fn vs_main(v: VertexIn, @builtin(vertex_index) vertex: u32, @builtin(instance_index) instance: u32) -> VertexOut {
    let inst = instances[instance];
    let p = vec4f(v.position, 1.0);
    let world = vec3f(dot(inst.model[0], p), dot(inst.model[1], p), dot(inst.model[2], p));
    let rel = world - frame.origin;
    var out: VertexOut;
    out.clip = vec4f(
        dot(rel, frame.right) / frame.tan_half_x,
        dot(rel, frame.up) / frame.tan_half_y,
        frame.near,
        dot(rel, frame.forward),
    );
    out.world = world;
    out.normal = rotate_rows(inst.normal_matrix, v.normal);
    out.self_r = vec3f(0.0);
    out.self_g = vec3f(0.0);
    out.self_b = vec3f(0.0);
    out.back_r = vec3f(0.0);
    out.back_g = vec3f(0.0);
    out.back_b = vec3f(0.0);
    if (inst.flags & FLAG_SELF_SHADOWED) != 0u {
        let base = inst.self_offset + 3u * (vertex - inst.base_vertex);
        out.self_r = self_fivs[base].xyz;
        out.self_g = self_fivs[base + 1u].xyz;
        out.self_b = self_fivs[base + 2u].xyz;
        if (inst.flags & FLAG_SELF_BACK) != 0u {
            let back = inst.self_back_offset + 3u * (vertex - inst.base_vertex);
            out.back_r = self_fivs[back].xyz;
            out.back_g = self_fivs[back + 1u].xyz;
            out.back_b = self_fivs[back + 2u].xyz;
        }
    }
    out.instance = instance;
    out.uv = v.uv;
    out.color = v.color;
    return out;
}

// env::CubeMap::sample on the irradiance cube map: bilinear within the face.
fn irradiance_at(d: vec3f) -> vec3f {
    let n = frame.irradiance_n;
    let f = direction_to_face(d);
    let face = u32(f.x);
    let x = cube_texel(f.y, n);
    let y = cube_texel(f.z, n);
    let i0 = u32(floor(x));
    let j0 = u32(floor(y));
    let i1 = min(i0 + 1u, n - 1u);
    let j1 = min(j0 + 1u, n - 1u);
    let fx = x - f32(i0);
    let fy = y - f32(j0);
    let row0 = (face * n + j0) * n;
    let row1 = (face * n + j1) * n;
    let top = mix(irradiance[row0 + i0].xyz, irradiance[row0 + i1].xyz, fx);
    let bottom = mix(irradiance[row1 + i0].xyz, irradiance[row1 + i1].xyz, fx);
    return mix(top, bottom, fy);
}

// env::ground::GroundSky::irradiance: the sky past the ground's edge at (p, n), from what
// render::gpu::packing::pack_ground_sky puts after the irradiance cube.
fn ground_band(p: vec3f, n: vec3f) -> vec3f {
    let head = 6u * frame.irradiance_n * frame.irradiance_n;
    let header = irradiance[head];
    let bins = u32(header.x);
    let levels = u32(header.y);
    let corners = u32(header.z);
    let h = p.y - header.w;
    if bins == 0u || !(h > 0.0) || n.y >= GROUND_UPWARD {
        return vec3f(0.0);
    }
    let table = head + 1u + corners;
    var sum = vec3f(0.0);
    for (var bin = 0u; bin < bins; bin++) {
        let phi = TAU * (f32(bin) + 0.5) / f32(bins);
        let u = vec2f(cos(phi), sin(phi));
        // ground::facing_levels: the levels the normal faces along the sector.
        let across = dot(u, n.xz);
        let up = n.y;
        var lit = vec2f(0.0, 1.0);
        if across > 0.0 && up > 0.0 {
            lit = vec2f(0.0, across / (across + up));
        } else if across <= 0.0 && up < 0.0 {
            lit = vec2f(across / (across + up), 1.0);
        } else if across <= 0.0 {
            continue;
        }
        let o = p.xz;
        // ground::ray_across over the clockwise outline.
        var s_in = 0.0;
        var s_out = 3.0e38;
        var hit = corners >= 3u;
        for (var k = 0u; k < corners; k++) {
            let a = irradiance[head + 1u + k].xy;
            let b = irradiance[head + 1u + (k + 1u) % corners].xy;
            let e = b - a;
            let outward = vec2f(-e.y, e.x);
            let num = dot(a - o, outward);
            let den = dot(u, outward);
            if den == 0.0 {
                if num < 0.0 {
                    hit = false;
                }
                continue;
            }
            let s = num / den;
            if den > 0.0 {
                s_out = min(s_out, s);
            } else {
                s_in = max(s_in, s);
            }
        }
        hit = hit && s_in < s_out;
        let row = table + bin * (levels + 1u) * 3u;
        var band = array<vec3f, 3>(vec3f(0.0), vec3f(0.0), vec3f(0.0));
        if hit {
            band_span(row, levels, vec2f(0.0, h / (h + s_out)), lit, &band);
            if s_in > 0.0 {
                band_span(row, levels, vec2f(h / (h + s_in), 1.0), lit, &band);
            }
        } else {
            band_span(row, levels, vec2f(0.0, 1.0), lit, &band);
        }
        sum += max(vec3f(dot(band[0], n), dot(band[1], n), dot(band[2], n)), vec3f(0.0));
    }
    return sum;
}

// GroundSky::irradiance's span: the sky's levels `range` clipped to the facing ones `lit`,
// added to `band`.
fn band_span(row: u32, levels: u32, range: vec2f, lit: vec2f, band: ptr<function, array<vec3f, 3>>) {
    let lo = max(range.x, lit.x);
    let hi = min(range.y, lit.y);
    if lo < hi {
        let upper = band_at(row, levels, hi);
        let lower = band_at(row, levels, lo);
        for (var c = 0u; c < 3u; c++) {
            (*band)[c] += upper[c] - lower[c];
        }
    }
}

// GroundSky::cumulative: a sector's band down to level t, linear between levels.
fn band_at(row: u32, levels: u32, t: f32) -> array<vec3f, 3> {
    let f = clamp(t, 0.0, 1.0) * f32(levels);
    let k = min(u32(f), levels - 1u);
    let w = f - f32(k);
    var out: array<vec3f, 3>;
    for (var c = 0u; c < 3u; c++) {
        out[c] = mix(irradiance[row + k * 3u + c].xyz, irradiance[row + (k + 1u) * 3u + c].xyz, w);
    }
    return out;
}

struct GBuffer {
    @location(0) position: vec4f,
    @location(1) normal: vec4f,
    @location(2) base: vec4f,
    @location(3) albedo: vec4f,
}

@fragment
fn fs_main(in: VertexOut) -> GBuffer {
    // Derivatives first, in uniform control flow: the UV footprint of one pixel.
    let duv_dx = dpdxFine(in.uv);
    let duv_dy = dpdyFine(in.uv);
    // The quad's positions all lie on this triangle's plane: their differences span it.
    let face = cross(dpdxFine(in.world), dpdyFine(in.world));
    let inst = instances[in.instance];
    let dir = normalize(in.world - frame.origin);
    // SurfaceHit::facing_normal (a zero-length interpolated normal cannot occur for the
    // importer's unit normals short of exact cancellation; it then stays unlit).
    var n = normalize(in.normal);
    var reflects = 1.0;
    var back = false;
    if dot(n, dir) > 0.0 {
        if (inst.flags & FLAG_TWO_SIDED) != 0u {
            n = -n;
            back = true;
        } else {
            reflects = 0.0;
        }
    }
    var base: vec3f;
    if (inst.flags & FLAG_SELF_SHADOWED) != 0u {
        var fiv_r = in.self_r;
        var fiv_g = in.self_g;
        var fiv_b = in.self_b;
        if back && (inst.flags & FLAG_SELF_BACK) != 0u {
            fiv_r = in.back_r;
            fiv_g = in.back_g;
            fiv_b = in.back_b;
        }
        let own_r = rotate_rows(inst.rotation, fiv_r);
        let own_g = rotate_rows(inst.rotation, fiv_g);
        let own_b = rotate_rows(inst.rotation, fiv_b);
        base = max(vec3f(
            dot(frame.fiv_total[0].xyz - own_r, n),
            dot(frame.fiv_total[1].xyz - own_g, n),
            dot(frame.fiv_total[2].xyz - own_b, n),
        ), vec3f(0.0));
    } else {
        base = irradiance_at(n);
    }
    base += ground_band(in.world, n);
    var geometric = n;
    if dot(face, face) > 0.0 {
        geometric = normalize(face);
        if dot(geometric, dir) > 0.0 {
            geometric = -geometric;
        }
    }
    let oct = octahedron_encode(geometric);
    var out: GBuffer;
    out.position = vec4f(in.world, f32(in.instance + 1u));
    out.normal = vec4f(n, reflects);
    out.base = vec4f(base, oct.x);
    var albedo = inst.albedo;
    if (inst.flags & FLAG_ALBEDO_OVERRIDE) == 0u {
        albedo = material.base_color * in.color;
        if material.textured != 0u {
            let size = vec2f(textureDimensions(material_texture, 0));
            let lod = log2(max(length(duv_dx * size), length(duv_dy * size)));
            albedo *= textureSampleLevel(material_texture, material_sampler, in.uv, lod).rgb;
        }
    }
    out.albedo = vec4f(clamp(albedo, vec3f(0.0), vec3f(1.0)), oct.y);
    return out;
}

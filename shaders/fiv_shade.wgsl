// Pass 2 of a FIV frame: shade the G-buffer (algorithms.md §1.6–1.11), one 8×8 tile per
// workgroup. The tile first bounds its surface points, keeps only the occluders whose ρ_max
// sphere reaches that box (so cost follows the occluders near the pixels, not the scene's
// total), then every pixel subtracts those occluders' shadows from its unshadowed irradiance.
// Twin of render::cpu::fiv::FivRenderer::irradiance.

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(2) var<storage, read> occluders: array<Occluder>;
@group(0) @binding(3) var<storage, read> grids: array<Grid>;
// The grids' sample lines: f32 values, or for a grid with `half` set f16 values two to a word
// (Storage::F16 grids go to the device as they are stored in the cache: half the bytes).
@group(0) @binding(4) var<storage, read> grid_data: array<vec4u>;
@group(0) @binding(5) var background: texture_2d<f32>;
@group(0) @binding(6) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(7) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(8) var gbuffer_base: texture_2d<f32>;
@group(0) @binding(9) var image: texture_storage_2d<rgba32float, write>;
@group(0) @binding(10) var gbuffer_albedo: texture_2d<f32>;
// The extracted disc lights and their shadow maps, one layer each (light_shadow.rs): the
// nearest caster's depth and instance, and the nearest caster's past that instance where it
// does not shadow itself (1×1, never read, when no caster is such).
@group(0) @binding(11) var<storage, read> lights: array<Light>;
@group(0) @binding(12) var shadow_maps: texture_2d_array<f32>;
@group(0) @binding(13) var shadow_past_owner: texture_2d_array<f32>;
// Their min/max pyramids (render::gpu::layout::PyramidLevels), built once after the maps;
// read only once `frame.shadow_pyramid` says they are.
@group(0) @binding(14) var<storage, read> shadow_pyramid: array<vec2f>;

const TILE: u32 = 8u;
const TILE_PIXELS: u32 = 64u;
// Occluders one tile keeps; past this the tile falls back to testing every occluder.
const MAX_TILE_OCCLUDERS: u32 = 256u;
// Occluders one pixel combines with the overlap term; further ones add without it (None).
const MAX_PIXEL_OCCLUDERS: u32 = 64u;
const BIG: f32 = 3.0e38;

var<workgroup> tile_lo: array<vec3f, TILE_PIXELS>;
var<workgroup> tile_hi: array<vec3f, TILE_PIXELS>;
var<workgroup> tile_list: array<u32, MAX_TILE_OCCLUDERS>;
var<workgroup> tile_count: atomic<u32>;

// Sample `s`'s line (Grid): three 16-byte loads in f32, where one scalar load a value and a
// validity bit took thirteen; in f16 a line is 6 words, so it starts at a vec4's x (even s)
// or z (odd s) and two loads hold it.
fn grid_line(g: Grid, s: u32) -> array<vec4f, 3> {
    if g.half != 0u {
        let k = g.data_offset + ((3u * s) >> 1u);
        let a = grid_data[k];
        let b = grid_data[k + 1u];
        let odd = (s & 1u) != 0u;
        let w0 = select(a.xy, a.zw, odd);
        let w1 = select(a.zw, b.xy, odd);
        let w2 = select(b.xy, b.zw, odd);
        return array<vec4f, 3>(
            vec4f(unpack2x16float(w0.x), unpack2x16float(w0.y)),
            vec4f(unpack2x16float(w1.x), unpack2x16float(w1.y)),
            vec4f(unpack2x16float(w2.x), unpack2x16float(w2.y)),
        );
    }
    let k = g.data_offset + 3u * s;
    return array<vec4f, 3>(
        bitcast<vec4f>(grid_data[k]),
        bitcast<vec4f>(grid_data[k + 1u]),
        bitcast<vec4f>(grid_data[k + 2u]),
    );
}

// shading::grid_lookup::GridLookup::value, with invalid corners (inside the mesh, past the
// surface layer) carried as zero data of weight 0, so the renormalised trilinear weights are
// the CPU's. Returns the FIV's three channel vectors in the occluder frame in rows 0..2, the
// total weight in row 3's x (0 when out of range or when no corner is valid) and the blocked
// radiance, where the grid has it, in row 3's yzw. Only the first `shells` radial shells are
// used, the value faded to zero over the last interval of those, `reach` their radius over
// the grid's (the reach, as on the CPU).
fn grid_lookup(g: Grid, q: vec3f, shells: u32, reach: f32) -> array<vec4f, 4> {
    var out: array<vec4f, 4>;
    let rho = length(q);
    if rho > reach * g.radius {
        return out;
    }
    let nt = f32(g.n_theta);
    let np = f32(g.n_phi);
    let nr = f32(g.n_rho);
    // GridSpec's IndexMap::index: azimuth and polar angle in one call, as the CPU takes them.
    let angles = fiv_atan2(vec3f(q.y, length(q.xy), 0.0), vec3f(q.x, q.z, 1.0));
    var theta = angles.x;
    if theta < 0.0 {
        theta += TAU;
    }
    let phi = angles.y;
    let r = clamp(rho, g.rho_min_factor * g.radius, g.rho_max_factor * g.radius);
    var f = r;
    if g.spacing == 1u {
        f = log(r);
    } else if g.spacing == 2u {
        f = 1.0 / r;
    }
    var fi = theta / TAU * nt;
    if fi >= nt {
        fi -= nt; // −0 rounded up to 2π
    }
    let fj = clamp(phi / PI * (np - 1.0), 0.0, np - 1.0);
    let fk = clamp(f * g.rho_scale + g.rho_offset, 0.0, nr - 1.0);
    // Integer % and / per lane are scalar on a CPU driver's SIMD: comparisons and shifts.
    let i0 = min(u32(fi), g.n_theta - 1u);
    let j0 = u32(floor(fj));
    let k0 = u32(floor(fk));
    let ti = fi - floor(fi);
    let tj = fj - floor(fj);
    let tk = fk - floor(fk);
    let i1 = select(i0 + 1u, 0u, i0 + 1u == g.n_theta);
    let j1 = min(j0 + 1u, g.n_phi - 1u);
    let k1 = min(k0 + 1u, g.n_rho - 1u);
    var total = 0.0;
    var sum: array<vec4f, 3>;
    for (var c = 0u; c < 8u; c++) {
        let i = select(i0, i1, (c & 1u) != 0u);
        let j = select(j0, j1, (c & 2u) != 0u);
        let k = select(k0, k1, (c & 4u) != 0u);
        let wi = select(1.0 - ti, ti, (c & 1u) != 0u);
        let wj = select(1.0 - tj, tj, (c & 2u) != 0u);
        let wk = select(1.0 - tk, tk, (c & 4u) != 0u);
        let line = grid_line(g, i + g.n_theta * (j + g.n_phi * k));
        // The sample's weight: 1 or 0, stored, or the sign bit of its last value.
        var valid = line[2].y;
        if g.with_mass != 0u {
            valid = select(1.0, 0.0, (bitcast<u32>(line[2].w) >> 31u) != 0u);
        }
        let w = wi * wj * wk * valid;
        sum[0] += w * line[0];
        sum[1] += w * line[1];
        sum[2] += w * line[2];
        total += w;
    }
    out[0] = vec4f(sum[0].xyz, 0.0);
    out[1] = vec4f(sum[0].w, sum[1].xy, 0.0);
    out[2] = vec4f(sum[1].zw, sum[2].x, 0.0);
    var mass = vec3f(0.0);
    if g.with_mass != 0u {
        mass = sum[2].yzw;
    }
    if total > 1e-6 {
        // The fade to zero over the last radial interval (see shading::grid_lookup).
        let fade = clamp(f32(shells) - 1.0 - fk, 0.0, 1.0);
        out[0] *= fade / total;
        out[1] *= fade / total;
        out[2] *= fade / total;
        mass *= fade / total;
    } else {
        total = 0.0;
    }
    out[3] = vec4f(total, mass);
    return out;
}

// shading::occlusion::fitted_cap_irradiance: one channel of CapFit.
fn fitted_cap(fiv: vec3f, mass: f32, n: vec3f) -> f32 {
    let len = length(fiv);
    if len <= 0.0 || mass <= 0.0 {
        return 0.0;
    }
    let cos_alpha = clamp(2.0 * len / mass - 1.0, 0.0, 1.0);
    let s2 = 1.0 - cos_alpha * cos_alpha;
    let cbc = dot(fiv, n) / len;
    if s2 < 1e-6 {
        return len * max(cbc, 0.0);
    }
    return len * clamped_cap_integral(cbc, s2) / (PI * s2);
}

// shading::support: the support table's face steps (SUPPORT_STEPS, from SUPPORT_FACE_STEPS)
// and side, and the contact slack (CONTACT_SLACK), generated from the Rust definitions.

fn support_value(g: Grid, k: u32) -> f32 {
    return bitcast<f32>(grid_data[g.support_offset + (k >> 2u)][k & 3u]);
}

// SupportTable::reach_along: how far the occluder reaches along the unit direction u from
// the grid's centre, read bilinearly on u's cube face (never less than the truth).
fn support_reach(g: Grid, u: vec3f) -> f32 {
    let a = abs(u);
    // The major axis and the next two in turn (no integer % per lane).
    var m = a.z;
    var c = u.z;
    var st = u.xy;
    var face = 4u;
    if a.x >= a.y && a.x >= a.z {
        m = a.x;
        c = u.x;
        st = u.yz;
        face = 0u;
    } else if a.y >= a.z {
        m = a.y;
        c = u.y;
        st = u.zx;
        face = 2u;
    }
    if c < 0.0 {
        face += 1u;
    }
    let n = f32(SUPPORT_STEPS);
    let f = clamp((st / m + 1.0) * 0.5 * n, vec2f(0.0), vec2f(n));
    let i0 = min(u32(f.x), SUPPORT_STEPS - 1u);
    let j0 = min(u32(f.y), SUPPORT_STEPS - 1u);
    let t = f - vec2f(f32(i0), f32(j0));
    let base = face * SUPPORT_SIDE * SUPPORT_SIDE + i0 * SUPPORT_SIDE + j0;
    let v00 = support_value(g, base);
    let v01 = support_value(g, base + 1u);
    let v10 = support_value(g, base + SUPPORT_SIDE);
    let v11 = support_value(g, base + SUPPORT_SIDE + 1u);
    let top = v00 + (v01 - v00) * t.y;
    let bottom = v10 + (v11 - v10) * t.y;
    return (top + (bottom - top) * t.x) * m;
}

// occlusion::Behind::share: the most of the blocked radiance that can come from below the
// horizon of a receiver at q (grid frame) with normal n, as a share of it.
fn below_share(g: Grid, q: vec3f, n: vec3f) -> f32 {
    // Both short by the contact slack of the radius (SupportTable::behind).
    let slack = CONTACT_SLACK * g.radius;
    let depth = support_reach(g, -n) + dot(q, n) - slack;
    if depth <= 0.0 {
        return 0.0;
    }
    // The nearer of the bounding sphere and the vertices' box (SupportTable::behind), the box
    // stored after the table.
    return min(depth / max(support_gap(g, q), slack), 1.0);
}

// How far q (grid frame) lies outside the nearer of the bounding sphere and the vertices' box
// (the box stored after the support table), 0 inside both (OccluderView::gap on the CPU).
fn support_gap(g: Grid, q: vec3f) -> f32 {
    let b = 6u * SUPPORT_SIDE * SUPPORT_SIDE;
    let lo = vec3f(support_value(g, b), support_value(g, b + 1u), support_value(g, b + 2u));
    let hi = vec3f(support_value(g, b + 3u), support_value(g, b + 4u), support_value(g, b + 5u));
    let to_box = length(max(max(lo - q, q - hi), vec3f(0.0)));
    return max(length(q) - g.radius, to_box);
}

// One occluder's occluded irradiance at (p, n), or vec4(-1) when it cannot shadow the point;
// its cap (axis, sin²α) in `cap`, and how near it comes to p in `gap` (world units) where
// `gap` comes in non-negative (it is left as it was when p is out of reach, or when it comes
// in negative: a pixel that is not a block's corner has no use for it). The pixel works in the occluder's frame
// (FivRenderer::irradiance_with): its offset and normal are turned in, and the grid's values
// stay as stored (their dot products and lengths do not change), instead of turning the three
// FIVs out.
fn occluder_shadow(o: Occluder, p: vec3f, n: vec3f, cap: ptr<function, vec4f>, gap: ptr<function, f32>) -> vec3f {
    // Out of its reach: no lookup (FivRenderer::irradiance_with).
    let v = o.world_center - p;
    if dot(v, v) > o.reach * o.reach {
        return vec3f(-1.0);
    }
    let g = grids[o.grid];
    let q = rotate_rows(o.inverse_rotation, p - o.translation) / o.scale - g.center;
    if *gap >= 0.0 {
        *gap = support_gap(g, q) * o.scale;
    }
    // Cap::new and Cap::below_horizon.
    let d = max(length(v), 1e-12);
    let axis = v / d;
    let s2 = min((o.world_radius / d) * (o.world_radius / d), 1.0);
    *cap = vec4f(axis, s2);
    if dot(axis, n) <= -sqrt(s2) {
        return vec3f(-1.0);
    }
    // Look up in the grid's frame.
    let f = grid_lookup(g, q, o.reach_shells, o.reach / (o.scale * g.radius));
    if f[3].x <= 0.0 {
        return vec3f(-1.0);
    }
    let fr = f[0].xyz;
    let fg = f[1].xyz;
    let fb = f[2].xyz;
    let nl = rotate_rows(o.inverse_rotation, n);
    // occluded_irradiance.
    let raw = vec3f(dot(fr, nl), dot(fg, nl), dot(fb, nl));
    var corrected = raw;
    if frame.partial_mode == 2u && g.with_mass != 0u {
        // CapFit (shading::occlusion::fitted_cap_irradiance), per channel.
        // What the fit adds kept to what can come from below the horizon; where nothing can,
        // the raw dot product, and no fit (occlusion::occluded_irradiance).
        let share = below_share(g, q, nl);
        if share > 0.0 {
            let m = f[3].yzw;
            let fitted = vec3f(fitted_cap(fr, m.x, nl), fitted_cap(fg, m.y, nl), fitted_cap(fb, m.z, nl));
            corrected = min(fitted, raw + max(m, vec3f(0.0)) * share);
        }
    } else if frame.partial_mode != 0u {
        let cbc = dot(axis, n);
        let corr = clamped_cap_integral(cbc, s2) / (PI * s2) - cbc;
        corrected = raw + vec3f(length(fr), length(fg), length(fb)) * max(corr, 0.0);
    }
    // Cap::of_blocked_light: the overlap follows where the blocked light sits, a fitted cap
    // kept inside the bounding one. Only CapOverlap reads it; the FIVs' sum is the one vector
    // turned back out to the world.
    if frame.overlap_mode == 1u && g.with_mass != 0u {
        let fsum = rotate_rows(o.rotation, fr + fg + fb);
        let len = length(fsum);
        let total_mass = f[3].y + f[3].z + f[3].w;
        let cb = sqrt(max(1.0 - s2, 0.0));
        if len > 0.0 && total_mass > 0.0 {
            let cf = clamp(2.0 * len / total_mass - 1.0, 0.0, 1.0);
            if cf > cb {
                let sf = sqrt(max(1.0 - cf * cf, 0.0));
                let sb = sqrt(s2);
                let cos_t = cb * cf + sb * sf;
                let sin_t = sb * cf - cb * sf;
                var light_axis = fsum / len;
                let cos_d = dot(light_axis, axis);
                if cos_d < cos_t {
                    let across = light_axis - cos_d * axis;
                    let l = length(across);
                    light_axis = axis;
                    if l > 1e-6 {
                        light_axis = cos_t * axis + sin_t * (across / l);
                    }
                }
                *cap = vec4f(light_axis, sf * sf);
            }
        }
    }
    return max(corrected, vec3f(0.0));
}

// shading::light_shadow: constants, the per-pixel rotation, the Vogel taps and PCSS.
// NO_OWNER (no instance: a receiver that shadows itself reads the first layer only),
// BLOCKER_TAPS, FILTER_TAPS, MAX_KERNEL_TEXELS, MAX_SLOPE and GOLDEN_ANGLE are generated from
// light_shadow's (render::gpu::constants).

fn pixel_rotation(x: u32, y: u32) -> f32 {
    var h = (x * 1973u + y * 9277u) ^ 0x9E3779B9u;
    h = h * 747796405u + 2891336453u;
    var word = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    word = (word >> 22u) ^ word;
    return f32(word >> 8u) / f32(1u << 24u) * TAU;
}

fn vogel_tap(k: u32, count: u32, rotation: f32) -> vec2f {
    let r = sqrt((f32(k) + 0.5) / f32(count));
    let a = f32(k) * GOLDEN_ANGLE + rotation;
    return vec2f(cos(a), sin(a)) * r;
}

// ShadowMap::at: `own` is the receiver's instance when it does not shadow itself, else NO_OWNER.
fn shadow_depth(layer: u32, size: u32, t: vec2f, own: u32) -> f32 {
    let n = i32(size);
    let i = i32(t.x);
    let j = i32(t.y);
    if i < 0 || j < 0 || i >= n || j >= n {
        return EMPTY_DEPTH;
    }
    let texel = textureLoad(shadow_maps, vec2i(i, j), i32(layer), 0);
    if own != NO_OWNER && texel.y == f32(own) {
        return textureLoad(shadow_past_owner, vec2i(i, j), i32(layer), 0).x;
    }
    return texel.x;
}

// PyramidLevels: level `k`'s blocks a side and its first block in a layer; the levels halve
// (rounding up) from the map's size down to one block.
fn pyramid_level(size: u32, k: u32) -> vec2u {
    var side = size;
    var offset = 0u;
    for (var i = 0u; i <= k; i++) {
        offset += select(0u, side * side, i > 0u);
        side = (side + 1u) / 2u;
    }
    return vec2u(side, offset);
}

// PyramidLevels: how many levels a map of `size` texels has, and a layer's length in blocks.
fn pyramid_extent(size: u32) -> vec2u {
    var side = size;
    var count = 0u;
    var len = 0u;
    while side > 1u {
        side = (side + 1u) / 2u;
        count += 1u;
        len += side * side;
    }
    return vec2u(count, len);
}

// ShadowMap::range: the nearest and farthest depth any receiver reads over the texels
// [lo, hi] (texels outside the map count as empty), from the pyramid level whose blocks are at
// least the region's span. Unlike the CPU twin's, its bounds do not depend on the receiver:
// the first layer's nearest and either layer's farthest (looser where a receiver that does not
// shadow itself reads past its own caster, never wrong).
fn shadow_range(l: Light, layer: u32, lo: vec2f, hi: vec2f, extent: vec2u) -> vec2f {
    let n = f32(l.size);
    let outside = lo.x < 0.0 || lo.y < 0.0 || hi.x >= n || hi.y >= n;
    let span = max(max(hi.x - lo.x, hi.y - lo.y), 1.0);
    let k = min(u32(max(ceil(log2(span)), 1.0)) - 1u, extent.x - 1u);
    let level = pyramid_level(l.size, k);
    let base = layer * extent.y + level.y;
    let block = f32(1u << (k + 1u));
    let last = f32(level.x - 1u);
    let first_block = vec2u(min(max(lo, vec2f(0.0)) / block, vec2f(last)));
    let last_block = vec2u(min(max(hi, vec2f(0.0)) / block, vec2f(last)));
    var near = EMPTY_DEPTH;
    var far = select(0.0, EMPTY_DEPTH, outside);
    for (var j = first_block.y; j <= last_block.y; j++) {
        for (var i = first_block.x; i <= last_block.x; i++) {
            let b = shadow_pyramid[base + j * level.x + i];
            near = min(near, b.x);
            far = max(far, b.y);
        }
    }
    return vec2f(near, far);
}

// (receiver depth at the tap's texel centre, stored depth there).
fn shadow_tap(l: Light, layer: u32, centre: vec2f, depth: f32, slope: vec2f, offset: vec2f, own: u32) -> vec2f {
    let t = floor(centre + offset);
    let receiver = depth + dot(slope, (t + vec2f(0.5) - centre) * l.texel);
    return vec2f(receiver, shadow_depth(layer, l.size, t, own));
}

fn light_visibility(l: Light, layer: u32, p: vec3f, n: vec3f, rotation: f32, own: u32) -> f32 {
    // `n` is the surface's own (geometric) normal: its plane is what the map is compared with.
    let q = p + n * l.texel;
    let centre = (vec2f(dot(l.u, q), dot(l.v, q)) - l.origin) / l.texel;
    let depth = l.near - dot(l.to_light, q);
    let nl = dot(n, l.to_light);
    var slope = vec2f(dot(n, l.u), dot(n, l.v)) / (max(abs(nl), 1.0 / MAX_SLOPE) * select(-1.0, 1.0, nl >= 0.0));
    let slope_len = length(slope);
    if slope_len > MAX_SLOPE {
        slope *= MAX_SLOPE / slope_len;
    }
    let search = clamp(depth * l.tan_radius / l.texel, 1.0, MAX_KERNEL_TEXELS);
    // light_shadow::visibility's early answers: every tap's texel lies within `search + 1`
    // texels of the centre, its receiver depth within the plane's rise over that; when even the
    // nearest stored depth there is behind the farthest receiver, no tap finds a blocker (lit),
    // when even the farthest is in front of the nearest, every tap does (umbra).
    let extent = pyramid_extent(l.size);
    if frame.shadow_pyramid != 0u && extent.x > 1u {
        let reach = search + 1.0;
        let rise = (abs(slope.x) + abs(slope.y)) * reach * l.texel;
        let r = shadow_range(l, layer, floor(centre - vec2f(reach)), floor(centre + vec2f(reach)), extent);
        if r.x >= depth + rise - l.bias {
            return 1.0;
        }
        if r.y < depth - rise - l.bias {
            return 0.0;
        }
    }
    var blockers = 0u;
    var sum = 0.0;
    for (var k = 0u; k < BLOCKER_TAPS; k++) {
        let s = shadow_tap(l, layer, centre, depth, slope, vogel_tap(k, BLOCKER_TAPS, rotation) * search, own);
        if s.y < s.x - l.bias {
            blockers += 1u;
            sum += s.x - s.y;
        }
    }
    if blockers == 0u {
        return 1.0;
    }
    let distance = sum / f32(blockers);
    let radius = clamp(distance * l.tan_radius / l.texel, 0.5, MAX_KERNEL_TEXELS);
    var lit = 0u;
    for (var k = 0u; k < FILTER_TAPS; k++) {
        let s = shadow_tap(l, layer, centre, depth, slope, vogel_tap(k, FILTER_TAPS, rotation) * radius, own);
        if s.y >= s.x - l.bias {
            lit += 1u;
        }
    }
    return f32(lit) / f32(FILTER_TAPS);
}

// FivRenderer::light_irradiance: every light's L ∫_disc max(0, N·ω) dω times its visibility,
// on instance `instance`.
fn lights_irradiance(p: vec3f, n: vec3f, geometric: vec3f, pixel: vec2u, instance: u32) -> vec3f {
    var sum = vec3f(0.0);
    if frame.light_count == 0u {
        return sum;
    }
    let rotation = pixel_rotation(pixel.x, pixel.y);
    let own = select(NO_OWNER, instance, (instances[instance].flags & FLAG_PAST_OWN_SHADOW) != 0u);
    for (var k = 0u; k < frame.light_count; k++) {
        let l = lights[k];
        // shading::light_shadow::above_plane: the part of the disc above the triangle's plane.
        let sin_radius = sqrt(l.sin2);
        var above = select(0.0, 1.0, dot(geometric, l.direction) > 0.0);
        if sin_radius > 0.0 {
            above = clamp((dot(geometric, l.direction) + sin_radius) / (2.0 * sin_radius), 0.0, 1.0);
        }
        let e = l.radiance * clamped_cap_integral(dot(n, l.direction), l.sin2) * above;
        if max(e.x, max(e.y, e.z)) <= 0.0 {
            continue;
        }
        var v = 1.0;
        if l.has_map != 0u {
            v = light_visibility(l, k, p, geometric, rotation, own);
        }
        sum += e * v;
    }
    return sum;
}

// The occluders' shadows at the point occluders_shadow shades, and each one's OverlapCap (only
// CapOverlap fills and reads them). Private globals, not the function's locals: as locals,
// lavapipe's pass took twice as long (docs/measurements.md).
var<private> shadows: array<vec3f, MAX_PIXEL_OCCLUDERS>;
var<private> caps: array<array<vec4f, 2>, MAX_PIXEL_OCCLUDERS>;

// What the occluders block of the irradiance `base` at (p, n) on `instance`
// (FivRenderer::blocked_irradiance: every candidate's shadow, combined by
// shading::occlusion::combine), and, with `with_clearance`, how near the nearest comes (world
// units; BIG: none reaches p). The candidates are the tile's list (`use_list`) or every
// occluder.
fn occluders_shadow(p: vec3f, n: vec3f, instance: u32, base: vec3f, use_list: bool, candidates: u32, with_clearance: bool) -> vec4f {
    var count = 0u;
    var extra = vec3f(0.0);
    var sum = vec3f(0.0);
    var largest = vec3f(0.0);
    var clearance = BIG;
    for (var c = 0u; c < candidates; c++) {
        var o = c;
        if use_list {
            o = tile_list[c];
        }
        let occ = occluders[o];
        if occ.instance == instance {
            continue; // an object's shadow on itself is its self-shadow FIV
        }
        var cap: vec4f;
        var gap = select(-1.0, BIG, with_clearance);
        let i = occluder_shadow(occ, p, n, &cap, &gap);
        clearance = min(clearance, abs(gap));
        if i.x < 0.0 || max(i.x, max(i.y, i.z)) <= 0.0 {
            continue;
        }
        sum += i;
        largest = max(largest, i);
        if count < MAX_PIXEL_OCCLUDERS {
            shadows[count] = i;
            if frame.overlap_mode == 1u {
                caps[count] = overlap_cap(cap);
            }
            count += 1u;
        } else {
            extra += i;
        }
    }

    // shading::occlusion::combine.
    var occluded = vec3f(0.0);
    if count > 0u {
        var combined = sum;
        if frame.overlap_mode == 2u {
            let safe = max(base, vec3f(1e-20));
            var free = vec3f(1.0);
            for (var a = 0u; a < count; a++) {
                free *= vec3f(1.0) - min(shadows[a] / safe, vec3f(1.0));
            }
            combined = base * (vec3f(1.0) - free) + extra;
        } else if frame.overlap_mode == 1u {
            var shared_part = vec3f(0.0);
            for (var a = 0u; a < count; a++) {
                for (var b = a + 1u; b < count; b++) {
                    // shading::occlusion::shared_irradiance: the denser cap's estimate.
                    let oa = caps[a][0].w;
                    let ob = caps[b][0].w;
                    if oa > 0.0 && ob > 0.0 {
                        let both = overlap_intersection(caps[a], caps[b]);
                        if both > 0.0 {
                            shared_part += min(
                                max(shadows[a] * (both / oa), shadows[b] * (both / ob)),
                                min(shadows[a], shadows[b]),
                            );
                        }
                    }
                }
            }
            combined = sum - shared_part;
        }
        occluded = min(max(combined, largest), max(base, largest));
    }
    return vec4f(occluded, clearance);
}

// Lists in `tile_list` the occluders whose reach (ρ_max at most) touches the box of the
// workgroup's points, each invocation giving the box of its own (lo > hi: none), and returns
// how many there are (past MAX_TILE_OCCLUDERS the list is incomplete). Call it from every
// invocation of the workgroup: it holds barriers.
fn list_tile_occluders(li: u32, own_lo: vec3f, own_hi: vec3f) -> u32 {
    if li == 0u {
        atomicStore(&tile_count, 0u);
    }
    tile_lo[li] = own_lo;
    tile_hi[li] = own_hi;
    workgroupBarrier();
    // Two levels (a row's 8 invocations, then the 8 rows), so two barriers instead of a tree's
    // six: on a CPU driver each barrier switches every lane group of the workgroup.
    if li < TILE {
        var row_lo = tile_lo[li * TILE];
        var row_hi = tile_hi[li * TILE];
        for (var k = 1u; k < TILE; k++) {
            row_lo = min(row_lo, tile_lo[li * TILE + k]);
            row_hi = max(row_hi, tile_hi[li * TILE + k]);
        }
        tile_lo[li * TILE] = row_lo;
        tile_hi[li * TILE] = row_hi;
    }
    workgroupBarrier();
    var lo = tile_lo[0];
    var hi = tile_hi[0];
    for (var r = 1u; r < TILE; r++) {
        lo = min(lo, tile_lo[r * TILE]);
        hi = max(hi, tile_hi[r * TILE]);
    }
    if lo.x <= hi.x {
        for (var o = li; o < frame.occluder_count; o += TILE_PIXELS) {
            let occ = occluders[o];
            let reach = occ.reach;
            let c = occ.world_center;
            let gap = max(lo - c, vec3f(0.0)) + max(c - hi, vec3f(0.0));
            if dot(gap, gap) <= reach * reach {
                let slot = atomicAdd(&tile_count, 1u);
                if slot < MAX_TILE_OCCLUDERS {
                    tile_list[slot] = o;
                }
            }
        }
    }
    workgroupBarrier();
    return atomicLoad(&tile_count);
}

// The occluders' shadows are shaded where they change and blended where they are smooth
// (render::cpu::shadow_tiles, whose note says why; `fiv.shadow_step`, `fiv.shadow_tolerance`).
// The film is cut into blocks `step` pixels on a side from its top-left pixel, the last ones
// ending at its edge: the CPU twin's first level. Three dispatches:
// - cs_lattice shades every block's four corners and its middle, with the occluders listed
//   for its patch of the film;
// - cs_blocks decides, once a block, whether its blend holds (shadow_tiles::BlockFit): the
//   corners see one surface with one normal, the block is small beside how near the nearest
//   occluder comes, and the blend predicts the middle;
// - in cs_main a pixel of a block whose blend holds takes it if it sees the corners' surface
//   with their normal inside their box; other pixels shade for themselves.
// The CPU twin cuts a failing block in four and tries again; here each level would be two
// more dispatches, and resolving the levels inside a workgroup between barriers made the pass
// slower on lavapipe than shading every pixel (docs/measurements.md).
// `lattice` holds the corners first, row-major ((across + 1) × (down + 1)), then the middles
// (across × down), each (blocked irradiance, clearance); then three words a block: the
// corners' box grown by the slack (lo, hi), the instance whose pixels take the blend in lo's w
// (as a float, exact below 2^24; −1: none), and the first corner's normal.
@group(0) @binding(15) var<storage, read_write> lattice: array<vec4f>;
// With `frame.count_shaded`: the pixels (0) and the lattice points (1) whose occluders were
// looked up (RenderStats::shaded_shadows).
@group(0) @binding(16) var<storage, read_write> shade_count: array<atomic<u32>, 2>;

// shadow_tiles::NORMAL_COS, BOX_SLACK and SIZE_PER_GAP are generated from the Rust definitions.

// The block step, and the blocks across and down the film.
fn film_blocks() -> vec3u {
    let s = max(frame.shadow_step, 1u);
    return vec3u(s, (frame.width + s - 1u) / s, (frame.height + s - 1u) / s);
}

// Block b's first and last pixel (x0, y0, x1, y1), the last clamped to the film.
fn block_span(b: vec2u, s: u32) -> vec4u {
    let first = b * s;
    return vec4u(first, min(first + s, vec2u(frame.width, frame.height) - 1u));
}

// A block's corners in `lattice` (c0 c1 / c2 c3) and its middle's, from the blocks' layout.
fn corner_indices(block: vec2u, b: vec3u) -> array<u32, 4> {
    let across = b.y + 1u;
    let first = block.y * across + block.x;
    return array<u32, 4>(first, first + 1u, first + across, first + across + 1u);
}

fn middle_index(block: vec2u, b: vec3u) -> u32 {
    return (b.y + 1u) * (b.z + 1u) + block.y * b.y + block.x;
}

fn block_record(block: vec2u, b: vec3u) -> u32 {
    return (b.y + 1u) * (b.z + 1u) + b.y * b.z + 3u * (block.y * b.y + block.x);
}

// The blend of the corners' values at t across the block.
fn corner_blend(v: array<vec3f, 4>, t: vec2f) -> vec3f {
    return mix(mix(v[0], v[1], t.x), mix(v[2], v[3], t.x), t.y);
}

fn finite3(v: vec3f) -> bool {
    // NaN fails every comparison.
    return all(abs(v) <= vec3f(BIG));
}

// One invocation a block over a 2D dispatch of 64-wide workgroups, which a film at step 2
// needs past 65,535 workgroups.
fn flat_index(gid: vec3u, groups: vec3u) -> u32 {
    return gid.y * groups.x * 64u + gid.x;
}

// Shades the lattice's corner (i, j) and the middle of block (i, j), where they exist, over
// 8 × 8 of each a workgroup: a patch of the film whose occluders are listed as cs_main's
// tiles list theirs, so far occluders cost the lattice nothing either.
@compute @workgroup_size(8, 8, 1)
fn cs_lattice(
    @builtin(global_invocation_id) gid: vec3u,
    @builtin(local_invocation_index) li: u32,
) {
    let b = film_blocks();
    let size = vec2u(frame.width, frame.height);
    let ij = gid.xy;
    let corner_at = vec2i(min(ij * b.x, size - 1u));
    let span = block_span(min(ij, vec2u(b.y, b.z) - 1u), b.x);
    let middle_at = vec2i((span.xy + span.zw) / 2u);
    let cp = textureLoad(gbuffer_position, corner_at, 0);
    let cn = textureLoad(gbuffer_normal, corner_at, 0);
    let mp = textureLoad(gbuffer_position, middle_at, 0);
    let mn = textureLoad(gbuffer_normal, middle_at, 0);
    let corner = ij.x <= b.y && ij.y <= b.z && cp.w > 0.5 && cn.w > 0.5;
    let middle = ij.x < b.y && ij.y < b.z && mp.w > 0.5 && mn.w > 0.5;
    var lo = vec3f(BIG);
    var hi = vec3f(-BIG);
    if corner {
        lo = cp.xyz;
        hi = cp.xyz;
    }
    if middle {
        lo = min(lo, mp.xyz);
        hi = max(hi, mp.xyz);
    }
    let listed = list_tile_occluders(li, lo, hi);
    let use_list = listed <= MAX_TILE_OCCLUDERS;
    let candidates = select(frame.occluder_count, listed, use_list);
    if ij.x <= b.y && ij.y <= b.z {
        lattice[ij.y * (b.y + 1u) + ij.x] = lattice_point(corner, corner_at, cp, cn, use_list, candidates);
    }
    if ij.x < b.y && ij.y < b.z {
        lattice[middle_index(ij, b)] = lattice_point(middle, middle_at, mp, mn, use_list, candidates);
    }
}

// A lattice point's entry: its blocked irradiance and clearance where it sees a front face
// (`surface`), else none and no occluder near.
fn lattice_point(surface: bool, pix: vec2i, pos: vec4f, nrm: vec4f, use_list: bool, candidates: u32) -> vec4f {
    if !surface {
        return vec4f(0.0, 0.0, 0.0, BIG);
    }
    if frame.count_shaded != 0u {
        atomicAdd(&shade_count[1], 1u);
    }
    let base = textureLoad(gbuffer_base, pix, 0).xyz;
    return occluders_shadow(pos.xyz, nrm.xyz, u32(pos.w) - 1u, base, use_list, candidates, true);
}

// Decides block k's blend (BlockFit::of, admits of the middle, predicts) into its record.
@compute @workgroup_size(64, 1, 1)
fn cs_blocks(
    @builtin(global_invocation_id) gid: vec3u,
    @builtin(num_workgroups) groups: vec3u,
) {
    let b = film_blocks();
    let k = flat_index(gid, groups);
    if k >= b.y * b.z {
        return;
    }
    let block = vec2u(k % b.y, k / b.y);
    let span = block_span(block, b.x);
    var index = corner_indices(block, b);
    var at = array<vec2u, 4>(span.xy, span.zy, span.xw, span.zw);
    let mid_at = (span.xy + span.zw) / 2u;
    let m = vec2i(mid_at);
    let mp = textureLoad(gbuffer_position, m, 0);
    let mn = textureLoad(gbuffer_normal, m, 0);
    let mv = lattice[middle_index(block, b)].xyz;
    var blocked: array<vec3f, 4>;
    var fits = mp.w > 0.5 && mn.w > 0.5 && finite3(mv);
    let instance = u32(max(mp.w, 1.0)) - 1u;
    var n0 = vec3f(0.0);
    var lo = vec3f(BIG);
    var hi = vec3f(-BIG);
    var clearance = BIG;
    var dimmest = textureLoad(gbuffer_base, m, 0).xyz;
    for (var j = 0u; j < 4u; j++) {
        let c = vec2i(at[j]);
        let cp = textureLoad(gbuffer_position, c, 0);
        let cn = textureLoad(gbuffer_normal, c, 0);
        if j == 0u {
            n0 = cn.xyz;
        }
        let v = lattice[index[j]];
        blocked[j] = v.xyz;
        fits = fits && cp.w > 0.5 && cn.w > 0.5 && u32(cp.w) - 1u == instance
            && dot(cn.xyz, n0) >= NORMAL_COS && finite3(v.xyz) && finite3(cp.xyz);
        lo = min(lo, cp.xyz);
        hi = max(hi, cp.xyz);
        clearance = min(clearance, v.w);
        dimmest = min(dimmest, textureLoad(gbuffer_base, c, 0).xyz);
    }
    let size = length(hi - lo);
    lo -= vec3f(BOX_SLACK * size);
    hi += vec3f(BOX_SLACK * size);
    fits = fits && size <= SIZE_PER_GAP * clearance && dot(mn.xyz, n0) >= NORMAL_COS
        && all(mp.xyz >= lo) && all(mp.xyz <= hi);
    // BlockFit::predicts: the blend misses the middle by at most the tolerance times the
    // dimmest unshadowed irradiance of the five.
    let t = vec2f(mid_at - span.xy) / vec2f(max(span.zw - span.xy, vec2u(1u)));
    fits = fits && all(abs(corner_blend(blocked, t) - mv) <= dimmest * frame.shadow_tolerance);
    let r = block_record(block, b);
    lattice[r] = vec4f(lo, select(-1.0, f32(instance), fits));
    lattice[r + 1u] = vec4f(hi, 0.0);
    lattice[r + 2u] = vec4f(n0, 0.0);
}

// What the occluders block at the pixel (p, n on `instance`, unshadowed irradiance `base`):
// its block's blend where the blend holds, else its own shadow.
fn blended_or_shaded(pixel: vec2u, p: vec3f, n: vec3f, instance: u32, base: vec3f, use_list: bool, candidates: u32) -> vec3f {
    // No occluder reaches the tile: no shadow, exactly (a blend could carry a corner's).
    if candidates == 0u {
        return vec3f(0.0);
    }
    if frame.shadow_step > 1u {
        let b = film_blocks();
        let block = pixel / b.x;
        let span = block_span(block, b.x);
        var index = corner_indices(block, b);
        var at = array<vec2u, 4>(span.xy, span.zy, span.xw, span.zw);
        // A corner or the middle has its shadow already.
        for (var j = 0u; j < 4u; j++) {
            if all(pixel == at[j]) {
                return lattice[index[j]].xyz;
            }
        }
        if all(pixel == (span.xy + span.zw) / 2u) {
            return lattice[middle_index(block, b)].xyz;
        }
        // BlockFit::admits.
        let r = block_record(block, b);
        let lo = lattice[r];
        if lo.w == f32(instance) {
            let hi = lattice[r + 1u].xyz;
            let n0 = lattice[r + 2u].xyz;
            if dot(n, n0) >= NORMAL_COS && all(p >= lo.xyz) && all(p <= hi) {
                var blocked: array<vec3f, 4>;
                for (var j = 0u; j < 4u; j++) {
                    blocked[j] = lattice[index[j]].xyz;
                }
                let t = vec2f(pixel - span.xy) / vec2f(max(span.zw - span.xy, vec2u(1u)));
                return corner_blend(blocked, t);
            }
        }
    }
    if frame.count_shaded != 0u {
        atomicAdd(&shade_count[0], 1u);
    }
    return occluders_shadow(p, n, instance, base, use_list, candidates, false).xyz;
}

@compute @workgroup_size(8, 8, 1)
fn cs_main(
    @builtin(global_invocation_id) gid: vec3u,
    @builtin(local_invocation_index) li: u32,
) {
    let size = vec2u(frame.width, frame.height);
    let inside = gid.x < size.x && gid.y < size.y;
    let pix = vec2i(min(gid.xy, size - 1u));
    let pos = textureLoad(gbuffer_position, pix, 0);
    let has_surface = inside && pos.w > 0.5;

    let listed = list_tile_occluders(
        li,
        select(vec3f(BIG), pos.xyz, has_surface),
        select(vec3f(-BIG), pos.xyz, has_surface),
    );
    if !inside {
        return;
    }
    let dir = normalize(frame.forward
        + (2.0 * (f32(gid.x) + 0.5) / f32(size.x) - 1.0) * frame.tan_half_x * frame.right
        + (1.0 - 2.0 * (f32(gid.y) + 0.5) / f32(size.y)) * frame.tan_half_y * frame.up);
    if !has_surface {
        textureStore(image, pix, vec4f(background_radiance(background, frame.world_to_map, frame.env_intensity, dir), 1.0));
        return;
    }
    let normal = textureLoad(gbuffer_normal, pix, 0);
    if normal.w < 0.5 {
        textureStore(image, pix, vec4f(0.0, 0.0, 0.0, 1.0));
        return;
    }
    let n = normal.xyz;
    let p = pos.xyz;
    let instance = u32(pos.w) - 1u;
    let base = textureLoad(gbuffer_base, pix, 0).xyz;

    // Past MAX_TILE_OCCLUDERS the list is incomplete: test every occluder instead.
    let use_list = listed <= MAX_TILE_OCCLUDERS;
    let candidates = select(frame.occluder_count, listed, use_list);
    let occluded = blended_or_shaded(gid.xy, p, n, instance, base, use_list, candidates);
    var irradiance = vec3f(0.0);
    if frame.terms != 2u {
        irradiance += max(base - occluded, vec3f(0.0));
    }
    if frame.terms != 1u {
        let oct = vec2f(textureLoad(gbuffer_base, pix, 0).w, textureLoad(gbuffer_albedo, pix, 0).w);
        irradiance += lights_irradiance(p, n, octahedron_decode(oct), gid.xy, instance);
    }
    let albedo = textureLoad(gbuffer_albedo, pix, 0).xyz;
    textureStore(image, pix, vec4f(albedo * irradiance / PI, 1.0));
}

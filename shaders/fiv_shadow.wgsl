// Pass 0 of a FIV frame with extracted lights: each light's shadow map, an orthographic view
// along the light fitted to the shadow casters (shading::light_shadow::ShadowFrame). The colour
// target keeps the nearest caster's depth in scene units from the map's near plane and its
// instance, what the CPU twin ray-casts at the same texel centres
// (render::cpu::lights::shadow_map); the depth buffer only keeps the nearest. Where some caster
// does not shadow itself a second pass keeps the nearest caster of another instance than the
// first layer's, which such a receiver reads at its own texels.

@group(0) @binding(0) var<uniform> light: Light;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
// The first pass's layer of this light (read by the second pass only).
@group(0) @binding(2) var nearest: texture_2d<f32>;

struct ShadowOut {
    @builtin(position) clip: vec4f,
    @location(0) depth: f32,
    @location(1) @interpolate(flat) instance: u32,
}

@vertex
fn vs_main(@location(0) position: vec3f, @builtin(instance_index) instance: u32) -> ShadowOut {
    let inst = instances[instance];
    let p = vec4f(position, 1.0);
    let world = vec3f(dot(inst.model[0], p), dot(inst.model[1], p), dot(inst.model[2], p));
    let extent = light.texel * f32(light.size);
    let a = (dot(world, light.u) - light.origin.x) / extent;
    let b = (dot(world, light.v) - light.origin.y) / extent;
    let depth = light.near - dot(world, light.to_light);
    var out: ShadowOut;
    // Texel row 0 is v = origin.y, at the top of the target.
    out.clip = vec4f(2.0 * a - 1.0, 1.0 - 2.0 * b, clamp(depth / light.range, 0.0, 1.0), 1.0);
    out.depth = depth;
    out.instance = instance;
    return out;
}

@fragment
fn fs_nearest(in: ShadowOut) -> @location(0) vec4f {
    return vec4f(in.depth, f32(in.instance), 0.0, 0.0);
}

@fragment
fn fs_past_owner(in: ShadowOut) -> @location(0) vec4f {
    let owner = textureLoad(nearest, vec2i(in.clip.xy), 0).y;
    if owner == f32(in.instance) {
        discard;
    }
    return vec4f(in.depth, 0.0, 0.0, 0.0);
}

// After the maps: their min/max pyramid (shading::light_shadow::ShadowMap's levels), which lets
// the shading pass find a filter region wholly lit, or wholly blocked, from a few blocks
// instead of its taps. Level k holds blocks of 2^(k+1) texels a side: the nearest depth a
// receiver can read there (the first layer's) and the farthest (either layer's), whatever
// receiver it is, so its answers are the taps' answers for every receiver. One dispatch a
// level, from the maps (level 0) or from the level below.
struct PyramidLevel {
    layer: u32,
    // Texels (level 0) or blocks a side of what it is built from, and where those start.
    source_size: u32,
    source_offset: u32,
    size: u32,
    offset: u32,
    from_maps: u32,
    with_past_owner: u32,
    _pad: u32,
}

@group(1) @binding(0) var<uniform> level: PyramidLevel;
@group(1) @binding(1) var maps: texture_2d_array<f32>;
@group(1) @binding(2) var maps_past_owner: texture_2d_array<f32>;
@group(1) @binding(3) var<storage, read_write> pyramid: array<vec2f>;

@compute @workgroup_size(8, 8, 1)
fn cs_pyramid(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= level.size || gid.y >= level.size {
        return;
    }
    var near = EMPTY_DEPTH;
    var far = 0.0;
    for (var dy = 0u; dy < 2u; dy++) {
        for (var dx = 0u; dx < 2u; dx++) {
            let at = 2u * gid.xy + vec2u(dx, dy);
            if at.x >= level.source_size || at.y >= level.source_size {
                continue;
            }
            var bounds: vec2f;
            if level.from_maps != 0u {
                let first = textureLoad(maps, vec2i(at), i32(level.layer), 0).x;
                var past = first;
                if level.with_past_owner != 0u {
                    past = textureLoad(maps_past_owner, vec2i(at), i32(level.layer), 0).x;
                }
                bounds = vec2f(first, max(first, past));
            } else {
                bounds = pyramid[level.source_offset + at.y * level.source_size + at.x];
            }
            near = min(near, bounds.x);
            far = max(far, bounds.y);
        }
    }
    pyramid[level.offset + gid.y * level.size + gid.x] = vec2f(near, far);
}

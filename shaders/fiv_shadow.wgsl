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

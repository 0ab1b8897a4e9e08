// The viewer's last step: the tone-mapped frame (8-bit, already sRGB-encoded) drawn over the
// whole window with one triangle. `decode_srgb` is set when the window's surface format encodes
// sRGB itself, so the bytes are decoded first and come out unchanged.

struct PresentParams {
    // Frame texels per window pixel (the frame may lag a resize by one redraw).
    scale: vec2<f32>,
    decode_srgb: u32,
    _pad: u32,
}

@group(0) @binding(0) var frame: texture_2d<f32>;
@group(0) @binding(1) var<uniform> params: PresentParams;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // (-1,-1), (3,-1), (-1,3): covers the screen.
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 0.0, 1.0);
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(frame));
    let texel = clamp(vec2<i32>(floor(p.xy * params.scale)), vec2<i32>(0), size - 1);
    var c = textureLoad(frame, texel, 0).rgb;
    if params.decode_srgb != 0u {
        c = srgb_to_linear(c);
    }
    return vec4<f32>(c, 1.0);
}

// Reinhard 2002 global, local and selective tone mapping on the GPU: the twin of src/tonemap/
// (the CPU reference; GPU ≈ CPU is tested). One module, one entry point per step; every step
// reads the same bindings and picks its planes from `step`.
//
// Planes (w·h floats each) in `planes`: see src/tonemap/gpu.rs (PLANE_*). Tiles are 16×16, one
// flag word each: 1 where the local operator is computed.

struct Params {
    width: u32,
    height: u32,
    tiles_across: u32,
    tiles_down: u32,
    key: f32,
    delta: f32,
    inv_white2: f32,
    phi: f32,
    epsilon: f32,
    scales: u32,
    threshold: f32,
    dilate: u32,
    feather_radius: u32,
    // MODE_* below.
    mode: u32,
    // Workgroups of the luminance pass (partial sums to reduce).
    groups: u32,
    // Departure detector: the tolerated departure, the reduced image's size, its reduction.
    tolerance: f32,
    small_width: u32,
    small_height: u32,
    reduction: u32,
    // The log-average to use instead of the measured one (partials[0]); 0: the measured one.
    log_average: f32,
}

struct Step {
    src: u32,
    dst: u32,
    // Kernel offset and radius (blurs), or the window radius (dilation, box).
    kernel_offset: u32,
    radius: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> rgb: array<vec4f>;
@group(0) @binding(2) var<storage, read_write> planes: array<f32>;
@group(0) @binding(3) var<storage, read_write> partials: array<f32>;
@group(0) @binding(4) var<storage, read> kernels: array<f32>;
@group(0) @binding(5) var<storage, read_write> tiles: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> display: array<vec4f>;
@group(0) @binding(7) var<uniform> step: Step;

const TILE: u32 = 16u;
const PLANE_LW: u32 = 0u;
const PLANE_L: u32 = 1u;
const PLANE_MASK: u32 = 2u;
// Centre Gaussians of scales 0..n follow from here.
const PLANE_CENTRES: u32 = 6u;
const MASK_FLOOR: f32 = 1e-3;
// The operator: global, local, selective with the Sobel or with the departure detector.
const MODE_GLOBAL: u32 = 0u;
const MODE_LOCAL: u32 = 1u;
const MODE_SOBEL: u32 = 2u;
const MODE_DEPARTURE: u32 = 3u;

var<workgroup> sums: array<f32, 256>;

fn n_pixels() -> u32 {
    return params.width * params.height;
}

fn plane(p: u32, i: u32) -> u32 {
    return p * n_pixels() + i;
}

fn tile_on(tx: u32, ty: u32) -> bool {
    return atomicLoad(&tiles[ty * params.tiles_across + tx]) != 0u;
}

// World luminance (Rec.709; Y ≤ 0 and non-finite taken as 0, as tonemap::world_luminance) and
// per-workgroup sums of ln(δ + L_w) for the log-average.
@compute @workgroup_size(256)
fn luminance(@builtin(global_invocation_id) gid: vec3u, @builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3u) {
    let i = gid.x + gid.y * 65535u * 256u;
    var term = 0.0;
    if i < n_pixels() {
        let c = rgb[i].xyz;
        var y = 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
        // NaN fails every comparison; the bound rejects +Inf.
        if !(y > 0.0 && y <= 3.0e38) {
            y = 0.0;
        }
        planes[plane(PLANE_LW, i)] = y;
        term = log(params.delta + y);
    }
    sums[li] = term;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s /= 2u) {
        if li < s {
            sums[li] += sums[li + s];
        }
        workgroupBarrier();
    }
    if li == 0u {
        partials[1u + wg.x + wg.y * 65535u] = sums[0];
    }
}

// Sums the partial sums in one workgroup; partials[0] = the log-average luminance.
@compute @workgroup_size(256)
fn reduce(@builtin(local_invocation_index) li: u32) {
    var acc = 0.0;
    for (var g = li; g < params.groups; g += 256u) {
        acc += partials[1u + g];
    }
    sums[li] = acc;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s /= 2u) {
        if li < s {
            sums[li] += sums[li + s];
        }
        workgroupBarrier();
    }
    if li == 0u {
        partials[0] = exp(sums[0] / f32(max(n_pixels(), 1u)));
    }
}

// Pixel (x, y) of the width × height plane starting at planes[first], clamped to its edges.
fn sample(first: u32, width: u32, height: u32, x: i32, y: i32) -> f32 {
    let cx = u32(clamp(x, 0, i32(width) - 1));
    let cy = u32(clamp(y, 0, i32(height) - 1));
    return planes[first + cy * width + cx];
}

fn at(p: u32, x: i32, y: i32) -> f32 {
    return sample(plane(p, 0u), params.width, params.height, x, y);
}

// L = L_w · key / L_avg; and, for the Sobel detector, log10(δ + L_w) into step.dst.
@compute @workgroup_size(16, 16)
fn scale_luminance(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    let i = gid.y * params.width + gid.x;
    let lw = planes[plane(PLANE_LW, i)];
    var average = partials[0];
    if params.log_average > 0.0 {
        average = params.log_average;
    }
    let scale = params.key / max(average, 1.17549435e-38);
    planes[plane(PLANE_L, i)] = lw * scale;
    if params.mode == MODE_SOBEL {
        planes[plane(step.dst, i)] = log(params.delta + lw) / log(10.0);
    }
}

// Sobel on step.src (log10 luminance), /8, thresholded into step.dst.
@compute @workgroup_size(16, 16)
fn sobel(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    let x = i32(gid.x);
    let y = i32(gid.y);
    let s = step.src;
    let gx = at(s, x + 1, y - 1) + 2.0 * at(s, x + 1, y) + at(s, x + 1, y + 1)
        - at(s, x - 1, y - 1) - 2.0 * at(s, x - 1, y) - at(s, x - 1, y + 1);
    let gy = at(s, x - 1, y + 1) + 2.0 * at(s, x, y + 1) + at(s, x + 1, y + 1)
        - at(s, x - 1, y - 1) - 2.0 * at(s, x, y - 1) - at(s, x + 1, y - 1);
    let g = sqrt(gx * gx + gy * gy) / 8.0;
    planes[plane(step.dst, gid.y * params.width + gid.x)] = select(0.0, 1.0, g > params.threshold);
}

// Window over [i − r, i + r] clipped to the image, along x (axis 0) or y (axis 1): the maximum
// (dilation) or the mean (the feather's box).
fn window(gid: vec2u, axis: u32, take_max: bool) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    let r = i32(step.radius);
    let len = select(i32(params.height), i32(params.width), axis == 0u);
    let i = select(i32(gid.y), i32(gid.x), axis == 0u);
    let lo = max(i - r, 0);
    let hi = min(i + r, len - 1);
    var acc = 0.0;
    for (var k = lo; k <= hi; k++) {
        var v: f32;
        if axis == 0u {
            v = planes[plane(step.src, gid.y * params.width + u32(k))];
        } else {
            v = planes[plane(step.src, u32(k) * params.width + gid.x)];
        }
        if take_max {
            acc = max(acc, v);
        } else {
            acc += v;
        }
    }
    if !take_max {
        acc /= f32(hi - lo + 1);
    }
    planes[plane(step.dst, gid.y * params.width + gid.x)] = acc;
}

@compute @workgroup_size(16, 16)
fn dilate_x(@builtin(global_invocation_id) gid: vec3u) { window(gid.xy, 0u, true); }
@compute @workgroup_size(16, 16)
fn dilate_y(@builtin(global_invocation_id) gid: vec3u) { window(gid.xy, 1u, true); }
@compute @workgroup_size(16, 16)
fn box_x(@builtin(global_invocation_id) gid: vec3u) { window(gid.xy, 0u, false); }
@compute @workgroup_size(16, 16)
fn box_y(@builtin(global_invocation_id) gid: vec3u) { window(gid.xy, 1u, false); }

// The feathered mask: values below the floor to 0, at most 1, into PLANE_MASK; flags the tiles
// it touches.
@compute @workgroup_size(16, 16)
fn finish_mask(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    let i = gid.y * params.width + gid.x;
    var m = min(planes[plane(step.src, i)], 1.0);
    if m < MASK_FLOOR {
        m = 0.0;
    }
    planes[plane(PLANE_MASK, i)] = m;
    if m > 0.0 {
        atomicOr(&tiles[(gid.y / TILE) * params.tiles_across + gid.x / TILE], 1u);
    }
}

// Separable Gaussian, horizontal half: only rows within the kernel's reach of a flagged tile
// (what the vertical half will read).
@compute @workgroup_size(16, 16)
fn blur_x(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    let tx = gid.x / TILE;
    let ty = gid.y / TILE;
    var needed = false;
    let grow = (step.radius + TILE - 1u) / TILE;
    let lo = max(i32(ty) - i32(grow), 0);
    let hi = min(ty + grow, params.tiles_down - 1u);
    for (var t = u32(lo); t <= hi; t++) {
        needed = needed || tile_on(tx, t);
    }
    if !needed {
        return;
    }
    let r = i32(step.radius);
    var acc = 0.0;
    for (var k = -r; k <= r; k++) {
        acc += kernels[step.kernel_offset + u32(k + r)] * at(step.src, i32(gid.x) + k, i32(gid.y));
    }
    planes[plane(step.dst, gid.y * params.width + gid.x)] = acc;
}

// Vertical half, on flagged tiles only.
@compute @workgroup_size(16, 16)
fn blur_y(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height || !tile_on(gid.x / TILE, gid.y / TILE) {
        return;
    }
    let r = i32(step.radius);
    var acc = 0.0;
    for (var k = -r; k <= r; k++) {
        acc += kernels[step.kernel_offset + u32(k + r)] * at(step.src, i32(gid.x), i32(gid.y) + k);
    }
    planes[plane(step.dst, gid.y * params.width + gid.x)] = acc;
}

// Scale selection (Reinhard's code) over the centre Gaussians at planes[first + k · stride]:
// the surround V_1 of the first scale whose activity exceeds ε, else the largest.
// `s` stays in full-resolution pixels on the reduced image too (its blurs were scaled instead).
fn surround(first: u32, stride: u32) -> f32 {
    let n = max(params.scales, 2u);
    let sharpen = pow(2.0, params.phi) * params.key;
    for (var k = 0u; k < n - 1u; k++) {
        let v1 = planes[first + k * stride];
        let v2 = planes[first + (k + 1u) * stride];
        let s = pow(1.6, f32(k));
        let activity = (v1 - v2) / (sharpen / (s * s) + v1);
        if abs(activity) > params.epsilon {
            return v1;
        }
    }
    return planes[first + (n - 1u) * stride];
}

fn global_curve(l: f32) -> f32 {
    return l * (1.0 + l * params.inv_white2) / (1.0 + l);
}

// The display-value departure of the local result from the global one (departure.rs).
fn departure(local: f32, global: f32) -> f32 {
    return abs(sqrt(clamp(local, 0.0, 1.0)) - sqrt(clamp(global, 0.0, 1.0)));
}

// --- Departure detector (src/tonemap/departure.rs): the surround on a reduced image. ---

fn n_small() -> u32 {
    return params.small_width * params.small_height;
}

// Planes of the reduced image: a plane index below PLANE_CENTRES is that plane (the reduced
// image's samples at its start); PLANE_CENTRES + k is the reduced centre Gaussian of scale k,
// kept after all the full-resolution planes (the full-resolution blurs reuse PLANE_CENTRES + k).
fn small_plane(p: u32, i: u32) -> u32 {
    if p >= PLANE_CENTRES {
        return plane(PLANE_CENTRES + params.scales, (p - PLANE_CENTRES) * n_small() + i);
    }
    return plane(p, i);
}

fn small_at(p: u32, x: i32, y: i32) -> f32 {
    return sample(small_plane(p, 0u), params.small_width, params.small_height, x, y);
}

// PLANE_L box-averaged over reduction² blocks into step.dst (the reduced image's layout).
@compute @workgroup_size(16, 16)
fn reduce_l(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.small_width || gid.y >= params.small_height {
        return;
    }
    let r = params.reduction;
    let x1 = min((gid.x + 1u) * r, params.width);
    let y1 = min((gid.y + 1u) * r, params.height);
    var acc = 0.0;
    for (var y = gid.y * r; y < y1; y++) {
        for (var x = gid.x * r; x < x1; x++) {
            acc += planes[plane(PLANE_L, y * params.width + x)];
        }
    }
    let count = f32((x1 - gid.x * r) * (y1 - gid.y * r));
    planes[plane(step.dst, gid.y * params.small_width + gid.x)] = acc / count;
}

// Separable Gaussian on the reduced image, every sample, along x (axis 0) or y (axis 1).
fn blur_small(gid: vec2u, axis: u32) {
    if gid.x >= params.small_width || gid.y >= params.small_height {
        return;
    }
    let r = i32(step.radius);
    var acc = 0.0;
    for (var k = -r; k <= r; k++) {
        var v: f32;
        if axis == 0u {
            v = small_at(step.src, i32(gid.x) + k, i32(gid.y));
        } else {
            v = small_at(step.src, i32(gid.x), i32(gid.y) + k);
        }
        acc += kernels[step.kernel_offset + u32(k + r)] * v;
    }
    planes[small_plane(step.dst, gid.y * params.small_width + gid.x)] = acc;
}

@compute @workgroup_size(16, 16)
fn blur_small_x(@builtin(global_invocation_id) gid: vec3u) { blur_small(gid.xy, 0u); }
@compute @workgroup_size(16, 16)
fn blur_small_y(@builtin(global_invocation_id) gid: vec3u) { blur_small(gid.xy, 1u); }

// The reduced image's surround into step.dst.
@compute @workgroup_size(16, 16)
fn surround_small(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.small_width || gid.y >= params.small_height {
        return;
    }
    let i = gid.y * params.small_width + gid.x;
    planes[plane(step.dst, i)] = surround(small_plane(PLANE_CENTRES, i), n_small());
}

// Bilinear lookup of the reduced plane step.src at a full-resolution pixel.
fn upsample(x: u32, y: u32) -> f32 {
    let r = f32(params.reduction);
    let cx = clamp((f32(x) + 0.5) / r - 0.5, 0.0, f32(params.small_width - 1u));
    let cy = clamp((f32(y) + 0.5) / r - 0.5, 0.0, f32(params.small_height - 1u));
    let x0 = min(u32(cx), max(params.small_width, 2u) - 2u);
    let y0 = min(u32(cy), max(params.small_height, 2u) - 2u);
    let x1 = min(x0 + 1u, params.small_width - 1u);
    let y1 = min(y0 + 1u, params.small_height - 1u);
    let fx = cx - f32(x0);
    let fy = cy - f32(y0);
    let a = small_at(step.src, i32(x0), i32(y0));
    let b = small_at(step.src, i32(x1), i32(y0));
    let c = small_at(step.src, i32(x0), i32(y1));
    let d = small_at(step.src, i32(x1), i32(y1));
    // Along columns first, then rows (departure.rs's order).
    let left = a + (c - a) * fy;
    let right = b + (d - b) * fy;
    return left + (right - left) * fx;
}

// A reduced centre Gaussian (step.src) interpolated into a full-resolution one (step.dst) on
// flagged tiles: the selective operator's large scales.
@compute @workgroup_size(16, 16)
fn upsample_centre(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height || !tile_on(gid.x / TILE, gid.y / TILE) {
        return;
    }
    planes[plane(step.dst, gid.y * params.width + gid.x)] = upsample(gid.x, gid.y);
}

// Flags the tiles holding a pixel whose predicted departure exceeds the tolerance.
@compute @workgroup_size(16, 16)
fn predict(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    let l = planes[plane(PLANE_L, gid.y * params.width + gid.x)];
    let local = l / (1.0 + upsample(gid.x, gid.y));
    if departure(local, global_curve(l)) > params.tolerance {
        atomicOr(&tiles[(gid.y / TILE) * params.tiles_across + gid.x / TILE], 1u);
    }
}

// The global curve, the local operator on flagged tiles, the selective blend, and colour.
@compute @workgroup_size(16, 16)
fn compose(@builtin(global_invocation_id) gid: vec3u) {
    if gid.x >= params.width || gid.y >= params.height {
        return;
    }
    let i = gid.y * params.width + gid.x;
    let lw = planes[plane(PLANE_LW, i)];
    let l = planes[plane(PLANE_L, i)];
    let global = global_curve(l);
    var ld = global;
    let local_here = params.mode != MODE_GLOBAL && tile_on(gid.x / TILE, gid.y / TILE);
    if params.mode == MODE_DEPARTURE {
        planes[plane(PLANE_MASK, i)] = 0.0;
    }
    if local_here {
        let local = l / (1.0 + surround(plane(PLANE_CENTRES, i), n_pixels()));
        if params.mode == MODE_LOCAL {
            ld = local;
        } else {
            var w = 0.0;
            if params.mode == MODE_SOBEL {
                w = planes[plane(PLANE_MASK, i)];
            } else {
                // smoothstep(τ, 2τ, d), as departure::blend_weight.
                w = 1.0;
                if params.tolerance > 0.0 {
                    let t = clamp((departure(local, global) - params.tolerance) / params.tolerance, 0.0, 1.0);
                    w = t * t * (3.0 - 2.0 * t);
                }
                planes[plane(PLANE_MASK, i)] = w;
            }
            if w > 0.0 {
                ld = w * local + (1.0 - w) * global;
            }
        }
    }
    var c = vec3f(0.0);
    // `ld == ld` rejects NaN; the bound rejects ±Inf.
    if lw > 0.0 && ld == ld && abs(ld) <= 3.0e38 {
        c = clamp(max(rgb[i].xyz, vec3f(0.0)) * (ld / lw), vec3f(0.0), vec3f(1.0));
    }
    if !(all(c == c)) {
        c = vec3f(0.0);
    }
    display[i] = vec4f(c, 1.0);
}

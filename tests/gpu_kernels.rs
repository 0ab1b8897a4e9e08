//! Paired kernel tests: each WGSL function that mirrors a Rust one runs on a buffer of inputs
//! through a compute pass and is compared with its twin, to a stated bound. A change to
//! either side that changes what it computes fails here, not as a 1e-3 difference in an image.
//!
//! On lavapipe every pair is equal bit for bit; the bounds allow another device its fused
//! multiply-adds and WGSL's 2.5-ulp division. The functions are compiled as the renderer
//! compiles them: `fiv_shade.wgsl` with the common
//! file and the constants generated from Rust (`render::gpu::constants`), and a small entry
//! point at bind group 3 (which the shade pass does not use) that calls one function a thread.

mod common;

use glam::{Vec2, Vec3};
use wgpu::util::DeviceExt;

use fiv::gpu::shaders::{COMMON, SHADE};
use fiv::gpu::GpuContext;

/// Runs `call` (a WGSL expression of `x: vec4f`, the input, giving a `vec4f`) on each input.
fn run(ctx: &GpuContext, call: &str, inputs: &[[f32; 4]]) -> Vec<[f32; 4]> {
    let harness = format!(
        "@group(3) @binding(0) var<storage, read> kernel_in: array<vec4f>;
@group(3) @binding(1) var<storage, read_write> kernel_out: array<vec4f>;
@compute @workgroup_size(64)
fn kernel(@builtin(global_invocation_id) id: vec3u) {{
    if id.x >= arrayLength(&kernel_in) {{
        return;
    }}
    let x = kernel_in[id.x];
    kernel_out[id.x] = {call};
}}
"
    );
    // Validated as the renderer's modules are (a located error if the call does not type).
    let entry = format!("{}\n{harness}", SHADE.source);
    let shader = fiv::gpu::shaders::compile(
        &entry,
        "kernel test",
        COMMON.source,
        &fiv::render::gpu::constants::wgsl(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let device = &ctx.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("kernel test"),
        source: wgpu::ShaderSource::Wgsl(shader.source.as_str().into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("kernel test"),
        layout: None,
        module: &module,
        entry_point: Some("kernel"),
        compilation_options: Default::default(),
        cache: None,
    });
    let bytes = (std::mem::size_of_val(inputs)) as u64;
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("kernel inputs"),
        contents: bytemuck::cast_slice(inputs),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("kernel outputs"),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("kernel readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bindings = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("kernel test"),
        layout: &pipeline.get_bind_group_layout(3),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(3, &bindings, &[]);
        pass.dispatch_workgroups((inputs.len() as u32).div_ceil(64), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, bytes);
    ctx.queue.submit([encoder.finish()]);
    let out = ctx.read_buffer(&readback).unwrap();
    bytemuck::cast_slice::<u8, [f32; 4]>(&out).to_vec()
}

/// The largest `|gpu − cpu|` over the pairs, and where.
fn worst(pairs: impl IntoIterator<Item = (f32, f32)>) -> (f32, usize) {
    pairs
        .into_iter()
        .enumerate()
        .map(|(k, (g, c))| ((g - c).abs(), k))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

/// A deterministic spread of numbers in [0, 1) (no two runs differ).
fn spread(k: usize, salt: u32) -> f32 {
    let mut h = (k as u32).wrapping_mul(2_654_435_761) ^ salt.wrapping_mul(40_503);
    h ^= h >> 15;
    h = h.wrapping_mul(2_246_822_519);
    h ^= h >> 13;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

fn unit(k: usize, salt: u32) -> Vec3 {
    let z = 2.0 * spread(k, salt) - 1.0;
    let a = std::f32::consts::TAU * spread(k, salt + 1);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * a.cos(), r * a.sin(), z)
}

#[test]
fn paired_kernels_match_their_rust_twins() {
    let Some(ctx) = common::gpu() else {
        return;
    };
    use fiv::shading::occlusion::{clamped_cap_integral, fitted_cap_irradiance, Cap};
    use fiv::shading::overlap::OverlapCap;
    let n = 4096;

    // shading::occlusion::clamped_cap_integral: every cos θ, every cap size (whole sphere
    // included), its range [0, π]. acos and atan2 are within a few ulps on either side.
    let inputs: Vec<[f32; 4]> = (0..n)
        .map(|k| [2.0 * spread(k, 1) - 1.0, 1.1 * spread(k, 2), 0.0, 0.0])
        .collect();
    let gpu = run(
        &ctx,
        "vec4f(clamped_cap_integral(x.x, x.y), 0.0, 0.0, 0.0)",
        &inputs,
    );
    let (e, k) =
        worst((gpu.iter().zip(&inputs)).map(|(g, x)| (g[0], clamped_cap_integral(x[0], x[1]))));
    eprintln!("clamped_cap_integral: worst |Δ| {e:e}");
    assert!(
        e <= 2e-6,
        "clamped_cap_integral: |Δ| {e} at {:?}",
        inputs[k]
    );

    // shading::occlusion::fitted_cap_irradiance (CapFit, one channel of three equal ones):
    // a FIV's direction and length, its mass, the normal.
    let cases: Vec<(Vec3, f32, Vec3)> = (0..n)
        .map(|k| {
            let len = 2.0 * spread(k, 3);
            let mass = len * (0.5 + 2.0 * spread(k, 4));
            (unit(k, 5) * len, mass, unit(k, 7))
        })
        .collect();
    let inputs: Vec<[f32; 4]> = cases
        .iter()
        .flat_map(|(f, m, nrm)| [f.extend(*m).to_array(), nrm.extend(0.0).to_array()])
        .collect();
    // Two inputs a case: the thread of the first reads the second.
    let gpu = run(
        &ctx,
        "select(vec4f(0.0), vec4f(fitted_cap(x.xyz, x.w, kernel_in[id.x + 1u].xyz)), id.x % 2u == 0u)",
        &inputs,
    );
    let (e, k) = worst(cases.iter().enumerate().map(|(k, (f, m, nrm))| {
        let fiv = fiv::env::Fiv([*f, *f, *f]);
        let cpu = fitted_cap_irradiance(&fiv, Vec3::splat(*m), *nrm).x;
        (gpu[2 * k][0], cpu)
    }));
    eprintln!("fitted_cap: worst |Δ| {e:e}");
    let lit = (0..cases.len()).filter(|&k| gpu[2 * k][0] > 0.0).count();
    assert!(lit > n / 4, "fitted_cap is positive for {lit} of {n} cases");
    assert!(e <= 1e-5, "fitted_cap: |Δ| {e} at {:?}", cases[k]);

    // shading::overlap::OverlapCap::intersection, of caps from points to spheres: disjoint,
    // lens-shaped and nested pairs, small and near-hemispheric.
    let caps: Vec<(Cap, Cap)> = (0..n)
        .map(|k| {
            let axis = unit(k, 9);
            let near = (axis + 0.8 * spread(k, 11) * unit(k, 12)).normalize();
            let cap = |a: Vec3, s: f32| Cap { axis: a, s2: s };
            (
                cap(axis, 0.9 * spread(k, 13).powi(2) + 1e-4),
                cap(near, 0.9 * spread(k, 14).powi(2) + 1e-4),
            )
        })
        .collect();
    let inputs: Vec<[f32; 4]> = caps
        .iter()
        .flat_map(|(a, b)| {
            [
                a.axis.extend(a.s2).to_array(),
                b.axis.extend(b.s2).to_array(),
            ]
        })
        .collect();
    let gpu = run(
        &ctx,
        "select(vec4f(0.0), vec4f(overlap_intersection(overlap_cap(x), overlap_cap(kernel_in[id.x + 1u]))), id.x % 2u == 0u)",
        &inputs,
    );
    let overlapping = (caps.iter())
        .filter(|(a, b)| OverlapCap::from(*a).intersection(&OverlapCap::from(*b)) > 0.0)
        .count();
    assert!(
        overlapping > n / 4,
        "the pairs overlap in {overlapping} of {n}"
    );
    let (e, k) = worst(caps.iter().enumerate().map(|(k, (a, b))| {
        let cpu = OverlapCap::from(*a).intersection(&OverlapCap::from(*b));
        (gpu[2 * k][0], cpu)
    }));
    eprintln!("overlap_intersection: worst |Δ| {e:e}");
    assert!(
        e <= 2e-6,
        "overlap_intersection: |Δ| {e} (sr) at {:?}",
        caps[k]
    );

    // env::cubemap::direction_to_face: the face exactly, its coordinates to WGSL's division
    // (2.5 ulp).
    let dirs: Vec<Vec3> = (0..n).map(|k| unit(k, 15)).collect();
    let inputs: Vec<[f32; 4]> = dirs.iter().map(|d| d.extend(0.0).to_array()).collect();
    let gpu = run(&ctx, "vec4f(direction_to_face(x.xyz), 0.0)", &inputs);
    for (g, d) in gpu.iter().zip(&dirs) {
        let (face, u, v) = fiv::env::direction_to_face(*d);
        assert_eq!(g[0], face as f32, "the face of {d}");
        assert!(
            (g[1] - u).abs() <= 1e-6 && (g[2] - v).abs() <= 1e-6,
            "{d}: {g:?} against ({u}, {v})"
        );
    }

    // shading::light_shadow::pixel_rotation (integer hashing, then one scale) and vogel_tap.
    let inputs: Vec<[f32; 4]> = (0..n)
        .map(|k| [(k % 97) as f32, (k / 97) as f32, (k % 23) as f32, 0.0])
        .collect();
    let gpu = run(
        &ctx,
        "vec4f(pixel_rotation(u32(x.x), u32(x.y)), vogel_tap(u32(x.z), 23u, x.x * 0.1), 0.0)",
        &inputs,
    );
    for (g, x) in gpu.iter().zip(&inputs) {
        let r = fiv::shading::light_shadow::pixel_rotation(x[0] as u32, x[1] as u32);
        assert!(
            (g[0] - r).abs() <= 1e-6,
            "pixel_rotation{x:?}: {} against {r}",
            g[0]
        );
        let t = fiv::shading::light_shadow::vogel_tap(x[2] as u32, 23, x[0] * 0.1);
        assert!(
            Vec2::new(g[1], g[2]).abs_diff_eq(t, 2e-6),
            "vogel_tap{x:?}: ({}, {}) against {t}",
            g[1],
            g[2]
        );
    }

    // The G-buffer's normal packing has no CPU twin (the CPU keeps full normals): its round
    // trip holds a unit normal to 1e-6.
    let gpu = run(
        &ctx,
        "vec4f(octahedron_decode(octahedron_encode(x.xyz)), 0.0)",
        &inputs_of(&dirs),
    );
    for (g, d) in gpu.iter().zip(&dirs) {
        assert!(
            Vec3::new(g[0], g[1], g[2]).abs_diff_eq(*d, 1e-6),
            "{d}: {g:?}"
        );
    }
}

fn inputs_of(dirs: &[Vec3]) -> Vec<[f32; 4]> {
    dirs.iter().map(|d| d.extend(0.0).to_array()).collect()
}

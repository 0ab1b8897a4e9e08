//! The tone mappers on the GPU (`shaders/tonemap.wgsl`, wgpu compute), the twin of the CPU
//! operators in this module's parent: the same front end (luminance, log-average as a parallel
//! reduction), the same erf-integrated Gaussian kernels (computed here, uploaded), the same
//! scale selection, mask and blend. The selective operator flags 16×16 tiles from its mask on
//! the GPU, and the blur and selection passes return at once on unflagged tiles.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::blur::{kernel, Plane, TILE};
use super::departure::{reduced_sigma, REDUCED_FROM_SIGMA, REDUCTION};
use super::local::sigma;
use super::selective::Detector;
use super::{Operator, ToneMapped, TonemapParams};
use crate::gpu::{shaders, GpuContext, GpuError};
use crate::hdr::HdrImage;

pub const SHADER: shaders::ShaderFile = shaders::ShaderFile {
    name: "tonemap.wgsl",
    source: include_str!("../../shaders/tonemap.wgsl"),
};

const PLANE_L: u32 = 1;
const PLANE_MASK: u32 = 2;
/// Scratch planes 3, 4, 5; centre Gaussians from 6 (the shader's `PLANE_CENTRES`).
const SCRATCH: [u32; 3] = [3, 4, 5];
const PLANE_CENTRES: u32 = 6;
/// The shader's `params.mode` (its `MODE_*`).
const MODE_GLOBAL: u32 = 0;
const MODE_LOCAL: u32 = 1;
const MODE_SOBEL: u32 = 2;
const MODE_DEPARTURE: u32 = 3;
/// Dynamic-offset stride of the per-step uniforms.
const STEP_STRIDE: u64 = 256;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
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
    mode: u32,
    groups: u32,
    tolerance: f32,
    small_width: u32,
    small_height: u32,
    reduction: u32,
    /// The log-average to use instead of the measured one; 0: the measured one.
    log_average: f32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Step {
    src: u32,
    dst: u32,
    kernel_offset: u32,
    radius: u32,
}

/// Compiled tone-mapping pipelines on one device.
pub struct GpuTonemapper<'c> {
    ctx: &'c GpuContext,
    layout: wgpu::BindGroupLayout,
    pipelines: std::collections::HashMap<&'static str, wgpu::ComputePipeline>,
}

const ENTRY_POINTS: [&str; 17] = [
    "luminance",
    "reduce",
    "scale_luminance",
    "sobel",
    "dilate_x",
    "dilate_y",
    "box_x",
    "box_y",
    "finish_mask",
    "blur_x",
    "blur_y",
    "reduce_l",
    "blur_small_x",
    "blur_small_y",
    "surround_small",
    "predict",
    "upsample_centre",
];

/// Steps that run over the departure detector's reduced image (dispatched at its size).
const SMALL_STEPS: [&str; 4] = ["reduce_l", "blur_small_x", "blur_small_y", "surround_small"];

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty,
        count: None,
    }
}

fn buffer(ty: wgpu::BufferBindingType, dynamic: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    }
}

impl<'c> GpuTonemapper<'c> {
    pub fn new(ctx: &'c GpuContext) -> Result<GpuTonemapper<'c>, GpuError> {
        let shader = shaders::compile(SHADER.source, SHADER.name, "", "")?;
        let device = &ctx.device;
        ctx.checked("tone-mapping pipelines", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(SHADER.name),
                source: wgpu::ShaderSource::Wgsl(shader.source.as_str().into()),
            });
            use wgpu::BufferBindingType::{Storage, Uniform};
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("tone mapping"),
                entries: &[
                    entry(0, buffer(Uniform, false)),
                    entry(1, buffer(Storage { read_only: true }, false)),
                    entry(2, buffer(Storage { read_only: false }, false)),
                    entry(3, buffer(Storage { read_only: false }, false)),
                    entry(4, buffer(Storage { read_only: true }, false)),
                    entry(5, buffer(Storage { read_only: false }, false)),
                    entry(6, buffer(Storage { read_only: false }, false)),
                    entry(7, buffer(Uniform, true)),
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("tone mapping"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipelines = ENTRY_POINTS
                .iter()
                .chain(&["compose"])
                .map(|&name| {
                    let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(name),
                        layout: Some(&pipeline_layout),
                        module: &module,
                        entry_point: Some(name),
                        compilation_options: Default::default(),
                        cache: None,
                    });
                    (name, p)
                })
                .collect();
            GpuTonemapper {
                ctx,
                layout,
                pipelines,
            }
        })
    }

    /// Tone-maps `image` as [`super::tonemap`] does: display values, the selective mask, and the
    /// fraction of tiles the local operator was computed on.
    pub fn tonemap(&self, image: &HdrImage, p: &TonemapParams) -> Result<ToneMapped, GpuError> {
        let (w, h) = (image.width as u32, image.height as u32);
        let n_pixels = image.pixels.len() as u64;
        let device = &self.ctx.device;
        if n_pixels == 0 {
            return Ok(ToneMapped {
                display: image.clone(),
                mask: None,
                local_fraction: 0.0,
                log_average: 0.0,
            });
        }
        let n_scales = p.local.scales.max(2) as u32;
        let (small_w, small_h) = (w.div_ceil(REDUCTION as u32), h.div_ceil(REDUCTION as u32));
        // Full-resolution planes, then the departure detector's reduced centre Gaussians.
        let plane_floats = (PLANE_CENTRES + n_scales) as u64 * n_pixels
            + n_scales as u64 * small_w as u64 * small_h as u64;
        let limit = device.limits().max_storage_buffer_binding_size;
        if plane_floats * 4 > limit || n_pixels * 16 > limit {
            return Err(GpuError::TooLarge {
                what: "tone-mapping planes",
                needed: plane_floats * 4,
                limit,
            });
        }
        let (tiles_across, tiles_down) = (w.div_ceil(TILE as u32), h.div_ceil(TILE as u32));
        let groups = n_pixels.div_ceil(256) as u32;
        let (gx, gy) = (groups.min(65535), groups.div_ceil(65535));
        // Kernels of every scale, concatenated: at full resolution, then for the reduced image.
        let mut weights = Vec::new();
        let mut kernels_at = |sigma_of: fn(usize) -> f32| -> Vec<(u32, u32)> {
            (0..n_scales as usize)
                .map(|i| {
                    let k = kernel(sigma_of(i));
                    let at = (weights.len() as u32, (k.len() / 2) as u32);
                    weights.extend(k);
                    at
                })
                .collect()
        };
        let blurs = kernels_at(sigma);
        let small_blurs = kernels_at(reduced_sigma);
        let params = Params {
            width: w,
            height: h,
            tiles_across,
            tiles_down,
            key: p.local.key,
            delta: p.delta,
            inv_white2: p.l_white.map_or(0.0, |x| 1.0 / (x * x)),
            phi: p.local.phi,
            epsilon: p.local.epsilon,
            scales: n_scales,
            threshold: p.selective.threshold,
            dilate: p.selective.dilate as u32,
            feather_radius: super::selective::feather_radius(p.selective.feather) as u32,
            mode: match (p.operator, p.selective.detector) {
                (Operator::Global, _) => MODE_GLOBAL,
                (Operator::Local, _) => MODE_LOCAL,
                (Operator::Selective, Detector::Sobel) => MODE_SOBEL,
                (Operator::Selective, Detector::Departure) => MODE_DEPARTURE,
            },
            groups: gx * gy,
            tolerance: p.selective.tolerance,
            small_width: small_w,
            small_height: small_h,
            reduction: REDUCTION as u32,
            log_average: p.fixed_log_average().unwrap_or(0.0),
        };
        // The steps, in order: (entry point, step uniforms, 2D dispatch or 1D).
        let [s0, s1, s2] = SCRATCH;
        let step = |src, dst, kernel_offset, radius| Step {
            src,
            dst,
            kernel_offset,
            radius,
        };
        let selective = p.operator == Operator::Selective;
        let mut steps: Vec<(&str, Step)> = vec![("scale_luminance", step(0, s0, 0, 0))];
        if params.mode == MODE_DEPARTURE {
            steps.push(("reduce_l", step(0, s0, 0, 0)));
            for (i, &(offset, radius)) in small_blurs.iter().enumerate() {
                steps.push(("blur_small_x", step(s0, s1, offset, radius)));
                steps.push((
                    "blur_small_y",
                    step(s1, PLANE_CENTRES + i as u32, offset, radius),
                ));
            }
            steps.push(("surround_small", step(0, s2, 0, 0)));
            steps.push(("predict", step(s2, 0, 0, 0)));
        }
        if params.mode == MODE_SOBEL {
            let (d, f) = (params.dilate, params.feather_radius);
            steps.push(("sobel", step(s0, s1, 0, 0)));
            steps.push(("dilate_x", step(s1, s2, 0, d)));
            steps.push(("dilate_y", step(s2, s1, 0, d)));
            let mut src = s1;
            if p.selective.feather > 0.0 {
                steps.push(("box_x", step(s1, s2, 0, f)));
                steps.push(("box_y", step(s2, s1, 0, f)));
                steps.push(("box_x", step(s1, s2, 0, f)));
                steps.push(("box_y", step(s2, s0, 0, f)));
                src = s0;
            }
            steps.push(("finish_mask", step(src, 0, 0, 0)));
        }
        if p.operator != Operator::Global {
            for (i, &(offset, radius)) in blurs.iter().enumerate() {
                let centre = PLANE_CENTRES + i as u32;
                if params.mode == MODE_DEPARTURE && sigma(i) >= REDUCED_FROM_SIGMA {
                    steps.push(("upsample_centre", step(centre, centre, 0, 0)));
                } else {
                    steps.push(("blur_x", step(PLANE_L, s1, offset, radius)));
                    steps.push(("blur_y", step(s1, centre, offset, radius)));
                }
            }
        }
        steps.push(("compose", step(0, 0, 0, 0)));
        let mut step_bytes = vec![0u8; steps.len() * STEP_STRIDE as usize];
        for (k, (_, s)) in steps.iter().enumerate() {
            let at = k * STEP_STRIDE as usize;
            step_bytes[at..at + 16].copy_from_slice(bytemuck::bytes_of(s));
        }
        let tile_flags: Vec<u32> =
            vec![u32::from(p.operator == Operator::Local); (tiles_across * tiles_down) as usize];
        let rgb: Vec<[f32; 4]> = image.pixels.iter().map(|c| [c.x, c.y, c.z, 0.0]).collect();

        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let storage = wgpu::BufferUsages::STORAGE;
        let (read_display, read_tiles, read_mask, read_average) =
            self.ctx.checked("tone mapping", || {
                let params_buf = init(
                    "tm params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                );
                let rgb_buf = init("tm rgb", bytemuck::cast_slice(&rgb), storage);
                let planes = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("tm planes"),
                    size: plane_floats * 4,
                    usage: storage | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                let partials = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("tm partial sums"),
                    size: (gx as u64 * gy as u64 + 1) * 4,
                    usage: storage | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                let kernels = init("tm kernels", bytemuck::cast_slice(&weights), storage);
                let tiles = init(
                    "tm tiles",
                    bytemuck::cast_slice(&tile_flags),
                    storage | wgpu::BufferUsages::COPY_SRC,
                );
                let display = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("tm display"),
                    size: n_pixels * 16,
                    usage: storage | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                let steps_buf = init("tm steps", &step_bytes, wgpu::BufferUsages::UNIFORM);
                let bindings = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("tone mapping"),
                    layout: &self.layout,
                    entries: &[
                        (0, params_buf.as_entire_binding()),
                        (1, rgb_buf.as_entire_binding()),
                        (2, planes.as_entire_binding()),
                        (3, partials.as_entire_binding()),
                        (4, kernels.as_entire_binding()),
                        (5, tiles.as_entire_binding()),
                        (6, display.as_entire_binding()),
                        (
                            7,
                            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: &steps_buf,
                                offset: 0,
                                size: std::num::NonZeroU64::new(16),
                            }),
                        ),
                    ]
                    .map(|(binding, resource)| wgpu::BindGroupEntry { binding, resource }),
                });
                let mut encoder = device.create_command_encoder(&Default::default());
                {
                    let mut pass = encoder.begin_compute_pass(&Default::default());
                    let mut run = |name: &str, k: usize, groups: (u32, u32)| {
                        pass.set_pipeline(&self.pipelines[name]);
                        pass.set_bind_group(0, &bindings, &[(k as u64 * STEP_STRIDE) as u32]);
                        pass.dispatch_workgroups(groups.0, groups.1, 1);
                    };
                    let tiles2d = (w.div_ceil(16), h.div_ceil(16));
                    let small2d = (small_w.div_ceil(16), small_h.div_ceil(16));
                    run("luminance", 0, (gx, gy));
                    run("reduce", 0, (1, 1));
                    for (k, (name, _)) in steps.iter().enumerate() {
                        let size = if SMALL_STEPS.contains(name) {
                            small2d
                        } else {
                            tiles2d
                        };
                        run(name, k, size);
                    }
                }
                let read_display = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("tm display readback"),
                    size: n_pixels * 16,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let read_tiles = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("tm tiles readback"),
                    size: tile_flags.len() as u64 * 4,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                encoder.copy_buffer_to_buffer(&display, 0, &read_display, 0, None);
                encoder.copy_buffer_to_buffer(&tiles, 0, &read_tiles, 0, None);
                let read_average = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("tm log-average readback"),
                    size: 4,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                encoder.copy_buffer_to_buffer(&partials, 0, &read_average, 0, 4);
                let read_mask = selective.then(|| {
                    let b = device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("tm mask readback"),
                        size: n_pixels * 4,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    let start = PLANE_MASK as u64 * n_pixels * 4;
                    encoder.copy_buffer_to_buffer(&planes, start, &b, 0, n_pixels * 4);
                    b
                });
                self.ctx.queue.submit([encoder.finish()]);
                (read_display, read_tiles, read_mask, read_average)
            })?;
        let log_average: Vec<f32> = read_buffer(self.ctx, &read_average)?;
        let texels: Vec<[f32; 4]> = read_buffer(self.ctx, &read_display)?;
        let flags: Vec<u32> = read_buffer(self.ctx, &read_tiles)?;
        let mask = match &read_mask {
            Some(b) => Some(Plane {
                width: image.width,
                height: image.height,
                data: read_buffer(self.ctx, b)?,
            }),
            None => None,
        };
        let on = flags.iter().filter(|&&f| f != 0).count();
        let fraction = match p.operator {
            Operator::Global => 0.0,
            _ => on as f32 / flags.len().max(1) as f32,
        };
        Ok(ToneMapped {
            display: HdrImage {
                width: image.width,
                height: image.height,
                pixels: texels
                    .iter()
                    .map(|t| glam::Vec3::new(t[0], t[1], t[2]))
                    .collect(),
            },
            mask,
            local_fraction: fraction,
            log_average: log_average[0],
        })
    }
}

/// A readback buffer's contents as `T`s.
fn read_buffer<T: Pod>(ctx: &GpuContext, buffer: &wgpu::Buffer) -> Result<Vec<T>, GpuError> {
    Ok(bytemuck::pod_collect_to_vec(&ctx.read_buffer(buffer)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shader_validates_and_its_structs_match() {
        let m = shaders::compile(SHADER.source, SHADER.name, "", "")
            .unwrap()
            .module;
        let params = crate::host_fields!(Params: width, height, tiles_across, tiles_down, key,
            delta, inv_white2, phi, epsilon, scales, threshold, dilate, feather_radius, mode, groups,
            tolerance, small_width, small_height, reduction, log_average);
        shaders::check_mirror(&m, "Params", &params, std::mem::size_of::<Params>()).unwrap();
        let step = crate::host_fields!(Step: src, dst, kernel_offset, radius);
        shaders::check_mirror(&m, "Step", &step, std::mem::size_of::<Step>()).unwrap();
        // The shader's plane constants are the host's.
        assert!(SHADER.source.contains("const PLANE_CENTRES: u32 = 6u;"));
        assert!(SHADER.source.contains("const PLANE_L: u32 = 1u;"));
        assert!(SHADER.source.contains("const PLANE_MASK: u32 = 2u;"));
        for (name, value) in [
            ("GLOBAL", MODE_GLOBAL),
            ("LOCAL", MODE_LOCAL),
            ("SOBEL", MODE_SOBEL),
            ("DEPARTURE", MODE_DEPARTURE),
        ] {
            assert!(SHADER
                .source
                .contains(&format!("const MODE_{name}: u32 = {value}u;")));
        }
    }
}

//! Pass 2: tile-culled FIV shading of the G-buffer into the HDR image
//! (`shaders/fiv_shade.wgsl`). With `fiv.shadow_step` above 1, two dispatches come first: the
//! occluders' shadow at the blocks' corners and middles (`cs_lattice`), and each block's
//! decision whether its pixels take the corners' blend (`cs_blocks`), the GPU's twin of
//! [`crate::render::cpu::shadow_tiles`] in one level.

use super::binding::{storage_entry, storage_write_entry, uniform_entry};
use super::layout::{gpu_shadow_step, MAX_GPU_STEP};
use super::resources::{FrameTargets, SceneResources, IMAGE_FORMAT};
use crate::gpu::ShaderModule;
use crate::gpu::{GpuContext, GpuError};

/// Pixels a side of the tile one workgroup shades (the shader's `TILE`).
pub const TILE: u32 = 8;

pub struct ShadePass {
    pipeline: wgpu::ComputePipeline,
    /// Shades the blocks' corners and middles (`cs_lattice`), then decides each block's blend
    /// (`cs_blocks`), before the pixels.
    lattice_pipeline: wgpu::ComputePipeline,
    blocks_pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    /// `fiv.shadow_step` as the GPU takes it ([`gpu_shadow_step`]): 1 shades every pixel and
    /// runs no lattice pass.
    step: u32,
    /// The largest storage buffer the device binds, in bytes.
    max_binding: u64,
    /// The shader's `shade_count` (pixels, lattice points), and where it is read back.
    count: wgpu::Buffer,
    count_readback: wgpu::Buffer,
}

/// The step a `width × height` film is blended at: `step`, or, where its lattice would not fit
/// in a buffer of `max_binding` bytes (a 4K film at step 2 needs 166 MB), the next step whose
/// lattice fits, and 1 (every pixel shaded, no lattice) if none does.
pub fn film_step(width: u32, height: u32, step: u32, max_binding: u64) -> u32 {
    (step.max(2)..=MAX_GPU_STEP.max(step))
        .filter(|_| step > 1)
        .find(|&s| u64::from(lattice_words(width, height, s)) * 16 <= max_binding)
        .unwrap_or(1)
}

/// The shader's `shade_count`: two counters.
const COUNT_BYTES: u64 = 8;

/// Invocations of a `cs_blocks` workgroup.
const LATTICE_GROUP: u32 = 64;

/// The blocks across and down a `width × height` film at block step `step`.
fn film_blocks(width: u32, height: u32, step: u32) -> (u32, u32) {
    (width.div_ceil(step), height.div_ceil(step))
}

/// The lattice points of a film: the blocks' corners, then their middles.
fn lattice_points(width: u32, height: u32, step: u32) -> u32 {
    let (across, down) = film_blocks(width, height, step);
    (across + 1) * (down + 1) + across * down
}

/// The words (`vec4`) of the shader's `lattice`: the points, then three a block.
fn lattice_words(width: u32, height: u32, step: u32) -> u32 {
    let (across, down) = film_blocks(width, height, step);
    lattice_points(width, height, step) + 3 * across * down
}

/// The `cs_blocks` workgroups for `invocations`, as a 2D grid (one dimension stops at 65,535).
fn lattice_groups(invocations: u32) -> (u32, u32) {
    let groups = invocations.div_ceil(LATTICE_GROUP).max(1);
    let x = groups.min(65_535);
    (x, groups.div_ceil(x))
}

/// A texture the pass reads with `textureLoad`.
fn texture_entry(
    binding: u32,
    view_dimension: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    super::binding::texture_entry(binding, wgpu::ShaderStages::COMPUTE, view_dimension)
}

impl ShadePass {
    /// The pass for a renderer whose `fiv.shadow_step` is `step`.
    pub fn new(ctx: &GpuContext, shader: &ShaderModule, step: u32) -> Result<ShadePass, GpuError> {
        let device = &ctx.device;
        ctx.checked("shading pipeline", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("fiv_shade.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader.source.as_str().into()),
            });
            let cs = wgpu::ShaderStages::COMPUTE;
            use wgpu::TextureViewDimension::{D2Array, D2};
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("shading bindings"),
                entries: &[
                    uniform_entry(0, cs),
                    storage_entry(1, cs),
                    storage_entry(2, cs),
                    storage_entry(3, cs),
                    storage_entry(4, cs),
                    texture_entry(5, D2),
                    texture_entry(6, D2),
                    texture_entry(7, D2),
                    texture_entry(8, D2),
                    texture_entry(10, D2),
                    storage_entry(11, cs),
                    texture_entry(12, D2Array),
                    texture_entry(13, D2Array),
                    storage_entry(14, cs),
                    storage_write_entry(16, cs),
                    storage_write_entry(15, cs),
                    wgpu::BindGroupLayoutEntry {
                        binding: 9,
                        visibility: cs,
                        ty: wgpu::BindingType::StorageTexture {
                            access: wgpu::StorageTextureAccess::WriteOnly,
                            format: IMAGE_FORMAT,
                            view_dimension: wgpu::TextureViewDimension::D2,
                        },
                        count: None,
                    },
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shading"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let entry = |label, entry_point| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(label),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some(entry_point),
                    compilation_options: Default::default(),
                    cache: None,
                })
            };
            // The lattice's pipeline compiles the occluder loop a second time. Built on another
            // thread beside the pixels' (error scopes are per thread: it checks its own), the
            // pass takes about as long to build as with the one pipeline it had (lavapipe:
            // docs/measurements.md).
            let (pipeline, lattice_pipeline) = std::thread::scope(|threads| {
                let lattice = threads.spawn(|| {
                    ctx.checked("shadow lattice pipeline", || {
                        entry("shadow lattice", "cs_lattice")
                    })
                });
                let pipeline = entry("shading", "cs_main");
                let lattice = lattice
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                (pipeline, lattice)
            });
            Ok(ShadePass {
                pipeline,
                lattice_pipeline: lattice_pipeline?,
                blocks_pipeline: entry("shadow blocks", "cs_blocks"),
                layout,
                step: gpu_shadow_step(step),
                max_binding: device
                    .limits()
                    .max_storage_buffer_binding_size
                    .min(device.limits().max_buffer_size),
                count: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("shade count"),
                    size: COUNT_BYTES,
                    usage: wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::COPY_SRC
                        | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                count_readback: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("shade count readback"),
                    size: COUNT_BYTES,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
            })
        })?
    }

    /// Clears the count of shaded points, before a frame that counts them.
    pub fn reset_count(&self, ctx: &GpuContext) {
        ctx.queue
            .write_buffer(&self.count, 0, &[0; COUNT_BYTES as usize]);
    }

    /// The points the last counting frame looked the occluders up at: its pixels and its
    /// lattice's.
    pub fn read_count(&self, ctx: &GpuContext) -> Result<u64, GpuError> {
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("shade count readback"),
            });
        encoder.copy_buffer_to_buffer(&self.count, 0, &self.count_readback, 0, COUNT_BYTES);
        ctx.queue.submit([encoder.finish()]);
        let bytes = ctx.read_buffer(&self.count_readback)?;
        Ok(bytemuck::cast_slice::<u8, u32>(&bytes)
            .iter()
            .map(|&c| u64::from(c))
            .sum())
    }

    /// The block step of a `width × height` frame ([`film_step`]): the frame's uniforms must say
    /// the same.
    pub fn film_step(&self, width: u32, height: u32) -> u32 {
        film_step(width, height, self.step, self.max_binding)
    }

    pub fn bind(
        &self,
        ctx: &GpuContext,
        scene: &SceneResources,
        targets: &FrameTargets,
    ) -> wgpu::BindGroup {
        let buffers = [
            &scene.frame,
            &scene.instances,
            &scene.occluders,
            &scene.grids,
            &scene.grid_data,
        ];
        let views = [
            &scene.background,
            &targets.position,
            &targets.normal,
            &targets.base,
            &targets.image_view,
            &targets.albedo,
        ];
        let mut entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        entries.extend(views.iter().enumerate().map(|(i, v)| wgpu::BindGroupEntry {
            binding: (buffers.len() + i) as u32,
            resource: wgpu::BindingResource::TextureView(v),
        }));
        entries.push(wgpu::BindGroupEntry {
            binding: 11,
            resource: scene.lights.as_entire_binding(),
        });
        entries.push(wgpu::BindGroupEntry {
            binding: 12,
            resource: wgpu::BindingResource::TextureView(&scene.shadow.nearest),
        });
        entries.push(wgpu::BindGroupEntry {
            binding: 13,
            resource: wgpu::BindingResource::TextureView(&scene.shadow.past_owner),
        });
        entries.push(wgpu::BindGroupEntry {
            binding: 14,
            resource: scene.shadow.pyramid.as_entire_binding(),
        });
        // The blocks' corners and middles: written by the lattice pass, read by the pixels.
        let step = self.film_step(targets.width, targets.height);
        let words = if step > 1 {
            lattice_words(targets.width, targets.height, step)
        } else {
            1
        };
        let lattice = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow lattice"),
            size: u64::from(words) * 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        entries.push(wgpu::BindGroupEntry {
            binding: 15,
            resource: lattice.as_entire_binding(),
        });
        entries.push(wgpu::BindGroupEntry {
            binding: 16,
            resource: self.count.as_entire_binding(),
        });
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shading"),
            layout: &self.layout,
            entries: &entries,
        })
    }

    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        bindings: &wgpu::BindGroup,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("shading"),
            timestamp_writes: timestamps,
        });
        pass.set_bind_group(0, bindings, &[]);
        let (w, h) = (targets.width, targets.height);
        let step = self.film_step(w, h);
        if step > 1 {
            let (across, down) = film_blocks(w, h, step);
            // The corners' grid in 8 × 8 patches (each invocation also shades its block's
            // middle), then the blocks one an invocation.
            pass.set_pipeline(&self.lattice_pipeline);
            pass.dispatch_workgroups((across + 1).div_ceil(TILE), (down + 1).div_ceil(TILE), 1);
            let (x, y) = lattice_groups(across * down);
            pass.set_pipeline(&self.blocks_pipeline);
            pass.dispatch_workgroups(x, y, 1);
        }
        pass.set_pipeline(&self.pipeline);
        pass.dispatch_workgroups(
            targets.width.div_ceil(TILE),
            targets.height.div_ceil(TILE),
            1,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_film_whose_lattice_does_not_fit_takes_a_larger_step_or_none() {
        let (w, h) = (3840, 2160);
        let need = |s: u32| u64::from(lattice_words(w, h, s)) * 16;
        // A 4K film: 166 MB at step 2, 41 MB at step 4.
        assert!(need(2) > 128 << 20 && need(4) < 64 << 20);
        assert_eq!(film_step(w, h, 2, 1 << 31), 2);
        assert_eq!(film_step(w, h, 2, 128 << 20), 3);
        assert_eq!(film_step(w, h, 2, need(4)), 4);
        assert_eq!(film_step(w, h, 2, need(4) - 1), 1);
        assert_eq!(film_step(w, h, 4, 64 << 20), 4);
        assert_eq!(film_step(w, h, 1, 1 << 31), 1);
        assert_eq!(film_step(1, 1, 4, 1 << 20), 4);
    }
}

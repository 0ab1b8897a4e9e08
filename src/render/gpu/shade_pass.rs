//! Pass 2: tile-culled FIV shading of the G-buffer into the HDR image
//! (`shaders/fiv_shade.wgsl`).

use super::gbuffer_pass::{storage_entry, uniform_entry};
use super::resources::{FrameTargets, SceneResources, IMAGE_FORMAT};
use crate::gpu::ShaderModule;
use crate::gpu::{GpuContext, GpuError};

/// Pixels a side of the tile one workgroup shades (the shader's `TILE`).
pub const TILE: u32 = 8;

pub struct ShadePass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// A texture the pass reads with `textureLoad`.
fn texture_entry(
    binding: u32,
    view_dimension: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    super::gbuffer_pass::texture_entry(binding, wgpu::ShaderStages::COMPUTE, view_dimension)
}

impl ShadePass {
    pub fn new(ctx: &GpuContext, shader: &ShaderModule) -> Result<ShadePass, GpuError> {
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
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("shading"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("cs_main"),
                compilation_options: Default::default(),
                cache: None,
            });
            ShadePass { pipeline, layout }
        })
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
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bindings, &[]);
        pass.dispatch_workgroups(
            targets.width.div_ceil(TILE),
            targets.height.div_ceil(TILE),
            1,
        );
    }
}

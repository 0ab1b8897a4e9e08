//! Pass 1: rasterize every instance into the G-buffer (`shaders/fiv_gbuffer.wgsl`).

use super::binding::{storage_entry, uniform_entry};
use super::layout::{Draw, Vertex};
use super::resources::{
    FrameTargets, SceneResources, ALBEDO_FORMAT, BASE_FORMAT, DEPTH_FORMAT, NORMAL_FORMAT,
    POSITION_FORMAT,
};
use crate::gpu::ShaderModule;
use crate::gpu::{GpuContext, GpuError};

/// What a G-buffer pass binds: the scene's group 0 and one group 1 per material.
pub struct GBufferBindings<'a> {
    pub scene: &'a wgpu::BindGroup,
    pub materials: &'a [wgpu::BindGroup],
}

pub struct GBufferPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    /// Group 1: one material's record, texture and sampler.
    material_layout: wgpu::BindGroupLayout,
}

impl GBufferPass {
    pub fn new(ctx: &GpuContext, shader: &ShaderModule) -> Result<GBufferPass, GpuError> {
        let device = &ctx.device;
        ctx.checked("G-buffer pipeline", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("fiv_gbuffer.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader.source.as_str().into()),
            });
            let both = wgpu::ShaderStages::VERTEX_FRAGMENT;
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("g-buffer bindings"),
                entries: &[
                    uniform_entry(0, both),
                    storage_entry(1, both),
                    storage_entry(2, wgpu::ShaderStages::VERTEX),
                    storage_entry(3, wgpu::ShaderStages::FRAGMENT),
                ],
            });
            let fs = wgpu::ShaderStages::FRAGMENT;
            let material_layout =
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("g-buffer material bindings"),
                    entries: &[
                        uniform_entry(0, fs),
                        wgpu::BindGroupLayoutEntry {
                            binding: 1,
                            visibility: fs,
                            ty: wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                                view_dimension: wgpu::TextureViewDimension::D2,
                                multisampled: false,
                            },
                            count: None,
                        },
                        wgpu::BindGroupLayoutEntry {
                            binding: 2,
                            visibility: fs,
                            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                            count: None,
                        },
                    ],
                });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("g-buffer"),
                bind_group_layouts: &[Some(&layout), Some(&material_layout)],
                immediate_size: 0,
            });
            let target = |format| {
                Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })
            };
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("g-buffer"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![
                            0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x3
                        ],
                    })],
                },
                // No culling: the CPU's rays see back faces too (black unless two-sided).
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    // Reversed depth: nearer is larger.
                    depth_compare: Some(wgpu::CompareFunction::Greater),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[
                        target(POSITION_FORMAT),
                        target(NORMAL_FORMAT),
                        target(BASE_FORMAT),
                        target(ALBEDO_FORMAT),
                    ],
                }),
                multiview_mask: None,
                cache: None,
            });
            GBufferPass {
                pipeline,
                layout,
                material_layout,
            }
        })
    }

    /// One bind group per material of `scene`, in order.
    pub fn bind_materials(&self, ctx: &GpuContext, scene: &SceneResources) -> Vec<wgpu::BindGroup> {
        scene
            .materials
            .iter()
            .map(|m| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("g-buffer material"),
                    layout: &self.material_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: m.record.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(&m.texture),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::Sampler(&m.sampler),
                        },
                    ],
                })
            })
            .collect()
    }

    pub fn bind(&self, ctx: &GpuContext, scene: &SceneResources) -> wgpu::BindGroup {
        let entries = [
            &scene.frame,
            &scene.instances,
            &scene.self_fivs,
            &scene.irradiance,
        ];
        let entries: Vec<wgpu::BindGroupEntry> = entries
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("g-buffer"),
            layout: &self.layout,
            entries: &entries,
        })
    }

    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets,
        scene: &SceneResources,
        bindings: GBufferBindings<'_>,
        draws: &[Draw],
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let clear = |view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("g-buffer"),
            color_attachments: &[
                clear(&targets.position),
                clear(&targets.normal),
                clear(&targets.base),
                clear(&targets.albedo),
            ],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bindings.scene, &[]);
        pass.set_vertex_buffer(0, scene.vertices.slice(..));
        pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
        let mut bound = None;
        for d in draws {
            if bound != Some(d.material) {
                pass.set_bind_group(1, &bindings.materials[d.material as usize], &[]);
                bound = Some(d.material);
            }
            pass.draw_indexed(
                d.first_index..d.first_index + d.index_count,
                d.base_vertex,
                d.instance..d.instance + 1,
            );
        }
    }
}

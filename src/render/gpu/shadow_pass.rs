//! Pass 0: each extracted light's shadow map (`shaders/fiv_shadow.wgsl`), the casters
//! rasterized along the light into one layer of an R32Float array.

use super::gbuffer_pass::{storage_entry, uniform_entry};
use super::layout::{Draw, Vertex};
use super::resources::{SceneResources, DEPTH_FORMAT, SHADOW_FORMAT};
use crate::gpu::ShaderModule;
use crate::gpu::{GpuContext, GpuError};

pub struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl ShadowPass {
    pub fn new(ctx: &GpuContext, shader: &ShaderModule) -> Result<ShadowPass, GpuError> {
        let device = &ctx.device;
        ctx.checked("shadow-map pipeline", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("fiv_shadow.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader.source.as_str().into()),
            });
            let vs = wgpu::ShaderStages::VERTEX;
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("shadow-map bindings"),
                entries: &[uniform_entry(0, vs), storage_entry(1, vs)],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow map"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("shadow map"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &wgpu::vertex_attr_array![0 => Float32x3],
                    })],
                },
                // Both faces: the CPU twin's rays stop at either.
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: SHADOW_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
            ShadowPass { pipeline, layout }
        })
    }

    /// One bind group per light.
    pub fn bind(&self, ctx: &GpuContext, scene: &SceneResources) -> Vec<wgpu::BindGroup> {
        scene
            .light_uniforms
            .iter()
            .map(|u| {
                ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow map"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: u.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: scene.instances.as_entire_binding(),
                        },
                    ],
                })
            })
            .collect()
    }

    /// Renders every light's map (the casters' `draws`).
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneResources,
        bindings: &[wgpu::BindGroup],
        draws: &[Draw],
    ) {
        for (layer, group) in scene.shadow_layers.iter().zip(bindings) {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow map"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: layer,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: crate::shading::light_shadow::EMPTY_DEPTH as f64,
                            g: 0.0,
                            b: 0.0,
                            a: 0.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &scene.shadow_depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.set_vertex_buffer(0, scene.vertices.slice(..));
            pass.set_index_buffer(scene.indices.slice(..), wgpu::IndexFormat::Uint32);
            for d in draws {
                pass.draw_indexed(
                    d.first_index..d.first_index + d.index_count,
                    d.base_vertex,
                    d.instance..d.instance + 1,
                );
            }
        }
    }
}

//! Pass 0: each extracted light's shadow map (`shaders/fiv_shadow.wgsl`), the casters
//! rasterized along the light into one layer of an Rg32Float array (depth, instance); where
//! some caster does not shadow itself, a second pass rasterizes again, into an R32Float array,
//! the casters that can shadow such a caster (`ShadowedLight::past_owner_casters`; any other
//! would be missing only where it cannot shadow it), each fragment of the first layer's own
//! instance discarded: the nearest caster past it (`light_shadow::ShadowMap`).

use super::binding::{storage_entry, texture_entry, uniform_entry};
use super::layout::{Draw, Vertex};
use super::resources::{SceneResources, DEPTH_FORMAT, SHADOW_FORMAT, SHADOW_PAST_FORMAT};
use crate::gpu::timing::PassTimer;
use crate::gpu::ShaderModule;
use crate::gpu::{GpuContext, GpuError};

pub struct ShadowPass {
    nearest: (wgpu::RenderPipeline, wgpu::BindGroupLayout),
    past_owner: (wgpu::RenderPipeline, wgpu::BindGroupLayout),
}

/// Each light's bindings for the first pass and, where the scene needs it, the second.
pub struct ShadowBindings {
    nearest: Vec<wgpu::BindGroup>,
    past_owner: Option<Vec<wgpu::BindGroup>>,
}

impl ShadowPass {
    pub fn new(ctx: &GpuContext, shader: &ShaderModule) -> Result<ShadowPass, GpuError> {
        let device = &ctx.device;
        ctx.checked("shadow-map pipeline", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("fiv_shadow.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader.source.as_str().into()),
            });
            let stages = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
            let first = texture_entry(
                2,
                wgpu::ShaderStages::FRAGMENT,
                wgpu::TextureViewDimension::D2,
            );
            let pipeline = |entries: &[wgpu::BindGroupLayoutEntry], fragment, format| {
                let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("shadow-map bindings"),
                    entries,
                });
                let pipeline_layout =
                    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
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
                        entry_point: Some(fragment),
                        compilation_options: Default::default(),
                        targets: &[Some(wgpu::ColorTargetState {
                            format,
                            blend: None,
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                });
                (pipeline, layout)
            };
            let common = [uniform_entry(0, stages), storage_entry(1, stages)];
            ShadowPass {
                nearest: pipeline(&common, "fs_nearest", SHADOW_FORMAT),
                past_owner: pipeline(
                    &[common[0], common[1], first],
                    "fs_past_owner",
                    SHADOW_PAST_FORMAT,
                ),
            }
        })
    }

    /// One bind group per light and pass.
    pub fn bind(&self, ctx: &GpuContext, scene: &SceneResources) -> ShadowBindings {
        // The second pass also reads the first's layer of its light.
        let group = |layout: &wgpu::BindGroupLayout, light: usize, reads_first: bool| {
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: scene.light_uniforms[light].as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: scene.instances.as_entire_binding(),
                },
            ];
            if reads_first {
                entries.push(wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(
                        &scene.shadow.nearest_layers[light],
                    ),
                });
            }
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shadow map"),
                layout,
                entries: &entries,
            })
        };
        let lights = 0..scene.light_uniforms.len();
        ShadowBindings {
            nearest: (lights.clone())
                .map(|l| group(&self.nearest.1, l, false))
                .collect(),
            past_owner: (scene.shadow.with_past_owner)
                .then(|| lights.map(|l| group(&self.past_owner.1, l, true)).collect()),
        }
    }

    /// Renders every light's map: the casters' `draws`, and into the second layer, where there
    /// is one, each light's `past_draws`; timed by `timer` where given.
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &SceneResources,
        bindings: &ShadowBindings,
        (draws, past_draws): (&[Draw], &[Vec<Draw>]),
        timer: Option<&PassTimer>,
    ) {
        let shadow = &scene.shadow;
        // Empty texels: no caster, owner -1.
        let empty = [crate::shading::light_shadow::EMPTY_DEPTH as f64, -1.0];
        let mut passes = Vec::new();
        for (l, group) in bindings.nearest.iter().enumerate() {
            passes.push((&self.nearest.0, group, &shadow.nearest_layers[l], draws));
            if let Some(past) = &bindings.past_owner {
                let layer = &shadow.past_owner_layers[l];
                passes.push((&self.past_owner.0, &past[l], layer, &past_draws[l]));
            }
        }
        let last = passes.len().saturating_sub(1);
        for (k, (pipeline, group, target, draws)) in passes.into_iter().enumerate() {
            let timestamps = timer.and_then(|t| t.shadow_writes(k == 0, k == last));
            let pass = (pipeline, group);
            encode_layer(encoder, scene, pass, (target, empty), draws, timestamps);
        }
    }
}

impl ShadowBindings {
    /// How many render passes a frame's shadow maps take (none without lights).
    pub fn passes(&self) -> usize {
        self.nearest.len() * (1 + usize::from(self.past_owner.is_some()))
    }
}

/// One render pass of `pipeline` over the casters into `target`, cleared to `clear` (r, g).
fn encode_layer(
    encoder: &mut wgpu::CommandEncoder,
    scene: &SceneResources,
    (pipeline, group): (&wgpu::RenderPipeline, &wgpu::BindGroup),
    (target, clear): (&wgpu::TextureView, [f64; 2]),
    draws: &[Draw],
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("shadow map"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: clear[0],
                    g: clear[1],
                    b: 0.0,
                    a: 0.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &scene.shadow.depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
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

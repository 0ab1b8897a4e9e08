//! Pass 0b: each light's shadow-map pyramid, built once, with a renderer's second frame
//! (`cs_pyramid` in `shaders/fiv_shadow.wgsl`). The shading pass reads it to find a filter region wholly lit or
//! wholly blocked from a few blocks instead of its 16 blocker taps, as the CPU twin's
//! `light_shadow::ShadowMap` does: most lit ground is decided there.

use super::binding::{texture_entry, uniform_entry};
use super::resources::SceneResources;
use crate::gpu::{GpuContext, GpuError};

/// The shader's `PyramidLevel`: one dispatch's level of one light's pyramid.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LevelUniforms {
    layer: u32,
    source_size: u32,
    source_offset: u32,
    size: u32,
    offset: u32,
    from_maps: u32,
    with_past_owner: u32,
    _pad: u32,
}

pub struct ShadowPyramidPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

/// One dispatch a level and light, in the order they must run (each level reads the one
/// below it).
pub struct PyramidBindings {
    dispatches: Vec<(wgpu::BindGroup, u32)>,
}

/// Its bindings sit in group 1 of the shadow shader, whose render pipelines use group 0.
const GROUP: u32 = 1;

impl ShadowPyramidPass {
    /// Its pipeline, from the shadow shader's source (`cs_pyramid`).
    pub fn new(ctx: &GpuContext, shader: &str) -> Result<ShadowPyramidPass, GpuError> {
        let device = &ctx.device;
        ctx.checked("shadow-map pyramid pipeline", || {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("fiv_shadow.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader.into()),
            });
            let cs = wgpu::ShaderStages::COMPUTE;
            let array = wgpu::TextureViewDimension::D2Array;
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("shadow-map pyramid bindings"),
                entries: &[
                    uniform_entry(0, cs),
                    texture_entry(1, cs, array),
                    texture_entry(2, cs, array),
                    wgpu::BindGroupLayoutEntry {
                        binding: 3,
                        visibility: cs,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Storage { read_only: false },
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow-map pyramid"),
                bind_group_layouts: &[None, Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("shadow-map pyramid"),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("cs_pyramid"),
                compilation_options: Default::default(),
                cache: None,
            });
            ShadowPyramidPass { pipeline, layout }
        })
    }

    /// Every light's levels, finest first.
    pub fn bind(&self, ctx: &GpuContext, scene: &SceneResources) -> PyramidBindings {
        use wgpu::util::DeviceExt;
        let shadow = &scene.shadow;
        let levels = &shadow.pyramid_levels;
        let mut dispatches = Vec::new();
        for layer in 0..scene.light_uniforms.len() as u32 {
            let base = layer * levels.layer_len;
            // Level 0 is built from the map's texels, each level after from the one below.
            let mut source = (shadow.map_size, 0);
            for (k, &(side, offset)) in levels.levels.iter().enumerate() {
                let uniforms = LevelUniforms {
                    layer,
                    source_size: source.0,
                    source_offset: base + source.1,
                    size: side,
                    offset: base + offset,
                    from_maps: u32::from(k == 0),
                    with_past_owner: u32::from(shadow.with_past_owner),
                    _pad: 0,
                };
                let buffer = ctx
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("shadow-map pyramid level"),
                        contents: bytemuck::bytes_of(&uniforms),
                        usage: wgpu::BufferUsages::UNIFORM,
                    });
                let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow-map pyramid level"),
                    layout: &self.layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: buffer.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(&shadow.nearest),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::TextureView(&shadow.past_owner),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: shadow.pyramid.as_entire_binding(),
                        },
                    ],
                });
                dispatches.push((group, side));
                source = (side, offset);
            }
        }
        PyramidBindings { dispatches }
    }

    /// Builds the pyramids from the maps (drawn by an earlier frame), before the shading pass.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder, bindings: &PyramidBindings) {
        if bindings.dispatches.is_empty() {
            return;
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("shadow-map pyramid"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&self.pipeline);
        for (group, side) in &bindings.dispatches {
            pass.set_bind_group(GROUP, group, &[]);
            let groups = side.div_ceil(8);
            pass.dispatch_workgroups(groups, groups, 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::layout::PyramidLevels;
    use super::LevelUniforms;
    use crate::gpu::shaders;

    /// The host's `LevelUniforms` is the shader's `PyramidLevel`, field for field.
    #[test]
    fn level_uniforms_match_the_shader_layout() {
        let m = crate::render::gpu::constants::compile(shaders::SHADOW)
            .unwrap()
            .module;
        let host = crate::host_fields!(LevelUniforms: layer, source_size, source_offset, size,
            offset, from_maps, with_past_owner);
        let size = std::mem::size_of::<LevelUniforms>();
        shaders::check_mirror(&m, "PyramidLevel", &host, size).unwrap();
    }

    /// The levels halve, rounding up, down to one block, as `light_shadow::ShadowMap`'s do and
    /// as the shader's `pyramid_level` and `pyramid_extent` walk them.
    #[test]
    fn pyramid_levels_halve_down_to_one_block() {
        let five = PyramidLevels::new(5);
        assert_eq!(five.levels, vec![(3, 0), (2, 9), (1, 13)]);
        assert_eq!(five.layer_len, 14);
        let none = PyramidLevels::new(1);
        assert!(none.levels.is_empty() && none.layer_len == 0);
        let map = PyramidLevels::new(1024);
        assert_eq!(map.levels.len(), 10);
        assert_eq!(map.levels[9].0, 1);
        assert_eq!(map.layer_len, (4u32.pow(10) - 1) / 3);
    }
}

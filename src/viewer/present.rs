//! Draws a tone-mapped frame into a window: the frame is uploaded as an 8-bit sRGB-encoded
//! texture (what the PNG writer would store) and copied to the surface by `shaders/present.wgsl`.

use wgpu::util::DeviceExt;

use crate::gpu::{shaders, GpuContext, GpuError};
use crate::hdr::HdrImage;
use crate::output::srgb_encode;

const SHADER: shaders::ShaderFile = shaders::ShaderFile {
    name: "present.wgsl",
    source: include_str!("../../shaders/present.wgsl"),
};

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PresentParams {
    scale: [f32; 2],
    decode_srgb: u32,
    _pad: u32,
}

/// A window surface configured for `ctx`'s device, and the pipeline that fills it.
pub struct Presenter<'w> {
    surface: wgpu::Surface<'w>,
    config: wgpu::SurfaceConfiguration,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    frame: Option<(wgpu::Texture, wgpu::BindGroup)>,
    decode_srgb: bool,
}

impl<'w> Presenter<'w> {
    /// Configures `surface` at `width × height` (physical pixels). Formats without sRGB
    /// encoding are preferred: the frame is already encoded.
    pub fn new(
        ctx: &GpuContext,
        surface: wgpu::Surface<'w>,
        width: u32,
        height: u32,
    ) -> Result<Presenter<'w>, GpuError> {
        let caps = surface.get_capabilities(&ctx.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| GpuError::Validation {
                stage: "window surface",
                message: format!(
                    "the adapter {} cannot present to this window",
                    ctx.info.name
                ),
            })?;
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: width.max(1),
            height: height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        let shader = shaders::compile(SHADER.source, SHADER.name, "", "")?;
        let device = &ctx.device;
        let (pipeline, layout, params) =
            ctx.checked("window surface and present pipeline", || {
                surface.configure(device, &config);
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(SHADER.name),
                    source: wgpu::ShaderSource::Wgsl(shader.source.as_str().into()),
                });
                let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("present bindings"),
                    entries: &[
                        wgpu::BindGroupLayoutEntry {
                            binding: 0,
                            visibility: wgpu::ShaderStages::FRAGMENT,
                            ty: wgpu::BindingType::Texture {
                                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                                view_dimension: wgpu::TextureViewDimension::D2,
                                multisampled: false,
                            },
                            count: None,
                        },
                        wgpu::BindGroupLayoutEntry {
                            binding: 1,
                            visibility: wgpu::ShaderStages::FRAGMENT,
                            ty: wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Uniform,
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                            count: None,
                        },
                    ],
                });
                let pipeline_layout =
                    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("present"),
                        bind_group_layouts: &[Some(&layout)],
                        immediate_size: 0,
                    });
                let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("present"),
                    layout: Some(&pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_main"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: None,
                    multisample: wgpu::MultisampleState::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some("fs_main"),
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
                let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("present params"),
                    contents: bytemuck::bytes_of(&PresentParams {
                        scale: [1.0, 1.0],
                        decode_srgb: 0,
                        _pad: 0,
                    }),
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                });
                (pipeline, layout, params)
            })?;
        Ok(Presenter {
            surface,
            config,
            pipeline,
            layout,
            params,
            frame: None,
            decode_srgb: format.is_srgb(),
        })
    }

    /// The surface's size in physical pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    pub fn resize(&mut self, ctx: &GpuContext, width: u32, height: u32) {
        self.config.width = width.max(1);
        self.config.height = height.max(1);
        self.surface.configure(&ctx.device, &self.config);
    }

    /// Makes `display` (linear values in `[0, 1]`) the frame to draw; returns its 8-bit
    /// sRGB-encoded RGBA bytes, row by row (a screenshot).
    pub fn set_frame(&mut self, ctx: &GpuContext, display: &HdrImage) -> Vec<u8> {
        let bytes: Vec<u8> = display
            .pixels
            .iter()
            .flat_map(|c| [srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z), 255])
            .collect();
        let size = wgpu::Extent3d {
            width: display.width.max(1) as u32,
            height: display.height.max(1) as u32,
            depth_or_array_layers: 1,
        };
        let reuse = self.frame.as_ref().is_some_and(|(t, _)| t.size() == size);
        if !reuse {
            let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("viewer frame"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("present"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: self.params.as_entire_binding(),
                    },
                ],
            });
            self.frame = Some((texture, group));
        }
        if let (Some((texture, _)), false) = (&self.frame, display.pixels.is_empty()) {
            ctx.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(4 * size.width),
                    rows_per_image: Some(size.height),
                },
                size,
            );
        }
        bytes
    }

    /// Draws the current frame (black before the first) and presents it.
    pub fn present(&mut self, ctx: &GpuContext) -> Result<(), GpuError> {
        let output = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            other => {
                // Lost or outdated (a resize raced the redraw): configure again and try once more.
                self.surface.configure(&ctx.device, &self.config);
                match self.surface.get_current_texture() {
                    wgpu::CurrentSurfaceTexture::Success(t)
                    | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
                    _ => {
                        return Err(GpuError::Validation {
                            stage: "presenting",
                            message: format!("no surface texture: {other:?}"),
                        })
                    }
                }
            }
        };
        if let Some((texture, _)) = &self.frame {
            let s = texture.size();
            let params = PresentParams {
                scale: [
                    s.width as f32 / self.config.width as f32,
                    s.height as f32 / self.config.height as f32,
                ],
                decode_srgb: self.decode_srgb as u32,
                _pad: 0,
            };
            ctx.queue
                .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        }
        let view = output.texture.create_view(&Default::default());
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("present"),
            });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("present"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let Some((_, group)) = &self.frame {
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, group, &[]);
                pass.draw(0..3, 0..1);
            }
        }
        ctx.queue.submit([encoder.finish()]);
        ctx.queue.present(output);
        Ok(())
    }
}

//! GPU resources of a FIV scene (uploaded once, shared by every frame) and of a frame size
//! (G-buffer, depth, HDR image, readback buffer).

use wgpu::util::DeviceExt;

use super::layout::{FrameUniforms, PackedScene};
use crate::gpu::{GpuContext, GpuError};

pub const POSITION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const BASE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The HDR frame: full float, so the CPU twin can be matched to 1e-3 NRMSE without a
/// half-float rounding floor.
pub const IMAGE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

pub struct SceneResources {
    pub frame: wgpu::Buffer,
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub instances: wgpu::Buffer,
    pub self_fivs: wgpu::Buffer,
    pub occluders: wgpu::Buffer,
    pub grids: wgpu::Buffer,
    pub grid_data: wgpu::Buffer,
    pub grid_valid: wgpu::Buffer,
    pub irradiance: wgpu::Buffer,
    pub background: wgpu::TextureView,
    pub occluder_count: u32,
}

/// A storage buffer with `data`, or one zeroed element when `data` is empty (WebGPU has no empty
/// bindings).
fn storage<T: bytemuck::Pod + bytemuck::Zeroable>(
    ctx: &GpuContext,
    label: &'static str,
    data: &[T],
) -> Result<wgpu::Buffer, GpuError> {
    let zero = [T::zeroed()];
    let data = if data.is_empty() { &zero[..] } else { data };
    let bytes: &[u8] = bytemuck::cast_slice(data);
    let limit = ctx.device.limits().max_storage_buffer_binding_size;
    if bytes.len() as u64 > limit {
        return Err(GpuError::TooLarge {
            what: label,
            needed: bytes.len() as u64,
            limit,
        });
    }
    Ok(ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytes,
            usage: wgpu::BufferUsages::STORAGE,
        }))
}

impl SceneResources {
    pub fn upload(ctx: &GpuContext, scene: &PackedScene) -> Result<SceneResources, GpuError> {
        let device = &ctx.device;
        let (bw, bh) = scene.background_size;
        let max_dim = device.limits().max_texture_dimension_2d;
        if bw > max_dim || bh > max_dim {
            return Err(GpuError::TextureTooLarge {
                width: bw,
                height: bh,
                limit: max_dim,
            });
        }
        ctx.checked("scene upload", || {
            let frame = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("frame uniforms"),
                size: std::mem::size_of::<FrameUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let vertex_data: &[u8] = if scene.vertices.is_empty() {
                &[0; 24]
            } else {
                bytemuck::cast_slice(&scene.vertices)
            };
            let index_data: &[u8] = if scene.indices.is_empty() {
                &[0; 4]
            } else {
                bytemuck::cast_slice(&scene.indices)
            };
            let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vertices"),
                contents: vertex_data,
                usage: wgpu::BufferUsages::VERTEX,
            });
            let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("indices"),
                contents: index_data,
                usage: wgpu::BufferUsages::INDEX,
            });
            let texture = device.create_texture_with_data(
                &ctx.queue,
                &wgpu::TextureDescriptor {
                    label: Some("background"),
                    size: wgpu::Extent3d {
                        width: bw,
                        height: bh,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba32Float,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                bytemuck::cast_slice(&scene.background),
            );
            Ok(SceneResources {
                frame,
                vertices,
                indices,
                instances: storage(ctx, "instances", &scene.instances)?,
                self_fivs: storage(ctx, "self-shadow FIVs", &scene.self_fivs)?,
                occluders: storage(ctx, "occluders", &scene.occluders)?,
                grids: storage(ctx, "grids", &scene.grids)?,
                grid_data: storage(ctx, "grid data", &scene.grid_data)?,
                grid_valid: storage(ctx, "grid validity", &scene.grid_valid)?,
                irradiance: storage(ctx, "irradiance cube", &scene.irradiance)?,
                background: texture.create_view(&Default::default()),
                occluder_count: scene.occluders.len() as u32,
            })
        })?
    }
}

/// The render targets of one frame size.
pub struct FrameTargets {
    pub width: u32,
    pub height: u32,
    pub position_texture: wgpu::Texture,
    pub position: wgpu::TextureView,
    pub normal: wgpu::TextureView,
    pub base: wgpu::TextureView,
    pub depth: wgpu::TextureView,
    pub image: wgpu::Texture,
    pub image_view: wgpu::TextureView,
    /// Rows padded to wgpu's copy alignment.
    pub readback: wgpu::Buffer,
    pub padded_row_bytes: u32,
}

impl FrameTargets {
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Result<FrameTargets, GpuError> {
        let device = &ctx.device;
        let max = device.limits().max_texture_dimension_2d;
        if width > max || height > max {
            return Err(GpuError::Validation {
                stage: "frame targets",
                message: format!("{width}x{height} exceeds the adapter's {max}-texel limit"),
            });
        }
        ctx.checked("frame targets", || {
            let size = wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            };
            let texture = |label, format, usage| {
                device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
            };
            let gbuffer =
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
            let view = |t: wgpu::Texture| t.create_view(&Default::default());
            let image = texture(
                "hdr image",
                IMAGE_FORMAT,
                wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            );
            let padded_row_bytes = (width * 16).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
                * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
            let position_texture = texture(
                "g-buffer position",
                POSITION_FORMAT,
                gbuffer | wgpu::TextureUsages::COPY_SRC,
            );
            FrameTargets {
                width,
                height,
                position: position_texture.create_view(&Default::default()),
                position_texture,
                normal: view(texture("g-buffer normal", NORMAL_FORMAT, gbuffer)),
                base: view(texture("g-buffer base irradiance", BASE_FORMAT, gbuffer)),
                depth: view(texture(
                    "depth",
                    DEPTH_FORMAT,
                    wgpu::TextureUsages::RENDER_ATTACHMENT,
                )),
                image_view: image.create_view(&Default::default()),
                image,
                readback: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: padded_row_bytes as u64 * height as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                padded_row_bytes,
            }
        })
    }
}

//! GPU resources of a FIV scene (uploaded once, shared by every frame) and of a frame size
//! (G-buffer, depth, HDR image, readback buffer).

use wgpu::util::DeviceExt;

use super::layout::{FrameUniforms, PackedScene};
use crate::gpu::{GpuContext, GpuError};
use crate::import::material::{Filter, Sampler, Wrap};

pub const POSITION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const BASE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
/// Albedo in [0, 1]: half floats hold it to 2.4e-4, far below the twins' agreement bound.
pub const ALBEDO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Material textures, decoded from sRGB on the host by the CPU's own table and stored as linear
/// half floats (2.4e-4 relative), so the sampler filters the values the CPU filters. An
/// `Rgba8UnormSrgb` texture would halve the memory, but drivers decode sRGB approximately
/// (lavapipe: 2 % off at byte 30), which the twins' agreement cannot absorb.
pub const MATERIAL_TEXTURE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// A level's texels as [`MATERIAL_TEXTURE_FORMAT`] bytes.
fn linear_half_texels(texels: &[[u8; 4]]) -> impl Iterator<Item = u8> + '_ {
    use crate::import::material::srgb_to_linear;
    texels.iter().flat_map(|t| {
        let c = [
            srgb_to_linear(t[0]),
            srgb_to_linear(t[1]),
            srgb_to_linear(t[2]),
            t[3] as f32 / 255.0,
        ];
        c.into_iter()
            .flat_map(|v| half::f16::from_f32(v).to_le_bytes())
    })
}
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// A light's shadow map: the nearest caster's depth in scene units, full float as on the CPU
/// twin, and its instance (exact as a float below 2²⁴ instances; -1 where none).
pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;
/// A shadow map's second layer: the nearest caster's depth past the first one's instance.
pub const SHADOW_PAST_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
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
    pub irradiance: wgpu::Buffer,
    pub background: wgpu::TextureView,
    pub occluder_count: u32,
    /// One per [`PackedScene::materials`] entry, in order.
    pub materials: Vec<MaterialResources>,
    /// The extracted lights (one zero record when there are none: bindings cannot be empty).
    pub lights: wgpu::Buffer,
    /// Each light's record alone, as its shadow pass's uniform.
    pub light_uniforms: Vec<wgpu::Buffer>,
    pub shadow: ShadowTextures,
}

/// The lights' shadow maps (`light_shadow::ShadowMap`): each as an array of one layer a light
/// (one unused layer without lights) that the shading pass binds, and one view per layer to
/// render into (and, for the first, for the second pass to read).
pub struct ShadowTextures {
    pub nearest: wgpu::TextureView,
    pub nearest_layers: Vec<wgpu::TextureView>,
    /// Whether some caster does not shadow itself (`PackedScene::shadow_past_owner`): without
    /// one the second layer is 1×1, not rendered and not read.
    pub with_past_owner: bool,
    pub past_owner: wgpu::TextureView,
    pub past_owner_layers: Vec<wgpu::TextureView>,
    /// The depth buffer that rasterizes them.
    pub depth: wgpu::TextureView,
    /// Their min/max pyramids (`vec2f` a block: nearest, farthest), one layer a light of
    /// [`PyramidLevels::layer_len`](super::layout::PyramidLevels) blocks, built after the maps (`shadow_pyramid`, with a renderer's second frame).
    pub pyramid: wgpu::Buffer,
    pub pyramid_levels: super::layout::PyramidLevels,
    /// The maps' size, texels a side.
    pub map_size: u32,
}

/// A 2D texture (or array of `layers`) of one mip level, one sample: what the passes render
/// or write into (frame targets, shadow maps and their depth buffer).
fn target_texture(
    device: &wgpu::Device,
    label: &str,
    (width, height, layers): (u32, u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// The shadow maps' textures, their views and the depth buffer that rasterizes them.
fn shadow_textures(ctx: &GpuContext, scene: &PackedScene) -> ShadowTextures {
    let device = &ctx.device;
    let size = scene.shadow_size.max(1);
    let layers = scene.lights.len().max(1) as u32;
    let sampled = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
    // The array the shading pass binds, and a view of each light's layer.
    let views = |label, format, size| {
        let maps = target_texture(device, label, (size, size, layers), format, sampled);
        let array = maps.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layer_views = (0..scene.lights.len() as u32)
            .map(|l| {
                maps.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: l,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        (array, layer_views)
    };
    let (nearest, nearest_layers) = views("shadow maps", SHADOW_FORMAT, size);
    let past_size = if scene.shadow_past_owner { size } else { 1 };
    let (past_owner, past_owner_layers) =
        views("shadow maps past the owner", SHADOW_PAST_FORMAT, past_size);
    let depth = target_texture(
        device,
        "shadow-map depth",
        (size, size, 1),
        DEPTH_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    )
    .create_view(&Default::default());
    let pyramid_levels =
        super::layout::PyramidLevels::new(if scene.lights.is_empty() { 1 } else { size });
    let blocks = u64::from(pyramid_levels.layer_len) * u64::from(layers);
    let pyramid = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("shadow-map pyramids"),
        size: 8 * blocks.max(1),
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    ShadowTextures {
        nearest,
        nearest_layers,
        with_past_owner: scene.shadow_past_owner,
        past_owner,
        past_owner_layers,
        depth,
        pyramid,
        pyramid_levels,
        map_size: size,
    }
}

/// What one material's draws bind: its record, its texture (a 1×1 white one when untextured)
/// and its sampler.
pub struct MaterialResources {
    pub record: wgpu::Buffer,
    pub texture: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
}

fn address_mode(w: Wrap) -> wgpu::AddressMode {
    match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
    }
}

fn filter_mode(f: Filter) -> wgpu::FilterMode {
    match f {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

fn sampler_descriptor(s: &Sampler) -> wgpu::SamplerDescriptor<'static> {
    wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: address_mode(s.wrap[0]),
        address_mode_v: address_mode(s.wrap[1]),
        mag_filter: filter_mode(s.magnify),
        min_filter: filter_mode(s.minify),
        mipmap_filter: match s.mipmaps {
            Some(Filter::Linear) => wgpu::MipmapFilterMode::Linear,
            _ => wgpu::MipmapFilterMode::Nearest,
        },
        // Without mip-maps the view has one level (see `upload_materials`): the level of detail
        // still chooses between the magnification and minification filters, as on the CPU.
        lod_min_clamp: 0.0,
        lod_max_clamp: 32.0,
        ..Default::default()
    }
}

/// Uploads every material texture with its mip chain, and each material's bindings.
fn upload_materials(
    ctx: &GpuContext,
    scene: &PackedScene,
) -> Result<Vec<MaterialResources>, GpuError> {
    let device = &ctx.device;
    let max_dim = device.limits().max_texture_dimension_2d;
    let upload = |t: &crate::import::Texture| -> Result<wgpu::Texture, GpuError> {
        if t.width() > max_dim || t.height() > max_dim {
            return Err(GpuError::TextureTooLarge {
                width: t.width(),
                height: t.height(),
                limit: max_dim,
            });
        }
        let data: Vec<u8> = t
            .levels
            .iter()
            .flat_map(|l| linear_half_texels(&l.texels))
            .collect();
        Ok(device.create_texture_with_data(
            &ctx.queue,
            &wgpu::TextureDescriptor {
                label: Some("material texture"),
                size: wgpu::Extent3d {
                    width: t.width(),
                    height: t.height(),
                    depth_or_array_layers: 1,
                },
                mip_level_count: t.levels.len() as u32,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: MATERIAL_TEXTURE_FORMAT,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &data,
        ))
    };
    let textures = (0..scene.textures.len())
        .map(|i| upload(scene.texture(i)))
        .collect::<Result<Vec<_>, _>>()?;
    // What untextured materials bind: one white texel.
    let white = upload(&crate::import::Texture::from_srgb8(
        "white".into(),
        1,
        1,
        vec![[255; 4]],
    ))?;
    let mut out = Vec::with_capacity(scene.materials.len());
    for m in &scene.materials {
        let (texture, sampler) = match m.texture {
            Some((i, sampler)) => {
                let view = textures[i].create_view(&wgpu::TextureViewDescriptor {
                    mip_level_count: if sampler.mipmaps.is_some() {
                        None
                    } else {
                        Some(1)
                    },
                    ..Default::default()
                });
                (view, sampler)
            }
            None => (white.create_view(&Default::default()), Sampler::default()),
        };
        out.push(MaterialResources {
            record: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("material"),
                contents: bytemuck::bytes_of(&m.record),
                usage: wgpu::BufferUsages::UNIFORM,
            }),
            texture,
            sampler: device.create_sampler(&sampler_descriptor(&sampler)),
        });
    }
    Ok(out)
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
            // Written again where a frame of an animation moves what they hold.
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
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
        let shadow = scene.shadow_size;
        if !scene.lights.is_empty() && shadow > max_dim {
            return Err(GpuError::TextureTooLarge {
                width: shadow,
                height: shadow,
                limit: max_dim,
            });
        }
        ctx.checked("scene upload", || {
            let shadow = shadow_textures(ctx, scene);
            let frame = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("frame uniforms"),
                size: std::mem::size_of::<FrameUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let vertex_data: &[u8] = if scene.vertices.is_empty() {
                &[0; std::mem::size_of::<super::layout::Vertex>()]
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
                // Written again where a deforming mesh is posed (`GpuFivRenderer::follow`).
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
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
                // Read as vec4s; each grid's lines end on a 16-byte boundary.
                grid_data: storage(
                    ctx,
                    "grid data",
                    bytemuck::cast_slice::<u32, [u32; 4]>(&scene.grid_data),
                )?,
                irradiance: storage(ctx, "irradiance cube", &scene.irradiance)?,
                background: texture.create_view(&Default::default()),
                occluder_count: scene.occluders.len() as u32,
                materials: upload_materials(ctx, scene)?,
                lights: storage(ctx, "lights", &scene.lights)?,
                light_uniforms: scene
                    .lights
                    .iter()
                    .map(|l| {
                        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("shadow-map light"),
                            contents: bytemuck::bytes_of(l),
                            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                        })
                    })
                    .collect(),
                shadow,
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
    pub albedo: wgpu::TextureView,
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
            let texture = |label, format, usage| {
                target_texture(device, label, (width, height, 1), format, usage)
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
                albedo: view(texture("g-buffer albedo", ALBEDO_FORMAT, gbuffer)),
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

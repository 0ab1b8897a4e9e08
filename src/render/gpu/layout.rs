//! Host mirrors of the WGSL structs in `shaders/fiv_common.wgsl` (a scene's plain data is packed
//! into them by `packing`). No GPU types here: what the GPU will see can be checked on
//! any machine (sizes against naga's layout in the tests below).

use bytemuck::{Pod, Zeroable};
use glam::{Affine3A, Mat3, Vec3};

use crate::render::cpu::FivRenderer;
use crate::render::Camera;
use crate::scene::{OverlapMode, PartialMode};

pub const FLAG_TWO_SIDED: u32 = 1;
pub const FLAG_SELF_SHADOWED: u32 = 2;
/// The instance's `albedo` overrides its mesh's materials.
pub const FLAG_ALBEDO_OVERRIDE: u32 = 4;
/// The instance's self-shadow FIVs include its back's (a two-sided surface).
pub const FLAG_SELF_BACK: u32 = 8;
/// The instance does not shadow itself (`self_shadows: false`): where it is the nearest caster
/// of a light's map, it reads the map's second layer (`light_shadow::ShadowMap`).
pub const FLAG_PAST_OWN_SHADOW: u32 = 16;

type Rows = [[f32; 4]; 3];

pub(super) fn rows(m: Mat3) -> Rows {
    let t = m.transpose();
    [t.x_axis, t.y_axis, t.z_axis].map(|r| [r.x, r.y, r.z, 0.0])
}

pub(super) fn affine_rows(a: &Affine3A) -> Rows {
    let m = Mat3::from(a.matrix3).transpose();
    let t = a.translation;
    [
        [m.x_axis.x, m.x_axis.y, m.x_axis.z, t.x],
        [m.y_axis.x, m.y_axis.y, m.y_axis.z, t.y],
        [m.z_axis.x, m.z_axis.y, m.z_axis.z, t.z],
    ]
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameUniforms {
    pub origin: [f32; 3],
    pub width: u32,
    pub forward: [f32; 3],
    pub height: u32,
    pub right: [f32; 3],
    pub tan_half_x: f32,
    pub up: [f32; 3],
    pub tan_half_y: f32,
    pub world_to_map: Rows,
    pub fiv_total: Rows,
    pub irradiance_n: u32,
    pub occluder_count: u32,
    pub partial_mode: u32,
    pub overlap_mode: u32,
    pub env_intensity: f32,
    pub near: f32,
    pub light_count: u32,
    /// [`crate::render::LightTerms::code`].
    pub terms: u32,
    /// 1 once the lights' shadow-map pyramids are built (`shadow_pyramid`): the shading pass
    /// may answer from them.
    pub shadow_pyramid: u32,
    /// `FivSettings::shadow_step`: the occluders' shadows shaded at block corners and blended
    /// between (1: every pixel shaded).
    pub shadow_step: u32,
    pub shadow_tolerance: f32,
    /// 1: the shading pass counts the points whose occluders it looks up (a frame whose
    /// statistics are read; the bench's timed frames leave it 0).
    pub count_shaded: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct InstanceRecord {
    pub model: Rows,
    pub normal_matrix: Rows,
    pub rotation: Rows,
    pub albedo: [f32; 3],
    pub flags: u32,
    pub self_offset: u32,
    pub base_vertex: u32,
    /// Where the back's self-shadow FIVs start (with [`FLAG_SELF_BACK`]).
    pub self_back_offset: u32,
    pub _pad: u32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct OccluderRecord {
    pub inverse_rotation: Rows,
    pub rotation: Rows,
    pub translation: [f32; 3],
    pub scale: f32,
    pub world_center: [f32; 3],
    pub world_radius: f32,
    pub grid: u32,
    pub instance: u32,
    /// Its reach (`PlacedGrid::reach`): the grid shells a lookup uses, and the world radius
    /// beyond which it casts nothing.
    pub reach_shells: u32,
    pub reach: f32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GridRecord {
    pub center: [f32; 3],
    pub radius: f32,
    pub n_theta: u32,
    pub n_phi: u32,
    pub n_rho: u32,
    pub spacing: u32,
    pub rho_min_factor: f32,
    pub rho_max_factor: f32,
    /// Where the grid's sample lines start in the grid data, in 16-byte units (`packing::pack_grid`).
    pub data_offset: u32,
    /// 1 when the lines carry the blocked radiance.
    pub with_mass: u32,
    /// 1 when the grid's values are f16 pairs (a line is then 6 words), 0 for f32 (12 words).
    pub half: u32,
    /// The radial index is `rho_scale · f(ρ) + rho_offset`, `f` the spacing's (`ρ`, `ln ρ`,
    /// `1/ρ`): worked out once per grid ([`IndexMap`](crate::bake::grid::IndexMap)), not per lookup.
    pub rho_scale: f32,
    pub rho_offset: f32,
    /// Where the occluder's support table starts in the grid data, in 16-byte units: the
    /// `SUPPORT_WORDS` f32s of `shading::support::SupportTable::packed`, after the sample lines.
    pub support_offset: u32,
}

/// A vertex as the G-buffer pass reads it.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    /// Linear vertex colour (white where the mesh has none).
    pub color: [f32; 3],
}

/// One material as the G-buffer pass reads it (a uniform buffer per material).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MaterialRecord {
    pub base_color: [f32; 3],
    /// 1 if the material samples its texture.
    pub textured: u32,
}

/// A material's GPU inputs: its record and, if textured, which of [`PackedScene::textures`] it
/// samples and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackedMaterial {
    pub record: MaterialRecord,
    pub texture: Option<(usize, crate::import::material::Sampler)>,
}

impl PartialEq for MaterialRecord {
    fn eq(&self, other: &Self) -> bool {
        bytemuck::bytes_of(self) == bytemuck::bytes_of(other)
    }
}

/// One indexed draw: a run of a mesh's triangles that share a material, its first vertex, the
/// instance drawn and the material (an index into [`PackedScene::materials`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Draw {
    pub first_index: u32,
    pub index_count: u32,
    pub base_vertex: i32,
    pub instance: u32,
    pub material: u32,
}

/// One extracted disc light and its shadow map's frame (shading::light_shadow::ShadowFrame).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct LightRecord {
    pub direction: [f32; 3],
    pub sin2: f32,
    pub radiance: [f32; 3],
    /// 0 when nothing casts shadows (the light is unshadowed).
    pub has_map: u32,
    pub to_light: [f32; 3],
    pub texel: f32,
    pub u: [f32; 3],
    pub near: f32,
    pub v: [f32; 3],
    pub range: f32,
    pub origin: [f32; 2],
    pub tan_radius: f32,
    pub bias: f32,
    pub size: u32,
    pub _pad: [u32; 3],
}

impl LightRecord {
    pub fn new(l: &crate::shading::light_shadow::ShadowedLight) -> LightRecord {
        let f = l.frame;
        let or_zero = |v: Option<Vec3>| v.unwrap_or(Vec3::ZERO).to_array();
        LightRecord {
            direction: l.light.direction.to_array(),
            sin2: l.light.sin2_radius(),
            radiance: l.light.radiance.to_array(),
            has_map: u32::from(f.is_some()),
            to_light: or_zero(f.map(|f| f.to_light)),
            texel: f.map_or(1.0, |f| f.texel),
            u: or_zero(f.map(|f| f.u)),
            near: f.map_or(0.0, |f| f.near),
            v: or_zero(f.map(|f| f.v)),
            range: f.map_or(1.0, |f| f.range),
            origin: f.map_or([0.0; 2], |f| f.origin.to_array()),
            tan_radius: f.map_or(0.0, |f| f.tan_radius),
            bias: f.map_or(0.0, |f| f.bias),
            size: f.map_or(1, |f| f.size),
            _pad: [0; 3],
        }
    }
}

/// Everything a FIV frame reads, packed for upload. Meshes and grids shared by several instances
/// appear once.
#[derive(Debug, Clone, Default)]
pub struct PackedScene {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    pub draws: Vec<Draw>,
    pub materials: Vec<PackedMaterial>,
    /// The textures materials sample (each with its mip chain), shared across instances: the
    /// mesh that holds one and its index there (not copied).
    pub textures: Vec<(std::sync::Arc<crate::import::Mesh>, usize)>,
    pub instances: Vec<InstanceRecord>,
    /// Per-vertex self-shadow FIVs, three `[r, g, b]` vectors (w unused) a vertex.
    pub self_fivs: Vec<[f32; 4]>,
    pub occluders: Vec<OccluderRecord>,
    pub grids: Vec<GridRecord>,
    /// Per grid, one line of 12 values a sample (`packing::pack_grid`). As 32-bit words: an f32 value
    /// each, or for `Storage::F16` grids two f16 values each (the cache's precision: half the
    /// bytes).
    pub grid_data: Vec<u32>,
    /// The irradiance cube map, `6 × n × n`, in [`crate::env::CubeMap`] order.
    pub irradiance: Vec<[f32; 4]>,
    pub irradiance_n: u32,
    /// The background map (RGBA, row 0 at the top).
    pub background: Vec<[f32; 4]>,
    pub background_size: (u32, u32),
    /// The extracted lights; their shadow maps are square, `shadow_size` texels a side.
    pub lights: Vec<LightRecord>,
    pub shadow_size: u32,
    /// The draws of shadow-casting instances (what the shadow maps rasterize).
    pub shadow_draws: Vec<Draw>,
    /// Whether some caster does not shadow itself, so the maps need their second layer.
    pub shadow_past_owner: bool,
    /// Each light's draws for that layer, where it exists: the casters that can shadow such
    /// a caster (`ShadowedLight::past_owner_casters`).
    pub shadow_past_draws: Vec<Vec<Draw>>,
}

/// Where a shadow map's pyramid levels lie in its layer of
/// `resources::ShadowTextures::pyramid`: as
/// `light_shadow::ShadowMap` builds its own, level `k` has blocks of `2^(k+1)` texels a side,
/// `⌈size / 2^(k+1)⌉` of them, down to one. The shader (`fiv_shade.wgsl`, `pyramid_level`)
/// works out the same offsets from the map's size.
#[derive(Debug, Clone, PartialEq)]
pub struct PyramidLevels {
    /// Per level: blocks a side and the first block's index in the layer.
    pub levels: Vec<(u32, u32)>,
    pub layer_len: u32,
}

impl PyramidLevels {
    pub fn new(size: u32) -> PyramidLevels {
        let (mut levels, mut side, mut offset) = (Vec::new(), size, 0);
        while side > 1 {
            side = side.div_ceil(2);
            levels.push((side, offset));
            offset += side * side;
        }
        PyramidLevels {
            levels,
            layer_len: offset,
        }
    }
}

/// Near plane of the reversed infinite projection: far below any scene feature in front of
/// the camera, so nothing the CPU's rays see is clipped.
pub fn near_plane(scene_extent: f32) -> f32 {
    (scene_extent * 1e-5).max(1e-6)
}

/// The frame uniforms that depend on the scene only (camera fields left zero).
pub fn scene_uniforms(r: &FivRenderer<'_>, occluder_count: u32) -> FrameUniforms {
    let world_to_map = Mat3::from_quat(r.env.placement.to_world().inverse());
    let fiv = r.env.fiv_total.0;
    FrameUniforms {
        world_to_map: rows(world_to_map),
        fiv_total: fiv.map(|c: Vec3| [c.x, c.y, c.z, 0.0]),
        irradiance_n: r.env.irradiance.n as u32,
        occluder_count,
        partial_mode: match r.settings.partial {
            PartialMode::RawDot => 0,
            PartialMode::CapClip => 1,
            PartialMode::CapFit => 2,
        },
        overlap_mode: match r.settings.overlap {
            OverlapMode::None => 0,
            OverlapMode::CapOverlap => 1,
            OverlapMode::Multiplicative => 2,
        },
        env_intensity: r.env.placement.intensity,
        near: near_plane(r.geometry.extent),
        light_count: r.lights.len() as u32,
        terms: r.terms.code(),
        shadow_step: gpu_shadow_step(r.settings.shadow_step),
        shadow_tolerance: r.settings.shadow_tolerance,
        ..FrameUniforms::zeroed()
    }
}

impl FrameUniforms {
    /// These uniforms seen through `camera`.
    pub fn with_camera(self, camera: &Camera) -> FrameUniforms {
        FrameUniforms {
            origin: camera.origin.to_array(),
            width: camera.width as u32,
            forward: camera.forward.to_array(),
            height: camera.height as u32,
            right: camera.right.to_array(),
            tan_half_x: camera.tan_half_x,
            up: camera.up.to_array(),
            tan_half_y: camera.tan_half_y,
            ..self
        }
    }
}

/// Rotation rows as the shader applies them (for tests).
pub fn apply_rows(m: &Rows, v: Vec3) -> Vec3 {
    let r = |i: usize| Vec3::new(m[i][0], m[i][1], m[i][2]).dot(v);
    Vec3::new(r(0), r(1), r(2))
}

/// The GPU's largest block, in pixels. It does not cut a failing block in four as the CPU twin
/// does, so a larger block mostly fails: at `shadow_step` 16 the test scene of
/// `tests/gpu_render.rs` blended no pixel.
pub const MAX_GPU_STEP: u32 = 4;

/// The GPU's block step for a scene's `fiv.shadow_step`.
pub fn gpu_shadow_step(step: u32) -> u32 {
    step.clamp(1, MAX_GPU_STEP)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shaders;
    use glam::Quat;

    /// The sample lines the shader reads (`grid_line`): 12 values a sample, the weight where
    /// the grid has no blocked radiance and the sign of the last value where it has, the f16
    /// lines half the words, and each grid on a 16-byte boundary.
    #[test]
    fn host_structs_match_the_shader_layout() {
        let m = crate::render::gpu::constants::compile(shaders::SHADE)
            .unwrap()
            .module;
        use std::mem::size_of;
        let frame = crate::host_fields!(FrameUniforms: origin, width, forward, height, right,
            tan_half_x, up, tan_half_y, world_to_map, fiv_total, irradiance_n, occluder_count,
            partial_mode, overlap_mode, env_intensity, near, light_count, terms, shadow_pyramid,
            shadow_step, shadow_tolerance, count_shaded);
        let light = crate::host_fields!(LightRecord: direction, sin2, radiance, has_map, to_light,
            texel, u, near, v, range, origin, tan_radius, bias, size);
        let instance = crate::host_fields!(InstanceRecord: model, normal_matrix, rotation, albedo,
            flags, self_offset, base_vertex, self_back_offset);
        let occluder = crate::host_fields!(OccluderRecord: inverse_rotation, rotation, translation,
            scale, world_center, world_radius, grid, instance, reach_shells, reach);
        let grid = crate::host_fields!(GridRecord: center, radius, n_theta, n_phi, n_rho, spacing,
            rho_min_factor, rho_max_factor, data_offset, with_mass, half, rho_scale, rho_offset,
            support_offset);
        for (name, host, size) in [
            ("Frame", &frame[..], size_of::<FrameUniforms>()),
            ("Instance", &instance[..], size_of::<InstanceRecord>()),
            ("Occluder", &occluder[..], size_of::<OccluderRecord>()),
            ("Grid", &grid[..], size_of::<GridRecord>()),
            ("Light", &light[..], size_of::<LightRecord>()),
        ] {
            shaders::check_mirror(&m, name, host, size).unwrap();
        }
    }

    /// The shader reads the support table as `shading::support` lays it out.
    #[test]
    fn the_shaders_support_constants_are_the_hosts() {
        use crate::shading::support::{CONTACT_SLACK, SUPPORT_FACE_STEPS};
        use naga::Literal;
        let m = crate::render::gpu::constants::compile(shaders::SHADE)
            .unwrap()
            .module;
        let steps = SUPPORT_FACE_STEPS as u32;
        assert_eq!(
            shaders::constant(&m, "SUPPORT_STEPS"),
            Some(Literal::U32(steps))
        );
        assert_eq!(
            shaders::constant(&m, "SUPPORT_SIDE"),
            Some(Literal::U32(steps + 1))
        );
        assert_eq!(
            shaders::constant(&m, "CONTACT_SLACK"),
            Some(Literal::F32(CONTACT_SLACK))
        );
    }

    /// The shader blends the occluders' shadows by the CPU twin's rules.
    #[test]
    fn the_shaders_blend_constants_are_the_cpu_twins() {
        use crate::render::cpu::shadow_tiles::{BOX_SLACK, NORMAL_COS, SIZE_PER_GAP};
        use naga::Literal;
        let m = crate::render::gpu::constants::compile(shaders::SHADE)
            .unwrap()
            .module;
        for (name, value) in [
            ("NORMAL_COS", NORMAL_COS),
            ("BOX_SLACK", BOX_SLACK),
            ("SIZE_PER_GAP", SIZE_PER_GAP),
        ] {
            assert_eq!(
                shaders::constant(&m, name),
                Some(Literal::F32(value)),
                "{name}"
            );
        }
    }

    #[test]
    fn rows_apply_the_matrix() {
        let q = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(-0.3);
        let v = Vec3::new(0.3, -1.2, 2.0);
        assert!(apply_rows(&rows(Mat3::from_quat(q)), v).abs_diff_eq(q * v, 1e-6));
        let a = Affine3A::from_scale_rotation_translation(Vec3::new(2.0, 1.0, 3.0), q, Vec3::X);
        let r = affine_rows(&a);
        let p = Vec3::new(r[0][0], r[0][1], r[0][2]).dot(v) + r[0][3];
        assert!((p - a.transform_point3(v).x).abs() < 1e-5);
    }
}

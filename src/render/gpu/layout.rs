//! Host mirrors of the WGSL structs in `shaders/fiv_common.wgsl`, and the packing of a scene's
//! plain data into them. No GPU types here: what the GPU will see can be checked on any machine
//! (sizes against naga's layout in the tests below).

use bytemuck::{Pod, Zeroable};
use glam::{Affine3A, Mat3, Vec3};

use crate::bake::grid::IndexMap;
use crate::bake::FivGrid;
use crate::render::cpu::FivRenderer;
use crate::render::Camera;
use crate::scene::{OverlapMode, PartialMode, RadialSpacing};
use crate::shading::support::SupportTable;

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

fn rows(m: Mat3) -> Rows {
    let t = m.transpose();
    [t.x_axis, t.y_axis, t.z_axis].map(|r| [r.x, r.y, r.z, 0.0])
}

fn affine_rows(a: &Affine3A) -> Rows {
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
    /// Where the grid's sample lines start in the grid data, in 16-byte units ([`pack_grid`]).
    pub data_offset: u32,
    /// 1 when the lines carry the blocked radiance.
    pub with_mass: u32,
    /// 1 when the grid's values are f16 pairs (a line is then 6 words), 0 for f32 (12 words).
    pub half: u32,
    /// The radial index is `rho_scale · f(ρ) + rho_offset`, `f` the spacing's (`ρ`, `ln ρ`,
    /// `1/ρ`): worked out once per grid ([`IndexMap`]), not per lookup.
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
    /// Per grid, one line of 12 values a sample ([`pack_grid`]). As 32-bit words: an f32 value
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

fn spacing_code(s: RadialSpacing) -> u32 {
    match s {
        RadialSpacing::Linear => 0,
        RadialSpacing::Geometric => 1,
        RadialSpacing::InverseDistance => 2,
    }
}

/// Appends `values` to `data` as f32 words, or as f16 pairs.
fn append_values(data: &mut Vec<u32>, values: &[f32], half: bool) {
    if !half {
        data.extend(values.iter().map(|v| v.to_bits()));
        return;
    }
    data.extend(values.chunks(2).map(|pair| {
        let lo = half::f16::from_f32(pair[0]).to_bits() as u32;
        let hi = pair
            .get(1)
            .map_or(0, |&v| half::f16::from_f32(v).to_bits() as u32);
        lo | (hi << 16)
    }));
}

/// Appends `grid`'s samples to `data` as the shader reads them, one line of 12 values a sample:
/// the FIV's 9, then the blocked radiance's 3 where the grid has it, else the sample's weight
/// (1, or 0 where invalid) and two zeros. A corner of a lookup is then three 16-byte loads
/// (f32; two in f16, where two lines share three) instead of a scalar load a value and a
/// validity bit, the loads a CPU driver's SIMD lanes pay most for. Invalid samples are zeros;
/// with the blocked radiance their last value is −0.0, whose sign bit is the flag (the blocked
/// radiance is never negative, and a valid sample's zero is stored as +0.0). The grid starts
/// and ends on a 16-byte boundary.
fn pack_grid(
    grid: &FivGrid,
    support: &SupportTable,
    half: bool,
    data: &mut Vec<u32>,
) -> GridRecord {
    let spec = &grid.spec;
    let (rho_scale, rho_offset) = IndexMap::new(spec, grid.radius).radial_map();
    let line = |s: usize| -> [f32; 12] {
        let mut line = [0.0; 12];
        if !grid.valid[s] {
            if spec.with_mass {
                line[11] = -0.0;
            }
            return line;
        }
        line[..9].copy_from_slice(&grid.data[s].to_array());
        if spec.with_mass {
            for (l, m) in line[9..].iter_mut().zip(grid.mass[s].to_array()) {
                *l = if m > 0.0 { m } else { 0.0 };
            }
        } else {
            line[9] = 1.0;
        }
        line
    };
    let values: Vec<f32> = (0..grid.valid.len()).flat_map(line).collect();
    data.resize(data.len().next_multiple_of(4), 0);
    let first = data.len() as u32 / 4;
    append_values(data, &values, half);
    data.resize(data.len().next_multiple_of(4), 0);
    // In f32 whatever the grid's storage: 2 KiB a grid, and the ground's normal (an axis, a
    // sample) reads the exact reach, as on the CPU.
    let support_offset = data.len() as u32 / 4;
    append_values(data, &support.packed(), false);
    data.resize(data.len().next_multiple_of(4), 0);
    GridRecord {
        center: grid.center.to_array(),
        radius: grid.radius,
        n_theta: spec.size.theta,
        n_phi: spec.size.phi,
        n_rho: spec.size.rho,
        spacing: spacing_code(spec.spacing),
        rho_min_factor: spec.rho_min_factor,
        rho_max_factor: spec.rho_max_factor,
        data_offset: first,
        with_mass: u32::from(spec.with_mass),
        half: u32::from(half),
        rho_scale,
        rho_offset,
        support_offset,
    }
}

impl PackedScene {
    /// Packs the CPU renderer's inputs: the same scene, grids and settings, so the two paths
    /// cannot drift apart.
    pub fn from_renderer(r: &FivRenderer<'_>) -> PackedScene {
        let mut p = PackedScene::default();
        // Meshes by identity: instances of one mesh share vertices, indices and materials.
        let mut meshes: Vec<(*const crate::import::Mesh, u32, i32, u32)> = Vec::new();
        let mut self_sets: Vec<(*const Vec<crate::env::Fiv>, u32)> = Vec::new();
        for (k, inst) in r.geometry.instances.iter().enumerate() {
            let key = std::sync::Arc::as_ptr(&inst.mesh);
            let (first_index, base_vertex, first_material) =
                match meshes.iter().find(|m| m.0 == key) {
                    Some(&(_, f, b, m)) => (f, b, m),
                    None => {
                        let entry = (
                            p.indices.len() as u32,
                            p.vertices.len() as i32,
                            p.materials.len() as u32,
                        );
                        p.pack_mesh(&inst.mesh);
                        meshes.push((key, entry.0, entry.1, entry.2));
                        entry
                    }
                };
            let self_offset = match &r.self_fivs[k] {
                Some(set) => {
                    let key = std::sync::Arc::as_ptr(set);
                    match self_sets.iter().find(|s| s.0 == key) {
                        Some(&(_, off)) => off,
                        None => {
                            let off = p.self_fivs.len() as u32;
                            for f in set.iter() {
                                p.self_fivs.extend(f.0.map(|c| [c.x, c.y, c.z, 0.0]));
                            }
                            self_sets.push((key, off));
                            off
                        }
                    }
                }
                None => 0,
            };
            let (_, rotation, _) = inst.transform.to_scale_rotation_translation();
            let vertices = inst.mesh.positions.len();
            let with_back = r.self_fivs[k]
                .as_ref()
                .is_some_and(|f| f.len() == 2 * vertices);
            let flags = u32::from(inst.two_sided) * FLAG_TWO_SIDED
                + u32::from(r.self_fivs[k].is_some()) * FLAG_SELF_SHADOWED
                + u32::from(inst.albedo.is_some()) * FLAG_ALBEDO_OVERRIDE
                + u32::from(with_back) * FLAG_SELF_BACK
                + u32::from(!inst.self_shadows) * FLAG_PAST_OWN_SHADOW;
            p.instances.push(InstanceRecord {
                model: affine_rows(&inst.transform),
                normal_matrix: rows(Mat3::from(inst.transform.matrix3).inverse().transpose()),
                rotation: rows(Mat3::from_quat(rotation)),
                albedo: inst.albedo.unwrap_or(Vec3::ZERO).to_array(),
                flags,
                self_offset,
                base_vertex: base_vertex as u32,
                self_back_offset: self_offset + 3 * vertices as u32,
                _pad: 0,
            });
            // One draw per run of triangles sharing a material (Mesh sorts them so).
            let materials = &inst.mesh.triangle_materials;
            let mut start = 0;
            while start < materials.len() {
                let m = materials[start];
                let end = start + materials[start..].iter().take_while(|&&x| x == m).count();
                p.draws.push(Draw {
                    first_index: first_index + 3 * start as u32,
                    index_count: 3 * (end - start) as u32,
                    base_vertex,
                    instance: k as u32,
                    material: first_material + m,
                });
                start = end;
            }
        }
        let mut grids: Vec<*const FivGrid> = Vec::new();
        // F16 grids were rounded to half precision in the cache: packing them as halves loses
        // nothing and halves their device memory.
        let half = r.settings.storage == crate::scene::Storage::F16;
        for g in &r.grids {
            let key = std::sync::Arc::as_ptr(&g.grid);
            let index = match grids.iter().position(|&k| k == key) {
                Some(i) => i,
                None => {
                    p.grids
                        .push(pack_grid(&g.grid, &g.support, half, &mut p.grid_data));
                    grids.push(key);
                    grids.len() - 1
                }
            };
            p.occluders.push(OccluderRecord {
                inverse_rotation: rows(Mat3::from_quat(g.rotation.inverse())),
                rotation: rows(Mat3::from_quat(g.rotation)),
                translation: g.translation.to_array(),
                scale: g.scale,
                world_center: g.world_center().to_array(),
                world_radius: g.world_radius(),
                grid: index as u32,
                instance: g.instance as u32,
                reach_shells: g.reach.shells as u32,
                reach: g.world_reach(),
            });
        }
        let irr = &r.env.irradiance;
        p.irradiance = irr.texels.iter().map(|t| [t.x, t.y, t.z, 0.0]).collect();
        p.irradiance_n = irr.n as u32;
        let bg = &r.env.background;
        p.background = bg.texels.iter().map(|t| [t.x, t.y, t.z, 1.0]).collect();
        p.background_size = (bg.width as u32, bg.height as u32);
        p.lights = r.lights.iter().map(LightRecord::new).collect();
        p.shadow_size = r
            .lights
            .iter()
            .filter_map(|l| l.frame.map(|f| f.size))
            .max()
            .unwrap_or(1);
        p.shadow_draws = p
            .draws
            .iter()
            .filter(|d| r.geometry.instances[d.instance as usize].casts_shadows)
            .copied()
            .collect();
        p.shadow_past_owner =
            (r.geometry.instances.iter()).any(|i| i.casts_shadows && !i.self_shadows);
        if p.shadow_past_owner {
            p.shadow_past_draws = (r.lights.iter())
                .map(|l| {
                    let casters = &l.past_owner_casters;
                    (p.shadow_draws.iter())
                        .filter(|d| casters.binary_search(&(d.instance as usize)).is_ok())
                        .copied()
                        .collect()
                })
                .collect();
        }
        p
    }

    /// Appends a mesh's vertices, indices, materials and textures.
    fn pack_mesh(&mut self, mesh: &std::sync::Arc<crate::import::Mesh>) {
        let n = mesh.positions.len();
        self.vertices.extend((0..n).map(|v| Vertex {
            position: mesh.positions[v].to_array(),
            normal: mesh.normals[v].to_array(),
            uv: mesh.uvs.get(v).map_or([0.0; 2], |uv| uv.to_array()),
            color: mesh.colors.get(v).map_or([1.0; 3], |c| c.to_array()),
        }));
        self.indices.extend(mesh.triangles.iter().flatten());
        let first_texture = self.textures.len();
        self.textures
            .extend((0..mesh.textures.len()).map(|t| (mesh.clone(), t)));
        for m in &mesh.materials {
            // Without UVs a texture cannot be placed: the CPU samples none either.
            let texture = m.texture.filter(|_| !mesh.uvs.is_empty());
            self.materials.push(PackedMaterial {
                record: MaterialRecord {
                    base_color: m.base_color.to_array(),
                    textured: u32::from(texture.is_some()),
                },
                texture: texture.map(|b| (first_texture + b.texture, b.sampler)),
            });
        }
    }

    /// The `i`-th texture to upload.
    pub fn texture(&self, i: usize) -> &crate::import::Texture {
        let (mesh, t) = &self.textures[i];
        &mesh.textures[*t]
    }

    /// Bytes the frame's buffers and textures take on the device (G-buffer and image excluded).
    pub fn device_bytes(&self) -> u64 {
        fn bytes<T>(v: &[T]) -> u64 {
            std::mem::size_of_val(v) as u64
        }
        bytes(&self.vertices)
            + bytes(&self.indices)
            + bytes(&self.instances)
            + bytes(&self.self_fivs)
            + bytes(&self.occluders)
            + bytes(&self.grids)
            + bytes(&self.grid_data)
            + bytes(&self.irradiance)
            + bytes(&self.background)
            + bytes(&self.lights)
            // Each light's Rg32Float map (depth, owner), its R32Float second layer where some
            // caster does not shadow itself, and one shared depth buffer to rasterize them.
            + (self.lights.len() as u64 * (8 + 4 * u64::from(self.shadow_past_owner)) + 4)
                * (self.shadow_size as u64).pow(2)
            // Their min/max pyramids, 8 bytes a block.
            + self.lights.len() as u64
                * 8
                * u64::from(PyramidLevels::new(self.shadow_size).layer_len)
            // Uploaded as half floats: 8 bytes a texel.
            + (0..self.textures.len())
                .map(|i| 2 * self.texture(i).memory_bytes() as u64)
                .sum::<u64>()
    }
}

/// Where a shadow map's pyramid levels lie in its layer of
/// [`ShadowTextures::pyramid`](super::resources::ShadowTextures::pyramid): as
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
        shadow_step: super::shade_pass::gpu_shadow_step(r.settings.shadow_step),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shaders;
    use crate::shading::support::SUPPORT_WORDS;
    use glam::Quat;

    /// The sample lines the shader reads (`grid_line`): 12 values a sample, the weight where
    /// the grid has no blocked radiance and the sign of the last value where it has, the f16
    /// lines half the words, and each grid on a 16-byte boundary.
    #[test]
    fn grid_lines_carry_values_and_validity() {
        use crate::bake::GridSpec;
        use crate::env::Fiv;
        use crate::scene::GridSize;
        let size = GridSize {
            theta: 3,
            phi: 3,
            rho: 1,
        };
        let grid = |with_mass: bool| {
            let spec = GridSpec::new(size, RadialSpacing::Linear).with_mass(with_mass);
            let n = spec.samples();
            FivGrid {
                spec,
                center: Vec3::ZERO,
                radius: 1.0,
                data: (0..n)
                    .map(|s| Fiv([Vec3::splat(s as f32 + 1.0), Vec3::ONE, Vec3::ONE]))
                    .collect(),
                // Sample 1 is invalid; sample 2's blocked radiance has a −0.0 in it.
                valid: (0..n).map(|s| s != 1).collect(),
                mass: if with_mass {
                    (0..n)
                        .map(|s| Vec3::new(0.5, 0.25, if s == 2 { -0.0 } else { 2.0 }))
                        .collect()
                } else {
                    Vec::new()
                },
            }
        };
        let word = |data: &[u32], k: usize| f32::from_bits(data[k]);
        let support = SupportTable::new(&[Vec3::new(0.5, -0.25, 2.0)]);
        for with_mass in [true, false] {
            let mut data = vec![7u32]; // a word before: the grid starts on the next vec4
            let record = pack_grid(&grid(with_mass), &support, false, &mut data);
            assert_eq!(record.data_offset, 1);
            // The support table after the lines, from the next vec4, in f32.
            let first = 4 + 9 * 12;
            assert_eq!(record.support_offset as usize, first / 4);
            let table = &data[first..];
            assert_eq!(table.len(), SUPPORT_WORDS.next_multiple_of(4));
            for (w, v) in table.iter().zip(&support.packed()) {
                assert_eq!(f32::from_bits(*w), *v);
            }
            let data = &data[..first];
            let line = |s: usize| &data[4 + 12 * s..4 + 12 * (s + 1)];
            assert_eq!(word(line(0), 0), 1.0);
            assert_eq!(word(line(3), 2), 4.0);
            assert!(line(1)[..11].iter().all(|&w| w == 0), "invalid: zeros");
            if with_mass {
                assert_eq!(word(line(0), 9), 0.5);
                assert_eq!(line(1)[11], 0x8000_0000, "invalid: −0.0 last");
                assert_eq!(line(2)[11], 0, "a valid zero is +0.0");
            } else {
                assert_eq!(word(line(0), 9), 1.0, "weight");
                assert_eq!(word(line(1), 9), 0.0);
            }
            let mut halves = Vec::new();
            let record = pack_grid(&grid(with_mass), &support, true, &mut halves);
            let lines = (9 * 6usize).next_multiple_of(4);
            assert_eq!(record.support_offset as usize * 4, lines);
            assert_eq!(halves.len(), lines + SUPPORT_WORDS.next_multiple_of(4));
            // Sample 1 starts at word 6: its last half (−0.0 where the grid has the blocked
            // radiance) is the top of word 11.
            let sign = halves[11] >> 31;
            assert_eq!(sign, u32::from(with_mass));
        }
    }

    #[test]
    fn host_structs_match_the_shader_layout() {
        let m = shaders::compile_builtin(shaders::SHADE).unwrap().module;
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
        let m = shaders::compile_builtin(shaders::SHADE).unwrap().module;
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
        let m = shaders::compile_builtin(shaders::SHADE).unwrap().module;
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

//! A scene's plain data packed into the host mirrors of [`super::layout`]: the CPU renderer's
//! inputs (instances, meshes, materials, grids, self-shadow FIVs, maps, lights) laid out as the
//! shaders read them, so the two paths cannot drift apart.

use bytemuck::Zeroable;
use glam::{Mat3, Vec3};

use crate::bake::grid::IndexMap;
use crate::bake::FivGrid;
use crate::render::cpu::FivRenderer;
use crate::scene::RadialSpacing;
use crate::shading::support::SupportTable;

use super::layout::*;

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

/// The parts of an instance's record its placement decides.
pub fn place_instance(record: &mut InstanceRecord, inst: &crate::raycast::Instance) {
    let (_, rotation, _) = inst.transform.to_scale_rotation_translation();
    record.model = affine_rows(&inst.transform);
    record.normal_matrix = rows(Mat3::from(inst.transform.matrix3).inverse().transpose());
    record.rotation = rows(Mat3::from_quat(rotation));
}

/// A placed grid's record; `grid` is where its grid is packed.
pub fn occluder_record(g: &crate::render::cpu::PlacedGrid, grid: u32) -> OccluderRecord {
    OccluderRecord {
        inverse_rotation: rows(Mat3::from_quat(g.rotation.inverse())),
        rotation: rows(Mat3::from_quat(g.rotation)),
        translation: g.translation.to_array(),
        scale: g.scale,
        world_center: g.world_center().to_array(),
        world_radius: g.world_radius(),
        grid,
        instance: g.instance as u32,
        reach_shells: g.reach.shells as u32,
        reach: g.world_reach(),
    }
}

/// The side of the lights' shadow maps: the largest any light's frame asks for (1 without).
pub fn shadow_size(lights: &[crate::shading::light_shadow::ShadowedLight]) -> u32 {
    (lights.iter())
        .filter_map(|l| l.frame.map(|f| f.size))
        .max()
        .unwrap_or(1)
}

/// Per light, the draws of the casters that can shadow a caster that does not shadow itself
/// (`ShadowedLight::past_owner_casters`).
pub fn past_owner_draws(
    shadow_draws: &[Draw],
    lights: &[crate::shading::light_shadow::ShadowedLight],
) -> Vec<Vec<Draw>> {
    lights
        .iter()
        .map(|l| {
            let casters = &l.past_owner_casters;
            (shadow_draws.iter())
                .filter(|d| casters.binary_search(&(d.instance as usize)).is_ok())
                .copied()
                .collect()
        })
        .collect()
}

/// The self-shadow FIVs of `r`'s instances, each set once however many instances share it,
/// and per instance where its set starts (0 for none).
pub fn pack_self_fivs(r: &FivRenderer<'_>) -> (Vec<[f32; 4]>, Vec<u32>) {
    let mut packed = Vec::new();
    let mut sets: Vec<(*const Vec<crate::env::Fiv>, u32)> = Vec::new();
    let offsets = (r.self_fivs.iter())
        .map(|set| {
            let Some(set) = set else { return 0 };
            let key = std::sync::Arc::as_ptr(set);
            if let Some(&(_, off)) = sets.iter().find(|s| s.0 == key) {
                return off;
            }
            let off = packed.len() as u32;
            for f in set.iter() {
                packed.extend(f.0.map(|c| [c.x, c.y, c.z, 0.0]));
            }
            sets.push((key, off));
            off
        })
        .collect();
    (packed, offsets)
}

/// The grids of `r`'s occluders, each once however many occluders share it: their records,
/// their samples, and per occluder which grid it reads.
pub fn pack_grids(r: &FivRenderer<'_>) -> (Vec<GridRecord>, Vec<u32>, Vec<u32>) {
    let (mut records, mut data) = (Vec::new(), Vec::new());
    let mut grids: Vec<*const FivGrid> = Vec::new();
    // F16 grids were rounded to half precision in the cache: packing them as halves loses
    // nothing and halves their device memory.
    let half = r.settings.storage == crate::scene::Storage::F16;
    let indices = (r.grids.iter())
        .map(|g| {
            let key = std::sync::Arc::as_ptr(&g.grid);
            let index = grids.iter().position(|&k| k == key).unwrap_or_else(|| {
                records.push(pack_grid(&g.grid, &g.support, half, &mut data));
                grids.push(key);
                grids.len() - 1
            });
            index as u32
        })
        .collect();
    (records, data, indices)
}

impl PackedScene {
    /// Packs the CPU renderer's inputs: the same scene, grids and settings, so the two paths
    /// cannot drift apart.
    pub fn from_renderer(r: &FivRenderer<'_>) -> PackedScene {
        let mut p = PackedScene::default();
        // Meshes by identity: instances of one mesh share vertices, indices and materials.
        let mut meshes: Vec<(*const crate::import::Mesh, u32, i32, u32)> = Vec::new();
        let (self_fivs, self_offsets) = pack_self_fivs(r);
        p.self_fivs = self_fivs;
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
            let self_offset = self_offsets[k];
            let vertices = inst.mesh.positions.len();
            let with_back = r.self_fivs[k]
                .as_ref()
                .is_some_and(|f| f.len() == 2 * vertices);
            let flags = u32::from(inst.two_sided) * FLAG_TWO_SIDED
                + u32::from(r.self_fivs[k].is_some()) * FLAG_SELF_SHADOWED
                + u32::from(inst.albedo.is_some()) * FLAG_ALBEDO_OVERRIDE
                + u32::from(with_back) * FLAG_SELF_BACK
                + u32::from(!inst.self_shadows) * FLAG_PAST_OWN_SHADOW;
            let mut record = InstanceRecord {
                albedo: inst.albedo.unwrap_or(Vec3::ZERO).to_array(),
                flags,
                self_offset,
                base_vertex: base_vertex as u32,
                self_back_offset: self_offset + 3 * vertices as u32,
                ..InstanceRecord::zeroed()
            };
            place_instance(&mut record, inst);
            p.instances.push(record);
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
        let (grids, grid_data, indices) = pack_grids(r);
        (p.grids, p.grid_data) = (grids, grid_data);
        p.occluders = (r.grids.iter().zip(indices))
            .map(|(g, index)| occluder_record(g, index))
            .collect();
        let irr = &r.env.irradiance;
        p.irradiance = irr.texels.iter().map(|t| [t.x, t.y, t.z, 0.0]).collect();
        p.irradiance_n = irr.n as u32;
        pack_ground_sky(r.env.ground.as_deref(), &mut p.irradiance);
        let bg = &r.env.background;
        p.background = bg.texels.iter().map(|t| [t.x, t.y, t.z, 1.0]).collect();
        p.background_size = (bg.width as u32, bg.height as u32);
        p.lights = r.lights.iter().map(LightRecord::new).collect();
        p.shadow_size = shadow_size(&r.lights);
        p.shadow_draws = p
            .draws
            .iter()
            .filter(|d| r.geometry.instances[d.instance as usize].casts_light_shadows())
            .copied()
            .collect();
        p.shadow_past_owner =
            (r.geometry.instances.iter()).any(|i| i.casts_light_shadows() && !i.self_shadows);
        if p.shadow_past_owner {
            p.shadow_past_draws = past_owner_draws(&p.shadow_draws, &r.lights);
        }
        p
    }

    /// Appends a mesh's vertices, indices, materials and textures.
    fn pack_mesh(&mut self, mesh: &std::sync::Arc<crate::import::Mesh>) {
        self.vertices.extend(vertex_records(mesh));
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

/// The sky past the ground's edge (`env::ground`), after the irradiance cube's texels: a header
/// `(sectors, levels, outline corners, height)` (all 0 without a ground), the outline's corners
/// `(x, z, 0, 0)`, then per sector and level the cumulative band, one vec4 a colour channel.
/// The counts travel with the data, so the shader (`ground_band` in fiv_gbuffer.wgsl) has no
/// copy of them.
fn pack_ground_sky(ground: Option<&crate::env::ground::GroundSky>, out: &mut Vec<[f32; 4]>) {
    use crate::env::ground::{BINS, LEVELS};
    let Some(g) = ground else {
        out.push([0.0; 4]);
        return;
    };
    out.push([BINS as f32, LEVELS as f32, g.outline.len() as f32, g.height]);
    out.extend(g.outline.iter().map(|c| [c.x, c.y, 0.0, 0.0]));
    for fiv in &g.table {
        out.extend(fiv.0.iter().map(|v| [v.x, v.y, v.z, 0.0]));
    }
}

/// A mesh's vertices as the G-buffer and shadow passes read them.
pub(super) fn vertex_records(mesh: &crate::import::Mesh) -> impl Iterator<Item = Vertex> + '_ {
    (0..mesh.positions.len()).map(|v| Vertex {
        position: mesh.positions[v].to_array(),
        normal: mesh.normals[v].to_array(),
        uv: mesh.uvs.get(v).map_or([0.0; 2], |uv| uv.to_array()),
        color: mesh.colors.get(v).map_or([1.0; 3], |c| c.to_array()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::support::SUPPORT_WORDS;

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
}

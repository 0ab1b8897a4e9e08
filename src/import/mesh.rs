//! The plain triangle mesh every importer produces, and the checks every mesh passes.
//!
//! Invariants of a [`Mesh`] returned by [`Mesh::new`]: at least one triangle, every position
//! finite, every index in range, no degenerate (zero-area) triangle, one unit normal per vertex.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use super::material::{Material, MaterialReport, Texture};
use super::ImportError;

/// The largest coordinate magnitude accepted, in a file and in the placed scene: squared
/// distances and areas of coordinates this size still fit an f32 many times over, and no real
/// scene needs more (1e8 m is a quarter of the way to the Moon).
pub const MAX_COORDINATE: f32 = 1e8;

/// A triangle mesh in the file's own space (node transforms of a glTF already applied).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    /// Unit vertex normals: the file's, or area-weighted smooth normals where it has none.
    pub normals: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates, one per vertex (glTF's convention: v = 0 is the image's top row), or
    /// empty when no material is textured.
    pub uvs: Vec<Vec2>,
    /// Linear vertex colours, one per vertex, or empty (white).
    pub colors: Vec<Vec3>,
    /// Per triangle, its index into `materials`; triangles are sorted by it, so each material
    /// is one contiguous run (one GPU draw).
    pub triangle_materials: Vec<u32>,
    /// At least one ([`Material::default_grey`] when the file has none).
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub stats: MeshStats,
    /// Every file read to build the mesh (a glTF's `.bin` buffers, textures and `.mtl` files
    /// included): what a watch follows and what images depend on. Bakes depend on the geometry
    /// only ([`Mesh::geometry_hash`]).
    pub source_files: Vec<PathBuf>,
}

/// What the import did to the file's data, so the user can be told.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MeshStats {
    pub degenerate_dropped: usize,
    /// Triangles that repeat an earlier one's corner positions in the same winding.
    pub duplicates_merged: usize,
    /// Vertices in the file that no triangle uses (an OBJ reader drops them).
    pub unreferenced_vertices: usize,
    /// Vertices whose normal was computed (absent, zero or non-finite in the file).
    pub normals_computed: usize,
    /// Vertices added by splitting the file's vertices on creases of the computed normals.
    pub crease_splits: usize,
    /// Non-fatal remarks (skipped primitives, ignored material inputs and the like).
    pub warnings: Vec<String>,
    /// Which material inputs were used and which left out, once per mesh.
    pub materials: Option<String>,
}

/// Raw mesh data as a format reader hands it over, before validation.
#[derive(Debug, Default)]
pub struct RawMesh {
    pub positions: Vec<Vec3>,
    /// Either empty or one per position.
    pub normals: Vec<Vec3>,
    pub indices: Vec<u32>,
    /// Set by a reader when some part of the file had no normals, so none are kept.
    pub normals_incomplete: bool,
    /// Vertices the file holds but the reader dropped because no face uses them.
    pub unreferenced_vertices: usize,
    pub warnings: Vec<String>,
    pub source_files: Vec<PathBuf>,
    /// Either empty or one per position (a reader pads vertices of untextured parts with 0).
    pub uvs: Vec<Vec2>,
    /// Either empty or one per position (padded with white).
    pub colors: Vec<Vec3>,
    /// Either empty (all material 0) or one per triangle of `indices`.
    pub triangle_materials: Vec<u32>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub material_report: MaterialReport,
    /// Files the mesh names (textures) that do not exist: `(as written, resolved)`.
    pub missing_files: Vec<(String, PathBuf)>,
    /// Where the file has no normals at all: the crease angle (degrees) of the normals computed
    /// in their place (`import::normals`); `None` computes smooth normals (USD, as Hydra does).
    pub crease_deg: Option<f32>,
}

impl RawMesh {
    /// A mesh with no geometry yet and this one's materials, textures and files (a reader
    /// filling several meshes from one file's materials).
    pub fn with_materials_of(&self) -> RawMesh {
        RawMesh {
            source_files: self.source_files.clone(),
            materials: self.materials.clone(),
            textures: self.textures.clone(),
            material_report: self.material_report.clone(),
            missing_files: self.missing_files.clone(),
            ..Default::default()
        }
    }

    /// Appends texture coordinates for the vertices from `first` on, padding earlier vertices.
    pub fn push_uvs(&mut self, first: usize, uvs: impl IntoIterator<Item = Vec2>) {
        self.uvs.resize(first, Vec2::ZERO);
        self.uvs.extend(uvs);
    }

    /// Appends vertex colours for the vertices from `first` on, padding earlier vertices.
    pub fn push_colors(&mut self, first: usize, colors: impl IntoIterator<Item = Vec3>) {
        self.colors.resize(first, Vec3::ONE);
        self.colors.extend(colors);
    }

    /// A texture file a material names (`written` as the file has it, `file` resolved): its
    /// index in `textures`, each file decoded once. A missing file goes to `missing_files` (the
    /// scene reports it with its own); an unreadable or undecodable one is a warning naming
    /// `what`, and the surfaces using it are grey.
    pub fn texture_file(&mut self, what: &str, written: &str, file: PathBuf) -> Option<usize> {
        let shown = file.display().to_string();
        if let Some(i) = self.textures.iter().position(|t| t.name == shown) {
            return Some(i);
        }
        let bytes = match crate::input::read(&file, crate::input::MAX_BINARY_BYTES) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                self.missing_files.push((written.to_string(), file));
                return None;
            }
            Err(e) => {
                self.warnings.push(format!(
                    "{what} {shown}: cannot read: {e}; its surfaces are grey (0.8)"
                ));
                return None;
            }
        };
        if !self.source_files.contains(&file) {
            self.source_files.push(file);
        }
        let decoded = super::material::decode_texture(shown.clone(), &bytes);
        self.add_texture(&format!("{what} {shown}"), decoded)
    }

    /// Adds a decoded texture (its index), or warns that `what` cannot be used as one.
    pub fn add_texture(&mut self, what: &str, decoded: Result<Texture, String>) -> Option<usize> {
        match decoded {
            Ok(t) => {
                self.textures.push(t);
                Some(self.textures.len() - 1)
            }
            Err(e) => {
                self.warnings.push(format!(
                    "{what} cannot be used as a texture ({e}): its surfaces are grey (0.8)"
                ));
                None
            }
        }
    }

    /// Gives the triangles appended since `first_triangle` material `material`.
    pub fn assign_material(&mut self, first_triangle: usize, material: u32) {
        let total = self.indices.len() / 3;
        self.triangle_materials.resize(first_triangle, 0);
        self.triangle_materials.resize(total, material);
    }
}

impl Mesh {
    /// Validates `raw` (read from `path`) and completes its normals.
    pub fn new(path: &Path, raw: RawMesh) -> Result<Mesh, ImportError> {
        let invalid = |problem: String| ImportError::InvalidMesh {
            path: path.to_path_buf(),
            problem,
        };
        if !raw.missing_files.is_empty() {
            return Err(ImportError::MissingFiles {
                path: path.to_path_buf(),
                files: raw.missing_files,
            });
        }
        if let Some((i, p)) = raw
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.is_finite())
        {
            return Err(invalid(format!(
                "vertex {i} has a non-finite position ({}, {}, {})",
                p.x, p.y, p.z
            )));
        }
        if let Some((i, p)) = raw
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| p.abs().max_element() > MAX_COORDINATE)
        {
            return Err(invalid(format!(
                "vertex {i} lies at ({:e}, {:e}, {:e}); expected coordinates within ±{MAX_COORDINATE:e}",
                p.x, p.y, p.z
            )));
        }
        if !raw.indices.len().is_multiple_of(3) {
            return Err(invalid(format!(
                "index count {} is not a multiple of 3",
                raw.indices.len()
            )));
        }
        let n = raw.positions.len();
        if let Some((i, &idx)) = raw
            .indices
            .iter()
            .enumerate()
            .find(|(_, &v)| v as usize >= n)
        {
            return Err(invalid(format!(
                "triangle {} refers to vertex {idx}, but the mesh has {n} vertices",
                i / 3
            )));
        }
        let material_count = raw.materials.len().max(1);
        if let Some((t, &m)) = raw
            .triangle_materials
            .iter()
            .enumerate()
            .find(|(_, &m)| m as usize >= material_count)
        {
            return Err(invalid(format!(
                "triangle {t} uses material {m}, but the mesh has {material_count}"
            )));
        }
        let mut triangles = Vec::with_capacity(raw.indices.len() / 3);
        let mut materials_of = Vec::with_capacity(raw.indices.len() / 3);
        let mut degenerate = 0;
        let mut duplicates = 0;
        let mut seen = std::collections::HashSet::with_capacity(raw.indices.len() / 3);
        for (k, t) in raw.indices.chunks_exact(3).enumerate() {
            let tri = [t[0], t[1], t[2]];
            if triangle_area2(&raw.positions, tri) <= 0.0 {
                degenerate += 1;
            } else if !seen.insert(corner_key(&raw.positions, tri)) {
                // A coincident copy adds nothing but cost: thousands of them made the bake and
                // the BVH build quadratic.
                duplicates += 1;
            } else {
                triangles.push(tri);
                materials_of.push(raw.triangle_materials.get(k).copied().unwrap_or(0));
            }
        }
        // One contiguous run per material; stable, so a one-material mesh keeps its order.
        if materials_of.windows(2).any(|w| w[0] > w[1]) {
            let mut order: Vec<usize> = (0..triangles.len()).collect();
            order.sort_by_key(|&k| materials_of[k]);
            triangles = order.iter().map(|&k| triangles[k]).collect();
            materials_of = order.iter().map(|&k| materials_of[k]).collect();
        }
        if triangles.is_empty() {
            return Err(invalid(if degenerate > 0 {
                format!("all {degenerate} triangles are degenerate (zero area)")
            } else {
                "the mesh has no triangles".to_string()
            }));
        }
        let mut positions = raw.positions;
        let mut uvs = raw.uvs;
        if !uvs.is_empty() {
            uvs.resize(n, Vec2::ZERO);
        }
        let mut colors = raw.colors;
        if !colors.is_empty() {
            colors.resize(n, Vec3::ONE);
        }
        let mut normals_computed = 0;
        let mut crease_splits = 0;
        let normals = match raw.crease_deg {
            Some(crease) if raw.normals.len() != n => {
                // No normals in the file: computed with creases, splitting vertices on them.
                let (source, normals, split) =
                    super::normals::crease_normals(&positions, &triangles, crease);
                fn pick<T: Copy>(source: &[u32], v: &[T]) -> Vec<T> {
                    source.iter().map(|&s| v[s as usize]).collect()
                }
                if !uvs.is_empty() {
                    uvs = pick(&source, &uvs);
                }
                if !colors.is_empty() {
                    colors = pick(&source, &colors);
                }
                crease_splits = source.len() - positions.len();
                positions = pick(&source, &positions);
                triangles = split;
                normals_computed = normals.len();
                normals
            }
            _ => smooth_or_given(&positions, &triangles, &raw.normals, &mut normals_computed),
        };
        let mut warnings = raw.warnings;
        if degenerate > 0 {
            warnings.push(format!("dropped {degenerate} degenerate triangles"));
        }
        if duplicates > 0 {
            warnings.push(format!(
                "merged {duplicates} exact duplicate triangles (same corners, same winding)"
            ));
        }
        if let Some((i, _)) = uvs.iter().enumerate().find(|(_, uv)| !uv.is_finite()) {
            return Err(invalid(format!(
                "vertex {i} has non-finite texture coordinates"
            )));
        }
        if let Some((i, _)) = colors.iter().enumerate().find(|(_, c)| !c.is_finite()) {
            return Err(invalid(format!("vertex {i} has a non-finite colour")));
        }
        let mut materials = raw.materials;
        if materials.is_empty() {
            materials.push(Material::default_grey());
        }
        let summary = raw.material_report.summary();
        if !raw.material_report.ignored.is_empty() {
            warnings.extend(summary.clone());
        }
        Ok(Mesh {
            positions,
            normals,
            triangles,
            uvs,
            colors,
            triangle_materials: materials_of,
            materials,
            textures: raw.textures,
            stats: MeshStats {
                degenerate_dropped: degenerate,
                duplicates_merged: duplicates,
                unreferenced_vertices: raw.unreferenced_vertices,
                normals_computed,
                crease_splits,
                warnings,
                materials: summary,
            },
            source_files: raw.source_files,
        })
    }

    /// The mesh with its vertices moved to `positions` (one a vertex) and their normals set to
    /// `normals`, or computed smooth from the triangles where `None`: a deforming mesh posed
    /// (`crate::deform`). Everything else is this mesh's; its textures are shared.
    pub fn reshaped(&self, positions: Vec<Vec3>, normals: Option<Vec<Vec3>>) -> Mesh {
        debug_assert_eq!(positions.len(), self.positions.len());
        let normals = normals.unwrap_or_else(|| smooth_normals(&positions, &self.triangles));
        Mesh {
            positions,
            normals,
            triangles: self.triangles.clone(),
            uvs: self.uvs.clone(),
            colors: self.colors.clone(),
            triangle_materials: self.triangle_materials.clone(),
            materials: self.materials.clone(),
            textures: self.textures.clone(),
            stats: self.stats.clone(),
            source_files: self.source_files.clone(),
        }
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        bounds_of(&self.positions)
    }

    /// Bytes held by the vertex, index and material arrays and the textures.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.positions.as_slice())
            + std::mem::size_of_val(self.normals.as_slice())
            + std::mem::size_of_val(self.triangles.as_slice())
            + std::mem::size_of_val(self.uvs.as_slice())
            + std::mem::size_of_val(self.colors.as_slice())
            + std::mem::size_of_val(self.triangle_materials.as_slice())
            + self
                .textures
                .iter()
                .map(Texture::memory_bytes)
                .sum::<usize>()
    }

    /// blake3 of what the bakes read (positions, normals, triangles): the key of a mesh's
    /// grids and self-shadow FIVs, so that editing a texture, a colour or a `.mtl` rebakes
    /// nothing while any change to the surfaces does.
    pub fn geometry_hash(&self) -> [u8; 32] {
        let mut h = blake3::Hasher::new();
        h.update(b"fiv mesh geometry v1");
        for part in [
            bytemuck::cast_slice::<Vec3, u8>(&self.positions),
            bytemuck::cast_slice::<Vec3, u8>(&self.normals),
            bytemuck::cast_slice::<[u32; 3], u8>(&self.triangles),
        ] {
            h.update(&(part.len() as u64).to_le_bytes());
            h.update(part);
        }
        *h.finalize().as_bytes()
    }

    /// The material of triangle `t`.
    pub fn material_of(&self, t: usize) -> &Material {
        let m = self.triangle_materials.get(t).copied().unwrap_or(0) as usize;
        &self.materials[m.min(self.materials.len() - 1)]
    }
}

/// Twice the triangle's area (the length of the edge cross product); 0 for repeated indices.
/// Axis-aligned bounds `(min, max)` of `positions` (a mesh's, or a deforming one's posed).
pub fn bounds_of(positions: &[Vec3]) -> (Vec3, Vec3) {
    positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

fn triangle_area2(positions: &[Vec3], [a, b, c]: [u32; 3]) -> f32 {
    let (a, b, c) = (
        positions[a as usize],
        positions[b as usize],
        positions[c as usize],
    );
    (b - a).cross(c - a).length()
}

/// A triangle's corner positions (bit patterns), rotated so the smallest comes first: equal for
/// copies of one triangle, whichever vertices they index, in the same winding.
fn corner_key(positions: &[Vec3], tri: [u32; 3]) -> [[u32; 3]; 3] {
    let c = tri.map(|v| positions[v as usize].to_array().map(f32::to_bits));
    let first = (0..3).min_by_key(|&k| c[k]).unwrap_or(0);
    [c[first], c[(first + 1) % 3], c[(first + 2) % 3]]
}

/// The file's normals where they are usable, smooth ones (counted in `computed`) elsewhere.
fn smooth_or_given(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    given: &[Vec3],
    computed: &mut usize,
) -> Vec<Vec3> {
    let smooth = smooth_normals(positions, triangles);
    if given.len() != positions.len() {
        *computed = positions.len();
        return smooth;
    }
    given
        .iter()
        .zip(smooth)
        .map(|(&g, s)| match g.try_normalize() {
            Some(unit) => unit,
            None => {
                *computed += 1;
                s
            }
        })
        .collect()
}

/// Area-weighted vertex normals; a vertex no triangle uses gets +Y so the invariant holds.
pub fn smooth_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut acc = vec![Vec3::ZERO; positions.len()];
    for &[a, b, c] in triangles {
        let (pa, pb, pc) = (
            positions[a as usize],
            positions[b as usize],
            positions[c as usize],
        );
        // The unnormalised cross product weights each face by its area.
        let n = (pb - pa).cross(pc - pa);
        for v in [a, b, c] {
            acc[v as usize] += n;
        }
    }
    acc.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Y))
        .collect()
}

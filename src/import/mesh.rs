//! The plain triangle mesh every importer produces, and the checks every mesh passes.
//!
//! Invariants of a [`Mesh`] returned by [`Mesh::new`]: at least one triangle, every position
//! finite, every index in range, no degenerate (zero-area) triangle, one unit normal per vertex.

use std::path::{Path, PathBuf};

use glam::Vec3;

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
    pub stats: MeshStats,
    /// Every file read to build the mesh (a glTF's `.bin` buffers included), for content hashing.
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
    /// Non-fatal remarks (skipped primitives and the like).
    pub warnings: Vec<String>,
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
}

impl Mesh {
    /// Validates `raw` (read from `path`) and completes its normals.
    pub fn new(path: &Path, raw: RawMesh) -> Result<Mesh, ImportError> {
        let invalid = |problem: String| ImportError::InvalidMesh {
            path: path.to_path_buf(),
            problem,
        };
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
        let mut triangles = Vec::with_capacity(raw.indices.len() / 3);
        let mut degenerate = 0;
        let mut duplicates = 0;
        let mut seen = std::collections::HashSet::with_capacity(raw.indices.len() / 3);
        for t in raw.indices.chunks_exact(3) {
            let tri = [t[0], t[1], t[2]];
            if triangle_area2(&raw.positions, tri) <= 0.0 {
                degenerate += 1;
            } else if !seen.insert(corner_key(&raw.positions, tri)) {
                // A coincident copy adds nothing but cost: thousands of them made the bake and
                // the BVH build quadratic.
                duplicates += 1;
            } else {
                triangles.push(tri);
            }
        }
        if triangles.is_empty() {
            return Err(invalid(if degenerate > 0 {
                format!("all {degenerate} triangles are degenerate (zero area)")
            } else {
                "the mesh has no triangles".to_string()
            }));
        }
        let smooth = smooth_normals(&raw.positions, &triangles);
        let mut normals_computed = 0;
        let normals = if raw.normals.len() == n {
            raw.normals
                .iter()
                .zip(&smooth)
                .map(|(&given, &computed)| match given.try_normalize() {
                    Some(unit) => unit,
                    None => {
                        normals_computed += 1;
                        computed
                    }
                })
                .collect()
        } else {
            normals_computed = n;
            smooth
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
        Ok(Mesh {
            positions: raw.positions,
            normals,
            triangles,
            stats: MeshStats {
                degenerate_dropped: degenerate,
                duplicates_merged: duplicates,
                unreferenced_vertices: raw.unreferenced_vertices,
                normals_computed,
                warnings,
            },
            source_files: raw.source_files,
        })
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// Bytes held by the vertex and index arrays.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of_val(self.positions.as_slice())
            + std::mem::size_of_val(self.normals.as_slice())
            + std::mem::size_of_val(self.triangles.as_slice())
    }
}

/// Twice the triangle's area (the length of the edge cross product); 0 for repeated indices.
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

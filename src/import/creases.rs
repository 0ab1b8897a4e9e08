//! Vertices split where the faces around them turn sharply (creases), for per-vertex data that
//! depends on which side of the surface a point lies: a self-shadow FIV sees the half-space of
//! its faces' plane. A vertex shared by a plate's top and its rim, or by two faces of a box, has
//! one smooth normal that belongs to neither face; baked there, its FIV sees neither face's
//! half-space, and interpolated across both faces it puts the wall's shadow on neither (the
//! accuracy matrix's plate and assembly, docs/accuracy.md).
//!
//! Each copy keeps the vertex's position and attributes (its shading normal too, so the image's
//! shading is unchanged and no crack opens); only the connectivity changes. Written here for the
//! same reason as `refine`: fiv's per-vertex attributes ride along.

use glam::Vec3;

use super::Mesh;

/// Faces around a vertex whose normals differ by more than this are on different sides of a
/// crease. 30°: a smooth surface tessellated as finely as its curvature asks (the bunny) turns
/// far less between neighbours; a horizon tilted by half of it moves little light.
pub const CREASE_ANGLE_DEG: f32 = 30.0;

impl Mesh {
    /// A copy in which every vertex whose faces turn by more than `max_angle_deg` is split into
    /// one vertex per group of faces that turn less (or unchanged). Returns how many vertices
    /// were added.
    pub fn split_at_creases(&self, max_angle_deg: f32) -> (Mesh, usize) {
        let cos_max = max_angle_deg.to_radians().cos();
        let face_normals: Vec<Vec3> = self
            .triangles
            .iter()
            .map(|&t| face_normal(&self.positions, t))
            .collect();
        let mut fans: Vec<Vec<(u32, u8)>> = vec![Vec::new(); self.positions.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            for (corner, &v) in tri.iter().enumerate() {
                fans[v as usize].push((t as u32, corner as u8));
            }
        }
        let mut m = self.clone();
        let start = m.positions.len();
        for (v, fan) in fans.iter().enumerate() {
            // Greedy grouping in triangle order (deterministic): a face joins the first group
            // whose summed normal it is within the angle of.
            let mut groups: Vec<(Vec3, Vec<(u32, u8)>)> = Vec::new();
            for &(t, corner) in fan {
                let n = face_normals[t as usize];
                let group = groups.iter_mut().find(|(sum, _)| {
                    sum.try_normalize()
                        .is_none_or(|s| n == Vec3::ZERO || s.dot(n) >= cos_max)
                });
                match group {
                    Some((sum, members)) => {
                        *sum += n;
                        members.push((t, corner));
                    }
                    None => groups.push((n, vec![(t, corner)])),
                }
            }
            for (_, members) in groups.iter().skip(1) {
                let copy = m.copy_vertex(v);
                for &(t, corner) in members {
                    m.triangles[t as usize][corner as usize] = copy;
                }
            }
        }
        let added = m.positions.len() - start;
        (m, added)
    }

    /// Appends a copy of vertex `v` with all its attributes; its index.
    pub(crate) fn copy_vertex(&mut self, v: usize) -> u32 {
        self.positions.push(self.positions[v]);
        self.normals.push(self.normals[v]);
        if !self.uvs.is_empty() {
            self.uvs.push(self.uvs[v]);
        }
        if !self.colors.is_empty() {
            self.colors.push(self.colors[v]);
        }
        self.positions.len() as u32 - 1
    }
}

/// Unit normal of a triangle by its winding, area-weighted use aside (zero when degenerate).
pub(crate) fn face_normal(p: &[Vec3], [a, b, c]: [u32; 3]) -> Vec3 {
    let (a, b, c) = (p[a as usize], p[b as usize], p[c as usize]);
    (b - a).cross(c - a).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::RawMesh;
    use std::path::Path;

    fn mesh(positions: Vec<Vec3>, indices: Vec<u32>) -> Mesh {
        let raw = RawMesh {
            positions,
            indices,
            ..Default::default()
        };
        Mesh::new(Path::new("test"), raw).unwrap()
    }

    /// Two unit quads meeting at `angle_deg` along the z axis (one in the xz plane, the other
    /// turned about z), sharing the two vertices of the common edge.
    fn hinge(angle_deg: f32) -> Mesh {
        let (s, c) = angle_deg.to_radians().sin_cos();
        let positions = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(c, s, -1.0),
            Vec3::new(c, s, 0.0),
        ];
        // Both faces wound so their normals point up (+y) when flat.
        mesh(positions, vec![0, 1, 2, 0, 2, 3, 1, 0, 5, 1, 5, 4])
    }

    #[test]
    fn a_sharp_edge_is_split_and_a_gentle_one_is_not() {
        let (gentle, added) = hinge(-20.0).split_at_creases(CREASE_ANGLE_DEG);
        assert_eq!(added, 0);
        assert_eq!(gentle.triangles, hinge(-20.0).triangles);
        let original = hinge(90.0);
        let (sharp, added) = original.split_at_creases(CREASE_ANGLE_DEG);
        assert_eq!(added, 2, "each vertex of the shared edge gets a copy");
        // Same surface: every triangle has the same corner positions, and each copy keeps the
        // position and shading normal of the vertex it was split from.
        for (t0, t1) in original.triangles.iter().zip(&sharp.triangles) {
            for k in 0..3 {
                let (a, b) = (t0[k] as usize, t1[k] as usize);
                assert_eq!(original.positions[a], sharp.positions[b]);
                assert_eq!(original.normals[a], sharp.normals[b]);
            }
        }
        // The two faces no longer share a vertex.
        let first: Vec<u32> = sharp.triangles[..2].iter().flatten().copied().collect();
        assert!(sharp.triangles[2..]
            .iter()
            .flatten()
            .all(|v| !first.contains(v)));
    }

    #[test]
    fn a_box_corner_gets_one_vertex_per_face() {
        // Three faces of a cube meeting at the origin's corner: each face a quad.
        let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let positions = vec![
            p(0.0, 0.0, 0.0),
            p(1.0, 0.0, 0.0),
            p(1.0, 1.0, 0.0),
            p(0.0, 1.0, 0.0),
            p(0.0, 1.0, 1.0),
            p(0.0, 0.0, 1.0),
            p(1.0, 0.0, 1.0),
        ];
        let indices = vec![
            0, 3, 2, 0, 2, 1, // z = 0, facing −z
            0, 5, 4, 0, 4, 3, // x = 0, facing −x
            0, 1, 6, 0, 6, 5, // y = 0, facing −y
        ];
        let (split, _) = mesh(positions, indices).split_at_creases(CREASE_ANGLE_DEG);
        let corner_copies: std::collections::BTreeSet<u32> = split
            .triangles
            .iter()
            .flatten()
            .copied()
            .filter(|&v| split.positions[v as usize] == Vec3::ZERO)
            .collect();
        assert_eq!(corner_copies.len(), 3);
    }
}

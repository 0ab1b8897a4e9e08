//! Vertex normals for a mesh whose file has none, with creases: each corner's normal is the
//! area-weighted mean of the faces around its vertex that lie within the crease angle of the
//! corner's own face, and a vertex on a crease is split into one vertex per normal.
//!
//! glTF asks for flat normals where a primitive has none (crease angle 0), and gets them. OBJ
//! has no rule: it gets an 80° crease (`obj::OBJ_CREASE_DEG`), so modelled right-angle edges
//! stay sharp. Tried before self-shadow FIVs knew their faces' horizon, that crease gave no
//! better error; with it, it halved the matrix's worst cells (docs/accuracy.md). USD keeps
//! smooth normals, as Hydra does.

use std::collections::HashMap;

use glam::Vec3;

/// Normals with creases: for every output vertex its source vertex, its unit normal, and the
/// triangles over the output vertices (same order and winding as `triangles`).
pub fn crease_normals(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    crease_deg: f32,
) -> (Vec<u32>, Vec<Vec3>, Vec<[u32; 3]>) {
    // A hair below 1 for flat shading, so coplanar neighbours still share their vertices.
    let cos_crease = crease_deg.to_radians().cos().min(1.0 - 1e-6);
    let face: Vec<Vec3> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            (b - a).cross(c - a)
        })
        .collect();
    let unit: Vec<Vec3> = face.iter().map(|n| n.normalize_or_zero()).collect();
    let mut around: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            around[v as usize].push(t as u32);
        }
    }
    let mut source = Vec::new();
    let mut normals = Vec::new();
    let mut index: HashMap<(u32, [u32; 3]), u32> = HashMap::new();
    let mut out = Vec::with_capacity(triangles.len());
    // A corner's normal depends only on its vertex and its face's unit normal: the faces of
    // one fan that share a normal (a polygon of 10^5 sides triangulated, all coplanar) share
    // the sum, which is otherwise quadratic in the vertex's valence (10 s for one such face).
    let mut corner_normal: HashMap<(u32, [u32; 3]), Vec3> = HashMap::new();
    for (t, tri) in triangles.iter().enumerate() {
        let corner = tri.map(|v| {
            let n = *corner_normal
                .entry((v, unit[t].to_array().map(f32::to_bits)))
                .or_insert_with(|| {
                    let sum: Vec3 = around[v as usize]
                        .iter()
                        .filter(|&&f| unit[f as usize].dot(unit[t]) >= cos_crease)
                        .map(|&f| face[f as usize])
                        .sum();
                    let n = sum.try_normalize().unwrap_or(unit[t]);
                    if n == Vec3::ZERO {
                        Vec3::Y
                    } else {
                        n
                    }
                });
            *index
                .entry((v, n.to_array().map(f32::to_bits)))
                .or_insert_with(|| {
                    source.push(v);
                    normals.push(n);
                    source.len() as u32 - 1
                })
        });
        out.push(corner);
    }
    (source, normals, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube: 8 points, 12 triangles, outward.
    fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = (0..8)
            .map(|k| Vec3::new((k & 1) as f32, ((k >> 1) & 1) as f32, ((k >> 2) & 1) as f32))
            .collect();
        let quads = [
            [0, 4, 6, 2],
            [1, 3, 7, 5],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 2, 3, 1],
            [4, 5, 7, 6],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (p, t)
    }

    #[test]
    fn a_cube_keeps_its_faces_and_a_fan_stays_smooth() {
        let (p, t) = cube();
        let (source, normals, tris) = crease_normals(&p, &t, 60.0);
        // Each of the 6 faces gets its 4 corners: 24 vertices, every normal a face's.
        assert_eq!(source.len(), 24);
        for (tri, out) in t.iter().zip(&tris) {
            let [a, b, c] = tri.map(|v| p[v as usize]);
            let n = (b - a).cross(c - a).normalize();
            for &v in out {
                assert!(normals[v as usize].abs_diff_eq(n, 1e-6));
            }
            assert_eq!(
                out.map(|v| source[v as usize]),
                *tri,
                "same corners, same winding"
            );
        }
        // A gentle fan (17° between its faces) is not split.
        let fan = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.1, 1.0),
            Vec3::new(-1.0, 0.3, 0.0),
        ];
        let (s, _, _) = crease_normals(&fan, &[[0, 2, 1], [0, 3, 2]], 60.0);
        assert_eq!(s.len(), 4);
        // Flat (glTF): the two faces split along their shared edge.
        let (s, _, _) = crease_normals(&fan, &[[0, 2, 1], [0, 3, 2]], 0.0);
        assert_eq!(s.len(), 6);
    }
}

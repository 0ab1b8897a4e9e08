//! Edge refinement of a mesh, so that per-vertex data (self-shadow FIVs above all) is not
//! interpolated across triangles large against the object: a coarse mesh's long triangles let
//! one vertex's occlusion bleed over the whole face (the accuracy matrix's coarse table:
//! 93 % of its error on itself, docs/accuracy.md).
//!
//! Every pass splits the longest edge of each triangle longer than the limit, at its midpoint,
//! in every triangle that shares it (so no T-junction opens a crack), until none is longer. The
//! surface is unchanged (new vertices lie on the old planar triangles); normals, UVs and colours
//! are interpolated at the midpoints. Written here: the mesh crates that refine (e.g. for
//! remeshing) work on their own half-edge types and would drop fiv's per-vertex attributes.

use std::collections::HashMap;

use glam::Vec3;

use super::Mesh;

/// The most vertices refinement may create, against runaway input (a tiny limit on a big mesh).
pub const MAX_REFINED_VERTICES: usize = 4_000_000;

impl Mesh {
    /// A copy with no edge longer than `max_edge` (or unchanged if none is, or if refining
    /// would pass [`MAX_REFINED_VERTICES`]). Returns how many vertices were added.
    pub fn refined(&self, max_edge: f32) -> (Mesh, usize) {
        let mut m = self.clone();
        if max_edge.is_nan() || max_edge <= 0.0 {
            return (m, 0);
        }
        let limit2 = max_edge * max_edge;
        let start = m.positions.len();
        loop {
            let long: Vec<bool> = m
                .triangles
                .iter()
                .map(|&t| longest_edge(&m.positions, t).0 > limit2)
                .collect();
            if m.split_longest_edges(&long) == 0 {
                break;
            }
        }
        let added = m.positions.len() - start;
        (m, added)
    }

    /// One pass of refinement: splits the longest edge of every triangle `selected` says, in
    /// every triangle that shares it. Returns how many vertices were added (0 when none is
    /// selected, or when splitting would pass [`MAX_REFINED_VERTICES`]).
    pub fn split_longest_edges(&mut self, selected: &[bool]) -> usize {
        // In the order found (so the new vertices' order, and the geometry's hash, is the same
        // on every run).
        let mut split: HashMap<(u32, u32), u32> = HashMap::new();
        let mut order: Vec<(u32, u32)> = Vec::new();
        for (t, _) in self.triangles.iter().zip(selected).filter(|(_, &s)| s) {
            let (_, (a, b)) = longest_edge(&self.positions, *t);
            if split.insert(key(a, b), u32::MAX).is_none() {
                order.push(key(a, b));
            }
        }
        if split.is_empty() || self.positions.len() + split.len() > MAX_REFINED_VERTICES {
            return 0;
        }
        for (a, b) in order {
            let mid = self.midpoint(a, b);
            split.insert((a, b), mid);
        }
        let mut triangles = Vec::with_capacity(self.triangles.len() * 2);
        let mut materials = Vec::with_capacity(self.triangles.len() * 2);
        for (t, &tri) in self.triangles.iter().enumerate() {
            let material = self.triangle_materials[t];
            for piece in split_triangle(tri, &split) {
                triangles.push(piece);
                materials.push(material);
            }
        }
        self.triangles = triangles;
        self.triangle_materials = materials;
        split.len()
    }

    /// Appends the midpoint of edge `(a, b)` with interpolated attributes; its index.
    fn midpoint(&mut self, a: u32, b: u32) -> u32 {
        let (a, b) = (a as usize, b as usize);
        self.positions
            .push((self.positions[a] + self.positions[b]) * 0.5);
        let n = (self.normals[a] + self.normals[b]).try_normalize();
        self.normals.push(n.unwrap_or(self.normals[a]));
        if !self.uvs.is_empty() {
            self.uvs.push((self.uvs[a] + self.uvs[b]) * 0.5);
        }
        if !self.colors.is_empty() {
            self.colors.push((self.colors[a] + self.colors[b]) * 0.5);
        }
        self.positions.len() as u32 - 1
    }
}

fn key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

fn longest_edge(p: &[Vec3], [a, b, c]: [u32; 3]) -> (f32, (u32, u32)) {
    [(a, b), (b, c), (c, a)]
        .into_iter()
        .map(|(x, y)| ((p[x as usize] - p[y as usize]).length_squared(), (x, y)))
        .max_by(|l, r| l.0.total_cmp(&r.0))
        .unwrap_or((0.0, (a, b)))
}

/// `tri` cut at the midpoints of its edges that are in `split`, keeping the winding.
fn split_triangle(tri: [u32; 3], split: &HashMap<(u32, u32), u32>) -> Vec<[u32; 3]> {
    let [a, b, c] = tri;
    let mid = |x: u32, y: u32| split.get(&key(x, y)).copied();
    match (mid(a, b), mid(b, c), mid(c, a)) {
        (None, None, None) => vec![tri],
        // One edge: two triangles from the opposite corner.
        (Some(m), None, None) => vec![[a, m, c], [m, b, c]],
        (None, Some(m), None) => vec![[b, m, a], [m, c, a]],
        (None, None, Some(m)) => vec![[c, m, b], [m, a, b]],
        // Two edges: the corner between them, and the rest as two triangles.
        (Some(ab), Some(bc), None) => vec![[ab, b, bc], [a, ab, bc], [a, bc, c]],
        (None, Some(bc), Some(ca)) => vec![[bc, c, ca], [b, bc, ca], [b, ca, a]],
        (Some(ab), None, Some(ca)) => vec![[ca, a, ab], [c, ca, ab], [c, ab, b]],
        // Three: four similar triangles.
        (Some(ab), Some(bc), Some(ca)) => vec![[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::RawMesh;
    use std::path::Path;

    fn quad() -> Mesh {
        let raw = RawMesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::new(4.0, 0.0, 0.0),
                Vec3::new(4.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, -1.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        Mesh::new(Path::new("quad"), raw).unwrap()
    }

    #[test]
    fn refinement_keeps_the_surface_and_leaves_no_crack() {
        let m = quad();
        let (r, added) = m.refined(0.5);
        assert!(added > 0);
        let area = |m: &Mesh| -> f32 {
            m.triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|v| m.positions[v as usize]);
                    (b - a).cross(c - a).length() * 0.5
                })
                .sum()
        };
        assert!((area(&r) - area(&m)).abs() < 1e-4, "same area");
        for t in &r.triangles {
            let [a, b, c] = t.map(|v| r.positions[v as usize]);
            for (x, y) in [(a, b), (b, c), (c, a)] {
                assert!((x - y).length() <= 0.5 + 1e-6, "edge {}", (x - y).length());
            }
            // Same winding: every normal still faces +Y.
            assert!((b - a).cross(c - a).y > 0.0);
        }
        // Watertight: every interior edge is shared by exactly two triangles.
        let mut count: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &r.triangles {
            for (x, y) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *count.entry(key(x, y)).or_default() += 1;
            }
        }
        let boundary: f32 = count
            .iter()
            .filter(|(_, &n)| n == 1)
            .map(|((x, y), _)| (r.positions[*x as usize] - r.positions[*y as usize]).length())
            .sum();
        assert!(
            (boundary - 10.0).abs() < 1e-4,
            "the boundary is the quad's perimeter: {boundary}"
        );
        assert!(count.values().all(|&n| n <= 2));
        assert_eq!(r.triangle_materials.len(), r.triangles.len());
    }

    #[test]
    fn refinement_is_deterministic() {
        let a = quad().refined(0.3).0;
        for _ in 0..5 {
            assert_eq!(quad().refined(0.3).0.geometry_hash(), a.geometry_hash());
        }
    }

    #[test]
    fn a_fine_mesh_is_left_alone() {
        let (r, added) = quad().refined(10.0);
        assert_eq!(added, 0);
        assert_eq!(r, quad());
    }
}

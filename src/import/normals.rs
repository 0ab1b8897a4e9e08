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
    // A vertex of very many faces (a polygon of 10^5 sides triangulated as a fan) would cost
    // valence² dot products: its faces are grouped by normal instead (`NormalBins`), and a
    // corner's sum is over the groups whose mean normal is within the crease of its own
    // group's. Below `EXACT_VALENCE` every face is judged by its own normal, as defined.
    let bins: Vec<Option<NormalBins>> = around
        .iter()
        .map(|fan| (fan.len() > EXACT_VALENCE).then(|| NormalBins::new(fan, &unit, &face)))
        .collect();
    let mut binned: HashMap<(u32, u32), Vec3> = HashMap::new();
    let normal_of = |sum: Vec3, t: usize| {
        let n = sum.try_normalize().unwrap_or(unit[t]);
        if n == Vec3::ZERO {
            Vec3::Y
        } else {
            n
        }
    };
    for (t, tri) in triangles.iter().enumerate() {
        let corner = tri.map(|v| {
            let n = match &bins[v as usize] {
                Some(b) => {
                    let own = b.bin_of(unit[t]);
                    let sum = *binned
                        .entry((v, own))
                        .or_insert_with(|| b.sum_within(own, cos_crease));
                    normal_of(sum, t)
                }
                None => *corner_normal
                    .entry((v, unit[t].to_array().map(f32::to_bits)))
                    .or_insert_with(|| {
                        let sum: Vec3 = around[v as usize]
                            .iter()
                            .filter(|&&f| unit[f as usize].dot(unit[t]) >= cos_crease)
                            .map(|&f| face[f as usize])
                            .sum();
                        normal_of(sum, t)
                    }),
            };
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

/// Past this many faces around a vertex, its faces are judged by their group's normal.
const EXACT_VALENCE: usize = 256;

/// The faces around one vertex grouped by normal: cells of a 32-per-unit lattice over the
/// unit normal's components (about 1.8° wide), each with its faces' summed (area-weighted)
/// normal and their mean direction. Degenerate faces (no normal) are a group of their own.
struct NormalBins {
    keys: HashMap<[i32; 3], u32>,
    /// Per group: the sum of its faces' area-weighted normals, and its mean unit normal.
    groups: Vec<(Vec3, Vec3)>,
}

impl NormalBins {
    fn key(unit: Vec3) -> [i32; 3] {
        (unit * 32.0).round().to_array().map(|c| c as i32)
    }

    fn new(fan: &[u32], unit: &[Vec3], face: &[Vec3]) -> NormalBins {
        let mut keys = HashMap::new();
        let mut groups: Vec<(Vec3, Vec3)> = Vec::new();
        for &f in fan {
            let k = Self::key(unit[f as usize]);
            let g = *keys.entry(k).or_insert_with(|| {
                groups.push((Vec3::ZERO, Vec3::ZERO));
                groups.len() as u32 - 1
            });
            groups[g as usize].0 += face[f as usize];
            groups[g as usize].1 += unit[f as usize];
        }
        for g in &mut groups {
            g.1 = g.1.normalize_or_zero();
        }
        NormalBins { keys, groups }
    }

    fn bin_of(&self, unit: Vec3) -> u32 {
        self.keys[&Self::key(unit)]
    }

    /// The summed normals of the groups within the crease of group `own`.
    fn sum_within(&self, own: u32, cos_crease: f32) -> Vec3 {
        let axis = self.groups[own as usize].1;
        self.groups
            .iter()
            .filter(|g| g.1.dot(axis) >= cos_crease)
            .map(|g| g.0)
            .sum()
    }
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

    /// The normals as defined: every corner's sum over the faces within the crease, by brute
    /// force (quadratic in a vertex's valence).
    fn brute_force(p: &[Vec3], t: &[[u32; 3]], crease_deg: f32) -> Vec<Vec3> {
        let cos_crease = crease_deg.to_radians().cos().min(1.0 - 1e-6);
        let face: Vec<Vec3> = t
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| p[v as usize]);
                (b - a).cross(c - a)
            })
            .collect();
        let unit: Vec<Vec3> = face.iter().map(|n| n.normalize_or_zero()).collect();
        let mut out = Vec::new();
        for (k, tri) in t.iter().enumerate() {
            for &v in tri {
                let sum: Vec3 = (0..t.len())
                    .filter(|&f| t[f].contains(&v) && unit[f].dot(unit[k]) >= cos_crease)
                    .map(|f| face[f])
                    .sum();
                let n = sum.try_normalize().unwrap_or(unit[k]);
                out.push(if n == Vec3::ZERO { Vec3::Y } else { n });
            }
        }
        out
    }

    #[test]
    fn fans_up_to_the_exact_valence_get_the_brute_force_normals_to_the_bit() {
        // A tilted 200-gon triangulated as a fan (the flat fast path), the same with a wobble
        // past the crease (the filtered path), at OBJ's crease and at glTF's flat one.
        for wobble in [0.0f32, 0.8] {
            let n = 200;
            let mut p: Vec<Vec3> = (0..n)
                .map(|k| {
                    let a = std::f32::consts::TAU * k as f32 / n as f32;
                    let bump = if k % 7 == 0 { wobble } else { 0.0 };
                    Vec3::new(a.cos(), 0.5 * a.sin() + bump, a.sin())
                })
                .collect();
            p.push(Vec3::new(0.0, 0.0, 0.0));
            let mut t: Vec<[u32; 3]> = (1..n as u32 - 1).map(|k| [0, k, k + 1]).collect();
            // A degenerate face in the fan (its corners on one line).
            p.push(Vec3::new(0.5, 0.25, 0.5));
            p.push(Vec3::new(1.0, 0.5, 1.0));
            t.push([0, n as u32 + 1, n as u32 + 2]);
            for crease in [80.0, 120.0, 0.0] {
                let (source, normals, tris) = crease_normals(&p, &t, crease);
                let got: Vec<Vec3> = tris
                    .iter()
                    .flat_map(|c| c.map(|v| normals[v as usize]))
                    .collect();
                assert_eq!(
                    got,
                    brute_force(&p, &t, crease),
                    "wobble {wobble}, crease {crease}"
                );
                for (c, tri) in tris.iter().zip(&t) {
                    assert_eq!(c.map(|v| source[v as usize]), *tri);
                }
            }
        }
    }

    #[test]
    fn a_vertex_of_a_polygon_of_many_sides_gets_its_plane_normal() {
        // A tilted 2000-gon as one fan (OBJ's crease and glTF's flat): every corner's normal is
        // the plane's, to float precision, and the fan's far side, bent past the crease, is
        // not averaged in.
        let n = 2000;
        let plane = Vec3::new(0.0, 1.0, -0.5).normalize();
        let mut p: Vec<Vec3> = (0..n)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / n as f32;
                Vec3::new(a.cos(), 0.5 * a.sin(), a.sin())
            })
            .collect();
        p.push(Vec3::new(0.0, 3.0, 0.0));
        let mut t: Vec<[u32; 3]> = (1..n as u32 - 1).map(|k| [0, k, k + 1]).collect();
        // One face bent up steeply from the fan's first vertex.
        t.push([0, n as u32, 1]);
        for crease in [80.0, 0.0] {
            let (_, normals, tris) = crease_normals(&p, &t, crease);
            for c in &tris[..tris.len() - 1] {
                let got = normals[c[0] as usize];
                assert!(
                    got.dot(plane).abs() > 1.0 - 1e-4,
                    "crease {crease}: {got} against the plane's {plane}"
                );
            }
        }
    }
}

//! Vertices split where a wall of another part of the mesh stands on them, before self-shadow
//! FIVs are baked at the vertices. A housing's wall standing on a base plate runs along a line
//! of the plate's (refined) vertices; a vertex on the line has faces inside the housing and
//! outside it, but one FIV, baked on whichever side its point falls: interpolated over the
//! faces on the other side, it lights them as if the wall were not there, or darkens them (the
//! accuracy matrix's assembly, docs/accuracy.md fix 9). Split, each copy is baked on its own
//! side. (A wall crossing triangles between vertices blends the two sides over one triangle's
//! width; the uniform refinement, `pipeline::SELF_SHADOW_MAX_EDGE`, keeps that band narrow.)
//!
//! Two faces of a vertex's fan that share an edge are on the same side when the chord between
//! their centroids, lifted off their faces by a quarter of its length, is free: a wall on the
//! edge blocks it, while a smooth surface (faces turned by less than about 50°) leaves it free.
//! Only chords that hit another part count (one part does not stand on itself unless it
//! folds through itself), and only vertices within reach of another part's bounds are searched.
//! Copies keep the position and attributes (the shading is unchanged, no crack opens), as
//! `import::creases` does for creases.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Affine3A, Vec3};
use rayon::prelude::*;

use crate::import::Mesh;
use crate::raycast::{Instance, RayScene};

/// Where a wall of one part of a mesh can stand on another: the places two parts' bounds
/// overlap, and a ray scene of the triangles there.
struct Walls {
    /// Each vertex's part ([`parts`]).
    part: Vec<usize>,
    /// The overlaps of two parts' bounds, grown by the longest edge.
    boxes: Vec<(Vec3, Vec3)>,
    /// The triangles within `boxes`, as indices of the mesh's, in `scene`'s order.
    near: Vec<usize>,
    scene: RayScene,
}

impl Walls {
    /// `None` when the mesh is one part, or its parts' bounds are all apart.
    fn new(mesh: &Mesh) -> Option<Walls> {
        let part = parts(mesh.positions.len(), &mesh.triangles);
        // Only a vertex within reach of another part's bounds can have its wall standing on
        // it: most of a mesh of several parts (a scan with a few islands) costs no ray.
        let mut bounds: HashMap<usize, (Vec3, Vec3)> = HashMap::new();
        let mut grow = 0.0f32;
        for t in &mesh.triangles {
            for &v in t {
                let p = mesh.positions[v as usize];
                let b = bounds.entry(part[v as usize]).or_insert((p, p));
                *b = (b.0.min(p), b.1.max(p));
                for &w in t {
                    grow = grow.max(p.distance(mesh.positions[w as usize]));
                }
            }
        }
        if bounds.len() < 2 {
            return None;
        }
        // Where two parts' bounds overlap (grown by the longest edge): the only places a wall
        // of one can stand on the other. Past a few thousand pairs, the whole mesh's bounds.
        let boxes: Vec<(Vec3, Vec3)> = if bounds.len() * bounds.len() > 8192 {
            let all = bounds.values().fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(lo, hi), &(a, b)| (lo.min(a), hi.max(b)),
            );
            vec![all]
        } else {
            let list: Vec<(Vec3, Vec3)> = bounds.values().copied().collect();
            let mut boxes = Vec::new();
            for (i, a) in list.iter().enumerate() {
                for b in &list[i + 1..] {
                    let (lo, hi) = ((a.0.max(b.0)) - grow, (a.1.min(b.1)) + grow);
                    if lo.cmple(hi).all() {
                        boxes.push((lo, hi));
                    }
                }
            }
            boxes
        };
        if boxes.is_empty() {
            return None;
        }
        // Only the triangles in those places can be a wall: a scan with a few islands traces
        // against a few hundred triangles, not all of its own.
        let near: Vec<usize> = (0..mesh.triangles.len())
            .filter(|&t| {
                let (lo, hi) = triangle_bounds(mesh, t);
                overlaps(&boxes, lo, hi)
            })
            .collect();
        let walls = Mesh {
            triangles: near.iter().map(|&t| mesh.triangles[t]).collect(),
            triangle_materials: vec![0; near.len()],
            ..mesh.clone()
        };
        let scene = RayScene::new(vec![Instance {
            name: String::new(),
            mesh: Arc::new(walls),
            transform: Affine3A::IDENTITY,
            albedo: None,
            two_sided: true,
            casts_shadows: true,
            self_shadows: true,
            ground: false,
            deforms: false,
        }]);
        Some(Walls {
            part,
            boxes,
            near,
            scene,
        })
    }

    /// Whether `p` lies where a wall of another part may stand.
    fn covers(&self, p: Vec3) -> bool {
        self.boxes
            .iter()
            .any(|&(lo, hi)| p.cmpge(lo).all() && p.cmple(hi).all())
    }

    /// Whether the segment `from`–`to` (of part `own`) passes a triangle of another part
    /// (the first triangle it hits belongs to another part).
    fn blocked(&self, mesh: &Mesh, from: Vec3, to: Vec3, own: usize) -> bool {
        let Some(dir) = (to - from).try_normalize() else {
            return false;
        };
        let length = from.distance(to);
        self.scene.closest_hit(from, dir).is_some_and(|h| {
            h.t < length * (1.0 - 1e-4)
                && self.part[mesh.triangles[self.near[h.triangle]][0] as usize] != own
        })
    }
}

fn overlaps(boxes: &[(Vec3, Vec3)], lo: Vec3, hi: Vec3) -> bool {
    boxes
        .iter()
        .any(|&(a, b)| lo.cmple(b).all() && hi.cmpge(a).all())
}

fn triangle_bounds(mesh: &Mesh, t: usize) -> (Vec3, Vec3) {
    let c = mesh.triangles[t].map(|v| mesh.positions[v as usize]);
    (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]))
}

/// A copy of `mesh` with every vertex that a wall of another part divides split into one per
/// side, and how many vertices were added (0: unchanged).
pub fn split_at_walls(mesh: &Mesh) -> (Mesh, usize) {
    let Some(walls) = Walls::new(mesh) else {
        return (mesh.clone(), 0);
    };
    let part = &walls.part;
    let mut fans: Vec<Vec<(u32, u8)>> = vec![Vec::new(); mesh.positions.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for (corner, &v) in tri.iter().enumerate() {
            fans[v as usize].push((t as u32, corner as u8));
        }
    }
    let candidates: Vec<usize> = (0..mesh.positions.len())
        .filter(|&v| fans[v].len() > 1 && walls.covers(mesh.positions[v]))
        .collect();
    if candidates.is_empty() {
        return (mesh.clone(), 0);
    }
    // Vertices at one position are one point (files and crease splits duplicate them).
    let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
    let point: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            let n = ids.len() as u32;
            *ids.entry(p.to_array().map(f32::to_bits)).or_insert(n)
        })
        .collect();
    let corners = |t: usize| mesh.triangles[t].map(|v| mesh.positions[v as usize]);
    let centroid = |t: usize| corners(t).iter().sum::<Vec3>() / 3.0;
    let normal = |t: usize| crate::import::face_normal(&mesh.positions, mesh.triangles[t]);
    // Whether the lifted chord between faces `s` and `t` of part `own` passes no other part.
    let free = |s: usize, t: usize, own: usize| {
        let d = centroid(s).distance(centroid(t));
        let (from, to) = (
            centroid(s) + 0.25 * d * normal(s),
            centroid(t) + 0.25 * d * normal(t),
        );
        !walls.blocked(mesh, from, to, own)
    };
    // Per candidate, its fan's faces grouped by side (a union-find root per face).
    let sides: Vec<Vec<usize>> = candidates
        .par_iter()
        .map(|&v| {
            let fan = &fans[v];
            let mut group: Vec<usize> = (0..fan.len()).collect();
            for i in 0..fan.len() {
                for j in i + 1..fan.len() {
                    let (s, t) = (fan[i].0 as usize, fan[j].0 as usize);
                    let shared = mesh.triangles[s]
                        .iter()
                        .filter(|&&a| point[a as usize] != point[v])
                        .any(|&a| {
                            mesh.triangles[t]
                                .iter()
                                .any(|&b| point[b as usize] == point[a as usize])
                        });
                    if shared && find(&mut group, i) != find(&mut group, j) && free(s, t, part[v]) {
                        let (a, b) = (find(&mut group, i), find(&mut group, j));
                        group[a] = b;
                    }
                }
            }
            (0..fan.len()).map(|i| find(&mut group, i)).collect()
        })
        .collect();
    let mut m = mesh.clone();
    let start = m.positions.len();
    for (&v, roots) in candidates.iter().zip(&sides) {
        let mut copies: HashMap<usize, u32> = HashMap::new();
        for (&(t, corner), &root) in fans[v].iter().zip(roots) {
            if root != roots[0] {
                let copy = *copies.entry(root).or_insert_with(|| m.copy_vertex(v));
                m.triangles[t as usize][corner as usize] = copy;
            }
        }
    }
    let added = m.positions.len() - start;
    (m, added)
}

/// The root of `i` in a union-find forest.
fn find(group: &mut [usize], mut i: usize) -> usize {
    while group[i] != i {
        group[i] = group[group[i]];
        i = group[i];
    }
    i
}

/// Each vertex's connected part (a representative vertex), by index: parts that touch at a
/// position are still two.
fn parts(n: usize, triangles: &[[u32; 3]]) -> Vec<usize> {
    let mut group: Vec<usize> = (0..n).collect();
    for t in triangles {
        let [a, b, c] = t.map(|v| v as usize);
        for (x, y) in [(a, b), (b, c)] {
            let (x, y) = (find(&mut group, x), find(&mut group, y));
            group[x] = y;
        }
    }
    (0..n).map(|v| find(&mut group, v)).collect()
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;
    use crate::import::RawMesh;

    fn mesh(positions: Vec<Vec3>, indices: Vec<u32>) -> Mesh {
        let raw = RawMesh {
            positions,
            indices,
            ..Default::default()
        };
        Mesh::new(std::path::Path::new("test"), raw).unwrap()
    }

    /// A 2×2 floor of quads with a line of vertices at x = 0, facing up, and (with `wall`) a
    /// separate vertical quad standing on that line.
    fn floor(wall: Option<f32>) -> Mesh {
        let mut positions = Vec::new();
        for z in [-1.0, 0.0, 1.0] {
            for x in [-1.0, 0.0, 1.0] {
                positions.push(Vec3::new(x, 0.0, z));
            }
        }
        let mut indices = Vec::new();
        for (i, j) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let v = |di: u32, dj: u32| (j + dj) * 3 + i + di;
            indices.extend([v(0, 0), v(0, 1), v(1, 1), v(0, 0), v(1, 1), v(1, 0)]);
        }
        if let Some(height) = wall {
            let first = positions.len() as u32;
            positions.extend([
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(0.0, height, 1.0),
                Vec3::new(0.0, height, -1.0),
            ]);
            indices.extend([0, 1, 2, 0, 2, 3].map(|k| first + k));
        }
        mesh(positions, indices)
    }

    #[test]
    fn a_wall_standing_on_a_line_of_vertices_splits_them_into_one_per_side() {
        let walled = floor(Some(0.5));
        let (split, added) = split_at_walls(&walled);
        assert_eq!(added, 3, "the three floor vertices under the wall");
        // Every floor face now uses line vertices of its own side only.
        let side_of = |t: &[u32; 3]| {
            let c: Vec3 = t.iter().map(|&v| split.positions[v as usize]).sum::<Vec3>() / 3.0;
            c.x > 0.0
        };
        let mut line_vertex_sides: HashMap<u32, HashSet<bool>> = HashMap::new();
        for t in &split.triangles[..8] {
            for &v in t {
                if split.positions[v as usize].x == 0.0 {
                    line_vertex_sides.entry(v).or_default().insert(side_of(t));
                }
            }
        }
        assert_eq!(line_vertex_sides.len(), 6);
        assert!(line_vertex_sides.values().all(|sides| sides.len() == 1));
        // Positions and normals ride along: the surface is the same.
        let n = walled.positions.len();
        assert_eq!(split.positions[..n], walled.positions[..]);
        assert_eq!(split.normals[..n], walled.normals[..]);
        for v in n..split.positions.len() {
            let p = split.positions[v];
            let floor_vertex = walled.positions[..9].iter().position(|&q| q == p).unwrap();
            assert_eq!(split.normals[v], walled.normals[floor_vertex]);
        }
    }

    #[test]
    fn nothing_is_split_without_a_wall_or_on_one_part() {
        assert_eq!(split_at_walls(&floor(None)).1, 0, "one part");
        // A wall too low to block the chord over the line (a curb of 1 % of a face) and a wall
        // standing elsewhere leave the floor as it is.
        assert_eq!(split_at_walls(&floor(Some(0.01))).1, 0, "a curb");
        let mut apart = floor(Some(0.5));
        for p in &mut apart.positions[9..] {
            p.x += 3.0;
        }
        assert_eq!(split_at_walls(&apart).1, 0, "a wall standing apart");
    }
}

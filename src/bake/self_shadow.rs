//! Per-vertex self-shadow FIVs (algorithms.md §1.10): for each vertex,
//! `FIV_self = Σ_t blocked_t · L_t ω_t Δω_t` over every texel, where a texel is blocked when it
//! lies below the horizon of the vertex's faces or of its shading normal, or the ray
//! `x + ε N_f + t ω_t` hits the object itself, from a point `x` just inside the vertex's faces
//! ([`bake_point`]).
//! At run time `I = (FIV_tot − FIV_self)·N`, exact there for open and thin meshes too.
//! A vertex buried inside another part of a one-sided mesh (a handle entering a body) is never
//! seen, and its FIV blocks everything: it takes its unburied neighbours' instead
//! ([`Occluder::is_buried`]), or the visible part of its triangles would be
//! shaded towards black.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use glam::{Vec3, Vec3A};
use obvhs::triangle::Triangle;

use super::occluder::{BakeStats, LitTexels, Occluder};
use crate::env::{EnvLighting, Fiv};

/// One FIV per vertex of the occluder's mesh (in its frame, `shape` scale applied); with
/// `both_sides`, then one per vertex for its back (from `x − εN`, the lower hemisphere of `−N`
/// blocked by the surface), which a two-sided surface seen from behind needs: the front's FIV
/// dotted with `−N` subtracts the whole unblocked front hemisphere and clamps open parts black.
pub fn bake_self_shadow(
    occluder: &Occluder,
    env: &EnvLighting,
    both_sides: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<Fiv>, BakeStats) {
    let start = Instant::now();
    let lit = LitTexels::new(env);
    let instance = &occluder.scene.instances[0];
    let (mesh, transform) = (&instance.mesh, instance.transform);
    let normal_matrix = transform.matrix3.inverse().transpose();
    let eps = 1e-4 * occluder.radius;
    let world: Vec<Vec3A> = mesh
        .positions
        .iter()
        .map(|&p| transform.transform_point3a(p.into()))
        .collect();
    // The triangles around each vertex: rays into the surface nearly always hit one of them,
    // which is far cheaper to find than by traversing the BVH.
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); mesh.positions.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            ring[v as usize].push(t as u32);
        }
    }
    let rays = AtomicU64::new(0);
    let n_vertices = mesh.positions.len();
    // (vertex, side): the front of every vertex, then (with `both_sides`) every back.
    let samples: Vec<(usize, f32)> = (0..n_vertices)
        .map(|v| (v, 1.0))
        .chain((0..n_vertices).filter(|_| both_sides).map(|v| (v, -1.0)))
        .collect();
    let fivs = super::par_map_with_progress(
        &samples,
        |_| 1,
        |&(v, side)| {
            let near: Vec<Triangle> = ring[v]
                .iter()
                .map(|&t| {
                    let [a, b, c] = mesh.triangles[t as usize];
                    Triangle {
                        v0: world[a as usize],
                        v1: world[b as usize],
                        v2: world[c as usize],
                    }
                })
                .collect();
            let shading = (normal_matrix * mesh.normals[v]).normalize_or(Vec3::Y);
            let (x, face) = bake_point(Vec3::from(world[v]), &near, shading);
            let (face, shading) = (side * face, side * shading);
            // A surface point is inside the bounding sphere: every direction above both
            // horizons is cast, every other counts as blocked.
            let (fiv, count) =
                occluder.surface_fiv_at(x + face * eps, &[face, shading], &lit, eps, &near);
            // A two-sided surface has no inside: its backs are seen.
            let buried = !both_sides && occluder.is_buried(x + face * eps, face);
            rays.fetch_add(count, Ordering::Relaxed);
            (fiv, buried)
        },
        progress,
    );
    let (mut fivs, buried): (Vec<Fiv>, Vec<bool>) = fivs.into_iter().unzip();
    for side in fivs.chunks_mut(n_vertices) {
        fill_buried(side, &buried[..n_vertices], &mesh.triangles);
    }
    let stats = BakeStats {
        seconds: start.elapsed().as_secs_f64(),
        rays: rays.into_inner(),
        inside_samples: buried[..n_vertices].iter().filter(|&&b| b).count() as u64,
    };
    (fivs, stats)
}

/// Gives every buried vertex ([`Occluder::is_buried`]) the mean FIV of its unburied
/// neighbours, spreading inward ring by ring, so a triangle that enters another part of the
/// mesh is shaded on its visible part from the vertices that are seen. A vertex with no
/// unburied vertex in reach keeps its own.
fn fill_buried(fivs: &mut [Fiv], buried: &[bool], triangles: &[[u32; 3]]) {
    let mut known: Vec<bool> = buried.iter().map(|b| !b).collect();
    loop {
        let mut sums = vec![(Fiv::default(), 0u32); fivs.len()];
        for t in triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                for (to, from) in [(a as usize, b as usize), (b as usize, a as usize)] {
                    if !known[to] && known[from] {
                        let (sum, n) = &mut sums[to];
                        *sum = *sum + fivs[from];
                        *n += 1;
                    }
                }
            }
        }
        let mut filled = false;
        for (v, &(sum, n)) in sums.iter().enumerate() {
            if n > 0 {
                fivs[v] = sum * (1.0 / n as f32);
                known[v] = true;
                filled = true;
            }
        }
        if !filled {
            return;
        }
    }
}

/// Where a vertex's self-shadow FIV is baked, and its faces' normal (area-weighted; the mesh is
/// split at creases, so they face one way), whose horizon it needs besides the shading
/// normal's: that one may be smoothed across an edge and belong to no face, and the surface
/// blocks the half-space below its faces. The point moves a little into those faces (2 % of the
/// way to their mean centroid, in their plane): at a rim or at the foot of a wall the vertex
/// itself lies on the next surface, and rays from it would slip past the wall that shades the
/// face. On a smooth closed mesh the move is a tiny fraction of an edge. `shading` serves a
/// vertex whose faces are all degenerate.
pub fn bake_point(x: Vec3, ring: &[Triangle], shading: Vec3) -> (Vec3, Vec3) {
    const INSET: f32 = 0.02;
    let mut area_normal = Vec3::ZERO;
    let mut centroid = Vec3::ZERO;
    for t in ring {
        let (a, b, c) = (Vec3::from(t.v0), Vec3::from(t.v1), Vec3::from(t.v2));
        area_normal += (b - a).cross(c - a);
        centroid += (a + b + c) / 3.0;
    }
    let Some(n) = area_normal.try_normalize() else {
        return (x, shading);
    };
    // A shading normal pointing into the other half-space (a flipped file normal, an
    // inconsistent winding) says which side the mesh's author meant: keep its side.
    let n = if n.dot(shading) < 0.0 { -n } else { n };
    let to_centre = centroid / ring.len() as f32 - x;
    let tangential = to_centre - n * to_centre.dot(n);
    (x + INSET * tangential, n)
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::env::EnvPlacement;
    use crate::import::{LatLongMap, Mesh, RawMesh};

    /// An axis-aligned box's 12 triangles, wound outward, appended to `raw`.
    fn push_box(raw: &mut RawMesh, lo: Vec3, hi: Vec3) {
        let first = raw.positions.len() as u32;
        for k in 0..8 {
            raw.positions.push(Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            ));
        }
        // Each face as a quad (a, b, c, d), counter-clockwise seen from outside.
        for [a, b, c, d] in [
            [0, 4, 6, 2], // −x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // −y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // −z
            [4, 5, 7, 6], // +z
        ] {
            raw.indices
                .extend([a, b, c, a, c, d].map(|v: u32| first + v));
        }
    }

    #[test]
    fn a_rod_entering_a_box_keeps_its_light_where_it_comes_out() {
        // A rod pushed halfway into a closed box (as a teapot's handle enters its body): the
        // rod's end inside the box is buried, every ray from it hits the box's inside, so its
        // own FIV blocks everything and would darken the whole visible half of the rod's faces.
        let mut raw = RawMesh::default();
        push_box(&mut raw, Vec3::splat(-1.0), Vec3::splat(1.0));
        push_box(
            &mut raw,
            Vec3::new(0.5, -0.2, -0.2),
            Vec3::new(2.0, 0.2, 0.2),
        );
        let mesh = Arc::new(Mesh::new(std::path::Path::new("rod-in-box"), raw).unwrap());
        let occluder = Occluder::new(mesh.clone(), Vec3::ONE);
        let eps = 1e-4 * occluder.radius;
        let inside_box = |p: Vec3| p.abs().max_element() < 1.0;
        let in_rod = |p: Vec3| p.x > 0.5 && p.x < 2.0 && p.y.abs() < 0.2 && p.z.abs() < 0.2;
        for (v, (&p, &n)) in mesh.positions.iter().zip(&mesh.normals).enumerate() {
            let expected = inside_box(p) || in_rod(p);
            assert_eq!(
                occluder.is_buried(p + n * eps, n),
                expected,
                "vertex {v} at {p}, normal {n}"
            );
        }
        // In the corner of two open one-sided walls (a plate's rim) the floor sees the walls'
        // backs in three quarters of its directions, but it is seen.
        let positions = [
            (-1.0, 0.0, -1.0),
            (-1.0, 0.0, 1.0),
            (1.0, 0.0, 1.0),
            (1.0, 0.0, -1.0),
            (1.0, 0.2, 1.0),
            (1.0, 0.2, -1.0),
            (-1.0, 0.2, 1.0),
        ]
        .map(|(x, y, z)| Vec3::new(x, y, z))
        .to_vec();
        // The floor facing +y, the wall at x = 1 facing +x, the one at z = 1 facing +z.
        let indices = vec![0, 1, 2, 0, 2, 3, 3, 5, 4, 3, 4, 2, 1, 2, 4, 1, 4, 6];
        let raw = RawMesh {
            positions,
            indices,
            ..Default::default()
        };
        let walls = Arc::new(Mesh::new(std::path::Path::new("floor-and-walls"), raw).unwrap());
        let walled = Occluder::new(walls.clone(), Vec3::ONE);
        for (v, &p) in walls
            .positions
            .iter()
            .enumerate()
            .filter(|(_, p)| p.y == 0.0)
        {
            let off = p - 0.01 * Vec3::new(p.x, 0.0, p.z) + 1e-4 * Vec3::Y;
            assert!(!walled.is_buried(off, Vec3::Y), "floor vertex {v} at {p}");
        }
        let map = LatLongMap::from_texels(16, 8, vec![Vec3::ONE; 128]);
        let placement = EnvPlacement {
            rotation_y_deg: 0.0,
            intensity: 1.0,
        };
        let env = EnvLighting::new(Arc::new(map), placement, 16);
        let (fivs, stats) = bake_self_shadow(&occluder, &env, false, &|_| {});
        let buried: Vec<usize> = (0..mesh.positions.len())
            .filter(|&v| inside_box(mesh.positions[v]))
            .collect();
        assert_eq!(stats.inside_samples, buried.len() as u64);
        assert!(!buried.is_empty());
        for &v in &buried {
            // Filled from the rod's outer end (lit about π, its normals differ): not black, as
            // its own FIV (every direction hits the box's inside) made it.
            let lit = (env.fiv_total - fivs[v]).dot(mesh.normals[v]);
            assert!(lit.x > 0.3 * std::f32::consts::PI, "vertex {v}: lit {lit}");
        }
    }
}

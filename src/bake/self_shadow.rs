//! Per-vertex self-shadow FIVs (algorithms.md §1.10): for each vertex,
//! `FIV_self = Σ_t blocked_t · L_t ω_t Δω_t` over every texel, where a texel is blocked when it
//! lies below the horizon of the vertex's faces or of its shading normal, or the ray
//! `x + ε N_f + t ω_t` hits the object itself, from a point `x` just inside the vertex's faces
//! ([`bake_point`]).
//! At run time `I = (FIV_tot − FIV_self)·N`, exact there for open and thin meshes too.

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
            rays.fetch_add(count, Ordering::Relaxed);
            fiv
        },
        progress,
    );
    let stats = BakeStats {
        seconds: start.elapsed().as_secs_f64(),
        rays: rays.into_inner(),
        inside_samples: 0,
    };
    (fivs, stats)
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

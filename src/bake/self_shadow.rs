//! Per-vertex self-shadow FIVs (algorithms.md §1.10): for each vertex,
//! `FIV_self = Σ_t blocked_t · L_t ω_t Δω_t` over every texel, where a texel is blocked when it
//! lies below the vertex's horizon or the ray `x_v + ε N_v + t ω_t` hits the object itself.
//! At run time `I = (FIV_tot − FIV_self)·N`, exact at the vertex for open and thin meshes too.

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
            let x = Vec3::from(world[v]);
            let n: Vec3 = side * (normal_matrix * mesh.normals[v]).normalize_or(Vec3::Y);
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
            // A surface point is inside the bounding sphere: every direction above its horizon
            // is cast, every one below counts as blocked.
            let (fiv, count) = occluder.surface_fiv_at(x + n * eps, n, &lit, eps, &near);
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

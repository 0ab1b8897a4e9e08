//! Per-vertex self-shadow FIVs (algorithms.md §1.10): for each vertex,
//! `FIV_self = Σ_t hit(x_v + ε N_v, ω_t) · L_t ω_t Δω_t` over every texel (lower hemisphere
//! included), against the object itself. At run time `I = (FIV_tot − FIV_self)·N`.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use super::occluder::{lit_texels, BakeStats, Occluder};
use crate::env::{EnvLighting, Fiv};

/// One FIV per vertex of the occluder's mesh (in its frame, `shape` scale applied).
pub fn bake_self_shadow(
    occluder: &Occluder,
    env: &EnvLighting,
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<Fiv>, BakeStats) {
    let start = Instant::now();
    let lit = lit_texels(env);
    let instance = &occluder.scene.instances[0];
    let (mesh, transform) = (&instance.mesh, instance.transform);
    let normal_matrix = transform.matrix3.inverse().transpose();
    let eps = 1e-4 * occluder.radius;
    let rays = AtomicU64::new(0);
    let fivs = mesh
        .positions
        .par_iter()
        .zip(&mesh.normals)
        .map(|(&p, &n)| {
            let x = transform.transform_point3(p);
            let n: Vec3 = (normal_matrix * n).normalize_or(Vec3::Y);
            // A surface point is inside the bounding sphere, so every direction is cast (the
            // lower hemisphere is blocked by the object itself).
            let (fiv, count) = occluder.fiv_at(x + n * eps, &lit, eps);
            rays.fetch_add(count, Ordering::Relaxed);
            progress(1);
            fiv
        })
        .collect();
    let stats = BakeStats {
        seconds: start.elapsed().as_secs_f64(),
        rays: rays.into_inner(),
        inside_samples: 0,
    };
    (fivs, stats)
}

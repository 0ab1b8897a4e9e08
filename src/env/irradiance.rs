//! Brute-force irradiance cube map `E(N)` and the fullsphere irradiance vector `FIV_tot`
//! (algorithms.md §1.3): plain sums over every texel of the radiance cube map.

use glam::Vec3;
use rayon::prelude::*;

use super::cubemap::{CubeLayout, CubeMap};
use super::Fiv;

/// Each texel's radiance times its solid angle: the weight every irradiance sum uses.
pub fn weighted_radiance(radiance: &CubeMap, layout: &CubeLayout) -> Vec<Vec3> {
    radiance
        .texels
        .iter()
        .zip(&layout.solid_angles)
        .map(|(&l, &w)| l * w)
        .collect()
}

/// `E(N) = Σ_t L_t max(0, N·ω_t) Δω_t` for the centre normal of every texel of `out_layout`.
pub fn irradiance_cube(weighted: &[Vec3], layout: &CubeLayout, out_layout: &CubeLayout) -> CubeMap {
    let texels = out_layout
        .directions
        .par_iter()
        .map(|&normal| irradiance(normal, weighted, layout))
        .collect();
    CubeMap {
        n: out_layout.n,
        texels,
    }
}

/// Unoccluded irradiance for one normal (f64 accumulation: thousands of terms).
pub fn irradiance(normal: Vec3, weighted: &[Vec3], layout: &CubeLayout) -> Vec3 {
    let mut sum = glam::DVec3::ZERO;
    for (&w, &d) in weighted.iter().zip(&layout.directions) {
        let c = normal.dot(d);
        if c > 0.0 {
            sum += (w * c).as_dvec3();
        }
    }
    sum.as_vec3()
}

/// `FIV_tot = Σ_t L_t ω_t Δω_t`, per colour channel.
pub fn fiv_total(weighted: &[Vec3], layout: &CubeLayout) -> Fiv {
    let mut acc = [glam::DVec3::ZERO; 3];
    for (&w, &d) in weighted.iter().zip(&layout.directions) {
        for (c, a) in acc.iter_mut().enumerate() {
            *a += (d * w[c]).as_dvec3();
        }
    }
    Fiv(acc.map(|a| a.as_vec3()))
}

//! Brute-force ground truth (algorithms.md §1.12): per pixel, primary visibility, then
//! `E = Σ_t L(ω_t) V(p, ω_t) max(0, N·ω_t) Δω_t` over every cube texel, each with a shadow ray
//! against all scene geometry. The reference every other method is measured against.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use crate::env::EnvLighting;
use crate::hdr::HdrImage;
use crate::raycast::RayScene;
use crate::render::{Camera, RenderStats};
use crate::shading::diffuse_radiance;
use crate::shading::material::surface_albedo;

/// Options of the ground-truth render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroundTruthOptions {
    /// Sub-samples per pixel axis on a regular grid (1 = the pixel centre); the pixel value is
    /// their mean (a box filter, as conventions.md asks).
    pub samples_per_axis: usize,
}

impl Default for GroundTruthOptions {
    fn default() -> Self {
        GroundTruthOptions {
            samples_per_axis: 1,
        }
    }
}

/// The ground-truth shading of one scene under one environment.
pub struct GroundTruth<'a> {
    pub geometry: &'a RayScene,
    pub env: &'a EnvLighting,
    /// Cube texels with any light, as `(direction, L·Δω)`: dark texels cast no rays.
    lit: Vec<(Vec3, Vec3)>,
}

impl<'a> GroundTruth<'a> {
    pub fn new(geometry: &'a RayScene, env: &'a EnvLighting) -> GroundTruth<'a> {
        let lit = env
            .layout
            .directions
            .iter()
            .zip(&env.weighted)
            .filter(|(_, w)| w.max_element() > 0.0)
            .map(|(&d, &w)| (d, w))
            .collect();
        GroundTruth { geometry, env, lit }
    }

    /// Irradiance at `p` with unit normal `n` on instance `instance`; also returns the number of
    /// shadow rays cast. `p` should already be offset off the surface.
    pub fn irradiance(&self, p: Vec3, n: Vec3, instance: usize) -> (Vec3, u64) {
        let mut sum = glam::DVec3::ZERO;
        let mut rays = 0u64;
        for &(d, w) in &self.lit {
            let c = n.dot(d);
            if c <= 0.0 {
                continue;
            }
            rays += 1;
            if !self.geometry.occluded(p, d, instance) {
                sum += (w * c).as_dvec3();
            }
        }
        (sum.as_vec3(), rays)
    }

    /// Radiance along the camera ray `(origin, dir)`, and the shadow rays it cost; `neighbours`
    /// are the directions one sub-sample step to the right and below (the texture footprint).
    pub fn radiance(&self, origin: Vec3, dir: Vec3, neighbours: Option<[Vec3; 2]>) -> (Vec3, u64) {
        let Some(hit) = self.geometry.closest_hit(origin, dir) else {
            return (self.env.background(dir), 0);
        };
        let inst = &self.geometry.instances[hit.instance];
        let Some(n) = hit.facing_normal(dir, inst.two_sided) else {
            return (Vec3::ZERO, 0);
        };
        // Offset toward the side being shaded, along the true face normal.
        let ng = if hit.geometric_normal.dot(dir) > 0.0 {
            -hit.geometric_normal
        } else {
            hit.geometric_normal
        };
        let p = hit.position + ng * self.geometry.ray_offset();
        let (e, rays) = self.irradiance(p, n, hit.instance);
        let albedo = surface_albedo(inst, &hit, origin, neighbours);
        (diffuse_radiance(albedo, e), rays)
    }

    /// Renders the full frame. `progress` is called with the number of rows just finished.
    pub fn render(
        &self,
        camera: &Camera,
        options: GroundTruthOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (HdrImage, RenderStats) {
        let start = Instant::now();
        let k = options.samples_per_axis.max(1);
        let shadow_rays = AtomicU64::new(0);
        let mut image = HdrImage::new(camera.width, camera.height);
        image
            .pixels
            .par_chunks_mut(camera.width)
            .enumerate()
            .for_each(|(y, row)| {
                let mut rays = 0;
                for (x, px) in row.iter_mut().enumerate() {
                    let mut sum = Vec3::ZERO;
                    for sy in 0..k {
                        for sx in 0..k {
                            let fx = x as f32 + (sx as f32 + 0.5) / k as f32;
                            let fy = y as f32 + (sy as f32 + 0.5) / k as f32;
                            // A sub-sample's footprint: one sub-sample step (a pixel at k = 1,
                            // taken within the pixel's quad as the GPU and the CPU twin take it).
                            let steps = Camera::quad_neighbour_steps(x, y).map(|s| s / k as f32);
                            let (d, neighbours) = camera.ray_with_neighbours(fx, fy, steps);
                            let (l, r) = self.radiance(camera.origin, d, Some(neighbours));
                            sum += l;
                            rays += r;
                        }
                    }
                    *px = sum / (k * k) as f32;
                }
                shadow_rays.fetch_add(rays, Ordering::Relaxed);
                progress(1);
            });
        let stats = RenderStats {
            seconds: start.elapsed().as_secs_f64(),
            primary_rays: (camera.width * camera.height * k * k) as u64,
            shadow_rays: shadow_rays.into_inner(),
        };
        (image, stats)
    }
}

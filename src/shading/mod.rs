//! Shading math shared by every renderer (CPU and, later, GPU). The Lambertian `1/π` lives here
//! and nowhere else.

pub mod grid_lookup;
pub mod light_shadow;
pub mod material;
pub mod occlusion;
pub mod overlap;
pub mod shadow_fit;
pub mod support;

use glam::Vec3;

/// Outgoing radiance of a diffuse surface: `albedo / π · E`.
pub fn diffuse_radiance(albedo: Vec3, irradiance: Vec3) -> Vec3 {
    albedo * irradiance * std::f32::consts::FRAC_1_PI
}

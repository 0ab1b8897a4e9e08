//! Rendering: the camera and the renderers (ray casting itself lives in [`crate::raycast`]).

mod backend;
mod camera;
pub mod cpu;
pub mod gpu;

pub use backend::{Backend, FivDevice};
pub use camera::Camera;

/// What a render cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderStats {
    pub seconds: f64,
    pub primary_rays: u64,
    pub shadow_rays: u64,
}

impl RenderStats {
    /// Rays (primary + shadow) per second.
    pub fn rays_per_second(&self) -> f64 {
        (self.primary_rays + self.shadow_rays) as f64 / self.seconds.max(1e-9)
    }
}

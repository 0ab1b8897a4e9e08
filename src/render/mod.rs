//! Rendering: the camera and the renderers (ray casting itself lives in [`crate::raycast`]).

mod backend;
mod camera;
pub mod cpu;
pub mod gpu;

pub use backend::{Backend, FivDevice};
pub use camera::Camera;

/// Which parts of a FIV frame's irradiance are shown: both (the frame), or, to look at the
/// split, only the FIV path over the map without its lights, or only the lights.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LightTerms {
    #[default]
    All,
    Residual,
    Lights,
}

impl LightTerms {
    /// The shader's code for it (`Frame.terms`).
    pub fn code(self) -> u32 {
        match self {
            LightTerms::All => 0,
            LightTerms::Residual => 1,
            LightTerms::Lights => 2,
        }
    }
}

/// What a render cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderStats {
    pub seconds: f64,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    /// Pixels (and blocks' far corners; on the GPU its lattice's corners and middles) whose
    /// occluders' shadows the FIV renderer worked out for themselves; the rest of the pixels
    /// blended theirs (`fiv.shadow_step`).
    pub shaded_shadows: u64,
}

impl RenderStats {
    /// Rays (primary + shadow) per second.
    pub fn rays_per_second(&self) -> f64 {
        (self.primary_rays + self.shadow_rays) as f64 / self.seconds.max(1e-9)
    }
}

//! The HDR frame every renderer produces: linear Rec.709 radiance, row 0 at the top.

use glam::Vec3;

#[derive(Debug, Clone, PartialEq)]
pub struct HdrImage {
    pub width: usize,
    pub height: usize,
    /// Row-major, `pixels[y * width + x]`.
    pub pixels: Vec<Vec3>,
}

impl HdrImage {
    pub fn new(width: usize, height: usize) -> HdrImage {
        HdrImage {
            width,
            height,
            pixels: vec![Vec3::ZERO; width * height],
        }
    }

    pub fn at(&self, x: usize, y: usize) -> Vec3 {
        self.pixels[y * self.width + x]
    }
}

/// Rec.709 luminance (conventions.md).
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

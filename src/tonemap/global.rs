//! Reinhard et al. 2002 global operator (algorithms.md §3.1, conventions.md):
//! `L = a / L̄_w · L_w`, `L_d = L (1 + L / L_white²) / (1 + L)`, colour carried as `RGB · L_d / L_w`.

use glam::Vec3;

use crate::hdr::{luminance, HdrImage};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalParams {
    /// The key `a`: the value the log-average luminance maps to.
    pub key: f32,
    /// Luminance (after scaling by the key) mapped to white; `None` is `L/(1+L)`.
    pub l_white: Option<f32>,
    /// `δ` in the log-average.
    pub delta: f32,
}

impl Default for GlobalParams {
    fn default() -> Self {
        GlobalParams {
            key: 0.18,
            l_white: None,
            delta: 1e-5,
        }
    }
}

/// `L̄_w = exp(mean(ln(δ + L_w)))`, with `L_w ≤ 0` (and non-finite values) taken as 0.
pub fn log_average_luminance(image: &HdrImage, delta: f32) -> f32 {
    if image.pixels.is_empty() {
        return 0.0;
    }
    let sum: f64 = image
        .pixels
        .iter()
        .map(|&c| {
            let y = luminance(c);
            let y = if y.is_finite() && y > 0.0 { y } else { 0.0 };
            ((delta + y) as f64).ln()
        })
        .sum();
    (sum / image.pixels.len() as f64).exp() as f32
}

/// Display values in `[0, 1]` (linear, before the sRGB encoding).
pub fn reinhard_global(image: &HdrImage, params: GlobalParams) -> HdrImage {
    let avg = log_average_luminance(image, params.delta);
    let scale = params.key / avg.max(f32::MIN_POSITIVE);
    let inv_white2 = params.l_white.map_or(0.0, |w| 1.0 / (w * w));
    let pixels = image
        .pixels
        .iter()
        .map(|&c| {
            let y = luminance(c);
            if !(y.is_finite() && y > 0.0) {
                return Vec3::ZERO;
            }
            let l = scale * y;
            let ld = l * (1.0 + l * inv_white2) / (1.0 + l);
            (c.max(Vec3::ZERO) * (ld / y)).clamp(Vec3::ZERO, Vec3::ONE)
        })
        .collect();
    HdrImage {
        width: image.width,
        height: image.height,
        pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_image_maps_to_the_formula() {
        let img = HdrImage {
            width: 4,
            height: 2,
            pixels: vec![Vec3::splat(2.0); 8],
        };
        let out = reinhard_global(&img, GlobalParams::default());
        // L̄ = δ + 2 (up to δ), so L = 0.18·2/(2+δ) and L_d = L/(1+L); grey stays grey.
        let l = 0.18 * 2.0 / (2.0 + 1e-5);
        let expected = l / (1.0 + l);
        for p in &out.pixels {
            assert!(
                (p.x - expected).abs() < 1e-5 && (p.y - p.x).abs() < 1e-6,
                "{p}"
            );
        }
    }

    #[test]
    fn bad_pixels_never_give_nan() {
        let img = HdrImage {
            width: 4,
            height: 1,
            pixels: vec![
                Vec3::new(f32::NAN, 1.0, 1.0),
                Vec3::splat(-1.0),
                Vec3::splat(f32::INFINITY),
                Vec3::ZERO,
            ],
        };
        let out = reinhard_global(&img, GlobalParams::default());
        assert!(out
            .pixels
            .iter()
            .all(|p| p.is_finite() && p.min_element() >= 0.0));
    }
}

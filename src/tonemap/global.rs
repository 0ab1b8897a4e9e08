//! The log-average luminance (the scene's key) and the global operator's tests.

/// `L̄_w = exp(mean(ln(δ + L_w)))` over sanitised luminances (≥ 0, finite).
pub fn log_average_luminance(luminance: &[f32], delta: f32) -> f32 {
    use rayon::prelude::*;
    if luminance.is_empty() {
        return 0.0;
    }
    // A parallel reduction in f64: a 16k-wide image has hundreds of millions of terms.
    let sum: f64 = luminance
        .par_iter()
        .map(|&y| ((delta + y) as f64).ln())
        .sum();
    (sum / luminance.len() as f64).exp() as f32
}

#[cfg(test)]
mod tests {
    use super::super::*;
    use glam::Vec3;

    #[test]
    fn constant_image_maps_to_the_formula() {
        let img = HdrImage {
            width: 4,
            height: 2,
            pixels: vec![Vec3::splat(2.0); 8],
        };
        // L̄ = δ + 2, so L = 0.18·2/(2+δ) and L_d = L/(1+L); grey stays grey.
        let l = 0.18 * 2.0 / (2.0 + 1e-5);
        let expected = l / (1.0 + l);
        for op in [Operator::Global, Operator::Local, Operator::Selective] {
            let out = tonemap(
                &img,
                &TonemapParams {
                    operator: op,
                    ..Default::default()
                },
            );
            for p in &out.display.pixels {
                assert!(
                    (p.x - expected).abs() < 1e-5 && (p.y - p.x).abs() < 1e-6,
                    "{op:?}: {p}"
                );
            }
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
        for op in [Operator::Global, Operator::Local, Operator::Selective] {
            let out = tonemap(
                &img,
                &TonemapParams {
                    operator: op,
                    ..Default::default()
                },
            );
            assert!(
                out.display
                    .pixels
                    .iter()
                    .all(|p| p.is_finite() && p.min_element() >= 0.0),
                "{op:?}"
            );
        }
    }
}

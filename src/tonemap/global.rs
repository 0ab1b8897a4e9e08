//! The log-average luminance (the scene's key) and the global operator's tests.

/// `L̄_w = exp(mean(ln(δ + L_w)))` over sanitised luminances (≥ 0, finite).
pub fn log_average_luminance(luminance: &[f32], delta: f32) -> f32 {
    use rayon::prelude::*;
    if luminance.is_empty() {
        return 0.0;
    }
    // A parallel reduction in f64: a 16k-wide image has hundreds of millions of terms.
    let sum: f64 = luminance
        .par_chunks(LOG_CHUNK)
        .map(|chunk| log_sum(chunk, delta))
        .sum();
    (sum / luminance.len() as f64).exp() as f32
}

/// Values a parallel task of [`log_average_luminance`] takes.
const LOG_CHUNK: usize = 4096;

/// `Σ ln(δ + y)` over `values`, as a product: the terms are multiplied in `f64`, four at a time,
/// and the product's binary exponent moved into an integer after each four, so one `ln` is
/// taken per call instead of one per pixel (the `ln` was a fifth of the global operator's time).
/// Exact but for the product's rounding, 2⁻⁵³ relative per term (about 1e-16 of a pixel's
/// log), far below the `f32` the result ends in; four terms of at least 2⁻¹⁴⁹ and at most
/// 2¹²⁸ each keep the product a normal `f64`. A zero term gives −∞, as its `ln` does.
fn log_sum(values: &[f32], delta: f32) -> f64 {
    const EXPONENT: u64 = 0x7ff << 52;
    let (mut mantissa, mut exponent) = (1.0f64, 0i64);
    for four in values.chunks(4) {
        for &y in four {
            mantissa *= (delta + y) as f64;
        }
        if mantissa == 0.0 || !mantissa.is_finite() {
            // Not a product of positive finite terms: the logs' sum says what it is.
            return values.iter().map(|&y| ((delta + y) as f64).ln()).sum();
        }
        let bits = mantissa.to_bits();
        exponent += ((bits & EXPONENT) >> 52) as i64 - 1023;
        mantissa = f64::from_bits((bits & !EXPONENT) | (1023 << 52));
    }
    exponent as f64 * std::f64::consts::LN_2 + mantissa.ln()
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

    /// The product's exponent bookkeeping gives the sum of the logs: luminances over the whole
    /// `f32` range, subnormal to huge, and zeros (−∞, as `ln 0`).
    #[test]
    fn the_log_sum_is_the_sum_of_the_logs() {
        let mut state = 0x9e37_79b9_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        for delta in [1e-5f32, 0.0, 1.0] {
            for len in [1usize, 3, 4, 5, 4096, 10_000] {
                let values: Vec<f32> = (0..len)
                    .map(|_| {
                        let bits = next() % 0x7f00_0000; // finite, non-negative, some subnormal
                        f32::from_bits(bits).max(f32::MIN_POSITIVE * (next() % 2) as f32)
                    })
                    .collect();
                let exact: f64 = values.iter().map(|&y| ((delta + y) as f64).ln()).sum();
                let fast = super::super::global::log_sum(&values, delta);
                assert!(
                    (fast - exact).abs() <= 1e-12 * exact.abs().max(1.0),
                    "δ {delta}, {len} values: {fast} against {exact}"
                );
            }
        }
        assert_eq!(
            super::super::global::log_sum(&[1.0, 0.0, 2.0], 0.0),
            f64::NEG_INFINITY
        );
        let avg = log_average_luminance(&[0.5; 9999], 0.0);
        assert!((avg - 0.5).abs() < 1e-7, "{avg}");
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

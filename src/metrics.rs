//! Image error measures (conventions.md): NRMSE against a reference, and a false-colour
//! difference image.

use glam::Vec3;

use crate::hdr::HdrImage;

/// `sqrt(mean((ref − img)²)) / (max(ref) − min(ref))`, pooled over all pixels and the three
/// channels, on linear values.
pub fn nrmse(reference: &HdrImage, image: &HdrImage) -> Result<f64, String> {
    if (reference.width, reference.height) != (image.width, image.height) {
        return Err(format!(
            "image sizes differ: {}x{} vs {}x{}",
            reference.width, reference.height, image.width, image.height
        ));
    }
    let (mut sum, mut lo, mut hi) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for (r, i) in reference.pixels.iter().zip(&image.pixels) {
        for c in 0..3 {
            let (a, b) = (r[c] as f64, i[c] as f64);
            sum += (a - b) * (a - b);
            lo = lo.min(a);
            hi = hi.max(a);
        }
    }
    let n = (reference.pixels.len() * 3).max(1) as f64;
    let range = hi - lo;
    if range <= 0.0 {
        return Err("the reference image is constant: NRMSE is undefined".into());
    }
    Ok((sum / n).sqrt() / range)
}

/// Display values of the per-pixel mean absolute error, black (0) → blue → green → yellow →
/// red (the largest error in the image, or `vmax`).
pub fn difference_image(reference: &HdrImage, image: &HdrImage, vmax: Option<f32>) -> HdrImage {
    let err: Vec<f32> = reference
        .pixels
        .iter()
        .zip(&image.pixels)
        .map(|(r, i)| ((*r - *i).abs().element_sum() / 3.0).min(f32::MAX))
        .collect();
    let top = vmax
        .unwrap_or_else(|| err.iter().copied().fold(0.0, f32::max))
        .max(1e-30);
    let ramp = [
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
    ];
    let pixels = err
        .iter()
        .map(|&e| {
            let t = (e / top).clamp(0.0, 1.0) * (ramp.len() - 1) as f32;
            let k = (t.floor() as usize).min(ramp.len() - 2);
            ramp[k].lerp(ramp[k + 1], t - k as f32)
        })
        .collect();
    HdrImage {
        width: reference.width,
        height: reference.height,
        pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nrmse_of_a_known_pair() {
        let r = HdrImage {
            width: 2,
            height: 1,
            pixels: vec![Vec3::ZERO, Vec3::splat(2.0)],
        };
        let i = HdrImage {
            width: 2,
            height: 1,
            pixels: vec![Vec3::splat(0.5), Vec3::splat(2.0)],
        };
        // sqrt((3·0.25)/6) / 2
        assert!((nrmse(&r, &i).unwrap() - (0.125f64).sqrt() / 2.0).abs() < 1e-12);
        assert_eq!(nrmse(&r, &r).unwrap(), 0.0);
        assert!(nrmse(&i, &HdrImage::new(3, 1)).is_err());
        let d = difference_image(&r, &i, None);
        assert_eq!(d.pixels[0], Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(d.pixels[1], Vec3::ZERO);
    }
}

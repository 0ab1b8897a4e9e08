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

/// FLIP (Andersson et al. 2020, NVIDIA's reference code through the `nv-flip` crate) between two
/// display images (linear values in `[0, 1]`, sRGB-encoded to 8 bits as the PNG writer does).
#[derive(Debug, Clone, PartialEq)]
pub struct FlipStats {
    pub mean: f32,
    /// Share of pixels whose FLIP error exceeds 0.1 (the thesis's VDP-style "% of pixels").
    pub above_0_1: f32,
    /// The per-pixel error map, row-major.
    pub map: Vec<f32>,
}

/// FLIP of `test` against `reference` at the crate's default viewing conditions (0.7 m from a
/// 0.7 m wide 3840-pixel monitor: 67 pixels per degree).
pub fn flip(reference: &HdrImage, test: &HdrImage) -> Result<FlipStats, String> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(format!(
            "image sizes differ: {}x{} vs {}x{}",
            reference.width, reference.height, test.width, test.height
        ));
    }
    if reference.pixels.is_empty() {
        return Err("FLIP of an empty image".into());
    }
    let encode = |img: &HdrImage| {
        let bytes: Vec<u8> = img
            .pixels
            .iter()
            .flat_map(|c| c.to_array().map(crate::output::srgb_encode))
            .collect();
        nv_flip::FlipImageRgb8::with_data(img.width as u32, img.height as u32, &bytes)
    };
    let map = nv_flip::flip(
        encode(reference),
        encode(test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    )
    .to_vec();
    let n = map.len() as f32;
    Ok(FlipStats {
        mean: map.iter().sum::<f32>() / n,
        above_0_1: map.iter().filter(|&&e| e > 0.1).count() as f32 / n,
        map,
    })
}

#[cfg(test)]
mod flip_tests {
    use super::*;

    #[test]
    fn flip_is_zero_for_identical_images_and_large_for_inverted_ones() {
        let img = HdrImage {
            width: 32,
            height: 16,
            pixels: (0..512)
                .map(|i| Vec3::splat((i % 32) as f32 / 31.0))
                .collect(),
        };
        let same = flip(&img, &img).unwrap();
        assert_eq!((same.mean, same.above_0_1), (0.0, 0.0));
        let inverted = HdrImage {
            pixels: img.pixels.iter().map(|c| Vec3::ONE - *c).collect(),
            ..img.clone()
        };
        let far = flip(&img, &inverted).unwrap();
        assert!(far.mean > 0.3 && far.above_0_1 > 0.8, "{far:?}");
        assert!(flip(&img, &HdrImage::new(3, 3)).is_err());
    }
}

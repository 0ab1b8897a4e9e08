//! The GPU tone mappers against the CPU reference (lavapipe in CI): every operator on a shipped
//! photograph and on synthetic images, bad pixels, and the smallest image. Needs an adapter
//! (fails without one unless `FIV_ALLOW_NO_GPU=1`, which then says it checked nothing).

mod common;

use common::*;
use fiv::hdr::HdrImage;
use fiv::tonemap::gpu::GpuTonemapper;
use fiv::tonemap::selective::Detector;
use fiv::tonemap::{tonemap, Operator, TonemapParams};
use glam::Vec3;

/// Every operator, the selective one with each detector.
fn every_setting() -> Vec<TonemapParams> {
    let op = |operator, detector| {
        let mut p = TonemapParams {
            operator,
            ..TonemapParams::default()
        };
        p.selective.detector = detector;
        p
    };
    vec![
        op(Operator::Global, Detector::Departure),
        op(Operator::Local, Detector::Departure),
        op(Operator::Selective, Detector::Departure),
        op(Operator::Selective, Detector::Sobel),
    ]
}

fn photo(name: &str) -> HdrImage {
    hdr_image(&scenes().join("photos").join(name))
}

/// (mean |Δ|, share of pixels off by more than 1/255 in any channel) between display images.
fn difference(a: &HdrImage, b: &HdrImage) -> (f32, f32) {
    let mut sum = 0.0;
    let mut off = 0;
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        let d = (*x - *y).abs();
        sum += d.x + d.y + d.z;
        if d.max_element() > 1.0 / 255.0 {
            off += 1;
        }
    }
    let n = a.pixels.len() as f32;
    (sum / (3.0 * n), off as f32 / n)
}

#[test]
fn every_operator_matches_the_cpu_on_a_photograph() {
    let Some(ctx) = gpu() else { return };
    let tm = GpuTonemapper::new(&ctx).unwrap();
    let image = photo("Desk.exr");
    for p in every_setting() {
        let op = (p.operator, p.selective.detector);
        let cpu = tonemap(&image, &p);
        let out = tm.tonemap(&image, &p).unwrap();
        let (gpu, fraction) = (out.display, out.local_fraction);
        if let (Some(a), Some(b)) = (&cpu.mask, &out.mask) {
            let worst = a
                .data
                .iter()
                .zip(&b.data)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f32::max);
            assert!(worst < 1e-3, "mask differs by {worst}");
        }
        assert_eq!(cpu.mask.is_some(), out.mask.is_some());
        let (mean, off) = difference(&cpu.display, &gpu);
        let flip = fiv::metrics::flip(&cpu.display, &gpu).unwrap();
        eprintln!(
            "{op:?}: mean |Δ| {mean:.2e}, {:.3} % of pixels off by > 1/255, FLIP mean {:.2e}, \
             local tiles CPU {:.3} GPU {fraction:.3}",
            100.0 * off,
            flip.mean,
            cpu.local_fraction
        );
        assert!(mean < 1e-4, "{op:?}: mean |Δ| {mean}");
        assert!(off < 1e-3, "{op:?}: {off} of pixels off by more than 1/255");
        assert!(flip.mean < 1e-3, "{op:?}: FLIP {}", flip.mean);
        assert!((fraction - cpu.local_fraction).abs() < 0.01);
    }
}

#[test]
fn bad_pixels_and_tiny_images_give_finite_output() {
    let Some(ctx) = gpu() else { return };
    let tm = GpuTonemapper::new(&ctx).unwrap();
    let mut image = HdrImage::new(40, 24);
    for (i, px) in image.pixels.iter_mut().enumerate() {
        *px = match i % 7 {
            0 => Vec3::splat(f32::NAN),
            1 => Vec3::new(f32::INFINITY, 1.0, 1.0),
            2 => Vec3::new(-3.0, 0.5, 0.5),
            3 => Vec3::ZERO,
            _ => Vec3::splat((i % 13) as f32 * 10.0),
        };
    }
    let one = HdrImage {
        width: 1,
        height: 1,
        pixels: vec![Vec3::new(2.0, 1.0, 0.5)],
    };
    for p in every_setting() {
        let op = (p.operator, p.selective.detector);
        for img in [&image, &one] {
            let gpu = tm.tonemap(img, &p).unwrap().display;
            let cpu = tonemap(img, &p);
            assert!(gpu
                .pixels
                .iter()
                .all(|c| c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0));
            let (mean, _) = difference(&cpu.display, &gpu);
            assert!(mean < 1e-4, "{op:?} {}x{}: {mean}", img.width, img.height);
        }
    }
}

/// The local operator at a vertical step edge, against Reinhard 2002's formulas evaluated
/// independently of the tone mapper's code: each centre Gaussian's share across the edge in
/// closed form (the normal CDF, exact for a piecewise-constant image), the scale chosen by
/// the paper's activity test, and `L_d = L / (1 + V_1)`. Far from the edge both sides reduce to
/// the global curve `L/(1+L)`; next to it the dark side is burnt and the bright side dodged.
#[test]
fn the_local_operator_at_a_step_edge_matches_its_gaussian_sums() {
    let (w, h, edge) = (256usize, 32usize, 128usize);
    let (dark, bright) = (0.05f32, 5.0f32);
    let mut image = HdrImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            image.pixels[y * w + x] = Vec3::splat(if x < edge { dark } else { bright });
        }
    }
    let mut p = TonemapParams {
        operator: Operator::Local,
        ..TonemapParams::default()
    };
    // With the log-average pinned to the key, scaled luminance is the pixel's own.
    p.log_average = Some(p.local.key);
    let (key, phi, epsilon, n) = (p.local.key, p.local.phi, p.local.epsilon, p.local.scales);
    // V_1 at pixel x for σ: the image is piecewise constant over its pixels, so the Gaussian's
    // share beyond the edge (at x = edge − ½ in pixel-centre coordinates) is Φ((x − edge + ½)/σ).
    let centre = |x: usize, sigma: f64| {
        let t = 0.5 * (1.0 + libm::erf((x as f64 - edge as f64 + 0.5) / (sigma * 2f64.sqrt())));
        dark as f64 * (1.0 - t) + bright as f64 * t
    };
    let expected = |x: usize| {
        let l = if x < edge { dark } else { bright } as f64;
        let scale = |i: usize| 1.6f64.powi(i as i32);
        let sharpen = 2f64.powf(phi as f64) * key as f64;
        let mut v = centre(x, scale(n - 1) / 4.0);
        for i in 0..n - 1 {
            let (v1, v2) = (centre(x, scale(i) / 4.0), centre(x, scale(i + 1) / 4.0));
            if ((v1 - v2) / (sharpen / (scale(i) * scale(i)) + v1)).abs() > epsilon as f64 {
                v = v1;
                break;
            }
        }
        l / (1.0 + v)
    };
    let check = |who: &str, display: &HdrImage| {
        let y = h / 2;
        let mut worst = (0.0f64, 0);
        for x in 0..w {
            // Display values clamp at white (the dodged pixel by the edge exceeds it).
            let d = (display.pixels[y * w + x].x as f64 - expected(x).min(1.0)).abs();
            if d > worst.0 {
                worst = (d, x);
            }
        }
        assert!(
            worst.0 < 2e-4,
            "{who}: off by {:.2e} at x = {}",
            worst.0,
            worst.1
        );
        // The analytic picture itself: global far away, burnt and dodged at the edge.
        let global = |l: f64| l / (1.0 + l);
        assert!((expected(0) - global(dark as f64)).abs() < 1e-4);
        assert!((expected(w - 1) - global(bright as f64)).abs() < 1e-4);
        assert!(
            expected(edge - 1) < 0.8 * global(dark as f64),
            "burnt next to the edge"
        );
        assert!(
            expected(edge) > 1.05 * global(bright as f64),
            "dodged next to the edge"
        );
    };
    check("cpu", &tonemap(&image, &p).display);
    let Some(ctx) = gpu() else { return };
    let out = GpuTonemapper::new(&ctx)
        .unwrap()
        .tonemap(&image, &p)
        .unwrap();
    check("gpu", &out.display);
}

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

//! Tone mapping: analytic cases for the global, local and selective operators, degenerate
//! inputs, and the `fiv tonemap` command.

mod common;

use common::*;
use fiv::hdr::HdrImage;
use fiv::tonemap::{tonemap, Operator, TonemapParams};
use glam::Vec3;

fn params(op: Operator) -> TonemapParams {
    TonemapParams {
        operator: op,
        ..Default::default()
    }
}

/// `w × h`, luminance 1 left of `edge` and 100 from it on (grey).
fn step(w: usize, h: usize, edge: usize) -> HdrImage {
    let pixels = (0..w * h)
        .map(|i| Vec3::splat(if i % w < edge { 1.0 } else { 100.0 }))
        .collect();
    HdrImage {
        width: w,
        height: h,
        pixels,
    }
}

#[test]
fn a_step_edge_gets_local_contrast_the_global_operator_lacks() {
    let img = step(256, 64, 128);
    let global = tonemap(&img, &params(Operator::Global)).display;
    let local = tonemap(&img, &params(Operator::Local)).display;
    let (near_dark, far_dark) = (global.at(126, 32).x, global.at(10, 32).x);
    assert_eq!(
        near_dark, far_dark,
        "the global curve depends on the pixel alone"
    );
    // Dodging and burning: next to the bright side the dark side is pushed darker (its surround
    // is brighter), next to the dark side the bright side is pushed brighter.
    let (near, far) = (local.at(126, 32).x, local.at(10, 32).x);
    assert!(
        near < 0.95 * far,
        "dark side: {near} near the edge vs {far} far from it"
    );
    let (near, far) = (local.at(129, 32).x, local.at(245, 32).x);
    assert!(
        near > 1.01 * far,
        "bright side: {near} near the edge vs {far} far from it"
    );
}

#[test]
fn far_from_edges_selective_equals_local_equals_the_global_curve() {
    let img = step(512, 64, 64);
    let global = tonemap(&img, &params(Operator::Global));
    let local = tonemap(&img, &params(Operator::Local));
    let selective = tonemap(&img, &params(Operator::Selective));
    let mask = selective.mask.as_ref().unwrap();
    // The mask covers the edge (dilation 16 px, feather σ = 8 px: erf(√2) ≈ 0.95 at its centre)
    // and nothing far from it.
    assert!(
        mask.at(64, 32) > 0.9 && mask.at(400, 32) == 0.0,
        "{} {}",
        mask.at(64, 32),
        mask.at(400, 32)
    );
    for x in [300usize, 400, 500] {
        let (g, l, s) = (
            global.display.at(x, 32),
            local.display.at(x, 32),
            selective.display.at(x, 32),
        );
        assert_eq!(
            s, g,
            "outside the mask the selective operator is the global curve"
        );
        assert!(
            (l - g).abs().max_element() < 1e-4,
            "flat: the local operator reduces to L/(1+L)"
        );
    }
    // On the mask the selective operator blends the local and global results by the mask.
    for x in [50usize, 64, 70] {
        let m = mask.at(x, 32);
        let blend = local.display.at(x, 32) * m + global.display.at(x, 32) * (1.0 - m);
        assert!(
            (selective.display.at(x, 32) - blend).abs().max_element() < 1e-6,
            "x={x}"
        );
    }
    assert!(selective.local_fraction > 0.0 && selective.local_fraction < 0.5);
}

#[test]
fn the_mask_is_empty_on_a_flat_image() {
    let img = HdrImage {
        width: 100,
        height: 40,
        pixels: vec![Vec3::new(3.0, 2.0, 1.0); 4000],
    };
    let out = tonemap(&img, &params(Operator::Selective));
    assert!(out.mask.unwrap().data.iter().all(|&m| m == 0.0));
    assert_eq!(out.local_fraction, 0.0);
    assert_eq!(
        out.display,
        tonemap(&img, &params(Operator::Global)).display
    );
}

#[test]
fn tiny_zero_and_very_wide_images_work() {
    for op in [Operator::Global, Operator::Local, Operator::Selective] {
        let one = HdrImage {
            width: 1,
            height: 1,
            pixels: vec![Vec3::splat(5.0)],
        };
        let out = tonemap(&one, &params(op)).display;
        assert!(
            out.pixels[0].is_finite() && out.pixels[0].x > 0.0,
            "{op:?} 1×1"
        );
        let zero = HdrImage {
            width: 8,
            height: 8,
            pixels: vec![Vec3::ZERO; 64],
        };
        assert!(
            tonemap(&zero, &params(op))
                .display
                .pixels
                .iter()
                .all(|&p| p == Vec3::ZERO),
            "{op:?} all zero"
        );
        // 16k wide: memory is a few planes of the image, nothing quadratic.
        let wide = step(16384, 2, 8000);
        let out = tonemap(&wide, &params(op)).display;
        assert_eq!((out.width, out.height), (16384, 2));
        assert!(
            out.pixels
                .iter()
                .all(|p| p.is_finite() && p.max_element() <= 1.0),
            "{op:?} 16k"
        );
    }
}

#[test]
fn fiv_tonemap_writes_pngs_and_masks_for_files_and_folders() {
    let dir = tempfile::tempdir().unwrap();
    let fiv = || std::process::Command::new(env!("CARGO_BIN_EXE_fiv"));
    let out = fiv()
        .args(["tonemap", "--op", "selective", "-o"])
        .arg(dir.path().join("venice.png"))
        .arg("--mask")
        .arg(dir.path().join("mask.png"))
        .arg(scenes().join("envmaps/venice_sunset_1k.hdr"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let png = image::open(dir.path().join("venice.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1024, 512));
    assert!(image::open(dir.path().join("mask.png")).is_ok());
    // A folder in, a folder out; a broken file is reported and the others still done.
    let src = dir.path().join("in");
    std::fs::create_dir_all(&src).unwrap();
    write_latlong_exr(&src.join("a.exr"), 16, 8, |x, _| {
        Vec3::splat(1.0 + x as f32)
    });
    std::fs::write(src.join("b.hdr"), "not an image").unwrap();
    let out = fiv()
        .args(["tonemap", "--op", "local", "-o"])
        .arg(dir.path().join("out"))
        .arg(&src)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(dir.path().join("out/a.png").is_file());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("b.hdr: HDR image is not a readable Radiance HDR file"),
        "{stderr}"
    );
    assert!(stderr.contains("1 of 2 images failed"), "{stderr}");
}

#[test]
fn radiance_files_with_lines_before_the_signature_are_read() {
    // Files that went through Radiance's pvalue/pflip (Debevec's memorial.hdr) start with `VIEW=`.
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = Vec::new();
    let pixels: Vec<image::Rgb<f32>> = (0..12).map(|i| image::Rgb([i as f32, 1.0, 0.5])).collect();
    image::codecs::hdr::HdrEncoder::new(&mut bytes)
        .encode(&pixels, 4, 3)
        .unwrap();
    let mut odd = b"VIEW= -vtv -vh 90\n".to_vec();
    odd.extend_from_slice(&bytes);
    let path = dir.path().join("odd.hdr");
    std::fs::write(&path, odd).unwrap();
    let img = fiv::import::read_hdr_image(&path).unwrap();
    assert_eq!((img.width, img.height), (4, 3));
    assert!((img.texel(3, 2).x - 11.0).abs() < 0.1);
}

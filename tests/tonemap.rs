//! Tone mapping: analytic cases for the global, local and selective operators, degenerate
//! inputs, and the `fiv tonemap` command.

mod common;

use common::*;
use fiv::hdr::HdrImage;
use fiv::tonemap::departure::departure;
use fiv::tonemap::selective::Detector;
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

fn sobel() -> TonemapParams {
    let mut p = params(Operator::Selective);
    p.selective.detector = Detector::Sobel;
    p
}

#[test]
fn far_from_edges_selective_equals_local_equals_the_global_curve() {
    let img = step(512, 64, 64);
    let global = tonemap(&img, &params(Operator::Global));
    let local = tonemap(&img, &params(Operator::Local));
    let selective = tonemap(&img, &sobel());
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

/// The departure detector's promise, on a shipped photograph with strong local contrast: where
/// it keeps the global curve the local result departs by little, so the selective result is
/// within the tolerance of the local one nearly everywhere, it is the global curve exactly on
/// the tiles it leaves out, and it leaves out a good share of them.
#[test]
fn the_departure_detector_keeps_the_global_curve_only_where_the_local_one_agrees() {
    let img = hdr_image(&scenes().join("photos/Desk.exr"));
    let p = params(Operator::Selective);
    assert_eq!(p.selective.detector, Detector::Departure, "the default");
    let tol = p.selective.tolerance;
    let selective = tonemap(&img, &p);
    let local = tonemap(&img, &params(Operator::Local)).display;
    let global = tonemap(&img, &params(Operator::Global)).display;
    let mask = selective.mask.as_ref().unwrap();
    let lum = fiv::hdr::luminance;
    let n = img.pixels.len();
    let (mut beyond, mut global_kept, mut global_would_miss) = (0usize, 0usize, 0usize);
    for i in 0..n {
        let (s, l, g) = (
            selective.display.pixels[i],
            local.pixels[i],
            global.pixels[i],
        );
        if departure(lum(s), lum(l)) > 2.0 * tol {
            beyond += 1;
        }
        if departure(lum(g), lum(l)) > 2.0 * tol {
            global_would_miss += 1;
        }
        if mask.data[i] == 0.0 {
            global_kept += 1;
            assert_eq!(s, g, "pixel {i}: no weight, the global curve");
        }
    }
    let share = beyond as f32 / n as f32;
    let share_global = global_would_miss as f32 / n as f32;
    eprintln!(
        "beyond 2τ: selective {:.3} %, global {:.1} %; global kept on {:.0} % of pixels, local on {:.0} % of tiles",
        100.0 * share,
        100.0 * share_global,
        100.0 * global_kept as f32 / n as f32,
        100.0 * selective.local_fraction
    );
    assert!(share < 0.005, "{share}");
    assert!(
        share_global > 0.1,
        "the photograph needs the local operator somewhere"
    );
    assert!(selective.local_fraction < 0.7 && selective.local_fraction > 0.2);
}

/// The selective operator's large scales come from the reduced image: on a photograph its
/// result stays close to the exact local operator's on the tiles it computes.
#[test]
fn the_selective_local_result_is_the_exact_one_to_within_a_display_level() {
    let img = hdr_image(&scenes().join("photos/Tree.exr"));
    let mut p = params(Operator::Selective);
    p.selective.tolerance = 0.0; // weight 1 on every tile computed
    let selective = tonemap(&img, &p);
    let local = tonemap(&img, &params(Operator::Local)).display;
    let mask = selective.mask.unwrap();
    let (mut sum, mut count, mut worst) = (0.0f64, 0usize, 0.0f32);
    for i in 0..img.pixels.len() {
        if mask.data[i] > 0.0 {
            let d = (selective.display.pixels[i] - local.pixels[i])
                .abs()
                .max_element();
            sum += d as f64;
            worst = worst.max(d);
            count += 1;
        }
    }
    let mean = sum / count.max(1) as f64;
    eprintln!("on {count} pixels: mean |Δ| {mean:.2e}, worst {worst:.3}");
    assert!(count > img.pixels.len() / 2);
    assert!(mean < 1.0 / 255.0, "{mean}");
}

#[test]
fn the_mask_is_empty_on_a_flat_image() {
    let img = HdrImage {
        width: 100,
        height: 40,
        pixels: vec![Vec3::new(3.0, 2.0, 1.0); 4000],
    };
    for p in [params(Operator::Selective), sobel()] {
        let out = tonemap(&img, &p);
        assert!(out.mask.unwrap().data.iter().all(|&m| m == 0.0));
        assert_eq!(out.local_fraction, 0.0);
        assert_eq!(
            out.display,
            tonemap(&img, &params(Operator::Global)).display
        );
    }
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

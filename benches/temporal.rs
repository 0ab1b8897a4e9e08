//! Tone mapping that holds still in the live view (issue #16): a recorded orbit of the bunny
//! scene (60 frames on the CPU twin, the camera turning about the bunny and tilting from the
//! ground up to the horizon, where the sky enters the frame) tone-mapped three ways — each frame
//! with its own log-average (the operator alone), with `fiv watch`'s adaptive exposure, and
//! with one fixed exposure (what the scene itself changes) — by the global operator and the
//! selective one with each detector. Reports the largest frame-to-frame change of the mean
//! display value, and the largest change the scene did not cause (target: ≤ 2 %).
//!
//! `cargo bench --bench temporal [-- --size N --frames N]`

mod common;
use common::arg;

use std::path::Path;

use fiv::assets::AssetCache;
use fiv::pipeline::prepare;
use fiv::tonemap::selective::Detector;
use fiv::tonemap::temporal::{mean_display, unexplained_jumps, Adaptation, AdaptiveExposure};
use fiv::tonemap::{tonemap, Operator, TonemapParams};
use fiv::viewer::OrbitCamera;

fn max(v: &[f32]) -> f32 {
    v.iter().copied().fold(0.0, f32::max)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size: usize = arg(&args, "--size", 160);
    let frames: usize = arg(&args, "--frames", 60);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let assets = AssetCache::open(&root.join("target/bench-cache")).expect("cache");
    let scene = fiv::scene::load_scene(&root.join("scenes/bunny.ron")).expect("scene");
    let prepared = prepare(scene, Some(&assets)).expect("prepare");
    let fiv = prepared.fiv_assets(&assets, &()).expect("bake");
    let renderer = prepared.fiv_renderer(&fiv);
    // The orbit: a quarter turn about the bunny while tilting from 70° above the target down to
    // 3° above it, the sky filling the top of the frame by the end. (Drags in pixels of the
    // window: 0.008 rad a pixel.)
    let desc = &prepared.scene.desc.camera;
    let start_pitch = (glam::Vec3::from(desc.origin) - glam::Vec3::from(desc.target))
        .normalize()
        .y
        .asin();
    let per_pixel = 0.008f32;
    let (high, low) = (70f32.to_radians(), 3f32.to_radians());
    let mut orbit = OrbitCamera::new(desc);
    orbit.drag(0.0, (high - start_pitch) / per_pixel);
    let per_frame = (
        90f32.to_radians() / per_pixel / frames as f32,
        (low - high) / per_pixel / frames as f32,
    );
    let hdr: Vec<_> = (0..frames)
        .map(|_| {
            orbit.drag(per_frame.0, per_frame.1);
            renderer.render(&orbit.camera(size, size), &|_| {}).0
        })
        .collect();
    println!("orbit: {frames} frames of {size}×{size} (scenes/bunny.ron, CPU twin)");
    println!();
    println!("| operator | exposure | largest frame-to-frame change of the mean display value | largest change the scene did not cause | frames over 2 % |");
    println!("|---|---|---|---|---|");
    let settings = [
        ("global", Operator::Global, Detector::Departure),
        (
            "selective (departure)",
            Operator::Selective,
            Detector::Departure,
        ),
        ("selective (Sobel)", Operator::Selective, Detector::Sobel),
    ];
    let mut worst_adaptive = 0.0f32;
    for (label, operator, detector) in settings {
        let mut p = TonemapParams {
            operator,
            ..TonemapParams::default()
        };
        p.selective.detector = detector;
        let own: Vec<_> = hdr.iter().map(|f| tonemap(f, &p)).collect();
        let fixed_exposure = own[0].log_average;
        let fixed: Vec<f32> = hdr
            .iter()
            .map(|f| {
                mean_display(
                    &tonemap(
                        f,
                        &TonemapParams {
                            log_average: Some(fixed_exposure),
                            ..p
                        },
                    )
                    .display,
                )
            })
            .collect();
        let mut exposure = AdaptiveExposure::new(Adaptation::default());
        let adaptive: Vec<f32> = hdr
            .iter()
            .map(|f| {
                let out = tonemap(
                    f,
                    &TonemapParams {
                        log_average: exposure.current(),
                        ..p
                    },
                );
                exposure.observe(out.log_average);
                mean_display(&out.display)
            })
            .collect();
        let own_means: Vec<f32> = own.iter().map(|o| mean_display(&o.display)).collect();
        for (name, means) in [
            ("each frame its own", &own_means),
            ("adaptive (fiv watch)", &adaptive),
            ("fixed (the scene's own change)", &fixed),
        ] {
            let changes: Vec<f32> = means
                .windows(2)
                .map(|w| ((w[1] - w[0]) / w[0].max(1e-6)).abs())
                .collect();
            let unexplained = unexplained_jumps(means, &fixed);
            if name.starts_with("adaptive") {
                worst_adaptive = worst_adaptive.max(max(&unexplained));
            }
            println!(
                "| {label} | {name} | {:.2} % | {:.2} % | {} |",
                100.0 * max(&changes),
                100.0 * max(&unexplained),
                unexplained.iter().filter(|&&j| j > 0.02).count()
            );
        }
    }
    println!();
    println!(
        "target: no frame-to-frame jump of the mean display value over 2 % that the scene did not cause, with the adaptive exposure: worst {:.2} % ({})",
        100.0 * worst_adaptive,
        if worst_adaptive <= 0.02 { "met" } else { "MISSED" }
    );
}

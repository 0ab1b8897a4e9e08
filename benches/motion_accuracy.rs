//! Accuracy and stability over time (issue 47, item 6): frames of an animated scene rendered
//! with FIV (the CPU twin) and with the ground truth, on four cases — a ball rolling across
//! the ground under a sun (`rolling`), the bunny turning (`turntable`: rotation relative to the
//! map), a ball passing close to the bunny (`close-pass`: overlapping shadows) and the bunny
//! lifting off the ground (`lift-off`: contact).
//!
//! Per case: the geometry-only NRMSE of every frame against its ground truth (worst, mean), the
//! still scene's (frame 0 rendered with nothing keyed), and the flicker the scene did not
//! cause: per pair of frames, the RMS over geometry pixels of FIV's frame-to-frame change
//! minus the ground truth's, over the geometry range (worst, mean; as a share of the mean
//! geometry value too). `--exact-per-frame` also bakes every frame's rotation as a still
//! scene (`rotation: Exact` at that angle: what a re-bake per frame would give) and reports
//! its NRMSE beside the blend's.
//!
//! `cargo bench --bench motion_accuracy [-- --frames 12 --size 128 --case turntable
//! --rotation Approximate --step 30 --spp-axis 1 --stride 1 --exact-per-frame]` (`--stride S`:
//! every S-th frame from the first instead of frames spread over the range). Writes
//! `target/motion-accuracy.csv` (a row per frame). Bakes go through `target/bench-cache`.

mod common;
use common::arg;

use std::path::Path;

use fiv::assets::AssetCache;
use fiv::hdr::HdrImage;
use fiv::pipeline::{prepare, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::scene::{load_scene, ResolvedScene, RotationMode};
use fiv::study::accuracy::{classify, measure, Region};

const CASES: [(&str, &str); 4] = [
    ("rolling", "scenes/animation/rolling.ron"),
    ("turntable", "scenes/animation/turntable.ron"),
    ("close-pass", "scenes/animation/close_pass.ron"),
    ("lift-off", "scenes/animation/lift_off.ron"),
];

/// One frame's figures.
struct Frame {
    time: f64,
    nrmse: f64,
    /// Of the same frame baked as a still scene (`--exact-per-frame`).
    exact: Option<f64>,
    flicker: Option<f64>,
    /// The same between the frames baked as still scenes (what a re-bake per frame flickers).
    exact_flicker: Option<f64>,
}

/// RMS over geometry pixels of `(f1 − f0) − (g1 − g0)`, over `range`.
fn flicker(f: [&HdrImage; 2], g: [&HdrImage; 2], regions: [&[Region]; 2], range: f64) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    let pixels = (f[0].pixels.iter().zip(&f[1].pixels)).zip(g[0].pixels.iter().zip(&g[1].pixels));
    for (k, ((f0, f1), (g0, g1))) in pixels.enumerate() {
        if regions[0][k] == Region::Sky || regions[1][k] == Region::Sky {
            continue;
        }
        sum += ((*f1 - *f0) - (*g1 - *g0)).as_dvec3().length_squared();
        n += 3;
    }
    (sum / n.max(1) as f64).sqrt() / range
}

/// The geometry pixels' range and mean in `image`.
fn geometry_range(image: &HdrImage, regions: &[Region]) -> (f64, f64) {
    let values: Vec<f64> = (image.pixels.iter().zip(regions))
        .filter(|(_, r)| **r != Region::Sky)
        .flat_map(|(p, _)| p.to_array().map(f64::from))
        .collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
    (hi - lo, mean)
}

/// `scene` posed at `t` with nothing keyed: the still scene of that frame's placements.
fn still_at(scene: &ResolvedScene, t: f64) -> ResolvedScene {
    let mut still = scene.at(t).expect("a pose within range");
    for o in &mut still.objects {
        o.animation = None;
        o.part = None;
    }
    still.time = None;
    still
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: usize = arg(&args, "--frames", 12);
    let size: u32 = arg(&args, "--size", 128);
    let only: String = arg(&args, "--case", String::new());
    let rotation: String = arg(&args, "--rotation", "Exact".to_string());
    let step: f32 = arg(&args, "--step", 0.0);
    let spp: usize = arg(&args, "--spp-axis", 1);
    let stride: usize = arg(&args, "--stride", 0);
    let exact_per_frame = args.iter().any(|a| a == "--exact-per-frame");
    let cache = AssetCache::open(Path::new("target/bench-cache")).expect("bench cache");
    let size = SizeOverride {
        width: Some(size),
        height: None,
    };
    let options = GroundTruthOptions {
        samples_per_axis: spp,
        ..Default::default()
    };
    let mut csv = String::from(
        "case,frame,time,nrmse,occluder_nrmse,contact_nrmse,ground_nrmse,exact_per_frame,flicker,exact_flicker\n",
    );
    println!(
        "| case | frames | still NRMSE | worst frame | mean | worst / still | flicker worst | mean | worst, % of mean value |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, path) in CASES {
        if !only.is_empty() && only != name {
            continue;
        }
        let mut scene = load_scene(Path::new(path)).expect("the case's scene");
        scene.desc.fiv.rotation = match rotation.as_str() {
            "Approximate" => RotationMode::Approximate,
            _ => RotationMode::Exact,
        };
        if step > 0.0 {
            scene.desc.fiv.orientation_step = step;
        }
        let range = scene.time.expect("an animated case");
        let last = range.last_frame() as usize;
        // Spread over the range, or every `stride`-th frame from the first (for the flicker
        // between neighbouring frames).
        let picked: Vec<u64> = match stride {
            0 => (0..frames)
                .map(|k| ((k * last) as f64 / (frames - 1).max(1) as f64).round() as u64)
                .collect(),
            s => (0..frames).map(|k| (k * s).min(last) as u64).collect(),
        };
        let still_nrmse = {
            let still = prepare(still_at(&scene, range.time_of(0)), Some(&cache)).expect("still");
            let fiv = still.fiv_assets(&cache, &()).expect("still assets");
            let camera = still.camera(size).expect("camera");
            let regions = classify(&still.geometry, &camera, still.scene.ground());
            let (f, _) = still.render_fiv(&camera, &fiv, &|_| {});
            let (g, _) = still.render_ground_truth(&camera, options, &|_| {});
            let tonemap = &still.scene.desc.tonemap;
            measure(&g, &f, &regions, tonemap)
                .expect("figures")
                .geometry_nrmse
        };
        let mut prepared = prepare(scene.clone(), Some(&cache)).expect("prepared");
        let mut fiv = prepared.fiv_assets(&cache, &()).expect("assets");
        let mut out: Vec<Frame> = Vec::new();
        let mut last_images: Option<(HdrImage, HdrImage, Vec<Region>)> = None;
        let mut last_exact: Option<HdrImage> = None;
        let mut mean_value = 0.0;
        for &k in &picked {
            let t = range.time_of(k);
            prepared.set_time(t).expect("a pose");
            fiv.follow(&prepared);
            let camera = prepared.camera(size).expect("camera");
            let regions = classify(&prepared.geometry, &camera, prepared.scene.ground());
            let (f, _) = prepared.render_fiv(&camera, &fiv, &|_| {});
            let (g, _) = prepared.render_ground_truth(&camera, options, &|_| {});
            let tonemap = &prepared.scene.desc.tonemap;
            let figures = measure(&g, &f, &regions, tonemap).expect("figures");
            let nrmse = figures.geometry_nrmse;
            let (range_now, mean) = geometry_range(&g, &regions);
            mean_value += mean / picked.len() as f64;
            let flick = last_images
                .as_ref()
                .map(|(f0, g0, r0)| flicker([f0, &f], [g0, &g], [r0, &regions], range_now));
            let exact_image = exact_per_frame.then(|| {
                let still = prepare(still_at(&scene, t), Some(&cache)).expect("still frame");
                let assets = still.fiv_assets(&cache, &()).expect("still frame's assets");
                still.render_fiv(&camera, &assets, &|_| {}).0
            });
            let exact = (exact_image.as_ref()).map(|e| {
                measure(&g, e, &regions, tonemap)
                    .expect("figures")
                    .geometry_nrmse
            });
            let exact_flicker = match (&last_images, &last_exact, &exact_image) {
                (Some((_, g0, r0)), Some(e0), Some(e1)) => {
                    Some(flicker([e0, e1], [g0, &g], [r0, &regions], range_now))
                }
                _ => None,
            };
            last_exact = exact_image;
            csv.push_str(&format!(
                "{name},{k},{t:.4},{nrmse:.6},{:.6},{:.6},{:.6},{},{},{}\n",
                figures.occluder.nrmse,
                figures.contact.nrmse,
                figures.ground.nrmse,
                exact.map_or(String::new(), |e| format!("{e:.6}")),
                flick.map_or(String::new(), |x| format!("{x:.6}")),
                exact_flicker.map_or(String::new(), |x| format!("{x:.6}"))
            ));
            out.push(Frame {
                time: t,
                nrmse,
                exact,
                flicker: flick,
                exact_flicker,
            });
            last_images = Some((f, g, regions));
        }
        let worst = out.iter().map(|f| f.nrmse).fold(0.0, f64::max);
        let mean = out.iter().map(|f| f.nrmse).sum::<f64>() / out.len() as f64;
        let flicks: Vec<f64> = out.iter().filter_map(|f| f.flicker).collect();
        let flick_worst = flicks.iter().copied().fold(0.0, f64::max);
        let flick_mean = flicks.iter().sum::<f64>() / flicks.len().max(1) as f64;
        // The flicker in units of the mean geometry value rather than its range.
        let range_over_mean = last_images.as_ref().map_or(0.0, |(_, g, regions)| {
            geometry_range(g, regions).0 / mean_value.max(1e-12)
        });
        println!(
            "| {name} | {} | {still_nrmse:.4} | {worst:.4} | {mean:.4} | ×{:.2} | {flick_worst:.4} | {flick_mean:.4} | {:.2} % |",
            out.len(),
            worst / still_nrmse,
            100.0 * flick_worst * range_over_mean
        );
        for f in &out {
            if let Some(e) = f.exact {
                let show = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:.4}"));
                println!(
                    "|   t = {:.3} s | | | {:.4} | exact per frame {e:.4} | | {} | exact per frame {} | |",
                    f.time,
                    f.nrmse,
                    show(f.flicker),
                    show(f.exact_flicker)
                );
            }
        }
    }
    std::fs::create_dir_all("target").ok();
    std::fs::write("target/motion-accuracy.csv", csv).expect("writing the CSV");
    println!("per frame: target/motion-accuracy.csv");
}

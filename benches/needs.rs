//! Modelling no more than a scene needs (issue: speed against accuracy): for each shipped scene,
//! the fixed 64x33x30 default baked in full, the same with `bake_only_needed` (skipped grids,
//! shells and self-shadow data), and `grid: Auto(max_nrmse: X)`; each with a fresh cache, so
//! every bake is timed. Prints a markdown table: the grids used, Auto's estimate, the image's
//! NRMSE against the ground truth, grid and total data, bake time and what was skipped.
//!
//! `cargo bench --bench needs` (about 10 minutes on 2 cores), or
//! `cargo bench --bench needs -- --target 0.01 --width 256 scenes/tiny.ron` (default target 0.015).

#[allow(unused)] // the shared allocator; this bench reads no options
mod common;

use std::path::PathBuf;
use std::time::Instant;

use fiv::assets::AssetCache;
use fiv::metrics::nrmse;
use fiv::pipeline::{prepare, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::scene::{load_scene, GridChoice, GridSize};

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map(String::as_str)
    };
    let target: f32 = value("--target").map_or(0.015, |v| v.parse().expect("--target X"));
    let width: u32 = value("--width").map_or(256, |v| v.parse().expect("--width W"));
    let mut scenes: Vec<PathBuf> = args
        .iter()
        .enumerate()
        .filter(|(i, a)| a.ends_with(".ron") && (*i == 0 || !args[i - 1].starts_with("--")))
        .map(|(_, a)| PathBuf::from(a))
        .collect();
    if scenes.is_empty() {
        scenes = [
            "tiny.ron",
            "bunny.ron",
            "study/bunny-small_light.ron",
            "study/bunny-two_area_lights.ron",
        ]
        .iter()
        .map(|s| root.join("scenes").join(s))
        .collect();
    }
    println!("Auto target: max_nrmse {target}; frames {width} wide\n");
    println!("| scene | grid setting | grids used | Auto's estimate | NRMSE vs GT | grid data (MiB) | all baked data (MiB) | bake (s) | skipped |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for path in &scenes {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let configs = [
            (
                "64x33x30, everything",
                GridChoice::Fixed(GridSize::DEFAULT),
                false,
            ),
            (
                "64x33x30, only needed",
                GridChoice::Fixed(GridSize::DEFAULT),
                true,
            ),
            (
                "Auto, only needed",
                GridChoice::Auto { max_nrmse: target },
                true,
            ),
        ];
        let mut gt = None;
        for (label, grid, only_needed) in configs {
            let cache_dir = tempfile::tempdir().expect("temp dir");
            let assets = AssetCache::open(cache_dir.path()).expect("cache");
            let mut scene = load_scene(path).expect("scene");
            scene.desc.fiv.grid = grid;
            scene.desc.fiv.bake_only_needed = only_needed;
            let prepared = prepare(scene, Some(&assets)).expect("prepare");
            let camera = prepared
                .camera(SizeOverride {
                    width: Some(width),
                    height: None,
                })
                .expect("camera");
            let t = Instant::now();
            let fiv = prepared.fiv_assets(&assets, &()).expect("bake");
            let bake_s = t.elapsed().as_secs_f64();
            let (image, _) = prepared.render_fiv(&camera, &fiv, &|_| {});
            let gt = gt.get_or_insert_with(|| {
                prepared
                    .render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {})
                    .0
            });
            let e = nrmse(gt, &image).expect("nrmse");
            let grid_bytes: u64 = fiv
                .reports
                .iter()
                .filter(|r| r.kind == fiv::assets::JobKind::OccluderGrid)
                .map(|r| r.bytes)
                .sum();
            let all_bytes: u64 = fiv.reports.iter().map(|r| r.bytes).sum();
            let grids: Vec<String> = {
                let mut g: Vec<String> = fiv
                    .grids
                    .iter()
                    .map(|p| p.grid.spec.size.to_string())
                    .collect();
                g.dedup();
                g
            };
            let estimate: Vec<String> = fiv
                .reports
                .iter()
                .filter_map(|r| r.auto.as_ref())
                .map(|a| {
                    format!(
                        "{:.4}{}",
                        a.estimated_nrmse,
                        if a.met { "" } else { " (not met)" }
                    )
                })
                .collect();
            let skipped: Vec<String> = fiv
                .skipped
                .iter()
                .map(|s| format!("{} ({:.2} MiB)", s.what, s.bytes as f64 / 1048576.0))
                .collect();
            let mib = |b: u64| b as f64 / 1048576.0;
            println!(
                "| {name} | {label} | {} | {} | {e:.4} | {:.2} | {:.2} | {bake_s:.1} | {} |",
                if grids.is_empty() {
                    "none".to_string()
                } else {
                    grids.join(", ")
                },
                if estimate.is_empty() {
                    "–".to_string()
                } else {
                    estimate.join(", ")
                },
                mib(grid_bytes),
                mib(all_bytes),
                if skipped.is_empty() {
                    "–".to_string()
                } else {
                    skipped.join("; ")
                },
            );
        }
    }
}

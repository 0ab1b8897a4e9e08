//! Lights split from the environment map (docs/lights.md): each scene rendered with its lights
//! extracted (`lights: (extract: Auto)`, the default) and without (`extract: None`, the FIV path
//! alone), against a ground truth whose cube resolves the lights (`--gt-cube`, default 128);
//! whole-image and geometry-only NRMSE, FLIP with the ground truth's exposure, and frame times
//! (CPU twin; GPU when an adapter exists).
//!
//! `cargo bench --bench lights` (160×120, about 6 minutes on 2 cores), or
//! `-- --size 96x72 --gt-cube 64 --scenes sun,point_light`; `-- --maps DIR` adds the bunny
//! cell of the accuracy matrix under every lat-long map in DIR (the criterion's choices over a
//! set of maps, each with the error with and without extraction).

mod common;
use common::arg;

use std::path::{Path, PathBuf};

use fiv::assets::AssetCache;
use fiv::pipeline::{prepare, PreparedScene, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::study::accuracy::{classify, matrix_scene, measure, MATRIX_MAPS, MATRIX_MESHES};

/// The "2° sun": radiance 2000 over a 1° radius, 35° up, above a dim sky.
fn write_sun_map(path: &Path) {
    let (w, h) = (2048usize, 1024usize);
    let sun = {
        let (az, el) = (30f32.to_radians(), 35f32.to_radians());
        glam::Vec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos())
    };
    let cos_sun = 1f32.to_radians().cos();
    exr::prelude::write_rgb_file(path, w, h, |i, j| {
        let d = fiv::env::latlong_to_direction(
            (i as f32 + 0.5) / w as f32,
            (j as f32 + 0.5) / h as f32,
        );
        if d.dot(sun) >= cos_sun {
            (2000.0, 1900.0, 1700.0)
        } else if d.y > 0.0 {
            (0.25, 0.35, 0.6)
        } else {
            (0.15, 0.15, 0.15)
        }
    })
    .expect("sun map");
}

/// `(name, scene path, scene text)` of every scene the bench measures.
fn scenes(
    root: &Path,
    dir: &Path,
    maps: Option<&Path>,
    w: u32,
    h: u32,
) -> Vec<(String, PathBuf, String)> {
    let mut out = Vec::new();
    for (name, rel) in [
        ("sun", "scenes/stability/sun.ron"),
        ("point_light", "scenes/stability/point_light.ron"),
        ("bunny-small_light", "scenes/study/bunny-small_light.ron"),
        (
            "bunny-two_area_lights",
            "scenes/study/bunny-two_area_lights.ron",
        ),
        ("bunny-kerner", "scenes/study/bunny-kerner.ron"),
    ] {
        let path = root.join(rel);
        let text = std::fs::read_to_string(&path).expect("scene");
        out.push((name.to_string(), path, text));
    }
    let cell = |mesh: &str, map: &str| {
        let mesh = MATRIX_MESHES.iter().find(|m| m.name == mesh).expect("mesh");
        let map = MATRIX_MAPS.iter().find(|m| m.name == map).expect("map");
        matrix_scene(root, mesh, map, "\"64x33x30\"", w, h)
    };
    for (mesh, map) in [
        ("bunny", "sunset"),
        ("bunny", "studio"),
        ("table", "studio"),
        ("table", "kerner"),
    ] {
        let path = dir.join(format!("{mesh}-{map}.ron"));
        out.push((format!("{mesh} × {map}"), path, cell(mesh, map)));
    }
    // The table (legs on the ground) under the 2° sun.
    let sun_map = dir.join("sun2deg.exr");
    write_sun_map(&sun_map);
    let text = cell("table", "kerner").replace(
        &root
            .join("scenes/envmaps/KernerEnvLatLong.exr")
            .display()
            .to_string(),
        &sun_map.display().to_string(),
    );
    out.push(("table × 2° sun".into(), dir.join("table-sun.ron"), text));
    let kerner = root
        .join("scenes/envmaps/KernerEnvLatLong.exr")
        .display()
        .to_string();
    let mut files: Vec<PathBuf> = maps
        .and_then(|d| std::fs::read_dir(d).ok())
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            matches!(ext, "hdr" | "exr") && fiv::import::read_envmap(p).is_ok()
        })
        .collect();
    files.sort();
    for file in files {
        let file = std::path::absolute(&file).unwrap_or(file);
        let name = file
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        let text = cell("bunny", "kerner").replace(&kerner, &file.display().to_string());
        out.push((
            format!("bunny × {name}"),
            dir.join(format!("bunny-{name}.ron")),
            text,
        ));
    }
    out
}

fn load(path: &Path, text: &str, assets: &AssetCache) -> PreparedScene {
    let desc = fiv::scene::parse_scene(path, text).expect("scene");
    let scene = fiv::scene::resolve_scene(path, text, desc).expect("scene");
    prepare(scene, Some(assets)).expect("prepare")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let size: String = arg(&args, "--size", "160x120".to_string());
    let (w, h): (u32, u32) = size
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
        .expect("--size WxH");
    // 0: the larger of 128 and the cube the scene's lights ask for (PreparedScene::ground_truth_cube).
    let gt_cube: usize = arg(&args, "--gt-cube", 0);
    let only: String = arg(&args, "--scenes", String::new());
    let maps: String = arg(&args, "--maps", String::new());
    let maps = (!maps.is_empty()).then(|| PathBuf::from(maps));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let assets = AssetCache::open(&root.join("target/bench-cache")).expect("cache");
    let dir = tempfile::tempdir().expect("temp dir");
    let device = fiv::gpu::GpuContext::new().ok();
    println!(
        "lights bench at {w}x{h}: ground truth 1 sample a pixel on a 6xNxN cube (N in the table); \
         FIV 64x33x30; GPU: {}",
        device.as_ref().map_or("none".to_string(), |c| c.describe())
    );
    println!();
    println!("| scene | extracted (radius) | GT cube N | NRMSE (None → Auto) | geometry NRMSE | FLIP > 0.1 (GT exposure) | CPU frame ms | GPU frame ms |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, path, text) in scenes(root, dir.path(), maps.as_deref(), w, h) {
        if !only.is_empty() && !only.split(',').any(|s| s == name) {
            continue;
        }
        let off_text = text.replacen(
            "environment: (",
            "environment: (lights: (extract: None), ",
            1,
        );
        let mut rows = Vec::new();
        let mut extracted = String::new();
        let mut reference = None;
        let mut cube_used = 0;
        for t in [&text, &off_text] {
            let p = load(&path, t, &assets);
            let camera = p
                .camera(SizeOverride {
                    width: Some(w),
                    height: Some(h),
                })
                .expect("camera");
            let gt = reference.get_or_insert_with(|| {
                let cube = match gt_cube {
                    0 => p.ground_truth_cube().max(128),
                    n => n,
                };
                cube_used = cube;
                let options = GroundTruthOptions {
                    cube_size: Some(cube),
                    ..GroundTruthOptions::default()
                };
                p.render_ground_truth(&camera, options, &|_| {}).0
            });
            let fa = p.fiv_assets(&assets, &()).expect("bake");
            let cpu = p.fiv_renderer(&fa);
            let (img, _) = cpu.render(&camera, &|_| {});
            let cpu_ms = median(
                (0..3)
                    .map(|_| cpu.render(&camera, &|_| {}).1.seconds * 1e3)
                    .collect(),
            );
            let gpu_ms = device.as_ref().map(|ctx| {
                let mut r = fiv::render::gpu::GpuFivRenderer::new(ctx, &cpu).expect("gpu");
                r.frame_time(&camera, 5).expect("frame").wall.as_secs_f64() * 1e3
            });
            let regions = classify(&p.geometry, &camera, p.scene.ground());
            let a = measure(gt, &img, &regions, &p.scene.desc.tonemap).expect("measure");
            if !p.env.lights.is_empty() {
                extracted = p
                    .env
                    .lights
                    .iter()
                    .map(|l| format!("{:.2}°", l.radius.to_degrees()))
                    .collect::<Vec<_>>()
                    .join(", ");
            }
            rows.push((a, cpu_ms, gpu_ms));
        }
        let (on, off) = (&rows[0], &rows[1]);
        let gpu = |g: Option<f64>| g.map_or("–".to_string(), |v| format!("{v:.1}"));
        println!(
            "| {name} | {} | {cube_used} | {:.4} → {:.4} | {:.4} → {:.4} | {:.1} % → {:.1} % | {:.1} → {:.1} | {} → {} |",
            if extracted.is_empty() { "nothing" } else { &extracted },
            off.0.nrmse,
            on.0.nrmse,
            off.0.geometry_nrmse,
            on.0.geometry_nrmse,
            100.0 * off.0.flip_above_0_1,
            100.0 * on.0.flip_above_0_1,
            off.1,
            on.1,
            gpu(off.2),
            gpu(on.2),
        );
    }
}

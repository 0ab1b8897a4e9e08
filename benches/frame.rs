//! Frame-time benchmark (issue: FIV rendering on the GPU), like the thesis's table (112 fps for
//! one object, 22 fps for 60 on a 2007 GPU): 512×512 frames of 1, 10, 30 and 60 occluders
//! (bunnies with self-shadowing and spheres, alternating) on a plane under the Kerner map, on
//! the GPU path and on its CPU twin, and the ground truth of the same frame for the speed-up.
//! Checks the target: 60 objects at no less than half the 1-object frame rate. The GPU rows
//! also give the shading pass of a second renderer shading every pixel's shadow
//! (`fiv.shadow_step: 1`), the NRMSE of the blend against it, and the points each shades.
//!
//! Then the cost of texturing: the shipped textured scenes (`scenes/materials/`) with their files'
//! materials against the same frames with one flat albedo (`-- --textures` runs only that).
//!
//! `cargo bench --bench frame` (about 4 minutes on 2 cores with lavapipe, the ground truth
//! included), or `-- --counts 1,60 --size 256 --frames 3 --no-gt --overlap None`. Bakes go through the asset
//! cache in `target/bench-cache`, so a second run measures frames only. `-- --keep-scenes DIR`
//! keeps the crowd scenes (`DIR/crowd-<count>-0.ron`) for `fiv render` and `fiv compare`;
//! `-- --shaders DIR` times the GPU path with the WGSL files of `DIR` instead of the built-in
//! ones (a shader edit timed without a rebuild).

mod common;
use common::{arg, list_arg};
#[path = "common/crowd.rs"]
mod crowd;
use crowd::crowd_scene;

use std::path::{Path, PathBuf};
use std::time::Instant;

use fiv::assets::AssetCache;
use fiv::gpu::GpuContext;
use fiv::metrics::nrmse;
use fiv::pipeline::{prepare, FivAssets, PreparedScene, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::gpu::{FivShaders, GpuFivRenderer};
use fiv::render::Camera;
use fiv::shading::occlusion::Reach;

/// A scene prepared, its camera, and its baked FIV assets.
fn load(path: &Path, assets: &AssetCache) -> (PreparedScene, Camera, FivAssets) {
    let prepared =
        prepare(fiv::scene::load_scene(path).expect("scene"), Some(assets)).expect("prepare");
    let camera = prepared.camera(SizeOverride::default()).expect("camera");
    let fiv = prepared.fiv_assets(assets, &()).expect("bake");
    (prepared, camera, fiv)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let counts: Vec<usize> = list_arg(&args, "--counts", "1,10,30,60");
    let size: u32 = arg(&args, "--size", 512);
    let frames: u32 = arg(&args, "--frames", 5);
    let with_gt = !args.iter().any(|a| a == "--no-gt");
    let overlap: String = arg(&args, "--overlap", "CapOverlap".to_string());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let assets = AssetCache::open(&root.join("target/bench-cache")).expect("cache");
    let temp = tempfile::tempdir().expect("temp dir");
    // `--keep-scenes DIR`: the crowd scenes are written there and kept (to render or compare
    // them with `fiv`), instead of in a temporary folder.
    let kept: Option<PathBuf> = args
        .iter()
        .position(|a| a == "--keep-scenes")
        .and_then(|k| args.get(k + 1))
        .map(PathBuf::from);
    if let Some(dir) = &kept {
        std::fs::create_dir_all(dir).expect("scene folder");
    }
    let dir = kept.as_deref().unwrap_or(temp.path());
    if args.iter().any(|a| a == "--cpu") {
        cpu_twin(&counts, size, frames, &overlap, &assets, dir);
        return;
    }
    let shaders = match args.iter().position(|a| a == "--shaders") {
        Some(k) => FivShaders::from_dir(Path::new(args.get(k + 1).expect("--shaders DIR")))
            .unwrap_or_else(|e| panic!("{e}")),
        None => FivShaders::builtin().expect("built-in shaders"),
    };
    let ctx = GpuContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)");
    println!("device: {}", ctx.describe());
    println!();
    if args.iter().any(|a| a == "--textures") {
        texturing_cost(&ctx, &assets, size, frames);
        return;
    }
    println!("| objects | triangles | GPU frame (ms) | GPU fps | fps vs first | shadow maps, drawn once (ms) | G-buffer pass (ms) | FIV shading pass (ms) | the pass without the lights (ms) | the pass, every pixel's shadow (ms) | NRMSE vs every pixel | shadows shaded, blended / every pixel | shading rate vs first | CPU twin (ms) | ground truth (s) | speed-up GPU vs GT | scene data on GPU (MiB) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut first = None;
    let mut last = None;
    for &count in &counts {
        let (prepared, camera, fiv) = load(&crowd_scene(dir, count, 0, size, &overlap), &assets);
        let cpu = prepared.fiv_renderer(&fiv);
        let mut gpu = GpuFivRenderer::with_shaders(&ctx, &cpu, &shaders).expect("GPU renderer");
        let timing = gpu.frame_time(&camera, frames).expect("frame");
        let frame = timing.wall.as_secs_f64();
        let (shadow, gbuffer, shade) = timing.passes.map_or((f64::NAN, f64::NAN, f64::NAN), |p| {
            (
                p.shadow.as_secs_f64(),
                p.gbuffer.as_secs_f64(),
                p.shade.as_secs_f64(),
            )
        });
        // The same pass with the lights' term (their shadow filter) left out.
        gpu.set_terms(fiv::render::LightTerms::Residual);
        let residual = gpu
            .frame_time(&camera, frames)
            .expect("frame")
            .passes
            .map_or(f64::NAN, |p| p.shade.as_secs_f64());
        gpu.set_terms(fiv::render::LightTerms::All);
        // The pass shading every pixel's shadow (`fiv.shadow_step: 1`), and how far the blend
        // moves the image from it.
        let mut every_pixel = prepared.fiv_renderer(&fiv);
        every_pixel.settings.shadow_step = 1;
        let mut dense =
            GpuFivRenderer::with_shaders(&ctx, &every_pixel, &shaders).expect("GPU renderer");
        let dense_shade = dense
            .frame_time(&camera, frames)
            .expect("frame")
            .passes
            .map_or(f64::NAN, |p| p.shade.as_secs_f64());
        let (dense_image, dense_stats) = dense.render(&camera).expect("frame");
        let (blended_image, blended_stats) = gpu.render(&camera).expect("frame");
        let blend_change = nrmse(&dense_image, &blended_image).unwrap_or(f64::NAN);
        // Points whose occluders were looked up, as a share of the film's pixels.
        let film = (camera.width * camera.height) as f64;
        let shaded = format!(
            "{:.0} % / {:.0} %",
            100.0 * blended_stats.shaded_shadows as f64 / film,
            100.0 * dense_stats.shaded_shadows as f64 / film
        );
        // Best of 3: the first frame also pays for page faults and the lights' shadow maps.
        let cpu_s = (0..3)
            .map(|_| cpu.render(&camera, &|_| {}).1.seconds)
            .fold(f64::INFINITY, f64::min);
        let gt_s = (with_gt && count == counts[0]).then(|| {
            prepared
                .render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {})
                .1
                .seconds
        });
        let fps = 1.0 / frame;
        let (fps0, shade0) = *first.get_or_insert((fps, shade));
        let (ratio, shade_ratio) = (fps / fps0, shade0 / shade);
        last = Some((ratio, shade_ratio));
        println!(
            "| {count} | {} | {:.1} | {fps:.2} | {:.0} % | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {blend_change:.1e} | {shaded} | {:.0} % | {:.0} | {} | {} | {:.2} |",
            prepared.geometry.triangle_count(),
            frame * 1e3,
            ratio * 100.0,
            shadow * 1e3,
            gbuffer * 1e3,
            shade * 1e3,
            residual * 1e3,
            dense_shade * 1e3,
            shade_ratio * 100.0,
            cpu_s * 1e3,
            gt_s.map_or("–".into(), |s| format!("{s:.1}")),
            gt_s.map_or("–".into(), |s| format!("×{:.0}", s / frame)),
            gpu.scene_bytes as f64 / 1048576.0,
        );
    }
    // Tile culling: the first scene plus 59 occluders far outside everything visible.
    let (prepared, camera, fiv) = load(&crowd_scene(dir, counts[0], 59, size, &overlap), &assets);
    let cpu = prepared.fiv_renderer(&fiv);
    let mut gpu = GpuFivRenderer::with_shaders(&ctx, &cpu, &shaders).expect("GPU renderer");
    let timing = gpu.frame_time(&camera, frames).expect("frame");
    let shade_far = timing.passes.map_or(f64::NAN, |p| p.shade.as_secs_f64());
    let shade0 = first.map_or(f64::NAN, |f| f.1);
    println!();
    println!(
        "culling: {} objects + 59 beyond every visible pixel's ρ_max: FIV shading pass {:.1} ms \
         ({:.0} % of the {}-object pass; {} occluders placed in the scene)",
        counts[0],
        shade_far * 1e3,
        100.0 * shade_far / shade0,
        counts[0],
        fiv.grids.len()
    );
    if let (Some((r, s)), true) = (last, counts.len() > 1) {
        let verdict = |x: f64, at: f64| if x >= at { "met" } else { "MISSED" };
        let (n, n0) = (counts[counts.len() - 1], counts[0]);
        println!();
        println!(
            "target (#4): {n} objects at ≥ 50 % of the {n0}-object frame rate: whole frame {:.0} % ({}), \
             FIV shading pass {:.0} % ({})",
            r * 100.0,
            verdict(r, 0.5),
            s * 100.0,
            verdict(s, 0.5)
        );
        println!(
            "target (#17): the FIV shading pass at ≥ 30 % of the {n0}-object rate: {:.0} % ({})",
            s * 100.0,
            verdict(s, 0.3)
        );
    }
}

/// The CPU twin alone (`--cpu`): the best of `--frames` frames per crowd (the first frame also
/// pays for page faults and the lights' shadow maps), its frame rate against the first count's,
/// and what the frame costs without each term in turn (the lights' shadows, then also the
/// occluders' grids, then also the self-shadow FIVs), which splits the time by term
/// (`--no-breakdown`: the frame alone).
fn cpu_twin(
    counts: &[usize],
    size: u32,
    frames: u32,
    overlap: &str,
    assets: &AssetCache,
    dir: &Path,
) {
    println!(
        "CPU twin on {} threads, {size}x{size}, best of {frames} frames:",
        rayon::current_num_threads()
    );
    println!();
    println!("| objects | CPU twin (ms) | fps vs first | every pixel's shadow (ms) | NRMSE vs every pixel | shadows shaded | at full reach (ms) | NRMSE vs full reach | reach (R) | without lights (ms) | also without grids (ms) | also without self-shadows (ms) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut first = None;
    let mut last = None;
    for &count in counts {
        let (prepared, camera, fiv) = load(&crowd_scene(dir, count, 0, size, overlap), assets);
        let mut cpu = prepared.fiv_renderer(&fiv);
        let best = |cpu: &fiv::render::cpu::FivRenderer| best_cpu_frame(cpu, &camera, frames);
        // The frame and the one that shades every pixel's shadow, frame about, so that this
        // machine's drift falls on both alike.
        let mut dense = prepared.fiv_renderer(&fiv);
        dense.settings.shadow_step = 1;
        let [(all, image, stats), (dense_ms, dense_image, _)] =
            best_cpu_frames([&cpu, &dense], &camera, frames);
        let shaded = stats.shaded_shadows as f64 / (camera.width * camera.height) as f64;
        let ms0 = *first.get_or_insert(all);
        last = Some((count, ms0 / all));
        if std::env::args().any(|a| a == "--no-breakdown") {
            println!(
                "| {count} | {all:.1} | {:.0} % | {dense_ms:.1} | {:.1e} | {:.0} % | | | | | | |",
                100.0 * ms0 / all,
                nrmse(&dense_image, &image).expect("same size"),
                100.0 * shaded,
            );
            continue;
        }
        let interpolation = nrmse(&dense_image, &image).expect("same size");
        let mut full = prepared.fiv_renderer(&fiv);
        for g in &mut full.grids {
            g.reach = Reach::full(&g.grid);
        }
        let (full_ms, full_image) = best(&full);
        let change = nrmse(&full_image, &image).expect("same size");
        let reach = cpu
            .grids
            .iter()
            .map(|g| g.reach.factor)
            .fold(0.0f32, f32::max);
        cpu.terms = fiv::render::LightTerms::Residual;
        let residual = best(&cpu).0;
        cpu.grids.clear();
        let no_grids = best(&cpu).0;
        cpu.self_fivs.iter_mut().for_each(|s| *s = None);
        let base = best(&cpu).0;
        println!(
            "| {count} | {all:.1} | {:.0} % | {dense_ms:.1} | {interpolation:.1e} | {:.0} % | {full_ms:.1} | {change:.1e} | {reach:.2} | {residual:.1} | {no_grids:.1} | {base:.1} |",
            100.0 * ms0 / all,
            100.0 * shaded,
        );
    }
    // Culling, as on the GPU: the first scene plus 59 occluders beyond every visible pixel's
    // reach, which a span's box drops before any pixel tests them. Also without the lights:
    // their shadow maps are fitted to every caster, so the far ones coarsen them.
    let times = |far: usize| {
        let (prepared, camera, fiv) =
            load(&crowd_scene(dir, counts[0], far, size, overlap), assets);
        let mut cpu = prepared.fiv_renderer(&fiv);
        let (all, image) = best_cpu_frame(&cpu, &camera, frames);
        cpu.terms = fiv::render::LightTerms::Residual;
        let (residual, residual_image) = best_cpu_frame(&cpu, &camera, frames);
        (all, residual, image, residual_image, fiv.grids.len())
    };
    let (near, near_residual, near_image, near_residual_image, _) = times(0);
    let (far, far_residual, far_image, far_residual_image, placed) = times(59);
    println!();
    println!(
        "culling: {} objects + 59 beyond every visible pixel's reach ({placed} occluders placed \
         in the scene): CPU twin {far:.1} ms against {near:.1} ms ({:.0} %), NRMSE {:.1e}; \
         without the lights {far_residual:.1} ms against {near_residual:.1} ms ({:.0} %), \
         NRMSE {:.1e}",
        counts[0],
        100.0 * far / near,
        nrmse(&far_image, &near_image).expect("same size"),
        100.0 * far_residual / near_residual,
        nrmse(&far_residual_image, &near_residual_image).expect("same size"),
    );
    if let (Some((n, rate)), true) = (last, counts.len() > 1) {
        println!();
        println!(
            "target (#17): {n} objects at ≥ 25 % of the {}-object frame rate on the CPU twin: \
             {:.1} % ({})",
            counts[0],
            rate * 100.0,
            if rate >= 0.25 { "met" } else { "MISSED" }
        );
    }
}

/// The best of `frames` CPU-twin frames (ms) and the last image, frame after frame in one image
/// and scratch, as the live view renders.
fn best_cpu_frame(
    cpu: &fiv::render::cpu::FivRenderer,
    camera: &Camera,
    frames: u32,
) -> (f64, fiv::hdr::HdrImage) {
    let mut image = fiv::hdr::HdrImage::new(0, 0);
    let mut scratch = fiv::render::cpu::FrameScratch::default();
    let ms = 1e3
        * (0..frames.max(1))
            .map(|_| {
                cpu.render_into(camera, &mut image, &mut scratch, &|_| {})
                    .seconds
            })
            .fold(f64::INFINITY, f64::min);
    (ms, image)
}

/// The best of `frames` frames of each renderer (ms), the frames taken in turn, with each one's
/// last image and stats.
fn best_cpu_frames<const N: usize>(
    renderers: [&fiv::render::cpu::FivRenderer; N],
    camera: &Camera,
    frames: u32,
) -> [(f64, fiv::hdr::HdrImage, fiv::render::RenderStats); N] {
    let mut out = renderers.map(|_| {
        (
            f64::INFINITY,
            fiv::hdr::HdrImage::new(0, 0),
            fiv::render::RenderStats::default(),
        )
    });
    let mut scratch: [_; N] = std::array::from_fn(|_| fiv::render::cpu::FrameScratch::default());
    for _ in 0..frames.max(1) {
        for ((cpu, (ms, image, stats)), scratch) in renderers.iter().zip(&mut out).zip(&mut scratch)
        {
            *stats = cpu.render_into(camera, image, scratch, &|_| {});
            *ms = ms.min(1e3 * stats.seconds);
        }
    }
    out
}

/// Frame times of the textured shipped scenes, with the files' materials and with one flat
/// albedo (the override every path honours), on the GPU path and the CPU twin.
fn texturing_cost(ctx: &GpuContext, assets: &AssetCache, size: u32, frames: u32) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/materials");
    println!("texturing cost at {size}x{size} (mean of {frames} GPU frames; CPU twin: best of 3):");
    println!();
    println!("| scene | materials | GPU frame (ms) | G-buffer pass (ms) | CPU twin (ms) |");
    println!("|---|---|---|---|---|");
    for name in ["box_textured", "duck", "obj_mtl", "usd_display_color"] {
        let (mut prepared, _, fiv) = load(&root.join(format!("{name}.ron")), assets);
        let camera = prepared
            .camera(SizeOverride {
                width: Some(size),
                height: Some(size),
            })
            .expect("camera");
        for flat in [false, true] {
            if flat {
                for i in &mut prepared.geometry.instances {
                    i.albedo.get_or_insert(glam::Vec3::splat(0.8));
                }
            }
            let cpu = prepared.fiv_renderer(&fiv);
            let mut gpu = GpuFivRenderer::new(ctx, &cpu).expect("GPU renderer");
            let timing = gpu.frame_time(&camera, frames).expect("frame");
            let gbuffer = timing.passes.map_or(f64::NAN, |p| p.gbuffer.as_secs_f64());
            let cpu_s = (0..3)
                .map(|_| {
                    let t = Instant::now();
                    let _ = cpu.render(&camera, &|_| {});
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min);
            println!(
                "| {name} | {} | {:.2} | {:.2} | {:.1} |",
                if flat { "flat albedo" } else { "the file's" },
                timing.wall.as_secs_f64() * 1e3,
                gbuffer * 1e3,
                cpu_s * 1e3
            );
        }
    }
}

//! `fiv render` and `fiv compare`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use super::device::LazyDevice;
use super::progress::{bars, describe, row_bar};
use crate::{Method, RenderArgs};
use fiv::assets::{AssetCache, Outcome};
use fiv::pipeline::{prepare, write_frame, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::Backend;
use fiv::scene::load_scene;

pub(crate) fn output_base(args: &RenderArgs, scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map_or_else(|| "render".into(), |s| s.to_os_string());
    match (&args.output, args.scenes.len()) {
        (Some(out), 1) => {
            let is_image = matches!(
                out.extension().and_then(|e| e.to_str()),
                Some("exr" | "png")
            );
            if is_image || !out.is_dir() {
                out.clone()
            } else {
                out.join(stem)
            }
        }
        (Some(dir), _) => dir.join(stem),
        (None, _) => Path::new("renders").join(stem),
    }
}

pub(crate) fn render(
    args: &RenderArgs,
    cache_dir: &Path,
    backend: Backend,
    quiet: bool,
) -> Result<()> {
    if args.width == Some(0) || args.height == Some(0) {
        bail!("--width and --height must be at least 1");
    }
    let assets = AssetCache::open(cache_dir)?;
    let device = LazyDevice::new(backend);
    if let [only] = args.scenes.as_slice() {
        return render_one(args, only, &assets, &device, quiet);
    }
    let mut failed = 0;
    for scene_path in &args.scenes {
        if let Err(e) = render_one(args, scene_path, &assets, &device, quiet) {
            eprintln!("error: {e:#}");
            failed += 1;
        }
    }
    if failed > 0 {
        bail!("{failed} of {} scenes failed", args.scenes.len());
    }
    Ok(())
}

pub(crate) fn render_one(
    args: &RenderArgs,
    scene_path: &Path,
    assets: &AssetCache,
    device: &LazyDevice,
    quiet: bool,
) -> Result<()> {
    let prepared = prepare(load_scene(scene_path)?, Some(assets))?;
    for w in &prepared.warnings {
        eprintln!("warning: {w}");
    }
    for report in &prepared.assets {
        if !quiet || !matches!(report.outcome, Outcome::Reused) {
            eprintln!("{}", describe(report));
        }
    }
    let camera = prepared.camera(SizeOverride {
        width: args.width,
        height: args.height,
    });
    let options = GroundTruthOptions {
        samples_per_axis: args.spp_axis as usize,
    };
    let (image, stats, what) = match args.method {
        Method::Gt => {
            let bar = row_bar(
                quiet,
                camera.height,
                format!("{} (gt)", scene_path.display()),
            );
            let (image, stats) = prepared.render_ground_truth(&camera, options, &|n| bar.inc(n));
            bar.finish_and_clear();
            let what = format!(
                "gt {}x{} ({} sample{}/pixel",
                camera.width,
                camera.height,
                options.samples_per_axis.pow(2),
                if options.samples_per_axis == 1 {
                    ""
                } else {
                    "s"
                }
            );
            (image, stats, what)
        }
        Method::Fiv => {
            let fiv = prepared.fiv_assets(assets, &bars(quiet))?;
            let device = device.get()?;
            let bar = row_bar(
                quiet,
                camera.height,
                format!("{} (fiv)", scene_path.display()),
            );
            let (image, stats) = prepared.render_fiv_on(device, &camera, &fiv, &|n| bar.inc(n))?;
            bar.finish_and_clear();
            let what = format!(
                "fiv ({}) {}x{} ({} grid, {} occluder instance{}",
                device.describe(),
                camera.width,
                camera.height,
                prepared.scene.desc.fiv.grid,
                fiv.grids.len(),
                if fiv.grids.len() == 1 { "" } else { "s" }
            );
            (image, stats, what)
        }
    };
    let base = output_base(args, scene_path);
    let [exr, png] = write_frame(&base, &image, &prepared.scene.desc.tonemap)?;
    let rays = if stats.shadow_rays > 0 {
        format!(
            ", {:.3e} shadow rays, {:.3e} rays/s",
            stats.shadow_rays as f64,
            stats.rays_per_second()
        )
    } else {
        String::new()
    };
    println!(
        "{}: {what}, {} triangles, cube 6x{n}x{n}): import {:.2} s, lighting {:.2} s, \
         BVH {:.2} s, render {:.3} s{rays} -> {}, {}",
        scene_path.display(),
        prepared.geometry.triangle_count(),
        prepared.timings.import,
        prepared.timings.lighting,
        prepared.timings.geometry,
        stats.seconds,
        exr.display(),
        png.display(),
        n = prepared.env.layout.n,
    );
    Ok(())
}

pub(crate) fn compare(
    scene_path: &Path,
    output: Option<PathBuf>,
    size: SizeOverride,
    grid: Option<fiv::scene::GridSize>,
    cache_dir: &Path,
    backend: Backend,
    quiet: bool,
) -> Result<()> {
    let assets = AssetCache::open(cache_dir)?;
    let mut scene = load_scene(scene_path)?;
    if let Some(g) = grid {
        scene.desc.fiv.grid = g;
    }
    let prepared = prepare(scene, Some(&assets))?;
    for w in &prepared.warnings {
        eprintln!("warning: {w}");
    }
    let camera = prepared.camera(size);
    let fiv = prepared.fiv_assets(&assets, &bars(quiet))?;
    let lazy = LazyDevice::new(backend);
    let device = lazy.get()?;
    let bar = row_bar(
        quiet,
        camera.height,
        format!("{} (gt)", scene_path.display()),
    );
    let (gt, gt_stats) =
        prepared.render_ground_truth(&camera, GroundTruthOptions::default(), &|n| bar.inc(n));
    bar.finish_and_clear();
    let bar = row_bar(
        quiet,
        camera.height,
        format!("{} (fiv)", scene_path.display()),
    );
    let (img, fiv_stats) = prepared.render_fiv_on(device, &camera, &fiv, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    let value = fiv::metrics::nrmse(&gt, &img)
        .map_err(|e| anyhow::anyhow!("{}: {e}", scene_path.display()))?;
    let stem = scene_path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    let dir = output.unwrap_or_else(|| Path::new("renders").join(format!("{stem}-compare")));
    let tonemap = &prepared.scene.desc.tonemap;
    write_frame(&dir.join("gt"), &gt, tonemap)?;
    write_frame(&dir.join("fiv"), &img, tonemap)?;
    fiv::output::write_png(
        &dir.join("diff.png"),
        &fiv::metrics::difference_image(&gt, &img, None),
    )?;
    println!("NRMSE {value:.6}");
    // The unified pipeline (algorithms.md §4): the same error after both frames went through
    // the scene's tone mapping, as a viewer sees them.
    let (gt_display, fiv_display) = (
        fiv::pipeline::tonemap_for_display(&gt, tonemap),
        fiv::pipeline::tonemap_for_display(&img, tonemap),
    );
    let displayed = fiv::metrics::nrmse(&gt_display, &fiv_display)
        .map_err(|e| anyhow::anyhow!("{}: tone-mapped: {e}", scene_path.display()))?;
    let flip = fiv::metrics::flip(&gt_display, &fiv_display)
        .map_err(|e| anyhow::anyhow!("{}: {e}", scene_path.display()))?;
    println!(
        "tone-mapped ({:?}): NRMSE {displayed:.6}, FLIP mean {:.4}, FLIP > 0.1 {:.2} %",
        tonemap.operator,
        flip.mean,
        100.0 * flip.above_0_1
    );
    println!(
        "{}: {}x{}, {} grid, all {} pixels counted (background included); gt {:.2} s, fiv ({}) {:.3} s \
         (x{:.0}); images in {}",
        scene_path.display(),
        camera.width,
        camera.height,
        prepared.scene.desc.fiv.grid,
        camera.width * camera.height,
        gt_stats.seconds,
        device.describe(),
        fiv_stats.seconds,
        gt_stats.seconds / fiv_stats.seconds.max(1e-9),
        dir.display()
    );
    Ok(())
}

//! `fiv render` and `fiv compare`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use super::batch;
use super::device::LazyDevice;
use super::progress::{
    bars, describe, describe_skipped, print_lights, report_replaced, row_bar, scene_bar,
};
use crate::{Method, RenderArgs};
use fiv::assets::{AssetCache, Outcome};
use fiv::output::naming::Inputs;
use fiv::pipeline::{prepare, write_frame, Carryover, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::Backend;
use fiv::scene::load_scene;

/// Where each scene's frame goes (the base [`frame_files`](fiv::output::naming::frame_files)
/// adds `.exr` and `.png` to): for a single scene `-o` itself, or `<-o>/<scene>` where `-o` is
/// a folder (`-o out/`, or an existing folder); in a batch `<-o>/<name>`; without `-o`
/// `renders/<name>`. Names are the scenes' stems, told apart where two would share one
/// ([`distinct_names`](fiv::output::naming::distinct_names)), over the whole list before it is
/// sharded, so the shards of one list never write one file twice.
pub(crate) fn output_bases(
    output: Option<&Path>,
    several: bool,
    scenes: &[PathBuf],
) -> Vec<PathBuf> {
    let names = fiv::output::naming::distinct_names(scenes);
    names
        .into_iter()
        .map(|name| match (output, several) {
            (Some(out), false) if !fiv::output::naming::is_folder(out) => out.to_path_buf(),
            (Some(dir), _) => dir.join(name),
            (None, _) => Path::new("renders").join(name),
        })
        .collect()
}

/// Files every scene of a run reads besides its own: the scene lists, and the scene files, maps
/// and meshes of every scene of the run (each scene's own textures and buffers are added when it
/// is imported). A scene that does not parse adds only its path.
fn run_inputs(expanded: &batch::Expanded) -> Inputs {
    let mut inputs = expanded.lists.clone();
    for scene in &expanded.scenes {
        inputs.push(scene.clone());
        if expanded.scenes.len() > 1 {
            if let Ok(s) = load_scene(scene) {
                inputs.push(s.environment);
                inputs.extend(s.meshes);
            }
        }
    }
    inputs.sort();
    inputs.dedup();
    Inputs::new(&inputs)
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
    let expanded = batch::expand(&args.scenes)?;
    for again in &expanded.repeated {
        eprintln!(
            "note: {} is named more than once; it is rendered once",
            again.display()
        );
    }
    let listed = expanded.scenes.len();
    if listed == 0 {
        bail!("the scene lists name no scenes");
    }
    // A batch (a list, several scenes, or a shard of them) writes into a folder and ends with
    // a summary. With --frames a shard splits each scene's frames instead.
    let shards_scenes = args.shard.is_some() && args.frames.is_none();
    let several = !expanded.lists.is_empty() || args.scenes.len() > 1 || shards_scenes;
    let bases = output_bases(args.output.as_deref(), several, &expanded.scenes);
    let inputs = run_inputs(&expanded);
    let jobs: Vec<(PathBuf, PathBuf)> = expanded.scenes.iter().cloned().zip(bases).collect();
    let jobs = if shards_scenes {
        batch::shard(jobs, args.shard)
    } else {
        jobs
    };
    let assets = AssetCache::open(cache_dir)?;
    let device = LazyDevice::new(backend);
    if let Some(selection) = args.frames {
        return render_sequences(args, &jobs, selection, &inputs, (&assets, &device), quiet);
    }
    if !several {
        let (scene, base) = &jobs[0];
        return render_one(
            args,
            (scene, base),
            &inputs,
            &assets,
            &device,
            &mut Carryover::default(),
            quiet,
        )
        .map(|_| ());
    }
    if jobs.is_empty() {
        let shard = args
            .shard
            .map_or(String::new(), |s| format!("{}/{}", s.index, s.count));
        eprintln!("note: shard {shard} of {listed} scenes is empty");
        return Ok(());
    }
    let overall = scene_bar(quiet, jobs.len());
    let mut outcomes = Vec::new();
    // Scenes of one geometry (views, materials, maps of one model) build one BVH, and cast
    // their shadow maps once where their lights are the same.
    let mut carryover = Carryover::default();
    for (scene_path, base) in &jobs {
        overall.set_message(scene_path.display().to_string());
        let start = std::time::Instant::now();
        let result = render_one(
            args,
            (scene_path, base),
            &inputs,
            &assets,
            &device,
            &mut carryover,
            quiet,
        );
        if let Err(e) = &result {
            overall.suspend(|| eprintln!("error: {}", super::terminal_safe(&format!("{e:#}"))));
        }
        outcomes.push(batch::Outcome {
            scene: scene_path.clone(),
            seconds: start.elapsed().as_secs_f64(),
            result: result.map_err(|e| format!("{e:#}")),
        });
        overall.inc(1);
    }
    overall.finish_and_clear();
    print!("{}", batch::summary(&outcomes));
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    if failed > 0 {
        bail!("{failed} of {} scenes failed", outcomes.len());
    }
    Ok(())
}

/// `fiv render --frames`: each scene's frames in turn; a failed scene stops the run (its
/// frames would be missing from the sequence).
fn render_sequences(
    args: &RenderArgs,
    jobs: &[(PathBuf, PathBuf)],
    selection: super::sequence::FrameSelection,
    inputs: &Inputs,
    (assets, device): (&AssetCache, &LazyDevice),
    quiet: bool,
) -> Result<()> {
    for (scene, base) in jobs {
        super::sequence::render_sequence(
            args,
            (scene, base),
            selection,
            inputs,
            assets,
            device,
            quiet,
        )?;
    }
    Ok(())
}

/// Renders one scene of a batch (or the one scene) to `base`, keeping what it can of the
/// batch's last (`carryover`: its BVH, its CPU shadow maps), and carrying its own on. Its frame
/// may replace none of `run_inputs` nor of its own input files (refused before it renders).
pub(crate) fn render_one(
    args: &RenderArgs,
    (scene_path, base): (&Path, &Path),
    run_inputs: &Inputs,
    assets: &AssetCache,
    device: &LazyDevice,
    carryover: &mut Carryover,
    quiet: bool,
) -> Result<PathBuf> {
    let mut prepared = carryover.prepare(load_scene(scene_path)?, Some(assets))?;
    if let Some(t) = args.time {
        prepared.set_time(t)?;
    }
    let own_inputs = Inputs::new(&prepared.input_files());
    let inputs = [run_inputs, &own_inputs];
    let [exr, png] = fiv::output::naming::frame_files(base);
    for set in inputs {
        set.refuse(&[&exr, &png])?;
    }
    for w in &prepared.warnings {
        eprintln!("warning: {}", super::terminal_safe(w));
    }
    if !quiet {
        print_lights(&prepared);
    }
    for report in &prepared.assets {
        if !quiet || !matches!(report.outcome, Outcome::Reused) {
            eprintln!("{}", describe(report));
        }
    }
    let camera = prepared.camera(SizeOverride {
        width: args.width,
        height: args.height,
    })?;
    let options = GroundTruthOptions {
        samples_per_axis: args.spp_axis as usize,
        cube_size: args.gt_cube.map(|n| n as usize),
        ..GroundTruthOptions::default()
    };
    let (image, stats, what) = match args.method {
        Method::Gt => {
            let bar = row_bar(
                quiet,
                camera.height,
                format!("{} (gt)", scene_path.display()),
            );
            note_ground_truth_lights(&prepared, &options);
            let (image, stats) = prepared.render_ground_truth(&camera, options, &|n| bar.inc(n));
            bar.finish_and_clear();
            let what = format!(
                "gt {}x{} ({} sample{}/pixel{}",
                camera.width,
                camera.height,
                options.samples_per_axis.pow(2),
                if options.samples_per_axis == 1 {
                    ""
                } else {
                    "s, each through its stratum of every texel"
                },
                match options.cube_size {
                    Some(n) => format!(", shadow rays on its own 6x{n}x{n} cube"),
                    None if !prepared.env.lights.is_empty() => {
                        ", the lights at the map's own resolution".to_string()
                    }
                    None => String::new(),
                }
            );
            (image, stats, what)
        }
        Method::Fiv => {
            let fiv = carryover.fiv_assets(&prepared, assets, &bars(quiet))?;
            if !quiet {
                for s in &fiv.skipped {
                    eprintln!("{}", describe_skipped(s));
                }
            }
            let device = device.get()?;
            let bar = row_bar(
                quiet,
                camera.height,
                format!("{} (fiv)", scene_path.display()),
            );
            let (image, stats) = prepared.render_fiv_on(device, &camera, &fiv, &|n| bar.inc(n))?;
            bar.finish_and_clear();
            // Which object blocks the sky below it, if one does (docs/ground.md).
            let ground = prepared.scene.ground().map_or(String::new(), |k| {
                format!(", ground {}", prepared.scene.objects[k].name)
            });
            let what = format!(
                "fiv ({}) {}x{} ({} grid, {} occluder instance{}{ground}",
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
    let written = write_frame(base, &image, &prepared.scene.desc.tonemap, &inputs)?;
    report_replaced(&written);
    let rays = if stats.shadow_rays > 0 {
        format!(
            ", {:.3e} shadow rays, {:.3e} rays/s",
            stats.shadow_rays as f64,
            stats.rays_per_second()
        )
    } else {
        String::new()
    };
    let bvh = if prepared.geometry.kept_world() {
        "BVH kept".to_string()
    } else {
        format!("BVH {:.2} s", prepared.timings.geometry)
    };
    println!(
        "{}: {what}, {} triangles, cube 6x{n}x{n}): import {:.2} s, lighting {:.2} s, \
         {bvh}, render {:.3} s{rays} -> {}, {}",
        scene_path.display(),
        prepared.geometry.triangle_count(),
        prepared.timings.import,
        prepared.timings.lighting,
        stats.seconds,
        exr.display(),
        png.display(),
        n = prepared.env.layout.n,
    );
    Ok(exr)
}

/// Says how the ground truth integrates a map that lights were split off.
fn note_ground_truth_lights(prepared: &fiv::pipeline::PreparedScene, options: &GroundTruthOptions) {
    if options.cube_size.is_none() && !prepared.env.lights.is_empty() {
        eprintln!(
            "note: ground truth: the map's lights traced texel by texel at its own resolution, \
             the rest on the scene's 6×{m}×{m} cube; --gt-cube N traces all of it on one cube",
            m = prepared.env.layout.n
        );
    }
}

/// What `fiv compare` renders beyond the scene's own settings.
pub(crate) struct CompareOptions {
    pub size: SizeOverride,
    /// The occluder-grid size instead of the scene's.
    pub grid: Option<fiv::scene::GridSize>,
    pub ground_truth: GroundTruthOptions,
    /// An image of the same camera from another renderer (Mitsuba 3, docs/measurements.md),
    /// compared with both of ours.
    pub reference: Option<PathBuf>,
}

pub(crate) fn compare(
    scene_path: &Path,
    output: Option<PathBuf>,
    options: CompareOptions,
    cache_dir: &Path,
    backend: Backend,
    quiet: bool,
) -> Result<()> {
    let assets = AssetCache::open(cache_dir)?;
    let mut scene = load_scene(scene_path)?;
    if let Some(g) = options.grid {
        scene.desc.fiv.grid = fiv::scene::GridChoice::Fixed(g);
    }
    let size = options.size;
    let prepared = prepare(scene, Some(&assets))?;
    for w in &prepared.warnings {
        eprintln!("warning: {}", super::terminal_safe(w));
    }
    print_lights(&prepared);
    let camera = prepared.camera(size)?;
    // Read before anything is rendered: a wrong file or size fails in a moment, not minutes.
    let reference = match &options.reference {
        Some(path) => Some((path, read_reference(path, &camera)?)),
        None => None,
    };
    let stem = scene_path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    let dir = output.unwrap_or_else(|| Path::new("renders").join(format!("{stem}-compare")));
    // Refused before the minutes of the ground truth, not after.
    let mut input_files = prepared.input_files();
    input_files.extend(options.reference.iter().cloned());
    let inputs = Inputs::new(&input_files);
    let [gt_exr, gt_png] = fiv::output::naming::frame_files(&dir.join("gt"));
    let [fiv_exr, fiv_png] = fiv::output::naming::frame_files(&dir.join("fiv"));
    let diff_png = dir.join("diff.png");
    inputs.refuse(&[&gt_exr, &gt_png, &fiv_exr, &fiv_png, &diff_png])?;
    let fiv = prepared.fiv_assets(&assets, &bars(quiet))?;
    let lazy = LazyDevice::new(backend);
    let device = lazy.get()?;
    let bar = row_bar(
        quiet,
        camera.height,
        format!("{} (gt)", scene_path.display()),
    );
    note_ground_truth_lights(&prepared, &options.ground_truth);
    let (gt, gt_stats) =
        prepared.render_ground_truth(&camera, options.ground_truth, &|n| bar.inc(n));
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
    let tonemap = &prepared.scene.desc.tonemap;
    report_replaced(&write_frame(&dir.join("gt"), &gt, tonemap, &[&inputs])?);
    report_replaced(&write_frame(&dir.join("fiv"), &img, tonemap, &[&inputs])?);
    report_replaced(&fiv::output::write_png(
        &diff_png,
        &fiv::metrics::difference_image(&gt, &img, None),
    )?);
    println!("NRMSE {value:.6}");
    // docs/accuracy.md: the error where there is geometry, spurious black, where it sits, and
    // after tone mapping with the ground truth's exposure for both (what differs is then the
    // lighting, not the exposure).
    let regions =
        fiv::study::accuracy::classify(&prepared.geometry, &camera, prepared.scene.ground());
    match fiv::study::accuracy::measure(&gt, &img, &regions, tonemap) {
        Ok(a) => print_where_the_error_sits(&a, "ground truth", ""),
        Err(e) => println!("geometry-only figures: none ({e})"),
    }
    // After tone mapping: with the ground truth's exposure for both (the lighting's error), and
    // as a viewer sees each one on its own (each its own exposure), for comparison.
    let reference_exposure = fiv::pipeline::tonemap_pair_for_display(&gt, &img, tonemap);
    let own_exposure = (
        fiv::pipeline::tonemap_for_display(&gt, tonemap),
        fiv::pipeline::tonemap_for_display(&img, tonemap),
    );
    for ((gt_display, fiv_display), exposure) in [
        (reference_exposure, "the ground truth's exposure for both"),
        (own_exposure, "each image its own exposure"),
    ] {
        let displayed = fiv::metrics::nrmse(&gt_display, &fiv_display)
            .map_err(|e| anyhow::anyhow!("{}: tone-mapped: {e}", scene_path.display()))?;
        let flip = fiv::metrics::flip(&gt_display, &fiv_display)
            .map_err(|e| anyhow::anyhow!("{}: {e}", scene_path.display()))?;
        println!(
            "tone-mapped ({:?}, {exposure}): NRMSE {displayed:.6}, FLIP mean {:.4}, FLIP > 0.1 {:.2} %",
            tonemap.operator,
            flip.mean,
            100.0 * flip.above_0_1
        );
    }
    if let Some((path, reference)) = &reference {
        compare_with_reference(
            path,
            reference,
            &regions,
            [("ground truth", &gt), ("FIV", &img)],
            tonemap,
        )?;
    }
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

/// The geometry-only figures of one comparison: spurious black, and where the error sits.
/// `against` names what `a` was measured against.
fn print_where_the_error_sits(
    a: &fiv::study::accuracy::FrameAccuracy,
    against: &str,
    indent: &str,
) {
    let pixels = a.occluder.pixels + a.contact.pixels + a.ground.pixels;
    println!(
        "{indent}geometry-only NRMSE {:.6} ({pixels} pixels see a surface); clamped to zero where \
         the {against} is lit: {:.2} % of them",
        a.geometry_nrmse,
        100.0 * a.zero_clamped
    );
    for (name, r) in [
        ("occluders", a.occluder),
        (
            "contact band (receivers within 0.5 R of an occluder)",
            a.contact,
        ),
        ("rest of the receivers", a.ground),
    ] {
        println!(
            "{indent}  {name}: {} pixels, NRMSE {:.6} (of the geometry range), {:.0} % of the squared error",
            r.pixels,
            r.nrmse,
            100.0 * r.share
        );
    }
}

/// Another renderer's image of the same camera (`--reference`), checked for its size.
fn read_reference(path: &Path, camera: &fiv::render::Camera) -> Result<fiv::hdr::HdrImage> {
    let bytes =
        std::fs::read(path).map_err(|e| anyhow::anyhow!("--reference {}: {e}", path.display()))?;
    let reference = fiv::output::decode_exr(&bytes).map_err(|e| {
        anyhow::anyhow!(
            "--reference {}: not an OpenEXR image of the same camera ({e})",
            path.display()
        )
    })?;
    if (reference.width, reference.height) != (camera.width, camera.height) {
        anyhow::bail!(
            "--reference {}: the image is {}x{}, expected the camera's {}x{} (render it with the \
             same camera and size)",
            path.display(),
            reference.width,
            reference.height,
            camera.width,
            camera.height
        );
    }
    Ok(reference)
}

/// Compares our images with another renderer's image of the same camera (`--reference`), the
/// figures `fiv compare` gives against its own ground truth, the reference taking its place.
fn compare_with_reference(
    path: &Path,
    reference: &fiv::hdr::HdrImage,
    regions: &[fiv::study::accuracy::Region],
    ours: [(&str, &fiv::hdr::HdrImage); 2],
    tonemap: &fiv::scene::TonemapDesc,
) -> Result<()> {
    println!("reference {}:", path.display());
    for (name, image) in ours {
        let a = fiv::study::accuracy::measure(reference, image, regions, tonemap)
            .map_err(|e| anyhow::anyhow!("--reference {}: {e}", path.display()))?;
        println!(
            "  {name} against it: NRMSE {:.6}; tone-mapped with its exposure: FLIP mean {:.4}, \
             FLIP > 0.1 {:.2} %",
            a.nrmse,
            a.flip_mean,
            100.0 * a.flip_above_0_1
        );
        print_where_the_error_sits(&a, "reference", "  ");
    }
    Ok(())
}

//! The `fiv` command line: parses arguments, calls the library, prints, sets the exit code.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use fiv::assets::{AssetCache, AssetJob, AssetReport, Outcome};
use fiv::cache::{Cache, CacheKey};
use fiv::pipeline::{bake_scene, import_scene, prepare, write_frame, BakeObserver, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::scene::load_scene;

#[derive(Parser)]
#[command(
    name = "fiv",
    version,
    about = "HDR environment lighting with soft shadows (FIV) and tone mapping"
)]
struct Cli {
    /// No progress bars.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// The asset cache folder (default: $FIV_CACHE_DIR, else `cache/`).
    #[arg(long, global = true, value_name = "DIR")]
    cache_dir: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render scene files to linear EXR (radiance) and tone-mapped sRGB PNG.
    Render(RenderArgs),
    /// Prebuild the asset cache: bake everything the scenes need (environment products,
    /// occluder grids, self-shadow FIVs), reusing what is already cached.
    Bake {
        /// Scene files (RON).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
    },
    /// Inspect or tidy the asset cache.
    Cache {
        #[command(subcommand)]
        action: CacheAction,
    },
    /// Render ground truth and FIV with the same camera, print `NRMSE <value>`, and write both
    /// images and a false-colour difference image.
    Compare {
        /// A scene file (RON).
        scene: PathBuf,
        /// Output folder (default `renders/<scene>-compare`).
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[arg(long)]
        width: Option<u32>,
        #[arg(long)]
        height: Option<u32>,
    },
    /// Tone-map an HDR image (.hdr/.exr) to an sRGB PNG, or every HDR image of a folder.
    Tonemap(TonemapArgs),
    /// Import a mesh or an environment map and print what was read, with time and memory.
    Inspect {
        /// A mesh (.gltf, .glb, .obj) or an environment map (.hdr, .exr).
        file: PathBuf,
    },
}

#[derive(Subcommand)]
enum CacheAction {
    /// List entries: key, size, what they belong to.
    Ls,
    /// Check every entry's header and checksum; exit 1 if any is damaged.
    Verify,
    /// Delete every entry.
    Clean,
    /// Delete the entries none of the given scenes needs.
    Gc {
        /// Scene files whose assets are kept.
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
    },
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene files (RON).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Output path without extension (one scene; `.exr` and `.png` are added), or a folder
    /// (several scenes; each output is named after its scene). Default: `renders/<scene>`.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Rendering method.
    #[arg(long, value_enum, default_value_t = Method::Fiv)]
    method: Method,
    /// Image width override (keeps the scene's aspect ratio if --height is not given).
    #[arg(long)]
    width: Option<u32>,
    /// Image height override.
    #[arg(long)]
    height: Option<u32>,
    /// Ground truth: sub-samples per pixel axis (k gives k² samples, box-filtered).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=16))]
    spp_axis: u32,
}

#[derive(clap::Args)]
struct TonemapArgs {
    /// An HDR image, or a folder of them.
    input: PathBuf,
    /// The PNG to write (a folder when the input is a folder).
    #[arg(short, long)]
    output: PathBuf,
    #[arg(long, value_enum, default_value_t = Op::Selective)]
    op: Op,
    /// Key `a`.
    #[arg(long, default_value_t = 0.18)]
    key: f32,
    /// Local operator sharpening φ.
    #[arg(long, default_value_t = 8.0)]
    phi: f32,
    /// Local operator activity threshold ε.
    #[arg(long, default_value_t = 0.05)]
    epsilon: f32,
    /// Number of local scales (ratio 1.6 from 1 px).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(2..=12))]
    scales: u32,
    /// Selective: gradient threshold in log10 luminance per pixel.
    #[arg(long, default_value_t = 0.05)]
    threshold: f32,
    /// Selective: mask dilation radius in pixels.
    #[arg(long, default_value_t = 16)]
    dilate: u32,
    /// Selective: mask feather σ in pixels.
    #[arg(long, default_value_t = 8.0)]
    feather: f32,
    /// Scaled luminance mapped to white by the global curve (default: none, L/(1+L)).
    #[arg(long)]
    l_white: Option<f32>,
    /// Selective: also write the feathered mask as a greyscale PNG (a folder for folder input).
    #[arg(long)]
    mask: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Op {
    Global,
    Local,
    Selective,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    /// Fullsphere Irradiance Vectors (CPU renderer), baking what it needs through the cache.
    Fiv,
    /// Brute-force ground truth: one shadow ray per cube-map texel per pixel.
    Gt,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let cache_dir = Cache::resolve_dir(cli.cache_dir.as_deref());
    let result = match cli.command {
        Command::Render(args) => render(&args, &cache_dir, cli.quiet),
        Command::Bake { scenes } => bake(&scenes, &cache_dir, cli.quiet),
        Command::Cache { action } => cache_command(action, &cache_dir),
        Command::Compare {
            scene,
            output,
            width,
            height,
        } => compare(
            &scene,
            output,
            SizeOverride { width, height },
            &cache_dir,
            cli.quiet,
        ),
        Command::Tonemap(args) => tonemap_command(&args),
        Command::Inspect { file } => inspect(&file),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn output_base(args: &RenderArgs, scene: &Path) -> PathBuf {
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

fn render(args: &RenderArgs, cache_dir: &Path, quiet: bool) -> Result<()> {
    if args.width == Some(0) || args.height == Some(0) {
        bail!("--width and --height must be at least 1");
    }
    let assets = AssetCache::open(cache_dir)?;
    if let [only] = args.scenes.as_slice() {
        return render_one(args, only, &assets, quiet);
    }
    let mut failed = 0;
    for scene_path in &args.scenes {
        if let Err(e) = render_one(args, scene_path, &assets, quiet) {
            eprintln!("error: {e:#}");
            failed += 1;
        }
    }
    if failed > 0 {
        bail!("{failed} of {} scenes failed", args.scenes.len());
    }
    Ok(())
}

fn render_one(
    args: &RenderArgs,
    scene_path: &Path,
    assets: &AssetCache,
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
            let bar = row_bar(
                quiet,
                camera.height,
                format!("{} (fiv)", scene_path.display()),
            );
            let (image, stats) = prepared.render_fiv(&camera, &fiv, &|n| bar.inc(n));
            bar.finish_and_clear();
            let what = format!(
                "fiv (cpu) {}x{} ({} grid, {} occluder instance{}",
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
    println!(
        "{}: {what}, {} triangles, cube 6x{n}x{n}): import {:.2} s, lighting {:.2} s, \
         BVH {:.2} s, render {:.2} s, {:.3e} shadow rays, {:.3e} rays/s -> {}, {}",
        scene_path.display(),
        prepared.geometry.triangle_count(),
        prepared.timings.import,
        prepared.timings.lighting,
        prepared.timings.geometry,
        stats.seconds,
        stats.shadow_rays as f64,
        stats.rays_per_second(),
        exr.display(),
        png.display(),
        n = prepared.env.layout.n,
    );
    Ok(())
}

fn tonemap_command(args: &TonemapArgs) -> Result<()> {
    let positive = |name: &str, v: f32| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(anyhow::anyhow!(
                "--{name} must be a finite number > 0, got {v}"
            ))
        }
    };
    positive("key", args.key)?;
    positive("phi", args.phi)?;
    positive("epsilon", args.epsilon)?;
    if !(args.threshold.is_finite()
        && args.threshold >= 0.0
        && args.feather.is_finite()
        && args.feather >= 0.0)
    {
        bail!("--threshold and --feather must be finite numbers >= 0");
    }
    let desc = fiv::scene::TonemapDesc {
        operator: match args.op {
            Op::Global => fiv::scene::TonemapOperator::Global,
            Op::Local => fiv::scene::TonemapOperator::Local,
            Op::Selective => fiv::scene::TonemapOperator::Selective,
        },
        key: args.key,
        l_white: args.l_white,
        phi: args.phi,
        epsilon: args.epsilon,
        scales: args.scales,
        threshold: args.threshold,
        dilate: args.dilate,
        feather: args.feather,
    };
    let params = fiv::tonemap::TonemapParams::from_desc(&desc);
    if !args.input.is_dir() {
        return tonemap_one(&args.input, &args.output, args.mask.as_deref(), &params);
    }
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(&args.input)
        .with_context(|| format!("{}: cannot list folder", args.input.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension()
                    .and_then(|e| e.to_str())
                    .map(str::to_ascii_lowercase)
                    .as_deref(),
                Some("hdr" | "exr")
            )
        })
        .collect();
    inputs.sort();
    if inputs.is_empty() {
        bail!(
            "{}: no .hdr or .exr images in this folder",
            args.input.display()
        );
    }
    let mut failed = 0;
    for input in &inputs {
        let stem = input
            .file_stem()
            .map_or_else(|| "image".into(), |s| s.to_os_string());
        let out = args.output.join(&stem).with_extension("png");
        let mask = args
            .mask
            .as_ref()
            .map(|m| m.join(&stem).with_extension("png"));
        if let Err(e) = tonemap_one(input, &out, mask.as_deref(), &params) {
            eprintln!("error: {e:#}");
            failed += 1;
        }
    }
    if failed > 0 {
        bail!("{failed} of {} images failed", inputs.len());
    }
    Ok(())
}

fn tonemap_one(
    input: &Path,
    output: &Path,
    mask: Option<&Path>,
    params: &fiv::tonemap::TonemapParams,
) -> Result<()> {
    let map = fiv::import::read_hdr_image(input)?;
    if map.repairs.total() > 0 {
        eprintln!("warning: {}: {}", input.display(), map.repairs);
    }
    let image = fiv::hdr::HdrImage {
        width: map.width,
        height: map.height,
        pixels: map.texels,
    };
    let start = Instant::now();
    let mapped = fiv::tonemap::tonemap(&image, params);
    let secs = start.elapsed().as_secs_f64();
    fiv::output::write_png(output, &mapped.display)?;
    if let (Some(path), Some(m)) = (mask, &mapped.mask) {
        let grey = fiv::hdr::HdrImage {
            width: m.width,
            height: m.height,
            pixels: m.data.iter().map(|&v| glam::Vec3::splat(v)).collect(),
        };
        fiv::output::write_png(path, &grey)?;
    }
    println!(
        "{}: {:?} {}x{} in {:.3} s, local operator on {:.1} % of the image -> {}",
        input.display(),
        params.operator,
        image.width,
        image.height,
        secs,
        100.0 * mapped.local_fraction,
        output.display()
    );
    Ok(())
}

fn row_bar(quiet: bool, rows: usize, message: String) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(rows as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} rows, {elapsed} (eta {eta})")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(message);
    bar
}

fn bars(quiet: bool) -> Bars {
    Bars {
        quiet,
        bar: std::sync::Mutex::new(ProgressBar::hidden()),
    }
}

fn compare(
    scene_path: &Path,
    output: Option<PathBuf>,
    size: SizeOverride,
    cache_dir: &Path,
    quiet: bool,
) -> Result<()> {
    let assets = AssetCache::open(cache_dir)?;
    let prepared = prepare(load_scene(scene_path)?, Some(&assets))?;
    for w in &prepared.warnings {
        eprintln!("warning: {w}");
    }
    let camera = prepared.camera(size);
    let fiv = prepared.fiv_assets(&assets, &bars(quiet))?;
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
    let (img, fiv_stats) = prepared.render_fiv(&camera, &fiv, &|n| bar.inc(n));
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
    println!(
        "{}: {}x{}, {} grid, all {} pixels counted (background included); gt {:.2} s, fiv (cpu) {:.3} s \
         (x{:.0}); images in {}",
        scene_path.display(),
        camera.width,
        camera.height,
        prepared.scene.desc.fiv.grid,
        camera.width * camera.height,
        gt_stats.seconds,
        fiv_stats.seconds,
        gt_stats.seconds / fiv_stats.seconds.max(1e-9),
        dir.display()
    );
    Ok(())
}

fn describe(report: &AssetReport) -> String {
    let size = format_bytes(report.bytes);
    match &report.outcome {
        Outcome::Reused => format!("reused {} ({size})", report.name),
        Outcome::Baked { reason, stats } => {
            let rays = if stats.rays > 0 {
                format!(
                    ", {:.3e} rays, {:.3e} rays/s",
                    stats.rays as f64,
                    stats.rays_per_second()
                )
            } else {
                String::new()
            };
            format!(
                "baked {} in {:.2} s ({size}{rays}) because: {reason}",
                report.name, stats.seconds
            )
        }
    }
}

fn format_bytes(b: u64) -> String {
    if b >= 1 << 20 {
        format!("{:.2} MiB", b as f64 / (1u64 << 20) as f64)
    } else if b >= 1 << 10 {
        format!("{:.1} KiB", b as f64 / 1024.0)
    } else {
        format!("{b} B")
    }
}

/// One progress bar per asset, named after it.
struct Bars {
    quiet: bool,
    bar: std::sync::Mutex<ProgressBar>,
}

impl BakeObserver for Bars {
    fn start(&self, job: &AssetJob, units: u64) {
        let bar = if self.quiet {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::new(units);
            b.set_style(
                ProgressStyle::with_template("{msg} [{bar:30}] {percent}% {elapsed} (eta {eta})")
                    .expect("static template")
                    .progress_chars("=> "),
            );
            b.set_message(job.name.clone());
            b
        };
        *self.bar.lock().expect("bar") = bar;
    }
    fn progress(&self, units: u64) {
        self.bar.lock().expect("bar").inc(units);
    }
    fn finish(&self, report: &AssetReport) {
        let bar = self.bar.lock().expect("bar");
        bar.finish_and_clear();
        bar.println(describe(report));
        if bar.is_hidden() && !matches!(report.outcome, Outcome::Reused) {
            eprintln!("{}", describe(report));
        }
    }
}

fn bake(scenes: &[PathBuf], cache_dir: &Path, quiet: bool) -> Result<()> {
    let start = Instant::now();
    let assets = AssetCache::open(cache_dir)?;
    let observer = Bars {
        quiet,
        bar: std::sync::Mutex::new(ProgressBar::hidden()),
    };
    let mut done = std::collections::HashSet::new();
    let (mut baked, mut reused, mut failed, mut bytes_written, mut bytes_total) =
        (0, 0, 0, 0u64, 0u64);
    for scene_path in scenes {
        let result = load_scene(scene_path)
            .map_err(fiv::pipeline::Error::from)
            .and_then(import_scene)
            .and_then(|imported| {
                for w in &imported.warnings {
                    eprintln!("warning: {w}");
                }
                bake_scene(&imported, &assets, &mut done, &observer)
            });
        match result {
            Ok(reports) => {
                for r in reports {
                    bytes_total += r.bytes;
                    match r.outcome {
                        Outcome::Reused => reused += 1,
                        Outcome::Baked { .. } => {
                            baked += 1;
                            bytes_written += r.bytes;
                        }
                    }
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                failed += 1;
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    if baked == 0 && failed == 0 {
        println!(
            "nothing to bake: all {reused} assets of {} scene{} are up to date in {} ({}, {secs:.2} s)",
            scenes.len(),
            if scenes.len() == 1 { "" } else { "s" },
            assets.cache.dir().display(),
            format_bytes(bytes_total)
        );
    } else {
        println!(
            "baked {baked} assets, reused {reused}; {failed} of {} scenes failed; {:.2} s; {} written, {} in use",
            scenes.len(),
            secs,
            format_bytes(bytes_written),
            format_bytes(bytes_total)
        );
    }
    if failed > 0 {
        bail!("{failed} of {} scenes failed", scenes.len());
    }
    Ok(())
}

fn cache_command(action: CacheAction, cache_dir: &Path) -> Result<()> {
    let cache = Cache::open(cache_dir)?;
    match action {
        CacheAction::Ls => {
            let entries = cache.entries()?;
            let total: u64 = entries.iter().map(|e| e.bytes).sum();
            for e in &entries {
                let key = e
                    .key
                    .map_or("?".repeat(16), |k| k.to_string()[..16].to_string());
                match &e.meta {
                    Ok(meta) => {
                        let field = |name: &str| {
                            meta.lines()
                                .find_map(|l| l.strip_prefix(name))
                                .unwrap_or("")
                                .trim()
                                .to_string()
                        };
                        println!("{key}  {:>10}  {}", format_bytes(e.bytes), field("for:"));
                    }
                    Err(problem) => {
                        println!("{key}  {:>10}  DAMAGED: {problem}", format_bytes(e.bytes))
                    }
                }
            }
            println!(
                "{} entries, {} in {}",
                entries.len(),
                format_bytes(total),
                cache.dir().display()
            );
        }
        CacheAction::Verify => {
            let entries = cache.entries()?;
            let bad: Vec<_> = entries.iter().filter(|e| e.meta.is_err()).collect();
            for e in &bad {
                if let Err(problem) = &e.meta {
                    println!("{}: {problem}", e.path.display());
                }
            }
            if !bad.is_empty() {
                bail!(
                    "{} of {} entries are damaged (they will be rebaked when needed)",
                    bad.len(),
                    entries.len()
                );
            }
            println!("{} entries OK", entries.len());
        }
        CacheAction::Clean => {
            let freed = cache.clean()?;
            println!(
                "removed everything in {} ({} freed)",
                cache.dir().display(),
                format_bytes(freed)
            );
        }
        CacheAction::Gc { scenes } => {
            let assets = AssetCache::open(cache_dir)?;
            let mut keep: std::collections::HashSet<CacheKey> = std::collections::HashSet::new();
            for scene_path in &scenes {
                let imported = import_scene(load_scene(scene_path)?)?;
                for job in assets.plan(&imported.scene, &imported.meshes)? {
                    keep.insert(job.recipe.key());
                }
            }
            let removed = cache.gc(&keep)?;
            let freed: u64 = removed.iter().map(|e| e.bytes).sum();
            for e in &removed {
                println!("removed {}", e.path.display());
            }
            println!(
                "kept {} needed assets, removed {} entries ({})",
                keep.len(),
                removed.len(),
                format_bytes(freed)
            );
        }
    }
    Ok(())
}

fn inspect(file: &Path) -> Result<()> {
    let ext = file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let start = Instant::now();
    if matches!(ext.as_str(), "hdr" | "exr" | "pic") {
        let map = fiv::import::read_envmap(file)?;
        let secs = start.elapsed().as_secs_f64();
        let (index, peak) = map
            .texels
            .iter()
            .map(|&t| fiv::hdr::luminance(t))
            .enumerate()
            .fold(
                (0, 0.0f32),
                |best, (i, y)| if y > best.1 { (i, y) } else { best },
            );
        let (u, v) = (
            ((index % map.width) as f32 + 0.5) / map.width as f32,
            ((index / map.width) as f32 + 0.5) / map.height as f32,
        );
        let d = fiv::env::latlong_to_direction(u, v);
        println!(
            "{}: lat-long {}x{}, peak luminance {:.4} at u={u:.4} v={v:.4} (direction {:.3?}); {}; read in {:.3} s",
            file.display(),
            map.width,
            map.height,
            peak,
            d.to_array(),
            map.repairs,
            secs
        );
    } else {
        let mesh = fiv::import::read_mesh(file).with_context(|| "import failed")?;
        let secs = start.elapsed().as_secs_f64();
        let (lo, hi) = mesh.bounds();
        println!(
            "{}: {} vertices, {} triangles ({} unreferenced vertices in the file, {} degenerate triangles dropped, {} normals computed)\n  bounds {:?} .. {:?}\n  \
             import {:.3} s, mesh data {:.2} MiB, process peak memory {}",
            file.display(),
            mesh.positions.len(),
            mesh.triangles.len(),
            mesh.stats.unreferenced_vertices,
            mesh.stats.degenerate_dropped,
            mesh.stats.normals_computed,
            lo.to_array(),
            hi.to_array(),
            secs,
            mesh.memory_bytes() as f64 / (1024.0 * 1024.0),
            fiv::peak_memory_bytes()
                .map_or("unknown".to_string(), |b| format!("{:.1} MiB", b as f64 / (1024.0 * 1024.0))),
        );
        for w in &mesh.stats.warnings {
            println!("  warning: {w}");
        }
    }
    Ok(())
}

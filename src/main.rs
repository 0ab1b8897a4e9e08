//! The `fiv` command line: parses arguments, calls the library, prints, sets the exit code.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use fiv::pipeline::{prepare_scene_file, write_frame, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;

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
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render scene files to linear EXR (radiance) and tone-mapped sRGB PNG.
    Render(RenderArgs),
    /// Import a mesh or an environment map and print what was read, with time and memory.
    Inspect {
        /// A mesh (.gltf, .glb, .obj) or an environment map (.hdr, .exr).
        file: PathBuf,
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
    #[arg(long, value_enum, default_value_t = Method::Gt)]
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

#[derive(Clone, Copy, ValueEnum)]
enum Method {
    /// Brute-force ground truth: one shadow ray per cube-map texel per pixel.
    Gt,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(&args, cli.quiet),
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

fn render(args: &RenderArgs, quiet: bool) -> Result<()> {
    if args.width == Some(0) || args.height == Some(0) {
        bail!("--width and --height must be at least 1");
    }
    if let [only] = args.scenes.as_slice() {
        return render_one(args, only, quiet);
    }
    let mut failed = 0;
    for scene_path in &args.scenes {
        if let Err(e) = render_one(args, scene_path, quiet) {
            eprintln!("error: {e:#}");
            failed += 1;
        }
    }
    if failed > 0 {
        bail!("{failed} of {} scenes failed", args.scenes.len());
    }
    Ok(())
}

fn render_one(args: &RenderArgs, scene_path: &Path, quiet: bool) -> Result<()> {
    let prepared = prepare_scene_file(scene_path)?;
    for w in &prepared.warnings {
        eprintln!("warning: {w}");
    }
    let camera = prepared.camera(SizeOverride {
        width: args.width,
        height: args.height,
    });
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(camera.height as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} rows, {elapsed} (eta {eta})",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        bar.set_message(format!("{} (gt)", scene_path.display()));
        bar
    };
    let options = GroundTruthOptions {
        samples_per_axis: args.spp_axis as usize,
    };
    let Method::Gt = args.method;
    let (image, stats) = prepared.render_ground_truth(&camera, options, &|n| bar.inc(n));
    bar.finish_and_clear();
    let base = output_base(args, scene_path);
    let [exr, png] = write_frame(&base, &image, &prepared.scene.desc.tonemap)?;
    println!(
        "{}: gt {}x{} ({} sample{}/pixel, {} triangles, cube 6x{n}x{n}): import {:.2} s, lighting {:.2} s, \
         BVH {:.2} s, render {:.2} s, {:.3e} shadow rays, {:.3e} rays/s -> {}, {}",
        scene_path.display(),
        camera.width,
        camera.height,
        options.samples_per_axis.pow(2),
        if options.samples_per_axis == 1 { "" } else { "s" },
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

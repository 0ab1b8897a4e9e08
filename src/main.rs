//! The `fiv` command line: parses arguments, calls the library, prints, sets the exit code.

mod commands;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use commands::{bake, inspect, live, render, study, tonemap, watch};
use fiv::cache::Cache;
use fiv::pipeline::SizeOverride;
use fiv::scene::TonemapDesc;

/// mimalloc instead of glibc's allocator (feature `mimalloc`, on by default): glibc hands the
/// large planes of a tone-mapping call back to the kernel as they are freed and faults them in
/// again at the next call, which cost the selective operator half its time (docs/measurements.md,
/// "the allocator"). The benches use it too (benches/common).
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "fiv",
    version,
    about = "HDR environment lighting with soft shadows (FIV) and tone mapping"
)]
pub(crate) struct Cli {
    /// No progress bars.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Say more: every region light extraction looked at, not only the lights it split off.
    #[arg(short, long, global = true)]
    verbose: bool,
    /// The asset cache folder (default: $FIV_CACHE_DIR, else `cache/`).
    #[arg(long, global = true, value_name = "DIR")]
    cache_dir: Option<PathBuf>,
    /// Where FIV frames are rendered: the GPU if an adapter exists, else the CPU (auto); or
    /// insist on one.
    #[arg(long, global = true, value_enum, default_value_t = BackendArg::Auto)]
    backend: BackendArg,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
        #[arg(long, value_parser = fiv::scene::arg::image_size)]
        width: Option<u32>,
        #[arg(long, value_parser = fiv::scene::arg::image_size)]
        height: Option<u32>,
        /// Occluder-grid size to use instead of the scene's (a preset such as `256x129x30`).
        #[arg(long, value_parser = fiv::scene::GridSize::parse)]
        grid: Option<fiv::scene::GridSize>,
        /// Ground truth: sub-samples per pixel axis (as `render --spp-axis`).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=16))]
        spp_axis: u32,
        /// Ground truth: its own cube-map size (as `render --gt-cube`); a small light needs
        /// texels smaller than itself to be integrated, not smeared over one texel.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=512))]
        gt_cube: Option<u32>,
        /// An EXR of the same camera from another renderer (Mitsuba 3, docs/measurements.md):
        /// also print the ground truth's and FIV's figures against it.
        #[arg(long)]
        reference: Option<PathBuf>,
    },
    /// Tone-map an HDR image (.hdr/.exr) to an sRGB PNG, or every HDR image of a folder.
    Tonemap(TonemapArgs),
    /// Speed against accuracy: sweep grid sizes, f32/f16 storage and the partial and overlap
    /// modes; measure grid memory, bake time, CPU and GPU frame time and the error against the
    /// ground truth (HDR NRMSE; NRMSE and FLIP after each tone mapper). Writes DIR/<scene>.csv,
    /// DIR/<scene>.svg and .png (charts with Pareto fronts) and DIR/study.csv. Measured points
    /// are kept in the cache: an interrupted study resumes.
    Study {
        /// Scene files (RON).
        #[arg(required = true)]
        scenes: Vec<PathBuf>,
        /// Output folder.
        #[arg(short, long, default_value = "renders/study")]
        output: PathBuf,
        /// Grid sizes to sweep, comma-separated (default: the five presets).
        #[arg(long, value_delimiter = ',', value_parser = fiv::scene::GridSize::parse)]
        grids: Option<Vec<fiv::scene::GridSize>>,
        #[arg(long, value_parser = fiv::scene::arg::image_size)]
        width: Option<u32>,
        #[arg(long, value_parser = fiv::scene::arg::image_size)]
        height: Option<u32>,
    },
    /// Show a scene in a window and re-render it after every change to it, the files it
    /// references or the shaders; a bad edit is reported and the last good frame kept.
    ///
    /// In the window: drag to orbit, scroll to zoom; keys f (FIV), t (ground truth),
    /// d (|FIV - ground truth|), e/o (the FIV path alone / the lights alone), g/l/s
    /// (global/local/selective tone mapper), r (reset camera),
    /// q or Escape (quit). The title bar shows the frame time and any error.
    Watch {
        /// A scene file (RON).
        scene: PathBuf,
        /// Without a window: rewrite OUT.exr and OUT.png after every good reload.
        #[arg(long)]
        headless: bool,
        /// Output path without extension. Headless: rewritten after every reload (required).
        /// Window: the last frame shown is written to OUT.png on exit.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Shader folder to load (and watch) at run time; default `shaders/` when present,
        /// else the shaders built into the binary.
        #[arg(long, value_name = "DIR")]
        shaders: Option<PathBuf>,
        /// Headless: stop after this many reloads (default: run until interrupted).
        #[arg(long, value_name = "N")]
        reloads: Option<u32>,
        /// Window: close after N frames, each rendered afresh, and print their mean time.
        #[arg(long, value_name = "N")]
        frames: Option<u32>,
        /// Window: what to show first.
        #[arg(long, value_enum, default_value = "fiv")]
        show: ShowArg,
    },
    /// Import a mesh or an environment map and print what was read, with time and memory.
    Inspect {
        /// A mesh (.gltf, .glb, .obj, .usd, .usda, .usdc, .usdz) or an environment map (.hdr, .exr).
        file: PathBuf,
    },
}

#[derive(Subcommand)]
pub(crate) enum CacheAction {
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
pub(crate) struct RenderArgs {
    /// Scene files (RON), or scene lists: a RON list of paths, or a `.txt`/`.list` file with one
    /// path a line (relative to the list's folder).
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Output path without extension (one scene; `.exr` and `.png` are added), or a folder
    /// (a batch: each output is named after its scene). Default: `renders/<scene>`.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Render only shard i of n (0-based) of the expanded scene list: every n-th scene from
    /// the i-th, for job arrays across machines sharing one cache folder.
    #[arg(long, value_name = "I/N", value_parser = commands::batch::parse_shard)]
    shard: Option<commands::batch::Shard>,
    /// Rendering method.
    #[arg(long, value_enum, default_value_t = Method::Fiv)]
    method: Method,
    /// Image width override (keeps the scene's aspect ratio if --height is not given).
    #[arg(long, value_parser = fiv::scene::arg::image_size)]
    width: Option<u32>,
    /// Image height override.
    #[arg(long, value_parser = fiv::scene::arg::image_size)]
    height: Option<u32>,
    /// Ground truth: sub-samples per pixel axis (k gives k² samples, box-filtered); sub-sample
    /// (i, j) casts its shadow rays through stratum (i, j) of every cube texel.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=16))]
    spp_axis: u32,
    /// Ground truth: its own cube-map size (6 × N × N texels, one shadow ray each), instead of
    /// the scene's `environment.cube_size`.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=512))]
    gt_cube: Option<u32>,
    /// Render frames of the scene's animation: `A..B` (both included), `A..B:STEP`, one frame
    /// `A`, or alone every frame of its time range. Frame k is at `time.start + k / fps`. Each
    /// is written at `-o` with its last run of `#` replaced by the number (`-o renders/walk_####`
    /// → `walk_0007.exr`); without `#`, `_####` is appended. With --shard i/n, each scene's
    /// frames are split into n runs of consecutive frames.
    #[arg(long, value_name = "A..B[:STEP]", num_args = 0..=1, default_missing_value = "all",
          value_parser = commands::sequence::parse_frames)]
    frames: Option<commands::sequence::FrameSelection>,
    /// Render the scene as it is at T seconds of its animation (one frame, written as a still).
    #[arg(long, value_name = "T", conflicts_with = "frames", value_parser = parse_time)]
    time: Option<f64>,
}

/// `--time T`: seconds, finite.
fn parse_time(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t.abs() <= 1e9 => Ok(t),
        _ => Err(format!(
            "expected a time in seconds within ±1e9, found \"{s}\""
        )),
    }
}

#[derive(clap::Args)]
pub(crate) struct TonemapArgs {
    /// An HDR image, or a folder of them.
    input: PathBuf,
    /// The PNG to write (a folder when the input is a folder).
    #[arg(short, long)]
    output: PathBuf,
    #[arg(long, value_enum, default_value_t = Op::Selective)]
    op: Op,
    /// Key `a`.
    #[arg(long, default_value_t = TonemapDesc::default().key, value_parser = fiv::scene::arg::positive)]
    key: f32,
    /// Local operator sharpening φ.
    #[arg(long, default_value_t = TonemapDesc::default().phi, value_parser = fiv::scene::arg::positive)]
    phi: f32,
    /// Local operator activity threshold ε.
    #[arg(long, default_value_t = TonemapDesc::default().epsilon, value_parser = fiv::scene::arg::positive)]
    epsilon: f32,
    /// Number of local scales (ratio 1.6 from 1 px).
    #[arg(long, default_value_t = TonemapDesc::default().scales, value_parser = clap::value_parser!(u32).range(2..=12))]
    scales: u32,
    /// Selective: the detector choosing where the local operator runs: `departure` (where its
    /// result is predicted to depart from the global curve) or `sobel` (the thesis's edges).
    #[arg(long, value_enum, default_value_t = DetectorArg::Departure)]
    detector: DetectorArg,
    /// Selective, departure detector: display-value departure tolerated (|√local − √global|).
    #[arg(long, default_value_t = TonemapDesc::default().tolerance, value_parser = fiv::scene::arg::non_negative)]
    tolerance: f32,
    /// Selective, sobel detector: gradient threshold in log10 luminance per pixel.
    #[arg(long, default_value_t = TonemapDesc::default().threshold, value_parser = fiv::scene::arg::non_negative)]
    threshold: f32,
    /// Selective, sobel detector: mask dilation radius in pixels.
    #[arg(long, default_value_t = TonemapDesc::default().dilate)]
    dilate: u32,
    /// Selective, sobel detector: mask feather σ in pixels.
    #[arg(long, default_value_t = TonemapDesc::default().feather, value_parser = fiv::scene::arg::non_negative)]
    feather: f32,
    /// Scaled luminance mapped to white by the global curve (default: none, L/(1+L)).
    #[arg(long, value_parser = fiv::scene::arg::l_white)]
    l_white: Option<f32>,
    /// Selective: also write the feathered mask as a greyscale PNG (a folder for folder input).
    #[arg(long)]
    mask: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum DetectorArg {
    Departure,
    Sobel,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Op {
    Global,
    Local,
    Selective,
}

/// What the window shows first (keys f/t/d switch later).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum ShowArg {
    Fiv,
    Gt,
    Diff,
    /// The FIV path alone (the map without the lights split off it).
    Residual,
    /// Only the lights split off the map.
    Lights,
}

impl From<ShowArg> for fiv::viewer::ViewMode {
    fn from(s: ShowArg) -> Self {
        match s {
            ShowArg::Fiv => fiv::viewer::ViewMode::Fiv,
            ShowArg::Gt => fiv::viewer::ViewMode::GroundTruth,
            ShowArg::Diff => fiv::viewer::ViewMode::Difference,
            ShowArg::Residual => fiv::viewer::ViewMode::Residual,
            ShowArg::Lights => fiv::viewer::ViewMode::Lights,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum BackendArg {
    Auto,
    Cpu,
    Gpu,
}

impl From<BackendArg> for fiv::render::Backend {
    fn from(b: BackendArg) -> Self {
        match b {
            BackendArg::Auto => fiv::render::Backend::Auto,
            BackendArg::Cpu => fiv::render::Backend::Cpu,
            BackendArg::Gpu => fiv::render::Backend::Gpu,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Method {
    /// Fullsphere Irradiance Vectors (on the GPU or the CPU, see --backend), baking what it
    /// needs through the cache.
    Fiv,
    /// Brute-force ground truth: one shadow ray per cube-map texel per pixel.
    Gt,
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`fiv compare ... | head -1`), as command-line tools do,
    // instead of panicking in `println!`. Rust ignores SIGPIPE by default.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    // Without a Wayland session (no XDG_RUNTIME_DIR, no WAYLAND_DISPLAY) libwayland, probed by
    // the Vulkan driver when wgpu starts, prints "XDG_RUNTIME_DIR is invalid" to stderr. An
    // absolute display path that cannot exist makes that probe fail quietly; a session with a
    // display is left alone, and so is the window (winit looks for Wayland first, then X11).
    // Set before any thread starts.
    let opens_window = matches!(
        cli.command,
        Command::Watch {
            headless: false,
            ..
        }
    );
    if !opens_window
        && std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
    {
        std::env::set_var("WAYLAND_DISPLAY", "/nonexistent/fiv-headless");
    }
    let cache_dir = Cache::resolve_dir(cli.cache_dir.as_deref());
    commands::progress::set_verbose(cli.verbose);
    let result = match cli.command {
        Command::Render(args) => render::render(&args, &cache_dir, cli.backend.into(), cli.quiet),
        Command::Bake { scenes } => bake::bake(&scenes, &cache_dir, cli.quiet),
        Command::Study {
            scenes,
            output,
            grids,
            width,
            height,
        } => study::study(
            &study::StudyArgs {
                scenes: &scenes,
                output: &output,
                grids,
                size: SizeOverride { width, height },
                quiet: cli.quiet,
            },
            &cache_dir,
            cli.backend.into(),
        ),
        Command::Cache { action } => bake::cache_command(action, &cache_dir),
        Command::Compare {
            scene,
            output,
            width,
            height,
            grid,
            spp_axis,
            gt_cube,
            reference,
        } => render::compare(
            &scene,
            output,
            render::CompareOptions {
                size: SizeOverride { width, height },
                grid,
                ground_truth: fiv::render::cpu::GroundTruthOptions {
                    samples_per_axis: spp_axis as usize,
                    cube_size: gt_cube.map(|n| n as usize),
                    ..Default::default()
                },
                reference,
            },
            &cache_dir,
            cli.backend.into(),
            cli.quiet,
        ),
        Command::Tonemap(args) => tonemap::tonemap_command(&args, cli.backend.into()),
        Command::Inspect { file } => inspect::inspect(&file),
        Command::Watch {
            scene,
            headless,
            output,
            shaders,
            reloads,
            frames,
            show,
        } => watch::watch(
            &live::WatchArgs {
                scene: &scene,
                output: output.as_deref(),
                shaders: shaders.as_deref(),
                headless,
                reloads,
                frames,
                show: show.into(),
            },
            &cache_dir,
            cli.backend.into(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", commands::terminal_safe(&format!("{e:#}")));
            ExitCode::FAILURE
        }
    }
}

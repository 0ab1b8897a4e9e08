//! `fiv watch SCENE`: the window (see `viewer.rs`), or with `--headless -o OUT` a loop that
//! re-renders OUT after every good change to the scene, the files it references, or the shaders;
//! a bad edit is reported and the last good output (and shader) stays until the next good save.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Result};

use super::device::LazyDevice;
use super::live::{watch_list, SceneLoads, ShaderSet, ShaderSource, WatchArgs, DEBOUNCE};
use super::viewer;
use fiv::assets::AssetCache;
use fiv::pipeline::{write_frame, SizeOverride};
use fiv::render::gpu::GpuFivRenderer;
use fiv::render::Backend;
use fiv::watch::FileWatch;

pub(crate) fn watch(args: &WatchArgs, cache_dir: &Path, backend: Backend) -> Result<()> {
    let assets = AssetCache::open(cache_dir)?;
    let shaders = ShaderSource::new(args.shaders);
    if !args.headless {
        // The orbit camera may look at what the scene's camera misses: bake for any view.
        return viewer::run(args, assets.for_any_view(), shaders, backend);
    }
    let Some(output) = args.output else {
        bail!("--headless needs -o OUT (the image rewritten after every reload)");
    };
    let base =
        super::render::output_bases(Some(output), false, &[args.scene.to_path_buf()]).remove(0);
    let output = base.as_path();
    let mut written_once = false;
    if args.frames.is_some() {
        bail!("--frames counts window frames; with --headless use --reloads N");
    }
    let device = LazyDevice::new(backend);
    let loads = SceneLoads::new(assets);
    let mut watch = FileWatch::new()?;
    let mut good_shaders = shaders.load_initial()?;
    let mut watched: Vec<PathBuf> = vec![args.scene.to_path_buf()];
    let mut reloads = 0;
    loop {
        let start = Instant::now();
        // What the files hold before this reload reads them (see `fiv::watch::snapshot`).
        let seen = fiv::watch::snapshot(&watch_list(args.scene, &watched, &shaders));
        // Shaders first: a broken one keeps the last good one.
        if reloads > 0 {
            match shaders.load() {
                Ok(s) => good_shaders = s,
                Err(e) => eprintln!("error: {e:#} (keeping the last good shaders)"),
            }
        }
        let outcome = render(args.scene, output, &loads, &device, backend, &good_shaders);
        if let Ok((files, _)) = &outcome {
            watched = files.clone();
        }
        // Watch before saying so: whoever reacts to the message may save at once.
        watch.set_files(watch_list(args.scene, &watched, &shaders), Some(&seen))?;
        match outcome {
            Ok((_, on)) => {
                written_once = true;
                let [exr, png] = fiv::output::naming::frame_files(output);
                println!(
                    "rendered {} in {:.2} s ({on}) -> {}, {}",
                    args.scene.display(),
                    start.elapsed().as_secs_f64(),
                    exr.display(),
                    png.display()
                )
            }
            Err(e) if written_once => eprintln!("error: {e:#} (keeping the last good output)"),
            Err(e) => eprintln!(
                "error: {e:#} (nothing written yet: the first good save of the scene renders it)"
            ),
        }
        if args.reloads.is_some_and(|n| reloads >= n) {
            return Ok(());
        }
        if let Some(changed) = watch.next_change(DEBOUNCE, None) {
            let names: Vec<String> = changed.iter().map(|p| p.display().to_string()).collect();
            println!("changed: {}", names.join(", "));
        }
        reloads += 1;
    }
}

/// One frame of the scene to `output`; returns the files it was made from and what rendered
/// it (and whether the last load's geometry was kept). Under `Auto` a software adapter leaves the frame to the CPU twin, which is faster there.
fn render(
    scene: &Path,
    output: &Path,
    loads: &SceneLoads,
    device: &LazyDevice,
    backend: Backend,
    shaders: &ShaderSet,
) -> Result<(Vec<PathBuf>, String)> {
    let loaded = loads.load(scene)?;
    let prepared = &loaded.prepared;
    let camera = prepared.camera(SizeOverride::default())?;
    let gpu = match backend {
        Backend::Cpu => None,
        _ => device.get()?.gpu.as_ref(),
    };
    let (image, on) = match gpu.filter(|ctx| backend == Backend::Gpu || !ctx.is_software()) {
        Some(ctx) => {
            let cpu = prepared.fiv_renderer(&loaded.fiv);
            let mut renderer = GpuFivRenderer::with_shaders(ctx, &cpu, shaders)?;
            (
                renderer.render(&camera)?.0,
                format!("GPU: {}", ctx.info.name),
            )
        }
        None => (
            prepared.render_fiv(&camera, &loaded.fiv, &|_| {}).0,
            "CPU twin".to_string(),
        ),
    };
    let inputs = fiv::output::naming::Inputs::new(&loaded.files);
    let written = write_frame(output, &image, &prepared.scene.desc.tonemap, &[&inputs])?;
    super::progress::report_replaced(&written);
    let kept = loaded.kept_note();
    Ok((loaded.files, format!("{on}{kept}")))
}

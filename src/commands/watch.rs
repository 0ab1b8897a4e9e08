//! `fiv watch SCENE --headless -o OUT`: render, then re-render OUT after every good change to
//! the scene, the files it references, or the shaders; a bad edit is reported and the last good
//! output (and shader) stays until the next good save.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Result};

use super::device::LazyDevice;
use fiv::assets::AssetCache;
use fiv::pipeline::{prepare, write_frame, SizeOverride};
use fiv::render::gpu::{shaders, GpuFivRenderer, ShaderModule};
use fiv::render::Backend;
use fiv::scene::load_scene;
use fiv::watch::FileWatch;

/// Debounce: editors write in bursts; 200 ms of quiet ends one.
const DEBOUNCE: Duration = Duration::from_millis(200);

pub(crate) struct WatchArgs<'a> {
    pub scene: &'a Path,
    pub output: &'a Path,
    pub shaders: Option<&'a Path>,
    pub headless: bool,
    /// Stop after this many reloads (tests, scripted sessions); `None` runs until interrupted.
    pub reloads: Option<u32>,
}

/// The last shaders that compiled, kept when an edit breaks one.
struct ShaderSet {
    gbuffer: ShaderModule,
    shade: ShaderModule,
}

fn load_shaders(dir: Option<&Path>) -> Result<ShaderSet> {
    Ok(match dir {
        Some(d) => ShaderSet {
            gbuffer: shaders::compile_from_dir(d, shaders::GBUFFER)?,
            shade: shaders::compile_from_dir(d, shaders::SHADE)?,
        },
        None => ShaderSet {
            gbuffer: shaders::compile_builtin(shaders::GBUFFER)?,
            shade: shaders::compile_builtin(shaders::SHADE)?,
        },
    })
}

pub(crate) fn watch(args: &WatchArgs, cache_dir: &Path, backend: Backend) -> Result<()> {
    if !args.headless {
        bail!("the windowed viewer is not part of this build yet; run `fiv watch --headless -o OUT SCENE`");
    }
    // Shaders: the given folder, else `shaders/` beside the working directory when present,
    // else the copies built into the binary.
    let shader_dir = args.shaders.map(Path::to_path_buf).or_else(|| {
        Path::new("shaders")
            .is_dir()
            .then(|| PathBuf::from("shaders"))
    });
    let assets = AssetCache::open(cache_dir)?;
    let device = LazyDevice::new(backend);
    let mut watch = FileWatch::new()?;
    let mut good_shaders = match load_shaders(shader_dir.as_deref()) {
        Ok(s) => Some(s),
        Err(e) => {
            eprintln!("error: {e:#} (using the built-in shaders)");
            Some(load_shaders(None)?)
        }
    };
    let mut watched: Vec<PathBuf> = vec![args.scene.to_path_buf()];
    let mut reloads = 0;
    loop {
        let start = Instant::now();
        // What the files hold before this reload reads them (see `fiv::watch::snapshot`).
        let mut before_files = watched.clone();
        before_files.push(args.scene.to_path_buf());
        if let Some(dir) = &shader_dir {
            before_files.extend(shader_files(dir));
        }
        let seen = fiv::watch::snapshot(&before_files);
        // Shaders first: a broken one keeps the last good one.
        if reloads > 0 {
            match load_shaders(shader_dir.as_deref()) {
                Ok(s) => good_shaders = Some(s),
                Err(e) => eprintln!("error: {e:#} (keeping the last good shaders)"),
            }
        }
        let outcome = render(args, &assets, &device, good_shaders.as_ref());
        if let Ok(files) = &outcome {
            watched = files.clone();
        }
        let mut files = watched.clone();
        if !files.iter().any(|f| f == args.scene) {
            files.push(args.scene.to_path_buf());
        }
        if let Some(dir) = &shader_dir {
            files.extend(shader_files(dir));
        }
        // Watch before saying so: whoever reacts to the message may save at once.
        watch.set_files(files, Some(&seen))?;
        match outcome {
            Ok(_) => println!(
                "rendered {} in {:.2} s -> {}",
                args.scene.display(),
                start.elapsed().as_secs_f64(),
                args.output.display()
            ),
            Err(e) => eprintln!("error: {e:#} (keeping the last good output)"),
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

fn shader_files(dir: &Path) -> [PathBuf; 3] {
    [shaders::COMMON, shaders::GBUFFER, shaders::SHADE].map(|f| dir.join(f.name))
}

/// One frame of the scene to `args.output`; returns the files it was made from.
fn render(
    args: &WatchArgs,
    assets: &AssetCache,
    device: &LazyDevice,
    shader_set: Option<&ShaderSet>,
) -> Result<Vec<PathBuf>> {
    let scene = load_scene(args.scene)?;
    let mut files = vec![scene.path.clone(), scene.environment.clone()];
    files.extend(scene.meshes.iter().cloned());
    let prepared = prepare(scene, Some(assets))?;
    for w in &prepared.warnings {
        eprintln!("warning: {w}");
    }
    // Every file the importers read (a glTF's buffers, a USD's layers) counts.
    for m in &prepared.meshes {
        files.extend(m.source_files.iter().cloned());
    }
    let camera = prepared.camera(SizeOverride::default());
    let fiv = prepared.fiv_assets(assets, &())?;
    let device = device.get()?;
    let image = match (&device.gpu, shader_set) {
        (Some(ctx), Some(s)) => {
            let cpu = prepared.fiv_renderer(&fiv);
            GpuFivRenderer::with_shaders(ctx, &cpu, &s.gbuffer, &s.shade)?
                .render(&camera)?
                .0
        }
        _ => prepared.render_fiv(&camera, &fiv, &|_| {}).0,
    };
    write_frame(args.output, &image, &prepared.scene.desc.tonemap)?;
    files.sort();
    files.dedup();
    Ok(files)
}

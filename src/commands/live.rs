//! What `fiv watch` reloads, shared by the headless loop and the window: the scene with its
//! baked assets, and the FIV shaders, each kept at its last good version when an edit breaks it.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

use anyhow::Result;

use fiv::assets::AssetCache;
use fiv::gpu::shaders;
use fiv::pipeline::{Carryover, FivAssets, PreparedScene};
use fiv::scene::load_scene;

/// Debounce: editors write in bursts; 200 ms of quiet ends one.
pub(crate) const DEBOUNCE: Duration = Duration::from_millis(200);

pub(crate) struct WatchArgs<'a> {
    pub scene: &'a Path,
    pub output: Option<&'a Path>,
    pub shaders: Option<&'a Path>,
    pub headless: bool,
    /// Stop after this many reloads (tests, scripted sessions); `None` runs until interrupted.
    pub reloads: Option<u32>,
    /// Window only: close after presenting this many frames (each rendered afresh).
    pub frames: Option<u32>,
    /// Window only: what to show first.
    pub show: fiv::viewer::ViewMode,
}

/// The FIV shaders that compiled last.
pub(crate) type ShaderSet = fiv::render::gpu::FivShaders;

/// Where shaders come from: a folder (watched, recompiled on save) or the built-in copies.
pub(crate) struct ShaderSource {
    pub dir: Option<PathBuf>,
}

impl ShaderSource {
    /// The given folder, else `shaders/` beside the working directory when present, else the
    /// copies built into the binary.
    pub fn new(dir: Option<&Path>) -> ShaderSource {
        let dir = dir.map(Path::to_path_buf).or_else(|| {
            Path::new("shaders")
                .is_dir()
                .then(|| PathBuf::from("shaders"))
        });
        ShaderSource { dir }
    }

    pub fn load(&self) -> Result<ShaderSet> {
        Ok(match &self.dir {
            Some(d) => ShaderSet::from_dir(d)?,
            None => builtin()?,
        })
    }

    /// The first set: a broken folder falls back to the built-in copies (said on stderr).
    pub fn load_initial(&self) -> Result<ShaderSet> {
        self.load().or_else(|e| {
            eprintln!("error: {e:#} (using the built-in shaders)");
            builtin()
        })
    }

    /// The shader files to watch.
    pub fn files(&self) -> Vec<PathBuf> {
        match &self.dir {
            Some(dir) => std::iter::once(shaders::COMMON)
                .chain(shaders::ENTRY_FILES)
                .map(|f| dir.join(f.name))
                .collect(),
            None => Vec::new(),
        }
    }
}

fn builtin() -> Result<ShaderSet> {
    Ok(ShaderSet::builtin()?)
}

/// A scene read, prepared and baked (through the cache), and every file that went into it.
pub(crate) struct LoadedScene {
    pub prepared: PreparedScene,
    pub fiv: FivAssets,
    pub files: Vec<PathBuf>,
    /// Whether the world triangles and BVH are the last load's ([`SceneLoads`]).
    pub kept_geometry: bool,
    /// Whether the CPU twin's shadow maps are the last load's.
    pub kept_light_maps: bool,
}

impl LoadedScene {
    /// What the load kept of the last one, for its line: `, geometry kept` or `, geometry and
    /// shadow maps kept` (empty: nothing).
    pub fn kept_note(&self) -> &'static str {
        match (self.kept_geometry, self.kept_light_maps) {
            (true, true) => ", geometry and shadow maps kept",
            (true, false) => ", geometry kept",
            (false, _) => "",
        }
    }
}

/// The loads of one watched scene, one after another, each keeping what it can of the last
/// good one ([`Carryover`]): an edit that moves no triangle (a material, the camera, the
/// lighting, the tone mapping) builds no BVH, which for millions of triangles is most of a
/// reload, and one that changes no light or shadow flag either casts no CPU shadow maps.
pub(crate) struct SceneLoads {
    assets: AssetCache,
    /// One load runs at a time; a poisoned lock (a load that panicked) still holds its last.
    carryover: Mutex<Carryover>,
}

impl SceneLoads {
    pub fn new(assets: AssetCache) -> SceneLoads {
        SceneLoads {
            assets,
            carryover: Mutex::new(Carryover::default()),
        }
    }

    /// Reads, prepares and bakes the scene at `scene_path`.
    pub fn load(&self, scene_path: &Path) -> Result<LoadedScene> {
        let scene = load_scene(scene_path)?;
        let mut files = vec![scene.path.clone(), scene.environment.clone()];
        files.extend(scene.meshes.iter().cloned());
        let mut carryover = self.carryover.lock().unwrap_or_else(|e| e.into_inner());
        let prepared = carryover.prepare(scene, Some(&self.assets))?;
        for w in &prepared.warnings {
            eprintln!("warning: {}", super::terminal_safe(w));
        }
        // Every file the importers read (a glTF's buffers, a USD's layers) counts.
        for m in &prepared.meshes {
            files.extend(m.source_files.iter().cloned());
        }
        let fiv = carryover.fiv_assets(&prepared, &self.assets, &())?;
        files.sort();
        files.dedup();
        Ok(LoadedScene {
            kept_geometry: prepared.geometry.kept_world(),
            kept_light_maps: carryover.kept_light_maps(),
            prepared,
            fiv,
            files,
        })
    }
}

/// The files a watch follows: the scene's (or just the scene file, before it ever loaded) and
/// the shaders.
pub(crate) fn watch_list(
    scene: &Path,
    scene_files: &[PathBuf],
    shaders: &ShaderSource,
) -> Vec<PathBuf> {
    let mut files = scene_files.to_vec();
    if !files.iter().any(|f| f == scene) {
        files.push(scene.to_path_buf());
    }
    files.extend(shaders.files());
    files
}

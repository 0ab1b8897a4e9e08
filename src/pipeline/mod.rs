//! The stages wired together: scene file → resolved scene → imported assets → lighting and
//! geometry → frame. Each step is a plain function of plain data; the CLI calls these.

mod animate;
mod fiv_assets;
mod import;
mod output;

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use crate::assets::{AssetCache, AssetReport};
use crate::cache::CacheError;
use crate::env::{EnvLighting, Extraction};
use crate::hdr::HdrImage;
use crate::import::{ImportError, Mesh};
use crate::output::OutputError;
use crate::raycast::{RayScene, WorldTriangles};
use crate::render::cpu::{GroundTruth, GroundTruthOptions};
use crate::render::{Camera, RenderStats};
use crate::scene::{load_scene, ResolvedScene, SceneError};

pub use animate::{Placements, SequenceRenderer};
pub use fiv_assets::{bake_scene, BakeObserver, Carryover, FivAssets, TurningInstance};
pub use import::{import_scene, ImportedScene, SELF_SHADOW_MAX_EDGE};
pub use output::{
    tonemap_for_display, tonemap_pair_for_display, write_frame, write_sequence_frame,
};

/// Any failure of the pipeline; each variant names the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Cache(#[from] CacheError),
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
    /// An image size that cannot be rendered (too large, or too much memory for this machine).
    #[error("{path}: {message}", path = path.display())]
    Size {
        path: std::path::PathBuf,
        message: String,
    },
    /// A scene whose geometry needs more memory than this process may allocate.
    #[error("{path}: {message}", path = path.display())]
    Memory {
        path: std::path::PathBuf,
        message: String,
    },
    /// A setting the scene's data cannot be stored or rendered with (`fiv.storage: F16` under
    /// a map past half range).
    #[error("{path}: {message}", path = path.display())]
    Setting {
        path: std::path::PathBuf,
        message: String,
    },
}

/// Bytes a frame holds per pixel at its peak, generously: the radiance, the G-buffer (position,
/// normal, albedo), the tone-mapped copy and its planes, and the encoded files.
pub const FRAME_BYTES_PER_PIXEL: u64 = 96;

/// The largest cube face [`PreparedScene::ground_truth_cube`] picks (`--gt-cube` goes to 512).
pub const MAX_GROUND_TRUTH_CUBE: usize = 256;

/// A scene with its assets imported and its lighting and ray-casting structures built.
pub struct PreparedScene {
    pub scene: ResolvedScene,
    /// One per distinct mesh file, shared by its instances.
    pub meshes: Vec<Arc<Mesh>>,
    pub env: EnvLighting,
    /// What light extraction found in the map (env::lights), for the user.
    pub extraction: Extraction,
    pub geometry: RayScene,
    /// Non-fatal remarks from import (dropped triangles, clamped texels, ...).
    pub warnings: Vec<String>,
    pub timings: PrepareTimings,
    /// What the asset cache did, when one was used.
    pub assets: Vec<AssetReport>,
}

/// Wall-clock seconds of each preparation step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PrepareTimings {
    /// Reading and validating meshes and the environment map.
    pub import: f64,
    /// Cube-map resampling, `E(N)` and `FIV_tot`.
    pub lighting: f64,
    /// World-space triangles and the BVH.
    pub geometry: f64,
}

/// Reads, imports and prepares a scene file (lighting computed, no cache).
pub fn prepare_scene_file(path: &Path) -> Result<PreparedScene, Error> {
    prepare(load_scene(path)?, None)
}

/// Imports and prepares a scene; environment products come from `assets` when given.
pub fn prepare(scene: ResolvedScene, assets: Option<&AssetCache>) -> Result<PreparedScene, Error> {
    prepare_reusing(scene, assets, None)
}

/// [`prepare`], keeping `previous` (an earlier scene's [`RayScene::world`]) as the scene's
/// world triangles and BVH where its meshes and transforms are those of `previous`: a live
/// reload after an edit that moves no triangle builds no BVH.
pub fn prepare_reusing(
    scene: ResolvedScene,
    assets: Option<&AssetCache>,
    previous: Option<Arc<WorldTriangles>>,
) -> Result<PreparedScene, Error> {
    let start = Instant::now();
    let imported = import_scene(scene)?;
    let import = start.elapsed().as_secs_f64();
    let (mut env, report) = imported.lighting(assets)?;
    let ImportedScene {
        scene,
        meshes,
        warnings,
        extraction,
        ..
    } = imported;
    let instances = crate::raycast::scene_instances(&scene, &meshes);
    if let Some(k) = scene.ground() {
        env.ground = Some(Arc::new(ground_sky(&env, &instances[k])));
    }
    let lighting = start.elapsed().as_secs_f64() - import;
    check_world_size(&scene, &instances)?;
    let geometry = RayScene::reusing(instances, previous);
    let timings = PrepareTimings {
        import,
        lighting,
        geometry: start.elapsed().as_secs_f64() - import - lighting,
    };
    Ok(PreparedScene {
        scene,
        meshes,
        env,
        extraction,
        geometry,
        warnings,
        timings,
        assets: report.into_iter().collect(),
    })
}

/// The sky past the edge of `ground` (the scene's ground, placed) under `env`'s map.
fn ground_sky(
    env: &EnvLighting,
    ground: &crate::raycast::Instance,
) -> crate::env::ground::GroundSky {
    let points: Vec<glam::Vec3> = (ground.mesh.positions.iter())
        .map(|&p| ground.transform.transform_point3(p))
        .collect();
    let height = points.iter().map(|p| p.y as f64).sum::<f64>() / points.len().max(1) as f64;
    crate::env::ground::GroundSky::new(
        &env.background,
        env.placement.to_world(),
        env.placement.intensity,
        height as f32,
        &points,
    )
}

/// Bytes the world's triangles take while their BVH is built, per triangle, generously: 330
/// measured (peak resident memory over world triangles, 1,000 to 2,000 instances of a refined
/// tetrahedron, `/usr/bin/time -v fiv bake`), rounded up.
pub const WORLD_BYTES_PER_TRIANGLE: u64 = 400;

/// The most triangles a world may hold: the BVH indexes them with 32 bits.
pub const MAX_WORLD_TRIANGLES: u64 = 1 << 30;

/// Refuses a world too large to build here, before it is built: its instances' triangles in
/// all (a self-shadowed mesh counts as refined) against [`MAX_WORLD_TRIANGLES`] and this
/// process's memory (10,000 instances of a small refined mesh once took the machine's 24 GB,
/// and the BVH builder panicked where the count passed its limits).
fn check_world_size(
    scene: &ResolvedScene,
    instances: &[crate::raycast::Instance],
) -> Result<(), Error> {
    let triangles: u64 = instances
        .iter()
        .map(|i| i.mesh.triangles.len() as u64)
        .sum();
    let needed = triangles.saturating_mul(WORLD_BYTES_PER_TRIANGLE);
    let largest = instances
        .iter()
        .max_by_key(|i| i.mesh.triangles.len())
        .map_or(0, |i| i.mesh.triangles.len());
    let what = format!(
        "the scene's {} objects make {triangles} triangles (up to {largest} an object, a \
         self-shadowed mesh counted as refined)",
        instances.len()
    );
    if triangles > MAX_WORLD_TRIANGLES {
        return Err(Error::Memory {
            path: scene.path.clone(),
            message: format!("{what}, more than the {MAX_WORLD_TRIANGLES} a world may hold"),
        });
    }
    match crate::memory::available() {
        Some(available) if needed > available => Err(Error::Memory {
            path: scene.path.clone(),
            message: format!(
                "{what}: their BVH needs about {:.1} GB and {:.1} GB is available; expected \
                 fewer objects, or `self_shadows: false` on small ones (a self-shadowed mesh is \
                 refined to thousands of triangles)",
                needed as f64 / 1e9,
                available as f64 / 1e9
            ),
        }),
        _ => Ok(()),
    }
}

/// Image size overrides from the command line.
#[derive(Debug, Clone, Copy, Default)]
pub struct SizeOverride {
    pub width: Option<u32>,
    pub height: Option<u32>,
}

impl PreparedScene {
    /// Every file this scene was made from: the scene file, its map, its meshes and what they
    /// name (a glTF's buffers and textures, an OBJ's `.mtl` and textures, a USD's layers). No
    /// output may replace one of them (`output::naming::refuse_inputs`).
    pub fn input_files(&self) -> Vec<std::path::PathBuf> {
        let mut files = vec![self.scene.path.clone(), self.scene.environment.clone()];
        files.extend(self.scene.meshes.iter().cloned());
        for m in &self.meshes {
            files.extend(m.source_files.iter().cloned());
        }
        files.sort();
        files.dedup();
        files
    }

    /// The scene's camera at its own size, or at the overridden one. With only one of width and
    /// height given, the other keeps the scene's aspect ratio.
    ///
    /// Refuses a size beyond [`MAX_IMAGE_SIZE`](crate::scene::MAX_IMAGE_SIZE) on either axis
    /// (the derived one included) and a frame whose estimated memory exceeds what this machine
    /// has available, before anything is allocated.
    pub fn camera(&self, size: SizeOverride) -> Result<Camera, Error> {
        let c = &self.scene.desc.camera;
        let aspect = c.height as f64 / c.width as f64;
        let (w, h) = match (size.width, size.height) {
            (Some(w), Some(h)) => (w as f64, h as f64),
            (Some(w), None) => (w as f64, (w as f64 * aspect).round().max(1.0)),
            (None, Some(h)) => ((h as f64 / aspect).round().max(1.0), h as f64),
            (None, None) => (c.width as f64, c.height as f64),
        };
        let max = crate::scene::MAX_IMAGE_SIZE as f64;
        let size_error = |message: String| Error::Size {
            path: self.scene.path.clone(),
            message,
        };
        if !(1.0..=max).contains(&w) || !(1.0..=max).contains(&h) {
            return Err(size_error(format!(
                "a {w}×{h} frame (the scene's aspect ratio kept); expected width and height \
                 from 1 to {max} pixels"
            )));
        }
        let needed = (w * h) as u64 * FRAME_BYTES_PER_PIXEL;
        if let Some(available) = crate::memory::available() {
            if needed > available {
                return Err(size_error(format!(
                    "a {w}×{h} frame needs about {:.1} GB and {:.1} GB is available; \
                     expected a smaller --width/--height",
                    needed as f64 / 1e9,
                    available as f64 / 1e9
                )));
            }
        }
        Ok(Camera::from_desc(c, w as usize, h as usize))
    }

    /// The cube face a whole-map ground truth (`--gt-cube`) needs to resolve the lights: the
    /// scene's, or where lights were split off, one whose texels (about `2/n` radians) are no
    /// wider than the smallest light's radius, at most [`MAX_GROUND_TRUTH_CUBE`]: on coarser
    /// texels a light's shadow is point-sampled once per texel (the scene's 6×16×16 cube smears
    /// a 1.5° sun over 7°). The default ground truth needs none: it traces the lights at the
    /// map's own resolution.
    pub fn ground_truth_cube(&self) -> usize {
        let n = self.env.layout.n;
        match self.env.lights.iter().map(|l| l.radius).reduce(f32::min) {
            Some(r) => {
                let wanted = (2.0 / r.max(1e-6)).ceil().min(MAX_GROUND_TRUTH_CUBE as f32) as usize;
                n.max(wanted.next_multiple_of(16).min(MAX_GROUND_TRUTH_CUBE))
            }
            None => n,
        }
    }

    pub fn render_ground_truth(
        &self,
        camera: &Camera,
        options: GroundTruthOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (HdrImage, RenderStats) {
        // The ground truth integrates the whole map: the lights are not split off there.
        let (mut image, stats) = match options.cube_size {
            Some(n) => {
                let env = self.env.whole(n);
                GroundTruth::new(&self.geometry, &env).render(camera, options, progress)
            }
            None => GroundTruth::with_lights_at_map_resolution(&self.geometry, &self.env.traced())
                .render(camera, options, progress),
        };
        self.apply_intensity(&mut image);
        (image, stats)
    }
}

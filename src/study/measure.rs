//! Measuring a study's points: the ground truth once per scene, the bakes through the asset
//! cache (each grid size once; the f16 point reuses the f32 bake, stored rounded), then per
//! point the frames, the errors and the tone-mapped errors. Ground truths and points are cache
//! entries of their own, keyed by every input file's content and the point's settings.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use super::{
    Measured, Row, StudyError, StudyPoint, Sweep, ToneMappedError, STUDY_VERSION, TONE_MAPPERS,
};
use crate::assets::AssetCache;
use crate::bake::codec;
use crate::bake::FivGrid;
use crate::cache::{hash_file, Recipe};
use crate::gpu::GpuContext;
use crate::hdr::HdrImage;
use crate::metrics::{flip, nrmse};
use crate::pipeline::{prepare, FivAssets, PreparedScene, SizeOverride};
use crate::render::cpu::GroundTruthOptions;
use crate::render::gpu::GpuFivRenderer;
use crate::render::Camera;
use crate::scene::{load_scene, GridChoice, Storage};
use crate::shading::grid_lookup::GridLookup;
use crate::tonemap::{tonemap, TonemapParams};

/// GPU frames averaged per point (after one warm-up).
const GPU_FRAMES: u32 = 3;

/// Told what the study does, for progress bars and logs.
pub trait StudyObserver: Sync {
    /// A scene's sweep begins: `points` points, of which `cached` are already measured.
    fn scene(&self, scene: &str, points: usize, cached: usize);
    /// A long step (ground truth, a bake) begins.
    fn step(&self, what: &str);
    fn point(&self, row: &Row, reused: bool);
}

impl StudyObserver for () {
    fn scene(&self, _: &str, _: usize, _: usize) {}
    fn step(&self, _: &str) {}
    fn point(&self, _: &Row, _: bool) {}
}

/// Where a study runs: the cache, the GPU (frame times; `None` measures the CPU only) and the
/// frame size.
pub struct Study<'a> {
    pub assets: &'a AssetCache,
    pub gpu: Option<&'a GpuContext>,
    pub size: SizeOverride,
}

impl Study<'_> {
    /// Measures every point of `sweep` (default: [`Sweep::for_scene`]) on the scene at `path`.
    pub fn run_scene(
        &self,
        path: &Path,
        sweep: impl FnOnce(&crate::scene::ResolvedScene) -> Sweep,
        observer: &dyn StudyObserver,
    ) -> Result<Vec<Row>, StudyError> {
        let scene = load_scene(path).map_err(crate::pipeline::Error::from)?;
        let name = path.file_stem().map_or_else(
            || path.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let mut prepared = prepare(scene, Some(self.assets))?;
        // Prepared first: which object is the scene's ground is known once it is imported.
        let sweep = sweep(&prepared.scene);
        let camera = prepared.camera(self.size)?;
        let inputs = scene_inputs(&prepared)?;
        let device = self.gpu.map_or_else(|| "cpu".to_string(), |g| g.describe());
        let point_recipe = |p: &StudyPoint| Recipe {
            baker: "study-point",
            version: STUDY_VERSION,
            settings: format!(
                "{} {}x{} frame-times-on={device}",
                p.describe(),
                camera.width,
                camera.height
            ),
            inputs: inputs.clone(),
        };
        let identity =
            |p: &StudyPoint| format!("study-point scene={} {}", path.display(), p.describe());
        let points = sweep.points();
        let cached: Vec<Option<Measured>> = points
            .iter()
            .map(|p| {
                self.assets
                    .cache
                    .get(&point_recipe(p), &identity(p))
                    .ok()
                    .and_then(|b| Measured::from_csv(&String::from_utf8_lossy(&b)))
            })
            .collect();
        observer.scene(&name, points.len(), cached.iter().flatten().count());
        let mut rows = Vec::new();
        let mut truth: Option<GroundTruth> = None;
        // f32 assets (and bake seconds) per grid size, so the f16 point needs no bake of its own.
        let mut baked: HashMap<String, (FivAssets, Option<f64>)> = HashMap::new();
        for (point, cached) in points.iter().zip(cached) {
            let measured = match cached {
                Some(m) => {
                    let row = Row {
                        scene: name.clone(),
                        point: *point,
                        measured: m,
                    };
                    observer.point(&row, true);
                    rows.push(row);
                    continue;
                }
                None => {
                    if truth.is_none() {
                        observer.step(&format!(
                            "{name}: ground truth {}x{}",
                            camera.width, camera.height
                        ));
                        truth = Some(self.ground_truth(&prepared, &camera, &inputs, path)?);
                    }
                    let gt = truth.as_ref().expect("made above");
                    // CapFit's grids also hold the blocked radiance: a bake of their own.
                    let with_mass = point.partial.needs_mass();
                    let grid_key = format!("{} mass={with_mass}", point.grid);
                    if !baked.contains_key(&grid_key) {
                        let what = if with_mass { " CapFit" } else { "" };
                        observer.step(&format!("{name}: baking {}{what} grids", point.grid));
                        prepared.scene.desc.fiv.grid = GridChoice::Fixed(point.grid);
                        prepared.scene.desc.fiv.storage = Storage::F32;
                        prepared.scene.desc.fiv.partial = point.partial;
                        let fiv = prepared.fiv_assets(self.assets, &())?;
                        let seconds = fiv
                            .reports
                            .iter()
                            .filter(|r| r.kind == crate::assets::JobKind::OccluderGrid)
                            .map(|r| r.bake_seconds)
                            .sum::<Option<f64>>();
                        baked.insert(grid_key.clone(), (fiv, seconds));
                    }
                    let (fiv32, bake_seconds) = &baked[&grid_key];
                    let fiv = match point.storage {
                        Storage::F32 => None,
                        Storage::F16 => Some(rounded_to_f16(fiv32)),
                    };
                    self.measure(
                        &prepared,
                        &camera,
                        fiv.as_ref().unwrap_or(fiv32),
                        *bake_seconds,
                        point,
                        gt,
                        &name,
                    )?
                }
            };
            self.assets.cache.put(
                &point_recipe(point),
                &identity(point),
                &format!("kind: study-point\nfor: {name} {}\n", point.describe()),
                measured.to_csv().as_bytes(),
            )?;
            let row = Row {
                scene: name.clone(),
                point: *point,
                measured,
            };
            observer.point(&row, false);
            rows.push(row);
        }
        Ok(rows)
    }

    #[allow(clippy::too_many_arguments)]
    fn measure(
        &self,
        prepared: &PreparedScene,
        camera: &Camera,
        fiv: &FivAssets,
        bake_seconds: Option<f64>,
        point: &StudyPoint,
        gt: &GroundTruth,
        scene: &str,
    ) -> Result<Measured, StudyError> {
        let metric = |message: String| StudyError::Metric {
            scene: scene.to_string(),
            message,
        };
        let mut cpu = prepared.fiv_renderer(fiv);
        cpu.settings.grid = GridChoice::Fixed(point.grid);
        cpu.settings.storage = point.storage;
        cpu.settings.partial = point.partial;
        cpu.settings.overlap = point.overlap;
        let (image, stats) = cpu.render(camera, &|_| {});
        let gpu_frame_ms = match self.gpu {
            Some(ctx) => {
                let mut renderer = GpuFivRenderer::new(ctx, &cpu)?;
                Some(renderer.frame_time(camera, GPU_FRAMES)?.wall.as_secs_f64() * 1e3)
            }
            None => None,
        };
        let nrmse_hdr = nrmse(&gt.image, &image).map_err(metric)?;
        let mut tonemapped = [ToneMappedError {
            nrmse: 0.0,
            flip_mean: 0.0,
        }; 3];
        for (k, params) in gt.params.iter().enumerate() {
            let display = tonemap(&image, params).display;
            tonemapped[k] = ToneMappedError {
                nrmse: nrmse(&gt.display[k], &display).map_err(metric)?,
                flip_mean: flip(&gt.display[k], &display).map_err(metric)?.mean as f64,
            };
        }
        // The grids as baked (radial shells no receiver reaches are not stored), each once.
        let mut distinct: Vec<&Arc<FivGrid>> = fiv.grids.iter().map(|g| &g.grid).collect();
        distinct.sort_by_key(|g| Arc::as_ptr(g));
        distinct.dedup_by_key(|g| Arc::as_ptr(g));
        let grid_bytes: u64 = distinct
            .iter()
            .map(|g| g.spec.data_bytes(point.storage))
            .sum();
        Ok(Measured {
            grid_mib: grid_bytes as f64 / (1024.0 * 1024.0),
            bake_seconds,
            cpu_frame_ms: stats.seconds * 1e3,
            gpu_frame_ms,
            nrmse_hdr,
            tonemapped,
        })
    }

    /// The scene's ground truth at `camera`, from the cache when an earlier study made it.
    fn ground_truth(
        &self,
        prepared: &PreparedScene,
        camera: &Camera,
        inputs: &[(String, [u8; 32])],
        path: &Path,
    ) -> Result<GroundTruth, StudyError> {
        let recipe = Recipe {
            baker: "study-ground-truth",
            version: STUDY_VERSION,
            settings: format!("{}x{} centre sample exr", camera.width, camera.height),
            inputs: inputs.to_vec(),
        };
        let identity = format!("study-ground-truth scene={}", path.display());
        let image = match self
            .assets
            .cache
            .get(&recipe, &identity)
            .ok()
            .and_then(|b| decode_image(&b, camera))
        {
            Some(image) => image,
            None => {
                let (image, _) =
                    prepared.render_ground_truth(camera, GroundTruthOptions::default(), &|_| {});
                self.assets.cache.put(
                    &recipe,
                    &identity,
                    &format!("kind: study-ground-truth\nfor: {}\n", path.display()),
                    &crate::output::encode_exr(path, &image)
                        .map_err(crate::pipeline::Error::from)?,
                )?;
                image
            }
        };
        // Each operator with the ground truth's exposure, which the FIV images are then
        // tone-mapped with too: the figures measure the lighting, not the exposure.
        let (params, display) = TONE_MAPPERS
            .iter()
            .map(|&op| {
                let p = TonemapParams {
                    operator: op,
                    ..TonemapParams::from_desc(&prepared.scene.desc.tonemap)
                };
                let out = tonemap(&image, &p);
                let p = TonemapParams {
                    log_average: Some(out.log_average),
                    ..p
                };
                (p, out.display)
            })
            .unzip();
        Ok(GroundTruth {
            image,
            params,
            display,
        })
    }
}

/// The ground truth and its tone-mapped versions, one per [`TONE_MAPPERS`] entry, with the
/// settings (its exposure included) the FIV images are tone-mapped with.
struct GroundTruth {
    image: HdrImage,
    params: Vec<TonemapParams>,
    display: Vec<HdrImage>,
}

/// Content hashes of everything the scene's images depend on: the scene file (placement,
/// materials, camera), the map and every mesh file read.
fn scene_inputs(prepared: &PreparedScene) -> Result<Vec<(String, [u8; 32])>, StudyError> {
    let s = &prepared.scene;
    let mut inputs = vec![
        ("scene".to_string(), hash_file(&s.path)?),
        ("env".to_string(), hash_file(&s.environment)?),
    ];
    for (k, mesh) in prepared.meshes.iter().enumerate() {
        for (n, file) in mesh.source_files.iter().enumerate() {
            inputs.push((format!("mesh {k} file {n}"), hash_file(file)?));
        }
    }
    Ok(inputs)
}

/// `assets` with every grid and self-shadow FIV rounded to half precision, as an f16 cache
/// entry would hold them (the bake is the same; only the stored precision differs).
fn rounded_to_f16(assets: &FivAssets) -> FivAssets {
    let mut grids: HashMap<*const FivGrid, (Arc<FivGrid>, Arc<GridLookup>)> = HashMap::new();
    let placed = assets
        .grids
        .iter()
        .map(|g| {
            let (rounded, lookup) = grids
                .entry(Arc::as_ptr(&g.grid))
                .or_insert_with(|| {
                    let bytes = codec::encode_grid(&g.grid, Storage::F16);
                    let rounded = codec::decode_grid(&bytes).expect("own encoding").0;
                    let lookup = Arc::new(GridLookup::new(&rounded));
                    (Arc::new(rounded), lookup)
                })
                .clone();
            crate::render::cpu::PlacedGrid {
                grid: rounded,
                lookup,
                ..g.clone()
            }
        })
        .collect();
    let self_fivs = assets
        .self_fivs
        .iter()
        .map(|f| {
            f.as_ref().map(|fivs| {
                let mut w = codec::Writer::default();
                w.fivs(fivs, Storage::F16);
                let mut r = codec::Reader::new(&w.0);
                Arc::new(r.fivs(Some(fivs.len())).expect("own encoding").0)
            })
        })
        .collect();
    FivAssets {
        grids: placed,
        self_fivs,
        reports: Vec::new(),
        skipped: assets.skipped.clone(),
        lights: assets.lights.clone(),
        light_maps: assets.light_maps.clone(),
        cast_from: assets.cast_from.clone(),
        // A study's scenes are still: nothing turns, nothing is blended again.
        turning: Vec::new(),
    }
}

/// A cached image is an EXR (the format fiv writes frames in): any EXR tool can open it.
fn decode_image(bytes: &[u8], camera: &Camera) -> Option<HdrImage> {
    crate::output::decode_exr(bytes)
        .ok()
        .filter(|image| (image.width, image.height) == (camera.width, camera.height))
}

//! The stages wired together: scene file → resolved scene → imported assets → lighting and
//! geometry → frame. Each step is a plain function of plain data; the CLI calls these.

use std::collections::HashSet;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use crate::assets::{AssetCache, AssetJob, AssetReport, JobKind, Skipped};
use crate::cache::{CacheError, CacheKey};
use crate::env::{extract_lights, EnvLighting, EnvPlacement, Extraction, Fiv, LightSplit};
use crate::hdr::HdrImage;
use crate::import::{read_envmap, read_mesh, ImportError, LatLongMap, Mesh};
use crate::output::{encode_exr, encode_png, write_files, OutputError};
use crate::raycast::RayScene;
use crate::render::cpu::{FivRenderer, GroundTruth, GroundTruthOptions, PlacedGrid};
use crate::render::gpu::GpuFivRenderer;
use crate::render::{Camera, FivDevice, RenderStats};
use crate::scene::{load_scene, ResolvedScene, SceneError, TonemapDesc};
use crate::shading::grid_lookup::GridLookup;
use crate::shading::light_shadow::ShadowedLight;
use crate::shading::occlusion::Reach;
use crate::shading::shadow_fit::{light_axes, LightFootprint};
use crate::shading::support::SupportTable;
use crate::tonemap::{tonemap, TonemapParams};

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

/// A scene's files read: meshes (shared by their instances) and the environment map.
pub struct ImportedScene {
    pub scene: ResolvedScene,
    pub meshes: Vec<Arc<Mesh>>,
    pub map: Arc<LatLongMap>,
    /// The map's dominant sources, split off as the scene's `environment.lights` says.
    pub extraction: Extraction,
    pub warnings: Vec<String>,
}

/// Imports every file a resolved scene references.
pub fn import_scene(scene: ResolvedScene) -> Result<ImportedScene, Error> {
    let mut warnings = scene.warnings.clone();
    let mut meshes: Vec<Arc<Mesh>> = Vec::with_capacity(scene.meshes.len());
    // Textures the meshes name are reported together, as the scene's own missing files are.
    let mut missing = Vec::new();
    for (k, path) in scene.meshes.iter().enumerate() {
        match read_mesh(path) {
            Ok(mesh) => {
                let self_shadowed = scene.objects.iter().any(|o| o.mesh == k && o.self_shadows);
                meshes.push(Arc::new(if self_shadowed {
                    refined_for_self_shadows(mesh)
                } else {
                    mesh
                }))
            }
            Err(ImportError::MissingFiles { files, .. }) => {
                let (line, col) = scene.mesh_locations[k];
                missing.extend(files.into_iter().map(|(written, resolved)| {
                    crate::scene::MissingFile {
                        field: format!("texture of {} ({})", scene.mesh_fields[k], path.display()),
                        written,
                        resolved,
                        line,
                        col,
                    }
                }));
            }
            Err(e) => return Err(e.into()),
        }
    }
    if !missing.is_empty() {
        return Err(SceneError::MissingFiles {
            path: scene.path.clone(),
            files: missing,
        }
        .into());
    }
    for (mesh, path) in meshes.iter().zip(&scene.meshes) {
        for w in &mesh.stats.warnings {
            warnings.push(format!("{}: {w}", path.display()));
        }
    }
    check_world_extent(&scene, &meshes)?;
    let map: Arc<LatLongMap> = Arc::new(read_envmap(&scene.environment)?);
    if map.repairs.total() > 0 {
        warnings.push(format!("{}: {}", scene.environment.display(), map.repairs));
    }
    let extraction = extract_lights(&map, &scene.desc.environment.lights);
    Ok(ImportedScene {
        scene,
        meshes,
        map,
        extraction,
        warnings,
    })
}

/// The longest edge a self-shadowed mesh keeps, in bounding radii: self-shadow FIVs are baked
/// per vertex and interpolated across triangles, so a coarse mesh's long triangles would smear
/// one vertex's occlusion over a whole face, and a wall of another part crossing a triangle
/// blends its two sides over the triangle's width (docs/accuracy.md, fixes 1, 10 and 14).
///
/// 0.05: against 0.1 (with crossed edges refined to 0.05 at walls), every cell of the matrix
/// is as good or better (the assembly × studio's FLIP 0.0246 → 0.0179) for 2.4–3.5× the
/// vertices of the coarse meshes; 0.025 at walls on top of it made the assembly worse.
pub const SELF_SHADOW_MAX_EDGE: f32 = 0.05;

/// Then split where a wall of another part stands on a vertex ([`crate::bake::walls`]) and at
/// creases ([`crate::import::CREASE_ANGLE_DEG`]), so each vertex's FIV is baked for one side.
fn refined_for_self_shadows(mesh: Mesh) -> Mesh {
    let (lo, hi) = mesh.bounds();
    let radius = (hi - lo).length() * 0.5;
    let (refined, added) = mesh.refined(SELF_SHADOW_MAX_EDGE * radius);
    let mesh = if added == 0 { mesh } else { refined };
    let (split, added) = crate::bake::walls::split_at_walls(&mesh);
    let mesh = if added == 0 { mesh } else { split };
    let (split, added) = mesh.split_at_creases(crate::import::CREASE_ANGLE_DEG);
    if added == 0 {
        mesh
    } else {
        split
    }
}

/// Every placed vertex within ±[`MAX_COORDINATE`](crate::import::MAX_COORDINATE): beyond it
/// squared distances and BVH quantisation overflow f32 (a 1e30 scale crashed the BVH builder).
fn check_world_extent(scene: &ResolvedScene, meshes: &[Arc<Mesh>]) -> Result<(), Error> {
    let limit = crate::import::MAX_COORDINATE;
    for o in &scene.objects {
        let (lo, hi) = meshes[o.mesh].bounds();
        let corners = (0..8).map(|c| {
            let pick = |bit: u32, a: f32, b: f32| if c & bit == 0 { a } else { b };
            o.transform.transform_point3(glam::Vec3::new(
                pick(1, lo.x, hi.x),
                pick(2, lo.y, hi.y),
                pick(4, lo.z, hi.z),
            ))
        });
        for p in corners {
            if !p.is_finite() || p.abs().max_element() > limit {
                return Err(SceneError::Object {
                    path: scene.path.clone(),
                    object: format!("{} ({})", o.name, scene.meshes[o.mesh].display()),
                    message: format!(
                        "placed by its scale, rotation and translation it reaches ({:e}, {:e}, {:e}); \
                         expected every coordinate within ±{limit:e} scene units",
                        p.x, p.y, p.z
                    ),
                }
                .into());
            }
        }
    }
    Ok(())
}

impl ImportedScene {
    pub fn placement(&self) -> EnvPlacement {
        let e = &self.scene.desc.environment;
        EnvPlacement {
            rotation_y_deg: e.rotation_y,
            intensity: e.intensity,
        }
    }

    /// The environment products, through the cache when one is given.
    pub fn lighting(
        &self,
        assets: Option<&AssetCache>,
    ) -> Result<(EnvLighting, Option<AssetReport>), Error> {
        let n = self.scene.desc.environment.cube_size as usize;
        let split = self.split();
        match assets {
            None => Ok((
                EnvLighting::split(self.map.clone(), &split, self.placement(), n),
                None,
            )),
            Some(cache) => {
                let env_job = cache.env_job(&self.scene)?;
                let (env, report) =
                    cache.env_products(&env_job, self.map.clone(), &split, self.placement(), n)?;
                Ok((env, Some(report)))
            }
        }
    }

    /// The map as the FIV path sees it and the lights taken out of it.
    pub fn split(&self) -> LightSplit {
        LightSplit::from_extraction(&self.map, &self.extraction)
    }
}

/// Reads, imports and prepares a scene file (lighting computed, no cache).
pub fn prepare_scene_file(path: &Path) -> Result<PreparedScene, Error> {
    prepare(load_scene(path)?, None)
}

/// Imports and prepares a scene; environment products come from `assets` when given.
pub fn prepare(scene: ResolvedScene, assets: Option<&AssetCache>) -> Result<PreparedScene, Error> {
    let start = Instant::now();
    let imported = import_scene(scene)?;
    let import = start.elapsed().as_secs_f64();
    let (env, report) = imported.lighting(assets)?;
    let ImportedScene {
        scene,
        meshes,
        warnings,
        extraction,
        ..
    } = imported;
    let lighting = start.elapsed().as_secs_f64() - import;
    let instances = crate::raycast::scene_instances(&scene, &meshes);
    let geometry = RayScene::new(instances);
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

/// Memory this machine can still give (Linux: `MemAvailable`), or `None` where unknown.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: u64 = info
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?
        .trim()
        .strip_suffix("kB")?
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// Image size overrides from the command line.
#[derive(Debug, Clone, Copy, Default)]
pub struct SizeOverride {
    pub width: Option<u32>,
    pub height: Option<u32>,
}

impl PreparedScene {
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
        if let Some(available) = available_memory() {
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
        if let Some(n) = options.cube_size {
            let env = self.env.whole(n);
            return GroundTruth::new(&self.geometry, &env).render(camera, options, progress);
        }
        GroundTruth::with_lights_at_map_resolution(&self.geometry, &self.env)
            .render(camera, options, progress)
    }
}

/// What the FIV renderer needs beyond the scene: grids and self-shadow FIVs per instance.
pub struct FivAssets {
    pub grids: Vec<PlacedGrid>,
    pub self_fivs: Vec<Option<Arc<Vec<Fiv>>>>,
    pub reports: Vec<AssetReport>,
    /// What was not baked because no receiver needs it.
    pub skipped: Vec<Skipped>,
    /// The lights split from the map, with their shadow frames.
    pub lights: Vec<ShadowedLight>,
    /// The CPU twin's shadow maps of `lights`, ray-cast on first use.
    pub light_maps: Arc<std::sync::OnceLock<Vec<Option<crate::shading::light_shadow::ShadowMap>>>>,
}

impl PreparedScene {
    /// Fetches (or bakes) every grid and self-shadow FIV set the scene needs, and places them.
    pub fn fiv_assets(
        &self,
        assets: &AssetCache,
        observer: &dyn BakeObserver,
    ) -> Result<FivAssets, Error> {
        let mut grids = std::collections::HashMap::new();
        let mut selves = std::collections::HashMap::new();
        let mut supports = std::collections::HashMap::new();
        let mut reports = Vec::new();
        let plan = assets.plan_with(&self.scene, &self.meshes, Some(&self.geometry))?;
        for job in &plan.mesh_jobs {
            let Some((m, shape)) = job.mesh else { continue };
            let tag = crate::assets::tag_of(m, shape, job.frame);
            let (asset, report) = bake_mesh_job(
                assets,
                job,
                &self.meshes[m],
                &self.env,
                &self.scene,
                observer,
            )?;
            match asset {
                MeshAsset::Grid(grid) => {
                    supports.insert(
                        tag,
                        Arc::new(SupportTable::of_mesh(&self.meshes[m], shape, grid.center)),
                    );
                    grids.insert(tag, Arc::new(grid));
                }
                MeshAsset::SelfShadow(fivs) => {
                    selves.insert(tag, Arc::new(fivs));
                }
            }
            reports.push(report);
        }
        // Each grid's reach once, for all its instances: the least irradiance an unshadowed
        // receiver can have is the map's smallest E(N).
        let dimmest = self
            .env
            .irradiance
            .texels
            .iter()
            .fold(glam::Vec3::splat(f32::INFINITY), |m, &e| m.min(e));
        let tolerance = self.scene.desc.fiv.reach_tolerance;
        let reaches: std::collections::HashMap<_, _> = grids
            .iter()
            .map(|(tag, g)| (*tag, Reach::from_data(g, dimmest, tolerance)))
            .collect();
        let lookups: std::collections::HashMap<_, _> = grids
            .iter()
            .map(|(tag, g)| (*tag, Arc::new(GridLookup::new(g))))
            .collect();
        let mut placed = Vec::new();
        let mut self_fivs = Vec::new();
        for (k, o) in self.scene.objects.iter().enumerate() {
            let tag = crate::assets::tag_of(
                o.mesh,
                crate::assets::shape_of(o.scale),
                crate::assets::frame_of(o, &self.scene.desc.fiv),
            );
            let (_, rotation, translation) = o.transform.to_scale_rotation_translation();
            if let (true, Some(grid)) = (o.casts_shadows, grids.get(&tag)) {
                placed.push(PlacedGrid {
                    instance: k,
                    grid: grid.clone(),
                    lookup: lookups[&tag].clone(),
                    support: supports[&tag].clone(),
                    rotation,
                    translation,
                    scale: o.scale.abs().max_element(),
                    reach: reaches[&tag],
                });
            }
            self_fivs.push(if o.self_shadows {
                selves.get(&tag).cloned()
            } else {
                None
            });
        }
        Ok(FivAssets {
            grids: placed,
            self_fivs,
            reports,
            skipped: plan.skipped,
            lights: self.shadowed_lights(),
            light_maps: Default::default(),
        })
    }

    /// The scene's extracted lights with shadow maps fitted where its casters can shadow
    /// something (`shading::shadow_fit`).
    pub fn shadowed_lights(&self) -> Vec<ShadowedLight> {
        let size = self.scene.desc.environment.lights.shadow_map;
        let instances = &self.geometry.instances;
        self.env
            .lights
            .iter()
            .map(|&l| {
                let axes = light_axes(&l);
                // One an instance, in order; an instance without vertices gets a non-finite
                // box, which the fit passes over.
                let footprints: Vec<LightFootprint> = (self.geometry.boxes_along(axes).iter())
                    .zip(instances)
                    .map(|(b, i)| {
                        let (lo, hi) = b.unwrap_or((glam::Vec3::NAN, glam::Vec3::NAN));
                        LightFootprint {
                            lo,
                            hi,
                            casts_shadows: i.casts_shadows,
                            self_shadows: i.self_shadows,
                        }
                    })
                    .collect();
                let depths = |lo, hi| self.geometry.caster_depths_over(axes, lo, hi);
                ShadowedLight::fit(l, &footprints, depths, size)
            })
            .collect()
    }

    /// The CPU FIV renderer over this scene and its baked assets.
    pub fn fiv_renderer(&self, fiv: &FivAssets) -> FivRenderer<'_> {
        FivRenderer {
            geometry: &self.geometry,
            env: &self.env,
            grids: fiv.grids.clone(),
            self_fivs: fiv.self_fivs.clone(),
            settings: self.scene.desc.fiv.clone(),
            lights: fiv.lights.clone(),
            light_maps: fiv.light_maps.clone(),
            terms: Default::default(),
            rotations: self
                .geometry
                .instances
                .iter()
                .map(|i| i.transform.to_scale_rotation_translation().1)
                .collect(),
        }
    }

    /// The FIV frame on the CPU twin.
    pub fn render_fiv(
        &self,
        camera: &Camera,
        fiv: &FivAssets,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (HdrImage, RenderStats) {
        self.fiv_renderer(fiv).render(camera, progress)
    }

    /// The FIV frame on `device`'s GPU, or on the CPU when it has none.
    pub fn render_fiv_on(
        &self,
        device: &FivDevice,
        camera: &Camera,
        fiv: &FivAssets,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(HdrImage, RenderStats), Error> {
        let cpu = self.fiv_renderer(fiv);
        match &device.gpu {
            Some(ctx) => {
                let (image, stats) = GpuFivRenderer::new(ctx, &cpu)?.render(camera)?;
                progress(camera.height as u64);
                Ok((image, stats))
            }
            None => Ok(cpu.render(camera, progress)),
        }
    }
}

/// Display values of a frame under the scene's tone-mapping settings.
pub fn tonemap_for_display(image: &HdrImage, desc: &TonemapDesc) -> HdrImage {
    tonemap(image, &TonemapParams::from_desc(desc)).display
}

/// Display values of a reference frame and of a frame compared with it, both tone-mapped with
/// the reference's exposure (its log-average): with each image's own, a difference in exposure
/// (say, a few black pixels dragging one log-average) would be measured as error everywhere.
pub fn tonemap_pair_for_display(
    reference: &HdrImage,
    test: &HdrImage,
    desc: &TonemapDesc,
) -> (HdrImage, HdrImage) {
    let params = TonemapParams::from_desc(desc);
    let reference = tonemap(reference, &params);
    let test = tonemap(
        test,
        &TonemapParams {
            log_average: Some(reference.log_average),
            ..params
        },
    );
    (reference.display, test.display)
}

/// Writes `<base>.exr` (radiance) and `<base>.png` (tone-mapped), both or neither; returns both
/// paths.
pub fn write_frame(
    base: &Path,
    image: &HdrImage,
    tonemap: &TonemapDesc,
) -> Result<[std::path::PathBuf; 2], Error> {
    let exr = base.with_extension("exr");
    let png = base.with_extension("png");
    let exr_bytes = encode_exr(&exr, image)?;
    let png_bytes = encode_png(&png, &tonemap_for_display(image, tonemap))?;
    write_files(&[(&exr, &exr_bytes), (&png, &png_bytes)])?;
    Ok([exr, png])
}

/// What a grid or self-shadow job produced.
enum MeshAsset {
    Grid(crate::bake::FivGrid),
    SelfShadow(Vec<Fiv>),
}

/// Fetches (or bakes) one occluder-grid or self-shadow job, telling `observer`: the one loop
/// body of [`PreparedScene::fiv_assets`] and [`bake_scene`].
fn bake_mesh_job(
    assets: &AssetCache,
    job: &AssetJob,
    mesh: &Arc<Mesh>,
    env: &EnvLighting,
    scene: &ResolvedScene,
    observer: &dyn BakeObserver,
) -> Result<(MeshAsset, AssetReport), Error> {
    let progress = |k: u64| observer.progress(k);
    let (asset, report) = match job.kind {
        JobKind::OccluderGrid => {
            observer.start(job, job.units(0));
            let (grid, report) = assets.occluder_grid(job, mesh, env, scene, &progress)?;
            (MeshAsset::Grid(grid), report)
        }
        JobKind::SelfShadow => {
            observer.start(job, mesh.positions.len() as u64);
            let (fivs, report) = assets.self_shadow(job, mesh, env, scene, &progress)?;
            (MeshAsset::SelfShadow(fivs), report)
        }
        JobKind::EnvProducts => unreachable!("a plan keeps the environment job out of mesh_jobs"),
    };
    observer.finish(&report);
    Ok((asset, report))
}

/// Told about each asset of a bake as it starts, progresses and ends (the CLI draws bars).
pub trait BakeObserver: Sync {
    fn start(&self, job: &AssetJob, units: u64);
    fn progress(&self, units: u64);
    fn finish(&self, report: &AssetReport);
}

/// No progress to show.
impl BakeObserver for () {
    fn start(&self, _: &AssetJob, _: u64) {}
    fn progress(&self, _: u64) {}
    fn finish(&self, _: &AssetReport) {}
}

/// Bakes (or finds in the cache) everything `imported` needs. Keys in `done` are skipped, and the
/// keys handled here are added, so assets shared between scenes are handled once per run.
pub fn bake_scene(
    imported: &ImportedScene,
    assets: &AssetCache,
    done: &mut HashSet<CacheKey>,
    observer: &dyn BakeObserver,
) -> Result<(Vec<AssetReport>, Vec<Skipped>), Error> {
    let plan = assets.plan(&imported.scene, &imported.meshes)?;
    let n = imported.scene.desc.environment.cube_size as usize;
    let mut reports = Vec::new();
    observer.start(&plan.env, 1);
    let (env, report) = assets.env_products(
        &plan.env,
        imported.map.clone(),
        &imported.split(),
        imported.placement(),
        n,
    )?;
    observer.finish(&report);
    if done.insert(report.key) {
        reports.push(report);
    }
    for job in &plan.mesh_jobs {
        if done.contains(&job.recipe.key()) {
            continue;
        }
        let Some((m, _)) = job.mesh else { continue };
        let (_, report) = bake_mesh_job(
            assets,
            job,
            &imported.meshes[m],
            &env,
            &imported.scene,
            observer,
        )?;
        done.insert(report.key);
        reports.push(report);
    }
    Ok((reports, plan.skipped))
}

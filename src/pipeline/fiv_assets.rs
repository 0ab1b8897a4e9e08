//! What the FIV renderers need beyond the scene: each occluder's grid and each self-shadowed
//! mesh's FIVs, fetched from the asset cache or baked, and the lights' shadow frames.

use std::collections::HashSet;
use std::sync::{Arc, OnceLock};

use super::{Error, ImportedScene, PreparedScene};
use crate::assets::{AssetCache, AssetJob, AssetReport, JobKind, Skipped};
use crate::cache::CacheKey;
use crate::env::{EnvLighting, Fiv};
use crate::hdr::HdrImage;
use crate::import::Mesh;
use crate::raycast::{RayScene, WorldTriangles};
use crate::render::cpu::{FivRenderer, PlacedGrid};
use crate::render::gpu::GpuFivRenderer;
use crate::render::{Camera, FivDevice, RenderStats};
use crate::scene::ResolvedScene;
use crate::shading::grid_lookup::GridLookup;
use crate::shading::light_shadow::{ShadowMap, ShadowedLight};
use crate::shading::occlusion::Reach;
use crate::shading::shadow_fit::{light_axes, LightFootprint};
use crate::shading::support::SupportTable;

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
    pub light_maps: Arc<OnceLock<Vec<Option<ShadowMap>>>>,
    /// Per instance, the placement the grids and `light_maps` are for
    /// ([`FivAssets::follow`] moves them on).
    pub cast_from: super::animate::Placements,
    /// The instances baked at several orientations, whose grids and self-shadow FIVs are the
    /// blend for their rotation ([`FivAssets::follow`] blends them again as they turn).
    pub turning: Vec<TurningInstance>,
}

/// An instance whose rotation is keyed, with its data baked at each key orientation
/// (`assets::orientations`): what it is shaded with is their blend at its rotation.
#[derive(Clone)]
pub struct TurningInstance {
    pub instance: usize,
    pub keys: Vec<glam::Quat>,
    /// Per key, its grid (empty where it casts none); `grid` is its entry in
    /// [`FivAssets::grids`].
    pub grids: Vec<Arc<crate::bake::FivGrid>>,
    pub grid: Option<usize>,
    /// Per key, its self-shadow FIVs (empty where it has none).
    pub self_fivs: Vec<Arc<Vec<Fiv>>>,
    /// The blend now shaded: `(key, weight)` pairs.
    pub weights: Vec<(usize, f32)>,
}

impl TurningInstance {
    /// Blends the keys for rotation `r` into `grids` and `self_fivs` where the blend changed;
    /// returns whether it did.
    pub(super) fn blend(
        &mut self,
        r: glam::Quat,
        grids: &mut [PlacedGrid],
        self_fivs: &mut [Option<Arc<Vec<Fiv>>>],
    ) -> bool {
        let weights = crate::assets::orientations::blend_weights(&self.keys, r);
        if weights == self.weights {
            return false;
        }
        if let (Some(slot), false) = (self.grid, self.grids.is_empty()) {
            let parts: Vec<_> = weights.iter().map(|&(k, w)| (&*self.grids[k], w)).collect();
            // The plan bakes every key at one size (an `Auto` size is chosen at the first and
            // followed); were the choice not stored, the nearest key alone is shaded.
            let blended = crate::bake::FivGrid::blend(&parts)
                .unwrap_or_else(|| (*self.grids[weights[0].0]).clone());
            grids[slot].lookup = Arc::new(GridLookup::new(&blended));
            grids[slot].grid = Arc::new(blended);
        }
        if !self.self_fivs.is_empty() {
            let n = self.self_fivs[0].len();
            let mut out = vec![Fiv::default(); n];
            for &(k, w) in &weights {
                for (o, &f) in out.iter_mut().zip(self.self_fivs[k].iter()) {
                    *o = *o + f * w;
                }
            }
            self_fivs[self.instance] = Some(Arc::new(out));
        }
        self.weights = weights;
        true
    }
}

/// The CPU twin's shadow maps of a scene with what they were cast from besides its triangles:
/// the lights (and so their maps' frames) and each instance's shadow flags.
struct CastLightMaps {
    lights: Vec<ShadowedLight>,
    /// Per instance: whether it casts into the maps, `self_shadows` (what the maps' two layers
    /// follow).
    flags: Vec<(bool, bool)>,
    maps: Arc<OnceLock<Vec<Option<ShadowMap>>>>,
}

fn shadow_flags(geometry: &RayScene) -> Vec<(bool, bool)> {
    geometry
        .instances
        .iter()
        .map(|i| (i.casts_light_shadows(), i.self_shadows))
        .collect()
}

/// What a scene prepared after another (a live reload, the next scene of a batch) keeps of it:
/// its world triangles and BVH where no triangle moved ([`RayScene::reusing`]), and then its
/// CPU shadow maps where the lights and every instance's shadow flags are the same too (the
/// maps would come out the same).
#[derive(Default)]
pub struct Carryover {
    world: Option<Arc<WorldTriangles>>,
    /// Cast from the triangles of `world`.
    light_maps: Option<CastLightMaps>,
    kept_light_maps: bool,
}

impl Carryover {
    /// [`prepare`](super::prepare) of `scene`, keeping the last scene's world where it fits;
    /// this scene's is carried on. The last world is handed over, not shared, so that one that
    /// does not fit is freed before the new one is built wherever nothing else holds it. After
    /// a failure the next scene builds its own.
    pub fn prepare(
        &mut self,
        scene: ResolvedScene,
        assets: Option<&AssetCache>,
    ) -> Result<PreparedScene, Error> {
        let maps = self.light_maps.take();
        self.kept_light_maps = false;
        let prepared = super::prepare_reusing(scene, assets, self.world.take())?;
        self.world = Some(prepared.geometry.world().clone());
        // Maps of other triangles are let go; a kept world's maps are still these triangles'.
        self.light_maps = maps.filter(|_| prepared.geometry.kept_world());
        Ok(prepared)
    }

    /// [`PreparedScene::fiv_assets`] of the scene just prepared, sharing the carried shadow
    /// maps where its lights and shadow flags are theirs; its own are carried on.
    pub fn fiv_assets(
        &mut self,
        prepared: &PreparedScene,
        assets: &AssetCache,
        observer: &dyn BakeObserver,
    ) -> Result<FivAssets, Error> {
        let mut fiv = prepared.fiv_assets(assets, observer)?;
        let flags = shadow_flags(&prepared.geometry);
        let kept = self
            .light_maps
            .take()
            .filter(|c| c.lights == fiv.lights && c.flags == flags);
        self.kept_light_maps = kept.is_some();
        if let Some(c) = kept {
            fiv.light_maps = c.maps;
        }
        self.light_maps = Some(CastLightMaps {
            lights: fiv.lights.clone(),
            flags,
            maps: fiv.light_maps.clone(),
        });
        Ok(fiv)
    }

    /// Whether the last [`Carryover::fiv_assets`] shared the scene before's shadow maps.
    pub fn kept_light_maps(&self) -> bool {
        self.kept_light_maps
    }
}

impl PreparedScene {
    /// Fetches (or bakes) every grid and self-shadow FIV set the scene needs, and places them.
    pub fn fiv_assets(
        &self,
        assets: &AssetCache,
        observer: &dyn BakeObserver,
    ) -> Result<FivAssets, Error> {
        check_half_range(&self.scene, &self.env)?;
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
        let mut turning = Vec::new();
        let orientations = crate::assets::orientations::scene_orientations(&self.scene);
        for ((k, o), keys) in self.scene.objects.iter().enumerate().zip(orientations) {
            let shape = crate::assets::shape_of(o.scale);
            let key_tags: Vec<_> = (keys.iter())
                .map(|&q| crate::assets::tag_of(o.mesh, shape, crate::assets::key_frame(q)))
                .collect();
            // A turning object's first key stands for all of them until they are blended.
            let tag = match key_tags.first() {
                Some(&t) => t,
                None => crate::assets::tag_of(
                    o.mesh,
                    shape,
                    crate::assets::frame_of(o, &self.scene.desc.fiv),
                ),
            };
            let mut grid_slot = None;
            if let (true, Some(grid)) = (o.casts_by_grid(), grids.get(&tag)) {
                // The reach of the keys' farthest: a blend stores no more than its largest.
                let reach = (key_tags.iter().filter_map(|t| reaches.get(t)))
                    .copied()
                    .max_by_key(|r| r.shells)
                    .unwrap_or(reaches[&tag]);
                let mut grid = PlacedGrid {
                    instance: k,
                    grid: grid.clone(),
                    lookup: lookups[&tag].clone(),
                    support: supports[&tag].clone(),
                    rotation: glam::Quat::IDENTITY,
                    translation: glam::Vec3::ZERO,
                    scale: 1.0,
                    reach,
                };
                super::animate::place(&mut grid, o);
                grid_slot = Some(placed.len());
                placed.push(grid);
            }
            self_fivs.push(if o.self_shadowed_by_fivs() {
                selves.get(&tag).cloned()
            } else {
                None
            });
            if key_tags.len() > 1 {
                turning.push(TurningInstance {
                    instance: k,
                    keys,
                    grids: grid_slot
                        .and_then(|_| every_key(&grids, &key_tags))
                        .unwrap_or_default(),
                    grid: grid_slot,
                    self_fivs: (self_fivs[k].is_some())
                        .then(|| every_key(&selves, &key_tags))
                        .flatten()
                        .unwrap_or_default(),
                    weights: Vec::new(),
                });
            }
        }
        for t in &mut turning {
            let r = self.scene.objects[t.instance].transform;
            t.blend(
                r.to_scale_rotation_translation().1,
                &mut placed,
                &mut self_fivs,
            );
        }
        Ok(FivAssets {
            grids: placed,
            self_fivs,
            reports,
            skipped: plan.skipped,
            lights: self.shadowed_lights(),
            light_maps: Default::default(),
            cast_from: super::animate::Placements::of(self),
            turning,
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
                            casts_shadows: i.casts_light_shadows(),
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
        let (mut image, stats) = self.fiv_renderer(fiv).render(camera, progress);
        self.apply_intensity(&mut image);
        (image, stats)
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
        let (mut image, stats) = match &device.gpu {
            Some(ctx) => {
                let (image, stats) = GpuFivRenderer::new(ctx, &cpu)?.render(camera)?;
                progress(camera.height as u64);
                (image, stats)
            }
            None => cpu.render(camera, progress),
        };
        self.apply_intensity(&mut image);
        Ok((image, stats))
    }
}

/// Each key's asset, if every key has one.
fn every_key<T>(
    assets: &std::collections::HashMap<crate::assets::AssetTag, Arc<T>>,
    keys: &[crate::assets::AssetTag],
) -> Option<Vec<Arc<T>>> {
    keys.iter().map(|t| assets.get(t).cloned()).collect()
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

/// The largest value a half float holds.
const HALF_MAX: f32 = 65504.0;

/// Refuses `storage: F16` where a stored value could pass half range: every FIV component and
/// every blocked radiance is at most the map's radiant power `∑ L Δω` in its channel (a part of
/// the sphere, weighted by a cosine or by 1), so a map whose power stays under [`HALF_MAX`]
/// can never overflow, and one past it would store infinities (16 % RMS error at intensity 1e5).
fn check_half_range(
    scene: &crate::scene::ResolvedScene,
    env: &crate::env::EnvLighting,
) -> Result<(), Error> {
    if scene.desc.fiv.storage != crate::scene::Storage::F16 {
        return Ok(());
    }
    let power = env
        .weighted
        .iter()
        .fold(glam::DVec3::ZERO, |a, &w| a + w.as_dvec3())
        .max_element();
    if power <= HALF_MAX as f64 {
        return Ok(());
    }
    Err(Error::Setting {
        path: scene.path.clone(),
        message: format!(
            "fiv.storage: F16: the map's radiance (intensity {} applied) integrates to {power:.4e} \
             over the sphere, past the {HALF_MAX} a half float holds, so its grids could store \
             infinities; expected storage: F32 (the default), or a lower environment.intensity",
            scene.desc.environment.intensity
        ),
    })
}

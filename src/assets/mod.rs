//! The incremental asset pipeline: what a scene needs baked (environment products, occluder
//! grids, self-shadow FIVs), each fetched from the content-addressed [`Cache`] or baked and
//! stored, with the reason it was baked.
//!
//! Grids are baked in the occluder's own frame, unrotated, under the environment in the scene's
//! orientation. Translation and uniform scale are exact at lookup; non-uniform scale is baked in
//! (it is part of the key); rotation reuses the unrotated grid, which amounts to rotating the sky
//! with the object (algorithms.md §1.7) — so every instance of a mesh shares one grid — unless
//! `fiv.rotation: Exact`, where each distinct rotation is baked under the sky in its frame.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use glam::{Quat, Vec3};

use crate::bake::codec::{self, Reader, Writer};
use crate::bake::{bake_occluder_grid, bake_self_shadow, BakeStats, FivGrid, GridSpec, Occluder};
use crate::cache::{hash_file, Cache, CacheError, CacheKey, MissReason, Recipe};
use crate::env::{EnvLighting, EnvPlacement, Fiv, LightSplit};
use crate::import::{LatLongMap, Mesh};
use crate::scene::{GridSize, ResolvedScene, Storage};

mod auto_grid;
pub mod needs;
pub mod orientations;
mod plan;

pub use auto_grid::{AutoChoice, AutoGrid};

/// Bumped whenever a baker's output format changes for the same inputs and settings. A change
/// of the code that bakes needs no bump: every key also holds [`crate::cache::BAKER_CODE`].
pub const ENV_PRODUCTS_VERSION: u32 = 1;
pub const OCCLUDER_GRID_VERSION: u32 = 1;
pub const SELF_SHADOW_VERSION: u32 = 1;

/// What an asset job bakes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JobKind {
    /// The cube map, `E(N)` and `FIV_tot` of the scene's environment.
    EnvProducts,
    /// An occluder's (θ, φ, ρ) grid of FIVs (a fixed size, or an `Auto` choice).
    OccluderGrid,
    /// A mesh's per-vertex self-shadow FIVs.
    SelfShadow,
}

impl JobKind {
    /// The baker's name in cache keys and entry metadata (never change one: keys would change).
    pub const fn baker(self) -> &'static str {
        match self {
            JobKind::EnvProducts => "env-products",
            JobKind::OccluderGrid => "occluder-grid",
            JobKind::SelfShadow => "self-shadow",
        }
    }

    pub const fn version(self) -> u32 {
        match self {
            JobKind::EnvProducts => ENV_PRODUCTS_VERSION,
            JobKind::OccluderGrid => OCCLUDER_GRID_VERSION,
            JobKind::SelfShadow => SELF_SHADOW_VERSION,
        }
    }
}

impl std::fmt::Display for JobKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.baker())
    }
}

/// What happened to one asset.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Reused,
    Baked {
        reason: MissReason,
        stats: BakeStats,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct AssetReport {
    pub kind: JobKind,
    /// Human-readable: what the asset is for.
    pub name: String,
    pub key: CacheKey,
    pub outcome: Outcome,
    /// Size of the stored payload.
    pub bytes: u64,
    /// Seconds the bake took: now, or when the reused entry was made (entries record it); for
    /// an `Auto` grid chosen now, every candidate's.
    pub bake_seconds: Option<f64>,
    /// What `Auto` chose, for an `Auto` grid.
    pub auto: Option<AutoChoice>,
}

/// The part of an object's scale a grid cannot factor out: `Vec3::ONE` for a uniform positive
/// scale, else the scale divided by its largest magnitude.
pub fn shape_of(scale: Vec3) -> Vec3 {
    if scale.x > 0.0 && scale.x == scale.y && scale.y == scale.z {
        Vec3::ONE
    } else {
        scale / scale.abs().max_element()
    }
}

/// One asset a scene needs.
#[derive(Debug, Clone)]
pub struct AssetJob {
    pub kind: JobKind,
    pub name: String,
    pub identity: String,
    pub recipe: Recipe,
    /// Index into the scene's meshes and the baked shape, for grids and self-shadow FIVs.
    pub mesh: Option<(usize, Vec3)>,
    /// Where a fixed grid's samples sit (radial shells past the receivers left out).
    pub spec: Option<GridSpec>,
    /// An `Auto` grid, chosen when fetched.
    pub auto: Option<Box<AutoGrid>>,
    /// With `rotation: Exact`, the rotation of the instances this grid or self-shadow data is
    /// for: it is baked under the sky in their frame.
    pub frame: Option<Quat>,
    /// Self-shadow FIVs for both sides of every vertex (a two-sided instance shows the back):
    /// the front's from `x + εN`, then the back's from `x − εN`. For a grid: the mesh is a
    /// two-sided surface, not a solid ([`crate::bake::Occluder::solid`]).
    pub both_sides: bool,
}

/// The frame an object's grid and self-shadow data are baked in: its rotation under
/// `rotation: Exact` (unless it is the identity), else none (the shared unrotated bake).
///
/// An object whose rotation is keyed has no one frame: under `Exact` it is baked at the key
/// orientations of [`orientations::scene_orientations`], under `Approximate` unrotated.
pub fn frame_of(o: &crate::scene::ObjectInstance, fiv: &crate::scene::FivDesc) -> Option<Quat> {
    if fiv.rotation != crate::scene::RotationMode::Exact || o.turns() {
        return None;
    }
    key_frame(o.transform.to_scale_rotation_translation().1)
}

/// The frame a key orientation is baked in: none for the identity (the shared unrotated bake).
pub fn key_frame(rotation: Quat) -> Option<Quat> {
    (!rotation.abs_diff_eq(Quat::IDENTITY, 1e-6)).then_some(rotation)
}

/// What tells an object's grid or self-shadow data apart from another's: mesh, baked shape and
/// frame, as bits.
pub type AssetTag = (usize, [u32; 3], Option<[u32; 4]>);

pub fn tag_of(mesh: usize, shape: Vec3, frame: Option<Quat>) -> AssetTag {
    (
        mesh,
        shape.to_array().map(f32::to_bits),
        frame.map(|q| q.to_array().map(f32::to_bits)),
    )
}

impl AssetJob {
    /// A fixed grid's size.
    pub fn grid_size(&self) -> Option<GridSize> {
        self.spec.map(|s| s.size)
    }

    /// Work units of the job's progress bar: samples of a grid (of every candidate of an
    /// `Auto` one), vertices of self-shadow FIVs (given by the caller), 1 otherwise.
    pub fn units(&self, vertices: usize) -> u64 {
        match (&self.spec, &self.auto) {
            (Some(s), _) => s.size.samples(),
            (None, Some(a)) => a
                .candidates
                .iter()
                .filter_map(|c| c.grid_size())
                .map(|g| g.samples())
                .sum(),
            _ if self.kind == JobKind::SelfShadow => vertices as u64,
            _ => 1,
        }
    }
}

/// What a scene needs, and what it does not.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The environment products (every scene has them).
    pub env: AssetJob,
    /// Occluder grids and self-shadow FIVs, one per distinct (mesh, shape, frame).
    pub mesh_jobs: Vec<AssetJob>,
    pub skipped: Vec<Skipped>,
}

impl Plan {
    /// Every job: the environment products, then the mesh jobs.
    pub fn jobs(&self) -> impl Iterator<Item = &AssetJob> {
        std::iter::once(&self.env).chain(&self.mesh_jobs)
    }
}

/// An asset left out because no receiver would use it.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    pub what: String,
    pub why: String,
    /// Data not baked: bytes at the scene's storage, and grid samples or vertices.
    pub bytes: u64,
    pub samples: u64,
}

/// Probe points per occluder for `Auto`'s estimate.
const AUTO_PROBES: usize = 192;

/// The cache plus memoised file hashes (each input file is hashed once per run).
pub struct AssetCache {
    pub cache: Cache,
    hashes: Mutex<HashMap<PathBuf, [u8; 32]>>,
    /// Bake for any view, not only the scene's camera (the window's orbit camera sees what the
    /// scene's does not): self-shadow data is then kept for objects the scene's camera misses.
    any_view: bool,
}

impl AssetCache {
    pub fn open(dir: &Path) -> Result<AssetCache, CacheError> {
        Ok(AssetCache {
            cache: Cache::open(dir)?,
            hashes: Mutex::new(HashMap::new()),
            any_view: false,
        })
    }

    /// See `AssetCache::any_view`'s field: plan for a camera that may look anywhere.
    pub fn for_any_view(mut self) -> AssetCache {
        self.any_view = true;
        self
    }

    fn hash(&self, path: &Path) -> Result<[u8; 32], CacheError> {
        if let Some(h) = self.hashes.lock().expect("hash memo").get(path) {
            return Ok(*h);
        }
        let h = hash_file(path)?;
        self.hashes
            .lock()
            .expect("hash memo")
            .insert(path.to_path_buf(), h);
        Ok(h)
    }

    fn env_settings(scene: &ResolvedScene) -> String {
        let e = &scene.desc.environment;
        // The map the grids are baked from is cut below a ground's horizon (env::horizon).
        let cut = if scene.ground().is_some() {
            " cut below the ground's horizon"
        } else {
            ""
        };
        format!(
            "rotation_y={} intensity={} cube={} {}{cut}",
            e.rotation_y, e.intensity, e.cube_size, e.lights
        )
    }

    /// The environment products a scene needs (cube map, `E(N)`, `FIV_tot`).
    pub fn env_job(&self, scene: &ResolvedScene) -> Result<AssetJob, CacheError> {
        let env_settings = Self::env_settings(scene);
        Ok(AssetJob {
            kind: JobKind::EnvProducts,
            name: format!(
                "environment products of {} ({env_settings})",
                file_name(&scene.environment)
            ),
            identity: format!(
                "env-products env={} {env_settings}",
                scene.environment.display()
            ),
            recipe: Recipe {
                baker: JobKind::EnvProducts.baker(),
                version: JobKind::EnvProducts.version(),
                settings: env_settings,
                inputs: vec![("env".into(), self.hash(&scene.environment)?)],
            },
            mesh: None,
            spec: None,
            auto: None,
            frame: None,
            both_sides: false,
        })
    }

    fn get_or_bake<T>(
        &self,
        job: &AssetJob,
        decode: impl Fn(&[u8]) -> Result<T, String>,
        bake: impl FnOnce() -> (T, Vec<u8>, BakeStats),
    ) -> Result<(T, AssetReport), CacheError> {
        let key = job.recipe.key();
        // An entry found in the cache: what its metadata says it cost to bake.
        let reused = |meta: &str, payload: &[u8]| AssetReport {
            kind: job.kind,
            name: job.name.clone(),
            key,
            outcome: Outcome::Reused,
            bytes: payload.len() as u64,
            bake_seconds: meta
                .lines()
                .find_map(|l| l.strip_prefix("bake_seconds: "))
                .and_then(|v| v.parse().ok()),
            auto: None,
        };
        let reason = match self.cache.get_with_meta(&job.recipe, &job.identity) {
            Ok((meta, payload)) => match decode(&payload) {
                Ok(value) => {
                    self.cache.note(&job.recipe, &job.identity);
                    return Ok((value, reused(&meta, &payload)));
                }
                Err(why) => MissReason::Unusable(crate::cache::EntryProblem::Corrupt(format!(
                    "payload: {why}"
                ))),
            },
            Err(reason) => reason,
        };
        // Another process (a job array on one cache) may be baking this entry now: wait for
        // it, and take its entry instead of baking the same one again.
        let _baking = self.cache.lock_key(&key);
        if let Ok((meta, payload)) = self.cache.get_with_meta(&job.recipe, &job.identity) {
            if let Ok(value) = decode(&payload) {
                return Ok((value, reused(&meta, &payload)));
            }
        }
        let (value, payload, stats) = bake();
        let meta = format!(
            "kind: {}\nfor: {}\nidentity: {}\nsettings: {}\nbake_seconds: {}\n",
            job.kind, job.name, job.identity, job.recipe.settings, stats.seconds
        );
        self.cache
            .put(&job.recipe, &job.identity, &meta, &payload)?;
        let report = AssetReport {
            kind: job.kind,
            name: job.name.clone(),
            key,
            bake_seconds: Some(stats.seconds),
            auto: None,
            outcome: Outcome::Baked { reason, stats },
            bytes: payload.len() as u64,
        };
        Ok((value, report))
    }

    /// The environment products (cube map, `E(N)`, `FIV_tot`) of a scene.
    pub fn env_products(
        &self,
        job: &AssetJob,
        map: Arc<LatLongMap>,
        split: &LightSplit,
        placement: EnvPlacement,
        cube_size: usize,
    ) -> Result<(EnvLighting, AssetReport), CacheError> {
        let decode = |bytes: &[u8]| {
            let mut r = Reader::new(bytes);
            let radiance = r.cube()?;
            let irradiance = r.cube()?;
            let (total, _) = r.fivs(Some(1))?;
            r.finish()?;
            if radiance.n != cube_size {
                return Err(format!(
                    "cube size {} where {cube_size} was asked",
                    radiance.n
                ));
            }
            Ok(EnvLighting::from_parts(
                radiance,
                irradiance,
                total[0],
                map.clone(),
                split,
                placement,
            ))
        };
        self.get_or_bake(job, decode, || {
            let start = std::time::Instant::now();
            let env = EnvLighting::split(map.clone(), split, placement, cube_size);
            let mut w = Writer::default();
            w.cube(&env.radiance);
            w.cube(&env.irradiance);
            w.fivs(&[env.fiv_total], Storage::F32);
            let stats = BakeStats {
                seconds: start.elapsed().as_secs_f64(),
                ..BakeStats::default()
            };
            (env, w.0, stats)
        })
    }

    /// An occluder grid (`job.kind == JobKind::OccluderGrid`); an `Auto` one is chosen first.
    pub fn occluder_grid(
        &self,
        job: &AssetJob,
        mesh: &Arc<Mesh>,
        env: &EnvLighting,
        scene: &ResolvedScene,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(FivGrid, AssetReport), CacheError> {
        let shape = job.mesh.map_or(Vec3::ONE, |(_, s)| s);
        let storage = scene.desc.fiv.storage;
        let in_frame = job.frame.map(|q| env.in_frame(q));
        let env = in_frame.as_ref().unwrap_or(env);
        let fixed = |job: &AssetJob| {
            let spec = job.spec.unwrap_or_else(|| {
                GridSpec::new(GridSize::DEFAULT, scene.desc.fiv.spacing)
                    .with_mass(scene.desc.fiv.partial.needs_mass())
            });
            self.get_or_bake(
                job,
                |bytes| {
                    let (grid, _) = codec::decode_grid(bytes)?;
                    if grid.spec != spec {
                        return Err("grid settings differ from the recipe's".into());
                    }
                    Ok(grid)
                },
                || {
                    let mut occluder = Occluder::new(mesh.clone(), shape);
                    occluder.solid = !job.both_sides;
                    let (grid, stats) = bake_occluder_grid(&occluder, env, spec, progress);
                    let payload = codec::encode_grid(&grid, storage);
                    // Hand back what the cache now holds, so a fresh bake and a reuse agree exactly.
                    let grid = codec::decode_grid(&payload).map(|(g, _)| g).unwrap_or(grid);
                    (grid, payload, stats)
                },
            )
        };
        match &job.auto {
            Some(auto) => self.auto_grid(
                auto,
                job,
                &fixed,
                || {
                    let mut occluder = Occluder::new(mesh.clone(), shape);
                    occluder.solid = !job.both_sides;
                    occluder
                },
                env,
            ),
            None => fixed(job),
        }
    }

    /// Per-vertex self-shadow FIVs (`job.kind == JobKind::SelfShadow`).
    pub fn self_shadow(
        &self,
        job: &AssetJob,
        mesh: &Arc<Mesh>,
        env: &EnvLighting,
        scene: &ResolvedScene,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<Fiv>, AssetReport), CacheError> {
        let storage = scene.desc.fiv.storage;
        let shape = job.mesh.map_or(Vec3::ONE, |(_, s)| s);
        let vertices = mesh.positions.len() * if job.both_sides { 2 } else { 1 };
        let in_frame = job.frame.map(|q| env.in_frame(q));
        let env = in_frame.as_ref().unwrap_or(env);
        self.get_or_bake(
            job,
            |bytes| {
                let mut r = Reader::new(bytes);
                let (fivs, _) = r.fivs(Some(vertices))?;
                r.finish()?;
                Ok(fivs)
            },
            || {
                let occluder = Occluder::new(mesh.clone(), shape);
                let (fivs, stats) = bake_self_shadow(&occluder, env, job.both_sides, progress);
                let mut w = Writer::default();
                w.fivs(&fivs, storage);
                let mut r = Reader::new(&w.0);
                let stored = r.fivs(Some(vertices)).map(|(f, _)| f).unwrap_or(fivs);
                (stored, w.0, stats)
            },
        )
    }
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

//! Brute-force ground truth (algorithms.md §1.12): per pixel, primary visibility, then
//! `E = Σ_t L(ω_t) V(p, ω_t) max(0, N·ω_t) Δω_t` over every cube texel, each with a shadow ray
//! against all scene geometry. The reference every other method is measured against.
//!
//! A pixel's shadow rays share their origin, so they are traced as one bundle
//! ([`crate::raycast::bundle`], the bakers' tracer), one tracer per visibility class (every
//! caster; every caster but an object that does not shadow itself). [`ShadowTracing::PerRay`]
//! casts them one by one through the scene's BVH instead, for checking one against the other.

use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use obvhs::triangle::Triangle;
use rayon::prelude::*;

use crate::env::{latlong_to_direction, EnvLighting};
use crate::hdr::HdrImage;
use crate::raycast::bundle::{BundleTracer, Directions, Scratch};
use crate::raycast::RayScene;
use crate::render::{Camera, RenderStats};
use crate::shading::diffuse_radiance;
use crate::shading::material::surface_albedo;

/// Options of the ground-truth render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroundTruthOptions {
    /// Sub-samples per pixel axis on a regular grid (1 = the pixel centre); the pixel value is
    /// their mean (a box filter, as conventions.md asks).
    pub samples_per_axis: usize,
    pub tracing: ShadowTracing,
    /// The ground truth's own cube-map size (`None`: the scene's lighting cube).
    pub cube_size: Option<usize>,
}

/// How the ground truth casts a pixel's shadow rays (the same rays either way).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShadowTracing {
    /// As one bundle per pixel (the default: 2–3× the rays per second).
    #[default]
    Bundle,
    /// One at a time through the scene's BVH.
    PerRay,
}

impl Default for GroundTruthOptions {
    fn default() -> Self {
        GroundTruthOptions {
            samples_per_axis: 1,
            tracing: ShadowTracing::Bundle,
            cube_size: None,
        }
    }
}

/// More objects that cast shadows but do not self-shadow than this are traced per ray (each
/// needs a tracer of all casters but itself).
const MAX_EXCLUSION_TRACERS: usize = 8;

thread_local! {
    static SCRATCH: RefCell<(Scratch, Vec<u32>)> = RefCell::default();
}

/// One set of shadow-ray directions, in bundle order, with their weights `L·Δω`.
struct DirectionSet {
    directions: Directions,
    weights: Vec<Vec3>,
}

impl DirectionSet {
    fn new(lit: &[(Vec3, Vec3)]) -> DirectionSet {
        let dirs: Vec<Vec3> = lit.iter().map(|l| l.0).collect();
        let (directions, order) = Directions::new(&dirs);
        let weights = order.iter().map(|&k| lit[k].1).collect();
        DirectionSet {
            directions,
            weights,
        }
    }

    /// Stratum `(sx, sy)` of `k × k` of every cell: the direction through the stratum's centre
    /// and the cell's radiance times the stratum's exact solid angle, times `k²` (so that each
    /// stratum alone estimates the whole integral and their mean is the integral over every
    /// cell). At `k = 1`, the cells' centres.
    fn stratum(cells: &Cells, k: usize, sx: usize, sy: usize) -> DirectionSet {
        use std::f64::consts::{PI, TAU};
        let (kf, fx, fy) = (k as f64, sx as f64, sy as f64);
        let cube_step = 2.0 / cells.cube_n as f64;
        let sub = cube_step / kf;
        let mut lit: Vec<(Vec3, Vec3)> = cells
            .cube
            .iter()
            .map(|c| {
                let u0 = -1.0 + cube_step * c.i as f64 + sub * fx;
                let v0 = -1.0 + cube_step * c.j as f64 + sub * fy;
                let omega = crate::env::rect_solid_angle(u0, u0 + sub, v0, v0 + sub);
                let d = crate::env::face_direction(
                    c.face as usize,
                    (u0 + 0.5 * sub) as f32,
                    (v0 + 0.5 * sub) as f32,
                )
                .normalize();
                (d, c.radiance * (omega * kf * kf) as f32)
            })
            .collect();
        lit.extend(cells.latlong.iter().map(|c| {
            let (du, dv) = (c.du / kf, c.dv / kf);
            let (u0, v0) = (c.u0 + du * fx, c.v0 + dv * fy);
            let omega = TAU * du * ((PI * v0).cos() - (PI * (v0 + dv)).cos());
            let d = latlong_to_direction((u0 + 0.5 * du) as f32, (v0 + 0.5 * dv) as f32);
            (cells.to_world * d, c.radiance * (omega * kf * kf) as f32)
        }));
        DirectionSet::new(&lit)
    }
}

/// Texel `(i, j)` of a cube face, with its radiance.
#[derive(Debug, Clone, Copy)]
struct Cell {
    face: u8,
    i: u32,
    j: u32,
    radiance: Vec3,
}

/// The rectangle `[u0, u0 + du] × [v0, v0 + dv]` of a lat-long map, with its radiance.
#[derive(Debug, Clone, Copy)]
struct LatLongCell {
    u0: f64,
    v0: f64,
    du: f64,
    dv: f64,
    radiance: Vec3,
}

/// A light's texels are cut into pieces no wider than this fraction of the smallest light's
/// radius: a light as wide as a coarse map's texel (or the one lit texel of a point light)
/// still gets a resolved penumbra, not the hard shadow of one ray.
const LIGHT_PIECE_FRACTION: f32 = 0.25;

/// At most this many pieces a side per texel (a 64 × 32 map's texel, for a 1.4° light).
const MAX_PIECES: usize = 64;

/// The map as what casts shadow rays: texels of a cube map, and texels of the map itself where
/// lights were split off (the ground truth's own, exact, sampling of them).
struct Cells {
    cube_n: usize,
    cube: Vec<Cell>,
    /// Map → world.
    to_world: glam::Quat,
    latlong: Vec<LatLongCell>,
}

impl Cells {
    /// Every lit texel of `env`'s cube.
    fn cube(env: &EnvLighting) -> Cells {
        let n = env.layout.n;
        Cells {
            cube_n: n,
            cube: (0..env.layout.len())
                .filter(|&t| env.weighted[t].max_element() > 0.0)
                .map(|t| Cell {
                    face: (t / (n * n)) as u8,
                    i: (t % n) as u32,
                    j: ((t / n) % n) as u32,
                    radiance: env.radiance.texels[t],
                })
                .collect(),
            to_world: env.placement.to_world(),
            latlong: Vec::new(),
        }
    }

    /// `env`'s cube of the residual map, and every texel of the full map that differs from the
    /// residual (the lights' excess) as a lat-long texel of its own: together the whole map, at
    /// the map's own resolution where the lights are. A light smaller than a cube texel is
    /// sampled as finely as the image it came from, and its energy is not resampled at all.
    fn split(env: &EnvLighting) -> Cells {
        let mut cells = Self::cube(env);
        let (full, residual) = (&env.background, &env.source);
        if Arc::ptr_eq(full, residual)
            || (full.width, full.height) != (residual.width, residual.height)
        {
            return cells;
        }
        let Some(radius) = env.lights.iter().map(|l| l.radius).reduce(f32::min) else {
            return cells;
        };
        let piece = (LIGHT_PIECE_FRACTION * radius) as f64;
        let (w, h) = (full.width, full.height);
        let (du, dv) = (1.0 / w as f64, 1.0 / h as f64);
        use std::f64::consts::{PI, TAU};
        let pieces = |width: f64| ((width / piece).ceil() as usize).clamp(1, MAX_PIECES);
        let sv = pieces(PI * dv);
        for j in 0..h {
            // The row's widest circle of latitude sets its pieces across.
            let widest = crate::env::latlong_widest_sin(j as f64 * dv, (j + 1) as f64 * dv);
            let su = pieces(TAU * du * widest);
            for i in 0..w {
                let excess = (full.texel(i, j) - residual.texel(i, j)) * env.placement.intensity;
                if excess == Vec3::ZERO {
                    continue;
                }
                for b in 0..sv {
                    for a in 0..su {
                        cells.latlong.push(LatLongCell {
                            u0: (i as f64 + a as f64 / su as f64) * du,
                            v0: (j as f64 + b as f64 / sv as f64) * dv,
                            du: du / su as f64,
                            dv: dv / sv as f64,
                            radiance: excess,
                        });
                    }
                }
            }
        }
        cells
    }

    fn len(&self) -> usize {
        self.cube.len() + self.latlong.len()
    }
}

/// The tracers, one per visibility class.
struct Bundles {
    /// Every shadow caster.
    casters: BundleTracer,
    /// Per caster that does not shadow itself: every other caster.
    without: HashMap<usize, BundleTracer>,
}

impl Bundles {
    fn new(geometry: &RayScene) -> Bundles {
        let world = |k: usize| -> Vec<Triangle> {
            let inst = &geometry.instances[k];
            let p: Vec<glam::Vec3A> = inst
                .mesh
                .positions
                .iter()
                .map(|&v| inst.transform.transform_point3a(v.into()))
                .collect();
            inst.mesh
                .triangles
                .iter()
                .map(|&[a, b, c]| Triangle {
                    v0: p[a as usize],
                    v1: p[b as usize],
                    v2: p[c as usize],
                })
                .collect()
        };
        let casting: Vec<usize> = (0..geometry.instances.len())
            .filter(|&k| geometry.instances[k].casts_shadows)
            .collect();
        let triangles: Vec<Vec<Triangle>> = casting.iter().map(|&k| world(k)).collect();
        let all: Vec<Triangle> = triangles.iter().flatten().copied().collect();
        let excluded: Vec<usize> = casting
            .iter()
            .copied()
            .filter(|&k| !geometry.instances[k].self_shadows)
            .collect();
        let mut without = HashMap::new();
        if excluded.len() <= MAX_EXCLUSION_TRACERS {
            for &k in &excluded {
                let others: Vec<Triangle> = casting
                    .iter()
                    .zip(&triangles)
                    .filter(|(&c, _)| c != k)
                    .flat_map(|(_, t)| t.iter().copied())
                    .collect();
                without.insert(k, BundleTracer::new(&others));
            }
        }
        Bundles {
            casters: BundleTracer::new(&all),
            without,
        }
    }
}

/// The ground-truth shading of one scene under one environment.
pub struct GroundTruth<'a> {
    pub geometry: &'a RayScene,
    pub env: &'a EnvLighting,
    /// The parts of the map that cast shadow rays (dark texels cast none).
    cells: Cells,
    /// The cells' centres, with `L·Δω`.
    centres: DirectionSet,
    bundles: Bundles,
    tracing: ShadowTracing,
}

impl<'a> GroundTruth<'a> {
    /// One shadow ray through every lit texel of `env`'s cube.
    pub fn new(geometry: &'a RayScene, env: &'a EnvLighting) -> GroundTruth<'a> {
        Self::with_cells(geometry, env, Cells::cube(env))
    }

    /// One shadow ray through every lit texel of the cube of `env`'s residual map, and one
    /// through every texel of the full map where the lights split off it differ from the
    /// residual: the whole map, with its lights at the map's own resolution.
    pub fn with_lights_at_map_resolution(geometry: &'a RayScene, env: &'a EnvLighting) -> Self {
        Self::with_cells(geometry, env, Cells::split(env))
    }

    fn with_cells(geometry: &'a RayScene, env: &'a EnvLighting, cells: Cells) -> Self {
        GroundTruth {
            geometry,
            env,
            centres: DirectionSet::stratum(&cells, 1, 0, 0),
            cells,
            bundles: Bundles::new(geometry),
            tracing: ShadowTracing::Bundle,
        }
    }

    /// How many shadow-ray directions each shaded point has (above and below its horizon).
    pub fn directions(&self) -> usize {
        self.cells.len()
    }

    /// The same ground truth with its shadow rays cast as `tracing` says.
    pub fn with_tracing(mut self, tracing: ShadowTracing) -> Self {
        self.tracing = tracing;
        self
    }

    /// Irradiance at `p` with unit normal `n` on instance `instance`; also returns the number of
    /// shadow rays cast. `p` should already be offset off the surface.
    pub fn irradiance(&self, p: Vec3, n: Vec3, instance: usize) -> (Vec3, u64) {
        self.irradiance_with(p, n, instance, &self.centres, self.tracing)
    }

    fn irradiance_with(
        &self,
        p: Vec3,
        n: Vec3,
        instance: usize,
        set: &DirectionSet,
        tracing: ShadowTracing,
    ) -> (Vec3, u64) {
        let inst = &self.geometry.instances[instance];
        let tracer = if !inst.casts_shadows || inst.self_shadows {
            Some(&self.bundles.casters)
        } else {
            self.bundles.without.get(&instance)
        };
        match (tracing, tracer) {
            (ShadowTracing::Bundle, Some(tracer)) => Self::irradiance_bundle(p, n, set, tracer),
            _ => self.irradiance_per_ray(p, n, instance, set),
        }
    }

    fn irradiance_bundle(p: Vec3, n: Vec3, b: &DirectionSet, tracer: &BundleTracer) -> (Vec3, u64) {
        SCRATCH.with_borrow_mut(|(scratch, candidates)| {
            candidates.clear();
            b.directions.in_cone(n, 0.0, candidates);
            candidates.retain(|&k| n.dot(b.directions.get(k as usize)) > 0.0);
            let hit = tracer.trace(p, 0.0, &b.directions, candidates, &[], scratch);
            let mut sum = glam::DVec3::ZERO;
            for &k in candidates.iter() {
                let k = k as usize;
                if hit[k] == 0 {
                    let c = n.dot(b.directions.get(k));
                    sum += (b.weights[k] * c).as_dvec3();
                }
            }
            (sum.as_vec3(), candidates.len() as u64)
        })
    }

    fn irradiance_per_ray(
        &self,
        p: Vec3,
        n: Vec3,
        instance: usize,
        set: &DirectionSet,
    ) -> (Vec3, u64) {
        let mut sum = glam::DVec3::ZERO;
        let mut rays = 0u64;
        let lit = (0..set.directions.len()).map(|k| (set.directions.get(k), set.weights[k]));
        for (d, w) in lit {
            let c = n.dot(d);
            if c <= 0.0 {
                continue;
            }
            rays += 1;
            if !self.geometry.occluded(p, d, instance) {
                sum += (w * c).as_dvec3();
            }
        }
        (sum.as_vec3(), rays)
    }

    /// Radiance along the camera ray `(origin, dir)`, and the shadow rays it cost; `neighbours`
    /// are the directions one sub-sample step to the right and below (the texture footprint).
    pub fn radiance(&self, origin: Vec3, dir: Vec3, neighbours: Option<[Vec3; 2]>) -> (Vec3, u64) {
        self.radiance_with(origin, dir, neighbours, &self.centres, self.tracing)
    }

    fn radiance_with(
        &self,
        origin: Vec3,
        dir: Vec3,
        neighbours: Option<[Vec3; 2]>,
        set: &DirectionSet,
        tracing: ShadowTracing,
    ) -> (Vec3, u64) {
        let Some(hit) = self.geometry.closest_hit(origin, dir) else {
            return (self.env.background(dir), 0);
        };
        let inst = &self.geometry.instances[hit.instance];
        let Some(n) = hit.facing_normal(dir, inst.two_sided) else {
            return (Vec3::ZERO, 0);
        };
        // Offset toward the side being shaded, along the true face normal.
        let ng = hit.facing_geometric_normal(dir);
        let p = hit.position + ng * self.geometry.ray_offset();
        let (e, rays) = self.irradiance_with(p, n, hit.instance, set, tracing);
        let albedo = surface_albedo(inst, &hit, origin, neighbours);
        (diffuse_radiance(albedo, e), rays)
    }

    /// Renders the full frame. `progress` is called with the number of rows just finished.
    pub fn render(
        &self,
        camera: &Camera,
        options: GroundTruthOptions,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (HdrImage, RenderStats) {
        let start = Instant::now();
        let k = options.samples_per_axis.max(1);
        // With sub-samples, sub-sample (sx, sy) of every pixel casts its shadow rays through
        // stratum (sx, sy) of every texel, so k × k sub-samples integrate each texel on a k × k
        // grid: more samples converge to the continuous integral, not to point samples.
        let strata: Vec<DirectionSet> = if k > 1 {
            (0..k * k)
                .map(|s| DirectionSet::stratum(&self.cells, k, s % k, s / k))
                .collect()
        } else {
            Vec::new()
        };
        let set_of = |sx: usize, sy: usize| strata.get(sy * k + sx).unwrap_or(&self.centres);
        let shadow_rays = AtomicU64::new(0);
        let mut image = HdrImage::new(camera.width, camera.height);
        image
            .pixels
            .par_chunks_mut(camera.width)
            .enumerate()
            .for_each(|(y, row)| {
                let mut rays = 0;
                for (x, px) in row.iter_mut().enumerate() {
                    let mut sum = Vec3::ZERO;
                    for sy in 0..k {
                        for sx in 0..k {
                            let fx = x as f32 + (sx as f32 + 0.5) / k as f32;
                            let fy = y as f32 + (sy as f32 + 0.5) / k as f32;
                            // A sub-sample's footprint: one sub-sample step (a pixel at k = 1,
                            // taken within the pixel's quad as the GPU and the CPU twin take it).
                            let steps = Camera::quad_neighbour_steps(x, y).map(|s| s / k as f32);
                            let (d, neighbours) = camera.ray_with_neighbours(fx, fy, steps);
                            let (l, r) = self.radiance_with(
                                camera.origin,
                                d,
                                Some(neighbours),
                                set_of(sx, sy),
                                options.tracing,
                            );
                            sum += l;
                            rays += r;
                        }
                    }
                    *px = sum / (k * k) as f32;
                }
                shadow_rays.fetch_add(rays, Ordering::Relaxed);
                progress(1);
            });
        let stats = RenderStats {
            seconds: start.elapsed().as_secs_f64(),
            primary_rays: (camera.width * camera.height * k * k) as u64,
            shadow_rays: shadow_rays.into_inner(),
            ..RenderStats::default()
        };
        (image, stats)
    }
}

//! The occluder-grid baker (algorithms.md §1.4–1.5): for every grid sample `x`,
//! `FIV_occ(x) = Σ_t hit(x, ω_t) · L_t ω_t Δω_t` over the environment's cube texels, by any-hit
//! ray casting against the occluder alone.
//!
//! Only rays that can hit are cast: from outside the bounding sphere, only directions inside its
//! cone. Pole rows are computed once. Samples inside a closed mesh are detected by a vote of
//! "first hit is a back face" and marked invalid instead of being baked (their FIV would be
//! `FIV_tot` and would darken contact shadows when interpolated).

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use glam::{Affine3A, DVec3, Vec3};

use super::grid::{FivGrid, GridSpec};
use crate::env::{EnvLighting, Fiv};
use crate::import::Mesh;
use crate::raycast::bundle::{BundleTracer, Directions, Scratch};
use crate::raycast::{Instance, RayScene};
use obvhs::triangle::Triangle;

/// What a bake cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BakeStats {
    pub seconds: f64,
    pub rays: u64,
    /// Grid samples found inside the mesh (not baked); of self-shadow FIVs, the vertices
    /// buried inside another part of the mesh (given their neighbours' FIVs).
    pub inside_samples: u64,
}

impl BakeStats {
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / self.seconds.max(1e-9)
    }
}

/// Directions of the inside/outside vote: 7 (odd, so no ties) spread over the sphere on a
/// golden-angle spiral, away from the axes and coordinate planes where a mesh's edges often lie
/// exactly (a ray through an edge can slip between two triangles).
fn vote_directions() -> [Vec3; 7] {
    std::array::from_fn(|k| {
        let z = 1.0 - 2.0 * (k as f32 + 0.5) / 7.0;
        let r = (1.0 - z * z).sqrt();
        let a = 2.399_963 * k as f32 + 0.3;
        Vec3::new(r * a.cos(), r * a.sin(), z)
    })
}

/// The lit texels of an environment as `(direction, L·Δω)`: dark texels never cast rays.
pub fn lit_texels(env: &EnvLighting) -> Vec<(Vec3, Vec3)> {
    env.layout
        .directions
        .iter()
        .zip(&env.weighted)
        .filter(|(_, w)| w.max_element() > 0.0)
        .map(|(&d, &w)| (d, w))
        .collect()
}

/// The lit texels' directions and weights, ready for bundle tracing.
pub struct LitTexels {
    pub weights: Vec<Vec3>,
    pub directions: Directions,
}

impl LitTexels {
    pub fn new(env: &EnvLighting) -> LitTexels {
        let (dirs, weights): (Vec<Vec3>, Vec<Vec3>) = lit_texels(env).into_iter().unzip();
        let (directions, order) = Directions::new(&dirs);
        LitTexels {
            weights: order.iter().map(|&k| weights[k]).collect(),
            directions,
        }
    }
}

thread_local! {
    static SCRATCH: RefCell<(Scratch, Vec<u32>)> = RefCell::default();
}

/// The occluder alone, ready for ray casting, with its bounding sphere.
pub struct Occluder {
    pub scene: RayScene,
    tracer: BundleTracer,
    pub center: Vec3,
    pub radius: f32,
    /// A solid (every instance one-sided): grid samples just inside it take the FIV where
    /// they leave it ([`bake_occluder_grid`]). A two-sided mesh is a surface with no inside to
    /// leave (an open housing's interior votes "inside" but is open space): its inside
    /// samples are left out.
    pub solid: bool,
}

impl Occluder {
    /// `shape` is the part of the object's scale the grid cannot factor out (non-uniform scale,
    /// normalised so its largest axis is 1); `Vec3::ONE` for uniformly scaled objects.
    pub fn new(mesh: Arc<Mesh>, shape: Vec3) -> Occluder {
        let transform = Affine3A::from_scale(shape);
        let points: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|&p| transform.transform_point3(p))
            .collect();
        let (lo, hi) = points.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        let center = (lo + hi) * 0.5;
        let radius = points
            .iter()
            .map(|p| p.distance(center))
            .fold(0.0f32, f32::max)
            .max(1e-6);
        let triangles: Vec<Triangle> = mesh
            .triangles
            .iter()
            .map(|&[a, b, c]| Triangle {
                v0: points[a as usize].into(),
                v1: points[b as usize].into(),
                v2: points[c as usize].into(),
            })
            .collect();
        let tracer = BundleTracer::new(&triangles);
        let scene = RayScene::new(vec![Instance {
            name: "occluder".into(),
            mesh,
            transform,
            albedo: Some(Vec3::ONE),
            two_sided: false,
            casts_shadows: true,
            self_shadows: true,
            ground: false,
            deforms: false,
        }]);
        Occluder {
            scene,
            tracer,
            center,
            radius,
            solid: true,
        }
    }

    /// Whether `x` is inside the (closed) mesh: most vote rays first hit a back face.
    pub fn is_inside(&self, x: Vec3) -> bool {
        if x.distance(self.center) >= self.radius {
            return false;
        }
        let directions = vote_directions();
        let back = directions
            .iter()
            .filter(|&&d| {
                self.scene
                    .closest_hit(x, d)
                    .is_some_and(|h| h.geometric_normal.dot(d) > 0.0)
            })
            .count();
        back * 2 > directions.len()
    }

    /// Where a ray from `x` (inside the mesh) away from the centre leaves the mesh, just
    /// outside: past the first back face beyond which the point is no longer inside (a ray
    /// through a part inside another passes several); `None` where it never leaves. With the
    /// triangle it leaves through (likely to block half the rays from there: tried before the
    /// BVH).
    fn exit(&self, x: Vec3, eps: f32) -> Option<(Vec3, Triangle)> {
        let radial = (x - self.center).try_normalize().unwrap_or(Vec3::Y);
        // A ray through an edge or a vertex can slip between two triangles (a sample on a
        // pole row of an icosphere): then a slightly turned one.
        let (a, b) = radial.any_orthonormal_pair();
        [Vec3::ZERO, a, b, -a, -b].into_iter().find_map(|turn| {
            let d = (radial + 1e-3 * turn).normalize();
            let mut from = x;
            for _ in 0..16 {
                let h = self.scene.closest_hit(from, d)?;
                let past = h.position + d * (4.0 * eps);
                if h.geometric_normal.dot(d) > 0.0 && !self.is_inside(past) {
                    let inst = &self.scene.instances[0];
                    let corner = |v: u32| {
                        inst.transform
                            .transform_point3a(inst.mesh.positions[v as usize].into())
                    };
                    let [a, b, c] = inst.mesh.triangles[h.triangle];
                    let exit = Triangle {
                        v0: corner(a),
                        v1: corner(b),
                        v2: corner(c),
                    };
                    return Some((past, exit));
                }
                from = past;
            }
            None
        })
    }

    /// Whether a surface point `x` (just off its face, whose normal is `n`) lies buried inside
    /// another part of the mesh, as the end of a teapot's handle inside its body: every vote
    /// ray into the half-space above the face (the vote's directions mirrored into it) first
    /// hits the back of a surface, by both its winding and its normal. Every one, not most: at
    /// the foot of an open one-sided wall (a plate's rim) the rays toward the wall hit its
    /// back too, but the others escape; a ray slipping through an edge only keeps a point's
    /// own FIV. Such a point is never seen; its FIV (everything blocked) would only darken the
    /// visible part of its triangles.
    pub fn is_buried(&self, x: Vec3, n: Vec3) -> bool {
        vote_directions().iter().all(|&d| {
            let along = d.dot(n);
            let d = if along < 0.0 { d - 2.0 * along * n } else { d };
            self.scene
                .closest_hit(x, d)
                .is_some_and(|h| h.geometric_normal.dot(d) > 0.0 && h.shading_normal.dot(d) > 0.0)
        })
    }

    /// The self-shadow FIV of a surface point `x`, and the rays it took: every direction below
    /// one of the `horizons` counts as blocked, the others are traced as in
    /// [`Occluder::blocked_at`]. With the horizons of the point's face (the surface's own
    /// half-space) and of its shading normal (what the ground truth's clamped cosine drops),
    /// `(FIV_tot − FIV_self)·n` is the irradiance at `x` exactly, also where the mesh is open or
    /// thin and lower directions escape (counting only hits there leaves their light in as
    /// negative terms, which clamp fins and rims to black). `first` are triangles likely to
    /// block (such as a vertex's own ring), tried before the BVH; a hit is a hit, so the result
    /// is the same.
    pub fn surface_fiv_at(
        &self,
        x: Vec3,
        horizons: &[Vec3],
        lit: &LitTexels,
        eps: f32,
        first: &[Triangle],
    ) -> (Fiv, u64) {
        let (fiv, _, rays) = self.blocked_with(x, horizons, lit, eps, first);
        (fiv, rays)
    }

    /// `FIV_occ` at `x`, the blocked radiance `Σ L Δω` (RGB) and the rays it took: rays
    /// `x + t·d`, `t > eps`, traced as one bundle.
    pub fn blocked_at(&self, x: Vec3, lit: &LitTexels, eps: f32) -> (Fiv, Vec3, u64) {
        self.blocked_with(x, &[], lit, eps, &[])
    }

    fn blocked_with(
        &self,
        x: Vec3,
        horizons: &[Vec3],
        lit: &LitTexels,
        eps: f32,
        first: &[Triangle],
    ) -> (Fiv, Vec3, u64) {
        let to_centre = self.center - x;
        let dist = to_centre.length();
        // Outside the bounding sphere only the cone towards it can be blocked.
        let cone = (dist > self.radius).then(|| {
            let cos_alpha = (1.0 - (self.radius / dist).powi(2)).max(0.0).sqrt();
            (to_centre / dist, cos_alpha)
        });
        let dirs = &lit.directions;
        SCRATCH.with_borrow_mut(|(scratch, candidates)| {
            candidates.clear();
            match cone {
                Some((axis, cos_alpha)) => dirs.in_cone(axis, cos_alpha, candidates),
                None => candidates.extend(0..dirs.len() as u32),
            }
            let mut acc = [DVec3::ZERO; 3];
            let mut mass = DVec3::ZERO;
            let mut add = |k: usize| {
                let (d, w) = (dirs.get(k).as_dvec3(), lit.weights[k]);
                acc[0] += d * w.x as f64;
                acc[1] += d * w.y as f64;
                acc[2] += d * w.z as f64;
                mass += w.as_dvec3();
            };
            if !horizons.is_empty() {
                candidates.retain(|&k| {
                    let d = dirs.get(k as usize);
                    let above = horizons.iter().all(|&n| d.dot(n) > 0.0);
                    if !above {
                        add(k as usize);
                    }
                    above
                });
            }
            let hit = self.tracer.trace(x, eps, dirs, candidates, first, scratch);
            for &k in candidates.iter() {
                if hit[k as usize] != 0 {
                    add(k as usize);
                }
            }
            let fiv = Fiv(acc.map(|a| a.as_vec3()));
            (fiv, mass.as_vec3(), candidates.len() as u64)
        })
    }
}

/// Bakes the grid of `occluder` under `env` (world orientation; the occluder unrotated).
/// `progress` receives the number of samples finished.
pub fn bake_occluder_grid(
    occluder: &Occluder,
    env: &EnvLighting,
    spec: GridSpec,
    progress: &(dyn Fn(u64) + Sync),
) -> (FivGrid, BakeStats) {
    let start = Instant::now();
    let lit = LitTexels::new(env);
    let eps = 1e-4 * occluder.radius;
    let (nt, np, nr) = (
        spec.size.theta as usize,
        spec.size.phi as usize,
        spec.size.rho as usize,
    );
    // Distinct sample points: every (i, j, k) except that a pole row is one point.
    let mut jobs: Vec<(usize, usize, usize)> = Vec::with_capacity(spec.samples());
    for k in 0..nr {
        for j in 0..np {
            let columns = if j == 0 || j == np - 1 { 1 } else { nt };
            jobs.extend((0..columns).map(|i| (i, j, k)));
        }
    }
    let rays = AtomicU64::new(0);
    let inside = AtomicU64::new(0);
    let results: Vec<(Fiv, Vec3, bool)> = super::par_map_with_progress(
        &jobs,
        |&(_, j, _)| if j == 0 || j == np - 1 { nt as u64 } else { 1 },
        |&(i, j, k)| {
            let x = occluder.center + spec.offset(i, j, k, occluder.radius);
            if occluder.is_inside(x) {
                inside.fetch_add(1, Ordering::Relaxed);
                (Fiv::default(), Vec3::ZERO, false)
            } else {
                let (fiv, mass, n) = occluder.blocked_at(x, &lit, eps);
                rays.fetch_add(n, Ordering::Relaxed);
                (fiv, mass, true)
            }
        },
        progress,
    );
    let mut grid = FivGrid {
        spec,
        center: occluder.center,
        radius: occluder.radius,
        data: vec![Fiv::default(); spec.samples()],
        valid: vec![false; spec.samples()],
        mass: vec![Vec3::ZERO; if spec.with_mass { spec.samples() } else { 0 }],
    };
    for (&sample, &(fiv, blocked, ok)) in jobs.iter().zip(&results) {
        grid.set(sample, fiv, blocked, ok);
    }
    // Samples inside the mesh next to one outside take the FIV where the ray out from the
    // centre through them leaves the mesh: left out, a cell across the surface interpolated
    // only its outside corners, farther from the surface and less occluded, so the ground
    // where an object touches it came out too bright in a thin line and too dark beside it
    // (docs/accuracy.md, fix 12). Deeper samples are never reached from outside.
    let wrap = |i: isize| i.rem_euclid(nt as isize) as usize;
    let next_to_outside = |i: usize, j: usize, k: usize| {
        (-1isize..=1).any(|dk| {
            (-1isize..=1).any(|dj| {
                (-1isize..=1).any(|di| {
                    let (kk, jj) = (k as isize + dk, j as isize + dj);
                    (0..nr as isize).contains(&kk)
                        && (0..np as isize).contains(&jj)
                        && grid.valid[spec.index(wrap(i as isize + di), jj as usize, kk as usize)]
                })
            })
        })
    };
    let surface_layer: Vec<(usize, usize, usize)> = jobs
        .iter()
        .copied()
        .filter(|_| occluder.solid)
        .filter(|&(i, j, k)| !grid.valid[spec.index(i, j, k)] && next_to_outside(i, j, k))
        .collect();
    let filled = super::par_map_with_progress(
        &surface_layer,
        |_| 0,
        |&(i, j, k)| {
            let x = occluder.center + spec.offset(i, j, k, occluder.radius);
            occluder.exit(x, eps).map(|(out, exit)| {
                let (fiv, mass, n) = occluder.blocked_with(out, &[], &lit, eps, &[exit]);
                rays.fetch_add(n, Ordering::Relaxed);
                (fiv, mass)
            })
        },
        &|_| {},
    );
    for (&sample, value) in surface_layer.iter().zip(filled) {
        if let Some((fiv, blocked)) = value {
            grid.set(sample, fiv, blocked, true);
        }
    }
    let stats = BakeStats {
        seconds: start.elapsed().as_secs_f64(),
        rays: rays.into_inner(),
        inside_samples: inside.into_inner(),
    };
    (grid, stats)
}

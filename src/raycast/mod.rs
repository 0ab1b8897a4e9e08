//! Ray casting against placed meshes (used by the ground truth and by the bakers): every instance's triangles in one `obvhs`
//! compressed wide BVH, with closest-hit queries for primary rays and any-hit queries for
//! shadow rays that honour each object's `casts_shadows` and `self_shadows`. [`bundle`] traces
//! many rays from one origin at once (the bakers' visibility, and the ground truth's).

pub mod bundle;

use std::sync::Arc;
use std::time::Duration;

use glam::{Affine3A, Mat3A, Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use crate::import::Mesh;

/// One placed mesh; instances of a mesh share its `Arc`.
#[derive(Debug, Clone)]
pub struct Instance {
    pub name: String,
    pub mesh: Arc<Mesh>,
    pub transform: Affine3A,
    /// The scene's albedo override; `None` shades with the mesh's materials
    /// ([`crate::shading::material::surface_albedo`]).
    pub albedo: Option<Vec3>,
    pub two_sided: bool,
    pub casts_shadows: bool,
    pub self_shadows: bool,
}

/// A surface point seen by a ray.
#[derive(Debug, Clone, Copy)]
pub struct SurfaceHit {
    pub t: f32,
    pub position: Vec3,
    /// Unit interpolated vertex normal, world space, as the file orients it.
    pub shading_normal: Vec3,
    /// Unit face normal, world space, from the triangle's winding.
    pub geometric_normal: Vec3,
    pub instance: usize,
    /// The triangle within its mesh, and the barycentric weights of its three vertices.
    pub triangle: usize,
    pub barycentric: [f32; 3],
}

impl SurfaceHit {
    /// The shading normal turned towards a viewer looking along `dir`, or `None` for the back of
    /// a one-sided surface (which reflects nothing, as Mitsuba's `diffuse`).
    pub fn facing_normal(&self, dir: Vec3, two_sided: bool) -> Option<Vec3> {
        let n = self.shading_normal;
        match (n.dot(dir) > 0.0, two_sided) {
            (false, _) => Some(n),
            (true, true) => Some(-n),
            (true, false) => None,
        }
    }
}

/// Primitives one box of [`RayScene::primitive_chunks`] bounds: consecutive in BVH order, so
/// near one another.
pub const PRIMITIVE_CHUNK: usize = 64;

pub struct RayScene {
    pub instances: Vec<Instance>,
    /// Triangles in BVH primitive order (so traversal indexes them directly).
    triangles: Vec<Triangle>,
    /// The world box of each run of [`PRIMITIVE_CHUNK`] triangles (NaN corners left out).
    chunks: Vec<(Vec3, Vec3)>,
    /// For each entry of `triangles`: (instance, triangle index within its mesh).
    owners: Vec<(u32, u32)>,
    normal_matrices: Vec<Mat3A>,
    bvh: Option<CwBvh>,
    /// Radius of a sphere around all geometry, for scale-aware ray offsets.
    pub extent: f32,
}

/// One ray-casting instance per object of `scene` (`meshes` are its imported meshes).
pub fn scene_instances(scene: &crate::scene::ResolvedScene, meshes: &[Arc<Mesh>]) -> Vec<Instance> {
    scene
        .objects
        .iter()
        .map(|o| Instance {
            name: o.name.clone(),
            mesh: meshes[o.mesh].clone(),
            transform: o.transform,
            albedo: o.albedo,
            two_sided: o.two_sided,
            casts_shadows: o.casts_shadows,
            self_shadows: o.self_shadows,
        })
        .collect()
}

impl RayScene {
    pub fn new(instances: Vec<Instance>) -> RayScene {
        let mut triangles = Vec::new();
        let mut owners = Vec::new();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for (k, inst) in instances.iter().enumerate() {
            let world: Vec<Vec3A> = inst
                .mesh
                .positions
                .iter()
                .map(|&p| inst.transform.transform_point3a(p.into()))
                .collect();
            for p in &world {
                lo = lo.min((*p).into());
                hi = hi.max((*p).into());
            }
            for (t, &[a, b, c]) in inst.mesh.triangles.iter().enumerate() {
                triangles.push(Triangle {
                    v0: world[a as usize],
                    v1: world[b as usize],
                    v2: world[c as usize],
                });
                owners.push((k as u32, t as u32));
            }
        }
        let normal_matrices = instances
            .iter()
            .map(|i| i.transform.matrix3.inverse().transpose())
            .collect();
        let extent = if triangles.is_empty() {
            1.0
        } else {
            ((hi - lo).length() * 0.5).max(1e-6)
        };
        let bvh = (!triangles.is_empty()).then(|| {
            build_cwbvh_from_tris(
                &triangles,
                BvhBuildParams::medium_build(),
                &mut Duration::default(),
            )
        });
        // Reorder once so the traversal callbacks index directly.
        let (triangles, owners) = match &bvh {
            Some(bvh) => bvh
                .primitive_indices
                .iter()
                .map(|&i| (triangles[i as usize], owners[i as usize]))
                .unzip(),
            None => (Vec::new(), Vec::new()),
        };
        let chunks = triangles
            .chunks(PRIMITIVE_CHUNK)
            .map(|run: &[Triangle]| {
                run.iter()
                    .flat_map(|t| [t.v0, t.v1, t.v2])
                    .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p.into()), hi.max(p.into()))
                    })
            })
            .collect();
        RayScene {
            instances,
            triangles,
            chunks,
            owners,
            normal_matrices,
            bvh,
            extent,
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.instances.iter().map(|i| i.mesh.triangles.len()).sum()
    }

    /// Offset along the normal that keeps a shadow ray off its own surface.
    pub fn ray_offset(&self) -> f32 {
        self.extent * 2e-5
    }

    /// The nearest surface along `origin + t·dir`, `t > 0`.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3) -> Option<SurfaceHit> {
        let bvh = self.bvh.as_ref()?;
        let ray = ray(origin, dir);
        let mut hit = RayHit::none();
        if !bvh.ray_traverse(ray, &mut hit, |r, id| self.triangles[id].intersect(r)) {
            return None;
        }
        Some(self.surface_hit(hit.primitive_id as usize, origin, dir, hit.t))
    }

    /// Every triangle in world space, indexed by primitive id (what [`RayScene::primitive_hit`]
    /// takes): for a rasterizer that finds which one a pixel sees.
    pub fn primitives(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The world box `(lo, hi)` of primitives `k·PRIMITIVE_CHUNK ..` of
    /// [`RayScene::primitives`], for each `k`: a rasterizer drops a whole chunk off the view
    /// at once. A NaN corner is left out of its box.
    pub fn primitive_chunks(&self) -> &[(Vec3, Vec3)] {
        &self.chunks
    }

    /// Where `origin + t·dir`, `t > 0`, meets primitive `id`, as [`RayScene::closest_hit`]
    /// describes it; `None` if the ray misses that triangle.
    pub fn primitive_hit(&self, id: usize, origin: Vec3, dir: Vec3) -> Option<SurfaceHit> {
        let t = self.triangles.get(id)?.intersect(&ray(origin, dir));
        t.is_finite().then(|| self.surface_hit(id, origin, dir, t))
    }

    fn surface_hit(&self, id: usize, origin: Vec3, dir: Vec3, t: f32) -> SurfaceHit {
        let tri = &self.triangles[id];
        let (k, t_index) = self.owners[id];
        let inst = &self.instances[k as usize];
        let position = origin + dir * t;
        let [a, b, c] = inst.mesh.triangles[t_index as usize];
        let barycentric = barycentric(position, tri);
        let [w0, w1, w2] = barycentric;
        let n = &inst.mesh.normals;
        let local = n[a as usize] * w0 + n[b as usize] * w1 + n[c as usize] * w2;
        let geometric_normal: Vec3 = tri.compute_normal().into();
        let shading_normal = (self.normal_matrices[k as usize] * Vec3A::from(local))
            .try_normalize()
            .map_or(geometric_normal, Vec3::from);
        SurfaceHit {
            t,
            position,
            shading_normal,
            geometric_normal,
            instance: k as usize,
            triangle: t_index as usize,
            barycentric,
        }
    }

    /// Whether any triangle at all blocks `origin + t·dir`, `t > 0` (no per-object flags: the
    /// bakers' single-occluder scenes).
    pub fn blocked(&self, origin: Vec3, dir: Vec3) -> bool {
        let Some(bvh) = &self.bvh else { return false };
        let ray = ray(origin, dir);
        !bvh.ray_traverse_miss(ray, |r, id| self.triangles[id].intersect(r))
    }

    /// Distance to the nearest shadow-casting surface along `origin + t·dir`, `t > 0` (a light's
    /// shadow map, texel by texel).
    pub fn caster_distance(&self, origin: Vec3, dir: Vec3) -> Option<f32> {
        let bvh = self.bvh.as_ref()?;
        let ray = ray(origin, dir);
        let mut hit = RayHit::none();
        bvh.ray_traverse(ray, &mut hit, |r, id| {
            if self.instances[self.owners[id].0 as usize].casts_shadows {
                self.triangles[id].intersect(r)
            } else {
                f32::INFINITY
            }
        })
        .then_some(hit.t)
    }

    /// World bounding boxes of the shadow-casting instances.
    pub fn caster_bounds(&self) -> Vec<(Vec3, Vec3)> {
        self.instances
            .iter()
            .filter(|i| i.casts_shadows && !i.mesh.positions.is_empty())
            .map(|i| {
                let (lo, hi) = i.mesh.bounds();
                let mut a = Vec3::splat(f32::INFINITY);
                let mut b = Vec3::splat(f32::NEG_INFINITY);
                for c in 0..8 {
                    let corner = Vec3::new(
                        if c & 1 == 0 { lo.x } else { hi.x },
                        if c & 2 == 0 { lo.y } else { hi.y },
                        if c & 4 == 0 { lo.z } else { hi.z },
                    );
                    let p = i.transform.transform_point3(corner);
                    a = a.min(p);
                    b = b.max(p);
                }
                (a, b)
            })
            .collect()
    }

    /// Whether any shadow-casting geometry blocks `origin + t·dir`, `t > 0`, seen from a point
    /// on instance `from` (which does not block itself unless it self-shadows).
    pub fn occluded(&self, origin: Vec3, dir: Vec3, from: usize) -> bool {
        let Some(bvh) = &self.bvh else { return false };
        let ray = ray(origin, dir);
        !bvh.ray_traverse_miss(ray, |r, id| {
            let k = self.owners[id].0 as usize;
            let inst = &self.instances[k];
            if !inst.casts_shadows || (k == from && !inst.self_shadows) {
                f32::INFINITY
            } else {
                self.triangles[id].intersect(r)
            }
        })
    }
}

/// The ray `origin + t·dir`, `t > 0`, for `obvhs`. A direction component of −0 becomes +0:
/// `obvhs` 0.4 takes the ray's octant from `x < 0` but its inverse from the sign bit, and the
/// two disagree on −0, so such a ray (a camera ray straight down −Z, say) misses everything.
fn ray(origin: Vec3, dir: Vec3) -> Ray {
    // −0 + +0 = +0; every other value is unchanged.
    let dir = dir + Vec3::ZERO;
    Ray::new(origin.into(), dir.into(), 0.0, f32::INFINITY)
}

/// Barycentric weights of `p` (on the triangle's plane) for `v0, v1, v2`.
fn barycentric(p: Vec3, tri: &Triangle) -> [f32; 3] {
    let (a, b, c) = (Vec3::from(tri.v0), Vec3::from(tri.v1), Vec3::from(tri.v2));
    let (e1, e2, ep) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d20, d21) = (ep.dot(e1), ep.dot(e2));
    let denom = d00 * d11 - d01 * d01;
    if denom <= 0.0 {
        return [1.0 / 3.0; 3];
    }
    let v = ((d11 * d20 - d01 * d21) / denom).clamp(0.0, 1.0);
    let w = ((d00 * d21 - d01 * d20) / denom).clamp(0.0, 1.0 - v);
    [1.0 - v - w, v, w]
}

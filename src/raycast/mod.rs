//! Ray casting against placed meshes (used by the ground truth, the bakers and the lights'
//! shadow maps): one `obvhs` compressed wide BVH per mesh and one over the instances
//! (`world`), with closest-hit queries for primary rays and any-hit queries for
//! shadow rays that honour each object's `casts_shadows` and `self_shadows`. [`bundle`] traces
//! many rays from one origin at once (the bakers' visibility, and the ground truth's).

pub mod bundle;
mod world;

pub use world::WorldTriangles;

use std::sync::Arc;

use glam::{Affine3A, Mat3A, Vec2, Vec3, Vec3A};
use obvhs::ray::Ray;
use obvhs::triangle::Triangle;
use rayon::prelude::*;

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
    /// The scene's ground ([`crate::scene::ObjectInstance::ground`]): a caster for the ground
    /// truth, but not in the lights' shadow maps, where it can shadow nothing above it (every
    /// light is above the horizon it cuts) and its texels just past a receiver near the floor
    /// would shadow that receiver's foot.
    pub ground: bool,
    /// Whether its mesh is posed anew every frame (`crate::deform`): its BVH, built again each
    /// time, is built for speed rather than for the fastest traversal.
    pub deforms: bool,
}

impl Instance {
    /// Whether it is drawn into the lights' shadow maps.
    pub fn casts_light_shadows(&self) -> bool {
        self.casts_shadows && !self.ground
    }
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

    /// The triangle's own normal on the side of a viewer looking along `dir` (the G-buffer's,
    /// on the GPU).
    pub fn facing_geometric_normal(&self, dir: Vec3) -> Vec3 {
        let g = self.geometric_normal;
        if g.dot(dir) > 0.0 {
            -g
        } else {
            g
        }
    }
}

/// Primitives one box of [`RayScene::primitive_chunks`] bounds: consecutive in BVH order, so
/// near one another.
pub const PRIMITIVE_CHUNK: usize = 64;

pub struct RayScene {
    pub instances: Vec<Instance>,
    /// The instances' world triangles and BVH, shared with any scene of the same geometry.
    world: Arc<WorldTriangles>,
    normal_matrices: Vec<Mat3A>,
    /// Radius of a sphere around all geometry, for scale-aware ray offsets.
    pub extent: f32,
    kept_world: bool,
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
            ground: o.ground,
            deforms: o.deform.is_some(),
        })
        .collect()
}

impl RayScene {
    pub fn new(instances: Vec<Instance>) -> RayScene {
        RayScene::reusing(instances, None)
    }

    /// A scene of `instances` that keeps `previous` (another scene's [`RayScene::world`]) where
    /// it holds exactly their triangles: meshes and transforms the same to the bit, in the same
    /// order. Anything else about the instances (albedo, flags, names, the meshes' normals or
    /// materials) may differ; the triangles and their BVH do not depend on it. Whether it was
    /// kept: [`RayScene::kept_world`].
    pub fn reusing(instances: Vec<Instance>, previous: Option<Arc<WorldTriangles>>) -> RayScene {
        // A `previous` that does not fit is let go before the new one is built: where nothing
        // else holds it, its memory is free for the new one.
        let (kept, meshes) = match previous {
            Some(world) if world.fits(&instances) => (Some(world), Vec::new()),
            Some(world) => (None, world.mesh_bvhs()),
            None => (None, Vec::new()),
        };
        let kept_world = kept.is_some();
        let world = kept.unwrap_or_else(|| Arc::new(WorldTriangles::build(&instances, &meshes)));
        let normal_matrices = instances
            .iter()
            .map(|i| i.transform.matrix3.inverse().transpose())
            .collect();
        RayScene {
            instances,
            normal_matrices,
            extent: world.extent,
            world,
            kept_world,
        }
    }

    /// Whether [`RayScene::reusing`] kept the world it was given.
    pub fn kept_world(&self) -> bool {
        self.kept_world
    }

    /// The world triangles and BVH, to hand to [`RayScene::reusing`] for the next scene.
    pub fn world(&self) -> &Arc<WorldTriangles> {
        &self.world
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
        let (t, id) = self.world.nearest(origin, dir, |_| true)?;
        Some(self.surface_hit(id as usize, origin, dir, t))
    }

    /// Every triangle in world space, indexed by primitive id (what [`RayScene::primitive_hit`]
    /// takes): for a rasterizer that finds which one a pixel sees.
    pub fn primitives(&self) -> &[Triangle] {
        &self.world.triangles
    }

    /// The instance primitive `id` of [`RayScene::primitives`] belongs to.
    pub fn primitive_instance(&self, id: usize) -> usize {
        self.world.owners[id].0 as usize
    }

    /// The world box `(lo, hi)` of primitives `k·PRIMITIVE_CHUNK ..` of
    /// [`RayScene::primitives`], for each `k`: a rasterizer drops a whole chunk off the view
    /// at once. A NaN corner is left out of its box.
    pub fn primitive_chunks(&self) -> &[(Vec3, Vec3)] {
        &self.world.chunks
    }

    /// Where `origin + t·dir`, `t > 0`, meets primitive `id`, as [`RayScene::closest_hit`]
    /// describes it; `None` if the ray misses that triangle.
    // Inlined into the CPU twin's shading loop (one call a pixel), which it otherwise is not
    // reliably (it varies with how the crate is cut into codegen units).
    #[inline]
    pub fn primitive_hit(&self, id: usize, origin: Vec3, dir: Vec3) -> Option<SurfaceHit> {
        let t = intersect(self.world.triangles.get(id)?, &ray(origin, dir));
        t.is_finite().then(|| self.surface_hit(id, origin, dir, t))
    }

    fn surface_hit(&self, id: usize, origin: Vec3, dir: Vec3, t: f32) -> SurfaceHit {
        let tri = &self.world.triangles[id];
        let (k, t_index) = self.world.owners[id];
        let inst = &self.instances[k as usize];
        let position = origin + dir * t;
        let [a, b, c] = inst.mesh.triangles[t_index as usize];
        let barycentric = barycentric(position, tri);
        let [w0, w1, w2] = barycentric;
        let n = &inst.mesh.normals;
        let [na, nb, nc] = [a, b, c].map(|v| Vec3A::from(n[v as usize]));
        // A flat triangle's normal is its vertices' one, to the bit: the weighted sum would
        // round differently from pixel to pixel, and the frame reuses a pixel's `E(N)` for the
        // next with the same normal (a ground plane's every pixel).
        let local = if (na.cmpeq(nb) & nb.cmpeq(nc)).all() {
            na
        } else {
            na * w0 + nb * w1 + nc * w2
        };
        let geometric_normal: Vec3 = tri.compute_normal().into();
        let shading_normal = (self.normal_matrices[k as usize] * local)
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
        self.world.any_hit(origin, dir, |_| true)
    }

    /// Distance to the nearest shadow-casting surface along `origin + t·dir`, `t > 0`, and the
    /// instance it belongs to, passing over instance `except` (a light's shadow map, texel by
    /// texel: the nearest caster, then where that one does not shadow itself the nearest
    /// other).
    pub fn caster_hit(
        &self,
        origin: Vec3,
        dir: Vec3,
        except: Option<usize>,
    ) -> Option<(f32, usize)> {
        let accept = |k: usize| self.instances[k].casts_shadows && Some(k) != except;
        let (t, id) = self.world.nearest(origin, dir, accept)?;
        Some((t, self.world.owners[id as usize].0 as usize))
    }

    /// Each instance's box along `axes` (the range of `axes[k]·p` over its mesh's vertices
    /// placed in the world, `k` = x, y, z), and `None` for one without vertices: how a light
    /// sees it.
    pub fn boxes_along(&self, axes: [Vec3; 3]) -> Vec<Option<(Vec3, Vec3)>> {
        let empty = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        let grow = |(a, b): (Vec3, Vec3), (c, d): (Vec3, Vec3)| (a.min(c), b.max(d));
        self.instances
            .iter()
            .map(|inst| {
                // `a·(M p + t) = (Mᵀ a)·p + a·t`: three dot products a vertex, and a mesh's
                // vertices rather than its triangles' corners (each is in about six).
                let m = inst.transform.matrix3.transpose();
                let local = axes.map(|a| Vec3::from(m * Vec3A::from(a)));
                let t = Vec3::from(inst.transform.translation);
                let offset = Vec3::new(axes[0].dot(t), axes[1].dot(t), axes[2].dot(t));
                let (lo, hi) = (inst.mesh.positions.par_chunks(1 << 14))
                    .map(|run| {
                        run.iter().fold(empty, |b, &p| {
                            let q = Vec3::new(local[0].dot(p), local[1].dot(p), local[2].dot(p));
                            grow(b, (q, q))
                        })
                    })
                    .reduce(|| empty, grow);
                lo.cmple(hi).all().then_some((lo + offset, hi + offset))
            })
            .collect()
    }

    /// The nearest and farthest `axes[2]·p` over the shadow casters' triangles whose box across
    /// `axes[0]`, `axes[1]` touches the rectangle `[lo, hi]`; `None` if none does. A triangle
    /// counts whole, so every caster point over the rectangle lies within the range.
    pub fn caster_depths_over(&self, axes: [Vec3; 3], lo: Vec2, hi: Vec2) -> Option<(f32, f32)> {
        let casts: Vec<bool> = (self.instances.iter())
            .map(Instance::casts_light_shadows)
            .collect();
        let (lo_z, hi_z) = self
            .world
            .triangles
            .par_iter()
            .zip(&self.world.owners)
            .filter(|(_, &(k, _))| casts[k as usize])
            .map(|(tri, _)| triangle_along(tri, axes))
            .filter(|(a, b)| a.truncate().cmple(hi).all() && b.truncate().cmpge(lo).all())
            .map(|(a, b)| (a.z, b.z))
            .reduce(
                || (f32::INFINITY, f32::NEG_INFINITY),
                |(a, b), (c, d)| (a.min(c), b.max(d)),
            );
        (lo_z <= hi_z).then_some((lo_z, hi_z))
    }

    /// Whether any shadow-casting geometry blocks `origin + t·dir`, `t > 0`, seen from a point
    /// on instance `from` (which does not block itself unless it self-shadows).
    pub fn occluded(&self, origin: Vec3, dir: Vec3, from: usize) -> bool {
        self.world.any_hit(origin, dir, |k| {
            let inst = &self.instances[k];
            inst.casts_shadows && (k != from || inst.self_shadows)
        })
    }
}

/// The box of `tri` along `axes`: the range of `axes[k]·p` over its corners.
fn triangle_along(tri: &Triangle, axes: [Vec3; 3]) -> (Vec3, Vec3) {
    let along = |p: Vec3A| {
        let p = Vec3::from(p);
        Vec3::new(axes[0].dot(p), axes[1].dot(p), axes[2].dot(p))
    };
    let (a, b, c) = (along(tri.v0), along(tri.v1), along(tri.v2));
    (a.min(b).min(c), a.max(b).max(c))
}

/// The ray `origin + t·dir`, `t > 0`, for `obvhs`. A direction component of −0 becomes +0:
/// `obvhs` 0.4 takes the ray's octant from `x < 0` but its inverse from the sign bit, and the
/// two disagree on −0, so such a ray (a camera ray straight down −Z, say) misses everything.
fn ray(origin: Vec3, dir: Vec3) -> Ray {
    // −0 + +0 = +0; every other value is unchanged.
    let dir = dir + Vec3::ZERO;
    Ray::new(origin.into(), dir.into(), 0.0, f32::INFINITY)
}

/// How far outside a triangle, in barycentric weight, a ray still hits it: Möller–Trumbore
/// is not watertight, and a ray through a shared edge or vertex can round outside every
/// triangle there and go on through the surface. 1e-6 of a triangle's size closes those
/// cracks and widens a silhouette by far less than a pixel.
const EDGE_SLACK: f32 = 1e-6;

/// Where `ray` meets `tri` (`t`, infinite for a miss): Möller–Trumbore as `obvhs` computes
/// it, with [`EDGE_SLACK`]. `obvhs` 0.4 tests the weights' sign bits with no slack: a camera
/// ray through a vertex of a sphere centred on the view axis missed all six triangles there
/// and met the sphere's far side from inside — a black pixel in the ground truth and the CPU
/// twin, where the GPU's rasterizer (watertight) drew the surface.
#[inline(always)]
fn intersect(tri: &Triangle, ray: &Ray) -> f32 {
    let e1 = tri.v0 - tri.v1;
    let e2 = tri.v2 - tri.v0;
    let n = e1.cross(e2);
    let c = tri.v0 - ray.origin;
    let r = ray.direction.cross(c);
    let inv_det = 1.0 / n.dot(ray.direction);
    let u = r.dot(e2) * inv_det;
    let v = r.dot(e1) * inv_det;
    let w = 1.0 - u - v;
    // A NaN (an edge-on triangle: an infinite `inv_det`) fails the comparisons.
    if inv_det.is_finite() && u >= -EDGE_SLACK && v >= -EDGE_SLACK && w >= -EDGE_SLACK {
        let t = n.dot(c) * inv_det;
        if t >= ray.tmin && t <= ray.tmax {
            return t;
        }
    }
    f32::INFINITY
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::RawMesh;

    /// Rays aimed exactly at the shared vertex of a fan of six triangles, from many origins:
    /// each must hit one of them (`obvhs`'s own test let such rays through, counted here).
    #[test]
    fn rays_through_a_shared_vertex_hit_the_fan() {
        let centre = Vec3::new(0.3, -0.2, 0.1);
        let rim: Vec<Vec3> = (0..6)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 6.0 + 0.1;
                centre + Vec3::new(a.cos(), 0.37 * a.sin(), a.sin())
            })
            .collect();
        let fan: Vec<Triangle> = (0..6)
            .map(|k| Triangle {
                v0: centre.into(),
                v1: rim[k].into(),
                v2: rim[(k + 1) % 6].into(),
            })
            .collect();
        let (mut missed_before, mut rays) = (0, 0);
        for i in 0..40 {
            for j in 0..40 {
                let origin = Vec3::new(
                    i as f32 * 0.173 - 3.4,
                    2.0 + j as f32 * 0.05,
                    j as f32 * 0.191 - 3.8,
                );
                let r = ray(origin, (centre - origin).normalize());
                rays += 1;
                assert!(
                    fan.iter().any(|t| intersect(t, &r).is_finite()),
                    "a ray from {origin} through the shared vertex misses every triangle"
                );
                missed_before += usize::from(fan.iter().all(|t| !t.intersect(&r).is_finite()));
            }
        }
        eprintln!("obvhs's own test let {missed_before} of {rays} rays through");
    }

    /// Two tetrahedra, one casting shadows and one not, turned and moved; the light's views of
    /// them against their vertices by hand. (No instance is without triangles: the importer
    /// refuses such a mesh.)
    #[test]
    fn boxes_and_caster_depths_along_a_light_are_those_of_the_vertices() {
        let raw = |positions: Vec<Vec3>, indices: Vec<u32>| {
            Arc::new(
                Mesh::new(
                    std::path::Path::new("test"),
                    RawMesh {
                        positions,
                        indices,
                        ..Default::default()
                    },
                )
                .unwrap(),
            )
        };
        let corners = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let tetra = raw(corners.clone(), vec![0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]);
        let instance = |mesh: &Arc<Mesh>, casts: bool, at: Vec3| Instance {
            name: String::new(),
            mesh: mesh.clone(),
            transform: Affine3A::from_scale_rotation_translation(
                Vec3::new(1.0, 2.0, 0.5),
                glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, -0.4),
                at,
            ),
            albedo: None,
            two_sided: false,
            casts_shadows: casts,
            self_shadows: true,
            ground: false,
            deforms: false,
        };
        let scene = RayScene::new(vec![
            instance(&tetra, true, Vec3::new(1.0, 0.0, 0.0)),
            instance(&tetra, false, Vec3::new(-3.0, 1.0, 2.0)),
        ]);
        let l = Vec3::new(0.3, 0.9, -0.2).normalize();
        let u = Vec3::Y.cross(l).normalize();
        let axes = [u, l.cross(u), l];
        let along = |p: Vec3| Vec3::new(axes[0].dot(p), axes[1].dot(p), axes[2].dot(p));
        let world = |k: usize| -> Vec<Vec3> {
            let t = scene.instances[k].transform;
            corners
                .iter()
                .map(|&p| along(t.transform_point3(p)))
                .collect()
        };
        let boxes = scene.boxes_along(axes);
        assert_eq!(boxes.len(), 2);
        for k in [0, 1] {
            let (lo, hi) = boxes[k].unwrap();
            let points = world(k);
            let want_lo = points.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
            let want_hi = points.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
            assert!(
                (lo - want_lo).abs().max_element() < 1e-5,
                "{lo} vs {want_lo}"
            );
            assert!(
                (hi - want_hi).abs().max_element() < 1e-5,
                "{hi} vs {want_hi}"
            );
        }
        // Over the caster's whole footprint: its depths; over the other one's: none (it casts
        // no shadow); far from both: none.
        let (lo, hi) = boxes[0].unwrap();
        let (z_lo, z_hi) = scene
            .caster_depths_over(axes, lo.truncate(), hi.truncate())
            .unwrap();
        assert!((z_lo - lo.z).abs() < 1e-5 && (z_hi - hi.z).abs() < 1e-5);
        let (other_lo, other_hi) = boxes[1].unwrap();
        let apart = other_lo.truncate().cmpgt(hi.truncate()).any()
            || lo.truncate().cmpgt(other_hi.truncate()).any();
        assert!(apart, "the test's instances overlap along the light");
        let over_other = scene.caster_depths_over(axes, other_lo.truncate(), other_hi.truncate());
        assert_eq!(over_other, None);
        let far_off = Vec2::splat(1e3);
        assert_eq!(scene.caster_depths_over(axes, far_off, far_off * 2.0), None);
        // A square touching only a corner of the caster's footprint still counts the triangles
        // that reach it, whole.
        let corner = Vec2::new(hi.x, hi.y);
        let (z_lo, z_hi) = scene
            .caster_depths_over(axes, corner - 1e-3, corner + 1.0)
            .unwrap();
        assert!(z_lo >= lo.z - 1e-5 && z_hi <= hi.z + 1e-5 && z_lo <= z_hi);
    }

    /// Every point of a flat triangle gets its vertices' normal to the bit (the frame reuses
    /// one `E(N)` lookup across such pixels, `render::cpu::fiv`), on a turned, unevenly scaled
    /// quad; a curved triangle's normal still varies across it.
    #[test]
    fn a_flat_triangle_has_one_shading_normal_to_the_bit() {
        let quad = |normals: Vec<Vec3>| {
            Arc::new(
                Mesh::new(
                    std::path::Path::new("test"),
                    RawMesh {
                        positions: vec![
                            Vec3::new(-1.0, 0.0, -1.0),
                            Vec3::new(1.0, 0.0, -1.0),
                            Vec3::new(1.0, 0.0, 1.0),
                            Vec3::new(-1.0, 0.0, 1.0),
                        ],
                        normals,
                        indices: vec![0, 2, 1, 0, 3, 2],
                        ..Default::default()
                    },
                )
                .unwrap(),
            )
        };
        let placed = |mesh: Arc<Mesh>| Instance {
            name: String::new(),
            mesh,
            transform: Affine3A::from_scale_rotation_translation(
                Vec3::new(3.0, 1.0, 0.7),
                glam::Quat::from_euler(glam::EulerRot::XYZ, 0.2, 0.9, -0.1),
                Vec3::new(0.5, -1.0, 0.25),
            ),
            albedo: None,
            two_sided: false,
            casts_shadows: true,
            self_shadows: true,
            ground: false,
            deforms: false,
        };
        let bent = vec![
            Vec3::new(-0.3, 1.0, 0.0).normalize(),
            Vec3::new(0.3, 1.0, 0.0).normalize(),
            Vec3::Y,
            Vec3::Y,
        ];
        let normals_seen = |scene: &RayScene| {
            let target = scene.instances[0].transform.translation;
            let origin = Vec3::from(target) + Vec3::new(0.3, 6.0, 0.2);
            let mut seen = std::collections::HashSet::new();
            for k in 0..400 {
                let (a, b) = ((k % 20) as f32 / 20.0 - 0.5, (k / 20) as f32 / 20.0 - 0.5);
                let dir = (Vec3::from(target) + Vec3::new(a, 0.0, b) - origin).normalize();
                let hit = scene.closest_hit(origin, dir).expect("the quad is below");
                seen.insert((
                    hit.triangle,
                    hit.shading_normal.to_array().map(f32::to_bits),
                ));
            }
            seen
        };
        let flat = RayScene::new(vec![placed(quad(Vec::new()))]);
        let seen = normals_seen(&flat);
        assert_eq!(seen.len(), 2, "{seen:?}"); // one normal, on both triangles
        let normal = seen.iter().next().unwrap().1;
        assert!(seen.iter().all(|&(_, n)| n == normal), "{seen:?}");
        let curved = RayScene::new(vec![placed(quad(bent))]);
        assert!(normals_seen(&curved).len() > 100);
    }
}

//! The scene's triangles as the ray casts and the rasterizer see them, in two levels: one BVH
//! per mesh over its own triangles ([`MeshBvh`], built once and shared by every instance of the
//! mesh and by every frame of an animation), and a top level over the instances' world boxes,
//! rebuilt when an object moves (microseconds for tens of objects). A ray is carried into an
//! instance's frame to walk its mesh's BVH, and meets the instance's triangles placed in the
//! world, so a hit is the one a single world-space BVH would find, to the bit.
//!
//! A [`WorldTriangles`] depends only on each instance's mesh (its positions and triangles) and
//! transform. It is shared (`Arc`) between the scenes of one geometry, so a live reload that
//! changes a material, a flag, the camera, the lighting or the tone mapping keeps it instead of
//! building it again, and one whose objects moved keeps every mesh's BVH.

use std::sync::Arc;
use std::time::Duration;

use glam::{Affine3A, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::builder::{build_cwbvh, build_cwbvh_from_tris};
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use rayon::prelude::*;

use super::{Instance, PRIMITIVE_CHUNK};
use crate::import::Mesh;

/// One mesh's BVH over its triangles in its own frame.
pub struct MeshBvh {
    mesh: Arc<Mesh>,
    /// The mesh's triangle at each position of the BVH's primitive order.
    order: Vec<u32>,
    bvh: Option<CwBvh>,
}

impl MeshBvh {
    /// `fast`: obvhs's fastest build (a deforming mesh's, made every frame: measured on the
    /// nodding bunny, the pose 36 → 29 ms, docs/animation.md) instead of its medium one.
    fn build(mesh: &Arc<Mesh>, fast: bool) -> MeshBvh {
        let local: Vec<Triangle> = (mesh.triangles.iter())
            .map(|&[a, b, c]| Triangle {
                v0: mesh.positions[a as usize].into(),
                v1: mesh.positions[b as usize].into(),
                v2: mesh.positions[c as usize].into(),
            })
            .collect();
        let bvh = (!local.is_empty()).then(|| {
            build_cwbvh_from_tris(
                &local,
                if fast {
                    BvhBuildParams::fastest_build()
                } else {
                    BvhBuildParams::medium_build()
                },
                &mut Duration::default(),
            )
        });
        let order = match &bvh {
            Some(bvh) => bvh.primitive_indices.clone(),
            None => Vec::new(),
        };
        MeshBvh {
            mesh: mesh.clone(),
            order,
            bvh,
        }
    }
}

/// Every instance's triangles in world space, and the two levels of BVH over them.
pub struct WorldTriangles {
    /// Each instance's triangles placed in the world, instance after instance, each in its
    /// mesh BVH's primitive order (so traversal indexes them directly, and neighbours in the
    /// array are neighbours in space).
    pub(super) triangles: Vec<Triangle>,
    /// The world box of each run of [`PRIMITIVE_CHUNK`] triangles (NaN corners left out).
    pub(super) chunks: Vec<(Vec3, Vec3)>,
    /// For each entry of `triangles`: (instance, triangle index within its mesh).
    pub(super) owners: Vec<(u32, u32)>,
    /// Per instance: where its triangles start in `triangles`, its mesh's BVH, and the
    /// transform from the world into its frame.
    first: Vec<u32>,
    meshes: Vec<Arc<MeshBvh>>,
    to_local: Vec<Affine3A>,
    /// Over the instances' world boxes (an instance is a primitive).
    top: Option<CwBvh>,
    /// Radius of a sphere around all geometry.
    pub(super) extent: f32,
    /// What it was built from: each instance's mesh and transform, in order.
    placed: Vec<(Arc<Mesh>, Affine3A)>,
    /// How many of its mesh BVHs were taken from the world it was built after.
    kept_meshes: usize,
}

impl WorldTriangles {
    /// The world of `instances`, taking each mesh's BVH from `previous` where it holds the same
    /// triangles (an animation's next frame, a reload that moved an object).
    pub(super) fn build(instances: &[Instance], previous: &[Arc<MeshBvh>]) -> WorldTriangles {
        // By the instances' own meshes (a kept BVH holds the mesh it was built from).
        let mut distinct: Vec<(*const Mesh, Arc<MeshBvh>)> = Vec::new();
        let mut kept_meshes = 0;
        let meshes: Vec<Arc<MeshBvh>> = instances
            .iter()
            .map(|inst| {
                let key = Arc::as_ptr(&inst.mesh);
                if let Some((_, m)) = distinct.iter().find(|(k, _)| *k == key) {
                    return m.clone();
                }
                let found = previous
                    .iter()
                    .find(|m| same_triangles(&m.mesh, &inst.mesh))
                    .cloned();
                kept_meshes += usize::from(found.is_some());
                let m = found.unwrap_or_else(|| Arc::new(MeshBvh::build(&inst.mesh, inst.deforms)));
                distinct.push((key, m.clone()));
                m
            })
            .collect();
        // Each instance's triangles in the world, in its mesh BVH's order.
        let placed_triangles: Vec<Vec<Triangle>> = (instances.par_iter().zip(&meshes))
            .map(|(inst, m)| {
                let world: Vec<Vec3A> = (inst.mesh.positions.iter())
                    .map(|&p| inst.transform.transform_point3a(p.into()))
                    .collect();
                (m.order.iter())
                    .map(|&t| {
                        let [a, b, c] = inst.mesh.triangles[t as usize];
                        Triangle {
                            v0: world[a as usize],
                            v1: world[b as usize],
                            v2: world[c as usize],
                        }
                    })
                    .collect()
            })
            .collect();
        let mut first = Vec::with_capacity(instances.len());
        let mut triangles = Vec::new();
        let mut owners = Vec::new();
        let mut boxes = Vec::with_capacity(instances.len());
        let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for (k, (run, m)) in placed_triangles.into_iter().zip(&meshes).enumerate() {
            first.push(triangles.len() as u32);
            let b = (run.iter().flat_map(|t| [t.v0, t.v1, t.v2]))
                .fold((Vec3A::INFINITY, Vec3A::NEG_INFINITY), |(a, b), p| {
                    (a.min(p), b.max(p))
                });
            (lo, hi) = (lo.min(b.0), hi.max(b.1));
            boxes.push(Aabb { min: b.0, max: b.1 });
            owners.extend(m.order.iter().map(|&t| (k as u32, t)));
            triangles.extend(run);
        }
        let extent = if triangles.is_empty() {
            1.0
        } else {
            ((hi - lo).length() * 0.5).max(1e-6)
        };
        let top = (!triangles.is_empty()).then(|| {
            build_cwbvh(
                &boxes,
                BvhBuildParams::medium_build(),
                &mut Duration::default(),
            )
        });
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
        WorldTriangles {
            triangles,
            chunks,
            owners,
            first,
            to_local: instances.iter().map(|i| i.transform.inverse()).collect(),
            meshes,
            top,
            extent,
            placed: instances
                .iter()
                .map(|i| (i.mesh.clone(), i.transform))
                .collect(),
            kept_meshes,
        }
    }

    /// The distinct mesh BVHs it holds, for the world built after it.
    pub(super) fn mesh_bvhs(&self) -> Vec<Arc<MeshBvh>> {
        let mut out: Vec<Arc<MeshBvh>> = Vec::new();
        for m in &self.meshes {
            if !out.iter().any(|o| Arc::ptr_eq(o, m)) {
                out.push(m.clone());
            }
        }
        out
    }

    /// How many mesh BVHs were taken from the world it was built after (the rest were built).
    pub fn kept_mesh_bvhs(&self) -> usize {
        self.kept_meshes
    }

    /// The nearest hit along the ray `origin + t·dir`, `t > 0`, over the instances `accept`
    /// lets through: its `t` and its index in `triangles`.
    pub(super) fn nearest(
        &self,
        origin: Vec3,
        dir: Vec3,
        accept: impl Fn(usize) -> bool,
    ) -> Option<(f32, u32)> {
        let top = self.top.as_ref()?;
        let world_ray = super::ray(origin, dir);
        let mut best = None;
        let mut hit = RayHit::none();
        top.ray_traverse(world_ray, &mut hit, |r, k| {
            let Some((k, bvh, local)) = self.enter(top, k, r, &accept) else {
                return f32::INFINITY;
            };
            let first = self.first[k] as usize;
            let mut inner = RayHit::none();
            if bvh.ray_traverse(local, &mut inner, |_, id| {
                super::intersect(&self.triangles[first + id], &world_ray)
            }) {
                best = Some(first as u32 + inner.primitive_id);
                inner.t
            } else {
                f32::INFINITY
            }
        });
        best.map(|id| (hit.t, id))
    }

    /// Whether any triangle of the instances `accept` lets through blocks the ray.
    pub(super) fn any_hit(&self, origin: Vec3, dir: Vec3, accept: impl Fn(usize) -> bool) -> bool {
        let Some(top) = self.top.as_ref() else {
            return false;
        };
        let world_ray = super::ray(origin, dir);
        !top.ray_traverse_miss(world_ray, |r, k| {
            let Some((k, bvh, local)) = self.enter(top, k, r, &accept) else {
                return f32::INFINITY;
            };
            let first = self.first[k] as usize;
            let missed = bvh.ray_traverse_miss(local, |_, id| {
                super::intersect(&self.triangles[first + id], &world_ray)
            });
            if missed {
                f32::INFINITY
            } else {
                r.tmin
            }
        })
    }

    /// The instance at position `k` of the top level's primitive order, its mesh BVH and the
    /// ray `r` in its frame (the same `t` along it), unless `accept` passes over it.
    fn enter(
        &self,
        top: &CwBvh,
        k: usize,
        r: &Ray,
        accept: &impl Fn(usize) -> bool,
    ) -> Option<(usize, &CwBvh, Ray)> {
        let k = top.primitive_indices[k] as usize;
        if !accept(k) {
            return None;
        }
        let bvh = self.meshes[k].bvh.as_ref()?;
        let m = &self.to_local[k];
        // −0 made +0, as `super::ray` does for the world's rays.
        let d = m.transform_vector3a(r.direction) + Vec3A::ZERO;
        Some((
            k,
            bvh,
            Ray::new(m.transform_point3a(r.origin), d, r.tmin, r.tmax),
        ))
    }

    /// Whether `instances` place, in the same order, the same triangles at the same places as
    /// these were built from, to the bit: then a build from them would give these.
    pub(super) fn fits(&self, instances: &[Instance]) -> bool {
        // Instances of one mesh share its `Arc`, in the old scene and the new: each pair of
        // meshes is compared once.
        let mut compared: Vec<(*const Mesh, *const Mesh, bool)> = Vec::new();
        self.placed.len() == instances.len()
            && self.placed.iter().zip(instances).all(|((mesh, at), inst)| {
                if bits(at.to_cols_array()) != bits(inst.transform.to_cols_array()) {
                    return false;
                }
                let pair = (Arc::as_ptr(mesh), Arc::as_ptr(&inst.mesh));
                if let Some(&(_, _, same)) =
                    compared.iter().find(|c| (c.0, c.1) == (pair.0, pair.1))
                {
                    return same;
                }
                let same = same_triangles(mesh, &inst.mesh);
                compared.push((pair.0, pair.1, same));
                same
            })
    }
}

fn bits<const N: usize>(values: [f32; N]) -> [u32; N] {
    values.map(f32::to_bits)
}

/// The same corner positions (to the bit: `-0` is not `0`, and a NaN is itself) and the same
/// triangles over them.
fn same_triangles(a: &Mesh, b: &Mesh) -> bool {
    std::ptr::eq(a, b)
        || (a.triangles == b.triangles
            && a.positions.len() == b.positions.len()
            && a.positions
                .iter()
                .zip(&b.positions)
                .all(|(p, q)| bits(p.to_array()) == bits(q.to_array())))
}

#[cfg(test)]
mod tests {
    use super::super::RayScene;
    use super::*;
    use crate::import::RawMesh;

    fn mesh(positions: Vec<Vec3>, normals: Vec<Vec3>) -> Arc<Mesh> {
        let indices = vec![0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
        Arc::new(
            Mesh::new(
                std::path::Path::new("test"),
                RawMesh {
                    positions,
                    normals,
                    indices,
                    ..Default::default()
                },
            )
            .unwrap(),
        )
    }

    fn corners() -> Vec<Vec3> {
        vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z]
    }

    fn instance(mesh: &Arc<Mesh>, at: Vec3) -> Instance {
        Instance {
            name: String::new(),
            mesh: mesh.clone(),
            transform: Affine3A::from_scale_rotation_translation(
                Vec3::splat(1.5),
                glam::Quat::from_rotation_y(0.7),
                at,
            ),
            albedo: None,
            two_sided: false,
            casts_shadows: true,
            self_shadows: true,
            ground: false,
            deforms: false,
        }
    }

    /// A reload that re-imports the same triangles (new `Arc`s) and changes what does not move
    /// them (albedo, flags, names, normals) keeps the world; anything that moves or reorders a
    /// triangle builds a new one, and every query answers as a fresh build's would.
    #[test]
    fn a_scene_keeps_the_world_exactly_while_no_triangle_moves() {
        let tetra = mesh(corners(), Vec::new());
        let placed =
            |m: &Arc<Mesh>| vec![instance(m, Vec3::X), instance(m, Vec3::new(-3.0, 1.0, 2.0))];
        let first = RayScene::new(placed(&tetra));

        // The same file read again, with other normals, and other shading settings.
        let again = mesh(corners(), vec![Vec3::Y; 4]);
        let mut edited = placed(&again);
        edited[0].albedo = Some(Vec3::new(0.9, 0.1, 0.1));
        edited[1].casts_shadows = false;
        edited[1].name = "renamed".into();
        let kept = RayScene::reusing(edited.clone(), Some(first.world().clone()));
        assert!(Arc::ptr_eq(kept.world(), first.world()) && kept.kept_world());
        let fresh = RayScene::new(edited);
        // Rays at each tetrahedron's centroid, and just beside it.
        for (k, off) in [
            (0, Vec3::ZERO),
            (1, Vec3::ZERO),
            (0, Vec3::new(0.05, -0.04, 0.0)),
        ] {
            let target = fresh.instances[k]
                .transform
                .transform_point3(Vec3::splat(0.25))
                + off;
            let origin = target + Vec3::new(0.3, 0.4, 6.0);
            let d = (target - origin).normalize();
            let (a, b) = (kept.closest_hit(origin, d), fresh.closest_hit(origin, d));
            let (a, b) = (a.expect("the kept scene sees the tetrahedron"), b.unwrap());
            assert_eq!((a.t, a.instance, a.triangle), (b.t, b.instance, b.triangle));
            assert_eq!(
                a.shading_normal, b.shading_normal,
                "the new normals are read"
            );
            let before = first.closest_hit(origin, d).unwrap().shading_normal;
            assert_ne!(a.shading_normal, before, "the old normals are kept");
        }
        assert_eq!(kept.extent, fresh.extent);

        // One ulp of one coordinate, one transform, the order, or one instance fewer: rebuilt.
        let mut nudged = corners();
        nudged[3].z = f32::from_bits(1.0f32.to_bits() + 1);
        let moved_vertex = placed(&mesh(nudged, Vec::new()));
        let mut moved_object = placed(&again);
        moved_object[1].transform.translation.x += 1e-3;
        let mut reordered = placed(&again);
        reordered.swap(0, 1);
        let mut fewer = placed(&again);
        fewer.pop();
        for (what, instances, kept_meshes) in [
            ("a vertex moved", moved_vertex, 0),
            ("an object moved", moved_object, 1),
            ("the objects reordered", reordered, 1),
            ("an object removed", fewer, 1),
        ] {
            let scene = RayScene::reusing(instances, Some(first.world().clone()));
            assert!(!Arc::ptr_eq(scene.world(), first.world()), "{what}: kept");
            assert!(!scene.kept_world(), "{what}: said to be kept");
            // The mesh's own BVH is kept wherever its triangles are the same: only the top
            // level over the instances is built again.
            assert_eq!(scene.world().kept_mesh_bvhs(), kept_meshes, "{what}");
            // And it answers as a fresh build does.
            let fresh = RayScene::new(scene.instances.clone());
            for k in 0..scene.instances.len() {
                let target = scene.instances[k]
                    .transform
                    .transform_point3(Vec3::splat(0.25));
                let origin = target + Vec3::new(0.3, 0.4, 6.0);
                let d = (target - origin).normalize();
                let (a, b) = (scene.closest_hit(origin, d), fresh.closest_hit(origin, d));
                let (a, b) = (a.unwrap(), b.unwrap());
                assert_eq!((a.t, a.instance, a.triangle), (b.t, b.instance, b.triangle));
            }
        }
        // `-0` is not `0`: the transformed corners could differ in sign.
        let mut signed = corners();
        signed[0] = Vec3::new(-0.0, 0.0, 0.0);
        let scene = RayScene::reusing(
            placed(&mesh(signed, Vec::new())),
            Some(first.world().clone()),
        );
        assert!(!Arc::ptr_eq(scene.world(), first.world()));
    }
}

//! The world-space triangles of a scene's instances and their BVH: the part of a
//! [`RayScene`](super::RayScene) that takes seconds to build for millions of triangles, and
//! that depends only on each instance's mesh (its positions and triangles) and transform. It is
//! shared (`Arc`) between the scenes of one geometry, so a live reload that changes a material,
//! a flag, the camera, the lighting or the tone mapping keeps it instead of building it again.

use std::sync::Arc;
use std::time::Duration;

use glam::{Affine3A, Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use super::{Instance, PRIMITIVE_CHUNK};
use crate::import::Mesh;

/// Every instance's triangles in world space, in BVH primitive order, with their BVH.
pub struct WorldTriangles {
    /// Triangles in BVH primitive order (so traversal indexes them directly).
    pub(super) triangles: Vec<Triangle>,
    /// The world box of each run of [`PRIMITIVE_CHUNK`] triangles (NaN corners left out).
    pub(super) chunks: Vec<(Vec3, Vec3)>,
    /// For each entry of `triangles`: (instance, triangle index within its mesh).
    pub(super) owners: Vec<(u32, u32)>,
    pub(super) bvh: Option<CwBvh>,
    /// Radius of a sphere around all geometry.
    pub(super) extent: f32,
    /// What it was built from: each instance's mesh and transform, in order.
    placed: Vec<(Arc<Mesh>, Affine3A)>,
}

impl WorldTriangles {
    pub(super) fn build(instances: &[Instance]) -> WorldTriangles {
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
        WorldTriangles {
            triangles,
            chunks,
            owners,
            bvh,
            extent,
            placed: instances
                .iter()
                .map(|i| (i.mesh.clone(), i.transform))
                .collect(),
        }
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
        for (what, instances) in [
            ("a vertex moved", moved_vertex),
            ("an object moved", moved_object),
            ("the objects reordered", reordered),
            ("an object removed", fewer),
        ] {
            let scene = RayScene::reusing(instances, Some(first.world().clone()));
            assert!(!Arc::ptr_eq(scene.world(), first.world()), "{what}: kept");
            assert!(!scene.kept_world(), "{what}: said to be kept");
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

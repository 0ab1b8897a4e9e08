//! What a scene needs baked, decided from where its receivers are (issue: "model no more than a
//! scene needs"): an occluder grid whose `ρ_max` sphere touches no other object is never looked
//! up; radial shells beyond the farthest receiver are never looked up; a convex one-sided mesh
//! shadows itself only below its tangent planes, which the unshadowed irradiance `E(N)` already
//! leaves out, so it needs no self-shadow FIVs. Probe points on the receivers near an occluder
//! let `grid: Auto(..)` estimate a grid's error where it matters.

use std::sync::Arc;

use glam::{Affine3A, Vec3};

use crate::bake::GridSpec;
use crate::import::Mesh;
use crate::scene::{ObjectInstance, ResolvedScene};

/// Bounding sphere (centre, radius) of `mesh` with `shape` applied: the sphere its grid is
/// baked around.
pub fn bounding_sphere(mesh: &Mesh, shape: Vec3) -> (Vec3, f32) {
    let (lo, hi) = mesh.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p * shape), hi.max(p * shape)),
    );
    let center = (lo + hi) * 0.5;
    let radius = mesh
        .positions
        .iter()
        .map(|p| (*p * shape).distance(center))
        .fold(0.0f32, f32::max)
        .max(1e-6);
    (center, radius)
}

/// Every vertex on or behind the plane of every triangle (to 1e-4 of the bounding radius).
/// Early exit: a non-convex mesh is usually found out within a few triangles.
pub fn is_convex(mesh: &Mesh) -> bool {
    let (_, radius) = bounding_sphere(mesh, Vec3::ONE);
    let tolerance = 1e-4 * radius;
    mesh.triangles.iter().all(|t| {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let n = (b - a).cross(c - a);
        let len = n.length();
        if len <= 0.0 {
            return true;
        }
        let n = n / len;
        mesh.positions.iter().all(|p| (*p - a).dot(n) <= tolerance)
    })
}

/// Which objects the scene's camera sees (a ray through each pixel centre, as the renderers
/// sample): an object it never sees needs no self-shadow data for that view. `geometry` is the
/// scene's ray caster where the caller has built it already (a prepared scene has): building
/// one is most of the cost (2 s for the frame bench's 60 objects).
pub fn seen_by_camera(
    scene: &ResolvedScene,
    meshes: &[Arc<Mesh>],
    geometry: Option<&crate::raycast::RayScene>,
) -> Vec<bool> {
    use rayon::prelude::*;
    let built;
    let geometry = match geometry {
        Some(g) => g,
        None => {
            built = crate::raycast::RayScene::new(crate::raycast::scene_instances(scene, meshes));
            &built
        }
    };
    let c = &scene.desc.camera;
    let camera = crate::render::Camera::from_desc(c, c.width as usize, c.height as usize);
    let rows: Vec<Vec<usize>> = (0..camera.height)
        .into_par_iter()
        .map(|y| {
            let mut hit: Vec<usize> = (0..camera.width)
                .filter_map(|x| {
                    let d = camera.ray_direction(x as f32 + 0.5, y as f32 + 0.5);
                    geometry.closest_hit(camera.origin, d).map(|h| h.instance)
                })
                .collect();
            hit.sort_unstable();
            hit.dedup();
            hit
        })
        .collect();
    let mut seen = vec![false; scene.objects.len()];
    for k in rows.into_iter().flatten() {
        seen[k] = true;
    }
    seen
}

/// A receiver point near an occluder, in the occluder's grid frame (shape applied, relative to
/// the mesh origin), with the receiver's normal there in the same frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    pub point: Vec3,
    pub normal: Vec3,
}

/// Where the receivers of one occluder grid (a mesh under one shape, shared by its instances) are.
#[derive(Debug, Clone, PartialEq)]
pub struct Receivers {
    /// Farthest receiver distance from the grid's centre in bounding radii, at most `ρ_max`'s
    /// factor; `None` when no other object comes within `ρ_max` of any instance.
    pub reach: Option<f32>,
    pub probes: Vec<Probe>,
}

/// The scene's objects posed at each of its sampled times ([`ResolvedScene::sampled_times`]),
/// with their bounds then ([`posed_bounds`]).
pub fn sampled_poses(
    scene: &ResolvedScene,
    meshes: &[Arc<Mesh>],
) -> Vec<(ResolvedScene, Vec<(Vec3, Vec3)>)> {
    (scene.sampled_times().into_iter())
        .map(|t| {
            let pose = scene.objects_at(t);
            let bounds = posed_bounds(&pose, meshes, t);
            (pose, bounds)
        })
        .collect()
}

/// World-space bounds of every object (its mesh's vertices, transformed).
pub fn object_bounds(scene: &ResolvedScene, meshes: &[Arc<Mesh>]) -> Vec<(Vec3, Vec3)> {
    (scene.objects.iter())
        .map(|o| world_bounds_of(&meshes[o.mesh].positions, o))
        .collect()
}

/// [`object_bounds`] of `scene` posed at `t`, a deforming object's shape posed then too.
pub fn posed_bounds(scene: &ResolvedScene, meshes: &[Arc<Mesh>], t: f64) -> Vec<(Vec3, Vec3)> {
    (scene.objects.iter())
        .map(|o| match &o.deform {
            Some(d) => world_bounds_of(&d.pose(t).positions, o),
            None => world_bounds_of(&meshes[o.mesh].positions, o),
        })
        .collect()
}

fn world_bounds_of(positions: &[Vec3], o: &ObjectInstance) -> (Vec3, Vec3) {
    positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| {
            let w = o.transform.transform_point3(p);
            (lo.min(w), hi.max(w))
        },
    )
}

/// World centre and radius of instance `o`'s grid sphere.
fn world_sphere(o: &ObjectInstance, center: Vec3, radius: f32, shape: Vec3) -> (Vec3, f32) {
    let uniform = o.scale.abs().max_element();
    (
        o.transform.transform_point3(center / shape),
        radius * uniform,
    )
}

/// The receivers of the grid of `mesh` under `shape` (its instances are the objects using that
/// mesh and shape), with up to `probe_count` probe points spread over them by area (0: only
/// the reach, from the objects' bounds, without touching their triangles).
pub fn receivers(
    scene: &ResolvedScene,
    meshes: &[Arc<Mesh>],
    bounds: &[(Vec3, Vec3)],
    mesh: usize,
    shape: Vec3,
    probe_count: usize,
) -> Receivers {
    let (center, radius) = bounding_sphere(&meshes[mesh], shape);
    let rho_max = GridSpec::RHO_MAX_FACTOR;
    let mut reach: Option<f32> = None;
    // (instance, receiver object, triangle) candidates for probes, with their area.
    let mut candidates: Vec<(usize, usize, usize, f32)> = Vec::new();
    for (k, o) in scene.objects.iter().enumerate() {
        if o.mesh != mesh || crate::assets::shape_of(o.scale) != shape || !o.casts_by_grid() {
            continue;
        }
        let (c, r) = world_sphere(o, center, radius, shape);
        let limit = rho_max * r;
        for (j, (lo, hi)) in bounds.iter().enumerate() {
            if j == k {
                continue;
            }
            let near = c.clamp(*lo, *hi).distance(c);
            if near > limit {
                continue;
            }
            let far = (0..8)
                .map(|b| {
                    let corner = Vec3::new(
                        if b & 1 == 0 { lo.x } else { hi.x },
                        if b & 2 == 0 { lo.y } else { hi.y },
                        if b & 4 == 0 { lo.z } else { hi.z },
                    );
                    corner.distance(c)
                })
                .fold(0.0f32, f32::max)
                .min(limit);
            reach = Some(reach.unwrap_or(0.0).max(far / r));
            // Probes (only `Auto` asks) are the one thing that needs the receivers' triangles.
            if probe_count == 0 {
                continue;
            }
            let other = &scene.objects[j];
            for (t, tri) in meshes[other.mesh].triangles.iter().enumerate() {
                let [a, b, cc] = tri.map(|i| {
                    other
                        .transform
                        .transform_point3(meshes[other.mesh].positions[i as usize])
                });
                let (tlo, thi) = (a.min(b).min(cc), a.max(b).max(cc));
                if c.clamp(tlo, thi).distance(c) <= limit {
                    candidates.push((k, j, t, 0.5 * (b - a).cross(cc - a).length()));
                }
            }
        }
    }
    let probes = spread_probes(
        scene,
        meshes,
        &candidates,
        center,
        radius,
        shape,
        probe_count,
    );
    Receivers { reach, probes }
}

/// Up to `count` points spread over the candidate triangles by area (a golden-ratio sequence:
/// deterministic, so the same scene gets the same probes), kept when within `ρ_max` of the
/// instance's grid centre and mapped into the grid frame.
fn spread_probes(
    scene: &ResolvedScene,
    meshes: &[Arc<Mesh>],
    candidates: &[(usize, usize, usize, f32)],
    center: Vec3,
    radius: f32,
    shape: Vec3,
    count: usize,
) -> Vec<Probe> {
    let total: f32 = candidates.iter().map(|c| c.3).sum();
    if total <= 0.0 || count == 0 {
        return Vec::new();
    }
    let mut cumulative = Vec::with_capacity(candidates.len());
    let mut acc = 0.0;
    for c in candidates {
        acc += c.3 / total;
        cumulative.push(acc);
    }
    const G1: f32 = 0.618_034;
    const G2: f32 = 0.754_877_7;
    const G3: f32 = 0.569_840_3;
    let mut probes = Vec::new();
    // Points outside the sphere are rejected: try a bounded number of times.
    for s in 0..count * 16 {
        if probes.len() == count {
            break;
        }
        let s = s as f32 + 0.5;
        let pick = (s * G1).fract();
        let idx = cumulative
            .partition_point(|&c| c < pick)
            .min(candidates.len() - 1);
        let (k, j, t, _) = candidates[idx];
        let (mut u, mut v) = ((s * G2).fract(), (s * G3).fract());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let other = &scene.objects[j];
        let m = &meshes[other.mesh];
        let [a, b, c] =
            m.triangles[t].map(|i| other.transform.transform_point3(m.positions[i as usize]));
        let p = a + (b - a) * u + (c - a) * v;
        let o = &scene.objects[k];
        let (wc, wr) = world_sphere(o, center, radius, shape);
        if p.distance(wc) > GridSpec::RHO_MAX_FACTOR * wr {
            continue;
        }
        let mut n = (b - a).cross(c - a).normalize_or_zero();
        // A receiver is lit on the side that faces the occluder.
        if n.dot(wc - p) < 0.0 && other.two_sided {
            n = -n;
        }
        let (_, rotation, translation) = o.transform.to_scale_rotation_translation();
        let inverse = Affine3A::from_rotation_translation(rotation, translation).inverse();
        let uniform = o.scale.abs().max_element();
        probes.push(Probe {
            point: inverse.transform_point3(p) / uniform,
            normal: (rotation.inverse() * n).normalize_or_zero(),
        });
    }
    probes
}

/// `spec` without the radial shells past `reach` (in bounding radii), keeping one beyond the
/// farthest receiver so the fade over the last interval (see `shading::grid_lookup`) never
/// touches one. Sample positions are those of `spec`; only the outer shells go.
pub fn truncated(spec: GridSpec, reach: f32) -> GridSpec {
    let n = spec.size.rho as usize;
    let first_beyond = (0..n).find(|&k| spec.rho(k, 1.0) >= reach).unwrap_or(n - 1);
    let keep = (first_beyond + 2).clamp(2, n);
    if keep == n {
        return spec;
    }
    let mut out = spec;
    out.size.rho = keep as u32;
    out.rho_max_factor = spec.rho(keep - 1, 1.0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{GridSize, RadialSpacing};

    #[test]
    fn truncation_keeps_sample_positions() {
        for spacing in [
            RadialSpacing::Linear,
            RadialSpacing::Geometric,
            RadialSpacing::InverseDistance,
        ] {
            let spec = GridSpec::new(GridSize::DEFAULT, spacing);
            // Inverse-distance spacing packs its shells near ρ_min: a nearer reach cuts some.
            let reach = if spacing == RadialSpacing::InverseDistance {
                1.0
            } else {
                3.0
            };
            let t = truncated(spec, reach);
            assert!(t.size.rho < spec.size.rho, "{spacing:?}");
            for k in 0..t.size.rho as usize {
                let (a, b) = (t.rho(k, 1.0), spec.rho(k, 1.0));
                assert!(
                    (a - b).abs() < 1e-4 * b,
                    "{spacing:?} shell {k}: {a} vs {b}"
                );
            }
            // One shell beyond the reach at least, and the reach inside the last interval's start.
            assert!(t.rho(t.size.rho as usize - 2, 1.0) >= reach || t.size.rho == 2);
            assert_eq!(truncated(spec, 8.0), spec);
        }
    }
}

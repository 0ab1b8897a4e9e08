//! Bundle tracing against one-ray-at-a-time casting through `obvhs`'s CWBVH, and its SIMD kernels
//! against the scalar ones.

use std::sync::Arc;

use glam::{Affine3A, Vec3};
use obvhs::triangle::Triangle;

use super::{BundleTracer, Directions, Scratch};
use crate::import::{read_mesh, Mesh};
use crate::raycast::{Instance, RayScene};

fn bunny() -> Arc<Mesh> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes/bunny.obj");
    Arc::new(read_mesh(&path).expect("bunny"))
}

fn triangles(mesh: &Mesh) -> Vec<Triangle> {
    mesh.triangles
        .iter()
        .map(|&[a, b, c]| Triangle {
            v0: mesh.positions[a as usize].into(),
            v1: mesh.positions[b as usize].into(),
            v2: mesh.positions[c as usize].into(),
        })
        .collect()
}

/// A golden-angle spiral over the sphere, plus the six axis directions (whose zero components
/// the box test must survive).
fn directions(n: usize) -> Vec<Vec3> {
    let mut dirs: Vec<Vec3> = (0..n)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f32 + 0.5) / n as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let a = 2.399_963 * k as f32;
            Vec3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect();
    dirs.extend([Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]);
    dirs
}

/// Points around the bunny: inside its bounding sphere, outside it, and just off its surface.
fn origins(mesh: &Mesh) -> Vec<Vec3> {
    let (lo, hi) = mesh.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let (center, size) = ((lo + hi) * 0.5, hi - lo);
    let mut points: Vec<Vec3> = (0..40)
        .map(|k| {
            let t = k as f32 / 40.0;
            let d = Vec3::new((t * 17.0).sin(), (t * 11.0).cos(), (t * 7.0).sin());
            center + d * size * (0.3 + 1.2 * t)
        })
        .collect();
    let step = mesh.positions.len() / 20;
    points.extend((0..20).map(|k| {
        let v = k * step;
        mesh.positions[v] + mesh.normals[v] * 1e-3 * size.length()
    }));
    points
}

#[test]
fn bundles_agree_with_single_rays() {
    let mesh = bunny();
    let tris = triangles(&mesh);
    let tracer = BundleTracer::new(&tris);
    let scene = RayScene::new(vec![Instance {
        name: "bunny".into(),
        mesh: mesh.clone(),
        transform: Affine3A::IDENTITY,
        albedo: Some(Vec3::ONE),
        two_sided: false,
        casts_shadows: true,
        self_shadows: true,
        ground: false,
        deforms: false,
    }]);
    let (dirs, _) = Directions::new(&directions(1536));
    let all: Vec<u32> = (0..dirs.len() as u32).collect();
    let eps = 1e-4 * scene.extent;
    let mut scratch = Scratch::default();
    let (mut rays, mut differ, mut blocked) = (0, 0, 0);
    for x in origins(&mesh) {
        let hit = tracer
            .trace(x, eps, &dirs, &all, &[], &mut scratch)
            .to_vec();
        for (k, &bundle) in hit.iter().enumerate() {
            let d = dirs.get(k);
            let single = scene.blocked(x + d * eps, d);
            rays += 1;
            blocked += single as usize;
            differ += (single != (bundle != 0)) as usize;
        }
    }
    // Both tests count a ray through an edge as a hit, but round differently: a grazing ray may
    // go either way. Far fewer than one in 10⁴ do.
    assert!(blocked > rays / 10, "the test points see the bunny");
    assert!(
        differ * 10_000 < rays,
        "{differ} of {rays} rays differ between bundle and single-ray casting"
    );
}

#[test]
fn simd_and_scalar_kernels_give_identical_results() {
    let mesh = bunny();
    let tris = triangles(&mesh);
    let simd = BundleTracer::new(&tris);
    if !simd.uses_simd() {
        // Every machine the project is tested on has AVX2; elsewhere there is nothing to
        // compare, and passing would claim a check that did not run.
        assert!(
            std::env::var_os("FIV_ALLOW_NO_AVX2").is_some(),
            "this CPU has no AVX2, so the SIMD kernels cannot be checked (FIV_ALLOW_NO_AVX2=1 \
             accepts that)"
        );
        eprintln!("SKIPPED: no AVX2 (FIV_ALLOW_NO_AVX2 set)");
        return;
    }
    let scalar = BundleTracer::new(&tris).with_simd(false);
    let (dirs, _) = Directions::new(&directions(2048));
    let all: Vec<u32> = (0..dirs.len() as u32).collect();
    let mut scratch = Scratch::default();
    // Odd-sized bundles exercise the partial last vector.
    let some: Vec<u32> = (0..dirs.len() as u32)
        .filter(|k| k % 3 != 1)
        .take(1001)
        .collect();
    let near = &tris[..64];
    for x in origins(&mesh) {
        for (rays, first) in [(&all, &[][..]), (&some, near)] {
            let a = simd
                .trace(x, 1e-5, &dirs, rays, first, &mut scratch)
                .to_vec();
            let b = scalar
                .trace(x, 1e-5, &dirs, rays, first, &mut scratch)
                .to_vec();
            assert_eq!(a, b, "SIMD and scalar kernels differ at {x}");
        }
    }
}

#[test]
fn likely_blockers_tried_first_change_nothing() {
    let mesh = bunny();
    let tris = triangles(&mesh);
    let tracer = BundleTracer::new(&tris);
    let (dirs, _) = Directions::new(&directions(1024));
    let all: Vec<u32> = (0..dirs.len() as u32).collect();
    let mut scratch = Scratch::default();
    for x in origins(&mesh) {
        let plain = tracer
            .trace(x, 1e-5, &dirs, &all, &[], &mut scratch)
            .to_vec();
        let primed = tracer
            .trace(x, 1e-5, &dirs, &all, &tris[100..400], &mut scratch)
            .to_vec();
        let same = plain
            .iter()
            .zip(&primed)
            .all(|(a, b)| (*a != 0) == (*b != 0));
        assert!(
            same,
            "priming with likely blockers changed the result at {x}"
        );
    }
}

#[test]
fn only_the_rays_asked_about_are_traced() {
    let mesh = bunny();
    let tracer = BundleTracer::new(&triangles(&mesh));
    let (dirs, _) = Directions::new(&directions(512));
    let mut scratch = Scratch::default();
    let x = origins(&mesh)[45];
    let all: Vec<u32> = (0..dirs.len() as u32).collect();
    let full = tracer
        .trace(x, 1e-5, &dirs, &all, &[], &mut scratch)
        .to_vec();
    let even: Vec<u32> = all.iter().copied().filter(|k| k % 2 == 0).collect();
    let half = tracer
        .trace(x, 1e-5, &dirs, &even, &[], &mut scratch)
        .to_vec();
    for k in 0..dirs.len() {
        let expected = if k % 2 == 0 { full[k] != 0 } else { false };
        assert_eq!(half[k] != 0, expected, "direction {k}");
    }
    assert!(full.iter().any(|&h| h != 0) && full.contains(&0));
}

#[test]
fn an_empty_mesh_blocks_nothing() {
    let tracer = BundleTracer::new(&[]);
    let (dirs, _) = Directions::new(&directions(64));
    let all: Vec<u32> = (0..dirs.len() as u32).collect();
    let mut scratch = Scratch::default();
    let hit = tracer.trace(Vec3::ZERO, 1e-5, &dirs, &all, &[], &mut scratch);
    assert!(hit.iter().all(|&h| h == 0));
}

#[test]
fn cone_queries_find_exactly_the_directions_inside() {
    let raw = directions(3000);
    let (dirs, order) = Directions::new(&raw);
    // The reordering is a permutation that keeps every direction.
    let mut seen = order.clone();
    seen.sort_unstable();
    assert_eq!(seen, (0..raw.len()).collect::<Vec<_>>());
    for (k, &from) in order.iter().enumerate() {
        assert_eq!(dirs.get(k), raw[from]);
    }
    for (axis, cos_alpha) in [
        (Vec3::new(0.3, 0.9, -0.2).normalize(), 0.95),
        (Vec3::X, 0.5),
        (Vec3::new(-1.0, -1.0, 1.0).normalize(), 0.0),
        (Vec3::new(0.0, 0.0, -1.0), 0.999),
    ] {
        let mut found = Vec::new();
        dirs.in_cone(axis, cos_alpha, &mut found);
        let expected: Vec<u32> = (0..dirs.len())
            .filter(|&k| dirs.get(k).dot(axis) >= cos_alpha)
            .map(|k| k as u32)
            .collect();
        assert_eq!(found, expected, "cone {axis} cos {cos_alpha}");
    }
}

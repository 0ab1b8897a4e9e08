//! Accuracy that holds on shapes nobody tuned for (docs/accuracy.md): cells of the accuracy
//! matrix with bounds, the region classification, and the analytic cases behind the fixes —
//! an open two-sided surface seen from behind is lit, not black.

mod common;

use common::*;
use fiv::pipeline::{prepare, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::gpu::GpuFivRenderer;
use fiv::study::accuracy::{
    classify, matrix_scene, measure, FrameAccuracy, Region, MATRIX_MAPS, MATRIX_MESHES,
};
use glam::Vec3;

/// One matrix cell at 64×48 (CPU twin against the ground truth).
fn cell(mesh: &str, map: &str) -> FrameAccuracy {
    let root = repo();
    let mesh = MATRIX_MESHES.iter().find(|m| m.name == mesh).unwrap();
    let map = MATRIX_MAPS.iter().find(|m| m.name == map).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "cell.ron",
        &matrix_scene(&root, mesh, map, "\"64x33x30\"", 64, 48),
    );
    let (p, assets) = prepared(&path, cache.path());
    let camera = p.camera(SizeOverride::default()).unwrap();
    let (gt, _) = p.render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {});
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let (img, _) = p.fiv_renderer(&fa).render(&camera, &|_| {});
    let regions = classify(&p.geometry, &camera);
    let a = measure(&gt, &img, &regions, &p.scene.desc.tonemap).unwrap();
    eprintln!("{} × {}: {a:?}", mesh.name, map.name);
    a
}

#[test]
fn matrix_cells_hold_their_bounds() {
    // Bounds: about 1.3× what these cells measure at 64×48 (docs/accuracy.md has the matrix).
    // The coarse table under an overcast sky was 0.091 before self-shadowed meshes were refined.
    let table = cell("table", "overcast");
    assert!(table.geometry_nrmse <= 0.045, "{}", table.geometry_nrmse);
    // The assembly's open, two-sided parts: 15 % of its pixels clamped to black before backs
    // got their own self-shadow FIVs.
    let assembly = cell("assembly", "overcast");
    assert!(assembly.zero_clamped <= 0.06, "{}", assembly.zero_clamped);
    assert!(
        assembly.geometry_nrmse <= 0.085,
        "{}",
        assembly.geometry_nrmse
    );
    let bunny = cell("bunny", "kerner");
    assert!(bunny.geometry_nrmse <= 0.02, "{}", bunny.geometry_nrmse);
    assert_eq!(bunny.zero_clamped, 0.0);
    // Where the error sits adds up.
    for a in [&table, &assembly, &bunny] {
        let total = a.occluder.share + a.contact.share + a.ground.share;
        assert!((total - 1.0).abs() < 1e-9, "{total}");
    }
}

#[test]
fn identical_frames_measure_zero_and_regions_follow_the_geometry() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let scene = sphere_scene(
        dir.path(),
        "uniform",
        r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.5, 0)),"#,
        "",
    );
    let (p, _) = prepared(&scene, cache.path());
    let camera = p.camera(SizeOverride::default()).unwrap();
    let regions = classify(&p.geometry, &camera);
    // The sphere rests on the plane: all three kinds of surface are in view, and contact pixels
    // lie within half a radius of the sphere.
    for r in [
        Region::Occluder,
        Region::Contact,
        Region::Ground,
        Region::Sky,
    ] {
        assert!(regions.contains(&r), "no {r:?} pixel");
    }
    for (i, r) in regions.iter().enumerate() {
        let d = camera.ray_direction(
            (i % camera.width) as f32 + 0.5,
            (i / camera.width) as f32 + 0.5,
        );
        let hit = p.geometry.closest_hit(camera.origin, d);
        if *r == Region::Contact {
            let q = hit.unwrap().position;
            // Radius 0.5 (bounding radius of the icosphere ≈ 0.5): within 0.25 of its surface.
            assert!((q - Vec3::new(0.0, 0.5, 0.0)).length() - 0.5 <= 0.25 + 1e-3);
        }
    }
    let (gt, _) = p.render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {});
    let a = measure(&gt, &gt, &regions, &p.scene.desc.tonemap).unwrap();
    assert_eq!((a.nrmse, a.geometry_nrmse, a.zero_clamped), (0.0, 0.0, 0.0));
    assert_eq!(a.flip_mean, 0.0);
    // A black test image: every lit geometry pixel counts as clamped.
    let mut black = gt.clone();
    black.pixels.iter_mut().for_each(|p| *p = Vec3::ZERO);
    let b = measure(&gt, &black, &regions, &p.scene.desc.tonemap).unwrap();
    assert!(b.zero_clamped > 0.9, "{}", b.zero_clamped);
}

/// A single open, two-sided, self-shadowing quad under a uniform white sky, seen from behind:
/// nothing blocks the back's hemisphere, so E = π and the radiance equals the albedo. Before
/// backs had their own self-shadow FIVs, the front's FIV dotted with −N clamped it to black.
#[test]
fn an_open_two_sided_surface_seen_from_behind_is_lit() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "fin.obj",
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n",
    );
    write_latlong_exr(&dir.path().join("sky.exr"), 32, 16, |_, _| Vec3::ONE);
    let scene = write(
        dir.path(),
        "scene.ron",
        r#"(version: 1,
            camera: (origin: (0.3, 0.2, -2), target: (0, 0, 0), fov: 40, width: 24, height: 24),
            environment: (path: "sky.exr", cube_size: 16),
            objects: [(mesh: "fin.obj", two_sided: true, albedo: (0.5, 0.5, 0.5))],
            fiv: (bake_only_needed: false))"#,
    );
    let p = prepare(fiv::scene::load_scene(&scene).unwrap(), None).unwrap();
    let assets = fiv::assets::AssetCache::open(cache.path()).unwrap();
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let fivs = fa.self_fivs[0].as_ref().expect("self-shadow FIVs");
    assert_eq!(
        fivs.len(),
        2 * p.meshes[0].positions.len(),
        "front and back"
    );
    let camera = p.camera(SizeOverride::default()).unwrap();
    let cpu_renderer = p.fiv_renderer(&fa);
    let (cpu, _) = cpu_renderer.render(&camera, &|_| {});
    let mut images = vec![("CPU twin", cpu)];
    if let Some(ctx) = gpu() {
        let mut gpu = GpuFivRenderer::new(&ctx, &cpu_renderer).unwrap();
        images.push(("GPU", gpu.render(&camera).unwrap().0));
    }
    let centre = 12 * 24 + 12;
    for (path, image) in images {
        let v = image.pixels[centre];
        // The irradiance cube of a uniform sky is π to within its discretisation (< 1 %).
        assert!(
            (v - Vec3::splat(0.5)).abs().max_element() < 0.01,
            "{path}: {v}"
        );
    }
}

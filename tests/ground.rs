//! The ground blocks the sky below it (env::horizon, env::ground): analytic cases under a
//! uniform sky, a sphere resting on the plane against the ground truth, a self-shadowed object
//! on the ground with no pixel clamped, and a sun below the horizon.

mod common;

use std::path::{Path, PathBuf};

use common::{copy_mesh, prepared, write, write_latlong_exr};
use fiv::env::horizon::uniform_sky_irradiance;
use fiv::pipeline::{PreparedScene, SizeOverride};
use fiv::render::cpu::{GroundTruth, GroundTruthOptions};
use glam::Vec3;

/// A scene folder: the sphere at `height` (radius 0.5) over a plane of half-width `plane`, under
/// `sky.exr` written by `map`, the plane written with `floor` (its flags).
fn scene(
    dir: &Path,
    plane: f32,
    height: f32,
    floor: &str,
    map: impl Fn(Vec3) -> Vec3 + Sync,
) -> PathBuf {
    copy_mesh(dir, "sphere.obj");
    copy_mesh(dir, "plane.obj");
    std::fs::create_dir_all(dir.join("envmaps")).unwrap();
    let (w, h) = (128, 64);
    write_latlong_exr(&dir.join("envmaps/sky.exr"), w, h, |i, j| {
        let u = (i as f32 + 0.5) / w as f32;
        let v = (j as f32 + 0.5) / h as f32;
        map(fiv::env::latlong_to_direction(u, v))
    });
    write(
        dir,
        "scene.ron",
        &format!(
            r#"(version: 1,
                camera: (origin: (0, 2.2, 3.2), target: (0, 0.4, 0), fov: 50, width: 64, height: 48),
                environment: (path: "envmaps/sky.exr", cube_size: 32),
                fiv: (grid: "32x17x15"),
                objects: [
                  (mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, {height}, 0), self_shadows: false),
                  (mesh: "meshes/plane.obj", scale: {plane}, self_shadows: false{floor})])"#
        ),
    )
}

/// Points all over the sphere (centre `c`, radius 0.5) with their outward normals, found by
/// rays from outside it: (hit, normal).
fn sphere_points(p: &PreparedScene, c: Vec3) -> Vec<(fiv::raycast::SurfaceHit, Vec3)> {
    (0..60)
        .filter_map(|k| {
            let y = 1.0 - 2.0 * (k as f32 + 0.5) / 60.0;
            let phi = k as f32 * 2.399_963;
            let r = (1.0 - y * y).sqrt();
            let n = Vec3::new(r * phi.cos(), y, r * phi.sin());
            let from = c + n * 0.6;
            let hit = p.geometry.closest_hit(from, -n)?;
            (hit.instance == 0).then_some((hit, hit.shading_normal))
        })
        .collect()
}

/// The ground truth's irradiance at each of `points` (it traces the plane, under the uncut map).
fn gt_irradiance(p: &PreparedScene, points: &[(fiv::raycast::SurfaceHit, Vec3)]) -> Vec<Vec3> {
    let env = p.env.traced();
    let gt = GroundTruth::new(&p.geometry, &env);
    (points.iter())
        .map(|(hit, n)| gt.irradiance(hit.position + *n * 1e-4, *n, hit.instance).0)
        .collect()
}

/// A point at height h over a plane a thousand times wider, under a uniform sky of radiance 1:
/// the FIV path gives `π (1 + n_y) / 2`, the upper half-space's integral, for every normal
/// (to the 6×32² cube's discretisation, 0.6 % of π measured), and so does the ground truth,
/// which traces the plane; the sphere's underside (n_y → −1) is dark.
#[test]
fn a_point_above_a_wide_plane_sees_the_upper_half_space() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = scene(dir.path(), 1000.0, 2.0, "", |_| Vec3::ONE);
    let (p, assets) = prepared(&path, cache.path());
    assert_eq!(p.scene.ground(), Some(1), "the plane is the ground");
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let r = p.fiv_renderer(&fa);
    let points = sphere_points(&p, Vec3::new(0.0, 2.0, 0.0));
    assert!(points.len() > 50);
    let (mut worst_fiv, mut worst_gt) = (0.0f32, 0.0f32);
    for ((hit, n), gt) in points.iter().zip(gt_irradiance(&p, &points)) {
        let want = uniform_sky_irradiance(*n);
        let fiv = r.irradiance(hit, *n).x;
        let gt = gt.x;
        worst_fiv = worst_fiv.max((fiv - want).abs() / std::f32::consts::PI);
        worst_gt = worst_gt.max((gt - want).abs() / std::f32::consts::PI);
        assert!(
            n.y > -0.95 || fiv < 0.05 * std::f32::consts::PI,
            "underside n = {n}: {fiv}"
        );
    }
    assert!(worst_fiv < 0.015, "FIV off π(1+n_y)/2 by {worst_fiv} π");
    assert!(
        worst_gt < 0.015,
        "ground truth off π(1+n_y)/2 by {worst_gt} π"
    );
}

/// The plane of a scene writing `casts_shadows: false` is no ground: the sky below it lights
/// the sphere's underside (the non-physical setting, kept for scenes that want it).
#[test]
fn a_plane_that_casts_no_shadow_is_no_ground() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = scene(dir.path(), 1000.0, 2.0, ", casts_shadows: false", |_| {
        Vec3::ONE
    });
    let (p, assets) = prepared(&path, cache.path());
    assert_eq!(p.scene.ground(), None);
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let r = p.fiv_renderer(&fa);
    for (hit, n) in sphere_points(&p, Vec3::new(0.0, 2.0, 0.0)) {
        let e = r.irradiance(&hit, n).x;
        assert!(
            (e - std::f32::consts::PI).abs() < 0.02 * std::f32::consts::PI,
            "{n}: {e}"
        );
    }
}

/// A plane only three times the sphere's height across: past its edge a receiver sees the sky
/// below the horizon, as the ground truth (tracing the plane) says. The band the FIV path adds
/// back (env::ground) brings it within 3 % of π of the ground truth at every point (2.3 %
/// measured: 16 sectors and the cube's texels across the horizon), where the map cut at the
/// horizon alone is off by more than twice that.
#[test]
fn a_finite_ground_lets_the_sky_past_its_edge() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    // A sky brighter below the horizon, so the band matters.
    let path = scene(dir.path(), 1.5, 1.2, "", |d| {
        Vec3::splat(if d.y < 0.0 { 2.0 } else { 1.0 })
    });
    let (mut p, assets) = prepared(&path, cache.path());
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let points = sphere_points(&p, Vec3::new(0.0, 1.2, 0.0));
    let truth = gt_irradiance(&p, &points);
    let errors = |p: &PreparedScene| {
        let r = p.fiv_renderer(&fa);
        (points.iter().zip(&truth))
            .map(|((hit, n), gt)| (r.irradiance(hit, *n).x - gt.x).abs() / std::f32::consts::PI)
            .fold(0.0f32, f32::max)
    };
    let with_band = errors(&p);
    assert!(p.env.ground.is_some());
    p.env.ground = None;
    let cut_only = errors(&p);
    assert!(with_band < 0.03, "with the band: worst {with_band} π");
    assert!(
        cut_only > 2.0 * with_band,
        "cut only {cut_only} π, with the band {with_band} π"
    );
}

/// The bunny on the ground under the Kerner map, self-shadowed: the ground's half-space and the
/// bunny's self-shadow FIVs block much of the same sky near the floor, each once. No geometry
/// pixel clamps to black where the ground truth is lit, fewer than 0.5 % of them are darker than
/// the ground truth by 5 % of the geometry range, and none by 20 %.
#[test]
fn the_ground_and_a_self_shadow_block_each_direction_once() {
    let cache = tempfile::tempdir().unwrap();
    let path = common::scenes().join("bunny.ron");
    let assets = fiv::assets::AssetCache::open(cache.path()).unwrap();
    let mut resolved = fiv::scene::load_scene(&path).unwrap();
    resolved.desc.camera.width = 96;
    resolved.desc.camera.height = 96;
    resolved.desc.fiv.grid =
        fiv::scene::GridChoice::Fixed(fiv::scene::GridSize::parse("32x17x15").unwrap());
    let p = fiv::pipeline::prepare(resolved, Some(&assets)).unwrap();
    assert_eq!(p.scene.ground(), Some(1));
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let cam = p.camera(SizeOverride::default()).unwrap();
    let (fiv, _) = p.fiv_renderer(&fa).render(&cam, &|_| {});
    let (gt, _) = p.render_ground_truth(&cam, GroundTruthOptions::default(), &|_| {});
    let regions = fiv::study::accuracy::classify(&p.geometry, &cam, p.scene.ground());
    let a = fiv::study::accuracy::measure(&gt, &fiv, &regions, &p.scene.desc.tonemap).unwrap();
    assert_eq!(a.zero_clamped, 0.0, "clamped to black: {}", a.zero_clamped);
    let seen = || {
        (gt.pixels.iter().zip(&fiv.pixels).zip(&regions))
            .filter(|(_, r)| **r != fiv::study::accuracy::Region::Sky)
    };
    let range = seen()
        .map(|((g, _), _)| g.max_element())
        .fold(0.0f32, f32::max);
    let below: Vec<f32> = seen()
        .map(|((g, f), _)| (*g - *f).max_element() / range)
        .collect();
    let dark = below.iter().filter(|&&d| d > 0.05).count() as f32 / below.len() as f32;
    let darkest = below.iter().copied().fold(0.0f32, f32::max);
    eprintln!("darker than the ground truth by 5 % of the range: {dark}; at most {darkest}");
    assert!(
        dark < 0.005,
        "{} % of the pixels darker by 5 % of the range",
        100.0 * dark
    );
    assert!(darkest < 0.2, "a pixel darker by {darkest} of the range");
    assert!(
        a.geometry_nrmse < 0.02,
        "geometry-only NRMSE {}",
        a.geometry_nrmse
    );
}

/// A sun 20° below the horizon, over a ground wide enough that no ray from the sphere passes its
/// edge at that depression: its light reaches nothing, on either path, and the split-off lights
/// of the cut map hold no sun.
#[test]
fn a_sun_below_the_horizon_is_blocked() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let sun = Vec3::new(0.0, -20f32.to_radians().sin(), 20f32.to_radians().cos());
    let path = scene(dir.path(), 100.0, 1.0, "", |d| {
        Vec3::splat(if d.dot(sun) > 5f32.to_radians().cos() {
            2000.0
        } else {
            0.2
        })
    });
    let (p, assets) = prepared(&path, cache.path());
    assert!(
        p.env.lights.is_empty(),
        "lights split off the cut map: {:?}",
        p.env.lights
    );
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let r = p.fiv_renderer(&fa);
    let points = sphere_points(&p, Vec3::new(0.0, 1.0, 0.0));
    for ((hit, n), gt) in points.iter().zip(gt_irradiance(&p, &points)) {
        let (fiv, gt) = (r.irradiance(hit, *n).x, gt.x);
        // The sky alone gives at most 0.2 π; the sun, seen, would give up to 2000 × 0.024 sr.
        assert!(fiv <= 0.2 * std::f32::consts::PI * 1.02, "{n}: FIV {fiv}");
        assert!(
            gt <= 0.2 * std::f32::consts::PI * 1.02,
            "{n}: ground truth {gt}"
        );
    }
}

/// A sphere resting on a plane six radii across, under a sky half as bright below the horizon:
/// its underside is as dark as the ground truth says (the plane blocks what lies below it and
/// lets past its edge what it does not), within 3 % of π at every point, on the CPU twin.
#[test]
fn a_sphere_resting_on_the_ground_is_dark_beneath() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = scene(dir.path(), 3.0, 0.5, "", |d| {
        Vec3::splat(if d.y < 0.0 { 0.5 } else { 1.0 })
    });
    let (p, assets) = prepared(&path, cache.path());
    assert_eq!(p.scene.ground(), Some(1));
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let r = p.fiv_renderer(&fa);
    let points = sphere_points(&p, Vec3::new(0.0, 0.5, 0.0));
    let mut underside = 0;
    for ((hit, n), gt) in points.iter().zip(gt_irradiance(&p, &points)) {
        let fiv = r.irradiance(hit, *n).x;
        let off = (fiv - gt.x).abs() / std::f32::consts::PI;
        assert!(off < 0.03, "n = {n}: FIV {fiv}, ground truth {}", gt.x);
        if n.y < -0.5 {
            underside += 1;
            assert!(
                gt.x < 0.5 * std::f32::consts::PI,
                "n = {n}: ground truth {}",
                gt.x
            );
        }
    }
    assert!(underside >= 5, "only {underside} points beneath");
}

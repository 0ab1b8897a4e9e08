//! The CPU FIV renderer against the brute-force ground truth, with the bounds measured on each
//! scene written into its test; the analytic cap; translation; overlap and partial modes.

mod common;

use common::*;
use fiv::assets::AssetCache;
use fiv::hdr::HdrImage;
use fiv::metrics::nrmse;
use fiv::pipeline::{PreparedScene, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use glam::Vec3;

fn gt_and_fiv(p: &PreparedScene, assets: &AssetCache) -> (HdrImage, HdrImage) {
    let cam = p.camera(SizeOverride::default()).unwrap();
    let (gt, _) = p.render_ground_truth(&cam, GroundTruthOptions::default(), &|_| {});
    let fa = p.fiv_assets(assets, &()).unwrap();
    let (img, _) = p.render_fiv(&cam, &fa, &|_| {});
    assert!(
        img.pixels
            .iter()
            .all(|c| c.is_finite() && c.min_element() >= 0.0),
        "NaN or negative pixel"
    );
    (gt, img)
}

#[test]
fn one_occluder_over_a_plane_matches_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = sphere_scene(dir.path(), "kerner", SPHERE, r#"grid: "64x33x30""#);
    let (p, assets) = prepared(&path, cache.path());
    let (gt, img) = gt_and_fiv(&p, &assets);
    let e = nrmse(&gt, &img).unwrap();
    // Measured 0.0059 (48×36, 6×16² cube, Kerner map with the sun, 64x33x30).
    assert!(e < 0.008, "NRMSE {e}");
}

#[test]
fn self_shadowing_mesh_matches_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let objects = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.8, 0)),"#;
    let path = sphere_scene(dir.path(), "kerner", objects, r#"grid: "64x33x30""#);
    let (p, assets) = prepared(&path, cache.path());
    let (gt, img) = gt_and_fiv(&p, &assets);
    let e = nrmse(&gt, &img).unwrap();
    // A convex closed mesh: (FIV_tot − FIV_self)·N is exact up to texels. Measured 0.0059.
    assert!(e < 0.008, "NRMSE {e}");
}

#[test]
fn cap_under_a_uniform_sky_matches_the_formula() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = sphere_scene(dir.path(), "uniform", SPHERE, r#"grid: "64x33x30""#);
    let (p, assets) = prepared(&path, cache.path());
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let renderer = p.fiv_renderer(&fa);
    let (c, r) = (Vec3::new(0.0, 0.8, 0.0), 0.5f32);
    for x in [0.0f32, 0.3, 0.6, 0.9] {
        let p_plane = Vec3::new(x, 0.0, 0.1);
        let hit = p.geometry.closest_hit(p_plane - Vec3::Y, Vec3::Y).unwrap();
        let e = renderer.irradiance(&hit, Vec3::Y);
        let d = (c - p_plane).length();
        let expected = std::f32::consts::PI * (1.0 - (r / d).powi(2) * (c.y / d));
        // Texels of a 6×16² cube and trilinear interpolation in the grid: measured ≤ 0.96 %.
        assert!(
            (e.x - expected).abs() < 0.03 * expected,
            "x={x}: {} vs {expected}",
            e.x
        );
    }
}

#[test]
fn a_translated_occluder_casts_the_same_shadow_translated() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let irradiance_at = |objects: &str, p: Vec3| {
        let path = sphere_scene(dir.path(), "kerner", objects, r#"grid: "32x17x15""#);
        let (prep, assets) = prepared(&path, cache.path());
        let fa = prep.fiv_assets(&assets, &()).unwrap();
        let renderer = prep.fiv_renderer(&fa);
        let hit = prep.geometry.closest_hit(p - Vec3::Y, Vec3::Y).unwrap();
        renderer.irradiance(&hit, Vec3::Y)
    };
    let a = irradiance_at(SPHERE, Vec3::new(0.3, 0.0, 0.2));
    let moved = SPHERE.replace("translation: (0, 0.8, 0)", "translation: (0.5, 0.8, -0.25)");
    let b = irradiance_at(&moved, Vec3::new(0.8, 0.0, -0.05));
    assert!(
        (a - b).abs().max_element() < 1e-3 * a.max_element(),
        "{a} vs {b}"
    );
}

#[test]
fn overlapping_occluders_cap_overlap_beats_no_correction() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let two = r#"(mesh: "meshes/sphere.obj", scale: 0.35, translation: (-0.3, 0.6, 0), self_shadows: false),
                 (mesh: "meshes/sphere.obj", scale: 0.35, translation: (0.3, 0.6, 0), self_shadows: false),"#;
    let mut errors = Vec::new();
    for mode in ["None", "CapOverlap", "Multiplicative"] {
        let path = sphere_scene(
            dir.path(),
            "uniform",
            two,
            &format!(r#"grid: "64x33x30", overlap: {mode}"#),
        );
        let (p, assets) = prepared(&path, cache.path());
        let (gt, img) = gt_and_fiv(&p, &assets);
        errors.push(nrmse(&gt, &img).unwrap());
    }
    let [none, cap, mult] = errors[..] else {
        unreachable!()
    };
    // Measured under a uniform sky: None 0.0158, CapOverlap 0.0037, Multiplicative 0.0113.
    assert!(
        cap < none && cap < 0.008,
        "None {none}, CapOverlap {cap}, Multiplicative {mult}"
    );
}

#[test]
fn partial_occluder_cap_clip_beats_raw_dot() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    // A sphere half sunk into the plane straddles the horizon of the plane points around it.
    let low = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.25, 0), self_shadows: false),"#;
    let mut image_errors = Vec::new();
    let mut point_errors = Vec::new();
    for mode in ["RawDot", "CapClip", "CapFit"] {
        let path = sphere_scene(
            dir.path(),
            "uniform",
            low,
            &format!(r#"grid: "64x33x30", partial: {mode}"#),
        );
        let (p, assets) = prepared(&path, cache.path());
        let (gt, img) = gt_and_fiv(&p, &assets);
        image_errors.push(nrmse(&gt, &img).unwrap());
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let renderer = p.fiv_renderer(&fa);
        let whole = p.env.whole(p.env.layout.n);
        let truth = fiv::render::cpu::GroundTruth::new(&p.geometry, &whole);
        // Plane points where the sphere's cap straddles the horizon.
        let mut worst = 0.0f32;
        for x in [0.7f32, 1.0, 1.4] {
            let at = Vec3::new(x, 0.0, 0.0);
            let hit = p.geometry.closest_hit(at - Vec3::Y, Vec3::Y).unwrap();
            let e = renderer.irradiance(&hit, Vec3::Y);
            let (t, _) = truth.irradiance(at + Vec3::Y * 1e-4, Vec3::Y, hit.instance);
            worst = worst.max((e.x - t.x).abs() / t.x);
        }
        point_errors.push(worst);
    }
    // Measured at the straddling points: RawDot off by up to 2.2 %, CapClip by 0.24 %; over the
    // image, NRMSE 0.013 (RawDot) and 0.0023 (CapClip).
    assert!(
        point_errors[1] < 0.01 && point_errors[1] < point_errors[0],
        "RawDot {}, CapClip {}",
        point_errors[0],
        point_errors[1]
    );
    assert!(
        image_errors[1] < 0.005 && image_errors[1] < image_errors[0],
        "NRMSE {image_errors:?}"
    );
    // Under a uniform sky the light a sphere blocks is uniform over its bounding cap, so the
    // fitted cap is nearly that cap: CapFit is close to CapClip (measured 0.0036 and 0.30 % at
    // the straddling points; the fit sees a slightly wider cap, because interpolating the FIV
    // shortens it more than the blocked radiance) and far better than RawDot.
    eprintln!("partial: NRMSE {image_errors:?}, worst point errors {point_errors:?}");
    assert!(
        image_errors[2] < 0.005 && image_errors[2] < image_errors[0] / 2.0,
        "CapFit NRMSE {} (RawDot {}, CapClip {})",
        image_errors[2],
        image_errors[0],
        image_errors[1]
    );
    assert!(
        point_errors[2] < 0.01,
        "CapFit point error {}",
        point_errors[2]
    );
}

#[test]
fn rasterized_visibility_sees_what_camera_rays_see() {
    use fiv::render::cpu::visibility::{primary_visibility, NO_PRIMITIVE};
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    sphere_scene(dir.path(), "uniform", "", "");
    copy_mesh(dir.path(), "bunny.obj");
    // A ground that runs far behind the camera (its triangles are clipped at the eye) and a
    // bunny close enough that its triangles cover several pixels each.
    let path = write(
        dir.path(),
        "raster.ron",
        r#"(version: 1,
            camera: (origin: (0.3, 0.5, 1.4), target: (0, 0.3, 0), fov: 55, width: 160, height: 120),
            environment: (path: "envmaps/sky.exr"),
            objects: [(mesh: "meshes/bunny.obj", scale: 4.0, translation: (0, -0.132, 0)),
                      (mesh: "meshes/plane.obj", scale: 40, casts_shadows: false, self_shadows: false)])"#,
    );
    let (p, _) = prepared(&path, cache.path());
    let cam = p.camera(SizeOverride::default()).unwrap();
    let seen = primary_visibility(&p.geometry, &cam);
    let (mut agree, mut ground, mut bunny) = (0, 0, 0);
    for y in 0..cam.height {
        for x in 0..cam.width {
            let d = cam.ray_direction(x as f32 + 0.5, y as f32 + 0.5);
            let ray = p.geometry.closest_hit(cam.origin, d);
            let raster = match seen[y * cam.width + x] {
                NO_PRIMITIVE => None,
                id => p.geometry.primitive_hit(id as usize, cam.origin, d),
            };
            match (ray, raster) {
                (None, None) => agree += 1,
                (Some(a), Some(b)) if a.instance == b.instance => {
                    assert!(
                        (a.t - b.t).abs() <= 1e-4 * a.t,
                        "pixel ({x}, {y}): t {} vs {}",
                        a.t,
                        b.t
                    );
                    agree += 1;
                    if a.instance == 0 {
                        bunny += 1
                    } else {
                        ground += 1
                    }
                }
                _ => {}
            }
        }
    }
    let n = cam.width * cam.height;
    // Both sides of the frame are in view: the ground (through the clipped triangles) and a
    // bunny that covers a good part of it.
    assert!(
        ground > n / 5 && bunny > n / 10,
        "ground {ground}, bunny {bunny} of {n}"
    );
    // Where they differ a centre lies on an edge to float precision (measured: none of 19,200).
    assert!(
        agree as f64 >= 0.999 * n as f64,
        "{} of {n} pixels differ",
        n - agree
    );
}

#[test]
fn a_shadow_cut_at_its_data_reach_loses_at_most_the_tolerance() {
    use fiv::shading::occlusion::Reach;
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    // Under a uniform sky E(N) = π for every normal and a sphere's |FIV| is π sin²α, so a
    // tolerance of 5 % cuts it near ρ = R/√0.05 ≈ 4.5 R, well inside ρ_max = 8 R.
    let tolerance = 0.05;
    let fiv = format!(r#"grid: "64x33x30", reach_tolerance: {tolerance}"#);
    let path = sphere_scene(dir.path(), "uniform", SPHERE, &fiv);
    let (p, assets) = prepared(&path, cache.path());
    let cam = p.camera(SizeOverride::default()).unwrap();
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let cut = p.fiv_renderer(&fa);
    let reach = cut.grids[0].reach;
    assert!(
        reach.factor > 4.0 && reach.factor < 6.5,
        "reach {reach:?}, expected 4.5 R or a shell or two beyond (measured 6.2 R: the mesh's
         silhouette blocks a little more than the sphere's)"
    );
    let mut full = p.fiv_renderer(&fa);
    full.grids[0].reach = Reach::full(&full.grids[0].grid);
    let (a, _) = cut.render(&cam, &|_| {});
    let (b, _) = full.render(&cam, &|_| {});
    // Radiance is albedo/π × irradiance (the plane's default albedo 0.8); what the cut drops
    // is at most tolerance × π. Measured: 108 pixels move, by at most 0.0054 (bound 0.04).
    let bound = 0.8 / std::f32::consts::PI * tolerance * std::f32::consts::PI * 1.001;
    let mut changed = 0;
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        let d = (*x - *y).abs().max_element();
        assert!(d <= bound, "a pixel moved by {d}, more than {bound}");
        changed += usize::from(d > 1e-6);
    }
    // The ground beyond the reach did lose its faint shadow.
    assert!(changed > 0, "the cut changed nothing");
}

#[test]
fn a_reach_tolerance_out_of_range_is_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["0.5", "-0.1"] {
        let path = sphere_scene(
            dir.path(),
            "uniform",
            SPHERE,
            &format!("reach_tolerance: {bad}"),
        );
        let e = match fiv::scene::load_scene(&path) {
            Ok(_) => panic!("reach_tolerance {bad} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("scene.ron:4:") && e.contains("0 <= reach_tolerance < 0.5"),
            "{bad}: {e}"
        );
    }
}

/// The CPU twin's shadows blended between pixels (`fiv.shadow_step` at its default) against
/// the same frame shading every pixel's: a sphere over the plane at 256×192, under a uniform
/// sky and under the Kerner map. The image moves by little, and most pixels were not shaded
/// for themselves.
#[test]
fn blended_shadows_stay_near_every_pixels_own() {
    for env in ["uniform", "kerner"] {
        let dir = tempfile::tempdir().unwrap();
        let cache = tempfile::tempdir().unwrap();
        let path = sphere_scene(dir.path(), env, SPHERE, r#"grid: "64x33x30""#);
        let (p, assets) = prepared(&path, cache.path());
        let size = SizeOverride {
            width: Some(256),
            height: None,
        };
        let cam = p.camera(size).unwrap();
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let blended = p.fiv_renderer(&fa);
        assert_eq!(
            blended.settings.shadow_step,
            fiv::scene::FivDesc::DEFAULT_SHADOW_STEP
        );
        let mut dense = p.fiv_renderer(&fa);
        dense.settings.shadow_step = 1;
        let (a, stats) = blended.render(&cam, &|_| {});
        let (b, dense_stats) = dense.render(&cam, &|_| {});
        let pixels = (cam.width * cam.height) as u64;
        let change = nrmse(&b, &a).unwrap();
        let largest = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(x, y)| ((*x - *y).abs() / y.max(Vec3::splat(1e-3))).max_element())
            .fold(0.0f32, f32::max);
        eprintln!(
            "{env}: NRMSE {change:.2e}, largest relative change {largest:.4}, shaded {} of {pixels} (every pixel: {})",
            stats.shaded_shadows, dense_stats.shaded_shadows
        );
        // Every surface pixel shades its own shadow at step 1; the background none.
        assert!(dense_stats.shaded_shadows <= pixels);
        assert!(
            change <= 5e-4,
            "{env}: NRMSE {change} against every pixel's"
        );
        assert!(
            stats.shaded_shadows * 2 < dense_stats.shaded_shadows,
            "{env}: {} shaded against {}",
            stats.shaded_shadows,
            dense_stats.shaded_shadows
        );
    }
}

/// Films whose size is no multiple of the block or of the band (16 rows), at steps that do not
/// divide the band: the last block-row of a band, and of the film, ends short, and the last
/// span is narrower than a block. Every pixel is still rendered, near every pixel's own.
#[test]
fn blended_shadows_fit_any_film_and_step() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = sphere_scene(dir.path(), "kerner", SPHERE, r#"grid: "64x33x30""#);
    let (p, assets) = prepared(&path, cache.path());
    let fa = p.fiv_assets(&assets, &()).unwrap();
    for width in [75, 130] {
        let size = SizeOverride {
            width: Some(width),
            height: None,
        };
        let cam = p.camera(size).unwrap();
        let mut dense = p.fiv_renderer(&fa);
        dense.settings.shadow_step = 1;
        let (b, dense_stats) = dense.render(&cam, &|_| {});
        for step in [2, 3, 7, 16] {
            let mut blended = p.fiv_renderer(&fa);
            blended.settings.shadow_step = step;
            let (a, stats) = blended.render(&cam, &|_| {});
            let change = nrmse(&b, &a).unwrap();
            eprintln!(
                "{}×{} step {step}: NRMSE {change:.2e}, shaded {} of {}",
                cam.width, cam.height, stats.shaded_shadows, dense_stats.shaded_shadows
            );
            assert!(a.pixels.iter().all(|p| p.is_finite()));
            assert!(
                change <= 5e-4,
                "{width} wide, step {step}: NRMSE {change} against every pixel's"
            );
            assert!(stats.shaded_shadows < dense_stats.shaded_shadows);
        }
    }
}

#[test]
fn shadow_blending_settings_out_of_range_are_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (bad, expected) in [
        (
            "shadow_step: 0",
            "a lattice step in pixels from 1 (every pixel) to 16",
        ),
        (
            "shadow_step: 17",
            "a lattice step in pixels from 1 (every pixel) to 16",
        ),
        ("shadow_tolerance: 0.5", "0 <= shadow_tolerance < 0.5"),
        ("shadow_tolerance: -0.01", "0 <= shadow_tolerance < 0.5"),
    ] {
        let path = sphere_scene(dir.path(), "uniform", SPHERE, bad);
        let e = match fiv::scene::load_scene(&path) {
            Ok(_) => panic!("{bad} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("scene.ron:4:") && e.contains(expected),
            "{bad}: {e}"
        );
    }
}

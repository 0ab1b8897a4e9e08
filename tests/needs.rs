//! Modelling no more than a scene needs: grids nobody can see are not baked, nor shells past
//! the farthest receiver, nor self-shadow data of convex meshes; `grid: Auto(..)` picks the
//! smallest preset that meets its error target, and remembers the choice.

mod common;

use common::*;
use fiv::assets::{AssetCache, JobKind};
use fiv::hdr::HdrImage;
use fiv::metrics::nrmse;
use fiv::pipeline::{import_scene, prepare, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::scene::load_scene;

/// The scene's FIV frame and the assets it was rendered with.
fn render(path: &std::path::Path, cache: &AssetCache) -> (HdrImage, fiv::pipeline::FivAssets) {
    let p = prepare(load_scene(path).unwrap(), Some(cache)).unwrap();
    let fa = p.fiv_assets(cache, &()).unwrap();
    let cam = p.camera(SizeOverride::default()).unwrap();
    let (img, _) = p.render_fiv(&cam, &fa, &|_| {});
    (img, fa)
}

/// The scene's ground truth (the slow part of these tests: rendered only where compared).
fn ground_truth(path: &std::path::Path) -> HdrImage {
    let p = prepare(load_scene(path).unwrap(), None).unwrap();
    let cam = p.camera(SizeOverride::default()).unwrap();
    p.render_ground_truth(&cam, GroundTruthOptions::default(), &|_| {})
        .0
}

#[test]
fn an_occluder_that_reaches_nothing_gets_no_grid() {
    let dir = tempfile::tempdir().unwrap();
    let cache = AssetCache::open(&dir.path().join("cache")).unwrap();
    // The sphere floats 40 units away from the plane: its ρ_max sphere (8 R = 4) touches nothing.
    let far = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (40, 0.8, 0), self_shadows: false),"#;
    let path = sphere_scene(dir.path(), "kerner", far, r#"grid: "64x33x30""#);
    let imported = import_scene(load_scene(&path).unwrap()).unwrap();
    let plan = cache.plan(&imported.scene, &imported.meshes).unwrap();
    assert!(plan.jobs().all(|j| j.kind != JobKind::OccluderGrid));
    let s = &plan.skipped[0];
    assert_eq!(s.what, "64x33x30 occluder grid of sphere.obj");
    assert_eq!(s.why, "no other object within its ρ_max sphere");
    // CapFit (the default) stores the blocked radiance too: 12 floats a sample.
    assert_eq!(s.bytes, 64 * 33 * 30 * 48);
    let (skipping, fa) = render(&path, &cache);
    assert!(fa.grids.is_empty());
    // Baking it anyway changes no pixel.
    let all = sphere_scene(
        dir.path(),
        "kerner",
        far,
        r#"grid: "64x33x30", bake_only_needed: false"#,
    );
    let (full, fa) = render(&all, &cache);
    assert_eq!(fa.grids.len(), 1);
    assert_eq!(skipping.pixels, full.pixels);
}

#[test]
fn shells_past_the_farthest_receiver_are_not_baked() {
    let dir = tempfile::tempdir().unwrap();
    let cache = AssetCache::open(&dir.path().join("cache")).unwrap();
    // A 6 × 6 plane under a sphere of radius 0.8: its corners are 5.4 R away, ρ_max is 8 R.
    let big = r#"(mesh: "meshes/sphere.obj", scale: 0.8, translation: (0, 1.0, 0), self_shadows: false),"#;
    let path = sphere_scene(dir.path(), "kerner", big, r#"grid: "64x33x30""#);
    let (cut, fa) = render(&path, &cache);
    let spec = fa.grids[0].grid.spec;
    assert!(spec.size.rho < 30 && spec.rho_max_factor < 8.0, "{spec:?}");
    let all = sphere_scene(
        dir.path(),
        "kerner",
        big,
        r#"grid: "64x33x30", bake_only_needed: false"#,
    );
    let (full, fa) = render(&all, &cache);
    assert_eq!(fa.grids[0].grid.spec.size.rho, 30);
    // The shells kept sit where the full grid's do, so receivers see the same values.
    let e = nrmse(&full, &cut).unwrap();
    assert!(e < 1e-5, "truncated vs full grid: NRMSE {e}");
}

#[test]
fn convex_meshes_need_no_self_shadow_data() {
    let dir = tempfile::tempdir().unwrap();
    let cache = AssetCache::open(&dir.path().join("cache")).unwrap();
    let objects = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.8, 0)),"#;
    let path = sphere_scene(dir.path(), "kerner", objects, r#"grid: "64x33x30""#);
    let (img, fa) = render(&path, &cache);
    let gt = ground_truth(&path);
    assert!(fa.self_fivs.iter().all(Option::is_none));
    assert!(fa
        .skipped
        .iter()
        .any(|s| s.what == "self-shadow FIVs of sphere.obj"));
    // E(N) is the convex sphere's self-shadowed irradiance: as close to the ground truth as the
    // per-vertex FIVs were (0.0059 in tests/fiv_render.rs).
    let e = nrmse(&gt, &img).unwrap();
    assert!(e < 0.008, "NRMSE {e}");
    // Two-sided, the same mesh shows its inside: the data is baked.
    let two =
        r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.8, 0), two_sided: true),"#;
    let path = sphere_scene(dir.path(), "kerner", two, r#"grid: "64x33x30""#);
    let (_, fa) = render(&path, &cache);
    assert!(fa.self_fivs[0].is_some());
}

#[test]
fn objects_the_camera_never_sees_need_no_self_shadow_data_unless_any_view() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("meshes")).unwrap();
    std::fs::copy(
        scenes().join("stability/meshes/torus.obj"),
        dir.path().join("meshes/torus.obj"),
    )
    .unwrap();
    // A torus (not convex: it shadows itself) behind the camera, and one in view.
    let objects = |x: f32| {
        format!(r#"(mesh: "meshes/torus.obj", translation: ({x}, 0.1, 0), self_shadows: true),"#)
    };
    let plan_of = |assets: &AssetCache, x: f32| {
        let path = sphere_scene(dir.path(), "kerner", &objects(x), r#"grid: "32x17x15""#);
        let imported = import_scene(load_scene(&path).unwrap()).unwrap();
        assets.plan(&imported.scene, &imported.meshes).unwrap()
    };
    let assets = AssetCache::open(&dir.path().join("cache")).unwrap();
    let in_view = plan_of(&assets, 0.0)
        .jobs()
        .any(|j| j.kind == JobKind::SelfShadow);
    assert!(in_view, "the torus in view keeps its self-shadow data");
    // Moved behind the camera (at z = 3.2 looking towards -z), it is never seen.
    let path = sphere_scene(
        dir.path(),
        "kerner",
        r#"(mesh: "meshes/torus.obj", translation: (0, 0.1, 6), self_shadows: true),"#,
        r#"grid: "32x17x15""#,
    );
    let imported = import_scene(load_scene(&path).unwrap()).unwrap();
    let plan = assets.plan(&imported.scene, &imported.meshes).unwrap();
    assert!(plan.jobs().all(|j| j.kind != JobKind::SelfShadow));
    let s = plan
        .skipped
        .iter()
        .find(|s| s.what == "self-shadow FIVs of torus.obj")
        .unwrap();
    assert_eq!(s.why, "never seen from the scene's camera");
    // A window's orbit camera may see it: planned for any view, it is baked.
    let any = AssetCache::open(&dir.path().join("cache"))
        .unwrap()
        .for_any_view();
    let plan = any.plan(&imported.scene, &imported.meshes).unwrap();
    assert!(plan.jobs().any(|j| j.kind == JobKind::SelfShadow));
}

#[test]
fn auto_grid_picks_the_smallest_preset_that_meets_the_target_and_remembers() {
    let dir = tempfile::tempdir().unwrap();
    let cache = AssetCache::open(&dir.path().join("cache")).unwrap();
    let auto = |target: &str| {
        sphere_scene(
            dir.path(),
            "kerner",
            SPHERE,
            &format!("grid: Auto(max_nrmse: {target})"),
        )
    };
    // A loose target: the smallest preset already meets it.
    let (_, fa) = render(&auto("0.5"), &cache);
    let choice = fa
        .reports
        .iter()
        .find_map(|r| r.auto.clone())
        .expect("an Auto report");
    assert_eq!(choice.grid.to_string(), "32x17x15");
    assert!(choice.met && choice.tried.len() == 1);
    // A tighter one: presets are tried in order until one meets it; each estimate is recorded.
    let (_, fa) = render(&auto("0.004"), &cache);
    let report = fa.reports.iter().find(|r| r.auto.is_some()).unwrap();
    let choice = report.auto.clone().unwrap();
    eprintln!("{}", report.name);
    assert!(choice.tried.len() >= 2, "{choice:?}");
    let (last, e) = *choice.tried.last().unwrap();
    if choice.met {
        // Stopped at the first preset that met the target.
        assert_eq!(last, choice.grid);
        assert!(e <= 0.004);
        for (g, e) in &choice.tried[..choice.tried.len() - 1] {
            assert!(*e > 0.004, "{g} met the target ({e}) but was passed over");
        }
    } else {
        // None did: every preset was tried and the lowest estimate kept.
        assert_eq!(choice.tried.len(), 5);
        let lowest = choice
            .tried
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert_eq!((lowest.0, lowest.1), (choice.grid, choice.estimated_nrmse));
    }
    assert!(
        report.name.contains(&format!("chose {}", choice.grid)),
        "{}",
        report.name
    );
    // Again: the choice comes from the cache, nothing is tried or baked.
    let (_, fa) = render(&auto("0.004"), &cache);
    let again = fa.reports.iter().find_map(|r| r.auto.clone()).unwrap();
    assert_eq!(again.grid, choice.grid);
    assert!(again.tried.is_empty());
    assert!(fa
        .reports
        .iter()
        .all(|r| matches!(r.outcome, fiv::assets::Outcome::Reused)));
}

#[test]
fn exact_rotation_bakes_one_grid_per_distinct_rotation() {
    let dir = tempfile::tempdir().unwrap();
    let assets = AssetCache::open(&dir.path().join("cache")).unwrap();
    let objects = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (-0.6, 0.8, 0), rotation: (0, 30, 0)),
                     (mesh: "meshes/sphere.obj", scale: 0.5, translation: (0.6, 0.8, 0), rotation: (0, 30, 0)),
                     (mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.8, -0.8), rotation: (10, 0, 0)),"#;
    let grids = |rotation: &str| {
        let path = sphere_scene(
            dir.path(),
            "kerner",
            objects,
            &format!(r#"grid: "32x17x15", rotation: {rotation}"#),
        );
        let imported = import_scene(load_scene(&path).unwrap()).unwrap();
        let plan = assets.plan(&imported.scene, &imported.meshes).unwrap();
        plan.jobs()
            .filter(|j| j.kind == JobKind::OccluderGrid)
            .map(|j| (j.frame.is_some(), j.recipe.key()))
            .collect::<Vec<_>>()
    };
    // The thesis's sharing: one unrotated grid for all three.
    let shared = grids("Approximate");
    assert_eq!(shared.len(), 1);
    assert!(!shared[0].0);
    // Exact: the two instances turned alike share one, the third has its own.
    let exact = grids("Exact");
    assert_eq!(exact.len(), 2);
    assert!(exact.iter().all(|(framed, _)| *framed));
    assert_ne!(exact[0].1, exact[1].1);
}

#[test]
fn cap_fit_grids_carry_the_blocked_radiance_and_are_keyed_apart() {
    let dir = tempfile::tempdir().unwrap();
    let assets = AssetCache::open(&dir.path().join("cache")).unwrap();
    let sphere = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.8, 0), self_shadows: false),"#;
    let grid_job = |partial: &str| {
        let path = sphere_scene(
            dir.path(),
            "kerner",
            sphere,
            &format!(r#"grid: "32x17x15", partial: {partial}"#),
        );
        let imported = import_scene(load_scene(&path).unwrap()).unwrap();
        let plan = assets.plan(&imported.scene, &imported.meshes).unwrap();
        let job = plan
            .jobs()
            .find(|j| j.kind == JobKind::OccluderGrid)
            .unwrap();
        (job.spec.unwrap().with_mass, job.recipe.key(), path)
    };
    let (raw_mass, raw_key, _) = grid_job("RawDot");
    let (clip_mass, clip_key, _) = grid_job("CapClip");
    let (fit_mass, fit_key, fit_path) = grid_job("CapFit");
    // RawDot and CapClip use the same grid; CapFit's has 12 values a sample, a key of its own.
    assert!(!raw_mass && !clip_mass && fit_mass);
    assert_eq!(raw_key, clip_key);
    assert_ne!(clip_key, fit_key);
    let (_, fa) = render(&fit_path, &assets);
    let grid = &fa.grids[0].grid;
    assert!(grid.spec.with_mass && grid.mass.len() == grid.spec.samples());
}

/// `Auto`'s estimate against the error it predicts. For every preset `Auto` tried (a target no
/// preset meets, so all five are), the estimate at the receivers' probes is compared with the
/// NRMSE the frame really has with that grid, against the ground truth, on two maps: within a
/// factor of 3 either way.
#[test]
#[ignore = "heavy tier (about 20 s): CI runs it, as `cargo test --release -- --include-ignored` does"]
fn auto_estimates_track_the_measured_error() {
    for env in ["kerner", "uniform"] {
        let dir = tempfile::tempdir().unwrap();
        let cache = AssetCache::open(&dir.path().join("cache")).unwrap();
        let auto = sphere_scene(dir.path(), env, SPHERE, "grid: Auto(max_nrmse: 1e-9)");
        let (_, fa) = render(&auto, &cache);
        // The grid changes the FIV frame, not the ground truth: one for all five.
        let gt = ground_truth(&auto);
        let choice = fa.reports.iter().find_map(|r| r.auto.clone()).unwrap();
        assert_eq!(choice.tried.len(), 5, "{choice:?}");
        for (grid, estimate) in &choice.tried {
            let fixed = sphere_scene(dir.path(), env, SPHERE, &format!("grid: \"{grid}\""));
            let (img, _) = render(&fixed, &cache);
            let measured = nrmse(&gt, &img).unwrap();
            let ratio = estimate / measured;
            eprintln!(
                "{env} {grid}: estimate {estimate:.5}, measured {measured:.5}, ratio {ratio:.2}"
            );
            // Measured 0.64–1.81 (docs/robustness.md): a factor of 3 either way is the bound.
            assert!(
                (1.0 / 3.0..=3.0).contains(&ratio),
                "{env} {grid}: estimate {estimate:.5} vs measured {measured:.5}"
            );
        }
    }
}

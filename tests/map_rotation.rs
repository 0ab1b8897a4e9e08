//! A keyed `environment.animation.rotation_y`: the map turns behind the scene. Its frames are
//! the still scenes of the objects and the camera turned the other way under the map as
//! written (which is how fiv renders them: nothing of the map is made again), and under
//! `rotation: Exact` every object is then baked at orientations along its turn relative to the
//! map.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use fiv::metrics::nrmse;
use fiv::pipeline::{prepare, SequenceRenderer, SizeOverride};
use fiv::render::FivDevice;
use glam::{Quat, Vec3};

const FPS: f64 = 12.0;
/// The map's `rotation_y` as written, and its keys: 10° → 100° over 2 s.
const REST: f32 = 10.0;

/// The spheres' and the camera's places as written.
const BALLS: [([f32; 3], f32); 2] = [([-0.5, 0.45, 0.2], 0.4), ([0.5, 0.3, -0.3], 0.3)];
const ORIGIN: [f32; 3] = [0.0, 1.8, 3.0];
const TARGET: [f32; 3] = [0.0, 0.3, 0.0];

fn scene(
    dir: &Path,
    name: &str,
    env: &str,
    objects: &str,
    camera: &str,
    rotation: &str,
) -> PathBuf {
    copy_mesh(dir, "sphere.obj");
    copy_mesh(dir, "plane.obj");
    std::fs::create_dir_all(dir.join("envmaps")).unwrap();
    let map = dir.join("envmaps/sunset.hdr");
    if !map.exists() {
        std::fs::copy(scenes().join("envmaps/venice_sunset_1k.hdr"), map).unwrap();
    }
    write(
        dir,
        name,
        &format!(
            r#"(version: 1,
                camera: ({camera}, fov: 50, width: 64, height: 48),
                environment: (path: "envmaps/sunset.hdr", cube_size: 16, {env}),
                fiv: (rotation: {rotation}, bake_only_needed: false, grid: "32x17x16"),
                objects: [{objects}])"#
        ),
    )
}

fn vec(v: Vec3) -> String {
    format!("({:?}, {:?}, {:?})", v.x, v.y, v.z)
}

/// The objects turned by `turn` degrees about Y (0: as written).
fn objects(turn: f32) -> String {
    let r = Quat::from_rotation_y(turn.to_radians());
    let mut out = String::new();
    for (p, s) in BALLS {
        out += &format!(
            r#"(mesh: "meshes/sphere.obj", self_shadows: false, scale: {s}, translation: {}, rotation: (0, {turn:?}, 0)),"#,
            vec(r * Vec3::from(p))
        );
    }
    out + &format!(
        r#"(mesh: "meshes/plane.obj", scale: 2.5, rotation: (0, {turn:?}, 0), casts_shadows: false, self_shadows: false),"#
    )
}

fn camera_at(turn: f32) -> String {
    let r = Quat::from_rotation_y(turn.to_radians());
    format!(
        "origin: {}, target: {}, up: {}",
        vec(r * Vec3::from(ORIGIN)),
        vec(r * Vec3::from(TARGET)),
        vec(r * Vec3::Y)
    )
}

fn turning_map(dir: &Path, rotation: &str) -> PathBuf {
    scene(
        dir,
        &format!("turning_{rotation}.ron"),
        &format!(
            "rotation_y: {REST:?}, animation: (rotation_y: (times: [0, 2], values: [{REST:?}, {:?}]))",
            REST + 90.0
        ),
        &objects(0.0),
        &camera_at(0.0),
        rotation,
    )
}

fn frames_equal_the_turned_still_scenes(device: &FivDevice, dir: &Path) {
    let path = turning_map(dir, "Approximate");
    let assets = fiv::assets::AssetCache::open(&dir.join("cache")).unwrap();
    let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
    let range = prepared
        .scene
        .time
        .expect("the map's keys give the scene its time");
    assert_eq!((range.start, range.end), (0.0, 2.0));
    assert!(!prepared.env.lights.is_empty(), "the sun is split off");
    let mut fiv_assets = prepared.fiv_assets(&assets, &()).unwrap();
    let mut renderer = SequenceRenderer::default();
    let mut first = None;
    let mut changed = 0.0f64;
    for k in [0u64, 7, 24] {
        let t = k as f64 / FPS;
        prepared.set_time(t).unwrap();
        fiv_assets.follow(&prepared);
        let camera = prepared.camera(SizeOverride::default()).unwrap();
        let frame = renderer
            .render(&prepared, device, &camera, &fiv_assets)
            .unwrap()
            .0;
        // The map at 10° + 45° t: the scene turned by −45° t under it.
        let turn = -45.0 * t as f32;
        let still_path = scene(
            dir,
            &format!("still_{k}.ron"),
            &format!("rotation_y: {REST:?}"),
            &objects(turn),
            &camera_at(turn),
            "Approximate",
        );
        let image = render_still_fiv(&still_path, &assets, device);
        let e = nrmse(&image, &frame).unwrap();
        assert!(
            e <= 1e-5,
            "{}: frame {k} against the turned still scene: NRMSE {e}",
            device.describe()
        );
        let first = first.get_or_insert(frame.clone());
        changed = changed.max(nrmse(first, &frame).unwrap());
    }
    assert!(changed > 0.01, "the frames barely differ: {changed}");
}

#[test]
fn cpu_frames_under_a_turning_map_equal_the_turned_still_scenes() {
    let dir = tempfile::tempdir().unwrap();
    frames_equal_the_turned_still_scenes(
        &FivDevice::select(fiv::render::Backend::Cpu).unwrap(),
        dir.path(),
    );
}

#[test]
fn gpu_frames_under_a_turning_map_equal_the_turned_still_scenes() {
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    frames_equal_the_turned_still_scenes(
        &FivDevice::select(fiv::render::Backend::Gpu).unwrap(),
        dir.path(),
    );
}

/// The turn has the map's sense: the ground truth of the last frame (the map at 100°) is the
/// ground truth of the still scene written with `rotation_y: 100` (the map turned, the scene
/// and its camera as written), to NRMSE 1e-4 (measured 5.5e-6), and not that of the map
/// turned the other way (0.146).
#[test]
fn the_turn_is_the_maps_in_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let path = turning_map(dir.path(), "Approximate");
    let assets = fiv::assets::AssetCache::open(&dir.path().join("cache")).unwrap();
    let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
    prepared.set_time(2.0).unwrap();
    let camera = prepared.camera(SizeOverride::default()).unwrap();
    let turned = prepared
        .render_ground_truth(&camera, Default::default(), &|_| {})
        .0;
    // The map turned and the scene as written, seen from the camera as written: what the
    // turned scene under the held map shows.
    let truth = |rotation_y: f32| {
        let path = scene(
            dir.path(),
            "map_turned.ron",
            &format!("rotation_y: {rotation_y:?}"),
            &objects(0.0),
            &camera_at(0.0),
            "Approximate",
        );
        let still = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
        let camera = still.camera(SizeOverride::default()).unwrap();
        still
            .render_ground_truth(&camera, Default::default(), &|_| {})
            .0
    };
    let right = nrmse(&truth(REST + 90.0), &turned).unwrap();
    let wrong = nrmse(&truth(REST - 90.0), &turned).unwrap();
    eprintln!("ground truth: {right:e} (the map's sense), {wrong:e} (the other)");
    assert!(
        right <= 1e-4 && wrong > 100.0 * right,
        "the map at 100°: {right}; at −80°: {wrong}"
    );
}

/// Under `rotation: Exact` a still object under a turning map turns relative to it: it is
/// baked at orientations 15° apart along the map's 90° (7 of them), the ground is not.
#[test]
fn still_objects_under_a_turning_map_are_baked_along_the_turn() {
    let dir = tempfile::tempdir().unwrap();
    let path = turning_map(dir.path(), "Exact");
    let imported = fiv::pipeline::import_scene(fiv::scene::load_scene(&path).unwrap()).unwrap();
    let s = &imported.scene;
    assert!(s.objects.iter().all(|o| o.turns() && !o.moves()));
    let orientations = fiv::assets::orientations::scene_orientations(s);
    assert_eq!(orientations[0].len(), 7, "{:?}", orientations[0]);
    assert_eq!(orientations[1].len(), 7);
    // The camera turns with the scene: at 1 s (the map at 55°) its origin is turned by −45°.
    let posed = s.at(1.0).unwrap();
    let expected = Quat::from_rotation_y((-45.0f32).to_radians()) * Vec3::from(ORIGIN);
    assert!(Vec3::from(posed.desc.camera.origin).abs_diff_eq(expected, 1e-5));
}

//! Scenes that move: a frame of an animation against the still scene written with that frame's
//! placements (on the CPU twin, the GPU and the ground truth), what a frame reuses, keys that
//! are wrong, and `fiv render --frames`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use fiv::metrics::nrmse;
use fiv::pipeline::{prepare, PreparedScene, SequenceRenderer, SizeOverride};
use fiv::render::FivDevice;

/// Seconds of the test animation and its frame rate.
const FPS: f64 = 12.0;

/// The placements the test animation keys, at `t` by hand: a ball moving along x and growing,
/// and a box turning about Y. Both are written into the still scenes as plain fields.
fn ball_at(t: f64) -> ([f32; 3], f32) {
    let s = (t / 2.0) as f32;
    ([-0.8 + 1.6 * s, 0.45, 0.2], 0.4 + 0.1 * s)
}
fn box_turn_at(t: f64) -> f32 {
    (45.0 * t) as f32
}

/// A scene folder with the ball, the box and the ground under the sunset map (its sun split off
/// as a light, so that the shadow maps must follow the casters); `objects` are the two movers.
fn scene_with(dir: &Path, name: &str, objects: &str, time: &str) -> PathBuf {
    scene_in_mode(dir, name, objects, time, "Approximate")
}

/// [`scene_with`] under `fiv.rotation: {rotation}`.
fn scene_in_mode(dir: &Path, name: &str, objects: &str, time: &str, rotation: &str) -> PathBuf {
    copy_mesh(dir, "sphere.obj");
    copy_mesh(dir, "plane.obj");
    let boxes = dir.join("meshes/BoxTextured");
    std::fs::create_dir_all(&boxes).unwrap();
    for f in ["BoxTextured.gltf", "BoxTextured0.bin", "CesiumLogoFlat.png"] {
        std::fs::copy(scenes().join("meshes/BoxTextured").join(f), boxes.join(f)).unwrap();
    }
    std::fs::create_dir_all(dir.join("envmaps")).unwrap();
    let map = dir.join("envmaps/sunset.hdr");
    if !map.exists() {
        std::fs::copy(scenes().join("envmaps/venice_sunset_1k.hdr"), map).unwrap();
    }
    write(
        dir,
        name,
        &format!(
            r#"(version: 1, {time}
                camera: (origin: (0, 1.8, 3.0), target: (0, 0.3, 0), fov: 50, width: 64, height: 48),
                environment: (path: "envmaps/sunset.hdr", cube_size: 16),
                fiv: (rotation: {rotation}, bake_only_needed: false, grid: "32x17x16"),
                objects: [{objects}
                  (mesh: "meshes/plane.obj", scale: 2.5, casts_shadows: false, self_shadows: false)])"#
        ),
    )
}

const MOVERS: &str = r#"
    (mesh: "meshes/sphere.obj", self_shadows: false,
     animation: (
        translation: (times: [0, 2], values: [(-0.8, 0.45, 0.2), (0.8, 0.45, 0.2)]),
        scale: (times: [0, 2], values: [0.4, 0.5]))),
    (mesh: "meshes/BoxTextured/BoxTextured.gltf", scale: 0.5, translation: (0.3, 0.25, -0.6),
     animation: (euler: (times: [0, 2], values: [(0, 0, 0), (0, 90, 0)]))),"#;

fn still_movers(t: f64) -> String {
    let ([x, y, z], s) = ball_at(t);
    format!(
        r#"(mesh: "meshes/sphere.obj", self_shadows: false, scale: {s}, translation: ({x}, {y}, {z})),
           (mesh: "meshes/BoxTextured/BoxTextured.gltf", scale: 0.5, translation: (0.3, 0.25, -0.6),
            rotation: (0, {}, 0)),"#,
        box_turn_at(t)
    )
}

fn animated(dir: &Path) -> PathBuf {
    scene_with(
        dir,
        "animated.ron",
        MOVERS,
        &format!("time: (start: 0, end: 2, fps: {FPS}),"),
    )
}

/// The frames the checks look at: the first, two inside, the last.
const FRAMES: [u64; 4] = [0, 7, 13, 24];

/// Renders `frames` of the animated scene with one preparation, one bake and one renderer,
/// each frame only moved to its time.
fn sequence(
    prepared: &mut PreparedScene,
    assets: &fiv::assets::AssetCache,
    device: &FivDevice,
    frames: &[u64],
) -> Vec<fiv::hdr::HdrImage> {
    let mut fiv_assets = prepared.fiv_assets(assets, &()).unwrap();
    let mut renderer = SequenceRenderer::default();
    let range = prepared.scene.time.expect("the scene has a time range");
    let frames = frames
        .iter()
        .map(|&k| {
            prepared.set_time(range.time_of(k)).unwrap();
            fiv_assets.follow(prepared);
            let camera = prepared.camera(SizeOverride::default()).unwrap();
            (renderer
                .render(prepared, device, &camera, &fiv_assets)
                .unwrap())
            .0
        })
        .collect();
    // On the GPU the scene was uploaded once and moved after.
    let uploads = if device.gpu.is_some() { 1 } else { 0 };
    assert_eq!(renderer.uploads(), uploads);
    frames
}

/// The still scene of frame `k`'s placements, rendered as `fiv render` would.
fn still_frame(
    dir: &Path,
    assets: &fiv::assets::AssetCache,
    device: &FivDevice,
    k: u64,
) -> (PreparedScene, fiv::hdr::HdrImage) {
    still_frame_in_mode(dir, assets, device, k, "Approximate")
}

/// [`still_frame`] under `fiv.rotation: {rotation}`.
fn still_frame_in_mode(
    dir: &Path,
    assets: &fiv::assets::AssetCache,
    device: &FivDevice,
    k: u64,
    rotation: &str,
) -> (PreparedScene, fiv::hdr::HdrImage) {
    let t = k as f64 / FPS;
    let name = format!("still_{rotation}_{k}.ron");
    let path = scene_in_mode(dir, &name, &still_movers(t), "", rotation);
    let prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(assets)).unwrap();
    let fiv_assets = prepared.fiv_assets(assets, &()).unwrap();
    let camera = prepared.camera(SizeOverride::default()).unwrap();
    let image = (prepared.render_fiv_on(device, &camera, &fiv_assets, &|_| {}))
        .unwrap()
        .0;
    (prepared, image)
}

fn frames_equal_the_still_scenes(device: &FivDevice, dir: &Path) {
    let path = animated(dir);
    let assets = fiv::assets::AssetCache::open(&dir.join("cache")).unwrap();
    let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
    assert!(
        !prepared.env.lights.is_empty(),
        "the sunset's sun is split off"
    );
    let frames = sequence(&mut prepared, &assets, device, &FRAMES);
    let mut changed = 0.0f64;
    for (&k, frame) in FRAMES.iter().zip(&frames) {
        let (_, still) = still_frame(dir, &assets, device, k);
        let e = nrmse(&still, frame).unwrap();
        assert!(
            e <= 1e-5,
            "{}: frame {k} against its still scene: NRMSE {e}",
            device.describe()
        );
        changed = changed.max(nrmse(&frames[0], frame).unwrap());
    }
    // The frames do differ: the check would catch a frame that kept the first one's placement.
    assert!(changed > 0.01, "the frames barely differ: {changed}");
}

#[test]
fn cpu_frames_equal_the_still_scene_of_their_placements() {
    let dir = tempfile::tempdir().unwrap();
    frames_equal_the_still_scenes(
        &FivDevice::select(fiv::render::Backend::Cpu).unwrap(),
        dir.path(),
    );
}

#[test]
fn gpu_frames_equal_the_still_scene_of_their_placements() {
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    frames_equal_the_still_scenes(
        &FivDevice::select(fiv::render::Backend::Gpu).unwrap(),
        dir.path(),
    );
}

/// Under `rotation: Exact` (the default) the turning box is baked every 15° of its turn (it
/// turns 3.75° a frame) and each frame blends the two nearest bakes: a frame at a baked
/// orientation is the still scene baked at that rotation, and a frame between two is nearer
/// that still scene than the grid turned with the box (`Approximate`) is. On the GPU the
/// blended grids are written over the uploaded ones (one upload for the sequence).
fn turning_frames_blend_their_baked_orientations(device: &FivDevice, dir: &Path) {
    let time = format!("time: (start: 0, end: 2, fps: {FPS}),");
    let assets = fiv::assets::AssetCache::open(&dir.join("cache")).unwrap();
    let frames = [8, 10, 12, 16];
    let render = |rotation: &str, grids: usize| {
        let path = scene_in_mode(dir, &format!("{rotation}.ron"), MOVERS, &time, rotation);
        let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
        // The box's quarter turn is baked at 0°, 15°, …, 90° under `Exact`, once under
        // `Approximate`; the ball (turning not at all) once either way.
        let plan = assets.plan(&prepared.scene, &prepared.meshes).unwrap();
        let planned = (plan.mesh_jobs.iter())
            .filter(|j| j.kind == fiv::assets::JobKind::OccluderGrid)
            .count();
        assert_eq!(planned, grids, "{rotation}: occluder grids planned");
        sequence(&mut prepared, &assets, device, &frames)
    };
    let (blended, turned) = (render("Exact", 7 + 1), render("Approximate", 1 + 1));
    for (k, (blend, turn)) in frames.iter().zip(blended.iter().zip(&turned)) {
        let t = *k as f64 / FPS;
        let (_, still) = still_frame_in_mode(dir, &assets, device, *k, "Exact");
        let (e_blend, e_turn) = (nrmse(&still, blend).unwrap(), nrmse(&still, turn).unwrap());
        let what = format!("{}: frame {k} ({}°)", device.describe(), box_turn_at(t));
        // The default `orientation_step` is 15°: 30°, 45° and 60° are baked, 37.5° is not.
        if box_turn_at(t) % 15.0 == 0.0 {
            assert!(
                e_blend <= 1e-5,
                "{what}, a baked orientation: NRMSE {e_blend}"
            );
        } else {
            assert!(
                e_blend < 0.5 * e_turn,
                "{what}, between two: NRMSE {e_blend} blended, {e_turn} turned"
            );
        }
        assert!(
            e_turn > 1e-4,
            "{what}: turning the grid changes nothing ({e_turn})"
        );
    }
}

#[test]
fn cpu_turning_frames_blend_their_baked_orientations() {
    let dir = tempfile::tempdir().unwrap();
    turning_frames_blend_their_baked_orientations(
        &FivDevice::select(fiv::render::Backend::Cpu).unwrap(),
        dir.path(),
    );
}

#[test]
fn gpu_turning_frames_blend_their_baked_orientations() {
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    turning_frames_blend_their_baked_orientations(
        &FivDevice::select(fiv::render::Backend::Gpu).unwrap(),
        dir.path(),
    );
}

/// The ground truth of a frame is the ground truth of its still scene, and a frame reuses
/// what it should: every mesh, the environment's products and every grid; its world only
/// where nothing moved.
#[test]
fn ground_truth_frames_and_what_a_frame_reuses() {
    let dir = tempfile::tempdir().unwrap();
    let path = animated(dir.path());
    let assets = fiv::assets::AssetCache::open(&dir.path().join("cache")).unwrap();
    let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
    let meshes: Vec<_> = prepared.meshes.iter().map(std::sync::Arc::as_ptr).collect();
    let mut fiv_assets = prepared.fiv_assets(&assets, &()).unwrap();
    let grids: Vec<_> = (fiv_assets.grids.iter())
        .map(|g| std::sync::Arc::as_ptr(&g.grid))
        .collect();
    let options = fiv::render::cpu::GroundTruthOptions::default();
    let k = 13;
    prepared.set_time(k as f64 / FPS).unwrap();
    assert!(fiv_assets.follow(&prepared), "the objects moved");
    let camera = prepared.camera(SizeOverride::default()).unwrap();
    let frame = prepared.render_ground_truth(&camera, options, &|_| {}).0;
    let cpu = FivDevice::select(fiv::render::Backend::Cpu).unwrap();
    let (still, _) = still_frame(dir.path(), &assets, &cpu, k);
    let still = still.render_ground_truth(&camera, options, &|_| {}).0;
    let e = nrmse(&still, &frame).unwrap();
    assert!(e <= 1e-5, "ground truth of frame {k}: NRMSE {e}");
    // Nothing was imported or baked again: the same meshes and grids.
    let now: Vec<_> = prepared.meshes.iter().map(std::sync::Arc::as_ptr).collect();
    assert_eq!(meshes, now);
    let now: Vec<_> = (fiv_assets.grids.iter())
        .map(|g| std::sync::Arc::as_ptr(&g.grid))
        .collect();
    assert_eq!(grids, now);
    // The same time again moves nothing, and keeps the world.
    prepared.set_time(k as f64 / FPS).unwrap();
    assert!(!fiv_assets.follow(&prepared));
}

/// Keys a scene file gets wrong are errors at their line, naming the field.
#[test]
fn bad_keys_are_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "translation: (times: [0, 2, 1], values: [(0, 0, 0), (1, 0, 0), (2, 0, 0)])",
            "times[2] = 1 follows times[1] = 2; expected key times that increase",
        ),
        (
            "translation: (times: [0, 1], values: [(0, 0, 0)])",
            "1 values for 2 key times; expected 2 (one a key)",
        ),
        (
            "scale: (times: [0, 1], values: [1, NaN])",
            "values[1] = NaN: expected finite numbers",
        ),
        (
            "rotation: (times: [0], values: [(0, 0, 0, 0)])",
            "expected a rotation quaternion (x, y, z, w) of non-zero length",
        ),
        (
            "rotation: (times: [0], values: [(0, 0, 0, 1)]), euler: (times: [0], values: [(0, 0, 0)])",
            "keys both `rotation` and `euler`",
        ),
        (
            "translation: (times: [0, 1], values: [(0, 0, 0), (1, 0, 0)], interpolation: CubicSpline)",
            "CubicSpline takes three a key",
        ),
        (
            "translation: (times: [0], values: [(0, 0, 0)], interpolation: Smooth)",
            "unknown value `Smooth`; expected one of: Linear, Step, CubicSpline",
        ),
    ];
    for (keys, expected) in cases {
        let path = write(
            dir.path(),
            "bad.ron",
            &format!(
                "(version: 1,\n camera: (origin: (0, 1, 3), target: (0, 0, 0)),\n \
                 environment: (path: \"sky.hdr\"),\n objects: [\n  (mesh: \"m.obj\",\n   \
                 animation: ({keys}))])"
            ),
        );
        let e = fiv::scene::load_scene(&path).unwrap_err().to_string();
        assert!(e.contains(expected), "{keys}: {e}");
        assert!(
            e.contains("bad.ron:6:"),
            "{keys}: not located on its line: {e}"
        );
    }
    // Keys beyond what a scene holds: a translation past ±1e8, a field of view of 200°.
    let path = write(
        dir.path(),
        "far.ron",
        "(version: 1,\n camera: (origin: (0, 1, 3), target: (0, 0, 0),\n  animation: (fov: (times: [0, 1], values: [40, 200]))),\n environment: (path: \"sky.hdr\"))",
    );
    let e = fiv::scene::load_scene(&path).unwrap_err().to_string();
    assert!(
        e.contains("far.ron:3:") && e.contains("values[1] = 200; expected a field of view"),
        "{e}"
    );
    let path = write(
        dir.path(),
        "far.ron",
        "(version: 1,\n camera: (origin: (0, 1, 3), target: (0, 0, 0)),\n environment: (path: \"sky.hdr\"),\n objects: [(mesh: \"m.obj\",\n  animation: (translation: (times: [0], values: [(0, 2e9, 0)])))])",
    );
    let e = fiv::scene::load_scene(&path).unwrap_err().to_string();
    assert!(
        e.contains("far.ron:5:") && e.contains("expected numbers within ±1e8"),
        "{e}"
    );
    // A time range that runs backwards.
    let path = write(
        dir.path(),
        "time.ron",
        "(version: 1,\n camera: (origin: (0, 1, 3), target: (0, 0, 0)),\n environment: (path: \"sky.hdr\"),\n time: (start: 2, end: 1))",
    );
    let e = fiv::scene::load_scene(&path).unwrap_err().to_string();
    assert!(
        e.contains("time.ron:4:") && e.contains("expected `end` ≥ `start`"),
        "{e}"
    );
}

fn fiv_command(cache: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fiv"));
    c.arg("--cache-dir").arg(cache).arg("--quiet");
    c
}

/// `fiv render --frames` numbers its files Blender's way, bakes once, and refuses a still
/// scene; `--time` renders one instant as a still.
#[test]
fn render_frames_writes_numbered_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = animated(dir.path());
    let cache = dir.path().join("cache");
    let out = dir.path().join("out");
    let run = |args: &[&str]| {
        let o = fiv_command(&cache)
            .arg("render")
            .arg(&path)
            .args(args)
            .args(["--backend", "cpu"])
            .output()
            .unwrap();
        (
            o.status.success(),
            String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
        )
    };
    let (ok, text) = run(&[
        "--frames",
        "3..7:2",
        "-o",
        out.join("walk_##").to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    for k in ["03", "05", "07"] {
        for ext in ["exr", "png"] {
            assert!(
                out.join(format!("walk_{k}.{ext}")).is_file(),
                "walk_{k}.{ext}: {text}"
            );
        }
    }
    assert!(text.contains("3 frames"), "{text}");
    // Without `#`: `_####` appended. Frame 7 again equals the first run's, written by the
    // same code path from a fresh process: the frames do not depend on what came before.
    let (ok, text) = run(&["--frames", "7", "-o", out.join("again").to_str().unwrap()]);
    assert!(ok, "{text}");
    let a = hdr_image(&out.join("walk_07.exr"));
    let b = hdr_image(&out.join("again_0007.exr"));
    assert_eq!(nrmse(&a, &b).unwrap(), 0.0);
    // `--time` is a still at that instant: frame 7 is at 7/12 s.
    let (ok, text) = run(&[
        "--time",
        &format!("{}", 7.0 / FPS),
        "-o",
        out.join("at").to_str().unwrap(),
    ]);
    assert!(ok, "{text}");
    let c = hdr_image(&out.join("at.exr"));
    assert!(nrmse(&a, &c).unwrap() <= 1e-6);
    // A still scene has no frames.
    let still = scene_with(dir.path(), "still.ron", &still_movers(0.0), "");
    let o = fiv_command(&cache)
        .arg("render")
        .arg(&still)
        .args(["--frames", "0..2", "--backend", "cpu"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && text.contains("the scene has no `time`"),
        "{text}"
    );
}

/// A glTF file of a base and an arm with a hand on it: the arm's node keyed (a translation
/// and a turn about Y, over one second), the hand a child that is not keyed. Written by the
/// test: four corners of a tetrahedron, its four triangles, the keys.
fn animated_gltf(dir: &Path, clip_name: &str) -> PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    let corners: [[f32; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [0.2, 0.0, 0.0],
        [0.0, 0.2, 0.0],
        [0.0, 0.0, 0.2],
    ];
    for c in corners {
        for v in c {
            bin.extend(v.to_le_bytes());
        }
    }
    for i in [0u16, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3] {
        bin.extend(i.to_le_bytes());
    }
    for t in [0.0f32, 1.0] {
        bin.extend(t.to_le_bytes());
    }
    for v in [2.0f32, 0.0, 0.0, 2.0, 1.0, 0.0] {
        bin.extend(v.to_le_bytes());
    }
    let s = std::f32::consts::FRAC_1_SQRT_2;
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, s, 0.0, s] {
        bin.extend(v.to_le_bytes());
    }
    assert_eq!(bin.len(), 136);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0, 1]}}],
  "nodes": [{{"name": "base", "mesh": 0}},
            {{"name": "arm", "mesh": 0, "translation": [2, 0, 0], "children": [2]}},
            {{"name": "hand", "mesh": 0, "translation": [0, 0, 1]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
  "animations": [{{"name": "{clip_name}",
     "channels": [{{"sampler": 0, "target": {{"node": 1, "path": "translation"}}}},
                  {{"sampler": 1, "target": {{"node": 1, "path": "rotation"}}}}],
     "samplers": [{{"input": 2, "output": 3}}, {{"input": 2, "output": 4}}]}}],
  "buffers": [{{"byteLength": 136, "uri": "data:application/octet-stream;base64,{}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
                  {{"buffer": 0, "byteOffset": 48, "byteLength": 24}},
                  {{"buffer": 0, "byteOffset": 72, "byteLength": 8}},
                  {{"buffer": 0, "byteOffset": 80, "byteLength": 24}},
                  {{"buffer": 0, "byteOffset": 104, "byteLength": 32}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                  "min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}},
                {{"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}},
                {{"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR",
                  "min": [0], "max": [1]}},
                {{"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"}},
                {{"bufferView": 4, "componentType": 5126, "count": 2, "type": "VEC4"}}]}}"#,
        base64(&bin)
    );
    write(dir, "meshes/arm.gltf", &json)
}

/// The arm moves as one rigid part with its hand, under the object's own placement; the base
/// stays; each is its own object (its own occluder).
#[test]
fn gltf_node_animations_move_their_parts() {
    let dir = tempfile::tempdir().unwrap();
    animated_gltf(dir.path(), "Reach");
    std::fs::create_dir_all(dir.path().join("envmaps")).unwrap();
    write_latlong_exr(&dir.path().join("envmaps/sky.exr"), 16, 8, |_, _| {
        glam::Vec3::ONE
    });
    let scene = |clip: &str| {
        write(
            dir.path(),
            "arm.ron",
            &format!(
                r#"(version: 1, camera: (origin: (0, 2, 6), target: (1, 0, 0), width: 32, height: 24),
                   environment: (path: "envmaps/sky.exr", cube_size: 8),
                   objects: [(mesh: "meshes/arm.gltf", translation: (0, 0, -1), self_shadows: false{clip})])"#
            ),
        )
    };
    let path = scene("");
    let imported = fiv::pipeline::import_scene(fiv::scene::load_scene(&path).unwrap()).unwrap();
    let s = &imported.scene;
    assert_eq!(s.objects.len(), 2, "the base and the arm");
    let range = s.time.expect("the clip's keys give the scene a time range");
    assert_eq!((range.start, range.end), (0.0, 1.0));
    assert!(s.objects[0].part.is_none() && s.objects[1].part.is_some());
    let arm = s.objects[1].mesh;
    assert_eq!(
        imported.meshes[arm].triangles.len(),
        8,
        "the arm and its hand"
    );
    // At ½ s the arm is at (2, 0.5, 0) turned 45° about Y, under the object's (0, 0, −1):
    // the hand's corner at the arm's (0, 0, 1) is at (2 + sin 45°, 0.5, cos 45° − 1).
    let posed = s.objects_at(0.5);
    let world: Vec<glam::Vec3> = (imported.meshes[arm].positions.iter())
        .map(|&p| posed.objects[1].transform.transform_point3(p))
        .collect();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let hand = glam::Vec3::new(2.0 + h, 0.5, h - 1.0);
    assert!(
        world.iter().any(|p| (*p - hand).length() < 1e-5),
        "no corner at {hand}: {world:?}"
    );
    let base: Vec<glam::Vec3> = (imported.meshes[s.objects[0].mesh].positions.iter())
        .map(|&p| posed.objects[0].transform.transform_point3(p))
        .collect();
    assert!(base
        .iter()
        .any(|p| (*p - glam::Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6));
    // The arm turns: its grid is the unrotated one, turned with it.
    assert!(s.objects[1].turns() && !s.objects[0].turns());
    // A clip by name; a clip the file does not have.
    let path = scene(r#", clip: "Reach""#);
    assert!(fiv::pipeline::import_scene(fiv::scene::load_scene(&path).unwrap()).is_ok());
    let path = scene(r#", clip: "Wave""#);
    let e = fiv::pipeline::import_scene(fiv::scene::load_scene(&path).unwrap())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains(
            r#"clip: "Wave": expected one of its animations: "Reach" (or their indices 0 to 0)"#
        ),
        "{e}"
    );
    // A sequence of the file renders, baking each part once.
    let cache = dir.path().join("cache");
    let out = dir.path().join("out/arm");
    let o = fiv_command(&cache)
        .arg("render")
        .arg(scene(""))
        .args(["--frames", "0..24:12", "--backend", "cpu", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("3 frames"), "{text}");
    let (a, b) = (
        hdr_image(&dir.path().join("out/arm_0000.exr")),
        hdr_image(&dir.path().join("out/arm_0024.exr")),
    );
    assert!(
        nrmse(&a, &b).unwrap() > 1e-3,
        "the arm moved between the first and last frame"
    );
}

/// Khronos's BoxAnimated as a USDZ (tests/data/usd, CC-BY 4.0): the prim whose `xformOp`s are
/// time-sampled is a part of its own; at the first time code every part sits where the stage's
/// earliest sample puts it (the whole file read still), later the moving part has moved and
/// the other has not.
#[test]
fn usd_time_samples_move_their_prims() {
    let path = data().join("usd/BoxAnimated.usdz");
    let file = fiv::import::read_mesh_parts(&path).unwrap();
    assert_eq!(file.parts.len(), 2, "the box and the moving box");
    assert!(file.parts[0].motion.is_empty() && file.parts[1].motion.len() == 1);
    let motion = &file.parts[1].motion[0];
    let (start, end) = motion.span().unwrap();
    assert_eq!(start, 0.0);
    assert!(
        (end - 89.0 / 24.0).abs() < 1e-9,
        "time codes 0–89 at 24 a second: {end}"
    );
    let still = fiv::import::read_mesh(&path).unwrap();
    let placed = |t: f64| -> Vec<glam::Vec3> {
        let (frame, _) = motion.at(t);
        let moving = &file.parts[1].mesh;
        (file.parts[0].mesh.positions.iter().copied())
            .chain(moving.positions.iter().map(|&p| frame.transform_point3(p)))
            .collect()
    };
    let near = |a: &[glam::Vec3], b: &[glam::Vec3]| {
        a.iter().all(|p| {
            b.iter()
                .any(|q| (*p - *q).length() < 1e-4 * (1.0 + p.length()))
        })
    };
    let at_start = placed(0.0);
    assert!(near(&still.positions, &at_start) && near(&at_start, &still.positions));
    let later = placed(1.5);
    assert!(
        !near(&later, &still.positions),
        "the moving box moved by 1.5 s"
    );
}

/// A key that carries an object out of the coordinates a scene may hold is refused at import,
/// at the time it does so, as a still placement there would be.
#[test]
fn motion_out_of_range_is_refused_with_its_time() {
    let dir = tempfile::tempdir().unwrap();
    copy_mesh(dir.path(), "sphere.obj");
    std::fs::create_dir_all(dir.path().join("envmaps")).unwrap();
    write_latlong_exr(&dir.path().join("envmaps/sky.exr"), 16, 8, |_, _| {
        glam::Vec3::ONE
    });
    let path = write(
        dir.path(),
        "far.ron",
        r#"(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0)),
           environment: (path: "envmaps/sky.exr"), time: (end: 1, fps: 2),
           objects: [(mesh: "meshes/sphere.obj", scale: 1000000,
             animation: (translation: (times: [0, 1], values: [(0, 0, 0), (9.99e7, 0, 0)])))])"#,
    );
    let e = fiv::pipeline::import_scene(fiv::scene::load_scene(&path).unwrap())
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("at 1 s, placed by") && e.contains("±1e8"), "{e}");
}

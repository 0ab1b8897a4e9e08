//! What a frame of an animation costs against a still frame of the same scene (issue 47): the
//! bunny turning on the ground (`scenes/animation/turntable.ron`), and the frame bench's
//! crowd of 60 (bunnies and spheres) with every object moving, on the CPU twin and the GPU.
//!
//! A still frame is the scene rendered again where nothing moved (its world, grids and
//! shadow maps kept); an animated frame is the next frame of the sequence: the scene posed at
//! its time (`PreparedScene::set_time`: the top-level BVH and the placed triangles made
//! again, every mesh BVH kept), the grids and lights following (`FivAssets::follow`), the
//! lights' shadow maps cast again, and the frame rendered. The parts are timed alone too, so
//! that the floor of an animated frame (its cost with the frame itself made free) is known.
//!
//! A third scene deforms: the bunny skinned to two joints, its head nodding (a glTF written by
//! the bench from `scenes/meshes/bunny.obj`), so that a frame poses 35,947 vertices and builds
//! that mesh's BVH again (docs/animation.md, "Deforming meshes").
//!
//! `cargo bench --bench animation` (about 2 minutes on 2 cores with lavapipe), or
//! `-- --frames 8 --size 256 --no-gpu --case turntable` (or `crowd`, `nodding`). Bakes go
//! through `target/bench-cache`.

mod common;
use common::arg;
#[path = "common/crowd.rs"]
mod crowd;

use std::path::Path;
use std::time::{Duration, Instant};

use fiv::assets::AssetCache;
use fiv::pipeline::{prepare, FivAssets, PreparedScene, SequenceRenderer, SizeOverride};
use fiv::render::{Backend, FivDevice};

/// Best and mean of `n` runs of `f`.
fn timed(n: usize, mut f: impl FnMut(usize)) -> (Duration, Duration) {
    let mut best = Duration::MAX;
    let mut sum = Duration::ZERO;
    for k in 0..n {
        let start = Instant::now();
        f(k);
        let d = start.elapsed();
        best = best.min(d);
        sum += d;
    }
    (best, sum / n as u32)
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// The crowd of the frame bench with every object keyed: each goes round a circle of 0.15 m
/// in 2 s, out of step with its neighbours (and the bunnies turn as they go).
fn moving_crowd(dir: &Path, size: u32) -> std::path::PathBuf {
    let still = crowd::crowd_scene(dir, 60, 0, size, "CapOverlap");
    let text = std::fs::read_to_string(&still).expect("crowd scene");
    let mut out = String::new();
    for (k, line) in text.lines().enumerate() {
        let keyed = line.trim_start().starts_with("(mesh:") && !line.contains("plane.obj");
        let Some(at) = line.find("translation: (").filter(|_| keyed) else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        let rest = &line[at + "translation: (".len()..];
        let coords: Vec<f32> = rest[..rest.find(')').expect("a triple")]
            .split(',')
            .map(|c| c.trim().parse().expect("a number"))
            .collect();
        let phase = k as f32 * 0.7;
        let keys: Vec<String> = (0..=8)
            .map(|i| {
                let a = phase + i as f32 * std::f32::consts::TAU / 8.0;
                format!(
                    "({}, {}, {})",
                    coords[0] + 0.15 * a.cos(),
                    coords[1],
                    coords[2] + 0.15 * a.sin()
                )
            })
            .collect();
        let times: Vec<String> = (0..=8).map(|i| format!("{}", i as f32 * 0.25)).collect();
        let line = line.trim_end();
        let line = line.strip_suffix(',').unwrap_or(line);
        let line = line.strip_suffix(')').expect("an object ends with `)`");
        out.push_str(&format!(
            "{line}, animation: (translation: (times: [{}], values: [{}]), extend: Repeat)),\n",
            times.join(", "),
            keys.join(", ")
        ));
    }
    let text = out.replacen(
        "(version: 1,",
        "(version: 1, time: (start: 0, end: 2, fps: 24),",
        1,
    );
    let path = dir.join("moving-crowd.ron");
    std::fs::write(&path, text).expect("write scene");
    path
}

/// The bunny skinned to a base joint and a head joint at 60 % of its height, the head nodding
/// 15° about Z and back twice over 4 s; the weights pass from base to head between 45 % and 75 %.
/// On the ground under the Kerner map, as the turntable is.
fn nodding_bunny(dir: &Path, root: &Path) -> std::path::PathBuf {
    let bunny = fiv::import::read_mesh(&root.join("scenes/meshes/bunny.obj")).expect("bunny");
    let (lo, hi) = bunny.bounds();
    let neck = glam::Vec3::new(
        0.5 * (lo.x + hi.x),
        lo.y + 0.6 * (hi.y - lo.y),
        0.5 * (lo.z + hi.z),
    );
    let mut bin: Vec<u8> = Vec::new();
    let floats = |bin: &mut Vec<u8>, v: &[f32]| v.iter().for_each(|x| bin.extend(x.to_le_bytes()));
    let n = bunny.positions.len();
    for p in &bunny.positions {
        floats(&mut bin, &p.to_array());
    }
    for q in &bunny.normals {
        floats(&mut bin, &q.to_array());
    }
    for _ in 0..n {
        for j in [0u16, 1, 0, 0] {
            bin.extend(j.to_le_bytes());
        }
    }
    for p in &bunny.positions {
        let h = (p.y - lo.y) / (hi.y - lo.y);
        let s = ((h - 0.45) / 0.3).clamp(0.0, 1.0);
        let w = s * s * (3.0 - 2.0 * s);
        floats(&mut bin, &[1.0 - w, w, 0.0, 0.0]);
    }
    for t in &bunny.triangles {
        for i in t {
            bin.extend(i.to_le_bytes());
        }
    }
    let ibm = glam::Mat4::from_translation(-neck).to_cols_array();
    floats(&mut bin, &glam::Mat4::IDENTITY.to_cols_array());
    floats(&mut bin, &ibm);
    floats(&mut bin, &[0.0, 1.0, 2.0, 3.0, 4.0]);
    let (s, c) = 7.5f32.to_radians().sin_cos();
    for k in 0..5 {
        let q = if k % 2 == 0 {
            [0.0, 0.0, 0.0, 1.0]
        } else {
            [0.0, 0.0, s, c]
        };
        floats(&mut bin, &q);
    }
    std::fs::write(dir.join("nodding.bin"), &bin).expect("write buffer");
    let views = [
        12 * n,
        12 * n,
        8 * n,
        16 * n,
        12 * bunny.triangles.len(),
        128,
        20,
        80,
    ];
    let mut offset = 0;
    let views: Vec<String> = views
        .iter()
        .map(|&len| {
            let v = format!(r#"{{"buffer": 0, "byteOffset": {offset}, "byteLength": {len}}}"#);
            offset += len;
            v
        })
        .collect();
    let t = 3 * bunny.triangles.len();
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0, 2]}}],
  "nodes": [{{"name": "base", "children": [1]}},
            {{"name": "head", "translation": [{}, {}, {}]}},
            {{"name": "bunny", "mesh": 0, "skin": 0}}],
  "skins": [{{"joints": [0, 1], "inverseBindMatrices": 5}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2,
      "WEIGHTS_0": 3}}, "indices": 4}}]}}],
  "animations": [{{"name": "Nod", "channels": [{{"sampler": 0, "target": {{"node": 1, "path": "rotation"}}}}],
     "samplers": [{{"input": 6, "output": 7}}]}}],
  "buffers": [{{"byteLength": {}, "uri": "nodding.bin"}}],
  "bufferViews": [{}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": {n}, "type": "VEC3",
                  "min": [{}, {}, {}], "max": [{}, {}, {}]}},
                {{"bufferView": 1, "componentType": 5126, "count": {n}, "type": "VEC3"}},
                {{"bufferView": 2, "componentType": 5123, "count": {n}, "type": "VEC4"}},
                {{"bufferView": 3, "componentType": 5126, "count": {n}, "type": "VEC4"}},
                {{"bufferView": 4, "componentType": 5125, "count": {t}, "type": "SCALAR"}},
                {{"bufferView": 5, "componentType": 5126, "count": 2, "type": "MAT4"}},
                {{"bufferView": 6, "componentType": 5126, "count": 5, "type": "SCALAR", "min": [0], "max": [4]}},
                {{"bufferView": 7, "componentType": 5126, "count": 5, "type": "VEC4"}}]}}"#,
        neck.x,
        neck.y,
        neck.z,
        bin.len(),
        views.join(", "),
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
    );
    std::fs::write(dir.join("nodding.gltf"), json).expect("write glTF");
    let scene = format!(
        r#"(version: 1,
    camera: (origin: (0.6, 1.6, 3.6), target: (-0.1, 0.6, 0.0), fov: 40.0, width: 512, height: 512),
    environment: (path: "{}", rotation_y: 20.0),
    objects: [
        (mesh: "nodding.gltf", scale: 10.0, translation: (0.0, -0.33, 0.0), albedo: (0.75, 0.75, 0.75)),
        (mesh: "{}", scale: 3.0, albedo: (0.5, 0.5, 0.5), self_shadows: false),
    ],
    fiv: (grid: "64x33x30"))"#,
        root.join("scenes/envmaps/KernerEnvLatLong.exr").display(),
        root.join("scenes/meshes/plane.obj").display()
    );
    let path = dir.join("nodding.ron");
    std::fs::write(&path, scene).expect("write scene");
    path
}

/// One scene's still and animated frames on `device`.
fn measure(name: &str, path: &Path, assets: &AssetCache, device: &FivDevice, frames: usize) {
    let mut prepared: PreparedScene =
        prepare(fiv::scene::load_scene(path).expect("scene"), Some(assets)).expect("prepare");
    let mut fiv: FivAssets = prepared.fiv_assets(assets, &()).expect("bake");
    let camera = prepared.camera(SizeOverride::default()).expect("camera");
    let range = prepared.scene.time.expect("an animated scene");
    let mut renderer = SequenceRenderer::default();
    // Still: the same instant again (nothing moves, everything kept), after one warm-up that
    // casts the maps.
    renderer
        .render(&prepared, device, &camera, &fiv)
        .expect("frame");
    let (still, still_mean) = timed(frames, |_| {
        prepared.set_time(range.start).expect("pose");
        fiv.follow(&prepared);
        renderer
            .render(&prepared, device, &camera, &fiv)
            .expect("frame");
    });
    // Animated: frame after frame of the sequence.
    let (moving, moving_mean) = timed(frames, |k| {
        prepared
            .set_time(range.time_of(k as u64 + 1))
            .expect("pose");
        fiv.follow(&prepared);
        renderer
            .render(&prepared, device, &camera, &fiv)
            .expect("frame");
    });
    // Its parts alone: posing (top level and placed triangles), and on the CPU the maps.
    let (pose, _) = timed(frames, |k| {
        prepared
            .set_time(range.time_of(k as u64 + 40))
            .expect("pose");
    });
    // Following the pose alone: grids placed (a turning object's orientations blended), the
    // lights refitted.
    let mut follow = Duration::MAX;
    for k in 0..frames {
        prepared
            .set_time(range.time_of(k as u64 + 20))
            .expect("pose");
        let start = Instant::now();
        fiv.follow(&prepared);
        follow = follow.min(start.elapsed());
    }
    let maps = if device.gpu.is_none() {
        let (maps, _) = timed(frames.min(3), |k| {
            prepared
                .set_time(range.time_of(k as u64 + 60))
                .expect("pose");
            fiv.follow(&prepared);
            let _ = prepared.fiv_renderer(&fiv).shadow_maps().len();
        });
        format!(", shadow maps cast {:.1} ms (with the pose)", ms(maps))
    } else {
        String::new()
    };
    println!(
        "| {name} | {} | {:.1} ({:.1}) | {:.1} ({:.1}) | ×{:.2} | pose {:.2} ms, follow {:.2} ms{maps} |",
        device.describe(),
        ms(still),
        ms(still_mean),
        ms(moving),
        ms(moving_mean),
        moving.as_secs_f64() / still.as_secs_f64(),
        ms(pose),
        ms(follow),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: usize = arg(&args, "--frames", 6);
    let size: u32 = arg(&args, "--size", 512);
    let gpu = !args.iter().any(|a| a == "--no-gpu");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let assets = AssetCache::open(&root.join("target/bench-cache")).expect("cache");
    let temp = tempfile::tempdir().expect("temp dir");
    let turntable = root.join("scenes/animation/turntable.ron");
    let crowd = moving_crowd(temp.path(), size);
    let nodding = nodding_bunny(temp.path(), root);
    println!(
        "| scene | device | still frame, ms: best (mean) | animated frame, ms: best (mean) | animated / still | parts |"
    );
    println!("|---|---|---|---|---|---|");
    let mut devices = vec![FivDevice::select(Backend::Cpu).expect("cpu")];
    if gpu {
        match FivDevice::select(Backend::Gpu) {
            Ok(d) => devices.push(d),
            Err(e) => eprintln!("no GPU rows: {e}"),
        }
    }
    let only: String = arg(&args, "--case", String::new());
    for device in &devices {
        if only.is_empty() || only == "turntable" {
            measure("bunny turntable", &turntable, &assets, device, frames);
        }
        if only.is_empty() || only == "crowd" {
            measure("crowd of 60, all moving", &crowd, &assets, device, frames);
        }
        if only.is_empty() || only == "nodding" {
            measure("bunny nodding (skinned)", &nodding, &assets, device, frames);
        }
    }
}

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
//! `cargo bench --bench animation` (about 2 minutes on 2 cores with lavapipe), or
//! `-- --frames 8 --size 256 --no-gpu --case turntable` (or `crowd`). Bakes go through `target/bench-cache`.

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
    }
}

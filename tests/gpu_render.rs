//! The GPU FIV renderer (wgpu on whatever adapter exists; lavapipe in CI) against its CPU twin
//! and against the ground truth, on the scenes where the method is known to be hard: one
//! occluder, two overlapping occluders, a partial occluder straddling the receiver's horizon, a
//! self-shadowing mesh, and the shipped scenes.
//!
//! These tests need an adapter. Without one they fail, unless `FIV_ALLOW_NO_GPU=1` is set, in
//! which case they say loudly that they checked nothing.

mod common;

use std::path::Path;

use common::*;
use fiv::gpu::GpuContext;
use fiv::hdr::HdrImage;
use fiv::metrics::nrmse;
use fiv::pipeline::{PreparedScene, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::gpu::GpuFivRenderer;

/// GPU against CPU: the issue's bound for every scene.
const GPU_CPU_BOUND: f64 = 1e-3;

struct Frames {
    gt: HdrImage,
    cpu: HdrImage,
    gpu: HdrImage,
    /// Per pixel: the instance the CPU's camera ray hit, and the one the GPU rasterized.
    cpu_seen: Vec<Option<usize>>,
    gpu_seen: Vec<Option<usize>>,
    /// The points whose occluders the GPU looked up (`RenderStats::shaded_shadows`).
    gpu_shaded: u64,
}

/// Writes the frames where a failing test can be looked at.
fn keep_on_failure(name: &str, f: &Frames) {
    let dir = repo().join("target/test-output").join(name);
    let _ = std::fs::create_dir_all(&dir);
    for (n, img) in [("gt", &f.gt), ("cpu", &f.cpu), ("gpu", &f.gpu)] {
        let _ = fiv::output::write_exr(&dir.join(format!("{n}.exr")), img);
    }
    let diff = fiv::metrics::difference_image(&f.cpu, &f.gpu, None);
    let _ = fiv::output::write_png(&dir.join("gpu-vs-cpu.png"), &diff);
    eprintln!("images in {}", dir.display());
    let mut d: Vec<(f32, usize)> = f
        .cpu
        .pixels
        .iter()
        .zip(&f.gpu.pixels)
        .enumerate()
        .map(|(i, (a, b))| ((*a - *b).abs().max_element(), i))
        .collect();
    d.sort_by(|a, b| b.0.total_cmp(&a.0));
    for &(e, i) in d.iter().take(6) {
        let (x, y) = (i % f.cpu.width, i / f.cpu.width);
        eprintln!(
            "  pixel ({x}, {y}): cpu {} gpu {} (|Δ| {e})",
            f.cpu.pixels[i], f.gpu.pixels[i]
        );
    }
}

fn frames(
    ctx: &GpuContext,
    p: &PreparedScene,
    assets: &fiv::assets::AssetCache,
    size: SizeOverride,
) -> Frames {
    // Every pixel's shadow shaded, on both: the blend is checked on its own
    // (`blended_shadows_match_every_pixels_and_the_twins`).
    frames_at(ctx, p, assets, size, Some(1))
}

/// The ground truth, the CPU twin and the GPU frame, both FIV renderers at `fiv.shadow_step`
/// `step` (`None`: the scene's own).
fn frames_at(
    ctx: &GpuContext,
    p: &PreparedScene,
    assets: &fiv::assets::AssetCache,
    size: SizeOverride,
    step: Option<u32>,
) -> Frames {
    let cam = p.camera(size).unwrap();
    let (gt, _) = p.render_ground_truth(&cam, GroundTruthOptions::default(), &|_| {});
    let fa = p.fiv_assets(assets, &()).unwrap();
    let mut cpu_renderer = p.fiv_renderer(&fa);
    if let Some(step) = step {
        cpu_renderer.settings.shadow_step = step;
    }
    let (cpu, _) = cpu_renderer.render(&cam, &|_| {});
    let mut renderer = GpuFivRenderer::new(ctx, &cpu_renderer).unwrap();
    let (gpu, gpu_stats) = renderer.render(&cam).unwrap();
    let gpu_seen = renderer.visible_instances().unwrap();
    let cpu_seen = (0..cam.height)
        .flat_map(|y| (0..cam.width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let d = cam.ray_direction(x as f32 + 0.5, y as f32 + 0.5);
            p.geometry.closest_hit(cam.origin, d).map(|h| h.instance)
        })
        .collect();
    Frames {
        gt,
        cpu,
        gpu,
        cpu_seen,
        gpu_seen,
        gpu_shaded: gpu_stats.shaded_shadows,
    }
}

/// At most this share of pixels may see a different surface through the rasterizer than
/// through the CPU's camera ray (silhouette slivers; measured ≤ 0.12 % on these scenes).
const VISIBILITY_MISMATCH_BOUND: f64 = 0.005;

/// Checks GPU ≈ CPU where both see the same surface, that they see different surfaces only on
/// silhouettes, and GPU ≈ ground truth within `gt_bound` over the whole image.
fn check(name: &str, f: &Frames, gt_bound: f64) {
    let bad = f
        .gpu
        .pixels
        .iter()
        .filter(|c| !c.is_finite() || c.min_element() < 0.0)
        .count();
    let (w, h) = (f.cpu.width, f.cpu.height);
    let mismatched: Vec<usize> = (0..w * h)
        .filter(|&i| f.cpu_seen[i] != f.gpu_seen[i])
        .collect();
    // A mismatch must sit on a silhouette: a neighbour sees another surface.
    let on_silhouette = |i: usize| {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        (-1..=1)
            .flat_map(|dy| (-1..=1).map(move |dx| (x + dx, y + dy)))
            .any(|(nx, ny)| {
                nx >= 0
                    && ny >= 0
                    && nx < w as i64
                    && ny < h as i64
                    && f.cpu_seen[ny as usize * w + nx as usize] != f.cpu_seen[i]
            })
    };
    let interior = mismatched.iter().filter(|&&i| !on_silhouette(i)).count();
    // Where the two see different surfaces, the GPU pixel is replaced by the reference's.
    let where_visible_agrees = |reference: &HdrImage| {
        let mut img = f.gpu.clone();
        for &i in &mismatched {
            img.pixels[i] = reference.pixels[i];
        }
        nrmse(reference, &img).unwrap()
    };
    let twin = where_visible_agrees(&f.cpu);
    let truth = where_visible_agrees(&f.gt);
    let whole = nrmse(&f.cpu, &f.gpu).unwrap();
    let share = mismatched.len() as f64 / (w * h) as f64;
    eprintln!(
        "{name}: GPU vs CPU {twin:.2e} on the same surfaces ({} of {} pixels see another, \
         whole image {whole:.2e}), GPU vs GT {truth:.4} on the same surfaces",
        mismatched.len(),
        w * h
    );
    if bad > 0
        || twin > GPU_CPU_BOUND
        || truth > gt_bound
        || share > VISIBILITY_MISMATCH_BOUND
        || interior > 0
    {
        keep_on_failure(name, f);
    }
    assert_eq!(bad, 0, "{name}: {bad} NaN/Inf/negative pixels");
    assert_eq!(
        interior, 0,
        "{name}: visibility differs away from silhouettes"
    );
    assert!(
        share <= VISIBILITY_MISMATCH_BOUND,
        "{name}: {share} of pixels see another surface"
    );
    assert!(twin <= GPU_CPU_BOUND, "{name}: GPU vs CPU NRMSE {twin}");
    assert!(
        whole <= 0.05,
        "{name}: GPU vs CPU NRMSE {whole} over the whole image"
    );
    assert!(
        truth <= gt_bound,
        "{name}: GPU vs ground truth NRMSE {truth}"
    );
}

fn scene_frames(ctx: &GpuContext, env: &str, objects: &str, fiv: &str) -> Frames {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = sphere_scene(dir.path(), env, objects, fiv);
    let (p, assets) = prepared(&path, cache.path());
    frames(ctx, &p, &assets, SizeOverride::default())
}

#[test]
fn one_occluder_over_a_plane() {
    let Some(ctx) = gpu() else { return };
    let f = scene_frames(&ctx, "kerner", SPHERE, r#"grid: "64x33x30""#);
    // CPU measured 0.0059 against ground truth (tests/fiv_render.rs).
    check("one_occluder", &f, 0.008);
}

/// `storage: F16` grids go to the device as half floats (packed pairs, `unpack2x16float`): half
/// the grid bytes, the CPU twin's image (it reads the same f16-rounded values), and within 1e-4
/// of the f32 grids' frame.
#[test]
fn f16_grids_are_uploaded_as_halves() {
    let Some(ctx) = gpu() else { return };
    let settings =
        |storage: &str| format!(r#"grid: "64x33x30", storage: {storage}, partial: CapFit"#);
    let words = |storage: &str| {
        let dir = tempfile::tempdir().unwrap();
        let cache = tempfile::tempdir().unwrap();
        let path = sphere_scene(dir.path(), "kerner", SPHERE, &settings(storage));
        let (p, assets) = prepared(&path, cache.path());
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let packed = fiv::render::gpu::layout::PackedScene::from_renderer(&p.fiv_renderer(&fa));
        // Each grid's support table stays f32 (2 KiB, shading::support).
        let support = fiv::shading::support::SUPPORT_WORDS.next_multiple_of(4);
        packed.grid_data.len() - packed.grids.len() * support
    };
    // 12 values a sample with the blocked radiance (CapFit): 12 words in f32, 6 in f16.
    let (words32, words16) = (words("F32"), words("F16"));
    assert_eq!(
        words16 * 2,
        words32,
        "grid words f16 {words16}, f32 {words32}"
    );
    let f32_frames = scene_frames(&ctx, "kerner", SPHERE, &settings("F32"));
    let f16_frames = scene_frames(&ctx, "kerner", SPHERE, &settings("F16"));
    check("f16_grids", &f16_frames, 0.008);
    let change = nrmse(&f32_frames.gpu, &f16_frames.gpu).unwrap();
    eprintln!(
        "f16 grids: {words16} words against {words32}; F16 vs F32 frame {change:.2e} on the GPU \
         ({:.2e} on the CPU)",
        nrmse(&f32_frames.cpu, &f16_frames.cpu).unwrap()
    );
    assert!(change <= 1e-4, "F16 against F32: NRMSE {change}");
    // Without the blocked radiance (RawDot) a sample's line carries its weight instead of the
    // radiance's sign bit: that path in f16 too.
    let raw = scene_frames(
        &ctx,
        "kerner",
        SPHERE,
        r#"grid: "64x33x30", storage: F16, partial: RawDot"#,
    );
    check("f16_grids_RawDot", &raw, 0.03);
}

#[test]
fn self_shadowing_mesh() {
    let Some(ctx) = gpu() else { return };
    let objects = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.8, 0)),"#;
    let f = scene_frames(&ctx, "kerner", objects, r#"grid: "64x33x30""#);
    check("self_shadowing", &f, 0.008);
}

#[test]
fn rotated_occluders_and_self_shadowing() {
    let Some(ctx) = gpu() else { return };
    // Two rotated spheres: one self-shadowing, one casting on it and on the plane, so the grid's
    // and the per-vertex FIVs' rotation into the world is exercised on both paths.
    let objects = r#"(mesh: "meshes/sphere.obj", scale: 0.4, translation: (-0.35, 0.6, 0), rotation: (20, 35, 10)),
                     (mesh: "meshes/sphere.obj", scale: 0.3, translation: (0.45, 0.45, 0.1), rotation: (-50, 120, 0), self_shadows: false),"#;
    // `rotation: Exact` (the default) bakes each rotation under the sky as it sees it: 0.0107
    // against the ground truth.
    let f = scene_frames(&ctx, "kerner", objects, r#"grid: "64x33x30""#);
    check("rotated", &f, 0.015);
    // `Approximate` is algorithms.md §1.7's: the looked-up FIV is turned with the object, as if
    // the sky turned with it: 0.045 here (the sun-lit Kerner map is far from
    // rotation-invariant). The twins agree to 3e-4 either way.
    let f = scene_frames(
        &ctx,
        "kerner",
        objects,
        r#"grid: "64x33x30", rotation: Approximate"#,
    );
    check("rotated_approximate", &f, 0.06);
}

#[test]
fn two_overlapping_occluders_in_every_overlap_mode() {
    let Some(ctx) = gpu() else { return };
    let two = r#"(mesh: "meshes/sphere.obj", scale: 0.35, translation: (-0.3, 0.6, 0), self_shadows: false),
                 (mesh: "meshes/sphere.obj", scale: 0.35, translation: (0.3, 0.6, 0), self_shadows: false),"#;
    // Ground-truth bounds from the CPU measurements: None 0.0158, CapOverlap 0.0037,
    // Multiplicative 0.0113.
    for (mode, bound) in [
        ("None", 0.02),
        ("CapOverlap", 0.006),
        ("Multiplicative", 0.015),
    ] {
        let f = scene_frames(
            &ctx,
            "uniform",
            two,
            &format!(r#"grid: "64x33x30", overlap: {mode}"#),
        );
        check(&format!("overlap_{mode}"), &f, bound);
    }
}

/// The GPU blends the occluders' shadows between block corners as its CPU twin does
/// (`fiv.shadow_step`, in powers of two up to its 8×8 tile), on films whose size is no multiple
/// of the tile, at steps that are no power of two: each frame stays within the CPU blend's
/// bound of the GPU frame that shades every pixel, within the GPU ≈ CPU bound of the twin's
/// blended frame, and differs from the dense frame (so the blend ran).
#[test]
fn blended_shadows_match_every_pixels_and_the_twins() {
    let Some(ctx) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let two = r#"(mesh: "meshes/sphere.obj", scale: 0.35, translation: (-0.3, 0.6, 0), self_shadows: false),
                 (mesh: "meshes/sphere.obj", scale: 0.35, translation: (0.3, 0.6, 0.2), self_shadows: false),"#;
    let path = sphere_scene(dir.path(), "kerner", two, r#"grid: "64x33x30""#);
    let (p, assets) = prepared(&path, cache.path());
    for width in [75, 130] {
        let size = SizeOverride {
            width: Some(width),
            height: None,
        };
        let dense = frames_at(&ctx, &p, &assets, size, Some(1));
        // The dense frame looks the occluders up at most once a pixel that sees a surface
        // (not where no occluder reaches the pixel's tile).
        let surfaces = dense.gpu_seen.iter().filter(|s| s.is_some()).count() as u64;
        assert!(
            dense.gpu_shaded > surfaces / 2 && dense.gpu_shaded <= surfaces,
            "{} of {surfaces} pixels with a surface counted",
            dense.gpu_shaded
        );
        for step in [2, 3, 4, 16] {
            let f = frames_at(&ctx, &p, &assets, size, Some(step));
            let name = format!("blend_{width}_step_{step}");
            let change = nrmse(&dense.gpu, &f.gpu).unwrap();
            eprintln!(
                "{name}: GPU against the GPU's every pixel: NRMSE {change:.2e}; points shaded \
                 {} against {}",
                f.gpu_shaded, dense.gpu_shaded
            );
            check(&name, &f, 0.01);
            assert!(
                change <= 5e-4,
                "{name}: NRMSE {change} against every pixel's"
            );
            assert!(change > 0.0, "{name}: nothing was blended");
            // The count says so too: the lattice's points and the pixels it left are fewer
            // than every pixel of the dense frame, each of which has a surface here.
            assert!(f.gpu_shaded < dense.gpu_shaded, "{name}: no point saved");
        }
    }
}

#[test]
fn partial_occluder_straddling_the_horizon_in_both_modes() {
    let Some(ctx) = gpu() else { return };
    let low = r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.25, 0), self_shadows: false),"#;
    // CPU measured RawDot 0.013, CapClip 0.0023, CapFit 0.0036 (its grids carry the blocked
    // radiance, which the GPU reads too).
    for (mode, bound) in [("RawDot", 0.017), ("CapClip", 0.004), ("CapFit", 0.004)] {
        let f = scene_frames(
            &ctx,
            "uniform",
            low,
            &format!(r#"grid: "64x33x30", partial: {mode}"#),
        );
        check(&format!("partial_{mode}"), &f, bound);
    }
}

#[test]
fn a_translated_occluder_moves_its_shadow() {
    let Some(ctx) = gpu() else { return };
    // Seen from far above through a narrow field (nearly orthographic), the plane at y = 0 moves
    // by exactly `shift` pixels when the sphere moves by `shift` pixel widths.
    let top = |dx: f32| {
        let dir = tempfile::tempdir().unwrap();
        let cache = tempfile::tempdir().unwrap();
        let objects = SPHERE.replace(
            "translation: (0, 0.8, 0)",
            &format!("translation: ({dx}, 0.8, 0)"),
        );
        let path = sphere_scene(dir.path(), "kerner", &objects, r#"grid: "32x17x15""#);
        // The FIV path alone: the Kerner sun's shadow filter turns its taps per pixel, and the
        // shifted image puts other pixels over the same shadow.
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace(
                "camera: (origin: (0, 2.2, 3.2), target: (0, 0.3, 0), fov: 50, width: 48, height: 36)",
                "camera: (origin: (0, 400, 0), target: (0, 0, 0), up: (0, 0, -1), fov: 0.4, width: 64, height: 64)",
            )
            .replace("environment: (", "environment: (lights: (extract: None), ");
        std::fs::write(&path, text).unwrap();
        let (p, assets) = prepared(&path, cache.path());
        frames(&ctx, &p, &assets, SizeOverride::default())
    };
    let shift = 8;
    let px = 2.0 * 400.0 * 0.2f32.to_radians().tan() / 64.0;
    let (a, b) = (top(0.0), top(shift as f32 * px));
    let plane = Some(1);
    let mut worst = 0.0f32;
    let mut compared = 0;
    for y in 0..64 {
        for x in 0..64 - shift {
            let (i, j) = (y * 64 + x, y * 64 + x + shift);
            if a.gpu_seen[i] == plane && b.gpu_seen[j] == plane {
                let (pa, pb) = (a.gpu.pixels[i], b.gpu.pixels[j]);
                worst = worst.max((pa - pb).abs().max_element() / pa.max_element());
                compared += 1;
            }
        }
    }
    // Half the plane pixels lie in the shadow's reach (ρ_max = 8 R = 4 units, image 2.8 wide).
    assert!(compared > 2000, "{compared} plane pixels compared");
    // Measured: 1e-4 relative (float rounding of the two placements).
    assert!(
        worst < 2e-3,
        "shadow moved with the occluder up to {worst} relative"
    );
}

#[test]
#[ignore = "heavy tier (about 20 s): CI runs it, as `cargo test --release -- --include-ignored` does"]
fn shipped_scenes_match_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let cache = tempfile::tempdir().unwrap();
    for (name, size, gt_bound) in [
        // tiny.ron at its own 64×48; the bunny at 96×72 to keep the ground truth short.
        // Measured against ground truth: tiny 0.0012, bunny 0.0018 (0.0019 before CapFit was
        // bounded by what can come from below the horizon, docs/accuracy.md fix 15).
        ("tiny", SizeOverride::default(), 0.003),
        (
            "bunny",
            SizeOverride {
                width: Some(96),
                height: None,
            },
            0.003,
        ),
        // Textured (glTF base-colour textures, mip-mapped): the albedo lookups must agree too.
        // Measured GPU vs CPU 3.0e-4 and 3.8e-4; against ground truth 0.0028 and 0.0017 (the
        // box 0.0036 with its CapFit unbounded: the GPU's bound is what keeps it with the CPU's,
        // 3.4e-3 apart without it).
        (
            "materials/box_textured",
            SizeOverride {
                width: Some(128),
                height: None,
            },
            0.0045,
        ),
        (
            "materials/duck",
            SizeOverride {
                width: Some(128),
                height: None,
            },
            0.003,
        ),
    ] {
        let (p, assets) = prepared(&scenes().join(format!("{name}.ron")), cache.path());
        let f = frames(&ctx, &p, &assets, size);
        check(name, &f, gt_bound);
        // And as a user renders it: both twins blending at the scene's own step.
        let f = frames_at(&ctx, &p, &assets, size, None);
        check(&format!("{name} (blended)"), &f, gt_bound);
    }
}

#[test]
fn missing_adapter_is_an_error_under_gpu_and_a_fallback_under_auto() {
    // The Metal backend never exists on this platform: no adapter.
    let run = |backend: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_fiv"))
            .args(["render", "-q", "--backend", backend, "--width", "16"])
            .arg(scenes().join("tiny.ron"))
            .arg("-o")
            .arg(Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("noadapter-{backend}")))
            .arg("--cache-dir")
            .arg(Path::new(env!("CARGO_TARGET_TMPDIR")).join("noadapter-cache"))
            .env(
                "WGPU_BACKEND",
                if cfg!(target_os = "macos") {
                    "dx12"
                } else {
                    "metal"
                },
            )
            .output()
            .unwrap()
    };
    let gpu = run("gpu");
    let err = String::from_utf8_lossy(&gpu.stderr);
    assert!(!gpu.status.success());
    assert!(err.contains("no GPU adapter found"), "{err}");
    assert!(err.contains("--backend cpu"), "{err}");
    let auto = run("auto");
    let err = String::from_utf8_lossy(&auto.stderr);
    assert!(auto.status.success(), "{err}");
    assert!(
        err.contains("no GPU adapter found") && err.contains("rendering on the CPU"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&auto.stdout).contains("fiv (cpu)"));
}

#[test]
fn an_occluder_cut_at_its_data_reach_matches_the_cpu() {
    let Some(ctx) = gpu() else { return };
    // The CPU test cuts this sphere at 6.2 R (tests/fiv_render.rs): the GPU's lookups and tile
    // lists must stop at the same shell.
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let fiv = r#"grid: "64x33x30", reach_tolerance: 0.05"#;
    let path = sphere_scene(dir.path(), "uniform", SPHERE, fiv);
    let (p, assets) = prepared(&path, cache.path());
    let f = frames(&ctx, &p, &assets, SizeOverride::default());
    // Measured 0.0024 against the ground truth.
    check("cut_reach", &f, 0.004);
    // And it is the cut the GPU matches, not the full reach: the two CPU frames differ by more
    // than the GPU differs from the cut one (measured 1.6e-4 against 9.0e-4).
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let mut full = p.fiv_renderer(&fa);
    full.settings.shadow_step = 1;
    full.grids[0].reach = fiv::shading::occlusion::Reach::full(&full.grids[0].grid);
    let (full, _) = full.render(&p.camera(SizeOverride::default()).unwrap(), &|_| {});
    // Where the two see different surfaces (silhouettes), the GPU pixel is the reference's.
    let against = |reference: &HdrImage| {
        let mut gpu = f.gpu.clone();
        for i in (0..gpu.pixels.len()).filter(|&i| f.cpu_seen[i] != f.gpu_seen[i]) {
            gpu.pixels[i] = reference.pixels[i];
        }
        nrmse(reference, &gpu).unwrap()
    };
    let (to_cut, to_full) = (against(&f.cpu), against(&full));
    eprintln!("cut_reach: GPU vs CPU cut {to_cut:.2e}, vs CPU full reach {to_full:.2e}");
    assert!(
        to_cut * 2.0 < to_full,
        "GPU vs cut {to_cut}, vs full reach {to_full}"
    );
}

/// The lights' shadow maps are drawn with a renderer's first frame and kept, and their min/max
/// pyramids built with its second: the second frame, from another camera, draws no maps and
/// answers most lit pixels from the pyramid, and it is to the bit the frame a fresh renderer
/// draws for that camera (maps and all, every filter tap taken).
#[test]
fn shadow_maps_drawn_once_serve_every_later_camera() {
    let Some(ctx) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = sphere_scene(dir.path(), "kerner", SPHERE, r#"grid: "32x17x15""#);
    let (p, assets) = prepared(&path, cache.path());
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let cpu = p.fiv_renderer(&fa);
    assert!(
        cpu.lights.iter().any(|l| l.frame.is_some()),
        "the Kerner sun is split off and casts into a shadow map"
    );
    let first = p.camera(SizeOverride::default()).unwrap();
    let moved = fiv::render::Camera::look_at(
        glam::Vec3::new(1.6, 1.4, 2.4),
        glam::Vec3::new(0.0, 0.2, 0.0),
        glam::Vec3::Y,
        55.0,
        first.width,
        first.height,
    );
    let mut kept = GpuFivRenderer::new(&ctx, &cpu).unwrap();
    let (a, _) = kept.render(&first).unwrap();
    let (later, _) = kept.render(&moved).unwrap();
    let (fresh, _) = GpuFivRenderer::new(&ctx, &cpu)
        .unwrap()
        .render(&moved)
        .unwrap();
    assert_ne!(
        a.pixels, later.pixels,
        "the second camera sees another frame"
    );
    let differ = later
        .pixels
        .iter()
        .zip(&fresh.pixels)
        .filter(|(x, y)| x != y)
        .count();
    assert_eq!(
        differ, 0,
        "{differ} pixels of the frame that used the pyramid differ from the taps' frame"
    );
    // And that frame has the sun's shadow: its light term is the CPU twin's, whose maps are
    // ray-cast.
    kept.set_terms(fiv::render::LightTerms::Lights);
    let (gpu_lights, _) = kept.render(&moved).unwrap();
    let mut cpu = cpu;
    cpu.terms = fiv::render::LightTerms::Lights;
    let (cpu_lights, _) = cpu.render(&moved, &|_| {});
    // Measured 1.6e-4 (silhouettes included); 1.7e-2 had the maps been lost after the first
    // frame.
    let change = nrmse(&cpu_lights, &gpu_lights).unwrap();
    eprintln!("light term GPU vs CPU {change:.2e}");
    assert!(
        change <= GPU_CPU_BOUND,
        "light term GPU vs CPU NRMSE {change}"
    );
}

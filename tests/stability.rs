//! The stability suite: one scene in `scenes/stability/` per known failure mode of the methods
//! (algorithms.md §1.14 and §3.5). Each test states the bound it holds against the brute-force
//! ground truth and fails past it; every frame, CPU and GPU, must be free of NaN, Inf and
//! negative values. Measured values and the thesis's figures: docs/stability.md.

mod common;

use std::path::PathBuf;
use std::sync::OnceLock;

use common::*;
use fiv::assets::AssetCache;
use fiv::hdr::HdrImage;
use fiv::metrics::nrmse;
use fiv::pipeline::{prepare, FivAssets, PreparedScene, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::gpu::GpuFivRenderer;
use fiv::scene::{load_scene, FivDesc, OverlapMode, PartialMode, RotationMode};
use glam::Vec3;

/// One cache for the whole suite (scenes share grids; the cache is safe for parallel tests).
fn cache() -> &'static AssetCache {
    static DIR: OnceLock<(tempfile::TempDir, AssetCache)> = OnceLock::new();
    &DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let cache = AssetCache::open(dir.path()).unwrap();
        (dir, cache)
    })
    .1
}

/// The FIV path alone: no lights split off the map.
fn fiv_only(d: &mut fiv::scene::SceneDesc) {
    d.environment.lights.extract = fiv::scene::LightExtraction::None;
}

fn scene(name: &str) -> PathBuf {
    scenes().join("stability").join(format!("{name}.ron"))
}

struct Loaded {
    prepared: PreparedScene,
    fiv: FivAssets,
    gt: HdrImage,
}

fn load(name: &str) -> Loaded {
    load_with(name, |_| {})
}

/// `load` with the scene's settings changed before anything is baked.
fn load_with(name: &str, change: impl Fn(&mut fiv::scene::SceneDesc)) -> Loaded {
    load_at(name, None, change)
}

/// [`load_with`], posed at `t` seconds as a frame of its sequence is: baked for the whole
/// time range, then moved (`PreparedScene::set_time`, `FivAssets::follow`).
fn load_at(name: &str, t: Option<f64>, change: impl Fn(&mut fiv::scene::SceneDesc)) -> Loaded {
    let mut resolved = load_scene(&scene(name)).unwrap();
    change(&mut resolved.desc);
    let mut prepared = prepare(resolved, Some(cache())).unwrap();
    let mut fiv = prepared.fiv_assets(cache(), &()).unwrap();
    if let Some(t) = t {
        prepared.set_time(t).unwrap();
        fiv.follow(&prepared);
    }
    let cam = prepared.camera(SizeOverride::default()).unwrap();
    // A map with lights split off has them traced at the map's own resolution (the scenes'
    // 16² faces would smear a 1.5° sun over 6°); the rest of it is on the scene's cube.
    let (gt, _) = prepared.render_ground_truth(&cam, GroundTruthOptions::default(), &|_| {});
    assert_clean(&gt, name, "ground truth");
    Loaded { prepared, fiv, gt }
}

fn assert_clean(image: &HdrImage, scene: &str, what: &str) {
    let bad = image
        .pixels
        .iter()
        .filter(|c| !c.is_finite() || c.min_element() < 0.0)
        .count();
    assert_eq!(
        bad, 0,
        "{scene}: {what} has {bad} NaN, Inf or negative pixels"
    );
}

/// The FIV frame under `settings` on the CPU, and on the GPU (which must be clean too).
fn render(l: &Loaded, name: &str, settings: &FivDesc) -> HdrImage {
    let mut cpu = l.prepared.fiv_renderer(&l.fiv);
    cpu.settings = settings.clone();
    let cam = l.prepared.camera(SizeOverride::default()).unwrap();
    let (image, _) = cpu.render(&cam, &|_| {});
    assert_clean(&image, name, "CPU FIV frame");
    if let Some(ctx) = gpu() {
        let (gpu_image, _) = GpuFivRenderer::new(&ctx, &cpu)
            .unwrap()
            .render(&cam)
            .unwrap();
        assert_clean(&gpu_image, name, "GPU FIV frame");
        // Where rasterization and ray casting see the same surface the twins agree (see
        // tests/gpu_render.rs); here only the frame-wide error is bounded.
        match nrmse(&image, &gpu_image) {
            Ok(e) => assert!(e < 0.02, "{name}: GPU vs CPU NRMSE {e}"),
            // A constant frame (an all-zero map): the twins must match exactly.
            Err(_) => assert_eq!(image.pixels, gpu_image.pixels, "{name}: GPU vs CPU"),
        }
    }
    image
}

/// NRMSE of the scene's own settings, with `change` applied.
fn error(l: &Loaded, name: &str, change: impl Fn(&mut FivDesc)) -> f64 {
    let mut settings = l.prepared.scene.desc.fiv.clone();
    change(&mut settings);
    let e = nrmse(&l.gt, &render(l, name, &settings)).unwrap();
    eprintln!("{name} {settings:?}: NRMSE {e:.4}");
    e
}

#[test]
fn point_light() {
    // One lit texel, split off the map as a disc light the size of its texel and shadowed by its
    // shadow map: 0.0040 (0.0068 against a ground truth on a 6×128² cube, which blurred it). The FIV path alone blurred
    // the shadow edge over a grid cell: 0.042 (thesis, bunny at 256x129x30: 0.1).
    let l = load("point_light");
    let e = error(&l, "point_light", |_| {});
    assert!(e < 0.01, "NRMSE {e}");
}

#[test]
fn sun_like_map() {
    // The 1.5° sun split off as a light: measured 0.0039 (the FIV path alone: 0.030).
    let l = load("sun");
    let e = error(&l, "sun", |_| {});
    assert!(e < 0.006, "NRMSE {e}");
}

#[test]
fn concave_occluder_that_does_not_shadow_itself_under_a_sun() {
    // The bunny with `self_shadows: false` under the 1.5° sun: its map keeps the nearest caster
    // past the bunny where the bunny is nearest, so the bunny is not shadowed by itself (the
    // ground truth's rays skip it). Measured 0.0048; with one depth a texel, where the bunny
    // shadowed itself, 0.049.
    let l = load("sun_concave");
    let e = error(&l, "sun_concave", |_| {});
    assert!(e < 0.01, "NRMSE {e}");
}

#[test]
fn partial_occluder_every_mode() {
    let l = load("straddle");
    let raw = error(&l, "straddle", |s| s.partial = PartialMode::RawDot);
    let clip = error(&l, "straddle", |s| s.partial = PartialMode::CapClip);
    // Measured RawDot 0.0049, CapClip 0.0118. Under this overcast sky the light blocked below
    // the receivers' horizon is the dark ground's, but CapClip models the blocked light as
    // uniform over the bounding cap (§1.8), so it adds back too much and over-darkens the contact
    // ring: the reverse of the Kerner map's bright surroundings, where CapClip is 5× better
    // (tests/fiv_render.rs). Both stay bounded and non-negative.
    assert!(raw < 0.0065, "RawDot NRMSE {raw}");
    assert!(clip < 0.015, "CapClip NRMSE {clip}");
    // CapFit fits the cap to the light actually blocked (its grids carry the blocked radiance):
    // the dark ground adds nothing to it, so the fitted cap sits above the horizon and the
    // shadow is the raw dot product's. Measured 0.0051.
    let fitted = load_with("straddle", |d| d.fiv.partial = PartialMode::CapFit);
    let fit = error(&fitted, "straddle", |_| {});
    eprintln!("straddle: RawDot {raw:.4}, CapClip {clip:.4}, CapFit {fit:.4}");
    assert!(fit < 0.0065 && fit < clip / 2.0, "CapFit NRMSE {fit}");
}

fn overlap_modes(name: &str, bounds: [f64; 3]) -> [f64; 3] {
    // The FIV path alone: the overlap terms are what is measured (a sun split off as a light
    // leaves them little to do).
    let l = load_with(name, fiv_only);
    let modes = [
        OverlapMode::None,
        OverlapMode::CapOverlap,
        OverlapMode::Multiplicative,
    ];
    let errors = modes.map(|m| error(&l, name, |s| s.overlap = m));
    for ((m, e), b) in modes.iter().zip(errors).zip(bounds) {
        assert!(e < b, "{name} {m:?}: NRMSE {e} (bound {b})");
    }
    errors
}

#[test]
fn two_overlapping_occluders_every_mode() {
    // Measured None 0.020, CapOverlap 0.013, Multiplicative 0.014.
    let [none, cap, _] = overlap_modes("overlap2", [0.025, 0.016, 0.018]);
    assert!(cap < none, "CapOverlap {cap} vs None {none}");
}

#[test]
fn five_overlapping_occluders_under_a_sun_every_mode() {
    // Measured None 0.052, CapOverlap 0.037, Multiplicative 0.043. Subtracting every occluder's
    // share of the same sun double-counts it; the corrections keep the shadow from going black.
    let [none, cap, _] = overlap_modes("overlap5", [0.065, 0.046, 0.054]);
    assert!(cap < none, "CapOverlap {cap} vs None {none}");
}

#[test]
fn receiver_inside_rho_min() {
    // The ground in the torus's hole is closer to the grid's centre than ρ_min: lookups clamp
    // to the first shell. Measured 0.026.
    let l = load("contact");
    let e = error(&l, "contact", |_| {});
    assert!(e < 0.033, "NRMSE {e}");
}

#[test]
fn receiver_beyond_rho_max_has_no_ring() {
    let l = load("far_field");
    let frame = render(&l, "far_field", &l.prepared.scene.desc.fiv);
    let e = nrmse(&l.gt, &frame).unwrap();
    // Measured 0.0039.
    assert!(e < 0.005, "NRMSE {e}");
    // Where the grid stops (ρ = ρ_max = 8 R = 1.2 from the centre) neighbouring ground pixels
    // must step no more than the ground truth does there: no ring. Ground points come from the
    // camera rays meeting y = 0.
    let cam = l.prepared.camera(SizeOverride::default()).unwrap();
    let centre = Vec3::new(0.0, 0.35, 0.0);
    let rho_max = 8.0 * 0.15;
    let rho = |x: usize, y: usize| {
        let d = cam.ray_direction(x as f32 + 0.5, y as f32 + 0.5);
        (d.y < 0.0).then(|| (cam.origin + d * (-cam.origin.y / d.y) - centre).length())
    };
    let lum =
        |img: &HdrImage, x: usize, y: usize| img.pixels[y * cam.width + x].element_sum() / 3.0;
    let (mut worst, mut pairs) = (0.0f32, 0);
    for y in 0..cam.height {
        for x in 0..cam.width - 1 {
            let (Some(a), Some(b)) = (rho(x, y), rho(x + 1, y)) else {
                continue;
            };
            if (a - rho_max) * (b - rho_max) > 0.0 {
                continue;
            }
            let step = |img: &HdrImage| (lum(img, x + 1, y) - lum(img, x, y)).abs();
            let value = lum(&l.gt, x, y);
            // Only where the ground truth itself is smooth (not across the sphere's outline).
            if step(&l.gt) > 0.01 * value {
                continue;
            }
            worst = worst.max((step(&frame) - step(&l.gt)) / value);
            pairs += 1;
        }
    }
    assert!(pairs > 20, "only {pairs} pixel pairs straddle ρ_max");
    // Measured 0.0008 with the fade; a hard cut-off at ρ_max steps 0.0041 here.
    eprintln!("far_field: worst extra step across ρ_max {worst:.4} over {pairs} pairs");
    assert!(
        worst < 0.002,
        "a ring at ρ_max: extra step {worst} of the pixel value"
    );
}

#[test]
fn thin_two_sided_card() {
    // A zero-thickness card: each side now has its own self-shadow FIVs (the back's baked from
    // x − εN, its lower hemisphere blocked by the card), and its rotation is baked exactly.
    // Measured 0.0183 (0.076 with one FIV a vertex and the rotation approximated).
    let l = load("thin");
    let e = error(&l, "thin", |_| {});
    assert!(e < 0.025, "NRMSE {e}");
}

#[test]
fn open_mesh() {
    // The inside of an open bowl: seen from inside it shows its backs, which have their own
    // self-shadow FIVs now (the front's made them black where the ground truth is lit).
    // Measured 0.0272 (0.136 before).
    let l = load("open_mesh");
    let e = error(&l, "open_mesh", |_| {});
    assert!(e < 0.035, "NRMSE {e}");
}

#[test]
fn occluder_rotated_against_the_map() {
    // The FIV path alone: the grid baked unrotated turns with the box, so the sun shadow turns
    // with it (§1.7's documented approximation). Measured 0.154.
    let l = load_with("rotated", fiv_only);
    let e = error(&l, "rotated", |_| {});
    assert!(e < 0.18, "NRMSE {e}");
    // `rotation: Exact` bakes the grid under the sky as the turned box sees it: the shadow
    // lands where it should. Measured 0.032, the sun map's own level (`sun` alone: 0.030).
    let exact = load_with("rotated", |d| {
        fiv_only(d);
        d.fiv.rotation = RotationMode::Exact;
    });
    let e_exact = error(&exact, "rotated", |_| {});
    assert!(e_exact < 0.05, "Exact: NRMSE {e_exact}");
    assert!(e_exact < e / 3.0, "Exact {e_exact} vs Approximate {e}");
    // With the sun split off (the default) its shadow is the light's, right in either mode:
    // measured 0.0040.
    let split = load("rotated");
    let e_split = error(&split, "rotated", |_| {});
    assert!(e_split < 0.006, "lights: NRMSE {e_split}");
}

#[test]
fn occluder_turning_against_the_map() {
    // The FIV path alone (the sun not split off: its shadow is the grid's). Half way between
    // two of the baked orientations (52.5°, between 45° and 60°) the blend of the two stays
    // near the error of a bake at that angle (`rotated`: 0.032 at 60°), where the grid turned
    // with the box (`Approximate`) casts the sun's shadow the wrong way. Measured 0.036
    // blended, 0.144 turned.
    let t = Some(14.0 / 12.0);
    let blended = load_at("turning", t, fiv_only);
    let e = error(&blended, "turning", |_| {});
    let turned = load_at("turning", t, |d| {
        fiv_only(d);
        d.fiv.rotation = RotationMode::Approximate;
    });
    let e_turned = error(&turned, "turning", |_| {});
    assert!(e < 0.045, "blended: NRMSE {e}");
    assert!(e < e_turned / 3.0, "blended {e} vs Approximate {e_turned}");
}

#[test]
fn occluders_passing_close() {
    // The FIV path alone, CapOverlap: the frame before the closest approach and the closest
    // (a 2 cm gap), against `overlap2`'s still pair (0.013). Measured 0.0117 and 0.0106.
    for t in [0.75, 1.0] {
        let l = load_at("close_pass", Some(t), fiv_only);
        let e = error(&l, "close_pass", |_| {});
        assert!(e < 0.015, "t = {t}: NRMSE {e}");
    }
}

#[test]
fn zero_area_mesh_is_refused_with_its_name() {
    let scene = load_scene(&scene("zero_area")).unwrap();
    let err = prepare(scene, Some(cache()))
        .err()
        .expect("a zero-area mesh must be refused");
    let text = err.to_string();
    assert!(text.contains("meshes/degenerate.obj"), "{text}");
    assert!(
        text.contains("all 3 triangles are degenerate (zero area)"),
        "{text}"
    );
}

#[test]
fn all_zero_map_renders_exactly_zero() {
    let l = load("zero_env");
    assert!(l.gt.pixels.iter().all(|c| *c == Vec3::ZERO));
    let frame = render(&l, "zero_env", &l.prepared.scene.desc.fiv);
    assert!(frame.pixels.iter().all(|c| *c == Vec3::ZERO));
    // NRMSE is undefined against a constant reference, and says so.
    assert_eq!(
        nrmse(&l.gt, &frame).unwrap_err(),
        "the reference image is constant: NRMSE is undefined"
    );
}

#[test]
fn map_with_nan_inf_and_negative_texels() {
    let l = load("bad_env");
    let warning = l.prepared.warnings.join("\n");
    assert!(
        warning.contains("153 negative, 150 NaN and 101 infinite channel values clamped to 0"),
        "{warning}"
    );
    // Measured 0.0018: what is left is a smooth sky.
    let e = error(&l, "bad_env", |_| {});
    assert!(e < 0.0025, "NRMSE {e}");
}

#[test]
fn all_zero_photograph_through_every_tone_mapper() {
    use fiv::tonemap::{tonemap, Operator, TonemapParams};
    let image = hdr_image(&scenes().join("stability/black.exr"));
    let gpu = gpu();
    let mapper = gpu
        .as_ref()
        .map(|c| fiv::tonemap::gpu::GpuTonemapper::new(c).unwrap());
    for op in [Operator::Global, Operator::Local, Operator::Selective] {
        let p = TonemapParams {
            operator: op,
            ..TonemapParams::default()
        };
        let cpu = tonemap(&image, &p).display;
        assert!(
            cpu.pixels.iter().all(|c| *c == Vec3::ZERO),
            "{op:?} on the CPU"
        );
        if let Some(m) = &mapper {
            let g = m.tonemap(&image, &p).unwrap().display;
            assert!(
                g.pixels.iter().all(|c| *c == Vec3::ZERO),
                "{op:?} on the GPU"
            );
        }
    }
}

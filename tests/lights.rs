//! Lights split from the environment map (issue #15): a sphere's sun shadow against the
//! geometry of two spherical caps, the split against the ground truth of the whole map, the
//! GPU against its CPU twin, and the scene syntax.

mod common;

use common::*;
use fiv::metrics::nrmse;
use fiv::pipeline::SizeOverride;
use fiv::render::cpu::GroundTruthOptions;
use fiv::shading::occlusion::Cap;
use fiv::shading::overlap::cap_intersection;
use glam::Vec3;

/// Sun radius (degrees) and radiance of the test map, over a dim uniform sky.
const SUN_DEG: f32 = 3.0;
const SUN: f32 = 500.0;
const SKY: f32 = 0.05;

/// A scene folder: a sphere of radius 0.5 centred 1.0 over the plane, lit by a sky with a sun
/// at the zenith, with `lights` as the environment's `lights` field.
fn sun_scene(dir: &std::path::Path, lights: &str) -> std::path::PathBuf {
    sun_scene_over(
        dir,
        lights,
        "scale: 3, casts_shadows: false, self_shadows: false",
    )
}

/// [`sun_scene`] with `ground` as the plane's fields.
fn sun_scene_over(dir: &std::path::Path, lights: &str, ground: &str) -> std::path::PathBuf {
    copy_mesh(dir, "sphere.obj");
    copy_mesh(dir, "plane.obj");
    sun_scene_of(
        dir,
        lights,
        &format!(
            r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 1.0, 0)),
               (mesh: "meshes/plane.obj", {ground})"#
        ),
    )
}

/// A scene of `objects` (meshes already in `dir`) under the sun map, `lights` as for
/// [`sun_scene`].
fn sun_scene_of(dir: &std::path::Path, lights: &str, objects: &str) -> std::path::PathBuf {
    std::fs::create_dir_all(dir.join("envmaps")).unwrap();
    let (w, h) = (1024, 512);
    let cos_sun = SUN_DEG.to_radians().cos();
    write_latlong_exr(&dir.join("envmaps/sun.exr"), w, h, |i, j| {
        let d = fiv::env::latlong_to_direction(
            (i as f32 + 0.5) / w as f32,
            (j as f32 + 0.5) / h as f32,
        );
        Vec3::splat(if d.y >= cos_sun { SUN } else { SKY })
    });
    write(
        dir,
        "scene.ron",
        &format!(
            r#"(version: 1,
                camera: (origin: (0, 2.6, 2.6), target: (0, 0.4, 0), fov: 50, width: 64, height: 48),
                environment: (path: "envmaps/sun.exr", cube_size: 32{lights}),
                fiv: (grid: "64x33x30"),
                objects: [{objects}])"#
        ),
    )
}

#[test]
fn a_zenith_sun_is_extracted_with_its_size_and_energy() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let (p, _) = prepared(&sun_scene(dir.path(), ""), cache.path());
    assert_eq!(p.env.lights.len(), 1, "{:?}", p.extraction.summary());
    let l = p.env.lights[0];
    assert!(
        l.direction.angle_between(Vec3::Y).to_degrees() < 0.05,
        "{l:?}"
    );
    // On a 512-row map the texels whose centres lie within 3° of the zenith are 9 whole rows:
    // the map's disc ends at 9 × 0.352° = 3.16°, the radius the moments find.
    let map_disc: f32 = 9.0 * 180.0 / 512.0;
    assert!((l.radius.to_degrees() - map_disc).abs() < 0.03, "{l:?}");
    // What a horizontal surface gets from the map's disc, `L π sin²α`.
    let sun_e = SUN * std::f32::consts::PI * map_disc.to_radians().sin().powi(2);
    let got = l.irradiance(Vec3::Y).x;
    assert!((got / sun_e - 1.0).abs() < 0.02, "{got} vs {sun_e}");
}

/// The first light's visible fraction at `at` on instance `instance` (a surface facing +Y),
/// averaged over the tap rotations of `side²` pixels.
fn mean_visibility(r: &fiv::render::cpu::FivRenderer, at: Vec3, instance: usize, side: u32) -> f32 {
    let sum: f32 = (0..side * side)
        .map(|k| {
            let pixel = [k % side, k / side];
            r.light_irradiance((at, Vec3::Y, Vec3::Y), instance, pixel)
                .x
        })
        .sum();
    sum / (side * side) as f32 / r.lights[0].light.irradiance(Vec3::Y).x
}

/// NRMSE of the GPU's frame of `p` against the CPU twin `r`'s.
fn gpu_against_cpu(
    ctx: &fiv::gpu::GpuContext,
    p: &fiv::pipeline::PreparedScene,
    r: &fiv::render::cpu::FivRenderer,
) -> f64 {
    let cam = p.camera(SizeOverride::default()).unwrap();
    let (cpu_img, _) = r.render(&cam, &|_| {});
    let (gpu_img, _) = fiv::render::gpu::GpuFivRenderer::new(ctx, r)
        .unwrap()
        .render(&cam)
        .unwrap();
    nrmse(&cpu_img, &gpu_img).unwrap()
}

/// The disc's visible fraction from a plane point, by the geometry of two caps: the sun's and
/// the sphere's as seen from there.
fn analytic_visibility(x: f32, sun_radius: f32) -> f32 {
    let p = Vec3::new(x, 0.0, 0.0);
    let sun = Cap::new(p, p + Vec3::Y * 1e6, 1e6 * sun_radius.tan());
    let sphere = Cap::new(p, Vec3::new(0.0, 1.0, 0.0), 0.5);
    1.0 - cap_intersection(&sun, &sphere) / sun.solid_angle()
}

#[test]
fn a_spheres_sun_shadow_lands_where_geometry_says_with_its_penumbra() {
    let dir = tempfile::tempdir().unwrap();
    assert_sun_shadow_as_geometry_says(&sun_scene(dir.path(), ""));
}

/// The same shadow on a ground 200 times wider (1,200 units) that casts shadows too (and is
/// flat, so shadows nothing of itself): the light's map stays over the sphere, the only caster
/// that can shadow something. Over the whole ground its texels would be 1.2 units wide, wider
/// than the sphere, and the shadow would be lost.
#[test]
fn a_wide_shadow_casting_ground_leaves_a_small_shadow_as_sharp() {
    let dir = tempfile::tempdir().unwrap();
    assert_sun_shadow_as_geometry_says(&sun_scene_over(dir.path(), "", "scale: 600"));
}

/// The sun shadow of the sphere of `scene` ([`sun_scene`]) on the plane: its edge, its
/// penumbra's width and its visibility against the geometry of two spherical caps.
fn assert_sun_shadow_as_geometry_says(scene: &std::path::Path) {
    let cache = tempfile::tempdir().unwrap();
    let (p, assets) = prepared(scene, cache.path());
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let r = p.fiv_renderer(&fa);
    let light = p.env.lights[0];
    // The PCSS visibility at a plane point, averaged over the tap rotations of 64 pixels.
    let measured = |x: f32| mean_visibility(&r, Vec3::new(x, 0.0, 0.0), 1, 8);
    let xs: Vec<f32> = (0..=60).map(|k| k as f32 * 0.015).collect();
    let truth: Vec<f32> = xs
        .iter()
        .map(|&x| analytic_visibility(x, light.radius))
        .collect();
    let got: Vec<f32> = xs.iter().map(|&x| measured(x)).collect();
    let (mut worst, mut sum) = (0.0f32, 0.0f32);
    for (t, g) in truth.iter().zip(&got) {
        worst = worst.max((t - g).abs());
        sum += (t - g).abs();
    }
    let crossing = |v: &[f32], level: f32| -> f32 {
        let k = (v.iter().position(|&y| y >= level))
            .filter(|&k| k > 0)
            .unwrap_or_else(|| panic!("visibility does not rise through {level}: {v:?}"));
        let (a, b) = (v[k - 1], v[k]);
        xs[k - 1] + (level - a) / (b - a) * (xs[k] - xs[k - 1])
    };
    let (mid_t, mid_g) = (crossing(&truth, 0.5), crossing(&got, 0.5));
    let width_t = crossing(&truth, 0.9) - crossing(&truth, 0.1);
    let width_g = crossing(&got, 0.9) - crossing(&got, 0.1);
    eprintln!(
        "sun shadow: edge at {mid_g:.4} (geometry {mid_t:.4}), penumbra 10–90 % {width_g:.4} \
         (geometry {width_t:.4}); visibility error max {worst:.3} mean {:.4}",
        sum / xs.len() as f32
    );
    // Measured: edge 0.4993 against 0.4991, penumbra 0.0847 against 0.0767 (PCSS's mean
    // blocker distance widens it), visibility off by 0.050 at most, 0.0029 on average.
    assert!((mid_g - mid_t).abs() < 0.01, "edge {mid_g} vs {mid_t}");
    assert!(
        (width_g / width_t - 1.0).abs() < 0.3,
        "penumbra {width_g} vs {width_t}"
    );
    let mean = sum / xs.len() as f32;
    assert!(worst < 0.12 && mean < 0.02, "max {worst}, mean {mean}");
}

#[test]
#[ignore = "heavy tier (about 20 s): CI runs it, as `cargo test --release -- --include-ignored` does"]
fn split_lighting_matches_the_whole_maps_ground_truth() {
    let cache = tempfile::tempdir().unwrap();
    let mut errors = Vec::new();
    for lights in ["", ", lights: (extract: None)"] {
        let dir = tempfile::tempdir().unwrap();
        let (p, assets) = prepared(&sun_scene(dir.path(), lights), cache.path());
        let cam = p.camera(SizeOverride::default()).unwrap();
        // The ground truth's own cube fine enough to resolve the 3° sun (texels under 1°).
        let options = GroundTruthOptions {
            cube_size: Some(128),
            ..GroundTruthOptions::default()
        };
        let (gt, _) = p.render_ground_truth(&cam, options, &|_| {});
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let (img, _) = p.render_fiv(&cam, &fa, &|_| {});
        errors.push(nrmse(&gt, &img).unwrap());
    }
    eprintln!(
        "zenith sun: NRMSE with the light split off {:.4}, without {:.4}",
        errors[0], errors[1]
    );
    // Measured: 0.0067 split, 0.0234 without.
    assert!(errors[0] < 0.01, "split {}", errors[0]);
    assert!(errors[0] * 3.0 < errors[1], "{errors:?}");
}

#[test]
fn the_gpu_shadows_lights_as_the_cpu_twin_does() {
    let Some(ctx) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let (p, assets) = prepared(&sun_scene(dir.path(), ""), cache.path());
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let e = gpu_against_cpu(&ctx, &p, &p.fiv_renderer(&fa));
    eprintln!("lights: GPU vs CPU NRMSE {e:.2e}");
    // The same taps on the same depths: only a tap on a texel boundary can differ.
    assert!(e < 2e-3, "GPU vs CPU {e}");
}

/// One object of two horizontal quads, a 0.3-wide strip at y = 1 over a 3 × 3 plate at
/// y = 0.2, with `self_shadows` as given, and a sphere of radius 0.15 between them, under the
/// strip at x = 0.8: the sun at the zenith.
fn strip_over_plate(dir: &std::path::Path, self_shadows: bool) -> std::path::PathBuf {
    copy_mesh(dir, "sphere.obj");
    // Counter-clockwise from above, so both quads face +Y.
    let quad = |y: f32, (x0, x1): (f32, f32), (z0, z1): (f32, f32)| {
        format!("v {x0} {y} {z0}\nv {x0} {y} {z1}\nv {x1} {y} {z1}\nv {x1} {y} {z0}\n")
    };
    let obj = quad(1.0, (-1.5, 1.5), (-0.15, 0.15))
        + &quad(0.2, (-1.5, 1.5), (-1.5, 1.5))
        + "f 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\n";
    write(dir, "meshes/strip_over_plate.obj", &obj);
    sun_scene_of(
        dir,
        "",
        &format!(
            r#"(mesh: "meshes/strip_over_plate.obj", self_shadows: {self_shadows}),
               (mesh: "meshes/sphere.obj", scale: 0.15, translation: (0.8, 0.6, 0))"#
        ),
    )
}

/// An object that does not shadow itself (`self_shadows: false`) gets no sun shadow of its
/// own, as the ground truth's rays get none, but still every other caster's, even one that
/// lies between two of its parts: the map keeps the nearest caster past the owner where the
/// owner does not shadow itself. The GPU's second pass keeps the same as the CPU twin's rays.
#[test]
fn an_object_that_does_not_shadow_itself_is_still_shadowed_by_others() {
    let cache = tempfile::tempdir().unwrap();
    let ctx = gpu();
    for self_shadows in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let (p, assets) = prepared(&strip_over_plate(dir.path(), self_shadows), cache.path());
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let r = p.fiv_renderer(&fa);
        // The plate's visibility (instance 0) over 16 pixels' tap rotations.
        let visibility = |x: f32, z: f32| mean_visibility(&r, Vec3::new(x, 0.2, z), 0, 4);
        let (under_strip, under_sphere, open) = (
            visibility(-0.8, 0.0),
            visibility(0.8, 0.0),
            visibility(0.0, 0.8),
        );
        eprintln!(
            "self_shadows {self_shadows}: visibility under the strip {under_strip:.3}, under \
             the sphere {under_sphere:.3}, in the open {open:.3}"
        );
        // The strip and the sphere subtend 21° and 22° over the 3.2° sun: umbras.
        let strip_expected = if self_shadows { 0.0 } else { 1.0 };
        assert!((under_strip - strip_expected).abs() < 0.01, "{under_strip}");
        assert!(under_sphere < 0.01, "{under_sphere}");
        assert!(open > 0.99, "{open}");
        if let Some(ctx) = &ctx {
            let e = gpu_against_cpu(ctx, &p, &r);
            eprintln!("self_shadows {self_shadows}: GPU vs CPU NRMSE {e:.2e}");
            assert!(e < 2e-3, "GPU vs CPU {e}");
        }
    }
}

#[test]
fn bad_light_settings_are_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (field, expected) in [
        ("lights: (min_share: 0)", "0 < min_share <= 1"),
        ("lights: (max_radius_deg: 90)", "0 < max_radius_deg <= 45"),
        ("lights: (max_lights: 9)", "a number of lights from 1 to 4"),
        (
            "lights: (shadow_map: 16)",
            "a shadow-map size from 64 to 8192",
        ),
        ("lights: (extract: Some)", "Auto"),
        ("lights: (sun: 1)", "sun"),
    ] {
        let path = sun_scene(dir.path(), &format!(", {field}"));
        let e = match fiv::scene::load_scene(&path) {
            Ok(_) => panic!("{field} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("scene.ron:3:") && e.contains(expected),
            "{field}: {e}"
        );
    }
}

/// Four suns of one size and radiance, 50° above the horizon, a quarter turn apart.
fn four_suns() -> [Vec3; 4] {
    let (s, c) = 50f32.to_radians().sin_cos();
    [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)].map(|(x, z)| Vec3::new(c * x, s, c * z))
}

#[test]
fn the_gpu_agrees_with_the_cpu_twin_for_every_light_count_up_to_the_limit() {
    // Three or four lights once made the middle shadow-map passes carry a timestamp record
    // with neither index, which wgpu refuses: every count the scene allows is rendered.
    let Some(ctx) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    copy_mesh(dir.path(), "sphere.obj");
    copy_mesh(dir.path(), "plane.obj");
    std::fs::create_dir_all(dir.path().join("envmaps")).unwrap();
    let (w, h) = (512, 256);
    let cos_sun = SUN_DEG.to_radians().cos();
    let suns = four_suns();
    write_latlong_exr(&dir.path().join("envmaps/suns.exr"), w, h, |i, j| {
        let d = fiv::env::latlong_to_direction(
            (i as f32 + 0.5) / w as f32,
            (j as f32 + 0.5) / h as f32,
        );
        let lit = suns.iter().any(|s| d.dot(*s) >= cos_sun);
        Vec3::splat(if lit { SUN } else { SKY })
    });
    let max = fiv::scene::MAX_LIGHTS as usize;
    for count in 0..=max {
        let lights = match count {
            0 => "lights: (extract: None)".to_string(),
            n => format!("lights: (extract: Auto, max_lights: {n})"),
        };
        let scene = write(
            dir.path(),
            &format!("scene{count}.ron"),
            &format!(
                r#"(version: 1,
                    camera: (origin: (0, 2.6, 2.6), target: (0, 0.4, 0), fov: 50, width: 48, height: 36),
                    environment: (path: "envmaps/suns.exr", cube_size: 16, {lights}),
                    fiv: (grid: "32x17x16"),
                    objects: [
                        (mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 1.0, 0)),
                        (mesh: "meshes/plane.obj", scale: 3, casts_shadows: false, self_shadows: false),
                    ])"#
            ),
        );
        let (p, assets) = prepared(&scene, cache.path());
        assert_eq!(p.env.lights.len(), count, "lights split off with {lights}");
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let e = gpu_against_cpu(&ctx, &p, &p.fiv_renderer(&fa));
        eprintln!("{count} lights: GPU vs CPU NRMSE {e:.2e}");
        assert!(e < 2e-3, "{count} lights: GPU vs CPU {e}");
    }
}

//! The brute-force ground truth on analytic cases: a uniform sky over an open plane (E = π), a
//! sphere's occluded cap (E = π − π sin²α cos β), a one-texel light's hard shadow, the
//! camera/env-map conventions, one- and two-sided surfaces, and shadow flags.

mod common;

use std::f32::consts::PI;
use std::sync::Arc;

use common::*;
use fiv::env::{latlong_to_direction, EnvLighting, EnvPlacement};
use fiv::import::{read_mesh, LatLongMap, Mesh};
use fiv::pipeline::{prepare_scene_file, SizeOverride};
use fiv::raycast::{Instance, RayScene};
use fiv::render::cpu::{GroundTruth, GroundTruthOptions};
use fiv::render::Camera;
use glam::{Affine3A, Quat, Vec3};

const PLACE: EnvPlacement = EnvPlacement {
    rotation_y_deg: 0.0,
    intensity: 1.0,
};

fn mesh(name: &str) -> Arc<Mesh> {
    Arc::new(read_mesh(&scenes().join("meshes").join(name)).unwrap())
}

fn instance(mesh: &Arc<Mesh>, transform: Affine3A) -> Instance {
    Instance {
        name: "test".into(),
        mesh: mesh.clone(),
        transform,
        albedo: Some(Vec3::ONE),
        two_sided: false,
        casts_shadows: true,
        self_shadows: true,
        ground: false,
        deforms: false,
    }
}

fn uniform_env(cube: usize) -> EnvLighting {
    let map = LatLongMap::from_texels(16, 8, vec![Vec3::ONE; 128]);
    EnvLighting::new(Arc::new(map), PLACE, cube)
}

/// A unit sphere of radius `r` centred at `c` over a 200×200 plane at y = 0.
fn sphere_over_plane(c: Vec3, r: f32) -> RayScene {
    let sphere = instance(
        &mesh("sphere.obj"),
        Affine3A::from_scale_rotation_translation(Vec3::splat(r), Quat::IDENTITY, c),
    );
    let plane = instance(&mesh("plane.obj"), Affine3A::from_scale(Vec3::splat(100.0)));
    RayScene::new(vec![sphere, plane])
}

#[test]
fn uniform_sky_on_an_open_plane_gives_pi() {
    let plane = instance(&mesh("plane.obj"), Affine3A::from_scale(Vec3::splat(100.0)));
    let geometry = RayScene::new(vec![plane]);
    // The 6×n×n sum's discretisation error, measured: +1.3e-3 (n = 16), +3.2e-4 (n = 32).
    for (n, bound) in [(16, 2e-3), (32, 5e-4)] {
        let env = uniform_env(n);
        let gt = GroundTruth::new(&geometry, &env);
        let (e, rays) = gt.irradiance(Vec3::new(0.3, 1e-3, -0.2), Vec3::Y, 0);
        // Only the upper hemisphere is sampled: half the texels (the horizon falls between rows).
        assert_eq!(rays as usize, env.layout.len() / 2);
        assert!(
            (e / PI - Vec3::ONE).abs().max_element() < bound,
            "n={n}: E = {e}"
        );
    }
}

/// `π sin²α cos β`: irradiance a uniform unit sky loses to a sphere whose cap is above the horizon.
fn cap_occlusion(p: Vec3, c: Vec3, r: f32) -> f32 {
    let d = (c - p).length();
    PI * (r / d).powi(2) * ((c - p).y / d)
}

#[test]
fn sphere_cap_over_a_plane_matches_the_formula() {
    let (c, r) = (Vec3::new(0.0, 2.0, 0.0), 1.0);
    let geometry = sphere_over_plane(c, r);
    let env = uniform_env(64);
    let gt = GroundTruth::new(&geometry, &env);
    let mut worst = 0.0f32;
    for x in [0.0, 0.4, 0.8, 1.2, 1.6, 2.0] {
        let p = Vec3::new(x, 1e-4, 0.3 * x);
        // The cap must be wholly above the horizon: α + β ≤ π/2.
        let d = (c - p).length();
        assert!((r / d).asin() + ((c - p).y / d).acos() <= std::f32::consts::FRAC_PI_2);
        let (e, _) = gt.irradiance(p, Vec3::Y, 1);
        let expected = PI - cap_occlusion(p, c, r);
        let rel = ((e.x - expected) / cap_occlusion(p, c, r)).abs();
        worst = worst.max(rel);
    }
    // Error relative to the occluded part: texel quantisation of the silhouette plus the
    // icosphere being slightly smaller than the sphere; measured 0.9 % at 6×64×64.
    assert!(
        worst < 0.02,
        "worst relative error of the occluded irradiance {worst}"
    );
}

#[test]
fn one_bright_texel_casts_a_hard_shadow_where_geometry_says() {
    // A single bright texel at about 55° elevation; everything else black.
    let (w, h) = (256, 128);
    let (li, lj) = (40, 20);
    let mut texels = vec![Vec3::ZERO; w * h];
    texels[lj * w + li] = Vec3::splat(5000.0);
    let env = EnvLighting::new(Arc::new(LatLongMap::from_texels(w, h, texels)), PLACE, 32);
    // The light lands in one or two cube texels; shadows are cast along their directions.
    let lights: Vec<(Vec3, Vec3)> = env
        .layout
        .directions
        .iter()
        .zip(&env.weighted)
        .filter(|(_, w)| w.x > 0.0)
        .map(|(&d, &w)| (d, w))
        .collect();
    assert!(!lights.is_empty() && lights.len() <= 4);
    let src = latlong_to_direction((li as f32 + 0.5) / w as f32, (lj as f32 + 0.5) / h as f32);
    assert!(lights.iter().all(|(d, _)| d.dot(src) > 0.99));

    let (c, r) = (Vec3::new(0.0, 1.0, 0.0), 0.5);
    let geometry = sphere_over_plane(c, r);
    let gt = GroundTruth::new(&geometry, &env);
    // Distance from the sphere's centre to the shadow ray's line, in units of r.
    let miss_ratio = |p: Vec3, d: Vec3| {
        let v = c - p;
        (v - d * v.dot(d)).length() / r
    };
    let (mut shadowed, mut lit) = (0, 0);
    // Walk a line across the shadow's centre.
    let centre = c - src * (c.y / src.y);
    for k in -40..=40 {
        let p = centre + Vec3::new(k as f32 * 0.025, 0.0, k as f32 * 0.01) + Vec3::Y * 1e-4;
        let (e, _) = gt.irradiance(p, Vec3::Y, 1);
        if lights.iter().all(|&(d, _)| miss_ratio(p, d) < 0.95) {
            assert_eq!(e, Vec3::ZERO, "in the umbra at {p}");
            shadowed += 1;
        } else if lights.iter().all(|&(d, _)| miss_ratio(p, d) > 1.05) {
            let expected: Vec3 = lights.iter().map(|&(d, w)| w * d.y).sum();
            assert!(
                (e - expected).abs().max_element() <= 1e-4 * expected.x,
                "lit at {p}: {e} vs {expected}"
            );
            lit += 1;
        }
    }
    assert!(
        shadowed >= 10 && lit >= 20,
        "{shadowed} shadowed, {lit} lit points checked"
    );
}

/// A lat-long map whose colour says which quadrant of u (and which half of v) a texel is in.
fn quadrant_map() -> Arc<LatLongMap> {
    let (w, h) = (64, 32);
    let colours = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE];
    let texels = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w, k / w);
            colours[i * 4 / w] * if j < h / 2 { 1.0 } else { 0.5 }
        })
        .collect();
    Arc::new(LatLongMap::from_texels(w, h, texels))
}

#[test]
fn background_follows_the_env_map_conventions() {
    let geometry = RayScene::new(Vec::new());
    let look = |env: &EnvLighting, dir: Vec3| {
        let cam = Camera::look_at(Vec3::ZERO, dir, Vec3::Y, 30.0, 3, 3);
        let (img, _) =
            GroundTruth::new(&geometry, env).render(&cam, GroundTruthOptions::default(), &|_| {});
        img.at(1, 1)
    };
    let env = EnvLighting::new(quadrant_map(), PLACE, 8);
    // u = 0.125 lies between −Z (u = 0) and +X (u = 0.25): the first quadrant (red), upper half.
    assert_eq!(look(&env, latlong_to_direction(0.125, 0.4)), Vec3::X);
    assert_eq!(
        look(&env, Vec3::new(1.0, 0.3, 1.0)),
        Vec3::Y,
        "+X to +Z is the second quadrant"
    );
    assert_eq!(
        look(&env, Vec3::new(-1.0, -0.5, 1.0)),
        Vec3::Z * 0.5,
        "below the horizon, third quadrant"
    );
    // rotation_y = 90° turns +Z toward +X (map u = 0.5 is seen at world u = 0.25), so the red
    // quadrant moves from u = 0.125 to u = 0.875.
    let turned = EnvLighting::new(
        quadrant_map(),
        EnvPlacement {
            rotation_y_deg: 90.0,
            intensity: 2.0,
        },
        8,
    );
    assert_eq!(
        look(&turned, latlong_to_direction(0.875, 0.4)),
        Vec3::X * 2.0
    );
    assert_eq!(
        look(&turned, Vec3::new(1.0, 0.3, 0.3)),
        Vec3::Z * 2.0,
        "map +Z (blue side) is now at +X"
    );
    // The lighting cube map turns with it: the world direction of u = 0.875 is red.
    let t = turned.layout.texel_index(latlong_to_direction(0.875, 0.4));
    assert!(
        (turned.radiance.texels[t] - Vec3::X * 2.0)
            .abs()
            .max_element()
            < 1e-3,
        "{}",
        turned.radiance.texels[t]
    );
}

#[test]
fn back_faces_are_black_unless_two_sided() {
    let plane = |two_sided| {
        let mut i = instance(&mesh("plane.obj"), Affine3A::from_scale(Vec3::splat(100.0)));
        i.two_sided = two_sided;
        i.albedo = Some(Vec3::new(0.5, 0.25, 1.0));
        RayScene::new(vec![i])
    };
    let env = uniform_env(32);
    // From below, looking up at the plane's back.
    let cam = Camera::look_at(
        Vec3::new(0.0, -2.0, 0.0),
        Vec3::new(0.1, 0.0, 0.0),
        Vec3::Z,
        60.0,
        8,
        8,
    );
    let one = plane(false);
    let (img, _) =
        GroundTruth::new(&one, &env).render(&cam, GroundTruthOptions::default(), &|_| {});
    assert!(img.pixels.iter().all(|&p| p == Vec3::ZERO));
    let two = plane(true);
    let (img, _) =
        GroundTruth::new(&two, &env).render(&cam, GroundTruthOptions::default(), &|_| {});
    // Lit by the lower hemisphere of the uniform sky: radiance = albedo · E/π = albedo.
    for p in &img.pixels {
        assert!(
            (*p - Vec3::new(0.5, 0.25, 1.0)).abs().max_element() < 5e-4,
            "{p}"
        );
    }
}

#[test]
fn objects_that_cast_no_shadows_block_no_light() {
    let (c, r) = (Vec3::new(0.0, 2.0, 0.0), 1.0);
    let mut geometry = sphere_over_plane(c, r);
    let env = uniform_env(32);
    let p = Vec3::new(0.0, 1e-4, 0.0);
    let (shadowed, _) = GroundTruth::new(&geometry, &env).irradiance(p, Vec3::Y, 1);
    assert!(shadowed.x < PI - 0.5 * cap_occlusion(p, c, r));
    geometry.instances[0].casts_shadows = false;
    let (open, _) = GroundTruth::new(&geometry, &env).irradiance(p, Vec3::Y, 1);
    assert!((open.x / PI - 1.0).abs() < 5e-4, "{open}");
}

#[test]
fn uniform_sky_scene_file_renders_albedo_everywhere() {
    // The whole path: scene file → import → lighting → frame.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("envmaps")).unwrap();
    write_latlong_exr(&dir.path().join("envmaps/white.exr"), 32, 16, |_, _| {
        Vec3::ONE
    });
    copy_mesh(dir.path(), "plane.obj");
    let scene = write(
        dir.path(),
        "flat.ron",
        r#"(
            version: 1,
            camera: (origin: (0, 3, 1), target: (0, 0, 0), fov: 40, width: 24, height: 16),
            environment: (path: "envmaps/white.exr", intensity: 2.0),
            objects: [(mesh: "meshes/plane.obj", scale: 50, albedo: (0.5, 0.25, 1.0))],
        )"#,
    );
    let prepared = prepare_scene_file(&scene).unwrap();
    let cam = prepared.camera(SizeOverride::default()).unwrap();
    assert_eq!((cam.width, cam.height), (24, 16));
    for k in [1, 2] {
        let (img, stats) = prepared.render_ground_truth(
            &cam,
            GroundTruthOptions {
                samples_per_axis: k,
                ..Default::default()
            },
            &|_| {},
        );
        assert_eq!(stats.primary_rays as usize, 24 * 16 * k * k);
        for p in &img.pixels {
            // intensity 2 · albedo · π / π
            assert!(
                (*p - Vec3::new(1.0, 0.5, 2.0)).abs().max_element() < 1e-3,
                "{p}"
            );
        }
    }
}

#[test]
fn shipped_tiny_scene_is_finite_and_deterministic() {
    let prepared = prepare_scene_file(&scenes().join("tiny.ron")).unwrap();
    assert!(prepared.warnings.is_empty(), "{:?}", prepared.warnings);
    let cam = prepared
        .camera(SizeOverride {
            width: Some(32),
            height: None,
        })
        .unwrap();
    assert_eq!((cam.width, cam.height), (32, 24), "aspect ratio kept");
    // On a 6×64×64 cube: determinism does not depend on its size, and the default for this
    // map's sun (6×256×256) costs 16× the rays.
    let options = GroundTruthOptions {
        cube_size: Some(64),
        ..Default::default()
    };
    let render = || prepared.render_ground_truth(&cam, options, &|_| {}).0;
    let (a, b) = (render(), render());
    assert_eq!(a, b, "bit-identical across runs");
    assert!(a
        .pixels
        .iter()
        .all(|p| p.is_finite() && p.min_element() >= 0.0));
    // The sphere shadows the plane: the pixel below it is darker than the plane's far corner.
    let (sx, sy) = cam.project(Vec3::new(0.0, 0.0, 0.0)).unwrap();
    let under = a.at(sx as usize, sy as usize);
    assert!(fiv::hdr::luminance(under) < fiv::hdr::luminance(a.at(1, cam.height - 1)));
}

#[test]
fn instances_share_mesh_data() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("envmaps")).unwrap();
    write_latlong_exr(&dir.path().join("envmaps/white.exr"), 8, 4, |_, _| {
        Vec3::ONE
    });
    copy_mesh(dir.path(), "sphere.obj");
    let scene = write(
        dir.path(),
        "two.ron",
        r#"(version: 1, camera: (origin: (0, 1, 5), target: (0, 0, 0), width: 8, height: 8),
            environment: (path: "envmaps/white.exr"),
            objects: [(mesh: "meshes/sphere.obj", translation: (-1, 0, 0)), (mesh: "meshes/sphere.obj", translation: (1, 0, 0))])"#,
    );
    let prepared = prepare_scene_file(&scene).unwrap();
    assert_eq!(prepared.meshes.len(), 1);
    let [a, b] = &prepared.geometry.instances[..] else {
        panic!()
    };
    assert!(Arc::ptr_eq(&a.mesh, &b.mesh));
    assert_eq!(prepared.geometry.triangle_count(), 2 * 5120);
}

#[test]
fn rays_along_negative_axes_hit_what_they_point_at() {
    // −Vec3::Z is (−0, −0, −1): obvhs 0.4 alone misses every such ray (its octant and its
    // inverse direction disagree on the sign of zero).
    let scene = RayScene::new(vec![instance(&mesh("sphere.obj"), Affine3A::IDENTITY)]);
    let offset = Vec3::new(0.01, 0.02, 0.03);
    for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
        for dir in [axis, -axis] {
            // Aim slightly off the axis (not through a vertex), from 5 units away.
            let across = offset - dir * dir.dot(offset);
            let origin = across - dir * 5.0;
            let hit = scene.closest_hit(origin, dir);
            let t = hit.map(|h| h.t).unwrap_or(f32::NAN);
            assert!((t - 4.0).abs() < 0.01, "{dir}: hit at t = {t}, expected 4");
            assert!(scene.blocked(origin, dir), "{dir}: shadow ray not blocked");
            assert!(
                scene.occluded(origin, dir, usize::MAX),
                "{dir}: not occluded"
            );
        }
    }
}

/// The bundle tracer casts the very rays the per-ray path casts (same origins, directions and
/// counts); only rays grazing a triangle edge may round the other way.
#[test]
fn bundled_shadow_rays_give_the_per_ray_ground_truth() {
    use fiv::render::cpu::ShadowTracing;
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    // A self-shadowing sphere, one that does not shadow itself (its own tracer), and the plane.
    let objects = r#"(mesh: "meshes/sphere.obj", scale: 0.4, translation: (-0.4, 0.6, 0)),
                     (mesh: "meshes/sphere.obj", scale: 0.3, translation: (0.45, 0.45, 0.1), self_shadows: false),"#;
    let spheres = sphere_scene(dir.path(), "kerner", objects, "");
    for scene in [spheres, scenes().join("bunny.ron")] {
        let (p, _) = prepared(&scene, cache.path());
        let cam = p
            .camera(fiv::pipeline::SizeOverride {
                width: Some(48),
                height: Some(36),
            })
            .unwrap();
        let render = |tracing| {
            p.render_ground_truth(
                &cam,
                // A 6×32×32 cube: the two tracings agree ray for ray at any size, and the
                // default (texels as fine as the smallest light) would take minutes per ray.
                GroundTruthOptions {
                    tracing,
                    cube_size: Some(32),
                    ..Default::default()
                },
                &|_| {},
            )
        };
        let (bundle, b) = render(ShadowTracing::Bundle);
        let (per_ray, r) = render(ShadowTracing::PerRay);
        assert_eq!(b.shadow_rays, r.shadow_rays, "{}", scene.display());
        let e = fiv::metrics::nrmse(&per_ray, &bundle).unwrap();
        eprintln!(
            "{}: bundle vs per ray NRMSE {e:.2e}; {:.3e} vs {:.3e} rays/s",
            scene.display(),
            b.rays_per_second(),
            r.rays_per_second()
        );
        assert!(e < 1e-4, "{}: NRMSE {e}", scene.display());
    }
}

/// With k × k sub-samples each pixel integrates every cube texel on a k × k grid of strata, so
/// the ground truth converges to the continuous integral: a plane under a uniform white sky has
/// E = π exactly, and on a coarse 6×4×4 cube (texels straddling the horizon counted whole or
/// not at all at their centres) the error falls as k grows. Its own cube size does the same.
#[test]
fn stratified_sub_samples_converge_to_the_integral() {
    let dir = tempfile::tempdir().unwrap();
    copy_mesh(dir.path(), "plane.obj");
    write_latlong_exr(&dir.path().join("sky.exr"), 64, 32, |_, _| Vec3::ONE);
    // Tilted 30° so that its horizon crosses texels.
    let scene = write(
        dir.path(),
        "scene.ron",
        r#"(version: 1,
            camera: (origin: (0, 3, 0.01), target: (0, 0, 0), fov: 20, width: 8, height: 8),
            environment: (path: "sky.exr", cube_size: 4),
            objects: [(mesh: "meshes/plane.obj", rotation: (30, 10, 0), albedo: (1, 1, 1),
                       casts_shadows: false, self_shadows: false)])"#,
    );
    let (p, _) = prepared(&scene, tempfile::tempdir().unwrap().path());
    let cam = p.camera(SizeOverride::default()).unwrap();
    let error = |k: usize, cube: Option<usize>| {
        let (img, _) = p.render_ground_truth(
            &cam,
            GroundTruthOptions {
                samples_per_axis: k,
                cube_size: cube,
                ..Default::default()
            },
            &|_| {},
        );
        // Radiance = albedo · E / π = 1 everywhere on the plane.
        (img.pixels[4 * 8 + 4].x - 1.0).abs()
    };
    let (e1, e2, e4) = (error(1, None), error(2, None), error(4, None));
    eprintln!("uniform sky, 6x4x4 cube: |E/π − 1| at k = 1, 2, 4: {e1:.2e} {e2:.2e} {e4:.2e}");
    assert!(e1 > 1e-3, "the coarse cube's point samples are off: {e1}");
    assert!(e4 < e2 && e2 < e1, "{e1} {e2} {e4}");
    assert!(e4 < e1 / 4.0, "{e1} -> {e4}");
    let fine = error(1, Some(32));
    assert!(fine < e1 / 4.0, "its own 6x32x32 cube: {fine}");
}

/// A sun split off the map is traced at the map's own resolution, the rest on the scene's
/// cube: on an open plane the irradiance is the residual sky's plus the sun's excess integrated
/// over its texels (no resampling loses or smears any of it), at a few dozen rays more than the
/// cube alone, not a cube fine enough for the sun. A sphere covering the sun takes all of it.
#[test]
fn lights_split_off_the_map_are_traced_at_its_own_resolution() {
    let (w, h) = (128, 64);
    let (si, sj) = (40..43, 20..23);
    let sun = 5000.0;
    let texels = (0..w * h)
        .map(|t| {
            let (i, j) = (t % w, t / w);
            if si.contains(&i) && sj.contains(&j) {
                Vec3::splat(sun)
            } else {
                Vec3::ONE
            }
        })
        .collect();
    let map = Arc::new(LatLongMap::from_texels(w, h, texels));
    let extraction = fiv::env::extract_lights(&map, &fiv::scene::LightsDesc::default());
    assert_eq!(extraction.lights.len(), 1, "{:?}", extraction.candidates);
    let split = fiv::env::LightSplit::from_extraction(&map, &extraction);
    let place = EnvPlacement {
        rotation_y_deg: 30.0,
        intensity: 1.0,
    };
    let env = EnvLighting::split(map.clone(), &split, place, 16);
    // The sun's excess over the residual on a horizontal plane, integrated on 64 × 64 points of
    // each of its texels, at world directions.
    let residual = &split.residual;
    let sun_on_plane: f64 = sj
        .clone()
        .flat_map(|j| si.clone().map(move |i| (i, j)))
        .map(|(i, j)| {
            let excess = (sun - residual.texel(i, j).x) as f64;
            let mut e = 0.0;
            for b in 0..64 {
                for a in 0..64 {
                    let u = (i as f64 + (a as f64 + 0.5) / 64.0) / w as f64;
                    let (v0, dv) = (
                        (j as f64 + b as f64 / 64.0) / h as f64,
                        1.0 / (64.0 * h as f64),
                    );
                    let omega = std::f64::consts::TAU / (64.0 * w as f64)
                        * ((std::f64::consts::PI * v0).cos()
                            - (std::f64::consts::PI * (v0 + dv)).cos());
                    let d =
                        place.to_world() * latlong_to_direction(u as f32, (v0 + 0.5 * dv) as f32);
                    e += excess * omega * d.y.max(0.0) as f64;
                }
            }
            e
        })
        .sum();
    let sun_e = sun_on_plane as f32;
    assert!(sun_e > 5.0 * PI, "the sun dominates: {sun_e}");
    let plane = || instance(&mesh("plane.obj"), Affine3A::from_scale(Vec3::splat(100.0)));
    let open = RayScene::new(vec![plane()]);
    let p = Vec3::new(0.3, 1e-3, -0.2);
    let sky = GroundTruth::new(&open, &env);
    let (sky_e, _) = sky.irradiance(p, Vec3::Y, 0);
    assert!((sky_e.x / PI - 1.0).abs() < 2e-3, "residual sky {sky_e}");
    let gt = GroundTruth::with_lights_at_map_resolution(&open, &env);
    let extra = gt.directions() - sky.directions();
    assert!((9..=9 * 64).contains(&extra), "{extra} rays for the sun");
    let (e, _) = gt.irradiance(p, Vec3::Y, 0);
    let rel = (e.x - (sky_e.x + sun_e)).abs() / (sky_e.x + sun_e);
    assert!(rel < 1e-3, "E = {} vs {} + {sun_e}", e.x, sky_e.x);
    // A sphere of angular radius 8.6° towards the sun's middle texel covers all nine.
    let (u, v) = (41.5 / w as f32, 21.5 / h as f32);
    let towards = place.to_world() * latlong_to_direction(u, v);
    let ball = Affine3A::from_scale_rotation_translation(
        Vec3::splat(0.45),
        Quat::IDENTITY,
        p + 3.0 * towards,
    );
    let scene = RayScene::new(vec![plane(), instance(&mesh("sphere.obj"), ball)]);
    let (shadowed, _) =
        GroundTruth::with_lights_at_map_resolution(&scene, &env).irradiance(p, Vec3::Y, 0);
    let lost = e.x - shadowed.x;
    assert!(
        (lost - sun_e).abs() < 0.01 * sun_e,
        "lost {lost} of the sun's {sun_e}"
    );
}

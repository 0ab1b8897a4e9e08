//! The bakers against analytic truth: a sphere's occluded FIV under a uniform sky, pole rows,
//! translation invariance, inside samples, self-shadow FIVs, f16 storage.

mod common;

use std::f32::consts::PI;
use std::sync::Arc;

use common::*;
use fiv::bake::codec::{decode_grid, encode_grid, f16_relative_error};
use fiv::bake::{bake_occluder_grid, bake_self_shadow, GridSpec, Occluder};
use fiv::env::{EnvLighting, EnvPlacement};
use fiv::import::{read_mesh, LatLongMap, Mesh};
use fiv::scene::{GridSize, RadialSpacing, Storage};
use glam::Vec3;

fn uniform_env(cube: usize) -> EnvLighting {
    let map = LatLongMap::from_texels(16, 8, vec![Vec3::ONE; 128]);
    EnvLighting::new(
        Arc::new(map),
        EnvPlacement {
            rotation_y_deg: 0.0,
            intensity: 1.0,
        },
        cube,
    )
}

fn sphere() -> Arc<Mesh> {
    Arc::new(read_mesh(&scenes().join("meshes/sphere.obj")).unwrap())
}

const SMALL: GridSize = GridSize {
    theta: 16,
    phi: 9,
    rho: 8,
};

#[test]
fn sphere_grid_matches_the_cap_vector() {
    let env = uniform_env(64);
    let occ = Occluder::new(sphere(), Vec3::ONE);
    assert!(occ.center.length() < 1e-6 && (occ.radius - 1.0).abs() < 1e-6);
    let (grid, stats) = bake_occluder_grid(
        &occ,
        &env,
        GridSpec::new(SMALL, RadialSpacing::Geometric),
        &|_| {},
    );
    let mut checked = 0;
    let mut worst = 0.0f32;
    for k in 0..8 {
        let rho = grid.spec.rho(k, 1.0);
        if rho < 1.05 {
            continue;
        }
        // Uniform unit radiance over a cap of half-angle α: |FIV| = π sin²α, towards the centre.
        let expected = PI / (rho * rho);
        let mut shell_worst = 0.0f32;
        for j in 0..9 {
            for i in 0..16 {
                let x = grid.sample_position(i, j, k);
                let f = grid.at(i, j, k);
                assert!(grid.valid[grid.spec.index(i, j, k)]);
                for channel in f.0 {
                    let rel = (channel.length() - expected).abs() / expected;
                    shell_worst = shell_worst.max(rel);
                    assert!(
                        channel.normalize().dot(-x.normalize()) > 0.9995,
                        "direction at {x}"
                    );
                }
                checked += 1;
            }
        }
        // Texel error: the cap's edge is quantised to texels of angular size δ ≈ π/(2n), a band
        // of relative area about δ/α around a cap of half-angle α. Measured 0.28 % (ρ = 1.6R),
        // 1.3 % (2.8R), 1.9 % (4.7R), 7.6 % (8R, α = 7°) at n = 64.
        let alpha = (1.0 / rho).asin();
        let texel = std::f32::consts::FRAC_PI_2 / 64.0;
        assert!(
            shell_worst < texel / alpha,
            "ρ = {rho}: |FIV| off by {shell_worst}, bound {}",
            texel / alpha
        );
        worst = worst.max(shell_worst);
    }
    assert!(worst > 0.0);
    assert!(checked >= 16 * 9 * 3);
    assert!(stats.rays > 0);
}

#[test]
fn pole_rows_are_equal_and_inside_samples_are_marked_or_filled() {
    let env = uniform_env(16);
    let occ = Occluder::new(sphere(), Vec3::ONE);
    let spec = GridSpec::new(SMALL, RadialSpacing::Geometric);
    let (grid, stats) = bake_occluder_grid(&occ, &env, spec, &|_| {});
    for k in 0..8 {
        for j in [0, 8] {
            for i in 1..16 {
                assert_eq!(grid.at(i, j, k), grid.at(0, j, k), "pole row j={j} k={k}");
            }
        }
        let rho = spec.rho(k, 1.0);
        let valid = (0..9)
            .flat_map(|j| (0..16).map(move |i| (i, j)))
            .filter(|&(i, j)| grid.valid[spec.index(i, j, k)])
            .count();
        // The icosphere's faces lie slightly inside the unit sphere. The inside shell next to
        // the first outside one takes the FIV where its rays out leave the sphere: a
        // hemisphere blocked, |FIV| = π, towards the centre.
        if rho < 0.99 && spec.rho(k + 1, 1.0) > 1.0 {
            assert_eq!(
                valid,
                16 * 9,
                "shell {k} (ρ = {rho}) is filled from the surface"
            );
            for (i, j) in [(0, 0), (3, 2), (9, 5), (15, 7)] {
                let f = grid.at(i, j, k).0[1];
                let x = grid.sample_position(i, j, k);
                assert!((f.length() - PI).abs() < 0.03 * PI, "{}", f.length());
                assert!(f.normalize().dot(-x.normalize()) > 0.999);
            }
        } else if rho < 0.99 {
            assert_eq!(valid, 0, "shell {k} (ρ = {rho}) is deep inside the sphere");
        } else if rho > 1.0 {
            assert_eq!(valid, 16 * 9, "shell {k} (ρ = {rho}) is outside");
        }
    }
    let inner_shells = (0..8).filter(|&k| spec.rho(k, 1.0) < 0.99).count() as u64;
    assert_eq!(
        stats.inside_samples,
        inner_shells * (16 * 7 + 2),
        "pole rows count once"
    );
}

#[test]
fn just_outside_the_surface_the_grid_interpolates_towards_the_surface_value() {
    // A point 5 % of the radius off the sphere lies in the cells between the filled inside
    // shell and the first outside one (ρ 0.97 and 1.65 with these 8 shells): interpolated
    // from the outside shell alone (the inside corners left out, as before) |FIV| was
    // π/1.65² = 1.16 where the cap gives π/1.05² = 2.85.
    let env = uniform_env(32);
    let occ = Occluder::new(sphere(), Vec3::ONE);
    let spec = GridSpec::new(SMALL, RadialSpacing::Geometric);
    let (grid, _) = bake_occluder_grid(&occ, &env, spec, &|_| {});
    let expected = PI / (1.05f32 * 1.05);
    let values = fiv::shading::grid_lookup::GridLookup::new(&grid);
    let reach = fiv::shading::occlusion::Reach::full(&grid);
    for dir in [
        Vec3::X,
        Vec3::new(0.3, -0.8, 0.5),
        Vec3::new(-0.6, 0.2, -0.7),
    ] {
        let q = dir.normalize() * 1.05;
        let value = values.value(q, reach).expect("inside the grid");
        let f = value.fiv.0[1];
        assert!(
            (f.length() - expected).abs() < 0.08 * expected,
            "at {q}: |FIV| {} against {expected}",
            f.length()
        );
    }
}

#[test]
fn translating_the_mesh_translates_the_grid() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenes().join("meshes/sphere.obj")).unwrap();
    let shifted: String = text
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(rest) => {
                let c: Vec<f32> = rest
                    .split_whitespace()
                    .map(|x| x.parse().unwrap())
                    .collect();
                format!("v {} {} {}\n", c[0] + 5.0, c[1] - 3.0, c[2] + 2.0)
            }
            None => format!("{l}\n"),
        })
        .collect();
    let moved = Arc::new(read_mesh(&write(dir.path(), "moved.obj", &shifted)).unwrap());
    let env = EnvLighting::new(
        Arc::new(fiv::import::read_envmap(&scenes().join("envmaps/venice_sunset_1k.hdr")).unwrap()),
        EnvPlacement {
            rotation_y_deg: 30.0,
            intensity: 1.0,
        },
        16,
    );
    let spec = GridSpec::new(SMALL, RadialSpacing::Geometric);
    let (a, _) = bake_occluder_grid(&Occluder::new(sphere(), Vec3::ONE), &env, spec, &|_| {});
    let (b, _) = bake_occluder_grid(&Occluder::new(moved, Vec3::ONE), &env, spec, &|_| {});
    assert!((b.center - a.center - Vec3::new(5.0, -3.0, 2.0)).length() < 1e-5);
    assert_eq!(a.valid, b.valid);
    let peak = a
        .data
        .iter()
        .map(|f| f.lengths().max_element())
        .fold(0.0, f32::max);
    for (s, (fa, fb)) in a.data.iter().zip(&b.data).enumerate() {
        // Only float rounding of the shifted vertices differs. The inside samples filled from
        // where they leave the surface sit on it, where that rounding flips whole texels of
        // this 6×16² cube between blocked and free at the horizon (measured: 0.3 % of the peak).
        let k = s / (16 * 9);
        let bound = if spec.rho(k, 1.0) < 1.0 { 2e-2 } else { 2e-3 };
        for (ca, cb) in fa.0.iter().zip(fb.0.iter()) {
            assert!((*ca - *cb).length() <= bound * peak, "{ca} vs {cb}");
        }
    }
}

#[test]
fn self_shadow_of_a_convex_mesh_is_its_lower_hemisphere() {
    // On a convex closed surface, exactly the directions below the tangent plane are blocked
    // (by the surface itself): FIV_self = Σ_{N·ω<0} L ω Δω, and for a uniform sky
    // (FIV_tot − FIV_self)·N = π (the unblocked irradiance).
    let env = uniform_env(32);
    let occ = Occluder::new(sphere(), Vec3::ONE);
    let (fivs, _) = bake_self_shadow(&occ, &env, false, &|_| {});
    let mesh = sphere();
    assert_eq!(fivs.len(), mesh.positions.len());
    for (f, &n) in fivs.iter().zip(&mesh.normals).step_by(37) {
        let lit = (env.fiv_total - *f).dot(n);
        assert!((lit.x / PI - 1.0).abs() < 0.02, "lit {lit} at normal {n}");
    }
}

#[test]
fn self_shadow_of_an_open_quad_is_its_whole_upper_hemisphere() {
    // A lone one-sided quad under a uniform sky: nothing blocks any direction above it, so
    // (FIV_tot − FIV_self)·N = π at every vertex. At a corner three quarters of the lower
    // hemisphere escape past the edges; when only hits counted as blocked, their light stayed
    // in as a negative term and the corners got π/4.
    let env = uniform_env(32);
    let raw = fiv::import::RawMesh {
        positions: vec![
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, -1.0),
        ],
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Default::default()
    };
    let quad = Arc::new(Mesh::new(std::path::Path::new("quad"), raw).unwrap());
    let occ = Occluder::new(quad.clone(), Vec3::ONE);
    let (fivs, _) = bake_self_shadow(&occ, &env, false, &|_| {});
    for (f, &n) in fivs.iter().zip(&quad.normals) {
        assert!(n.abs_diff_eq(Vec3::Y, 1e-6), "{n}");
        let lit = (env.fiv_total - *f).dot(n);
        assert!((lit.x / PI - 1.0).abs() < 0.01, "lit {lit}");
    }
}

#[test]
fn f16_storage_halves_the_payload_and_its_error_is_reported() {
    let env = uniform_env(16);
    let occ = Occluder::new(sphere(), Vec3::ONE);
    let spec = GridSpec::new(SMALL, RadialSpacing::Geometric);
    let (grid, _) = bake_occluder_grid(&occ, &env, spec, &|_| {});
    let f32_bytes = encode_grid(&grid, Storage::F32);
    let f16_bytes = encode_grid(&grid, Storage::F16);
    let samples = spec.samples();
    assert_eq!(
        f32_bytes.len() - f16_bytes.len(),
        samples * 18,
        "36 vs 18 bytes a sample"
    );
    let (exact, s32) = decode_grid(&f32_bytes).unwrap();
    assert_eq!(
        (exact, s32),
        (grid.clone(), Storage::F32),
        "f32 round trip is exact"
    );
    let (halved, s16) = decode_grid(&f16_bytes).unwrap();
    assert_eq!(s16, Storage::F16);
    let err = f16_relative_error(&grid.data);
    assert!(err > 0.0 && err < 1e-3, "f16 error {err}");
    let peak = grid
        .data
        .iter()
        .map(|f| f.lengths().max_element())
        .fold(0.0, f32::max);
    for (a, b) in grid.data.iter().zip(&halved.data) {
        for (x, y) in a.to_array().iter().zip(b.to_array()) {
            assert!((x - y).abs() <= err * peak * 1.0001);
        }
    }
    // A damaged payload is an error, not a panic.
    assert!(decode_grid(&f32_bytes[..f32_bytes.len() - 5]).is_err());
    assert!(decode_grid(&[1, 2, 3]).is_err());
}

#[test]
fn bakes_are_deterministic() {
    let env = uniform_env(16);
    let spec = GridSpec::new(SMALL, RadialSpacing::Linear);
    let (a, _) = bake_occluder_grid(&Occluder::new(sphere(), Vec3::ONE), &env, spec, &|_| {});
    let (b, _) = bake_occluder_grid(&Occluder::new(sphere(), Vec3::ONE), &env, spec, &|_| {});
    assert_eq!(encode_grid(&a, Storage::F32), encode_grid(&b, Storage::F32));
}

#[test]
fn blocked_radiance_of_a_sphere_is_its_cap_and_round_trips() {
    // Under a uniform unit sky the radiance a sphere blocks from a point at distance ρ is its
    // cap's solid angle, 2π(1 − cos α) with sin α = R/ρ; CapFit's grids store it beside the FIV.
    let env = uniform_env(64);
    let occ = Occluder::new(sphere(), Vec3::ONE);
    let spec = GridSpec::new(SMALL, RadialSpacing::Geometric).with_mass(true);
    assert_eq!(spec.data_bytes(Storage::F32), spec.samples() as u64 * 48);
    let (grid, _) = bake_occluder_grid(&occ, &env, spec, &|_| {});
    assert_eq!(grid.mass.len(), spec.samples());
    let mut checked = 0;
    for k in 0..8 {
        let rho = grid.spec.rho(k, 1.0);
        if rho < 1.05 {
            continue;
        }
        let expected = 2.0 * PI * (1.0 - (1.0 - 1.0 / (rho * rho)).sqrt());
        for j in 0..9 {
            for i in 0..16 {
                let m = grid.mass[grid.spec.index(i, j, k)];
                for c in m.to_array() {
                    // The texel bound of the FIV test above: the cap's edge is quantised to
                    // texels of angular size π/(2n), a band of relative area δ/α.
                    let rel = (c - expected).abs() / expected;
                    let bound = std::f32::consts::FRAC_PI_2 / 64.0 / (1.0 / rho).asin();
                    assert!(
                        rel < bound,
                        "ρ {rho}: blocked radiance {c}, expected {expected}"
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 300);
    // Without the flag nothing extra is baked or stored.
    let (plain, _) = bake_occluder_grid(&occ, &env, spec.with_mass(false), &|_| {});
    assert!(plain.mass.is_empty());
    assert_eq!(plain.data, grid.data, "the FIVs do not depend on the flag");
    // Round trips: f32 exactly, f16 within its rounding; the section costs 12 B (6 B) a sample.
    let f32_bytes = encode_grid(&grid, Storage::F32);
    let plain_bytes = encode_grid(&plain, Storage::F32);
    assert_eq!(f32_bytes.len() - plain_bytes.len(), 4 + spec.samples() * 12);
    let (back, _) = decode_grid(&f32_bytes).unwrap();
    assert_eq!(back, grid);
    let (plain_back, _) = decode_grid(&plain_bytes).unwrap();
    assert_eq!(
        plain_back, plain,
        "a grid without the section still decodes"
    );
    let (half, _) = decode_grid(&encode_grid(&grid, Storage::F16)).unwrap();
    assert!(half.spec.with_mass);
    for (a, b) in grid.mass.iter().zip(&half.mass) {
        assert!((*a - *b).abs().max_element() <= a.max_element() * 1e-3 + 1e-6);
    }
    // Trailing bytes that are not a whole section are an error, not a panic.
    let mut extra = plain_bytes.clone();
    extra.extend_from_slice(&[7, 0, 0]);
    assert!(decode_grid(&extra).is_err());
}

//! Accuracy that holds on shapes nobody tuned for (docs/accuracy.md): cells of the accuracy
//! matrix with bounds, the region classification, and the analytic cases behind the fixes —
//! an open two-sided surface seen from behind is lit, not black.

mod common;

use common::*;
use fiv::assets::AssetCache;
use fiv::pipeline::{prepare, PreparedScene, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::gpu::GpuFivRenderer;
use fiv::study::accuracy::{
    classify, matrix_scene, measure, FrameAccuracy, Region, MATRIX_MAPS, MATRIX_MESHES,
};
use glam::Vec3;

/// The matrix cell `mesh` × `map` as a scene of `width`×`height` pixels, prepared; its scene
/// and cache folders live as long as the last value returned.
fn prepared_cell(
    mesh: &str,
    map: &str,
    width: u32,
    height: u32,
) -> (PreparedScene, AssetCache, [tempfile::TempDir; 2]) {
    prepared_cell_with(mesh, map, width, height, |text| text)
}

/// [`prepared_cell`] with the cell's scene text changed by `edit` first.
fn prepared_cell_with(
    mesh: &str,
    map: &str,
    width: u32,
    height: u32,
    edit: impl Fn(String) -> String,
) -> (PreparedScene, AssetCache, [tempfile::TempDir; 2]) {
    let mesh = MATRIX_MESHES.iter().find(|m| m.name == mesh).unwrap();
    let map = MATRIX_MAPS.iter().find(|m| m.name == map).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "cell.ron",
        &edit(matrix_scene(
            &repo(),
            mesh,
            map,
            "\"64x33x30\"",
            width,
            height,
        )),
    );
    let (p, assets) = prepared(&path, cache.path());
    (p, assets, [dir, cache])
}

/// One matrix cell at 64×48 (CPU twin against the ground truth).
fn cell(mesh: &str, map: &str) -> FrameAccuracy {
    let (p, assets, _dirs) = prepared_cell(mesh, map, 64, 48);
    let camera = p.camera(SizeOverride::default()).unwrap();
    let (gt, _) = p.render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {});
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let (img, _) = p.fiv_renderer(&fa).render(&camera, &|_| {});
    let regions = classify(&p.geometry, &camera, p.scene.ground());
    let a = measure(&gt, &img, &regions, &p.scene.desc.tonemap).unwrap();
    eprintln!("{mesh} × {map}: {a:?}");
    a
}

#[test]
#[ignore = "heavy tier (about 20 s): CI runs it, as `cargo test --release -- --include-ignored` does"]
fn matrix_cells_hold_their_bounds() {
    // Bounds: about 1.3× what these cells measure at 64×48 (docs/accuracy.md has the matrix),
    // the plane the scene's ground. The coarse table under an overcast sky: 0.0080.
    let table = cell("table", "overcast");
    assert!(table.geometry_nrmse <= 0.011, "{}", table.geometry_nrmse);
    // The assembly's open, two-sided parts: 15 % of its pixels clamped to black before backs
    // got their own self-shadow FIVs, 4 % before the light escaping below a fin's or a rim's
    // edge stopped counting as a negative term; now none. 0.0206 before the vertices a wall
    // of another part stands on were split (bake::walls), 0.0148 before the edges such a wall
    // crosses were refined, 0.0128 before the refinement went to 0.05 R, 0.0106 before CapFit
    // was bounded by its extent (docs/accuracy.md fix 15); 0.0116 with the plane the ground.
    let assembly = cell("assembly", "overcast");
    assert!(assembly.zero_clamped <= 0.001, "{}", assembly.zero_clamped);
    assert!(
        assembly.geometry_nrmse <= 0.016,
        "{}",
        assembly.geometry_nrmse
    );
    // The Utah teapot's handle enters its body: the handle's vertices inside darkened its
    // visible part before buried vertices took their neighbours' FIVs (bake::self_shadow).
    // 0.0036 (0.0134 before; 0.0055 before the refinement went to 0.05 R).
    let teapot = cell("teapot-usd", "overcast");
    assert!(teapot.geometry_nrmse <= 0.0075, "{}", teapot.geometry_nrmse);
    // The bunny under the Kerner map, its sun split off as a disc light: 0.0039 (0.0048 before
    // the grid's samples just inside the surface took the FIV where they leave it); 0.0038 since
    // fix 15; 0.0041 with the plane the ground.
    let bunny = cell("bunny", "kerner");
    assert!(bunny.geometry_nrmse <= 0.005, "{}", bunny.geometry_nrmse);
    assert_eq!(bunny.zero_clamped, 0.0);
    // Two spheres in front of the studio's softbox: under one, both hide the same bright
    // patch, and the overlap taken over their bounding caps shared too little of it, so the
    // ground clamped to black (0.33 % of the pixels at 160×120) before the overlap followed
    // where each one's blocked light sits (Cap::of_blocked_light).
    // 0.0042 at 64×48 with the plane the scene's ground.
    let pair = cell("pair", "studio");
    assert_eq!(pair.zero_clamped, 0.0);
    assert!(pair.geometry_nrmse <= 0.0055, "{}", pair.geometry_nrmse);
    // Where the error sits adds up.
    for a in [&table, &assembly, &bunny, &pair] {
        let total = a.occluder.share + a.contact.share + a.ground.share;
        assert!((total - 1.0).abs() < 1e-9, "{total}");
    }
}

/// Objects resting on the ground, under the Kerner map: the thin plate, whose contact shadow
/// is blocked light at the ground's horizon, and the teapot, whose spout and handle overhang
/// ground that lies inside its box. Neither reaches behind the ground's plane, so none of the
/// light they block comes from below its horizon and CapFit, whose fitted cap spilled below it,
/// may add nothing to the raw dot product there (`shading::support`, docs/accuracy.md fix 15).
/// With the occluders' extent unknown (a support table that reaches everywhere) the cells are
/// the CapFit of before.
#[test]
fn capfit_adds_nothing_where_an_object_rests_on_its_receiver() {
    use fiv::shading::support::{SupportTable, SUPPORT_VALUES};
    use std::sync::Arc;
    // (mesh, bound on the geometry NRMSE, least gain over the unbounded CapFit). Measured at
    // 64×48: the plate 0.0055 against 0.0066 (contact band 0.0095 against 0.0116), the teapot
    // 0.0027 against 0.0036 (0.0031 against 0.0059).
    for (mesh, bound, gain) in [("plate", 0.0065, 7e-4), ("teapot-obj", 0.0035, 6e-4)] {
        let (p, assets, _dirs) = prepared_cell(mesh, "kerner", 64, 48);
        let camera = p.camera(SizeOverride::default()).unwrap();
        let (gt, _) = p.render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {});
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let regions = classify(&p.geometry, &camera, p.scene.ground());
        let measured = |r: &fiv::render::cpu::FivRenderer| {
            let (img, _) = r.render(&camera, &|_| {});
            measure(&gt, &img, &regions, &p.scene.desc.tonemap).unwrap()
        };
        let bounded = measured(&p.fiv_renderer(&fa));
        let mut unknown = p.fiv_renderer(&fa);
        let everywhere = Arc::new(SupportTable {
            values: vec![f32::INFINITY; SUPPORT_VALUES],
            lo: Vec3::NEG_INFINITY,
            hi: Vec3::INFINITY,
        });
        for g in &mut unknown.grids {
            g.support = everywhere.clone();
        }
        let unbounded = measured(&unknown);
        eprintln!(
            "{mesh} × kerner: geometry NRMSE {:.4} (contact band {:.4}), unbounded CapFit {:.4} \
             ({:.4})",
            bounded.geometry_nrmse,
            bounded.contact.nrmse,
            unbounded.geometry_nrmse,
            unbounded.contact.nrmse
        );
        assert!(bounded.geometry_nrmse <= bound, "{mesh}: {bounded:?}");
        assert!(
            unbounded.geometry_nrmse - bounded.geometry_nrmse >= gain,
            "{mesh}: {:?} against {:?}",
            bounded,
            unbounded
        );
        assert_eq!(bounded.zero_clamped, 0.0);
    }
}

#[test]
fn identical_frames_measure_zero_and_regions_follow_the_geometry() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let scene = sphere_scene(
        dir.path(),
        "uniform",
        r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.5, 0)),"#,
        "",
    );
    let (p, _) = prepared(&scene, cache.path());
    let camera = p.camera(SizeOverride::default()).unwrap();
    let regions = classify(&p.geometry, &camera, p.scene.ground());
    // The sphere rests on the plane: all three kinds of surface are in view, and contact pixels
    // lie within half a radius of the sphere.
    for r in [
        Region::Occluder,
        Region::Contact,
        Region::Ground,
        Region::Sky,
    ] {
        assert!(regions.contains(&r), "no {r:?} pixel");
    }
    for (i, r) in regions.iter().enumerate() {
        let d = camera.ray_direction(
            (i % camera.width) as f32 + 0.5,
            (i / camera.width) as f32 + 0.5,
        );
        let hit = p.geometry.closest_hit(camera.origin, d);
        if *r == Region::Contact {
            let q = hit.unwrap().position;
            // Radius 0.5 (bounding radius of the icosphere ≈ 0.5): within 0.25 of its surface.
            assert!((q - Vec3::new(0.0, 0.5, 0.0)).length() - 0.5 <= 0.25 + 1e-3);
        }
    }
    let (gt, _) = p.render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {});
    let a = measure(&gt, &gt, &regions, &p.scene.desc.tonemap).unwrap();
    assert_eq!((a.nrmse, a.geometry_nrmse, a.zero_clamped), (0.0, 0.0, 0.0));
    assert_eq!(a.flip_mean, 0.0);
    // A black test image: every lit geometry pixel counts as clamped.
    let mut black = gt.clone();
    black.pixels.iter_mut().for_each(|p| *p = Vec3::ZERO);
    let b = measure(&gt, &black, &regions, &p.scene.desc.tonemap).unwrap();
    assert!(b.zero_clamped > 0.9, "{}", b.zero_clamped);
}

/// A single open, two-sided, self-shadowing quad under a uniform white sky, seen from behind:
/// nothing blocks the back's hemisphere, so E = π and the radiance equals the albedo. Before
/// backs had their own self-shadow FIVs, the front's FIV dotted with −N clamped it to black.
#[test]
fn an_open_two_sided_surface_seen_from_behind_is_lit() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "fin.obj",
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n",
    );
    write_latlong_exr(&dir.path().join("sky.exr"), 32, 16, |_, _| Vec3::ONE);
    let scene = write(
        dir.path(),
        "scene.ron",
        r#"(version: 1,
            camera: (origin: (0.3, 0.2, -2), target: (0, 0, 0), fov: 40, width: 24, height: 24),
            environment: (path: "sky.exr", cube_size: 16),
            objects: [(mesh: "fin.obj", two_sided: true, albedo: (0.5, 0.5, 0.5))],
            fiv: (bake_only_needed: false))"#,
    );
    let p = prepare(fiv::scene::load_scene(&scene).unwrap(), None).unwrap();
    let assets = fiv::assets::AssetCache::open(cache.path()).unwrap();
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let fivs = fa.self_fivs[0].as_ref().expect("self-shadow FIVs");
    assert_eq!(
        fivs.len(),
        2 * p.meshes[0].positions.len(),
        "front and back"
    );
    let camera = p.camera(SizeOverride::default()).unwrap();
    let cpu_renderer = p.fiv_renderer(&fa);
    let (cpu, _) = cpu_renderer.render(&camera, &|_| {});
    let mut images = vec![("CPU twin", cpu)];
    if let Some(ctx) = gpu() {
        let mut gpu = GpuFivRenderer::new(&ctx, &cpu_renderer).unwrap();
        images.push(("GPU", gpu.render(&camera).unwrap().0));
    }
    let centre = 12 * 24 + 12;
    for (path, image) in images {
        let v = image.pixels[centre];
        // The irradiance cube of a uniform sky is π to within its discretisation (< 1 %).
        assert!(
            (v - Vec3::splat(0.5)).abs().max_element() < 0.01,
            "{path}: {v}"
        );
    }
}

/// Every vertex's self-shadow irradiance `(FIV_tot − FIV_self)·N` is the ground truth's at the
/// point it was baked for, on meshes with rims, thin legs, box edges and open one-sided fins.
/// Before the bake counted the directions below a vertex's horizon as blocked, the light that
/// escapes below a rim or a fin's edge stayed in as a negative term (the assembly clamped 4 % of
/// its pixels to black); before vertices were split at creases, a plate's rim vertex, shared
/// with its top, baked neither face's half-space.
#[test]
#[ignore = "heavy tier (about 20 s): CI runs it, as `cargo test --release -- --include-ignored` does"]
fn self_shadow_fivs_match_the_ground_truth_at_their_vertices() {
    use fiv::bake::self_shadow::bake_point;
    use fiv::render::cpu::GroundTruth;
    use obvhs::triangle::Triangle;
    // (mesh, bound on the worst vertex, on the mean, share of vertices off by more than 5 %), of
    // E(up), and on the share of enclosed vertex sides (the assembly's are mostly the backs of
    // its two-sided parts where they lie on one another; the table's, its legs' tops inside its
    // top, refined where the top's faces cross them, bake::walls). The assembly's fins stand on
    // the housing's top and the block on the base plate: a
    // vertex on such a foot line lies in the other part's plane, where its rays slip past it
    // while the faces on either side are half shaded (the ground truth's offset picks a side).
    // Since the refinement went to 0.05 R (docs/accuracy.md fix 14), a few vertices land on
    // such foot lines of the table and the plate too: one of the table's 12,091 vertex sides
    // on a leg's side wall under its top (8.5 % of E(up) off), four of the plate's 12,315 on its
    // rim's foot line, whose bake point moves in by less than the bake's ray offset (up to
    // 14 %; fix 10 saw the same); none else is off by more than 5 % (the worst were 0.07 %
    // and 0.18 % before, with 3× fewer vertices).
    let bounds = [
        ("table", 0.1, 2e-4, 1e-4, 0.03),
        ("plate", 0.15, 2e-4, 4e-4, 0.0),
        ("assembly", 0.5, 0.0025, 0.001, 0.45),
    ];
    for (name, worst_bound, mean_bound, off_bound, enclosed_bound) in bounds {
        // The self-shadow FIVs alone: the plane receives only, so that no sky is cut at its
        // horizon and none comes past its edge (tests/ground.rs checks those).
        let see_through = |text: String| {
            text.replace(
                "albedo: (0.5, 0.5, 0.5), self_shadows",
                "albedo: (0.5, 0.5, 0.5), casts_shadows: false, self_shadows",
            )
        };
        let (p, assets, _dirs) = prepared_cell_with(name, "overcast", 16, 12, see_through);
        assert_eq!(p.scene.ground(), None);
        let fa = p.fiv_assets(&assets, &()).unwrap();
        let env = p.env.traced();
        let gt = GroundTruth::new(&p.geometry, &env);
        let inst = &p.geometry.instances[0];
        let fivs = fa.self_fivs[0].as_ref().expect("self-shadow FIVs");
        let m = &inst.mesh;
        let world: Vec<Vec3> = m
            .positions
            .iter()
            .map(|&x| inst.transform.transform_point3(x))
            .collect();
        let mut ring: Vec<Vec<Triangle>> = vec![Vec::new(); m.positions.len()];
        for &[a, b, c] in &m.triangles {
            let t = Triangle {
                v0: world[a as usize].into(),
                v1: world[b as usize].into(),
                v2: world[c as usize].into(),
            };
            for v in [a, b, c] {
                ring[v as usize].push(t);
            }
        }
        let normal_matrix = inst.transform.matrix3.inverse().transpose();
        let (_, rotation, _) = inst.transform.to_scale_rotation_translation();
        let (lo, hi) = m.bounds();
        let eps = 1e-4 * (hi - lo).length();
        let e_up = p.env.irradiance.sample(Vec3::Y).x;
        let sides: &[f32] = if fivs.len() == 2 * m.positions.len() {
            &[1.0, -1.0]
        } else {
            &[1.0]
        };
        let (mut worst, mut sum, mut count, mut off) = (0.0f32, 0.0f32, 0, 0);
        // Vertices where no ray escapes are enclosed, never seen: a table leg's top inside its
        // top, whose FIV is its unburied neighbours' (bake::self_shadow).
        let mut enclosed = 0;
        for v in 0..m.positions.len() {
            let shading = (normal_matrix * m.normals[v]).normalize();
            let (x, face) = bake_point(world[v], &ring[v], shading);
            for &side in sides {
                let k = if side > 0.0 { v } else { v + m.positions.len() };
                let own = fiv::env::Fiv(fivs[k].0.map(|f| rotation * f));
                let n = side * shading;
                let fiv = (p.env.fiv_total - own).dot(n).x.max(0.0);
                let truth = gt.irradiance(x + side * face * eps, n, 0).0.x;
                if truth == 0.0 {
                    enclosed += 1;
                    continue;
                }
                let err = (fiv - truth).abs() / e_up;
                worst = worst.max(err);
                sum += err;
                count += 1;
                off += usize::from(err > 0.05);
            }
        }
        let mean = sum / count as f32;
        let off = off as f32 / count as f32;
        eprintln!(
            "{name}: {count} vertex sides ({enclosed} enclosed left out), error of E(up): worst \
             {worst:.5}, mean {mean:.6}, {:.3} % off by more than 5 %",
            100.0 * off
        );
        assert!(
            enclosed as f32 <= enclosed_bound * count as f32,
            "{name}: {enclosed} of {count} enclosed"
        );
        assert!(
            worst <= worst_bound && mean <= mean_bound && off <= off_bound,
            "{name}: worst {worst}, mean {mean}, off {off}"
        );
    }
}

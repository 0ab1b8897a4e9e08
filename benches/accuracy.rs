//! The accuracy matrix (docs/accuracy.md): every mesh of `fiv::study::accuracy::MATRIX_MESHES`
//! (8 characters) under every map of `MATRIX_MAPS` (5), each cell rendered with the ground truth
//! and with FIV (the CPU twin) at 64x33x30 and at `Auto`, measured as `fiv compare` measures:
//! whole-image and geometry-only NRMSE, the share of lit pixels clamped to zero, FLIP after tone
//! mapping both with the ground truth's exposure, and where the error sits (contact band, rest of
//! the ground, the occluders). Mean and worst cell per map.
//!
//! `cargo bench --bench accuracy` (160×120; 2.5 minutes on 2 cores with `--no-auto`, about 40
//! with `Auto`'s bakes; cached in `target/bench-cache`), or `-- --size 96x72 --meshes
//! bunny,plate --maps kerner --no-auto --auto-target 0.005`; `--fiv "partial: CapFit"` adds
//! settings to every cell's `fiv` section. Writes `target/accuracy.csv` too.
//!
//! `--map-files A.hdr,B.exr` runs the matrix's meshes under maps of your own instead (each named
//! by its file stem, unrotated): the check on maps the method was not tuned on
//! (docs/accuracy.md, "Maps outside the matrix").

mod common;
use common::arg;

use std::fmt::Write as _;
use std::path::Path;

use fiv::assets::AssetCache;
use fiv::metrics::nrmse;
use fiv::pipeline::{prepare, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::study::accuracy::{
    classify, matrix_scene, measure, FrameAccuracy, MatrixMap, MATRIX_MAPS, MATRIX_MESHES,
};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let size: String = arg(&args, "--size", "160x120".to_string());
    let (w, h) = size
        .split_once('x')
        .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
        .expect("--size WxH");
    let pick = |flag: &str| -> Option<Vec<String>> {
        let v: String = arg(&args, flag, String::new());
        (!v.is_empty()).then(|| v.split(',').map(str::to_string).collect())
    };
    let meshes = pick("--meshes");
    let maps = pick("--maps");
    let with_auto = !args.iter().any(|a| a == "--no-auto");
    let auto_target: f32 = arg(&args, "--auto-target", 0.005);
    let extra: String = arg(&args, "--fiv", String::new());
    let settings = |grid: &str| match extra.as_str() {
        "" => grid.to_string(),
        more => format!("{grid}, {more}"),
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The matrix's cells take `'static` names; a bench run's few maps are leaked for its life.
    let own_maps: Vec<MatrixMap> = pick("--map-files")
        .unwrap_or_default()
        .into_iter()
        .map(|file| {
            let path = std::fs::canonicalize(&file).unwrap_or_else(|e| panic!("{file}: {e}"));
            let stem = path
                .file_stem()
                .map_or(file.clone(), |s| s.to_string_lossy().into());
            MatrixMap {
                name: Box::leak(stem.into_boxed_str()),
                character: "a map outside the matrix (--map-files)",
                file: Box::leak(path.display().to_string().into_boxed_str()),
                rotation_y: 0.0,
            }
        })
        .collect();
    let all_maps: &[MatrixMap] = if own_maps.is_empty() {
        &MATRIX_MAPS
    } else {
        &own_maps
    };
    let assets = AssetCache::open(&root.join("target/bench-cache")).expect("cache");
    let dir = tempfile::tempdir().expect("temp dir");
    let mut csv = String::from(
        "map,mesh,nrmse,geometry_nrmse,zero_clamped,flip_mean,flip_above_0_1,occluder_nrmse,occluder_share,contact_nrmse,contact_share,ground_nrmse,ground_share,auto_geometry_nrmse,auto_grids,blend_nrmse\n",
    );
    println!("accuracy matrix at {w}x{h}: FIV (CPU twin) against the ground truth (1 sample a pixel, cube 32, lights at the map's resolution)");
    for map in all_maps
        .iter()
        .filter(|m| maps.as_ref().is_none_or(|l| l.iter().any(|x| x == m.name)))
    {
        println!();
        println!("### {} — {}", map.name, map.character);
        println!();
        println!("| mesh | NRMSE | geometry NRMSE | clamped to 0 | FLIP > 0.1 (GT exposure) | occluders | contact band | rest of ground | FLIP mean (GT exposure) | blended vs every pixel's shadow | Auto({auto_target}) geometry NRMSE (grids) |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        let mut geometry = Vec::new();
        for mesh in MATRIX_MESHES.iter().filter(|m| {
            meshes
                .as_ref()
                .is_none_or(|l| l.iter().any(|x| x == m.name))
        }) {
            let path = dir.path().join(format!("{}-{}.ron", mesh.name, map.name));
            std::fs::write(
                &path,
                matrix_scene(root, mesh, map, &settings("\"64x33x30\""), w, h),
            )
            .expect("scene");
            let prepared = prepare(fiv::scene::load_scene(&path).expect("scene"), Some(&assets))
                .expect("prepare");
            let camera = prepared.camera(SizeOverride::default()).expect("camera");
            let (gt, _) =
                prepared.render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {});
            let regions = classify(&prepared.geometry, &camera);
            let tonemap = &prepared.scene.desc.tonemap;
            let fixed = prepared.fiv_assets(&assets, &()).expect("bake");
            let mut cpu = prepared.fiv_renderer(&fixed);
            let (img, _) = cpu.render(&camera, &|_| {});
            // What blending the shadows between pixels (`fiv.shadow_step`) moves the image by.
            cpu.settings.shadow_step = 1;
            let (dense, _) = cpu.render(&camera, &|_| {});
            let blend = nrmse(&dense, &img).expect("same size");
            let a: FrameAccuracy = measure(&gt, &img, &regions, tonemap).expect("measure");
            let auto = with_auto.then(|| {
                std::fs::write(
                    &path,
                    matrix_scene(
                        root,
                        mesh,
                        map,
                        &settings(&format!("Auto(max_nrmse: {auto_target})")),
                        w,
                        h,
                    ),
                )
                .expect("scene");
                let p = prepare(fiv::scene::load_scene(&path).expect("scene"), Some(&assets))
                    .expect("prepare");
                let fa = p.fiv_assets(&assets, &()).expect("bake");
                let (img, _) = p.fiv_renderer(&fa).render(&camera, &|_| {});
                let grids: Vec<String> = fa
                    .grids
                    .iter()
                    .map(|g| g.grid.spec.size.to_string())
                    .collect();
                (
                    measure(&gt, &img, &regions, tonemap).expect("measure"),
                    grids.join(" "),
                )
            });
            let region = |r: fiv::study::accuracy::RegionError| {
                format!("{:.4} ({:.0} %)", r.nrmse, 100.0 * r.share)
            };
            println!(
                "| {} | {:.4} | {:.4} | {:.2} % | {:.1} % | {} | {} | {} | {:.4} | {blend:.1e} | {} |",
                mesh.name,
                a.nrmse,
                a.geometry_nrmse,
                100.0 * a.zero_clamped,
                100.0 * a.flip_above_0_1,
                region(a.occluder),
                region(a.contact),
                region(a.ground),
                a.flip_mean,
                auto.as_ref().map_or("–".into(), |(b, g)| format!(
                    "{:.4} ({g})",
                    b.geometry_nrmse
                )),
            );
            writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{blend}",
                map.name,
                mesh.name,
                a.nrmse,
                a.geometry_nrmse,
                a.zero_clamped,
                a.flip_mean,
                a.flip_above_0_1,
                a.occluder.nrmse,
                a.occluder.share,
                a.contact.nrmse,
                a.contact.share,
                a.ground.nrmse,
                a.ground.share,
                auto.as_ref().map_or(f64::NAN, |(b, _)| b.geometry_nrmse),
                auto.as_ref().map_or(String::new(), |(_, g)| g.clone()),
            )
            .unwrap();
            geometry.push((a.geometry_nrmse, mesh.name));
        }
        if let Some(&(worst, name)) = geometry.iter().max_by(|a, b| a.0.total_cmp(&b.0)) {
            let mean = geometry.iter().map(|g| g.0).sum::<f64>() / geometry.len() as f64;
            println!();
            println!(
                "{}: geometry-only NRMSE mean {mean:.4}, worst {worst:.4} ({name})",
                map.name
            );
        }
    }
    let out = root.join("target/accuracy.csv");
    std::fs::write(&out, csv).expect("csv");
    println!();
    println!("wrote {}", out.display());
}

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
//!
//! `--mitsuba DIR` adds the independent truth: for every cell with a Mitsuba 3 render
//! `DIR/<mesh>-<map>/mitsuba.exr` (written by `examples/mitsuba_export.rs --cell`, at 160×120),
//! the ground truth (4×4 sub-samples a pixel) and FIV (rendered at 4× the size and box-filtered,
//! as Mitsuba filters its pixels) against it: geometry-only NRMSE, their ratio, and the mean
//! brightness over the surfaces against Mitsuba's. Writes `target/accuracy-mitsuba.csv`.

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
    let mitsuba: String = arg(&args, "--mitsuba", String::new());
    let mut against_mitsuba: Vec<MitsubaCell> = Vec::new();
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
            let regions = classify(&prepared.geometry, &camera, prepared.scene.ground());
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
            let reference =
                Path::new(&mitsuba).join(format!("{}-{}/mitsuba.exr", mesh.name, map.name));
            if !mitsuba.is_empty() && reference.is_file() {
                against_mitsuba.push(MitsubaCell::measure(
                    format!("{} × {}", mesh.name, map.name),
                    &reference,
                    &prepared,
                    &fixed,
                    &regions,
                ));
            }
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
    if !against_mitsuba.is_empty() {
        MitsubaCell::report(&against_mitsuba, &root.join("target/accuracy-mitsuba.csv"));
    }
}

/// One cell against Mitsuba 3: the ground truth's and FIV's figures, Mitsuba as the reference.
struct MitsubaCell {
    name: String,
    gt: FrameAccuracy,
    fiv: FrameAccuracy,
    /// Mean radiance over the surfaces, against Mitsuba's, minus 1.
    gt_brightness: f64,
    fiv_brightness: f64,
}

impl MitsubaCell {
    fn measure(
        name: String,
        reference: &Path,
        prepared: &fiv::pipeline::PreparedScene,
        fiv: &fiv::pipeline::FivAssets,
        regions: &[fiv::study::accuracy::Region],
    ) -> MitsubaCell {
        let bytes = std::fs::read(reference).expect("mitsuba.exr");
        let mitsuba = fiv::output::decode_exr(&bytes).expect("mitsuba.exr");
        let camera = prepared.camera(SizeOverride::default()).expect("camera");
        assert_eq!(
            (mitsuba.width, mitsuba.height),
            (camera.width, camera.height),
            "{}: Mitsuba's image is not the cell's size",
            reference.display()
        );
        let options = GroundTruthOptions {
            samples_per_axis: 4,
            ..GroundTruthOptions::default()
        };
        let (gt, _) = prepared.render_ground_truth(&camera, options, &|_| {});
        let fine = prepared
            .camera(SizeOverride {
                width: Some(4 * camera.width as u32),
                height: Some(4 * camera.height as u32),
            })
            .expect("camera");
        let (fine_image, _) = prepared.fiv_renderer(fiv).render(&fine, &|_| {});
        let fiv_image = box_filtered(&fine_image, 4);
        let tonemap = &prepared.scene.desc.tonemap;
        let brightness = |img: &fiv::hdr::HdrImage| {
            let sum = |i: &fiv::hdr::HdrImage| -> f64 {
                (i.pixels.iter().zip(regions))
                    .filter(|(_, r)| **r != fiv::study::accuracy::Region::Sky)
                    .map(|(p, _)| (p.x + p.y + p.z) as f64)
                    .sum()
            };
            sum(img) / sum(&mitsuba) - 1.0
        };
        MitsubaCell {
            name,
            gt: measure(&mitsuba, &gt, regions, tonemap).expect("measure"),
            fiv: measure(&mitsuba, &fiv_image, regions, tonemap).expect("measure"),
            gt_brightness: brightness(&gt),
            fiv_brightness: brightness(&fiv_image),
        }
    }

    fn report(cells: &[MitsubaCell], csv_path: &Path) {
        println!();
        println!("### Against Mitsuba 3 (every surface casting)");
        println!();
        println!("| cell | ground truth vs Mitsuba | FIV vs Mitsuba | FIV / ground truth | FIV clamped to 0 | mean brightness: ground truth, FIV |");
        println!("|---|---|---|---|---|---|");
        let mut csv = String::from(
            "cell,gt_geometry_nrmse,fiv_geometry_nrmse,ratio,fiv_zero_clamped,gt_brightness,fiv_brightness\n",
        );
        for c in cells {
            let ratio = c.fiv.geometry_nrmse / c.gt.geometry_nrmse;
            println!(
                "| {} | {:.4} | {:.4} | {ratio:.2} | {:.2} % | {:+.2} %, {:+.2} % |",
                c.name,
                c.gt.geometry_nrmse,
                c.fiv.geometry_nrmse,
                100.0 * c.fiv.zero_clamped,
                100.0 * c.gt_brightness,
                100.0 * c.fiv_brightness,
            );
            writeln!(
                csv,
                "{},{},{},{ratio},{},{},{}",
                c.name,
                c.gt.geometry_nrmse,
                c.fiv.geometry_nrmse,
                c.fiv.zero_clamped,
                c.gt_brightness,
                c.fiv_brightness
            )
            .unwrap();
        }
        let fiv: Vec<f64> = cells.iter().map(|c| c.fiv.geometry_nrmse).collect();
        let mean = fiv.iter().sum::<f64>() / fiv.len() as f64;
        let worst = fiv.iter().copied().fold(0.0, f64::max);
        let worst_ratio = (cells.iter())
            .map(|c| c.fiv.geometry_nrmse / c.gt.geometry_nrmse)
            .fold(0.0, f64::max);
        let worst_brightness = (cells.iter())
            .map(|c| c.fiv_brightness.abs())
            .fold(0.0, f64::max);
        println!();
        println!(
            "FIV against Mitsuba over {} cells: geometry-only NRMSE mean {mean:.4}, worst {worst:.4}; \
             worst FIV / ground truth {worst_ratio:.2}; worst mean brightness {:.2} %",
            cells.len(),
            100.0 * worst_brightness
        );
        std::fs::write(csv_path, csv).expect("csv");
        println!("wrote {}", csv_path.display());
    }
}

/// `image` averaged over blocks of `k × k` pixels (a box filter, as Mitsuba's pixels are).
fn box_filtered(image: &fiv::hdr::HdrImage, k: usize) -> fiv::hdr::HdrImage {
    let (w, h) = (image.width / k, image.height / k);
    let mut out = fiv::hdr::HdrImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let mut sum = glam::Vec3::ZERO;
            for dy in 0..k {
                for dx in 0..k {
                    sum += image.pixels[(y * k + dy) * image.width + x * k + dx];
                }
            }
            out.pixels[y * w + x] = sum / (k * k) as f32;
        }
    }
    out
}

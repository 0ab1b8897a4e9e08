//! Bake benchmark (issue: FIV baking): the full Stanford bunny under the ILM Kerner map on a
//! 6×32×32 cube map, every grid preset, the self-shadow FIVs, and the cache-hit path of
//! `fiv bake`. Prints a markdown table with the thesis's figures beside ours and checks the
//! targets (64x33x30 ≤ 10 s, 256x129x30 ≤ 120 s, cache hit well under a second).
//!
//! `cargo bench --bench bake` (all presets, about 4 minutes on 2 cores), or name presets:
//! `cargo bench --bench bake -- 32x17x15 64x33x30`.

#[allow(unused)] // the shared allocator; this bench reads no options
mod common;

use std::sync::Arc;
use std::time::Instant;

use fiv::bake::codec::f16_relative_error;
use fiv::bake::{bake_occluder_grid, bake_self_shadow, GridSpec, Occluder};
use fiv::scene::{GridSize, RadialSpacing, Storage};

const THESIS_MINUTES: [(&str, f64, f64); 5] = [
    ("32x17x15", 3.0, 0.28),
    ("64x33x15", 12.0, 1.08),
    ("64x33x30", 24.0, 2.17),
    ("128x65x30", 99.0, 8.56),
    ("256x129x30", 397.0, 34.0),
];

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let wanted: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let scene = fiv::scene::load_scene(&root.join("scenes/bunny.ron")).expect("bunny scene");
    let t = Instant::now();
    let imported = fiv::pipeline::import_scene(scene).expect("import");
    let import_s = t.elapsed().as_secs_f64();
    let bunny = imported.meshes[0].clone();
    let (env, _) = imported.lighting(None).expect("lighting");
    println!(
        "bunny: {} vertices, {} triangles (import {import_s:.3} s); env {} on 6x{n}x{n}, {} lit texels",
        bunny.positions.len(),
        bunny.triangles.len(),
        imported.scene.environment.display(),
        fiv::bake::lit_texels(&env).len(),
        n = env.layout.n
    );
    let occluder = Occluder::new(Arc::clone(&bunny), glam::Vec3::ONE);
    println!();
    println!("| grid | bake (s) | thesis (min) | rays | rays/s | inside samples | f32 MiB | thesis MB | f16 MiB | f16 max error | target |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut missed = Vec::new();
    for (name, thesis_min, thesis_mb) in THESIS_MINUTES {
        if !wanted.is_empty() && !wanted.iter().any(|w| w == name) {
            continue;
        }
        let spec = GridSpec::new(
            GridSize::parse(name).expect("preset"),
            RadialSpacing::Geometric,
        );
        let (grid, stats) = bake_occluder_grid(&occluder, &env, spec, &|_| {});
        let target = match name {
            "64x33x30" => Some(10.0),
            "256x129x30" => Some(120.0),
            _ => None,
        };
        let verdict = match target {
            Some(t) if stats.seconds <= t => format!("≤ {t} s: met"),
            Some(t) => {
                missed.push(format!("{name}: {:.1} s > {t} s", stats.seconds));
                format!("≤ {t} s: MISSED")
            }
            None => "—".into(),
        };
        let mib = |s| spec.data_bytes(s) as f64 / 1048576.0;
        println!(
            "| {name} | {:.2} | {thesis_min} | {:.3e} | {:.3e} | {} | {:.2} | {thesis_mb} | {:.2} | {:.1e} | {verdict} |",
            stats.seconds,
            stats.rays as f64,
            stats.rays_per_second(),
            stats.inside_samples,
            mib(Storage::F32),
            mib(Storage::F16),
            f16_relative_error(&grid.data),
        );
    }
    if wanted.is_empty() || wanted.iter().any(|w| w == "self") {
        let (fivs, stats) = bake_self_shadow(&occluder, &env, false, &|_| {});
        println!(
            "\nself-shadow FIVs: {} vertices in {:.2} s, {:.3e} rays, {:.3e} rays/s, {:.2} MiB (f32)",
            fivs.len(),
            stats.seconds,
            stats.rays as f64,
            stats.rays_per_second(),
            (fivs.len() * 36) as f64 / 1048576.0
        );
    }
    if wanted.is_empty() || wanted.iter().any(|w| w == "hit") {
        // The cache-hit path of `fiv bake` (import, hashing, plan, reading every entry back).
        let cache = tempfile::tempdir().expect("temp dir");
        let assets = fiv::assets::AssetCache::open(cache.path()).expect("cache");
        let scene = || fiv::scene::load_scene(&root.join("scenes/bunny.ron")).expect("scene");
        let first = Instant::now();
        let imported = fiv::pipeline::import_scene(scene()).expect("import");
        fiv::pipeline::bake_scene(&imported, &assets, &mut Default::default(), &()).expect("bake");
        let bake_s = first.elapsed().as_secs_f64();
        let hit = Instant::now();
        let fresh = fiv::assets::AssetCache::open(cache.path()).expect("cache");
        let imported = fiv::pipeline::import_scene(scene()).expect("import");
        let (reports, _) =
            fiv::pipeline::bake_scene(&imported, &fresh, &mut Default::default(), &())
                .expect("bake");
        let hit_s = hit.elapsed().as_secs_f64();
        assert!(reports
            .iter()
            .all(|r| matches!(r.outcome, fiv::assets::Outcome::Reused)));
        println!("\nbunny scene, everything (64x33x30 grid + self-shadow + env): first bake {bake_s:.2} s, cache hit {hit_s:.3} s");
        if hit_s > 1.0 {
            missed.push(format!("cache hit {hit_s:.2} s > 1 s"));
        }
    }
    if missed.is_empty() {
        println!("\nall targets met");
    } else {
        println!("\ntargets missed: {}", missed.join("; "));
    }
}

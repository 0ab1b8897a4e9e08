//! Ground-truth speed (issue 14, part 4): the bunny scene's ground truth with a pixel's shadow
//! rays traced as one bundle (the default) and one at a time, on the same frame; rays per
//! second and the ratio, and that the two images agree.
//!
//! `cargo bench --bench ground_truth` (or `-- --size 256`; about half a minute at 128² on
//! 2 cores).

mod common;
use common::arg;

use std::path::Path;

use fiv::pipeline::{prepare, SizeOverride};
use fiv::render::cpu::{GroundTruthOptions, ShadowTracing};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let size: u32 = arg(&args, "--size", 128);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = fiv::scene::load_scene(&root.join("scenes/bunny.ron")).expect("scene");
    let prepared = prepare(scene, None).expect("prepare");
    let camera = prepared
        .camera(SizeOverride {
            width: Some(size),
            height: Some(size),
        })
        .expect("camera");
    let mut images = Vec::new();
    println!("bunny scene ground truth at {size}x{size}, cube 6x32x32, 1 sample a pixel:");
    println!();
    println!("| shadow rays | seconds | rays | rays/s |");
    println!("|---|---|---|---|");
    for (name, tracing) in [
        ("one bundle a pixel", ShadowTracing::Bundle),
        ("one at a time", ShadowTracing::PerRay),
    ] {
        let options = GroundTruthOptions {
            tracing,
            ..Default::default()
        };
        let (image, stats) = prepared.render_ground_truth(&camera, options, &|_| {});
        println!(
            "| {name} | {:.2} | {:.3e} | {:.3e} |",
            stats.seconds,
            (stats.primary_rays + stats.shadow_rays) as f64,
            stats.rays_per_second()
        );
        images.push((image, stats));
    }
    let (bundle, per_ray) = (&images[0], &images[1]);
    println!();
    println!(
        "bundle / per ray: {:.2}x the rays/s; images agree to NRMSE {:.1e}",
        bundle.1.rays_per_second() / per_ray.1.rays_per_second(),
        fiv::metrics::nrmse(&per_ray.0, &bundle.0).expect("nrmse")
    );
}

//! The ground truth with its lights traced at the map's own resolution (the default) against
//! the same scene integrated on one regular cube fine enough for its smallest light (what it
//! was before: minutes to resample the map onto that cube, and 20–250× the shadow rays).
//!
//! `cargo run --release --example ground_truth_lights -- scenes/tiny.ron 48` (scene, width).
use fiv::pipeline::SizeOverride;
use fiv::render::cpu::GroundTruthOptions;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, scene, width] = &args[..] else {
        anyhow::bail!("usage: ground_truth_lights SCENE.ron WIDTH");
    };
    let p = fiv::pipeline::prepare_scene_file(std::path::Path::new(scene))?;
    let camera = p.camera(SizeOverride {
        width: Some(width.parse()?),
        height: None,
    })?;
    let fine = p.ground_truth_cube();
    let start = std::time::Instant::now();
    let (lights, a) = p.render_ground_truth(&camera, GroundTruthOptions::default(), &|_| {});
    let t_lights = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let options = GroundTruthOptions {
        cube_size: Some(fine),
        ..Default::default()
    };
    let (cube, b) = p.render_ground_truth(&camera, options, &|_| {});
    let t_cube = start.elapsed().as_secs_f64();
    println!(
        "{scene} {}x{}: lights at map resolution {t_lights:.2} s, {:.3e} shadow rays; \
         one 6x{fine}x{fine} cube {t_cube:.2} s, {:.3e} shadow rays; NRMSE between them {:.5}",
        camera.width,
        camera.height,
        a.shadow_rays as f64,
        b.shadow_rays as f64,
        fiv::metrics::nrmse(&cube, &lights).map_err(anyhow::Error::msg)?
    );
    Ok(())
}

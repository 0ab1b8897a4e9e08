//! The frame bench's crowd (`benches/frame.rs`), written as a scene file: bunnies and spheres on
//! a plane under the Kerner map, one fixed camera. Shared with the hot-reload bench, which edits
//! these files under a running `fiv watch`.

use std::path::{Path, PathBuf};

/// Cells of the 10 × 6 layout, nearest the centre first, so every count is a centred crowd.
fn cells() -> Vec<(f32, f32)> {
    let mut cells: Vec<(f32, f32)> = (0..6)
        .flat_map(|r| (0..10).map(move |c| ((c as f32 - 4.5) * 0.8, (r as f32 - 2.5) * 0.8)))
        .collect();
    cells.sort_by(|a, b| (a.0.hypot(a.1)).total_cmp(&b.0.hypot(b.1)));
    cells
}

/// A scene of `count` occluders in its own folder beside the shipped meshes and map.
/// `far` more occluders are put far outside the view, beyond every visible pixel's ρ_max, where
/// tile culling must make them free. `FIV_BENCH_REACH_TOLERANCE` sets `fiv.reach_tolerance`, and
/// `FIV_BENCH_SHADOW` adds `fiv` settings (`FIV_BENCH_SHADOW="shadow_step: 8,
/// shadow_tolerance: 0.005"`). The plane is the scene's ground (it blocks the sky below it);
/// `FIV_BENCH_FLOOR=see-through` writes it `casts_shadows: false`, the non-physical floor
/// (what the cost of the ground is measured against).
pub fn crowd_scene(dir: &Path, count: usize, far: usize, size: u32, overlap: &str) -> PathBuf {
    let tolerance = std::env::var("FIV_BENCH_REACH_TOLERANCE")
        .unwrap_or_else(|_| fiv::scene::FivDesc::DEFAULT_REACH_TOLERANCE.to_string());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut objects = String::new();
    for k in 0..far {
        let (x, z) = (80.0 + 3.0 * (k % 10) as f32, -80.0 - 3.0 * (k / 10) as f32);
        objects.push_str(&format!(
            "(mesh: \"{}/meshes/sphere.obj\", scale: 0.25, translation: ({x}, 0.3, {z}), self_shadows: false),\n",
            root.display()
        ));
    }
    for (k, (x, z)) in cells().into_iter().take(count).enumerate() {
        // Offsets break the grid's regularity a little; each bunny is turned differently.
        let (x, z) = (
            x + 0.1 * (k as f32 * 1.7).sin(),
            z + 0.1 * (k as f32 * 2.3).cos(),
        );
        if k % 2 == 0 {
            objects.push_str(&format!(
                "(mesh: \"{}/meshes/bunny.obj\", scale: 4.0, translation: ({x}, -0.132, {z}), rotation: (0, {}, 0)),\n",
                root.display(),
                (k * 47) % 360
            ));
        } else {
            objects.push_str(&format!(
                "(mesh: \"{}/meshes/sphere.obj\", scale: 0.25, translation: ({x}, 0.3, {z}), self_shadows: false),\n",
                root.display()
            ));
        }
    }
    let text = format!(
        r#"(version: 1,
            camera: (origin: (0, 5.5, 6.5), target: (0, 0, -0.3), fov: 60, width: {size}, height: {size}),
            environment: (path: "{root}/envmaps/KernerEnvLatLong.exr", rotation_y: 20),
            objects: [{objects}
              (mesh: "{root}/meshes/plane.obj", scale: 5, albedo: (0.5, 0.5, 0.5){floor}, self_shadows: false)],
            fiv: (grid: "64x33x30", overlap: {overlap}, rotation: Approximate, reach_tolerance: {tolerance}{only_needed}{shadow}))"#,
        shadow = std::env::var("FIV_BENCH_SHADOW")
            .map(|s| format!(", {s}"))
            .unwrap_or_default(),
        root = root.display(),
        floor = match std::env::var("FIV_BENCH_FLOOR").as_deref() {
            Ok("see-through") => ", casts_shadows: false",
            _ => "",
        },
        // The far spheres shadow nothing the camera sees, so the asset plan would not bake or
        // place them at all; the culling line is about the shading pass dropping them.
        only_needed = if far > 0 {
            ", bake_only_needed: false"
        } else {
            ""
        },
    );
    let path = dir.join(format!("crowd-{count}-{far}.ron"));
    std::fs::write(&path, text).expect("write scene");
    path
}

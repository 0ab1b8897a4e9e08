//! Writes the synthetic lat-long maps of the accuracy table's light types (the thesis compares a
//! single small bright light, two area lights and a natural map): `scenes/envmaps/small_light.exr`
//! and `scenes/envmaps/two_area_lights.exr`, 512×256 RGB float, black but for the lights.
//!
//! `cargo run --release --example light_maps` (the files are committed; this documents them).

use glam::Vec3;

fn direction(az_deg: f32, elev_deg: f32) -> Vec3 {
    let (az, el) = (az_deg.to_radians(), elev_deg.to_radians());
    Vec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos())
}

fn write(path: &std::path::Path, radiance: impl Fn(Vec3) -> Vec3 + Sync) {
    let (w, h) = (512usize, 256usize);
    exr::prelude::write_rgb_file(path, w, h, |i, j| {
        let u = (i as f32 + 0.5) / w as f32;
        let v = (j as f32 + 0.5) / h as f32;
        let c = radiance(fiv::env::latlong_to_direction(u, v));
        (c.x, c.y, c.z)
    })
    .expect("write map");
    println!("wrote {}", path.display());
}

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/envmaps");
    // A disc of 4° radius, 60° up: a sun-like source, white, 40 units of radiance.
    let sun = direction(30.0, 60.0);
    write(&dir.join("small_light.exr"), |d| {
        if d.dot(sun) >= 4f32.to_radians().cos() {
            Vec3::splat(40.0)
        } else {
            Vec3::ZERO
        }
    });
    // Two 30° × 20° panels 40° up, 70° either side of the view direction, warm and cool.
    let panel = |d: Vec3, az: f32| {
        let daz = (d.x.atan2(-d.z).to_degrees() - az + 540.0).rem_euclid(360.0) - 180.0;
        let el = d.y.clamp(-1.0, 1.0).asin().to_degrees();
        daz.abs() <= 15.0 && (el - 40.0).abs() <= 10.0
    };
    write(&dir.join("two_area_lights.exr"), |d| {
        if panel(d, -70.0) {
            Vec3::new(4.0, 3.2, 2.4)
        } else if panel(d, 70.0) {
            Vec3::new(2.2, 2.8, 4.0)
        } else {
            Vec3::ZERO
        }
    });
}

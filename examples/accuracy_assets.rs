//! Writes the procedural meshes and the overcast map of the accuracy matrix
//! (`cargo bench --bench accuracy`, `tests/accuracy.rs`, docs/accuracy.md) into
//! `scenes/accuracy/`: shapes of the kinds the method is weak on that no licensed asset covers.
//!
//! `cargo run --release --example accuracy_assets` (the files are committed; this documents them
//! and makes them again). Every mesh stands on y = 0, fits a unit-ish box, and has no normals in
//! the file (the importer computes them, as for most real OBJ files).

use std::f32::consts::{PI, TAU};
use std::fmt::Write as _;
use std::path::Path;

use exr::prelude::*;
use glam::Vec3;

/// Faces as polygons of vertex indices, counter-clockwise seen from outside.
#[derive(Default)]
struct Obj {
    v: Vec<Vec3>,
    f: Vec<Vec<usize>>,
}

impl Obj {
    /// An axis-aligned box; `open` leaves out faces by name (`-x +x -y +y -z +z`).
    fn cuboid(&mut self, lo: Vec3, hi: Vec3, open: &[&str]) {
        let b = self.v.len();
        for k in 0..8 {
            self.v.push(Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            ));
        }
        let faces = [
            ("-x", [0, 4, 6, 2]),
            ("+x", [1, 3, 7, 5]),
            ("-y", [0, 1, 5, 4]),
            ("+y", [2, 6, 7, 3]),
            ("-z", [0, 2, 3, 1]),
            ("+z", [4, 5, 7, 6]),
        ];
        for (name, q) in faces {
            if !open.contains(&name) {
                self.f.push(q.iter().map(|&i| b + i).collect());
            }
        }
    }

    /// A cylinder about +Y from `y0` to `y1` with `n` sides; caps optional.
    fn cylinder(&mut self, centre: Vec3, r: f32, y0: f32, y1: f32, n: usize, caps: bool) {
        let b = self.v.len();
        for k in 0..n {
            let a = TAU * k as f32 / n as f32;
            let (x, z) = (centre.x + r * a.cos(), centre.z - r * a.sin());
            self.v.push(Vec3::new(x, y0, z));
            self.v.push(Vec3::new(x, y1, z));
        }
        for k in 0..n {
            let (i, j) = (b + 2 * k, b + 2 * ((k + 1) % n));
            self.f.push(vec![i, j, j + 1, i + 1]);
        }
        if caps {
            self.f.push((0..n).rev().map(|k| b + 2 * k).collect());
            self.f.push((0..n).map(|k| b + 2 * k + 1).collect());
        }
    }

    /// A UV sphere (or the part of it with polar angle below `max_polar`: an open shell).
    fn sphere(&mut self, centre: Vec3, r: f32, rings: usize, sides: usize, max_polar: f32) {
        let b = self.v.len();
        let rows = rings + 1;
        for i in 0..rows {
            let polar = max_polar * i as f32 / rings as f32;
            for k in 0..sides {
                let a = TAU * k as f32 / sides as f32;
                self.v.push(
                    centre
                        + r * Vec3::new(polar.sin() * a.cos(), polar.cos(), -polar.sin() * a.sin()),
                );
            }
        }
        for i in 0..rings {
            for k in 0..sides {
                let (a, c) = (b + i * sides + k, b + i * sides + (k + 1) % sides);
                let (d, e) = (a + sides, c + sides);
                // Rows go from the top down: (a, d, e, c) is counter-clockwise from outside.
                if i == 0 {
                    self.f.push(vec![a, d, e]);
                } else if i == rings - 1 && max_polar >= PI {
                    self.f.push(vec![a, d, c]);
                } else {
                    self.f.push(vec![a, d, e, c]);
                }
            }
        }
    }

    fn write(&self, path: &Path, comment: &str) {
        let mut s = format!(
            "# {comment}\n# Written by examples/accuracy_assets.rs (fiv); public domain.\n"
        );
        for p in &self.v {
            writeln!(s, "v {:.5} {:.5} {:.5}", p.x, p.y, p.z).unwrap();
        }
        for f in &self.f {
            let idx: Vec<String> = f.iter().map(|i| (i + 1).to_string()).collect();
            writeln!(s, "f {}", idx.join(" ")).unwrap();
        }
        std::fs::write(path, s).expect("write mesh");
        println!(
            "wrote {} ({} vertices, {} faces)",
            path.display(),
            self.v.len(),
            self.f.len()
        );
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/accuracy");
    std::fs::create_dir_all(root.join("meshes")).unwrap();
    std::fs::create_dir_all(root.join("envmaps")).unwrap();

    // A coarse four-legged table: thin legs touching the ground carry the contact error.
    let mut table = Obj::default();
    table.cuboid(Vec3::new(-0.5, 0.55, -0.3), Vec3::new(0.5, 0.62, 0.3), &[]);
    for (x, z) in [(-0.44, -0.24), (0.44, -0.24), (-0.44, 0.24), (0.44, 0.24)] {
        table.cuboid(
            Vec3::new(x - 0.03, 0.0, z - 0.03),
            Vec3::new(x + 0.03, 0.55, z + 0.03),
            &[],
        );
    }
    table.write(
        &root.join("meshes/table.obj"),
        "A coarse table on four thin legs.",
    );

    // A multi-part assembly: a box housing open at the front, thin one-sided fins standing on
    // its top, an open tube lying beside it, a base plate: open parts, thin fins, box housings.
    let mut asm = Obj::default();
    asm.cuboid(Vec3::new(-0.5, 0.0, -0.4), Vec3::new(0.5, 0.04, 0.4), &[]);
    asm.cuboid(
        Vec3::new(-0.35, 0.04, -0.3),
        Vec3::new(0.15, 0.4, 0.25),
        &["+z"],
    );
    for k in 0..5 {
        let x = -0.3 + 0.1 * k as f32;
        // A fin: two faces back to back would be closed; one quad is an open, zero-thickness part.
        let b = asm.v.len();
        asm.v.extend([
            Vec3::new(x, 0.4, -0.25),
            Vec3::new(x, 0.4, 0.2),
            Vec3::new(x, 0.6, 0.2),
            Vec3::new(x, 0.6, -0.25),
        ]);
        asm.f.push(vec![b, b + 1, b + 2, b + 3]);
    }
    asm.cylinder(Vec3::new(0.33, 0.0, 0.0), 0.1, 0.04, 0.5, 16, false);
    asm.cuboid(Vec3::new(0.22, 0.04, 0.2), Vec3::new(0.45, 0.16, 0.35), &[]);
    asm.write(
        &root.join("meshes/assembly.obj"),
        "An assembly: base plate, a box housing open at +z, five one-sided fins, an open tube, a block.",
    );

    // A plate lying on the ground: flat, thin, with a low rim.
    let mut plate = Obj::default();
    plate.cylinder(Vec3::ZERO, 0.5, 0.0, 0.02, 48, true);
    plate.cylinder(Vec3::ZERO, 0.5, 0.02, 0.06, 48, false);
    plate.write(
        &root.join("meshes/plate.obj"),
        "A thin round plate (r 0.5, 2 cm) with an open 4 cm rim.",
    );

    // Open, separate parts (the kind suzanne is): an open hemispherical shell, two separate
    // spheres inside it, and an open cone.
    let mut parts = Obj::default();
    parts.sphere(Vec3::new(0.0, 0.45, 0.0), 0.45, 12, 32, PI * 0.55);
    parts.sphere(Vec3::new(-0.15, 0.25, 0.1), 0.1, 8, 16, PI);
    parts.sphere(Vec3::new(0.15, 0.25, 0.1), 0.1, 8, 16, PI);
    parts.cylinder(Vec3::new(0.0, 0.0, 0.0), 0.06, 0.0, 0.2, 12, false);
    parts.write(
        &root.join("meshes/open_parts.obj"),
        "Open, separate parts: an open hemispherical shell over two separate spheres and an open tube.",
    );

    // An overcast sky (CIE standard overcast: L(θ) ∝ (1 + 2 cos θ)/3 above the horizon) over a
    // dim grey ground, 512 × 256.
    let (w, h) = (512, 256);
    let channels = SpecificChannels::rgb(|Vec2(i, j): Vec2<usize>| {
        let v = (j as f32 + 0.5) / h as f32;
        let _ = i;
        let cos_theta = (PI * v).cos();
        let c = if cos_theta > 0.0 {
            Vec3::new(0.95, 1.0, 1.05) * (1.0 + 2.0 * cos_theta) / 3.0
        } else {
            Vec3::splat(0.12)
        };
        (c.x, c.y, c.z)
    });
    let path = root.join("envmaps/overcast.exr");
    Image::from_encoded_channels((w, h), Encoding::SMALL_LOSSLESS, channels)
        .write()
        .to_file(&path)
        .expect("write map");
    println!("wrote {}", path.display());
}

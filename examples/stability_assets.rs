//! Writes the meshes and maps of the stability suite (`scenes/stability/`, `tests/stability.rs`):
//! one asset per failure mode of algorithms.md §1.14 and §3.5 that the shipped data lacks.
//!
//! `cargo run --release --example stability_assets` (the files are committed; this documents
//! them and makes them again). Maps are ZIP-compressed EXR, so the flat ones take a few kB.

use std::f32::consts::{PI, TAU};
use std::fmt::Write as _;
use std::path::Path;

use exr::prelude::*;
use glam::Vec3;

fn direction(az_deg: f32, elev_deg: f32) -> Vec3 {
    let (az, el) = (az_deg.to_radians(), elev_deg.to_radians());
    Vec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos())
}

fn write_map(
    path: &Path,
    w: usize,
    h: usize,
    radiance: impl Fn(usize, usize, Vec3) -> Vec3 + Sync,
) {
    let channels = SpecificChannels::rgb(|Vec2(i, j): Vec2<usize>| {
        let u = (i as f32 + 0.5) / w as f32;
        let v = (j as f32 + 0.5) / h as f32;
        let c = radiance(i, j, fiv::env::latlong_to_direction(u, v));
        (c.x, c.y, c.z)
    });
    Image::from_encoded_channels((w, h), Encoding::SMALL_LOSSLESS, channels)
        .write()
        .to_file(path)
        .expect("write map");
    println!("wrote {}", path.display());
}

/// An OBJ with per-vertex normals (`f a//a ...`), counter-clockwise seen from outside.
fn write_obj(path: &Path, comment: &str, verts: &[(Vec3, Vec3)], faces: &[[usize; 3]]) {
    let mut s =
        format!("# {comment} Written by examples/stability_assets.rs (fiv); public domain.\n");
    for (p, _) in verts {
        writeln!(s, "v {:.6} {:.6} {:.6}", p.x, p.y, p.z).unwrap();
    }
    for (_, n) in verts {
        writeln!(s, "vn {:.6} {:.6} {:.6}", n.x, n.y, n.z).unwrap();
    }
    for f in faces {
        // Coincident corners (a grid's pole) make no triangle; the rest wind counter-clockwise
        // about their vertex normals.
        let [pa, pb, pc] = f.map(|i| verts[i].0);
        let cross = (pb - pa).cross(pc - pa);
        if cross.length() < 1e-9 && !comment.contains("zero area") {
            continue;
        }
        let normal: Vec3 = f.iter().map(|&i| verts[i].1).sum();
        let f = if cross.dot(normal) < 0.0 {
            [f[0], f[2], f[1]]
        } else {
            *f
        };
        let [a, b, c] = f.map(|i| i + 1);
        writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}").unwrap();
    }
    std::fs::write(path, s).expect("write mesh");
    println!("wrote {}", path.display());
}

/// A `(u, v)` grid of vertices from `f`, with triangles; `wrap_u` joins the last column to the first.
fn grid_mesh(
    nu: usize,
    nv: usize,
    wrap_u: bool,
    f: impl Fn(f32, f32) -> (Vec3, Vec3),
) -> (Vec<(Vec3, Vec3)>, Vec<[usize; 3]>) {
    let cols = if wrap_u { nu } else { nu + 1 };
    let mut verts = Vec::new();
    for j in 0..=nv {
        for i in 0..cols {
            verts.push(f(i as f32 / nu as f32, j as f32 / nv as f32));
        }
    }
    let mut faces = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let i1 = if wrap_u { (i + 1) % nu } else { i + 1 };
            let (a, b) = (j * cols + i, j * cols + i1);
            let (c, d) = ((j + 1) * cols + i, (j + 1) * cols + i1);
            faces.push([a, c, b]);
            faces.push([b, c, d]);
        }
    }
    (verts, faces)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/stability");
    let (maps, meshes) = (root.join("envmaps"), root.join("meshes"));
    std::fs::create_dir_all(&maps).unwrap();
    std::fs::create_dir_all(&meshes).unwrap();

    // A point-like light: exactly one texel of a 256×128 map, 60° up, black elsewhere.
    let (pw, ph) = (256usize, 128usize);
    let light = direction(30.0, 60.0);
    let (li, lj) = {
        let (u, v) = fiv::env::direction_to_latlong(light);
        ((u * pw as f32) as usize, (v * ph as f32) as usize)
    };
    write_map(&maps.join("point_light.exr"), pw, ph, |i, j, _| {
        if (i, j) == (li, lj) {
            Vec3::splat(1.0e4)
        } else {
            Vec3::ZERO
        }
    });
    // A sun-like map: a 1.5°-radius disc of radiance 2000, 45° up, over a blue sky (brighter
    // towards the horizon) and a grey ground: about 4:1 sun to sky on a level receiver.
    let sun = direction(-40.0, 45.0);
    write_map(&maps.join("sun.exr"), 512, 256, |_, _, d| {
        if d.dot(sun) >= 1.5f32.to_radians().cos() {
            Vec3::splat(2000.0)
        } else if d.y >= 0.0 {
            Vec3::new(0.25, 0.4, 0.8) * (1.0 - 0.5 * d.y)
        } else {
            Vec3::splat(0.15)
        }
    });
    // An overcast sky (brighter towards the zenith, dark ground): soft light whose shadows reach
    // far, for the partial-occluder and far-field cases.
    write_map(&maps.join("overcast.exr"), 128, 64, |_, _, d| {
        if d.y >= 0.0 {
            Vec3::new(0.9, 0.95, 1.0) * (0.3 + 0.7 * d.y)
        } else {
            Vec3::splat(0.05)
        }
    });
    // Degenerate lighting: all zero, and a sky with NaN, ±Inf and negative texels.
    write_map(&maps.join("zero.exr"), 32, 16, |_, _, _| Vec3::ZERO);
    write_map(&maps.join("bad_texels.exr"), 64, 32, |i, j, d| {
        match (i * 7 + j * 13) % 41 {
            0 => Vec3::splat(f32::NAN),
            1 => Vec3::new(f32::INFINITY, 1.0, 1.0),
            2 => Vec3::new(1.0, f32::NEG_INFINITY, 1.0),
            3 => Vec3::splat(-5.0),
            _ => Vec3::new(0.6, 0.7, 1.0) * (0.5 + 0.5 * d.y.max(0.0)),
        }
    });
    // An all-zero HDR photograph for the tone mappers.
    write_map(&root.join("black.exr"), 64, 48, |_, _, _| Vec3::ZERO);

    // A torus lying on the ground (major radius 0.5, minor 0.1): the ground under its hole is
    // within ρ_min = 0.2 R of the grid's centre, and it touches the ground along a circle.
    let (verts, faces) = grid_mesh(64, 16, true, |u, v| {
        let (a, b) = (u * TAU, v * TAU);
        let ring = Vec3::new(a.cos(), 0.0, -a.sin());
        let n = ring * b.cos() + Vec3::Y * b.sin();
        (ring * 0.5 + n * 0.1, n)
    });
    write_obj(
        &meshes.join("torus.obj"),
        "Torus, major radius 0.5, minor 0.1, in the XZ plane.",
        &verts,
        &faces,
    );
    // An open hemispherical bowl (radius 0.5, opening up, rim at y = 0): an open mesh.
    let (verts, faces) = grid_mesh(48, 12, true, |u, v| {
        let (a, polar) = (u * TAU, PI * 0.5 + v * PI * 0.5);
        let n = Vec3::new(polar.sin() * a.cos(), polar.cos(), -polar.sin() * a.sin());
        (n * 0.5, n)
    });
    write_obj(
        &meshes.join("bowl.obj"),
        "Open hemisphere (bowl), radius 0.5, rim at y = 0, outward normals.",
        &verts,
        &faces,
    );
    // An elongated box 1.6 × 0.2 × 0.4 with flat faces: not symmetric about +Y, so rotating it
    // against the map changes its shadow.
    let half = Vec3::new(0.8, 0.1, 0.2);
    let mut verts = Vec::new();
    let mut faces = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let (t, b) = (
                Vec3::from(match axis {
                    0 => [0.0, 1.0, 0.0],
                    1 => [0.0, 0.0, 1.0],
                    _ => [1.0, 0.0, 0.0],
                }),
                n.cross(Vec3::from(match axis {
                    0 => [0.0, 1.0, 0.0],
                    1 => [0.0, 0.0, 1.0],
                    _ => [1.0, 0.0, 0.0],
                })),
            );
            let base = verts.len();
            for (s, r) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                verts.push(((n + t * s + b * r) * half, n));
            }
            faces.push([base, base + 1, base + 2]);
            faces.push([base, base + 2, base + 3]);
        }
    }
    write_obj(
        &meshes.join("slab.obj"),
        "Box 1.6 x 0.2 x 0.4, flat normals.",
        &verts,
        &faces,
    );
    // A single 1 × 0.6 quad in the XZ plane facing +Y (the scene makes it two-sided).
    let card = [(-0.5, -0.3), (0.5, -0.3), (0.5, 0.3), (-0.5, 0.3)]
        .map(|(x, z)| (Vec3::new(x, 0.0, z), Vec3::Y));
    write_obj(
        &meshes.join("card.obj"),
        "Quad 1 x 0.6, zero thickness.",
        &card,
        &[[0, 2, 1], [0, 3, 2]],
    );
    // Zero area: every triangle has coincident or collinear corners.
    let line = [0.0, 0.5, 1.0].map(|x| (Vec3::new(x, x, 0.0), Vec3::Z));
    write_obj(
        &meshes.join("degenerate.obj"),
        "Three collinear vertices: every triangle has zero area.",
        &line,
        &[[0, 1, 2], [0, 0, 1], [2, 1, 1]],
    );
}

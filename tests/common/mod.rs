//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use glam::Vec3;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn scenes() -> PathBuf {
    repo().join("scenes")
}

pub fn data() -> PathBuf {
    repo().join("tests/data")
}

/// Khronos's BoxTextured in its three forms (under `data()/gltf`): .gltf with a .bin and a PNG
/// beside it, .gltf with data URIs, and .glb.
pub const BOX_TEXTURED_FORMS: [&str; 3] = [
    "BoxTextured-glTF/BoxTextured.gltf",
    "BoxTextured-glTF-Embedded/BoxTextured.gltf",
    "BoxTextured-glTF-Binary/BoxTextured.glb",
];

/// An HDR image file read as an image (a photograph, or a map seen as one).
pub fn hdr_image(path: &Path) -> fiv::hdr::HdrImage {
    let map = fiv::import::read_hdr_image(path).unwrap();
    fiv::hdr::HdrImage {
        width: map.width,
        height: map.height,
        pixels: map.texels,
    }
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

/// Writes a float RGB lat-long EXR whose texel `(i, j)` is `f(i, j)`.
pub fn write_latlong_exr(path: &Path, w: usize, h: usize, f: impl Fn(usize, usize) -> Vec3 + Sync) {
    exr::prelude::write_rgb_file(path, w, h, |x, y| {
        let c = f(x, y);
        (c.x, c.y, c.z)
    })
    .unwrap();
}

/// Links the shipped meshes into `dir/meshes` so scenes written there can use them.
pub fn copy_mesh(dir: &Path, name: &str) {
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::copy(
        scenes().join("meshes").join(name),
        dir.join("meshes").join(name),
    )
    .unwrap();
}

/// Minimal standard base64 (data URIs in test glTF files).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A scene folder with the sphere, the plane and an env map (`sky.exr`: uniform, or the Kerner
/// map), holding one scene built from `objects` and `fiv` settings.
pub fn sphere_scene(dir: &Path, env: &str, objects: &str, fiv: &str) -> std::path::PathBuf {
    copy_mesh(dir, "sphere.obj");
    copy_mesh(dir, "plane.obj");
    std::fs::create_dir_all(dir.join("envmaps")).unwrap();
    let sky = dir.join("envmaps/sky.exr");
    if env == "uniform" {
        write_latlong_exr(&sky, 32, 16, |_, _| Vec3::ONE);
    } else {
        std::fs::copy(scenes().join("envmaps/KernerEnvLatLong.exr"), &sky).unwrap();
    }
    write(
        dir,
        "scene.ron",
        &format!(
            r#"(version: 1,
                camera: (origin: (0, 2.2, 3.2), target: (0, 0.3, 0), fov: 50, width: 48, height: 36),
                environment: (path: "envmaps/sky.exr", cube_size: 16, rotation_y: 20),
                fiv: ({fiv}),
                objects: [{objects}
                  (mesh: "meshes/plane.obj", scale: 3, casts_shadows: false, self_shadows: false)])"#
        ),
    )
}

/// Loads and prepares a scene with an asset cache in `cache`.
pub fn prepared(
    path: &Path,
    cache: &Path,
) -> (fiv::pipeline::PreparedScene, fiv::assets::AssetCache) {
    let assets = fiv::assets::AssetCache::open(cache).unwrap();
    (
        fiv::pipeline::prepare(fiv::scene::load_scene(path).unwrap(), Some(&assets)).unwrap(),
        assets,
    )
}

/// One sphere of radius 0.5 floating over the plane, without self-shadowing.
pub const SPHERE: &str =
    r#"(mesh: "meshes/sphere.obj", scale: 0.5, translation: (0, 0.8, 0), self_shadows: false),"#;

/// The GPU for the GPU tests: without an adapter they fail, unless `FIV_ALLOW_NO_GPU=1`, which
/// skips them and says so.
pub fn gpu() -> Option<fiv::gpu::GpuContext> {
    match fiv::gpu::GpuContext::new() {
        Ok(ctx) => Some(ctx),
        Err(e) if std::env::var("FIV_ALLOW_NO_GPU").as_deref() == Ok("1") => {
            eprintln!("SKIPPED (FIV_ALLOW_NO_GPU=1): {e}");
            None
        }
        Err(e) => panic!("{e} (set FIV_ALLOW_NO_GPU=1 to skip the GPU tests)"),
    }
}

/// The FIV frame of the still scene at `path`, as `fiv render` makes it on `device`.
pub fn render_still_fiv(
    path: &Path,
    assets: &fiv::assets::AssetCache,
    device: &fiv::render::FivDevice,
) -> fiv::hdr::HdrImage {
    let prepared =
        fiv::pipeline::prepare(fiv::scene::load_scene(path).unwrap(), Some(assets)).unwrap();
    let fiv_assets = prepared.fiv_assets(assets, &()).unwrap();
    let camera = prepared
        .camera(fiv::pipeline::SizeOverride::default())
        .unwrap();
    prepared
        .render_fiv_on(device, &camera, &fiv_assets, &|_| {})
        .unwrap()
        .0
}

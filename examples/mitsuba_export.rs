//! Writes what an independent renderer (Mitsuba 3, through the shared reference tools'
//! `mitsuba_direct.py`) needs to render a scene exactly as fiv's ground truth sees it, so that
//! `fiv compare SCENE --reference mitsuba.exr` can check our ground truth against it
//! (docs/measurements.md, "Against Mitsuba 3 on the accuracy matrix"):
//!
//!     cargo run --release --example mitsuba_export -- SCENE.ron OUTDIR [UPSAMPLE] [SPP]
//!     cargo run --release --example mitsuba_export -- --cell MESH MAP OUTDIR [UPSAMPLE] [SPP]
//!
//! `--cell` first writes the accuracy-matrix cell `MESH × MAP` as `OUTDIR/scene.ron` (its plane
//! the scene's ground, casting as every surface in Mitsuba does).
//!
//! Into OUTDIR: every object as a world-space OBJ with the normals fiv shades with (the meshes as
//! imported, refined for self-shadowing as the ground truth traces them); the map up-sampled
//! `UPSAMPLE`× (default 8) by repeating texels, so that Mitsuba's row placement (v = j/(H−1)) and
//! ours ((j+½)/H) see the same radiance to 1/(2·UPSAMPLE) of a texel; and `mitsuba.sh`, the
//! command line (the camera, per-object albedo, the map's rotation, `SPP` samples a pixel,
//! default 16384). Set `FIV_REF_TOOLS` to the folder holding `mitsuba_direct.py`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fiv::hdr::HdrImage;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: mitsuba_export SCENE.ron OUTDIR [UPSAMPLE] [SPP]\n       \
                 mitsuba_export --cell MESH MAP OUTDIR [UPSAMPLE] [SPP]";
    let (scene_path, out, rest) = if args.first().map(String::as_str) == Some("--cell") {
        let [_, mesh, map, out, rest @ ..] = args.as_slice() else {
            return Err(usage.into());
        };
        let out = PathBuf::from(out);
        std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        let scene = out.join("scene.ron");
        std::fs::write(&scene, cell_scene(mesh, map)?)
            .map_err(|e| format!("{}: {e}", scene.display()))?;
        (scene, out, rest)
    } else {
        let [scene, out, rest @ ..] = args.as_slice() else {
            return Err(usage.into());
        };
        (PathBuf::from(scene), PathBuf::from(out), rest)
    };
    let number = |k: usize, default: usize| -> Result<usize, String> {
        rest.get(k).map_or(Ok(default), |s| {
            s.parse()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or(format!("{s}: expected a whole number ≥ 1\n{usage}"))
        })
    };
    let (upsample, spp) = (number(0, 8)?, number(1, 16384)?);
    export(&scene_path, &out, upsample, spp)
}

/// The matrix cell's scene text.
fn cell_scene(mesh: &str, map: &str) -> Result<String, String> {
    use fiv::study::accuracy::{matrix_scene, MATRIX_MAPS, MATRIX_MESHES};
    let names = |v: Vec<&str>| v.join(", ");
    let mesh = MATRIX_MESHES
        .iter()
        .find(|m| m.name == mesh)
        .ok_or(format!(
            "{mesh}: not a matrix mesh (one of {})",
            names(MATRIX_MESHES.iter().map(|m| m.name).collect())
        ))?;
    let map = MATRIX_MAPS.iter().find(|m| m.name == map).ok_or(format!(
        "{map}: not a matrix map (one of {})",
        names(MATRIX_MAPS.iter().map(|m| m.name).collect())
    ))?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Ok(matrix_scene(root, mesh, map, "\"64x33x30\"", 160, 120))
}

fn export(scene_path: &Path, out: &Path, upsample: usize, spp: usize) -> Result<(), String> {
    let scene = fiv::scene::load_scene(scene_path).map_err(|e| e.to_string())?;
    if let Some(o) = scene.objects.iter().find(|o| !o.casts_shadows) {
        return Err(format!(
            "{}: object {} casts no shadows; Mitsuba has no such switch, so its image would \
             differ from our ground truth there (set casts_shadows: true to compare)",
            scene_path.display(),
            o.name
        ));
    }
    let imported = fiv::pipeline::import_scene(scene).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut command = String::from(
        "#!/bin/sh\n# Written by `cargo run --example mitsuba_export`; renders what fiv's \
         ground truth renders.\nset -e\ncd \"$(dirname \"$0\")\"\n\
         python3 \"${FIV_REF_TOOLS:?set FIV_REF_TOOLS to the folder of mitsuba_direct.py}/mitsuba_direct.py\"",
    );
    let mut two_sided = false;
    for (k, object) in imported.scene.objects.iter().enumerate() {
        let mesh = &imported.meshes[object.mesh];
        if mesh.materials.len() > 1
            || mesh.materials.iter().any(|m| m.texture.is_some())
            || !mesh.colors.is_empty()
        {
            return Err(format!(
                "{}: object {} has several materials, textures or vertex colours; \
                 mitsuba_direct.py takes one albedo a mesh",
                scene_path.display(),
                object.name
            ));
        }
        let albedo = object.albedo.unwrap_or(mesh.materials[0].base_color);
        let file = format!("object{k}.obj");
        std::fs::write(out.join(&file), world_obj(mesh, &object.transform))
            .map_err(|e| format!("{}: {e}", out.join(&file).display()))?;
        let _ = write!(
            command,
            " \\\n  --mesh {file} --albedo {},{},{}",
            albedo.x, albedo.y, albedo.z
        );
        two_sided |= object.two_sided;
    }
    let map = &imported.map;
    let mut up = HdrImage::new(map.width * upsample, map.height * upsample);
    for (k, p) in up.pixels.iter_mut().enumerate() {
        let (x, y) = (k % up.width, k / up.width);
        *p = map.texel(x / upsample, y / upsample);
    }
    let env = out.join("env.exr");
    let bytes = fiv::output::encode_exr(&env, &up).map_err(|e| e.to_string())?;
    fiv::output::write_files(&[(&env, &bytes)]).map_err(|e| e.to_string())?;
    let camera = &imported.scene.desc.camera;
    let v = |a: [f32; 3]| format!("{},{},{}", a[0], a[1], a[2]);
    let _ = write!(
        command,
        " \\\n  --env env.exr --env-rot-y {} --origin={} --target={} --up={} --fov {} \
         --res {} {} --spp {spp}{} --out mitsuba.exr\n",
        imported.scene.desc.environment.rotation_y,
        v(camera.origin),
        v(camera.target),
        v(camera.up),
        camera.fov,
        camera.width,
        camera.height,
        if two_sided { " --twosided" } else { "" },
    );
    let script = out.join("mitsuba.sh");
    std::fs::write(&script, command).map_err(|e| format!("{}: {e}", script.display()))?;
    println!(
        "{}: {} objects, map {}x{} up-sampled x{upsample}; run `sh {}`, then `fiv compare {} \
         --spp-axis 4 --reference {}`",
        out.display(),
        imported.scene.objects.len(),
        map.width,
        map.height,
        script.display(),
        scene_path.display(),
        out.join("mitsuba.exr").display()
    );
    Ok(())
}

/// The mesh in world space as OBJ text, with its shading normals (inverse-transpose transformed).
fn world_obj(mesh: &fiv::import::Mesh, transform: &glam::Affine3A) -> String {
    let normal_matrix = transform.matrix3.inverse().transpose();
    let mut text = String::with_capacity(mesh.positions.len() * 64 + mesh.triangles.len() * 32);
    for p in &mesh.positions {
        let p = transform.transform_point3(*p);
        let _ = writeln!(text, "v {} {} {}", p.x, p.y, p.z);
    }
    for n in &mesh.normals {
        let n = (normal_matrix * glam::Vec3A::from(*n)).normalize_or_zero();
        let _ = writeln!(text, "vn {} {} {}", n.x, n.y, n.z);
    }
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        let _ = writeln!(text, "f {a}//{a} {b}//{b} {c}//{c}");
    }
    text
}

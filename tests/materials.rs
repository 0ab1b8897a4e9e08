//! Materials from the asset files: texels read back at known UVs on every path (ground truth,
//! CPU twin, GPU), sRGB decoding, per-part colours, and that editing a texture or a `.mtl`
//! changes the image but rebakes nothing.

mod common;

use std::path::Path;

use common::*;
use fiv::assets::Outcome;
use fiv::pipeline::{import_scene, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::render::gpu::GpuFivRenderer;
use glam::Vec3;

/// The 4×4 test texture: distinct sRGB bytes per texel, spanning the curve's both branches.
fn texel_bytes(tx: u32, ty: u32) -> [u8; 4] {
    [
        (tx * 70 + 5) as u8,
        (ty * 60 + 30) as u8,
        [0, 10, 128, 255][tx as usize],
        255,
    ]
}

/// IEC 61966-2-1, written out here independently of the library's table.
fn srgb(byte: u8) -> f32 {
    let c = byte as f64 / 255.0;
    (if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

/// A unit quad facing +Z (x, y in [-1, 1]) split into a left and a right half, each with its
/// own material, under a uniform white sky; the camera looks straight at it so that pixel
/// `(i, j)` of the 12×12 image sees UV ((i + ½)/12, (j + ½)/12): pixel (3tx + 1, 3ty + 1) is the
/// centre of texel (tx, ty).
fn quad_scene(
    dir: &Path,
    left: &str,
    right: &str,
    albedo: &str,
    extra_objects: &str,
) -> std::path::PathBuf {
    write(
        dir,
        "quad.obj",
        "mtllib quad.mtl\n\
         v -1 -1 0\nv 0 -1 0\nv 1 -1 0\nv 1 1 0\nv 0 1 0\nv -1 1 0\n\
         vt 0 0\nvt 0.5 0\nvt 1 0\nvt 1 1\nvt 0.5 1\nvt 0 1\n\
         usemtl left\nf 1/1 2/2 5/5 6/6\n\
         usemtl right\nf 2/2 3/3 4/4 5/5\n",
    );
    write(
        dir,
        "quad.mtl",
        &format!("newmtl left\n{left}\n\nnewmtl right\n{right}\n"),
    );
    let texture = image::RgbaImage::from_fn(4, 4, |x, y| image::Rgba(texel_bytes(x, y)));
    texture.save(dir.join("texture.png")).unwrap();
    write_latlong_exr(&dir.join("sky.exr"), 32, 16, |_, _| Vec3::ONE);
    write(
        dir,
        "scene.ron",
        &format!(
            r#"(version: 1,
                camera: (origin: (0, 0, 1), target: (0, 0, 0), fov: 90, width: 12, height: 12),
                environment: (path: "sky.exr", cube_size: 16),
                objects: [(mesh: "quad.obj", casts_shadows: false, self_shadows: false{albedo}){extra_objects}])"#
        ),
    )
}

/// The scene's frame on every path: ground truth, CPU twin, and GPU (where an adapter exists;
/// CI has one).
fn renders(scene: &Path, cache: &Path) -> Vec<(&'static str, fiv::hdr::HdrImage)> {
    let (p, assets) = prepared(scene, cache);
    let cam = p.camera(SizeOverride::default()).unwrap();
    let (gt, _) = p.render_ground_truth(&cam, GroundTruthOptions::default(), &|_| {});
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let cpu_renderer = p.fiv_renderer(&fa);
    let (cpu, _) = cpu_renderer.render(&cam, &|_| {});
    let mut out = vec![("ground truth", gt), ("CPU twin", cpu)];
    if let Some(ctx) = gpu() {
        let mut gpu = GpuFivRenderer::new(&ctx, &cpu_renderer).unwrap();
        out.push(("GPU", gpu.render(&cam).unwrap().0));
    }
    out
}

#[test]
fn texels_read_back_at_known_uvs_on_every_path_with_srgb_decoding() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let textured = "Kd 1 1 1\nmap_Kd texture.png";
    let scene = quad_scene(dir.path(), textured, textured, "", "");
    // The same quad with albedo 1: what each path's irradiance makes of a white surface.
    let white_dir = tempfile::tempdir().unwrap();
    let white = quad_scene(
        white_dir.path(),
        textured,
        textured,
        ", albedo: (1, 1, 1)",
        "",
    );
    let lit = renders(&white, cache.path());
    let seen = renders(&scene, cache.path());
    assert_eq!(seen.len(), lit.len());
    for ((path, image), (_, white)) in seen.iter().zip(&lit) {
        // f16 albedo in the GPU's G-buffer: 2^-11 relative.
        let tolerance = if *path == "GPU" { 1e-3 } else { 1e-5 };
        for ty in 0..4 {
            for tx in 0..4 {
                let i = (3 * ty + 1) as usize * 12 + (3 * tx + 1) as usize;
                let b = texel_bytes(tx, ty);
                let expected = Vec3::new(srgb(b[0]), srgb(b[1]), srgb(b[2])) * white.pixels[i];
                let got = image.pixels[i];
                assert!(
                    (got - expected).abs().max_element()
                        <= tolerance * white.pixels[i].max_element(),
                    "{path}: texel ({tx}, {ty}) read {got} at its centre, expected {expected}"
                );
            }
        }
    }
}

#[test]
fn each_part_keeps_its_own_material_colour() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let scene = quad_scene(dir.path(), "Kd 0.9 0.1 0.2", "Kd 0.1 0.3 0.7", "", "");
    let white_dir = tempfile::tempdir().unwrap();
    let white = quad_scene(
        white_dir.path(),
        "Kd 1 1 1",
        "Kd 1 1 1",
        ", albedo: (1, 1, 1)",
        "",
    );
    let lit = renders(&white, cache.path());
    for ((path, image), (_, white)) in renders(&scene, cache.path()).iter().zip(&lit) {
        for (x, kd) in [(2, Vec3::new(0.9, 0.1, 0.2)), (9, Vec3::new(0.1, 0.3, 0.7))] {
            let i = 6 * 12 + x;
            let expected = kd * white.pixels[i];
            assert!(
                (image.pixels[i] - expected).abs().max_element()
                    <= 1e-3 * white.pixels[i].max_element(),
                "{path}: pixel ({x}, 6) is {}, expected {expected} (Kd {kd})",
                image.pixels[i]
            );
        }
    }
    // The scene's albedo overrides both.
    let grey_dir = tempfile::tempdir().unwrap();
    let grey = quad_scene(
        grey_dir.path(),
        "Kd 0.9 0.1 0.2",
        "Kd 0.1 0.3 0.7",
        ", albedo: (0.25, 0.25, 0.25)",
        "",
    );
    for ((path, image), (_, white)) in renders(&grey, cache.path()).iter().zip(&lit) {
        for i in [6 * 12 + 2, 6 * 12 + 9] {
            let expected = white.pixels[i] * 0.25;
            assert!(
                (image.pixels[i] - expected).abs().max_element()
                    <= 1e-3 * white.pixels[i].max_element(),
                "{path}: the override gave {} where {expected} was expected",
                image.pixels[i]
            );
        }
    }
}

#[test]
fn texture_and_mtl_edits_change_the_image_but_rebake_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    // The quad casts shadows and self-shadows here, so there are bakes to keep.
    let textured = "Kd 1 1 1\nmap_Kd texture.png";
    let scene = quad_scene(
        dir.path(),
        textured,
        textured,
        "",
        r#", (mesh: "quad.obj", translation: (0, 0, -2), scale: 3, albedo: (0.5, 0.5, 0.5))"#,
    );
    // Make the first quad a shadow caster with self-shadows.
    let text = std::fs::read_to_string(&scene).unwrap().replace(
        "casts_shadows: false, self_shadows: false",
        "rotation: (0, 20, 0)",
    );
    std::fs::write(&scene, text).unwrap();
    let assets = fiv::assets::AssetCache::open(cache.path()).unwrap();
    let bake = || {
        let imported = import_scene(fiv::scene::load_scene(&scene).unwrap()).unwrap();
        fiv::pipeline::bake_scene(&imported, &assets, &mut Default::default(), &())
            .unwrap()
            .0
    };
    let first = bake();
    assert!(
        first
            .iter()
            .any(|r| matches!(r.outcome, Outcome::Baked { .. })),
        "the first bake bakes"
    );
    let before = renders(&scene, cache.path());
    // Edit the texture (every texel) and the .mtl's Kd.
    image::RgbaImage::from_fn(4, 4, |_, _| image::Rgba([200, 30, 30, 255]))
        .save(dir.path().join("texture.png"))
        .unwrap();
    let mtl = std::fs::read_to_string(dir.path().join("quad.mtl")).unwrap();
    std::fs::write(
        dir.path().join("quad.mtl"),
        mtl.replacen("Kd 1 1 1", "Kd 0.5 1 1", 1),
    )
    .unwrap();
    let second = bake();
    assert_eq!(first.len(), second.len());
    for r in &second {
        assert!(
            matches!(r.outcome, Outcome::Reused),
            "{} was rebaked after a texture/.mtl edit: {:?}",
            r.name,
            r.outcome
        );
    }
    let after = renders(&scene, cache.path());
    for ((path, a), (_, b)) in before.iter().zip(&after) {
        let i = 6 * 12 + 2;
        assert!(
            (a.pixels[i] - b.pixels[i]).abs().max_element() > 0.01,
            "{path}: the texture edit did not change the image ({} vs {})",
            a.pixels[i],
            b.pixels[i]
        );
    }
}

#[test]
fn gltf_textures_read_the_same_from_files_data_uris_and_glb() {
    let forms = BOX_TEXTURED_FORMS;
    let meshes: Vec<_> = forms
        .iter()
        .map(|f| fiv::import::read_mesh(&data().join("gltf").join(f)).unwrap())
        .collect();
    for (m, f) in meshes.iter().zip(forms) {
        assert_eq!(m.textures.len(), 1, "{f}");
        assert_eq!(
            (m.textures[0].width(), m.textures[0].height()),
            (211, 211),
            "{f}"
        );
        assert_eq!(m.uvs.len(), m.positions.len(), "{f}: one UV a vertex");
        let binding = m.materials[0].texture.expect("textured");
        assert_eq!(binding.texture, 0);
        assert_eq!(m.materials[0].base_color, Vec3::ONE, "{f}");
        assert_eq!(
            m.stats.materials.as_deref(),
            Some("materials: used baseColorFactor, baseColorTexture")
        );
    }
    // The PNG is the same bytes in all three forms.
    assert_eq!(meshes[0].textures[0].levels, meshes[1].textures[0].levels);
    assert_eq!(meshes[0].textures[0].levels, meshes[2].textures[0].levels);
    // The .gltf form's sampler (assimp's copy): MIRRORED_REPEAT in u, CLAMP_TO_EDGE in v.
    use fiv::import::material::Wrap;
    assert_eq!(
        meshes[0].materials[0].texture.unwrap().sampler.wrap,
        [Wrap::MirroredRepeat, Wrap::ClampToEdge]
    );
    // The texture is the file's: the texture file is one of the mesh's source files.
    assert!(meshes[0]
        .source_files
        .iter()
        .any(|f| f.ends_with("CesiumLogoFlat.png")));
}

#[test]
fn a_missing_texture_is_a_missing_file_and_a_broken_one_is_grey_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let scene = quad_scene(
        dir.path(),
        "map_Kd texture.png",
        "map_Kd nowhere/gone.png",
        "",
        "",
    );
    let err = fiv::pipeline::prepare(fiv::scene::load_scene(&scene).unwrap(), None)
        .err()
        .expect("a missing texture fails");
    let msg = err.to_string();
    assert!(msg.contains("1 missing file:"), "{msg}");
    assert!(
        msg.contains("line 4:") && msg.contains("texture of objects[0].mesh"),
        "{msg}"
    );
    assert!(msg.contains("\"nowhere/gone.png\""), "{msg}");
    // A file that is not an image: a warning, and the part is grey.
    std::fs::create_dir_all(dir.path().join("nowhere")).unwrap();
    std::fs::write(dir.path().join("nowhere/gone.png"), b"not a png at all").unwrap();
    let p = fiv::pipeline::prepare(fiv::scene::load_scene(&scene).unwrap(), None).unwrap();
    assert!(
        p.warnings.iter().any(|w| w.contains("gone.png cannot be used as a texture")
            && w.contains("grey (0.8)")),
        "{:?}",
        p.warnings
    );
    let mesh = &p.meshes[0];
    assert_eq!(mesh.materials[1].base_color, Vec3::splat(0.8));
    assert!(mesh.materials[1].texture.is_none());
}

#[test]
fn usd_display_color_in_each_interpolation_and_preview_surface_colour() {
    let mesh = fiv::import::read_mesh(&scenes().join("meshes/usd/display_color.usda")).unwrap();
    let names: Vec<&str> = mesh.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["displayColor", "material /Blocks/Looks/Clay"]);
    assert_eq!(mesh.materials[1].base_color, Vec3::new(0.75, 0.55, 0.4));
    assert_eq!(mesh.colors.len(), mesh.positions.len());
    let colour_of = |t: usize| mesh.triangles[t].map(|v| mesh.colors[v as usize]);
    // Uniform: both triangles of each face of the first box carry that face's colour.
    let faces = [
        Vec3::new(0.8, 0.1, 0.1),
        Vec3::new(0.1, 0.7, 0.1),
        Vec3::new(0.1, 0.2, 0.8),
        Vec3::new(0.9, 0.8, 0.1),
        Vec3::new(0.8, 0.2, 0.8),
        Vec3::new(0.1, 0.8, 0.8),
    ];
    for (f, c) in faces.iter().enumerate() {
        for t in [2 * f, 2 * f + 1] {
            assert_eq!(colour_of(t), [*c; 3], "face {f} triangle {t}");
        }
    }
    // Vertex: the tower's points at y = 0 and y = 1 have their own colours.
    for t in 12..24 {
        for v in mesh.triangles[t] {
            let y = mesh.positions[v as usize].y;
            let expected = if y == 0.0 {
                Vec3::new(0.9, 0.5, 0.1)
            } else {
                Vec3::new(0.2, 0.4, 0.9)
            };
            assert_eq!(mesh.colors[v as usize], expected, "vertex at y = {y}");
        }
    }
    // The bound material wins over the prim's own (constant) displayColor.
    for t in 24..36 {
        assert_eq!(mesh.triangle_materials[t], 1);
    }
    // Normals stay the authored flat ones although colours split the points.
    assert_eq!(mesh.stats.normals_computed, 0);
    assert!(mesh
        .stats
        .warnings
        .iter()
        .any(|w| w.contains("ignored metallic/roughness")));
}

#[test]
fn usd_preview_surface_texture_reads_primvars_st_and_a_missing_file_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    image::RgbaImage::from_fn(2, 2, |x, y| {
        image::Rgba([(x * 255) as u8, (y * 255) as u8, 0, 255])
    })
    .save(dir.path().join("tex.png"))
    .unwrap();
    let usda = |file: &str| {
        format!(
            r#"#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
)
def Mesh "Quad"
{{
    uniform token subdivisionScheme = "none"
    point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    texCoord2f[] primvars:st = [(0, 0), (1, 0), (1, 1), (0, 1)] (
        interpolation = "faceVarying"
    )
    rel material:binding = </Looks/Tex>
}}
def Scope "Looks"
{{
    def Material "Tex"
    {{
        token outputs:surface.connect = </Looks/Tex/Surface.outputs:surface>
        def Shader "Surface"
        {{
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor.connect = </Looks/Tex/Image.outputs:rgb>
            token outputs:surface
        }}
        def Shader "Image"
        {{
            uniform token info:id = "UsdUVTexture"
            asset inputs:file = @{file}@
            float3 outputs:rgb
        }}
    }}
}}
"#
        )
    };
    let path = write(dir.path(), "quad.usda", &usda("tex.png"));
    let mesh = fiv::import::read_mesh(&path).unwrap();
    assert_eq!(mesh.textures.len(), 1);
    assert_eq!(mesh.materials[0].base_color, Vec3::ONE);
    assert!(mesh.materials[0].texture.is_some());
    // USD's t = 0 is the image's bottom: the point at y = -1 gets v = 1 (the last row).
    for (p, uv) in mesh.positions.iter().zip(&mesh.uvs) {
        assert_eq!(uv.x, (p.x + 1.0) / 2.0);
        assert_eq!(uv.y, (1.0 - p.y) / 2.0);
    }
    assert!(mesh.source_files.iter().any(|f| f.ends_with("tex.png")));
    let missing = write(dir.path(), "missing.usda", &usda("gone/tex.png"));
    let err = fiv::import::read_mesh(&missing).unwrap_err().to_string();
    assert!(
        err.contains("1 missing file the mesh names") && err.contains("\"gone/tex.png\""),
        "{err}"
    );
}

#[test]
fn gltf_primitives_keep_their_materials_colors_and_texture_transforms() {
    let dir = tempfile::tempdir().unwrap();
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let mut buffer = f32s(&[
        // Two quads side by side (primitive 0 on the left, 1 on the right).
        -1.0, -1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0, 1.0, 0.0, //
        0.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0,
    ]);
    buffer.extend(f32s(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0])); // UVs of quad 1 (32 bytes)
    buffer.extend(f32s(&[
        1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0,
    ])); // COLOR_0 of quad 0
    buffer.extend([0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(2, 2, image::Rgba([255, 128, 0, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let gltf = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_texture_transform"],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 96}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 128, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 176, "byteLength": 12}}
  ],
  "accessors": [
    {{"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [0, 1, 0]}},
    {{"bufferView": 0, "byteOffset": 48, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, -1, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ],
  "images": [{{"uri": "data:image/png;base64,{png64}"}}],
  "samplers": [{{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 10497}}],
  "textures": [{{"source": 0, "sampler": 0}}],
  "materials": [
    {{"name": "violet", "pbrMetallicRoughness": {{"baseColorFactor": [0.5, 0.25, 1, 1], "metallicFactor": 0}}}},
    {{"name": "painted", "normalTexture": {{"index": 0}}, "pbrMetallicRoughness": {{"metallicFactor": 0,
      "baseColorTexture": {{"index": 0, "extensions": {{"KHR_texture_transform": {{"offset": [0.5, 0], "scale": [0.5, 0.5]}}}}}}}}}}
  ],
  "meshes": [{{"primitives": [
    {{"attributes": {{"POSITION": 0, "COLOR_0": 3}}, "indices": 4, "material": 0}},
    {{"attributes": {{"POSITION": 1, "TEXCOORD_0": 2}}, "indices": 4, "material": 1}}
  ]}}],
  "nodes": [{{"mesh": 0}}],
  "scenes": [{{"nodes": [0]}}],
  "scene": 0
}}"#,
        len = buffer.len(),
        b64 = base64(&buffer),
        png64 = base64(&png),
    );
    let path = write(dir.path(), "two.gltf", &gltf);
    let mesh = fiv::import::read_mesh(&path).unwrap();
    assert_eq!(mesh.materials[0].name, "material 0 \"violet\"");
    assert_eq!(mesh.materials[0].base_color, Vec3::new(0.5, 0.25, 1.0));
    assert_eq!(mesh.triangle_materials, [0, 0, 1, 1]);
    // COLOR_0 on the left quad's vertices, white (no colour) on the right's.
    assert_eq!(mesh.colors[..4], [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE]);
    assert_eq!(mesh.colors[4..], [Vec3::ONE; 4]);
    // KHR_texture_transform applied: uv' = offset + scale · uv.
    let expect = [[0.5, 0.5], [1.0, 0.5], [1.0, 0.0], [0.5, 0.0]];
    for (uv, e) in mesh.uvs[4..].iter().zip(expect) {
        assert_eq!(uv.to_array(), e);
    }
    use fiv::import::material::{Filter, Wrap};
    let s = mesh.materials[1].texture.unwrap().sampler;
    assert_eq!(s.wrap, [Wrap::ClampToEdge, Wrap::Repeat]);
    assert_eq!(
        (s.magnify, s.minify, s.mipmaps),
        (Filter::Nearest, Filter::Nearest, None)
    );
    let report = mesh.stats.materials.as_deref().unwrap();
    assert!(
        report.contains("KHR_texture_transform") && report.contains("COLOR_0"),
        "{report}"
    );
    assert!(report.contains("ignored normalTexture"), "{report}");
}

//! Meshes that change shape: a glTF skin and morph targets written by the test, posed against
//! hand-computed vertices, and a deforming receiver's frames against the still scene of the
//! same vertices (on the CPU twin and the GPU).

mod common;

use std::path::{Path, PathBuf};

use common::*;
use fiv::metrics::nrmse;
use fiv::pipeline::{prepare, SequenceRenderer, SizeOverride};
use fiv::render::FivDevice;
use glam::Vec3;

/// The strip's columns (x) and rows (z): vertex `2i + r` is at `(X[i], 0, Z[r])`.
const X: [f32; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
const Z: [f32; 2] = [-0.2, 0.2];
/// The tip joint turns about Z by this many degrees over one second.
const TURN: f32 = 60.0;

fn floats(bin: &mut Vec<u8>, values: impl IntoIterator<Item = f32>) {
    for v in values {
        bin.extend(v.to_le_bytes());
    }
}

/// A strip of four quads skinned to two joints: a root at the origin and a tip at x = 0.5 that
/// turns `TURN`° about Z over one second. Columns left of the tip follow the root, the middle
/// column both half and half, the right ones the tip. The skinned node has a transform of its
/// own, which glTF says to ignore. `joint_of_right` is the joint the right columns name (1; a
/// bad file names one the skin does not have).
fn skinned_strip(dir: &Path, joint_of_right: u16) -> PathBuf {
    let mut bin = Vec::new();
    floats(
        &mut bin,
        X.iter()
            .flat_map(|&x| Z.iter().flat_map(move |&z| [x, 0.0, z])),
    );
    floats(&mut bin, (0..10).flat_map(|_| [0.0, 1.0, 0.0]));
    for v in 0..10 {
        let x = X[v / 2];
        let joints: [u16; 4] = if x < 0.5 {
            [0, 0, 0, 0]
        } else if x == 0.5 {
            [0, 1, 0, 0]
        } else {
            [joint_of_right, 0, 0, 0]
        };
        for j in joints {
            bin.extend(j.to_le_bytes());
        }
    }
    for v in 0..10 {
        let x = X[v / 2];
        floats(
            &mut bin,
            if x == 0.5 {
                [0.5, 0.5, 0.0, 0.0]
            } else {
                [1.0, 0.0, 0.0, 0.0]
            },
        );
    }
    for i in 0..4u16 {
        let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
        for k in [a, b, c, c, b, d] {
            bin.extend(k.to_le_bytes());
        }
    }
    let identity = glam::Mat4::IDENTITY.to_cols_array();
    let tip = glam::Mat4::from_translation(Vec3::new(-0.5, 0.0, 0.0)).to_cols_array();
    floats(&mut bin, identity.into_iter().chain(tip));
    floats(&mut bin, [0.0, 1.0]);
    let half = (TURN / 2.0).to_radians();
    floats(
        &mut bin,
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, half.sin(), half.cos()],
    );
    assert_eq!(bin.len(), 696);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0, 2]}}],
  "nodes": [{{"name": "root", "children": [1]}},
            {{"name": "tip", "translation": [0.5, 0, 0]}},
            {{"name": "strip", "mesh": 0, "skin": 0, "translation": [5, 5, 5]}}],
  "skins": [{{"joints": [0, 1], "inverseBindMatrices": 5}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2,
      "WEIGHTS_0": 3}}, "indices": 4}}]}}],
  "animations": [{{"name": "Bend",
     "channels": [{{"sampler": 0, "target": {{"node": 1, "path": "rotation"}}}}],
     "samplers": [{{"input": 6, "output": 7}}]}}],
  "buffers": [{{"byteLength": 696, "uri": "data:application/octet-stream;base64,{}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 120}},
                  {{"buffer": 0, "byteOffset": 120, "byteLength": 120}},
                  {{"buffer": 0, "byteOffset": 240, "byteLength": 80}},
                  {{"buffer": 0, "byteOffset": 320, "byteLength": 160}},
                  {{"buffer": 0, "byteOffset": 480, "byteLength": 48}},
                  {{"buffer": 0, "byteOffset": 528, "byteLength": 128}},
                  {{"buffer": 0, "byteOffset": 656, "byteLength": 8}},
                  {{"buffer": 0, "byteOffset": 664, "byteLength": 32}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 10, "type": "VEC3",
                  "min": [0, 0, -0.2], "max": [1, 0, 0.2]}},
                {{"bufferView": 1, "componentType": 5126, "count": 10, "type": "VEC3"}},
                {{"bufferView": 2, "componentType": 5123, "count": 10, "type": "VEC4"}},
                {{"bufferView": 3, "componentType": 5126, "count": 10, "type": "VEC4"}},
                {{"bufferView": 4, "componentType": 5123, "count": 24, "type": "SCALAR"}},
                {{"bufferView": 5, "componentType": 5126, "count": 2, "type": "MAT4"}},
                {{"bufferView": 6, "componentType": 5126, "count": 2, "type": "SCALAR",
                  "min": [0], "max": [1]}},
                {{"bufferView": 7, "componentType": 5126, "count": 2, "type": "VEC4"}}]}}"#,
        base64(&bin)
    );
    write(dir, "meshes/strip.gltf", &json)
}

/// Where vertex `v` of the strip is at `t` seconds, by hand.
fn strip_vertex(v: usize, t: f32) -> Vec3 {
    let (x, z) = (X[v / 2], Z[v % 2]);
    let (s, c) = (TURN * t).to_radians().sin_cos();
    if x <= 0.5 {
        // The middle column is at the tip joint, where both joints' matrices agree.
        Vec3::new(x, 0.0, z)
    } else {
        Vec3::new(0.5 + (x - 0.5) * c, (x - 0.5) * s, z)
    }
}

/// A quad of four vertices and one morph target lifting its far edge by 0.5, its weight keyed
/// 0 → 1 over two seconds (or, with `keyed` false, the mesh's `weights: [0.4]` and no clip).
fn morphed_quad(dir: &Path, keyed: bool) -> PathBuf {
    let mut bin = Vec::new();
    floats(
        &mut bin,
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0],
    );
    floats(
        &mut bin,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0],
    );
    for k in [0u16, 1, 2, 2, 1, 3] {
        bin.extend(k.to_le_bytes());
    }
    floats(&mut bin, [0.0, 2.0, 0.0, 1.0]);
    assert_eq!(bin.len(), 124);
    let animation = if keyed {
        r#", "animations": [{"channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
             "samplers": [{"input": 3, "output": 4}]}]"#
    } else {
        ""
    };
    let weights = if keyed { "" } else { r#", "weights": [0.4]"# };
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"name": "quad", "mesh": 0, "translation": [0, 1, 0]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 2,
      "targets": [{{"POSITION": 1}}]}}]{weights}}}]{animation},
  "buffers": [{{"byteLength": 124, "uri": "data:application/octet-stream;base64,{}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
                  {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
                  {{"buffer": 0, "byteOffset": 96, "byteLength": 12}},
                  {{"buffer": 0, "byteOffset": 108, "byteLength": 8}},
                  {{"buffer": 0, "byteOffset": 116, "byteLength": 8}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                  "min": [0, 0, 0], "max": [1, 0, 1]}},
                {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3",
                  "min": [0, 0, 0], "max": [0, 0.5, 0]}},
                {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}},
                {{"bufferView": 3, "componentType": 5126, "count": 2, "type": "SCALAR",
                  "min": [0], "max": [2]}},
                {{"bufferView": 4, "componentType": 5126, "count": 2, "type": "SCALAR"}}]}}"#,
        base64(&bin)
    );
    write(dir, "meshes/quad.gltf", &json)
}

/// A smooth sky (no light to split off, so the FIV path is the map alone) over a scene of
/// `objects`, a sphere hovering over the strip's right end, and the floor.
fn strip_scene(dir: &Path, name: &str, strip: &str) -> PathBuf {
    copy_mesh(dir, "sphere.obj");
    copy_mesh(dir, "plane.obj");
    let sky = dir.join("envmaps/sky.exr");
    if !sky.exists() {
        std::fs::create_dir_all(dir.join("envmaps")).unwrap();
        write_latlong_exr(&sky, 64, 32, |_, y| {
            let up = 1.0 - y as f32 / 32.0;
            Vec3::new(0.3 + up, 0.4 + up, 0.5 + 1.5 * up)
        });
    }
    write(
        dir,
        name,
        &format!(
            r#"(version: 1,
                camera: (origin: (0.3, 1.6, 2.2), target: (0.2, 0.3, 0), fov: 45, width: 64, height: 48),
                environment: (path: "envmaps/sky.exr", cube_size: 16, lights: (extract: None)),
                fiv: (bake_only_needed: false, grid: "32x17x16"),
                objects: [{strip}
                  (mesh: "meshes/sphere.obj", scale: 0.15, translation: (0.5, 0.75, 0), self_shadows: false),
                  (mesh: "meshes/plane.obj", scale: 2.5, casts_shadows: false, self_shadows: false)])"#
        ),
    )
}

/// Where the strip is placed in the scenes.
const STRIP_PLACE: &str = r#"scale: 0.8, translation: (-0.2, 0.3, 0), two_sided: true"#;

#[test]
fn a_skin_moves_its_vertices_with_its_joints() {
    let dir = tempfile::tempdir().unwrap();
    skinned_strip(dir.path(), 1);
    let path = strip_scene(
        dir.path(),
        "bend.ron",
        &format!(r#"(mesh: "meshes/strip.gltf", {STRIP_PLACE}),"#),
    );
    let scene = fiv::scene::load_scene(&path).unwrap();
    let imported = fiv::pipeline::import_scene(scene).unwrap();
    let s = &imported.scene;
    let strip = &s.objects[0];
    assert!(
        strip.deform.is_some() && strip.part.is_none(),
        "{}",
        strip.name
    );
    assert!(!strip.casts_by_grid() && !strip.self_shadowed_by_fivs());
    let range = s.time.expect("the clip gives the scene its time");
    assert_eq!((range.start, range.end), (0.0, 1.0));
    assert!(
        imported
            .warnings
            .iter()
            .any(|w| w.contains("(skinned) changes shape: a receiver")),
        "{:?}",
        imported.warnings
    );
    let assets = fiv::assets::AssetCache::open(&dir.path().join("cache")).unwrap();
    let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
    for t in [0.0f32, 0.5, 1.0] {
        prepared.set_time(f64::from(t)).unwrap();
        let mesh = &prepared.meshes[prepared.scene.objects[0].mesh];
        for v in 0..10 {
            let p = mesh.positions[v];
            let expected = strip_vertex(v, t);
            assert!(
                p.abs_diff_eq(expected, 1e-5),
                "vertex {v} at {t} s: {p} against {expected}"
            );
        }
        // The right end's normals turn with it; the left end's stay up.
        let (s, c) = (TURN * t).to_radians().sin_cos();
        assert!(
            mesh.normals[9].abs_diff_eq(Vec3::new(-s, c, 0.0), 1e-5),
            "{}",
            mesh.normals[9]
        );
        assert!(mesh.normals[0].abs_diff_eq(Vec3::Y, 1e-6));
    }
    // The BVH of the strip alone is built again when it bends; the sphere's and floor's stay.
    let kept = prepared.geometry.world().kept_mesh_bvhs();
    assert_eq!(kept, 2, "the sphere's and the floor's BVHs are kept");
}

#[test]
fn morph_weights_move_their_targets() {
    let dir = tempfile::tempdir().unwrap();
    morphed_quad(dir.path(), true);
    let scene = |name: &str| {
        strip_scene(
            dir.path(),
            name,
            r#"(mesh: "meshes/quad.gltf", scale: 0.5, two_sided: true),"#,
        )
    };
    let path = scene("morph.ron");
    let assets = fiv::assets::AssetCache::open(&dir.path().join("cache")).unwrap();
    let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
    let o = &prepared.scene.objects[0];
    assert!(o.deform.is_some(), "{}", o.name);
    assert_eq!(prepared.scene.time.map(|r| r.end), Some(2.0));
    prepared.set_time(0.5).unwrap();
    let mesh = &prepared.meshes[prepared.scene.objects[0].mesh];
    // Weight ¼ at ½ s: the far edge (x = 1) up by 0.125, under the node's (0, 1, 0).
    let far: Vec<Vec3> = mesh
        .positions
        .iter()
        .filter(|p| p.x > 0.5)
        .copied()
        .collect();
    assert!(far.iter().all(|p| (p.y - 1.125).abs() < 1e-6), "{far:?}");
    // Computed normals follow the tilted quad.
    let tilt = Vec3::new(-0.125, 1.0, 0.0).normalize();
    assert!(
        mesh.normals.iter().all(|n| n.abs_diff_eq(tilt, 1e-5)),
        "{:?}",
        mesh.normals
    );

    // Weights that are not keyed pose the mesh once; it is then rigid, with a grid.
    morphed_quad(dir.path(), false);
    let imported =
        fiv::pipeline::import_scene(fiv::scene::load_scene(&scene("still.ron")).unwrap()).unwrap();
    let o = &imported.scene.objects[0];
    assert!(o.deform.is_none() && o.casts_by_grid() && imported.scene.time.is_none());
    // Weight 0.4: the far edge up by 0.2, the quad a plane through both edges (refined, as a
    // rigid self-shadowed mesh is, into many vertices on it).
    let off = (imported.meshes[o.mesh].positions.iter())
        .filter(|p| (p.y - (1.0 + 0.2 * p.x)).abs() > 1e-5)
        .count();
    assert_eq!(off, 0, "vertices off the posed plane");
    assert!(imported.meshes[o.mesh]
        .positions
        .iter()
        .any(|p| p.x == 1.0 && (p.y - 1.2).abs() < 1e-6));
}

/// An OBJ of `mesh`'s vertices, normals and triangles, written exactly.
fn write_obj(dir: &Path, name: &str, mesh: &fiv::import::Mesh) {
    let mut text = String::new();
    for p in &mesh.positions {
        text += &format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z);
    }
    for n in &mesh.normals {
        text += &format!("vn {:?} {:?} {:?}\n", n.x, n.y, n.z);
    }
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        text += &format!("f {a}//{a} {b}//{b} {c}//{c}\n");
    }
    write(dir, name, &text);
}

/// Frames of the bending strip against the still scene of an OBJ holding its vertices then:
/// equal to NRMSE 1e-5 (the strip casts in neither: no grid for a shape that changes, and no
/// lights split off), with one upload to the GPU for the whole sequence.
fn frames_equal_the_still_shape(device: &FivDevice, dir: &Path) {
    skinned_strip(dir, 1);
    let path = strip_scene(
        dir,
        "bend.ron",
        &format!(r#"(mesh: "meshes/strip.gltf", {STRIP_PLACE}),"#),
    );
    let assets = fiv::assets::AssetCache::open(&dir.join("cache")).unwrap();
    let mut prepared = prepare(fiv::scene::load_scene(&path).unwrap(), Some(&assets)).unwrap();
    let mut fiv_assets = prepared.fiv_assets(&assets, &()).unwrap();
    let mut renderer = SequenceRenderer::default();
    let range = prepared.scene.time.unwrap();
    let mut first = None;
    let mut changed = 0.0f64;
    for k in [0u64, 12, 24] {
        prepared.set_time(range.time_of(k)).unwrap();
        fiv_assets.follow(&prepared);
        let camera = prepared.camera(SizeOverride::default()).unwrap();
        let frame = renderer
            .render(&prepared, device, &camera, &fiv_assets)
            .unwrap()
            .0;
        let mesh = prepared.meshes[prepared.scene.objects[0].mesh].clone();
        let obj = format!("meshes/strip_{k}.obj");
        write_obj(dir, &obj, &mesh);
        let still = strip_scene(
            dir,
            &format!("still_{k}.ron"),
            &format!(
                r#"(mesh: "{obj}", {STRIP_PLACE}, casts_shadows: false, self_shadows: false),"#
            ),
        );
        let still = render_still_fiv(&still, &assets, device);
        let e = nrmse(&still, &frame).unwrap();
        assert!(
            e <= 1e-5,
            "{}: frame {k} against its still shape: NRMSE {e}",
            device.describe()
        );
        let first = first.get_or_insert(frame.clone());
        changed = changed.max(nrmse(first, &frame).unwrap());
    }
    assert!(changed > 0.005, "the frames barely differ: {changed}");
    if device.gpu.is_some() {
        assert_eq!(renderer.uploads(), 1);
    }
}

#[test]
fn cpu_deforming_frames_equal_the_still_shape() {
    let dir = tempfile::tempdir().unwrap();
    frames_equal_the_still_shape(
        &FivDevice::select(fiv::render::Backend::Cpu).unwrap(),
        dir.path(),
    );
}

#[test]
fn gpu_deforming_frames_equal_the_still_shape() {
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    frames_equal_the_still_shape(
        &FivDevice::select(fiv::render::Backend::Gpu).unwrap(),
        dir.path(),
    );
}

#[test]
fn a_joint_the_skin_lacks_is_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    skinned_strip(dir.path(), 7);
    let path = strip_scene(dir.path(), "bad.ron", r#"(mesh: "meshes/strip.gltf"),"#);
    let e = fiv::pipeline::import_scene(fiv::scene::load_scene(&path).unwrap())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("strip.gltf: glTF: node 2: mesh 0 primitive 0: JOINTS_0 of vertex 6 names joint 7, but the node's skin has 2 joints"),
        "{e}"
    );
}

//! Mesh importers on the shipped files (counts from the sources' own records, not from our
//! importer) and on every kind of bad mesh, with the exact error each gets.

mod common;

use common::*;
use fiv::import::{read_mesh, ImportError};
use glam::Vec3;

#[test]
fn full_stanford_bunny_obj() {
    let mesh = read_mesh(&scenes().join("meshes/bunny.obj")).unwrap();
    // shared/data/SOURCES.md: 35,947 `v` and 69,451 triangular `f`; 1,113 vertices are used by no
    // face (counted independently with a line scan of the file), and tobj keeps only used ones.
    assert_eq!(mesh.triangles.len(), 69_451);
    // The file has no normals: they are computed with an 80° crease (`OBJ_CREASE_DEG`), which
    // splits 144 vertices of the scan's rough spots into two; the distinct positions are the
    // file's used vertices.
    let distinct: std::collections::HashSet<[u32; 3]> = mesh
        .positions
        .iter()
        .map(|p| p.to_array().map(f32::to_bits))
        .collect();
    assert_eq!(distinct.len() + mesh.stats.unreferenced_vertices, 35_947);
    assert_eq!(distinct.len(), 34_834);
    assert_eq!(mesh.positions.len(), 34_834 + 144);
    assert_eq!(mesh.stats.crease_splits, 144);
    assert_eq!(mesh.stats.degenerate_dropped, 0);
    // No normals in the file: all computed, all unit length.
    assert_eq!(mesh.stats.normals_computed, mesh.positions.len());
    assert!(mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
    let (lo, hi) = mesh.bounds();
    assert!(
        lo.abs_diff_eq(Vec3::new(-0.094_690, 0.032_987, -0.061_874), 1e-5),
        "{lo}"
    );
    assert!(
        hi.abs_diff_eq(Vec3::new(0.061_009, 0.187_321, 0.058_800), 1e-5),
        "{hi}"
    );
}

#[test]
fn obj_with_normals_keeps_them() {
    let mesh = read_mesh(&scenes().join("meshes/sphere.obj")).unwrap();
    assert_eq!((mesh.positions.len(), mesh.triangles.len()), (2562, 5120));
    assert_eq!(mesh.stats.normals_computed, 0);
    // The unit sphere's normals are its positions.
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        assert!(p.abs_diff_eq(*n, 1e-5));
    }
}

#[test]
fn gltf_external_embedded_and_binary_agree() {
    let forms = BOX_TEXTURED_FORMS;
    let meshes: Vec<_> = forms
        .iter()
        .map(|f| read_mesh(&data().join("gltf").join(f)).unwrap())
        .collect();
    for m in &meshes {
        // Khronos BoxTextured: 24 vertices, 12 triangles, a unit cube about the origin.
        assert_eq!((m.positions.len(), m.triangles.len()), (24, 12));
        let (lo, hi) = m.bounds();
        assert!(lo.abs_diff_eq(Vec3::splat(-0.5), 1e-6) && hi.abs_diff_eq(Vec3::splat(0.5), 1e-6));
        assert_eq!(m.stats.normals_computed, 0);
        assert_eq!(m.positions, meshes[0].positions);
        assert_eq!(m.triangles, meshes[0].triangles);
    }
    // Face normals of a cube point away from its centre once the node's rotation is applied.
    let m = &meshes[0];
    for &[a, b, c] in &m.triangles {
        let centre =
            (m.positions[a as usize] + m.positions[b as usize] + m.positions[c as usize]) / 3.0;
        let n = m.normals[a as usize];
        assert!(n.dot(centre) > 0.4, "normal {n} at {centre}");
    }
    // The external form read its .bin and its image sidecar: both are content of the asset.
    let names: Vec<String> = meshes[0]
        .source_files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["BoxTextured.gltf", "BoxTextured0.bin", "CesiumLogoFlat.png"]
    );
}

/// A glTF with one non-indexed, normal-less triangle under a translated, scaled child node.
fn custom_gltf(indices: Option<[u16; 3]>) -> String {
    let positions: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let mut bytes: Vec<u8> = positions.iter().flat_map(|f| f.to_le_bytes()).collect();
    let index_part = match indices {
        Some(ix) => {
            bytes.extend(ix.iter().flat_map(|i| i.to_le_bytes()));
            r#", "indices": 1"#
        }
        None => "",
    };
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"translation": [10, 0, 0], "children": [1]}}, {{"scale": [2, 2, 2], "mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}{index_part}}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 36}}, {{"buffer": 0, "byteOffset": 36, "byteLength": 6}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}}
  ]
}}"#,
        len = bytes.len().max(42),
        b64 = base64(&{
            let mut b = bytes.clone();
            b.resize(42, 0);
            b
        }),
    )
}

#[test]
fn gltf_node_transforms_and_non_indexed_primitives() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "tri.gltf", &custom_gltf(None));
    let m = read_mesh(&p).unwrap();
    assert_eq!(m.triangles, [[0, 1, 2]]);
    // Child scale 2, then parent translation +10 x.
    assert_eq!(
        m.positions,
        [
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(12.0, 0.0, 0.0),
            Vec3::new(10.0, 2.0, 0.0)
        ]
    );
    // No normals in the file: computed from the counter-clockwise winding, +Z.
    assert_eq!(m.stats.normals_computed, 3);
    assert!(m.normals.iter().all(|n| n.abs_diff_eq(Vec3::Z, 1e-6)));
}

#[test]
fn gltf_index_out_of_range_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "bad.gltf", &custom_gltf(Some([0, 1, 7])));
    let e = read_mesh(&p).unwrap_err();
    assert!(matches!(e, ImportError::Gltf { .. }));
    assert_eq!(
        e.to_string(),
        format!(
            "{}: glTF: node 1 mesh 0: index 7 is out of range (the primitive has 3 vertices)",
            p.display()
        )
    );
}

#[test]
fn gltf_broken_json_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "broken.gltf", "{ \"asset\": ");
    let e = read_mesh(&p).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}: glTF: ", p.display())), "{e}");
}

#[test]
fn gltf_missing_buffer_file_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let src = data().join("gltf/BoxTextured-glTF/BoxTextured.gltf");
    let p = dir.path().join("BoxTextured.gltf");
    std::fs::copy(src, &p).unwrap();
    let e = read_mesh(&p).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}: glTF: ", p.display())), "{e}");
}

#[test]
fn obj_nan_position_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "nan.obj",
        "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_eq!(
        read_mesh(&p).unwrap_err().to_string(),
        format!(
            "{}: bad mesh: vertex 1 has a non-finite position (NaN, 0, 0)",
            p.display()
        )
    );
    let p = write(
        dir.path(),
        "inf.obj",
        "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n",
    );
    assert_eq!(
        read_mesh(&p).unwrap_err().to_string(),
        format!(
            "{}: bad mesh: vertex 2 has a non-finite position (0, inf, 0)",
            p.display()
        )
    );
}

#[test]
fn obj_face_index_out_of_range_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(
        dir.path(),
        "oob.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
    );
    let e = read_mesh(&p).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: OBJ: line 5: ", p.display())),
        "{e}"
    );
}

#[test]
fn obj_without_triangles_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    assert_eq!(
        read_mesh(&p).unwrap_err().to_string(),
        format!("{}: bad mesh: the mesh has no triangles", p.display())
    );
}

#[test]
fn degenerate_triangles_are_dropped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    // Triangle 2 repeats a vertex, triangle 3 is collinear.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\nf 1 2 4\n";
    let m = read_mesh(&write(dir.path(), "deg.obj", text)).unwrap();
    assert_eq!(m.triangles, [[0, 1, 2]]);
    assert_eq!(m.stats.degenerate_dropped, 2);
    assert_eq!(m.stats.warnings, ["dropped 2 degenerate triangles"]);
    // Only degenerate triangles: an error that says so.
    let p = write(
        dir.path(),
        "alldeg.obj",
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
    );
    assert_eq!(
        read_mesh(&p).unwrap_err().to_string(),
        format!(
            "{}: bad mesh: all 1 triangles are degenerate (zero area)",
            p.display()
        )
    );
}

#[test]
fn unsupported_and_missing_mesh_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "mesh.stl", "solid x\n");
    assert_eq!(
        read_mesh(&p).unwrap_err().to_string(),
        format!(
            "{}: unsupported file type '.stl' (expected a mesh: .gltf, .glb, .obj, .usd, .usda, .usdc or .usdz)",
            p.display()
        )
    );
    let missing = dir.path().join("nope.obj");
    let e = read_mesh(&missing).unwrap_err();
    assert!(matches!(e, ImportError::Read { .. }), "{e}");
}

/// glTF 2.0 §3.7.2.1: "When normals are not specified, client implementations MUST calculate
/// flat normals": a tetrahedron without NORMAL gets one vertex per face corner, each with its
/// face's normal.
#[test]
fn gltf_without_normals_is_flat_shaded() {
    let dir = tempfile::tempdir().unwrap();
    let p: [f32; 12] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut buffer: Vec<u8> = p.iter().flat_map(|x| x.to_le_bytes()).collect();
    buffer.extend(
        [0u16, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]
            .iter()
            .flat_map(|i| i.to_le_bytes()),
    );
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}},
  "buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{}"}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 24}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]}},
                {{"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
  "nodes": [{{"mesh": 0}}], "scenes": [{{"nodes": [0]}}], "scene": 0}}"#,
        buffer.len(),
        base64(&buffer)
    );
    let mesh = read_mesh(&write(dir.path(), "tet.gltf", &gltf)).unwrap();
    assert_eq!(mesh.positions.len(), 12);
    assert_eq!(mesh.stats.normals_computed, 12);
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        let face = (b - a).cross(c - a).normalize();
        for &v in t {
            assert!(mesh.normals[v as usize].abs_diff_eq(face, 1e-6));
        }
    }
}

//! glTF 2.0 (`.gltf` with external or data-URI buffers, and `.glb`) through the `gltf` crate.
//!
//! Every triangle primitive of every mesh node of the default scene (or of every scene when none
//! is marked default) is flattened into one mesh with its node's world transform applied.
//! Images are never decoded: only geometry is used.

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec3};
use gltf::mesh::Mode;

use super::{ImportError, RawMesh};

pub fn read_gltf(path: &Path) -> Result<RawMesh, ImportError> {
    // The gltf crate indexes arrays with values from the file in places (its validator
    // included) and panics on a hostile one; found by fuzzing (fuzz/regressions/gltf, glb).
    super::guard::catch_panics(|| read_document(path)).unwrap_or_else(|panic| {
        Err(ImportError::Gltf {
            path: path.to_path_buf(),
            message: format!("the file is damaged (the glTF reader failed: {panic})"),
        })
    })
}

fn read_document(path: &Path) -> Result<RawMesh, ImportError> {
    let err = |message: String| ImportError::Gltf {
        path: path.to_path_buf(),
        message,
    };
    let gltf::Gltf { document, blob } = gltf::Gltf::open(path).map_err(|e| err(e.to_string()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    // The crate's error for a missing buffer file does not name it.
    for buffer in document.buffers() {
        if let gltf::buffer::Source::Uri(uri) = buffer.source() {
            let file = base.join(percent_decode(uri));
            if !uri.starts_with("data:") && !file.is_file() {
                return Err(err(format!(
                    "buffer {} \"{uri}\": {} not found; expected the buffer file the glTF names",
                    buffer.index(),
                    file.display()
                )));
            }
        }
    }
    let buffers =
        gltf::import_buffers(&document, Some(base), blob).map_err(|e| err(e.to_string()))?;

    let mut raw = RawMesh {
        source_files: vec![path.to_path_buf()],
        ..Default::default()
    };
    raw.source_files.extend(external_files(&document, base));

    let roots: Vec<gltf::Node> = match document.default_scene() {
        Some(scene) => scene.nodes().collect(),
        None => document.scenes().flat_map(|s| s.nodes()).collect(),
    };
    let mut stack: Vec<(gltf::Node, Mat4)> =
        roots.into_iter().map(|n| (n, Mat4::IDENTITY)).collect();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(err("node hierarchy has a cycle".to_string()));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            for primitive in mesh.primitives() {
                append_primitive(&mut raw, &buffers, &node, &primitive, world).map_err(|m| {
                    err(format!("node {} mesh {}: {m}", node.index(), mesh.index()))
                })?;
            }
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    Ok(raw)
}

fn append_primitive(
    raw: &mut RawMesh,
    buffers: &[gltf::buffer::Data],
    node: &gltf::Node,
    primitive: &gltf::Primitive,
    world: Mat4,
) -> Result<(), String> {
    if primitive.mode() != Mode::Triangles {
        raw.warnings.push(format!(
            "node {}: skipped a primitive in mode {:?} (only triangles are read)",
            node.index(),
            primitive.mode()
        ));
        return Ok(());
    }
    let position_accessor = primitive
        .get(&gltf::Semantic::Positions)
        .ok_or("primitive has no POSITION attribute")?;
    check_accessor(&position_accessor, buffers, "POSITION")?;
    if let Some(a) = primitive.get(&gltf::Semantic::Normals) {
        check_accessor(&a, buffers, "NORMAL")?;
    }
    if let Some(a) = primitive.indices() {
        check_accessor(&a, buffers, "indices")?;
    }
    let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or("the POSITION accessor cannot be read (sparse or of an unsupported type)")?
        .map(Vec3::from)
        .collect();
    let base = raw.positions.len() as u32;
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    raw.positions
        .extend(positions.iter().map(|&p| world.transform_point3(p)));
    // Normals are kept only if every primitive has them; otherwise all are recomputed.
    match reader.read_normals() {
        Some(normals) if !raw.normals_incomplete => raw
            .normals
            .extend(normals.map(|n| (normal_matrix * Vec3::from(n)).normalize_or_zero())),
        _ => raw.normals.clear(),
    }
    if raw.normals.len() != raw.positions.len() {
        // A later primitive must not revive normals once one lacked them.
        raw.normals.clear();
        raw.normals_incomplete = true;
    }
    let count = positions.len() as u32;
    let indices: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
        None => (0..count).collect(),
    };
    if let Some(&bad) = indices.iter().find(|&&i| i >= count) {
        return Err(format!(
            "index {bad} is out of range (the primitive has {count} vertices)"
        ));
    }
    // A mirroring transform turns counter-clockwise triangles clockwise: swap to keep front faces.
    let mirrored = world.determinant() < 0.0;
    for tri in indices.chunks(3) {
        if let [a, b, c] = *tri {
            let (b, c) = if mirrored { (c, b) } else { (b, c) };
            raw.indices.extend([base + a, base + b, base + c]);
        }
    }
    Ok(())
}

/// That an accessor's elements lie inside its bufferView, and the view inside its buffer: the
/// crate's reader answers `None` for data past the end, which would read as a missing attribute.
fn check_accessor(
    accessor: &gltf::Accessor,
    buffers: &[gltf::buffer::Data],
    what: &str,
) -> Result<(), String> {
    let Some(view) = accessor.view() else {
        return Ok(());
    };
    let element = accessor.size();
    let stride = view.stride().unwrap_or(element);
    let needed = match accessor.count() {
        0 => 0,
        n => accessor
            .offset()
            .saturating_add(stride.saturating_mul(n - 1))
            .saturating_add(element),
    };
    if needed > view.length() {
        return Err(format!(
            "accessor {} ({what}): {} elements from byte {} need {needed} bytes of bufferView {}, \
             which has {}",
            accessor.index(),
            accessor.count(),
            accessor.offset(),
            view.index(),
            view.length()
        ));
    }
    let buffer = view.buffer().index();
    let have = buffers.get(buffer).map_or(0, |d| d.0.len());
    let end = view.offset().saturating_add(view.length());
    if end > have {
        return Err(format!(
            "bufferView {} ends at byte {end} of buffer {buffer}, which has {have} bytes",
            view.index()
        ));
    }
    Ok(())
}

/// Files referenced by relative URI (buffers and images): they are part of the asset's content.
fn external_files(document: &gltf::Document, base: &Path) -> Vec<PathBuf> {
    let buffer_uris = document.buffers().filter_map(|b| match b.source() {
        gltf::buffer::Source::Uri(uri) => Some(uri),
        gltf::buffer::Source::Bin => None,
    });
    let image_uris = document.images().filter_map(|i| match i.source() {
        gltf::image::Source::Uri { uri, .. } => Some(uri),
        gltf::image::Source::View { .. } => None,
    });
    buffer_uris
        .chain(image_uris)
        .filter(|uri| !uri.starts_with("data:"))
        .map(|uri| base.join(percent_decode(uri)))
        .collect()
}

/// glTF URIs are percent-encoded; decode the `%XX` escapes (no crate needed for this much).
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 3 <= bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).unwrap_or("");
            if let Ok(v) = u8::from_str_radix(hex, 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

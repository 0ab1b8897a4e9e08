//! Wavefront OBJ through `tobj`: every object of the file merged into one triangulated mesh.

use std::path::Path;

use glam::Vec3;

use super::{ImportError, RawMesh};

pub fn read_obj(path: &Path) -> Result<RawMesh, ImportError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    // Materials are not used (diffuse albedo comes from the scene), so a missing .mtl is fine.
    let (models, _materials) = tobj::load_obj(path, &options).map_err(|e| ImportError::Obj {
        path: path.to_path_buf(),
        message: describe_tobj_error(path, e),
    })?;
    let mut raw = RawMesh {
        source_files: vec![path.to_path_buf()],
        ..Default::default()
    };
    let all_have_normals = models
        .iter()
        .all(|m| m.mesh.normals.len() == m.mesh.positions.len());
    for model in &models {
        let m = &model.mesh;
        let base = raw.positions.len() as u32;
        raw.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if all_have_normals {
            raw.normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2])),
            );
        }
        raw.indices.extend(m.indices.iter().map(|&i| base + i));
    }
    // tobj keeps only vertices that faces use; count the file's own for the record.
    if let Ok(text) = std::fs::read_to_string(path) {
        let in_file = text
            .lines()
            .filter(|l| l.trim_start().starts_with("v "))
            .count();
        raw.unreferenced_vertices = in_file.saturating_sub(raw.positions.len());
    }
    Ok(raw)
}

/// `tobj` says what went wrong but not where: find the line ourselves for the common cases.
fn describe_tobj_error(path: &Path, e: tobj::LoadError) -> String {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(io) => return format!("{e} ({io})"),
    };
    let line_of = |pred: &dyn Fn(&str, usize) -> bool| {
        let mut vertices = 0usize;
        for (n, line) in text.lines().enumerate() {
            let line = line.trim_start();
            if line.starts_with("v ") {
                vertices += 1;
            }
            if pred(line, vertices) {
                return Some(n + 1);
            }
        }
        None
    };
    let located = match e {
        tobj::LoadError::FaceVertexOutOfBounds => line_of(&|line, vertices| {
            line.starts_with("f ")
                && line.split_whitespace().skip(1).any(|corner| {
                    let v = corner.split('/').next().unwrap_or("");
                    // OBJ indices are 1-based, negative ones count back from the last vertex.
                    match v.parse::<i64>() {
                        Ok(i) if i > 0 => i as usize > vertices,
                        Ok(i) if i < 0 => i.unsigned_abs() as usize > vertices,
                        _ => true,
                    }
                })
        }),
        tobj::LoadError::PositionParseError => line_of(&|line, _| {
            line.starts_with("v ")
                && (line.split_whitespace().count() < 4
                    || line
                        .split_whitespace()
                        .skip(1)
                        .any(|t| t.parse::<f32>().is_err()))
        }),
        tobj::LoadError::FaceParseError | tobj::LoadError::InvalidPolygon => {
            line_of(&|line, _| line.starts_with("f ") && line.split_whitespace().count() < 4)
        }
        _ => None,
    };
    match located {
        Some(line) => format!("line {line}: {e}"),
        None => e.to_string(),
    }
}

//! Wavefront OBJ through `tobj`: every object of the file merged into one triangulated mesh,
//! each part keeping its `usemtl` material from the `mtllib` files (`Kd`, `map_Kd`; the rest of
//! MTL describes non-diffuse light and is named in the report).

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use super::material::{self, Material, Sampler, TextureBinding};
use super::{ImportError, RawMesh};

pub fn read_obj(path: &Path) -> Result<RawMesh, ImportError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let bytes = crate::input::read(path, crate::input::MAX_BINARY_BYTES).map_err(|error| {
        ImportError::Read {
            path: path.to_path_buf(),
            error,
        }
    })?;
    let text = String::from_utf8_lossy(&bytes);
    let dir = path.parent().unwrap_or(Path::new("."));
    // Each `mtllib` is read as every input is (a regular file, bounded), and why one could not
    // be read is kept for the warning: tobj itself would open a FIFO and wait on it.
    let library_problems: std::cell::RefCell<Vec<String>> = Default::default();
    let loaded = tobj::load_obj_buf(&mut std::io::Cursor::new(&bytes[..]), &options, |library| {
        let file = dir.join(library);
        match crate::input::read(&file, crate::input::MAX_TEXT_BYTES) {
            Ok(mtl) => tobj::load_mtl_buf(&mut std::io::Cursor::new(mtl)),
            Err(e) => {
                library_problems
                    .borrow_mut()
                    .push(format!("{}: {e}", file.display()));
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    });
    let (models, materials) = loaded.map_err(|e| ImportError::Obj {
        path: path.to_path_buf(),
        message: describe_tobj_error(&text, e),
    })?;
    let mut raw = RawMesh {
        source_files: vec![path.to_path_buf()],
        ..Default::default()
    };
    let libraries = material_libraries(path, &text);
    // A missing or unreadable .mtl leaves the surfaces grey: OBJ files often travel without theirs.
    let materials = match materials {
        Ok(m) => m,
        Err(e) => {
            if !libraries.is_empty() {
                let library_problems = library_problems.take();
                let why = if library_problems.is_empty() {
                    format!(
                        "{}: {e}",
                        libraries
                            .iter()
                            .map(|l| l.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                } else {
                    library_problems.join("; ")
                };
                raw.warnings.push(format!(
                    "its material library cannot be read ({why}): surfaces are grey (0.8)"
                ));
            }
            Vec::new()
        }
    };
    raw.source_files
        .extend(libraries.iter().filter(|l| l.is_file()).cloned());
    let mtl_dir = libraries
        .first()
        .and_then(|l| l.parent())
        .unwrap_or_else(|| path.parent().unwrap_or(Path::new(".")))
        .to_path_buf();
    read_materials(&materials, &mtl_dir, &mut raw);
    let all_have_normals = models
        .iter()
        .all(|m| m.mesh.normals.len() == m.mesh.positions.len());
    let default_material = raw.materials.len() as u32;
    raw.materials.push(Material::default_grey());
    for model in &models {
        let m = &model.mesh;
        let base = raw.positions.len() as u32;
        let first_triangle = raw.indices.len() / 3;
        let material = m
            .material_id
            .filter(|&id| id < materials.len())
            .map_or(default_material, |id| id as u32);
        if raw.materials[material as usize].texture.is_some()
            && m.texcoords.len() / 2 == m.positions.len() / 3
        {
            // OBJ puts v = 0 at the image's bottom; fiv's UVs (glTF's) at its top.
            raw.push_uvs(
                base as usize,
                m.texcoords
                    .chunks_exact(2)
                    .map(|t| Vec2::new(t[0], 1.0 - t[1])),
            );
        }
        if m.vertex_color.len() == m.positions.len() {
            raw.material_report.use_input("vertex colours");
            raw.push_colors(
                base as usize,
                m.vertex_color
                    .chunks_exact(3)
                    .map(|c| Vec3::new(c[0], c[1], c[2])),
            );
        }
        raw.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if !all_have_normals {
            raw.crease_deg = Some(OBJ_CREASE_DEG);
        }
        if all_have_normals {
            raw.normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2])),
            );
        }
        raw.indices.extend(m.indices.iter().map(|&i| base + i));
        raw.assign_material(first_triangle, material);
    }
    // tobj keeps only vertices that faces use; count the file's own for the record.
    let in_file = text
        .lines()
        .filter(|l| l.trim_start().starts_with("v "))
        .count();
    raw.unreferenced_vertices = in_file.saturating_sub(raw.positions.len());
    Ok(raw)
}

/// The crease angle of the normals computed for an OBJ that has none (OBJ has no rule; glTF
/// asks for flat ones). Edges sharper than this are modelled edges (a box's, a rim's, a leg's:
/// 90°); a scanned or subdivided smooth surface turns far less between neighbours (the bunny: 144
/// of its 34,834 vertices split). Smoothed across a modelled edge, a thin face such as a plate's rim gets a
/// normal that belongs to the big face beside it, and neither the shading nor the per-vertex
/// self-shadow data can be right there (docs/accuracy.md measures it).
pub const OBJ_CREASE_DEG: f32 = 80.0;

/// The `mtllib` files the OBJ names, resolved against its folder (as tobj resolves them).
fn material_libraries(path: &Path, text: &str) -> Vec<PathBuf> {
    let dir = path.parent().unwrap_or(Path::new("."));
    text.lines()
        .filter_map(|l| l.trim_start().strip_prefix("mtllib "))
        .map(|name| dir.join(name.trim()))
        .collect()
}

/// tobj's materials, in order, into `raw.materials` (so `material_id` indexes them).
fn read_materials(materials: &[tobj::Material], dir: &Path, raw: &mut RawMesh) {
    for m in materials {
        let mut material = Material {
            name: format!("usemtl {}", m.name),
            base_color: m.diffuse.map_or(material::DEFAULT_ALBEDO, Vec3::from),
            texture: None,
        };
        if m.diffuse.is_some() {
            raw.material_report.use_input("Kd");
        }
        if let Some(map) = &m.diffuse_texture {
            material.texture = read_texture(map, dir, raw).map(|texture| TextureBinding {
                texture,
                sampler: Sampler::default(),
            });
            if material.texture.is_some() {
                raw.material_report.use_input("map_Kd");
                // MTL scales the map by Kd; without Kd the map is the colour.
                if m.diffuse.is_none() {
                    material.base_color = Vec3::ONE;
                }
            } else {
                material.base_color = material::DEFAULT_ALBEDO;
            }
        }
        let ignored = [
            (
                m.specular.is_some_and(|s| s != [0.0; 3]) || m.specular_texture.is_some(),
                "Ks/map_Ks",
            ),
            (m.shininess_texture.is_some(), "map_Ns"),
            (m.normal_texture.is_some(), "bump/norm"),
            (m.emissive.is_some_and(|e| e != [0.0; 3]), "Ke"),
            (
                m.dissolve.is_some_and(|d| d < 1.0) || m.dissolve_texture.is_some(),
                "d (opacity)",
            ),
        ];
        for (present, what) in ignored {
            if present {
                raw.material_report.ignore(what);
            }
        }
        raw.materials.push(material);
    }
}

/// A `map_Kd` texture (options such as `-s 1 1 1` before the file name are skipped): its index
/// in `raw.textures`; a missing file goes to `raw.missing_files`, an unreadable one is a warning.
fn read_texture(map: &str, dir: &Path, raw: &mut RawMesh) -> Option<usize> {
    let name = if map.starts_with('-') {
        map.split_whitespace().last().unwrap_or(map)
    } else {
        map
    };
    raw.texture_file("map_Kd", name, dir.join(name))
}

/// `tobj` says what went wrong but not where: find the line ourselves for the common cases.
fn describe_tobj_error(text: &str, e: tobj::LoadError) -> String {
    use tobj::LoadError as E;
    // Counts of `v`, `vt` and `vn` lines so far: what a face's indices may name at its line.
    let line_of = |pred: &dyn Fn(&str, [usize; 3]) -> bool| {
        let mut counts = [0usize; 3];
        for (n, line) in text.lines().enumerate() {
            let line = line.trim_start();
            for (k, prefix) in ["v ", "vt ", "vn "].iter().enumerate() {
                if line.starts_with(prefix) {
                    counts[k] += 1;
                }
            }
            if pred(line, counts) {
                return Some(n + 1);
            }
        }
        None
    };
    // Whether a face corner's `slot`-th index (0: vertex, 1: texcoord, 2: normal) is out of
    // range: OBJ indices are 1-based, negative ones count back from the last.
    let out_of_bounds = |line: &str, counts: [usize; 3], slot: usize| {
        line.starts_with("f ")
            && line.split_whitespace().skip(1).any(|corner| {
                match corner.split('/').nth(slot).filter(|s| !s.is_empty()) {
                    None => slot == 0,
                    Some(v) => match v.parse::<i64>() {
                        Ok(i) if i > 0 => i as usize > counts[slot],
                        Ok(i) if i < 0 => i.unsigned_abs() as usize > counts[slot],
                        _ => true,
                    },
                }
            })
    };
    let floats_bad = |line: &str, prefix: &str, least: usize| {
        line.starts_with(prefix)
            && (line.split_whitespace().count() < least + 1
                || line
                    .split_whitespace()
                    .skip(1)
                    .any(|t| t.parse::<f32>().is_err()))
    };
    let located = match e {
        E::FaceVertexOutOfBounds => line_of(&|line, c| out_of_bounds(line, c, 0)),
        E::FaceTexCoordOutOfBounds => line_of(&|line, c| out_of_bounds(line, c, 1)),
        E::FaceNormalOutOfBounds => line_of(&|line, c| out_of_bounds(line, c, 2)),
        E::PositionParseError => line_of(&|line, _| floats_bad(line, "v ", 3)),
        E::TexcoordParseError => line_of(&|line, _| floats_bad(line, "vt ", 1)),
        E::NormalParseError => line_of(&|line, _| floats_bad(line, "vn ", 3)),
        E::FaceParseError | E::InvalidPolygon => line_of(&|line, _| {
            line.starts_with("f ")
                && (line.split_whitespace().count() < 4
                    || line.split_whitespace().skip(1).any(|corner| {
                        corner
                            .split('/')
                            .any(|i| !i.is_empty() && i.parse::<i64>().is_err())
                    }))
        }),
        _ => None,
    };
    match located {
        Some(line) => format!("line {line}: {e}"),
        None => e.to_string(),
    }
}

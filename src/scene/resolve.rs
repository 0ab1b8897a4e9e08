//! [`SceneDesc`] → [`ResolvedScene`]: paths resolved against the scene file's folder and checked
//! (all missing files reported together), transforms built, shared meshes deduplicated.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Quat, Vec3};

use super::parse::{find_field, find_nth_field, find_string_literal};
use super::schema::SceneDesc;
use super::{MissingFile, SceneError};

/// A scene ready for import: every path absolute-or-relative-to-cwd and known to exist.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedScene {
    /// The scene file.
    pub path: PathBuf,
    pub desc: SceneDesc,
    pub environment: PathBuf,
    /// Distinct mesh files; objects refer to them by index, so instances share one import.
    pub meshes: Vec<PathBuf>,
    /// Per mesh, where the scene first names it (line, column), for errors about files the
    /// mesh itself names (its textures).
    pub mesh_locations: Vec<(usize, usize)>,
    /// Per mesh, the field that first names it (`objects[2].mesh`).
    pub mesh_fields: Vec<String>,
    pub objects: Vec<ObjectInstance>,
    /// Non-fatal remarks (exact duplicate objects merged).
    pub warnings: Vec<String>,
}

/// One placed object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectInstance {
    pub name: String,
    /// Index into [`ResolvedScene::meshes`].
    pub mesh: usize,
    /// Object → world.
    pub transform: Affine3A,
    /// The scale part of `transform`, per axis.
    pub scale: Vec3,
    /// The scene's albedo override (`None`: the mesh file's materials).
    pub albedo: Option<Vec3>,
    pub two_sided: bool,
    pub casts_shadows: bool,
    pub self_shadows: bool,
}

pub fn resolve_scene(
    path: &Path,
    text: &str,
    desc: SceneDesc,
) -> Result<ResolvedScene, SceneError> {
    check_camera(path, text, &desc)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut missing = Vec::new();
    let mut occurrences: Vec<(String, usize)> = Vec::new();
    let mut check = |field: String, written: &str| -> PathBuf {
        let joined = dir.join(written);
        let resolved = std::path::absolute(&joined).unwrap_or(joined);
        // Locate the n-th occurrence of this literal, so repeated paths point at the right line.
        let nth = occurrences.iter().filter(|(w, _)| w == written).count();
        occurrences.push((written.to_string(), nth));
        if !resolved.is_file() {
            // A literal written with escapes differs from its value: then the field it was
            // given in locates it.
            let (line, col) = find_string_literal(text, written, nth)
                .or_else(|| field_location(text, &field))
                .unwrap_or((1, 1));
            missing.push(MissingFile {
                field,
                written: written.to_string(),
                resolved: resolved.clone(),
                line,
                col,
                instead: crate::input::not_a_file(&resolved),
            });
        }
        resolved
    };
    let environment = check("environment.path".to_string(), &desc.environment.path);
    let mut meshes: Vec<PathBuf> = Vec::new();
    let mut mesh_fields: Vec<String> = Vec::new();
    let mut keys: Vec<PathBuf> = Vec::new();
    let mut objects = Vec::with_capacity(desc.objects.len());
    let mut duplicates: Vec<(usize, usize)> = Vec::new();
    let mut seen = std::collections::HashMap::new();
    for (i, o) in desc.objects.iter().enumerate() {
        let resolved = check(format!("objects[{i}].mesh"), &o.mesh);
        // The same file reached by two spellings is one mesh.
        let key = std::fs::canonicalize(&resolved).unwrap_or_else(|_| resolved.clone());
        let mesh = match keys.iter().position(|k| *k == key) {
            Some(m) => m,
            None => {
                keys.push(key);
                meshes.push(resolved);
                mesh_fields.push(format!("objects[{i}].mesh"));
                meshes.len() - 1
            }
        };
        let r = o.rotation.map(f32::to_radians);
        let rotation =
            Quat::from_rotation_z(r[2]) * Quat::from_rotation_y(r[1]) * Quat::from_rotation_x(r[0]);
        let instance = ObjectInstance {
            name: o.name.clone().unwrap_or_else(|| format!("objects[{i}]")),
            mesh,
            transform: Affine3A::from_scale_rotation_translation(
                o.scale.as_vec3(),
                rotation,
                Vec3::from(o.translation),
            ),
            scale: o.scale.as_vec3(),
            albedo: o.albedo.map(Vec3::from),
            two_sided: o.two_sided,
            casts_shadows: o.casts_shadows,
            self_shadows: o.self_shadows,
        };
        // An exact copy adds nothing to the picture (the surfaces coincide) but costs every
        // stage: thousands of copies made the BVH build and the bakes quadratic.
        match seen.entry(instance.surfaces_key()) {
            std::collections::hash_map::Entry::Occupied(k) => duplicates.push((i, *k.get())),
            std::collections::hash_map::Entry::Vacant(v) => {
                v.insert(objects.len());
                objects.push(instance);
            }
        }
    }
    let mut warnings = Vec::new();
    if let Some(&(first, kept)) = duplicates.first() {
        warnings.push(format!(
            "{}: {} object{} exactly duplicate{} an earlier one (same mesh, transform, albedo and flags; \
             objects[{first}] repeats {}) and {} merged into it",
            path.display(),
            duplicates.len(),
            if duplicates.len() == 1 { "" } else { "s" },
            if duplicates.len() == 1 { "s" } else { "" },
            objects[kept].name,
            if duplicates.len() == 1 { "was" } else { "were" },
        ));
    }
    if !missing.is_empty() {
        return Err(SceneError::MissingFiles {
            path: path.to_path_buf(),
            files: missing,
        });
    }
    let mesh_locations = mesh_fields
        .iter()
        .map(|f| field_location(text, f).unwrap_or((1, 1)))
        .collect();
    Ok(ResolvedScene {
        path: path.to_path_buf(),
        desc,
        environment,
        meshes,
        mesh_locations,
        mesh_fields,
        objects,
        warnings,
    })
}

impl ObjectInstance {
    /// Equal for the same surfaces shaded the same way (names may differ): the mesh, the
    /// transform's and albedo's bits, and the flags.
    fn surfaces_key(&self) -> (usize, Vec<u32>, [bool; 3]) {
        let bits = self
            .transform
            .to_cols_array()
            .into_iter()
            .chain(self.albedo.map_or([f32::NAN; 3], |a| a.to_array()))
            .map(f32::to_bits)
            .collect();
        (
            self.mesh,
            bits,
            [self.two_sided, self.casts_shadows, self.self_shadows],
        )
    }
}

/// Where `environment.path` or `objects[i].mesh` is written: the first `path:` after
/// `environment:`, or the i-th `mesh:` (every object has one).
fn field_location(text: &str, field: &str) -> Option<(usize, usize)> {
    if let Some(i) = field
        .strip_prefix("objects[")
        .and_then(|r| r.strip_suffix("].mesh"))
    {
        return find_nth_field(text, "mesh", i.parse().ok()?);
    }
    let (line, _) = find_field(text, "environment")?;
    let start: usize = text
        .split_inclusive('\n')
        .take(line - 1)
        .map(str::len)
        .sum();
    let (l, c) = find_field(&text[start..], "path")?;
    Some((line + l - 1, c))
}

fn check_camera(path: &Path, text: &str, desc: &SceneDesc) -> Result<(), SceneError> {
    let c = &desc.camera;
    let forward = Vec3::from(c.target) - Vec3::from(c.origin);
    let problem = if forward.length_squared() == 0.0 {
        Some(("target", "`target` must differ from `origin`"))
    } else if forward.normalize().cross(Vec3::from(c.up)).length() < 1e-6 {
        Some((
            "up",
            "`up` (default (0, 1, 0)) must not be zero or parallel to the view direction",
        ))
    } else {
        None
    };
    match problem {
        None => Ok(()),
        Some((field, message)) => {
            // A defaulted field is not in the text: point at the camera section instead.
            let (line, col) = find_field(text, field)
                .or_else(|| find_field(text, "camera"))
                .unwrap_or((1, 1));
            Err(SceneError::Parse {
                path: path.to_path_buf(),
                line,
                col,
                message: format!("field `camera.{field}`: {message}"),
            })
        }
    }
}

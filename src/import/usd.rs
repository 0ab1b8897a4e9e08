//! USD meshes (`.usd`, `.usda`, `.usdc`, `.usdz`) through the `openusd` crate, which parses all
//! three encodings and composes the stage (references, payloads, instancing). What no crate
//! does is done here: flattening the composed `Mesh` prims into one triangle mesh in fiv's
//! frame — the xform stack down the hierarchy, `orientation`, polygon triangulation, vertex or
//! face-varying normals, and the stage's `upAxis` and `metersPerUnit`.
//!
//! Read at the earliest time sample (fiv's scenes are static). A subdivision surface is taken
//! as its control cage, and schemas that are not meshes are skipped, each with a warning naming
//! the prim.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat3, DMat4, DVec3, Vec3};
use openusd::schemas::geom::{Gprim, Mesh, PointBased, Xform, Xformable};
use openusd::sdf;
use openusd::usd::{Prim, Stage, TimeCode};

use super::mesh::RawMesh;
use super::ImportError;

/// Prim types that hold no surface and are passed over without a word.
const NOT_GEOMETRY: [&str; 14] = [
    "Scope",
    "Camera",
    "Material",
    "Shader",
    "NodeGraph",
    "GeomSubset",
    "DistantLight",
    "DomeLight",
    "SphereLight",
    "RectLight",
    "DiskLight",
    "CylinderLight",
    "SkelAnimation",
    "RenderSettings",
];

struct Reader<'a> {
    path: &'a Path,
    stage: Stage,
    raw: RawMesh,
}

fn error(path: &Path, prim: &str, message: impl std::fmt::Display) -> ImportError {
    ImportError::Usd {
        path: path.to_path_buf(),
        prim: prim.to_string(),
        message: format!("{message:#}"),
    }
}

/// Reads every mesh of the stage at `path` into one mesh in fiv's frame (+Y up, metres).
pub fn read_usd(path: &Path) -> Result<RawMesh, ImportError> {
    // openusd indexes its tables with values from the file and panics on a hostile one.
    super::guard::catch_panics(|| read_stage(path)).unwrap_or_else(|panic| {
        Err(error(
            path,
            "",
            format!("the file is damaged or not USD (the USD reader failed: {panic})"),
        ))
    })
}

fn read_stage(path: &Path) -> Result<RawMesh, ImportError> {
    let text = path
        .to_str()
        .ok_or_else(|| error(path, "", "the path is not valid UTF-8"))?;
    let stage = Stage::open(text).map_err(|e| error(path, "", e))?;
    let mut reader = Reader {
        path,
        stage,
        raw: RawMesh::default(),
    };
    let to_fiv = reader.stage_frame()?;
    let root = reader.stage.prim(sdf::Path::abs_root());
    reader.walk(&root, to_fiv)?;
    reader.raw.source_files = reader.layer_files();
    if reader.raw.indices.is_empty() {
        return Err(error(path, "", "the stage holds no Mesh prim with faces"));
    }
    Ok(reader.raw)
}

impl Reader<'_> {
    fn fail(&self, prim: &Prim, message: impl std::fmt::Display) -> ImportError {
        error(self.path, prim.path().as_str(), message)
    }

    /// The stage's frame in fiv's: `upAxis` Z turned to +Y, units scaled to metres.
    fn stage_frame(&mut self) -> Result<DMat4, ImportError> {
        let root = sdf::Path::abs_root();
        let layer = self.stage.root_layer();
        let field = |name: &str| {
            layer
                .data()
                .try_field(&root, name)
                .ok()
                .flatten()
                .map(|v| v.into_owned())
        };
        let up = field("upAxis").and_then(|v| {
            String::try_from(v.clone()).ok().or_else(|| {
                openusd::tf::Token::try_from(v)
                    .ok()
                    .map(|t| t.as_str().to_string())
            })
        });
        let meters = field("metersPerUnit").and_then(|v| f64::try_from(v).ok());
        drop(layer);
        let meters = meters.unwrap_or_else(|| {
            self.raw.warnings.push(
                "metersPerUnit is not authored: USD's fallback 0.01 (centimetres) applies".into(),
            );
            0.01
        });
        let up_fix = match up.as_deref() {
            Some("Z") => DMat4::from_rotation_x(-std::f64::consts::FRAC_PI_2),
            Some("Y") | None => DMat4::IDENTITY,
            Some(other) => {
                return Err(error(
                    self.path,
                    "",
                    format!("upAxis is \"{other}\"; expected \"Y\" or \"Z\""),
                ))
            }
        };
        Ok(DMat4::from_scale(DVec3::splat(meters)) * up_fix)
    }

    /// Every file whose content went into the stage, for the cache's content hash.
    fn layer_files(&self) -> Vec<PathBuf> {
        let mut files = vec![self.path.to_path_buf()];
        for id in self.stage.layer_identifiers() {
            // Layers inside a package are named `archive.usdz[inner]`: the archive is the file.
            let file = PathBuf::from(id.split('[').next().unwrap_or(&id));
            if file.is_file() && !files.iter().any(|f| same_file(f, &file)) {
                files.push(file);
            }
        }
        files
    }

    fn walk(&mut self, prim: &Prim, parent: DMat4) -> Result<(), ImportError> {
        // An instance's children live in its prototype.
        let children = match prim.prototype().map_err(|e| self.fail(prim, e))? {
            Some(proto) => self.stage.prim(proto).children(),
            None => prim.children(),
        }
        .map_err(|e| self.fail(prim, e))?;
        for child in children {
            if !child.is_active().map_err(|e| self.fail(&child, e))? {
                continue;
            }
            let ty = child
                .type_name()
                .map_err(|e| self.fail(&child, e))?
                .map(|t| t.as_str().to_string())
                .unwrap_or_default();
            match ty.as_str() {
                "Xform" | "" => {
                    let world = match Xform::get(&self.stage, child.path().clone())
                        .map_err(|e| self.fail(&child, e))?
                    {
                        Some(x) => self.world(&x, parent, &child)?,
                        None => parent,
                    };
                    self.walk(&child, world)?;
                }
                "Mesh" => {
                    let mesh = Mesh::get(&self.stage, child.path().clone())
                        .map_err(|e| self.fail(&child, e))?
                        .ok_or_else(|| self.fail(&child, "not a Mesh"))?;
                    let world = self.world(&mesh, parent, &child)?;
                    self.mesh(&mesh, &child, world)?;
                }
                t if NOT_GEOMETRY.contains(&t) || t.ends_with("Light") => {
                    self.walk(&child, parent)?
                }
                t => self.raw.warnings.push(format!(
                    "{}: skipped {}: schema {t} is not supported (only Mesh prims are read)",
                    self.path.display(),
                    child.path().as_str()
                )),
            }
        }
        Ok(())
    }

    fn world(&self, x: &impl Xformable, parent: DMat4, prim: &Prim) -> Result<DMat4, ImportError> {
        let local = x
            .local_to_parent_transform(TimeCode::EARLIEST)
            .map_err(|e| self.fail(prim, e))?;
        // USD matrices are row-major for row vectors: read column-major, they are the
        // column-vector matrix.
        let local = DMat4::from_cols_array(&local.0);
        let resets = x.resets_xform_stack().map_err(|e| self.fail(prim, e))?;
        Ok(if resets { local } else { parent * local })
    }

    fn mesh(&mut self, mesh: &Mesh, prim: &Prim, world: DMat4) -> Result<(), ImportError> {
        let get = |name: &str| prim.attribute(name);
        let points: Vec<openusd::gf::Vec3f> = mesh
            .points_attr()
            .get_at(TimeCode::EARLIEST)
            .map_err(|e| self.fail(prim, e))?
            .ok_or_else(|| self.fail(prim, "a Mesh without points"))?;
        let counts = self
            .int_array(prim, "faceVertexCounts")?
            .unwrap_or_default();
        let indices = self
            .int_array(prim, "faceVertexIndices")?
            .unwrap_or_default();
        let total: i64 = counts.iter().map(|&c| c as i64).sum();
        if total != indices.len() as i64 || counts.iter().any(|&c| c < 0) {
            return Err(self.fail(
                prim,
                format!(
                    "faceVertexCounts add up to {total} but faceVertexIndices has {} entries",
                    indices.len()
                ),
            ));
        }
        if let Some((k, &bad)) = indices
            .iter()
            .enumerate()
            .find(|(_, &i)| i < 0 || i as usize >= points.len())
        {
            return Err(self.fail(
                prim,
                format!(
                    "faceVertexIndices[{k}] = {bad} is outside the {} points",
                    points.len()
                ),
            ));
        }
        let scheme: Option<openusd::tf::Token> = get("subdivisionScheme").get().unwrap_or(None);
        let scheme_name = scheme.as_ref().map(|t| t.as_str().to_string());
        if scheme_name.as_deref() != Some("none") {
            self.raw.warnings.push(format!(
                "{}: {} is a subdivision surface ({}): its control cage is used, not subdivided",
                self.path.display(),
                prim.path().as_str(),
                scheme_name
                    .as_deref()
                    .map_or("catmullClark, USD's fallback".into(), |s| s.to_string())
            ));
        }
        let left_handed = matches!(
            mesh.orientation_attr()
                .get::<openusd::tf::Token>()
                .unwrap_or(None)
                .as_ref()
                .map(|t| t.as_str()),
            Some("leftHanded")
        );
        let normals = self.normals(prim, points.len(), &counts, indices.len())?;
        // A mirroring transform flips the winding as leftHanded does.
        let flip = left_handed ^ (DMat3::from_mat4(world).determinant() < 0.0);
        let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
        let base = self.raw.positions.len() as u32;
        // One output vertex per (point, normal) pair.
        let mut vertex_of: HashMap<(u32, u32), u32> = HashMap::new();
        let mut used = vec![false; points.len()];
        let mut corner_vertex = Vec::with_capacity(indices.len());
        for (corner, &pi) in indices.iter().enumerate() {
            let pi = pi as u32;
            used[pi as usize] = true;
            let ni = match &normals {
                Normals::None => 0,
                Normals::PerPoint(_) => pi,
                Normals::PerCorner(_) => corner as u32,
                Normals::PerFace(_, face_of) => face_of[corner],
            };
            let key = (pi, ni);
            let next = base + vertex_of.len() as u32;
            let v = *vertex_of.entry(key).or_insert(next);
            if v == next {
                let p = points[pi as usize];
                let p = world.transform_point3(DVec3::new(p.x as f64, p.y as f64, p.z as f64));
                self.raw.positions.push(p.as_vec3());
                if let Some(n) = normals.at(ni) {
                    let n = normal_matrix * n.as_dvec3();
                    self.raw.normals.push(n.normalize_or_zero().as_vec3());
                }
            }
            corner_vertex.push(v);
        }
        if matches!(normals, Normals::None) {
            self.raw.normals_incomplete = true;
        }
        self.raw.unreferenced_vertices += used.iter().filter(|&&u| !u).count();
        let mut start = 0usize;
        let mut degenerate_faces = 0;
        for &count in &counts {
            let face = &corner_vertex[start..start + count as usize];
            start += count as usize;
            if face.len() < 3 {
                degenerate_faces += 1;
                continue;
            }
            // Fan triangulation (as tobj and most DCC exporters do for convex polygons).
            for k in 1..face.len() - 1 {
                let (a, b, c) = (face[0], face[k], face[k + 1]);
                self.raw
                    .indices
                    .extend(if flip { [a, c, b] } else { [a, b, c] });
            }
        }
        if degenerate_faces > 0 {
            self.raw.warnings.push(format!(
                "{}: {}: {degenerate_faces} faces with fewer than 3 vertices skipped",
                self.path.display(),
                prim.path().as_str()
            ));
        }
        Ok(())
    }

    /// An `int[]` attribute (the crate decodes arrays of ints to `sdf::Value` only).
    fn int_array(&self, prim: &Prim, name: &str) -> Result<Option<Vec<i32>>, ImportError> {
        let value: Option<sdf::Value> =
            prim.attribute(name).get().map_err(|e| self.fail(prim, e))?;
        Ok(match value {
            None => None,
            Some(sdf::Value::IntVec(v)) => Some(v),
            Some(sdf::Value::Int64Vec(v)) => Some(
                v.into_iter()
                    .map(|x| x.clamp(i32::MIN as i64, i32::MAX as i64) as i32)
                    .collect(),
            ),
            Some(sdf::Value::UintVec(v)) => Some(
                v.into_iter()
                    .map(|x| x.min(i32::MAX as u32) as i32)
                    .collect(),
            ),
            Some(other) => {
                let kind: &'static str = (&other).into();
                return Err(self.fail(prim, format!("{name} is {kind}, expected int[]")));
            }
        })
    }

    /// The mesh's normals by their interpolation: `primvars:normals` (with its indices) over
    /// `normals`, as USD specifies.
    fn normals(
        &self,
        prim: &Prim,
        points: usize,
        counts: &[i32],
        corners: usize,
    ) -> Result<Normals, ImportError> {
        let primvar = prim.attribute("primvars:normals");
        let (attr, indices) = match primvar.get::<Vec<openusd::gf::Vec3f>>() {
            Ok(Some(v)) => {
                let idx = self.int_array(prim, "primvars:normals:indices")?;
                (Some((v, primvar)), idx)
            }
            _ => {
                let plain = prim.attribute("normals");
                match plain
                    .get::<Vec<openusd::gf::Vec3f>>()
                    .map_err(|e| self.fail(prim, e))?
                {
                    Some(v) => (Some((v, plain)), None),
                    None => (None, None),
                }
            }
        };
        let Some((values, attr)) = attr else {
            return Ok(Normals::None);
        };
        let values: Vec<Vec3> = match indices {
            Some(idx) => idx
                .iter()
                .map(|&i| {
                    values
                        .get(i as usize)
                        .map(|n| Vec3::new(n.x, n.y, n.z))
                        .ok_or_else(|| {
                            self.fail(
                                prim,
                                format!(
                                    "primvars:normals:indices holds {i}, beyond the {} normals",
                                    values.len()
                                ),
                            )
                        })
                })
                .collect::<Result<_, _>>()?,
            None => values.iter().map(|n| Vec3::new(n.x, n.y, n.z)).collect(),
        };
        let interpolation: Option<openusd::tf::Token> =
            attr.get_metadata("interpolation").unwrap_or(None);
        let interpolation = interpolation.as_ref().map(|t| t.as_str().to_string());
        let n = values.len();
        let kind = match interpolation.as_deref() {
            Some("vertex" | "varying") => "vertex",
            Some("faceVarying") => "faceVarying",
            Some("uniform") => "uniform",
            Some("constant") => "constant",
            // Unauthored: infer from the count, as readers commonly do.
            _ if n == points => "vertex",
            _ if n == corners => "faceVarying",
            _ if n == counts.len() => "uniform",
            _ => "unknown",
        };
        let expected = match kind {
            "vertex" => points,
            "faceVarying" => corners,
            "uniform" => counts.len(),
            "constant" => 1,
            _ => usize::MAX,
        };
        if n != expected {
            return Err(self.fail(
                prim,
                format!(
                    "{} normals do not fit interpolation {} ({} points, {} faces, {corners} face-vertices)",
                    n,
                    interpolation.as_deref().unwrap_or("(unauthored)"),
                    points,
                    counts.len()
                ),
            ));
        }
        Ok(match kind {
            "vertex" => Normals::PerPoint(values),
            "faceVarying" => Normals::PerCorner(values),
            _ => {
                let mut face_of = Vec::with_capacity(corners);
                for (f, &c) in counts.iter().enumerate() {
                    let f = if kind == "constant" { 0 } else { f as u32 };
                    face_of.extend(std::iter::repeat_n(f, c as usize));
                }
                Normals::PerFace(values, face_of)
            }
        })
    }
}

enum Normals {
    None,
    PerPoint(Vec<Vec3>),
    PerCorner(Vec<Vec3>),
    /// Per face (or one for all), with the face (or 0) of every corner.
    PerFace(Vec<Vec3>, Vec<u32>),
}

impl Normals {
    fn at(&self, i: u32) -> Option<Vec3> {
        match self {
            Normals::None => None,
            Normals::PerPoint(v) | Normals::PerCorner(v) | Normals::PerFace(v, _) => {
                v.get(i as usize).copied()
            }
        }
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

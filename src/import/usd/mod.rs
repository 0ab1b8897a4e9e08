//! USD meshes (`.usd`, `.usda`, `.usdc`, `.usdz`) through the `openusd` crate, which parses all
//! three encodings and composes the stage (references, payloads, instancing). What no crate
//! does is done here: flattening the composed `Mesh` prims into one triangle mesh in fiv's
//! frame — the xform stack down the hierarchy, `orientation`, polygon triangulation, vertex or
//! face-varying normals, and the stage's `upAxis` and `metersPerUnit`.
//!
//! Read at the earliest time sample (fiv's scenes are static). A subdivision surface is taken
//! as its control cage, and schemas that are not meshes are skipped, each with a warning naming
//! the prim.
//!
//! Colour: a bound `UsdPreviewSurface`'s `diffuseColor` (a value, or a `UsdUVTexture` read
//! through `primvars:st`), else `primvars:displayColor` (any interpolation), else 0.8 grey.

mod materials;
mod primvars;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};
use openusd::schemas::geom::{Gprim, Mesh, PointBased, Xform, Xformable};
use openusd::sdf;
use openusd::usd::{Prim, Stage, TimeCode};

use crate::import::mesh::RawMesh;
use crate::import::ImportError;
use primvars::Primvar;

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
    /// Materials already read, by prim path (or `displayColor` / `default`).
    materials: HashMap<String, u32>,
}

/// What colours one Mesh prim.
struct Surface {
    material: u32,
    colors: Primvar<Vec3>,
    uvs: Primvar<Vec2>,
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
    crate::import::guard::catch_panics(|| read_stage(path)).unwrap_or_else(|panic| {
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
        materials: HashMap::new(),
    };
    let to_fiv = reader.stage_frame()?;
    let root = reader.stage.prim(sdf::Path::abs_root());
    reader.walk(&root, to_fiv)?;
    // A sublayer, reference or payload that is missing or cannot be read composes as nothing:
    // the stage's other prims would render without a word. Every such failure is listed.
    let problems = reader.stage.composition_errors();
    if !problems.is_empty() {
        let list: Vec<String> = problems.iter().map(|p| format!("\n  {p}")).collect();
        return Err(error(
            path,
            "",
            format!(
                "the stage does not compose ({} problem{}):{}",
                problems.len(),
                if problems.len() == 1 { "" } else { "s" },
                list.concat()
            ),
        ));
    }
    let textures: Vec<PathBuf> = std::mem::take(&mut reader.raw.source_files);
    reader.raw.source_files = reader.layer_files();
    reader.raw.source_files.extend(textures);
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
                    "skipped {}: schema {t} is not supported (only Mesh prims are read)",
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
                "{} is a subdivision surface ({}): its control cage is used, not subdivided",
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
        let surface = self.surface(prim, points.len(), &counts, indices.len())?;
        // A mirroring transform flips the winding as leftHanded does.
        let flip = left_handed ^ (DMat3::from_mat4(world).determinant() < 0.0);
        let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
        let base = self.raw.positions.len() as u32;
        // One output vertex per (point, normal, colour, UV) combination.
        let mut vertex_of: HashMap<[u32; 4], u32> = HashMap::new();
        let mut used = vec![false; points.len()];
        let mut corner_vertex = Vec::with_capacity(indices.len());
        let (mut colors, mut uvs) = (Vec::new(), Vec::new());
        // The point of each output vertex, and its world position.
        let mut vertex_point: Vec<u32> = Vec::new();
        for (corner, &pi) in indices.iter().enumerate() {
            let pi = pi as u32;
            used[pi as usize] = true;
            let key = [
                pi,
                normals.index(corner, pi),
                surface.colors.index(corner, pi),
                surface.uvs.index(corner, pi),
            ];
            let next = base + vertex_of.len() as u32;
            let v = *vertex_of.entry(key).or_insert(next);
            if v == next {
                let p = points[pi as usize];
                let p = world.transform_point3(DVec3::new(p.x as f64, p.y as f64, p.z as f64));
                self.raw.positions.push(p.as_vec3());
                vertex_point.push(pi);
                if let Some(n) = normals.at(key[1]) {
                    let n = normal_matrix * n.as_dvec3();
                    self.raw.normals.push(n.normalize_or_zero().as_vec3());
                }
                colors.extend(surface.colors.at(key[2]));
                uvs.extend(surface.uvs.at(key[3]));
            }
            corner_vertex.push(v);
        }
        if !colors.is_empty() {
            self.raw.push_colors(base as usize, colors);
        }
        if !uvs.is_empty() {
            self.raw.push_uvs(base as usize, uvs);
        }
        let first_triangle = self.raw.indices.len() / 3;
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
        self.raw.assign_material(first_triangle, surface.material);
        if matches!(normals, Primvar::None) {
            let used_points = used.iter().filter(|&&u| u).count();
            if vertex_point.len() > used_points {
                // Colours or UVs per face split the points: smooth normals over the points, so
                // that colour data does not facet the surface.
                self.point_normals(first_triangle, base, &vertex_point);
            } else {
                // Zero: computed by Mesh::new from the triangles, as for any file without normals.
                self.raw
                    .normals
                    .resize(self.raw.positions.len(), Vec3::ZERO);
            }
        }
        if degenerate_faces > 0 {
            self.raw.warnings.push(format!(
                "{}: {degenerate_faces} faces with fewer than 3 vertices skipped",
                prim.path().as_str()
            ));
        }
        Ok(())
    }

    /// Area-weighted normals per point for the vertices from `base` on (the triangles from
    /// `first_triangle` on), each vertex getting its point's.
    fn point_normals(&mut self, first_triangle: usize, base: u32, vertex_point: &[u32]) {
        let points = vertex_point.iter().max().map_or(0, |&m| m as usize + 1);
        let mut sum = vec![Vec3::ZERO; points];
        for t in self.raw.indices[3 * first_triangle..].chunks_exact(3) {
            let p = |k: usize| self.raw.positions[t[k] as usize];
            let n = (p(1) - p(0)).cross(p(2) - p(0));
            for &v in t {
                sum[vertex_point[(v - base) as usize] as usize] += n;
            }
        }
        self.raw.normals.resize(base as usize, Vec3::ZERO);
        self.raw.normals.extend(
            vertex_point
                .iter()
                .map(|&pi| sum[pi as usize].normalize_or_zero()),
        );
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

//! USD meshes (`.usd`, `.usda`, `.usdc`, `.usdz`) through the `openusd` crate, which parses all
//! three encodings and composes the stage (references, payloads, instancing). What no crate
//! does is done here: flattening the composed `Mesh` prims into one triangle mesh in fiv's
//! frame — the xform stack down the hierarchy, `orientation`, polygon triangulation, vertex or
//! face-varying normals, and the stage's `upAxis` and `metersPerUnit`.
//!
//! Read at the earliest time sample by [`read_usd`]; [`read_usd_parts`] makes each prim whose
//! transform is time-sampled a rigid part that moves (`xformOp` samples at `timeCodesPerSecond`).
//! Time-sampled points (a deforming mesh) are read at their first sample, with a warning. A subdivision surface is taken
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
use crate::keyframes::{NodeKeys, Track};
use primvars::Primvar;

/// Prim types that hold no surface and are passed over without a word.
const NOT_GEOMETRY: [&str; 16] = [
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
    "Skeleton",
    "BlendShape",
    "RenderSettings",
];

struct Reader<'a> {
    path: &'a Path,
    stage: Stage,
    /// The part being filled: its mesh, and its materials already read, by prim path (or
    /// `displayColor` / `default`).
    raw: RawMesh,
    materials: HashMap<String, u32>,
    /// Where the part being filled sits: the chain of frames from the stage's root to its
    /// prim (empty for the part that does not move).
    chain: Vec<NodeKeys>,
    /// Whether prims whose transform is time-sampled become parts of their own.
    split: bool,
    /// The parts done, after the first.
    parts: Vec<UsdPart>,
}

/// One rigid part of a stage: the meshes under a prim whose transform is time-sampled (and
/// not under another such prim below it), in that prim's frame, and the chain that places it;
/// the first part is everything that does not move.
pub struct UsdPart {
    pub raw: RawMesh,
    pub name: String,
    pub chain: Vec<NodeKeys>,
}

/// The most time codes a part's transform is sampled at: every authored sample, and every
/// whole time code between the first and the last (USD interpolates each op's value, which
/// a turn's slerp between whole time codes follows closely).
const MAX_TRANSFORM_SAMPLES: usize = 100_000;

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

/// The stage at `path` as its rigid parts: every prim whose transform is time-sampled moves as
/// one part with the meshes under it, in its own frame; the rest is the first part.
pub fn read_usd_parts(path: &Path) -> Result<Vec<UsdPart>, ImportError> {
    crate::import::guard::catch_panics(|| read_stage_parts(path, true)).unwrap_or_else(|panic| {
        Err(error(
            path,
            "",
            format!("the file is damaged or not USD (the USD reader failed: {panic})"),
        ))
    })
}

fn read_stage(path: &Path) -> Result<RawMesh, ImportError> {
    let mut parts = read_stage_parts(path, false)?;
    Ok(parts.swap_remove(0).raw)
}

fn read_stage_parts(path: &Path, split: bool) -> Result<Vec<UsdPart>, ImportError> {
    let text = path
        .to_str()
        .ok_or_else(|| error(path, "", "the path is not valid UTF-8"))?;
    let stage = Stage::open(text).map_err(|e| error(path, "", e))?;
    let mut reader = Reader {
        path,
        stage,
        raw: RawMesh::default(),
        materials: HashMap::new(),
        chain: Vec::new(),
        split,
        parts: Vec::new(),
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
    let layers = reader.layer_files();
    let mut parts = vec![UsdPart {
        raw: std::mem::take(&mut reader.raw),
        name: "static".into(),
        chain: Vec::new(),
    }];
    parts.append(&mut reader.parts);
    for p in &mut parts {
        let textures: Vec<PathBuf> = std::mem::take(&mut p.raw.source_files);
        p.raw.source_files = layers.clone();
        p.raw.source_files.extend(textures);
    }
    if parts.iter().all(|p| p.raw.indices.is_empty()) {
        return Err(error(path, "", "the stage holds no Mesh prim with faces"));
    }
    if parts.len() > 1 {
        // The remarks of every part, once, on the first kept.
        let warnings: Vec<String> = parts
            .iter_mut()
            .flat_map(|p| std::mem::take(&mut p.raw.warnings))
            .collect();
        parts.retain(|p| !p.raw.indices.is_empty());
        parts[0].raw.warnings = warnings;
    }
    Ok(parts)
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
                    let x = Xform::get(&self.stage, child.path().clone())
                        .map_err(|e| self.fail(&child, e))?;
                    self.group(x, &child, parent)?;
                }
                "SkelRoot" => {
                    let x =
                        openusd::schemas::skel::SkelRoot::get(&self.stage, child.path().clone())
                            .map_err(|e| self.fail(&child, e))?;
                    // Its meshes are read, placed as the group places them; UsdSkel's
                    // skinning itself is not applied.
                    self.raw.warnings.push(format!(
                        "{}: a UsdSkel root: its skinning is not applied (its meshes are shown \
                         in their rest points)",
                        child.path().as_str()
                    ));
                    self.group(x, &child, parent)?;
                }
                "Mesh" => {
                    let mesh = Mesh::get(&self.stage, child.path().clone())
                        .map_err(|e| self.fail(&child, e))?
                        .ok_or_else(|| self.fail(&child, "not a Mesh"))?;
                    if self.split && mesh.points_attr().num_time_samples().unwrap_or(0) > 1 {
                        self.raw.warnings.push(format!(
                            "{}: its points are time-sampled: a deforming mesh is shown at its \
                             first sample",
                            child.path().as_str()
                        ));
                    }
                    if self.moves(&mesh, &child)? {
                        self.in_part(&mesh, &child, parent, |r| {
                            r.mesh(&mesh, &child, DMat4::IDENTITY)
                        })?;
                    } else {
                        let world = self.world(&mesh, parent, &child)?;
                        self.mesh(&mesh, &child, world)?;
                    }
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

    /// Whether `x`'s transform is time-sampled (with more than one sample), where the stage is
    /// read in parts.
    /// Reads a transformable group's children: in a part of its own where its transform is
    /// time-sampled, else placed by it (`None`: a typeless prim, placed by its parent).
    fn group(
        &mut self,
        x: Option<impl Xformable>,
        child: &Prim,
        parent: DMat4,
    ) -> Result<(), ImportError> {
        match x {
            Some(x) if self.moves(&x, child)? => {
                self.in_part(&x, child, parent, |r| r.walk(child, DMat4::IDENTITY))
            }
            Some(x) => {
                let world = self.world(&x, parent, child)?;
                self.walk(child, world)
            }
            None => self.walk(child, parent),
        }
    }

    fn moves(&self, x: &impl Xformable, prim: &Prim) -> Result<bool, ImportError> {
        if !self.split {
            return Ok(false);
        }
        let order = x.xform_op_order().map_err(|e| self.fail(prim, e))?;
        for op in order.iter().flatten() {
            let name = op.strip_prefix("!invert!").unwrap_or(op);
            if name.starts_with("xformOp:")
                && prim.attribute(name).num_time_samples().unwrap_or(0) > 1
            {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Fills a new part for the prim `x` (whose transform moves) with what `fill` reads, in the
    /// prim's frame: its chain is the current part's, then the static frame `parent` it sits
    /// in, then its own time-sampled transform.
    fn in_part(
        &mut self,
        x: &impl Xformable,
        prim: &Prim,
        parent: DMat4,
        fill: impl FnOnce(&mut Self) -> Result<(), ImportError>,
    ) -> Result<(), ImportError> {
        let own = self.sampled_keys(x, prim)?;
        let resets = x.resets_xform_stack().map_err(|e| self.fail(prim, e))?;
        let mut chain = if resets {
            Vec::new()
        } else {
            let mut c = self.chain.clone();
            c.push(fixed_keys(parent));
            c
        };
        chain.push(own);
        let raw = std::mem::take(&mut self.raw);
        let materials = std::mem::take(&mut self.materials);
        let outer = std::mem::replace(&mut self.chain, chain);
        let filled = fill(self);
        let part = UsdPart {
            raw: std::mem::replace(&mut self.raw, raw),
            name: prim.path().as_str().to_string(),
            chain: std::mem::replace(&mut self.chain, outer),
        };
        self.materials = materials;
        filled?;
        self.parts.push(part);
        Ok(())
    }

    /// `x`'s local transform over time, as keys: sampled at its ops' authored times and every
    /// whole time code between, in seconds (`timeCodesPerSecond`), decomposed into
    /// translation, rotation and scale, interpolated linearly (rotations slerped).
    fn sampled_keys(&self, x: &impl Xformable, prim: &Prim) -> Result<NodeKeys, ImportError> {
        let mut codes: Vec<f64> = Vec::new();
        let order = x.xform_op_order().map_err(|e| self.fail(prim, e))?;
        for op in order.iter().flatten() {
            let name = op.strip_prefix("!invert!").unwrap_or(op);
            if name.starts_with("xformOp:") {
                let times = prim
                    .attribute(name)
                    .time_sample_times()
                    .map_err(|e| self.fail(prim, e))?;
                codes.extend(times.into_iter().filter(|t| t.is_finite()));
            }
        }
        codes.sort_by(f64::total_cmp);
        codes.dedup();
        if let (Some(&first), Some(&last)) = (codes.first(), codes.last()) {
            let whole = (last.floor() - first.ceil()).max(0.0) as usize;
            if whole + codes.len() <= MAX_TRANSFORM_SAMPLES {
                codes.extend((0..=whole).map(|k| first.ceil() + k as f64));
                codes.sort_by(f64::total_cmp);
                codes.dedup();
            }
        }
        let per_second = self.stage.time_codes_per_second();
        let per_second = if per_second.is_finite() && per_second > 0.0 {
            per_second
        } else {
            24.0
        };
        let (mut translations, mut rotations, mut scales) = (Vec::new(), Vec::new(), Vec::new());
        let mut last_rotation = glam::Quat::IDENTITY;
        for &code in &codes {
            let m = x
                .local_to_parent_transform(TimeCode::new(code))
                .map_err(|e| self.fail(prim, e))?;
            let m = DMat4::from_cols_array(&m.0).as_mat4();
            let (s, mut r, t) = m.to_scale_rotation_translation();
            // The same rotation on the near side of the last, so the keys read continuously.
            if r.dot(last_rotation) < 0.0 {
                r = -r;
            }
            last_rotation = r;
            translations.push(t.to_array());
            rotations.push(r.to_array());
            scales.push(s.to_array());
        }
        let times: Vec<f64> = codes.iter().map(|c| c / per_second).collect();
        let fail = |what: &str, m: String| {
            self.fail(prim, format!("its transform's samples ({what}): {m}"))
        };
        let linear = crate::keyframes::Interpolation::Linear;
        Ok(NodeKeys {
            translation_keys: Some(
                Track::new(times.clone(), translations, linear)
                    .map_err(|m| fail("translation", m))?,
            ),
            rotation_keys: Some(
                Track::new(times.clone(), rotations, linear).map_err(|m| fail("rotation", m))?,
            ),
            scale_keys: Some(Track::new(times, scales, linear).map_err(|m| fail("scale", m))?),
            ..NodeKeys::default()
        })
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

/// A frame that does not move, as the keys of a chain.
fn fixed_keys(m: DMat4) -> NodeKeys {
    let (scale, rotation, translation) = m.as_mat4().to_scale_rotation_translation();
    NodeKeys {
        translation,
        rotation,
        scale,
        ..NodeKeys::default()
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

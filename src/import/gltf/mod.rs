//! glTF 2.0 (`.gltf` with external or data-URI buffers, and `.glb`) through the `gltf` crate.
//!
//! Every triangle primitive of every mesh node of the default scene (or of every scene when none
//! is marked default) is flattened into one mesh with its node's world transform applied. Each
//! primitive keeps its material's diffuse inputs: `baseColorFactor`, `baseColorTexture` (its
//! sampler, `texCoord` set and `KHR_texture_transform`, applied to the UVs here) and `COLOR_0`.

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::mesh::Mode;

mod animation;
mod checks;
mod deform;

use super::material::{self, Filter, Material, Sampler, TextureBinding, Wrap};
use super::{ImportError, RawMesh};
use checks::{
    check_accessor, check_accessor_type, check_data_uri, check_hierarchy, check_sparse_indices,
    FLOAT, FLOAT_OR_NORMALIZED, UNSIGNED,
};
use gltf::accessor::Dimensions;

/// The file's triangles in one mesh, every node placed as it rests (the scene's own
/// transforms applied, no animation played).
pub fn read_gltf(path: &Path) -> Result<RawMesh, ImportError> {
    let mut parts = guarded(path, false)?;
    Ok(parts.parts.swap_remove(0).raw)
}

/// One rigid part of a glTF file: the triangles of a node that some animation keys and of the
/// nodes under it that are not keyed themselves, in that node's frame, and how the node moves
/// under each clip; or the triangles of every node no animation moves, placed as they rest.
pub struct GltfPart {
    pub raw: RawMesh,
    /// `node N` (its name where it has one), or `static` for the part that does not move.
    pub name: String,
    /// Per clip, the chain of keyed nodes that places it; empty for the part that does not move.
    pub motion: Vec<crate::keyframes::NodeChain>,
    /// Per clip, how its vertices move in its frame where it changes shape (a skinned or
    /// morphed node's mesh, `crate::deform`); empty for a rigid part.
    pub deform: Vec<crate::deform::Deformer>,
}

/// A glTF file's parts and its clips' names.
pub struct GltfParts {
    /// At least one; the static part first where there is one.
    pub parts: Vec<GltfPart>,
    pub clips: Vec<String>,
}

/// The file cut into its rigid parts (one, static, without animations).
pub fn read_gltf_parts(path: &Path) -> Result<GltfParts, ImportError> {
    guarded(path, true)
}

fn guarded(path: &Path, split: bool) -> Result<GltfParts, ImportError> {
    // The gltf crate indexes arrays with values from the file in places (its validator
    // included) and panics on a hostile one; found by fuzzing (fuzz/regressions/gltf, glb).
    super::guard::catch_panics(|| read_document(path, split)).unwrap_or_else(|panic| {
        Err(ImportError::Gltf {
            path: path.to_path_buf(),
            message: format!("the file is damaged (the glTF reader failed: {panic})"),
        })
    })
}

fn read_document(path: &Path, split: bool) -> Result<GltfParts, ImportError> {
    let err = |message: String| ImportError::Gltf {
        path: path.to_path_buf(),
        message,
    };
    let bytes = crate::input::read(path, crate::input::MAX_BINARY_BYTES).map_err(|error| {
        ImportError::Read {
            path: path.to_path_buf(),
            error,
        }
    })?;
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice(&bytes).map_err(|e| err(e.to_string()))?;
    drop(bytes);
    let parents = check_hierarchy(&document).map_err(err)?;
    let base = path.parent().unwrap_or(Path::new("."));
    // The crate's error for a missing buffer file does not name it.
    for buffer in document.buffers() {
        if let gltf::buffer::Source::Uri(uri) = buffer.source() {
            let file = base.join(percent_decode(uri));
            if !uri.starts_with("data:") && !file.is_file() {
                let what = match crate::input::not_a_file(&file) {
                    Some(kind) => format!("is {kind}, not a file"),
                    None => "not found".to_string(),
                };
                return Err(err(format!(
                    "buffer {} \"{uri}\": {} {what}; expected the buffer file the glTF names",
                    buffer.index(),
                    file.display()
                )));
            }
            if let Some(data) = uri.strip_prefix("data:") {
                check_data_uri(data)
                    .map_err(|m| err(format!("buffer {}: its data URI {m}", buffer.index())))?;
            }
        }
    }
    let buffers =
        gltf::import_buffers(&document, Some(base), blob).map_err(|e| err(e.to_string()))?;

    let mut template = RawMesh {
        source_files: vec![path.to_path_buf()],
        ..Default::default()
    };
    template
        .source_files
        .extend(external_files(&document, base));
    let materials = read_materials(&document, &buffers, base, &mut template).map_err(err)?;
    let clips = if split {
        animation::Clips::read(&document, &buffers, &mut template.warnings).map_err(err)?
    } else {
        animation::Clips::default()
    };
    // The part that does not move first; then one a keyed node, in the order met.
    let mut parts: Vec<(GltfPart, Vec<usize>)> = vec![(
        GltfPart {
            raw: template.with_materials_of(),
            name: "static".into(),
            motion: Vec::new(),
            deform: Vec::new(),
        },
        Vec::new(),
    )];
    parts[0].0.raw.warnings = std::mem::take(&mut template.warnings);

    let roots: Vec<gltf::Node> = match document.default_scene() {
        Some(scene) => scene.nodes().collect(),
        None => document.scenes().flat_map(|s| s.nodes()).collect(),
    };
    // (node, its parent's frame in its part's, its part, the path of nodes down to it).
    let mut stack: Vec<(gltf::Node, Mat4, usize, Vec<usize>)> = roots
        .into_iter()
        .map(|n| (n, Mat4::IDENTITY, 0, Vec::new()))
        .collect();
    let mut visited = 0usize;
    while let Some((node, parent, part, mut path)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(err("more than 1,000,000 nodes in the scene".to_string()));
        }
        path.push(node.index());
        // A keyed node starts a part of its own, in its own frame (its transform is the
        // chain's).
        let (part, world) = if clips.keyed.contains(&node.index()) {
            let name = match node.name() {
                Some(n) => format!("node {} \"{n}\"", node.index()),
                None => format!("node {}", node.index()),
            };
            let motion = clips.chains(&document, &path);
            parts.push((
                GltfPart {
                    raw: template.with_materials_of(),
                    name,
                    motion,
                    deform: Vec::new(),
                },
                path.clone(),
            ));
            (parts.len() - 1, Mat4::IDENTITY)
        } else {
            let local = Mat4::from_cols_array_2d(&node.transform().matrix());
            (part, parent * local)
        };
        if split && deform::deforms(&node, &clips) {
            // A morphed node moves with the part it is in; a skinned one is placed by its
            // joints alone (§3.7.3.3: the skinned node's own transform is ignored), so its
            // vertices stay in the file's frame.
            let (motion, frame) = match node.skin() {
                Some(_) => (Vec::new(), Mat4::IDENTITY),
                None => (parts[part].0.motion.clone(), world),
            };
            let mut raw = template.with_materials_of();
            let file = deform::File {
                document: &document,
                buffers: &buffers,
                clips: &clips,
                parents: &parents,
            };
            let deform = deforming_mesh(&mut raw, &node, &file, &materials, frame)
                .map_err(|m| err(format!("node {}: {m}", node.index())))?;
            let how = if node.skin().is_some() {
                "skinned"
            } else {
                "morphed"
            };
            let name = match node.name() {
                Some(n) => format!("node {} \"{n}\" ({how})", node.index()),
                None => format!("node {} ({how})", node.index()),
            };
            parts.push((
                GltfPart {
                    raw,
                    name,
                    motion,
                    deform,
                },
                path.clone(),
            ));
        } else if let Some(mesh) = node.mesh() {
            for primitive in mesh.primitives() {
                let raw = &mut parts[part].0.raw;
                append_primitive(raw, &buffers, &materials, &node, &primitive, world).map_err(
                    |m| err(format!("node {} mesh {}: {m}", node.index(), mesh.index())),
                )?;
            }
        }
        stack.extend(node.children().map(|c| (c, world, part, path.clone())));
    }
    let names = clips.names();
    let mut parts: Vec<GltfPart> = parts.into_iter().map(|(p, _)| p).collect();
    for p in &mut parts {
        // The glTF specification: "When normals are not specified, client implementations
        // MUST calculate flat normals."
        // A deforming part keeps its vertices as the file has them (its normals are computed
        // again each frame, smooth: flat ones would split the vertices its shape moves).
        if p.raw.normals_incomplete && p.deform.is_empty() {
            p.raw.crease_deg = Some(0.0);
        }
    }
    // Parts without triangles (a keyed node with no mesh under it, a file whose every node
    // moves) are dropped; the first's remarks go to the first kept.
    if parts.len() > 1 {
        let warnings = std::mem::take(&mut parts[0].raw.warnings);
        parts.retain(|p| !p.raw.indices.is_empty());
        match parts.first_mut() {
            Some(first) => first.raw.warnings.splice(0..0, warnings).for_each(drop),
            None => {
                return Err(err(
                    "no triangles in the scene's nodes (nothing to render)".to_string()
                ))
            }
        }
    }
    Ok(GltfParts {
        parts,
        clips: names,
    })
}

/// Appends a deforming node's primitives to `raw` through `frame`, and returns how they move
/// per clip; where nothing is keyed (a skin or weights that only pose the mesh) the mesh is
/// posed once here and returned rigid (no deformers).
fn deforming_mesh(
    raw: &mut RawMesh,
    node: &gltf::Node,
    file: &deform::File,
    materials: &[MaterialUse],
    frame: Mat4,
) -> Result<Vec<crate::deform::Deformer>, String> {
    let mesh = node.mesh().ok_or("has no mesh")?;
    let mut shape = deform::ShapeReader::new(node)?;
    for primitive in mesh.primitives() {
        let before = raw.positions.len();
        append_primitive(raw, file.buffers, materials, node, &primitive, frame)
            .map_err(|m| format!("mesh {}: {m}", mesh.index()))?;
        let count = raw.positions.len() - before;
        if count > 0 {
            shape
                .read(&primitive, file.buffers, frame, count)
                .map_err(|m| {
                    format!("mesh {} primitive {}: {m}", mesh.index(), primitive.index())
                })?;
        }
    }
    let normals = if raw.normals_incomplete {
        Vec::new()
    } else {
        raw.normals.clone()
    };
    let deformers = shape.finish(node, file, raw.positions.clone(), normals)?;
    if deformers.iter().all(|d| d.span().is_none()) {
        let pose = deformers[0].pose(0.0);
        raw.positions = pose.positions;
        if let Some(n) = pose.normals {
            raw.normals = n;
        }
        return Ok(Vec::new());
    }
    Ok(deformers)
}

fn append_primitive(
    raw: &mut RawMesh,
    buffers: &[gltf::buffer::Data],
    materials: &[MaterialUse],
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
    check_accessor_type(&position_accessor, "POSITION", &[Dimensions::Vec3], FLOAT)?;
    if let Some(a) = primitive.get(&gltf::Semantic::Normals) {
        check_accessor(&a, buffers, "NORMAL")?;
        check_accessor_type(&a, "NORMAL", &[Dimensions::Vec3], FLOAT)?;
    }
    if let Some(a) = primitive.indices() {
        check_accessor(&a, buffers, "indices")?;
        check_accessor_type(&a, "indices", &[Dimensions::Scalar], UNSIGNED)?;
    }
    for (semantic, accessor) in primitive.attributes() {
        match semantic {
            gltf::Semantic::TexCoords(_) => check_accessor_type(
                &accessor,
                "TEXCOORD",
                &[Dimensions::Vec2],
                FLOAT_OR_NORMALIZED,
            )?,
            gltf::Semantic::Colors(_) => check_accessor_type(
                &accessor,
                "COLOR",
                &[Dimensions::Vec3, Dimensions::Vec4],
                FLOAT_OR_NORMALIZED,
            )?,
            _ => {}
        }
        check_sparse_indices(&accessor, buffers)?;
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
    // The glTF default material (no `material`) is the mesh default: the last entry.
    let use_ = match primitive.material().index() {
        Some(i) => &materials[i],
        None => materials.last().ok_or("no default material")?,
    };
    if let Some(set) = use_.tex_coord {
        match reader.read_tex_coords(set) {
            Some(uvs) => {
                let m = use_.uv_transform;
                raw.push_uvs(
                    base as usize,
                    uvs.into_f32()
                        .map(|t| (m * Vec2::from(t).extend(1.0)).truncate()),
                );
            }
            None => raw.warnings.push(format!(
                "node {}: material {} is textured but the primitive has no TEXCOORD_{set}: \
                 its texture is sampled at (0, 0)",
                node.index(),
                use_.index
            )),
        }
    }
    if let Some(colors) = reader.read_colors(0) {
        raw.push_colors(base as usize, colors.into_rgb_f32().map(Vec3::from));
    }
    let first_triangle = raw.indices.len() / 3;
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
    raw.assign_material(first_triangle, use_.index as u32);
    Ok(())
}

/// A glTF material as its primitives use it: its index in [`RawMesh::materials`], and the UV
/// set and transform its base-colour texture reads (`None`: untextured).
struct MaterialUse {
    index: usize,
    tex_coord: Option<u32>,
    /// `KHR_texture_transform` as a 3×3 matrix on `(u, v, 1)`.
    uv_transform: Mat3,
}

/// Every material of the document, in order, then the default one (for primitives without a
/// material); decodes each base-colour image once.
fn read_materials(
    document: &gltf::Document,
    buffers: &[gltf::buffer::Data],
    base: &Path,
    raw: &mut RawMesh,
) -> Result<Vec<MaterialUse>, String> {
    let mut textures: Vec<Option<Option<usize>>> = vec![None; document.images().len()];
    let mut uses = Vec::new();
    for m in document.materials() {
        let index = raw.materials.len();
        let name = match m.name() {
            Some(n) => format!("material {index} \"{n}\""),
            None => format!("material {index}"),
        };
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        let mut material = Material {
            name,
            base_color: Vec3::new(r, g, b),
            texture: None,
        };
        raw.material_report.use_input("baseColorFactor");
        let mut tex_coord = None;
        let mut uv_transform = Mat3::IDENTITY;
        if let Some(info) = pbr.base_color_texture() {
            let image = info.texture().source();
            let slot = textures.get_mut(image.index()).ok_or_else(|| {
                format!("texture {} names a missing image", info.texture().index())
            })?;
            let decoded = match slot {
                Some(t) => *t,
                None => {
                    let t = read_image(&image, buffers, base, raw);
                    *slot = Some(t);
                    t
                }
            };
            match decoded {
                Some(texture) => {
                    raw.material_report.use_input("baseColorTexture");
                    material.texture = Some(TextureBinding {
                        texture,
                        sampler: sampler(&info.texture().sampler()),
                    });
                    tex_coord = Some(info.tex_coord());
                    if let Some(t) = info.texture_transform() {
                        raw.material_report.use_input("KHR_texture_transform");
                        tex_coord = Some(t.tex_coord().unwrap_or(info.tex_coord()));
                        uv_transform = texture_transform(t.offset(), t.rotation(), t.scale());
                    }
                }
                // Unreadable: said once by read_image; the surface is the default grey.
                None => material.base_color = material::DEFAULT_ALBEDO,
            }
        }
        if pbr.metallic_factor() > 0.0 || pbr.metallic_roughness_texture().is_some() {
            raw.material_report.ignore("metallic/roughness");
        }
        if m.normal_texture().is_some() {
            raw.material_report.ignore("normalTexture");
        }
        if m.occlusion_texture().is_some() {
            raw.material_report.ignore("occlusionTexture");
        }
        if m.emissive_factor() != [0.0; 3] || m.emissive_texture().is_some() {
            raw.material_report.ignore("emissive");
        }
        if m.alpha_mode() != gltf::material::AlphaMode::Opaque {
            raw.material_report
                .ignore("alphaMode (surfaces are opaque)");
        }
        raw.materials.push(material);
        uses.push(MaterialUse {
            index,
            tex_coord,
            uv_transform,
        });
    }
    raw.materials.push(Material::default_grey());
    uses.push(MaterialUse {
        index: raw.materials.len() - 1,
        tex_coord: None,
        uv_transform: Mat3::IDENTITY,
    });
    if document.meshes().any(|mesh| {
        mesh.primitives()
            .any(|p| p.get(&gltf::Semantic::Colors(0)).is_some())
    }) {
        raw.material_report.use_input("COLOR_0");
    }
    Ok(uses)
}

/// `KHR_texture_transform`'s `T · R · S` (the rotation turns the UVs counter-clockwise).
fn texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Mat3 {
    let (s, c) = rotation.sin_cos();
    let t = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(offset[0], offset[1], 1.0));
    // Column-major: the spec's rows (c, s, 0) and (−s, c, 0).
    let r = Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
    t * r * Mat3::from_diagonal(Vec3::new(scale[0], scale[1], 1.0))
}

fn sampler(s: &gltf::texture::Sampler) -> Sampler {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    };
    let default = Sampler::default();
    let (minify, mipmaps) = match s.min_filter() {
        None => (default.minify, default.mipmaps),
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
    };
    Sampler {
        wrap: [wrap(s.wrap_s()), wrap(s.wrap_t())],
        magnify: match s.mag_filter() {
            Some(MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Linear,
        },
        minify,
        mipmaps,
    }
}

/// Decodes image `image` into `raw.textures`: its index, or `None` (with a warning) when it
/// cannot be read; a missing file is recorded in `raw.missing_files` instead
/// ([`RawMesh::texture_file`]).
fn read_image(
    image: &gltf::Image,
    buffers: &[gltf::buffer::Data],
    base: &Path,
    raw: &mut RawMesh,
) -> Option<usize> {
    let what = format!("image {}", image.index());
    let decoded = match image.source() {
        gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
            gltf::image::Data::from_source(image.source(), Some(base), buffers)
                .map_err(|e| e.to_string())
                .and_then(|d| from_gltf_pixels(what.clone(), d))
        }
        gltf::image::Source::Uri { uri, .. } => {
            return raw.texture_file(&what, uri, base.join(percent_decode(uri)));
        }
        gltf::image::Source::View { view, .. } => {
            let data = buffers
                .get(view.buffer().index())
                .map_or(&[][..], |d| &d.0[..]);
            match data.get(view.offset()..view.offset().saturating_add(view.length())) {
                Some(bytes) => material::decode_texture(what.clone(), bytes),
                None => Err(format!(
                    "bufferView {} lies outside its buffer",
                    view.index()
                )),
            }
        }
    };
    raw.add_texture(&what, decoded)
}

/// The gltf crate's decoded pixels (data URIs) as sRGB RGBA8.
fn from_gltf_pixels(name: String, d: gltf::image::Data) -> Result<material::Texture, String> {
    use gltf::image::Format;
    material::check_size(d.width, d.height)?;
    let p = &d.pixels;
    let wide = |i: usize| (u16::from_ne_bytes([p[i], p[i + 1]]) >> 8) as u8;
    let float = |i: usize| {
        material::linear_to_srgb(f32::from_ne_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]]))
    };
    let n = d.width as usize * d.height as usize;
    let texels: Vec<[u8; 4]> = match d.format {
        Format::R8 => p.iter().take(n).map(|&g| [g, g, g, 255]).collect(),
        Format::R8G8 => p
            .chunks_exact(2)
            .map(|c| [c[0], c[0], c[0], c[1]])
            .collect(),
        Format::R8G8B8 => p.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect(),
        Format::R8G8B8A8 => p
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect(),
        Format::R16 => (0..n)
            .map(|i| [wide(2 * i); 3])
            .map(|[r, g, b]| [r, g, b, 255])
            .collect(),
        Format::R16G16 => (0..n)
            .map(|i| {
                let g = wide(4 * i);
                [g, g, g, wide(4 * i + 2)]
            })
            .collect(),
        Format::R16G16B16 => (0..n)
            .map(|i| [wide(6 * i), wide(6 * i + 2), wide(6 * i + 4), 255])
            .collect(),
        Format::R16G16B16A16 => (0..n)
            .map(|i| {
                [
                    wide(8 * i),
                    wide(8 * i + 2),
                    wide(8 * i + 4),
                    wide(8 * i + 6),
                ]
            })
            .collect(),
        Format::R32G32B32FLOAT => (0..n)
            .map(|i| [float(12 * i), float(12 * i + 4), float(12 * i + 8), 255])
            .collect(),
        Format::R32G32B32A32FLOAT => (0..n)
            .map(|i| [float(16 * i), float(16 * i + 4), float(16 * i + 8), 255])
            .collect(),
    };
    if texels.len() != n {
        return Err("the decoded image is shorter than its size".into());
    }
    Ok(material::Texture::from_srgb8(
        name, d.width, d.height, texels,
    ))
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

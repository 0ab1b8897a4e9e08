//! Importers: files on disk to plain CPU data ([`Mesh`], [`LatLongMap`]). No GPU types here.
//!
//! One file per format; [`read_mesh`] picks the reader by extension and validates the result.

mod creases;
mod envmap;
mod gltf;
mod guard;
pub mod material;
mod mesh;
mod normals;
mod obj;
mod refine;
mod usd;

use std::path::{Path, PathBuf};

pub(crate) use creases::face_normal;
pub use creases::CREASE_ANGLE_DEG;
pub use envmap::{
    direction_to_latlong, latlong_to_direction, read_envmap, read_hdr_image, LatLongMap,
    TexelRepairs,
};
pub use material::{Material, Texture};
pub use mesh::{bounds_of, smooth_normals, Mesh, MeshStats, RawMesh, MAX_COORDINATE};
pub use refine::MAX_REFINED_VERTICES;

#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{path}: cannot read: {error}", path = path.display())]
    Read {
        path: PathBuf,
        // Not a `source`: the message already says it, and a chain would say it twice.
        error: std::io::Error,
    },
    #[error("{path}: unsupported file type '.{extension}' (expected {expected})", path = path.display())]
    UnsupportedFormat {
        path: PathBuf,
        extension: String,
        expected: &'static str,
    },
    #[error("{path}: glTF: {message}", path = path.display())]
    Gltf { path: PathBuf, message: String },
    #[error("{path}: OBJ: {message}", path = path.display())]
    Obj { path: PathBuf, message: String },
    /// A USD stage that cannot be read; `prim` is the prim's path, empty for the stage itself.
    #[error("{path}: USD{}{prim}: {message}", if prim.is_empty() { "" } else { ": " }, path = path.display())]
    Usd {
        path: PathBuf,
        prim: String,
        message: String,
    },
    /// Files the mesh names (its textures) that do not exist: `(as written, resolved)`.
    #[error("{path}: {n} missing file{s} the mesh names:{list}", path = path.display(),
            n = files.len(), s = if files.len() == 1 { "" } else { "s" },
            list = files.iter().map(|(w, r)| format!("\n  \"{w}\" (resolved to {})", r.display())).collect::<String>())]
    MissingFiles {
        path: PathBuf,
        files: Vec<(String, PathBuf)>,
    },
    #[error("{path}: bad mesh: {problem}", path = path.display())]
    InvalidMesh { path: PathBuf, problem: String },
    /// An environment map or HDR image that cannot be used; `kind` says which it was read as.
    #[error("{path}: {kind} {message}", path = path.display())]
    EnvMap {
        path: PathBuf,
        kind: &'static str,
        message: String,
    },
}

/// One rigid part of a mesh file, as [`read_mesh_parts`] cuts it.
pub struct MeshPart {
    pub mesh: Mesh,
    /// What the file calls it (`node 3 "wheel"`; `static` for what does not move).
    pub name: String,
    /// Per clip of the file, how the part moves (its frame in the file's); empty for a part
    /// that does not move.
    pub motion: Vec<std::sync::Arc<crate::keyframes::NodeChain>>,
    /// Per clip, how its vertices move in its frame where it changes shape (a glTF skin or
    /// morph targets); empty for a rigid part. Its deformers' shapes have the mesh's vertices.
    pub deform: Vec<std::sync::Arc<crate::deform::Deformer>>,
}

/// A mesh file cut into the parts that move relative to one another, and its clips' names.
pub struct MeshParts {
    /// At least one. A file without animations is one part that does not move, the mesh
    /// [`read_mesh`] reads.
    pub parts: Vec<MeshPart>,
    pub clips: Vec<String>,
}

/// Reads a mesh file as its rigid parts: a glTF file's nodes that its animations key become
/// parts of their own (FIV's occluders are rigid, so each moves with its own grid); other
/// formats, and glTF files without animations, are one part.
pub fn read_mesh_parts(path: &Path) -> Result<MeshParts, ImportError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if matches!(ext.as_str(), "usd" | "usda" | "usdc" | "usdz") {
        std::fs::metadata(path).map_err(|error| ImportError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        let read = usd::read_usd_parts(path)?;
        let moves = read.len() > 1 || !read[0].chain.is_empty();
        let parts = (read.into_iter())
            .map(|p| {
                let motion = if p.chain.is_empty() {
                    Vec::new()
                } else {
                    vec![std::sync::Arc::new(crate::keyframes::NodeChain {
                        nodes: p.chain,
                        extend: crate::keyframes::Extend::Hold,
                    })]
                };
                Ok(MeshPart {
                    mesh: Mesh::new(path, p.raw)?,
                    name: p.name,
                    motion,
                    deform: Vec::new(),
                })
            })
            .collect::<Result<Vec<_>, ImportError>>()?;
        return Ok(MeshParts {
            parts,
            // A stage has one timeline: its time samples are its one clip.
            clips: if moves {
                vec!["timeSamples".into()]
            } else {
                Vec::new()
            },
        });
    }
    if !matches!(ext.as_str(), "gltf" | "glb") {
        return Ok(MeshParts {
            parts: vec![MeshPart {
                mesh: read_mesh(path)?,
                name: "static".into(),
                motion: Vec::new(),
                deform: Vec::new(),
            }],
            clips: Vec::new(),
        });
    }
    std::fs::metadata(path).map_err(|error| ImportError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let read = gltf::read_gltf_parts(path)?;
    let parts = (read.parts.into_iter())
        .map(|p| {
            let mesh = Mesh::new(path, p.raw)?;
            let deform: Vec<_> = p.deform.into_iter().map(std::sync::Arc::new).collect();
            // Mesh::new keeps a reader's vertices where it computes no creases, which a
            // deforming part never asks for: its shape is vertex for vertex the mesh's.
            if let Some(d) = deform
                .iter()
                .find(|d| d.shape.positions.len() != mesh.positions.len())
            {
                return Err(ImportError::InvalidMesh {
                    path: path.to_path_buf(),
                    problem: format!(
                        "part {}: its shape has {} vertices and its mesh {}",
                        p.name,
                        d.shape.positions.len(),
                        mesh.positions.len()
                    ),
                });
            }
            Ok(MeshPart {
                mesh,
                name: p.name,
                motion: p.motion.into_iter().map(std::sync::Arc::new).collect(),
                deform,
            })
        })
        .collect::<Result<Vec<_>, ImportError>>()?;
    Ok(MeshParts {
        parts,
        clips: read.clips,
    })
}

/// Reads and validates a mesh file (`.gltf`, `.glb`, `.obj`, `.usd`, `.usda`, `.usdc`, `.usdz`).
pub fn read_mesh(path: &Path) -> Result<Mesh, ImportError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    // Fail on an unreadable file the same way for every format, before a reader words it its own way.
    std::fs::metadata(path).map_err(|error| ImportError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let raw = match ext.as_str() {
        "gltf" | "glb" => gltf::read_gltf(path)?,
        "obj" => obj::read_obj(path)?,
        "usd" | "usda" | "usdc" | "usdz" => usd::read_usd(path)?,
        _ => {
            return Err(ImportError::UnsupportedFormat {
                path: path.to_path_buf(),
                extension: ext,
                expected: "a mesh: .gltf, .glb, .obj, .usd, .usda, .usdc or .usdz",
            })
        }
    };
    Mesh::new(path, raw)
}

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
pub use mesh::{smooth_normals, Mesh, MeshStats, RawMesh, MAX_COORDINATE};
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

//! Scene files: the RON schema, strict parsing with located errors, and path resolution.
//! Knows nothing of meshes' contents or of the GPU.

mod parse;
mod resolve;
mod schema;

use std::path::{Path, PathBuf};

pub use parse::parse_scene;
pub use resolve::{resolve_scene, ObjectInstance, ResolvedScene};
pub use schema::*;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read scene file: {source}", path = path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}:{col}: {message}", path = path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        col: usize,
        message: String,
    },
    #[error("{path}: {n} missing file{s}:{list}", path = path.display(), n = files.len(),
            s = if files.len() == 1 { "" } else { "s" },
            list = files.iter().map(|f| format!("\n  {f}")).collect::<String>())]
    MissingFiles {
        path: PathBuf,
        files: Vec<MissingFile>,
    },
}

/// A referenced file that does not exist, with where the scene names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingFile {
    /// Field path, e.g. `objects[2].mesh`.
    pub field: String,
    /// The path as written in the scene.
    pub written: String,
    /// The path it resolved to (relative paths resolve against the scene file's folder).
    pub resolved: PathBuf,
    pub line: usize,
    pub col: usize,
}

impl std::fmt::Display for MissingFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {}:{}: {} = \"{}\" (resolved to {})",
            self.line,
            self.col,
            self.field,
            self.written,
            self.resolved.display()
        )
    }
}

/// Reads, parses and resolves a scene file.
pub fn load_scene(path: &Path) -> Result<ResolvedScene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let desc = parse_scene(path, &text)?;
    resolve_scene(path, &text, desc)
}

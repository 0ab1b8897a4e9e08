//! Scene files: the RON schema, strict parsing with located errors, and path resolution.
//! Knows nothing of meshes' contents or of the GPU.

pub mod animation;
mod fields;
mod grid_size;
mod parse;
mod resolve;
mod schema;

use std::path::{Path, PathBuf};

pub use fields::{
    arg, DEFAULT_CUBE_SIZE, L_WHITE_RANGE, MAX_IMAGE_SIZE, MAX_INTENSITY, MAX_LIGHTS,
};
pub use grid_size::{GridChoice, GridSize};
pub use parse::parse_scene;
pub use resolve::{resolve_scene, ObjectInstance, ResolvedScene};
pub use schema::*;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read scene file: {error}", path = path.display())]
    Read {
        path: PathBuf,
        // Not a `source`: the message already says it, and a chain would say it twice.
        error: std::io::Error,
    },
    #[error("{path}:{line}:{col}: {message}", path = path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        col: usize,
        message: String,
    },
    /// An object that parses but cannot be placed (found once its mesh is read).
    #[error("{path}: {object}: {message}", path = path.display())]
    Object {
        path: PathBuf,
        object: String,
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
    /// What is there instead when the path exists but is no regular file ("a folder").
    pub instead: Option<&'static str>,
}

impl std::fmt::Display for MissingFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {}:{}: {} = \"{}\" (resolved to {}",
            self.line,
            self.col,
            self.field,
            self.written,
            self.resolved.display()
        )?;
        match self.instead {
            Some(kind) => write!(f, ", which is {kind}, not a file)"),
            None => write!(f, ")"),
        }
    }
}

/// Reads, parses and resolves a scene file.
/// The scene file's text: UTF-8, a leading byte-order mark (which some editors write) skipped.
fn scene_text<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a str, SceneError> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let good = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
        let line = good.matches('\n').count() + 1;
        let col = good.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        SceneError::Parse {
            path: path.to_path_buf(),
            line,
            col,
            message: format!(
                "byte {at} (0x{:02x}) is not valid UTF-8; expected a UTF-8 text file \
                 (re-save it as UTF-8)",
                bytes[at]
            ),
        }
    })
}

pub fn load_scene(path: &Path) -> Result<ResolvedScene, SceneError> {
    let bytes = crate::input::read(path, crate::input::MAX_TEXT_BYTES).map_err(|error| {
        SceneError::Read {
            path: path.to_path_buf(),
            error,
        }
    })?;
    let text = scene_text(path, &bytes)?;
    let desc = parse_scene(path, text)?;
    resolve_scene(path, text, desc)
}

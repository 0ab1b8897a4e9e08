//! The fingerprint of the code that bakes cached assets, part of every cache key, so a change to
//! a baker rebakes what it made instead of silently reusing old output (no version to forget to
//! bump). Shared by `build.rs`, which computes it at build time, and `tests/cache.rs`, which
//! checks that the built fingerprint is the one of the sources it was built from.

use std::path::{Path, PathBuf};

/// What a bake's output depends on besides its recorded inputs and settings: the bakers, the
/// environment products, import (a mesh's triangles), the lookups `Auto` grids are chosen with,
/// ray casting, and every dependency's version (`Cargo.lock`). Paths relative to the package.
pub const BAKER_SOURCES: [&str; 10] = [
    "src/approx.rs",
    "src/bake",
    "src/env",
    "src/assets",
    "src/import",
    "src/shading",
    "src/raycast",
    "src/render/camera.rs",
    "vendor/openusd/src",
    "Cargo.lock",
];

fn files_under(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
            .map(|rd| rd.flatten().map(|e| e.path()).collect())
            .unwrap_or_default();
        entries.sort();
        for e in entries {
            files_under(&e, out);
        }
    } else if path.is_file() {
        out.push(path.to_path_buf());
    }
}

/// blake3 over every source file's path (relative to `root`, with `/`) and bytes, in sorted
/// order; the first 16 hex digits.
pub fn baker_code(root: &Path) -> String {
    let mut files = Vec::new();
    for source in BAKER_SOURCES {
        files_under(&root.join(source), &mut files);
    }
    let mut hasher = blake3::Hasher::new();
    for file in &files {
        let rel = file.strip_prefix(root).unwrap_or(file);
        let name = rel.to_string_lossy().replace('\\', "/");
        let bytes = std::fs::read(file).unwrap_or_default();
        hasher.update(&(name.len() as u64).to_le_bytes());
        hasher.update(name.as_bytes());
        hasher.update(&(bytes.len() as u64).to_le_bytes());
        hasher.update(&bytes);
    }
    hasher.finalize().to_hex()[..16].to_string()
}

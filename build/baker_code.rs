//! The fingerprint of the code that bakes cached assets, part of every cache key, so a change to
//! a baker rebakes what it made instead of silently reusing old output (no version to forget to
//! bump). Shared by `build.rs`, which computes it at build time, and `tests/cache.rs`, which
//! checks that the built fingerprint is the one of the sources it was built from.

use std::path::{Path, PathBuf};

/// What a bake's output depends on besides its recorded inputs and settings, paths relative to
/// the package: the bakers and the environment products; the choosing of `Auto` grids (the
/// asset plan, and the lookups and occlusion it measures candidates with); ray casting; the
/// map as read (`envmap`, through `input`) and the mesh type the bakers read (a mesh's content
/// is an input by its geometry hash, so the mesh readers are not here); and every dependency's
/// version (`Cargo.lock`). Not here, because a bake's bytes never depend on them: run-time
/// shading (`shading::light_shadow`, `shadow_fit`, `material`), the renderers, tone mapping,
/// the scene reader (the settings a bake depends on are written into its recipe) and the
/// rest of [`NOT_BAKED`]. `tests/cache.rs` checks that every module these files use is here
/// or in [`NOT_BAKED`].
pub const BAKER_SOURCES: [&str; 19] = [
    "src/approx.rs",
    "src/caps.rs",
    "src/hdr.rs",
    "src/input.rs",
    "src/bake",
    "src/env",
    "src/assets",
    "src/raycast",
    "src/import/mod.rs",
    "src/import/mesh.rs",
    "src/import/creases.rs",
    "src/import/envmap.rs",
    "src/import/guard.rs",
    "src/shading/mod.rs",
    "src/shading/occlusion.rs",
    "src/shading/overlap.rs",
    "src/shading/grid_lookup.rs",
    "src/shading/support.rs",
    "Cargo.lock",
];

/// Modules the bakers' code uses that shape no baked byte, and why.
#[allow(dead_code)] // read by tests/cache.rs; build.rs needs only the sources
pub const NOT_BAKED: [(&str, &str); 9] = [
    (
        "src/scene",
        "the settings a bake depends on (grid, storage, shape, orientation, the map's \
         placement) are written into its recipe",
    ),
    (
        "src/cache",
        "the key and the entry format: a change there changes keys by itself",
    ),
    (
        "src/render/camera.rs",
        "what the camera sees decides whether a self-shadow set is baked, not what it holds",
    ),
    (
        "src/deform.rs",
        "posed shapes bound the receivers: whether a grid is baked, not what it holds",
    ),
    ("src/keyframes.rs", "poses, as for src/deform.rs"),
    (
        "src/memory.rs",
        "how much may be allocated: a bake runs or fails, its bytes the same",
    ),
    ("src/import/material.rs", "surface colour: no bake reads it"),
    (
        "src/import/normals.rs",
        "the normals a reader computes enter a bake by the mesh's geometry hash",
    ),
    (
        "src/import/refine.rs",
        "refinement happens before the mesh is hashed",
    ),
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

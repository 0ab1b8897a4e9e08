//! What each fuzz target does with its input, shared by `cargo fuzz` (`fuzz/fuzz_targets/`) and
//! the bounded smoke run of the test suite (`tests/fuzz_smoke.rs`): write the bytes to a file of
//! the target's type and read it the way `fiv` does. An error is a pass; a panic, an abort, a
//! hang or an allocation past the limit is a finding.

use std::path::PathBuf;

/// A scratch file of this process and thread (the readers take paths, as `fiv` does).
fn scratch(ext: &str, data: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fiv-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let thread = format!("{:?}", std::thread::current().id());
    let name: String = thread.chars().filter(char::is_ascii_alphanumeric).collect();
    let path = dir.join(format!("input-{name}.{ext}"));
    std::fs::write(&path, data).expect("scratch file");
    path
}

/// The file types there are targets for, by target name.
pub const TARGETS: [&str; 9] = [
    "scene", "obj", "gltf", "glb", "usda", "usdc", "usdz", "hdr", "exr",
];

/// Runs target `name` on `data`.
pub fn run(name: &str, data: &[u8]) {
    match name {
        // The scene file as `fiv` loads it: bytes → text (BOM, UTF-8) → RON → resolved paths.
        "scene" => {
            let _ = fiv::scene::load_scene(&scratch("ron", data));
        }
        "hdr" | "exr" => {
            let _ = fiv::import::read_envmap(&scratch(name, data));
        }
        mesh => {
            let _ = fiv::import::read_mesh(&scratch(mesh, data));
        }
    }
}

/// The largest seed file used.
pub const MAX_SEED_BYTES: u64 = 64 * 1024;

/// The seed files of target `name`, from `fuzz/seeds.txt` (globs: `*` within a file name only).
pub fn seed_files(repo: &std::path::Path, name: &str) -> Vec<PathBuf> {
    let list = std::fs::read_to_string(repo.join("fuzz/seeds.txt")).expect("fuzz/seeds.txt");
    let mut out = Vec::new();
    for line in list.lines().filter(|l| !l.starts_with('#')) {
        let Some((target, pattern)) = line.split_once(' ') else {
            continue;
        };
        if target != name {
            continue;
        }
        let pattern = repo.join(pattern.trim());
        let (dir, file) = (pattern.parent().unwrap(), pattern.file_name().unwrap());
        let file = file.to_string_lossy();
        let (prefix, suffix) = file.split_once('*').unwrap_or((&file, ""));
        let exact = !file.contains('*');
        let mut matched: Vec<PathBuf> = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                let n = p.file_name().unwrap().to_string_lossy();
                if exact {
                    n == file
                } else {
                    n.starts_with(prefix) && n.ends_with(suffix)
                }
            })
            .filter(|p| {
                p.metadata()
                    .is_ok_and(|m| m.is_file() && m.len() <= MAX_SEED_BYTES)
            })
            .collect();
        matched.sort();
        out.extend(matched);
    }
    out
}

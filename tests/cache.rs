//! The asset cache: keys follow content, settings and versions (never paths or mtimes); damaged
//! entries are misses that say why and get rebaked; killed or concurrent bakes never leave a
//! valid-looking partial entry; `fiv bake` reuses everything on a second run.

mod common;

#[path = "../build/baker_code.rs"]
mod baker_code;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;
use fiv::assets::{AssetCache, Outcome};
use fiv::cache::{Cache, CacheKey, EntryProblem, MissReason, Recipe};
use fiv::pipeline::{import_scene, PreparedScene};
use fiv::scene::load_scene;

/// A self-contained scene folder (sphere over plane, Venice map) that tests may edit.
fn scene_folder() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    copy_mesh(dir.path(), "sphere.obj");
    copy_mesh(dir.path(), "plane.obj");
    std::fs::create_dir_all(dir.path().join("envmaps")).unwrap();
    std::fs::copy(
        scenes().join("envmaps/venice_sunset_1k.hdr"),
        dir.path().join("envmaps/sky.hdr"),
    )
    .unwrap();
    let scene = write(
        dir.path(),
        "scene.ron",
        &scene_text("meshes/sphere.obj", "32x17x15"),
    );
    (dir, scene)
}

fn scene_text(mesh: &str, grid: &str) -> String {
    format!(
        r#"(version: 1,
            camera: (origin: (0, 1.5, 3), target: (0, 0.4, 0), width: 16, height: 12),
            environment: (path: "envmaps/sky.hdr", cube_size: 8),
            fiv: (grid: "{grid}", bake_only_needed: false),
            objects: [
              (mesh: "{mesh}", scale: 0.5, translation: (0, 0.6, 0)),
              (mesh: "meshes/plane.obj", scale: 2, casts_shadows: false, self_shadows: false),
            ])"#
    )
}

/// The key of each asset the scene needs, in plan order (env products, grid, self-shadow).
/// An OBJ's text with its first vertex pushed 1 % outward: a change to the surface.
fn moved_first_vertex(obj: &[u8]) -> Vec<u8> {
    let text = String::from_utf8(obj.to_vec()).unwrap();
    let mut done = false;
    let lines: Vec<String> = text
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(rest) if !done => {
                done = true;
                let c: Vec<String> = rest
                    .split_whitespace()
                    .map(|x| (x.parse::<f32>().unwrap() * 1.01).to_string())
                    .collect();
                format!("v {}", c.join(" "))
            }
            _ => l.to_string(),
        })
        .collect();
    (lines.join("\n") + "\n").into_bytes()
}

fn keys(assets: &AssetCache, scene: &Path) -> Vec<CacheKey> {
    let imported = import_scene(load_scene(scene).unwrap()).unwrap();
    assets
        .plan(&imported.scene, &imported.meshes)
        .unwrap()
        .jobs()
        .map(|j| j.recipe.key())
        .collect()
}

#[test]
fn keys_follow_content_settings_and_version_not_paths() {
    let (dir, scene) = scene_folder();
    let cache = tempfile::tempdir().unwrap();
    let assets = AssetCache::open(cache.path()).unwrap();
    let base = keys(&assets, &scene);
    assert_eq!(
        base.len(),
        3,
        "env products, the sphere's grid and self-shadow (not the plane's)"
    );

    // Touching a file (new mtime) and renaming it change nothing.
    let sphere = dir.path().join("meshes/sphere.obj");
    let text = std::fs::read(&sphere).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    std::fs::write(&sphere, &text).unwrap();
    let fresh = AssetCache::open(cache.path()).unwrap();
    assert_eq!(keys(&fresh, &scene), base);
    std::fs::rename(&sphere, dir.path().join("meshes/ball.obj")).unwrap();
    write(
        dir.path(),
        "scene.ron",
        &scene_text("meshes/ball.obj", "32x17x15"),
    );
    assert_eq!(keys(&fresh, &scene), base);

    // A different grid changes only the grid.
    write(
        dir.path(),
        "scene.ron",
        &scene_text("meshes/ball.obj", "64x33x15"),
    );
    let k = keys(&fresh, &scene);
    assert_eq!(
        (k[0] == base[0], k[1] == base[1], k[2] == base[2]),
        (true, false, true)
    );

    // A comment added to the mesh file changes no surface: nothing.
    write(
        dir.path(),
        "scene.ron",
        &scene_text("meshes/ball.obj", "32x17x15"),
    );
    let mut commented = text.clone();
    commented.extend_from_slice(b"# edited\n");
    std::fs::write(dir.path().join("meshes/ball.obj"), &commented).unwrap();
    assert_eq!(keys(&AssetCache::open(cache.path()).unwrap(), &scene), base);
    // A moved vertex changes what depends on the mesh, not the env products.
    std::fs::write(
        dir.path().join("meshes/ball.obj"),
        moved_first_vertex(&text),
    )
    .unwrap();
    let k = keys(&AssetCache::open(cache.path()).unwrap(), &scene);
    assert_eq!(
        (k[0] == base[0], k[1] == base[1], k[2] == base[2]),
        (true, false, false)
    );

    // A changed env map changes everything.
    let sky = dir.path().join("envmaps/sky.hdr");
    std::fs::copy(
        scenes().join("envmaps/KernerEnvLatLong.exr"),
        dir.path().join("envmaps/sky.exr"),
    )
    .unwrap();
    std::fs::remove_file(&sky).unwrap();
    let text = scene_text("meshes/ball.obj", "32x17x15").replace("sky.hdr", "sky.exr");
    write(dir.path(), "scene.ron", &text);
    let k = keys(&AssetCache::open(cache.path()).unwrap(), &scene);
    assert!(k.iter().zip(&base).all(|(a, b)| a != b));
}

#[test]
fn recipe_key_covers_baker_version_settings_and_inputs() {
    let r = Recipe {
        baker: "occluder-grid",
        version: 1,
        settings: "grid=32x17x15".into(),
        inputs: vec![("mesh".into(), [7; 32])],
    };
    let bumped = Recipe {
        version: 2,
        ..r.clone()
    };
    let other_settings = Recipe {
        settings: "grid=64x33x30".into(),
        ..r.clone()
    };
    let other_input = Recipe {
        inputs: vec![("mesh".into(), [8; 32])],
        ..r.clone()
    };
    let other_baker = Recipe {
        baker: "self-shadow",
        ..r.clone()
    };
    let keys: std::collections::HashSet<CacheKey> =
        [&r, &bumped, &other_settings, &other_input, &other_baker]
            .iter()
            .map(|x| x.key())
            .collect();
    assert_eq!(keys.len(), 5);
    assert_eq!(r.key(), r.clone().key(), "deterministic");
}

fn bake_with(assets: &AssetCache, scene: &Path) -> Vec<fiv::assets::AssetReport> {
    let imported = import_scene(load_scene(scene).unwrap()).unwrap();
    fiv::pipeline::bake_scene(&imported, assets, &mut Default::default(), &())
        .unwrap()
        .0
}

fn reasons(reports: &[fiv::assets::AssetReport]) -> Vec<String> {
    reports
        .iter()
        .map(|r| match &r.outcome {
            Outcome::Reused => "reused".to_string(),
            Outcome::Baked { reason, .. } => reason.to_string(),
        })
        .collect()
}

#[test]
fn every_bake_says_why_and_damaged_entries_are_rebaked() {
    let (dir, scene) = scene_folder();
    let cache_dir = tempfile::tempdir().unwrap();
    let assets = AssetCache::open(cache_dir.path()).unwrap();
    let first = bake_with(&assets, &scene);
    assert_eq!(reasons(&first), ["missing (never baked)"; 3]);
    assert_eq!(reasons(&bake_with(&assets, &scene)), ["reused"; 3]);

    let grid_entry = assets.cache.entry_path(&first[1].key);
    let original = std::fs::read(&grid_entry).unwrap();
    // A flipped payload byte.
    let mut bad = original.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0xff;
    std::fs::write(&grid_entry, &bad).unwrap();
    assert_eq!(
        reasons(&bake_with(&assets, &scene))[1],
        "corrupt entry (checksum mismatch)"
    );
    // The same payload again (the entry's text header records the new bake's time, so only
    // that line may differ).
    let payload = |bytes: &[u8]| {
        let key = first[1].key;
        fiv::cache::entry::decode(bytes, &key).unwrap().1.to_vec()
    };
    assert_eq!(
        payload(&std::fs::read(&grid_entry).unwrap()),
        payload(&original),
        "rebaked to the same payload"
    );
    // A truncated file.
    std::fs::write(&grid_entry, &original[..original.len() / 2]).unwrap();
    assert!(
        reasons(&bake_with(&assets, &scene))[1].starts_with("corrupt entry (truncated or padded")
    );
    // An entry of another format version.
    let mut old = original.clone();
    old[8..12].copy_from_slice(&0u32.to_le_bytes());
    std::fs::write(&grid_entry, &old).unwrap();
    assert_eq!(
        reasons(&bake_with(&assets, &scene))[1],
        "entry format version 0, this build reads version 1"
    );
    // Not an entry at all.
    std::fs::write(&grid_entry, b"hello").unwrap();
    assert!(reasons(&bake_with(&assets, &scene))[1].starts_with("corrupt entry ("));
    // A deleted entry.
    std::fs::remove_file(&grid_entry).unwrap();
    assert_eq!(
        reasons(&bake_with(&assets, &scene))[1],
        "missing (the entry was removed)"
    );
    // Changed input and changed settings are named.
    std::fs::write(
        dir.path().join("meshes/sphere.obj"),
        moved_first_vertex(&std::fs::read(dir.path().join("meshes/sphere.obj")).unwrap()),
    )
    .unwrap();
    let r = reasons(&bake_with(
        &AssetCache::open(cache_dir.path()).unwrap(),
        &scene,
    ));
    assert_eq!(
        r,
        [
            "reused",
            "input changed: mesh geometry",
            "input changed: mesh geometry"
        ]
    );
    write(
        dir.path(),
        "scene.ron",
        &scene_text("meshes/sphere.obj", "64x33x15"),
    );
    let r = reasons(&bake_with(
        &AssetCache::open(cache_dir.path()).unwrap(),
        &scene,
    ));
    assert_eq!(r[0], "reused");
    assert!(
        r[1].starts_with("settings changed (grid=32x17x15 "),
        "{}",
        r[1]
    );
    assert_eq!(r[2], "reused");
    // Nothing damaged is left.
    assert!(assets
        .cache
        .entries()
        .unwrap()
        .iter()
        .all(|e| e.meta.is_ok()));
}

#[test]
fn a_miss_is_explained_even_for_a_cache_of_foreign_files() {
    let cache_dir = tempfile::tempdir().unwrap();
    let cache = Cache::open(cache_dir.path()).unwrap();
    let r = Recipe {
        baker: "x",
        version: 1,
        settings: String::new(),
        inputs: vec![],
    };
    assert_eq!(cache.get(&r, "id"), Err(MissReason::NeverBaked));
    std::fs::write(cache.entry_path(&r.key()), [0u8; 10]).unwrap();
    assert!(matches!(
        cache.get(&r, "id"),
        Err(MissReason::Unusable(EntryProblem::Corrupt(_)))
    ));
    cache.put(&r, "id", "meta", b"payload").unwrap();
    assert_eq!(cache.get(&r, "id").unwrap(), b"payload");
}

fn fiv_cmd() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fiv"))
}

#[test]
fn second_bake_does_nothing_and_says_so() {
    let (_dir, scene) = scene_folder();
    let cache = tempfile::tempdir().unwrap();
    let run = || {
        fiv_cmd()
            .args(["bake", "-q", "--cache-dir"])
            .arg(cache.path())
            .arg(&scene)
            .output()
            .unwrap()
    };
    let first = run();
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(String::from_utf8_lossy(&first.stdout)
        .starts_with("baked 3 assets, reused 0; 0 of 1 scenes failed"));
    let second = run();
    let out = String::from_utf8_lossy(&second.stdout);
    assert!(
        out.starts_with("nothing to bake: all 3 assets of 1 scene are up to date"),
        "{out}"
    );
    // The same cache through the environment variable.
    let third = fiv_cmd()
        .args(["bake", "-q"])
        .arg(&scene)
        .env("FIV_CACHE_DIR", cache.path())
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&third.stdout).starts_with("nothing to bake"));
}

#[test]
fn bake_continues_past_a_failing_scene() {
    let (dir, scene) = scene_folder();
    let broken = write(
        dir.path(),
        "broken.ron",
        "(version: 1, camera: (origin: (0, 1, 3)))",
    );
    let cache = tempfile::tempdir().unwrap();
    let out = fiv_cmd()
        .args(["bake", "-q", "--cache-dir"])
        .arg(cache.path())
        .arg(&broken)
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.starts_with("baked 3 assets, reused 0; 1 of 2 scenes failed"),
        "{stdout}"
    );
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("missing required field `target` in `camera`"));
}

#[test]
fn a_killed_bake_leaves_no_valid_looking_entry() {
    let (dir, scene) = scene_folder();
    // A grid big enough to take several seconds.
    write(
        dir.path(),
        "scene.ron",
        &scene_text("meshes/sphere.obj", "256x129x30").replace("cube_size: 8", "cube_size: 32"),
    );
    let cache = tempfile::tempdir().unwrap();
    let mut child = fiv_cmd()
        .args(["bake", "-q", "--cache-dir"])
        .arg(cache.path())
        .arg(&scene)
        .spawn()
        .unwrap();
    // Wait until the environment products have landed, so the grid bake is under way.
    let started = std::time::Instant::now();
    while Cache::open(cache.path())
        .unwrap()
        .entries()
        .unwrap()
        .is_empty()
    {
        assert!(started.elapsed().as_secs() < 60, "the bake never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    let entries = Cache::open(cache.path()).unwrap().entries().unwrap();
    assert_eq!(
        entries.len(),
        1,
        "only the finished env products: {entries:?}"
    );
    assert!(entries.iter().all(|e| e.meta.is_ok()));
    let verify = fiv_cmd()
        .args(["cache", "verify", "--cache-dir"])
        .arg(cache.path())
        .output()
        .unwrap();
    assert!(verify.status.success());
}

#[test]
fn concurrent_bakes_of_one_scene_bake_each_entry_once() {
    // A job array on one cache: each entry is baked by one process, the others wait for it and
    // take its entry.
    let (_dir, scene) = scene_folder();
    let cache = tempfile::tempdir().unwrap();
    let spawn = || {
        fiv_cmd()
            .args(["bake", "--cache-dir"])
            .arg(cache.path())
            .arg(&scene)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let children = [spawn(), spawn(), spawn()];
    let mut baked = Vec::new();
    for child in children {
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        baked.extend(
            text.lines()
                .filter(|l| l.starts_with("baked ") && l.contains(" because: "))
                .map(str::to_string),
        );
    }
    let entries = Cache::open(cache.path()).unwrap().entries().unwrap();
    assert_eq!(entries.len(), 3);
    assert!(entries.iter().all(|e| e.meta.is_ok()));
    assert_eq!(baked.len(), 3, "each entry baked once: {baked:#?}");
    let out = fiv_cmd()
        .args(["bake", "-q", "--cache-dir"])
        .arg(cache.path())
        .arg(&scene)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("nothing to bake"));
}

#[test]
fn ls_verify_gc_and_clean() {
    let (dir, scene) = scene_folder();
    let cache = tempfile::tempdir().unwrap();
    let cmd = |args: &[&str]| {
        fiv_cmd()
            .args(args)
            .arg("--cache-dir")
            .arg(cache.path())
            .output()
            .unwrap()
    };
    let scene_arg = scene.to_str().unwrap();
    assert!(cmd(&["bake", "-q", scene_arg]).status.success());
    write(
        dir.path(),
        "scene.ron",
        &scene_text("meshes/sphere.obj", "64x33x15"),
    );
    assert!(cmd(&["bake", "-q", scene_arg]).status.success());
    let ls = String::from_utf8_lossy(&cmd(&["cache", "ls"]).stdout).into_owned();
    assert!(
        ls.contains("32x17x15 occluder grid with blocked radiance of sphere.obj under sky.hdr"),
        "{ls}"
    );
    assert!(
        ls.contains("64x33x15 occluder grid with blocked radiance of sphere.obj under sky.hdr"),
        "{ls}"
    );
    assert!(ls.contains("4 entries"), "{ls}");
    // gc keeps what the scene (now 64x33x15) needs and drops the old grid.
    let gc = String::from_utf8_lossy(&cmd(&["cache", "gc", scene_arg]).stdout).into_owned();
    assert!(
        gc.contains(
            "kept 3 entries the scenes need (3 needed, 0 not baked yet), removed 1 entries"
        ),
        "{gc}"
    );
    let assets = AssetCache::open(cache.path()).unwrap();
    let prepared: PreparedScene =
        fiv::pipeline::prepare(load_scene(&scene).unwrap(), Some(&assets)).unwrap();
    assert!(
        matches!(prepared.assets[0].outcome, Outcome::Reused),
        "render reuses the baked env products"
    );
    // A damaged entry fails verify.
    let entry = assets.cache.entries().unwrap()[0].path.clone();
    std::fs::write(&entry, b"garbage").unwrap();
    let verify = cmd(&["cache", "verify"]);
    assert_eq!(verify.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&verify.stdout).contains("corrupt entry"));
    let clean = String::from_utf8_lossy(&cmd(&["cache", "clean"]).stdout).into_owned();
    assert!(clean.starts_with("removed everything"), "{clean}");
    assert!(Cache::open(cache.path())
        .unwrap()
        .entries()
        .unwrap()
        .is_empty());
}

/// The fingerprint in every key is the one of the sources the binary was built from, and it
/// moves when a baker's source does: no hand-bumped version can be forgotten.
#[test]
fn keys_follow_the_baking_code() {
    assert_eq!(fiv::cache::BAKER_CODE, baker_code::baker_code(&repo()));
    let copy = tempfile::tempdir().unwrap();
    for source in baker_code::BAKER_SOURCES {
        let from = repo().join(source);
        let to = copy.path().join(source);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        let status = std::process::Command::new("cp")
            .arg("-r")
            .arg(&from)
            .arg(&to)
            .status()
            .unwrap();
        assert!(status.success());
    }
    assert_eq!(baker_code::baker_code(copy.path()), fiv::cache::BAKER_CODE);
    let grid = copy.path().join("src/bake/grid.rs");
    let mut text = std::fs::read_to_string(&grid).unwrap();
    text.push_str("\n// an edit\n");
    std::fs::write(&grid, text).unwrap();
    let edited = baker_code::baker_code(copy.path());
    assert_ne!(
        edited,
        fiv::cache::BAKER_CODE,
        "editing a baker changes the fingerprint"
    );
    let recipe = fiv::cache::Recipe {
        baker: "occluder-grid",
        version: 1,
        settings: "s".into(),
        inputs: vec![],
    };
    assert_ne!(recipe.key(), recipe.key_with_code(&edited));
    assert_eq!(recipe.key(), recipe.key_with_code(fiv::cache::BAKER_CODE));
}

/// The file or folder `reference` (`crate::a::b…`, or `super::…` from `file`) names, as a path
/// relative to the package: a module's own file, or for an item a module re-exports, the
/// submodule it comes from as well as the module's file.
fn module_files(root: &Path, file: &str, reference: &str) -> Vec<String> {
    let mut segments: Vec<&str> = reference.split("::").collect();
    let mut module: Vec<String> = Vec::new();
    if segments[0] == "super" {
        // The module `file` is in: src/a/b.rs and src/a/b/mod.rs are both `a::b`.
        let rel = file.strip_prefix("src/").unwrap_or(file);
        let rel = rel
            .strip_suffix("/mod.rs")
            .or(rel.strip_suffix(".rs"))
            .unwrap_or(rel);
        module = rel.split('/').map(str::to_string).collect();
        while segments.first() == Some(&"super") {
            segments.remove(0);
            module.pop();
        }
    } else {
        segments.remove(0);
    }
    let mut path = String::from("src");
    for m in &module {
        path = format!("{path}/{m}");
    }
    for seg in &segments {
        let dir = format!("{path}/{seg}");
        if root.join(format!("{dir}.rs")).is_file() {
            return vec![format!("{dir}.rs")];
        }
        if root.join(&dir).is_dir() {
            path = dir;
            continue;
        }
        // An item of the module at `path`: the submodule it re-exports it from, else its own
        // file (the crate root's is lib.rs).
        let own = if path == "src" {
            "src/lib.rs".to_string()
        } else {
            format!("{path}/mod.rs")
        };
        let mut out = Vec::new();
        let text = std::fs::read_to_string(root.join(&own)).unwrap_or_default();
        for line in text
            .lines()
            .filter(|l| l.trim_start().starts_with("pub use "))
        {
            let used = line.trim_start().trim_start_matches("pub use ");
            let from = used.split("::").next().unwrap_or("");
            let words = used.split(|c: char| !c.is_alphanumeric() && c != '_');
            if words.clone().any(|w| w == *seg) && from != "crate" {
                for candidate in [format!("{path}/{from}.rs"), format!("{path}/{from}")] {
                    if root.join(&candidate).exists() {
                        out.push(candidate);
                    }
                }
            }
        }
        if out.is_empty() {
            out.push(own);
        }
        return out;
    }
    match path.as_str() {
        "src" => vec!["src/lib.rs".to_string()],
        p if root.join(p).is_dir() => vec![format!("{p}/mod.rs")],
        _ => vec![path],
    }
}

/// Every module the fingerprinted code uses (outside its comments) is fingerprinted itself or
/// listed in `NOT_BAKED` with the reason it shapes no baked byte: a baker that starts using
/// run-time code fails here until that code is placed on one side.
#[test]
fn the_fingerprint_covers_what_the_bakers_use() {
    let root = repo();
    // How references resolve: a module's file, an item to the file that defines it.
    let resolved = |file: &str, r: &str| module_files(&root, file, r);
    assert_eq!(
        resolved(
            "src/bake/grid.rs",
            "crate::shading::light_shadow::ShadowMap"
        ),
        ["src/shading/light_shadow.rs"]
    );
    assert_eq!(
        resolved("src/assets/needs.rs", "crate::render::Camera"),
        ["src/render/camera.rs"]
    );
    assert_eq!(
        resolved("src/bake/occluder.rs", "super::grid"),
        ["src/bake/grid.rs"]
    );
    assert_eq!(
        resolved("src/import/envmap.rs", "super::ImportError"),
        ["src/import/mod.rs"]
    );
    assert_eq!(
        module_references("use crate::env::{CubeMap, Fiv}; x(super::y::z)"),
        ["crate::env", "super::y::z"]
    );
    let covered = |path: &str, list: &[&str]| {
        list.iter()
            .any(|s| path == *s || path.starts_with(&format!("{s}/")))
    };
    let not_baked: Vec<&str> = baker_code::NOT_BAKED.iter().map(|(p, _)| *p).collect();
    let mut files = Vec::new();
    for source in baker_code::BAKER_SOURCES {
        let path = root.join(source);
        if path.is_dir() {
            let mut stack = vec![path];
            while let Some(dir) = stack.pop() {
                for e in std::fs::read_dir(&dir).unwrap().flatten() {
                    let p = e.path();
                    if p.is_dir() {
                        stack.push(p);
                    } else if p.extension().is_some_and(|x| x == "rs") {
                        files.push(p);
                    }
                }
            }
        } else if source.ends_with(".rs") {
            files.push(path);
        }
    }
    let mut missing = Vec::new();
    for file in &files {
        let rel = file
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let text = std::fs::read_to_string(file).unwrap();
        // A file's tests are not what it bakes with (and their `super` is the file itself).
        let code = text.split("#[cfg(test)]").next().unwrap_or_default();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for r in module_references(line) {
                for target in module_files(&root, &rel, &r) {
                    let fine = covered(&target, &baker_code::BAKER_SOURCES)
                        || covered(&target, &not_baked);
                    if !fine && !missing.contains(&(rel.clone(), target.clone())) {
                        missing.push((rel.clone(), target));
                    }
                }
            }
        }
    }
    assert!(
        missing.is_empty(),
        "used by fingerprinted code but neither fingerprinted nor listed in NOT_BAKED \
         (build/baker_code.rs): {missing:#?}"
    );
    // What the issue names: the run-time shading and the renderers are outside.
    for outside in [
        "src/shading/light_shadow.rs",
        "src/shading/shadow_fit.rs",
        "src/render/gpu/renderer.rs",
        "src/tonemap/mod.rs",
    ] {
        assert!(!covered(outside, &baker_code::BAKER_SOURCES), "{outside}");
    }
}

/// The `crate::…` and `super::…` paths in a line of Rust, each up to the first character that
/// is not part of a path (a `{` group is followed no further: its module is enough).
fn module_references(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    for start in ["crate::", "super::"] {
        let mut rest = line;
        while let Some(at) = rest.find(start) {
            // Not the tail of a longer word (`super::super::` is taken whole from its start).
            let before = rest[..at].chars().last();
            let tail = &rest[at..];
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(tail.len());
            let path = tail[..end].trim_end_matches(':');
            if before.is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':')) {
                out.push(path.to_string());
            }
            rest = &rest[at + start.len()..];
        }
    }
    out
}

/// An edit to run-time shading (the PCSS filter of the lights' shadows) leaves the fingerprint,
/// and so every cache key, as it was; an edit to a baker changes it
/// ([`keys_follow_the_baking_code`]).
#[test]
fn an_edit_to_run_time_shading_rebakes_nothing() {
    let copy = tempfile::tempdir().unwrap();
    for source in baker_code::BAKER_SOURCES
        .iter()
        .chain(&["src/shading/light_shadow.rs", "src/render"])
    {
        let to = copy.path().join(source);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        let status = std::process::Command::new("cp")
            .arg("-r")
            .arg(repo().join(source))
            .arg(&to)
            .status()
            .unwrap();
        assert!(status.success());
    }
    assert_eq!(baker_code::baker_code(copy.path()), fiv::cache::BAKER_CODE);
    for edited in ["src/shading/light_shadow.rs", "src/render/gpu/renderer.rs"] {
        let file = copy.path().join(edited);
        let mut text = std::fs::read_to_string(&file).unwrap();
        text.push_str("\n// an edit\n");
        std::fs::write(&file, text).unwrap();
        assert_eq!(
            baker_code::baker_code(copy.path()),
            fiv::cache::BAKER_CODE,
            "{edited}"
        );
    }
}

//! Batch rendering: scene lists, a broken scene among good ones, shards, and two processes
//! sharing one cache folder.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};

use common::*;

fn fiv(cache: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fiv"));
    c.current_dir(repo()).arg("--cache-dir").arg(cache);
    c
}

/// Three small scenes (the tiny scene at three sizes) and a broken one, in `dir/scenes`.
fn scenes_in(dir: &Path) {
    let tiny = std::fs::read_to_string(scenes().join("tiny.ron")).unwrap();
    let s = dir.join("scenes");
    copy_mesh(&s, "sphere.obj");
    copy_mesh(&s, "plane.obj");
    std::fs::create_dir_all(s.join("envmaps")).unwrap();
    std::fs::copy(
        scenes().join("envmaps/venice_sunset_1k.hdr"),
        s.join("envmaps/venice_sunset_1k.hdr"),
    )
    .unwrap();
    for (name, w) in [("a", 32), ("b", 24), ("c", 16)] {
        let text = tiny.replace(
            "width: 64, height: 48",
            &format!("width: {w}, height: {}", w * 3 / 4),
        );
        assert_ne!(text, tiny, "tiny.ron's size line moved");
        write(&s, &format!("{name}.ron"), &text);
    }
    write(
        &s,
        "broken.ron",
        "(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0), zoom: 2))",
    );
    write(
        &s,
        "list.txt",
        "# the good ones and a broken one\na.ron\nbroken.ron\nb.ron\nc.ron\n",
    );
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_list_with_a_broken_scene_renders_the_rest_and_fails() {
    let dir = tempfile::tempdir().unwrap();
    scenes_in(dir.path());
    let out = dir.path().join("out");
    let o = fiv(&dir.path().join("cache"))
        .args(["render", "-q", "--backend", "cpu"])
        .arg(dir.path().join("scenes/list.txt"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    for name in ["a", "b", "c"] {
        assert!(
            out.join(format!("{name}.exr")).is_file() && out.join(format!("{name}.png")).is_file(),
            "{name}"
        );
    }
    assert!(!out.join("broken.exr").exists());
    let table = stdout(&o);
    assert!(
        table.contains("| scene | time (s) | output | status |"),
        "{table}"
    );
    assert_eq!(table.matches("| ok |").count(), 3, "{table}");
    assert!(
        table.contains("broken.ron")
            && table.contains("FAILED: ")
            && table.contains("unknown field `zoom`"),
        "{table}"
    );
    assert!(
        table.contains("3 of 4 scenes rendered, 1 failed"),
        "{table}"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("error: 1 of 4 scenes failed"), "{err}");
}

#[test]
fn shards_split_a_list_and_share_one_cache_across_processes() {
    let dir = tempfile::tempdir().unwrap();
    scenes_in(dir.path());
    write(
        &dir.path().join("scenes"),
        "good.ron",
        "[\"a.ron\", \"b.ron\", \"c.ron\"]",
    );
    let cache = dir.path().join("shared-cache");
    let out = dir.path().join("out");
    // Two processes at once, one shard each, on one (empty) cache: both bake the same assets.
    let spawn = |shard: &str| {
        fiv(&cache)
            .args(["render", "-q", "--backend", "cpu", "--shard", shard])
            .arg(dir.path().join("scenes/good.ron"))
            .arg("-o")
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (p0, p1) = (spawn("0/2"), spawn("1/2"));
    let (o0, o1) = (
        p0.wait_with_output().unwrap(),
        p1.wait_with_output().unwrap(),
    );
    assert!(o0.status.success() && o1.status.success());
    // Shard 0 of [a, b, c] is a and c; shard 1 is b: each process says which it rendered.
    let rendered = |o: &Output| {
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        ["a", "b", "c"]
            .into_iter()
            .filter(|n| text.contains(&format!("{n}.exr")))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        rendered(&o0),
        ["a", "c"],
        "{}",
        String::from_utf8_lossy(&o0.stdout)
    );
    assert_eq!(
        rendered(&o1),
        ["b"],
        "{}",
        String::from_utf8_lossy(&o1.stdout)
    );
    for name in ["a", "b", "c"] {
        assert!(out.join(format!("{name}.exr")).is_file(), "{name}");
    }
    let verify = fiv(&cache).args(["cache", "verify"]).output().unwrap();
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stdout)
    );
    // A third run finds everything cached.
    let again = fiv(&cache)
        .args(["render", "--backend", "cpu", "--shard", "1/2"])
        .arg(dir.path().join("scenes/good.ron"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(again.status.success());
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!err.contains("baked "), "{err}");
    let bad = fiv(&cache)
        .args(["render", "--shard", "2/2", "x.ron"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("need 0 ≤ i < n"));
}

/// Scenes of one geometry in a batch build one BVH (each later one says `BVH kept`), a scene
/// whose sphere moved builds its own, and every image is, to the bit, that scene rendered alone.
#[test]
fn a_batch_keeps_the_bvh_across_scenes_of_one_geometry_and_renders_each_as_alone() {
    let dir = tempfile::tempdir().unwrap();
    scenes_in(dir.path());
    let s = dir.path().join("scenes");
    let moved = std::fs::read_to_string(s.join("c.ron")).unwrap().replace(
        "translation: (0.0, 0.6, 0.0)",
        "translation: (0.2, 0.6, 0.0)",
    );
    assert!(moved.contains("(0.2, 0.6, 0.0)"), "tiny.ron's sphere moved");
    write(&s, "moved.ron", &moved);
    let cache = dir.path().join("cache");
    let out = dir.path().join("out");
    let o = fiv(&cache)
        .args(["render", "--backend", "cpu"])
        .args(["a", "b", "moved", "c"].map(|n| s.join(format!("{n}.ron"))))
        .arg("-o")
        .arg(&out)
        .stderr(Stdio::null())
        .output()
        .unwrap();
    assert!(o.status.success());
    let lines = stdout(&o);
    let line = |name: &str| {
        lines
            .lines()
            .find(|l| l.contains(&format!("{name}.ron: fiv")))
            .unwrap_or_else(|| panic!("no line for {name}: {lines}"))
            .to_string()
    };
    for (name, kept) in [("a", false), ("b", true), ("moved", false), ("c", false)] {
        assert_eq!(line(name).contains("BVH kept"), kept, "{}", line(name));
        let alone = dir.path().join(format!("alone-{name}"));
        let one = fiv(&cache)
            .args(["render", "-q", "--backend", "cpu"])
            .arg(s.join(format!("{name}.ron")))
            .arg("-o")
            .arg(&alone)
            .output()
            .unwrap();
        assert!(one.status.success());
        let read = |p: &Path| {
            fiv::output::read_exr(&p.with_extension("exr"))
                .unwrap()
                .pixels
        };
        assert!(
            read(&out.join(name)) == read(&alone),
            "{name}: the batch's image is not the scene's alone"
        );
    }
}

//! `fiv watch --headless`: edits in place and by rename are picked up, a broken scene or shader
//! keeps the last good output and says why, and a fix recovers.

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

use common::*;

const WAIT: Duration = Duration::from_secs(90);

fn lines(r: impl std::io::Read + Send + 'static) -> Receiver<String> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// The next line starting with `prefix` (others are skipped), or a panic after `WAIT`.
fn expect(rx: &Receiver<String>, prefix: &str) -> String {
    let deadline = std::time::Instant::now() + WAIT;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        match rx.recv_timeout(left) {
            Ok(l) if l.starts_with(prefix) => return l,
            Ok(_) => continue,
            Err(_) => panic!("no line starting with `{prefix}`"),
        }
    }
}

fn replace_by_rename(path: &Path, text: &str) {
    let tmp = path.with_extension("tmp-save");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

#[test]
fn headless_watch_reloads_scenes_and_shaders_and_survives_bad_edits() {
    let dir = tempfile::tempdir().unwrap();
    let scene = sphere_scene(dir.path(), "uniform", SPHERE, r#"grid: "32x17x15""#);
    let good = std::fs::read_to_string(&scene).unwrap();
    let shaders = dir.path().join("shaders");
    std::fs::create_dir_all(&shaders).unwrap();
    for f in ["fiv_common.wgsl", "fiv_gbuffer.wgsl", "fiv_shade.wgsl"] {
        std::fs::copy(repo().join("shaders").join(f), shaders.join(f)).unwrap();
    }
    let out = dir.path().join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fiv"))
        .args(["watch", "--headless", "--reloads", "4", "-o"])
        .arg(&out)
        .arg("--shaders")
        .arg(&shaders)
        .arg("--cache-dir")
        .arg(dir.path().join("cache"))
        .arg(&scene)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = lines(child.stdout.take().unwrap());
    let stderr = lines(child.stderr.take().unwrap());
    let exr = out.with_extension("exr");
    let read = || fiv::output::read_exr(&exr).unwrap();

    expect(&stdout, "rendered ");
    let first = read();

    // 1. An edit in place (the sphere turns red) re-renders.
    std::fs::write(
        &scene,
        good.replace(
            "self_shadows: false),",
            "self_shadows: false, albedo: (0.9, 0.1, 0.1)),",
        ),
    )
    .unwrap();
    expect(&stdout, "changed: ");
    expect(&stdout, "rendered ");
    let red = read();
    assert_ne!(red.pixels, first.pixels);

    // 2. A broken save (by rename) is reported; the output stays as it was.
    replace_by_rename(&scene, "(version: 1, camera: (");
    let err = expect(&stderr, "error: ");
    assert!(
        err.contains("scene.ron") && err.contains("keeping the last good output"),
        "{err}"
    );
    assert_eq!(read().pixels, red.pixels);

    // 3. The fix recovers (back to the first scene).
    replace_by_rename(&scene, &good);
    expect(&stdout, "rendered ");
    assert_eq!(read().pixels, first.pixels);

    // 4. A broken shader is reported with its location and the last good one keeps rendering.
    let shade = shaders.join("fiv_shade.wgsl");
    let text = std::fs::read_to_string(&shade).unwrap();
    std::fs::write(
        &shade,
        text.replace(
            "let irradiance = max(base - occluded, vec3f(0.0));",
            "let irradiance = max(base - occluded, vec3f(0.0))",
        ),
    )
    .unwrap();
    let err = expect(&stderr, "error: ");
    assert!(
        err.contains("shaders/fiv_shade.wgsl:") && err.contains("keeping the last good shaders"),
        "{err}"
    );
    expect(&stdout, "rendered ");
    assert_eq!(read().pixels, first.pixels);
    assert!(child.wait().unwrap().success());
}

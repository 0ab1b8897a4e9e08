//! `fiv watch --headless`: edits in place and by rename are picked up, a broken scene or shader
//! keeps the last good output and says why, and a fix recovers; a reload gives what a fresh
//! render gives, whether it keeps the last load's geometry or not.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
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

/// The sphere scene `good` with its sphere red.
fn turned_red(good: &str) -> String {
    let red = good.replace(
        "self_shadows: false),",
        "self_shadows: false, albedo: (0.9, 0.1, 0.1)),",
    );
    assert_ne!(red, good, "the sphere's line moved");
    red
}

/// `fiv watch --headless` on `scene` for `reloads` reloads, writing `out`, its stdout and stderr
/// piped.
fn headless_watch(
    reloads: u32,
    out: &Path,
    cache: &Path,
    scene: &Path,
    shaders: Option<&Path>,
    backend: &str,
) -> std::process::Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fiv"));
    cmd.args([
        "watch",
        "--headless",
        "--backend",
        backend,
        "--reloads",
        &reloads.to_string(),
        "-o",
    ])
    .arg(out)
    .arg("--cache-dir")
    .arg(cache);
    if let Some(s) = shaders {
        cmd.arg("--shaders").arg(s);
    }
    cmd.arg(scene)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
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
    for f in [
        "fiv_common.wgsl",
        "fiv_gbuffer.wgsl",
        "fiv_shade.wgsl",
        "fiv_shadow.wgsl",
    ] {
        std::fs::copy(repo().join("shaders").join(f), shaders.join(f)).unwrap();
    }
    let out = dir.path().join("out");
    let mut child = headless_watch(
        4,
        &out,
        &dir.path().join("cache"),
        &scene,
        Some(&shaders),
        "auto",
    );
    let stdout = lines(child.stdout.take().unwrap());
    let stderr = lines(child.stderr.take().unwrap());
    let exr = out.with_extension("exr");
    let read = || fiv::output::read_exr(&exr).unwrap();

    expect(&stdout, "rendered ");
    let first = read();

    // 1. An edit in place (the sphere turns red) re-renders.
    std::fs::write(&scene, turned_red(&good)).unwrap();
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
            "let albedo = textureLoad(gbuffer_albedo, pix, 0).xyz;",
            "let albedo = textureLoad(gbuffer_albedo, pix, 0).xyz",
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

#[test]
fn headless_watch_reloads_an_edited_texture_and_mtl_without_rebaking() {
    let dir = tempfile::tempdir().unwrap();
    let scene = sphere_scene(dir.path(), "uniform", "", r#"grid: "32x17x15""#);
    // A textured OBJ box over the plane (its .mtl names the texture).
    write(
        dir.path(),
        "meshes/box.obj",
        "mtllib box.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv -1 1 -1\nv 1 1 -1\nv 1 1 1\nv -1 1 1\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl painted\n\
         f 5/1 8/2 7/3 6/4\nf 1/1 2/2 3/3 4/4\nf 4/1 3/2 7/3 8/4\nf 2/1 1/2 5/3 6/4\nf 3/1 2/2 6/3 7/4\nf 1/1 4/2 8/3 5/4\n",
    );
    write(
        dir.path(),
        "meshes/box.mtl",
        "newmtl painted\nKd 1 1 1\nmap_Kd paint.png\n",
    );
    let paint = dir.path().join("meshes/paint.png");
    image::RgbaImage::from_pixel(8, 8, image::Rgba([200, 200, 200, 255]))
        .save(&paint)
        .unwrap();
    let text = std::fs::read_to_string(&scene).unwrap().replace(
        "objects: [",
        r#"objects: [(mesh: "meshes/box.obj", scale: 0.3, translation: (0, 0.1, 0)),"#,
    );
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("out");
    let mut child = headless_watch(2, &out, &dir.path().join("cache"), &scene, None, "auto");
    let stdout = lines(child.stdout.take().unwrap());
    let exr = out.with_extension("exr");
    let read = || fiv::output::read_exr(&exr).unwrap();
    expect(&stdout, "rendered ");
    let first = read();
    let baked = cache_entries(&dir.path().join("cache"));
    assert!(!baked.is_empty(), "the first load bakes the box's grid");

    // 1. The texture is repainted: a reload, a new image.
    image::RgbaImage::from_pixel(8, 8, image::Rgba([220, 40, 40, 255]))
        .save(&paint)
        .unwrap();
    let changed = expect(&stdout, "changed: ");
    assert!(changed.contains("paint.png"), "{changed}");
    expect(&stdout, "rendered ");
    let red = read();
    assert_ne!(red.pixels, first.pixels);

    // 2. The .mtl is edited: the same.
    std::fs::write(
        dir.path().join("meshes/box.mtl"),
        "newmtl painted\nKd 0.2 1 1\nmap_Kd paint.png\n",
    )
    .unwrap();
    let changed = expect(&stdout, "changed: ");
    assert!(changed.contains("box.mtl"), "{changed}");
    expect(&stdout, "rendered ");
    assert_ne!(read().pixels, red.pixels);
    assert!(child.wait().unwrap().success());
    // Neither edit rebaked anything: the cache holds the same entries, unchanged.
    assert_eq!(cache_entries(&dir.path().join("cache")), baked);
}

/// A reload keeps the last load's BVH and the CPU twin's shadow maps where no triangle, light or
/// shadow flag changed (an albedo edit), the BVH alone where a flag did (the sphere casts no
/// shadow), and builds both again where a triangle moved (the sphere moved); each time its
/// frame is, to the bit, what a fresh `fiv render` of the edited scene gives.
#[test]
fn headless_watch_frames_equal_fresh_renders_whether_the_geometry_is_kept_or_not() {
    let dir = tempfile::tempdir().unwrap();
    let scene = sphere_scene(dir.path(), "kerner", SPHERE, r#"grid: "32x17x15""#);
    let good = std::fs::read_to_string(&scene).unwrap();
    let cache = dir.path().join("cache");
    let out = dir.path().join("out");
    let mut child = headless_watch(3, &out, &cache, &scene, None, "cpu");
    let stdout = lines(child.stdout.take().unwrap());
    let read = |base: &Path| fiv::output::read_exr(&base.with_extension("exr")).unwrap();
    let fresh = |name: &str| {
        let base = dir.path().join(name);
        let status = Command::new(env!("CARGO_BIN_EXE_fiv"))
            .args(["render", "-q", "--backend", "cpu", "--cache-dir"])
            .arg(&cache)
            .arg("-o")
            .arg(&base)
            .arg(&scene)
            .stdout(Stdio::null())
            .status()
            .unwrap();
        assert!(status.success());
        read(&base).pixels
    };
    let first = expect(&stdout, "rendered ");
    assert!(!first.contains("geometry kept"), "{first}");
    let first = read(&out).pixels;
    assert!(
        first == fresh("first"),
        "the first frame is not a fresh render's"
    );

    // 1. The sphere turns red: nothing moved, the BVH and the shadow maps are kept.
    std::fs::write(&scene, turned_red(&good)).unwrap();
    expect(&stdout, "changed: ");
    let line = expect(&stdout, "rendered ");
    assert!(
        line.contains("(CPU twin, geometry and shadow maps kept)"),
        "{line}"
    );
    let red = read(&out).pixels;
    assert_ne!(red, first);
    assert!(red == fresh("red"), "the red frame is not a fresh render's");

    // 2. The sphere casts no shadow: the same triangles, other shadow maps.
    let unshadowed = good.replace(
        "self_shadows: false),",
        "self_shadows: false, casts_shadows: false),",
    );
    assert_ne!(unshadowed, good);
    std::fs::write(&scene, unshadowed).unwrap();
    expect(&stdout, "changed: ");
    let line = expect(&stdout, "rendered ");
    assert!(line.contains("(CPU twin, geometry kept)"), "{line}");
    let unshadowed = read(&out).pixels;
    assert_ne!(unshadowed, first);
    assert!(
        unshadowed == fresh("unshadowed"),
        "the unshadowed frame is not a fresh render's"
    );

    // 3. The sphere moves: a new BVH and new maps.
    std::fs::write(
        &scene,
        good.replace("translation: (0, 0.8, 0)", "translation: (0.3, 0.8, 0)"),
    )
    .unwrap();
    expect(&stdout, "changed: ");
    let line = expect(&stdout, "rendered ");
    assert!(!line.contains("geometry kept"), "{line}");
    let moved = read(&out).pixels;
    assert_ne!(moved, first);
    assert!(
        moved == fresh("moved"),
        "the moved frame is not a fresh render's"
    );
    assert!(child.wait().unwrap().success());
}

/// Every file under the cache folder with its size and modification time.
fn cache_entries(dir: &Path) -> Vec<(PathBuf, u64, std::time::SystemTime)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let m = e.metadata().unwrap();
            if m.is_dir() {
                stack.push(e.path());
            } else {
                out.push((e.path(), m.len(), m.modified().unwrap()));
            }
        }
    }
    out.sort();
    out
}

//! The `fiv watch` window under Xvfb (an X server without a screen) on the software Vulkan
//! driver: it opens, presents frames, exits cleanly after `--frames N`, and shows what
//! `fiv render` writes. Without Xvfb these tests fail (`.ci/run` installs it), unless
//! `FIV_ALLOW_NO_DISPLAY=1`, which skips them and says so; without an adapter they follow the
//! GPU tests' rule (`FIV_ALLOW_NO_GPU`).

mod common;

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};

use common::*;

/// An Xvfb server on a free display, stopped on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn xvfb() -> Option<Xvfb> {
    let spawned = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "640x480x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) if std::env::var("FIV_ALLOW_NO_DISPLAY").as_deref() == Ok("1") => {
            eprintln!("SKIPPED (FIV_ALLOW_NO_DISPLAY=1): cannot start Xvfb: {e}");
            return None;
        }
        Err(e) => panic!(
            "cannot start Xvfb ({e}); install it (Debian: xvfb) or set FIV_ALLOW_NO_DISPLAY=1 to skip"
        ),
    };
    // `-displayfd 1`: the server writes its display number once it accepts connections.
    let mut number = String::new();
    let mut out = child.stdout.take().unwrap();
    let mut byte = [0u8; 1];
    while out.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
        number.push(byte[0] as char);
    }
    assert!(!number.is_empty(), "Xvfb printed no display number");
    Some(Xvfb {
        child,
        display: format!(":{}", number.trim()),
    })
}

/// `fiv watch` in a window on `x`, with the GPU environment of the tests; `runtime` is the
/// session's XDG_RUNTIME_DIR (`None`: unset, as over SSH or in CI).
fn viewer(x: &Xvfb, runtime: Option<&Path>, args: &[&str]) -> std::process::Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fiv"));
    cmd.arg("watch")
        .args(args)
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY");
    match runtime {
        Some(dir) => cmd.env("XDG_RUNTIME_DIR", dir),
        None => cmd.env_remove("XDG_RUNTIME_DIR"),
    };
    cmd.output().unwrap()
}

fn rgba(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

#[test]
fn window_presents_the_rendered_frame_and_exits_after_n_frames() {
    if gpu().is_none() {
        return;
    }
    let Some(x) = xvfb() else { return };
    // By default a software adapter (lavapipe here) leaves FIV frames to the CPU twin; asked
    // for, the GPU path renders them. Either way the window shows what `fiv render` writes with
    // the same renderer.
    for backend in ["auto", "gpu"] {
        let tmp = tempfile::tempdir().unwrap();
        let cache = tmp.path().join("cache");
        let cache = cache.to_str().unwrap();
        let win = tmp.path().join("window");
        let out = viewer(
            &x,
            Some(tmp.path()),
            &[
                "scenes/tiny.ron",
                "--backend",
                backend,
                "--frames",
                "3",
                "--cache-dir",
                cache,
                "-o",
                win.to_str().unwrap(),
            ],
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stdout}\n{stderr}");
        assert!(
            stdout.contains("presented 3 frames at 64x48: mean "),
            "{stdout}"
        );
        let twin = stdout.contains("FIV frames on the CPU twin");
        let software = gpu().is_some_and(|ctx| ctx.is_software());
        assert_eq!(twin, backend == "auto" && software, "{backend}: {stdout}");
        // The window's first view is the scene's camera: the frame `fiv render` writes (the
        // window tone maps on the GPU, the PNG writer on the CPU: equal to within one 8-bit
        // step).
        let headless = tmp.path().join("headless");
        let rendered = Command::new(env!("CARGO_BIN_EXE_fiv"))
            .args([
                "render",
                "-q",
                "--backend",
                if twin { "cpu" } else { "gpu" },
            ])
            .args(["--cache-dir", cache, "scenes/tiny.ron", "-o"])
            .arg(&headless)
            .output()
            .unwrap();
        assert!(
            rendered.status.success(),
            "{}",
            String::from_utf8_lossy(&rendered.stderr)
        );
        let (a, b) = (
            rgba(&win.with_extension("png")),
            rgba(&headless.with_extension("png")),
        );
        assert_eq!(a.dimensions(), b.dimensions());
        let worst = a
            .as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(p, q)| p.abs_diff(*q))
            .max()
            .unwrap();
        assert!(
            worst <= 1,
            "{backend}: window and render differ by {worst} levels"
        );
        // Not a blank window: the lit sphere and plane span many levels.
        let levels: std::collections::BTreeSet<u8> = a.pixels().map(|p| p[1]).collect();
        assert!(levels.len() > 20, "{} distinct levels", levels.len());
    }
}

#[test]
fn difference_view_waits_for_the_ground_truth() {
    if gpu().is_none() {
        return;
    }
    let Some(x) = xvfb() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let cache = tmp.path().join("cache");
    let diff = tmp.path().join("diff");
    let out = viewer(
        &x,
        Some(tmp.path()),
        &[
            "scenes/tiny.ron",
            "--show",
            "diff",
            "--frames",
            "2",
            "--cache-dir",
            cache.to_str().unwrap(),
            "-o",
            diff.to_str().unwrap(),
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Frames shown before the ground truth arrived do not count.
    assert!(stdout.contains("ground truth in "), "{stdout}");
    assert!(stdout.contains("presented 2 frames"), "{stdout}");
    // The false-colour ramp runs black → blue → green → yellow → red (the largest error): most
    // pixels sit in its first quarter (FIV is close), and the largest error is pure red.
    let img = rgba(&diff.with_extension("png"));
    let low = img.pixels().filter(|p| p[0] == 0 && p[1] < 128).count();
    let red = img
        .pixels()
        .filter(|p| p[0] == 255 && p[1] == 0 && p[2] == 0)
        .count();
    let n = (img.width() * img.height()) as usize;
    assert!(
        low > n / 2,
        "{low} of {n} pixels in the ramp's first quarter"
    );
    assert!(red >= 1, "no pixel at the top of the ramp");
}

#[test]
fn no_display_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_fiv"))
        .args(["watch", "scenes/tiny.ron"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("cannot open a window"), "{stderr}");
    assert!(stderr.contains("--headless -o OUT"), "{stderr}");
}

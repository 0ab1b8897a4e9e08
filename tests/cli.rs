//! The `fiv` binary: help, a real render to EXR + PNG, and one-line failures with exit code 1.

mod common;

use std::path::Path;

use std::process::Command;

use common::*;

/// The binary, run from the repository root with a cache of its own (never the repo's `cache/`).
fn fiv() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fiv"));
    c.current_dir(repo());
    c.env(
        "FIV_CACHE_DIR",
        std::env::temp_dir().join(format!("fiv-cli-tests-{}", std::process::id())),
    );
    c
}

#[test]
fn help_lists_the_subcommands() {
    let out = fiv().arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("render") && text.contains("inspect"),
        "{text}"
    );
    let out = fiv().args(["render", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for flag in ["--output", "--method", "--width", "--height", "--quiet"] {
        assert!(text.contains(flag), "render --help lacks {flag}: {text}");
    }
}

#[test]
fn renders_the_tiny_scene_to_exr_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("tiny");
    let out = fiv()
        .args(["render", "scenes/tiny.ron", "-q", "--width", "40", "-o"])
        .arg(&base)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let exr = fiv::output::read_exr(&base.with_extension("exr")).unwrap();
    assert_eq!((exr.width, exr.height), (40, 30));
    assert!(exr
        .pixels
        .iter()
        .all(|p| p.is_finite() && p.min_element() >= 0.0));
    let png = image::open(base.with_extension("png")).unwrap();
    assert_eq!((png.width(), png.height()), (40, 30));
    // Nothing temporary is left next to the outputs.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("fiv (") && stdout.contains(" render "),
        "{stdout}"
    );
}

/// The lights are reported in one line by default (the Venice sun of `tiny.ron` split off, the
/// regions left in the map counted), each region under `-v`; and the scene's ground is named.
#[test]
fn the_light_report_is_one_line_unless_verbose() {
    let dir = tempfile::tempdir().unwrap();
    let run = |verbose: bool| {
        let mut c = fiv();
        c.args([
            "render",
            "scenes/tiny.ron",
            "--width",
            "32",
            "--backend",
            "cpu",
            "-o",
        ])
        .arg(dir.path().join("tiny"));
        if verbose {
            c.arg("-v");
        }
        let out = c.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        (err, String::from_utf8_lossy(&out.stdout).to_string())
    };
    let (quiet, stdout) = run(false);
    let lights: Vec<&str> = (quiet.lines())
        .filter(|l| l.contains("venice_sunset_1k.hdr: "))
        .collect();
    assert_eq!(lights.len(), 1, "{quiet}");
    assert!(
        lights[0].contains("1 light split off (elevation"),
        "{quiet}"
    );
    assert!(!quiet.contains("region of"), "{quiet}");
    assert!(stdout.contains("ground objects[1]"), "{stdout}");
    let (verbose, _) = run(true);
    assert!(verbose.contains("light: region of"), "{verbose}");
    assert!(verbose.contains("lights: "), "{verbose}");
    assert!(verbose.lines().filter(|l| l.contains("region of")).count() >= 1);
}

#[test]
fn ground_truth_and_fiv_methods_and_compare() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["gt", "fiv"] {
        let base = dir.path().join(method);
        let out = fiv()
            .args([
                "render",
                "scenes/tiny.ron",
                "-q",
                "--width",
                "32",
                "--method",
                method,
                // The ground truth on a 6×64×64 cube (its default for the sun is 6×256×256,
                // 16× the rays); compare below uses the same one.
                "--gt-cube",
                "64",
                "-o",
            ])
            .arg(&base)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            if method == "gt" {
                stdout.contains(": gt 32x24") && stdout.contains("rays/s")
            } else {
                stdout.contains(": fiv (") && stdout.contains(") 32x24")
            },
            "{stdout}"
        );
    }
    let gt = fiv::output::read_exr(&dir.path().join("gt.exr")).unwrap();
    let img = fiv::output::read_exr(&dir.path().join("fiv.exr")).unwrap();
    let e = fiv::metrics::nrmse(&gt, &img).unwrap();
    let out = fiv()
        .args(["compare", "scenes/tiny.ron", "-q", "--width", "32"])
        .args(["--gt-cube", "64", "-o"])
        .arg(dir.path().join("cmp"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let first = stdout.lines().next().unwrap_or("");
    let value: f64 = first
        .strip_prefix("NRMSE ")
        .expect("an NRMSE line first")
        .parse()
        .unwrap();
    assert!(
        (value - e).abs() < 1e-5,
        "compare says {value}, the renders give {e}"
    );
    for f in ["gt.exr", "gt.png", "fiv.exr", "fiv.png", "diff.png"] {
        assert!(dir.path().join("cmp").join(f).is_file(), "{f}");
    }
    // The unified-pipeline lines: the same comparison after tone mapping both frames, with the
    // ground truth's exposure for both, then each with its own.
    let desc = fiv::scene::load_scene(Path::new("scenes/tiny.ron"))
        .unwrap()
        .desc
        .tonemap;
    let read = |name: &str| fiv::output::read_exr(&dir.path().join("cmp").join(name)).unwrap();
    let (gt, fiv_img) = (read("gt.exr"), read("fiv.exr"));
    let (gt_shown, fiv_shown) = fiv::pipeline::tonemap_pair_for_display(&gt, &fiv_img, &desc);
    let own = |img| fiv::pipeline::tonemap_for_display(img, &desc);
    for (_k, exposure, expected) in [
        (
            1,
            "the ground truth's exposure for both",
            fiv::metrics::nrmse(&gt_shown, &fiv_shown).unwrap(),
        ),
        (
            2,
            "each image its own exposure",
            fiv::metrics::nrmse(&own(&gt), &own(&fiv_img)).unwrap(),
        ),
    ] {
        let prefix = format!("tone-mapped ({:?}, {exposure}): NRMSE ", desc.operator);
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&prefix))
            .unwrap_or("");
        let value: f64 = line
            .strip_prefix(&format!(
                "tone-mapped ({:?}, {exposure}): NRMSE ",
                desc.operator
            ))
            .and_then(|rest| rest.split(',').next())
            .unwrap_or_else(|| panic!("{line}"))
            .parse()
            .unwrap();
        assert!((value - expected).abs() < 1e-5, "{line} vs {expected}");
        assert!(line.contains("FLIP mean "), "{line}");
    }
    // docs/accuracy.md's figures: geometry-only NRMSE, black-clamped share, and the regions.
    let geometry = stdout
        .lines()
        .find(|l| l.starts_with("geometry-only NRMSE "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        geometry.contains("clamped to zero where the ground truth is lit"),
        "{geometry}"
    );
    for region in ["occluders:", "contact band", "rest of the receivers:"] {
        assert!(
            stdout.lines().any(|l| l.trim_start().starts_with(region)),
            "{region}: {stdout}"
        );
    }
}

/// The value after `prefix` on the line that starts with it (trimmed), up to `;` or `,` or a space.
fn figure_after(stdout: &str, prefix: &str) -> f64 {
    let line = stdout
        .lines()
        .map(str::trim_start)
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starting {prefix:?}: {stdout}"));
    line[prefix.len()..]
        .split([';', ',', ' '])
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{line}"))
}

#[test]
fn compare_measures_both_images_against_a_reference_image() {
    let dir = tempfile::tempdir().unwrap();
    let compare = |reference: &std::path::Path, width: &str| {
        fiv()
            .args(["compare", "scenes/tiny.ron", "-q", "--width", width])
            .args(["--gt-cube", "32", "--backend", "cpu", "-o"])
            .arg(dir.path().join("cmp"))
            .arg("--cache-dir")
            .arg(dir.path().join("cache"))
            .arg("--reference")
            .arg(reference)
            .output()
            .unwrap()
    };
    // The ground truth itself as the reference, then that image 10 % brighter: the figures
    // against it are the ones computed here from the images compare wrote.
    let gt_path = dir.path().join("gt.exr");
    let out = fiv()
        .args(["render", "scenes/tiny.ron", "-q", "--width", "24"])
        .args(["--method", "gt", "--gt-cube", "32", "-o"])
        .arg(dir.path().join("gt"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let gt = fiv::output::read_exr(&gt_path).unwrap();
    let mut brighter = gt.clone();
    for p in &mut brighter.pixels {
        *p *= 1.1;
    }
    let brighter_path = dir.path().join("brighter.exr");
    fiv::output::write_exr(&brighter_path, &brighter).unwrap();
    for (reference, image) in [(&gt_path, &gt), (&brighter_path, &brighter)] {
        let out = compare(reference, "24");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            stdout.contains(&format!("reference {}:", reference.display())),
            "{stdout}"
        );
        let rendered = fiv::output::read_exr(&dir.path().join("cmp/gt.exr")).unwrap();
        let fiv_img = fiv::output::read_exr(&dir.path().join("cmp/fiv.exr")).unwrap();
        let (_, against) = stdout.split_once("\nreference ").unwrap();
        let gt_line = figure_after(against, "ground truth against it: NRMSE ");
        let fiv_line = figure_after(against, "FIV against it: NRMSE ");
        let expected_gt = fiv::metrics::nrmse(image, &rendered).unwrap();
        let expected_fiv = fiv::metrics::nrmse(image, &fiv_img).unwrap();
        assert!(
            (gt_line - expected_gt).abs() < 1e-5,
            "{gt_line} vs {expected_gt}"
        );
        assert!(
            (fiv_line - expected_fiv).abs() < 1e-5,
            "{fiv_line} vs {expected_fiv}"
        );
        if reference == &gt_path {
            assert_eq!(gt_line, 0.0, "the same renderer, the same image: {stdout}");
            assert_eq!(
                figure_after(against, "geometry-only NRMSE "),
                0.0,
                "{stdout}"
            );
        } else {
            assert!(gt_line > 0.01, "{stdout}");
        }
    }
    // A reference of another size fails before anything is rendered, naming the file and both
    // sizes; a file that is not an EXR names the file.
    let not_exr = dir.path().join("gt.png");
    for (reference, width, expected) in [
        (
            &gt_path,
            "32",
            "the image is 24x18, expected the camera's 32x24",
        ),
        (&not_exr, "24", "not an OpenEXR image"),
    ] {
        let out = compare(reference, width);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains(&format!("--reference {}: {expected}", reference.display())),
            "{stderr}"
        );
    }
}

#[test]
fn compare_takes_a_grid_override_and_rejects_a_bad_one() {
    let dir = tempfile::tempdir().unwrap();
    let run = |grid: &str| {
        fiv()
            .args([
                "compare",
                "scenes/tiny.ron",
                "-q",
                "--width",
                "24",
                "--grid",
                grid,
                "--gt-cube",
                "32",
            ])
            .arg("-o")
            .arg(dir.path().join(grid))
            .arg("--cache-dir")
            .arg(dir.path().join("cache"))
            .output()
            .unwrap()
    };
    let nrmse = |out: &std::process::Output| -> f64 {
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("NRMSE "))
            .unwrap()
            .parse()
            .unwrap()
    };
    let (coarse, fine) = (run("32x17x15"), run("64x33x30"));
    assert!(coarse.status.success() && fine.status.success());
    assert_ne!(nrmse(&coarse), nrmse(&fine));
    let bad = run("7x5");
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--grid") && err.contains("7x5"), "{err}");
}

#[test]
fn several_scenes_go_into_a_folder_named_by_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene_dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(scene_dir.path().join("envmaps")).unwrap();
    write_latlong_exr(&scene_dir.path().join("envmaps/sky.exr"), 8, 4, |_, _| {
        glam::Vec3::ONE
    });
    copy_mesh(scene_dir.path(), "plane.obj");
    let text = |w| {
        format!(
            r#"(version: 1, camera: (origin: (0, 2, 2), target: (0, 0, 0), width: {w}, height: 4),
               environment: (path: "envmaps/sky.exr"), objects: [(mesh: "meshes/plane.obj")])"#
        )
    };
    let a = write(scene_dir.path(), "a.ron", &text(4));
    let b = write(scene_dir.path(), "b.ron", &text(6));
    let broken = write(scene_dir.path(), "broken.ron", "(version: 1,");
    let out = fiv()
        .args(["render", "-q", "-o"])
        .arg(dir.path())
        .args([&a, &broken, &b])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        fiv::output::read_exr(&dir.path().join("a.exr"))
            .unwrap()
            .width
            == 4
    );
    assert!(
        fiv::output::read_exr(&dir.path().join("b.exr"))
            .unwrap()
            .width
            == 6
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("error: {}:1:", broken.display())),
        "{stderr}"
    );
    assert!(stderr.contains("error: 1 of 3 scenes failed"), "{stderr}");
}

#[test]
fn failure_is_one_line_with_exit_code_1() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(
        dir.path(),
        "bad.ron",
        "(version: 1, camera: (origin: (0, 1, 3), target: (0, 0, 0), zoom: 2))",
    );
    let out = fiv().args(["render", "-q"]).arg(&scene).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr,
        format!(
            "error: {}:1:61: unknown field `zoom` in `camera`; expected one of: origin, target, up, fov, width, height, animation\n",
            scene.display()
        )
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn inspect_reports_counts() {
    let out = fiv()
        .args(["inspect", "scenes/meshes/bunny.obj"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("34978 vertices, 69451 triangles (1113 unreferenced"),
        "{text}"
    );
    // 144 of the file's 34,834 used vertices sit on creases sharper than 80°.
    assert!(
        text.contains("34978 normals computed, 144 vertices split on their creases"),
        "{text}"
    );
    let out = fiv()
        .args(["inspect", "scenes/envmaps/venice_sunset_1k.hdr"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("lat-long 1024x512"));
}

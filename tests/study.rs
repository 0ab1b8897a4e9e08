//! `fiv study`: the sweep's points, what they measure, resuming from the cache, the charts.

mod common;

use std::process::Command;

use common::*;

fn study(out: &std::path::Path, cache: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fiv"))
        .args([
            "study",
            "-q",
            "--backend",
            "cpu",
            "--grids",
            "32x17x15,64x33x15",
            "--cache-dir",
        ])
        .arg(cache)
        .arg("-o")
        .arg(out)
        .arg(scenes().join("tiny.ron"))
        .output()
        .unwrap()
}

#[test]
fn sweeps_measures_resumes_and_draws() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, cache) = (tmp.path().join("study"), tmp.path().join("cache"));
    let first = study(&out, &cache);
    let stderr = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{stderr}");
    let csv = std::fs::read_to_string(out.join("tiny.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], fiv::study::CSV_HEADER);
    // 2 grids × {F32, F16} × {RawDot, CapClip, CapFit}; one occluder, so one overlap mode.
    assert_eq!(lines.len(), 1 + 12, "{csv}");
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| lines[0].split(',').position(|c| c == name).unwrap();
    for r in &rows {
        assert_eq!(r[col("scene")], "tiny");
        let nrmse: f64 = r[col("nrmse_hdr")].parse().unwrap();
        assert!(nrmse > 0.0 && nrmse < 0.05, "{r:?}");
        for c in [
            "flip_global",
            "flip_local",
            "flip_selective",
            "cpu_frame_ms",
            "bake_s",
        ] {
            let v: f64 = r[col(c)].parse().unwrap();
            assert!(v > 0.0 && v.is_finite(), "{c} in {r:?}");
        }
        // --backend cpu: no GPU frame time, and the column says so by being empty.
        assert_eq!(r[col("gpu_frame_ms")], "");
        // 36 B a sample in f32, 18 in f16 (one occluder grid), of the shells some receiver
        // reaches: at most the nominal size, and most of it here.
        let samples: f64 = r[col("samples")].parse().unwrap();
        let mib: f64 = r[col("grid_mib")].parse().unwrap();
        // CapFit's grids hold 12 values a sample (the blocked radiance), the others 9.
        let values = if r[col("partial")] == "CapFit" {
            12.0
        } else {
            9.0
        };
        let per_sample = values * if r[col("storage")] == "F32" { 4.0 } else { 2.0 };
        let nominal = samples * per_sample / 1048576.0;
        assert!(mib <= nominal + 1e-6 && mib > 0.7 * nominal, "{r:?}");
    }
    let mib = |grid: &str, storage: &str| -> f64 {
        rows.iter()
            .find(|r| {
                r[col("grid")] == grid
                    && r[col("storage")] == storage
                    && r[col("partial")] == "CapClip"
            })
            .unwrap()[col("grid_mib")]
        .parse()
        .unwrap()
    };
    assert!((mib("64x33x15", "F32") - 2.0 * mib("64x33x15", "F16")).abs() < 1e-5);
    // f16 rounding changes the image a little, never much.
    let err = |grid: &str, storage: &str, partial: &str| -> f64 {
        rows.iter()
            .find(|r| {
                r[col("grid")] == grid
                    && r[col("storage")] == storage
                    && r[col("partial")] == partial
            })
            .unwrap()[col("nrmse_hdr")]
        .parse()
        .unwrap()
    };
    let (e32, e16) = (
        err("64x33x15", "F32", "CapClip"),
        err("64x33x15", "F16", "CapClip"),
    );
    assert!((e32 - e16).abs() < 0.1 * e32, "f32 {e32} vs f16 {e16}");
    // The f16 point reuses the f32 bake: the same bake time.
    let bake = |storage: &str| -> String {
        rows.iter()
            .find(|r| r[col("grid")] == "32x17x15" && r[col("storage")] == storage)
            .unwrap()[col("bake_s")]
        .to_string()
    };
    assert_eq!(bake("F32"), bake("F16"));
    // Charts: an SVG document and a PNG of the figure's size.
    let svg = std::fs::read_to_string(out.join("tiny.svg")).unwrap();
    assert!(
        svg.contains("<svg") && svg.contains("Pareto front"),
        "SVG without a front"
    );
    let png = image::open(out.join("tiny.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1200, 860));
    assert!(out.join("study.csv").exists());

    // Resumed: every point comes from the cache, with the same figures.
    let second = study(&out, &cache);
    assert!(second.status.success());
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(stderr.matches("(cached)").count(), 12, "{stderr}");
    assert_eq!(std::fs::read_to_string(out.join("tiny.csv")).unwrap(), csv);
}

#[test]
fn a_bad_grid_list_names_the_size() {
    let out = Command::new(env!("CARGO_BIN_EXE_fiv"))
        .args(["study", "--grids", "32x17x15,64x30x15"])
        .arg(scenes().join("tiny.ron"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("grid φ must be θ/2 + 1 = 33 (poles included), found 30"),
        "{stderr}"
    );
}

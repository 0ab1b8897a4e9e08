//! Tone-mapping benchmark (issues #5, #16): for each HDR photograph, the global (GTM), local
//! (LTM) and selective (STM) Reinhard operators on the CPU and on the GPU path (when an adapter
//! exists) — time per image (CPU: best of 10 calls, the operators in turn; GPU: best of 3) and
//! quality of GTM and STM against LTM by FLIP (mean, share of pixels above 0.1) — for the
//! selective operator's two detectors side by side: the departure detector (the default) and
//! the thesis's Sobel one. Also the mask's coverage, the coverage an oracle would need (tiles
//! where the exact local result departs from the global one by more than the tolerance), and
//! the thesis's Gain = speed / error. Checks the targets:
//! STM at least 2.5× faster than LTM, and STM's share above 0.1 at most a third of GTM's.
//!
//! `cargo bench --bench tonemap` runs the photographs shipped in `scenes/photos/`; give other
//! files as arguments to add them, `--tolerance T[,T..]` to sweep the departure detector's
//! tolerance, `--threshold T --dilate D --feather F` for other Sobel settings, `--cpu` to leave
//! the GPU path out.

mod common;
use common::{arg, list_arg};

use std::path::PathBuf;
use std::time::Instant;

use fiv::hdr::{luminance, HdrImage};
use fiv::metrics::flip;
use fiv::tonemap::blur::TILE;
use fiv::tonemap::departure::departure;
use fiv::tonemap::gpu::GpuTonemapper;
use fiv::tonemap::selective::Detector;
use fiv::tonemap::{tonemap, Operator, ToneMapped, TonemapParams};

/// Rounds of [`best_of`]: each operator's best time over this many calls.
const ROUNDS: usize = 10;

/// Each of `params`' result and its best time over [`ROUNDS`] calls, the operators taken in
/// turn within each round, so that these shared cores' drift falls on all of them alike (the
/// ratio between two operators is what the targets read).
fn best_of(image: &HdrImage, params: &[TonemapParams]) -> Vec<(ToneMapped, f64)> {
    let mut best = vec![f64::INFINITY; params.len()];
    let mut out: Vec<Option<ToneMapped>> = params.iter().map(|_| None).collect();
    for _ in 0..ROUNDS {
        for ((p, b), o) in params.iter().zip(&mut best).zip(&mut out) {
            let t = Instant::now();
            let r = tonemap(image, p);
            *b = b.min(t.elapsed().as_secs_f64());
            *o = Some(r);
        }
    }
    out.into_iter()
        .zip(best)
        .map(|(o, b)| (o.expect("a round ran"), b))
        .collect()
}

/// GPU time, best of 3 after a warm-up, upload and readback included.
fn gpu_time(m: &GpuTonemapper, image: &HdrImage, p: &TonemapParams) -> f64 {
    m.tonemap(image, p).expect("GPU tone mapping");
    (0..3)
        .map(|_| {
            let t = Instant::now();
            m.tonemap(image, p).expect("GPU tone mapping");
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Share of tiles holding a pixel where the local result departs from the global one by more
/// than `tolerance` (what a perfect departure detector would flag).
fn oracle_coverage(local: &HdrImage, global: &HdrImage, tolerance: f32) -> f32 {
    let (w, h) = (local.width, local.height);
    let (across, down) = (w.div_ceil(TILE), h.div_ceil(TILE));
    let mut on = vec![false; across * down];
    for (i, (a, b)) in local.pixels.iter().zip(&global.pixels).enumerate() {
        if departure(luminance(*a), luminance(*b)) > tolerance {
            on[(i / w / TILE) * across + (i % w) / TILE] = true;
        }
    }
    on.iter().filter(|&&b| b).count() as f32 / on.len().max(1) as f32
}

struct Row {
    speedup: f64,
    share: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut base = TonemapParams::default();
    let s = &mut base.selective;
    s.threshold = arg(&args, "--threshold", s.threshold);
    s.dilate = arg(&args, "--dilate", s.dilate);
    s.feather = arg(&args, "--feather", s.feather);
    let tolerances: Vec<f32> = list_arg(&args, "--tolerance", &s.tolerance.to_string());
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("scenes/photos"))
        .expect("scenes/photos")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("exr" | "hdr")))
        .collect();
    files.sort();
    let mut skip = false;
    for a in &args {
        if skip {
            skip = false;
        } else if a.starts_with("--") {
            skip = !matches!(a.as_str(), "--bench" | "--cpu");
        } else {
            files.push(PathBuf::from(a));
        }
    }
    println!(
        "departure detector: tolerance {tolerances:?} (display-value departure), reduction {}x; Sobel detector: threshold {} (log10 luminance per pixel), dilation {} px, feather σ {} px",
        fiv::tonemap::departure::REDUCTION,
        base.selective.threshold,
        base.selective.dilate,
        base.selective.feather
    );
    let ctx = if args.iter().any(|a| a == "--cpu") {
        Err("--cpu".to_string())
    } else {
        fiv::gpu::GpuContext::new().map_err(|e| e.to_string())
    };
    let gpu = match &ctx {
        Ok(c) => {
            println!("GPU path: {}", c.describe());
            Some(GpuTonemapper::new(c).expect("GPU tone mapper"))
        }
        Err(e) => {
            println!("GPU path: none ({e})");
            None
        }
    };
    println!();
    println!("| image | size | detector | GTM (s) | STM (s) | LTM (s) | STM speed-up vs LTM | GPU GTM / STM / LTM (s) | GPU STM speed-up | mask tiles | oracle tiles | GTM FLIP mean | GTM FLIP > 0.1 | STM FLIP mean | STM FLIP > 0.1 | STM share ÷ GTM's | Gain GTM | Gain STM | Gain LTM |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut rows: Vec<(String, String, Row)> = Vec::new();
    for path in &files {
        let name = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let map = fiv::import::read_hdr_image(path).expect("HDR image");
        let image = HdrImage {
            width: map.width,
            height: map.height,
            pixels: map.texels,
        };
        let op = |operator| TonemapParams { operator, ..base };
        let gpu_gl = gpu.as_ref().map(|m| {
            (
                gpu_time(m, &image, &op(Operator::Global)),
                gpu_time(m, &image, &op(Operator::Local)),
            )
        });
        let mut settings: Vec<(String, TonemapParams, f32)> = tolerances
            .iter()
            .map(|&t| {
                let mut p = op(Operator::Selective);
                p.selective.detector = Detector::Departure;
                p.selective.tolerance = t;
                (format!("departure τ {t}"), p, t)
            })
            .collect();
        let mut sobel = op(Operator::Selective);
        sobel.selective.detector = Detector::Sobel;
        settings.push(("Sobel".into(), sobel, f32::NAN));
        let mut params = vec![op(Operator::Global), op(Operator::Local)];
        params.extend(settings.iter().map(|(_, p, _)| *p));
        let mut timed = best_of(&image, &params).into_iter();
        let (g, tg) = timed.next().expect("the global operator's");
        let (l, tl) = timed.next().expect("the local operator's");
        let fg = flip(&l.display, &g.display).expect("flip");
        for ((label, p, tolerance), (s, ts)) in settings.into_iter().zip(timed) {
            let gpu_s = gpu.as_ref().map(|m| gpu_time(m, &image, &p));
            let fs = flip(&l.display, &s.display).expect("flip");
            // Gain = fps / error %, the thesis's figure of merit; LTM is the reference (error 0),
            // so its Gain is given against GTM's error level for scale: fps / GTM%.
            let pct = |x: f32| (100.0 * x as f64).max(1e-3);
            let speedup = tl / ts;
            let share = fs.above_0_1 as f64 / (fg.above_0_1 as f64).max(1e-9);
            let oracle = if tolerance.is_nan() {
                "–".to_string()
            } else {
                format!(
                    "{:.0} %",
                    100.0 * oracle_coverage(&l.display, &g.display, tolerance)
                )
            };
            println!(
                "| {name} | {}×{} | {label} | {tg:.3} | {ts:.3} | {tl:.3} | ×{speedup:.2} | {} | {} | {:.0} % | {oracle} | {:.4} | {:.1} % | {:.4} | {:.1} % | {share:.2} | {:.0} | {:.0} | {:.0} |",
                image.width,
                image.height,
                match (gpu_gl, gpu_s) {
                    (Some((g, l)), Some(s)) => format!("{g:.3} / {s:.3} / {l:.3}"),
                    _ => "–".into(),
                },
                match (gpu_gl, gpu_s) {
                    (Some((_, l)), Some(s)) => format!("×{:.2}", l / s),
                    _ => "–".into(),
                },
                100.0 * s.local_fraction,
                fg.mean,
                100.0 * fg.above_0_1,
                fs.mean,
                100.0 * fs.above_0_1,
                1.0 / tg / pct(fg.above_0_1),
                1.0 / ts / pct(fs.above_0_1),
                1.0 / tl / pct(fg.above_0_1),
            );
            rows.push((name.clone(), label, Row { speedup, share }));
        }
    }
    let ok = |b: bool| if b { "met" } else { "MISSED" };
    println!();
    let mut labels: Vec<&String> = rows.iter().map(|(_, l, _)| l).collect();
    labels.dedup();
    labels.sort();
    labels.dedup();
    for label in labels {
        let of: Vec<&Row> = rows
            .iter()
            .filter(|(_, l, _)| l == label)
            .map(|(_, _, r)| r)
            .collect();
        let worst_speedup = of.iter().map(|r| r.speedup).fold(f64::INFINITY, f64::min);
        let worst_share = of.iter().map(|r| r.share).fold(0.0, f64::max);
        let both: Vec<&str> = rows
            .iter()
            .filter(|(_, l, r)| l == label && r.speedup >= 2.5 && r.share <= 1.0 / 3.0)
            .map(|(n, _, _)| n.as_str())
            .collect();
        println!(
            "targets, {label}: STM ≥ 2.5× faster than LTM: worst ×{worst_speedup:.2} ({}); STM's FLIP > 0.1 share ≤ 1/3 of GTM's: worst {worst_share:.2} of GTM's ({}); both met on: {}",
            ok(worst_speedup >= 2.5),
            ok(worst_share <= 1.0 / 3.0),
            if both.is_empty() { "none".to_string() } else { both.join(", ") }
        );
    }
}

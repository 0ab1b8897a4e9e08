//! Tone-mapping benchmark (issue: tone mapping): for each HDR photograph, the global (GTM),
//! local (LTM) and selective (STM) Reinhard operators on the CPU and on the GPU path (when an
//! adapter exists) — time per image (best of 3)
//! and quality of GTM and STM against LTM by FLIP (mean, share of pixels above 0.1) — with the
//! STM mask's coverage and the thesis's Gain = speed / error. Checks the targets: STM at least
//! 2.5× faster than LTM, and STM's share above 0.1 at most a third of GTM's.
//!
//! `cargo bench --bench tonemap` runs the photographs shipped in `scenes/photos/`; give other
//! files as arguments to add them, and `--threshold T --dilate D --feather F` to try other mask
//! settings (defaults: the operator's).

use std::path::PathBuf;
use std::time::Instant;

use fiv::hdr::HdrImage;
use fiv::metrics::flip;
use fiv::tonemap::{tonemap, Operator, ToneMapped, TonemapParams};

fn best_of_3(image: &HdrImage, p: &TonemapParams) -> (ToneMapped, f64) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let t = Instant::now();
        let r = tonemap(image, p);
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (out.expect("three runs"), best)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse::<f32>().ok())
    };
    let mut base = TonemapParams::default();
    if let Some(t) = value("--threshold") {
        base.selective.threshold = t;
    }
    if let Some(d) = value("--dilate") {
        base.selective.dilate = d as usize;
    }
    if let Some(f) = value("--feather") {
        base.selective.feather = f;
    }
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
            skip = a != "--bench";
        } else {
            files.push(PathBuf::from(a));
        }
    }
    println!(
        "mask: threshold {} (log10 luminance per pixel), dilation {} px, feather σ {} px",
        base.selective.threshold, base.selective.dilate, base.selective.feather
    );
    let ctx = fiv::render::gpu::GpuContext::new();
    let gpu = match &ctx {
        Ok(c) => {
            println!("GPU path: {}", c.describe());
            Some(fiv::tonemap::gpu::GpuTonemapper::new(c).expect("GPU tone mapper"))
        }
        Err(e) => {
            println!("GPU path: none ({e})");
            None
        }
    };
    println!();
    println!("| image | size | GTM (s) | STM (s) | LTM (s) | STM speed-up vs LTM | GPU GTM / STM / LTM (s) | GPU STM speed-up | mask tiles | mask pixels | GTM FLIP mean | GTM FLIP > 0.1 | STM FLIP mean | STM FLIP > 0.1 | Gain GTM | Gain STM | Gain LTM |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let (mut worst_speedup, mut worst_share) = (f64::INFINITY, 0.0f64);
    for path in &files {
        let map = fiv::import::read_hdr_image(path).expect("HDR image");
        let image = HdrImage {
            width: map.width,
            height: map.height,
            pixels: map.texels,
        };
        let op = |operator| TonemapParams { operator, ..base };
        let (g, tg) = best_of_3(&image, &op(Operator::Global));
        let (s, ts) = best_of_3(&image, &op(Operator::Selective));
        let (l, tl) = best_of_3(&image, &op(Operator::Local));
        // GPU path: best of 3 after a warm-up, upload and readback included.
        let gpu_times = gpu.as_ref().map(|m| {
            let time = |operator| {
                let p = op(operator);
                m.tonemap(&image, &p).expect("GPU tone mapping");
                (0..3)
                    .map(|_| {
                        let t = Instant::now();
                        m.tonemap(&image, &p).expect("GPU tone mapping");
                        t.elapsed().as_secs_f64()
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            (
                time(Operator::Global),
                time(Operator::Selective),
                time(Operator::Local),
            )
        });
        let fg = flip(&l.display, &g.display).expect("flip");
        let fs = flip(&l.display, &s.display).expect("flip");
        let mask_pixels = s.mask.as_ref().map_or(0.0, |m| {
            m.data.iter().filter(|&&v| v > 0.0).count() as f32 / m.data.len() as f32
        });
        // Gain = fps / error %, the thesis's figure of merit; LTM is the reference (error 0), so
        // its Gain is given against GTM's error level for scale: fps / GTM%.
        let pct = |x: f32| (100.0 * x as f64).max(1e-3);
        let speedup = tl / ts;
        let share = fs.above_0_1 as f64 / (fg.above_0_1 as f64).max(1e-9);
        worst_speedup = worst_speedup.min(speedup);
        worst_share = worst_share.max(share);
        println!(
            "| {} | {}×{} | {tg:.3} | {ts:.3} | {tl:.3} | ×{speedup:.2} | {} | {} | {:.0} % | {:.0} % | {:.4} | {:.1} % | {:.4} | {:.1} % | {:.0} | {:.0} | {:.0} |",
            path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            image.width,
            image.height,
            gpu_times.map_or("–".into(), |(g, s, l)| format!("{g:.3} / {s:.3} / {l:.3}")),
            gpu_times.map_or("–".into(), |(_, s, l)| format!("×{:.2}", l / s)),
            100.0 * s.local_fraction,
            100.0 * mask_pixels,
            fg.mean,
            100.0 * fg.above_0_1,
            fs.mean,
            100.0 * fs.above_0_1,
            1.0 / tg / pct(fg.above_0_1),
            1.0 / ts / pct(fs.above_0_1),
            1.0 / tl / pct(fg.above_0_1),
        );
    }
    let ok = |b: bool| if b { "met" } else { "MISSED" };
    println!();
    println!(
        "targets: STM ≥ 2.5× faster than LTM: worst ×{worst_speedup:.2} ({}); STM's FLIP > 0.1 share ≤ 1/3 of GTM's: worst {:.2} of GTM's ({})",
        ok(worst_speedup >= 2.5),
        worst_share,
        ok(worst_share <= 1.0 / 3.0)
    );
}

//! Progress bars and the one-line reports every command prints about cached assets.

use indicatif::{ProgressBar, ProgressStyle};

use fiv::assets::{AssetJob, AssetReport, Outcome, Skipped};
use fiv::pipeline::BakeObserver;

pub(crate) fn row_bar(quiet: bool, rows: usize, message: String) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(rows as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} rows, {elapsed} (eta {eta})")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(message);
    bar
}

/// The bar of a sequence: frames done of all.
pub(crate) fn frame_bar(quiet: bool, frames: usize, message: String) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(frames as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] frame {pos}/{len}, {elapsed} (eta {eta})")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(message);
    bar
}

/// The overall bar of a batch: scenes done of all.
pub(crate) fn scene_bar(quiet: bool, scenes: usize) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(scenes as u64);
    bar.set_style(
        ProgressStyle::with_template("scenes [{bar:40}] {pos}/{len}, {elapsed}: {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar
}

pub(crate) fn bars(quiet: bool) -> Bars {
    Bars {
        quiet,
        bar: std::sync::Mutex::new(ProgressBar::hidden()),
    }
}

pub(crate) fn describe(report: &AssetReport) -> String {
    let size = format_bytes(report.bytes);
    match &report.outcome {
        Outcome::Reused => format!("reused {} ({size})", report.name),
        Outcome::Baked { reason, stats } => {
            let rays = if stats.rays > 0 {
                format!(
                    ", {:.3e} rays, {:.3e} rays/s",
                    stats.rays as f64,
                    stats.rays_per_second()
                )
            } else {
                String::new()
            };
            format!(
                "baked {} in {:.2} s ({size}{rays}) because: {reason}",
                report.name, stats.seconds
            )
        }
    }
}

/// `skipped <what> (<size> not baked): <why>`.
pub(crate) fn describe_skipped(s: &Skipped) -> String {
    format!(
        "skipped {} ({} not baked): {}",
        s.what,
        format_bytes(s.bytes),
        s.why
    )
}

pub(crate) fn format_bytes(b: u64) -> String {
    if b >= 1 << 20 {
        format!("{:.2} MiB", b as f64 / (1u64 << 20) as f64)
    } else if b >= 1 << 10 {
        format!("{:.1} KiB", b as f64 / 1024.0)
    } else {
        format!("{b} B")
    }
}

/// One progress bar per asset, named after it.
pub(crate) struct Bars {
    quiet: bool,
    bar: std::sync::Mutex<ProgressBar>,
}

impl BakeObserver for Bars {
    fn start(&self, job: &AssetJob, units: u64) {
        let bar = if self.quiet {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::new(units);
            b.set_style(
                ProgressStyle::with_template("{msg} [{bar:30}] {percent}% {elapsed} (eta {eta})")
                    .expect("static template")
                    .progress_chars("=> "),
            );
            b.set_message(job.name.clone());
            b
        };
        *self.bar.lock().expect("bar") = bar;
    }
    fn progress(&self, units: u64) {
        self.bar.lock().expect("bar").inc(units);
    }
    fn finish(&self, report: &AssetReport) {
        let bar = self.bar.lock().expect("bar");
        bar.finish_and_clear();
        bar.println(describe(report));
        // Without a terminal indicatif prints nothing: bakes, and `Auto`'s choice (the render
        // log must say which grid it used), still go to stderr.
        if bar.is_hidden() && (!matches!(report.outcome, Outcome::Reused) || report.auto.is_some())
        {
            eprintln!("{}", describe(report));
        }
    }
}

/// Says what a write replaced that fiv had not written.
pub(crate) fn report_replaced(written: &fiv::output::Written) {
    for r in &written.replaced {
        eprintln!("note: {r}");
    }
}

/// Whether `-v` asked for every region light extraction looked at.
static VERBOSE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Sets what [`print_lights`] says, once, from the command line.
pub(crate) fn set_verbose(verbose: bool) {
    VERBOSE.store(verbose, std::sync::atomic::Ordering::Relaxed);
}

/// What light extraction split off the scene's map (stderr, with the warnings): one line, or
/// under `-v` every region it looked at and why it stopped.
pub(crate) fn print_lights(prepared: &fiv::pipeline::PreparedScene) {
    let extraction = &prepared.extraction;
    if extraction.candidates.is_empty() {
        return;
    }
    let map = prepared.scene.environment.display();
    if VERBOSE.load(std::sync::atomic::Ordering::Relaxed) {
        for line in extraction.summary() {
            eprintln!("{map}: {line}");
        }
        return;
    }
    eprintln!("{map}: {}", lights_line(extraction));
}

/// The one-line account of an extraction: the lights split off, and how many regions stayed.
fn lights_line(extraction: &fiv::env::Extraction) -> String {
    let kept: Vec<String> = (extraction.candidates.iter())
        .filter(|c| c.kept)
        .map(|c| {
            let d = c.light.direction;
            format!(
                "elevation {:.1}° azimuth {:.1}°, radius {:.2}°, {:.0} % of the irradiance facing it",
                d.y.clamp(-1.0, 1.0).asin().to_degrees(),
                d.x.atan2(-d.z).to_degrees(),
                c.light.radius.to_degrees(),
                100.0 * c.share
            )
        })
        .collect();
    let left = extraction.candidates.len() - kept.len();
    let lights = match kept.len() {
        0 => "no light split off".to_string(),
        1 => format!("1 light split off ({})", kept[0]),
        n => format!("{n} lights split off ({})", kept.join("; ")),
    };
    match left {
        0 => lights,
        _ => format!(
            "{lights}; {left} region{} left in the map (-v lists them)",
            if left == 1 { "" } else { "s" }
        ),
    }
}

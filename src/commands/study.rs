//! `fiv study SCENE... [-o DIR]`: sweep grid sizes, storage and partial/overlap modes, measure
//! memory, bake time, frame times and errors, and write a CSV and charts per scene.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use super::device::LazyDevice;
use fiv::assets::AssetCache;
use fiv::pipeline::SizeOverride;
use fiv::render::Backend;
use fiv::scene::GridSize;
use fiv::study::{charts, to_csv, Row, Study, StudyObserver, Sweep};

pub(crate) struct StudyArgs<'a> {
    pub scenes: &'a [PathBuf],
    pub output: &'a Path,
    pub grids: Option<Vec<GridSize>>,
    pub size: SizeOverride,
    pub quiet: bool,
}

struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A line above the bar; straight to stderr when the bar is hidden (not a terminal, or -q
    /// is not given but output is piped), where indicatif would drop it.
    fn say(&self, line: String) {
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }
}

impl StudyObserver for Progress {
    fn scene(&self, scene: &str, points: usize, cached: usize) {
        self.bar.set_length(points as u64);
        self.bar.set_position(0);
        self.bar
            .set_message(format!("{scene} ({cached} of {points} points cached)"));
    }
    fn step(&self, what: &str) {
        self.bar.set_message(what.to_string());
    }
    fn point(&self, row: &Row, reused: bool) {
        self.bar.inc(1);
        let m = &row.measured;
        self.say(format!(
            "{} {}: NRMSE {:.4}, {:.2} MiB, bake {}, CPU {:.1} ms, GPU {}{}",
            row.scene,
            row.point.describe(),
            m.nrmse_hdr,
            m.grid_mib,
            m.bake_seconds
                .map_or_else(|| "?".to_string(), |s| format!("{s:.1} s")),
            m.cpu_frame_ms,
            m.gpu_frame_ms
                .map_or_else(|| "-".to_string(), |g| format!("{g:.1} ms")),
            if reused { " (cached)" } else { "" },
        ));
    }
}

pub(crate) fn study(args: &StudyArgs, cache_dir: &Path, backend: Backend) -> Result<()> {
    let assets = AssetCache::open(cache_dir)?;
    let device = LazyDevice::new(backend);
    let gpu = device.get()?.gpu.as_ref();
    std::fs::create_dir_all(args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{msg}\n[{bar:40}] {pos}/{len} points, {elapsed} (eta {eta})",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        bar
    };
    let progress = Progress { bar };
    let study = Study {
        assets: &assets,
        gpu,
        size: args.size,
    };
    let mut all = Vec::new();
    for scene in args.scenes {
        let grids = args.grids.clone();
        let rows = study
            .run_scene(scene, |s| Sweep::for_scene(s, grids), &progress)
            .with_context(|| format!("studying {}", scene.display()))?;
        let name = rows
            .first()
            .map_or_else(|| "scene".to_string(), |r| r.scene.clone());
        let base = args.output.join(&name);
        let mut csv = base.as_os_str().to_os_string();
        csv.push(".csv");
        let csv = PathBuf::from(csv);
        write(&csv, &to_csv(&rows))?;
        let [svg, png] = charts::draw(&rows, &format!("fiv study: {name}"), &base)?;
        progress.say(format!(
            "{name}: {} points -> {}, {}, {}",
            rows.len(),
            csv.display(),
            svg.display(),
            png.display()
        ));
        all.extend(rows);
    }
    progress.bar.finish_and_clear();
    let table = args.output.join("study.csv");
    write(&table, &to_csv(&all))?;
    println!("{} points -> {}", all.len(), table.display());
    Ok(())
}

/// Writes through a temporary file and a rename, so an interrupted study leaves no half CSV.
fn write(path: &Path, text: &str) -> Result<()> {
    super::progress::report_replaced(&fiv::output::write_files(&[(path, text.as_bytes())])?);
    Ok(())
}

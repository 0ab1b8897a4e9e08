//! `fiv render --frames`: the frames of a scene's animation, numbered, from one import, one
//! bake and one set of mesh BVHs; each frame places what moved and renders.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use super::batch::Shard;
use super::device::LazyDevice;
use super::progress::{bars, describe, describe_skipped};
use crate::{Method, RenderArgs};
use fiv::assets::{AssetCache, Outcome};
use fiv::output::naming::{frame_files, sequence_frame_base, Inputs};
use fiv::pipeline::{prepare, write_sequence_frame, SizeOverride};
use fiv::render::cpu::GroundTruthOptions;
use fiv::scene::animation::TimeRange;
use fiv::scene::load_scene;
use fiv::tonemap::temporal::{Adaptation, AdaptiveExposure};

/// Which frames `--frames` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FrameSelection {
    /// Every frame of the scene's time range.
    All,
    /// Frames `first` to `last`, both included, every `step`-th.
    Range { first: u64, last: u64, step: u64 },
}

/// `--frames A..B` (both included, as Blender counts), `A..B:STEP`, `A` (one frame), or `all`.
pub(crate) fn parse_frames(s: &str) -> Result<FrameSelection, String> {
    let s = s.trim();
    if s == "all" {
        return Ok(FrameSelection::All);
    }
    let number = |v: &str| {
        v.trim().parse::<u64>().map_err(|_| {
            format!("`{v}` in `{s}` is not a frame number; expected A..B[:STEP], A or all")
        })
    };
    let (range, step) = match s.split_once(':') {
        Some((r, step)) => (r, number(step)?),
        None => (s, 1),
    };
    let (first, last) = match range.split_once("..") {
        Some((a, b)) => (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?),
        None => (number(range)?, number(range)?),
    };
    if step == 0 {
        return Err(format!("`{s}`: expected a step of at least 1"));
    }
    if last < first {
        return Err(format!(
            "`{s}`: expected the last frame ({last}) at or after the first ({first})"
        ));
    }
    if (last - first) / step >= fiv::scene::animation::MAX_FRAMES {
        return Err(format!(
            "`{s}`: expected at most {} frames",
            fiv::scene::animation::MAX_FRAMES
        ));
    }
    Ok(FrameSelection::Range { first, last, step })
}

impl FrameSelection {
    /// The frame numbers selected of `range`.
    fn frames(self, range: &TimeRange) -> Vec<u64> {
        match self {
            FrameSelection::All => (0..=range.last_frame()).collect(),
            FrameSelection::Range { first, last, step } => {
                (first..=last).step_by(step as usize).collect()
            }
        }
    }
}

/// Shard `i/n` of a sequence's frames: the `i`-th of `n` runs of consecutive frames, as even
/// as they divide (consecutive, so that each shard's exposure adapts over frames that follow one
/// another).
pub(crate) fn shard_frames(frames: Vec<u64>, shard: Option<Shard>) -> Vec<u64> {
    match shard {
        None => frames,
        Some(s) => {
            let n = frames.len();
            let (from, to) = (s.index * n / s.count, (s.index + 1) * n / s.count);
            frames[from..to].to_vec()
        }
    }
}

/// Renders the frames `selection` picks of `scene_path`'s animation to numbered files at
/// `base` ([`sequence_frame_base`]); with `shard`, only its run of them. Returns the first
/// frame's EXR.
pub(crate) fn render_sequence(
    args: &RenderArgs,
    (scene_path, base): (&Path, &Path),
    selection: FrameSelection,
    run_inputs: &Inputs,
    assets: &AssetCache,
    device: &LazyDevice,
    quiet: bool,
) -> Result<Option<PathBuf>> {
    let start = std::time::Instant::now();
    // Prepared first: a mesh file's own animations give the scene its time range too.
    let mut prepared = prepare(load_scene(scene_path)?, Some(assets))?;
    let Some(range) = prepared.scene.time else {
        bail!(
            "{}: --frames: the scene has no `time` and nothing in it is keyed; expected a \
             `time: (start, end, fps)` or an `animation` (or render it without --frames)",
            scene_path.display()
        );
    };
    let frames = shard_frames(selection.frames(&range), args.shard);
    if frames.is_empty() {
        eprintln!(
            "note: {}: this shard has none of the frames",
            scene_path.display()
        );
        return Ok(None);
    }
    let own_inputs = Inputs::new(&prepared.input_files());
    let inputs = [run_inputs, &own_inputs];
    let bases: Vec<PathBuf> = frames
        .iter()
        .map(|&k| sequence_frame_base(base, k))
        .collect();
    let files: Vec<PathBuf> = bases.iter().flat_map(|b| frame_files(b)).collect();
    let file_refs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    for set in inputs {
        set.refuse(&file_refs)?;
    }
    for w in &prepared.warnings {
        eprintln!("warning: {}", super::terminal_safe(w));
    }
    if !quiet {
        super::progress::print_lights(&prepared);
    }
    for report in &prepared.assets {
        if !quiet || !matches!(report.outcome, Outcome::Reused) {
            eprintln!("{}", describe(report));
        }
    }
    let size = SizeOverride {
        width: args.width,
        height: args.height,
    };
    let options = GroundTruthOptions {
        samples_per_axis: args.spp_axis as usize,
        cube_size: args.gt_cube.map(|n| n as usize),
        ..GroundTruthOptions::default()
    };
    let mut fiv = match args.method {
        Method::Fiv => {
            let fiv = prepared.fiv_assets(assets, &bars(quiet))?;
            if !quiet {
                for s in &fiv.skipped {
                    eprintln!("{}", describe_skipped(s));
                }
            }
            Some(fiv)
        }
        Method::Gt => None,
    };
    let device = match args.method {
        Method::Fiv => Some(device.get()?),
        Method::Gt => None,
    };
    let mut renderer = fiv::pipeline::SequenceRenderer::default();
    let setup = start.elapsed().as_secs_f64();
    let bar = super::progress::frame_bar(quiet, frames.len(), scene_path.display().to_string());
    // The exposure adapts from frame to frame as the window's does: a frame's own log-average
    // would make the brightness pump as objects cross the view.
    let mut exposure = AdaptiveExposure::new(Adaptation::default());
    let mut render_seconds = 0.0;
    for (&k, frame_base) in frames.iter().zip(&bases) {
        let t = range.time_of(k);
        prepared.set_time(t)?;
        let camera = prepared.camera(size)?;
        let frame_start = std::time::Instant::now();
        let image = match (&mut fiv, device) {
            (Some(fiv), Some(device)) => {
                fiv.follow(&prepared);
                renderer.render(&prepared, device, &camera, fiv)?.0
            }
            _ => prepared.render_ground_truth(&camera, options, &|_| {}).0,
        };
        render_seconds += frame_start.elapsed().as_secs_f64();
        let written = write_sequence_frame(
            frame_base,
            &image,
            &prepared.scene.desc.tonemap,
            &mut exposure,
            &inputs,
        )?;
        super::progress::report_replaced(&written);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let what = match (args.method, device) {
        (Method::Fiv, Some(d)) => format!("fiv ({})", d.describe()),
        _ => "gt".to_string(),
    };
    let [first, _] = frame_files(&bases[0]);
    let [last, _] = frame_files(&bases[bases.len() - 1]);
    println!(
        "{}: {} frame{} ({what}, {} triangles, t = {:.3} .. {:.3} s at {} fps): setup {:.2} s, \
         render {:.3} s ({:.1} ms a frame) -> {} .. {}",
        scene_path.display(),
        frames.len(),
        if frames.len() == 1 { "" } else { "s" },
        prepared.geometry.triangle_count(),
        range.time_of(frames[0]),
        range.time_of(frames[frames.len() - 1]),
        range.fps,
        setup,
        render_seconds,
        1e3 * render_seconds / frames.len() as f64,
        first.display(),
        last.display(),
    );
    Ok(Some(first))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_selections_parse_and_shard_into_runs() {
        assert_eq!(parse_frames("all"), Ok(FrameSelection::All));
        assert_eq!(
            parse_frames("3..10:2"),
            Ok(FrameSelection::Range {
                first: 3,
                last: 10,
                step: 2
            })
        );
        assert_eq!(
            parse_frames("5"),
            Ok(FrameSelection::Range {
                first: 5,
                last: 5,
                step: 1
            })
        );
        assert_eq!(parse_frames("0..=4"), parse_frames("0..4"));
        assert!(parse_frames("4..2").unwrap_err().contains("at or after"));
        assert!(parse_frames("1..x").unwrap_err().contains("`x`"));
        assert!(parse_frames("1..3:0").unwrap_err().contains("step"));
        let range = TimeRange {
            start: 0.0,
            end: 1.0,
            fps: 4.0,
        };
        assert_eq!(FrameSelection::All.frames(&range), vec![0, 1, 2, 3, 4]);
        let frames: Vec<u64> = (0..10).collect();
        let shards: Vec<Vec<u64>> = (0..3)
            .map(|i| shard_frames(frames.clone(), Some(Shard { index: i, count: 3 })))
            .collect();
        assert_eq!(shards, vec![vec![0, 1, 2], vec![3, 4, 5], vec![6, 7, 8, 9]]);
    }
}

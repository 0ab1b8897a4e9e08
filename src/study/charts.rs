//! The study's charts (plotters): error against grid memory, against bake time and against
//! frame time, each with its Pareto front, and the error after tone mapping against the error
//! before; the thesis's own points on the memory and bake-time axes. One 2×2 figure per scene, as
//! SVG and PNG.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{pareto_front, Row, StudyError, TONE_MAPPERS};
use crate::scene::Storage;

/// The thesis's bunny figures (Eucalyptus Grove): grid preset, memory (MB), bake time (s), NRMSE.
pub const THESIS_POINTS: [(&str, f64, f64, f64); 3] = [
    ("32x17x15", 0.28, 3.0 * 60.0, 0.023),
    ("64x33x30", 2.17, 24.0 * 60.0, 0.008),
    ("256x129x30", 34.0, 397.0 * 60.0, 0.007),
];

const FONT: &str = "sans-serif";

/// plotters draws text only with a registered font: DejaVu Sans, embedded by the dejavu crate.
fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is a valid TTF; a failure here would only lose the labels.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// Draws `rows` (one scene's) to `base.svg` and `base.png` (every dot of `base` kept), both or
/// neither, through [`write_files`](crate::output::write_files); returns both paths.
pub fn draw(rows: &[Row], title: &str, base: &Path) -> Result<[std::path::PathBuf; 2], StudyError> {
    register_font();
    let mut svg = base.as_os_str().to_os_string();
    svg.push(".svg");
    let svg = std::path::PathBuf::from(svg);
    let png = crate::output::naming::png_file(base);
    let size = (1200, 860);
    let chart_err = |path: &Path, e: String| StudyError::Chart {
        path: path.display().to_string(),
        message: e,
    };
    let mut svg_text = String::new();
    {
        let root = SVGBackend::with_string(&mut svg_text, size).into_drawing_area();
        figure(&root, rows, title).map_err(|e| chart_err(&svg, e))?;
        root.present().map_err(|e| chart_err(&svg, e.to_string()))?;
    }
    let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        figure(&root, rows, title).map_err(|e| chart_err(&png, e))?;
        root.present().map_err(|e| chart_err(&png, e.to_string()))?;
    }
    let png_bytes =
        crate::output::encode_png_pixels(&png, size, &rgb, image::ExtendedColorType::Rgb8)
            .map_err(|e| chart_err(&png, e.to_string()))?;
    crate::output::write_files(&[(&svg, svg_text.as_bytes()), (&png, &png_bytes)])
        .map_err(|e| chart_err(&png, e.to_string()))?;
    Ok([svg, png])
}

type Points = Vec<(f64, f64)>;

/// Which Pareto fronts a chart marks: one over every point (the cost is the same kind for all
/// series), or one per series (the series are different machines).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Front {
    AllPoints,
    PerSeries,
}

fn figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[Row],
    title: &str,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, (FONT, 26)).map_err(e)?;
    let panels = root.split_evenly((2, 2));
    let by_storage = |x: &dyn Fn(&Row) -> Option<f64>| -> [(String, Points); 2] {
        [Storage::F32, Storage::F16].map(|s| {
            let pts = rows
                .iter()
                .filter(|r| r.point.storage == s)
                .filter_map(|r| Some((x(r)?, r.measured.nrmse_hdr)))
                .collect();
            (format!("{s:?} storage"), pts)
        })
    };
    let thesis_memory: Points = THESIS_POINTS.iter().map(|t| (t.1, t.3)).collect();
    let thesis_bake: Points = THESIS_POINTS.iter().map(|t| (t.2, t.3)).collect();
    scatter(
        &panels[0],
        "HDR NRMSE against grid memory",
        "grid memory (MiB, log)",
        &by_storage(&|r| Some(r.measured.grid_mib)),
        Front::AllPoints,
        Some(("thesis (Eucalyptus Grove)", &thesis_memory)),
    )?;
    scatter(
        &panels[1],
        "HDR NRMSE against bake time",
        "bake time of the grids (s, log)",
        &by_storage(&|r| r.measured.bake_seconds),
        Front::AllPoints,
        Some(("thesis (2010 hardware)", &thesis_bake)),
    )?;
    let frame: [(String, Points); 2] = [
        (
            "GPU frame".to_string(),
            rows.iter()
                .filter_map(|r| Some((r.measured.gpu_frame_ms?, r.measured.nrmse_hdr)))
                .collect(),
        ),
        (
            "CPU twin frame".to_string(),
            rows.iter()
                .map(|r| (r.measured.cpu_frame_ms, r.measured.nrmse_hdr))
                .collect(),
        ),
    ];
    scatter(
        &panels[2],
        "HDR NRMSE against frame time",
        "frame time (ms, log)",
        &frame,
        Front::PerSeries,
        None,
    )?;
    tone_mapped(&panels[3], rows)
}

const COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];

fn range(values: impl Iterator<Item = f64> + Clone, log: bool) -> std::ops::Range<f64> {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        return if log { 0.1..10.0 } else { 0.0..1.0 };
    }
    if log {
        let lo = lo.max(1e-6);
        (lo / 1.6)..(hi.max(lo * 1.01) * 1.6)
    } else {
        let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.05).max(1e-6);
        (lo - pad).max(0.0)..(hi + pad)
    }
}

/// Error (y) against a cost (x, log): each series as dots, each series' Pareto front as a line,
/// and optional reference points as crosses.
fn scatter<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    x_desc: &str,
    series: &[(String, Points)],
    front: Front,
    reference: Option<(&str, &Points)>,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let all = series
        .iter()
        .flat_map(|(_, p)| p.iter())
        .chain(reference.iter().flat_map(|(_, p)| p.iter()));
    let xs = range(all.clone().map(|p| p.0), true);
    let ys = range(all.map(|p| p.1), false);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xs.log_scale(), ys)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_labels(6)
        .x_desc(x_desc)
        .y_desc("NRMSE vs ground truth")
        .label_style((FONT, 14))
        .draw()
        .map_err(e)?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(e)?
            .label(name.as_str())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        if front == Front::PerSeries {
            let line: Points = pareto_front(pts).into_iter().map(|i| pts[i]).collect();
            chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))
                .map_err(e)?
                .label(format!("{name}: Pareto front"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
    }
    if front == Front::AllPoints {
        let pts: Points = series.iter().flat_map(|(_, p)| p.iter().copied()).collect();
        let line: Points = pareto_front(&pts).into_iter().map(|i| pts[i]).collect();
        chart
            .draw_series(
                line.iter()
                    .map(|&p| Circle::new(p, 7, BLACK.stroke_width(2))),
            )
            .map_err(e)?;
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))
            .map_err(e)?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    if let Some((name, pts)) = reference {
        chart
            .draw_series(pts.iter().map(|&p| Cross::new(p, 7, RED.stroke_width(2))))
            .map_err(e)?
            .label(name)
            .legend(|(x, y)| Cross::new((x + 10, y), 6, RED.stroke_width(2)));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// FLIP after each tone mapper against HDR NRMSE: does tone mapping hide or show the error?
fn tone_mapped<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rows: &[Row],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let series: Vec<(String, Points)> = TONE_MAPPERS
        .iter()
        .enumerate()
        .map(|(k, op)| {
            (
                format!("{op:?} tone mapper"),
                rows.iter()
                    .map(|r| (r.measured.nrmse_hdr, r.measured.tonemapped[k].flip_mean))
                    .collect(),
            )
        })
        .collect();
    let all = series.iter().flat_map(|(_, p)| p.iter());
    let xs = range(all.clone().map(|p| p.0), false);
    let ys = range(all.map(|p| p.1), false);
    let mut chart = ChartBuilder::on(area)
        .caption("Error after tone mapping against error before", (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xs, ys)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("HDR NRMSE (before tone mapping)")
        .y_desc("mean FLIP after tone mapping")
        .label_style((FONT, 14))
        .draw()
        .map_err(e)?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(
                pts.iter()
                    .map(|&p| TriangleMarker::new(p, 5, colour.filled())),
            )
            .map_err(e)?
            .label(name.as_str())
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 5, colour.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)
}

/// The legend box every panel draws.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .position(position)
        .draw()
        .map_err(|x| x.to_string())
}

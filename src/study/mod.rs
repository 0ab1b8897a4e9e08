//! `fiv study`: speed against accuracy. For a scene, sweeps grid sizes, storage precision and the
//! partial/overlap modes, and measures for each point the grid memory, bake time, frame time
//! (CPU twin and GPU) and error against the ground truth — NRMSE in HDR, and NRMSE and FLIP after
//! each of the three tone mappers. Points and the ground truth are kept in the asset cache, so a
//! study that stops resumes where it was. [`charts`] draws the results.

pub mod accuracy;
pub mod charts;
mod measure;

use thiserror::Error;

use crate::scene::{GridSize, OverlapMode, PartialMode, ResolvedScene, Storage};

pub use measure::{Study, StudyObserver};

/// Bumped whenever what a point measures changes (cached points of older versions are redone).
pub const STUDY_VERSION: u32 = 3;

#[derive(Debug, Error)]
pub enum StudyError {
    #[error(transparent)]
    Pipeline(#[from] crate::pipeline::Error),
    #[error(transparent)]
    Cache(#[from] crate::cache::CacheError),
    #[error(transparent)]
    Gpu(#[from] crate::gpu::GpuError),
    #[error("{scene}: {message}")]
    Metric { scene: String, message: String },
    #[error("drawing {path}: {message}")]
    Chart { path: String, message: String },
}

/// One point of a sweep: what the FIV renderer is run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyPoint {
    pub grid: GridSize,
    pub storage: Storage,
    pub partial: PartialMode,
    pub overlap: OverlapMode,
}

impl StudyPoint {
    /// `64x33x30 F32 CapClip CapOverlap`: the point's settings, canonical.
    pub fn describe(&self) -> String {
        format!(
            "{} {:?} {:?} {:?}",
            self.grid, self.storage, self.partial, self.overlap
        )
    }
}

/// What a study sweeps.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub grids: Vec<GridSize>,
    pub storages: Vec<Storage>,
    pub partial: Vec<PartialMode>,
    pub overlap: Vec<OverlapMode>,
}

impl Sweep {
    /// Every grid preset, both storages, the three partial modes; the overlap modes only where two
    /// or more instances cast shadows through grids (with one they give the same image; the
    /// ground has none).
    pub fn for_scene(scene: &ResolvedScene, grids: Option<Vec<GridSize>>) -> Sweep {
        let occluders = scene.objects.iter().filter(|o| o.casts_by_grid()).count();
        Sweep {
            grids: grids.unwrap_or_else(|| GridSize::PRESETS.to_vec()),
            storages: vec![Storage::F32, Storage::F16],
            partial: vec![
                PartialMode::RawDot,
                PartialMode::CapClip,
                PartialMode::CapFit,
            ],
            overlap: if occluders >= 2 {
                vec![
                    OverlapMode::None,
                    OverlapMode::CapOverlap,
                    OverlapMode::Multiplicative,
                ]
            } else {
                vec![scene.desc.fiv.overlap]
            },
        }
    }

    pub fn points(&self) -> Vec<StudyPoint> {
        let mut out = Vec::new();
        for &grid in &self.grids {
            for &storage in &self.storages {
                for &partial in &self.partial {
                    for &overlap in &self.overlap {
                        out.push(StudyPoint {
                            grid,
                            storage,
                            partial,
                            overlap,
                        });
                    }
                }
            }
        }
        out
    }
}

/// The tone mappers a point's error is measured after, in CSV column order.
pub const TONE_MAPPERS: [crate::tonemap::Operator; 3] = [
    crate::tonemap::Operator::Global,
    crate::tonemap::Operator::Local,
    crate::tonemap::Operator::Selective,
];

/// Error of the FIV frame against the ground truth after both went through one tone mapper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToneMappedError {
    pub nrmse: f64,
    pub flip_mean: f64,
}

/// What was measured at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// FIV data of the scene's distinct occluder grids as baked (36 or 18 B a sample; radial
    /// shells no receiver reaches are not stored).
    pub grid_mib: f64,
    /// Seconds to bake those grids (f16 grids are the f32 bake, stored rounded); `None` when the
    /// cache entry predates recorded bake times.
    pub bake_seconds: Option<f64>,
    pub cpu_frame_ms: f64,
    /// Mean submit-to-idle frame time on the GPU; `None` without an adapter.
    pub gpu_frame_ms: Option<f64>,
    pub nrmse_hdr: f64,
    /// In [`TONE_MAPPERS`] order.
    pub tonemapped: [ToneMappedError; 3],
}

/// One line of a study's results.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub scene: String,
    pub point: StudyPoint,
    pub measured: Measured,
}

pub const CSV_HEADER: &str = "scene,grid,samples,storage,partial,overlap,grid_mib,bake_s,cpu_frame_ms,gpu_frame_ms,nrmse_hdr,nrmse_global,flip_global,nrmse_local,flip_local,nrmse_selective,flip_selective";

/// [`Measured`] as CSV columns (the names are [`CSV_HEADER`]'s, from `grid_mib` on).
#[derive(serde::Serialize, serde::Deserialize)]
struct MeasuredRecord {
    grid_mib: f64,
    bake_s: Option<f64>,
    cpu_frame_ms: f64,
    gpu_frame_ms: Option<f64>,
    nrmse_hdr: f64,
    nrmse_global: f64,
    flip_global: f64,
    nrmse_local: f64,
    flip_local: f64,
    nrmse_selective: f64,
    flip_selective: f64,
}

/// A [`Row`]'s point columns (the first six of [`CSV_HEADER`]); a row is written as this and its
/// [`MeasuredRecord`] side by side.
#[derive(serde::Serialize)]
struct PointRecord<'a> {
    scene: &'a str,
    grid: String,
    samples: u64,
    storage: String,
    partial: String,
    overlap: String,
}

impl Measured {
    fn record(&self) -> MeasuredRecord {
        let [g, l, s] = self.tonemapped;
        MeasuredRecord {
            grid_mib: self.grid_mib,
            bake_s: self.bake_seconds,
            cpu_frame_ms: self.cpu_frame_ms,
            gpu_frame_ms: self.gpu_frame_ms,
            nrmse_hdr: self.nrmse_hdr,
            nrmse_global: g.nrmse,
            flip_global: g.flip_mean,
            nrmse_local: l.nrmse,
            flip_local: l.flip_mean,
            nrmse_selective: s.nrmse,
            flip_selective: s.flip_mean,
        }
    }

    /// The measured columns of [`CSV_HEADER`] (from `grid_mib` on), one record, no header.
    pub fn to_csv(&self) -> String {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        w.serialize(self.record()).expect("numbers serialise");
        String::from_utf8(w.into_inner().expect("in memory")).expect("CSV of numbers is UTF-8")
    }

    /// Reads back [`Measured::to_csv`].
    pub fn from_csv(line: &str) -> Option<Measured> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.trim().as_bytes());
        let m: MeasuredRecord = r.deserialize().next()?.ok()?;
        let tm = |nrmse, flip_mean| ToneMappedError { nrmse, flip_mean };
        Some(Measured {
            grid_mib: m.grid_mib,
            bake_seconds: m.bake_s,
            cpu_frame_ms: m.cpu_frame_ms,
            gpu_frame_ms: m.gpu_frame_ms,
            nrmse_hdr: m.nrmse_hdr,
            tonemapped: [
                tm(m.nrmse_global, m.flip_global),
                tm(m.nrmse_local, m.flip_local),
                tm(m.nrmse_selective, m.flip_selective),
            ],
        })
    }
}

impl Row {
    fn point_record(&self) -> PointRecord<'_> {
        let p = &self.point;
        PointRecord {
            scene: &self.scene,
            grid: p.grid.to_string(),
            samples: p.grid.samples(),
            storage: format!("{:?}", p.storage),
            partial: format!("{:?}", p.partial),
            overlap: format!("{:?}", p.overlap),
        }
    }
}

/// The whole table, header first (a scene name with a comma or quote is quoted).
pub fn to_csv(rows: &[Row]) -> String {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(CSV_HEADER.split(',')).expect("in memory");
    for r in rows {
        w.serialize((r.point_record(), r.measured.record()))
            .expect("numbers and names serialise");
    }
    String::from_utf8(w.into_inner().expect("in memory")).expect("UTF-8 in, UTF-8 out")
}

/// Indices of the points no other point beats on both cost (`x`) and error (`y`), by
/// increasing cost: the Pareto front. Ties in cost keep the lower error.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    order.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in order {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_keeps_only_undominated_points() {
        let pts = [
            (1.0, 5.0),
            (2.0, 3.0),
            (2.0, 4.0),
            (3.0, 3.5),
            (4.0, 1.0),
            (0.5, 9.0),
        ];
        assert_eq!(pareto_front(&pts), vec![5, 0, 1, 4]);
        assert!(pareto_front(&[]).is_empty());
        assert_eq!(pareto_front(&[(1.0, f64::NAN), (2.0, 1.0)]), vec![1]);
    }

    #[test]
    fn measured_round_trips_through_csv() {
        let m = Measured {
            grid_mib: 2.18,
            bake_seconds: None,
            cpu_frame_ms: 12.5,
            gpu_frame_ms: Some(3.25),
            nrmse_hdr: 0.0032,
            tonemapped: [
                ToneMappedError {
                    nrmse: 0.004,
                    flip_mean: 0.01,
                },
                ToneMappedError {
                    nrmse: 0.005,
                    flip_mean: 0.02,
                },
                ToneMappedError {
                    nrmse: 0.006,
                    flip_mean: 0.03,
                },
            ],
        };
        assert_eq!(Measured::from_csv(&m.to_csv()), Some(m.clone()));
        assert_eq!(Measured::from_csv("1,2,3"), None);
        assert_eq!(
            CSV_HEADER.split(',').count(),
            6 + m.to_csv().trim().split(',').count()
        );
        let row = Row {
            scene: "a, \"b\"".into(),
            point: StudyPoint {
                grid: GridSize::PRESETS[0],
                storage: Storage::F16,
                partial: PartialMode::CapClip,
                overlap: OverlapMode::CapOverlap,
            },
            measured: m,
        };
        let table = to_csv(&[row]);
        let mut lines = table.lines();
        assert_eq!(
            lines.next(),
            Some(CSV_HEADER),
            "the header is the serialised field names"
        );
        assert!(lines
            .next()
            .unwrap()
            .starts_with("\"a, \"\"b\"\"\",32x17x15,"));
    }
}

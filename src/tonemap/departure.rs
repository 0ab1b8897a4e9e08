//! The selective operator's departure detector: it predicts where the local operator's result
//! departs from the global curve, which is what a comparison of the two measures, instead of
//! where edges are (the thesis's Sobel detector, [`super::selective`], kept for comparison).
//!
//! The local operator differs from the global one only through the surround a pixel adapts to:
//! `L / (1 + V)` against `L / (1 + L)`. The surround is a blur, smooth by construction, so it is
//! found on an image reduced `REDUCTION`× in each direction (1/16 of the pixels, with the same
//! scales and the same scale selection), interpolated back, and compared with each pixel's own
//! luminance at full resolution: a pixel departs by `d = |√L_local − √L_global|` (display
//! values, the square root standing in for the display encoding, where FLIP compares). Tiles
//! holding a pixel with `d` above the tolerance get the full-resolution local operator; the rest
//! keep the global curve, whose error there is below the tolerance by the prediction.
//!
//! On those tiles the two are blended by the departure actually found, `w = smoothstep(τ, 2τ, d)`:
//! the error left, `(1 − w) d`, is then a continuous function of `d` on both sides of every tile
//! border, so no tile edge shows, and it stays below `τ`.

use super::blur::{blur, blur_with, Plane, Tiles, TILE};
use super::local::{adaptation, display_luminance, sigma, LocalParams};

/// Samples of the reduced image per full-resolution pixel, in each direction.
pub const REDUCTION: usize = 4;

/// `L` box-averaged over `REDUCTION × REDUCTION` blocks (partial blocks at the borders averaged
/// over what they hold).
pub fn reduce(l: &Plane) -> Plane {
    use rayon::prelude::*;
    let (w, h) = (l.width, l.height);
    let (rw, rh) = (w.div_ceil(REDUCTION), h.div_ceil(REDUCTION));
    let mut data = vec![0.0f32; rw * rh];
    data.par_chunks_mut(rw.max(1))
        .enumerate()
        .for_each(|(ry, row)| {
            let ys = ry * REDUCTION..((ry + 1) * REDUCTION).min(h);
            let rows = ys.len() as f32;
            for y in ys {
                let line = &l.data[y * w..(y + 1) * w];
                for (o, block) in row.iter_mut().zip(line.chunks(REDUCTION)) {
                    *o += block.iter().sum::<f32>();
                }
            }
            for (rx, o) in row.iter_mut().enumerate() {
                let cols = (((rx + 1) * REDUCTION).min(w) - rx * REDUCTION) as f32;
                *o /= rows * cols;
            }
        });
    Plane {
        width: rw,
        height: rh,
        data,
    }
}

/// The reduced image's centre Gaussians of every scale, with the width each needs there so that
/// reduction (a box of `REDUCTION` pixels), blur and bilinear interpolation back together have
/// the variance of the full-resolution Gaussian: `σ_r² = (σ² − (REDUCTION² − 1)/4) / REDUCTION²`
/// (the box adds `(R² − 1)/12`, the interpolation's tent `(R² − 1)/6`). Scales narrower than
/// that are a plain box average there, which the detector can afford to be rough about.
pub struct Reduced {
    pub centres: Vec<Plane>,
}

/// σ of scale `i`'s centre Gaussian on the reduced image, in its samples.
pub fn reduced_sigma(i: usize) -> f32 {
    let r = REDUCTION as f32;
    (sigma(i).powi(2) - (r * r - 1.0) / 4.0).max(0.0).sqrt() / r
}

/// Scales whose centre Gaussian is at least this wide (full-resolution pixels; scales 5 to 7 of
/// the default 8) are taken from the reduced image by the selective operator: at that width
/// the reduced blur, interpolated back, is the full-resolution one to within a few per cent of
/// its own contrast, and they are the scales that cost most at full resolution (their kernels
/// are 23 to 55 taps wide, and their aprons reach two tiles beyond the tiles that need them).
pub const REDUCED_FROM_SIGMA: f32 = 2.5;

impl Reduced {
    pub fn new(l: &Plane, p: &LocalParams) -> Reduced {
        let small = reduce(l);
        let all = Tiles::all(small.width, small.height);
        let centres = (0..p.scales.max(2))
            .map(|i| blur(&small, reduced_sigma(i), &all))
            .collect();
        Reduced { centres }
    }

    /// The surround on the reduced image.
    pub fn surround(&self, p: &LocalParams) -> Plane {
        let (w, h) = (self.centres[0].width, self.centres[0].height);
        adaptation(w, h, p, &Tiles::all(w, h), |i, _, _| {
            self.centres[i].clone()
        })
    }
}

/// The departure detector's selective step, from scaled luminance `l` and the global curve's
/// result `global`: the tiles it flags, the blend weight of the local result (0 off them) and
/// the local result on them.
pub fn select(l: &Plane, global: &[f32], p: &LocalParams, tolerance: f32) -> (Tiles, Plane, Plane) {
    use rayon::prelude::*;
    let reduced = Reduced::new(l, p);
    let on = tiles(l, global, &reduced.surround(p), tolerance);
    let local = selective_display_luminance(l, p, &on, &reduced);
    let w = l.width;
    let mut data = vec![0.0f32; global.len()];
    data.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let (local, global) = (&local.data[y * w..][..w], &global[y * w..][..w]);
        for (x0, x1) in on.runs(y, w) {
            for ((o, &loc), &g) in row[x0..x1]
                .iter_mut()
                .zip(&local[x0..x1])
                .zip(&global[x0..x1])
            {
                *o = blend_weight(departure(loc, g), tolerance);
            }
        }
    });
    let weight = Plane {
        width: w,
        height: l.height,
        data,
    };
    (on, weight, local)
}

/// The selective operator's local result on `tiles`: the full-resolution local operator, with
/// the scales from [`REDUCED_FROM_SIGMA`] up interpolated from the reduced image.
pub fn selective_display_luminance(
    l: &Plane,
    p: &LocalParams,
    tiles: &Tiles,
    reduced: &Reduced,
) -> Plane {
    let mut scratch = Vec::new();
    let v = adaptation(l.width, l.height, p, tiles, |i, active, spent| {
        if sigma(i) >= REDUCED_FROM_SIGMA {
            upsample(&reduced.centres[i], l.width, l.height, active, spent)
        } else {
            blur_with(l, sigma(i), active, &mut scratch, spent)
        }
    });
    display_luminance(l, v)
}

/// The reduced plane interpolated to full resolution on `tiles`, into `data` (elsewhere what it
/// held, as for [`blur_with`]).
fn upsample(small: &Plane, w: usize, h: usize, tiles: &Tiles, mut data: Vec<f32>) -> Plane {
    use rayon::prelude::*;
    data.resize(w * h, 0.0);
    let lerp = Bilinear::new(small, w);
    data.par_chunks_mut(w)
        .enumerate()
        .for_each_init(Vec::new, |scratch, (y, row)| {
            let mut runs = tiles.runs(y, w).peekable();
            if runs.peek().is_some() {
                lerp.row_runs(small, y, scratch, row, runs);
            }
        });
    Plane {
        width: w,
        height: h,
        data,
    }
}

/// Bilinear interpolation of a reduced plane at full-resolution pixels, whose reduced
/// coordinate is `(x + ½) / REDUCTION − ½`, clamped to the samples at the borders; rows are
/// interpolated first, then columns (the GPU twin's order).
struct Bilinear {
    /// Per full-resolution column: the two reduced columns and the weight of the second.
    columns: Vec<(usize, usize, f32)>,
}

fn taps(i: usize, n: usize) -> (usize, usize, f32) {
    let c = ((i as f32 + 0.5) / REDUCTION as f32 - 0.5).clamp(0.0, (n - 1) as f32);
    let i0 = (c as usize).min(n.saturating_sub(2));
    (i0, (i0 + 1).min(n - 1), c - i0 as f32)
}

impl Bilinear {
    fn new(small: &Plane, width: usize) -> Bilinear {
        Bilinear {
            columns: (0..width).map(|x| taps(x, small.width)).collect(),
        }
    }

    /// Row `y` at full resolution into `out` (its length is the full width).
    fn row(&self, small: &Plane, y: usize, scratch: &mut Vec<f32>, out: &mut [f32]) {
        let whole = std::iter::once((0, out.len()));
        self.row_runs(small, y, scratch, out, whole);
    }

    /// [`Bilinear::row`] on the columns `x0..x1` of each of `runs` only (the rest of `out` as
    /// it was).
    fn row_runs(
        &self,
        small: &Plane,
        y: usize,
        scratch: &mut Vec<f32>,
        out: &mut [f32],
        runs: impl Iterator<Item = (usize, usize)>,
    ) {
        let (y0, y1, fy) = taps(y, small.height);
        let (a, b) = (
            &small.data[y0 * small.width..][..small.width],
            &small.data[y1 * small.width..][..small.width],
        );
        scratch.clear();
        scratch.extend(a.iter().zip(b).map(|(&a, &b)| a + (b - a) * fy));
        for (x0, x1) in runs {
            for (o, &(c0, c1, fx)) in out[x0..x1].iter_mut().zip(&self.columns[x0..x1]) {
                let (p, q) = (scratch[c0], scratch[c1]);
                *o = p + (q - p) * fx;
            }
        }
    }
}

/// The display-value departure of the local from the global result, as the detector and the
/// blend measure it.
pub fn departure(local: f32, global: f32) -> f32 {
    (local.clamp(0.0, 1.0).sqrt() - global.clamp(0.0, 1.0).sqrt()).abs()
}

/// The blend weight of the local result at a pixel whose departure is `d`.
pub fn blend_weight(d: f32, tolerance: f32) -> f32 {
    if tolerance <= 0.0 {
        return 1.0;
    }
    let t = ((d - tolerance) / tolerance).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The tiles where the predicted departure exceeds `tolerance`, from scaled luminance `l`, the
/// global curve's result `global` and the reduced image's surround.
pub fn tiles(l: &Plane, global: &[f32], surround: &Plane, tolerance: f32) -> Tiles {
    use rayon::prelude::*;
    let (w, h) = (l.width, l.height);
    let mut tiles = Tiles::all(w, h);
    if w == 0 || h == 0 {
        return tiles;
    }
    let across = tiles.across;
    let lerp = Bilinear::new(surround, w);
    tiles
        .on
        .par_chunks_mut(across)
        .enumerate()
        .for_each(|(ty, band)| {
            band.iter_mut().for_each(|on| *on = false);
            let (mut scratch, mut v) = (Vec::new(), vec![0.0f32; w]);
            for y in ty * TILE..((ty + 1) * TILE).min(h) {
                lerp.row(surround, y, &mut scratch, &mut v);
                let (l, g) = (&l.data[y * w..][..w], &global[y * w..][..w]);
                for (tx, on) in band.iter_mut().enumerate() {
                    if *on {
                        continue;
                    }
                    let span = tx * TILE..((tx + 1) * TILE).min(w);
                    *on = span
                        .clone()
                        .any(|x| departure(l[x] / (1.0 + v[x]), g[x]) > tolerance);
                }
            }
        });
    tiles
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tonemap::blur::Tiles;
    use crate::tonemap::local::local_display_luminance;

    #[test]
    fn reduction_averages_blocks_and_partial_blocks() {
        let l = Plane {
            width: 6,
            height: 5,
            data: (0..30).map(|i| i as f32).collect(),
        };
        let r = reduce(&l);
        assert_eq!((r.width, r.height), (2, 2));
        // Block (0,0): rows 0..4, columns 0..4.
        let mean = |xs: std::ops::Range<usize>, ys: std::ops::Range<usize>| {
            let n = (xs.len() * ys.len()) as f32;
            ys.flat_map(|y| xs.clone().map(move |x| (y * 6 + x) as f32))
                .sum::<f32>()
                / n
        };
        assert_eq!(r.at(0, 0), mean(0..4, 0..4));
        assert_eq!(r.at(1, 0), mean(4..6, 0..4));
        assert_eq!(r.at(1, 1), mean(4..6, 4..5));
    }

    #[test]
    fn a_flat_image_departs_nowhere_and_a_bright_window_does() {
        let p = LocalParams::default();
        let (w, h) = (128usize, 96usize);
        let flat = Plane {
            width: w,
            height: h,
            data: vec![0.7; w * h],
        };
        let g: Vec<f32> = flat.data.iter().map(|&x| x / (1.0 + x)).collect();
        let surround = |l: &Plane| Reduced::new(l, &p).surround(&p);
        assert_eq!(tiles(&flat, &g, &surround(&flat), 0.02).count(), 0);
        // A dim room with a bright window: the local operator brightens the room near the window
        // (its surround is dark) and keeps the window's detail, far from what the global curve
        // does there; the detector must flag every tile where the exact local result departs.
        let room = Plane {
            width: w,
            height: h,
            data: (0..w * h)
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    if (40..80).contains(&x) && (30..60).contains(&y) {
                        20.0 + ((x * 7 + y * 3) % 5) as f32
                    } else {
                        0.05
                    }
                })
                .collect(),
        };
        let g: Vec<f32> = room.data.iter().map(|&x| x / (1.0 + x)).collect();
        let tol = 0.02;
        let found = tiles(&room, &g, &surround(&room), tol);
        let exact = local_display_luminance(&room, &p, &Tiles::all(w, h));
        let mut missed = 0;
        for (t, &on) in found.on.iter().enumerate() {
            let (tx, ty) = (t % found.across, t / found.across);
            let departs = (ty * TILE..((ty + 1) * TILE).min(h)).any(|y| {
                (tx * TILE..((tx + 1) * TILE).min(w))
                    .any(|x| departure(exact.at(x, y), g[y * w + x]) > 2.0 * tol)
            });
            if departs && !on {
                missed += 1;
            }
        }
        assert!(found.count() > 0 && found.count() < found.on.len());
        assert_eq!(missed, 0, "tiles departing by 2τ that the detector missed");
    }

    #[test]
    fn the_blend_weight_ramps_from_the_tolerance_to_twice_it() {
        assert_eq!(blend_weight(0.01, 0.02), 0.0);
        assert_eq!(blend_weight(0.02, 0.02), 0.0);
        assert!((blend_weight(0.03, 0.02) - 0.5).abs() < 1e-6);
        assert_eq!(blend_weight(0.04, 0.02), 1.0);
        assert_eq!(blend_weight(0.5, 0.0), 1.0);
    }
}

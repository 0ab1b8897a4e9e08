//! The thesis's selective mask (algorithms.md §3.3): Sobel on log10 luminance, threshold, square
//! dilation (running counts), feather (two box passes). The local operator runs only on the 16×16
//! tiles the feathered mask touches. The default detector is [`super::departure`]'s; this one is
//! kept for the thesis's comparison (`detector: Sobel`).

use super::blur::{Plane, Tiles, TILE};

/// Which detector chooses the tiles the selective operator runs the local operator on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detector {
    /// Where the local result is predicted to depart from the global curve by more than the
    /// tolerance ([`super::departure`]).
    Departure,
    /// The thesis's: where a Sobel edge detector on log luminance finds contrast (this module).
    Sobel,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectiveParams {
    pub detector: Detector,
    /// Departure detector: the display-value departure (`|√L_local − √L_global|`) tolerated.
    pub tolerance: f32,
    /// Gradient threshold `T` in log10 luminance per pixel.
    pub threshold: f32,
    /// Dilation radius `r_d` in pixels.
    pub dilate: usize,
    /// Feather σ in pixels.
    pub feather: f32,
}

impl Default for SelectiveParams {
    /// The scene format's defaults (one place: [`crate::scene::TonemapDesc`]).
    fn default() -> Self {
        let d = crate::scene::TonemapDesc::default();
        SelectiveParams::from_desc(&d)
    }
}

impl SelectiveParams {
    /// The selective settings of a scene's (or the command line's) `tonemap` section.
    pub fn from_desc(d: &crate::scene::TonemapDesc) -> Self {
        SelectiveParams {
            detector: match d.detector {
                crate::scene::TonemapDetector::Departure => Detector::Departure,
                crate::scene::TonemapDetector::Sobel => Detector::Sobel,
            },
            tolerance: d.tolerance,
            threshold: d.threshold,
            dilate: d.dilate as usize,
            feather: d.feather,
        }
    }
}

/// Mask values below this are taken as 0: their pixels use the global curve alone.
pub const MASK_FLOOR: f32 = 1e-3;

/// The feathered mask in `[0, 1]` from world luminance, and the tiles it touches.
pub fn mask(lw: &Plane, delta: f32, p: &SelectiveParams) -> (Plane, Tiles) {
    use rayon::prelude::*;
    let (w, h) = (lw.width, lw.height);
    let log: Vec<f32> = lw.data.par_iter().map(|&y| (delta + y).log10()).collect();
    let at = |x: i64, y: i64| {
        log[(y.clamp(0, h as i64 - 1) as usize) * w + x.clamp(0, w as i64 - 1) as usize]
    };
    let mut edge = vec![0.0f32; w * h];
    edge.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let y = y as i64;
        for (x, e) in row.iter_mut().enumerate() {
            let x = x as i64;
            let gx = at(x + 1, y - 1) + 2.0 * at(x + 1, y) + at(x + 1, y + 1)
                - at(x - 1, y - 1)
                - 2.0 * at(x - 1, y)
                - at(x - 1, y + 1);
            let gy = at(x - 1, y + 1) + 2.0 * at(x, y + 1) + at(x + 1, y + 1)
                - at(x - 1, y - 1)
                - 2.0 * at(x, y - 1)
                - at(x + 1, y - 1);
            // The Sobel kernels weigh 8 pixel steps: /8 gives log10 luminance per pixel.
            let g = (gx * gx + gy * gy).sqrt() / 8.0;
            *e = if g > p.threshold { 1.0 } else { 0.0 };
        }
    });
    let dilated = dilate(&edge, w, h, p.dilate);
    let feathered = if p.feather > 0.0 {
        feather(&dilated, w, h, p.feather)
    } else {
        dilated
    };
    let data: Vec<f32> = feathered
        .into_iter()
        .map(|m| if m < MASK_FLOOR { 0.0 } else { m.min(1.0) })
        .collect();
    let plane = Plane {
        width: w,
        height: h,
        data,
    };
    let tiles = tiles_of(&plane);
    (plane, tiles)
}

/// The tiles holding any positive value.
fn tiles_of(plane: &Plane) -> Tiles {
    let w = plane.width;
    let mut tiles = Tiles::all(w, plane.height);
    let across = tiles.across;
    for (ty, band) in tiles.on.chunks_mut(across).enumerate() {
        for row in plane.data[ty * TILE * w..].chunks(w).take(TILE) {
            for (t, on) in band.iter_mut().enumerate() {
                *on = *on
                    && row[t * TILE..((t + 1) * TILE).min(w)]
                        .iter()
                        .all(|&m| m <= 0.0);
            }
        }
        band.iter_mut().for_each(|on| *on = !*on);
    }
    tiles
}

/// Square dilation of a 0/1 map by `r`: a pixel is set if any pixel of its `(2r+1)²` window
/// is, found from running counts along rows, then columns, so the cost does not grow with `r`.
fn dilate(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let hits = box_sums(src, w, h, r, false);
    box_sums(&hits, w, h, r, true)
        .into_iter()
        .map(|c| if c > 0.0 { 1.0 } else { 0.0 })
        .collect()
}

/// The feather: two passes of a box filter on rows and on columns (a tent, continuous, so the
/// blend shows no seam), each O(1) per pixel. The box radius `r_b = round((√(6σ² + 1) − 1) / 2)`
/// gives two boxes the variance `σ²` of the setting. (The local operator's Gaussians are exact,
/// erf-integrated; the mask only needs a ramp.)
fn feather(src: &[f32], w: usize, h: usize, sigma: f32) -> Vec<f32> {
    let r = (((6.0 * sigma * sigma + 1.0).sqrt() - 1.0) * 0.5)
        .round()
        .max(1.0) as usize;
    let counts = |len: usize| -> Vec<f32> {
        (0..len)
            .map(|i| 1.0 / ((i + r).min(len - 1) - i.saturating_sub(r) + 1) as f32)
            .collect()
    };
    let (along_row, along_column) = (counts(w), counts(h));
    let mean = |mut v: Vec<f32>, columns: bool| -> Vec<f32> {
        for (y, row) in v.chunks_mut(w).enumerate() {
            if columns {
                row.iter_mut().for_each(|x| *x *= along_column[y]);
            } else {
                row.iter_mut().zip(&along_row).for_each(|(x, c)| *x *= c);
            }
        }
        v
    };
    let mut m = src.to_vec();
    for _ in 0..2 {
        m = mean(box_sums(&m, w, h, r, false), false);
        m = mean(box_sums(&m, w, h, r, true), true);
    }
    m
}

/// The box radius of the feather for a setting of σ (shared with the GPU twin).
pub fn feather_radius(sigma: f32) -> usize {
    (((6.0 * sigma * sigma + 1.0).sqrt() - 1.0) * 0.5)
        .round()
        .max(1.0) as usize
}

/// Sum over the window `[i − r, i + r]` (clipped to the image) along rows, or along columns,
/// from prefix sums (rows: one running sum per row; columns: a prefix plane, so every pass
/// walks memory in order).
fn box_sums(src: &[f32], w: usize, h: usize, r: usize, columns: bool) -> Vec<f32> {
    use rayon::prelude::*;
    let mut out = vec![0.0f32; w * h];
    if columns {
        let mut prefix = vec![0.0f32; (h + 1) * w];
        for y in 0..h {
            let (done, next) = prefix.split_at_mut((y + 1) * w);
            let above = &done[y * w..];
            for ((p, a), s) in next[..w]
                .iter_mut()
                .zip(above)
                .zip(&src[y * w..(y + 1) * w])
            {
                *p = a + s;
            }
        }
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            let (lo, hi) = (y.saturating_sub(r) * w, (y + r + 1).min(h) * w);
            for (x, o) in row.iter_mut().enumerate() {
                *o = prefix[hi + x] - prefix[lo + x];
            }
        });
    } else {
        out.par_chunks_mut(w)
            .zip(src.par_chunks(w))
            .for_each(|(row, line)| {
                let mut prefix = Vec::with_capacity(w + 1);
                prefix.push(0.0f32);
                for (i, v) in line.iter().enumerate() {
                    prefix.push(prefix[i] + v);
                }
                for (x, o) in row.iter_mut().enumerate() {
                    *o = prefix[(x + r + 1).min(w)] - prefix[x.saturating_sub(r)];
                }
            });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_count_dilation_equals_the_max_filter() {
        let (w, h, r) = (37usize, 23usize, 4usize);
        let src: Vec<f32> = (0..w * h)
            .map(|i| if (i * 7919) % 61 == 0 { 1.0 } else { 0.0 })
            .collect();
        let fast = dilate(&src, w, h, r);
        for y in 0..h {
            for x in 0..w {
                let brute = (y.saturating_sub(r)..=(y + r).min(h - 1))
                    .flat_map(|yy| {
                        (x.saturating_sub(r)..=(x + r).min(w - 1)).map(move |xx| (xx, yy))
                    })
                    .any(|(xx, yy)| src[yy * w + xx] > 0.0);
                assert_eq!(fast[y * w + x] > 0.0, brute, "({x}, {y})");
            }
        }
    }

    #[test]
    fn the_feather_keeps_flat_masks_and_ramps_at_edges() {
        let (w, h) = (40usize, 10usize);
        let ones = vec![1.0f32; w * h];
        assert!(feather(&ones, w, h, 3.0)
            .iter()
            .all(|&v| (v - 1.0).abs() < 1e-5));
        let half: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 20 { 1.0 } else { 0.0 })
            .collect();
        let f = feather(&half, w, h, 3.0);
        let row: Vec<f32> = f[5 * w..6 * w].to_vec();
        assert!(row.windows(2).all(|p| p[1] <= p[0] + 1e-6), "{row:?}");
        assert!((row[19] + row[20] - 1.0).abs() < 1e-4 && row[0] > 0.999 && row[39] < 1e-3);
    }
}

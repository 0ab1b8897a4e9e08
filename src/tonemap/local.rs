//! Reinhard et al. 2002 local operator (dodging and burning, algorithms.md §3.1), with the scale
//! selection of Reinhard's own code: from the smallest scale up, stop at the first `i ≤ n−2`
//! with `|V(i)| > ε` and use `V_1` there; if none, the largest scale. The surround at scale `i` is
//! the centre at scale `i+1` (the scale ratio 1.6 equals `α₂/α₁`), so `n` blurs suffice.

use super::blur::{blur_with, Plane, Tiles, TILE};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalParams {
    /// The key `a`.
    pub key: f32,
    /// Sharpening `φ`.
    pub phi: f32,
    /// Activity threshold `ε`.
    pub epsilon: f32,
    /// Number of scales, from `s = 1` growing by 1.6.
    pub scales: usize,
}

impl Default for LocalParams {
    /// The scene format's defaults (one place: [`crate::scene::TonemapDesc`]).
    fn default() -> Self {
        let d = crate::scene::TonemapDesc::default();
        LocalParams {
            key: d.key,
            phi: d.phi,
            epsilon: d.epsilon,
            scales: d.scales as usize,
        }
    }
}

pub const SCALE_RATIO: f32 = 1.6;

/// Scale `i` in pixels; its centre Gaussian has `σ = s/4`.
pub fn scale(i: usize) -> f32 {
    SCALE_RATIO.powi(i as i32)
}

/// `L_d = L / (1 + V_1(chosen scale))` on the given tiles (elsewhere `L`: no surround there).
pub fn local_display_luminance(l: &Plane, p: &LocalParams, tiles: &Tiles) -> Plane {
    let mut scratch = Vec::new();
    let v = adaptation(l.width, l.height, p, tiles, |i, active, spent| {
        blur_with(l, sigma(i), active, &mut scratch, spent)
    });
    display_luminance(l, v)
}

/// `L / (1 + V)`, in place of the surround `v`.
pub fn display_luminance(l: &Plane, mut v: Plane) -> Plane {
    use rayon::prelude::*;
    v.data
        .par_iter_mut()
        .zip(&l.data)
        .for_each(|(v, &l)| *v = l / (1.0 + *v));
    v
}

/// The centre Gaussian's σ of scale `i`, in pixels.
pub fn sigma(i: usize) -> f32 {
    scale(i) / 4.0
}

/// The surround each pixel of a `width × height` image adapts to, `V_1` at its chosen scale, on
/// the given tiles (0 elsewhere), from `centre_of(i, tiles, spent)`: the centre Gaussian of
/// scale `i` on those tiles, written into `spent` (the plane of a scale no longer needed, or
/// empty; what it holds off those tiles is never read, so it need not be cleared). The
/// local operator blurs `l`; the selective operator's departure detector passes blurs of a
/// reduced image, and its local operator takes the large scales from there. The activity test
/// keeps `s` in full-resolution pixels either way.
///
/// Scales are evaluated lazily, which keeps the result exact: the blur of scale `i + 1` is
/// computed only on tiles that still hold a pixel with no scale chosen yet. Near strong edges
/// (where the selective mask sends pixels) the choice falls at small scales, so the large,
/// expensive blurs run on few tiles.
pub fn adaptation(
    w: usize,
    h: usize,
    p: &LocalParams,
    tiles: &Tiles,
    mut centre_of: impl FnMut(usize, &Tiles, Vec<f32>) -> Plane,
) -> Plane {
    use rayon::prelude::*;
    let n = p.scales.max(2);
    let sharpen = 2f32.powf(p.phi) * p.key;
    let mut out = vec![0.0f32; w * h];
    let mut undecided = vec![false; w * h];
    undecided
        .par_chunks_mut(w)
        .enumerate()
        .for_each(|(y, row)| {
            for (tx, span) in row.chunks_mut(TILE).enumerate() {
                span.fill(tiles.covers(tx * TILE, y));
            }
        });
    let mut active = tiles.clone();
    let mut centre = centre_of(0, &active, Vec::new());
    let mut spent = Vec::new();
    for i in 0..n - 1 {
        let next = centre_of(i + 1, &active, spent);
        let s = scale(i);
        let last = i + 1 == n - 1;
        let sharpened = sharpen / (s * s);
        out.par_chunks_mut(w)
            .zip(undecided.par_chunks_mut(w))
            .enumerate()
            .for_each(|(y, (row, open))| {
                // Undecided pixels lie on active tiles only: the others' spans are skipped, and
                // each run of active tiles is one slice, decided without a branch a pixel (the
                // same arithmetic and choices as a test per pixel, in a loop the compiler can
                // vectorize).
                let (v1s, v2s) = (&centre.data[y * w..][..w], &next.data[y * w..][..w]);
                for (x0, x1) in active.runs(y, w) {
                    let pixels = row[x0..x1].iter_mut().zip(&mut open[x0..x1]);
                    for ((o, u), (&v1, &v2)) in pixels.zip(v1s[x0..x1].iter().zip(&v2s[x0..x1])) {
                        let activity = (v1 - v2) / (sharpened + v1);
                        let active_here = activity.abs() > p.epsilon;
                        let chosen = if active_here { v1 } else { v2 };
                        let decides = *u & (active_here | last);
                        *o = if decides { chosen } else { *o };
                        *u &= !decides;
                    }
                }
            });
        if last {
            break;
        }
        let across = active.across;
        active.on.par_iter_mut().enumerate().for_each(|(t, on)| {
            if *on {
                let (tx, ty) = (t % across, t / across);
                *on = (ty * TILE..((ty + 1) * TILE).min(h)).any(|y| {
                    undecided[y * w..][tx * TILE..((tx + 1) * TILE).min(w)].contains(&true)
                });
            }
        });
        spent = std::mem::replace(&mut centre, next).data;
    }
    Plane {
        width: w,
        height: h,
        data: out,
    }
}

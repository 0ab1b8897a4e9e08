//! The selective mask (algorithms.md §3.3): Sobel on log10 luminance, threshold, square dilation
//! (separable max filter), Gaussian feather. The local operator runs only on the 16×16 tiles the
//! feathered mask touches.

use super::blur::{blur, Plane, Tiles, TILE};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelectiveParams {
    /// Gradient threshold `T` in log10 luminance per pixel.
    pub threshold: f32,
    /// Dilation radius `r_d` in pixels.
    pub dilate: usize,
    /// Feather σ in pixels.
    pub feather: f32,
}

impl Default for SelectiveParams {
    fn default() -> Self {
        SelectiveParams {
            threshold: 0.05,
            dilate: 16,
            feather: 8.0,
        }
    }
}

/// Mask values below this are taken as 0: their pixels use the global curve alone.
pub const MASK_FLOOR: f32 = 1e-3;

/// The feathered mask in `[0, 1]` from world luminance, and the tiles it touches.
pub fn mask(lw: &Plane, delta: f32, p: &SelectiveParams) -> (Plane, Tiles) {
    let (w, h) = (lw.width, lw.height);
    let log: Vec<f32> = lw.data.iter().map(|&y| (delta + y).log10()).collect();
    let at = |x: i64, y: i64| {
        log[(y.clamp(0, h as i64 - 1) as usize) * w + x.clamp(0, w as i64 - 1) as usize]
    };
    let mut edge = vec![0.0f32; w * h];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let gx = at(x + 1, y - 1) + 2.0 * at(x + 1, y) + at(x + 1, y + 1)
                - at(x - 1, y - 1)
                - 2.0 * at(x - 1, y)
                - at(x - 1, y + 1);
            let gy = at(x - 1, y + 1) + 2.0 * at(x, y + 1) + at(x + 1, y + 1)
                - at(x - 1, y - 1)
                - 2.0 * at(x, y - 1)
                - at(x + 1, y - 1);
            let g = (gx * gx + gy * gy).sqrt() / 8.0;
            edge[y as usize * w + x as usize] = if g > p.threshold { 1.0 } else { 0.0 };
        }
    }
    let dilated = dilate(&edge, w, h, p.dilate);
    let feathered = if p.feather > 0.0 {
        blur(
            &Plane {
                width: w,
                height: h,
                data: dilated,
            },
            p.feather,
            &Tiles::all(w, h),
        )
        .data
    } else {
        dilated
    };
    let data: Vec<f32> = feathered
        .into_iter()
        .map(|m| if m < MASK_FLOOR { 0.0 } else { m.min(1.0) })
        .collect();
    let mut tiles = Tiles::all(w, h);
    for t in tiles.on.iter_mut() {
        *t = false;
    }
    for (i, &m) in data.iter().enumerate() {
        if m > 0.0 {
            tiles.on[(i / w / TILE) * tiles.across + (i % w) / TILE] = true;
        }
    }
    (
        Plane {
            width: w,
            height: h,
            data,
        },
        tiles,
    )
}

/// Square max filter of radius `r`, as two 1D passes.
fn dilate(src: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let mut tmp = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (x.saturating_sub(r), (x + r).min(w - 1));
            tmp[y * w + x] = src[y * w + a..=y * w + b]
                .iter()
                .copied()
                .fold(0.0, f32::max);
        }
    }
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        let (a, b) = (y.saturating_sub(r), (y + r).min(h - 1));
        for x in 0..w {
            out[y * w + x] = (a..=b).map(|yy| tmp[yy * w + x]).fold(0.0, f32::max);
        }
    }
    out
}

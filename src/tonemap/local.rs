//! Reinhard et al. 2002 local operator (dodging and burning, algorithms.md §3.1), with the scale
//! selection of Reinhard's own code: from the smallest scale up, stop at the first `i ≤ n−2`
//! with `|V(i)| > ε` and use `V_1` there; if none, the largest scale. The surround at scale `i` is
//! the centre at scale `i+1` (the scale ratio 1.6 equals `α₂/α₁`), so `n` blurs suffice.

use super::blur::{blur, Plane, Tiles, TILE};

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
    fn default() -> Self {
        LocalParams {
            key: 0.18,
            phi: 8.0,
            epsilon: 0.05,
            scales: 8,
        }
    }
}

pub const SCALE_RATIO: f32 = 1.6;

/// Scale `i` in pixels; its centre Gaussian has `σ = s/4`.
pub fn scale(i: usize) -> f32 {
    SCALE_RATIO.powi(i as i32)
}

/// `L_d = L / (1 + V_1(s_m))` at the pixels of `tiles` (0 elsewhere), from scaled luminance `l`.
pub fn local_display_luminance(l: &Plane, p: &LocalParams, tiles: &Tiles) -> Plane {
    use rayon::prelude::*;
    let n = p.scales.max(2);
    let centres: Vec<Plane> = (0..n).map(|i| blur(l, scale(i) / 4.0, tiles)).collect();
    let (w, h) = (l.width, l.height);
    let sharpen = 2f32.powf(p.phi) * p.key;
    let mut out = vec![0.0f32; w * h];
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            if !tiles.on[(y / TILE) * tiles.across + x / TILE] {
                continue;
            }
            let idx = y * w + x;
            let mut chosen = n - 1;
            for i in 0..n - 1 {
                let (v1, v2) = (centres[i].data[idx], centres[i + 1].data[idx]);
                let s = scale(i);
                let activity = (v1 - v2) / (sharpen / (s * s) + v1);
                if activity.abs() > p.epsilon {
                    chosen = i;
                    break;
                }
            }
            *o = l.data[idx] / (1.0 + centres[chosen].data[idx]);
        }
    });
    Plane {
        width: w,
        height: h,
        data: out,
    }
}

//! Tone mapping HDR frames for display (algorithms.md §3): Reinhard et al. 2002's global and
//! local operators, and the selective operator that runs the local one only where an edge
//! detector on log luminance finds contrast. CPU reference implementation.
//!
//! All three share one front end (luminance `L_w` with `Y ≤ 0` and non-finite values taken as 0,
//! log-average, key scaling) and one back end (colour carried as `RGB · L_d / L_w`, clamped to
//! `[0, 1]`), so in a flat region the three give the same value.

pub mod blur;
pub mod departure;
mod global;
pub mod gpu;
pub mod local;
pub mod selective;
pub mod temporal;

pub use global::log_average_luminance;

use crate::hdr::{luminance, HdrImage};
use blur::{Plane, Tiles};
use local::{local_display_luminance, LocalParams};
use rayon::prelude::*;
use selective::{mask, Detector, SelectiveParams};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operator {
    Global,
    Local,
    Selective,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TonemapParams {
    pub operator: Operator,
    pub local: LocalParams,
    pub selective: SelectiveParams,
    /// Scaled luminance mapped to white by the global curve; `None` is `L/(1+L)` (the curve the
    /// local operator reduces to in flat regions, so selective blends have no seam).
    pub l_white: Option<f32>,
    /// `δ` of the log-average.
    pub delta: f32,
    /// Tone-map with this log-average luminance instead of the image's own: the live view's
    /// adapted exposure ([`temporal`]), or a reference image's when two images are compared.
    pub log_average: Option<f32>,
}

impl Default for TonemapParams {
    fn default() -> Self {
        TonemapParams {
            operator: Operator::Global,
            local: LocalParams::default(),
            selective: SelectiveParams::default(),
            l_white: None,
            delta: 1e-5,
            log_average: None,
        }
    }
}

/// A tone-mapped image and what the operator did.
#[derive(Debug, Clone)]
pub struct ToneMapped {
    /// Display values in `[0, 1]`, linear (the PNG writer sRGB-encodes them).
    pub display: HdrImage,
    /// The selective operator's feathered mask.
    pub mask: Option<Plane>,
    /// Fraction of pixels the local operator was computed on (1 for local, 0 for global).
    pub local_fraction: f32,
    /// The image's own log-average luminance (measured whether or not it was the one used).
    pub log_average: f32,
}

fn world_luminance(image: &HdrImage) -> Plane {
    let data = image
        .pixels
        .par_iter()
        .map(|&c| {
            let y = luminance(c);
            if y.is_finite() && y > 0.0 {
                y
            } else {
                0.0
            }
        })
        .collect();
    Plane {
        width: image.width,
        height: image.height,
        data,
    }
}

impl TonemapParams {
    /// The log-average to use instead of the image's own, when one is set and usable.
    pub fn fixed_log_average(&self) -> Option<f32> {
        self.log_average.filter(|a| a.is_finite() && *a > 0.0)
    }

    /// The settings of a scene's (or the command line's) `tonemap` section.
    pub fn from_desc(d: &crate::scene::TonemapDesc) -> TonemapParams {
        use crate::scene::TonemapOperator as Op;
        TonemapParams {
            operator: match d.operator {
                Op::Global => Operator::Global,
                Op::Local => Operator::Local,
                Op::Selective => Operator::Selective,
            },
            local: LocalParams {
                key: d.key,
                phi: d.phi,
                epsilon: d.epsilon,
                scales: d.scales as usize,
            },
            selective: SelectiveParams::from_desc(d),
            l_white: d.l_white,
            delta: 1e-5,
            log_average: None,
        }
    }
}

pub fn tonemap(image: &HdrImage, p: &TonemapParams) -> ToneMapped {
    let lw = world_luminance(image);
    let measured = log_average_luminance(&lw.data, p.delta);
    let avg = p.fixed_log_average().unwrap_or(measured);
    let scale = p.local.key / avg.max(f32::MIN_POSITIVE);
    let l = Plane {
        width: lw.width,
        height: lw.height,
        data: lw.data.par_iter().map(|&y| y * scale).collect(),
    };
    let inv_white2 = p.l_white.map_or(0.0, |w| 1.0 / (w * w));
    let global: Vec<f32> = l
        .data
        .par_iter()
        .map(|&x| x * (1.0 + x * inv_white2) / (1.0 + x))
        .collect();
    let (ld, mask_plane, fraction) = match p.operator {
        Operator::Global => (global, None, 0.0),
        Operator::Local => {
            let tiles = Tiles::all(l.width, l.height);
            (
                local_display_luminance(&l, &p.local, &tiles).data,
                None,
                1.0,
            )
        }
        Operator::Selective => {
            let (tiles, m, local) = match p.selective.detector {
                Detector::Sobel => {
                    let (m, tiles) = mask(&lw, p.delta, &p.selective);
                    let local = local_display_luminance(&l, &p.local, &tiles);
                    (tiles, m, local)
                }
                Detector::Departure => {
                    departure::select(&l, &global, &p.local, p.selective.tolerance)
                }
            };
            let blended = global
                .par_iter()
                .zip(&local.data)
                .zip(&m.data)
                .map(|((&g, &loc), &w)| if w > 0.0 { w * loc + (1.0 - w) * g } else { g })
                .collect();
            let fraction = tiles.count() as f32 / tiles.on.len().max(1) as f32;
            (blended, Some(m), fraction)
        }
    };
    let pixels = image
        .pixels
        .par_iter()
        .zip(lw.data.par_iter().zip(&ld))
        .map(|(&c, (&y, &d))| {
            if y > 0.0 && d.is_finite() {
                (c.max(glam::Vec3::ZERO) * (d / y)).clamp(glam::Vec3::ZERO, glam::Vec3::ONE)
            } else {
                glam::Vec3::ZERO
            }
        })
        .map(|c| if c.is_finite() { c } else { glam::Vec3::ZERO })
        .collect();
    ToneMapped {
        display: HdrImage {
            width: image.width,
            height: image.height,
            pixels,
        },
        mask: mask_plane,
        local_fraction: fraction,
        log_average: measured,
    }
}

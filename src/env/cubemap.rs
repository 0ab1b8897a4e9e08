//! Cube maps with exact texel solid angles, and lat-long → cube resampling that keeps energy.
//!
//! Faces are ordered +X, −X, +Y, −Y, +Z, −Z (conventions.md) and laid out like OpenGL/Vulkan cube
//! textures: on each face `(u, v) ∈ [−1, 1]²`, column `i` grows with `u`, row `j` with `v`.

use glam::{Quat, Vec3};
use rayon::prelude::*;

use super::latlong_to_direction;
use crate::approx;
use crate::import::LatLongMap;

/// Texel geometry of a `6 × n × n` cube map: centre directions and exact solid angles.
#[derive(Debug, Clone, PartialEq)]
pub struct CubeLayout {
    pub n: usize,
    /// Unit direction through each texel centre, index `(face · n + j) · n + i`.
    pub directions: Vec<Vec3>,
    /// Exact solid angle of each texel (steradians); they sum to 4π.
    pub solid_angles: Vec<f32>,
}

/// A cube map of RGB values over a [`CubeLayout`] of the same `n`.
#[derive(Debug, Clone, PartialEq)]
pub struct CubeMap {
    pub n: usize,
    pub texels: Vec<Vec3>,
}

/// The direction of face coordinates `(u, v)` on `face` (not normalised).
pub fn face_direction(face: usize, u: f32, v: f32) -> Vec3 {
    match face {
        0 => Vec3::new(1.0, -v, -u),
        1 => Vec3::new(-1.0, -v, u),
        2 => Vec3::new(u, 1.0, v),
        3 => Vec3::new(u, -1.0, -v),
        4 => Vec3::new(u, -v, 1.0),
        _ => Vec3::new(-u, -v, -1.0),
    }
}

/// The face and face coordinates `(u, v) ∈ [−1, 1]²` a direction passes through.
pub fn direction_to_face(d: Vec3) -> (usize, f32, f32) {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        if d.x > 0.0 {
            (0, -d.z / a.x, -d.y / a.x)
        } else {
            (1, d.z / a.x, -d.y / a.x)
        }
    } else if a.y >= a.z {
        if d.y > 0.0 {
            (2, d.x / a.y, d.z / a.y)
        } else {
            (3, d.x / a.y, -d.z / a.y)
        }
    } else if d.z > 0.0 {
        (4, d.x / a.z, -d.y / a.z)
    } else {
        (5, -d.x / a.z, -d.y / a.z)
    }
}

/// Exact solid angle of the face rectangle `[u0, u1] × [v0, v1]` (face coordinates).
pub fn rect_solid_angle(u0: f64, u1: f64, v0: f64, v1: f64) -> f64 {
    // Solid angle of the face rectangle from the face centre to (u, v).
    let area = |u: f64, v: f64| (u * v).atan2((u * u + v * v + 1.0).sqrt());
    area(u0, v0) - area(u0, v1) - area(u1, v0) + area(u1, v1)
}

impl CubeLayout {
    pub fn new(n: usize) -> CubeLayout {
        assert!(n > 0, "cube size must be positive");
        let edge = |k: usize| -1.0 + 2.0 * k as f64 / n as f64;
        let mut directions = Vec::with_capacity(6 * n * n);
        let mut solid_angles = Vec::with_capacity(6 * n * n);
        for face in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    let (u0, u1, v0, v1) = (edge(i), edge(i + 1), edge(j), edge(j + 1));
                    let omega = rect_solid_angle(u0, u1, v0, v1);
                    solid_angles.push(omega as f32);
                    let (uc, vc) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
                    directions.push(face_direction(face, uc as f32, vc as f32).normalize());
                }
            }
        }
        CubeLayout {
            n,
            directions,
            solid_angles,
        }
    }

    pub fn len(&self) -> usize {
        self.directions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.directions.is_empty()
    }

    /// The texel a direction falls into.
    pub fn texel_index(&self, d: Vec3) -> usize {
        let (face, u, v) = direction_to_face(d);
        let n = self.n;
        let to_index = |c: f32| (((c + 1.0) * 0.5 * n as f32) as usize).min(n - 1);
        (face * n + to_index(v)) * n + to_index(u)
    }
}

impl CubeMap {
    /// Bilinear lookup within the face `d` points into (edge texels clamped).
    pub fn sample(&self, d: Vec3) -> Vec3 {
        let n = self.n;
        let (face, u, v) = direction_to_face(d);
        let to_texel = |c: f32| ((c + 1.0) * 0.5 * n as f32 - 0.5).clamp(0.0, (n - 1) as f32);
        let (x, y) = (to_texel(u), to_texel(v));
        // x, y ≥ 0: truncation is the floor.
        let (i0, j0) = (approx::index_part(x), approx::index_part(y));
        let (fx, fy) = (x - i0 as f32, y - j0 as f32);
        let (i0, j0) = (i0 as usize, j0 as usize);
        let (i1, j1) = ((i0 + 1).min(n - 1), (j0 + 1).min(n - 1));
        let at = |i: usize, j: usize| self.texels[(face * n + j) * n + i];
        let top = at(i0, j0).lerp(at(i1, j0), fx);
        let bottom = at(i0, j1).lerp(at(i1, j1), fx);
        top.lerp(bottom, fy)
    }
}

/// How finely [`resample_latlong`] splits the sphere: sub-texels are at most this fraction of a
/// cube texel's width. The per-texel mismatch between splatted and exact solid angle falls as
/// roughly `0.6·f^1.5`: 0.64 % measured at 1/24 for a one-texel source (`env` tests).
const SPLAT_FRACTION: f64 = 1.0 / 24.0;

/// `sin θ` of the widest circle of latitude in the band of a lat-long map from `v0` to `v1`
/// (`v` from 0 at the top to 1 at the bottom): how wide the band's texels are across.
pub fn latlong_widest_sin(v0: f64, v1: f64) -> f64 {
    use std::f64::consts::PI;
    if v0 <= 0.5 && v1 >= 0.5 {
        1.0
    } else {
        (PI * v0).sin().max((PI * v1).sin())
    }
}

/// Resamples a lat-long map into a cube map in world orientation.
///
/// `to_world` turns a map direction into a world direction (the scene's `rotation_y`). Each
/// lat-long texel is split into sub-texels no wider than `SPLAT_FRACTION` of a cube texel (fewer
/// across a row towards the poles, where rows are short), and each sub-texel is splatted, with its
/// exact solid angle as weight, into the cube texel its centre falls in. A cube texel's radiance
/// is the weighted mean of what landed in it: an area-weighted box filter, which low-passes the
/// map before downsampling. So a uniform map stays exactly uniform, and a small bright source keeps
/// its energy up to the splat's solid-angle mismatch (under 1 %).
pub fn resample_latlong(
    map: &LatLongMap,
    to_world: Quat,
    scale: f32,
    layout: &CubeLayout,
) -> CubeMap {
    use std::f64::consts::{PI, TAU};
    let n = layout.n;
    // The smallest cube texel is at a face corner: about a third the width of a centre texel.
    let target = std::f64::consts::FRAC_PI_2 / n as f64 / 3.0 * SPLAT_FRACTION;
    let sub_v = ((PI / map.height as f64) / target).ceil().max(1.0) as usize;
    let rows = map.height * sub_v;

    // Per-row partial sums, merged in row order, so the result does not depend on thread timing.
    let partials: Vec<Vec<(usize, glam::DVec4)>> = (0..rows)
        .into_par_iter()
        .map(|r| {
            let (v0, v1) = (r as f64 / rows as f64, (r + 1) as f64 / rows as f64);
            let ring = (PI * v0).cos() - (PI * v1).cos();
            let widest = latlong_widest_sin(v0, v1);
            let sub_u = ((TAU / map.width as f64 * widest) / target).ceil().max(1.0) as usize;
            let cols = map.width * sub_u;
            let omega = TAU / cols as f64 * ring;
            let v = (0.5 * (v0 + v1)) as f32;
            let j = r / sub_v;
            let mut out: Vec<(usize, glam::DVec4)> = Vec::with_capacity(64);
            for c in 0..cols {
                let u = ((c as f64 + 0.5) / cols as f64) as f32;
                let t = layout.texel_index(to_world * latlong_to_direction(u, v));
                let l = map.texel(c / sub_u, j).as_dvec3() * omega;
                let splat = glam::DVec4::new(l.x, l.y, l.z, omega);
                match out.last_mut() {
                    Some((last, acc)) if *last == t => *acc += splat,
                    _ => out.push((t, splat)),
                }
            }
            out
        })
        .collect();
    let mut acc = vec![glam::DVec4::ZERO; layout.len()];
    for row in partials {
        for (t, splat) in row {
            acc[t] += splat;
        }
    }
    let texels = acc
        .iter()
        .map(|a| {
            if a.w > 0.0 {
                (a.truncate() / a.w).as_vec3() * scale
            } else {
                Vec3::ZERO
            }
        })
        .collect();
    CubeMap { n, texels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solid_angles_sum_to_four_pi() {
        for n in [1, 2, 8, 32, 64] {
            let layout = CubeLayout::new(n);
            let sum: f64 = layout.solid_angles.iter().map(|&w| w as f64).sum();
            assert!(
                (sum - 4.0 * std::f64::consts::PI).abs() < 1e-5,
                "n={n}: {sum}"
            );
        }
    }

    #[test]
    fn corner_texels_are_smaller_than_centre_texels() {
        // An unweighted sum would over-weight corners by this factor, which tends to 3√3 ≈ 5.2
        // as n grows (algorithms.md §1.3); 4.86 at n = 32.
        let ratio = |n: usize| {
            let layout = CubeLayout::new(n);
            layout.solid_angles[(n / 2) * n + n / 2] / layout.solid_angles[0]
        };
        assert!((ratio(32) - 4.86).abs() < 0.01, "{}", ratio(32));
        assert!((ratio(512) - 27f32.sqrt()).abs() < 0.03, "{}", ratio(512));
    }

    #[test]
    fn face_mapping_round_trips() {
        let layout = CubeLayout::new(16);
        for (t, &d) in layout.directions.iter().enumerate() {
            assert_eq!(layout.texel_index(d), t);
        }
        let faces = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        for (f, d) in faces.into_iter().enumerate() {
            assert_eq!(direction_to_face(d).0, f);
        }
    }
}

//! Cube maps with exact texel solid angles, and lat-long → cube resampling that keeps energy.
//!
//! Faces are ordered +X, −X, +Y, −Y, +Z, −Z (conventions.md) and laid out like OpenGL/Vulkan cube
//! textures: on each face `(u, v) ∈ [−1, 1]²`, column `i` grows with `u`, row `j` with `v`.

use glam::{Quat, Vec3};
use rayon::prelude::*;

use super::latlong_to_direction;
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

impl CubeLayout {
    pub fn new(n: usize) -> CubeLayout {
        assert!(n > 0, "cube size must be positive");
        let edge = |k: usize| -1.0 + 2.0 * k as f64 / n as f64;
        // Solid angle of the face rectangle from the face centre to (u, v).
        let area = |u: f64, v: f64| (u * v).atan2((u * u + v * v + 1.0).sqrt());
        let mut directions = Vec::with_capacity(6 * n * n);
        let mut solid_angles = Vec::with_capacity(6 * n * n);
        for face in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    let (u0, u1, v0, v1) = (edge(i), edge(i + 1), edge(j), edge(j + 1));
                    let omega = area(u0, v0) - area(u0, v1) - area(u1, v0) + area(u1, v1);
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
        let (i0, j0) = (x.floor() as usize, y.floor() as usize);
        let (i1, j1) = ((i0 + 1).min(n - 1), (j0 + 1).min(n - 1));
        let (fx, fy) = (x - i0 as f32, y - j0 as f32);
        let at = |i: usize, j: usize| self.texels[(face * n + j) * n + i];
        let top = at(i0, j0).lerp(at(i1, j0), fx);
        let bottom = at(i0, j1).lerp(at(i1, j1), fx);
        top.lerp(bottom, fy)
    }
}

/// Resamples a lat-long map into a cube map in world orientation.
///
/// `to_world` turns a map direction into a world direction (the scene's `rotation_y`). Each
/// lat-long texel is split into sub-texels no wider than a quarter of a cube texel, and each
/// sub-texel's radiance × exact solid angle is added to the cube texel its centre falls in; the
/// sum is then divided by that texel's solid angle. This is an area-weighted box filter: it
/// low-passes before downsampling, so the total `Σ L Δω` of the map (and of every small bright
/// source in it) is kept exactly.
pub fn resample_latlong(map: &LatLongMap, to_world: Quat, scale: f32, layout: &CubeLayout) -> CubeMap {
    let n = layout.n;
    let target = std::f64::consts::FRAC_PI_2 / n as f64 / 4.0;
    let sub_v = ((std::f64::consts::PI / map.height as f64) / target).ceil().max(1.0) as usize;
    let sub_u = ((std::f64::consts::TAU / map.width as f64) / target).ceil().max(1.0) as usize;
    let (rows, cols) = (map.height * sub_v, map.width * sub_u);
    let du = std::f64::consts::TAU / cols as f64;

    // Per-row partial sums, merged afterwards, so the result does not depend on thread timing.
    let partials: Vec<Vec<(usize, Vec3)>> = (0..rows)
        .into_par_iter()
        .map(|r| {
            let v0 = r as f64 / rows as f64;
            let v1 = (r + 1) as f64 / rows as f64;
            let omega =
                (du * ((std::f64::consts::PI * v0).cos() - (std::f64::consts::PI * v1).cos())) as f32;
            let v = (0.5 * (v0 + v1)) as f32;
            let j = r / sub_v;
            let mut out: Vec<(usize, Vec3)> = Vec::with_capacity(cols);
            for c in 0..cols {
                let u = ((c as f64 + 0.5) / cols as f64) as f32;
                let d = to_world * latlong_to_direction(u, v);
                let energy = map.texel(c / sub_u, j) * omega;
                let t = layout.texel_index(d);
                match out.last_mut() {
                    Some((last, acc)) if *last == t => *acc += energy,
                    _ => out.push((t, energy)),
                }
            }
            out
        })
        .collect();
    let mut acc = vec![glam::DVec3::ZERO; layout.len()];
    for row in partials {
        for (t, e) in row {
            acc[t] += e.as_dvec3();
        }
    }
    let texels = acc
        .iter()
        .zip(&layout.solid_angles)
        .map(|(&e, &omega)| (e / omega as f64).as_vec3() * scale)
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
            assert!((sum - 4.0 * std::f64::consts::PI).abs() < 1e-5, "n={n}: {sum}");
        }
    }

    #[test]
    fn corner_texels_are_smaller_than_centre_texels() {
        let layout = CubeLayout::new(32);
        let centre = layout.solid_angles[16 * 32 + 16];
        let corner = layout.solid_angles[0];
        let ratio = centre / corner;
        // An unweighted sum would over-weight corners by about 5.2 at this size (algorithms.md §1.3).
        assert!(ratio > 5.0 && ratio < 5.3, "ratio {ratio}");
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

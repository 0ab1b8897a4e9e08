//! The sky a ground plane leaves: a receiver above an infinite horizontal plane sees the map
//! only above the horizon (`d.y > 0`). Cutting the map there once, before the lights are split
//! off it and before `E(N)`, `FIV_tot`, the grids and the self-shadow FIVs are made from it,
//! makes every one of them the upper-half-space quantity the issue asks for, and each blocked
//! direction is blocked once: the ground's share of it is not in the map any more, so a
//! self-shadow FIV or an occluder's grid subtracts only light the ground left (no overlap to
//! correct, no pixel clamped to black by the two together).
//!
//! Exact for an infinite plane; a finite ground mesh lets through, beyond its edge, the light
//! of a band just below the horizon (of depression `atan(h / d)` for a receiver at height `h`
//! whose view of the edge is `d` away), which this drops (docs/ground.md bounds it).
//!
//! The map's rotation is about +Y, so its horizon is the world's: the cut is made in map space.

use glam::Vec3;

use crate::import::LatLongMap;

/// The share of row `j`'s solid angle (of a map `height` rows tall) above the horizon: 1 above
/// it, 0 below, and for a row across it (an odd height's middle row) the part above, exactly:
/// `cos θ₀ / (cos θ₀ − cos θ₁)` over the row's polar angles `θ₀ < π/2 < θ₁`.
pub fn share_above(j: usize, height: usize) -> f32 {
    // The horizon is at row `height / 2`: compared in whole rows, not in cosines that round.
    if 2 * (j + 1) <= height {
        return 1.0;
    }
    if 2 * j >= height {
        return 0.0;
    }
    let theta = |k: usize| std::f64::consts::PI * k as f64 / height as f64;
    let (c0, c1) = (theta(j).cos(), theta(j + 1).cos());
    (c0 / (c0 - c1)) as f32
}

/// `map` with the sky below the horizon blocked: each row scaled by [`share_above`].
pub fn above_horizon(map: &LatLongMap) -> LatLongMap {
    let mut cut = map.clone();
    scale_rows(&mut cut, |j| share_above(j, map.height));
    cut
}

/// What [`above_horizon`] took out of `map`: the sky below the horizon alone.
pub fn below_horizon(map: &LatLongMap) -> LatLongMap {
    let mut cut = map.clone();
    scale_rows(&mut cut, |j| 1.0 - share_above(j, map.height));
    cut
}

fn scale_rows(map: &mut LatLongMap, share: impl Fn(usize) -> f32) {
    let w = map.width;
    for (j, row) in map.texels.chunks_mut(w).enumerate() {
        let k = share(j);
        if k != 1.0 {
            row.iter_mut().for_each(|t| *t *= k);
        }
    }
}

/// `a + b` texel by texel (maps of one size).
pub fn sum(a: &LatLongMap, b: &LatLongMap) -> LatLongMap {
    debug_assert_eq!((a.width, a.height), (b.width, b.height));
    let mut out = a.clone();
    for (t, &u) in out.texels.iter_mut().zip(&b.texels) {
        *t += u;
    }
    out
}

/// Irradiance at a normal `n` (unit) from a uniform sky of radiance 1 over the upper half-space
/// only: `π (1 + n_y) / 2`. The analytic case the cut map is tested against.
pub fn uniform_sky_irradiance(n: Vec3) -> f32 {
    std::f32::consts::PI * (1.0 + n.y) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{EnvLighting, EnvPlacement};
    use std::sync::Arc;

    #[test]
    fn rows_split_at_the_horizon() {
        assert_eq!(share_above(3, 8), 1.0);
        assert_eq!(share_above(4, 8), 0.0);
        // An odd height's middle row lies across the horizon symmetrically.
        assert!((share_above(2, 5) - 0.5).abs() < 1e-6);
        let map = LatLongMap::from_texels(4, 5, vec![Vec3::ONE; 20]);
        let (up, down) = (above_horizon(&map), below_horizon(&map));
        let whole = sum(&up, &down);
        assert!(whole.texels.iter().all(|t| *t == Vec3::ONE));
        assert_eq!(up.texels[19], Vec3::ZERO);
        assert_eq!(down.texels[0], Vec3::ZERO);
    }

    /// A uniform sky cut at the horizon: `E(N)` is the upper-half-space integral
    /// `π (1 + n_y) / 2` for every normal, and `FIV_tot` points up with length `π`
    /// (`∫_{upper} ω dω = π ŷ`), each to the discretisation of a 6×32² cube of a 256×128 map.
    #[test]
    fn uniform_sky_above_the_ground() {
        let map = LatLongMap::from_texels(256, 128, vec![Vec3::ONE; 256 * 128]);
        let cut = Arc::new(above_horizon(&map));
        let placement = EnvPlacement {
            rotation_y_deg: 30.0,
            intensity: 1.0,
        };
        let env = EnvLighting::new(cut, placement, 32);
        let mut worst = 0.0f32;
        for k in 0..200 {
            // Normals spread over the sphere (a Fibonacci lattice).
            let y = 1.0 - 2.0 * (k as f32 + 0.5) / 200.0;
            let phi = k as f32 * 2.399_963;
            let r = (1.0 - y * y).sqrt();
            let n = Vec3::new(r * phi.cos(), y, r * phi.sin());
            let e = env.irradiance.sample(n).x;
            worst = worst.max((e - uniform_sky_irradiance(n)).abs() / std::f32::consts::PI);
        }
        // Measured 0.006 of π: the cube's texels across the horizon blur it by half a texel.
        assert!(worst < 0.01, "worst |E − π(1+n_y)/2| / π = {worst}");
        let f = env.fiv_total.0[0];
        assert!(
            (f - Vec3::Y * std::f32::consts::PI).length() < 0.01 * std::f32::consts::PI,
            "FIV_tot {f}"
        );
    }
}

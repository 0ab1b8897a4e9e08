//! The occluder grid as the CPU shading reads it (algorithms.md §1.6): every sample's FIV, its
//! blocked radiance and its validity packed into one 64-byte cache line, so that a trilinear
//! lookup is eight straight runs of multiply-adds over contiguous memory.
//!
//! [`FivGrid`] keeps the baked layout (the FIVs, the blocked radiance and the validity in three
//! arrays, as the cache and the GPU take them); a lookup from it touched three arrays at eight
//! corners and branched on each corner's validity. Here an invalid sample is stored as zeros
//! with weight 0, so leaving it out and renormalising (§1.4 (a)) is the same sum as every other
//! corner's: the weights' sum rides along in lane 12.

use glam::Vec3;

use crate::approx::index_part;
use crate::bake::grid::IndexMap;
use crate::bake::FivGrid;
use crate::env::Fiv;
use crate::shading::occlusion::{GridValue, Reach};

/// Lanes of a packed sample: the FIV's 9 (RGB × xyz), the blocked radiance's 3, the weight.
const MASS: usize = 9;
const WEIGHT: usize = 12;

#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct Sample([f32; 16]);

/// A grid ready for lookups ([`GridLookup::value`]); built once per grid, shared by its instances.
#[derive(Debug, Clone)]
pub struct GridLookup {
    samples: Vec<Sample>,
    radius: f32,
    spec: crate::bake::GridSpec,
    index: IndexMap,
}

impl GridLookup {
    pub fn new(grid: &FivGrid) -> GridLookup {
        let samples = (0..grid.data.len())
            .map(|s| {
                let mut v = [0.0; 16];
                if grid.valid[s] {
                    v[..MASS].copy_from_slice(&grid.data[s].to_array());
                    if grid.spec.with_mass {
                        v[MASS..WEIGHT].copy_from_slice(&grid.mass[s].to_array());
                    }
                    v[WEIGHT] = 1.0;
                }
                Sample(v)
            })
            .collect();
        GridLookup {
            samples,
            radius: grid.radius,
            spec: grid.spec,
            index: IndexMap::new(&grid.spec, grid.radius),
        }
    }

    /// Trilinear interpolation at offset `q` from the grid's centre (occluder frame), in index
    /// space with θ wrapped. Corners the bake left invalid (inside the mesh, past the layer
    /// next to its surface that it fills from the surface, `bake::bake_occluder_grid`) are left
    /// out and the weights renormalised (§1.4 (a)); `None` past `reach`'s last shell or when no
    /// corner is valid. The blocked radiance, where stored, is interpolated with the same
    /// weights.
    ///
    /// Over the last radial interval in reach the value fades linearly to zero (§1.15's "fade
    /// over the last interval"): the grid stops there, and without the fade its shadow would end
    /// in a step — a visible ring on the receiver — instead of meeting the unshadowed value.
    pub fn value(&self, q: Vec3, reach: Reach) -> Option<GridValue> {
        let limit = reach.factor * self.radius;
        if q.length_squared() > limit * limit {
            return None;
        }
        let spec = &self.spec;
        let [fi, fj, fk] = self.index.index(q);
        let (nt, np, nr) = (
            spec.size.theta as usize,
            spec.size.phi as usize,
            spec.size.rho as usize,
        );
        // `fi` lies in [0, Nθ) (`IndexMap::index`): the wrap is a comparison, not a division.
        // The indices are ≥ 0, so their integer parts are the conversions and the fractions
        // what is left: `fract` would call the library's `truncf` three times a lookup (the
        // baseline x86-64 target has no rounding instruction), the same values. Through `u32`
        // (`approx::index_part`): far below 2³², and cheaper both ways than `usize`.
        let (ui, uj, uk) = (index_part(fi), index_part(fj), index_part(fk));
        let (ti, tj, tk) = (fi - ui as f32, fj - uj as f32, fk - uk as f32);
        let (ui, uj, uk) = (ui as usize, uj as usize, uk as usize);
        let (i0, j0, k0) = (ui.min(nt - 1), uj, uk);
        let i1 = if i0 + 1 == nt { 0 } else { i0 + 1 };
        let (j1, k1) = ((j0 + 1).min(np - 1), (k0 + 1).min(nr - 1));
        let mut acc = [0.0f32; 16];
        for (k, wk) in [(k0, 1.0 - tk), (k1, tk)] {
            for (j, wj) in [(j0, 1.0 - tj), (j1, tj)] {
                let row = nt * (j + np * k);
                for (i, wi) in [(i0, 1.0 - ti), (i1, ti)] {
                    let w = wi * wj * wk;
                    let s = &self.samples[row + i].0;
                    for (a, x) in acc.iter_mut().zip(s) {
                        *a += w * x;
                    }
                }
            }
        }
        let total = acc[WEIGHT];
        if total <= 1e-6 {
            return None;
        }
        let fade = ((reach.shells - 1) as f32 - fk).clamp(0.0, 1.0);
        let scale = fade / total;
        let lane = |l: usize| Vec3::new(acc[l], acc[l + 1], acc[l + 2]) * scale;
        Some(GridValue {
            fiv: Fiv([lane(0), lane(3), lane(6)]),
            mass: spec.with_mass.then(|| lane(MASS)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bake::GridSpec;
    use crate::scene::{GridSize, RadialSpacing};

    /// An 8×5×4 grid (linear shells from 0.2 to 8) whose every sample holds its shell index `k`
    /// in each FIV value and `2k` as blocked radiance.
    fn shells_grid() -> FivGrid {
        let size = GridSize {
            theta: 8,
            phi: 5,
            rho: 4,
        };
        let spec = GridSpec::new(size, RadialSpacing::Linear).with_mass(true);
        let n = spec.samples();
        let k_of = |s: usize| (s / (8 * 5)) as f32;
        FivGrid {
            spec,
            center: Vec3::ZERO,
            radius: 1.0,
            data: (0..n).map(|s| Fiv([Vec3::splat(k_of(s)); 3])).collect(),
            valid: vec![true; n],
            mass: (0..n).map(|s| Vec3::splat(2.0 * k_of(s))).collect(),
        }
    }

    /// The point at continuous shell index `k` on the ray through sample (2, 2, ·).
    fn at_shell(grid: &FivGrid, k: f32) -> Vec3 {
        let (lo, hi) = (grid.spec.rho(0, 1.0), grid.spec.rho(3, 1.0));
        let dir = grid.spec.offset(2, 2, 0, 1.0).normalize();
        dir * (lo + (hi - lo) * k / 3.0)
    }

    #[test]
    fn interpolates_renormalises_and_fades() {
        let mut grid = shells_grid();
        let value = |grid: &FivGrid, k: f32| {
            GridLookup::new(grid).value(at_shell(grid, k), Reach::full(grid))
        };
        let v = value(&grid, 1.25).expect("inside");
        assert!((v.fiv.0[1].x - 1.25).abs() < 1e-4, "{v:?}");
        assert!((v.mass.unwrap().z - 2.5).abs() < 1e-4, "{v:?}");
        // Over the last interval the value fades to zero at ρ_max: at 2.5, half of 2.5.
        let v = value(&grid, 2.5).expect("inside");
        assert!((v.fiv.0[0].y - 1.25).abs() < 1e-4, "{v:?}");
        // Shell 2 left invalid: the corners on shell 1 alone, renormalised.
        for s in 2 * 40..3 * 40 {
            grid.valid[s] = false;
        }
        let v = value(&grid, 1.25).expect("shell 1 is valid");
        assert!((v.fiv.0[2].z - 1.0).abs() < 1e-5, "{v:?}");
        assert!((v.mass.unwrap().x - 2.0).abs() < 1e-5, "{v:?}");
        // No valid corner: nothing.
        for s in 40..2 * 40 {
            grid.valid[s] = false;
        }
        assert_eq!(value(&grid, 1.25), None);
        // Past the reach: nothing, without a lookup.
        let short = Reach::from_data(&grid, Vec3::splat(1e9), 1.0);
        assert!(short.shells < 4);
        assert_eq!(
            GridLookup::new(&grid).value(at_shell(&grid, 3.0), short),
            None
        );
    }
}

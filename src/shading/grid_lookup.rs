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
        let (i0, j0, k0) = ((fi as usize).min(nt - 1), fj as usize, fk as usize);
        let (ti, tj, tk) = (fi.fract(), fj.fract(), fk.fract());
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

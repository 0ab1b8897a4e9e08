//! Bakers (CPU, no GPU types): occluder FIV grids, per-vertex self-shadow FIVs.

pub mod codec;
pub mod grid;
pub mod occluder;
pub mod self_shadow;
pub mod walls;

pub use grid::{storage_bytes, FivGrid, GridSpec};
pub use occluder::{bake_occluder_grid, lit_texels, BakeStats, LitTexels, Occluder};
pub use self_shadow::bake_self_shadow;

/// Maps `items` in parallel (order kept), reporting progress once per chunk of items rather than
/// per item: a progress sink usually takes a lock.
pub(crate) fn par_map_with_progress<T: Sync, R: Send>(
    items: &[T],
    units: impl Fn(&T) -> u64 + Sync,
    f: impl Fn(&T) -> R + Sync,
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<R> {
    use rayon::prelude::*;
    const CHUNK: usize = 64;
    items
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let out: Vec<R> = chunk.iter().map(&f).collect();
            progress(chunk.iter().map(&units).sum());
            out
        })
        .collect()
}

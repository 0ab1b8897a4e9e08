//! Bakers (CPU, no GPU types): occluder FIV grids, per-vertex self-shadow FIVs.

pub mod codec;
pub mod grid;
pub mod occluder;
pub mod self_shadow;

pub use grid::{storage_bytes, FivGrid, GridSpec};
pub use occluder::{bake_occluder_grid, lit_texels, BakeStats, Occluder};
pub use self_shadow::bake_self_shadow;

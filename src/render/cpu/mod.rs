//! CPU renderers: the brute-force ground truth and the CPU twin of the FIV renderer.

pub mod fiv;
pub mod ground_truth;
pub mod lights;
pub mod shadow_tiles;
pub mod visibility;

pub use fiv::{FivRenderer, FrameScratch, PlacedGrid};
pub use ground_truth::{GroundTruth, GroundTruthOptions, ShadowTracing};

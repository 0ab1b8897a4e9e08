//! CPU renderers: the brute-force ground truth (and, later, the CPU twin of the FIV renderer).

pub mod ground_truth;

pub use ground_truth::{GroundTruth, GroundTruthOptions};

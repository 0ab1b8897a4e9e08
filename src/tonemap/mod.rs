//! Tone mapping HDR frames for display. For now the Reinhard et al. 2002 global operator.

mod global;

pub use global::{log_average_luminance, reinhard_global, GlobalParams};

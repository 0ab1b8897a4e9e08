//! Which FIV renderer runs a frame: the GPU path, or its CPU twin (the reference, and the
//! fallback when no adapter exists).

use crate::gpu::{GpuContext, GpuError};

/// What the user asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// The GPU when an adapter exists, else the CPU (and say so).
    #[default]
    Auto,
    Cpu,
    Gpu,
}

/// What was picked: a device, or the CPU with the reason.
pub struct FivDevice {
    pub gpu: Option<GpuContext>,
    /// Why the CPU runs under `Auto` (no adapter, and the adapter error).
    pub fallback: Option<String>,
}

impl FivDevice {
    /// Picks the renderer. Only an explicit `Gpu` turns a missing adapter into an error.
    pub fn select(backend: Backend) -> Result<FivDevice, GpuError> {
        match backend {
            Backend::Cpu => Ok(FivDevice {
                gpu: None,
                fallback: None,
            }),
            Backend::Gpu => Ok(FivDevice {
                gpu: Some(GpuContext::new()?),
                fallback: None,
            }),
            Backend::Auto => Ok(match GpuContext::new() {
                Ok(ctx) => FivDevice {
                    gpu: Some(ctx),
                    fallback: None,
                },
                Err(e) => FivDevice {
                    gpu: None,
                    fallback: Some(format!("{e}; rendering on the CPU")),
                },
            }),
        }
    }

    /// `"gpu: <adapter>"` or `"cpu"`.
    pub fn describe(&self) -> String {
        match &self.gpu {
            Some(ctx) => format!("gpu: {}", ctx.describe()),
            None => "cpu".into(),
        }
    }
}

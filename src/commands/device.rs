//! Device selection shared by the subcommands that can use the GPU.

use anyhow::Result;
use fiv::render::{Backend, FivDevice};

/// The device FIV frames and tone mapping run on, opened on first use (a scene that fails to
/// load never starts a GPU) and announced, with its fallback explained, once per run.
pub(crate) struct LazyDevice {
    backend: Backend,
    device: std::cell::OnceCell<FivDevice>,
}

impl LazyDevice {
    pub(crate) fn new(backend: Backend) -> LazyDevice {
        LazyDevice {
            backend,
            device: std::cell::OnceCell::new(),
        }
    }

    pub(crate) fn get(&self) -> Result<&FivDevice> {
        if let Some(d) = self.device.get() {
            return Ok(d);
        }
        let device = FivDevice::select(self.backend)?;
        if let Some(why) = &device.fallback {
            eprintln!("note: {why}");
        }
        Ok(self.device.get_or_init(|| device))
    }
}

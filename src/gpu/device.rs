//! Adapter and device selection. Headless: no surface is needed to render a frame.
//!
//! The instance honours wgpu's environment variables (`WGPU_BACKEND`, `WGPU_ADAPTER_NAME`,
//! `WGPU_POWER_PREF`, ...), which only `*_from_env` constructors read; Mesa's lavapipe is pinned
//! with `VK_DRIVER_FILES`.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum GpuError {
    #[error("no GPU adapter found ({0}); install a Vulkan driver (Debian: mesa-vulkan-drivers) or use --backend cpu")]
    NoAdapter(String),
    #[error("the GPU adapter {adapter} refused a device: {reason}")]
    Device { adapter: String, reason: String },
    #[error("{what} needs {needed} bytes in one buffer, the adapter allows {limit}")]
    TooLarge {
        what: &'static str,
        needed: u64,
        limit: u64,
    },
    #[error("the background map is {width}x{height}, the adapter's largest 2D texture is {limit}")]
    TextureTooLarge { width: u32, height: u32, limit: u32 },
    #[error(transparent)]
    Shader(#[from] super::shaders::ShaderError),
    #[error("GPU error during {stage}: {message}")]
    Validation {
        stage: &'static str,
        message: String,
    },
    #[error("reading the frame back failed: {0}")]
    Readback(String),
}

/// A device and its queue, and what it is. The instance and adapter are kept so a window can
/// make a surface on the same device.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// The first adapter the environment allows, with the adapter's own limits (large grids
    /// need storage buffers past WebGPU's defaults). Headless: no display is needed.
    pub fn new() -> Result<GpuContext, GpuError> {
        Self::open(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
    }

    /// As [`GpuContext::new`], on an instance that knows the windowing system's display, for
    /// presenting to windows of it.
    pub fn with_display(
        display: impl wgpu::rwh::HasDisplayHandle + std::fmt::Debug + Send + Sync + 'static,
    ) -> Result<GpuContext, GpuError> {
        Self::open(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
            Box::new(display),
        ))
    }

    fn open(descriptor: wgpu::InstanceDescriptor) -> Result<GpuContext, GpuError> {
        let instance = wgpu::Instance::new(descriptor);
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env()
                .unwrap_or(wgpu::PowerPreference::HighPerformance),
            ..Default::default()
        };
        let adapter = pollster::block_on(instance.request_adapter(&options))
            .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let desc = wgpu::DeviceDescriptor {
            label: Some("fiv"),
            // Timestamps only time the passes (benchmarks); nothing depends on them.
            required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
            required_limits: limits,
            ..Default::default()
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&desc)).map_err(|e| GpuError::Device {
                adapter: info.name.clone(),
                reason: e.to_string(),
            })?;
        Ok(GpuContext {
            instance,
            adapter,
            device,
            queue,
            info,
        })
    }

    /// Whether the adapter is a software one (lavapipe, WARP, SwiftShader): it rasterizes on the
    /// CPU, where the CPU twin renders a FIV frame faster (docs/measurements.md).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// `"<name> (<backend>, <device type>)"`, for logs.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }

    /// Maps a `MAP_READ` buffer once the queue is done with it and copies its bytes out.
    pub fn read_buffer(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        let readback = |e: &dyn std::fmt::Display| GpuError::Readback(e.to_string());
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| readback(&e))?;
        rx.recv()
            .map_err(|e| readback(&e))?
            .map_err(|e| readback(&e))?;
        let bytes = slice.get_mapped_range().map_err(|e| readback(&e))?.to_vec();
        buffer.unmap();
        Ok(bytes)
    }

    /// Runs `f` and returns the first validation or out-of-memory error it raised.
    pub fn checked<T>(&self, stage: &'static str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let value = f();
        let oom = pollster::block_on(memory.pop());
        let invalid = pollster::block_on(validation.pop());
        match oom.or(invalid) {
            Some(e) => Err(GpuError::Validation {
                stage,
                message: e.to_string(),
            }),
            None => Ok(value),
        }
    }
}

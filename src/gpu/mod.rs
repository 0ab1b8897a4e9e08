//! What every GPU user shares — the FIV renderer, the tone mapper and the viewer: the device
//! ([`GpuContext`], chosen once), the WGSL sources in `shaders/` validated with naga before wgpu
//! sees them ([`shaders`]), and GPU timestamp queries ([`PassTimes`]).

mod device;
pub mod shaders;
pub mod timing;

pub use device::{GpuContext, GpuError};
pub use shaders::{ShaderError, ShaderModule};
pub use timing::PassTimes;

//! The GPU FIV renderer (wgpu + WGSL from `shaders/`), the twin of [`crate::render::cpu::fiv`]:
//! device selection, shader validation, host mirrors of the shader structs, and one pass per
//! file.

mod device;
mod gbuffer_pass;
pub mod layout;
mod renderer;
mod resources;
mod shade_pass;
pub mod shaders;
mod timing;

pub use device::{GpuContext, GpuError};
pub use renderer::{FrameTime, GpuFivRenderer};
pub use shaders::{ShaderError, ShaderModule};
pub use timing::PassTimes;

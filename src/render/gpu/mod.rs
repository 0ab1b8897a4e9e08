//! The GPU FIV renderer (wgpu + WGSL from `shaders/`), the twin of [`crate::render::cpu::fiv`]:
//! host mirrors of the shader structs, the scene's GPU resources, and one pass per file. The
//! device and the shader loader it shares with the tone mapper and the viewer are [`crate::gpu`].

mod binding;
pub mod constants;
mod gbuffer_pass;
pub mod layout;
mod packing;
mod renderer;
mod resources;
mod shade_pass;
mod shadow_pass;
mod shadow_pyramid;

pub use renderer::{FivShaders, FrameTime, GpuFivRenderer};

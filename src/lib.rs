//! fiv: diffuse objects lit by a distant HDR environment map, with soft shadows from other
//! objects and from themselves, rendered in real time with Fullsphere Irradiance Vectors (FIV
//! grids baked around each occluder, per-vertex self-shadow FIVs) on the GPU or its CPU twin, and
//! by brute force (the ground truth they are measured against); HDR output tone-mapped for
//! display by Reinhard's global, local or selective operator.
//!
//! Data flows one way through the modules, in this order: [`scene`] (RON → resolved scene),
//! [`import`] (files → meshes and lat-long maps), [`env`](mod@env) (cube map, irradiance, `FIV_tot`),
//! [`bake`] and [`assets`] (FIV grids and self-shadow FIVs, through the content-addressed
//! [`cache`]), [`render`] (geometry, camera, the FIV renderers and the ground truth, with
//! [`shading`] shared by CPU and GPU), [`tonemap`], [`output`]. [`pipeline`] wires them;
//! [`study`] sweeps speed against accuracy; [`watch`] and [`viewer`] are what `fiv watch` adds
//! around them (file watching, the window).

pub mod approx;
pub mod assets;
pub mod bake;
pub mod cache;
pub mod caps;
pub mod deform;
pub mod env;
pub mod gpu;
pub mod hdr;
pub mod import;
pub mod input;
pub mod keyframes;
pub mod memory;
pub mod metrics;
pub mod output;
pub mod pipeline;
pub mod raycast;
pub mod render;
pub mod scene;
pub mod shading;
pub mod study;
pub mod tonemap;
pub mod viewer;
pub mod watch;

/// Whether process `pid` (another one) has exited: `Some` only where the OS lists processes under
/// `/proc`. For removing the temporary files of writers that were killed mid-write.
pub fn process_has_exited(pid: u32) -> Option<bool> {
    if !std::path::Path::new("/proc/self").exists() {
        return None;
    }
    Some(pid != std::process::id() && !std::path::Path::new(&format!("/proc/{pid}")).exists())
}

/// Peak resident memory of this process in bytes (Linux `VmHWM`), if the OS reports it.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

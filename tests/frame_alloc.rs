//! The CPU twin as a live view renders it (#17): frame after frame into the last frame's image and
//! [`FrameScratch`], a frame allocates nothing that grows with the image or the triangles, and
//! gives the same image as a frame rendered from nothing. Its own test binary, because it counts
//! every heap allocation the process makes while the frame runs.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use common::*;
use fiv::hdr::HdrImage;
use fiv::pipeline::SizeOverride;
use fiv::render::cpu::FrameScratch;

/// The system allocator, counting allocations (reallocations included) while `COUNTING` is set.
struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made while `f` runs.
fn allocations(f: impl FnOnce()) -> usize {
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    f();
    COUNTING.store(false, Ordering::SeqCst);
    ALLOCATIONS.load(Ordering::SeqCst)
}

#[test]
fn a_steady_cpu_twin_frame_allocates_only_its_occluder_list() {
    let dir = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    // An occluder over the plane and a self-shadowing one, under the Kerner map (its sun is an
    // extracted light with a shadow map): every term of the frame runs.
    let objects = format!(
        "{SPHERE}\n(mesh: \"meshes/sphere.obj\", scale: 0.4, translation: (1.1, 0.5, -0.4)),"
    );
    let path = sphere_scene(dir.path(), "kerner", &objects, r#"grid: "32x17x12""#);
    let (p, assets) = prepared(&path, cache.path());
    let fa = p.fiv_assets(&assets, &()).unwrap();
    let twin = p.fiv_renderer(&fa);
    let mut per_size = Vec::new();
    for width in [48, 192] {
        let camera = p
            .camera(SizeOverride {
                width: Some(width),
                height: None,
            })
            .unwrap();
        let (fresh, _) = twin.render(&camera, &|_| {});
        let (mut image, mut scratch) = (HdrImage::new(0, 0), FrameScratch::default());
        twin.render_into(&camera, &mut image, &mut scratch, &|_| {});
        let count = allocations(|| {
            twin.render_into(&camera, &mut image, &mut scratch, &|_| {});
        });
        // The same frame as one rendered from nothing, bit for bit.
        assert_eq!(image.pixels, fresh.pixels, "{width} wide");
        per_size.push(count);
    }
    // One list of the frame's occluders (their per-frame views), at any size: none per pixel,
    // row, band or triangle.
    assert_eq!(per_size, [1, 1], "allocations per frame at 48 and 192 wide");
}

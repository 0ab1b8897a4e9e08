//! Primary visibility by rasterization: which triangle each pixel centre sees, found the way the
//! GPU's G-buffer pass finds it (a depth test per pixel over every triangle) instead of one BVH
//! query per pixel, which was the largest single cost of a CPU-twin frame. The hit itself is
//! then the exact ray-triangle intersection ([`RayScene::primitive_hit`]), so a pixel shades the
//! same point as a ray cast to the same triangle would.
//!
//! Written by hand: the crates that rasterize on the CPU (`euc`, `tiny-skia`, ...) shade colour
//! buffers through their own pipelines; what is needed here is only a triangle id per pixel
//! over the ray caster's own world triangles, which is these few dozen lines.

use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;

use crate::approx;
use crate::raycast::{RayScene, PRIMITIVE_CHUNK};
use crate::render::Camera;

mod cull;
use cull::{CentreCull, ChunkCull};

/// What a pixel sees: no triangle.
pub const NO_PRIMITIVE: u32 = u32::MAX;

/// Rows rasterized together by one task: bands are the unit of parallel work.
const BAND_ROWS: usize = 16;

/// A triangle projected to the film, with what its pixels interpolate.
struct FilmTriangle {
    /// Film positions, in pixels.
    v: [DVec2; 3],
    /// `1/z` (view depth) at each vertex: affine across the film for a planar triangle, so
    /// interpolating it orders surfaces exactly by depth along each pixel's ray.
    inv_z: [f64; 3],
    /// Twice the signed film area.
    area: f64,
    primitive: u32,
    /// The pixel rows and columns whose centres the triangle's bounds contain.
    rows: (usize, usize),
    cols: (usize, usize),
}

/// Triangles projected by one task: the primitives are split into this many runs, each
/// projected into its own list, so the lists can be kept between frames and the order (which
/// decides a tie in depth) does not depend on the threads.
const FILM_RUNS: usize = 64;

/// What the rasterizer works in, kept between frames by whoever renders frame after frame, so
/// that a steady view allocates nothing here ([`primary_visibility_into`]).
#[derive(Default)]
pub struct VisibilityBuffers {
    /// Per pixel, the primitive id seen.
    ids: Vec<u32>,
    /// Per pixel, the `1/z` of what it sees (larger is nearer).
    depth: Vec<f64>,
    /// The projected triangles, one list per run of primitives.
    film: Vec<Vec<FilmTriangle>>,
    /// Per band of rows, the (run, index) of every film triangle whose rows it holds.
    binned: Vec<Vec<(u32, u32)>>,
}

/// Per pixel (row-major), the primitive id of [`RayScene::primitives`] its centre sees, or
/// [`NO_PRIMITIVE`].
pub fn primary_visibility(scene: &RayScene, camera: &Camera) -> Vec<u32> {
    let mut buffers = VisibilityBuffers::default();
    primary_visibility_into(scene, camera, &mut buffers);
    buffers.ids
}

/// [`primary_visibility`] in `buffers`, which keep their memory from the last frame.
pub fn primary_visibility_into<'b>(
    scene: &RayScene,
    camera: &Camera,
    buffers: &'b mut VisibilityBuffers,
) -> &'b [u32] {
    let (w, h) = (camera.width, camera.height);
    let VisibilityBuffers {
        ids,
        depth,
        film,
        binned,
    } = buffers;
    ids.clear();
    ids.resize(w * h, NO_PRIMITIVE);
    if w == 0 || h == 0 {
        return ids;
    }
    depth.clear();
    depth.resize(w * h, 0.0);
    // Anything nearer than this to the eye is clipped away: far below a pixel's footprint for any
    // geometry a camera frames.
    let near = f64::from(scene.extent) * 1e-6;
    let primitives = scene.primitives();
    let chunks = scene.primitive_chunks();
    let (chunk_cull, cull) = (ChunkCull::new(camera, near), CentreCull::new(camera, near));
    let run = primitives.len().div_ceil(FILM_RUNS).max(1);
    film.resize_with(FILM_RUNS, Vec::new);
    film.par_iter_mut().enumerate().for_each(|(r, list)| {
        list.clear();
        let first = (r * run).min(primitives.len());
        let last = (first + run).min(primitives.len());
        let mut start = first;
        while start < last {
            // The rest of this chunk, or of this run, whichever ends first.
            let chunk = start / PRIMITIVE_CHUNK;
            let end = ((chunk + 1) * PRIMITIVE_CHUNK).min(last);
            if chunk_cull.misses_film(chunks[chunk]) {
                start = end;
                continue;
            }
            for (id, t) in (start..end).zip(&primitives[start..end]) {
                if cull.misses_every_centre(t) {
                    continue;
                }
                let view = [t.v0, t.v1, t.v2].map(|p| view_point(camera, Vec3::from(p)));
                list.extend(
                    clip_near(view, near)
                        .into_iter()
                        .flatten()
                        .filter_map(|tri| project(camera, tri, id as u32)),
                );
            }
            start = end;
        }
    });
    let bands = h.div_ceil(BAND_ROWS);
    binned.resize_with(bands, Vec::new);
    binned.iter_mut().for_each(Vec::clear);
    for (r, list) in film.iter().enumerate() {
        for (k, t) in list.iter().enumerate() {
            for band in binned
                .iter_mut()
                .take(t.rows.1 / BAND_ROWS + 1)
                .skip(t.rows.0 / BAND_ROWS)
            {
                band.push((r as u32, k as u32));
            }
        }
    }
    let film = &*film;
    ids.par_chunks_mut(BAND_ROWS * w)
        .zip(depth.par_chunks_mut(BAND_ROWS * w))
        .zip(binned.par_iter())
        .enumerate()
        .for_each(|(band, ((ids, depth), tris))| {
            let w_px = w;
            let first_row = band * BAND_ROWS;
            let rows = ids.len() / w;
            for &(r, k) in tris {
                let t = &film[r as usize][k as usize];
                let (r0, r1) = (t.rows.0.max(first_row), t.rows.1.min(first_row + rows - 1));
                // Each edge function is affine in the pixel position: step it along a row
                // instead of evaluating it afresh, and scale by 1/area once (so a triangle of
                // either winding covers where all three are ≥ 0).
                let inv_area = 1.0 / t.area;
                let edges = [(1, 2), (2, 0), (0, 1)].map(|(a, b)| {
                    let (a, b) = (t.v[a], t.v[b]);
                    // edge(a, b, p) = (b.x − a.x)(p.y − a.y) − (b.y − a.y)(p.x − a.x)
                    let dx = -(b.y - a.y) * inv_area;
                    let dy = (b.x - a.x) * inv_area;
                    (dx, dy, -(dx * a.x + dy * a.y))
                });
                let x0 = t.cols.0 as f64 + 0.5;
                for y in r0..=r1 {
                    let py = y as f64 + 0.5;
                    let mut w = edges.map(|(dx, dy, c)| dx * x0 + dy * py + c);
                    let row = (y - first_row) * w_px;
                    for x in t.cols.0..=t.cols.1 {
                        // Inclusive on every edge: a centre on a shared edge is drawn twice
                        // (the depth test keeps one), never missed.
                        if w[0] >= 0.0 && w[1] >= 0.0 && w[2] >= 0.0 {
                            let inv_z = w[0] * t.inv_z[0] + w[1] * t.inv_z[1] + w[2] * t.inv_z[2];
                            let at = row + x;
                            if inv_z > depth[at] {
                                depth[at] = inv_z;
                                ids[at] = t.primitive;
                            }
                        }
                        for (w, e) in w.iter_mut().zip(&edges) {
                            *w += e.0;
                        }
                    }
                }
            }
        });
    ids
}

/// Camera-frame coordinates (right, up, forward) of world point `p`.
fn view_point(camera: &Camera, p: Vec3) -> DVec3 {
    let v = (p - camera.origin).as_dvec3();
    DVec3::new(
        v.dot(camera.right.as_dvec3()),
        v.dot(camera.up.as_dvec3()),
        v.dot(camera.forward.as_dvec3()),
    )
}

/// The part of a view-space triangle in front of `z = near`: none, itself, or (one corner cut
/// off) two triangles.
fn clip_near(tri: [DVec3; 3], near: f64) -> [Option<[DVec3; 3]>; 2] {
    let inside = tri.map(|p| p.z >= near);
    match inside.iter().filter(|&&i| i).count() {
        3 => [Some(tri), None],
        0 => [None, None],
        _ => {
            // Walk the edges, keeping inside corners and the crossings (Sutherland–Hodgman
            // against one plane): a triangle or a quad.
            let (mut poly, mut len) = ([DVec3::ZERO; 4], 0);
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if inside[k] {
                    poly[len] = a;
                    len += 1;
                }
                if inside[k] != inside[(k + 1) % 3] {
                    poly[len] = a + (b - a) * ((near - a.z) / (b.z - a.z));
                    len += 1;
                }
            }
            [
                Some([poly[0], poly[1], poly[2]]),
                (len == 4).then(|| [poly[0], poly[2], poly[3]]),
            ]
        }
    }
}

/// The film triangle of a view-space triangle in front of the eye, if any pixel centre lies
/// within its bounds and it is not edge-on.
fn project(camera: &Camera, tri: [DVec3; 3], primitive: u32) -> Option<FilmTriangle> {
    let (w, h) = (camera.width as f64, camera.height as f64);
    // The inverse of `Camera::ray_direction`'s film mapping, one division a vertex (for `1/z`,
    // which the depth test interpolates anyway): two million triangles a frame for the crowd.
    let (sx, sy) = (
        0.5 * w / f64::from(camera.tan_half_x),
        0.5 * h / f64::from(camera.tan_half_y),
    );
    let inv_z = tri.map(|p| 1.0 / p.z);
    let v: [DVec2; 3] = std::array::from_fn(|k| {
        let (p, iz) = (tri[k], inv_z[k]);
        DVec2::new(0.5 * w + p.x * iz * sx, 0.5 * h - p.y * iz * sy)
    });
    let area = edge(v[0], v[1], v[2]);
    if area == 0.0 || !area.is_finite() {
        return None;
    }
    let lo = v[0].min(v[1]).min(v[2]);
    let hi = v[0].max(v[1]).max(v[2]);
    // Centres `i + ½` within [lo, hi], clamped to the film first (so the integer parts stay
    // small; a triangle off the film still ends up with first > last).
    let first = |lo: f64, n: f64| -approx::floor_f64(-(lo - 0.5).clamp(0.0, n));
    let last = |hi: f64, n: f64| approx::floor_f64((hi - 0.5).clamp(-1.0, n - 1.0));
    let (x0, x1, y0, y1) = (first(lo.x, w), last(hi.x, w), first(lo.y, h), last(hi.y, h));
    if x0 > x1 || y0 > y1 {
        return None;
    }
    Some(FilmTriangle {
        v,
        inv_z,
        area,
        primitive,
        rows: (y0 as usize, y1 as usize),
        cols: (x0 as usize, x1 as usize),
    })
}

/// Twice the signed area of `(a, b, p)`: which side of edge `a → b` point `p` lies on.
fn edge(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_corner_behind_the_eye_is_cut_into_two_triangles_in_front() {
        let tri = [
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(-1.0, 0.0, 1.0),
        ];
        let [a, b] = clip_near(tri, 0.5);
        let (a, b) = (a.unwrap(), b.unwrap());
        for p in a.iter().chain(&b) {
            assert!(p.z >= 0.5 - 1e-12, "{p}");
        }
        // The kept quad spans z ∈ [0.5, 1]: the triangle less the corner cut off, a similar
        // triangle of 3/4 its height, so 1 − (3/4)² of its area.
        let xz = |t: [DVec3; 3]| {
            let (u, v) = (t[1] - t[0], t[2] - t[0]);
            0.5 * (u.x * v.z - u.z * v.x).abs()
        };
        assert!((xz(a) + xz(b) - 0.4375 * xz(tri)).abs() < 1e-12);
        assert!(matches!(
            clip_near(tri.map(|p| p - DVec3::Z * 5.0), 0.5),
            [None, None]
        ));
    }
}

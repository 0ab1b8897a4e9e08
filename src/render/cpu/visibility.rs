//! Primary visibility by rasterization: which triangle each pixel centre sees, found the way the
//! GPU's G-buffer pass finds it (a depth test per pixel over every triangle) instead of one BVH
//! query per pixel, which was the largest single cost of a CPU-twin frame. The hit itself is
//! then the exact ray-triangle intersection ([`RayScene::primitive_hit`]), so a pixel shades the
//! same point as a ray cast to the same triangle would.
//!
//! Written by hand: the crates that rasterize on the CPU (`euc`, `tiny-skia`, ...) shade colour
//! buffers through their own pipelines; what is needed here is only a triangle id per pixel
//! over the ray caster's own world triangles, which is these few dozen lines.

use glam::{DVec2, DVec3, Vec3, Vec4};
use obvhs::triangle::Triangle;
use rayon::prelude::*;

use crate::approx;
use crate::raycast::RayScene;
use crate::render::Camera;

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
    let cull = CentreCull::new(camera, near);
    let run = primitives.len().div_ceil(FILM_RUNS).max(1);
    film.resize_with(FILM_RUNS, Vec::new);
    film.par_iter_mut().enumerate().for_each(|(r, list)| {
        list.clear();
        let first = (r * run).min(primitives.len());
        let last = (first + run).min(primitives.len());
        for (id, t) in primitives[first..last].iter().enumerate() {
            if cull.misses_every_centre(t) {
                continue;
            }
            let id = (first + id) as u32;
            let view = [t.v0, t.v1, t.v2].map(|p| view_point(camera, Vec3::from(p)));
            list.extend(
                clip_near(view, near)
                    .into_iter()
                    .flatten()
                    .filter_map(|tri| project(camera, tri, id)),
            );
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

/// Film coordinates a single-precision projection is trusted at (pixels from the film's
/// corner): the floors below stay exact, and the film's own rounding small.
const TRUSTED_FILM: f32 = 4096.0;
/// How much wider than its single-precision bounds, besides their rounding bound, a triangle
/// is taken to be before it is said to miss every pixel centre (pixels).
const CENTRE_MARGIN: f32 = 1.0 / 64.0;
/// Rounding of the view transform, in units of `f32::EPSILON` times the L1 length of a corner's
/// offset from the eye: three products and two sums, bounded with room to spare.
const VIEW_ROUNDING: f32 = 8.0;
/// Rounding of the film mapping (a division and two products), in units of `f32::EPSILON` of
/// the film coordinates.
const FILM_ROUNDING: f32 = 8.0;

/// A first look at a triangle in single precision, four lanes at once: whether it certainly
/// covers no pixel centre. Most triangles of a mesh seen from afar are smaller than a pixel
/// and fall between centres (nine in ten of the frame bench crowd's 2.2 million); this spares
/// them the exact double-precision setup ([`view_point`], [`clip_near`], [`project`]), which
/// still decides every triangle let through. It says "misses" only for a triangle wholly in
/// front of twice the near plane (no clipping), whose film bounds lie within [`TRUSTED_FILM`]
/// and, widened by their rounding bound and [`CENTRE_MARGIN`], hold no centre: so it drops only
/// triangles [`project`] would drop, and the ids are the same. The bound matters for a
/// telephoto camera, whose film scale magnifies the view transform's rounding: at a 1° field of
/// view and 1000 pixels it is already about a hundredth of a pixel.
struct CentreCull {
    origin: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// Film centre and scale of `Camera::ray_direction`'s mapping, as in [`project`].
    half: (f32, f32),
    scale: (f32, f32),
    size: (f32, f32),
    near: f32,
}

impl CentreCull {
    fn new(camera: &Camera, near: f64) -> CentreCull {
        let (w, h) = (camera.width as f32, camera.height as f32);
        CentreCull {
            origin: camera.origin,
            right: camera.right,
            up: camera.up,
            forward: camera.forward,
            half: (0.5 * w, 0.5 * h),
            scale: (0.5 * w / camera.tan_half_x, 0.5 * h / camera.tan_half_y),
            size: (w, h),
            near: 2.0 * near as f32,
        }
    }

    fn misses_every_centre(&self, t: &Triangle) -> bool {
        // The three corners on lanes (the fourth repeats the third), relative to the eye.
        let o = self.origin;
        let xs = Vec4::new(t.v0.x, t.v1.x, t.v2.x, t.v2.x) - Vec4::splat(o.x);
        let ys = Vec4::new(t.v0.y, t.v1.y, t.v2.y, t.v2.y) - Vec4::splat(o.y);
        let zs = Vec4::new(t.v0.z, t.v1.z, t.v2.z, t.v2.z) - Vec4::splat(o.z);
        let along = |a: Vec3| xs * a.x + ys * a.y + zs * a.z;
        let depth = along(self.forward);
        // Written so that a NaN anywhere leaves the triangle to the exact path.
        if !depth.cmpgt(Vec4::splat(self.near)).all() {
            return false;
        }
        let inv = Vec4::ONE / depth;
        let (sx, sy) = (along(self.right) * inv, along(self.up) * inv);
        let fx = Vec4::splat(self.half.0) + sx * self.scale.0;
        let fy = Vec4::splat(self.half.1) - sy * self.scale.1;
        let trusted = Vec4::splat(TRUSTED_FILM);
        if !(fx.abs().cmplt(trusted).all() && fy.abs().cmplt(trusted).all()) {
            return false;
        }
        // How far the exact film position can lie from this one. The view coordinates are each
        // off by at most `VIEW_ROUNDING·ε·|d|₁`, and the film position `half ± scale·v/z` moves
        // by `scale/z` per unit of `v` and by `|v/z|·scale/z` per unit of `z`; the mapping's
        // own rounding is relative to the film coordinates.
        let view = VIEW_ROUNDING * f32::EPSILON * (xs.abs() + ys.abs() + zs.abs()) * inv;
        let film = |s: Vec4, scale: f32, half: f32, f: Vec4| {
            (view * scale * (Vec4::ONE + s.abs())
                + FILM_ROUNDING * f32::EPSILON * (f.abs() + Vec4::splat(half)))
            .max_element()
        };
        let ex = film(sx, self.scale.0, self.half.0, fx) + CENTRE_MARGIN;
        let ey = film(sy, self.scale.1, self.half.1, fy) + CENTRE_MARGIN;
        // Centres `i + ½`, `0 ≤ i < n`, within `[lo − e, hi + e]`: none when the first index
        // past the low end is beyond the last before the high end.
        let none = |lo: f32, hi: f32, e: f32, n: f32| {
            let first = (-approx::floor(-(lo - e - 0.5))).max(0.0);
            let last = approx::floor(hi + e - 0.5).min(n - 1.0);
            first > last
        };
        none(fx.min_element(), fx.max_element(), ex, self.size.0)
            || none(fy.min_element(), fy.max_element(), ey, self.size.1)
    }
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
    use glam::Vec3A;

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

    /// A splitmix64 stream of uniforms in `[0, 1)`: reproducible cases without a dependency.
    fn uniforms(seed: u64) -> impl FnMut() -> f32 {
        let mut state = seed;
        move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// Whether the exact path keeps any part of `t`.
    fn kept_exactly(camera: &Camera, t: &Triangle, near: f64) -> bool {
        let view = [t.v0, t.v1, t.v2].map(|p| view_point(camera, Vec3::from(p)));
        clip_near(view, near)
            .into_iter()
            .flatten()
            .any(|tri| project(camera, tri, 0).is_some())
    }

    #[test]
    fn the_single_precision_cull_drops_only_triangles_the_exact_path_drops() {
        // Triangles whose corners sit a hair (up to a thousandth of a pixel) either side of a
        // pixel centre's row or column, from a millimetre to a kilometre away, under
        // cameras of every width and field of view, some near the film's edge or off it: the
        // cases where a rounding error would drop a triangle that covers a centre.
        let mut u = uniforms(17);
        let (mut dropped, mut covering, mut cases) = (0, 0, 0);
        for _ in 0..200 {
            let origin = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 20.0;
            let dir = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5);
            let (w, h) = (16 + (u() * 1000.0) as usize, 16 + (u() * 1000.0) as usize);
            // Fields of view from a telephoto 0.05° (where the projection magnifies rounding
            // in the view transform most) to a fisheye 170°.
            let fov = if u() < 0.5 {
                0.05 * 200f32.powf(u())
            } else {
                10.0 + 160.0 * u()
            };
            let camera = Camera::look_at(origin, origin + dir, Vec3::Y, fov, w, h);
            let near = 1e-6 * (0.1 + 100.0 * f64::from(u()));
            let cull = CentreCull::new(&camera, near);
            for _ in 0..500 {
                let z = 10f32.powf(6.0 * u() - 3.0);
                // A centre on (or a little off) the film, and corners around it.
                let (cx, cy) = (
                    (u() * (w as f32 + 4.0)) as i32 as f32 - 1.5,
                    (u() * (h as f32 + 4.0)) as i32 as f32 - 1.5,
                );
                let size = 10f32.powf(2.0 * u() - 3.0);
                let mut h6 = [0.0f32; 6];
                h6.iter_mut().for_each(|x| *x = (u() - 0.5) * 2e-3);
                let (s1, s2) = (u(), u());
                let corner = |fx: f32, fy: f32| camera.origin + camera.ray_direction(fx, fy) * z;
                let (a, b) = (u() < 0.5, u() < 0.5);
                let film = [
                    (cx + h6[0] + if a { size } else { 0.0 }, cy + h6[1]),
                    (cx + h6[2] - size, cy + h6[3] + if b { size } else { -size }),
                    (cx + h6[4] + size * s1, cy + h6[5] - size * s2),
                ];
                let [p0, p1, p2] = film.map(|(fx, fy)| corner(fx, fy).into());
                let t = Triangle {
                    v0: p0,
                    v1: p1,
                    v2: p2,
                };
                let exact = kept_exactly(&camera, &t, near);
                if cull.misses_every_centre(&t) {
                    assert!(!exact, "dropped a triangle the exact path keeps: {t:?}");
                    dropped += 1;
                }
                covering += usize::from(exact);
                cases += 1;
            }
        }
        // Both kinds occur often, so the test says something either way.
        assert!(dropped > cases / 20, "{dropped} of {cases} dropped");
        assert!(covering > cases / 10, "{covering} of {cases} kept");
    }

    #[test]
    fn the_cull_leaves_clipped_and_nan_triangles_to_the_exact_path() {
        let camera = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 60.0, 64, 64);
        let cull = CentreCull::new(&camera, 1e-3);
        // A corner behind the eye: clipped, so never judged here.
        let behind = Triangle {
            v0: Vec3A::new(0.0, 0.0, 1.0),
            v1: Vec3A::new(0.01, 0.0, -1.0),
            v2: Vec3A::new(0.0, 0.01, -1.0),
        };
        assert!(!cull.misses_every_centre(&behind));
        // NaN corners go the exact way too (which rejects them).
        let nan = Triangle {
            v0: Vec3A::splat(f32::NAN),
            v1: Vec3A::new(0.01, 0.0, -1.0),
            v2: Vec3A::new(0.0, 0.01, -1.0),
        };
        assert!(!cull.misses_every_centre(&nan));
        // A speck between four centres is dropped; one over a centre is not.
        let speck = |fx: f32, fy: f32| {
            let p = |dx: f32, dy: f32| Vec3A::from(camera.ray_direction(fx + dx, fy + dy) * 5.0);
            Triangle {
                v0: p(-0.1, -0.1),
                v1: p(0.1, -0.1),
                v2: p(0.0, 0.1),
            }
        };
        assert!(cull.misses_every_centre(&speck(20.0, 30.0)));
        assert!(!cull.misses_every_centre(&speck(20.5, 30.5)));
        assert!(kept_exactly(&camera, &speck(20.5, 30.5), 1e-3));
    }
}

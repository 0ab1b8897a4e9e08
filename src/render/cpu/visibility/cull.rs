//! The rasterizer's first looks, which drop what certainly covers no pixel centre before the
//! exact double-precision path ([`super::view_point`], [`super::clip_near`], [`super::project`])
//! sees it: a whole chunk of primitives off the view ([`ChunkCull`]) and a triangle between
//! centres ([`CentreCull`]). Each drops only what the exact path would drop, so the ids a frame
//! finds are the same with them and without.

use glam::{DVec3, Vec3, Vec4};
use obvhs::triangle::Triangle;

use crate::approx;
use crate::render::Camera;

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
pub(super) struct CentreCull {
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
    pub(super) fn new(camera: &Camera, near: f64) -> CentreCull {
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

    pub(super) fn misses_every_centre(&self, t: &Triangle) -> bool {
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

/// A first look at a chunk of primitives ([`crate::raycast::RayScene::primitive_chunks`]):
/// whether its box lies wholly behind half the near plane, or wholly beyond one edge of a film
/// one pixel wider on every side than the first and last pixel centres. The exact path clips
/// away what lies behind the near plane and keeps a triangle only if a centre lies in its film
/// bounds, so every triangle of such a chunk is dropped there too. The box is taken in the
/// exact path's own offsets from the eye: `view_point` subtracts the eye in `f32`, and that
/// rounding is monotonic, so each corner's offset lies in the box of the corners' offsets; the
/// clipped polygons are convex combinations of the corners. What is left is the `f64`
/// rounding of a few products, some 1e-16 of a coordinate, against a margin of a pixel and
/// half the near distance.
pub(super) struct ChunkCull {
    origin: Vec3,
    /// The view axes in the world (`right`, `up`, `forward`), and the film's half-extents one
    /// pixel out, as tangents: `tan(fx/2)·(w + 1)/w`, the same for `y`.
    right: DVec3,
    up: DVec3,
    forward: DVec3,
    tan_x: f64,
    tan_y: f64,
    near: f64,
}

impl ChunkCull {
    pub(super) fn new(camera: &Camera, near: f64) -> ChunkCull {
        let (w, h) = (camera.width as f64, camera.height as f64);
        ChunkCull {
            origin: camera.origin,
            right: camera.right.as_dvec3(),
            up: camera.up.as_dvec3(),
            forward: camera.forward.as_dvec3(),
            tan_x: f64::from(camera.tan_half_x) * (w + 1.0) / w,
            tan_y: f64::from(camera.tan_half_y) * (h + 1.0) / h,
            near,
        }
    }

    /// Whether no primitive in the box `lo ..= hi` covers a pixel centre. An infinite corner
    /// still bounds the box, and a NaN comparison keeps the chunk; a box lacks a coordinate
    /// only where every triangle of the chunk has a NaN, which the exact path drops anyway.
    pub(super) fn misses_film(&self, (lo, hi): (Vec3, Vec3)) -> bool {
        let (a, b) = ((lo - self.origin).as_dvec3(), (hi - self.origin).as_dvec3());
        // The least and the greatest of `d·axis` over the box of offsets `d`.
        let range = |axis: DVec3| {
            let (p, q) = (a * axis, b * axis);
            (p.min(q).element_sum(), p.max(q).element_sum())
        };
        let (f, r, u) = (self.forward, self.right, self.up);
        let behind = range(f).1 < 0.5 * self.near;
        // Left of the film: x < −z·tan_x everywhere, i.e. x + z·tan_x < 0; and so on.
        let left = range(r + f * self.tan_x).1 < 0.0;
        let right = range(r - f * self.tan_x).0 > 0.0;
        let above = range(u - f * self.tan_y).0 > 0.0;
        let below = range(u + f * self.tan_y).1 < 0.0;
        behind || left || right || above || below
    }
}

#[cfg(test)]
mod tests {
    use super::super::{clip_near, project, view_point};
    use super::*;
    use glam::Vec3A;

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

    /// A camera somewhere within 10 units of the origin, looking anywhere, `min_size` to
    /// `min_size + 999` pixels a side, with a field of view from a telephoto 0.05° (where the
    /// projection magnifies rounding in the view transform most) to a fisheye 170°; and a near
    /// distance of 1e-7 to 1e-4.
    fn random_camera(u: &mut impl FnMut() -> f32, min_size: usize) -> (Camera, f64) {
        let origin = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 20.0;
        let dir = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5);
        let (w, h) = (
            min_size + (u() * 1000.0) as usize,
            min_size + (u() * 1000.0) as usize,
        );
        let fov = if u() < 0.5 {
            0.05 * 200f32.powf(u())
        } else {
            10.0 + 160.0 * u()
        };
        let camera = Camera::look_at(origin, origin + dir, Vec3::Y, fov, w, h);
        (camera, 1e-6 * (0.1 + 100.0 * f64::from(u())))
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
            let (camera, near) = random_camera(&mut u, 16);
            let (w, h) = (camera.width, camera.height);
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

    /// The box of some triangles, as `RayScene::primitive_chunks` takes it.
    fn bounds(tris: &[Triangle]) -> (Vec3, Vec3) {
        tris.iter()
            .flat_map(|t| [t.v0, t.v1, t.v2])
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.into()), hi.max(p.into()))
            })
    }

    #[test]
    fn a_chunk_is_dropped_only_when_the_exact_path_drops_all_its_triangles() {
        // Chunks of a few triangles around the film's edges and corners, within a few pixels
        // of the first or last centre, some reaching behind the eye, under cameras of every
        // width and field of view: where a wrong plane or sign would drop a chunk that
        // covers a centre.
        let mut u = uniforms(29);
        let (mut dropped, mut covering, mut cases) = (0, 0, 0);
        for _ in 0..300 {
            let (camera, near) = random_camera(&mut u, 1);
            let (w, h) = (camera.width, camera.height);
            let cull = ChunkCull::new(&camera, near);
            for _ in 0..200 {
                // Where the chunk lies: a film position −3 .. 3 pixels from an edge of the
                // film (or its corner), a depth, and sometimes behind the eye.
                let edge = |n: usize, a: f32, b: f32| {
                    let at = if a < 0.5 { 0.0 } else { n as f32 };
                    at + 6.0 * b - 3.0
                };
                let (fx, fy) = match (u() * 3.0) as u32 {
                    0 => (edge(w, u(), u()), u() * h as f32),
                    1 => (u() * w as f32, edge(h, u(), u())),
                    _ => (edge(w, u(), u()), edge(h, u(), u())),
                };
                // Its spread: up to a pixel across the film, up to ±50 % in depth; wholly
                // behind the eye, or partly, or in front.
                let depth = if u() < 0.2 {
                    near as f32 * 10f32.powf(2.0 * u() - 1.0) // about the near plane
                } else {
                    10f32.powf(4.0 * u() - 2.0)
                };
                let (spread, thick) = (10f32.powf(u() - 1.0), 10f32.powf(-3.0 * u()));
                let behind = u();
                let mut corner = || {
                    let (x, y) = (fx + spread * (u() - 0.5), fy + spread * (u() - 0.5));
                    let side = if behind < 0.1 || (behind < 0.2 && u() < 0.5) {
                        -1.0
                    } else {
                        1.0
                    };
                    let z = depth * (1.0 + thick * (u() - 0.5)) * side;
                    Vec3A::from(camera.origin + camera.ray_direction(x, y) * z)
                };
                let tris: Vec<Triangle> = (0..3)
                    .map(|_| Triangle {
                        v0: corner(),
                        v1: corner(),
                        v2: corner(),
                    })
                    .collect();
                let exact = tris.iter().any(|t| kept_exactly(&camera, t, near));
                if cull.misses_film(bounds(&tris)) {
                    assert!(
                        !exact,
                        "dropped a chunk the exact path keeps part of: {tris:?}"
                    );
                    dropped += 1;
                }
                covering += usize::from(exact);
                cases += 1;
            }
        }
        assert!(dropped > cases / 10, "{dropped} of {cases} dropped");
        assert!(covering > cases / 10, "{covering} of {cases} kept");
    }

    #[test]
    fn a_chunk_off_the_view_is_dropped_and_one_on_it_is_kept() {
        let camera = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 60.0, 64, 48);
        let cull = ChunkCull::new(&camera, 1e-3);
        // The camera looks down −z with y up: view (x, y, depth) is world (x, y, −depth).
        // At depth 9 the film's first column centre is at x = −9·tan(30°)·31/32 and the
        // pixel of margin ends at −9·tan(30°)·33/32 = −5.36 (rows: 3.98 at 48 rows).
        let view = |x: (f32, f32), y: (f32, f32), d: (f32, f32)| {
            (Vec3::new(x.0, y.0, -d.1), Vec3::new(x.1, y.1, -d.0))
        };
        let (film, depth) = ((-1.0, 1.0), (2.0, 9.0));
        // Behind the eye, and beyond each edge by more than the pixel of margin.
        assert!(cull.misses_film(view(film, film, (-2.0, -0.5))));
        assert!(cull.misses_film(view((-20.0, -5.4), film, depth)));
        assert!(cull.misses_film(view((5.4, 20.0), film, depth)));
        assert!(cull.misses_film(view(film, (4.1, 20.0), depth)));
        assert!(cull.misses_film(view(film, (-20.0, -4.1), depth)));
        // Within the margin, on the film, and across the near plane with its front on the film.
        assert!(!cull.misses_film(view((-20.0, -5.25), film, depth)));
        assert!(!cull.misses_film(view(film, film, depth)));
        assert!(!cull.misses_film(view((-0.1, 0.1), (-0.1, 0.1), (-1.0, 1.0))));
        // A box with an infinite or NaN corner is left to its triangles.
        let inf = Vec3::new(f32::INFINITY, 0.0, -1.0);
        assert!(!cull.misses_film((Vec3::new(0.0, 0.0, -1.0), inf)));
        assert!(!cull.misses_film((Vec3::NAN, Vec3::NAN)));
    }
}

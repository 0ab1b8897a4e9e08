//! An occluder's support function `h(u) = max_v v·u` over its vertices (offsets from the
//! grid's centre, occluder frame), tabulated on a cube of directions: how far the occluder
//! reaches in any direction. A receiver whose tangent plane the occluder does not cross gets
//! none of its blocked light from below its horizon, so the raw dot product `N·FIV` is exact
//! there and the partial-occluder correction has nothing to add ([`Behind`]); where the
//! occluder crosses the plane by a little, only a little can come from below.
//!
//! The table is sampled at the grid vertices of each cube face (so the six axes, the ground's
//! normal among them, are samples) and read bilinearly on the face. On a face the function
//! `H(x) = max_v v·x` of the unnormalised direction `x` is a maximum of linear functions,
//! convex, and a bilinear read of a convex function never falls below it: the table can
//! overstate how far an occluder reaches, never understate it.
//!
//! Written by hand: no crate tabulates a point set's support function; it is a max over the
//! vertices at 6 × 9² directions.

use glam::Vec3;
use rayon::prelude::*;

use crate::import::Mesh;
use crate::shading::occlusion::Behind;

/// Intervals along each cube face's side: the face has `(N + 1)²` samples.
pub const SUPPORT_FACE_STEPS: usize = 8;
const SIDE: usize = SUPPORT_FACE_STEPS + 1;
/// Values in a table: six faces of `SIDE²`, face-major, then row-major in (s, t).
pub const SUPPORT_VALUES: usize = 6 * SIDE * SIDE;
/// How far, as a share of the grid's radius, an occluder may reach behind a receiver's plane
/// and still count as resting on it ([`SupportTable::behind`]): the bakers' ray offset
/// (`bake::occluder`), below which the grid's data do not resolve the geometry either.
pub const CONTACT_SLACK: f32 = 1e-4;

/// Values the GPU reads: the table's, then the box's `lo` and `hi`.
pub const SUPPORT_WORDS: usize = SUPPORT_VALUES + 6;

/// The support function of an occluder's vertices on a cube of directions, and their box.
#[derive(Debug, Clone, PartialEq)]
pub struct SupportTable {
    /// [`SUPPORT_VALUES`] values `H(x)` (see the module's comment), in the order of
    /// [`face_direction`].
    pub values: Vec<f32>,
    /// The vertices' bounding box (offsets from the grid's centre): how near a receiver can
    /// be to any of them.
    pub lo: Vec3,
    pub hi: Vec3,
}

/// The cube face of direction `u` and its coordinates on it: the major axis `a` (face `2a`
/// for `+`, `2a + 1` for `−`), `m = |u_a|`, and `(s, t) = (u_b, u_c) / m` for the next two axes
/// in turn, in `[−1, 1]`.
fn face_of(u: Vec3) -> (usize, f32, f32, f32) {
    let a = u.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    let c = u.to_array();
    let m = a.to_array()[axis];
    let face = 2 * axis + usize::from(c[axis] < 0.0);
    let (s, t) = (c[(axis + 1) % 3] / m, c[(axis + 2) % 3] / m);
    (face, m, s, t)
}

/// The unnormalised direction of sample `(i, j)` of `face`: on the face's plane, at distance
/// 1 from the centre along its axis.
pub fn face_direction(face: usize, i: usize, j: usize) -> Vec3 {
    let axis = face / 2;
    let sign = if face.is_multiple_of(2) { 1.0 } else { -1.0 };
    let step = 2.0 / SUPPORT_FACE_STEPS as f32;
    let mut c = [0.0; 3];
    c[axis] = sign;
    c[(axis + 1) % 3] = -1.0 + step * i as f32;
    c[(axis + 2) % 3] = -1.0 + step * j as f32;
    Vec3::from_array(c)
}

impl SupportTable {
    /// The table of `mesh`'s vertices scaled by `shape` (the part of an object's scale its
    /// grid is baked with, `bake::Occluder::new`) as offsets from `centre`, the grid's.
    pub fn of_mesh(mesh: &Mesh, shape: Vec3, centre: Vec3) -> SupportTable {
        let points: Vec<Vec3> = mesh.positions.iter().map(|&p| p * shape - centre).collect();
        SupportTable::new(&points)
    }

    /// The table of `points` (offsets from the grid's centre, occluder frame). No points: every
    /// value `−∞`, an occluder that reaches nowhere.
    pub fn new(points: &[Vec3]) -> SupportTable {
        let values = (0..SUPPORT_VALUES)
            .into_par_iter()
            .map(|k| {
                let (face, ij) = (k / (SIDE * SIDE), k % (SIDE * SIDE));
                let x = face_direction(face, ij / SIDE, ij % SIDE);
                points
                    .iter()
                    .fold(f32::NEG_INFINITY, |h, &p| h.max(p.dot(x)))
            })
            .collect();
        let (lo, hi) = points.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        SupportTable { values, lo, hi }
    }

    /// What the GPU reads, in the order [`SUPPORT_WORDS`] says.
    pub fn packed(&self) -> Vec<f32> {
        let mut v = self.values.clone();
        v.extend(self.lo.to_array());
        v.extend(self.hi.to_array());
        v
    }

    /// `h(u)` for a unit direction `u`, at least the largest `v·u` over the points (exact at
    /// the samples' directions, the axes among them).
    pub fn reach_along(&self, u: Vec3) -> f32 {
        let (face, m, s, t) = face_of(u);
        let n = SUPPORT_FACE_STEPS as f32;
        let (fi, fj) = ((s + 1.0) * 0.5 * n, (t + 1.0) * 0.5 * n);
        let (fi, fj) = (fi.clamp(0.0, n), fj.clamp(0.0, n));
        let (i0, j0) = (
            (crate::approx::index_part(fi) as usize).min(SUPPORT_FACE_STEPS - 1),
            (crate::approx::index_part(fj) as usize).min(SUPPORT_FACE_STEPS - 1),
        );
        let (ti, tj) = (fi - i0 as f32, fj - j0 as f32);
        let at = |i: usize, j: usize| self.values[face * SIDE * SIDE + i * SIDE + j];
        let top = at(i0, j0) + (at(i0, j0 + 1) - at(i0, j0)) * tj;
        let bottom = at(i0 + 1, j0) + (at(i0 + 1, j0 + 1) - at(i0 + 1, j0)) * tj;
        // `H` is 1-homogeneous: `h(u) = H(u / m) m`.
        (top + (bottom - top) * ti) * m
    }

    /// How far the occluder reaches behind the tangent plane of a receiver at offset `q` from
    /// the grid's centre with unit normal `n` (occluder frame), and how near to the receiver
    /// any of it can be: the larger of the distances to its bounding sphere (of radius
    /// `radius`) and to its box.
    ///
    /// Beside an object resting on the ground the depth is zero but for rounding, a few ulps
    /// either way, and under an overhang (a teapot's spout) the ground lies inside the box,
    /// where the gap is zero: rounding alone would decide between no bound and none at all.
    /// Both are taken [`CONTACT_SLACK`] of the radius short: an occluder that reaches no
    /// further than that behind the plane counts as resting on it, and from there the bound
    /// ramps up over as much again.
    pub fn behind(&self, q: Vec3, n: Vec3, radius: f32) -> Behind {
        self.behind_with(self.reach_along(-n), q, n, radius)
    }

    /// [`SupportTable::behind`] given `reach_along(−n)`, which a caller shading many points of
    /// one plane looks up once.
    /// Wholly in front (a depth ≤ 0), the gap is not worked out: it is `∞` then, and the bound
    /// is nothing either way.
    pub fn behind_with(&self, reach_behind: f32, q: Vec3, n: Vec3, radius: f32) -> Behind {
        let slack = CONTACT_SLACK * radius;
        let depth = reach_behind + q.dot(n) - slack;
        if depth <= 0.0 {
            return Behind {
                depth,
                gap: f32::INFINITY,
            };
        }
        let to_box = (self.lo - q).max(q - self.hi).max(Vec3::ZERO).length();
        Behind {
            depth,
            gap: (q.length() - radius).max(to_box).max(slack),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points uniform in the cube `[−1, 1]³`, from a xorshift seeded with `seed`.
    fn random_points(seed: u32) -> impl FnMut() -> Vec3 {
        let mut state = seed;
        move || {
            let mut next = || {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                state as f32 / u32::MAX as f32 * 2.0 - 1.0
            };
            Vec3::new(next(), next(), next())
        }
    }

    /// The table never understates how far the points reach, is exact on the axes and at
    /// every sample, and overstates by little between samples.
    #[test]
    fn the_table_bounds_the_support_from_above_and_is_exact_on_the_axes() {
        let mut next = random_points(0x9e37_79b9);
        let points: Vec<Vec3> = (0..500)
            .map(|_| next() * Vec3::new(1.0, 0.3, 0.7))
            .collect();
        let table = SupportTable::new(&points);
        let exact = |u: Vec3| points.iter().map(|p| p.dot(u)).fold(f32::MIN, f32::max);
        for u in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
            assert!((table.reach_along(u) - exact(u)).abs() < 1e-6, "{u}");
        }
        for face in 0..6 {
            for (i, j) in [(0, 0), (3, 5), (8, 8), (8, 1)] {
                let u = face_direction(face, i, j).normalize();
                assert!((table.reach_along(u) - exact(u)).abs() < 1e-5, "{u}");
            }
        }
        let mut worst = 0.0f32;
        for _ in 0..20_000 {
            let u = next().normalize();
            let over = table.reach_along(u) - exact(u);
            assert!(over >= -1e-5, "{u}: the table says {over} less");
            worst = worst.max(over);
        }
        // A face step of 2/8 overstates a unit-sized set by a few hundredths at most.
        assert!(worst < 0.06, "{worst}");
    }

    /// A disc lying on the ground (its centre above the ground by half its thickness): a
    /// ground point beside it has nothing behind its tangent plane; a point below the ground
    /// has the disc's thickness and more; a wall beside it has the disc's far side.
    #[test]
    fn a_disc_on_the_ground_is_wholly_in_front_of_the_ground() {
        let (r, half) = (1.0, 0.01);
        let points: Vec<Vec3> = (0..64)
            .flat_map(|k| {
                let a = k as f32 / 64.0 * std::f32::consts::TAU;
                let rim = Vec3::new(r * a.cos(), 0.0, r * a.sin());
                [rim + Vec3::Y * half, rim - Vec3::Y * half]
            })
            .collect();
        let table = SupportTable::new(&points);
        let ground = Vec3::new(1.3, -half, 0.2);
        let slack = CONTACT_SLACK * (r + half);
        let b = table.behind(ground, Vec3::Y, r + half);
        assert!((b.depth + slack).abs() < 1e-6 && b.share() == 0.0, "{b:?}");
        // Sunk by a rounding error, or by less than the slack: resting on it all the same.
        let sunk = table.behind(ground + Vec3::Y * 0.5 * slack, Vec3::Y, r + half);
        assert_eq!(sunk.share(), 0.0, "{sunk:?}");
        // Raised to the disc's mid-plane, half the disc lies behind it.
        let raised = table.behind(ground + Vec3::Y * half, Vec3::Y, r + half);
        assert!((raised.depth - half + slack).abs() < 1e-6, "{raised:?}");
        assert!(raised.share() > 0.0, "{raised:?}");
        // Below the ground facing down: all of it, and the drop.
        let below = table.behind(ground - Vec3::Y * 0.1, -Vec3::Y, r + half);
        assert!(
            (below.depth - 0.1 - 2.0 * half + slack).abs() < 1e-5,
            "{below:?}"
        );
        // A wall at x = 1.5 facing −x: the whole disc lies in front of it.
        let wall = table.behind(Vec3::new(1.5, 0.0, 0.0), -Vec3::X, r + half);
        assert!(wall.depth <= -0.5 && wall.share() == 0.0, "{wall:?}");
        // Inside the bounding sphere but off the disc's box (raised to its mid-plane, so that
        // half of it lies behind and the gap is worked out): a gap all the same, so a depth of
        // rounding noise bounds next to nothing.
        let near = table.behind(Vec3::new(0.8, 0.0, 0.8), Vec3::Y, r + half);
        assert!(
            near.depth > 0.0 && near.gap > 0.1 && near.gap < 0.2,
            "{near:?}"
        );
        let noise = Behind {
            depth: 1e-7,
            ..near
        };
        assert!(noise.share() < 1e-5, "{noise:?}");
        // One facing +x: the disc reaches 2.5 behind it.
        let back = table.behind(Vec3::new(1.5, 0.0, 0.0), Vec3::X, r + half);
        assert!(back.depth >= 2.5 - 1e-3 && back.share() == 1.0, "{back:?}");
        // Under an overhang (inside the box, where the gap is the slack), the bound ramps from
        // none at the slack to all of it at twice the slack.
        let under = table.behind(Vec3::new(0.5, -half, 0.0), -Vec3::Y, r + half);
        assert_eq!(under.share(), 1.0, "{under:?}");
        let tiny = Behind {
            depth: 0.5 * slack,
            gap: slack,
        };
        assert_eq!(tiny.share(), 0.5);
    }
}

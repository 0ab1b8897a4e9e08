//! The sky a finite ground lets through. The FIV path's map is cut at the horizon
//! ([`super::horizon`]), exact for an infinite plane; a real ground ends, and a receiver at
//! height `h` sees, past the edge `s` away along an azimuth, the sky below the horizon down to
//! a depression of `atan(h / s)`. That band is added back to the unshadowed irradiance here.
//!
//! The band is looked up, not integrated per pixel: for each of `BINS` azimuth sectors a table
//! holds the cumulative `Σ L(ω) ω Δω` of the map's directions in the sector below the horizon,
//! against the depression's `t = tan e / (1 + tan e)` (0 at the horizon, 1 straight down) on
//! `LEVELS + 1` levels. A point casts one ray per sector across the ground's outline (its convex
//! hull, in the plane). Along a sector `N · ω` changes sign at most once ([`facing_levels`]), so
//! each sector adds the levels the normal faces, exactly, and clamps the sum at zero for the
//! sector's spread in azimuth.
//!
//! Not modelled: the band's light is not shadowed by the other objects (their grids and
//! self-shadow FIVs are baked against the cut map). It is the light of a thin band near the
//! horizon, which reaches surfaces that face the ground's edge. Where a ground's outline is
//! not convex, its hull is used.

use glam::{Quat, Vec2, Vec3};

use super::Fiv;
use crate::import::LatLongMap;

/// Azimuth sectors of the band table (22.5° each).
pub const BINS: usize = 16;
/// Depression levels of the band table beyond the horizon's.
pub const LEVELS: usize = 64;
/// The most corners a ground's outline keeps: every point's rays cross each edge once.
pub const MAX_OUTLINE: usize = 16;
/// A normal this close to straight up sees nothing below the horizon to speak of (a floor's
/// own pixels): no band is looked up.
pub const UPWARD: f32 = 0.9999;

/// A finite ground and the band of sky beyond its edge.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundSky {
    /// The ground's plane, `y = height`.
    pub height: f32,
    /// Its outline in the plane, `(x, z)`: convex, clockwise taking `x` and `z` as a plane's
    /// two axes (the order [`ray_across`] reads edges' outward normals in).
    pub outline: Vec<Vec2>,
    /// `table[(bin · (LEVELS + 1) + level)]`: the band's cumulative `Σ L ω Δω`, world space,
    /// intensity applied.
    pub table: Vec<Fiv>,
    /// Worked out once, for every pixel: each outline edge's outward normal and its offset
    /// `a · outward`, and per sector and edge `u · outward` (the sectors' directions are fixed).
    edges: Vec<(Vec2, f32)>,
    sector_dots: Vec<f32>,
    sector_inverses: Vec<f32>,
}

/// The centre direction, in the plane, of sector `bin`.
pub fn bin_direction(bin: usize) -> Vec2 {
    let phi = std::f32::consts::TAU * (bin as f32 + 0.5) / BINS as f32;
    Vec2::new(phi.cos(), phi.sin())
}

/// [`bin_direction`] of every sector, worked out once (a pixel would pay 32 sines for them).
static SECTORS: std::sync::LazyLock<[Vec2; BINS]> =
    std::sync::LazyLock::new(|| std::array::from_fn(bin_direction));

impl GroundSky {
    /// The band of `map` (placed by `to_world` and scaled by `intensity`) beyond the ground
    /// whose world vertices are `points` (in a plane `y = height`).
    pub fn new(
        map: &LatLongMap,
        to_world: Quat,
        intensity: f32,
        height: f32,
        points: &[Vec3],
    ) -> GroundSky {
        let outline = simplified(convex_hull(points), MAX_OUTLINE);
        let edges = outward_edges(&outline);
        let sector_dots: Vec<f32> = (0..BINS)
            .flat_map(|bin| {
                let u = bin_direction(bin);
                edges.iter().map(move |(outward, _)| u.dot(*outward))
            })
            .collect();
        let sector_inverses = sector_dots.iter().map(|d: &f32| d.recip()).collect();
        GroundSky {
            height,
            outline,
            table: band_table(map, to_world, intensity),
            edges,
            sector_dots,
            sector_inverses,
        }
    }

    /// The band's irradiance at `p` with unit normal `n`: what the sky beyond the ground's edge
    /// adds to the map cut at the horizon.
    pub fn irradiance(&self, p: Vec3, n: Vec3) -> Vec3 {
        let h = p.y - self.height;
        // A point on or below the plane (or NaN) sees no band.
        if h.is_nan() || h <= 0.0 || n.y >= UPWARD {
            return Vec3::ZERO;
        }
        let o = Vec2::new(p.x, p.z);
        let mut offsets = [0.0f32; MAX_OUTLINE];
        for (d, (outward, at)) in offsets.iter_mut().zip(&self.edges) {
            *d = at - o.dot(*outward);
        }
        let offsets = &offsets[..self.edges.len()];
        let mut sum = Vec3::ZERO;
        for bin in 0..BINS {
            let u = SECTORS[bin];
            let Some((lit_lo, lit_hi)) = facing_levels(u.x * n.x + u.y * n.z, n.y) else {
                continue;
            };
            // The sky's levels along the sector, each clipped to where the normal faces it,
            // as irradiance at `n` (level 0, the horizon itself, holds nothing).
            let span = |lo: f32, hi: f32| {
                let (lo, hi) = (lo.max(lit_lo), hi.min(lit_hi));
                match (lo < hi, lo > 0.0) {
                    (false, _) => Vec3::ZERO,
                    (true, false) => self.cumulative_at(bin, hi, n),
                    (true, true) => self.cumulative_at(bin, hi, n) - self.cumulative_at(bin, lo, n),
                }
            };
            let at = bin * self.edges.len()..(bin + 1) * self.edges.len();
            let band = match crossing(
                offsets,
                &self.sector_dots[at.clone()],
                &self.sector_inverses[at],
            ) {
                // The ground is hit from `s_in` to `s_out` along the sector: the sky shows
                // above a depression of atan(h / s_out) and, from outside, below atan(h / s_in).
                Some((s_in, s_out)) => {
                    let near = span(0.0, level_of(h, s_out));
                    if s_in > 0.0 {
                        near + span(level_of(h, s_in), 1.0)
                    } else {
                        near
                    }
                }
                None => span(0.0, 1.0),
            };
            sum += band.max(Vec3::ZERO);
        }
        sum
    }

    /// The sector's cumulative band down to level `t` in `[0, 1]` (linear between levels), as
    /// irradiance at `n`.
    fn cumulative_at(&self, bin: usize, t: f32, n: Vec3) -> Vec3 {
        let f = t.clamp(0.0, 1.0) * LEVELS as f32;
        let k = (f as usize).min(LEVELS - 1);
        let w = f - k as f32;
        let row = &self.table[bin * (LEVELS + 1)..];
        row[k].dot(n).lerp(row[k + 1].dot(n), w)
    }
}

/// The levels of a sector's directions that a normal faces, as an interval of `t`: along the
/// sector's centre `u`, `N · ω = a cos e − b sin e` (`a = N_h · u`, `b = N_y`) changes sign at
/// most once over depressions `e` in `[0, π/2]`, where `tan e = a / b`, at level `a / (a + b)`.
/// `None` where it faces none of them.
pub fn facing_levels(a: f32, b: f32) -> Option<(f32, f32)> {
    let turn = || a / (a + b);
    match (a > 0.0, b > 0.0) {
        // Facing the horizon, turned up: the levels above the turn.
        (true, true) => Some((0.0, turn())),
        (false, true) => None,
        // Turned down (or level): facing the horizon, every level; away from it, those below
        // the turn.
        (true, false) => Some((0.0, 1.0)),
        (false, false) if b < 0.0 => Some((turn(), 1.0)),
        (false, false) => None,
    }
}

/// The level `t = tan e / (1 + tan e)` of the depression `e = atan(h / s)`: `h / (h + s)`.
pub fn level_of(h: f32, s: f32) -> f32 {
    h / (h + s)
}

/// Where the ray `o + s·u`, `s ≥ 0`, is inside the convex `outline`: `(s_in, s_out)` with
/// `s_in = 0` from inside, `None` where it misses.
pub fn ray_across(outline: &[Vec2], o: Vec2, u: Vec2) -> Option<(f32, f32)> {
    let edges = outward_edges(outline);
    let offsets: Vec<f32> = edges.iter().map(|(n, at)| at - o.dot(*n)).collect();
    let dots: Vec<f32> = edges.iter().map(|(n, _)| u.dot(*n)).collect();
    let inverses: Vec<f32> = dots.iter().map(|d| d.recip()).collect();
    crossing(&offsets, &dots, &inverses)
}

/// Each edge `a → b` of a clockwise outline: its outward normal and `a · outward`.
fn outward_edges(outline: &[Vec2]) -> Vec<(Vec2, f32)> {
    (0..outline.len())
        .map(|k| {
            let (a, b) = (outline[k], outline[(k + 1) % outline.len()]);
            let e = b - a;
            let outward = Vec2::new(-e.y, e.x);
            (outward, a.dot(outward))
        })
        .collect()
}

/// [`ray_across`] from each edge's `(a − o) · outward` (`offsets`), `u · outward` (`dots`) and
/// its inverse.
fn crossing(offsets: &[f32], dots: &[f32], inverses: &[f32]) -> Option<(f32, f32)> {
    let (mut s_in, mut s_out) = (0.0f32, f32::INFINITY);
    for ((&num, &den), &inverse) in offsets.iter().zip(dots).zip(inverses) {
        if den == 0.0 {
            if num < 0.0 {
                return None; // parallel to the edge, outside it
            }
            continue;
        }
        let s = num * inverse;
        if den > 0.0 {
            s_out = s_out.min(s);
        } else {
            s_in = s_in.max(s);
        }
    }
    (offsets.len() >= 3 && s_in < s_out).then_some((s_in, s_out))
}

/// The convex hull of `points` in `(x, z)`, clockwise as [`ray_across`] takes it (Andrew's
/// monotone chain).
pub fn convex_hull(points: &[Vec3]) -> Vec<Vec2> {
    let mut pts: Vec<Vec2> = points.iter().map(|p| Vec2::new(p.x, p.z)).collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<Vec2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let run: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in run {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    // The chain runs counter-clockwise.
    hull.reverse();
    hull
}

/// `hull` with corners dropped, the one whose removal loses the least area first, until at most
/// `max` remain: the outline shrinks a little, never grows.
pub fn simplified(mut hull: Vec<Vec2>, max: usize) -> Vec<Vec2> {
    while hull.len() > max {
        let n = hull.len();
        let area = |k: usize| {
            let (a, b, c) = (hull[(k + n - 1) % n], hull[k], hull[(k + 1) % n]);
            (b - a).perp_dot(c - a).abs()
        };
        let k = (0..n)
            .min_by(|&a, &b| area(a).total_cmp(&area(b)))
            .unwrap_or(0);
        hull.remove(k);
    }
    hull
}

/// The band table of `map`: every texel below the world's horizon split into sub-texels, each
/// added with its exact solid angle to its sector at the first level at or past its depression,
/// then summed down the levels.
fn band_table(map: &LatLongMap, to_world: Quat, intensity: f32) -> Vec<Fiv> {
    use std::f64::consts::{PI, TAU};
    let mut table = vec![Fiv::default(); BINS * (LEVELS + 1)];
    let sub = if map.width >= 512 { 2 } else { 4 };
    let (cols, rows) = (map.width * sub, map.height * sub);
    for r in (rows / 2).saturating_sub(sub)..rows {
        let (v0, v1) = (r as f64 / rows as f64, (r + 1) as f64 / rows as f64);
        let omega = (TAU / cols as f64 * ((PI * v0).cos() - (PI * v1).cos())) as f32;
        let v = (0.5 * (v0 + v1)) as f32;
        for c in 0..cols {
            let u = ((c as f64 + 0.5) / cols as f64) as f32;
            let d = to_world * crate::import::latlong_to_direction(u, v);
            if d.y >= 0.0 {
                continue;
            }
            let phi = d.z.atan2(d.x).rem_euclid(std::f32::consts::TAU);
            let bin = ((phi / std::f32::consts::TAU * BINS as f32) as usize).min(BINS - 1);
            let (horizontal, down) = (Vec2::new(d.x, d.z).length(), -d.y);
            let t = down / (down + horizontal);
            let level = ((t * LEVELS as f32).ceil() as usize).min(LEVELS);
            let l = map.texel(c / sub, r / sub) * (intensity * omega);
            let slot = &mut table[bin * (LEVELS + 1) + level];
            *slot = *slot + Fiv([d * l.x, d * l.y, d * l.z]);
        }
    }
    for bin in 0..BINS {
        for level in 1..=LEVELS {
            let k = bin * (LEVELS + 1) + level;
            table[k] = table[k] + table[k - 1];
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(half: f32) -> Vec<Vec3> {
        [
            (-1.0, -1.0),
            (1.0, -1.0),
            (1.0, 1.0),
            (-1.0, 1.0),
            (0.0, 0.0),
        ]
        .map(|(x, z)| Vec3::new(x * half, 0.0, z * half))
        .to_vec()
    }

    #[test]
    fn rays_cross_a_square() {
        let hull = convex_hull(&square(1.0));
        assert_eq!(hull.len(), 4, "{hull:?}");
        let (s_in, s_out) = ray_across(&hull, Vec2::ZERO, Vec2::X).unwrap();
        assert_eq!((s_in, s_out), (0.0, 1.0));
        let (s_in, s_out) = ray_across(&hull, Vec2::new(-3.0, 0.5), Vec2::X).unwrap();
        assert!((s_in - 2.0).abs() < 1e-6 && (s_out - 4.0).abs() < 1e-6);
        assert_eq!(ray_across(&hull, Vec2::new(-3.0, 0.5), -Vec2::X), None);
        assert_eq!(ray_across(&hull, Vec2::new(-3.0, 1.5), Vec2::X), None);
    }

    #[test]
    fn simplifying_drops_the_flattest_corner() {
        let mut ring: Vec<Vec3> = (0..40)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / 40.0;
                Vec3::new(a.cos(), 0.0, a.sin())
            })
            .collect();
        ring.push(Vec3::ZERO);
        let hull = convex_hull(&ring);
        assert_eq!(hull.len(), 40);
        let small = simplified(hull, MAX_OUTLINE);
        assert_eq!(small.len(), MAX_OUTLINE);
        // Still an outline rays leave once, and inside the circle.
        let (_, s_out) = ray_across(&small, Vec2::ZERO, Vec2::X).unwrap();
        assert!(s_out <= 1.0 && s_out > 0.9, "{s_out}");
    }

    /// Under a uniform sky of radiance 1 and a square ground, a point far above sees nearly the
    /// whole lower hemisphere past the edge; a point at the ground sees none of it; and one
    /// beside a wall-like normal gets, from a ground too small to matter, about the lower
    /// hemisphere's `π/2`.
    #[test]
    fn the_band_grows_with_height() {
        let map = LatLongMap::from_texels(128, 64, vec![Vec3::ONE; 128 * 64]);
        let sky = GroundSky::new(&map, Quat::IDENTITY, 1.0, 0.0, &square(1.0));
        let down = sky.irradiance(Vec3::new(0.0, 1e4, 0.0), -Vec3::Y).x;
        assert!((down - std::f32::consts::PI).abs() < 0.02, "{down}");
        assert_eq!(
            sky.irradiance(Vec3::new(0.0, 0.0, 0.0), Vec3::X),
            Vec3::ZERO
        );
        let low = sky.irradiance(Vec3::new(0.0, 0.01, 0.0), Vec3::X).x;
        let high = sky.irradiance(Vec3::new(0.0, 0.5, 0.0), Vec3::X).x;
        assert!(0.0 < low && low < high, "{low} {high}");
        let wall = sky.irradiance(Vec3::new(0.0, 1e4, 0.0), Vec3::X).x;
        // The clamped cosine over the lower half of a horizontal normal's hemisphere is π/2;
        // 16 sectors with the clamp per sector lose little of it.
        assert!((wall - std::f32::consts::FRAC_PI_2).abs() < 0.03, "{wall}");
    }
}

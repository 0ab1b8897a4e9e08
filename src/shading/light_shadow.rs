//! Shadows of the extracted disc lights (env::lights): one orthographic shadow map per light,
//! fitted where casters can shadow receivers (`shadow_fit`), filtered PCSS-style (Fernando
//! 2005) so the penumbra follows the disc's angular size. The math both renderers share: the
//! GPU rasterizes the map and the CPU twin ray-casts it at the same texel centres; both filter
//! it here (WGSL twin: `shaders/fiv_shade.wgsl`, `light_visibility`).
//!
//! Depth is measured in scene units from a plane in front of every caster over the map, away
//! from the light. A receiver's depth at a filter tap is taken on its tangent plane at that
//! tap's texel centre (receiver-plane depth), so a tilted ground compares against the right
//! depth across a wide kernel and the only bias left covers facets and float rounding.

use std::sync::LazyLock;

use glam::{Vec2, Vec3};

pub use super::shadow_fit::ShadowFrame;
use super::shadow_fit::{casters_past_skipped_owners, fit_frame, LightFootprint};
use crate::approx;
use crate::env::DiscLight;

/// Stored where no caster covers a texel.
pub const EMPTY_DEPTH: f32 = 3.0e38;
/// Taps of the blocker search and of the filter: fixed counts, as a real-time budget.
pub const BLOCKER_TAPS: u32 = 16;
pub const FILTER_TAPS: u32 = 32;
/// The widest search or filter radius, in texels; wider penumbrae are sampled more sparsely.
pub const MAX_KERNEL_TEXELS: f32 = 64.0;
/// The steepest receiver-plane slope used (depth per unit of offset): grazing light.
pub const MAX_SLOPE: f32 = 8.0;
/// Golden angle: the Vogel spiral's step.
pub const GOLDEN_ANGLE: f32 = 2.399_963;

/// Stored as the owner of a texel no caster covers.
pub const NO_OWNER: u32 = u32::MAX;
/// A pyramid block whose texels have more than one owner.
const MIXED_OWNERS: u32 = u32::MAX - 1;

/// A light's shadow map: at each texel (row-major) the depth of the nearest caster
/// (`EMPTY_DEPTH` where none) and the instance it belongs to, and, where that instance does
/// not shadow itself (`self_shadows: false`), the depth of the nearest caster of any other
/// instance. A receiver that does not shadow itself reads the second depth at its own texels,
/// so it is shadowed by every other caster and never by itself, as the ground truth's rays
/// are: one layer alone would lose a caster that lies between two parts of such an object.
#[derive(Debug, Clone)]
pub struct ShadowMap {
    pub frame: ShadowFrame,
    pub depth: Vec<f32>,
    /// The instance of the nearest caster, `NO_OWNER` where none.
    pub owner: Vec<u32>,
    /// The nearest caster past `owner` where `owner` does not shadow itself, elsewhere `depth`
    /// again; empty when no texel's owner is such.
    pub past_owner: Vec<f32>,
    /// Blocks of `2^(k+1)` texels a side, `k = 0, 1, ...`: a filter region wholly lit (or
    /// wholly blocked) is found from four of them instead of its taps — the same answer,
    /// sooner (both renderers' fast path; the GPU builds its own pyramid, receiver-blind:
    /// `render::gpu::layout::PyramidLevels`).
    levels: Vec<Level>,
}

/// One level of a [`ShadowMap`]'s pyramid: over each block, the nearest and farthest depth
/// of both layers and the one owner of all its covered texels (`NO_OWNER` if none is
/// covered, `MIXED_OWNERS` if several own them).
#[derive(Debug, Clone)]
struct Level {
    size: usize,
    near: Vec<f32>,
    far: Vec<f32>,
    owner: Vec<u32>,
    past_near: Vec<f32>,
    past_far: Vec<f32>,
}

impl Level {
    /// The level below `fine` (of `size²` texels or blocks): blocks of 2×2 of its own.
    fn coarser(fine: &Level) -> Level {
        let (size, half) = (fine.size, fine.size.div_ceil(2));
        let with_past = !fine.past_near.is_empty();
        let past_len = if with_past { half * half } else { 0 };
        let mut next = Level {
            size: half,
            near: vec![EMPTY_DEPTH; half * half],
            far: vec![0.0; half * half],
            owner: vec![NO_OWNER; half * half],
            past_near: vec![EMPTY_DEPTH; past_len],
            past_far: vec![0.0; past_len],
        };
        for j in 0..size {
            for i in 0..size {
                let (k, f) = ((j / 2) * half + i / 2, j * size + i);
                next.near[k] = next.near[k].min(fine.near[f]);
                next.far[k] = next.far[k].max(fine.far[f]);
                next.owner[k] = match (next.owner[k], fine.owner[f]) {
                    (a, NO_OWNER) => a,
                    (NO_OWNER, b) => b,
                    (a, b) if a == b => a,
                    _ => MIXED_OWNERS,
                };
                if with_past {
                    next.past_near[k] = next.past_near[k].min(fine.past_near[f]);
                    next.past_far[k] = next.past_far[k].max(fine.past_far[f]);
                }
            }
        }
        next
    }

    /// Nearest and farthest depth that a receiver reads over block `k`: `own` is the receiver
    /// when it does not shadow itself. Exact where one instance owns the block; over several,
    /// the first layer's nearest and the second's farthest bound it (the second layer is never
    /// nearer than the first).
    fn bounds(&self, k: usize, own: Option<u32>) -> (f32, f32) {
        match own {
            Some(o) if !self.past_near.is_empty() && self.owner[k] == o => {
                (self.past_near[k], self.past_far[k])
            }
            Some(_) if !self.past_near.is_empty() && self.owner[k] == MIXED_OWNERS => {
                (self.near[k], self.past_far[k])
            }
            _ => (self.near[k], self.far[k]),
        }
    }
}

impl ShadowMap {
    /// A map of `frame.size²` texels, row-major, with its pyramid; `past_owner` as the field
    /// says (`None` when no texel needs it).
    pub fn new(
        frame: ShadowFrame,
        depth: Vec<f32>,
        owner: Vec<u32>,
        past_owner: Option<Vec<f32>>,
    ) -> ShadowMap {
        let past_owner = past_owner.unwrap_or_default();
        let texels = Level {
            size: frame.size as usize,
            near: depth.clone(),
            far: depth.clone(),
            owner: owner.clone(),
            past_near: past_owner.clone(),
            past_far: past_owner.clone(),
        };
        let mut levels: Vec<Level> = Vec::new();
        while levels.last().unwrap_or(&texels).size > 1 {
            let next = Level::coarser(levels.last().unwrap_or(&texels));
            levels.push(next);
        }
        ShadowMap {
            frame,
            depth,
            owner,
            past_owner,
            levels,
        }
    }

    /// The depth a receiver compares with at texel `(i, j)`; `own` is the receiver when it does
    /// not shadow itself.
    fn at(&self, i: i32, j: i32, own: Option<u32>) -> f32 {
        let n = self.frame.size as i32;
        if i < 0 || j < 0 || i >= n || j >= n {
            return EMPTY_DEPTH;
        }
        let k = (j * n + i) as usize;
        match own {
            Some(o) if self.owner[k] == o && !self.past_owner.is_empty() => self.past_owner[k],
            _ => self.depth[k],
        }
    }

    /// Nearest and farthest depth a receiver reads over the texels `[lo, hi]` (inclusive, texel
    /// indices), texels outside the map counting as empty; `own` as for [`Self::at`].
    fn range(&self, lo: Vec2, hi: Vec2, own: Option<u32>) -> (f32, f32) {
        let n = self.frame.size as f32;
        let outside = lo.x < 0.0 || lo.y < 0.0 || hi.x >= n || hi.y >= n;
        let span = (hi - lo).max_element().max(1.0);
        // The level whose blocks are at least the span: the region touches 2×2 of them.
        let k = (approx::ceil_log2(span) as usize)
            .saturating_sub(1)
            .min(self.levels.len() - 1);
        let level = &self.levels[k];
        let size = level.size;
        let block = (1u32 << (k + 1)) as f32;
        let clamp = |v: f32| (approx::index_part(v.max(0.0) / block) as usize).min(size - 1);
        let (mut near, mut far) = (EMPTY_DEPTH, if outside { EMPTY_DEPTH } else { 0.0 });
        for j in clamp(lo.y)..=clamp(hi.y) {
            for i in clamp(lo.x)..=clamp(hi.x) {
                let (a, b) = level.bounds(j * size + i, own);
                near = near.min(a);
                far = far.max(b);
            }
        }
        (near, far)
    }

    /// A depth no nearer than the nearest that any receiver on the box `lo ..= hi` reads over
    /// its filter's whole search region: every surface point in the box, with any unit normal,
    /// is offset, projected and searched around as [`visibility`] does it, so the region of each
    /// lies inside the one of the box's corners widened by the search's radius at the box's
    /// farthest depth. A span of pixels takes it once: a pixel whose own depth and slope stay
    /// behind it is lit without reading the pyramid ([`visibility`]'s `nearest`), the answer
    /// its taps would give. `own` as for `ShadowMap::at`; receivers of several instances pass
    /// `None` (the first layer is never behind the second). `-∞` where nothing is known (no
    /// pyramid, or a box that is not finite).
    pub fn nearest_around(&self, (lo, hi): (Vec3, Vec3), own: Option<u32>) -> f32 {
        let f = &self.frame;
        if self.levels.len() <= 1 || !(lo.is_finite() && hi.is_finite()) {
            return f32::NEG_INFINITY;
        }
        // The offset off the surface moves a point by up to a texel on each axis.
        let (lo, hi) = (lo - Vec3::splat(f.texel), hi + Vec3::splat(f.texel));
        let (mut t_lo, mut t_hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        let mut farthest = f32::NEG_INFINITY;
        for corner in 0..8 {
            let pick = glam::BVec3::new(corner & 1 != 0, corner & 2 != 0, corner & 4 != 0);
            let (t, depth) = f.project(Vec3::select(pick, hi, lo));
            (t_lo, t_hi) = (t_lo.min(t), t_hi.max(t));
            farthest = farthest.max(depth);
        }
        // Projected as the box's corners are, a point's coordinates and depth may round a
        // little past them: a margin of a hundredth of a texel (and of the depth's) covers it.
        let margin = 0.01 + 1e-5 * t_lo.abs().max(t_hi.abs()).max_element();
        let farthest = farthest + 1e-5 * farthest.abs() + 0.01 * f.texel;
        let reach =
            (farthest * f.tan_radius / f.texel).clamp(1.0, MAX_KERNEL_TEXELS) + 1.0 + margin;
        // Far beyond the map the region is empty either way; the clamp keeps `floor` exact.
        let limit = Vec2::splat(4.0 * f.size as f32 + 4.0 * MAX_KERNEL_TEXELS);
        let (a, b) = (
            (t_lo - Vec2::splat(reach)).clamp(-limit, limit),
            (t_hi + Vec2::splat(reach)).clamp(-limit, limit),
        );
        self.range(a.map(approx::floor), b.map(approx::floor), own)
            .0
    }
}

/// A per-pixel rotation of the tap pattern in `[0, 2π)` (PCG hash of the pixel): without it a
/// fixed pattern bands; with it neighbouring pixels sample differently, the same on both
/// renderers.
pub fn pixel_rotation(x: u32, y: u32) -> f32 {
    let mut h = x.wrapping_mul(1_973).wrapping_add(y.wrapping_mul(9_277)) ^ 0x9E37_79B9;
    h = h.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((h >> ((h >> 28).wrapping_add(4))) ^ h).wrapping_mul(277_803_737);
    let word = (word >> 22) ^ word;
    (word >> 8) as f32 / (1u32 << 24) as f32 * std::f32::consts::TAU
}

/// Tap `k` of `count` of a Vogel spiral of unit radius, turned by `rotation`.
pub fn vogel_tap(k: u32, count: u32, rotation: f32) -> Vec2 {
    let r = ((k as f32 + 0.5) / count as f32).sqrt();
    let (s, c) = (k as f32 * GOLDEN_ANGLE + rotation).sin_cos();
    Vec2::new(c, s) * r
}

/// The unturned spirals of the blocker search and the filter: a pixel turns them by one angle,
/// so it pays one `sin_cos` instead of one a tap.
static SPIRALS: LazyLock<([Vec2; BLOCKER_TAPS as usize], [Vec2; FILTER_TAPS as usize])> =
    LazyLock::new(|| {
        (
            std::array::from_fn(|k| vogel_tap(k as u32, BLOCKER_TAPS, 0.0)),
            std::array::from_fn(|k| vogel_tap(k as u32, FILTER_TAPS, 0.0)),
        )
    });

/// The fraction of the light's disc that `p` sees past the casters: PCSS over the map, taps
/// turned by `rotation`. `n` is the surface's own (geometric) normal, facing the viewer: the
/// receiver plane and the offset off it follow the triangle, not its shading normal (on a
/// coarse mesh the two differ by tens of degrees at an edge). `own` is the receiver's
/// instance when it does not shadow itself. `nearest`: a depth no nearer than any the search
/// around `p` can read (its span's [`ShadowMap::nearest_around`], `-∞` if none): where the
/// receiver stays in front of it the taps would find no blocker.
pub fn visibility(
    map: &ShadowMap,
    p: Vec3,
    n: Vec3,
    rotation: f32,
    own: Option<u32>,
    nearest: f32,
) -> f32 {
    let f = &map.frame;
    // Off the surface by a texel, so its own facets do not shadow it.
    let (centre, depth) = f.project(p + n * f.texel);
    let nl = n.dot(f.to_light);
    // Depth along the plane rises by `(n·u, n·v) / (n·l)` per unit across the map: signed, so a
    // face turned away from the light (its shading normal may still see it) slopes the right way.
    let slope = Vec2::new(n.dot(f.u), n.dot(f.v)) / (nl.abs().max(1.0 / MAX_SLOPE).copysign(nl));
    let slope = slope.clamp_length_max(MAX_SLOPE);
    // Receiver depth at the centre of the texel a tap lands in, and that texel's stored depth.
    let tap = |offset: Vec2| -> (f32, f32) {
        let t = (centre + offset).map(approx::floor);
        let receiver = depth + slope.dot((t + Vec2::splat(0.5) - centre) * f.texel);
        (receiver, map.at(t.x as i32, t.y as i32, own))
    };
    // Blockers: anything nearer the light within the cone the disc subtends, out to the near
    // plane.
    let search = (depth * f.tan_radius / f.texel).clamp(1.0, MAX_KERNEL_TEXELS);
    // Every tap's texel lies within `search + 1` texels of the centre on each axis, and its
    // receiver depth within the plane's rise over that: when even the nearest stored depth
    // there is behind the farthest receiver depth no tap finds a blocker (lit); when even the
    // farthest is in front of the nearest, every tap does (umbra). The taps would say the same.
    let reach = search + 1.0;
    let rise = (slope.x.abs() + slope.y.abs()) * reach * f.texel;
    if nearest >= depth + rise - f.bias {
        return 1.0;
    }
    if map.levels.len() > 1 {
        let (near, far) = map.range(
            (centre - Vec2::splat(reach)).map(approx::floor),
            (centre + Vec2::splat(reach)).map(approx::floor),
            own,
        );
        if near >= depth + rise - f.bias {
            return 1.0;
        }
        if far < depth - rise - f.bias {
            return 0.0;
        }
    }
    let turn = Vec2::from_angle(rotation);
    let (blocker_spiral, filter_spiral) = &*SPIRALS;
    let (mut blockers, mut sum) = (0u32, 0.0f32);
    for &k in blocker_spiral {
        let (receiver, stored) = tap(turn.rotate(k) * search);
        if stored < receiver - f.bias {
            blockers += 1;
            sum += receiver - stored;
        }
    }
    if blockers == 0 {
        return 1.0;
    }
    // The penumbra's radius from the mean blocker distance (similar triangles).
    let distance = sum / blockers as f32;
    let radius = (distance * f.tan_radius / f.texel).clamp(0.5, MAX_KERNEL_TEXELS);
    let mut lit = 0u32;
    for &k in filter_spiral {
        let (receiver, stored) = tap(turn.rotate(k) * radius);
        if stored >= receiver - f.bias {
            lit += 1;
        }
    }
    lit as f32 / FILTER_TAPS as f32
}

/// A light and where its shadow map lies (`None` when nothing casts shadows): plain data both
/// renderers build their maps from.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowedLight {
    pub light: DiscLight,
    pub frame: Option<ShadowFrame>,
    /// The casters (indices of the footprints it was fitted to: the scene's instances) that
    /// can shadow a caster that does not shadow itself: all the map's second layer needs
    /// (`shadow_fit::casters_past_skipped_owners`; the GPU draws only these into it).
    pub past_owner_casters: Vec<usize>,
    /// `sin` of the disc's angular radius: once per light, not at every lit pixel.
    pub sin_radius: f32,
}

impl ShadowedLight {
    /// `light` with its map fitted where casters can shadow receivers
    /// ([`super::shadow_fit::fit_frame`]; `objects` are the footprints along
    /// [`super::shadow_fit::light_axes`], `depths` the casters' depths over a square).
    pub fn fit(
        light: DiscLight,
        objects: &[LightFootprint],
        depths: impl FnOnce(Vec2, Vec2) -> Option<(f32, f32)>,
        size: u32,
    ) -> ShadowedLight {
        let tan_radius = light.radius.tan();
        ShadowedLight {
            light,
            frame: fit_frame(&light, objects, depths, size),
            past_owner_casters: casters_past_skipped_owners(tan_radius, objects, size),
            sin_radius: light.radius.sin(),
        }
    }
}

/// The light's irradiance at `p` with shading normal `n`: `L ∫_disc max(0, N·ω) dω` times the
/// disc's visible fraction through `map`, found on the plane of geometric normal `g` (`own`
/// and `nearest` as for [`visibility`]).
pub fn light_irradiance(
    shadowed: &ShadowedLight,
    map: Option<&ShadowMap>,
    (p, n, g): (Vec3, Vec3, Vec3),
    rotation: f32,
    (own, nearest): (Option<u32>, f32),
) -> Vec3 {
    let (light, sin_radius) = (&shadowed.light, shadowed.sin_radius);
    let e = light.irradiance_given_sine(n, sin_radius)
        * above_plane(g.dot(light.direction), sin_radius);
    if e.max_element() <= 0.0 {
        return Vec3::ZERO;
    }
    match map {
        Some(map) => e * visibility(map, p, g, rotation, own, nearest),
        None => e,
    }
}

/// The share of a disc of angular radius `asin(sin_radius)` above a surface's own plane, its
/// centre at `cos = c` to the plane's normal (linear across the disc's width). A smooth shading
/// normal can face a light that the triangle itself faces away from; the rays to the part of
/// the disc below the triangle's plane enter the mesh (what the ground truth finds).
pub fn above_plane(c: f32, sin_radius: f32) -> f32 {
    if sin_radius <= 0.0 {
        return if c > 0.0 { 1.0 } else { 0.0 };
    }
    ((c + sin_radius) / (2.0 * sin_radius)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pyramid's early answers are the taps' answers: a random height field of casters,
    /// receivers everywhere, fast path on and off.
    #[test]
    fn the_fast_path_agrees_with_every_tap() {
        let light = DiscLight {
            direction: Vec3::new(0.2, 1.0, 0.1).normalize(),
            radius: 2f32.to_radians(),
            radiance: Vec3::ONE,
        };
        // One self-shadowing caster filling the cube [-1, 1]³ (its box along any axes is within
        // [-√3, √3]³).
        let cube = LightFootprint {
            lo: Vec3::splat(-3f32.sqrt()),
            hi: Vec3::splat(3f32.sqrt()),
            casts_shadows: true,
            self_shadows: true,
        };
        let frame = fit_frame(&light, &[cube], |_, _| Some((-1.0, 1.0)), 256).unwrap();
        let mut state = 12345u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        // Blobs of casters at a few depths, empty elsewhere: instance 0 (self-shadowing) owns
        // the left half, instance 1 (not) the right, and behind 1 lies a second layer in
        // bands, empty between them.
        let (mut depth, mut owner, mut past) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..256 * 256 {
            let (i, j) = ((k % 256) as f32, (k / 256) as f32);
            let blob = ((i / 40.0).sin() * (j / 30.0).cos()) > 0.4;
            let d = if blob {
                0.3 + 0.2 * (i / 90.0).cos()
            } else {
                EMPTY_DEPTH
            };
            let o = match (blob, i < 128.0) {
                (false, _) => NO_OWNER,
                (true, true) => 0,
                (true, false) => 1,
            };
            let behind = if (j / 20.0).sin() > 0.0 {
                d + 0.4
            } else {
                EMPTY_DEPTH
            };
            depth.push(d);
            owner.push(o);
            past.push(if o == 1 { behind } else { d });
        }
        let fast = ShadowMap::new(frame, depth.clone(), owner.clone(), Some(past.clone()));
        let slow = ShadowMap {
            frame,
            depth,
            owner,
            past_owner: past,
            levels: Vec::new(),
        };
        let mut differ = 0;
        let mut decided = 0;
        for k in 0..6000 {
            let p = Vec3::new(next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() * 2.0 - 1.0);
            let n = Vec3::new(next() - 0.5, 1.0, next() - 0.5).normalize();
            let rotation = next() * std::f32::consts::TAU;
            // A self-shadowing receiver, instance 1, and one that owns no texel.
            let own = [None, Some(1), Some(7)][k % 3];
            let (a, b) = (
                visibility(&fast, p, n, rotation, own, f32::NEG_INFINITY),
                visibility(&slow, p, n, rotation, own, f32::NEG_INFINITY),
            );
            if a != b {
                differ += 1;
            }
            if a == 0.0 || a == 1.0 {
                decided += 1;
            }
        }
        assert_eq!(
            differ, 0,
            "fast and full paths differ on {differ} of 6000 points"
        );
        assert!(decided > 1500, "only {decided} points lit or in umbra");

        // A span's bound: boxes from a hundredth of a texel to thirty texels wide, each with
        // points inside it (corners and faces included) of any normal; a point lit through the
        // bound is lit by every tap, and the bound alone decides a third of the points or more.
        let (mut differ, mut by_bound, mut points) = (0, 0, 0);
        for k in 0..3000 {
            let centre = Vec3::new(next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() * 2.0 - 1.0);
            let size = frame.texel * 10f32.powf(-2.0 + 3.5 * next());
            let half = Vec3::new(next(), next(), next()) * size;
            let (lo, hi) = (centre - half, centre + half);
            let own = [None, Some(1), Some(7)][k % 3];
            let nearest = fast.nearest_around((lo, hi), own);
            for m in 0..8 {
                // The box's corners, then points inside it.
                let t = if m < 4 {
                    Vec3::new((m & 1) as f32, ((m >> 1) & 1) as f32, (k % 2) as f32)
                } else {
                    Vec3::new(next(), next(), next())
                };
                let p = lo + (hi - lo) * t;
                let n = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
                let rotation = next() * std::f32::consts::TAU;
                let slow_answer = visibility(&slow, p, n, rotation, own, f32::NEG_INFINITY);
                if visibility(&fast, p, n, rotation, own, nearest) != slow_answer {
                    differ += 1;
                }
                // Lit by the bound alone: what `visibility` decides before the pyramid.
                let (_, depth) = frame.project(p + n * frame.texel);
                if nearest >= depth + 2.0 * MAX_SLOPE * 66.0 * frame.texel {
                    by_bound += 1;
                }
                points += 1;
            }
        }
        assert_eq!(differ, 0, "the bound changes {differ} of {points} answers");
        assert!(
            by_bound > points / 3,
            "the bound lets only {by_bound} of {points} through"
        );
    }
}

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

use super::shadow_fit::{fit_frame, LightFootprint};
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
const MAX_SLOPE: f32 = 8.0;
/// Golden angle: the Vogel spiral's step.
const GOLDEN_ANGLE: f32 = 2.399_963;

/// Where one light's shadow map lies in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowFrame {
    /// Unit direction to the light.
    pub to_light: Vec3,
    /// Texel axes across the map (unit, orthogonal to `to_light` and each other).
    pub u: Vec3,
    pub v: Vec3,
    /// `u·p` and `v·p` at the map's corner.
    pub origin: Vec2,
    /// `to_light · p` on the plane depth is measured from.
    pub near: f32,
    /// Depth range covered (the far plane, for rasterizing).
    pub range: f32,
    /// Texel size, scene units.
    pub texel: f32,
    pub size: u32,
    /// `tan α` of the light.
    pub tan_radius: f32,
    /// Depth tolerance, scene units.
    pub bias: f32,
}

impl ShadowFrame {
    /// Continuous texel coordinates (texel `(i, j)` spans `[i, i+1) × [j, j+1)`) and depth of `p`.
    pub fn project(&self, p: Vec3) -> (Vec2, f32) {
        let t = (Vec2::new(self.u.dot(p), self.v.dot(p)) - self.origin) / self.texel;
        (t, self.near - self.to_light.dot(p))
    }

    /// The world point on the near plane at the centre of texel `(i, j)`: where the ray that
    /// fills it starts (it goes along `-to_light`).
    pub fn texel_origin(&self, i: u32, j: u32) -> Vec3 {
        let a = self.origin.x + (i as f32 + 0.5) * self.texel;
        let b = self.origin.y + (j as f32 + 0.5) * self.texel;
        self.u * a + self.v * b + self.to_light * self.near
    }
}

/// A light's shadow map: depths of the nearest caster, row-major, `EMPTY_DEPTH` where none.
#[derive(Debug, Clone)]
pub struct ShadowMap {
    pub frame: ShadowFrame,
    pub depth: Vec<f32>,
    /// Nearest and farthest depth over blocks of `2^(k+1)` texels a side, `k = 0, 1, ...`: a
    /// filter region wholly lit (or wholly blocked) is found from four of them instead of its
    /// taps — the same answer, sooner (the CPU twin's fast path; the GPU takes every tap).
    levels: Vec<(usize, Vec<f32>, Vec<f32>)>,
}

impl ShadowMap {
    /// A map of `frame.size²` depths, row-major, with its min/max pyramid.
    pub fn new(frame: ShadowFrame, depth: Vec<f32>) -> ShadowMap {
        let mut levels: Vec<(usize, Vec<f32>, Vec<f32>)> = Vec::new();
        let mut size = frame.size as usize;
        let (mut lo, mut hi) = (depth.clone(), depth.clone());
        while size > 1 {
            let half = size.div_ceil(2);
            let mut nlo = vec![EMPTY_DEPTH; half * half];
            let mut nhi = vec![0.0f32; half * half];
            for j in 0..size {
                for i in 0..size {
                    let k = (j / 2) * half + i / 2;
                    nlo[k] = nlo[k].min(lo[j * size + i]);
                    nhi[k] = nhi[k].max(hi[j * size + i]);
                }
            }
            levels.push((half, nlo.clone(), nhi.clone()));
            (lo, hi, size) = (nlo, nhi, half);
        }
        ShadowMap {
            frame,
            depth,
            levels,
        }
    }

    fn at(&self, i: i32, j: i32) -> f32 {
        let n = self.frame.size as i32;
        if i < 0 || j < 0 || i >= n || j >= n {
            EMPTY_DEPTH
        } else {
            self.depth[(j * n + i) as usize]
        }
    }

    /// Nearest and farthest stored depth over the texels `[lo, hi]` (inclusive, texel
    /// indices), texels outside the map counting as empty.
    fn range(&self, lo: Vec2, hi: Vec2) -> (f32, f32) {
        let n = self.frame.size as f32;
        let outside = lo.x < 0.0 || lo.y < 0.0 || hi.x >= n || hi.y >= n;
        let span = (hi - lo).max_element().max(1.0);
        // The level whose blocks are at least the span: the region touches 2×2 of them.
        let k = (approx::ceil_log2(span) as usize)
            .saturating_sub(1)
            .min(self.levels.len() - 1);
        let (size, mins, maxs) = &self.levels[k];
        let block = (1u32 << (k + 1)) as f32;
        let clamp = |v: f32| (approx::index_part(v.max(0.0) / block) as usize).min(size - 1);
        let (mut near, mut far) = (EMPTY_DEPTH, if outside { EMPTY_DEPTH } else { 0.0 });
        for j in clamp(lo.y)..=clamp(hi.y) {
            for i in clamp(lo.x)..=clamp(hi.x) {
                near = near.min(mins[j * size + i]);
                far = far.max(maxs[j * size + i]);
            }
        }
        (near, far)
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
/// coarse mesh the two differ by tens of degrees at an edge).
pub fn visibility(map: &ShadowMap, p: Vec3, n: Vec3, rotation: f32) -> f32 {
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
        (receiver, map.at(t.x as i32, t.y as i32))
    };
    // Blockers: anything nearer the light within the cone the disc subtends, out to the near
    // plane.
    let search = (depth * f.tan_radius / f.texel).clamp(1.0, MAX_KERNEL_TEXELS);
    // Every tap's texel lies within `search + 1` texels of the centre on each axis, and its
    // receiver depth within the plane's rise over that: when even the nearest stored depth
    // there is behind the farthest receiver depth no tap finds a blocker (lit); when even the
    // farthest is in front of the nearest, every tap does (umbra). The taps would say the same.
    if map.levels.len() > 1 {
        let reach = search + 1.0;
        let rise = (slope.x.abs() + slope.y.abs()) * reach * f.texel;
        let (near, far) = map.range(
            (centre - Vec2::splat(reach)).map(approx::floor),
            (centre + Vec2::splat(reach)).map(approx::floor),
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowedLight {
    pub light: DiscLight,
    pub frame: Option<ShadowFrame>,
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
        ShadowedLight {
            light,
            frame: fit_frame(&light, objects, depths, size),
            sin_radius: light.radius.sin(),
        }
    }
}

/// The light's irradiance at `p` with shading normal `n`: `L ∫_disc max(0, N·ω) dω` times the
/// disc's visible fraction through `map`, found on the plane of geometric normal `g`.
pub fn light_irradiance(
    shadowed: &ShadowedLight,
    map: Option<&ShadowMap>,
    p: Vec3,
    n: Vec3,
    g: Vec3,
    rotation: f32,
) -> Vec3 {
    let (light, sin_radius) = (&shadowed.light, shadowed.sin_radius);
    let e = light.irradiance_given_sine(n, sin_radius)
        * above_plane(g.dot(light.direction), sin_radius);
    if e.max_element() <= 0.0 {
        return Vec3::ZERO;
    }
    match map {
        Some(map) => e * visibility(map, p, g, rotation),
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
        // Blobs of casters at a few depths, empty elsewhere.
        let depth: Vec<f32> = (0..256 * 256)
            .map(|k| {
                let (i, j) = ((k % 256) as f32, (k / 256) as f32);
                let blob = ((i / 40.0).sin() * (j / 30.0).cos()) > 0.4;
                if blob {
                    0.3 + 0.2 * (i / 90.0).cos()
                } else {
                    EMPTY_DEPTH
                }
            })
            .collect();
        let fast = ShadowMap::new(frame, depth.clone());
        let slow = ShadowMap {
            frame,
            depth,
            levels: Vec::new(),
        };
        let mut differ = 0;
        let mut decided = 0;
        for _ in 0..4000 {
            let p = Vec3::new(next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() * 2.0 - 1.0);
            let n = Vec3::new(next() - 0.5, 1.0, next() - 0.5).normalize();
            let rotation = next() * std::f32::consts::TAU;
            let (a, b) = (
                visibility(&fast, p, n, rotation),
                visibility(&slow, p, n, rotation),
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
            "fast and full paths differ on {differ} of 4000 points"
        );
        assert!(decided > 1000, "only {decided} points lit or in umbra");
    }
}

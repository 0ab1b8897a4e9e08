//! The FIV renderer on the CPU (algorithms.md §1.11): per pixel, unoccluded (or self-shadowed)
//! irradiance minus the occluders' FIV-based shadows. Shading every pixel's shadow
//! (`fiv.shadow_step: 1`) it is the reference the GPU path is checked against; by default it
//! blends them between pixels where they are smooth (`frame`). The fallback without an
//! adapter.

use std::sync::{Arc, OnceLock};

use glam::{Mat3, Quat, Vec3};

use crate::bake::FivGrid;
use crate::env::{EnvLighting, Fiv};
use crate::raycast::{RayScene, SurfaceHit};
use crate::render::LightTerms;
use crate::scene::{FivDesc, OverlapMode};
use crate::shading::grid_lookup::GridLookup;
use crate::shading::light_shadow::{light_irradiance, pixel_rotation, ShadowMap, ShadowedLight};
use crate::shading::occlusion::{occluded_irradiance, Cap, Partial, Reach};
use crate::shading::overlap::{combine, OccluderList, OverlapCap};
use crate::shading::support::SupportTable;

mod frame;
pub use frame::FrameScratch;

/// One shadow-casting instance and the grid it shares with the other instances of its mesh.
#[derive(Debug, Clone)]
pub struct PlacedGrid {
    pub instance: usize,
    pub grid: Arc<FivGrid>,
    /// The same grid packed for the CPU lookups (shared as the grid is).
    pub lookup: Arc<GridLookup>,
    /// How far the occluder reaches in each direction from the grid's centre (shared as the
    /// grid is): where it lies in front of a receiver's plane, CapFit adds nothing.
    pub support: Arc<SupportTable>,
    /// The instance's rotation and translation, and the uniform part of its scale (the rest is
    /// baked into the grid).
    pub rotation: Quat,
    pub translation: Vec3,
    pub scale: f32,
    /// How far its shadow is kept (`fiv.reach_tolerance`).
    pub reach: Reach,
}

impl PlacedGrid {
    pub fn world_center(&self) -> Vec3 {
        self.translation + self.rotation * (self.grid.center * self.scale)
    }

    pub fn world_radius(&self) -> f32 {
        self.grid.radius * self.scale
    }

    /// The radius around [`PlacedGrid::world_center`] beyond which it casts no shadow.
    pub fn world_reach(&self) -> f32 {
        self.reach.radius(&self.grid, self.scale)
    }

    /// What a frame needs of it, worked out once a frame instead of at every pixel.
    fn view(&self) -> OccluderView<'_> {
        let to_world = Mat3::from_quat(self.rotation);
        let limit = self.reach.factor * self.grid.radius;
        OccluderView {
            instance: self.instance,
            lookup: &self.lookup,
            support: &self.support,
            reach: self.reach,
            from_world: to_world.transpose(),
            inv_scale: 1.0 / self.scale,
            to_world,
            origin: self.world_center(),
            world_limit2: (limit * self.scale).powi(2),
            radius: self.grid.radius,
        }
    }
}

/// A [`PlacedGrid`] as a frame's pixels use it. A pixel works in the occluder's frame: its
/// offset from the grid's centre, its normal and the bounding cap are turned in, one rotation
/// each, and the grid's values stay as stored (their dot products and lengths do not change),
/// instead of turning the three FIVs out at every lookup.
struct OccluderView<'a> {
    instance: usize,
    lookup: &'a GridLookup,
    support: &'a SupportTable,
    reach: Reach,
    /// The rotation from the world to the occluder frame and back, and the uniform scale's
    /// inverse: `q = from_world (p − origin) / scale`.
    from_world: Mat3,
    to_world: Mat3,
    inv_scale: f32,
    /// The grid's centre in the world.
    origin: Vec3,
    /// The reach's radius, squared, in the world.
    world_limit2: f32,
    /// The bounding radius in the occluder frame.
    radius: f32,
}

impl OccluderView<'_> {
    /// How near any of the occluder can be to `q` (its frame): the farther of its bounding
    /// sphere and its box, 0 inside both. (The gap of `SupportTable::behind_with` less its
    /// contact slack; worked out here so that the renderer's change leaves the bakers' code,
    /// and so every cache key, as it was.)
    fn gap(&self, q: Vec3) -> f32 {
        let s = self.support;
        let to_box = (s.lo - q).max(q - s.hi).max(Vec3::ZERO).length();
        (q.length() - self.radius).max(to_box)
    }
}

/// What the pixels of a tile share: the frame's occluder views, the indices of those near the
/// tile ([`views_near`], found when a pixel first needs them: a tile whose shadows are all
/// blended needs none), and one list for the occluders that reach a pixel (no
/// allocation a pixel).
struct PixelWork<'f, 'v> {
    views: &'f [OccluderView<'v>],
    /// The box of the tile's surface points (`None`: keep every view).
    bounds: Option<(Vec3, Vec3)>,
    nearby: &'f mut Vec<u32>,
    nearby_found: bool,
    occluders: &'f mut OccluderList,
    /// Per view, the last support lookup ([`ReachBehind`]).
    reach_behind: &'f mut [ReachBehind],
    /// The last unshadowed `E(N)` looked up, by the normal's bits: every pixel of a flat
    /// triangle has the same normal (`RayScene::surface_hit`), so a ground plane looks its
    /// irradiance up once a tile instead of at each pixel.
    last_irradiance: Option<([u32; 3], Vec3)>,
}

impl<'f, 'v> PixelWork<'f, 'v> {
    /// A tile's work in `row`'s lists, for the points in `bounds`.
    fn new(
        views: &'f [OccluderView<'v>],
        bounds: Option<(Vec3, Vec3)>,
        row: &'f mut RowScratch,
    ) -> Self {
        PixelWork {
            views,
            bounds,
            nearby: &mut row.nearby,
            nearby_found: false,
            occluders: &mut row.occluders,
            reach_behind: &mut row.reach_behind,
            last_irradiance: None,
        }
    }

    /// The indices of the views near the tile, found once.
    fn nearby(&mut self) -> &[u32] {
        if !self.nearby_found {
            views_near(self.views, self.bounds, self.nearby);
            self.nearby_found = true;
        }
        self.nearby
    }
}

impl PixelWork<'_, '_> {
    /// `E(n)` from `env`'s irradiance map, remembered for the next pixel with the same normal.
    fn unshadowed_irradiance(&mut self, env: &EnvLighting, n: Vec3) -> Vec3 {
        let key = n.to_array().map(f32::to_bits);
        match self.last_irradiance {
            Some((k, e)) if k == key => e,
            _ => {
                let e = env.irradiance.sample(n);
                self.last_irradiance = Some((key, e));
                e
            }
        }
    }
}

/// What a tile's pixels work in: its nearby occluders and a pixel's list.
#[derive(Default)]
struct RowScratch {
    nearby: Vec<u32>,
    occluders: OccluderList,
    reach_behind: Vec<ReachBehind>,
    /// Per light, the span's [`FivRenderer::lights_nearest`].
    lights_nearest: Vec<f32>,
}

/// Per occluder view, the last normal a pixel of the row asked its support table about (by
/// its bits) and the answer: a flat receiver's pixels share one lookup, as they share `E(N)`.
#[derive(Clone, Copy)]
struct ReachBehind {
    normal: [u32; 3],
    reach: f32,
}

impl ReachBehind {
    /// No normal yet: NaN bits, which no unit normal has.
    const NONE: ReachBehind = ReachBehind {
        normal: [u32::MAX; 3],
        reach: 0.0,
    };
}

/// The indices of the `views` whose reach touches the box `lo ..= hi` (`None`: every view), in
/// the views' order, so that a pixel's occluders, and so its sums, are the same as over every
/// view; into `out` (cleared first). It drops no view that a point in the box keeps: per axis
/// the gap to the box is at most the point's offset, and rounding keeps that order through the
/// subtraction, the squares and the sum (the same `length_squared` as the pixel's test), so the
/// image is bit for bit the one of testing every view at every pixel. An empty box
/// (`lo > hi`, a span of background) keeps none.
fn views_near(views: &[OccluderView], bounds: Option<(Vec3, Vec3)>, out: &mut Vec<u32>) {
    out.clear();
    for (k, g) in views.iter().enumerate() {
        let near = match bounds {
            Some((lo, hi)) => box_within_reach(g.origin, g.world_limit2, lo, hi),
            None => true,
        };
        if near {
            out.push(k as u32);
        }
    }
}

/// Whether a point `to_centre` away from an occluder's centre lies within its reach (`limit2`,
/// the radius squared): the pixel's test.
fn within_reach(to_centre: Vec3, limit2: f32) -> bool {
    to_centre.length_squared() <= limit2
}

/// Whether any point of the box `lo ..= hi` may lie within the reach of an occluder centred at
/// `origin` ([`within_reach`] of its nearest point, which keeps every point the pixel's test
/// keeps: see [`views_near`]).
fn box_within_reach(origin: Vec3, limit2: f32, lo: Vec3, hi: Vec3) -> bool {
    within_reach((lo - origin).max(Vec3::ZERO).max(origin - hi), limit2)
}

pub struct FivRenderer<'a> {
    pub geometry: &'a RayScene,
    pub env: &'a EnvLighting,
    pub grids: Vec<PlacedGrid>,
    /// Per instance: its per-vertex self-shadow FIVs (object frame), if it self-shadows.
    pub self_fivs: Vec<Option<Arc<Vec<Fiv>>>>,
    pub settings: FivDesc,
    /// The lights split from the map (`env.lights`) and their shadow frames.
    pub lights: Vec<ShadowedLight>,
    /// Their shadow maps, ray-cast on first use and kept with the scene's assets (the GPU
    /// rasterizes its own).
    pub light_maps: Arc<OnceLock<Vec<Option<ShadowMap>>>>,
    /// What the frame shows: everything, or one side of the split.
    pub terms: LightTerms,
    /// Per instance, the rotation of its transform: the frame its self-shadow FIVs turn with.
    pub rotations: Vec<Quat>,
}

impl FivRenderer<'_> {
    /// Irradiance at a surface point with unit normal `n` (facing the viewer). A frame works
    /// out the occluders' views once and reuses one list ([`FivRenderer::render`]); this one
    /// point pays for both.
    pub fn irradiance(&self, hit: &SurfaceHit, n: Vec3) -> Vec3 {
        let views = self.occluder_views();
        let mut row = RowScratch {
            reach_behind: vec![ReachBehind::NONE; views.len()],
            ..RowScratch::default()
        };
        let mut work = PixelWork::new(&views, None, &mut row);
        let base = self.base_irradiance(hit, n, &mut work);
        (base - self.blocked_irradiance(hit, n, base, &mut work).0).max(Vec3::ZERO)
    }

    /// The occluders as this frame uses them.
    fn occluder_views(&self) -> Vec<OccluderView<'_>> {
        self.grids.iter().map(PlacedGrid::view).collect()
    }

    /// The irradiance at a surface point before the other occluders' shadows: its self-shadow
    /// FIVs' where it has them, the map's `E(n)` otherwise, and the sky past the ground's edge.
    fn base_irradiance(&self, hit: &SurfaceHit, n: Vec3, work: &mut PixelWork) -> Vec3 {
        let inst = &self.geometry.instances[hit.instance];
        // The sky past a finite ground's edge, which the map cut at the horizon leaves out.
        let beyond_ground =
            (self.env.ground.as_ref()).map_or(Vec3::ZERO, |g| g.irradiance(hit.position, n));
        beyond_ground
            + match &self.self_fivs[hit.instance] {
                Some(fivs) => {
                    let [a, b, c] = inst.mesh.triangles[hit.triangle];
                    let w = hit.barycentric;
                    // Seen from behind (a two-sided surface), the back's FIVs where they were baked.
                    let vertices = inst.mesh.positions.len();
                    let back = fivs.len() == 2 * vertices && n.dot(hit.shading_normal) < 0.0;
                    let first = if back { vertices } else { 0 };
                    let mut local = [Vec3::ZERO; 3];
                    for (v, wv) in [(a, w[0]), (b, w[1]), (c, w[2])] {
                        for (l, x) in local.iter_mut().zip(fivs[first + v as usize].0) {
                            *l += x * wv;
                        }
                    }
                    let own = Fiv(local.map(|x| self.rotations[hit.instance] * x));
                    (self.env.fiv_total - own).dot(n).max(Vec3::ZERO)
                }
                None => work.unshadowed_irradiance(self.env, n),
            }
    }

    /// What the occluders that reach a surface point block of its irradiance `base`, gathering
    /// them in `work`'s list (cleared first): a frame reuses one list per band instead of
    /// allocating one per pixel.
    ///
    /// Also how near the nearest of them comes to the point, in the world (`∞`: none reaches
    /// it): the scale on which their shadow can change there.
    fn blocked_irradiance(
        &self,
        hit: &SurfaceHit,
        n: Vec3,
        base: Vec3,
        work: &mut PixelWork,
    ) -> (Vec3, f32) {
        let p = hit.position;
        let mut clearance = f32::INFINITY;
        work.nearby();
        let occluders = &mut *work.occluders;
        occluders.clear();
        // Only the pair loop of CapOverlap reads where each occluder's blocked light sits.
        let light_caps = self.settings.overlap == OverlapMode::CapOverlap;
        for &k in work.nearby.iter() {
            let g = &work.views[k as usize];
            if g.instance == hit.instance {
                continue; // an object's shadow on itself is its self-shadow FIV
            }
            let to_centre = p - g.origin;
            if !within_reach(to_centre, g.world_limit2) {
                continue; // out of its reach: no lookup at all
            }
            let q = g.from_world * to_centre * g.inv_scale;
            clearance = clearance.min(g.gap(q) / g.inv_scale);
            // The bounding cap, in the occluder frame as everything below.
            let d = q.length().max(1e-12);
            let cap = Cap {
                axis: -q / d,
                s2: (g.radius / d).powi(2).min(1.0),
            };
            let n_local = g.from_world * n;
            if cap.below_horizon(n_local) {
                continue;
            }
            let Some(v) = g.lookup.value(q, g.reach) else {
                continue;
            };
            let partial = Partial::choose(self.settings.partial, &v, &cap);
            let memo = &mut work.reach_behind[k as usize];
            let behind = || {
                // `n_local` follows from `n` alone for this view.
                let normal_bits = n.to_array().map(f32::to_bits);
                if memo.normal != normal_bits {
                    *memo = ReachBehind {
                        normal: normal_bits,
                        reach: g.support.reach_along(-n_local),
                    };
                }
                g.support.behind_with(memo.reach, q, n_local, g.radius)
            };
            let i = occluded_irradiance(&v.fiv, n_local, partial, behind);
            if i.max_element() > 0.0 {
                let light = if light_caps {
                    let local = Cap::of_blocked_light(&v.fiv, v.mass, cap);
                    OverlapCap::from(Cap {
                        axis: g.to_world * local.axis,
                        ..local
                    })
                } else {
                    OverlapCap::from(cap) // not read: only CapOverlap compares caps
                };
                occluders.push(i, light);
            }
        }
        (combine(occluders, base, self.settings.overlap), clearance)
    }

    /// The lights' shadow maps (built once).
    pub fn shadow_maps(&self) -> &[Option<ShadowMap>] {
        self.light_maps.get_or_init(|| {
            self.lights
                .iter()
                .map(|l| {
                    l.frame
                        .map(|f| crate::render::cpu::lights::shadow_map(self.geometry, &f))
                })
                .collect()
        })
    }

    /// The extracted lights' shadowed irradiance at `p` (shading normal `n`, geometric normal
    /// `g`, both facing the viewer) on instance `instance`, for pixel `pixel` (which turns the
    /// filter's taps).
    pub fn light_irradiance(
        &self,
        (p, n, g): (Vec3, Vec3, Vec3),
        instance: usize,
        pixel: [u32; 2],
    ) -> Vec3 {
        self.light_irradiance_near((p, n, g), instance, pixel, &[])
    }

    /// The receiver that `instance`'s points are to the lights' maps: itself where it does not
    /// shadow itself (it reads the layer past its own casters).
    fn map_receiver(&self, instance: usize) -> Option<u32> {
        (!self.geometry.instances[instance].self_shadows).then_some(instance as u32)
    }

    /// [`FivRenderer::light_irradiance`] with, per light, a depth no nearer than any its map's
    /// search reads around `p` (`nearest`, from [`FivRenderer::lights_nearest`]; empty: none).
    fn light_irradiance_near(
        &self,
        (p, n, g): (Vec3, Vec3, Vec3),
        instance: usize,
        pixel: [u32; 2],
        nearest: &[f32],
    ) -> Vec3 {
        if self.lights.is_empty() {
            return Vec3::ZERO;
        }
        let rotation = pixel_rotation(pixel[0], pixel[1]);
        let own = self.map_receiver(instance);
        let mut sum = Vec3::ZERO;
        for (k, (l, map)) in self.lights.iter().zip(self.shadow_maps()).enumerate() {
            let near = nearest.get(k).copied().unwrap_or(f32::NEG_INFINITY);
            sum += light_irradiance(l, map.as_ref(), (p, n, g), rotation, (own, near));
        }
        sum
    }

    /// Into `out` (cleared first), per light, [`ShadowMap::nearest_around`] of the box `bounds`
    /// of a span's surface points (`None`: not finite, nothing known), which all belong to
    /// `instance` or, where that is `None`, to several: one pyramid lookup a span, after which
    /// most of its lit pixels need none.
    fn lights_nearest(
        &self,
        bounds: Option<(Vec3, Vec3)>,
        instance: Option<usize>,
        out: &mut Vec<f32>,
    ) {
        out.clear();
        let own = instance.and_then(|i| self.map_receiver(i));
        for map in self.shadow_maps() {
            out.push(match (map, bounds) {
                (Some(map), Some(bounds)) => map.nearest_around(bounds, own),
                _ => f32::NEG_INFINITY,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A span's box keeps every occluder any of its points keeps, down to the last bit: points
    /// exactly on the reach's sphere (the limit is their own squared offset), in boxes from a
    /// point wide to kilometres, at scales from a millimetre to a kilometre.
    #[test]
    fn a_spans_box_keeps_every_occluder_its_points_keep() {
        let mut state = 0x2545_f491_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32
        };
        let mut dropped_far = 0;
        for case in 0..200_000 {
            let scale = 10f32.powf(-3.0 + 6.0 * next());
            let mut point = || Vec3::new(next(), next(), next()) * 2.0 - 1.0;
            let (c, p) = (point() * scale, point() * scale);
            // Some boxes are the point itself, some touch it on a face, most surround it.
            let (below, above) = match case % 3 {
                0 => (Vec3::ZERO, Vec3::ZERO),
                1 => (Vec3::ZERO, point().abs() * scale),
                _ => (point().abs() * scale, point().abs() * scale),
            };
            let (lo, hi) = (p - below, p + above);
            assert!(lo.cmple(p).all() && p.cmple(hi).all());
            let limit2 = (p - c).length_squared();
            assert!(within_reach(p - c, limit2));
            assert!(
                box_within_reach(c, limit2, lo, hi),
                "the box {lo}..{hi} drops an occluder at {c} that its point {p} keeps"
            );
            // And a box wholly beyond the reach is dropped.
            let far = c + Vec3::X * (2.0 * limit2.sqrt() + scale);
            if !box_within_reach(c, limit2, far, far + Vec3::splat(scale)) {
                dropped_far += 1;
            }
        }
        assert_eq!(dropped_far, 200_000);
        // A span of background is an empty box: no occluder.
        let empty = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        assert!(!box_within_reach(Vec3::ZERO, 1e30, empty.0, empty.1));
    }
}

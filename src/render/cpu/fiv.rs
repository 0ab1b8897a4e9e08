//! The FIV renderer on the CPU (algorithms.md §1.11): per pixel, unoccluded (or self-shadowed)
//! irradiance minus the occluders' FIV-based shadows. The reference the GPU path is checked
//! against, and the fallback without an adapter.

use std::sync::{Arc, OnceLock};
use std::time::Instant;

use glam::{Mat3, Quat, Vec3};
use rayon::prelude::*;

use crate::bake::FivGrid;
use crate::env::{EnvLighting, Fiv};
use crate::hdr::HdrImage;
use crate::raycast::{RayScene, SurfaceHit};
use crate::render::cpu::visibility::{primary_visibility_into, VisibilityBuffers, NO_PRIMITIVE};
use crate::render::{Camera, LightTerms, RenderStats};
use crate::scene::{FivDesc, OverlapMode};
use crate::shading::diffuse_radiance;
use crate::shading::grid_lookup::GridLookup;
use crate::shading::light_shadow::{light_irradiance, pixel_rotation, ShadowMap, ShadowedLight};
use crate::shading::material::{samples_texture, surface_albedo};
use crate::shading::occlusion::{occluded_irradiance, Cap, Partial, Reach};
use crate::shading::overlap::{combine, OccluderList, OverlapCap};
use crate::shading::support::SupportTable;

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

/// Pixels of a row that share one list of the occluders near them: the CPU twin's tile (the
/// GPU's is 8×8). A pixel then tests only the occluders whose reach touches the box of its
/// span's surface points, so its cost follows the occluders near it and not the scene's count
/// (a field of objects spread far apart); a span this long costs one box test per occluder for
/// 32 pixels, and its box is still thin.
const SPAN: usize = 32;

/// What the pixels of a span share: the frame's occluder views, the indices of those near the
/// span ([`views_near`]), and one list for the occluders that reach a pixel (no allocation a
/// pixel).
struct PixelWork<'f, 'v> {
    views: &'f [OccluderView<'v>],
    nearby: &'f [u32],
    occluders: &'f mut OccluderList,
    /// Per view, the last support lookup ([`ReachBehind`]).
    reach_behind: &'f mut [ReachBehind],
    /// The last unshadowed `E(N)` looked up, by the normal's bits: every pixel of a flat
    /// triangle has the same normal (`RayScene::surface_hit`), so a ground plane looks its
    /// irradiance up once a span instead of at each pixel.
    last_irradiance: Option<([u32; 3], Vec3)>,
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

/// What one row of a frame works in: a span's nearby occluders and a pixel's list.
#[derive(Default)]
struct RowScratch {
    nearby: Vec<u32>,
    occluders: OccluderList,
    reach_behind: Vec<ReachBehind>,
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

/// What a CPU-twin frame works in besides its image: the rasterizer's buffers and one
/// [`RowScratch`] per row. Whoever renders frame after frame (the viewer, the benchmark) keeps
/// one, so that a steady view allocates nothing that grows with the image or the scene's
/// triangles.
#[derive(Default)]
pub struct FrameScratch {
    visibility: VisibilityBuffers,
    rows: Vec<RowScratch>,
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
        let nearby: Vec<u32> = (0..views.len() as u32).collect();
        let mut occluders = OccluderList::default();
        let mut reach_behind = vec![ReachBehind::NONE; views.len()];
        let mut work = PixelWork {
            views: &views,
            nearby: &nearby,
            occluders: &mut occluders,
            reach_behind: &mut reach_behind,
            last_irradiance: None,
        };
        self.irradiance_with(hit, n, &mut work)
    }

    /// The occluders as this frame uses them.
    fn occluder_views(&self) -> Vec<OccluderView<'_>> {
        self.grids.iter().map(PlacedGrid::view).collect()
    }

    /// Irradiance at a surface point with unit normal `n` (facing the viewer), gathering the
    /// occluders that reach the point in `work`'s list (cleared first): a frame reuses one list
    /// per row instead of allocating one per pixel.
    fn irradiance_with(&self, hit: &SurfaceHit, n: Vec3, work: &mut PixelWork) -> Vec3 {
        let p = hit.position;
        let inst = &self.geometry.instances[hit.instance];
        let base = match &self.self_fivs[hit.instance] {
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
        };
        let occluders = &mut *work.occluders;
        occluders.clear();
        // Only the pair loop of CapOverlap reads where each occluder's blocked light sits.
        let light_caps = self.settings.overlap == OverlapMode::CapOverlap;
        for &k in work.nearby {
            let g = &work.views[k as usize];
            if g.instance == hit.instance {
                continue; // an object's shadow on itself is its self-shadow FIV
            }
            let to_centre = p - g.origin;
            if !within_reach(to_centre, g.world_limit2) {
                continue; // out of its reach: no lookup at all
            }
            let q = g.from_world * to_centre * g.inv_scale;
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
        let occluded = combine(occluders, base, self.settings.overlap);
        (base - occluded).max(Vec3::ZERO)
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
        if self.lights.is_empty() {
            return Vec3::ZERO;
        }
        let rotation = pixel_rotation(pixel[0], pixel[1]);
        let own = (!self.geometry.instances[instance].self_shadows).then_some(instance as u32);
        self.lights
            .iter()
            .zip(self.shadow_maps())
            .map(|(l, map)| light_irradiance(l, map.as_ref(), (p, n, g), rotation, own))
            .sum()
    }

    /// Radiance along a camera ray through pixel `pixel`, which sees `hit` (`None`: the
    /// background); `neighbours` are the directions through the next pixel to the right and
    /// below (the texture footprint).
    fn radiance(
        &self,
        hit: Option<SurfaceHit>,
        origin: Vec3,
        dir: Vec3,
        neighbours: Option<[Vec3; 2]>,
        pixel: [u32; 2],
        work: &mut PixelWork,
    ) -> Vec3 {
        let Some(hit) = hit else {
            return self.env.background(dir);
        };
        let inst = &self.geometry.instances[hit.instance];
        let Some(n) = hit.facing_normal(dir, inst.two_sided) else {
            return Vec3::ZERO;
        };
        let g = hit.facing_geometric_normal(dir);
        let lights = || self.light_irradiance((hit.position, n, g), hit.instance, pixel);
        let irradiance = match self.terms {
            LightTerms::All => self.irradiance_with(&hit, n, work) + lights(),
            LightTerms::Residual => self.irradiance_with(&hit, n, work),
            LightTerms::Lights => lights(),
        };
        diffuse_radiance(surface_albedo(inst, &hit, origin, neighbours), irradiance)
    }

    /// Renders the frame, one sample at each pixel centre. Which surface a pixel sees comes from
    /// rasterizing the scene (as the GPU's G-buffer pass does), its hit point from the ray
    /// through the pixel centre and that triangle.
    pub fn render(
        &self,
        camera: &Camera,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (HdrImage, RenderStats) {
        let mut image = HdrImage::new(camera.width, camera.height);
        let stats = self.render_into(camera, &mut image, &mut FrameScratch::default(), progress);
        (image, stats)
    }

    /// [`FivRenderer::render`] into `image` (resized to the camera's film if it is not),
    /// working in `scratch`: a frame the size of the last allocates nothing per pixel, row or
    /// triangle.
    pub fn render_into(
        &self,
        camera: &Camera,
        image: &mut HdrImage,
        scratch: &mut FrameScratch,
        progress: &(dyn Fn(u64) + Sync),
    ) -> RenderStats {
        // Built with the scene (once), not part of a frame's time.
        self.shadow_maps();
        let start = Instant::now();
        if (image.width, image.height) != (camera.width, camera.height) {
            *image = HdrImage::new(camera.width, camera.height);
        }
        let seen = primary_visibility_into(self.geometry, camera, &mut scratch.visibility);
        let views = self.occluder_views();
        scratch.rows.resize_with(camera.height, RowScratch::default);
        image
            .pixels
            .par_chunks_mut(camera.width.max(1))
            .zip(scratch.rows.par_iter_mut())
            .enumerate()
            .for_each(|(y, (row, work_row))| {
                // This frame's views: what the last frame's lookups were for may differ.
                work_row.reach_behind.clear();
                work_row.reach_behind.resize(views.len(), ReachBehind::NONE);
                for (s, span) in row.chunks_mut(SPAN).enumerate() {
                    // First every pixel's hit, and the box of the span's surface points.
                    let mut hits = [(Vec3::ZERO, None); SPAN];
                    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
                    // A position that is not finite has no box: the span keeps every view.
                    let mut bounded = true;
                    for (k, slot) in hits.iter_mut().take(span.len()).enumerate() {
                        let x = s * SPAN + k;
                        // Through `u32`, as `approx::index_part` explains.
                        let (fx, fy) = (x as u32 as f32 + 0.5, y as u32 as f32 + 0.5);
                        let d = camera.ray_direction(fx, fy);
                        let hit = match seen[y * camera.width + x] {
                            NO_PRIMITIVE => None,
                            // A centre the rasterizer put on a triangle's edge that the ray
                            // test puts just outside: the ray caster decides.
                            id => self
                                .geometry
                                .primitive_hit(id as usize, camera.origin, d)
                                .or_else(|| self.geometry.closest_hit(camera.origin, d)),
                        };
                        if let Some(h) = &hit {
                            bounded &= h.position.is_finite();
                            (lo, hi) = (lo.min(h.position), hi.max(h.position));
                        }
                        *slot = (d, hit);
                    }
                    let bounds = bounded.then_some((lo, hi));
                    views_near(&views, bounds, &mut work_row.nearby);
                    let mut work = PixelWork {
                        views: &views,
                        nearby: &work_row.nearby,
                        occluders: &mut work_row.occluders,
                        reach_behind: &mut work_row.reach_behind,
                        last_irradiance: None,
                    };
                    for (k, (px, &(d, hit))) in span.iter_mut().zip(&hits).enumerate() {
                        let x = s * SPAN + k;
                        let (fx, fy) = (x as u32 as f32 + 0.5, y as u32 as f32 + 0.5);
                        // Only a texture needs the footprint; untextured surfaces skip its
                        // rays.
                        let neighbours = hit
                            .filter(|h| samples_texture(&self.geometry.instances[h.instance]))
                            .map(|_| {
                                let step = Camera::quad_neighbour_steps(x, y);
                                camera.ray_with_neighbours(fx, fy, step).1
                            });
                        let pixel = [x as u32, y as u32];
                        *px = self.radiance(hit, camera.origin, d, neighbours, pixel, &mut work);
                    }
                }
                progress(1);
            });
        RenderStats {
            seconds: start.elapsed().as_secs_f64(),
            primary_rays: (camera.width * camera.height) as u64,
            shadow_rays: 0,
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

//! A CPU-twin frame: visibility, then bands of rows in parallel, each cut into tiles whose
//! pixels share one list of nearby occluders and whose occluders' shadows are shaded or
//! blended ([`crate::render::cpu::shadow_tiles`]), then each pixel's radiance.

use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use super::{FivRenderer, OccluderView, PixelWork, ReachBehind, RowScratch};
use crate::hdr::HdrImage;
use crate::raycast::SurfaceHit;
use crate::render::cpu::shadow_tiles::{ShadowTile, Surface};
use crate::render::cpu::visibility::{primary_visibility_into, VisibilityBuffers, NO_PRIMITIVE};
use crate::render::{Camera, LightTerms, RenderStats};
use crate::shading::diffuse_radiance;
use crate::shading::material::{samples_texture, surface_albedo};

/// How wide the CPU twin's tile is at least (whole blocks of `fiv.shadow_step`; it is a band of
/// `shadow_step` rows tall, the GPU's 8×8). Its pixels share one list of the occluders near
/// them: a pixel tests only the occluders whose reach touches the box of the tile's surface
/// points, so its cost follows the occluders near it and not the scene's count (a field of
/// objects spread far apart); a tile this wide costs one box test per occluder for 32 pixels
/// or more, and its box is still thin.
const SPAN: usize = 32;

/// A point of a tile: the direction through it, the surface it sees and that surface's normal
/// facing the viewer (`None`: a back face it does not shade).
type TileHit = (Vec3, Option<SurfaceHit>, Option<Vec3>);

/// What one band of rows works in, tile after tile.
#[derive(Default)]
struct BandScratch {
    work: RowScratch,
    hits: Vec<TileHit>,
    tile: ShadowTile,
}

/// What a CPU-twin frame works in besides its image: the rasterizer's buffers and one
/// [`BandScratch`] per band of rows. Whoever renders frame after frame (the viewer, the
/// benchmark) keeps one, so that a steady view allocates nothing that grows with the image or
/// the scene's triangles.
#[derive(Default)]
pub struct FrameScratch {
    visibility: VisibilityBuffers,
    bands: Vec<BandScratch>,
}

impl FivRenderer<'_> {
    /// Whether the frame has an occluders' shadow to shade: some occluder, and not the lights
    /// alone.
    fn shows_shadows(&self, views: &[OccluderView]) -> bool {
        !views.is_empty() && self.terms != LightTerms::Lights
    }

    /// Radiance from surface point `hit` (unit normal `n`, facing the viewer along `dir`) seen
    /// through pixel `pixel`, whose irradiance besides the lights is `residual`; `neighbours` are
    /// the directions through the next pixel to the right and below (the texture footprint).
    #[allow(clippy::too_many_arguments)]
    fn surface_radiance(
        &self,
        hit: &SurfaceHit,
        n: Vec3,
        origin: Vec3,
        dir: Vec3,
        neighbours: Option<[Vec3; 2]>,
        pixel: [u32; 2],
        residual: impl FnOnce() -> Vec3,
    ) -> Vec3 {
        let inst = &self.geometry.instances[hit.instance];
        let g = hit.facing_geometric_normal(dir);
        let lights = || self.light_irradiance((hit.position, n, g), hit.instance, pixel);
        let irradiance = match self.terms {
            LightTerms::All => residual() + lights(),
            LightTerms::Residual => residual(),
            LightTerms::Lights => lights(),
        };
        diffuse_radiance(surface_albedo(inst, hit, origin, neighbours), irradiance)
    }

    /// The direction through the centre of pixel `[x, y]` and the surface it sees: the triangle
    /// the rasterizer found there (`seen`), hit by the ray.
    fn pixel_hit(
        &self,
        camera: &Camera,
        seen: &[u32],
        [x, y]: [usize; 2],
    ) -> (Vec3, Option<SurfaceHit>) {
        // Through `u32`, as `approx::index_part` explains.
        let (fx, fy) = (x as u32 as f32 + 0.5, y as u32 as f32 + 0.5);
        let d = camera.ray_direction(fx, fy);
        let hit = match seen[y * camera.width + x] {
            NO_PRIMITIVE => None,
            // A centre the rasterizer put on a triangle's edge that the ray test puts just
            // outside: the ray caster decides.
            id => self
                .geometry
                .primitive_hit(id as usize, camera.origin, d)
                .or_else(|| self.geometry.closest_hit(camera.origin, d)),
        };
        (d, hit)
    }

    /// The box of the surface points among `hits` (`None`: one is not finite, so a span keeps
    /// every view).
    fn bounds_of<'h>(hits: impl Iterator<Item = &'h Option<SurfaceHit>>) -> Option<(Vec3, Vec3)> {
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        let mut bounded = true;
        for h in hits.flatten() {
            bounded &= h.position.is_finite();
            (lo, hi) = (lo.min(h.position), hi.max(h.position));
        }
        bounded.then_some((lo, hi))
    }

    /// Shades the tile of pixels `x0 .. x0 + cols` of the band's rows, whose pixels are
    /// `pixels` (the band's rows, `width` apart), in `band`'s scratch.
    #[allow(clippy::too_many_arguments)]
    fn shade_tile(
        &self,
        camera: &Camera,
        seen: &[u32],
        views: &[OccluderView],
        step: usize,
        [x0, y0]: [usize; 2],
        [owned_cols, owned_rows]: [usize; 2],
        pixels: &mut [Vec3],
        band: &mut BandScratch,
    ) -> u64 {
        let (width, height) = (camera.width, camera.height);
        // The column right of the tile and the row below it are its last blocks' far corners.
        let (cols, rows) = if step > 1 {
            (
                (owned_cols + 1).min(width - x0),
                (owned_rows + 1).min(height - y0),
            )
        } else {
            (owned_cols, owned_rows)
        };
        let BandScratch { work, hits, tile } = band;
        hits.clear();
        tile.reset(cols, rows);
        for y in 0..rows {
            for x in 0..cols {
                let (d, hit) = self.pixel_hit(camera, seen, [x0 + x, y0 + y]);
                let n = hit.as_ref().and_then(|h| {
                    h.facing_normal(d, self.geometry.instances[h.instance].two_sided)
                });
                if let (Some(h), Some(n)) = (&hit, n) {
                    let surface = Surface {
                        instance: h.instance,
                        normal: n,
                        position: h.position,
                    };
                    tile.set_surface(hits.len(), surface);
                }
                hits.push((d, hit, n));
            }
        }
        let bounds = Self::bounds_of(hits.iter().map(|h| &h.1));
        let mut work = PixelWork::new(views, bounds, work);
        // Without occluders (or where only the lights are shown) nothing is blocked.
        let shadows = self.shows_shadows(views);
        if shadows {
            let tolerance = self.settings.shadow_tolerance;
            tile.resolve([owned_cols, owned_rows], step, tolerance, |i| {
                let (hit, n) = match &hits[i] {
                    (_, Some(hit), Some(n)) => (hit, *n),
                    _ => unreachable!("the tile shades only points with a surface"),
                };
                let base = self.base_irradiance(hit, n, &mut work);
                let (blocked, clearance) = self.blocked_irradiance(hit, n, base, &mut work);
                (base, blocked, clearance)
            });
        }
        for y in 0..owned_rows {
            for x in 0..owned_cols {
                let i = y * cols + x;
                let px = &mut pixels[y * width + x0 + x];
                let (d, hit, n) = &hits[i];
                let (hit, n) = match (hit, n) {
                    (None, _) => {
                        *px = self.env.background(*d);
                        continue;
                    }
                    (Some(_), None) => {
                        *px = Vec3::ZERO;
                        continue;
                    }
                    (Some(hit), Some(n)) => (hit, *n),
                };
                let (fx, fy) = (x0 + x, y0 + y);
                // Only a texture needs the footprint; untextured surfaces skip its rays.
                let neighbours =
                    samples_texture(&self.geometry.instances[hit.instance]).then(|| {
                        let step = Camera::quad_neighbour_steps(fx, fy);
                        let centre = (fx as u32 as f32 + 0.5, fy as u32 as f32 + 0.5);
                        camera.ray_with_neighbours(centre.0, centre.1, step).1
                    });
                let residual = || {
                    let (base, blocked) = if shadows {
                        tile.shadow(i)
                    } else {
                        (None, Vec3::ZERO)
                    };
                    let base = base.unwrap_or_else(|| self.base_irradiance(hit, n, &mut work));
                    (base - blocked).max(Vec3::ZERO)
                };
                let pixel = [fx as u32, fy as u32];
                *px = self.surface_radiance(hit, n, camera.origin, *d, neighbours, pixel, residual);
            }
        }
        if shadows {
            tile.shaded()
        } else {
            0
        }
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
        let FrameScratch { visibility, bands } = scratch;
        let seen = primary_visibility_into(self.geometry, camera, visibility);
        let views = self.occluder_views();
        let width = camera.width.max(1);
        // A band is one block of rows; a tile at least a span wide, whole blocks.
        // Nothing to blend: every pixel alone, without the blocks' far corners.
        let step = if self.shows_shadows(&views) {
            self.settings.shadow_step.max(1) as usize
        } else {
            1
        };
        let tile_width = SPAN.div_ceil(step) * step;
        bands.resize_with(camera.height.div_ceil(step), BandScratch::default);
        let shaded: u64 = image
            .pixels
            .par_chunks_mut(width * step)
            .zip(bands.par_iter_mut())
            .enumerate()
            .map(|(b, (pixels, band))| {
                // This frame's views: what the last frame's lookups were for may differ.
                band.work.reach_behind.clear();
                band.work
                    .reach_behind
                    .resize(views.len(), ReachBehind::NONE);
                let rows = pixels.len() / width;
                let mut shaded = 0;
                for x0 in (0..camera.width).step_by(tile_width) {
                    let cols = tile_width.min(camera.width - x0);
                    shaded += self.shade_tile(
                        camera,
                        seen,
                        &views,
                        step,
                        [x0, b * step],
                        [cols, rows],
                        pixels,
                        band,
                    );
                }
                progress(rows as u64);
                shaded
            })
            .sum();
        RenderStats {
            seconds: start.elapsed().as_secs_f64(),
            primary_rays: (camera.width * camera.height) as u64,
            shadow_rays: 0,
            shaded_shadows: shaded,
        }
    }
}

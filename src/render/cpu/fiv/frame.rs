//! A CPU-twin frame: visibility, then bands of rows in parallel. A band is shaded a block-row
//! (`fiv.shadow_step` rows) at a time, each cut into spans whose pixels share one list of
//! nearby occluders; the occluders' shadows are shaded or blended
//! ([`crate::render::cpu::shadow_tiles`]), then each pixel's radiance is worked out.

use std::sync::Mutex;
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

/// How wide the CPU twin's span is at least (whole blocks of `fiv.shadow_step`; it is a
/// block-row of `shadow_step` rows tall, the GPU's tile 8×8). Its pixels share one list of the
/// occluders near them: a pixel tests only the occluders whose reach touches the box of the
/// span's surface points, so its cost follows the occluders near it and not the scene's count (a field of
/// objects spread far apart); a span this wide costs one box test per occluder for 32 pixels
/// or more, and its box is still thin.
const SPAN: usize = 32;

/// How many rows a band of the CPU twin's frame is at least (whole blocks): the unit its
/// workers take. Its block-rows share their edges (each row of corners is shaded once), so a
/// band pays its last row twice, once of 16 (and 32 bands keep 2 to 16 workers busy at 512²).
const BAND_ROWS: usize = 16;

/// A point of a block-row: the direction through it, the surface it sees and that surface's normal
/// facing the viewer (`None`: a back face it does not shade).
type TileHit = (Vec3, Option<SurfaceHit>, Option<Vec3>);

/// The points one worker's block-row holds, a block-row after another (the last one's bottom
/// row of hits and shaded corners is the next one's top): a block-row the film's width.
#[derive(Default)]
struct BlockRowScratch {
    hits: Vec<TileHit>,
    tile: ShadowTile,
}

/// What a CPU-twin frame works in besides its image: the rasterizer's buffers, the occluder
/// lists of each band of rows (they grow with the occluders a band's pixels meet, so a band
/// keeps its own and a steady view's bands need no more than they had), and one
/// `BlockRowScratch` per worker thread (one per band would grow with the film's area),
/// reserved for the film's width before the bands start. Whoever renders frame after frame
/// (the viewer, the benchmark) keeps one, so that a steady view allocates nothing that grows
/// with the image or the scene's triangles.
#[derive(Default)]
pub struct FrameScratch {
    visibility: VisibilityBuffers,
    bands: Vec<RowScratch>,
    workers: Vec<Mutex<BlockRowScratch>>,
}

impl FivRenderer<'_> {
    /// Whether the frame has an occluders' shadow to shade: some occluder, and not the lights
    /// alone.
    fn shows_shadows(&self, views: &[OccluderView]) -> bool {
        !views.is_empty() && self.terms != LightTerms::Lights
    }

    /// Radiance from surface point `hit` (unit normal `n`, facing the viewer along `dir`) seen
    /// through pixel `pixel`, whose irradiance besides the lights is `residual`; `neighbours` are
    /// the directions through the next pixel to the right and below (the texture footprint);
    /// `lights_nearest` the span's bound on what the lights' maps hold around it.
    #[allow(clippy::too_many_arguments)]
    fn surface_radiance(
        &self,
        hit: &SurfaceHit,
        n: Vec3,
        origin: Vec3,
        dir: Vec3,
        neighbours: Option<[Vec3; 2]>,
        pixel: [u32; 2],
        lights_nearest: &[f32],
        residual: impl FnOnce() -> Vec3,
    ) -> Vec3 {
        let inst = &self.geometry.instances[hit.instance];
        let g = hit.facing_geometric_normal(dir);
        let lights = || {
            let at = (hit.position, n, g);
            self.light_irradiance_near(at, hit.instance, pixel, lights_nearest)
        };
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
    /// every view), and the instance they all belong to (`None`: several, or none).
    fn bounds_of<'h>(
        hits: impl Iterator<Item = &'h Option<SurfaceHit>>,
    ) -> (Option<(Vec3, Vec3)>, Option<usize>) {
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        let mut bounded = true;
        let mut instance = None;
        let mut one_instance = true;
        for h in hits.flatten() {
            bounded &= h.position.is_finite();
            (lo, hi) = (lo.min(h.position), hi.max(h.position));
            one_instance &= *instance.get_or_insert(h.instance) == h.instance;
        }
        (
            bounded.then_some((lo, hi)),
            instance.filter(|_| one_instance),
        )
    }

    /// Shades the block-row of pixel rows `y0 .. y0 + owned_rows`, whose pixels are `pixels`
    /// (those rows, `width` apart), with its band's occluder lists `row` and its worker's
    /// `block_row`. `carried`: the band's last block-row ended on row `y0`, whose hits and
    /// shaded corners are kept (a band's block-rows share their edges). Its spans of `span`
    /// pixels each get the occluders near them.
    #[allow(clippy::too_many_arguments)]
    fn shade_block_row(
        &self,
        camera: &Camera,
        seen: &[u32],
        views: &[OccluderView],
        [step, span]: [usize; 2],
        [y0, owned_rows]: [usize; 2],
        carried: bool,
        pixels: &mut [Vec3],
        row: &mut RowScratch,
        block_row: &mut BlockRowScratch,
    ) -> u64 {
        let (width, height) = (camera.width, camera.height);
        // The row below is its last blocks' far corners.
        let rows = if step > 1 {
            (owned_rows + 1).min(height - y0)
        } else {
            owned_rows
        };
        let BlockRowScratch { hits, tile } = block_row;
        let first = if carried {
            let last = hits.len() - width;
            hits.copy_within(last.., 0);
            hits.truncate(width);
            tile.next_rows(rows);
            1
        } else {
            hits.clear();
            tile.reset(width, rows);
            0
        };
        for y in first..rows {
            for x in 0..width {
                let (d, hit) = self.pixel_hit(camera, seen, [x, y0 + y]);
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
        // Without occluders (or where only the lights are shown) nothing is blocked.
        let shadows = self.shows_shadows(views);
        for x0 in (0..width).step_by(span) {
            let cols = span.min(width - x0);
            // The span's points and, past a block, the column right of it (its far corners).
            let reach = if step > 1 {
                (cols + 1).min(width - x0)
            } else {
                cols
            };
            let (bounds, instance) = Self::bounds_of(
                (0..rows).flat_map(|y| hits[y * width + x0..][..reach].iter().map(|h| &h.1)),
            );
            // Moved out of the band's lists while its pixels read it beside them.
            let mut lights_nearest = std::mem::take(&mut row.lights_nearest);
            self.lights_nearest(bounds, instance, &mut lights_nearest);
            let mut work = PixelWork::new(views, bounds, row);
            if shadows {
                let tolerance = self.settings.shadow_tolerance;
                let owned = [width, owned_rows];
                tile.resolve_columns(x0..x0 + cols, owned, step, tolerance, |i| {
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
                for x in x0..x0 + cols {
                    let i = y * width + x;
                    let px = &mut pixels[i];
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
                    let (fx, fy) = (x, y0 + y);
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
                    *px = self.surface_radiance(
                        hit,
                        n,
                        camera.origin,
                        *d,
                        neighbours,
                        pixel,
                        &lights_nearest,
                        residual,
                    );
                }
            }
            row.lights_nearest = lights_nearest;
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
        let FrameScratch {
            visibility,
            bands,
            workers,
        } = scratch;
        let seen = primary_visibility_into(self.geometry, camera, visibility);
        let views = self.occluder_views();
        let width = camera.width.max(1);
        // Block-rows of `step` rows, spans at least `SPAN` wide, both whole blocks.
        // Nothing to blend: every pixel alone, without the blocks' far corners.
        let step = if self.shows_shadows(&views) {
            self.settings.shadow_step.max(1) as usize
        } else {
            1
        };
        let span = SPAN.div_ceil(step) * step;
        let band_rows = step * (BAND_ROWS / step).max(1);
        bands.resize_with(camera.height.div_ceil(band_rows), Default::default);
        workers.resize_with(rayon::current_num_threads().max(1), Default::default);
        let points = width * (step + 1);
        for worker in workers.iter_mut() {
            let worker = worker.get_mut().unwrap_or_else(|e| e.into_inner());
            worker
                .hits
                .reserve(points.saturating_sub(worker.hits.len()));
            worker.tile.reserve(points);
        }
        let workers = &*workers;
        let shaded: u64 = image
            .pixels
            .par_chunks_mut(width * band_rows)
            .zip(bands.par_iter_mut())
            .enumerate()
            .map(|(b, (pixels, work))| {
                // A worker shades one band at a time (nothing inside a band waits on rayon), so
                // its scratch is never contended; the lock only proves it.
                let worker = rayon::current_thread_index().unwrap_or(0) % workers.len();
                let mut block_row = workers[worker].lock().unwrap_or_else(|e| e.into_inner());
                // This frame's views: what the last frame's lookups were for may differ.
                work.reach_behind.clear();
                work.reach_behind.resize(views.len(), ReachBehind::NONE);
                let rows = pixels.len() / width;
                let mut shaded = 0;
                for r0 in (0..rows).step_by(step) {
                    let owned_rows = step.min(rows - r0);
                    shaded += self.shade_block_row(
                        camera,
                        seen,
                        &views,
                        [step, span],
                        [b * band_rows + r0, owned_rows],
                        step > 1 && r0 > 0,
                        &mut pixels[r0 * width..][..owned_rows * width],
                        work,
                        &mut block_row,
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

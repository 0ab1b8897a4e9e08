//! The occluders' shadows of a tile of pixels, shaded where they change and blended where they
//! are smooth on screen (`fiv.shadow_step`, `fiv.shadow_tolerance`).
//!
//! What the occluders block at a receiver changes slowly along a smooth surface: an occluder's
//! FIV field is smooth away from it (the grid interpolates it trilinearly), and the blocked
//! part of an environment's diffuse light is a soft shadow. A crowd's ground pixels each look up
//! a dozen grids for values their neighbours nearly share. So a tile is cut into blocks
//! `step` pixels on a side. A block's four corners and its middle are shaded, and where the
//! corners see one surface with one normal (within [`NORMAL_COS`]), the block is small beside
//! how near the nearest occluder comes ([`SIZE_PER_GAP`]), and the corners' bilinear blend
//! misses the middle by at most the tolerance times the unshadowed irradiance, the pixels
//! between take the blend. A block that fails is cut in four (its middle is their shared
//! corner, so the test cost nothing) and each quarter is tried the same way, down to single
//! pixels. Where a shadow is sharp on screen (a contact, an object's silhouette, a far penumbra
//! the perspective squeezes) the blend misses or the corners lie on different surfaces, so the
//! pixels there are shaded one by one. Testing the middle rather than how far the corners
//! spread lets a steady gradient, which the blend follows, through.
//!
//! A pixel between agreeing corners is blended only if it sees their surface, with their normal,
//! inside the box of their points (a little grown): a thin object between the corners, or an ear
//! in front of a body, is shaded for itself.
//!
//! Only the occluders' term is blended: the unshadowed (or self-shadowed) irradiance, the lights'
//! shadow maps, the albedo and the background are worked out at every pixel by the renderer.
//! This is adaptive subdivision as image-space renderers have long done it; it is written here
//! because it works on the FIV renderer's own per-pixel terms. The GPU blends by the same rules
//! in one level, without cutting a failing block (`render::gpu::shade_pass`).

use glam::Vec3;

/// How far a pixel's normal, and its block's corners' normals, may turn from the block's first
/// corner's and still share their blend: 2.6°. The blocked irradiance is a dot product with the
/// normal (before the partial-occluder correction), so a turn of δ moves it by at most about δ
/// times the occluders' FIV magnitude: 0.045 of it at this limit.
pub const NORMAL_COS: f32 = 0.999;

/// How far outside the box of its corners' points a pixel's surface point may lie, as a share
/// of the box's diagonal: a plane's pixels lie inside it exactly and a curved surface's bulge a
/// little, while a surface in front of or behind the corners' does not share their shadow.
pub const BOX_SLACK: f32 = 0.25;

/// How wide a block may be, as a share of how near the nearest occluder comes to its corners.
/// An occluder's shadow changes on the scale of its distance, so over a block this much smaller
/// the blend's miss at the middle speaks for the rest of the block; a block wider than its
/// gap can hide a penumbra between its corners and middle. On the accuracy matrix under the
/// overcast sky (160×120) a share of 1 moved the image twice as far from the one shading
/// every pixel as 0.5 did (worst cell 4.6e-4 against 2.6e-4).
pub const SIZE_PER_GAP: f32 = 0.5;

/// No surface at this point (background, a back face, a film pixel outside the tile).
const NO_SURFACE: u32 = u32::MAX;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Not resolved yet.
    Open,
    /// Its shadow worked out for itself (`base` is set).
    Shaded,
    /// Its shadow blended from a block's corners.
    Blended,
}

#[derive(Debug, Clone, Copy)]
struct Point {
    instance: u32,
    normal: Vec3,
    position: Vec3,
    state: State,
    /// The unshadowed (or self-shadowed) irradiance, where the point was shaded.
    base: Vec3,
    /// What the occluders block of it.
    blocked: Vec3,
    /// How near the nearest occluder comes (world units), where the point was shaded.
    clearance: f32,
}

impl Point {
    const EMPTY: Point = Point {
        instance: NO_SURFACE,
        normal: Vec3::ZERO,
        position: Vec3::ZERO,
        state: State::Open,
        base: Vec3::ZERO,
        blocked: Vec3::ZERO,
        clearance: f32::INFINITY,
    };
}

/// A surface a point sees: its instance, facing normal and position.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    pub instance: usize,
    pub normal: Vec3,
    pub position: Vec3,
}

/// One tile's points, row by row: its pixels and, where the film has them, the column right of
/// them and the row below (the far corners of its last blocks). The CPU twin's tile is a band's
/// block-row, the film's width, which it resolves span by span
/// ([`ShadowTile::resolve_columns`]) and then moves down by a block ([`ShadowTile::next_rows`]).
/// A renderer keeps one per worker and fills it again and again, so a steady view allocates
/// nothing.
#[derive(Debug, Default)]
pub struct ShadowTile {
    cols: usize,
    rows: usize,
    points: Vec<Point>,
    shaded: u64,
}

impl ShadowTile {
    /// Starts a tile of `cols × rows` points, every point without a surface until
    /// [`ShadowTile::set_surface`].
    pub fn reset(&mut self, cols: usize, rows: usize) {
        (self.cols, self.rows, self.shaded) = (cols, rows, 0);
        self.points.clear();
        self.points.resize(cols * rows, Point::EMPTY);
    }

    /// Room for `points` points, so that the tiles that follow, up to that size, allocate
    /// nothing.
    pub fn reserve(&mut self, points: usize) {
        self.points
            .reserve(points.saturating_sub(self.points.len()));
    }

    /// Point `i` (row-major) sees `surface`.
    pub fn set_surface(&mut self, i: usize, surface: Surface) {
        let p = &mut self.points[i];
        p.instance = surface.instance as u32;
        (p.normal, p.position) = (surface.normal, surface.position);
    }

    /// Starts the next block-row of a band: `rows` rows whose first is this tile's last (the
    /// far corners of the last block-row's blocks, with what was shaded there kept), the rest
    /// without a surface until [`ShadowTile::set_surface`]. So a band shades each row of
    /// corners once, not once from each side.
    pub fn next_rows(&mut self, rows: usize) {
        let cols = self.cols;
        let last = (self.rows.max(1) - 1) * cols;
        self.points.copy_within(last..last + cols, 0);
        self.points.truncate(cols);
        self.points.resize(cols * rows, Point::EMPTY);
        (self.rows, self.shaded) = (rows, 0);
    }

    /// Resolves the shadow of every point in the first `owned_cols × owned_rows` (the tile's
    /// pixels), shading what [`the module's note`](self) says must be shaded with `shade(i)`,
    /// which returns point `i`'s unshadowed irradiance, what the occluders block of it, and how
    /// near the nearest of them comes (in the units of the points' positions).
    /// `step` 1 shades every pixel (and no other point).
    pub fn resolve(
        &mut self,
        [owned_cols, owned_rows]: [usize; 2],
        step: usize,
        tolerance: f32,
        shade: impl FnMut(usize) -> (Vec3, Vec3, f32),
    ) {
        self.resolve_columns(
            0..owned_cols,
            [owned_cols, owned_rows],
            step,
            tolerance,
            shade,
        );
    }

    /// [`ShadowTile::resolve`] of the blocks whose first column lies in `columns` (a multiple
    /// of `step` from its start): a band resolves its spans one by one, each with the
    /// occluders near it, and a point the spans share (a block's far column) is shaded once.
    pub fn resolve_columns(
        &mut self,
        columns: std::ops::Range<usize>,
        [owned_cols, owned_rows]: [usize; 2],
        step: usize,
        tolerance: f32,
        mut shade: impl FnMut(usize) -> (Vec3, Vec3, f32),
    ) {
        let mut run = Resolve {
            tile: self,
            tolerance,
            shade: &mut shade,
            owned: [owned_cols, owned_rows],
        };
        let columns = columns.start..columns.end.min(owned_cols);
        if step <= 1 {
            for y in 0..owned_rows {
                for x in columns.clone() {
                    run.shade_point(x, y);
                }
            }
            return;
        }
        let (last_x, last_y) = (run.tile.cols - 1, run.tile.rows - 1);
        for y0 in (0..owned_rows).step_by(step) {
            for x0 in columns.clone().step_by(step) {
                let (x1, y1) = ((x0 + step).min(last_x), (y0 + step).min(last_y));
                run.block([x0, y0], [x1, y1]);
            }
        }
    }

    /// Point `i`'s unshadowed irradiance where it was shaded (a blended point's is the
    /// renderer's to work out), and what the occluders block.
    pub fn shadow(&self, i: usize) -> (Option<Vec3>, Vec3) {
        let p = &self.points[i];
        ((p.state == State::Shaded).then_some(p.base), p.blocked)
    }

    /// How many points were shaded (the rest of the tile's pixels were blended).
    pub fn shaded(&self) -> u64 {
        self.shaded
    }
}

/// One [`ShadowTile::resolve`] call.
struct Resolve<'t, 's> {
    tile: &'t mut ShadowTile,
    tolerance: f32,
    shade: &'s mut dyn FnMut(usize) -> (Vec3, Vec3, f32),
    owned: [usize; 2],
}

impl Resolve<'_, '_> {
    fn index(&self, x: usize, y: usize) -> usize {
        y * self.tile.cols + x
    }

    /// Shades point `(x, y)` if it has a surface and is not shaded yet (a blended point a
    /// finer block needs as a corner is shaded for itself).
    fn shade_point(&mut self, x: usize, y: usize) {
        let i = self.index(x, y);
        let p = self.tile.points[i];
        if p.state == State::Shaded {
            return;
        }
        if p.instance == NO_SURFACE {
            self.tile.points[i].state = State::Shaded;
            return;
        }
        let (base, blocked, clearance) = (self.shade)(i);
        let p = &mut self.tile.points[i];
        (p.base, p.blocked, p.clearance) = (base, blocked, clearance);
        p.state = State::Shaded;
        self.tile.shaded += 1;
    }

    /// Resolves the block with corners `[x0, y0]` and `[x1, y1]` (inclusive).
    fn block(&mut self, [x0, y0]: [usize; 2], [x1, y1]: [usize; 2]) {
        for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
            self.shade_point(x, y);
        }
        if x1 - x0 <= 1 && y1 - y0 <= 1 {
            return; // every point is a corner
        }
        let at = |x: usize, y: usize| self.tile.points[self.index(x, y)];
        let corners = [at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1)];
        // The middle is a corner of the quarters if the block is cut, so testing the blend
        // there costs nothing where the test fails.
        let (xm, ym) = ((x0 + x1) / 2, (y0 + y1) / 2);
        let t = |v: usize, a: usize, b: usize| (v - a) as f32 / (b - a).max(1) as f32;
        let (tx, ty) = (t(xm, x0, x1), t(ym, y0, y1));
        let fit = BlockFit::of(&corners).filter(|fit| {
            self.shade_point(xm, ym);
            let mid = self.tile.points[self.index(xm, ym)];
            fit.predicts(&corners, &mid, [tx, ty], self.tolerance)
        });
        if let Some(fit) = fit {
            let [owned_x, owned_y] = self.owned;
            for y in y0..=y1.min(owned_y - 1) {
                for x in x0..=x1.min(owned_x - 1) {
                    let i = self.index(x, y);
                    let p = self.tile.points[i];
                    if p.state != State::Open {
                        continue;
                    }
                    if fit.admits(&p) {
                        let p = &mut self.tile.points[i];
                        p.blocked = fit.blend(&corners, [t(x, x0, x1), t(y, y0, y1)]);
                        p.state = State::Blended;
                    } else {
                        self.shade_point(x, y);
                    }
                }
            }
            return;
        }
        // Cut in two along each side longer than a pixel.
        let halves = |a: usize, b: usize| {
            let m = (a + b) / 2;
            if b - a >= 2 {
                ([(a, m), (m, b)], 2)
            } else {
                ([(a, b), (a, b)], 1)
            }
        };
        let ((xs, nx), (ys, ny)) = (halves(x0, x1), halves(y0, y1));
        for &(ya, yb) in &ys[..ny] {
            for &(xa, xb) in &xs[..nx] {
                self.block([xa, ya], [xb, yb]);
            }
        }
    }
}

/// A block whose four corners agree, and what a point between them must match.
struct BlockFit {
    instance: u32,
    normal: Vec3,
    /// The corners' box, grown by [`BOX_SLACK`].
    lo: Vec3,
    hi: Vec3,
}

impl BlockFit {
    /// The fit of four shaded corners ((x0, y0), (x1, y0), (x0, y1), (x1, y1)), if they see one
    /// surface with one normal.
    fn of(corners: &[Point; 4]) -> Option<BlockFit> {
        let first = corners[0];
        let agree = first.instance != NO_SURFACE
            && corners.iter().all(|c| {
                c.instance == first.instance
                    && c.normal.dot(first.normal) >= NORMAL_COS
                    && c.blocked.is_finite()
                    && c.position.is_finite()
            });
        if !agree {
            return None;
        }
        let fold = |f: fn(Vec3, Vec3) -> Vec3| {
            let mut it = corners.iter().map(|c| c.position);
            let start = it.next().unwrap_or(Vec3::ZERO);
            it.fold(start, f)
        };
        let (lo, hi) = (fold(Vec3::min), fold(Vec3::max));
        let size = (hi - lo).length();
        let clearance = corners
            .iter()
            .fold(f32::INFINITY, |m, c| m.min(c.clearance));
        // A size that is not finite (NaN) fails as well.
        let small = size <= SIZE_PER_GAP * clearance;
        if !small {
            return None;
        }
        let slack = Vec3::splat(BOX_SLACK * size);
        Some(BlockFit {
            instance: first.instance,
            normal: first.normal,
            lo: lo - slack,
            hi: hi + slack,
        })
    }

    /// Whether the corners' blend at `t` misses the shaded point `mid` there by at most
    /// `tolerance` times the dimmest unshadowed irradiance of the five, in every channel.
    fn predicts(&self, corners: &[Point; 4], mid: &Point, t: [f32; 2], tolerance: f32) -> bool {
        let dimmest = corners.iter().fold(mid.base, |m, c| m.min(c.base));
        let miss = (self.blend(corners, t) - mid.blocked).abs();
        self.admits(mid) && mid.blocked.is_finite() && miss.cmple(dimmest * tolerance).all()
    }

    /// Whether a point between the corners shares their blend.
    fn admits(&self, p: &Point) -> bool {
        p.instance == self.instance
            && p.normal.dot(self.normal) >= NORMAL_COS
            && p.position.cmpge(self.lo).all()
            && p.position.cmple(self.hi).all()
    }

    /// The corners' blocked irradiance blended at `[tx, ty]` across the block.
    fn blend(&self, corners: &[Point; 4], [tx, ty]: [f32; 2]) -> Vec3 {
        let top = corners[0].blocked.lerp(corners[1].blocked, tx);
        let bottom = corners[2].blocked.lerp(corners[3].blocked, tx);
        top.lerp(bottom, ty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tile of `cols × rows` points on one plane (instance 0, normal +Y, the point's pixel
    /// coordinates as its position), resolved with the blocked irradiance `field(x, y)` under a
    /// base of 1: what each owned point ends with, and which points were shaded.
    fn resolve(
        [cols, rows]: [usize; 2],
        owned: [usize; 2],
        step: usize,
        surface: impl Fn(usize, usize) -> Surface,
        field: impl Fn(usize, usize) -> f32,
    ) -> (Vec<f32>, Vec<bool>, ShadowTile) {
        resolve_near([cols, rows], owned, step, surface, field, f32::INFINITY)
    }

    /// [`resolve`] with every occluder `clearance` away from every point.
    fn resolve_near(
        [cols, rows]: [usize; 2],
        owned: [usize; 2],
        step: usize,
        surface: impl Fn(usize, usize) -> Surface,
        field: impl Fn(usize, usize) -> f32,
        clearance: f32,
    ) -> (Vec<f32>, Vec<bool>, ShadowTile) {
        let mut tile = ShadowTile::default();
        tile.reset(cols, rows);
        for i in 0..cols * rows {
            tile.set_surface(i, surface(i % cols, i / cols));
        }
        let mut shaded = vec![false; cols * rows];
        tile.resolve(owned, step, 0.01, |i| {
            assert!(!shaded[i], "point {i} shaded twice");
            shaded[i] = true;
            (Vec3::ONE, Vec3::splat(field(i % cols, i / cols)), clearance)
        });
        let mut out = Vec::new();
        for y in 0..owned[1] {
            for x in 0..owned[0] {
                let (base, blocked) = tile.shadow(y * cols + x);
                assert_eq!(base.is_some(), shaded[y * cols + x]);
                out.push(blocked.x);
            }
        }
        (out, shaded, tile)
    }

    fn plane(x: usize, y: usize) -> Surface {
        Surface {
            instance: 0,
            normal: Vec3::Y,
            position: Vec3::new(x as f32, 0.0, y as f32),
        }
    }

    #[test]
    fn step_one_shades_every_pixel_and_nothing_else() {
        let (out, shaded, tile) = resolve([7, 3], [7, 3], 1, plane, |x, y| (x * y) as f32);
        assert!(shaded.iter().all(|&s| s));
        assert_eq!(tile.shaded(), 21);
        for (i, v) in out.iter().enumerate() {
            assert_eq!(*v, ((i % 7) * (i / 7)) as f32);
        }
    }

    /// A steady gradient is what the blend follows: only the blocks' corners and middles are
    /// shaded, and every pixel gets the field to rounding.
    #[test]
    fn a_linear_shadow_is_blended_from_the_corners_and_middles() {
        let field = |x: usize, y: usize| 0.1 + 0.01 * x as f32 + 0.02 * y as f32;
        let (out, _, tile) = resolve([33, 5], [32, 4], 4, plane, field);
        // 9 × 2 corners and 8 middles.
        assert_eq!(tile.shaded(), 26);
        for (i, v) in out.iter().enumerate() {
            let want = field(i % 32, i / 32);
            assert!((v - want).abs() < 1e-6, "pixel {i}: {v} against {want}");
        }
    }

    /// A band resolves its block-rows span by span and carries each block-row's last row to
    /// the next: every point is shaded at most once, and the band ends as one tile of all its
    /// rows does (a linear field, so the blends are exact either way).
    #[test]
    fn a_band_shades_its_shared_rows_and_columns_once() {
        let field = |x: usize, y: usize| 0.1 + 0.01 * x as f32 + 0.02 * y as f32;
        let (whole, _, tile) = resolve([33, 9], [32, 8], 4, plane, field);
        // 9 × 3 corners and 16 middles.
        assert_eq!(tile.shaded(), 43);
        let mut band = ShadowTile::default();
        let mut shaded = vec![false; 33 * 9];
        let (mut out, mut calls) = (Vec::new(), 0);
        for r0 in [0, 4] {
            if r0 == 0 {
                band.reset(33, 5);
            } else {
                band.next_rows(5);
            }
            for i in 33 * usize::from(r0 > 0)..33 * 5 {
                band.set_surface(i, plane(i % 33, r0 + i / 33));
            }
            // Two spans, the first one block wide.
            for columns in [0..4, 4..32] {
                band.resolve_columns(columns, [33, 4], 4, 0.01, |i| {
                    let (x, y) = (i % 33, r0 + i / 33);
                    assert!(!shaded[y * 33 + x], "({x}, {y}) shaded twice");
                    shaded[y * 33 + x] = true;
                    (Vec3::ONE, Vec3::splat(field(x, y)), f32::INFINITY)
                });
            }
            calls += band.shaded();
            for y in 0..4 {
                out.extend((0..32).map(|x| band.shadow(y * 33 + x).1.x));
            }
        }
        // The shared column of corners is shaded by the first span; the second block-row
        // starts with the first's last row of corners.
        assert_eq!(calls, 43);
        for (i, (a, b)) in out.iter().zip(&whole).enumerate() {
            assert!((a - b).abs() < 1e-6, "pixel {i}: {a} against {b}");
        }
    }

    /// Near an occluder the blend is not trusted however well it meets the middle: a block
    /// wider than half the gap is cut down to pixels.
    #[test]
    fn a_block_wide_beside_its_gap_is_cut() {
        let field = |x: usize, y: usize| 0.1 + 0.01 * x as f32 + 0.02 * y as f32;
        // A 4-pixel block's corners span a box 4√2 ≈ 5.7 wide (the positions are pixels).
        let far = resolve_near([33, 5], [32, 4], 4, plane, field, 11.4).2;
        assert_eq!(far.shaded(), 26);
        // At a gap of 11 the blocks are cut once and the 2-pixel ones (2.8 wide) pass: their
        // corners (17 × 3) and middles (16 × 2) are shaded.
        let nearer = resolve_near([33, 5], [32, 4], 4, plane, field, 11.0).2;
        assert_eq!(nearer.shaded(), 17 * 3 + 16 * 2);
        // At a gap of 2 nothing is blended.
        let (out, shaded, near) = resolve_near([33, 5], [32, 4], 4, plane, field, 2.0);
        assert_eq!(near.shaded(), 33 * 5);
        assert!(shaded.iter().all(|&s| s));
        for (i, v) in out.iter().enumerate() {
            assert_eq!(*v, field(i % 32, i / 32), "pixel {i}");
        }
    }

    /// A shadow's edge between pixels: the blocks it crosses are cut down to pixels, so every
    /// pixel is exact, and the blocks away from it are still blended.
    #[test]
    fn a_sharp_edge_is_shaded_where_it_is() {
        let field = |x: usize, _: usize| if x < 13 { 0.0 } else { 0.5 };
        let (out, shaded, tile) = resolve([33, 9], [32, 8], 8, plane, field);
        for (i, v) in out.iter().enumerate() {
            assert_eq!(*v, field(i % 32, 0), "pixel {i}");
        }
        let blended = shaded.iter().filter(|&&s| !s).count();
        assert!(tile.shaded() < 33 * 9 / 2, "{} shaded", tile.shaded());
        assert!(blended > 150, "{blended} blended");
    }

    /// Agreeing corners do not pass their blend to a pixel of another surface, of a turned
    /// normal, or of a point in front of theirs: each of those is shaded for itself.
    #[test]
    fn a_pixel_unlike_its_corners_is_shaded_for_itself() {
        let odd = |x: usize, y: usize| (x, y) == (2, 1) || (x, y) == (5, 2) || (x, y) == (6, 3);
        let surface = |x: usize, y: usize| {
            let mut s = plane(x, y);
            match (x, y) {
                (2, 1) => s.instance = 1,
                (5, 2) => s.normal = Vec3::new(0.1, 1.0, 0.0).normalize(),
                (6, 3) => s.position.y = 5.0,
                _ => {}
            }
            s
        };
        let field = |x: usize, y: usize| if odd(x, y) { 0.7 } else { 0.2 };
        let (out, shaded, _) = resolve([9, 5], [8, 4], 4, surface, field);
        for y in 0..4 {
            for x in 0..8 {
                let i = y * 8 + x;
                assert_eq!(out[i], field(x, y), "pixel ({x}, {y})");
                if odd(x, y) {
                    assert!(shaded[y * 9 + x], "({x}, {y}) was blended");
                }
            }
        }
    }

    /// A block whose corners see two surfaces is cut until each part sees one, and the
    /// background (no surface) is never shaded.
    #[test]
    fn corners_on_different_surfaces_cut_the_block() {
        let mut tile = ShadowTile::default();
        tile.reset(9, 9);
        // The left five columns are a plane; the rest is background.
        for i in 0..81 {
            if i % 9 < 5 {
                tile.set_surface(i, plane(i % 9, i / 9));
            }
        }
        let mut calls = Vec::new();
        tile.resolve([8, 8], 8, 0.01, |i| {
            calls.push(i);
            (Vec3::ONE, Vec3::splat(0.25), f32::INFINITY)
        });
        assert!(
            calls.iter().all(|i| i % 9 < 5),
            "background shaded: {calls:?}"
        );
        for y in 0..8 {
            for x in 0..5 {
                assert_eq!(tile.shadow(y * 9 + x).1, Vec3::splat(0.25), "({x}, {y})");
            }
        }
        // Fewer than the plane's 45 points.
        assert!(calls.len() < 40, "{} shaded", calls.len());
    }
}

//! Separable Gaussian blur with box-integrated (erf) weights, so sub-pixel σ (σ = 0.25 px at
//! Reinhard's first scale) is still a proper low-pass, with clamp-to-edge borders; and the tile
//! bookkeeping that lets the selective operator blur only where its mask needs it.

/// Box-integrated Gaussian weights for offsets `−r..=r`, normalised to sum 1.
pub fn kernel(sigma: f32) -> Vec<f32> {
    let sigma = sigma.max(1e-3) as f64;
    let radius = (4.0 * sigma).ceil().max(1.0) as i64;
    let s = sigma * std::f64::consts::SQRT_2;
    let mut w: Vec<f64> = (-radius..=radius)
        .map(|k| 0.5 * (libm::erf((k as f64 + 0.5) / s) - libm::erf((k as f64 - 0.5) / s)))
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter_mut().for_each(|x| *x /= sum);
    w.into_iter().map(|x| x as f32).collect()
}

/// A single-channel image.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    pub width: usize,
    pub height: usize,
    pub data: Vec<f32>,
}

impl Plane {
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }
}

/// Which 16×16 tiles to compute; `None` means all of them.
pub const TILE: usize = 16;

#[derive(Debug, Clone, PartialEq)]
pub struct Tiles {
    pub across: usize,
    pub down: usize,
    pub on: Vec<bool>,
}

impl Tiles {
    pub fn all(width: usize, height: usize) -> Tiles {
        let (across, down) = (width.div_ceil(TILE), height.div_ceil(TILE));
        Tiles {
            across,
            down,
            on: vec![true; across * down],
        }
    }

    /// The pixel columns `x0..x1` of each run of consecutive tiles that are on in the row of
    /// tiles holding pixel row `y`, of an image `width` wide: what a pass over the tiles walks,
    /// a contiguous slice at a time.
    pub fn runs(&self, y: usize, width: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let band = &self.on[(y / TILE) * self.across..][..self.across];
        let mut tx = 0;
        std::iter::from_fn(move || {
            while tx < band.len() && !band[tx] {
                tx += 1;
            }
            if tx == band.len() {
                return None;
            }
            let first = tx;
            while tx < band.len() && band[tx] {
                tx += 1;
            }
            Some((first * TILE, (tx * TILE).min(width)))
        })
    }

    /// Whether the tile holding pixel `(x, y)` is on.
    pub fn covers(&self, x: usize, y: usize) -> bool {
        self.on[(y / TILE) * self.across + x / TILE]
    }

    pub fn count(&self) -> usize {
        self.on.iter().filter(|&&b| b).count()
    }

    /// These tiles grown by `rows` tiles up and down.
    /// These tiles and every tile within `n` tiles of one (a square neighbourhood).
    pub fn grown(&self, n: usize) -> Tiles {
        let mut on = vec![false; self.on.len()];
        for ty in 0..self.down {
            for tx in 0..self.across {
                if self.on[ty * self.across + tx] {
                    for y in ty.saturating_sub(n)..(ty + n + 1).min(self.down) {
                        for x in tx.saturating_sub(n)..(tx + n + 1).min(self.across) {
                            on[y * self.across + x] = true;
                        }
                    }
                }
            }
        }
        Tiles { on, ..*self }
    }

    fn grown_vertically(&self, rows: usize) -> Tiles {
        let mut on = vec![false; self.on.len()];
        for ty in 0..self.down {
            for tx in 0..self.across {
                if self.on[ty * self.across + tx] {
                    for y in ty.saturating_sub(rows)..(ty + rows + 1).min(self.down) {
                        on[y * self.across + tx] = true;
                    }
                }
            }
        }
        Tiles { on, ..*self }
    }
}

/// Gaussian blur of `src`, computed only on the pixels of `tiles` (elsewhere 0). The horizontal
/// pass runs on the tiles grown by the kernel radius, so the vertical pass has what it reads.
pub fn blur(src: &Plane, sigma: f32, tiles: &Tiles) -> Plane {
    blur_with(src, sigma, tiles, &mut Vec::new(), Vec::new())
}

/// [`blur`] with the horizontal pass in `scratch`, which a caller blurring many scales keeps
/// between calls (no allocation and no zeroing per scale: the vertical pass reads only rows the
/// horizontal pass has just written), into `out`: a plane the caller is done with, or empty.
/// Off `tiles` the result keeps what `out` held there (0 where it was empty): a caller that
/// reads only `tiles` pays no allocation and no zeroing of a full plane per scale.
pub fn blur_with(
    src: &Plane,
    sigma: f32,
    tiles: &Tiles,
    scratch: &mut Vec<f32>,
    mut out: Vec<f32>,
) -> Plane {
    use rayon::prelude::*;
    let (w, h) = (src.width, src.height);
    let k = kernel(sigma);
    let r = (k.len() / 2) as i64;
    let needed = tiles.grown_vertically((r as usize).div_ceil(TILE));
    // A run of tiles at a time, a kernel tap at a time across it: every pixel sums its taps in
    // the kernel's order, as a loop per pixel would (the same sums, bit for bit), but the taps'
    // loops run over contiguous pixels without a clamp each, which the compiler vectorizes.
    let pass = |input: &[f32], out: &mut [f32], along_x: bool, region: &Tiles| {
        out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
            for (x0, x1) in region.runs(y, w) {
                let acc = &mut row[x0..x1];
                acc.fill(0.0);
                for (j, &wk) in k.iter().enumerate() {
                    let o = j as i64 - r;
                    if along_x {
                        tap_along_row(acc, &input[y * w..][..w], x0, o, wk);
                    } else {
                        let from = (y as i64 + o).clamp(0, h as i64 - 1) as usize;
                        for (a, &v) in acc.iter_mut().zip(&input[from * w + x0..from * w + x1]) {
                            *a += wk * v;
                        }
                    }
                }
            }
        });
    };
    scratch.resize(w * h, 0.0);
    pass(&src.data, scratch, true, &needed);
    out.resize(w * h, 0.0);
    pass(scratch, &mut out, false, tiles);
    Plane {
        width: w,
        height: h,
        data: out,
    }
}

/// Adds `wk` times the pixels `o` to the right of `x0, x0 + 1, …` in `line` (clamped to its
/// ends) to `acc`: the pixels whose tap falls inside the line in one run, those past either end
/// with the end's value.
fn tap_along_row(acc: &mut [f32], line: &[f32], x0: usize, o: i64, wk: f32) {
    let w = line.len() as i64;
    let n = acc.len() as i64;
    // Pixels x0 + i with 0 ≤ x0 + i + o < w.
    let start = (-(x0 as i64) - o).clamp(0, n);
    let end = (w - x0 as i64 - o).clamp(start, n);
    let (before, rest) = acc.split_at_mut(start as usize);
    let (inside, after) = rest.split_at_mut((end - start) as usize);
    for a in before {
        *a += wk * line[0];
    }
    if !inside.is_empty() {
        let from = (x0 as i64 + start + o) as usize;
        let taps = &line[from..from + inside.len()];
        for (a, &v) in inside.iter_mut().zip(taps) {
            *a += wk * v;
        }
    }
    for a in after {
        *a += wk * line[line.len() - 1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_are_normalised_and_have_the_right_spread() {
        // Sub-pixel σ: the centre pixel holds the Gaussian's mass over [−½, ½].
        let k = kernel(0.25);
        assert!(
            (k[k.len() / 2] - libm::erff(0.5 / (0.25 * std::f32::consts::SQRT_2))).abs() < 1e-5
        );
        for sigma in [1.0f32, 2.5, 6.7] {
            let k = kernel(sigma);
            let r = (k.len() / 2) as f32;
            assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            let var: f32 = k
                .iter()
                .enumerate()
                .map(|(i, w)| w * (i as f32 - r).powi(2))
                .sum();
            // A box-integrated Gaussian has variance about σ² + 1/12 once σ is a pixel or more.
            assert!(
                (var - (sigma * sigma + 1.0 / 12.0)).abs() < 0.02 * (sigma * sigma + 0.1),
                "σ={sigma}: {var}"
            );
        }
    }

    /// The blur as a loop per pixel over its taps, clamped at the borders: what the tap-major
    /// passes must equal bit for bit.
    fn blur_per_pixel(src: &Plane, sigma: f32) -> Plane {
        let (w, h) = (src.width as i64, src.height as i64);
        let k = kernel(sigma);
        let r = (k.len() / 2) as i64;
        let pass = |input: &[f32], along_x: bool| -> Vec<f32> {
            let mut out = vec![0.0; input.len()];
            for y in 0..h {
                for x in 0..w {
                    let mut acc = 0.0f32;
                    for (j, &wk) in k.iter().enumerate() {
                        let o = j as i64 - r;
                        let (sx, sy) = if along_x {
                            ((x + o).clamp(0, w - 1), y)
                        } else {
                            (x, (y + o).clamp(0, h - 1))
                        };
                        acc += wk * input[(sy * w + sx) as usize];
                    }
                    out[(y * w + x) as usize] = acc;
                }
            }
            out
        };
        let data = pass(&pass(&src.data, true), false);
        Plane {
            width: src.width,
            height: src.height,
            data,
        }
    }

    /// Films narrower and shorter than the kernel, a tile's width and more, with tiles off
    /// between runs of tiles on: every pixel of an on tile is the per-pixel loop's, to the bit.
    #[test]
    fn the_tap_major_passes_are_the_per_pixel_sums() {
        for (w, h, sigma) in [
            (1, 1, 2.0),
            (3, 40, 6.7),
            (17, 5, 0.25),
            (70, 50, 3.0),
            (33, 47, 9.5),
        ] {
            let src = Plane {
                width: w,
                height: h,
                data: (0..w * h)
                    .map(|i| ((i * 7919) % 1009) as f32 / 97.0)
                    .collect(),
            };
            let reference = blur_per_pixel(&src, sigma);
            let mut some = Tiles::all(w, h);
            some.on
                .iter_mut()
                .enumerate()
                .for_each(|(i, b)| *b = i % 4 != 1);
            for tiles in [Tiles::all(w, h), some] {
                let blurred = blur(&src, sigma, &tiles);
                for y in 0..h {
                    for x in 0..w {
                        if tiles.covers(x, y) {
                            assert_eq!(
                                blurred.at(x, y).to_bits(),
                                reference.at(x, y).to_bits(),
                                "{w}×{h}, σ {sigma}: pixel ({x}, {y})"
                            );
                        }
                    }
                }
            }
        }
    }

    /// Runs of tiles that are on, the last one cut at the image's edge; none in a row of tiles
    /// that are all off.
    #[test]
    fn runs_are_the_columns_of_consecutive_tiles_on() {
        let (w, h) = (4 * TILE + 2, 2 * TILE);
        let mut tiles = Tiles::all(w, h);
        assert_eq!(tiles.across, 5);
        tiles.on = vec![
            true, false, true, true, true, // the first row of tiles
            false, false, false, false, false, // the second
        ];
        let first: Vec<_> = tiles.runs(TILE - 1, w).collect();
        assert_eq!(first, [(0, TILE), (2 * TILE, w)]);
        assert_eq!(tiles.runs(TILE, w).count(), 0);
    }

    #[test]
    fn tiled_blur_equals_full_blur_on_its_tiles() {
        let (w, h) = (70, 50);
        let src = Plane {
            width: w,
            height: h,
            data: (0..w * h).map(|i| ((i * 37) % 101) as f32).collect(),
        };
        let full = blur(&src, 3.0, &Tiles::all(w, h));
        let mut some = Tiles::all(w, h);
        some.on
            .iter_mut()
            .enumerate()
            .for_each(|(i, b)| *b = i % 3 == 0);
        let part = blur(&src, 3.0, &some);
        for y in 0..h {
            for x in 0..w {
                if some.on[(y / TILE) * some.across + x / TILE] {
                    assert_eq!(part.at(x, y), full.at(x, y));
                }
            }
        }
    }
}

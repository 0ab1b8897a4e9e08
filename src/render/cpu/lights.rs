//! The CPU twin of the GPU's shadow-map pass: each texel of a light's map holds the distance
//! from the map's near plane to the first shadow caster along the light and that caster's
//! instance, sampled at the texel centre, which is where the GPU's rasterizer samples the same
//! triangles; where that instance does not shadow itself, the nearest other caster (the GPU's
//! second pass).
//!
//! Rasterized as the GPU does, not ray-cast: the map is orthographic, so a triangle's depth is
//! linear across it, and each caster triangle fills the texel centres it covers. Ray casting a
//! texel at a time cost 107 ms a frame for the bunny's 1024² map (a still scene pays it once,
//! an animated one every frame: `cargo bench --bench animation`).

use rayon::prelude::*;

use crate::raycast::RayScene;
use crate::shading::light_shadow::{ShadowFrame, ShadowMap, EMPTY_DEPTH, NO_OWNER};

/// Rows of the map one task fills.
const BAND_ROWS: usize = 32;

/// A caster triangle in the map: texel coordinates and depth of its corners, its instance.
#[derive(Clone, Copy)]
struct Projected {
    corners: [(f32, f32, f32); 3],
    owner: u32,
    /// Texel index bounds it may cover (inclusive).
    i: (usize, usize),
    j: (usize, usize),
}

/// The nearest caster at a texel, and the nearest of another instance than that one.
#[derive(Clone, Copy)]
struct Texel {
    depth: f32,
    owner: u32,
    other: f32,
}

impl Texel {
    const EMPTY: Texel = Texel {
        depth: EMPTY_DEPTH,
        owner: NO_OWNER,
        other: EMPTY_DEPTH,
    };

    /// Takes a fragment of instance `owner` at `depth`.
    fn add(&mut self, depth: f32, owner: u32) {
        if owner == self.owner {
            self.depth = self.depth.min(depth);
        } else if depth < self.depth {
            // The old nearest is of another instance than the new one, and no farther than
            // any other of its own: it is the new second.
            if self.owner != NO_OWNER {
                self.other = self.depth;
            }
            (self.depth, self.owner) = (depth, owner);
        } else {
            self.other = self.other.min(depth);
        }
    }
}

/// `frame`'s shadow map over the casters of `geometry`.
pub fn shadow_map(geometry: &RayScene, frame: &ShadowFrame) -> ShadowMap {
    let n = frame.size as usize;
    let casts: Vec<bool> = (geometry.instances.iter())
        .map(crate::raycast::Instance::casts_light_shadows)
        .collect();
    let last = n as f32 - 1.0;
    let projected: Vec<Projected> = (geometry.primitives().par_iter().enumerate())
        .filter_map(|(id, t)| {
            let owner = geometry.primitive_instance(id);
            if !casts[owner] {
                return None;
            }
            let corners = [t.v0, t.v1, t.v2].map(|p| {
                let (xy, depth) = frame.project(p.into());
                (xy.x, xy.y, depth)
            });
            // Texel (i, j)'s centre is at (i + ½, j + ½).
            let (lo_x, hi_x, lo_y, hi_y) = corners.iter().fold(
                (
                    f32::INFINITY,
                    f32::NEG_INFINITY,
                    f32::INFINITY,
                    f32::NEG_INFINITY,
                ),
                |(a, b, c, d), &(x, y, _)| (a.min(x), b.max(x), c.min(y), d.max(y)),
            );
            let (i0, i1) = ((lo_x - 0.5).ceil().max(0.0), (hi_x - 0.5).floor().min(last));
            let (j0, j1) = ((lo_y - 0.5).ceil().max(0.0), (hi_y - 0.5).floor().min(last));
            // NaN corners fail these comparisons too.
            (i0 <= i1 && j0 <= j1).then_some(Projected {
                corners,
                owner: owner as u32,
                i: (i0 as usize, i1 as usize),
                j: (j0 as usize, j1 as usize),
            })
        })
        .collect();
    let bands = n.div_ceil(BAND_ROWS);
    let mut binned: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (k, p) in projected.iter().enumerate() {
        for band in binned
            .iter_mut()
            .take(p.j.1 / BAND_ROWS + 1)
            .skip(p.j.0 / BAND_ROWS)
        {
            band.push(k as u32);
        }
    }
    let mut texels = vec![Texel::EMPTY; n * n];
    texels
        .par_chunks_mut(BAND_ROWS * n)
        .zip(&binned)
        .enumerate()
        .for_each(|(b, (rows, list))| {
            let first_row = b * BAND_ROWS;
            let last_row = first_row + rows.len() / n - 1;
            for &k in list {
                fill(&projected[k as usize], (first_row, last_row), n, rows);
            }
        });
    let skips_itself = |o: u32| o != NO_OWNER && !geometry.instances[o as usize].self_shadows;
    let past_owner = texels.iter().any(|t| skips_itself(t.owner)).then(|| {
        (texels.iter())
            .map(|t| {
                if skips_itself(t.owner) {
                    t.other
                } else {
                    t.depth
                }
            })
            .collect()
    });
    let depth = texels.iter().map(|t| t.depth).collect();
    let owner = texels.iter().map(|t| t.owner).collect();
    ShadowMap::new(*frame, depth, owner, past_owner)
}

/// Fills the texel centres of rows `rows.0 ..= rows.1` (held in `band`, `n` a row) that `p`
/// covers, edges included (a centre on an edge two triangles share takes the nearer).
fn fill(p: &Projected, rows: (usize, usize), n: usize, band: &mut [Texel]) {
    let [(x0, y0, d0), (x1, y1, d1), (x2, y2, d2)] = p.corners;
    let area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if area == 0.0 || !area.is_finite() {
        return; // edge-on to the light: it covers no area of the map
    }
    let inv = 1.0 / area;
    for j in p.j.0.max(rows.0)..=p.j.1.min(rows.1) {
        let y = j as f32 + 0.5;
        let row = &mut band[(j - rows.0) * n..(j - rows.0 + 1) * n];
        for (i, texel) in row.iter_mut().enumerate().take(p.i.1 + 1).skip(p.i.0) {
            let x = i as f32 + 0.5;
            // Barycentric weights from the edge functions, each the share of the area
            // opposite its corner.
            let w0 = ((x1 - x) * (y2 - y) - (x2 - x) * (y1 - y)) * inv;
            let w1 = ((x2 - x) * (y0 - y) - (x0 - x) * (y2 - y)) * inv;
            let w2 = 1.0 - w0 - w1;
            if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                texel.add(w0 * d0 + w1 * d1 + w2 * d2, p.owner);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nearest fragment wins; the second is the nearest of another instance.
    #[test]
    fn a_texel_keeps_the_nearest_and_the_nearest_other() {
        let mut t = Texel::EMPTY;
        t.add(5.0, 1);
        assert_eq!((t.depth, t.owner, t.other), (5.0, 1, EMPTY_DEPTH));
        t.add(4.0, 1);
        assert_eq!((t.depth, t.owner, t.other), (4.0, 1, EMPTY_DEPTH));
        t.add(6.0, 2);
        assert_eq!((t.depth, t.owner, t.other), (4.0, 1, 6.0));
        t.add(3.0, 2);
        assert_eq!((t.depth, t.owner, t.other), (3.0, 2, 4.0));
        t.add(3.5, 3);
        assert_eq!((t.depth, t.owner, t.other), (3.0, 2, 3.5));
    }
}

//! Any-hit visibility of one point in a fixed set of directions at once: the bakers ask, for every
//! grid sample and every vertex, which of the environment's lit texel directions the occluder
//! blocks. Those rays share their origin, so they are traced together as one *bundle* down an
//! `obvhs` BVH2: at each node the bundle is filtered to the rays that enter the child's box (a
//! stream compaction, eight rays at a time with AVX2 where the CPU has it), each node is fetched
//! once per bundle instead of once per ray, and a triangle is set up once — its three edge planes
//! through the shared origin — after which a ray costs three dot products.
//!
//! Written by hand because `obvhs` (like the other Rust BVH crates) traverses one ray at a time;
//! the BVH itself is `obvhs`'s. The result equals per-ray any-hit casting from `origin + ε·d`
//! except for rays that graze a triangle edge, where the two tests' rounding may differ (a test
//! bounds how often); the SIMD and scalar kernels give identical results (a test).

mod kernels;

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use kernels::{Kernel, RayStack, Scalar};

/// The directions a bundle may hold (structure of arrays, as the SIMD kernels read them), with
/// their inverses for the box tests, grouped into tiles of nearby directions so that those inside
/// a cone are found without testing every one. Built once per bake.
pub struct Directions {
    d: [Vec<f32>; 3],
    inverse: [Vec<f32>; 3],
    tiles: Vec<Tile>,
}

/// Directions `range` of a [`Directions`], all within the cone (`axis`, half-angle with cosine
/// `cos` and sine `sin`).
struct Tile {
    axis: Vec3,
    cos: f32,
    sin: f32,
    range: std::ops::Range<usize>,
}

/// Tiles per cube face edge: 8 × 8 cells a face.
const TILES: u32 = 8;

fn tile_key(d: Vec3) -> u32 {
    let a = d.abs();
    let (axis, u, v) = if a.x >= a.y && a.x >= a.z {
        (0, d.y / a.x, d.z / a.x)
    } else if a.y >= a.z {
        (1, d.x / a.y, d.z / a.y)
    } else {
        (2, d.x / a.z, d.y / a.z)
    };
    let face = axis as u32 * 2 + (d[axis] < 0.0) as u32;
    let cell = |c: f32| (((c + 1.0) * 0.5 * TILES as f32) as u32).min(TILES - 1);
    (face * TILES + cell(u)) * TILES + cell(v)
}

impl Directions {
    /// The directions of `dirs` (unit vectors) in tile order, and for each the index it had in
    /// `dirs`.
    pub fn new(dirs: &[Vec3]) -> (Directions, Vec<usize>) {
        let mut order: Vec<usize> = (0..dirs.len()).collect();
        order.sort_by_key(|&k| tile_key(dirs[k]));
        let sorted: Vec<Vec3> = order.iter().map(|&k| dirs[k]).collect();
        // A zero component would make 0·∞ = NaN in the slab test; a tiny one gives a huge,
        // correct-signed inverse instead.
        let inverse_of = |c: f32| {
            1.0 / if c.abs() < 1e-20 {
                1e-20f32.copysign(c)
            } else {
                c
            }
        };
        let component = |f: &dyn Fn(Vec3) -> f32| sorted.iter().map(|&d| f(d)).collect();
        let d = [
            component(&|d| d.x),
            component(&|d| d.y),
            component(&|d| d.z),
        ];
        let inverse = [
            component(&|d| inverse_of(d.x)),
            component(&|d| inverse_of(d.y)),
            component(&|d| inverse_of(d.z)),
        ];
        let mut tiles = Vec::new();
        let mut start = 0;
        while start < sorted.len() {
            let key = tile_key(sorted[start]);
            let end = start
                + sorted[start..]
                    .iter()
                    .take_while(|&&d| tile_key(d) == key)
                    .count();
            let members = &sorted[start..end];
            let axis = members.iter().sum::<Vec3>().normalize_or(members[0]);
            let cos = members
                .iter()
                .map(|d| d.dot(axis))
                .fold(1.0f32, f32::min)
                .clamp(-1.0, 1.0);
            tiles.push(Tile {
                axis,
                cos,
                sin: (1.0 - cos * cos).max(0.0).sqrt(),
                range: start..end,
            });
            start = end;
        }
        let directions = Directions { d, inverse, tiles };
        (directions, order)
    }

    pub fn len(&self) -> usize {
        self.d[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn get(&self, k: usize) -> Vec3 {
        Vec3::new(self.d[0][k], self.d[1][k], self.d[2][k])
    }

    /// Appends to `out` the indices of the directions `d` with `d·axis ≥ cos_alpha` (`axis` unit
    /// length, `cos_alpha ≥ 0`).
    pub fn in_cone(&self, axis: Vec3, cos_alpha: f32, out: &mut Vec<u32>) {
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        for tile in &self.tiles {
            // The tile's cone meets the query's when the angle between their axes is at most the
            // sum of their half-angles: cos(angle) ≥ cos(α + β) (α + β < π here, as α ≤ π/2 and
            // a tile is far smaller than a hemisphere).
            let cos_sum = cos_alpha * tile.cos - sin_alpha * tile.sin;
            if tile.axis.dot(axis) < cos_sum - 1e-6 {
                continue;
            }
            out.extend(
                tile.range
                    .clone()
                    .filter(|&k| self.get(k).dot(axis) >= cos_alpha)
                    .map(|k| k as u32),
            );
        }
    }
}

/// A triangle's edge planes through the bundle's origin, signed so that a direction inside the
/// triangle's cone has three non-negative dot products with them.
#[derive(Debug, Clone, Copy)]
struct EdgePlanes {
    n: [[f32; 3]; 3],
    /// |a·(b×c)|: the hit distance along a unit `d` is `det / (d·n0 + d·n1 + d·n2)`.
    det: f32,
}

impl EdgePlanes {
    fn new(tri: [Vec3A; 3], origin: Vec3A) -> Option<EdgePlanes> {
        let (a, b, c) = (tri[0] - origin, tri[1] - origin, tri[2] - origin);
        let (n0, n1, n2) = (b.cross(c), c.cross(a), a.cross(b));
        let det = a.dot(n0);
        // The triangle's plane passes through the origin: seen edge-on, it blocks nothing.
        (det != 0.0).then(|| {
            let s = det.signum();
            EdgePlanes {
                n: [(n0 * s).into(), (n1 * s).into(), (n2 * s).into()],
                det: det.abs(),
            }
        })
    }
}

/// Per-thread working memory of [`BundleTracer::trace`], reused across bundles.
#[derive(Default)]
pub struct Scratch {
    rays: RayStack,
    /// Pending nodes: (node, its rays' range in `rays`).
    frames: Vec<(u32, u32, u32)>,
    planes: Vec<EdgePlanes>,
    /// Per direction: non-zero once blocked.
    hit: Vec<u32>,
}

/// The occluder's triangles in a BVH2, in leaf order.
pub struct BundleTracer {
    nodes: Vec<Bvh2Node>,
    triangles: Vec<[Vec3A; 3]>,
    simd: bool,
}

impl BundleTracer {
    pub fn new(triangles: &[Triangle]) -> BundleTracer {
        let simd = kernels::simd_available();
        if triangles.is_empty() {
            return BundleTracer {
                nodes: Vec::new(),
                triangles: Vec::new(),
                simd,
            };
        }
        // Big leaves: a leaf's triangles are tested eight rays at a time against edge planes set
        // up once, which is cheaper than visiting more nodes (64x33x15 bunny bake: 3.1 s with
        // obvhs's medium preset of 8 a leaf, 2.2–2.3 s with up to 32 and a collapse cost of 16).
        let params = BvhBuildParams {
            max_prims_per_leaf: 32,
            collapse_traversal_cost: 16.0,
            ..BvhBuildParams::medium_build()
        };
        let bvh = build_bvh2_from_tris(triangles, params, &mut Duration::default());
        let triangles = bvh
            .primitive_indices
            .iter()
            .map(|&i| {
                let t = &triangles[i as usize];
                [t.v0, t.v1, t.v2]
            })
            .collect();
        BundleTracer {
            nodes: bvh.nodes,
            triangles,
            simd,
        }
    }

    /// The same tracer with the SIMD kernels off (or on again, where the CPU has them): for
    /// checking one against the other.
    pub fn with_simd(mut self, simd: bool) -> BundleTracer {
        self.simd = simd && kernels::simd_available();
        self
    }

    pub fn uses_simd(&self) -> bool {
        self.simd
    }

    /// For each direction `k` of `rays` (indices into `dirs`), whether the ray `origin + t·d_k`,
    /// `t > eps`, hits a triangle: the returned slice, indexed by direction, is non-zero for the
    /// blocked ones (and zero for directions not asked about). `first` are triangles tried
    /// before the BVH (likely blockers, such as the triangles around a vertex): a hit is a hit,
    /// so they change only the speed.
    pub fn trace<'s>(
        &self,
        origin: Vec3,
        eps: f32,
        dirs: &Directions,
        rays: &[u32],
        first: &[Triangle],
        scratch: &'s mut Scratch,
    ) -> &'s [u32] {
        #[cfg(target_arch = "x86_64")]
        if self.simd {
            // SAFETY: `simd` is only set where the CPU has AVX2 (`simd_available`).
            unsafe { self.trace_avx2(origin, eps, dirs, rays, first, scratch) };
            return &scratch.hit;
        }
        self.traverse::<Scalar>(origin.into(), eps, dirs, rays, first, scratch);
        &scratch.hit
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn trace_avx2(
        &self,
        origin: Vec3,
        eps: f32,
        dirs: &Directions,
        rays: &[u32],
        first: &[Triangle],
        scratch: &mut Scratch,
    ) {
        self.traverse::<kernels::Avx2>(origin.into(), eps, dirs, rays, first, scratch);
    }

    /// Depth first, nearer child first; each node's rays are those of its parent that enter its
    /// box and are not yet blocked.
    #[inline(always)]
    fn traverse<K: Kernel>(
        &self,
        o: Vec3A,
        eps: f32,
        dirs: &Directions,
        rays: &[u32],
        first: &[Triangle],
        scratch: &mut Scratch,
    ) {
        let Scratch {
            rays: stack,
            frames,
            planes,
            hit,
        } = scratch;
        hit.clear();
        hit.resize(dirs.len(), 0);
        frames.clear();
        stack.start(rays, dirs);
        let all = rays.len();
        planes.clear();
        planes.extend(
            first
                .iter()
                .filter_map(|t| EdgePlanes::new([t.v0, t.v1, t.v2], o)),
        );
        if !planes.is_empty() {
            K::block(planes, stack, 0..all, dirs, eps, hit);
        }
        if self.nodes.is_empty() {
            return;
        }
        let child_rays =
            |node: &Bvh2Node, stack: &mut RayStack, parent: (usize, usize), hit: &[u32]| {
                let aabb = node.aabb();
                let (lo, hi) = ((aabb.min - o).into(), (aabb.max - o).into());
                let from = stack.len;
                stack.len += K::enter(lo, hi, stack, parent.0..parent.1, hit);
                (stack.len > from).then_some((from as u32, stack.len as u32))
            };
        if let Some((from, to)) = child_rays(&self.nodes[0], stack, (0, all), hit) {
            frames.push((0, from, to));
        }
        while let Some((node, start, end)) = frames.pop() {
            let (start, end) = (start as usize, end as usize);
            // Whatever lies above this node's rays belongs to nodes already done.
            stack.len = end;
            let node = &self.nodes[node as usize];
            if node.is_leaf() {
                let first = node.first_index as usize;
                planes.clear();
                planes.extend(
                    self.triangles[first..first + node.prim_count as usize]
                        .iter()
                        .filter_map(|&t| EdgePlanes::new(t, o)),
                );
                K::block(planes, stack, start..end, dirs, eps, hit);
                continue;
            }
            // The nearer child is the likelier blocker: it is pushed last, so traced first. The
            // parent's rays stay below the children's until both are done.
            let (a, b) = (node.first_index as usize, node.first_index as usize + 1);
            let a_nearer = box_distance2(&self.nodes[a], o) <= box_distance2(&self.nodes[b], o);
            let (near, far) = if a_nearer { (a, b) } else { (b, a) };
            for child in [far, near] {
                if let Some((from, to)) = child_rays(&self.nodes[child], stack, (start, end), hit) {
                    frames.push((child as u32, from, to));
                }
            }
        }
    }
}

/// Squared distance from `o` to `node`'s box (0 inside it).
fn box_distance2(node: &Bvh2Node, o: Vec3A) -> f32 {
    let aabb = node.aabb();
    o.clamp(aabb.min, aabb.max).distance_squared(o)
}

#[cfg(test)]
mod tests;

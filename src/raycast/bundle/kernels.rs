//! The two inner loops of bundle tracing — filter rays by a box, test rays against a leaf's
//! triangles — in scalar form (the reference, and every CPU's fallback) and with AVX2 (eight rays
//! at a time, chosen at run time). Both do the same float operations in the same order (no fused
//! multiply-add), so their results are identical.

use std::ops::Range;

use super::{Directions, EdgePlanes};

/// SIMD width the stack keeps as slack past its end, so a vector load or store never leaves it.
const LANES: usize = 8;

/// Rays of the pending nodes, stacked: each node's rays are a contiguous range, with the inverse
/// direction (for the box test) carried along and the direction's index.
#[derive(Default)]
pub(super) struct RayStack {
    inverse: [Vec<f32>; 3],
    id: Vec<u32>,
    /// Rays in use; the vectors are longer (slack and earlier, deeper nodes' room).
    pub len: usize,
}

impl RayStack {
    /// The bundle `rays` (indices into `dirs`) alone on the stack.
    pub fn start(&mut self, rays: &[u32], dirs: &Directions) {
        self.len = 0;
        self.reserve(rays.len());
        for (slot, &k) in rays.iter().enumerate() {
            for (c, inverse) in self.inverse.iter_mut().enumerate() {
                inverse[slot] = dirs.inverse[c][k as usize];
            }
            self.id[slot] = k;
        }
        self.len = rays.len();
    }

    /// Room for `extra` more rays above `len`, plus the SIMD slack.
    fn reserve(&mut self, extra: usize) {
        let need = self.len + extra + LANES;
        if self.id.len() < need {
            let grown = need.max(self.id.len() * 2);
            for v in &mut self.inverse {
                v.resize(grown, 0.0);
            }
            self.id.resize(grown, 0);
        }
    }
}

pub(super) trait Kernel {
    /// Copies to the top of `stack` (from `stack.len`, which it does not move) the rays of
    /// `parent` not yet blocked that enter the box `lo..hi` (relative to the origin); how many.
    fn enter(
        lo: [f32; 3],
        hi: [f32; 3],
        stack: &mut RayStack,
        parent: Range<usize>,
        hit: &[u32],
    ) -> usize;

    /// Marks in `hit` the rays of `rays` that one of `planes` blocks beyond `eps`.
    fn block(
        planes: &[EdgePlanes],
        stack: &RayStack,
        rays: Range<usize>,
        dirs: &Directions,
        eps: f32,
        hit: &mut [u32],
    );
}

/// The slab test of a ray with inverse direction `inv` against `lo..hi`: the box is entered at
/// some `t ≥ 0`. Written out so that the SIMD kernel can match it operation for operation.
#[inline(always)]
fn enters(lo: [f32; 3], hi: [f32; 3], inv: [f32; 3]) -> bool {
    let t0 = [lo[0] * inv[0], lo[1] * inv[1], lo[2] * inv[2]];
    let t1 = [hi[0] * inv[0], hi[1] * inv[1], hi[2] * inv[2]];
    let near = t0[0]
        .min(t1[0])
        .max(t0[1].min(t1[1]))
        .max(t0[2].min(t1[2]).max(0.0));
    let far = t0[0].max(t1[0]).min(t0[1].max(t1[1])).min(t0[2].max(t1[2]));
    far >= near
}

/// Whether the triangle of `p` blocks unit direction `d` beyond `eps`.
#[inline(always)]
fn blocks(p: &EdgePlanes, d: [f32; 3], eps: f32) -> bool {
    let dot = |n: [f32; 3]| d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    let (u, v, w) = (dot(p.n[0]), dot(p.n[1]), dot(p.n[2]));
    u >= 0.0 && v >= 0.0 && w >= 0.0 && p.det > eps * (u + v + w)
}

pub(super) struct Scalar;

impl Kernel for Scalar {
    #[inline(always)]
    fn enter(
        lo: [f32; 3],
        hi: [f32; 3],
        stack: &mut RayStack,
        parent: Range<usize>,
        hit: &[u32],
    ) -> usize {
        stack.reserve(parent.len());
        let base = stack.len;
        let mut n = 0;
        for i in parent {
            let k = stack.id[i];
            let inv = [
                stack.inverse[0][i],
                stack.inverse[1][i],
                stack.inverse[2][i],
            ];
            // Branch-free: every ray is written, the count advances only for those that enter
            // (whether a ray enters is a coin flip for the branch predictor).
            for (component, value) in stack.inverse.iter_mut().zip(inv) {
                component[base + n] = value;
            }
            stack.id[base + n] = k;
            n += (hit[k as usize] == 0 && enters(lo, hi, inv)) as usize;
        }
        n
    }

    #[inline(always)]
    fn block(
        planes: &[EdgePlanes],
        stack: &RayStack,
        rays: Range<usize>,
        dirs: &Directions,
        eps: f32,
        hit: &mut [u32],
    ) {
        for i in rays {
            let k = stack.id[i] as usize;
            if hit[k] != 0 {
                continue;
            }
            let d = [dirs.d[0][k], dirs.d[1][k], dirs.d[2][k]];
            if planes.iter().any(|p| blocks(p, d, eps)) {
                hit[k] = u32::MAX;
            }
        }
    }
}

/// Whether this CPU runs the AVX2 kernels.
pub(super) fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use avx2::Avx2;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;
    use std::ops::Range;

    use super::{Directions, EdgePlanes, Kernel, RayStack, LANES};

    /// For each 8-bit mask, the lanes set in it, in order: the permutation that packs them.
    static COMPACT: [[u32; 8]; 256] = {
        let mut table = [[0u32; 8]; 256];
        let mut mask = 0;
        while mask < 256 {
            let (mut lane, mut n) = (0, 0);
            while lane < 8 {
                if mask & (1 << lane) != 0 {
                    table[mask][n] = lane as u32;
                    n += 1;
                }
                lane += 1;
            }
            mask += 1;
        }
        table
    };

    pub struct Avx2;

    /// Lanes `i..i + 8` that lie below `end`, as an all-ones mask.
    #[inline(always)]
    unsafe fn below(i: usize, end: usize) -> __m256i {
        let left = (end - i).min(LANES) as i32;
        _mm256_cmpgt_epi32(
            _mm256_set1_epi32(left),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        )
    }

    impl Kernel for Avx2 {
        #[inline(always)]
        fn enter(
            lo: [f32; 3],
            hi: [f32; 3],
            stack: &mut RayStack,
            parent: Range<usize>,
            hit: &[u32],
        ) -> usize {
            stack.reserve(parent.len());
            // SAFETY: only reached through `trace_avx2`, i.e. on CPUs with AVX2. Loads read
            // `parent.start..parent.end + 8` and stores write `len..len + parent.len() + 8`, both
            // inside the vectors (`reserve` keeps 8 lanes of slack past every range); gathers
            // are masked to lanes below `parent.end`, whose ids index `hit`.
            unsafe { enter(lo, hi, stack, parent, hit) }
        }

        #[inline(always)]
        fn block(
            planes: &[EdgePlanes],
            stack: &RayStack,
            rays: Range<usize>,
            dirs: &Directions,
            eps: f32,
            hit: &mut [u32],
        ) {
            // SAFETY: as for `enter`; `dirs` holds every id the stack carries.
            unsafe { block(planes, stack, rays, dirs, eps, hit) }
        }
    }

    #[target_feature(enable = "avx2")]
    unsafe fn enter(
        lo: [f32; 3],
        hi: [f32; 3],
        stack: &mut RayStack,
        parent: Range<usize>,
        hit: &[u32],
    ) -> usize {
        let base = stack.len;
        let lo = lo.map(|c| _mm256_set1_ps(c));
        let hi = hi.map(|c| _mm256_set1_ps(c));
        let zero = _mm256_setzero_ps();
        let inverse = [
            stack.inverse[0].as_mut_ptr(),
            stack.inverse[1].as_mut_ptr(),
            stack.inverse[2].as_mut_ptr(),
        ];
        let ids = stack.id.as_mut_ptr();
        let hit = hit.as_ptr() as *const i32;
        let mut n = 0;
        let mut i = parent.start;
        while i < parent.end {
            let inv = inverse.map(|p| _mm256_loadu_ps(p.add(i)));
            let id = _mm256_loadu_si256(ids.add(i) as *const __m256i);
            let t0: [__m256; 3] = std::array::from_fn(|c| _mm256_mul_ps(lo[c], inv[c]));
            let t1: [__m256; 3] = std::array::from_fn(|c| _mm256_mul_ps(hi[c], inv[c]));
            let lower = |c: usize| _mm256_min_ps(t0[c], t1[c]);
            let upper = |c: usize| _mm256_max_ps(t0[c], t1[c]);
            // The same order as the scalar `enters` (max/min are exact, so it matters only for
            // which of two equal zeros is kept, which the comparison does not see).
            let near = _mm256_max_ps(
                _mm256_max_ps(lower(0), lower(1)),
                _mm256_max_ps(lower(2), zero),
            );
            let far = _mm256_min_ps(_mm256_min_ps(upper(0), upper(1)), upper(2));
            let inside = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(far, near));
            let valid = below(i, parent.end);
            // Lanes past the end read as blocked.
            let blocked = _mm256_mask_i32gather_epi32::<4>(_mm256_set1_epi32(-1), hit, id, valid);
            let keep = _mm256_andnot_si256(blocked, inside);
            let mask = _mm256_movemask_ps(_mm256_castsi256_ps(keep)) as usize;
            let pack = _mm256_loadu_si256(COMPACT[mask].as_ptr() as *const __m256i);
            for c in 0..3 {
                let packed = _mm256_permutevar8x32_ps(inv[c], pack);
                _mm256_storeu_ps(inverse[c].add(base + n), packed);
            }
            let packed = _mm256_permutevar8x32_epi32(id, pack);
            _mm256_storeu_si256(ids.add(base + n) as *mut __m256i, packed);
            n += mask.count_ones() as usize;
            i += LANES;
        }
        n
    }

    #[target_feature(enable = "avx2")]
    unsafe fn block(
        planes: &[EdgePlanes],
        stack: &RayStack,
        rays: Range<usize>,
        dirs: &Directions,
        eps: f32,
        hit: &mut [u32],
    ) {
        let d = [dirs.d[0].as_ptr(), dirs.d[1].as_ptr(), dirs.d[2].as_ptr()];
        let zero = _mm256_setzero_ps();
        let eps = _mm256_set1_ps(eps);
        let mut i = rays.start;
        while i < rays.end {
            let id = _mm256_loadu_si256(stack.id.as_ptr().add(i) as *const __m256i);
            let valid = below(i, rays.end);
            let blocked = _mm256_mask_i32gather_epi32::<4>(
                _mm256_set1_epi32(-1),
                hit.as_ptr() as *const i32,
                id,
                valid,
            );
            let open = _mm256_castsi256_ps(_mm256_andnot_si256(blocked, valid));
            if _mm256_movemask_ps(open) == 0 {
                i += LANES;
                continue;
            }
            let dir: [__m256; 3] = std::array::from_fn(|c| {
                _mm256_mask_i32gather_ps::<4>(zero, d[c], id, _mm256_castsi256_ps(valid))
            });
            let mut found = zero;
            for p in planes {
                let dot = |n: [f32; 3]| {
                    let xy = _mm256_add_ps(
                        _mm256_mul_ps(dir[0], _mm256_set1_ps(n[0])),
                        _mm256_mul_ps(dir[1], _mm256_set1_ps(n[1])),
                    );
                    _mm256_add_ps(xy, _mm256_mul_ps(dir[2], _mm256_set1_ps(n[2])))
                };
                let (u, v, w) = (dot(p.n[0]), dot(p.n[1]), dot(p.n[2]));
                let ge = |x| _mm256_cmp_ps::<_CMP_GE_OQ>(x, zero);
                let far_enough = _mm256_cmp_ps::<_CMP_GT_OQ>(
                    _mm256_set1_ps(p.det),
                    _mm256_mul_ps(eps, _mm256_add_ps(_mm256_add_ps(u, v), w)),
                );
                let inside = _mm256_and_ps(
                    _mm256_and_ps(ge(u), ge(v)),
                    _mm256_and_ps(ge(w), far_enough),
                );
                found = _mm256_or_ps(found, inside);
                if _mm256_movemask_ps(_mm256_andnot_ps(found, open)) == 0 {
                    break;
                }
            }
            let mut newly = _mm256_movemask_ps(_mm256_and_ps(found, open)) as u32;
            while newly != 0 {
                let lane = newly.trailing_zeros() as usize;
                hit[stack.id[i + lane] as usize] = u32::MAX;
                newly &= newly - 1;
            }
            i += LANES;
        }
    }
}

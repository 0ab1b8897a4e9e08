//! Where several occluders block the same light (algorithms.md §1.9): the caps their blocked
//! light fills, the solid angle two caps share, and the combination of a point's occluders.

use glam::{Vec3, Vec3A, Vec4};

use crate::approx;
use crate::scene::OverlapMode;
use crate::shading::occlusion::Cap;

/// A cap with what [`combine`]'s pair loop needs of it worked out once per occluder instead of
/// once per pair: the sine and cosine of its half-angle `α` and of `α/2`, and its solid angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverlapCap {
    pub axis: Vec3,
    cos: f32,
    sin: f32,
    half_cos: f32,
    half_sin: f32,
    solid_angle: f32,
}

impl From<Cap> for OverlapCap {
    fn from(cap: Cap) -> OverlapCap {
        let (cos, s2) = (cap.cos_alpha(), cap.s2.clamp(0.0, 1.0));
        // sin²(α/2) = (1 − cos α)/2 = sin²α / (2(1 + cos α)): no cancellation for small caps;
        // the solid angle 2π(1 − cos α) is 4π of it.
        let half_sin2 = s2 / (2.0 * (1.0 + cos));
        OverlapCap {
            axis: cap.axis,
            cos,
            sin: s2.sqrt(),
            half_cos: (1.0 - half_sin2).max(0.0).sqrt(),
            half_sin: half_sin2.sqrt(),
            solid_angle: 2.0 * std::f32::consts::TAU * half_sin2,
        }
    }
}

impl OverlapCap {
    /// Solid angle of the intersection with `other` (Oat & Sander 2007, exact).
    ///
    /// Their formula `2(π − acos x₁ − cos α_a acos x₂ − cos α_b acos x₃)` is evaluated with
    /// each `acos x` as `2 atan2(√(1 − x), √(1 + x))` and `1 ± x` as products of the sines
    /// `sin((γ ± (α_a ∓ α_b))/2)`, which are sums of products of the half-angles' sines and
    /// cosines (`sin(γ/2)` is half the chord between the axes): no inverse trigonometry but
    /// the three `atan2`, and no `acos` of cosines near 1, which in `f32` lost most of the lens
    /// of two small caps nearly on one axis (a lamp two occluders both hide,
    /// [`Cap::of_blocked_light`]: identical caps of 0.05 rad came out with 25 % of their area).
    pub fn intersection(&self, other: &OverlapCap) -> f32 {
        use std::f32::consts::PI;
        let (a, b) = (self, other);
        // Disjoint caps: γ ≥ α_a + α_b ⇔ cos γ ≤ cos(α_a + α_b) (both caps are at most
        // hemispheres). Most pairs of distant occluders end here.
        if a.axis.dot(b.axis) <= a.cos * b.cos - a.sin * b.sin {
            return 0.0;
        }
        // γ/2, (α_a − α_b)/2 and (α_a + α_b)/2 all lie in [−π/2, π/2].
        let sg = (0.5 * (a.axis - b.axis).length()).min(1.0);
        let cg = (1.0 - sg * sg).max(0.0).sqrt();
        let (sd, cd) = (
            a.half_sin * b.half_cos - a.half_cos * b.half_sin,
            a.half_cos * b.half_cos + a.half_sin * b.half_sin,
        );
        let (ss, cs) = (
            a.half_sin * b.half_cos + a.half_cos * b.half_sin,
            a.half_cos * b.half_cos - a.half_sin * b.half_sin,
        );
        if sg >= ss {
            return 0.0; // γ ≥ α_a + α_b
        }
        let smaller_cap = a.solid_angle.min(b.solid_angle);
        if sg <= sd.abs() {
            return smaller_cap; // γ ≤ |α_a − α_b|: one inside the other
        }
        let (p, q) = ((sg * cd + cg * sd).max(0.0), (sg * cd - cg * sd).max(0.0));
        let (r, t) = ((ss * cg + cs * sg).max(0.0), (ss * cg - cs * sg).max(0.0));
        // The three `acos x = 2 atan2(√(1 − x), √(1 + x))` in one call.
        let acos = 2.0
            * approx::atan2v(
                Vec3A::new(p * q, q * t, p * t).sqrt(),
                Vec3A::new(r * t, r * p, r * q).sqrt(),
            );
        let omega = 2.0 * (PI - acos.x - a.cos * acos.y - b.cos * acos.z);
        omega.clamp(0.0, smaller_cap)
    }
}

/// Solid angle of the intersection of two caps ([`OverlapCap::intersection`]).
pub fn cap_intersection(a: &Cap, b: &Cap) -> f32 {
    OverlapCap::from(*a).intersection(&OverlapCap::from(*b))
}

/// The occluded irradiance two occluders share (§1.9's `I_overlapped`), from their caps'
/// intersection. Each occluder's blocked light spread evenly over its own cap estimates the
/// light in the intersection; the denser estimate is taken, and never more than either's whole.
/// The reconstruction's `(I_a + I_b) Ω∩ / (Ω_a + Ω_b)` averages the two densities by solid
/// angle, so a wide cap of little blocked light dilutes a small dense one inside it: the ground
/// under one of two spheres, seen past the other, lost the shared light twice and clamped to
/// black (the accuracy matrix's pair, docs/accuracy.md fix 11). Both are exact for identical
/// caps, for a cap inside another of the same density, and for disjoint caps.
pub fn shared_irradiance(ia: Vec3, ca: &OverlapCap, ib: Vec3, cb: &OverlapCap) -> Vec3 {
    let (oa, ob) = (ca.solid_angle, cb.solid_angle);
    if oa <= 0.0 || ob <= 0.0 {
        return Vec3::ZERO;
    }
    let both = ca.intersection(cb);
    if both <= 0.0 {
        return Vec3::ZERO;
    }
    (ia * (both / oa)).max(ib * (both / ob)).min(ia.min(ib))
}

/// The occluders that reach one point, as [`combine`] reads them: each one's occluded
/// irradiance and the cap its blocked light fills, in the order they were pushed. The caps'
/// axes and angles are kept a second time as columns of four (`CapQuad`), so that
/// `CapOverlap`'s pair loop tests four pairs for disjoint caps at once: most pairs of a crowd's
/// occluders are disjoint, and only the others go on to the intersection. A frame keeps one
/// list per row and clears it per pixel, so pushing allocates only while a list grows.
#[derive(Debug, Clone, Default)]
pub struct OccluderList {
    occluders: Vec<(Vec3, OverlapCap)>,
    quads: Vec<CapQuad>,
}

/// Four caps' axes, cosines and sines, a lane each (occluders `4q … 4q + 3` of a list).
#[derive(Debug, Clone, Copy, Default)]
struct CapQuad {
    x: [f32; 4],
    y: [f32; 4],
    z: [f32; 4],
    cos: [f32; 4],
    sin: [f32; 4],
}

impl OccluderList {
    pub fn clear(&mut self) {
        self.occluders.clear();
        self.quads.clear();
    }

    pub fn push(&mut self, irradiance: Vec3, cap: OverlapCap) {
        let lane = self.occluders.len() % 4;
        if lane == 0 {
            self.quads.push(CapQuad::default());
        }
        let quad = self
            .quads
            .last_mut()
            .expect("a quad for every four occluders");
        quad.x[lane] = cap.axis.x;
        quad.y[lane] = cap.axis.y;
        quad.z[lane] = cap.axis.z;
        quad.cos[lane] = cap.cos;
        quad.sin[lane] = cap.sin;
        self.occluders.push((irradiance, cap));
    }

    pub fn len(&self) -> usize {
        self.occluders.len()
    }

    pub fn is_empty(&self) -> bool {
        self.occluders.is_empty()
    }

    /// The overlap `CapOverlap` takes off the sum: [`shared_irradiance`] summed over every
    /// pair, in the order `(0, 1), (0, 2), …, (1, 2), …`. Pairs whose caps are disjoint share
    /// nothing; they are found four at a time by the same test, in the same arithmetic, as
    /// [`OverlapCap::intersection`] opens with, so the sum is the pair-by-pair loop's, bit for
    /// bit.
    fn shared(&self) -> Vec3 {
        let n = self.occluders.len();
        let mut shared = Vec3::ZERO;
        // The last occluder has no pair of its own: with one (most pixels of a lone object),
        // nothing at all.
        for (a, (ia, ca)) in self.occluders.iter().enumerate().take(n.saturating_sub(1)) {
            let (ax, ay, az) = (
                Vec4::splat(ca.axis.x),
                Vec4::splat(ca.axis.y),
                Vec4::splat(ca.axis.z),
            );
            let (acos, asin) = (Vec4::splat(ca.cos), Vec4::splat(ca.sin));
            let first = a + 1;
            for (q, quad) in self.quads.iter().enumerate().skip(first / 4) {
                let dot = ax * Vec4::from_array(quad.x)
                    + ay * Vec4::from_array(quad.y)
                    + az * Vec4::from_array(quad.z);
                let disjoint_below =
                    acos * Vec4::from_array(quad.cos) - asin * Vec4::from_array(quad.sin);
                // Lanes 4q + j with first ≤ 4q + j < n whose caps may meet.
                let base = 4 * q;
                let in_range = (0xf_u32 << first.saturating_sub(base))
                    & (0xf_u32 >> (base + 4).saturating_sub(n));
                let mut meet = !dot.cmple(disjoint_below).bitmask() & in_range & 0xf;
                while meet != 0 {
                    let (ib, cb) = &self.occluders[base + meet.trailing_zeros() as usize];
                    shared += shared_irradiance(*ia, ca, *ib, cb);
                    meet &= meet - 1;
                }
            }
        }
        shared
    }
}

impl<const N: usize> From<[(Vec3, OverlapCap); N]> for OccluderList {
    fn from(occluders: [(Vec3, OverlapCap); N]) -> OccluderList {
        occluders.into_iter().collect()
    }
}

impl FromIterator<(Vec3, OverlapCap)> for OccluderList {
    fn from_iter<I: IntoIterator<Item = (Vec3, OverlapCap)>>(occluders: I) -> OccluderList {
        let mut list = OccluderList::default();
        for (irradiance, cap) in occluders {
            list.push(irradiance, cap);
        }
        list
    }
}

/// Combines the occluded irradiance of several occluders (§1.9), per channel, clamped to
/// `[max_j I_j, I_tot]`. Each occluder comes with the cap its blocked light fills
/// ([`Cap::of_blocked_light`]), which only `CapOverlap` reads.
pub fn combine(list: &OccluderList, total: Vec3, mode: OverlapMode) -> Vec3 {
    let occluders = &list.occluders;
    if occluders.is_empty() {
        return Vec3::ZERO;
    }
    let sum: Vec3 = occluders.iter().map(|(i, _)| *i).sum();
    let largest = occluders.iter().fold(Vec3::ZERO, |m, (i, _)| m.max(*i));
    let combined = match mode {
        OverlapMode::None => sum,
        OverlapMode::Multiplicative => {
            let safe = total.max(Vec3::splat(1e-20));
            let free = occluders.iter().fold(Vec3::ONE, |acc, (i, _)| {
                acc * (Vec3::ONE - (*i / safe).min(Vec3::ONE))
            });
            total * (Vec3::ONE - free)
        }
        OverlapMode::CapOverlap => sum - list.shared(),
    };
    combined.max(largest).min(total.max(largest))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cap_intersection_matches_the_note() {
        let cap = |alpha: f32, axis: Vec3| Cap {
            axis: axis.normalize(),
            s2: alpha.sin().powi(2),
        };
        let z = Vec3::Z;
        let at = |g: f32| Vec3::new(g.sin(), 0.0, g.cos());
        assert!((cap_intersection(&cap(0.5, z), &cap(0.7, at(0.6))) - 0.4285).abs() < 2e-3);
        assert!((cap_intersection(&cap(1.0, z), &cap(1.0, at(1.2))) - 0.9289).abs() < 2e-3);
        assert!((cap_intersection(&cap(1.5, z), &cap(0.4, at(1.3))) - 0.3966).abs() < 2e-3);
        assert_eq!(cap_intersection(&cap(0.2, z), &cap(0.2, at(1.0))), 0.0);
        // Two small caps nearly on one axis: nearly the whole cap (f32 `acos` of the cosines
        // gave a quarter of it).
        let whole = cap(0.05, z).solid_angle();
        let near = cap_intersection(&cap(0.05, z), &cap(0.05, at(1e-4)));
        assert!((near / whole - 0.9987).abs() < 2e-3, "{near} of {whole}");
        let shifted = cap_intersection(&cap(0.05, z), &cap(0.03, at(0.01)));
        assert!(
            (shifted / cap(0.03, z).solid_angle() - 1.0).abs() < 1e-3,
            "{shifted}"
        );
    }

    #[test]
    fn identical_caps_overlap_to_one_occluder() {
        let cap = Cap {
            axis: Vec3::Y,
            s2: 0.2,
        };
        let i = Vec3::splat(0.5);
        let both = combine(
            &[(i, cap.into()), (i, cap.into())].into(),
            Vec3::splat(3.0),
            OverlapMode::CapOverlap,
        );
        assert!((both - i).abs().max_element() < 1e-5, "{both}");
        let none = combine(
            &[(i, cap.into()), (i, cap.into())].into(),
            Vec3::splat(3.0),
            OverlapMode::None,
        );
        assert_eq!(none, Vec3::ONE);
    }

    #[test]
    fn a_dense_cap_inside_a_wide_one_adds_nothing() {
        // The wide cap blocks little light a steradian, the small one inside it much (a lamp
        // it hides): the light the small one blocks is blocked by the wide one too.
        let wide = Cap {
            axis: Vec3::Y,
            s2: 0.9,
        };
        let small = Cap {
            axis: Vec3::new(0.1, 1.0, 0.0).normalize(),
            s2: 0.05,
        };
        let total = Vec3::splat(3.0);
        let (iw, is) = (Vec3::splat(1.0), Vec3::splat(0.3));
        let both = combine(
            &[(iw, wide.into()), (is, small.into())].into(),
            total,
            OverlapMode::CapOverlap,
        );
        assert!((both - iw).abs().max_element() < 1e-5, "{both}");
        // Of equal density, the small cap's share is its whole, whichever is denser.
        let density = 0.2;
        let (iw, is) = (
            Vec3::splat(density * wide.solid_angle()),
            Vec3::splat(density * small.solid_angle()),
        );
        let both = combine(
            &[(iw, wide.into()), (is, small.into())].into(),
            total,
            OverlapMode::CapOverlap,
        );
        assert!((both - iw).abs().max_element() < 1e-5, "{both}");
        // Caps apart share nothing.
        let apart = Cap {
            axis: -Vec3::Y,
            ..small
        };
        let both = combine(
            &[(iw, wide.into()), (is, apart.into())].into(),
            total,
            OverlapMode::CapOverlap,
        );
        assert!((both - (iw + is)).abs().max_element() < 1e-5, "{both}");
    }

    #[test]
    fn the_pair_loop_four_at_a_time_sums_what_pair_by_pair_does() {
        // Caps scattered over a hemisphere, some overlapping, most not, in lists of every
        // length up to three quads and a lane: every place a list can start and end in a quad.
        let mut seed = 0x9e37_79b9_u32;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        };
        let caps: Vec<(Vec3, OverlapCap)> = (0..13)
            .map(|_| {
                let axis = Vec3::new(next() - 0.5, next(), next() - 0.5).normalize();
                let cap = Cap {
                    axis,
                    s2: 0.5 * next().powi(2),
                };
                (Vec3::new(next(), next(), next()), cap.into())
            })
            .collect();
        let mut meeting = 0;
        for n in 0..=caps.len() {
            let list: OccluderList = caps[..n].iter().copied().collect();
            let mut pairwise = Vec3::ZERO;
            for (a, (ia, ca)) in caps[..n].iter().enumerate() {
                for (ib, cb) in &caps[a + 1..n] {
                    let s = shared_irradiance(*ia, ca, *ib, cb);
                    meeting += usize::from(s != Vec3::ZERO);
                    pairwise += s;
                }
            }
            assert_eq!(list.len(), n);
            assert_eq!(
                list.shared().to_array().map(f32::to_bits),
                pairwise.to_array().map(f32::to_bits),
                "{n} caps"
            );
        }
        // Both kinds of pair occur.
        assert!(meeting > 10 && meeting < 250, "{meeting} pairs meet");
    }
}

//! FIV shading math (algorithms.md §1.6–1.11), the reference the GPU shader follows: trilinear
//! grid lookup, the partial-occluder correction (CapClip), cap overlap and the combination of
//! several occluders.

use glam::Vec3;

use crate::bake::FivGrid;
use crate::env::Fiv;
use crate::scene::OverlapMode;

/// Trilinear interpolation of the grid at offset `q` from its centre (occluder frame), in index
/// space with θ wrapped. Corners inside the mesh are left out and the weights renormalised
/// (§1.4 (a)); `None` beyond `ρ_max` or when no corner is valid.
///
/// Over the last radial interval the value fades linearly to zero at `ρ_max` (§1.15's "fade over
/// the last interval"): the grid stops there, and without the fade its shadow would end in a step
/// — a visible ring on the receiver — instead of meeting the unshadowed value.
pub fn lookup(grid: &FivGrid, q: Vec3) -> Option<Fiv> {
    let spec = &grid.spec;
    if q.length() > spec.rho_max_factor * grid.radius {
        return None;
    }
    let [fi, fj, fk] = spec.continuous_index(q, grid.radius);
    let (nt, np, nr) = (
        spec.size.theta as usize,
        spec.size.phi as usize,
        spec.size.rho as usize,
    );
    let (i0, j0, k0) = (
        fi.floor() as usize % nt,
        fj.floor() as usize,
        fk.floor() as usize,
    );
    let (ti, tj, tk) = (fi - fi.floor(), fj - fj.floor(), fk - fk.floor());
    let i1 = (i0 + 1) % nt;
    let (j1, k1) = ((j0 + 1).min(np - 1), (k0 + 1).min(nr - 1));
    let mut acc = [Vec3::ZERO; 3];
    let mut total = 0.0;
    for (k, wk) in [(k0, 1.0 - tk), (k1, tk)] {
        for (j, wj) in [(j0, 1.0 - tj), (j1, tj)] {
            for (i, wi) in [(i0, 1.0 - ti), (i1, ti)] {
                let w = wi * wj * wk;
                let idx = spec.index(i, j, k);
                if w > 0.0 && grid.valid[idx] {
                    for (a, c) in acc.iter_mut().zip(grid.data[idx].0) {
                        *a += c * w;
                    }
                    total += w;
                }
            }
        }
    }
    let fade = ((nr - 1) as f32 - fk).clamp(0.0, 1.0);
    (total > 1e-6).then(|| Fiv(acc.map(|a| a / total * fade)))
}

/// `∫_cap max(0, N·ω) dω` for a cap of `sin²α = s2` whose axis makes `cos β = c` with `N`
/// (Snyder 1996; Lagarde & de Rousiers 2014), exact for every horizon crossing.
pub fn clamped_cap_integral(c: f32, s2: f32) -> f32 {
    use std::f32::consts::PI;
    if s2 >= 1.0 {
        return 0.5 * PI * (1.0 + c);
    }
    if c * c > s2 {
        return PI * s2 * c.max(0.0);
    }
    let st = (1.0 - c * c).max(0.0).sqrt();
    let x = (1.0 / s2 - 1.0).sqrt();
    let y = if st > 0.0 {
        (-x * c / st).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let e = st * (1.0 - y * y).max(0.0).sqrt();
    ((c * y.acos() - x * e) * s2 + e.atan2(x)).max(0.0)
}

/// An occluder's bounding sphere as seen from a receiver point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cap {
    /// Unit axis towards the sphere's centre.
    pub axis: Vec3,
    /// `sin²α`, 1 inside the sphere.
    pub s2: f32,
}

impl Cap {
    pub fn new(p: Vec3, center: Vec3, radius: f32) -> Cap {
        let v = center - p;
        let d = v.length().max(1e-12);
        Cap {
            axis: v / d,
            s2: (radius / d).powi(2).min(1.0),
        }
    }

    pub fn cos_alpha(&self) -> f32 {
        (1.0 - self.s2).max(0.0).sqrt()
    }

    /// Solid angle `2π(1 − cos α)`.
    pub fn solid_angle(&self) -> f32 {
        std::f32::consts::TAU * (1.0 - self.cos_alpha())
    }

    /// Entirely below the horizon of `n`: it cannot shadow.
    pub fn below_horizon(&self, n: Vec3) -> bool {
        self.axis.dot(n) <= -self.s2.sqrt()
    }
}

/// Occluded irradiance of one occluder from its FIV `f` (world frame) at normal `n`: the raw dot
/// product, or with the CapClip correction for the part of the cap below the horizon (§1.8),
/// clamped to ≥ 0 per channel.
pub fn occluded_irradiance(f: &Fiv, n: Vec3, cap: Option<&Cap>) -> Vec3 {
    let raw = f.dot(n);
    let corrected = match cap {
        None => raw,
        Some(cap) => {
            let cbc = cap.axis.dot(n);
            let corr = clamped_cap_integral(cbc, cap.s2) / (std::f32::consts::PI * cap.s2) - cbc;
            raw + f.lengths() * corr.max(0.0)
        }
    };
    corrected.max(Vec3::ZERO)
}

/// Solid angle of the intersection of two caps (Oat & Sander 2007, exact).
pub fn cap_intersection(a: &Cap, b: &Cap) -> f32 {
    use std::f32::consts::{PI, TAU};
    let (ca, cb) = (a.cos_alpha(), b.cos_alpha());
    let cg = a.axis.dot(b.axis).clamp(-1.0, 1.0);
    // Disjoint caps, without inverse trigonometry: γ ≥ α_a + α_b ⇔ cos γ ≤ cos(α_a + α_b)
    // (both caps are at most hemispheres). Most pairs of distant occluders end here.
    if cg <= ca * cb - a.s2.sqrt() * b.s2.sqrt() {
        return 0.0;
    }
    let (alpha_a, alpha_b) = (ca.clamp(-1.0, 1.0).acos(), cb.clamp(-1.0, 1.0).acos());
    let gamma = cg.acos();
    if gamma >= alpha_a + alpha_b {
        return 0.0;
    }
    if gamma <= (alpha_a - alpha_b).abs() {
        return TAU * (1.0 - ca.max(cb));
    }
    let (sa, sb, sg) = (alpha_a.sin(), alpha_b.sin(), gamma.sin());
    let acos = |x: f32| x.clamp(-1.0, 1.0).acos();
    let omega = 2.0
        * (PI
            - acos((cg - ca * cb) / (sa * sb))
            - ca * acos((cb - cg * ca) / (sg * sa))
            - cb * acos((ca - cg * cb) / (sg * sb)));
    omega.clamp(0.0, TAU * (1.0 - ca.max(cb)))
}

/// Combines the occluded irradiance of several occluders (§1.9), per channel, clamped to
/// `[max_j I_j, I_tot]`.
pub fn combine(occluders: &[(Vec3, Cap)], total: Vec3, mode: OverlapMode) -> Vec3 {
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
        OverlapMode::CapOverlap => {
            let mut shared = Vec3::ZERO;
            for (a, (ia, ca)) in occluders.iter().enumerate() {
                for (ib, cb) in &occluders[a + 1..] {
                    let both = ca.solid_angle() + cb.solid_angle();
                    if both > 0.0 {
                        shared += (*ia + *ib) * (cap_intersection(ca, cb) / both);
                    }
                }
            }
            sum - shared
        }
    };
    combined.max(largest).min(total.max(largest))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamped_cap_integral_matches_the_note() {
        // Monte Carlo values from algorithms.md §1.13.
        let case = |alpha: f32, beta: f32| clamped_cap_integral(beta.cos(), alpha.sin().powi(2));
        assert!((case(0.8, 1.5) - 0.3599).abs() < 1e-3);
        assert!((case(1.2, 2.0) - 0.3555).abs() < 1e-3);
        assert!((case(std::f32::consts::FRAC_PI_2, 1.0) - 2.4195).abs() < 1e-3);
        // Fully above the horizon: π sin²α cos β.
        assert!(
            (case(0.3, 0.2) - std::f32::consts::PI * 0.3f32.sin().powi(2) * 0.2f32.cos()).abs()
                < 1e-5
        );
    }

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
    }

    #[test]
    fn cap_clip_is_exact_when_the_cap_is_above_the_horizon() {
        let f = Fiv([Vec3::new(0.0, 0.0, 1.0); 3]);
        let cap = Cap {
            axis: Vec3::Z,
            s2: 0.1,
        };
        assert_eq!(occluded_irradiance(&f, Vec3::Z, Some(&cap)), f.dot(Vec3::Z));
        // Straddling: the correction adds back what the raw dot product loses.
        let side = Vec3::X;
        assert!(
            occluded_irradiance(&f, side, Some(&cap)).x > occluded_irradiance(&f, side, None).x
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
            &[(i, cap), (i, cap)],
            Vec3::splat(3.0),
            OverlapMode::CapOverlap,
        );
        assert!((both - i).abs().max_element() < 1e-5, "{both}");
        let none = combine(&[(i, cap), (i, cap)], Vec3::splat(3.0), OverlapMode::None);
        assert_eq!(none, Vec3::ONE);
    }
}

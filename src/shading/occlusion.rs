//! FIV shading math (algorithms.md §1.6–1.11), the reference the GPU shader follows: an
//! occluder's bounding cap, the partial-occluder corrections (CapClip, CapFit) and the cap its
//! blocked light fills; how several occluders combine is [`crate::shading::overlap`].

use glam::{BVec3A, Vec3, Vec3A};

use crate::bake::FivGrid;
use crate::env::Fiv;
use crate::scene::PartialMode;

/// A grid's value at a point: the FIV and, where the grid stores it, the blocked radiance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridValue {
    pub fiv: Fiv,
    pub mass: Option<Vec3>,
}

/// How far an occluder's shadow reaches: the radial shells of its grid a lookup uses. The
/// thesis stops every grid at `ρ_max` (8 R); far from an occluder its blocked irradiance is a
/// tiny share of what a receiver gets, and the grid says how tiny ([`Reach::from_data`]), so
/// the shading passes can leave it out there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Shells in reach (2 ..= the grid's); the shadow fades out over the last interval.
    pub shells: usize,
    /// The last shell's radius over the grid's bounding radius (`ρ_max`'s factor at full reach).
    pub factor: f32,
}

impl Reach {
    /// The whole grid, out to `ρ_max`.
    pub fn full(grid: &FivGrid) -> Reach {
        Reach::shells(grid, grid.spec.size.rho as usize)
    }

    fn shells(grid: &FivGrid, shells: usize) -> Reach {
        let shells = shells.clamp(
            2.min(grid.spec.size.rho as usize),
            grid.spec.size.rho as usize,
        );
        Reach {
            shells,
            factor: grid.spec.rho(shells - 1, 1.0),
        }
    }

    /// The nearest reach at which the shadow the grid loses beyond it is at most `tolerance`
    /// times `dimmest`, the least unshadowed irradiance a receiver can have (per channel; the
    /// map's smallest `E(N)`). The lookup fades over the last interval, so what it drops is at
    /// most the blocked irradiance stored from the second-last shell outwards
    /// ([`FivGrid::shell_bounds`]). A `tolerance` of 0 keeps the full reach.
    pub fn from_data(grid: &FivGrid, dimmest: Vec3, tolerance: f32) -> Reach {
        let n = grid.spec.size.rho as usize;
        if tolerance <= 0.0 {
            return Reach::full(grid);
        }
        let allowed = dimmest.max(Vec3::ZERO) * tolerance;
        let bounds = grid.shell_bounds();
        let first_below = (0..n)
            .find(|&k| bounds[k].cmple(allowed).all())
            .unwrap_or(n);
        Reach::shells(grid, first_below + 2)
    }

    /// The reach's radius for an instance of the grid at `scale`.
    pub fn radius(&self, grid: &FivGrid, scale: f32) -> f32 {
        self.factor * grid.radius * scale
    }
}

pub use crate::caps::{clamped_cap_integral, clamped_cap_integrals};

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

    /// Solid angle `2π(1 − cos α)`, as `2π sin²α / (1 + cos α)` (no cancellation for small caps).
    pub fn solid_angle(&self) -> f32 {
        std::f32::consts::TAU * self.s2 / (1.0 + self.cos_alpha())
    }

    /// Entirely below the horizon of `n`: it cannot shadow.
    pub fn below_horizon(&self, n: Vec3) -> bool {
        self.axis.dot(n) <= -self.s2.sqrt()
    }

    /// Where an occluder's blocked light sits, for [`combine`](crate::shading::overlap::combine)'s overlap: the cap CapFit fits to
    /// it (along the FIV, its half-angle from `|FIV|` and the blocked radiance `Σ L Δω`, see
    /// [`fitted_cap_irradiance`]; the channels summed), moved towards the bounding cap's axis
    /// until it lies inside it, since all of the blocked light comes from inside the bounding
    /// cap; the bounding cap itself where the fitted one is as wide or the grid stores no
    /// blocked radiance. An occluder blocks light only where the map is bright: under a lamp
    /// its blocked light fills a small part of its bounding cap, and two occluders in front of
    /// the same lamp share most of it even where their bounding caps barely intersect (the
    /// pair × studio cell's ground, docs/accuracy.md fix 13). A map that merely grows brighter
    /// towards the zenith tilts the FIV without narrowing the fitted cap much; moved inside the
    /// bounding cap, that cap is nearly the bounding cap, and the tilt does not slide it into a
    /// neighbour's. For a sphere under a uniform sky it is the bounding cap.
    pub fn of_blocked_light(fiv: &Fiv, mass: Option<Vec3>, bounding: Cap) -> Cap {
        let Some(mass) = mass else { return bounding };
        let [r, g, b] = fiv.0;
        let sum = r + g + b;
        let len = sum.length();
        let Some(cf) = fitted_cos_alpha(len, mass.element_sum()) else {
            return bounding;
        };
        let cb = bounding.cos_alpha();
        if cf <= cb {
            return bounding; // as wide as the bounding cap, or wider
        }
        let (sf, sb) = ((1.0 - cf * cf).max(0.0).sqrt(), bounding.s2.sqrt());
        let axis = sum / len;
        // Inside the bounding cap ⇔ the axes are at most α_b − α_f apart; in cosines, so that
        // no inverse trigonometry runs per pixel.
        let (cos_t, sin_t) = (cb * cf + sb * sf, sb * cf - cb * sf);
        let cos_d = axis.dot(bounding.axis);
        let axis = if cos_d >= cos_t {
            axis
        } else {
            let across = axis - cos_d * bounding.axis;
            let l = across.length();
            if l <= 1e-6 {
                bounding.axis
            } else {
                cos_t * bounding.axis + sin_t * (across / l)
            }
        };
        Cap { axis, s2: sf * sf }
    }
}

/// How the part of an occluder's blocked light below a receiver's horizon is accounted for
/// (§1.8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Partial<'a> {
    /// The raw dot product `N·FIV` (below-horizon light cancels part of the shadow).
    RawDot,
    /// The blocked light taken as uniform over the occluder's bounding cap, clipped at the
    /// horizon.
    CapClip(&'a Cap),
    /// The blocked light taken as uniform over a cap fitted to it: along the FIV, with the
    /// half-angle that the blocked radiance `Σ L Δω` (this RGB value) implies; what the fit
    /// adds to the raw dot product kept within what the occluder's reach behind the
    /// receiver's plane lets come from below the horizon ([`occluded_irradiance`]).
    CapFit(Vec3),
}

/// How far an occluder reaches behind a receiver's tangent plane (`depth`, ≤ 0 when it lies
/// wholly in front: [`crate::shading::support::SupportTable::behind`]) and how near to the
/// receiver any of it can be (`gap`, the distance to its bounding sphere or box).
///
/// Blocked light from below the horizon arrives along a direction `ω` from an occluder point
/// `v` behind the plane, at a distance of at least `gap`, so `|N·ω| ≤ depth / gap`: its share
/// of `N·FIV` that the raw dot product loses is at most `Σ L Δω · min(1, depth / gap)`. A
/// receiver beside an object that stands on it (the ground at an object's foot, a wall it
/// does not cross) loses nothing, and the raw dot product is exact for it; a fitted cap that
/// spills below the horizon there would darken the contact shadow (the thin plate under a map
/// bright at the horizon, docs/accuracy.md fix 15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Behind {
    pub depth: f32,
    pub gap: f32,
}

impl Behind {
    /// Nothing known about the occluder's extent: any share of its light may be below.
    pub const UNKNOWN: Behind = Behind {
        depth: f32::INFINITY,
        gap: 0.0,
    };

    /// The bound's factor `min(1, depth / gap)` in `[0, 1]`: 0 wholly in front, 1 with a gap
    /// of 0 and anything behind.
    pub fn share(&self) -> f32 {
        if self.depth <= 0.0 {
            0.0
        } else if self.gap <= 0.0 {
            1.0
        } else {
            (self.depth / self.gap).min(1.0)
        }
    }
}

impl<'a> Partial<'a> {
    /// The correction a scene's `mode` asks for, given the grid's value (with or without the
    /// blocked radiance) and the occluder's bounding cap. A grid without the blocked radiance
    /// falls back from CapFit to CapClip.
    pub fn choose(mode: PartialMode, value: &GridValue, cap: &'a Cap) -> Partial<'a> {
        match (mode, value.mass) {
            (PartialMode::RawDot, _) => Partial::RawDot,
            (PartialMode::CapFit, Some(mass)) => Partial::CapFit(mass),
            (PartialMode::CapClip | PartialMode::CapFit, _) => Partial::CapClip(cap),
        }
    }
}

/// Occluded irradiance of one occluder from its FIV `f` at normal `n` (both in one frame),
/// with the given partial-occluder correction, clamped to ≥ 0 per channel. `behind` says how
/// far the occluder reaches behind the receiver's plane (`SupportTable::behind`, or
/// [`Behind::UNKNOWN`]); only CapFit asks for it, and keeps what its fit adds to the raw dot
/// product within `Σ L Δω · share` ([`Behind::share`]).
pub fn occluded_irradiance(
    f: &Fiv,
    n: Vec3,
    partial: Partial,
    behind: impl FnOnce() -> Behind,
) -> Vec3 {
    let raw = f.dot(n);
    let corrected = match partial {
        Partial::RawDot => raw,
        Partial::CapClip(cap) => {
            let cbc = cap.axis.dot(n);
            let corr = clamped_cap_integral(cbc, cap.s2) / (std::f32::consts::PI * cap.s2) - cbc;
            raw + f.lengths() * corr.max(0.0)
        }
        Partial::CapFit(mass) => match behind().share() {
            // Nothing can come from below the horizon: the raw dot product is the answer, and
            // the fit (three clipped caps) is not worked out at all.
            0.0 => raw,
            share => fitted_cap_irradiance(f, mass, n).min(raw + mass.max(Vec3::ZERO) * share),
        },
    };
    corrected.max(Vec3::ZERO)
}

/// CapFit, the three channels at once. A uniform cap of radiance `ℓ` and half-angle `α` has
/// `|FIV| = ℓ π sin²α` and `Σ L Δω = ℓ 2π (1 − cos α)`, so `cos α = 2|FIV| / Σ L Δω − 1`; its
/// clamped irradiance is `ℓ C₊(cos β, sin²α) = |FIV| C₊ / (π sin²α)`. Where the fitted cap is
/// above the horizon this is `N·FIV` exactly. Caps wider than a hemisphere are taken as one.
pub fn fitted_cap_irradiance(f: &Fiv, mass: Vec3, n: Vec3) -> Vec3 {
    let [r, g, b] = f.0;
    let (fx, fy, fz) = (
        Vec3A::new(r.x, g.x, b.x),
        Vec3A::new(r.y, g.y, b.y),
        Vec3A::new(r.z, g.z, b.z),
    );
    let len = (fx * fx + fy * fy + fz * fz).sqrt();
    let (cos_alpha, blocks) = fitted_cos_alphas(len, mass.into());
    let s2 = 1.0 - cos_alpha * cos_alpha;
    let cbc = (fx * n.x + fy * n.y + fz * n.z) / Vec3A::select(blocks, len, Vec3A::ONE);
    // A point-like cap: nothing to clip but the sign (given a whole hemisphere here, which
    // costs nothing, and replaced).
    let point = s2.cmplt(Vec3A::splat(1e-6));
    let s2 = Vec3A::select(point, Vec3A::ONE, s2);
    let clipped = len * clamped_cap_integrals(cbc, s2) / (std::f32::consts::PI * s2);
    let e = Vec3A::select(point, len * cbc.max(Vec3A::ZERO), clipped);
    Vec3::from(Vec3A::select(blocks, e, Vec3A::ZERO))
}

/// The half-angle's cosine of the uniform cap with `|FIV| = len` and `Σ L Δω = mass`
/// ([`fitted_cap_irradiance`]), per lane: `2|FIV| / Σ L Δω − 1`, a cap wider than a hemisphere
/// taken as one; and whether anything is blocked at all (both non-zero).
fn fitted_cos_alphas(len: Vec3A, mass: Vec3A) -> (Vec3A, BVec3A) {
    let blocks = len.cmpgt(Vec3A::ZERO) & mass.cmpgt(Vec3A::ZERO);
    let ratio = len / Vec3A::select(blocks, mass, Vec3A::ONE);
    ((2.0 * ratio - 1.0).clamp(Vec3A::ZERO, Vec3A::ONE), blocks)
}

/// [`fitted_cos_alphas`] of one value; `None` where nothing is blocked.
fn fitted_cos_alpha(len: f32, mass: f32) -> Option<f32> {
    let (c, blocks) = fitted_cos_alphas(Vec3A::splat(len), Vec3A::splat(mass));
    blocks.test(0).then_some(c.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::OverlapMode;
    use crate::shading::overlap::combine;

    /// [`occluded_irradiance`] with nothing known of the occluder's extent.
    fn unbounded(f: &Fiv, n: Vec3, partial: Partial) -> Vec3 {
        occluded_irradiance(f, n, partial, || Behind::UNKNOWN)
    }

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
    fn cap_clip_is_exact_when_the_cap_is_above_the_horizon() {
        let f = Fiv([Vec3::new(0.0, 0.0, 1.0); 3]);
        let cap = Cap {
            axis: Vec3::Z,
            s2: 0.1,
        };
        let clip = Partial::CapClip(&cap);
        assert_eq!(unbounded(&f, Vec3::Z, clip), f.dot(Vec3::Z));
        // Straddling: the correction adds back what the raw dot product loses.
        let side = Vec3::X;
        assert!(unbounded(&f, side, clip).x > unbounded(&f, side, Partial::RawDot).x);
    }

    /// A uniform cap of radiance 1 and half-angle `alpha` along `axis`: its FIV and blocked
    /// radiance.
    fn uniform_cap(alpha: f32, axis: Vec3) -> (Fiv, Vec3) {
        let fiv = axis * std::f32::consts::PI * alpha.sin().powi(2);
        let mass = std::f32::consts::TAU * (1.0 - alpha.cos());
        (Fiv([fiv; 3]), Vec3::splat(mass))
    }

    #[test]
    fn cap_fit_equals_cap_clip_for_a_uniform_bounding_cap() {
        // The fitted cap of a uniformly lit bounding cap is that cap: the two corrections agree
        // at every horizon crossing.
        for alpha in [0.2f32, 0.7, 1.2] {
            let axis = Vec3::new(0.3, 0.2, 1.0).normalize();
            let (f, mass) = uniform_cap(alpha, axis);
            let cap = Cap {
                axis,
                s2: alpha.sin().powi(2),
            };
            for beta in [0.0f32, 0.8, 1.4, 1.7, 2.2] {
                let n = Vec3::new(beta.sin(), 0.0, beta.cos());
                let fit = unbounded(&f, n, Partial::CapFit(mass));
                let clip = unbounded(&f, n, Partial::CapClip(&cap));
                assert!(
                    (fit - clip).abs().max_element() < 2e-4,
                    "α {alpha} β {beta}: {fit} vs {clip}"
                );
            }
        }
    }

    #[test]
    fn cap_fit_keeps_the_raw_dot_product_for_light_above_the_horizon() {
        // Half a cap lit (the part above the horizon), the rest dark: the blocked light is all
        // above the horizon, so the truth is the raw dot product. CapClip, which spreads the
        // light over the whole bounding cap, adds shadow; CapFit, which fits a narrower cap
        // along the FIV, adds far less.
        let n = Vec3::Y;
        let cap = Cap {
            axis: Vec3::X,
            s2: 0.6f32.sin().powi(2),
        };
        // Quadrature over the bounding cap, counting only directions above the horizon.
        let (mut fiv, mut mass) = (Vec3::ZERO, 0.0);
        let steps = 400;
        for a in 0..steps {
            for b in 0..steps {
                let theta = 0.6 * (a as f32 + 0.5) / steps as f32;
                let phi = std::f32::consts::TAU * (b as f32 + 0.5) / steps as f32;
                let w = theta.sin() * (0.6 / steps as f32) * (std::f32::consts::TAU / steps as f32);
                let d = Vec3::new(
                    theta.cos(),
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                );
                if d.dot(n) > 0.0 {
                    fiv += d * w;
                    mass += w;
                }
            }
        }
        let f = Fiv([fiv; 3]);
        let truth = fiv.dot(n);
        let fit = unbounded(&f, n, Partial::CapFit(Vec3::splat(mass))).x;
        let clip = unbounded(&f, n, Partial::CapClip(&cap)).x;
        assert!(clip > truth * 1.2, "CapClip {clip} vs truth {truth}");
        assert!(
            (fit - truth).abs() < 0.3 * (clip - truth),
            "CapFit {fit}, CapClip {clip}, truth {truth}"
        );
        // Told that the occluder lies wholly in front of the receiver's plane (all of its
        // blocked light above the horizon), CapFit keeps the raw dot product: the truth. Told
        // that it reaches a little behind, it may add only a little.
        let mass = Vec3::splat(mass);
        let bounded =
            |behind: Behind| occluded_irradiance(&f, n, Partial::CapFit(mass), || behind).x;
        let front = bounded(Behind {
            depth: 0.0,
            gap: 0.5,
        });
        assert_eq!(front, truth);
        let slightly = bounded(Behind {
            depth: 1e-3,
            gap: 0.5,
        });
        assert!(
            slightly > truth && slightly - truth <= 2e-3 * mass.x,
            "{slightly}"
        );
        assert_eq!(bounded(Behind::UNKNOWN), fit);
    }

    #[test]
    fn the_light_cap_of_a_uniform_sphere_is_its_bounding_cap() {
        let axis = Vec3::new(0.3, 0.9, -0.2).normalize();
        for alpha in [0.1f32, 0.6, 1.2] {
            let bounding = Cap {
                axis,
                s2: alpha.sin().powi(2),
            };
            let (f, mass) = uniform_cap(alpha, axis);
            let light = Cap::of_blocked_light(&f, Some(mass), bounding);
            assert!((light.axis - axis).length() < 1e-5, "α {alpha}: {light:?}");
            assert!(
                (light.s2 - bounding.s2).abs() < 1e-3,
                "α {alpha}: {light:?}"
            );
            // Without the blocked radiance: the bounding cap.
            assert_eq!(Cap::of_blocked_light(&f, None, bounding), bounding);
        }
    }

    #[test]
    fn the_light_cap_stays_inside_the_bounding_cap() {
        let bounding = Cap {
            axis: Vec3::Y,
            s2: 0.5f32.sin().powi(2),
        };
        // A lamp of 0.1 rad well inside: kept where it is.
        let inside = Vec3::new(0.2f32.sin(), 0.2f32.cos(), 0.0);
        let (f, mass) = uniform_cap(0.1, inside);
        let light = Cap::of_blocked_light(&f, Some(mass), bounding);
        assert!((light.axis - inside).length() < 1e-5, "{light:?}");
        assert!((light.s2 - 0.1f32.sin().powi(2)).abs() < 1e-4, "{light:?}");
        // A fitted cap whose axis lies 0.45 rad off (a tilt, not a lamp at the rim): moved in
        // until its rim touches the bounding cap's, 0.5 − 0.1 rad off the axis.
        let off = Vec3::new(0.45f32.sin(), 0.45f32.cos(), 0.0);
        let (f, mass) = uniform_cap(0.1, off);
        let light = Cap::of_blocked_light(&f, Some(mass), bounding);
        let angle = light.axis.dot(Vec3::Y).clamp(-1.0, 1.0).acos();
        assert!((angle - 0.4).abs() < 1e-3, "{angle}");
        assert!(light.axis.z.abs() < 1e-6 && light.axis.x > 0.0, "{light:?}");
    }

    #[test]
    fn two_occluders_before_one_lamp_share_its_light() {
        // Both hide the same small lamp (a cap of 0.05 rad, radiance 40) and nothing else,
        // their bounding caps apart in direction: the blocked light is shared whole, so
        // together they block what one does (the pair × studio ground, fix 13). Spread over
        // the bounding caps, the shared part is too small and the sum passes the total.
        let lamp = Vec3::new(0.3, 1.0, 0.0).normalize();
        let (f, mass) = uniform_cap(0.05, lamp);
        let (f, mass) = (Fiv(f.0.map(|c| c * 40.0)), mass * 40.0);
        let wide = Cap {
            axis: Vec3::Y,
            s2: 0.5f32.sin().powi(2),
        };
        let side = Cap {
            axis: Vec3::new(0.6f32.sin(), 0.6f32.cos(), 0.0),
            s2: 0.45f32.sin().powi(2),
        };
        let i = unbounded(&f, Vec3::Y, Partial::CapFit(mass));
        let total = 1.5 * i;
        let light = |c: Cap| Cap::of_blocked_light(&f, Some(mass), c);
        let both = combine(
            &[(i, light(wide).into()), (i, light(side).into())].into(),
            total,
            OverlapMode::CapOverlap,
        );
        assert!(
            (both - i).abs().max_element() < 1e-3 * i.x,
            "{both} vs {i}: {:?} {:?} {mass} {f:?}",
            light(wide),
            light(side)
        );
        let bounded = combine(
            &[(i, wide.into()), (i, side.into())].into(),
            total,
            OverlapMode::CapOverlap,
        );
        assert!(bounded.x > 1.4 * i.x, "{bounded} vs {i}");
    }
}

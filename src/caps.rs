//! The clamped-cosine integral over a spherical cap: what a cap of sky or of occluder gives a
//! surface, in closed form. Below both the light extraction (`env::lights`, a light's share)
//! and the occlusion math (`shading::occlusion`, which re-exports it), so neither reaches up
//! to the other.

use glam::Vec3A;

use crate::approx;

/// `∫_cap max(0, N·ω) dω` for a cap of `sin²α = s2` whose axis makes `cos β = c` with `N`
/// (Snyder 1996; Lagarde & de Rousiers 2014), exact for every horizon crossing.
pub fn clamped_cap_integral(c: f32, s2: f32) -> f32 {
    clamped_cap_integrals(Vec3A::splat(c), Vec3A::splat(s2)).x
}

/// [`clamped_cap_integral`] in each of three lanes (CapFit's three channels at once).
pub fn clamped_cap_integrals(c: Vec3A, s2: Vec3A) -> Vec3A {
    use std::f32::consts::PI;
    let whole = s2.cmpge(Vec3A::ONE);
    let easy = whole | (c * c).cmpgt(s2);
    // A hemisphere or more, or wholly on one side of the horizon.
    let simple = Vec3A::select(whole, 0.5 * PI * (1.0 + c), PI * s2 * c.max(Vec3A::ZERO));
    if easy.all() {
        return simple;
    }
    // Across the horizon (the easy lanes get a harmless `sin²α` and are replaced below).
    let s2 = Vec3A::select(easy, Vec3A::splat(0.5), s2);
    let st = (1.0 - c * c).max(Vec3A::ZERO).sqrt();
    let x = (1.0 / s2 - 1.0).sqrt();
    let y = Vec3A::select(
        st.cmpgt(Vec3A::ZERO),
        (-x * c / st).clamp(Vec3A::NEG_ONE, Vec3A::ONE),
        Vec3A::ZERO,
    );
    let e = st * (1.0 - y * y).max(Vec3A::ZERO).sqrt();
    let across = ((c * approx::acosv(y) - x * e) * s2 + approx::atan2v(e, x)).max(Vec3A::ZERO);
    Vec3A::select(easy, simple, across)
}

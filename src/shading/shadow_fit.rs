//! Where a light's shadow map lies: over the part of the light's view where a caster's shadow
//! can fall on something, not over every caster. A caster far from everything else (or a ground
//! plane many times the size of what stands on it) would otherwise stretch the map's texels
//! over ground nothing shadows, and every shadow the camera sees would coarsen with it.
//!
//! The fit is made once per scene, from the objects' boxes along the light, so it holds for
//! every view (`fiv watch` orbits without re-preparing): what it leaves out can shadow nothing.

use glam::{Vec2, Vec3};

use crate::env::DiscLight;

/// Where one light's shadow map lies in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowFrame {
    /// Unit direction to the light.
    pub to_light: Vec3,
    /// Texel axes across the map (unit, orthogonal to `to_light` and each other).
    pub u: Vec3,
    pub v: Vec3,
    /// `u·p` and `v·p` at the map's corner.
    pub origin: Vec2,
    /// `to_light · p` on the plane depth is measured from.
    pub near: f32,
    /// Depth range covered (the far plane, for rasterizing).
    pub range: f32,
    /// Texel size, scene units.
    pub texel: f32,
    pub size: u32,
    /// `tan α` of the light.
    pub tan_radius: f32,
    /// Depth tolerance, scene units.
    pub bias: f32,
}

impl ShadowFrame {
    /// Continuous texel coordinates (texel `(i, j)` spans `[i, i+1) × [j, j+1)`) and depth of `p`.
    pub fn project(&self, p: Vec3) -> (Vec2, f32) {
        let t = (Vec2::new(self.u.dot(p), self.v.dot(p)) - self.origin) / self.texel;
        (t, self.near - self.to_light.dot(p))
    }

    /// The world point on the near plane at the centre of texel `(i, j)`: where the ray that
    /// fills it starts (it goes along `-to_light`).
    pub fn texel_origin(&self, i: u32, j: u32) -> Vec3 {
        let a = self.origin.x + (i as f32 + 0.5) * self.texel;
        let b = self.origin.y + (j as f32 + 0.5) * self.texel;
        self.u * a + self.v * b + self.to_light * self.near
    }
}

/// One object seen along a light: its box in the light's axes (`u·p`, `v·p`, `l·p` of its
/// world vertices; `l` points to the light, so a larger `z` is nearer it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightFootprint {
    pub lo: Vec3,
    pub hi: Vec3,
    pub casts_shadows: bool,
    /// Whether it may shadow itself (the scene's `self_shadows`; the ground truth honours it).
    pub self_shadows: bool,
}

/// The axes of `light`'s map: `u` and `v` across it, unit and orthogonal, then the unit
/// direction to the light.
pub fn light_axes(light: &DiscLight) -> [Vec3; 3] {
    let l = light.direction.normalize();
    let helper = if l.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
    let u = helper.cross(l).normalize();
    [u, l.cross(u), l]
}

/// The rectangle `(lo, hi)` across the light (in `u·p`, `v·p`) that holds every caster texel
/// the filter reads where a caster can shadow a receiver; `None` when no caster can shadow
/// anything.
///
/// A caster `C` can shadow a receiver `R` (any object, itself included when it self-shadows)
/// only where their footprints meet, widened by the penumbra's reach `d·tan α` (`d`: how far
/// `C` lies nearer the light than `R` can), and only if some of `C` is nearer the light than
/// some of `R`. Pairs are tested box by box: O(objects²), a few comparisons each.
pub fn shadowed_region(
    tan_radius: f32,
    objects: &[LightFootprint],
    size: u32,
) -> Option<(Vec2, Vec2)> {
    let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for (c, caster) in objects.iter().enumerate() {
        for (r, receiver) in objects.iter().enumerate() {
            if let Some((c_lo, c_hi)) = texels_read(tan_radius, size, (c, caster), (r, receiver)) {
                lo = lo.min(c_lo);
                hi = hi.max(c_hi);
            }
        }
    }
    lo.cmple(hi).all().then_some((lo, hi))
}

/// The casters (indices into `objects`) that can shadow an object that does not shadow itself
/// and is a caster too: what the map's second layer, the nearest caster past such an owner
/// (`light_shadow::ShadowMap`), needs. Any other caster is missing from it only where it
/// could not shadow the owner anyway.
pub fn casters_past_skipped_owners(
    tan_radius: f32,
    objects: &[LightFootprint],
    size: u32,
) -> Vec<usize> {
    let skipped = |r: &LightFootprint| r.casts_shadows && !r.self_shadows;
    (0..objects.len())
        .filter(|&c| {
            objects.iter().enumerate().any(|(r, receiver)| {
                r != c
                    && skipped(receiver)
                    && texels_read(tan_radius, size, (c, &objects[c]), (r, receiver)).is_some()
            })
        })
        .collect()
}

/// Where `caster` can shadow `receiver` (indices `c`, `r` in the scene's objects; itself only
/// when it self-shadows): the caster's texels, across the light, that the receiver's filter
/// reads. `None` where it cannot.
fn texels_read(
    tan_radius: f32,
    size: u32,
    (c, caster): (usize, &LightFootprint),
    (r, receiver): (usize, &LightFootprint),
) -> Option<(Vec2, Vec2)> {
    let finite = |o: &LightFootprint| o.lo.is_finite() && o.hi.is_finite();
    if !caster.casts_shadows || !finite(caster) || !finite(receiver) {
        return None;
    }
    if c == r && !caster.self_shadows {
        return None;
    }
    let depth = caster.hi.z - receiver.lo.z;
    // Itself, an object no deeper along the light than a texel of a map over it alone is
    // flat to the map: the depth bias (a texel) hides any shadow it casts on itself.
    let flat = (caster.hi - caster.lo).truncate().max_element() / size.max(1) as f32;
    if depth <= 0.0 || (c == r && depth <= flat) {
        return None;
    }
    let reach = Vec2::splat(depth * tan_radius.max(0.0));
    let (c_lo, c_hi) = (caster.lo.truncate() - reach, caster.hi.truncate() + reach);
    let (r_lo, r_hi) = (receiver.lo.truncate(), receiver.hi.truncate());
    if c_lo.cmpgt(r_hi).any() || r_lo.cmpgt(c_hi).any() {
        return None;
    }
    // The caster's texels within reach of the receiver: what its filter reads. The receiver's
    // points need no texels of their own (off the map a tap reads empty, as it would over
    // texels no caster covers).
    Some((
        caster.lo.truncate().max(r_lo - reach),
        caster.hi.truncate().min(r_hi + reach),
    ))
}

/// `light`'s map of `size` texels a side: over [`shadowed_region`] of `objects` (footprints
/// along [`light_axes`]), between the depths `depths(lo, hi)` gives for the casters over the
/// map's square `[lo, hi]` (the nearest and farthest `l·p` of the caster triangles that touch
/// it). `None` where nothing can be shadowed.
pub fn fit_frame(
    light: &DiscLight,
    objects: &[LightFootprint],
    depths: impl FnOnce(Vec2, Vec2) -> Option<(f32, f32)>,
    size: u32,
) -> Option<ShadowFrame> {
    let [u, v, l] = light_axes(light);
    let tan_radius = light.radius.tan();
    let (lo, hi) = shadowed_region(tan_radius, objects, size)?;
    // Square texels over the larger span, with room for the filter at the edges.
    let span = (hi - lo).max_element().max(1e-6);
    let texel = span / (size as f32 - 4.0).max(1.0);
    let extent = texel * size as f32;
    let origin = (hi + lo) * 0.5 - Vec2::splat(extent * 0.5);
    // `l·p` grows toward the light: the near plane goes in front of the largest.
    let (z_lo, z_hi) = depths(origin, origin + Vec2::splat(extent))?;
    if !(z_lo.is_finite() && z_hi.is_finite() && z_lo <= z_hi) {
        return None;
    }
    let depth_span = (z_hi - z_lo).max(1e-6);
    let margin = 0.01 * depth_span + texel;
    Some(ShadowFrame {
        to_light: l,
        u,
        v,
        origin,
        near: z_hi + margin,
        range: depth_span + 2.0 * margin,
        texel,
        size,
        tan_radius,
        bias: texel + 1e-5 * span,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(lo: [f32; 3], hi: [f32; 3], casts: bool, own: bool) -> LightFootprint {
        LightFootprint {
            lo: Vec3::from(lo),
            hi: Vec3::from(hi),
            casts_shadows: casts,
            self_shadows: own,
        }
    }

    /// A wide ground under a small caster: the map covers the caster, not the ground.
    #[test]
    fn a_wide_receiver_leaves_the_map_over_the_shadow_that_falls_on_it() {
        let ground = object([-50.0, -50.0, -20.0], [50.0, 50.0, 0.0], true, false);
        let caster = object([-1.0, -1.0, 1.0], [1.0, 1.0, 2.0], true, true);
        let (lo, hi) = shadowed_region(0.01, &[ground, caster], 1024).unwrap();
        // The caster's footprint: the ground's own points need no texels.
        assert_eq!((lo, hi), (Vec2::splat(-1.0), Vec2::splat(1.0)));
    }

    /// The second layer's casters: those that can shadow a caster that does not shadow
    /// itself. Not one wholly behind it, beside it beyond the penumbra, nor the owner itself,
    /// nor what can shadow only self-shadowing objects or non-casters.
    #[test]
    fn the_second_layer_draws_what_can_shadow_a_skipped_owner() {
        let owner = object([-1.0, -1.0, 0.0], [1.0, 1.0, 1.0], true, false);
        let above = object([0.5, 0.5, 2.0], [1.5, 1.5, 3.0], true, true);
        let behind = object([-1.0, -1.0, -3.0], [1.0, 1.0, -2.0], true, true);
        // 0.5 beside it, and its top 2 nearer the light than the owner's bottom: the
        // penumbra reaches 2 tan α across.
        let beside = object([1.5, -1.0, 1.5], [2.5, 1.0, 2.0], true, true);
        let ground = object([-9.0, -9.0, -5.0], [9.0, 9.0, -4.0], false, false);
        // Over the ground alone, which casts nothing.
        let over_others = object([6.0, 6.0, 4.0], [7.0, 7.0, 5.0], true, true);
        let high = object([1.0, 1.0, 3.5], [5.0, 5.0, 3.6], true, false);
        let objects = [owner, above, behind, beside, ground, over_others, high];
        // `high` is itself skipped and over `above`, which it cannot shadow past itself, but
        // it is over the owner too.
        assert_eq!(casters_past_skipped_owners(0.1, &objects, 1024), vec![1, 6]);
        // A wider light's penumbra reaches the owner from beside it.
        assert_eq!(
            casters_past_skipped_owners(0.6, &objects, 1024),
            vec![1, 3, 6]
        );
        // With the owner shadowing itself there is no second layer to draw.
        let mut selfish = objects;
        selfish[0].self_shadows = true;
        selfish[6].self_shadows = true;
        assert!(casters_past_skipped_owners(0.6, &selfish, 1024).is_empty());
    }

    /// Casters that meet nothing, or lie wholly behind what they meet, shadow nothing; one
    /// that may not shadow itself needs no map alone.
    #[test]
    fn what_can_shadow_nothing_gets_no_map() {
        let alone = object([10.0, 10.0, 0.0], [11.0, 11.0, 1.0], true, false);
        assert_eq!(shadowed_region(0.1, &[alone], 1024), None);
        let own = LightFootprint {
            self_shadows: true,
            ..alone
        };
        assert!(shadowed_region(0.1, &[own], 1024).is_some());
        // Far apart across the light: no overlap even widened by the reach.
        let other = object([20.0, 10.0, 0.0], [21.0, 11.0, 1.0], true, false);
        assert_eq!(shadowed_region(0.1, &[alone, other], 1024), None);
        // Overlapping across the light, but the receiver is wholly nearer the light: only it
        // can shadow the other.
        let above = object([10.0, 10.0, 5.0], [11.0, 11.0, 6.0], false, false);
        assert_eq!(shadowed_region(0.1, &[alone, above], 1024), None);
        let above_casts = LightFootprint {
            casts_shadows: true,
            ..above
        };
        assert!(shadowed_region(0.1, &[alone, above_casts], 1024).is_some());
        // A flat caster facing the light cannot shadow itself, nor one a rounding off flat; one
        // deeper than a texel of its own map may.
        let flat = object([0.0, 0.0, 1.0], [4.0, 4.0, 1.0], true, true);
        assert_eq!(shadowed_region(0.1, &[flat], 1024), None);
        let rounded = object([0.0, 0.0, 1.0], [4.0, 4.0, 1.0 + 1e-6], true, true);
        assert_eq!(shadowed_region(0.1, &[rounded], 1024), None);
        let thin = object([0.0, 0.0, 1.0], [4.0, 4.0, 1.0 + 4.0 / 1000.0], true, true);
        assert!(shadowed_region(0.1, &[thin], 1024).is_some());
    }

    /// Within the penumbra's reach of a receiver a caster still counts; beyond it, not.
    #[test]
    fn a_caster_counts_within_its_penumbras_reach_of_a_receiver() {
        let receiver = object([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], false, false);
        // 10 units nearer the light than the receiver's bottom: reach 10 · tan α = 1.0.
        let near = object([1.9, 0.0, 9.0], [3.0, 1.0, 10.0], true, false);
        let far = object([2.1, 0.0, 9.0], [3.0, 1.0, 10.0], true, false);
        let (lo, hi) = shadowed_region(0.1, &[receiver, near], 1024).unwrap();
        // The part of the caster within reach of the receiver.
        assert!(
            (lo - Vec2::new(1.9, 0.0)).abs().max_element() < 1e-5,
            "{lo}"
        );
        assert!(
            (hi - Vec2::new(2.0, 1.0)).abs().max_element() < 1e-5,
            "{hi}"
        );
        assert_eq!(shadowed_region(0.1, &[receiver, far], 1024), None);
        let non_finite = object([f32::NAN, 0.0, 0.0], [1.0, 1.0, 1.0], true, true);
        assert_eq!(shadowed_region(0.1, &[non_finite], 1024), None);
    }
}

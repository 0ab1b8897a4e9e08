//! The orientations a turning object is baked in. A grid or a self-shadow FIV holds the map's
//! light as the object saw it when baked (algorithms.md §1.7): turned with the object, it
//! shades as if the sky had turned too, an error that grows with the angle (0.10 NRMSE at half
//! a turn of the bunny under the Kerner map). So an object whose rotation is keyed is baked at
//! a few orientations along its motion, `fiv.orientation_step` degrees apart, and each frame
//! blends the data of the two nearest ([`blend_weights`]). Blending is exact in the data's
//! own terms: a lookup is linear in the samples, so the blended grid's lookup is the blend of
//! the keys' lookups.

use glam::Quat;

use crate::scene::{ResolvedScene, RotationMode};

/// The angle in radians between two rotations (of `b · a⁻¹`), from its sine and cosine: an
/// `acos` of the dot product loses all precision near 0, where a frame is at a key.
pub fn angle_between(a: Quat, b: Quat) -> f32 {
    let r = b * a.conjugate();
    2.0 * glam::Vec3::new(r.x, r.y, r.z).length().atan2(r.w.abs())
}

/// Orientations `step` radians apart along `rotations` (in the order of time): the first, then
/// each one at least `step` from every orientation kept so far, then the last where it lies
/// more than a quarter step from them (so that a motion shorter than a step is bracketed, not
/// approximated from one end).
pub fn key_orientations(rotations: impl IntoIterator<Item = Quat>, step: f32) -> Vec<Quat> {
    let mut keys: Vec<Quat> = Vec::new();
    let mut last = None;
    let far = |keys: &[Quat], r: Quat, d: f32| keys.iter().all(|&k| angle_between(k, r) >= d);
    for r in rotations {
        let r = r.normalize();
        // The step less a rounding margin: a turntable sampled every 3.75° keys 30° exactly.
        if far(&keys, r, step * (1.0 - 1e-4)) {
            keys.push(r);
        }
        last = Some(r);
    }
    if let Some(r) = last {
        if far(&keys, r, 0.25 * step) {
            keys.push(r);
        }
    }
    keys
}

/// Per object of `scene`, the orientations its grid and self-shadow data are baked in: empty
/// for an object that does not turn (its one frame is `super::frame_of`'s) and for every
/// object under `rotation: Approximate` (baked unrotated, turned with it).
pub fn scene_orientations(scene: &ResolvedScene) -> Vec<Vec<Quat>> {
    let fiv = &scene.desc.fiv;
    let times = scene.sampled_times();
    scene
        .objects
        .iter()
        .map(|o| {
            if fiv.rotation != RotationMode::Exact || !o.turns() {
                return Vec::new();
            }
            let rotations = times.iter().map(|&t| {
                let mut posed = o.clone();
                posed.pose(t);
                posed.transform.to_scale_rotation_translation().1
            });
            key_orientations(rotations, fiv.orientation_step.to_radians())
        })
        .collect()
}

/// The keys blended for rotation `r`, with weights that sum to 1: the nearest two `a`, `b`,
/// weighted `(d_c − d_i) / d_i` by their angles `d_i` from `r`, where `d_c` is the third
/// nearest's angle (infinite with two keys, which is then plain inverse-distance). A key at
/// `r` takes all the weight, so a frame at a baked orientation is that bake; a key's weight
/// falls to 0 as the third nearest comes as near, so the blend never jumps when the nearest
/// two change.
pub fn blend_weights(keys: &[Quat], r: Quat) -> Vec<(usize, f32)> {
    let mut near: Vec<(usize, f32)> = (keys.iter().enumerate())
        .map(|(k, &q)| (k, angle_between(q, r)))
        .collect();
    near.sort_by(|a, b| a.1.total_cmp(&b.1));
    let Some(&(a, da)) = near.first() else {
        return Vec::new();
    };
    if near.len() == 1 || da <= 1e-6 {
        return vec![(a, 1.0)];
    }
    let (b, db) = near[1];
    let dc = near.get(2).map_or(f32::INFINITY, |c| c.1);
    let weight = |d: f32| {
        if dc.is_finite() {
            (dc - d).max(0.0) / d
        } else {
            1.0 / d
        }
    };
    let (wa, wb) = (weight(da), weight(db));
    let total = wa + wb;
    if total <= 0.0 || !total.is_finite() {
        // Three keys at one angle (a turn's exact middle between symmetric keys): any share
        // of the nearest two is as near; halves keep the choice symmetric.
        return vec![(a, 0.5), (b, 0.5)];
    }
    vec![(a, wa / total), (b, wb / total)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaw(deg: f32) -> Quat {
        Quat::from_rotation_y(deg.to_radians())
    }

    #[test]
    fn a_whole_turn_is_keyed_every_step() {
        // A turntable sampled at 24 fps over 4 s: 3.75° a frame, the turn's end the start.
        let keys = key_orientations((0..=96).map(|k| yaw(3.75 * k as f32)), 30f32.to_radians());
        assert_eq!(keys.len(), 12);
        for (k, q) in keys.iter().enumerate() {
            let d = angle_between(*q, yaw(30.0 * k as f32)).to_degrees();
            assert!(d < 1e-2, "key {k} is {d}° from {}°", 30 * k);
        }
    }

    #[test]
    fn a_short_motion_is_bracketed_by_its_ends() {
        let keys = key_orientations((0..=10).map(|k| yaw(k as f32)), 30f32.to_radians());
        assert_eq!(keys.len(), 2);
        assert!(angle_between(keys[1], yaw(10.0)) < 1e-4);
        // Shorter than a quarter step: one key.
        let keys = key_orientations((0..=5).map(|k| yaw(k as f32)), 30f32.to_radians());
        assert_eq!(keys.len(), 1);
    }

    #[test]
    fn weights_are_exact_at_keys_and_continuous_between() {
        let keys: Vec<Quat> = (0..12).map(|k| yaw(30.0 * k as f32)).collect();
        assert_eq!(blend_weights(&keys, yaw(60.0)), vec![(2, 1.0)]);
        // Half way: the two neighbours equally.
        let w = blend_weights(&keys, yaw(45.0));
        assert_eq!(w.len(), 2);
        assert!(
            (w[0].1 - 0.5).abs() < 1e-3 && (w[1].1 - 0.5).abs() < 1e-3,
            "{w:?}"
        );
        // The blend of every key, swept finely, moves by little per step: no jump where the
        // nearest two change (at the keys and half way).
        let blend = |deg: f32| {
            let mut v = [0.0f32; 12];
            for (k, w) in blend_weights(&keys, yaw(deg)) {
                v[k] += w;
            }
            v
        };
        let mut last = blend(0.0);
        for s in 1..=3600 {
            let now = blend(s as f32 * 0.1);
            let change: f32 = now.iter().zip(&last).map(|(a, b)| (a - b).abs()).sum();
            assert!(
                change < 0.02,
                "weights jump by {change} at {}°",
                s as f32 * 0.1
            );
            last = now;
        }
    }

    #[test]
    fn two_keys_interpolate_by_inverse_distance() {
        let keys = [yaw(0.0), yaw(10.0)];
        let w = blend_weights(&keys, yaw(2.5));
        assert_eq!(w[0].0, 0);
        assert!((w[0].1 - 0.75).abs() < 1e-3, "{w:?}");
        assert_eq!(blend_weights(&keys[..1], yaw(40.0)), vec![(0, 1.0)]);
    }
}

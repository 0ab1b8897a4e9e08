//! Keyframe tracks: a value keyed at increasing times and interpolated between them, as
//! glTF 2.0 defines it (§3.11 "Animations", appendix C): `Step` holds a key's value until the
//! next key, `Linear` interpolates (quaternions by shortest-path slerp), `CubicSpline` is the
//! cubic Hermite spline with three values a key (in-tangent, value, out-tangent, the tangents in
//! units per second). Before its first key and after its last a track holds its end value.
//!
//! Plain data and math, below the scene files and the importers that both make tracks: a scene
//! file's keys (`scene::animation`) and a glTF node's channels (`import::gltf`) are the same
//! [`Track`], and an imported part's motion is a [`NodeChain`] of them.

use glam::{Affine3A, Quat, Vec3};
use serde::{Deserialize, Serialize};

/// The largest number of keys one track may hold.
pub const MAX_KEYS: usize = 1 << 20;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
pub enum Interpolation {
    #[default]
    Linear,
    Step,
    CubicSpline,
}

/// What an animation does past the span of its keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
pub enum Extend {
    /// Every track holds its first value before its first key and its last after its last.
    #[default]
    Hold,
    /// The animation loops over the span from its earliest key to its latest.
    Repeat,
}

/// A value a track can key: how it interpolates and what it accepts.
pub trait KeyValue: Copy + std::fmt::Debug {
    /// What a key of this kind must be (`None`: acceptable), for the error message.
    fn problem(&self) -> Option<String>;
    /// What a tangent of this kind must be (finite, at least).
    fn tangent_problem(&self) -> Option<String>;
    fn lerp(a: Self, b: Self, s: f32) -> Self;
    /// `Σ wᵢ vᵢ`, for the spline.
    fn weighted(terms: [(Self, f32); 4]) -> Self;
    /// A spline's result made a value of this kind again (a quaternion renormalised).
    fn settle(self) -> Self {
        self
    }
}

fn finite_problem(values: &[f32]) -> Option<String> {
    (!values.iter().all(|v| v.is_finite())).then(|| "expected finite numbers".to_string())
}

impl KeyValue for [f32; 3] {
    fn problem(&self) -> Option<String> {
        finite_problem(self)
    }
    fn tangent_problem(&self) -> Option<String> {
        finite_problem(self)
    }
    fn lerp(a: Self, b: Self, s: f32) -> Self {
        Vec3::from(a).lerp(Vec3::from(b), s).to_array()
    }
    fn weighted(terms: [(Self, f32); 4]) -> Self {
        terms
            .iter()
            .fold(Vec3::ZERO, |acc, &(v, w)| acc + Vec3::from(v) * w)
            .to_array()
    }
}

/// A quaternion `(x, y, z, w)`, as glTF writes rotations.
impl KeyValue for [f32; 4] {
    fn problem(&self) -> Option<String> {
        finite_problem(self).or_else(|| {
            let q = glam::Vec4::from(*self);
            (q.length() < 1e-6).then(|| {
                "expected a rotation quaternion (x, y, z, w) of non-zero length".to_string()
            })
        })
    }
    fn tangent_problem(&self) -> Option<String> {
        finite_problem(self)
    }
    fn lerp(a: Self, b: Self, s: f32) -> Self {
        let (a, b) = (quat(a), quat(b));
        a.slerp(b, s).to_array()
    }
    fn weighted(terms: [(Self, f32); 4]) -> Self {
        terms
            .iter()
            .fold(glam::Vec4::ZERO, |acc, &(v, w)| {
                acc + glam::Vec4::from(v) * w
            })
            .to_array()
    }
    fn settle(self) -> Self {
        let q = glam::Vec4::from(self);
        // A spline through unit keys stays far from zero; hold a key's length if it does not.
        q.try_normalize().unwrap_or(glam::Vec4::W).to_array()
    }
}

impl KeyValue for f32 {
    fn problem(&self) -> Option<String> {
        finite_problem(&[*self])
    }
    fn tangent_problem(&self) -> Option<String> {
        finite_problem(&[*self])
    }
    fn lerp(a: Self, b: Self, s: f32) -> Self {
        a + (b - a) * s
    }
    fn weighted(terms: [(Self, f32); 4]) -> Self {
        terms.iter().map(|&(v, w)| v * w).sum()
    }
}

/// A unit quaternion from `(x, y, z, w)` (the track checked it is not zero).
pub fn quat(q: [f32; 4]) -> Quat {
    Quat::from_array(q).normalize()
}

/// Keyframes of one value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Track<T> {
    /// Seconds, strictly increasing.
    pub times: Vec<f64>,
    /// One a key, or three a key for `CubicSpline` (in-tangent, value, out-tangent).
    pub values: Vec<T>,
    pub interpolation: Interpolation,
}

impl<T: KeyValue> Track<T> {
    /// A track of `times`, `values` and `interpolation` if they make one, else what is wrong
    /// (worded for the scene file; the importers word it for theirs).
    pub fn new(
        times: Vec<f64>,
        values: Vec<T>,
        interpolation: Interpolation,
    ) -> Result<Track<T>, String> {
        if times.is_empty() {
            return Err("expected at least one key time".into());
        }
        if times.len() > MAX_KEYS {
            return Err(format!("{} keys; expected at most {MAX_KEYS}", times.len()));
        }
        if let Some(k) = times.iter().position(|t| !t.is_finite() || t.abs() > 1e9) {
            return Err(format!(
                "times[{k}] = {}; expected finite seconds within ±1e9",
                times[k]
            ));
        }
        if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
            return Err(format!(
                "times[{k}] = {} follows times[{}] = {}; expected key times that increase",
                times[k],
                k - 1,
                times[k - 1]
            ));
        }
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if values.len() != per_key * times.len() {
            return Err(format!(
                "{} values for {} key times; expected {}{}",
                values.len(),
                times.len(),
                per_key * times.len(),
                if per_key == 3 {
                    " (CubicSpline takes three a key: in-tangent, value, out-tangent)"
                } else {
                    " (one a key)"
                }
            ));
        }
        for (i, v) in values.iter().enumerate() {
            let tangent = per_key == 3 && i % 3 != 1;
            let problem = if tangent {
                v.tangent_problem()
            } else {
                v.problem()
            };
            if let Some(p) = problem {
                return Err(format!("values[{i}] = {v:?}: {p}"));
            }
        }
        Ok(Track {
            times,
            values,
            interpolation,
        })
    }

    /// The time of the first and of the last key.
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// The key value `k` (the middle one of three for a spline).
    fn key(&self, k: usize) -> T {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * k + 1],
            _ => self.values[k],
        }
    }

    /// The track's value at `t` seconds, its end values held outside its keys.
    pub fn at(&self, t: f64) -> T {
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return self.key(0);
        }
        if t >= self.times[n - 1] {
            return self.key(n - 1);
        }
        // The last key at or before `t`: `k + 1` exists, as `t` is before the last key.
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let s = ((t - t0) / dt) as f32;
        match self.interpolation {
            Interpolation::Step => self.key(k),
            Interpolation::Linear => T::lerp(self.key(k), self.key(k + 1), s),
            Interpolation::CubicSpline => {
                // glTF 2.0, appendix C: p(s) = (2s³−3s²+1)v_k + (s³−2s²+s)·dt·b_k
                //   + (−2s³+3s²)v_{k+1} + (s³−s²)·dt·a_{k+1}.
                let (s2, s3) = (s * s, s * s * s);
                let dt = dt as f32;
                let out_tangent = self.values[3 * k + 2];
                let in_tangent = self.values[3 * (k + 1)];
                T::weighted([
                    (self.key(k), 2.0 * s3 - 3.0 * s2 + 1.0),
                    (out_tangent, (s3 - 2.0 * s2 + s) * dt),
                    (self.key(k + 1), -2.0 * s3 + 3.0 * s2),
                    (in_tangent, (s3 - s2) * dt),
                ])
                .settle()
            }
        }
    }
}

/// The rotation of Euler angles in degrees, applied about X, then Y, then Z (the scene's
/// `rotation` field).
pub fn euler_degrees(r: [f32; 3]) -> Quat {
    let [x, y, z] = r.map(f32::to_radians);
    // This product, as the scene's still rotations have always been made: the same bits, so
    // the same cache keys for grids baked in an object's frame.
    Quat::from_rotation_z(z) * Quat::from_rotation_y(y) * Quat::from_rotation_x(x)
}

/// `t` mapped into `span` for `Repeat`; as it is for `Hold` (the tracks hold their ends).
pub fn local_time(t: f64, span: Option<(f64, f64)>, extend: Extend) -> f64 {
    match (extend, span) {
        (Extend::Repeat, Some((a, b))) if b > a => a + (t - a).rem_euclid(b - a),
        _ => t,
    }
}

/// The key times of a track that may be absent.
pub fn times_of<T>(track: &Option<Track<T>>) -> impl Iterator<Item = f64> + '_ {
    track.iter().flat_map(|k| k.times.iter().copied())
}

/// The span from the earliest start to the latest end of `spans` (`None`: no span).
pub fn union(spans: impl IntoIterator<Item = (f64, f64)>) -> Option<(f64, f64)> {
    spans
        .into_iter()
        .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
}

/// One node of an imported hierarchy: its placement as written, and the tracks of one clip
/// that replace parts of it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeKeys {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
    pub translation_keys: Option<Track<[f32; 3]>>,
    pub rotation_keys: Option<Track<[f32; 4]>>,
    pub scale_keys: Option<Track<[f32; 3]>>,
}

impl NodeKeys {
    /// Every key time of its tracks.
    fn key_times(&self) -> impl Iterator<Item = f64> + '_ {
        times_of(&self.translation_keys)
            .chain(times_of(&self.rotation_keys))
            .chain(times_of(&self.scale_keys))
    }

    /// Translation, rotation and scale at `t`.
    fn at(&self, t: f64) -> (Vec3, Quat, Vec3) {
        (
            (self.translation_keys.as_ref()).map_or(self.translation, |k| Vec3::from(k.at(t))),
            (self.rotation_keys.as_ref()).map_or(self.rotation, |k| quat(k.at(t))),
            (self.scale_keys.as_ref()).map_or(self.scale, |k| Vec3::from(k.at(t))),
        )
    }
}

/// How an imported rigid part moves: the chain of nodes from the file's root down to the
/// part's own, each placed relative to its parent, under one clip.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeChain {
    /// Root first.
    pub nodes: Vec<NodeKeys>,
    pub extend: Extend,
}

impl NodeChain {
    /// The span of the chain's keys.
    pub fn span(&self) -> Option<(f64, f64)> {
        union(self.key_times().map(|t| (t, t)))
    }

    /// Every key time of every node (the keys are sorted within a track, not across).
    pub fn key_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.nodes.iter().flat_map(NodeKeys::key_times)
    }

    /// Whether any node of the chain turns.
    pub fn rotates(&self) -> bool {
        self.nodes.iter().any(|n| n.rotation_keys.is_some())
    }

    /// The part's frame in the file's at `t`, and the product of the chain's scales (exact
    /// where each is uniform, which a matrix's decomposition would not be).
    pub fn at(&self, t: f64) -> (Affine3A, Vec3) {
        let t = local_time(t, self.span(), self.extend);
        self.nodes
            .iter()
            .fold((Affine3A::IDENTITY, Vec3::ONE), |(m, s), n| {
                let (translation, rotation, scale) = n.at(t);
                (
                    m * Affine3A::from_scale_rotation_translation(scale, rotation, translation),
                    s * scale,
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track<T: KeyValue>(times: &[f64], values: Vec<T>, i: Interpolation) -> Track<T> {
        Track::new(times.to_vec(), values, i).unwrap()
    }

    #[test]
    fn linear_and_step_keys_against_hand_values() {
        let t = track(
            &[0.0, 2.0, 3.0],
            vec![1.0f32, 5.0, -1.0],
            Interpolation::Linear,
        );
        assert_eq!(t.at(-1.0), 1.0, "held before the first key");
        assert_eq!(t.at(0.5), 2.0);
        assert_eq!(t.at(2.0), 5.0);
        assert_eq!(t.at(2.25), 3.5);
        assert_eq!(t.at(10.0), -1.0, "held after the last key");
        let s = Track {
            interpolation: Interpolation::Step,
            ..t.clone()
        };
        assert_eq!(s.at(1.999), 1.0);
        assert_eq!(s.at(2.0), 5.0);
        assert_eq!(s.at(2.9), 5.0);
        assert_eq!(s.at(3.0), -1.0);
    }

    #[test]
    fn cubic_spline_against_hand_values() {
        let t = track(
            &[1.0, 3.0],
            vec![9.0f32, 0.0, 2.0, 0.0, 1.0, 9.0],
            Interpolation::CubicSpline,
        );
        assert_eq!(t.at(1.0), 0.0);
        assert!((t.at(2.0) - 1.0).abs() < 1e-6, "{}", t.at(2.0));
        assert_eq!(t.at(3.0), 1.0);
        // s = ¼: (2/64 − 3/16 + 1)·0 + (1/64 − 2/16 + ¼)·2·2 + (−2/64 + 3/16)·1 = 0.5625 + 0.15625.
        assert!((t.at(1.5) - 0.71875).abs() < 1e-6, "{}", t.at(1.5));
    }

    #[test]
    fn bad_tracks_say_what_is_wrong() {
        let err = |times: &[f64], values: Vec<[f32; 4]>, i| {
            Track::new(times.to_vec(), values, i).unwrap_err()
        };
        let q = [0.0, 0.0, 0.0, 1.0];
        assert_eq!(
            err(&[0.0, 2.0, 1.0], vec![q; 3], Interpolation::Linear),
            "times[2] = 1 follows times[1] = 2; expected key times that increase"
        );
        assert_eq!(
            err(&[0.0, 1.0], vec![q; 3], Interpolation::Linear),
            "3 values for 2 key times; expected 2 (one a key)"
        );
        assert!(err(&[0.0, 1.0], vec![q; 2], Interpolation::CubicSpline)
            .contains("CubicSpline takes three a key"));
        assert!(err(&[0.0], vec![[0.0; 4]], Interpolation::Linear).contains("non-zero length"));
        assert!(err(&[0.0, f64::NAN], vec![q; 2], Interpolation::Linear).contains("times[1] = NaN"));
        assert!(err(&[], vec![], Interpolation::Step).contains("at least one key"));
        // A tangent may be zero; a key may not.
        let zero = [0.0; 4];
        assert!(Track::new(vec![0.0], vec![zero, q, zero], Interpolation::CubicSpline).is_ok());
    }

    /// A child turning under a moving parent: its frame is the parent's times its own.
    #[test]
    fn a_chain_composes_its_nodes_at_each_time() {
        let parent = NodeKeys {
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::splat(2.0),
            translation_keys: Some(track(
                &[0.0, 1.0],
                vec![[0.0; 3], [4.0, 0.0, 0.0]],
                Interpolation::Linear,
            )),
            ..Default::default()
        };
        let child = NodeKeys {
            translation: Vec3::new(0.0, 1.0, 0.0),
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
            rotation_keys: Some(track(
                &[0.0, 1.0],
                vec![[0.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 0.0]],
                Interpolation::Linear,
            )),
            ..Default::default()
        };
        let chain = NodeChain {
            nodes: vec![parent, child],
            extend: Extend::Hold,
        };
        assert_eq!(chain.span(), Some((0.0, 1.0)));
        assert!(chain.rotates());
        // At ½ s: the parent at x = 2 scaled 2, the child 1 up (2 in the world) and a quarter
        // turn about Y, which takes +X to −Z.
        let (m, s) = chain.at(0.5);
        assert_eq!(s, Vec3::splat(2.0));
        let origin = m.transform_point3(Vec3::ZERO);
        assert!(
            (origin - Vec3::new(2.0, 2.0, 0.0)).length() < 1e-5,
            "{origin}"
        );
        let x = m.transform_vector3(Vec3::X);
        assert!((x - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-5, "{x}");
    }
}

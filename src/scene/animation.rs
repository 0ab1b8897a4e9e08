//! Time in a scene file: the scene's time range, keyframe tracks and their evaluation.
//!
//! A track is `(times: [..], values: [..], interpolation: Linear | Step | CubicSpline)`, the
//! interpolations of glTF 2.0 (§3.11 "Animations", appendix C): `Step` holds a key's value
//! until the next key, `Linear` interpolates (quaternions by shortest-path slerp), and
//! `CubicSpline` is the cubic Hermite spline with three values a key (in-tangent, value,
//! out-tangent, the tangents in units per second). Before its first key and after its last a
//! track holds its end value; an animation that `extend: Repeat`s loops over the span of all
//! its tracks' keys instead.
//!
//! Every check runs while the track is read, so a bad key is reported at its line and column.

use glam::{Quat, Vec3};
use serde::{Deserialize, Deserializer, Serialize};

/// The largest number of keys one track may hold.
pub const MAX_KEYS: usize = 1 << 20;

/// The most frames a scene's time range may hold.
pub const MAX_FRAMES: u64 = 1_000_000;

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

/// `time: (start, end, fps)`: the seconds a scene's animation is rendered and played over, and
/// how many frames a second. Frame `k` is at `start + k / fps`, for `k` from 0 to
/// [`TimeRange::last_frame`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeRange {
    pub start: f64,
    pub end: f64,
    pub fps: f64,
}

impl TimeRange {
    /// The number of the last frame: the last `k` with `start + k / fps <= end` (to a
    /// millionth of a frame, so that `end` itself is a frame where it is one to rounding).
    pub fn last_frame(&self) -> u64 {
        ((self.end - self.start) * self.fps + 1e-6).floor().max(0.0) as u64
    }

    /// The time of frame `k`.
    pub fn time_of(&self, frame: u64) -> f64 {
        self.start + frame as f64 / self.fps
    }
}

impl<'de> Deserialize<'de> for TimeRange {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            #[serde(default)]
            start: f64,
            end: f64,
            #[serde(default = "default_fps")]
            fps: f64,
        }
        let r = Raw::deserialize(d)?;
        let range = TimeRange {
            start: r.start,
            end: r.end,
            fps: r.fps,
        };
        time_range_problem(&range).map_or(Ok(range), |m| {
            Err(serde::de::Error::custom(format!("`time`: {m}")))
        })
    }
}

fn default_fps() -> f64 {
    24.0
}

/// What is wrong with a time range, if anything.
pub fn time_range_problem(r: &TimeRange) -> Option<String> {
    if !(r.start.is_finite() && r.end.is_finite() && r.start.abs() <= 1e9 && r.end.abs() <= 1e9) {
        Some(format!(
            "expected finite `start` and `end` within ±1e9 seconds, found start {} end {}",
            r.start, r.end
        ))
    } else if r.end < r.start {
        Some(format!(
            "expected `end` ≥ `start`, found start {} end {}",
            r.start, r.end
        ))
    } else if !(r.fps.is_finite() && r.fps > 0.0 && r.fps <= 1000.0) {
        Some(format!(
            "expected `fps` from above 0 to 1000 frames a second, found {}",
            r.fps
        ))
    } else if r.last_frame() >= MAX_FRAMES {
        Some(format!(
            "{} frames from {} s to {} s at {} fps; expected at most {MAX_FRAMES}",
            r.last_frame() + 1,
            r.start,
            r.end,
            r.fps
        ))
    } else {
        None
    }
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
        finite_problem(self).or_else(|| {
            (self.iter().any(|c| c.abs() > crate::import::MAX_COORDINATE))
                .then(|| "expected numbers within ±1e8".to_string())
        })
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
fn quat(q: [f32; 4]) -> Quat {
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

impl<'de, T: KeyValue + Deserialize<'de>> Deserialize<'de> for Track<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw<T> {
            times: Vec<f64>,
            values: Vec<T>,
            #[serde(default)]
            interpolation: Interpolation,
        }
        let r = Raw::<T>::deserialize(d)?;
        Track::new(r.times, r.values, r.interpolation).map_err(serde::de::Error::custom)
    }
}

/// `objects[i].animation`: keyed parts of an object's placement. A keyed part replaces the
/// object's own `translation`, `rotation` or `scale`; the others stay as written.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ObjectAnimation {
    pub translation: Option<Track<[f32; 3]>>,
    /// Quaternions `(x, y, z, w)`, slerped.
    pub rotation: Option<Track<[f32; 4]>>,
    /// Euler angles in degrees (X, then Y, then Z, as `rotation` is written), interpolated as
    /// angles, so keys 0° and 360° make a whole turn.
    pub euler: Option<Track<[f32; 3]>>,
    /// A uniform scale: a grid factors a uniform scale out, while a changing non-uniform one
    /// would need a grid for every shape it passes through.
    pub scale: Option<Track<f32>>,
    pub extend: Extend,
}

impl<'de> Deserialize<'de> for ObjectAnimation {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            #[serde(default, deserialize_with = "super::fields::some")]
            translation: Option<Track<[f32; 3]>>,
            #[serde(default, deserialize_with = "super::fields::some")]
            rotation: Option<Track<[f32; 4]>>,
            #[serde(default, deserialize_with = "super::fields::some")]
            euler: Option<Track<[f32; 3]>>,
            #[serde(default, deserialize_with = "super::fields::some")]
            scale: Option<Track<f32>>,
            #[serde(default)]
            extend: Extend,
        }
        let r = Raw::deserialize(d)?;
        if r.rotation.is_some() && r.euler.is_some() {
            return Err(serde::de::Error::custom(
                "`animation` keys both `rotation` and `euler`; expected one of them",
            ));
        }
        if let Some(s) = &r.scale {
            if let Some((k, v)) = s.values.iter().enumerate().find(|(k, v)| {
                let key = s.interpolation != Interpolation::CubicSpline || k % 3 == 1;
                key && !(1e-6..=1e6).contains(*v)
            }) {
                return Err(serde::de::Error::custom(format!(
                    "`animation.scale`: values[{k}] = {v}; expected a uniform scale from 1e-6 \
                     to 1e6"
                )));
            }
        }
        Ok(ObjectAnimation {
            translation: r.translation,
            rotation: r.rotation,
            euler: r.euler,
            scale: r.scale,
            extend: r.extend,
        })
    }
}

/// An object's placement at one time, before it is made a matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    pub translation: Vec3,
    pub rotation: Quat,
    pub scale: Vec3,
}

impl ObjectAnimation {
    /// Whether the animation keys the object's rotation (its grid then turns with it).
    pub fn rotates(&self) -> bool {
        self.rotation.is_some() || self.euler.is_some()
    }

    /// The span of all the tracks' keys.
    pub fn span(&self) -> Option<(f64, f64)> {
        let spans = [
            self.translation.as_ref().map(Track::span),
            self.rotation.as_ref().map(Track::span),
            self.euler.as_ref().map(Track::span),
            self.scale.as_ref().map(Track::span),
        ];
        spans
            .into_iter()
            .flatten()
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    /// `rest` with the keyed parts replaced by their values at `t`.
    pub fn at(&self, t: f64, rest: Placement) -> Placement {
        let t = local_time(t, self.span(), self.extend);
        Placement {
            translation: self
                .translation
                .as_ref()
                .map_or(rest.translation, |k| Vec3::from(k.at(t))),
            rotation: match (&self.rotation, &self.euler) {
                (Some(k), _) => quat(k.at(t)),
                (_, Some(k)) => euler_degrees(k.at(t)),
                _ => rest.rotation,
            },
            scale: self
                .scale
                .as_ref()
                .map_or(rest.scale, |k| Vec3::splat(k.at(t))),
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
fn local_time(t: f64, span: Option<(f64, f64)>, extend: Extend) -> f64 {
    match (extend, span) {
        (Extend::Repeat, Some((a, b))) if b > a => a + (t - a).rem_euclid(b - a),
        _ => t,
    }
}

/// `camera.animation`: keyed `origin`, `target` and `fov`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraAnimation {
    #[serde(default, deserialize_with = "super::fields::some")]
    pub origin: Option<Track<[f32; 3]>>,
    #[serde(default, deserialize_with = "super::fields::some")]
    pub target: Option<Track<[f32; 3]>>,
    /// Full horizontal field of view, degrees.
    #[serde(default, deserialize_with = "super::fields::some")]
    pub fov: Option<Track<f32>>,
    #[serde(default)]
    pub extend: Extend,
}

impl CameraAnimation {
    pub fn span(&self) -> Option<(f64, f64)> {
        [
            self.origin.as_ref().map(Track::span),
            self.target.as_ref().map(Track::span),
            self.fov.as_ref().map(Track::span),
        ]
        .into_iter()
        .flatten()
        .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    /// `(origin, target, fov)` at `t`, the unkeyed ones from `rest`.
    pub fn at(&self, t: f64, rest: ([f32; 3], [f32; 3], f32)) -> ([f32; 3], [f32; 3], f32) {
        let t = local_time(t, self.span(), self.extend);
        (
            self.origin.as_ref().map_or(rest.0, |k| k.at(t)),
            self.target.as_ref().map_or(rest.1, |k| k.at(t)),
            self.fov.as_ref().map_or(rest.2, |k| k.at(t)),
        )
    }
}

/// `environment.animation`: a keyed `intensity`. Every product of the map is linear in its
/// radiance, so a frame at another intensity is the frame at intensity 1 scaled: nothing is
/// baked again. (A keyed `rotation_y` would turn the map under every baked grid: not offered.)
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct EnvironmentAnimation {
    pub intensity: Option<Track<f32>>,
    pub extend: Extend,
}

impl<'de> Deserialize<'de> for EnvironmentAnimation {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            #[serde(default, deserialize_with = "super::fields::some")]
            intensity: Option<Track<f32>>,
            #[serde(default)]
            extend: Extend,
        }
        let r = Raw::deserialize(d)?;
        if let Some(k) = &r.intensity {
            if let Some((i, v)) = k.values.iter().enumerate().find(|(i, v)| {
                let key = k.interpolation != Interpolation::CubicSpline || i % 3 == 1;
                key && !(0.0..=super::MAX_INTENSITY).contains(*v)
            }) {
                return Err(serde::de::Error::custom(format!(
                    "`animation.intensity`: values[{i}] = {v}; expected an intensity from 0 to 1e6"
                )));
            }
        }
        Ok(EnvironmentAnimation {
            intensity: r.intensity,
            extend: r.extend,
        })
    }
}

impl EnvironmentAnimation {
    pub fn span(&self) -> Option<(f64, f64)> {
        self.intensity.as_ref().map(Track::span)
    }

    /// The intensity at `t` (a spline's overshoot kept at 0 and above).
    pub fn intensity_at(&self, t: f64, rest: f32) -> f32 {
        let t = local_time(t, self.span(), self.extend);
        self.intensity
            .as_ref()
            .map_or(rest, |k| k.at(t).clamp(0.0, super::MAX_INTENSITY))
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

    /// glTF's Hermite spline: at s = ½ between v0 = 0 (out-tangent 2) and v1 = 1 (in-tangent
    /// 0) over dt = 2, p = ½·0 + (⅛ − ½ + ½)·2·2 + ½·1 + (⅛ − ¼)·2·0 = 0.5 + 0.5 = 1.0.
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
    fn quaternions_slerp_the_short_way_and_euler_angles_turn_whole() {
        let half = (std::f32::consts::FRAC_PI_4).sin();
        // Identity to 90° about Y; the second key written negated (the same rotation).
        let q = track(
            &[0.0, 1.0],
            vec![[0.0, 0.0, 0.0, 1.0], [0.0, -half, 0.0, -half]],
            Interpolation::Linear,
        );
        let mid = quat(q.at(0.5));
        // An eighth of a turn about Y takes +X to (cos 45°, 0, −sin 45°).
        let x = mid * Vec3::X;
        assert!((x - Vec3::new(half, 0.0, -half)).length() < 1e-5, "{x}");
        let a = ObjectAnimation {
            euler: Some(track(
                &[0.0, 4.0],
                vec![[0.0, 0.0, 0.0], [0.0, 360.0, 0.0]],
                Interpolation::Linear,
            )),
            ..Default::default()
        };
        let rest = Placement {
            translation: Vec3::new(1.0, 2.0, 3.0),
            rotation: Quat::IDENTITY,
            scale: Vec3::splat(2.0),
        };
        let at = |t| a.at(t, rest);
        // A quarter turn about Y at 1 s takes +X to −Z; half a turn at 2 s, to −X.
        let turned = |t: f64| at(t).rotation * Vec3::X;
        assert!(
            (turned(1.0) - Vec3::NEG_Z).length() < 1e-5,
            "{}",
            turned(1.0)
        );
        assert!(
            (turned(2.0) - Vec3::NEG_X).length() < 1e-5,
            "{}",
            turned(2.0)
        );
        assert_eq!(at(1.0).translation, rest.translation, "unkeyed parts kept");
        assert_eq!(at(1.0).scale, rest.scale);
        // The scene's Euler convention: X, then Y, then Z: a vector along +Y turned 90° about
        // X goes to +Z, which 90° about Y takes to +X.
        let e = euler_degrees([90.0, 90.0, 0.0]);
        assert!((e * Vec3::Y - Vec3::X).length() < 1e-6, "{}", e * Vec3::Y);
    }

    #[test]
    fn repeat_loops_over_the_animations_span_and_hold_holds() {
        let mut a = ObjectAnimation {
            translation: Some(track(
                &[1.0, 3.0],
                vec![[0.0; 3], [2.0, 0.0, 0.0]],
                Interpolation::Linear,
            )),
            scale: Some(track(&[1.0, 2.0], vec![1.0, 3.0], Interpolation::Linear)),
            extend: Extend::Repeat,
            ..Default::default()
        };
        let rest = Placement {
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            scale: Vec3::ONE,
        };
        assert_eq!(a.span(), Some((1.0, 3.0)));
        // 4.5 s is 1.5 s into the loop's second turn (2.5 s of the keys): translation 1.5,
        // scale held at its last key, 3.
        let p = a.at(4.5, rest);
        assert_eq!(p.translation.x, 1.5);
        assert_eq!(p.scale, Vec3::splat(3.0));
        // Before the span, too: −0.5 s is 1.5 s of the keys.
        assert_eq!(a.at(-0.5, rest).translation.x, 0.5);
        assert_eq!(a.at(-0.5, rest).scale, Vec3::splat(2.0));
        a.extend = Extend::Hold;
        assert_eq!(a.at(4.5, rest).translation.x, 2.0);
        assert_eq!(a.at(-0.5, rest).translation.x, 0.0);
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

    #[test]
    fn a_time_range_counts_its_frames() {
        let r = TimeRange {
            start: 0.0,
            end: 2.0,
            fps: 24.0,
        };
        assert_eq!(r.last_frame(), 48);
        assert_eq!(r.time_of(24), 1.0);
        // An end a rounding short of a frame still reaches it.
        let r = TimeRange {
            start: 0.1,
            end: 0.1 + 0.3,
            fps: 10.0,
        };
        assert_eq!(r.last_frame(), 3);
        assert!(time_range_problem(&TimeRange { fps: 0.0, ..r }).is_some());
        assert!(time_range_problem(&TimeRange { end: 0.0, ..r }).is_some());
    }
}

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

pub use crate::keyframes::{euler_degrees, Extend, Interpolation, KeyValue, Track, MAX_KEYS};
use crate::keyframes::{local_time, quat, times_of, union};

/// The most frames a scene's time range may hold.
pub const MAX_FRAMES: u64 = 1_000_000;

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
        if let Some(m) = r
            .translation
            .as_ref()
            .and_then(|k| far_key("translation", k))
        {
            return Err(serde::de::Error::custom(m));
        }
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
    /// Whether the animation keys the object's rotation (it is then baked at several orientations).
    pub fn rotates(&self) -> bool {
        self.rotation.is_some() || self.euler.is_some()
    }

    /// The span of all the tracks' keys.
    pub fn span(&self) -> Option<(f64, f64)> {
        union(self.key_times().map(|t| (t, t)))
    }

    /// Every key time of its tracks.
    pub fn key_times(&self) -> impl Iterator<Item = f64> + '_ {
        times_of(&self.translation)
            .chain(times_of(&self.rotation))
            .chain(times_of(&self.euler))
            .chain(times_of(&self.scale))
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

/// What is wrong with a track of positions, if a key lies beyond the coordinates a scene may
/// hold (±[`MAX_COORDINATE`](crate::import::MAX_COORDINATE)).
fn far_key(field: &str, k: &Track<[f32; 3]>) -> Option<String> {
    let limit = crate::import::MAX_COORDINATE;
    let (i, v) = k.values.iter().enumerate().find(|(i, v)| {
        let key = k.interpolation != Interpolation::CubicSpline || i % 3 == 1;
        key && v.iter().any(|c| c.abs() > limit)
    })?;
    Some(format!(
        "`animation.{field}`: values[{i}] = {v:?}; expected numbers within ±1e8"
    ))
}

/// `camera.animation`: keyed `origin`, `target` and `fov`.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct CameraAnimation {
    pub origin: Option<Track<[f32; 3]>>,
    pub target: Option<Track<[f32; 3]>>,
    /// Full horizontal field of view, degrees.
    pub fov: Option<Track<f32>>,
    pub extend: Extend,
}

impl<'de> Deserialize<'de> for CameraAnimation {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            #[serde(default, deserialize_with = "super::fields::some")]
            origin: Option<Track<[f32; 3]>>,
            #[serde(default, deserialize_with = "super::fields::some")]
            target: Option<Track<[f32; 3]>>,
            #[serde(default, deserialize_with = "super::fields::some")]
            fov: Option<Track<f32>>,
            #[serde(default)]
            extend: Extend,
        }
        let r = Raw::deserialize(d)?;
        for (field, k) in [("origin", &r.origin), ("target", &r.target)] {
            if let Some(m) = k.as_ref().and_then(|k| far_key(field, k)) {
                return Err(serde::de::Error::custom(m));
            }
        }
        if let Some(k) = &r.fov {
            if let Some((i, v)) = k.values.iter().enumerate().find(|(i, v)| {
                let key = k.interpolation != Interpolation::CubicSpline || i % 3 == 1;
                key && !(**v > 0.0 && **v < 180.0)
            }) {
                return Err(serde::de::Error::custom(format!(
                    "`animation.fov`: values[{i}] = {v}; expected a field of view in degrees, \
                     0 < fov < 180"
                )));
            }
        }
        Ok(CameraAnimation {
            origin: r.origin,
            target: r.target,
            fov: r.fov,
            extend: r.extend,
        })
    }
}

impl CameraAnimation {
    pub fn span(&self) -> Option<(f64, f64)> {
        union(
            [
                self.origin.as_ref().map(Track::span),
                self.target.as_ref().map(Track::span),
                self.fov.as_ref().map(Track::span),
            ]
            .into_iter()
            .flatten(),
        )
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

/// `environment.animation`: a keyed `intensity` and `rotation_y`. Every product of the map is
/// linear in its radiance, so a frame at another intensity is the frame at intensity 1 scaled;
/// a turn of the map is the scene turned the other way under the map as written ([`MapTurn`]).
/// Nothing of the map is made again for either.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct EnvironmentAnimation {
    pub intensity: Option<Track<f32>>,
    /// Degrees about +Y, as `environment.rotation_y`.
    pub rotation_y: Option<Track<f32>>,
    pub extend: Extend,
}

/// A keyed `rotation_y` as the scene takes it. Turning the map by `δ` about +Y shows what
/// turning every object and the camera by `−δ` about the world's Y axis shows, with the map
/// held at its written `rotation_y`: so every product of the map, and every grid baked in its
/// light, stays valid, and each object turns relative to the map as a keyed rotation does
/// (`fiv.rotation`, docs/animation.md).
#[derive(Debug, Clone, PartialEq)]
pub struct MapTurn {
    pub keys: Track<f32>,
    /// The environment animation's span and extension.
    pub span: Option<(f64, f64)>,
    pub extend: Extend,
    /// `environment.rotation_y` as written: where the map is held.
    pub rest_deg: f32,
}

impl MapTurn {
    /// The turn of the scene at `t`: `−(rotation_y(t) − rest)` about Y.
    pub fn at(&self, t: f64) -> Quat {
        let t = local_time(t, self.span, self.extend);
        Quat::from_rotation_y(-(self.keys.at(t) - self.rest_deg).to_radians())
    }
}

impl<'de> Deserialize<'de> for EnvironmentAnimation {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Raw {
            #[serde(default, deserialize_with = "super::fields::some")]
            intensity: Option<Track<f32>>,
            #[serde(default, deserialize_with = "super::fields::some")]
            rotation_y: Option<Track<f32>>,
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
            rotation_y: r.rotation_y,
            extend: r.extend,
        })
    }
}

impl EnvironmentAnimation {
    pub fn span(&self) -> Option<(f64, f64)> {
        union(
            self.intensity
                .iter()
                .chain(&self.rotation_y)
                .map(Track::span),
        )
    }

    /// The keyed turn of the map, where `rotation_y` is keyed; `rest_deg` is the written one.
    pub fn map_turn(&self, rest_deg: f32) -> Option<MapTurn> {
        Some(MapTurn {
            keys: self.rotation_y.clone()?,
            span: self.span(),
            extend: self.extend,
            rest_deg,
        })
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
    use crate::keyframes::quat;

    fn track<T: KeyValue>(times: &[f64], values: Vec<T>, i: Interpolation) -> Track<T> {
        Track::new(times.to_vec(), values, i).unwrap()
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

    /// glTF's Hermite spline: at s = ½ between v0 = 0 (out-tangent 2) and v1 = 1 (in-tangent
    /// 0) over dt = 2, p = ½·0 + (⅛ − ½ + ½)·2·2 + ½·1 + (⅛ − ¼)·2·0 = 0.5 + 0.5 = 1.0.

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

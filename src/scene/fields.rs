//! What a scene file's fields accept: the defaults serde fills in, and the range checks that run
//! while a field is read, so a bad value is reported at its own line and column with what was
//! expected (and `arg`, the same checks for the command line).

use serde::{Deserialize, Deserializer};

/// The largest number of lights a scene may extract (`environment.lights.max_lights`).
pub const MAX_LIGHTS: u32 = 4;

pub(super) fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
pub(super) fn default_fov() -> f32 {
    45.0
}
pub(super) fn default_size() -> u32 {
    512
}
/// Default cube-map face size: the thesis's 6×32×32.
pub const DEFAULT_CUBE_SIZE: u32 = 32;

pub(super) fn default_cube_size() -> u32 {
    DEFAULT_CUBE_SIZE
}
pub(super) fn one() -> f32 {
    1.0
}
pub(super) fn yes() -> bool {
    true
}

pub(super) fn checked<'de, D: Deserializer<'de>, T: Deserialize<'de> + std::fmt::Debug>(
    d: D,
    ok: impl Fn(&T) -> bool,
    expected: &str,
) -> Result<T, D::Error> {
    let v = T::deserialize(d)?;
    if ok(&v) {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "expected {expected}, found {v:?}"
        )))
    }
}

pub(super) fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(d, |v: &f32| v.is_finite(), "a finite number")
}
pub(super) fn finite3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    checked(
        d,
        |v: &[f32; 3]| v.iter().all(|c| c.is_finite()),
        "three finite numbers",
    )
}
pub(super) fn coordinates<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    checked(
        d,
        |v: &[f32; 3]| {
            v.iter()
                .all(|c| c.is_finite() && c.abs() <= crate::import::MAX_COORDINATE)
        },
        "three numbers within ±1e8",
    )
}
pub(super) fn non_negative<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v >= 0.0,
        "a finite number ≥ 0",
    )
}
pub(super) fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v > 0.0,
        "a finite number > 0",
    )
}
/// `l_white`'s range: the curve divides by its square, so below 1e-3 (or at 0) every pixel came
/// out Inf or NaN, which the PNG showed as black.
pub const L_WHITE_RANGE: std::ops::RangeInclusive<f32> = 1e-3..=1e6;
pub(super) fn l_white<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    checked(
        d,
        |v: &Option<f32>| v.is_none_or(|v| L_WHITE_RANGE.contains(&v)),
        "Some(a number from 0.001 to 1e6) or None",
    )
}
/// The largest environment intensity: with texels up to `MAX_RADIANCE` (1e9) the radiance
/// stays far from f32 overflow (1e20 turned pixels black, 1e37 Inf).
pub const MAX_INTENSITY: f32 = 1e6;
pub(super) fn intensity<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && (0.0..=MAX_INTENSITY).contains(v),
        "an intensity from 0 to 1e6",
    )
}
/// Scale magnitudes outside [1e-6, 1e6] on any axis make triangles vanish or overflow.
pub(super) fn scale_ok(v: glam::Vec3) -> bool {
    v.is_finite()
        && v.abs().cmpge(glam::Vec3::splat(1e-6)).all()
        && v.abs().cmple(glam::Vec3::splat(1e6)).all()
}
pub(super) fn fov<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| *v > 0.0 && *v < 180.0,
        "a field of view in degrees, 0 < fov < 180",
    )
}
/// The largest image width or height, in the scene file and on the command line.
pub const MAX_IMAGE_SIZE: u32 = 16384;

pub(super) fn image_size<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (1..=MAX_IMAGE_SIZE).contains(v),
        "an image size from 1 to 16384 pixels",
    )
}

/// Command-line twins of the scene file's checks, so `--width 0` or `--l-white -1` is refused
/// with the same expectation the scene file states.
pub mod arg {
    use super::MAX_IMAGE_SIZE;

    fn number<T: std::str::FromStr>(s: &str) -> Result<T, String> {
        s.trim()
            .parse()
            .map_err(|_| format!("expected a number, found \"{s}\""))
    }

    pub fn image_size(s: &str) -> Result<u32, String> {
        let v: u64 = number(s)?;
        if (1..=MAX_IMAGE_SIZE as u64).contains(&v) {
            Ok(v as u32)
        } else {
            Err(format!(
                "expected an image size from 1 to {MAX_IMAGE_SIZE} pixels, found {v}"
            ))
        }
    }

    pub fn positive(s: &str) -> Result<f32, String> {
        let v: f32 = number(s)?;
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(format!("expected a finite number > 0, found {v}"))
        }
    }

    pub fn l_white(s: &str) -> Result<f32, String> {
        let v: f32 = number(s)?;
        if super::L_WHITE_RANGE.contains(&v) {
            Ok(v)
        } else {
            Err(format!("expected a number from 0.001 to 1e6, found {v}"))
        }
    }

    pub fn non_negative(s: &str) -> Result<f32, String> {
        let v: f32 = number(s)?;
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(format!("expected a finite number ≥ 0, found {v}"))
        }
    }
}
pub(super) fn share<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v > 0.0 && *v <= 1.0,
        "a share of the irradiance facing a source, 0 < min_share <= 1",
    )
}
pub(super) fn reach_tolerance<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && (0.0..0.5).contains(v),
        "a share of the dimmest unshadowed irradiance, 0 <= reach_tolerance < 0.5",
    )
}
pub(super) fn orientation_step<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && (1.0..=180.0).contains(v),
        "degrees between baked orientations, 1 <= orientation_step <= 180",
    )
}
pub(super) fn shadow_step<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (1..=16).contains(v),
        "a lattice step in pixels from 1 (every pixel) to 16",
    )
}
pub(super) fn shadow_tolerance<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && (0.0..0.5).contains(v),
        "a share of the unshadowed irradiance, 0 <= shadow_tolerance < 0.5",
    )
}
pub(super) fn light_radius<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v > 0.0 && *v <= 45.0,
        "an angular radius in degrees, 0 < max_radius_deg <= 45",
    )
}
pub(super) fn max_lights<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (1..=MAX_LIGHTS).contains(v),
        "a number of lights from 1 to 4",
    )
}
pub(super) fn shadow_map_size<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (64..=8192).contains(v),
        "a shadow-map size from 64 to 8192 texels",
    )
}
pub(super) fn cube_size<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (1..=512).contains(v),
        "a cube face size from 1 to 512",
    )
}
/// An optional section written plainly (`time: (…)`, not `time: Some((…))`): present is `Some`.
pub(super) fn some<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// Written as a plain `(r, g, b)`: present means it overrides the file's materials.
pub(super) fn albedo<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    checked(
        d,
        |v: &[f32; 3]| v.iter().all(|c| (0.0..=1.0).contains(c)),
        "an RGB albedo with each channel in [0, 1]",
    )
    .map(Some)
}
pub(super) fn scales<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (2..=12).contains(v),
        "a number of scales from 2 to 12",
    )
}

//! The scene-file schema (RON), version 1. Every struct rejects unknown fields; everything a
//! simple scene need not say has a default. Range checks run during deserialisation, so a bad
//! value is reported at its own line and column.

use serde::{Deserialize, Deserializer, Serialize};

/// The schema version this build reads.
pub const SCENE_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    pub version: u32,
    pub camera: CameraDesc,
    pub environment: EnvironmentDesc,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
    #[serde(default)]
    pub fiv: FivDesc,
    #[serde(default)]
    pub tonemap: TonemapDesc,
}

/// Pinhole `look_at` camera (conventions.md).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    #[serde(deserialize_with = "coordinates")]
    pub origin: [f32; 3],
    #[serde(deserialize_with = "coordinates")]
    pub target: [f32; 3],
    #[serde(default = "default_up", deserialize_with = "finite3")]
    pub up: [f32; 3],
    /// Full horizontal field of view in degrees, in (0, 180).
    #[serde(default = "default_fov", deserialize_with = "fov")]
    pub fov: f32,
    #[serde(default = "default_size", deserialize_with = "image_size")]
    pub width: u32,
    #[serde(default = "default_size", deserialize_with = "image_size")]
    pub height: u32,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    /// A lat-long `.hdr` or `.exr`, relative to the scene file's folder.
    pub path: String,
    #[serde(default = "one", deserialize_with = "intensity")]
    pub intensity: f32,
    /// Degrees about +Y, right-handed (+Z toward +X).
    #[serde(default, deserialize_with = "finite")]
    pub rotation_y: f32,
    /// Face size n of the 6×n×n cube map the lighting is computed on.
    #[serde(default = "default_cube_size", deserialize_with = "cube_size")]
    pub cube_size: u32,
    /// Dominant sources split from the map and shadowed exactly (env::lights).
    #[serde(default)]
    pub lights: LightsDesc,
}

/// `environment.lights`: whether and how compact bright sources become disc lights.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightsDesc {
    /// `Auto`: keep a region within `max_radius_deg` that gives `min_share` of the irradiance
    /// of a surface facing it; `None`: everything stays in the map (the FIV path alone).
    pub extract: LightExtraction,
    #[serde(deserialize_with = "share")]
    pub min_share: f32,
    #[serde(deserialize_with = "light_radius")]
    pub max_radius_deg: f32,
    #[serde(deserialize_with = "max_lights")]
    pub max_lights: u32,
    /// Texels a side of each light's shadow map.
    #[serde(deserialize_with = "shadow_map_size")]
    pub shadow_map: u32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum LightExtraction {
    Auto,
    None,
}

/// The largest number of lights a scene may extract (the shaders' `MAX_LIGHTS`).
pub const MAX_LIGHTS: u32 = 4;

impl Default for LightsDesc {
    fn default() -> Self {
        LightsDesc {
            extract: LightExtraction::Auto,
            min_share: 0.03,
            max_radius_deg: 10.0,
            max_lights: MAX_LIGHTS,
            shadow_map: 1024,
        }
    }
}

impl std::fmt::Display for LightsDesc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.extract {
            LightExtraction::None => write!(f, "lights=None"),
            LightExtraction::Auto => write!(
                f,
                "lights=Auto(min_share={} max_radius_deg={} max_lights={})",
                self.min_share, self.max_radius_deg, self.max_lights
            ),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// `.gltf`, `.glb`, `.obj` or USD (`.usd`, `.usda`, `.usdc`, `.usdz`), relative to the scene file's folder.
    pub mesh: String,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default, deserialize_with = "coordinates")]
    pub translation: [f32; 3],
    /// Euler angles in degrees, applied about X, then Y, then Z.
    #[serde(default, deserialize_with = "finite3")]
    pub rotation: [f32; 3],
    #[serde(default)]
    pub scale: Scale,
    /// Overrides the mesh file's materials with one RGB albedo; absent, the file's materials
    /// apply (0.8 grey where the file has none).
    #[serde(
        default,
        deserialize_with = "albedo",
        skip_serializing_if = "Option::is_none"
    )]
    pub albedo: Option<[f32; 3]>,
    #[serde(default)]
    pub two_sided: bool,
    #[serde(default = "yes")]
    pub casts_shadows: bool,
    #[serde(default = "yes")]
    pub self_shadows: bool,
}

/// `scale: 2.0` or `scale: (1.0, 2.0, 1.0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

impl Default for Scale {
    fn default() -> Self {
        Scale::Uniform(1.0)
    }
}

impl Scale {
    pub fn as_vec3(self) -> glam::Vec3 {
        match self {
            Scale::Uniform(s) => glam::Vec3::splat(s),
            Scale::PerAxis(s) => glam::Vec3::from(s),
        }
    }
}

impl Serialize for Scale {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Scale::Uniform(v) => v.serialize(s),
            Scale::PerAxis(v) => v.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Uniform(f32),
            PerAxis([f32; 3]),
        }
        let scale = match Either::deserialize(d).map_err(|_| {
            serde::de::Error::custom("expected a number or a triple (x, y, z) for `scale`")
        })? {
            Either::Uniform(s) => Scale::Uniform(s),
            Either::PerAxis(s) => Scale::PerAxis(s),
        };
        if !scale_ok(scale.as_vec3()) {
            return Err(serde::de::Error::custom(format!(
                "expected a scale whose magnitude is from 1e-6 to 1e6 on every axis, found {:?}",
                scale.as_vec3().to_array()
            )));
        }
        Ok(scale)
    }
}

/// FIV settings (used by the FIV renderer; the ground truth ignores them).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct FivDesc {
    /// A preset or explicit size, written `"θxφxρ"`, e.g. `"64x33x30"`; or
    /// `Auto(max_nrmse: X)`: per occluder and map, the smallest preset whose estimated error at
    /// the receivers is at most X.
    pub grid: GridChoice,
    /// Bake only what some receiver can use: no grid for an occluder whose `ρ_max` sphere
    /// touches no other object, no radial shells past the farthest receiver, no self-shadow
    /// FIVs for convex one-sided meshes. `false` bakes every grid in full (to measure the saving).
    pub bake_only_needed: bool,
    pub partial: PartialMode,
    pub overlap: OverlapMode,
    pub spacing: RadialSpacing,
    pub storage: Storage,
    /// `Exact` (the default): each distinct rotation gets its grid and self-shadow data baked
    /// under the sky as that instance sees it (an unrotated instance costs nothing more).
    /// `Approximate` (the thesis): every instance of a mesh shares one grid baked unrotated, so
    /// a rotated instance sees the sky rotated with it — on the accuracy matrix that alone made
    /// a teapot turned 60° under the Kerner map 5× worse (0.118 against 0.023, docs/accuracy.md).
    pub rotation: RotationMode,
    /// How much light an occluder's shadow may lose where it is cut off, as a share of the
    /// dimmest unshadowed irradiance a receiver can have under the map: each occluder reaches
    /// only as far as its grid stores more blocked irradiance than that (its data reach, at most
    /// `ρ_max`), and costs nothing beyond. 0 keeps the whole grid (the full `ρ_max` reach).
    #[serde(deserialize_with = "reach_tolerance")]
    pub reach_tolerance: f32,
    /// The CPU twin shades the occluders' shadows at the corners and middle of blocks
    /// `shadow_step` pixels on a side and blends them between where the blend is good to
    /// `shadow_tolerance`, cutting blocks in four where it is not (`render::cpu::shadow_tiles`);
    /// 1 shades every pixel. The GPU path blends the same way in blocks of at most 4 pixels,
    /// and shades a failing block's pixels one by one (`shaders/fiv_shade.wgsl`).
    #[serde(deserialize_with = "shadow_step")]
    pub shadow_step: u32,
    /// How far a block's blend may miss the shadow at its middle, as a share of the unshadowed
    /// irradiance there, for the pixels between its corners to take the blend.
    #[serde(deserialize_with = "shadow_tolerance")]
    pub shadow_tolerance: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum RotationMode {
    Approximate,
    Exact,
}

impl Default for FivDesc {
    fn default() -> Self {
        FivDesc {
            grid: GridChoice::Fixed(GridSize::DEFAULT),
            bake_only_needed: true,
            partial: PartialMode::CapFit,
            overlap: OverlapMode::CapOverlap,
            spacing: RadialSpacing::Geometric,
            storage: Storage::F32,
            rotation: RotationMode::Exact,
            reach_tolerance: FivDesc::DEFAULT_REACH_TOLERANCE,
            shadow_step: FivDesc::DEFAULT_SHADOW_STEP,
            shadow_tolerance: FivDesc::DEFAULT_SHADOW_TOLERANCE,
        }
    }
}

impl FivDesc {
    /// docs/measurements.md ("Reach from the data"): the image moves by far less than the
    /// frame bench's bound of NRMSE 5e-4 against the full reach.
    pub const DEFAULT_REACH_TOLERANCE: f32 = 1e-3;
    pub const DEFAULT_SHADOW_STEP: u32 = 4;
    pub const DEFAULT_SHADOW_TOLERANCE: f32 = 0.002;
}

/// Samples of an occluder grid in azimuth θ, polar angle φ and radius ρ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GridSize {
    pub theta: u32,
    pub phi: u32,
    pub rho: u32,
}

impl GridSize {
    pub const DEFAULT: GridSize = GridSize {
        theta: 64,
        phi: 33,
        rho: 30,
    };
    /// The thesis's presets.
    pub const PRESETS: [GridSize; 5] = [
        GridSize {
            theta: 32,
            phi: 17,
            rho: 15,
        },
        GridSize {
            theta: 64,
            phi: 33,
            rho: 15,
        },
        GridSize {
            theta: 64,
            phi: 33,
            rho: 30,
        },
        GridSize {
            theta: 128,
            phi: 65,
            rho: 30,
        },
        GridSize {
            theta: 256,
            phi: 129,
            rho: 30,
        },
    ];

    /// Bounds on a grid: 16 times the samples of the largest preset (570 MB at f32), so a typo
    /// is an error, not minutes of baking or an aborted allocation.
    pub const MAX_SAMPLES: u64 = 16 * 256 * 129 * 30;
    pub const MAX_THETA: u32 = 1024;
    pub const MAX_RHO: u32 = 256;

    /// Parses `"θxφxρ"`; φ must be θ/2 + 1 (both poles sampled, equal angular steps).
    pub fn parse(s: &str) -> Result<GridSize, String> {
        let parts: Vec<&str> = s.split(['x', 'X', '×']).collect();
        let bad = || format!("expected a grid size \"θxφxρ\" such as \"64x33x30\", found \"{s}\"");
        let [t, p, r] = parts.as_slice() else {
            return Err(bad());
        };
        let num = |x: &str| x.trim().parse::<u32>().map_err(|_| bad());
        let g = GridSize {
            theta: num(t)?,
            phi: num(p)?,
            rho: num(r)?,
        };
        if g.theta < 4 || !g.theta.is_multiple_of(2) {
            return Err(format!(
                "grid θ must be even and at least 4, found {}",
                g.theta
            ));
        }
        if g.phi != g.theta / 2 + 1 {
            return Err(format!(
                "grid φ must be θ/2 + 1 = {} (poles included), found {}",
                g.theta / 2 + 1,
                g.phi
            ));
        }
        if g.rho < 2 {
            return Err(format!("grid ρ needs at least 2 shells, found {}", g.rho));
        }
        if g.theta > Self::MAX_THETA || g.rho > Self::MAX_RHO || g.samples() > Self::MAX_SAMPLES {
            return Err(format!(
                "grid {s} has {} samples ({:.1} GB at f32); expected θ ≤ {}, ρ ≤ {} and at most \
                 {} samples (16 times the largest preset, 256x129x30)",
                g.samples(),
                (g.samples() * 36) as f64 / 1e9,
                Self::MAX_THETA,
                Self::MAX_RHO,
                Self::MAX_SAMPLES
            ));
        }
        Ok(g)
    }

    pub fn samples(&self) -> u64 {
        self.theta as u64 * self.phi as u64 * self.rho as u64
    }
}

impl Serialize for GridSize {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl std::fmt::Display for GridSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}x{}", self.theta, self.phi, self.rho)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum PartialMode {
    RawDot,
    CapClip,
    /// CapClip with the blocked light's own cap: grids also store the blocked radiance
    /// `Σ L Δω` per sample (12 floats, 48 B at f32), and the cap is fitted to it (along the
    /// FIV, as wide as the ratio `|FIV| / Σ L Δω` implies) instead of taken as the bounding
    /// sphere's, with its light assumed uniform.
    CapFit,
}

impl PartialMode {
    /// Whether grids need the blocked radiance (the extra RGB scalar) for this mode.
    pub fn needs_mass(self) -> bool {
        self == PartialMode::CapFit
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum OverlapMode {
    None,
    CapOverlap,
    Multiplicative,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum RadialSpacing {
    Linear,
    Geometric,
    InverseDistance,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum Storage {
    F32,
    F16,
}

/// Tone mapping of the rendered frame for the PNG output (Reinhard et al. 2002, and the selective
/// operator of the thesis).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TonemapDesc {
    pub operator: TonemapOperator,
    /// Reinhard's key `a` (middle grey the log-average maps to).
    #[serde(deserialize_with = "positive")]
    pub key: f32,
    /// Scaled luminance mapped to white by the global curve; `None` is `L/(1+L)`.
    #[serde(deserialize_with = "l_white")]
    pub l_white: Option<f32>,
    /// Local operator: sharpening `φ`.
    #[serde(deserialize_with = "positive")]
    pub phi: f32,
    /// Local operator: activity threshold `ε`.
    #[serde(deserialize_with = "positive")]
    pub epsilon: f32,
    /// Local operator: number of scales (from 1 px, ratio 1.6).
    #[serde(deserialize_with = "scales")]
    pub scales: u32,
    /// Selective: which detector picks the tiles of the local operator.
    pub detector: TonemapDetector,
    /// Selective, departure detector: the display-value departure from the local result
    /// tolerated where the global curve is kept.
    #[serde(deserialize_with = "non_negative")]
    pub tolerance: f32,
    /// Selective, Sobel detector: gradient threshold in log10 luminance per pixel.
    #[serde(deserialize_with = "non_negative")]
    pub threshold: f32,
    /// Selective, Sobel detector: mask dilation radius in pixels.
    pub dilate: u32,
    /// Selective, Sobel detector: mask feather σ in pixels.
    #[serde(deserialize_with = "non_negative")]
    pub feather: f32,
}

impl Default for TonemapDesc {
    fn default() -> Self {
        TonemapDesc {
            operator: TonemapOperator::Global,
            key: 0.18,
            l_white: None,
            phi: 8.0,
            epsilon: 0.05,
            scales: 8,
            detector: TonemapDetector::Departure,
            tolerance: 0.02,
            // Tuned on the shipped photographs (docs/measurements.md, `cargo bench --bench
            // tonemap`): strong edges only, dilated by about half the largest surround.
            threshold: 0.5,
            dilate: 12,
            feather: 6.0,
        }
    }
}

/// The selective operator's detector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum TonemapDetector {
    /// Where the local result is predicted (on a reduced image) to depart from the global curve.
    Departure,
    /// The thesis's: where a Sobel edge detector on log luminance finds contrast.
    Sobel,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum TonemapOperator {
    /// Reinhard et al. 2002, global operator.
    Global,
    /// Reinhard et al. 2002, local dodging-and-burning operator.
    Local,
    /// The local operator where an edge detector finds contrast, the global curve elsewhere.
    Selective,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    45.0
}
fn default_size() -> u32 {
    512
}
/// Default cube-map face size: the thesis's 6×32×32.
pub const DEFAULT_CUBE_SIZE: u32 = 32;

fn default_cube_size() -> u32 {
    DEFAULT_CUBE_SIZE
}
fn one() -> f32 {
    1.0
}
fn yes() -> bool {
    true
}

fn checked<'de, D: Deserializer<'de>, T: Deserialize<'de> + std::fmt::Debug>(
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

fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(d, |v: &f32| v.is_finite(), "a finite number")
}
fn finite3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    checked(
        d,
        |v: &[f32; 3]| v.iter().all(|c| c.is_finite()),
        "three finite numbers",
    )
}
fn coordinates<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    checked(
        d,
        |v: &[f32; 3]| {
            v.iter()
                .all(|c| c.is_finite() && c.abs() <= crate::import::MAX_COORDINATE)
        },
        "three numbers within ±1e8",
    )
}
fn non_negative<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v >= 0.0,
        "a finite number ≥ 0",
    )
}
fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v > 0.0,
        "a finite number > 0",
    )
}
/// `l_white`'s range: the curve divides by its square, so below 1e-3 (or at 0) every pixel came
/// out Inf or NaN, which the PNG showed as black.
pub const L_WHITE_RANGE: std::ops::RangeInclusive<f32> = 1e-3..=1e6;
fn l_white<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    checked(
        d,
        |v: &Option<f32>| v.is_none_or(|v| L_WHITE_RANGE.contains(&v)),
        "Some(a number from 0.001 to 1e6) or None",
    )
}
/// The largest environment intensity: with texels up to `MAX_RADIANCE` (1e9) the radiance
/// stays far from f32 overflow (1e20 turned pixels black, 1e37 Inf).
pub const MAX_INTENSITY: f32 = 1e6;
fn intensity<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && (0.0..=MAX_INTENSITY).contains(v),
        "an intensity from 0 to 1e6",
    )
}
/// Scale magnitudes outside [1e-6, 1e6] on any axis make triangles vanish or overflow.
fn scale_ok(v: glam::Vec3) -> bool {
    v.is_finite()
        && v.abs().cmpge(glam::Vec3::splat(1e-6)).all()
        && v.abs().cmple(glam::Vec3::splat(1e6)).all()
}
fn fov<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| *v > 0.0 && *v < 180.0,
        "a field of view in degrees, 0 < fov < 180",
    )
}
/// The largest image width or height, in the scene file and on the command line.
pub const MAX_IMAGE_SIZE: u32 = 16384;

fn image_size<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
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
fn share<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v > 0.0 && *v <= 1.0,
        "a share of the irradiance facing a source, 0 < min_share <= 1",
    )
}
fn reach_tolerance<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && (0.0..0.5).contains(v),
        "a share of the dimmest unshadowed irradiance, 0 <= reach_tolerance < 0.5",
    )
}
fn shadow_step<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (1..=16).contains(v),
        "a lattice step in pixels from 1 (every pixel) to 16",
    )
}
fn shadow_tolerance<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && (0.0..0.5).contains(v),
        "a share of the unshadowed irradiance, 0 <= shadow_tolerance < 0.5",
    )
}
fn light_radius<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    checked(
        d,
        |v: &f32| v.is_finite() && *v > 0.0 && *v <= 45.0,
        "an angular radius in degrees, 0 < max_radius_deg <= 45",
    )
}
fn max_lights<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (1..=MAX_LIGHTS).contains(v),
        "a number of lights from 1 to 4",
    )
}
fn shadow_map_size<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (64..=8192).contains(v),
        "a shadow-map size from 64 to 8192 texels",
    )
}
fn cube_size<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (1..=512).contains(v),
        "a cube face size from 1 to 512",
    )
}
/// Written as a plain `(r, g, b)`: present means it overrides the file's materials.
fn albedo<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    checked(
        d,
        |v: &[f32; 3]| v.iter().all(|c| (0.0..=1.0).contains(c)),
        "an RGB albedo with each channel in [0, 1]",
    )
    .map(Some)
}
fn scales<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    checked(
        d,
        |v: &u32| (2..=12).contains(v),
        "a number of scales from 2 to 12",
    )
}
/// `fiv.grid`: a fixed size or an error target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GridChoice {
    Fixed(GridSize),
    Auto { max_nrmse: f32 },
}

impl GridChoice {
    /// The fixed size, if it is one.
    pub fn fixed(&self) -> Option<GridSize> {
        match self {
            GridChoice::Fixed(g) => Some(*g),
            GridChoice::Auto { .. } => None,
        }
    }
}

impl std::fmt::Display for GridChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GridChoice::Fixed(g) => write!(f, "{g}"),
            GridChoice::Auto { max_nrmse } => write!(f, "Auto(max_nrmse: {max_nrmse})"),
        }
    }
}

impl Serialize for GridChoice {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            GridChoice::Fixed(g) => g.serialize(s),
            GridChoice::Auto { max_nrmse } => {
                use serde::ser::SerializeStructVariant;
                let mut v = s.serialize_struct_variant("GridChoice", 1, "Auto", 1)?;
                v.serialize_field("max_nrmse", max_nrmse)?;
                v.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for GridChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<GridChoice, D::Error> {
        struct Choice;
        const EXPECTED: &str = "a grid size such as \"64x33x30\" or Auto(max_nrmse: 0.01)";
        fn target<E: serde::de::Error>(v: f64) -> Result<GridChoice, E> {
            if v.is_finite() && v > 0.0 {
                Ok(GridChoice::Auto {
                    max_nrmse: v as f32,
                })
            } else {
                Err(E::custom(format!(
                    "Auto's max_nrmse must be positive, found {v}"
                )))
            }
        }
        impl<'de> serde::de::Visitor<'de> for Choice {
            type Value = GridChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<GridChoice, E> {
                GridSize::parse(v).map(GridChoice::Fixed).map_err(E::custom)
            }
            // RON reads `Auto(max_nrmse: X)` as a named struct when the type is not known.
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<GridChoice, A::Error> {
                let mut value = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key != "max_nrmse" {
                        return Err(serde::de::Error::custom(format!(
                            "unknown field `{key}` of Auto, expected `max_nrmse`"
                        )));
                    }
                    value = Some(map.next_value::<f64>()?);
                }
                match value {
                    Some(v) => target(v),
                    None => Err(serde::de::Error::custom("Auto needs `max_nrmse`")),
                }
            }
            fn visit_enum<A: serde::de::EnumAccess<'de>>(
                self,
                data: A,
            ) -> Result<GridChoice, A::Error> {
                use serde::de::VariantAccess;
                let (name, variant): (String, _) = data.variant()?;
                if name != "Auto" {
                    return Err(serde::de::Error::custom(format!(
                        "expected {EXPECTED}, found {name}"
                    )));
                }
                variant.struct_variant(&["max_nrmse"], self)
            }
        }
        d.deserialize_any(Choice)
    }
}

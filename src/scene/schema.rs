//! The scene-file schema (RON), version 1. Every struct rejects unknown fields; everything a
//! simple scene need not say has a default. Range checks (`fields`) run during deserialisation, so a bad
//! value is reported at its own line and column.

use serde::{Deserialize, Deserializer, Serialize};

use super::animation::{CameraAnimation, EnvironmentAnimation, ObjectAnimation, TimeRange};
use super::fields::*;
use super::grid_size::{GridChoice, GridSize};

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
    /// The seconds the scene's animation covers (`scene::animation`); absent, the span of its
    /// keys at 24 fps, or a still scene where nothing is keyed.
    #[serde(
        default,
        deserialize_with = "some",
        skip_serializing_if = "Option::is_none"
    )]
    pub time: Option<TimeRange>,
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
    /// Keyed `origin`, `target` and `fov`.
    #[serde(
        default,
        deserialize_with = "some",
        skip_serializing_if = "Option::is_none"
    )]
    pub animation: Option<CameraAnimation>,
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
    /// A keyed `intensity` (which then replaces `intensity`).
    #[serde(
        default,
        deserialize_with = "some",
        skip_serializing_if = "Option::is_none"
    )]
    pub animation: Option<EnvironmentAnimation>,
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
    /// Keyed translation, rotation and scale, replacing the fields above that they key.
    #[serde(
        default,
        deserialize_with = "some",
        skip_serializing_if = "Option::is_none"
    )]
    pub animation: Option<ObjectAnimation>,
    /// Which of the mesh file's animations plays (a glTF animation, by its name or its index
    /// from 0); absent, the first. Its keyed nodes move under the object's own placement.
    #[serde(
        default,
        deserialize_with = "some",
        skip_serializing_if = "Option::is_none"
    )]
    pub clip: Option<Clip>,
}

/// `clip: "Walk"` or `clip: 2`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Clip {
    Index(u32),
    Name(String),
}

impl std::fmt::Display for Clip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Clip::Index(i) => write!(f, "{i}"),
            Clip::Name(n) => write!(f, "\"{n}\""),
        }
    }
}

impl Serialize for Clip {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Clip::Index(i) => i.serialize(s),
            Clip::Name(n) => n.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Clip {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Index(u32),
            Name(String),
        }
        Ok(
            match Either::deserialize(d).map_err(|_| {
                serde::de::Error::custom(
                    "expected an animation's name (\"Walk\") or its index from 0 for `clip`",
                )
            })? {
                Either::Index(i) => Clip::Index(i),
                Either::Name(n) => Clip::Name(n),
            },
        )
    }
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
    /// Degrees between the orientations an object whose rotation is keyed is baked in under
    /// `rotation: Exact`: its grid and self-shadow data are baked at orientations this far
    /// apart along its motion, and each frame blends the two nearest (`assets::orientations`).
    /// Under `Approximate` it is baked once, unrotated, and turns with the object.
    #[serde(deserialize_with = "orientation_step")]
    pub orientation_step: f32,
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
            orientation_step: FivDesc::DEFAULT_ORIENTATION_STEP,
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
    /// docs/animation.md ("Turning objects"): the step chosen by measuring the bunny's
    /// turntable against the ground truth at several steps.
    pub const DEFAULT_ORIENTATION_STEP: f32 = 15.0;
    pub const DEFAULT_SHADOW_TOLERANCE: f32 = 0.002;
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

//! Environment processing: lat-long map → world-space radiance cube map with exact solid angles,
//! its irradiance cube map `E(N)` and `FIV_tot` (algorithms.md §1.3). Plain CPU data.
//!
//! Direction conventions (conventions.md): a direction points from the scene to the sky;
//! `u = atan2(d.x, −d.z) / 2π` wrapped to `[0, 1)`, `v = acos(d.y) / π`.

mod cubemap;
pub mod ground;
pub mod horizon;
mod irradiance;
pub mod lights;

use std::sync::Arc;

use glam::{Quat, Vec3};

pub use cubemap::{
    direction_to_face, face_direction, latlong_widest_sin, rect_solid_angle, resample_latlong,
    CubeLayout, CubeMap,
};
pub use irradiance::{fiv_total, irradiance, irradiance_cube, weighted_radiance};
pub use lights::{extract_lights, extract_lights_above_horizon, DiscLight, Extraction};

use crate::import::LatLongMap;

/// Face size of the irradiance cube map `E(N)`. `E` is the radiance convolved with a clamped
/// cosine, so it is smooth: finer faces cost `O(n⁴)` to build and change nothing visible.
pub const IRRADIANCE_CUBE_SIZE: usize = 32;

/// A fullsphere irradiance vector: one 3-vector per colour channel, `[R, G, B]`; its 9 floats are
/// laid out `[Rx, Ry, Rz, Gx, Gy, Gz, Bx, By, Bz]`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Fiv(pub [Vec3; 3]);

impl std::ops::Sub for Fiv {
    type Output = Fiv;
    fn sub(self, o: Fiv) -> Fiv {
        Fiv([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}

impl std::ops::Add for Fiv {
    type Output = Fiv;
    fn add(self, o: Fiv) -> Fiv {
        Fiv([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl std::ops::Mul<f32> for Fiv {
    type Output = Fiv;
    fn mul(self, k: f32) -> Fiv {
        Fiv(self.0.map(|c| c * k))
    }
}

impl Fiv {
    /// Length of each channel's vector.
    pub fn lengths(&self) -> Vec3 {
        Vec3::new(self.0[0].length(), self.0[1].length(), self.0[2].length())
    }

    /// The 9 floats `[Rx, Ry, Rz, Gx, Gy, Gz, Bx, By, Bz]`.
    pub fn to_array(&self) -> [f32; 9] {
        let [r, g, b] = self.0;
        [r.x, r.y, r.z, g.x, g.y, g.z, b.x, b.y, b.z]
    }

    pub fn from_array(a: [f32; 9]) -> Fiv {
        Fiv([
            Vec3::new(a[0], a[1], a[2]),
            Vec3::new(a[3], a[4], a[5]),
            Vec3::new(a[6], a[7], a[8]),
        ])
    }

    /// The signed irradiance `N · FIV` per channel.
    pub fn dot(&self, n: Vec3) -> Vec3 {
        Vec3::new(self.0[0].dot(n), self.0[1].dot(n), self.0[2].dot(n))
    }
}

// The lat-long convention belongs to the map (import reads it); re-exported here, where the
// lighting uses it.
pub use crate::import::{direction_to_latlong, latlong_to_direction};

/// How the scene places the map: `rotation_y` degrees about +Y (+Z toward +X), times `intensity`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvPlacement {
    pub rotation_y_deg: f32,
    pub intensity: f32,
}

impl EnvPlacement {
    /// Map space → world space.
    pub fn to_world(&self) -> Quat {
        Quat::from_rotation_y(self.rotation_y_deg.to_radians())
    }
}

/// Everything lighting needs from one environment, in world orientation.
#[derive(Debug, Clone)]
pub struct EnvLighting {
    pub layout: Arc<CubeLayout>,
    /// World-space radiance (intensity applied).
    pub radiance: CubeMap,
    /// `L_t Δω_t` per texel.
    pub weighted: Vec<Vec3>,
    /// `E(N)` on a `6 × min(n, IRRADIANCE_CUBE_SIZE)²` cube map.
    pub irradiance: CubeMap,
    pub fiv_total: Fiv,
    /// The full-resolution map, for what the camera sees directly (lights included).
    pub background: Arc<LatLongMap>,
    /// The map the cube, `E(N)`, `FIV_tot` and the grids are made from: `background` without
    /// the extracted lights' excess (the same map when nothing was extracted).
    pub source: Arc<LatLongMap>,
    /// The extracted lights, world space, intensity applied: they add to the FIV path's
    /// irradiance, shadowed by their own technique (render::*::lights).
    pub lights: Vec<DiscLight>,
    pub placement: EnvPlacement,
    /// Whether `source` is the map cut below the horizon for a scene's ground
    /// ([`horizon`]): the ground truth, which traces the ground, integrates the uncut map
    /// ([`EnvLighting::traced`]).
    pub below_horizon_cut: bool,
    /// The sky past the edge of the scene's ground, which the cut map leaves out
    /// ([`ground::GroundSky`]); set by the pipeline, which knows the ground.
    pub ground: Option<Arc<ground::GroundSky>>,
    /// `placement`'s rotation from the world back to the map, worked out once: every
    /// background pixel turns its ray by it.
    map_from_world: Quat,
}

/// How a map is split: the map the FIV path sees and the lights taken out of it (map space).
#[derive(Debug, Clone)]
pub struct LightSplit {
    pub residual: Arc<LatLongMap>,
    pub lights: Vec<DiscLight>,
    /// Whether it was split from the map cut below the horizon ([`horizon::above_horizon`]).
    pub below_horizon_cut: bool,
}

impl LightSplit {
    /// No lights: the whole map is the FIV path's.
    pub fn none(map: &Arc<LatLongMap>) -> LightSplit {
        LightSplit {
            residual: map.clone(),
            lights: Vec::new(),
            below_horizon_cut: false,
        }
    }

    /// The lights in world orientation, with the scene's intensity.
    pub fn placed_lights(&self, placement: EnvPlacement) -> Vec<DiscLight> {
        self.lights
            .iter()
            .map(|l| l.placed(placement.to_world(), placement.intensity))
            .collect()
    }

    pub fn from_extraction(map: &Arc<LatLongMap>, e: &Extraction) -> LightSplit {
        match &e.residual {
            Some(r) => LightSplit {
                residual: Arc::new(r.clone()),
                lights: e.lights.clone(),
                below_horizon_cut: false,
            },
            None => Self::none(map),
        }
    }
}

impl EnvLighting {
    /// The whole map as one environment (no lights split off).
    pub fn new(map: Arc<LatLongMap>, placement: EnvPlacement, cube_size: usize) -> EnvLighting {
        let split = LightSplit::none(&map);
        Self::split(map, &split, placement, cube_size)
    }

    /// `background` lit as `split` says: the cube from its residual map, plus its lights.
    pub fn split(
        background: Arc<LatLongMap>,
        split: &LightSplit,
        placement: EnvPlacement,
        cube_size: usize,
    ) -> EnvLighting {
        let layout = Arc::new(CubeLayout::new(cube_size));
        let radiance = resample_latlong(
            &split.residual,
            placement.to_world(),
            placement.intensity,
            &layout,
        );
        let lights = split.placed_lights(placement);
        let mut env = Self::from_cube(
            radiance,
            layout,
            background,
            split.residual.clone(),
            lights,
            placement,
        );
        env.below_horizon_cut = split.below_horizon_cut;
        env
    }

    /// Lighting from a radiance cube map that is already in world orientation.
    fn from_cube(
        radiance: CubeMap,
        layout: Arc<CubeLayout>,
        background: Arc<LatLongMap>,
        source: Arc<LatLongMap>,
        lights: Vec<DiscLight>,
        placement: EnvPlacement,
    ) -> EnvLighting {
        let weighted = weighted_radiance(&radiance, &layout);
        let out_layout = CubeLayout::new(layout.n.min(IRRADIANCE_CUBE_SIZE));
        let irradiance = irradiance_cube(&weighted, &layout, &out_layout);
        let fiv_total = fiv_total(&weighted, &layout);
        EnvLighting {
            layout,
            radiance,
            weighted,
            irradiance,
            fiv_total,
            background,
            source,
            lights,
            placement,
            below_horizon_cut: false,
            ground: None,
            map_from_world: placement.to_world().inverse(),
        }
    }

    /// Lighting from already computed (for example cached) parts.
    pub fn from_parts(
        radiance: CubeMap,
        irradiance: CubeMap,
        fiv_total: Fiv,
        background: Arc<LatLongMap>,
        split: &LightSplit,
        placement: EnvPlacement,
    ) -> EnvLighting {
        let layout = Arc::new(CubeLayout::new(radiance.n));
        let weighted = weighted_radiance(&radiance, &layout);
        EnvLighting {
            layout,
            radiance,
            weighted,
            irradiance,
            fiv_total,
            background,
            source: split.residual.clone(),
            lights: split.placed_lights(placement),
            placement,
            below_horizon_cut: split.below_horizon_cut,
            ground: None,
            map_from_world: placement.to_world().inverse(),
        }
    }

    /// The lighting the ground truth integrates, which traces every surface the ground
    /// included: `self`, or where the FIV path's map was cut below the horizon, the same lights
    /// over the residual with the sky below the horizon put back (at the cube's resolution).
    pub fn traced(&self) -> std::borrow::Cow<'_, EnvLighting> {
        if !self.below_horizon_cut {
            return std::borrow::Cow::Borrowed(self);
        }
        let below = horizon::below_horizon(&self.background);
        let residual = Arc::new(horizon::sum(&self.source, &below));
        let layout = Arc::new(CubeLayout::new(self.layout.n));
        let radiance = resample_latlong(
            &residual,
            self.placement.to_world(),
            self.placement.intensity,
            &layout,
        );
        std::borrow::Cow::Owned(Self::from_cube(
            radiance,
            layout,
            self.background.clone(),
            residual,
            self.lights.clone(),
            self.placement,
        ))
    }

    /// The whole map as one environment, lights folded back in: what the ground truth
    /// integrates. `self` when nothing was split off.
    pub fn whole(&self, cube_size: usize) -> std::borrow::Cow<'_, EnvLighting> {
        if self.lights.is_empty() && cube_size == self.layout.n {
            std::borrow::Cow::Borrowed(self)
        } else {
            std::borrow::Cow::Owned(EnvLighting::new(
                self.background.clone(),
                self.placement,
                cube_size,
            ))
        }
    }

    /// The same lighting expressed in the frame of an object turned by `frame` (object → world):
    /// direction `d` of the result is world direction `frame · d`. What an occluder grid of a
    /// rotated instance is baked under, so the lookup's rotation back to world is exact.
    pub fn in_frame(&self, frame: Quat) -> EnvLighting {
        let layout = Arc::new(CubeLayout::new(self.layout.n));
        let to_frame = frame.inverse() * self.placement.to_world();
        let radiance = resample_latlong(&self.source, to_frame, self.placement.intensity, &layout);
        let lights = self
            .lights
            .iter()
            .map(|l| l.placed(frame.inverse(), 1.0))
            .collect();
        let mut env = Self::from_cube(
            radiance,
            layout,
            self.background.clone(),
            self.source.clone(),
            lights,
            self.placement,
        );
        env.below_horizon_cut = self.below_horizon_cut;
        env
    }

    /// Radiance of the sky seen along world direction `d` (full-resolution map, bilinear).
    pub fn background(&self, d: Vec3) -> Vec3 {
        let map_dir = self.map_from_world * d;
        self.background.sample(map_dir) * self.placement.intensity
    }

    /// `Σ_t L_t Δω_t`, the map's total power per unit area over the sphere (per channel).
    pub fn total_energy(&self) -> Vec3 {
        self.weighted.iter().copied().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform_map(w: usize, h: usize, value: f32) -> Arc<LatLongMap> {
        Arc::new(LatLongMap::from_texels(
            w,
            h,
            vec![Vec3::splat(value); w * h],
        ))
    }

    const NO_ROTATION: EnvPlacement = EnvPlacement {
        rotation_y_deg: 0.0,
        intensity: 1.0,
    };

    #[test]
    fn latlong_mapping_follows_conventions() {
        let cases = [
            (-Vec3::Z, 0.0, 0.5),
            (Vec3::X, 0.25, 0.5),
            (Vec3::Z, 0.5, 0.5),
            (-Vec3::X, 0.75, 0.5),
        ];
        for (d, u, v) in cases {
            let (gu, gv) = direction_to_latlong(d);
            assert!(
                (gu - u).abs() < 1e-6 && (gv - v).abs() < 1e-6,
                "{d}: {gu} {gv}"
            );
            assert!(latlong_to_direction(u, v).abs_diff_eq(d, 1e-6));
        }
        assert!(
            direction_to_latlong(Vec3::Y).1.abs() < 1e-6,
            "zenith is the top row"
        );
    }

    #[test]
    fn rotation_turns_plus_z_toward_plus_x() {
        let p = EnvPlacement {
            rotation_y_deg: 90.0,
            intensity: 1.0,
        };
        assert!((p.to_world() * Vec3::Z).abs_diff_eq(Vec3::X, 1e-6));
    }

    #[test]
    fn uniform_map_gives_pi_irradiance_and_zero_fiv_total() {
        let env = EnvLighting::new(uniform_map(64, 32, 1.0), NO_ROTATION, 32);
        for t in &env.radiance.texels {
            assert!((t.x - 1.0).abs() < 1e-6, "resampled uniform texel {t}");
        }
        for e in &env.irradiance.texels {
            // Discretisation error of the 6×32×32 sum, measured: under 2e-4 relative.
            assert!(
                (e.x / std::f32::consts::PI - 1.0).abs() < 1e-3,
                "E = {}",
                e.x
            );
        }
        assert!(env.fiv_total.0.iter().all(|v| v.length() < 1e-4));
    }

    #[test]
    fn small_bright_source_keeps_its_energy() {
        // One bright texel in a 512×256 map: much smaller than a 32² cube texel.
        let (w, h) = (512, 256);
        let mut texels = vec![Vec3::ZERO; w * h];
        texels[70 * w + 300] = Vec3::new(1000.0, 500.0, 250.0);
        let map = Arc::new(LatLongMap::from_texels(w, h, texels));
        let texel_omega = (std::f64::consts::TAU / w as f64)
            * ((std::f64::consts::PI * 70.0 / h as f64).cos()
                - (std::f64::consts::PI * 71.0 / h as f64).cos());
        let env = EnvLighting::new(map, NO_ROTATION, 32);
        let energy = env.total_energy();
        let expected = Vec3::new(1000.0, 500.0, 250.0) * texel_omega as f32;
        // Kept up to the splat's solid-angle mismatch in the texel it lands in (cubemap.rs):
        // measured 0.64 %.
        let rel = (energy - expected).abs().max_element() / expected.x;
        assert!(rel < 1e-2, "{energy} vs {expected}: {rel}");
        // And it lands where the source is.
        let src_dir = latlong_to_direction(300.5 / w as f32, 70.5 / h as f32);
        let lit = env.layout.texel_index(src_dir);
        assert!(env.radiance.texels[lit].x > 0.0);
    }
}

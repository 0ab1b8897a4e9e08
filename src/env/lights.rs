//! Dominant sources split from an environment map (issue #15): a compact, bright region of the
//! map becomes a disc light, shadowed exactly by the renderers, and its texels leave the map the
//! FIV path sees, so the grids only carry the low-frequency rest.
//!
//! A region is grown from the brightest texel not yet looked at, through 8-connected texels at
//! least [`CORE_FRACTION`] of its peak. Each removed texel keeps the mean radiance of the ring
//! of texels around the region (so the residual map has no hole) and gives the excess to the
//! light. The disc is fitted to the excess by its moments: its direction is that of the
//! luminance-weighted irradiance vector `F = Σ e_t ω_t Δω_t`, its angular radius from the mean
//! cosine `|F| / Σ e_t Δω_t = (1 + cos α) / 2` (exact for a uniform disc), and its radiance
//! makes the irradiance of a normal that sees the whole disc, `L π sin²α (N·d)`, equal the
//! removed texels' `F · N`: what the FIV path loses, the light gives back.
//!
//! `Auto` keeps a region within `max_radius_deg` when it gives at least `min_share` of the
//! irradiance a surface facing it receives from the whole map (luminance): the most of a
//! receiver's light its shadow can take, so what decides whether a sharp shadow is visible
//! (a sun low on the horizon holds little of the sky's power but most of what a wall facing it
//! gets). The criterion and its default are measured in docs/lights.md.

use glam::{DVec3, Vec3};

use crate::caps::clamped_cap_integral;
use crate::hdr::luminance;
use crate::import::{latlong_to_direction, LatLongMap};
use crate::scene::{LightExtraction, LightsDesc};

/// A region keeps the texels at least this fraction of its brightest one: the core of a sun or
/// lamp, while its dimmer halo stays in the residual map (smooth enough for the FIV path).
pub const CORE_FRACTION: f32 = 0.1;

/// A peak is a candidate only when it is this many times the map's mean radiance: a smooth sky
/// has none, and nothing is scanned twice.
pub const PEAK_CONTRAST: f32 = 20.0;

/// Candidate regions looked at, brightest first, before extraction gives up.
const MAX_CANDIDATES: usize = 16;

/// The smallest angular radius a fitted disc gets (radians): a one-texel source's moments say
/// "a point", which its shadow cannot resolve anyway.
const MIN_RADIUS: f32 = 0.05 * std::f32::consts::PI / 180.0;

/// A distant light of uniform radiance over a cone of directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscLight {
    /// Unit direction from the scene to the light's centre.
    pub direction: Vec3,
    /// Angular radius `α`, radians.
    pub radius: f32,
    /// Radiance per channel.
    pub radiance: Vec3,
}

impl DiscLight {
    pub fn sin2_radius(&self) -> f32 {
        self.radius.sin().powi(2)
    }

    pub fn solid_angle(&self) -> f32 {
        std::f32::consts::TAU * (1.0 - self.radius.cos())
    }

    /// `L ∫_disc max(0, N·ω) dω`: the light's unshadowed irradiance at unit normal `n`, exact
    /// where the disc crosses the horizon.
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        self.irradiance_given_sine(n, self.radius.sin())
    }

    /// [`DiscLight::irradiance`] given `sin α`, for a caller that needs the sine anyway (a
    /// shadowed light's pixel takes one `sin` instead of two).
    pub fn irradiance_given_sine(&self, n: Vec3, sin_radius: f32) -> Vec3 {
        self.radiance * clamped_cap_integral(n.dot(self.direction), sin_radius * sin_radius)
    }

    /// The same light seen through a rotation (map space → world, or world → an object frame),
    /// with the map's intensity.
    pub fn placed(&self, rotation: glam::Quat, intensity: f32) -> DiscLight {
        DiscLight {
            direction: (rotation * self.direction).normalize(),
            radius: self.radius,
            radiance: self.radiance * intensity,
        }
    }
}

/// One region extraction looked at, and what it decided.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The fitted disc (map space), whether kept or not.
    pub light: DiscLight,
    /// Share of the irradiance a surface facing the region gets that comes from its excess.
    pub share: f32,
    /// Share of the map's power (`Σ Y Δω` over the sphere) the excess holds.
    pub power_share: f32,
    pub texels: usize,
    pub kept: bool,
}

impl std::fmt::Display for Candidate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = self.light.direction;
        let elevation = d.y.clamp(-1.0, 1.0).asin().to_degrees();
        let azimuth = d.x.atan2(-d.z).to_degrees();
        write!(
            f,
            "{} region of {} texels at elevation {elevation:.1}° azimuth {azimuth:.1}°: radius {:.2}°, \
             {:.1} % of the irradiance facing it ({:.1} % of the map's power), radiance ({:.4e}, {:.4e}, {:.4e})",
            if self.kept { "light:" } else { "left in the map:" },
            self.texels,
            self.light.radius.to_degrees(),
            100.0 * self.share,
            100.0 * self.power_share,
            self.light.radiance.x,
            self.light.radiance.y,
            self.light.radiance.z
        )
    }
}

/// What extraction found in a map.
#[derive(Debug, Clone)]
pub struct Extraction {
    /// Kept lights, map space, without the scene's intensity.
    pub lights: Vec<DiscLight>,
    /// The map without the kept lights' excess; `None` when nothing was kept.
    pub residual: Option<LatLongMap>,
    /// Every region looked at, brightest first.
    pub candidates: Vec<Candidate>,
    /// Why the search stopped.
    pub stopped: String,
}

impl Extraction {
    /// Lines for a user: what was extracted and why, and what was left.
    pub fn summary(&self) -> Vec<String> {
        let mut lines: Vec<String> = self.candidates.iter().map(|c| c.to_string()).collect();
        lines.push(self.stopped.clone());
        lines
    }
}

/// Solid angle of a texel of row `j` of a `w × h` lat-long map.
fn row_solid_angle(j: usize, w: usize, h: usize) -> f64 {
    let t0 = std::f64::consts::PI * j as f64 / h as f64;
    let t1 = std::f64::consts::PI * (j + 1) as f64 / h as f64;
    std::f64::consts::TAU / w as f64 * (t0.cos() - t1.cos())
}

/// The 8 neighbours of texel `(i, j)`: wrapping in u, clamped at the poles.
fn neighbours(i: usize, j: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    (-1i64..=1)
        .flat_map(move |dj| (-1i64..=1).map(move |di| (di, dj)))
        .filter(|&d| d != (0, 0))
        .filter_map(move |(di, dj)| {
            let jj = j as i64 + dj;
            if jj < 0 || jj >= h as i64 {
                return None;
            }
            let ii = (i as i64 + di).rem_euclid(w as i64);
            Some(jj as usize * w + ii as usize)
        })
}

/// Finds the dominant sources of `map` under `settings` (map space, no intensity).
pub fn extract_lights(map: &LatLongMap, settings: &LightsDesc) -> Extraction {
    extract(map, settings, false)
}

/// [`extract_lights`] of a map cut at the horizon for a scene's ground (`env::horizon`): a
/// region whose disc would reach below the horizon stays in the map. The cut left only its
/// upper part, which a disc (a round source, shadowed by its map) would model as a whole
/// source hanging below the ground (a softbox standing on the floor of a studio map).
pub fn extract_lights_above_horizon(map: &LatLongMap, settings: &LightsDesc) -> Extraction {
    extract(map, settings, true)
}

fn extract(map: &LatLongMap, settings: &LightsDesc, above_horizon: bool) -> Extraction {
    let (w, h) = (map.width, map.height);
    let mut extraction = Extraction {
        lights: Vec::new(),
        residual: None,
        candidates: Vec::new(),
        stopped: String::new(),
    };
    if settings.extract == LightExtraction::None {
        extraction.stopped = "lights: extraction off (lights.extract: None)".into();
        return extraction;
    }
    let omega: Vec<f64> = (0..h).map(|j| row_solid_angle(j, w, h)).collect();
    let lum: Vec<f32> = map.texels.iter().map(|&t| luminance(t)).collect();
    let power: f64 = lum
        .iter()
        .enumerate()
        .map(|(k, &y)| y as f64 * omega[k / w])
        .sum();
    if power <= 0.0 {
        extraction.stopped = "lights: none (the map is black)".into();
        return extraction;
    }
    let mean = (power / (4.0 * std::f64::consts::PI)) as f32;
    let mut looked = vec![false; w * h];
    let mut residual: Vec<Vec3> = map.texels.clone();
    let max_radius = settings.max_radius_deg.to_radians();
    extraction.stopped = format!(
        "lights: stopped after {MAX_CANDIDATES} candidate regions (max_lights {})",
        settings.max_lights
    );
    for _ in 0..MAX_CANDIDATES {
        if extraction.lights.len() >= settings.max_lights as usize {
            extraction.stopped = format!("lights: max_lights ({}) reached", settings.max_lights);
            break;
        }
        let Some((seed, peak)) = lum.iter().enumerate().filter(|(k, _)| !looked[*k]).fold(
            None,
            |best: Option<(usize, f32)>, (k, &y)| match best {
                Some((_, b)) if b >= y => best,
                _ => Some((k, y)),
            },
        ) else {
            break;
        };
        if peak < PEAK_CONTRAST * mean {
            extraction.stopped = format!(
                "lights: no further peak {PEAK_CONTRAST}× brighter than the map's mean radiance ({mean:.4e})"
            );
            break;
        }
        // Grow the region: texels at least CORE_FRACTION of the peak, not yet looked at.
        let threshold = CORE_FRACTION * peak;
        let mut region = vec![seed];
        looked[seed] = true;
        let mut next = 0;
        while next < region.len() {
            let k = region[next];
            next += 1;
            for q in neighbours(k % w, k / w, w, h) {
                if !looked[q] && lum[q] >= threshold {
                    looked[q] = true;
                    region.push(q);
                }
            }
        }
        // The ring around it: what the sky there looks like without the source.
        let mut in_region = std::collections::HashSet::with_capacity(region.len());
        in_region.extend(region.iter().copied());
        let mut ring = std::collections::BTreeSet::new();
        for &k in &region {
            ring.extend(neighbours(k % w, k / w, w, h).filter(|q| !in_region.contains(q)));
        }
        let fill = if ring.is_empty() {
            Vec3::ZERO
        } else {
            let sum: DVec3 = ring.iter().map(|&q| map.texels[q].as_dvec3()).sum();
            (sum / ring.len() as f64).as_vec3()
        };
        // Moments of the excess.
        let mut channel_vectors = [DVec3::ZERO; 3];
        let mut lum_vector = DVec3::ZERO;
        let mut lum_power = 0.0f64;
        for &k in &region {
            let (i, j) = (k % w, k / w);
            let d = latlong_to_direction((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32)
                .as_dvec3();
            let excess = (map.texels[k] - fill.min(map.texels[k])).as_dvec3() * omega[j];
            // A texel is itself a small disc of its solid angle, mean cosine 1 − Δω/4π: a
            // one-texel source is as wide as its texel (what the ground truth integrates).
            let spread = 1.0 - omega[j] / (4.0 * std::f64::consts::PI);
            for (c, v) in channel_vectors.iter_mut().enumerate() {
                *v += d * excess[c] * spread;
            }
            let y = luminance(excess.as_vec3()) as f64;
            lum_vector += d * y * spread;
            lum_power += y;
        }
        let power_share = (lum_power / power) as f32;
        let len = lum_vector.length();
        if lum_power <= 0.0 || len <= 0.0 {
            continue;
        }
        let direction = (lum_vector / len).as_vec3();
        // What a surface facing the region gets from the whole map (its excess is `len`).
        let facing: f64 = (0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                let d =
                    latlong_to_direction((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
                let c = d.dot(direction);
                if c > 0.0 {
                    lum[k] as f64 * c as f64 * omega[j]
                } else {
                    0.0
                }
            })
            .sum();
        let share = (len / facing.max(len)) as f32;
        let cos_radius = (2.0 * len / lum_power - 1.0).clamp(-1.0, 1.0) as f32;
        let radius = cos_radius.acos().max(MIN_RADIUS);
        let s2 = radius.sin().powi(2);
        let d = direction.as_dvec3();
        let radiance = Vec3::from_array(
            channel_vectors
                .map(|v| (v.dot(d).max(0.0) / (std::f64::consts::PI * s2 as f64)) as f32),
        );
        let light = DiscLight {
            direction,
            radius,
            radiance,
        };
        let clear_of_horizon = !above_horizon || direction.y.clamp(-1.0, 1.0).asin() >= radius;
        let kept = share >= settings.min_share && radius <= max_radius && clear_of_horizon;
        extraction.candidates.push(Candidate {
            light,
            share,
            power_share,
            texels: region.len(),
            kept,
        });
        if kept {
            for &k in &region {
                residual[k] = fill.min(map.texels[k]);
            }
            extraction.lights.push(light);
        }
    }
    if !extraction.lights.is_empty() {
        let mut out = LatLongMap::from_texels(w, h, residual);
        out.source_files = map.source_files.clone();
        extraction.residual = Some(out);
    }
    extraction
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> LightsDesc {
        LightsDesc::default()
    }

    /// A dim uniform sky with a uniform disc of radius `radius_deg` around `dir`.
    fn disc_map(w: usize, h: usize, dir: Vec3, radius_deg: f32, radiance: f32) -> LatLongMap {
        let cos_r = radius_deg.to_radians().cos();
        let texels = (0..w * h)
            .map(|k| {
                let d = latlong_to_direction(
                    ((k % w) as f32 + 0.5) / w as f32,
                    ((k / w) as f32 + 0.5) / h as f32,
                );
                Vec3::splat(if d.dot(dir) >= cos_r { radiance } else { 0.0 })
            })
            .collect();
        LatLongMap::from_texels(w, h, texels)
    }

    /// Over a ground (the map cut at the horizon), a lamp standing on the horizon stays in the
    /// map: what the cut left of it is no disc. One well above it is still split off.
    #[test]
    fn a_source_cut_by_the_horizon_stays_in_the_map() {
        let (w, h) = (1024, 512);
        let at = |elevation: f32| {
            let e = elevation.to_radians();
            Vec3::new(0.0, e.sin(), -e.cos())
        };
        let low = crate::env::horizon::above_horizon(&disc_map(w, h, at(2.0), 6.0, 300.0));
        let whole = extract_lights(&low, &settings());
        assert_eq!(whole.lights.len(), 1, "{:?}", whole.summary());
        let cut = extract_lights_above_horizon(&low, &settings());
        assert!(cut.lights.is_empty(), "{:?}", cut.summary());
        assert!(cut.candidates.iter().any(|c| !c.kept));
        let high = crate::env::horizon::above_horizon(&disc_map(w, h, at(30.0), 6.0, 300.0));
        assert_eq!(
            extract_lights_above_horizon(&high, &settings())
                .lights
                .len(),
            1
        );
    }

    #[test]
    fn a_single_disc_is_extracted_exactly() {
        let dir = Vec3::new(0.3, 0.6, -0.5).normalize();
        let map = disc_map(4096, 2048, dir, 3.0, 500.0);
        let e = extract_lights(&map, &settings());
        assert_eq!(e.lights.len(), 1, "{:?}", e.summary());
        let l = e.lights[0];
        assert!(l.direction.angle_between(dir).to_degrees() < 0.02, "{l:?}");
        assert!((l.radius.to_degrees() - 3.0).abs() < 0.03, "{l:?}");
        // Energy: the light's power against the texels'.
        let texel_power: f64 = map
            .texels
            .iter()
            .enumerate()
            .map(|(k, t)| t.x as f64 * row_solid_angle(k / 4096, 4096, 2048))
            .sum();
        let light_power = (l.radiance.x * l.solid_angle()) as f64;
        assert!(
            (light_power / texel_power - 1.0).abs() < 2e-3,
            "{light_power} vs {texel_power}"
        );
        // Nothing of it is left in the map.
        let residual = e.residual.as_ref().unwrap();
        assert!(residual.texels.iter().all(|t| t.max_element() == 0.0));
    }

    #[test]
    fn the_split_conserves_unshadowed_irradiance() {
        // A sky gradient plus a sun: E(N) of the map = E(N) of residual + light, to 1e-3.
        let (w, h) = (1024, 512);
        let sun = Vec3::new(-0.4, 0.5, 0.3).normalize();
        let texels = (0..w * h)
            .map(|k| {
                let d = latlong_to_direction(
                    ((k % w) as f32 + 0.5) / w as f32,
                    ((k / w) as f32 + 0.5) / h as f32,
                );
                let sky = Vec3::new(0.3, 0.5, 1.0) * (0.2 + 0.8 * d.y.max(0.0));
                sky + if d.dot(sun) > 1.5f32.to_radians().cos() {
                    Vec3::new(2000.0, 1800.0, 1500.0)
                } else {
                    Vec3::ZERO
                }
            })
            .collect();
        let map = LatLongMap::from_texels(w, h, texels);
        let e = extract_lights(&map, &settings());
        assert_eq!(e.lights.len(), 1, "{:?}", e.summary());
        let residual = e.residual.as_ref().unwrap();
        let irradiance = |m: &LatLongMap, n: Vec3| -> DVec3 {
            let mut sum = DVec3::ZERO;
            for (k, t) in m.texels.iter().enumerate() {
                let d = latlong_to_direction(
                    ((k % w) as f32 + 0.5) / w as f32,
                    ((k / w) as f32 + 0.5) / h as f32,
                );
                sum += t.as_dvec3() * (n.dot(d).max(0.0) as f64 * row_solid_angle(k / w, w, h));
            }
            sum
        };
        for n in [Vec3::Y, sun, Vec3::new(0.7, 0.7, 0.1).normalize(), Vec3::X] {
            let before = irradiance(&map, n);
            let after = irradiance(residual, n) + e.lights[0].irradiance(n).as_dvec3();
            let rel = ((after - before).abs() / before).max_element();
            assert!(rel < 1e-3, "normal {n}: {before} vs {after} ({rel})");
        }
    }

    #[test]
    fn a_smooth_sky_extracts_nothing_and_none_turns_it_off() {
        let (w, h) = (256, 128);
        let texels = (0..w * h)
            .map(|k| Vec3::splat(1.0 + (k / w) as f32 / h as f32))
            .collect();
        let map = LatLongMap::from_texels(w, h, texels);
        let e = extract_lights(&map, &settings());
        assert!(
            e.lights.is_empty() && e.residual.is_none(),
            "{:?}",
            e.summary()
        );
        let sun = disc_map(512, 256, Vec3::Y, 2.0, 1000.0);
        let off = LightsDesc {
            extract: LightExtraction::None,
            ..settings()
        };
        assert!(extract_lights(&sun, &off).lights.is_empty());
    }

    #[test]
    fn an_extended_source_is_left_to_the_map() {
        // A 15° bright patch: a candidate (far above the mean), too wide for a disc light under
        // the default max radius.
        let map = disc_map(512, 256, Vec3::Y, 15.0, 100.0);
        let e = extract_lights(&map, &settings());
        assert!(e.lights.is_empty(), "{:?}", e.summary());
        assert_eq!(e.candidates.len(), 1);
        assert!(!e.candidates[0].kept);
    }
}

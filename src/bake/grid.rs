//! The `(θ, φ, ρ)` sample grid around an occluder (algorithms.md §1.4–1.6): where samples sit,
//! how they are indexed, and the baked grid itself.
//!
//! Invariants: `Nφ = Nθ/2 + 1` (both poles sampled, equal angular steps); sample `(i, j, k)` is
//! stored at `i + Nθ·(j + Nφ·k)` (θ fastest); every θ sample of a pole row holds the same value.
//! The polar axis is the occluder's local +Z.

use glam::{Vec3, Vec3A};

use crate::approx::atan2v;
use crate::env::Fiv;
use crate::scene::{GridSize, RadialSpacing, Storage};

/// Where the samples of an occluder grid sit, relative to the occluder's bounding sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    pub size: GridSize,
    pub spacing: RadialSpacing,
    /// `ρ_min` and `ρ_max` as multiples of the bounding radius `R` (Zhou et al.'s 0.2 and 8).
    pub rho_min_factor: f32,
    pub rho_max_factor: f32,
    /// Also bake the blocked radiance `Σ L Δω` per sample (3 more floats), for
    /// [`crate::scene::PartialMode::CapFit`].
    pub with_mass: bool,
}

impl GridSpec {
    pub const RHO_MIN_FACTOR: f32 = 0.2;
    pub const RHO_MAX_FACTOR: f32 = 8.0;

    pub fn new(size: GridSize, spacing: RadialSpacing) -> GridSpec {
        GridSpec {
            size,
            spacing,
            rho_min_factor: Self::RHO_MIN_FACTOR,
            rho_max_factor: Self::RHO_MAX_FACTOR,
            with_mass: false,
        }
    }

    /// The same grid, with or without the blocked radiance.
    pub fn with_mass(self, with_mass: bool) -> GridSpec {
        GridSpec { with_mass, ..self }
    }

    /// Values stored a sample: the FIV's 9, and 3 more with the blocked radiance.
    pub fn values_per_sample(&self) -> u64 {
        if self.with_mass {
            12
        } else {
            9
        }
    }

    pub fn samples(&self) -> usize {
        self.size.samples() as usize
    }

    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        let (nt, np) = (self.size.theta as usize, self.size.phi as usize);
        i + nt * (j + np * k)
    }

    /// Azimuth of column `i` (wraps: column `Nθ` is column 0).
    pub fn theta(&self, i: usize) -> f32 {
        std::f32::consts::TAU * i as f32 / self.size.theta as f32
    }

    /// Polar angle of row `j`, from 0 (+Z pole) to π (−Z pole).
    pub fn phi(&self, j: usize) -> f32 {
        std::f32::consts::PI * j as f32 / (self.size.phi - 1) as f32
    }

    /// Radius of shell `k` for bounding radius `r`.
    pub fn rho(&self, k: usize, r: f32) -> f32 {
        let (lo, hi) = (self.rho_min_factor * r, self.rho_max_factor * r);
        let t = k as f32 / (self.size.rho - 1) as f32;
        match self.spacing {
            RadialSpacing::Linear => lo + (hi - lo) * t,
            RadialSpacing::Geometric => lo * (hi / lo).powf(t),
            RadialSpacing::InverseDistance => 1.0 / (1.0 / lo + (1.0 / hi - 1.0 / lo) * t),
        }
    }

    /// Offset of sample `(i, j, k)` from the bounding sphere's centre.
    pub fn offset(&self, i: usize, j: usize, k: usize, r: f32) -> Vec3 {
        let (st, ct) = self.theta(i).sin_cos();
        let (sp, cp) = self.phi(j).sin_cos();
        self.rho(k, r) * Vec3::new(sp * ct, sp * st, cp)
    }

    /// Continuous `(θ, φ, ρ)` indices of an offset from the centre: θ in `[0, Nθ)` (wrapping),
    /// φ and ρ clamped to the grid (inside `ρ_min` clamps to the first shell).
    pub fn continuous_index(&self, q: Vec3, r: f32) -> [f32; 3] {
        IndexMap::new(self, r).index(q)
    }

    /// Bytes of sample data (9 values a sample, 12 with the blocked radiance) at the given
    /// storage precision.
    pub fn data_bytes(&self, storage: Storage) -> u64 {
        self.size.samples() * self.values_per_sample() * storage_bytes(storage)
    }

    /// The canonical text of these settings, for cache keys.
    pub fn canonical(&self) -> String {
        let mass = if self.with_mass { " mass" } else { "" };
        format!(
            "grid={} spacing={:?} rho={}..{}{mass}",
            self.size, self.spacing, self.rho_min_factor, self.rho_max_factor
        )
    }
}

/// [`GridSpec::continuous_index`] for one bounding radius, its constants worked out once: a
/// frame runs it once per occluder and pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndexMap {
    theta_scale: f32,
    theta_count: f32,
    phi_scale: f32,
    phi_last: f32,
    rho_range: (f32, f32),
    spacing: RadialSpacing,
    /// The radial index is `scale · f(ρ) + offset`, with `f` the spacing's (`ρ`, `ln ρ`, `1/ρ`).
    rho_scale: f32,
    rho_offset: f32,
    rho_last: f32,
}

impl IndexMap {
    pub fn new(spec: &GridSpec, r: f32) -> IndexMap {
        let (nt, np, nr) = (
            spec.size.theta as f32,
            spec.size.phi as f32,
            spec.size.rho as f32,
        );
        let (lo, hi) = (spec.rho_min_factor * r, spec.rho_max_factor * r);
        let f = |rho| radial_coordinate(spec.spacing, rho);
        let rho_scale = (nr - 1.0) / (f(hi) - f(lo));
        IndexMap {
            theta_scale: nt / std::f32::consts::TAU,
            theta_count: nt,
            phi_scale: (np - 1.0) / std::f32::consts::PI,
            phi_last: np - 1.0,
            rho_range: (lo, hi),
            spacing: spec.spacing,
            rho_scale,
            rho_offset: -f(lo) * rho_scale,
            rho_last: nr - 1.0,
        }
    }

    /// The radial index as `(scale, offset)`: it is `scale · f(ρ) + offset`, with `f` the
    /// spacing's (`ρ`, `ln ρ`, `1/ρ`) and `ρ` clamped to the grid's range.
    pub fn radial_map(&self) -> (f32, f32) {
        (self.rho_scale, self.rho_offset)
    }

    /// The continuous indices of offset `q` ([`GridSpec::continuous_index`]).
    pub fn index(&self, q: Vec3) -> [f32; 3] {
        // Azimuth and polar angle in one call.
        let angles = atan2v(
            Vec3A::new(q.y, (q.x * q.x + q.y * q.y).sqrt(), 0.0),
            Vec3A::new(q.x, q.z, 1.0),
        );
        let (mut theta, phi) = (angles.x, angles.y);
        if theta < 0.0 {
            theta += std::f32::consts::TAU;
        }
        let mut fi = theta * self.theta_scale;
        if fi >= self.theta_count {
            fi -= self.theta_count; // −0 rounded up to 2π
        }
        let rho = q.length().clamp(self.rho_range.0, self.rho_range.1);
        let f = radial_coordinate(self.spacing, rho);
        [
            fi,
            (phi * self.phi_scale).clamp(0.0, self.phi_last),
            (f * self.rho_scale + self.rho_offset).clamp(0.0, self.rho_last),
        ]
    }
}

/// The coordinate in which a spacing's shells are evenly spaced: `ρ`, `ln ρ` or `1/ρ`.
fn radial_coordinate(spacing: RadialSpacing, rho: f32) -> f32 {
    match spacing {
        RadialSpacing::Linear => rho,
        RadialSpacing::Geometric => rho.ln(),
        RadialSpacing::InverseDistance => 1.0 / rho,
    }
}

pub fn storage_bytes(storage: Storage) -> u64 {
    match storage {
        Storage::F32 => 4,
        Storage::F16 => 2,
    }
}

/// A baked occluder grid in the occluder's own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FivGrid {
    pub spec: GridSpec,
    /// Bounding-sphere centre and radius (occluder frame).
    pub center: Vec3,
    pub radius: f32,
    /// `FIV_occ` per sample, index [`GridSpec::index`].
    pub data: Vec<Fiv>,
    /// `false` for samples inside the mesh (§1.4) but for the layer next to its surface that
    /// the bake fills: their value must not be interpolated.
    pub valid: Vec<bool>,
    /// The blocked radiance `Σ L Δω` per sample (RGB), when `spec.with_mass`; empty otherwise.
    pub mass: Vec<Vec3>,
}

impl FivGrid {
    /// The weighted sum of grids of one object baked at several orientations (the weights sum
    /// to 1: `assets::orientations::blend_weights`). They share the geometry, so their specs,
    /// spheres and inside samples are one; a lookup is linear in the samples, so the sum's
    /// lookup is the sum of the lookups. `None` where the grids are not of one spec.
    pub fn blend(parts: &[(&FivGrid, f32)]) -> Option<FivGrid> {
        let (first, _) = *parts.first()?;
        if parts
            .iter()
            .any(|(g, _)| g.spec != first.spec || g.data.len() != first.data.len())
        {
            return None;
        }
        let mut out = FivGrid {
            data: vec![Fiv::default(); first.data.len()],
            mass: vec![Vec3::ZERO; first.mass.len()],
            valid: first.valid.clone(),
            ..first.clone_shape()
        };
        for &(g, w) in parts {
            for (o, &d) in out.data.iter_mut().zip(&g.data) {
                *o = *o + d * w;
            }
            for (o, &m) in out.mass.iter_mut().zip(&g.mass) {
                *o += m * w;
            }
            for (o, &v) in out.valid.iter_mut().zip(&g.valid) {
                *o &= v;
            }
        }
        Some(out)
    }

    /// The grid's spec and sphere, with no samples.
    fn clone_shape(&self) -> FivGrid {
        FivGrid {
            spec: self.spec,
            center: self.center,
            radius: self.radius,
            data: Vec::new(),
            valid: Vec::new(),
            mass: Vec::new(),
        }
    }

    /// Sets sample `(i, j, k)`, at every column of its row where it is a pole's one point.
    pub(crate) fn set(
        &mut self,
        (i, j, k): (usize, usize, usize),
        fiv: Fiv,
        mass: Vec3,
        valid: bool,
    ) {
        let (nt, np) = (self.spec.size.theta as usize, self.spec.size.phi as usize);
        let columns = if j == 0 || j == np - 1 {
            0..nt
        } else {
            i..i + 1
        };
        for c in columns {
            let s = self.spec.index(c, j, k);
            self.data[s] = fiv;
            self.valid[s] = valid;
            if self.spec.with_mass {
                self.mass[s] = mass;
            }
        }
    }

    /// Per radial shell `k`, the most irradiance any sample from shell `k` outwards blocks for
    /// any receiver normal (per channel, the largest `|FIV|`: `N·FIV` and both partial-occluder
    /// corrections are at most that): what the shadow loses if it stops before shell `k`.
    pub fn shell_bounds(&self) -> Vec<Vec3> {
        let (nt, np, nr) = (
            self.spec.size.theta as usize,
            self.spec.size.phi as usize,
            self.spec.size.rho as usize,
        );
        let mut bounds = vec![Vec3::ZERO; nr];
        for (k, bound) in bounds.iter_mut().enumerate() {
            for j in 0..np {
                for i in 0..nt {
                    let s = self.spec.index(i, j, k);
                    if self.valid[s] {
                        *bound = bound.max(self.data[s].lengths());
                    }
                }
            }
        }
        for k in (0..nr.saturating_sub(1)).rev() {
            bounds[k] = bounds[k].max(bounds[k + 1]);
        }
        bounds
    }

    pub fn at(&self, i: usize, j: usize, k: usize) -> Fiv {
        self.data[self.spec.index(i, j, k)]
    }

    /// World position of a sample, for an occluder placed without rotation or scale at `origin`.
    pub fn sample_position(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.center + self.spec.offset(i, j, k, self.radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_matches_the_thesis_table() {
        // 0.28 / 1.08 / 2.17 / 8.56 / 34.0 MiB at f32 (algorithms.md §1.4).
        let mib: Vec<f64> = GridSize::PRESETS
            .iter()
            .map(|&s| {
                GridSpec::new(s, RadialSpacing::Geometric).data_bytes(Storage::F32) as f64
                    / 1048576.0
            })
            .collect();
        // The thesis's figures are these truncated to two decimals.
        let thesis = [0.28, 1.08, 2.17, 8.56, 34.01];
        for (m, e) in mib.iter().zip(thesis) {
            assert_eq!((m * 100.0).floor() / 100.0, e, "{m} MiB");
        }
        let big = GridSpec::new(GridSize::PRESETS[4], RadialSpacing::Geometric);
        assert_eq!(big.data_bytes(Storage::F32), 256 * 129 * 30 * 36);
        assert_eq!(big.data_bytes(Storage::F16), 256 * 129 * 30 * 18);
    }

    #[test]
    fn geometric_shells_follow_the_note() {
        let spec = GridSpec::new(
            GridSize {
                theta: 32,
                phi: 17,
                rho: 15,
            },
            RadialSpacing::Geometric,
        );
        // 0.20, 0.26, 0.34, ... 8.00 R (algorithms.md §1.4).
        let expected = [
            0.20, 0.26, 0.34, 0.44, 0.57, 0.75, 0.97, 1.26, 1.65, 2.14, 2.79, 3.63, 4.72, 6.15,
            8.00,
        ];
        for (k, e) in expected.iter().enumerate() {
            assert!(
                (spec.rho(k, 1.0) - e).abs() < 0.006,
                "shell {k}: {}",
                spec.rho(k, 1.0)
            );
        }
    }

    #[test]
    fn continuous_index_inverts_sample_positions() {
        for spacing in [
            RadialSpacing::Linear,
            RadialSpacing::Geometric,
            RadialSpacing::InverseDistance,
        ] {
            let spec = GridSpec::new(
                GridSize {
                    theta: 16,
                    phi: 9,
                    rho: 6,
                },
                spacing,
            );
            for k in 0..6 {
                for j in 1..8 {
                    for i in 0..16 {
                        let [fi, fj, fk] = spec.continuous_index(spec.offset(i, j, k, 2.0), 2.0);
                        let di = (fi - i as f32).abs().min(16.0 - (fi - i as f32).abs());
                        assert!(
                            di < 1e-3
                                && (fj - j as f32).abs() < 1e-3
                                && (fk - k as f32).abs() < 1e-3,
                            "{spacing:?} ({i},{j},{k}) -> ({fi},{fj},{fk})"
                        );
                    }
                }
            }
        }
    }
}

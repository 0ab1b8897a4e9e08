//! `grid: Auto(max_nrmse: X)`: per occluder and map, the smallest grid preset whose estimated
//! error is at most X. The estimate is made where receivers actually are: at probe points on
//! the objects within the occluder's `ρ_max` sphere (see [`super::needs`]), the grid's occluded
//! irradiance is compared with ray-cast truth — the same integral the bake samples, at the
//! probe itself, clamped by the probe's normal. The error is the RMS difference over the probes
//! divided by the largest unshadowed irradiance among them, an NRMSE of the shadow alone.
//!
//! Candidates are baked smallest first, through the cache, until one meets the target (if none
//! does, the one with the lowest estimate is kept); the choice and its estimate are a cache entry
//! of their own, so later runs go straight to it.

use glam::{DVec3, Vec3};

use super::needs::Probe;
use super::{AssetCache, AssetJob, AssetReport};
use crate::bake::{lit_texels, FivGrid, Occluder};
use crate::cache::{CacheError, Recipe};
use crate::env::EnvLighting;
use crate::scene::{GridSize, PartialMode};
use crate::shading::grid_lookup::GridLookup;
use crate::shading::occlusion::{occluded_irradiance, Cap, Partial, Reach};
use crate::shading::support::SupportTable;

/// Bumped when the estimate or the choice rule changes (3: CapFit bounded by the occluder's
/// extent, docs/accuracy.md fix 15).
pub const GRID_CHOICE_VERSION: u32 = 3;

/// An occluder grid still to be chosen.
#[derive(Debug, Clone)]
pub struct AutoGrid {
    pub max_nrmse: f32,
    /// One fixed-size job per preset, smallest first.
    pub candidates: Vec<AssetJob>,
    /// The cache entry that records the choice.
    pub choice: Recipe,
    pub choice_identity: String,
    pub probes: Vec<Probe>,
    pub partial: PartialMode,
}

/// What `Auto` picked, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoChoice {
    pub grid: GridSize,
    pub estimated_nrmse: f64,
    /// Whether the target was met (else the preset with the lowest estimate was taken).
    pub met: bool,
    /// Every candidate evaluated, with its estimate (empty when the choice came from the cache).
    pub tried: Vec<(GridSize, f64)>,
}

impl AutoChoice {
    fn encode(&self) -> String {
        format!(
            "grid={} estimated={} met={}",
            self.grid, self.estimated_nrmse, self.met
        )
    }

    fn decode(text: &str) -> Option<AutoChoice> {
        let mut grid = None;
        let mut estimated = None;
        let mut met = None;
        for part in text.split_whitespace() {
            match part.split_once('=')? {
                ("grid", g) => grid = GridSize::parse(g).ok(),
                ("estimated", e) => estimated = e.parse().ok(),
                ("met", m) => met = m.parse().ok(),
                _ => return None,
            }
        }
        Some(AutoChoice {
            grid: grid?,
            estimated_nrmse: estimated?,
            met: met?,
            tried: Vec::new(),
        })
    }
}

/// Ray-cast occluded irradiance at each probe: `Σ_t L_t Δω_t max(0, N·ω_t)` over the texels
/// whose ray hits the occluder. Probes inside the mesh (never visible) are dropped.
fn truth(occluder: &Occluder, env: &EnvLighting, probes: &[Probe]) -> Vec<(Probe, Vec3)> {
    let lit = lit_texels(env);
    let eps = 1e-4 * occluder.radius;
    probes
        .iter()
        .filter(|p| !occluder.is_inside(p.point))
        .map(|p| {
            let mut acc = DVec3::ZERO;
            for &(d, w) in &lit {
                let c = p.normal.dot(d);
                if c > 0.0
                    && occluder
                        .scene
                        .blocked(p.point + p.normal * eps + d * eps, d)
                {
                    acc += (w * c).as_dvec3();
                }
            }
            (*p, acc.as_vec3())
        })
        .collect()
}

/// The estimated NRMSE of `grid` against `truth` (see the module note).
pub fn estimate(
    grid: &FivGrid,
    env: &EnvLighting,
    truth: &[(Probe, Vec3)],
    partial: PartialMode,
    support: &SupportTable,
) -> f64 {
    if truth.is_empty() {
        return 0.0;
    }
    let (mut sum, mut top) = (0.0f64, 0.0f64);
    let (values, reach) = (GridLookup::new(grid), Reach::full(grid));
    for (p, t) in truth {
        let cap = Cap::new(p.point, grid.center, grid.radius);
        let est = if cap.below_horizon(p.normal) {
            Vec3::ZERO
        } else {
            values
                .value(p.point - grid.center, reach)
                .map_or(Vec3::ZERO, |v| {
                    let partial = Partial::choose(partial, &v, &cap);
                    let q = p.point - grid.center;
                    let behind = || support.behind(q, p.normal, grid.radius);
                    occluded_irradiance(&v.fiv, p.normal, partial, behind)
                })
        };
        sum += (est - *t).as_dvec3().length_squared() / 3.0;
        top = top.max(env.irradiance.sample(p.normal).max_element() as f64);
    }
    (sum / truth.len() as f64).sqrt() / top.max(1e-30)
}

/// Fetches or bakes one fixed-size candidate.
pub(super) type FixedBake<'a> =
    dyn Fn(&AssetJob) -> Result<(FivGrid, AssetReport), CacheError> + 'a;

impl AssetCache {
    /// Resolves an `Auto` grid: the cached choice, or candidates baked and estimated in turn.
    pub(super) fn auto_grid(
        &self,
        auto: &AutoGrid,
        job: &AssetJob,
        bake: &FixedBake,
        occluder: impl FnOnce() -> Occluder,
        env: &EnvLighting,
    ) -> Result<(FivGrid, AssetReport), CacheError> {
        let cached = self
            .cache
            .get(&auto.choice, &auto.choice_identity)
            .ok()
            .and_then(|b| AutoChoice::decode(&String::from_utf8_lossy(&b)));
        let find = |g: GridSize| auto.candidates.iter().find(|c| c.grid_size() == Some(g));
        if let Some(choice) = cached {
            if let Some(candidate) = find(choice.grid) {
                let (grid, mut report) = bake(candidate)?;
                report.name = format!("{} ({})", job.name, describe(&choice));
                report.auto = Some(choice);
                return Ok((grid, report));
            }
        }
        let occluder = occluder();
        let truth = truth(&occluder, env, &auto.probes);
        // How far the occluder reaches about its grid's centre, as the frame reads it.
        let inst = &occluder.scene.instances[0];
        let points: Vec<Vec3> = (inst.mesh.positions.iter())
            .map(|&p| inst.transform.transform_point3(p) - occluder.center)
            .collect();
        let support = SupportTable::new(&points);
        let mut tried = Vec::new();
        let mut seconds = 0.0;
        // The candidate to keep: the first that meets the target, else the lowest estimate
        // (a finer grid is not always better where contact and self-shadow errors dominate).
        let mut best: Option<(FivGrid, AssetReport, GridSize, f64)> = None;
        let mut met = false;
        for candidate in &auto.candidates {
            let (grid, report) = bake(candidate)?;
            seconds += report.bake_seconds.unwrap_or(0.0);
            let e = estimate(&grid, env, &truth, auto.partial, &support);
            let size = candidate.grid_size().expect("candidates are fixed");
            tried.push((size, e));
            met = e <= auto.max_nrmse as f64;
            if met || best.as_ref().is_none_or(|b| e < b.3) {
                best = Some((grid, report, size, e));
            }
            if met {
                break;
            }
        }
        let (grid, mut report, size, e) = best.expect("every preset is a candidate");
        let choice = AutoChoice {
            grid: size,
            estimated_nrmse: e,
            met,
            tried,
        };
        self.cache.put(
            &auto.choice,
            &auto.choice_identity,
            &format!(
                "kind: grid-choice\nfor: {}\nchose: {}\n",
                job.name,
                describe(&choice)
            ),
            choice.encode().as_bytes(),
        )?;
        report.name = format!("{} ({})", job.name, describe(&choice));
        // The time spent choosing: every candidate baked.
        report.bake_seconds = Some(seconds);
        report.auto = Some(choice);
        Ok((grid, report))
    }
}

/// `chose 64x33x30, estimated NRMSE 0.0042 ≤ 0.01 (tried 32x17x15: 0.0130, ...)`.
pub fn describe(c: &AutoChoice) -> String {
    let mut s = format!(
        "chose {}, estimated NRMSE {:.4}{}",
        c.grid,
        c.estimated_nrmse,
        if c.met {
            ""
        } else {
            ", target not met by any preset"
        }
    );
    if !c.tried.is_empty() {
        let tried: Vec<String> = c
            .tried
            .iter()
            .map(|(g, e)| format!("{g}: {e:.4}"))
            .collect();
        s.push_str(&format!("; tried {}", tried.join(", ")));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choice_round_trips() {
        let c = AutoChoice {
            grid: GridSize::DEFAULT,
            estimated_nrmse: 0.0042,
            met: true,
            tried: Vec::new(),
        };
        assert_eq!(AutoChoice::decode(&c.encode()), Some(c));
        assert_eq!(
            AutoChoice::decode("grid=64x33x30 estimated=x met=true"),
            None
        );
    }
}

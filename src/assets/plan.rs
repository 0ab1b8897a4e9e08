//! What a scene needs baked: one job per asset, deduplicated across instances, and what is
//! left out because no receiver would use it ([`super::needs`]).

use std::sync::Arc;

use super::auto_grid::{self, AutoGrid};
use super::JobKind;
use super::{
    file_name, frame_of, needs, shape_of, tag_of, AssetCache, AssetJob, AssetTag, Plan, Skipped,
    AUTO_PROBES,
};
use crate::bake::{storage_bytes, GridSpec};
use crate::cache::{CacheError, Recipe};
use crate::import::Mesh;
use crate::raycast::RayScene;
use crate::scene::{GridChoice, GridSize, ResolvedScene};

impl AssetCache {
    /// Everything `scene` needs, deduplicated across instances: the environment products first,
    /// then grids and self-shadow FIVs, and what was left out because no receiver needs it (see
    /// [`needs`]). `meshes` are its imported meshes (their geometry is an input of the grids).
    pub fn plan(&self, scene: &ResolvedScene, meshes: &[Arc<Mesh>]) -> Result<Plan, CacheError> {
        self.plan_with(scene, meshes, None)
    }

    /// [`AssetCache::plan`], with the scene's ray caster where the caller has one (a prepared
    /// scene): which objects the camera sees is then found without building another.
    pub fn plan_with(
        &self,
        scene: &ResolvedScene,
        meshes: &[Arc<Mesh>],
        geometry: Option<&RayScene>,
    ) -> Result<Plan, CacheError> {
        let env_hash = self.hash(&scene.environment)?;
        let env_settings = Self::env_settings(scene);
        let env_name = file_name(&scene.environment);
        let env = self.env_job(scene)?;
        let mut jobs = Vec::new();
        let mut skipped = Vec::new();
        let fiv = &scene.desc.fiv;
        let only_needed = fiv.bake_only_needed;
        let bounds = needs::object_bounds(scene, meshes);
        // A scene that moves is planned for every frame at once: an object's grid is left out
        // only where no other object comes near it at any frame, and kept whole (its outer
        // shells too), so that an edit of the animation rebakes nothing; every object counts
        // as seen (the camera may turn to it).
        let animated = scene.is_animated();
        let poses: Vec<_> = if animated {
            needs::sampled_poses(scene, meshes)
        } else {
            Vec::new()
        };
        // Which objects the scene's camera sees, worked out only if a self-shadow job asks.
        let seen = std::cell::OnceCell::new();
        let seen_by_camera = || {
            seen.get_or_init(|| {
                if animated {
                    vec![true; scene.objects.len()]
                } else {
                    needs::seen_by_camera(scene, meshes, geometry)
                }
            })
            .clone()
        };
        let mut seen: Vec<(JobKind, AssetTag)> = Vec::new();
        let orientations = super::orientations::scene_orientations(scene);
        for (o, keys) in scene.objects.iter().zip(&orientations) {
            let shape = shape_of(o.scale);
            // A turning object is baked at each of its key orientations, any other in its frame.
            let frames: Vec<_> = if keys.is_empty() {
                vec![frame_of(o, fiv)]
            } else {
                keys.iter().map(|&q| super::key_frame(q)).collect()
            };
            let mesh_name = file_name(&scene.meshes[o.mesh]) + &scene.part_label(o.mesh);
            // What receives its shadow: the same at every key orientation.
            let probed = std::cell::OnceCell::new();
            // An `Auto` size is chosen once, at the first key, and followed by the others: their
            // grids are blended sample by sample, so they must be one size.
            let mut first_choice: Option<(Recipe, String)> = None;
            let count = frames.len();
            // What is left out is left out at every orientation: said once, for all of them.
            let skipped_name = if keys.is_empty() {
                mesh_name.clone()
            } else {
                format!("{mesh_name} ({count} orientations)")
            };
            let skip = |skipped: &mut Vec<Skipped>, index: usize, s: Skipped| {
                if index == 0 {
                    skipped.push(Skipped {
                        bytes: s.bytes * count as u64,
                        samples: s.samples * count as u64,
                        ..s
                    });
                }
            };
            for (index, frame) in frames.into_iter().enumerate() {
                // A turning object's keys are told apart in the reports.
                let mesh_name = if keys.is_empty() {
                    mesh_name.clone()
                } else {
                    format!("{mesh_name} (orientation {} of {count})", index + 1)
                };
                let frame_text =
                    frame.map_or_else(String::new, |q| format!(" frame={:?}", q.to_array()));
                for kind in [JobKind::OccluderGrid, JobKind::SelfShadow] {
                    let on = match kind {
                        JobKind::OccluderGrid => o.casts_by_grid(),
                        _ => o.self_shadowed_by_fivs(),
                    };
                    let tag = (kind, tag_of(o.mesh, shape, frame));
                    if !on || seen.contains(&tag) {
                        continue;
                    }
                    seen.push(tag);
                    // The imported surfaces, not the files: a texture, a colour or a .mtl edit
                    // changes no bake.
                    let inputs = vec![
                        ("env".to_string(), env_hash),
                        ("mesh geometry".to_string(), meshes[o.mesh].geometry_hash()),
                    ];
                    let identity = format!(
                        "{kind} mesh={}{} env={} shape={:?}{frame_text}",
                        scene.meshes[o.mesh].display(),
                        scene.part_label(o.mesh),
                        scene.environment.display(),
                        shape.to_array()
                    );
                    let mesh = Some((o.mesh, shape));
                    if kind == JobKind::SelfShadow {
                        // Instances of a mesh share its self-shadow data; a two-sided one shows its
                        // concave side, so only meshes that are one-sided everywhere may skip.
                        let one_sided = scene
                            .objects
                            .iter()
                            .filter(|x| x.mesh == o.mesh && x.self_shadowed_by_fivs())
                            .all(|x| !x.two_sided);
                        let sides = if one_sided { "" } else { " sides=2" };
                        let seen_anywhere = || {
                            let seen = seen_by_camera();
                            scene.objects.iter().enumerate().any(|(k, x)| {
                                x.mesh == o.mesh && x.self_shadowed_by_fivs() && seen[k]
                            })
                        };
                        let why = if !only_needed {
                            None
                        } else if one_sided && needs::is_convex(&meshes[o.mesh]) {
                            Some("convex and one-sided: E(N) already is its self-shadowed irradiance")
                        } else if !self.any_view && !seen_anywhere() {
                            Some("never seen from the scene's camera")
                        } else {
                            None
                        };
                        if let Some(why) = why {
                            let s = Skipped {
                                what: format!("self-shadow FIVs of {skipped_name}"),
                                why: why.into(),
                                bytes: meshes[o.mesh].positions.len() as u64
                                    * 9
                                    * storage_bytes(fiv.storage),
                                samples: meshes[o.mesh].positions.len() as u64,
                            };
                            skip(&mut skipped, index, s);
                            continue;
                        }
                        jobs.push(AssetJob {
                            kind,
                            name: format!("self-shadow FIVs of {mesh_name} under {env_name}"),
                            identity,
                            recipe: Recipe {
                                baker: kind.baker(),
                                version: kind.version(),
                                settings: format!(
                                "storage={:?} shape={:?}{frame_text}{sides} env: {env_settings}",
                                fiv.storage,
                                shape.to_array()
                            ),
                                inputs,
                            },
                            mesh,
                            spec: None,
                            auto: None,
                            frame,
                            both_sides: !one_sided,
                        });
                        continue;
                    }
                    // Probe points only for `Auto`: a fixed grid needs just the receivers' reach.
                    let probes = match fiv.grid {
                        GridChoice::Auto { .. } => AUTO_PROBES,
                        GridChoice::Fixed(_) => 0,
                    };
                    let receivers = probed.get_or_init(|| {
                        let mut receivers =
                            needs::receivers(scene, meshes, &bounds, o.mesh, shape, probes);
                        if animated {
                            let near_at_some_frame = receivers.reach.is_some()
                                || poses.iter().any(|(pose, bounds)| {
                                    (needs::receivers(pose, meshes, bounds, o.mesh, shape, 0).reach)
                                        .is_some()
                                });
                            // Whole: the full ρ_max, whatever the frames' receivers reach.
                            receivers.reach =
                                near_at_some_frame.then_some(GridSpec::RHO_MAX_FACTOR);
                        }
                        receivers
                    });
                    let full = |size: GridSize| {
                        GridSpec::new(size, fiv.spacing).with_mass(fiv.partial.needs_mass())
                    };
                    let spec_for = |size: GridSize| match (only_needed, receivers.reach) {
                        (true, Some(reach)) => needs::truncated(full(size), reach),
                        _ => full(size),
                    };
                    if only_needed && receivers.reach.is_none() {
                        let size = fiv.grid.fixed().unwrap_or(GridSize::PRESETS[0]);
                        let s = Skipped {
                            what: format!("{} occluder grid of {skipped_name}", fiv.grid),
                            why: "no other object within its ρ_max sphere".into(),
                            bytes: full(size).data_bytes(fiv.storage),
                            samples: size.samples(),
                        };
                        skip(&mut skipped, index, s);
                        continue;
                    }
                    // A mesh shown two-sided anywhere is a surface, not a solid: its grid's inside
                    // samples are not filled from where they leave it (bake::Occluder::solid).
                    let surface = scene
                        .objects
                        .iter()
                        .any(|x| x.mesh == o.mesh && x.casts_by_grid() && x.two_sided);
                    let surface_text = if surface { " surface" } else { "" };
                    let grid_job = |size: GridSize| {
                        let spec = spec_for(size);
                        AssetJob {
                        kind,
                        name: format!(
                            "{} occluder grid{} of {mesh_name} under {env_name}",
                            spec.size,
                            if spec.with_mass {
                                " with blocked radiance"
                            } else {
                                ""
                            }
                        ),
                        identity: identity.clone(),
                        recipe: Recipe {
                            baker: kind.baker(),
                            version: kind.version(),
                            settings: format!(
                                "{} storage={:?} shape={:?}{frame_text}{surface_text} env: {env_settings}",
                                spec.canonical(),
                                fiv.storage,
                                shape.to_array()
                            ),
                            inputs: inputs.clone(),
                        },
                        mesh,
                        spec: Some(spec),
                        auto: None,
                        frame,
                        both_sides: surface,
                    }
                    };
                    let note_shells = |skipped: &mut Vec<Skipped>, size: GridSize| {
                        let (f, t) = (full(size), spec_for(size));
                        if t.size.rho < f.size.rho {
                            skipped.push(Skipped {
                                what: format!(
                                    "{} of {} radial shells of the {size} grid of {mesh_name}",
                                    f.size.rho - t.size.rho,
                                    f.size.rho
                                ),
                                why: format!(
                                    "no receiver beyond {:.2} R (ρ_max is {} R)",
                                    receivers.reach.unwrap_or(0.0),
                                    f.rho_max_factor
                                ),
                                bytes: f.data_bytes(fiv.storage) - t.data_bytes(fiv.storage),
                                samples: f.size.samples() - t.size.samples(),
                            });
                        }
                    };
                    match fiv.grid {
                        GridChoice::Fixed(size) => {
                            note_shells(&mut skipped, size);
                            jobs.push(grid_job(size));
                        }
                        GridChoice::Auto { max_nrmse } => {
                            let candidates: Vec<AssetJob> =
                                GridSize::PRESETS.iter().map(|&g| grid_job(g)).collect();
                            let mut probe_hash = blake3::Hasher::new();
                            for p in &receivers.probes {
                                for v in [p.point, p.normal] {
                                    probe_hash.update(bytemuck::cast_slice(&v.to_array()));
                                }
                            }
                            let own_choice = Recipe {
                            baker: "grid-choice",
                            version: auto_grid::GRID_CHOICE_VERSION,
                            settings: format!(
                                "max_nrmse={max_nrmse} partial={:?} candidates={} probes={} storage={:?} shape={:?} env: {env_settings}",
                                fiv.partial,
                                candidates.iter().map(|c| c.recipe.settings.clone()).collect::<Vec<_>>().join(";"),
                                probe_hash.finalize().to_hex(),
                                fiv.storage,
                                shape.to_array()
                            ),
                            inputs: inputs.clone(),
                        };
                            let (choice, choice_identity) = first_choice
                                .get_or_insert_with(|| {
                                    (own_choice.clone(), format!("grid-choice {identity}"))
                                })
                                .clone();
                            jobs.push(AssetJob {
                                kind,
                                name: format!(
                                    "{} occluder grid of {mesh_name} under {env_name}",
                                    fiv.grid
                                ),
                                identity: format!("grid-choice {identity}"),
                                recipe: own_choice,
                                mesh,
                                spec: None,
                                frame,
                                auto: Some(Box::new(AutoGrid {
                                    max_nrmse,
                                    candidates,
                                    choice_identity,
                                    choice,
                                    probes: receivers.probes.clone(),
                                    partial: fiv.partial,
                                })),
                                both_sides: surface,
                            });
                        }
                    }
                }
            }
        }
        Ok(Plan {
            env,
            mesh_jobs: jobs,
            skipped,
        })
    }
}

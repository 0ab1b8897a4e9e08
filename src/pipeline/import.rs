//! The import stage: every file a resolved scene names read and checked (meshes refined for
//! self-shadowing, the world's extent bounded), before any lighting or geometry is built.

use std::sync::Arc;

use super::Error;
use crate::assets::{AssetCache, AssetReport};
use crate::env::{extract_lights, EnvLighting, EnvPlacement, Extraction, LightSplit};
use crate::import::{read_envmap, read_mesh_parts, ImportError, LatLongMap, Mesh, MeshParts};
use crate::scene::{ObjectInstance, ResolvedScene, SceneError};

/// A scene's files read: meshes (shared by their instances) and the environment map.
pub struct ImportedScene {
    pub scene: ResolvedScene,
    pub meshes: Vec<Arc<Mesh>>,
    /// The map as read: what the camera and the ground truth see.
    pub map: Arc<LatLongMap>,
    /// The map the FIV path is lit by: `map` cut below the horizon where the scene has a
    /// ground (`env::horizon`), else `map` itself.
    pub sky: Arc<LatLongMap>,
    /// The dominant sources of `sky`, split off as the scene's `environment.lights` says.
    pub extraction: Extraction,
    pub warnings: Vec<String>,
}

/// Imports every file a resolved scene references.
pub fn import_scene(scene: ResolvedScene) -> Result<ImportedScene, Error> {
    let mut warnings = scene.warnings.clone();
    let mut files: Vec<MeshParts> = Vec::with_capacity(scene.meshes.len());
    // Textures the meshes name are reported together, as the scene's own missing files are.
    let mut missing = Vec::new();
    for (k, path) in scene.meshes.iter().enumerate() {
        match read_mesh_parts(path) {
            Ok(mut parts) => {
                let self_shadowed = scene.objects.iter().any(|o| o.mesh == k && o.self_shadows);
                if self_shadowed {
                    // A deforming part gets no self-shadow FIVs, and keeps its file's vertices.
                    parts.parts = (parts.parts.into_iter())
                        .map(|mut p| {
                            if p.deform.is_empty() {
                                p.mesh = refined_for_self_shadows(p.mesh);
                            }
                            p
                        })
                        .collect();
                }
                files.push(parts);
            }
            Err(ImportError::MissingFiles { files, .. }) => {
                let (line, col) = scene.mesh_locations[k];
                missing.extend(files.into_iter().map(|(written, resolved)| {
                    crate::scene::MissingFile {
                        field: format!("texture of {} ({})", scene.mesh_fields[k], path.display()),
                        written,
                        instead: crate::input::not_a_file(&resolved),
                        resolved,
                        line,
                        col,
                    }
                }));
            }
            Err(e) => return Err(e.into()),
        }
    }
    if !missing.is_empty() {
        return Err(SceneError::MissingFiles {
            path: scene.path.clone(),
            files: missing,
        }
        .into());
    }
    for (file, path) in files.iter().zip(&scene.meshes) {
        for w in file.parts.iter().flat_map(|p| &p.mesh.stats.warnings) {
            warnings.push(format!("{}: {w}", path.display()));
        }
    }
    let (mut scene, meshes) = place_parts(scene, files)?;
    warnings.extend(deforming_remarks(&scene));
    if let Some(k) = find_ground(&scene, &meshes) {
        scene.objects[k].ground = true;
    }
    // Every pose the plan samples, so that a key or a file's motion carrying an object out of
    // range is refused before anything is built, as a still placement is.
    check_world_extent(&scene, |o| meshes[o.mesh].bounds())?;
    if scene.is_animated() {
        for t in scene.sampled_times() {
            // A deforming mesh's box as it is posed then (its vertices alone, no mesh built).
            let bounds = |o: &ObjectInstance| match &o.deform {
                Some(d) => crate::import::bounds_of(&d.pose(t).positions),
                None => meshes[o.mesh].bounds(),
            };
            check_world_extent(&scene.objects_at(t), bounds).map_err(|e| at_time(e, t))?;
        }
    }
    let map: Arc<LatLongMap> = Arc::new(read_envmap(&scene.environment)?);
    if map.repairs.total() > 0 {
        warnings.push(format!("{}: {}", scene.environment.display(), map.repairs));
    }
    let lights = &scene.desc.environment.lights;
    let (sky, extraction) = if scene.ground().is_some() {
        let sky = crate::env::horizon::above_horizon(&map);
        let extraction = crate::env::extract_lights_above_horizon(&sky, lights);
        (Arc::new(sky), extraction)
    } else {
        (map.clone(), extract_lights(&map, lights))
    };
    Ok(ImportedScene {
        scene,
        meshes,
        map,
        sky,
        extraction,
        warnings,
    })
}

/// Once a file, what the FIV path does with its parts that change shape.
fn deforming_remarks(scene: &ResolvedScene) -> Vec<String> {
    let mut by_file: Vec<(&std::path::Path, Vec<&str>)> = Vec::new();
    for o in scene.objects.iter().filter(|o| o.deform.is_some()) {
        let (file, part) = (
            scene.meshes[o.mesh].as_path(),
            scene.mesh_parts[o.mesh].as_str(),
        );
        match by_file.iter_mut().find(|(f, _)| *f == file) {
            Some((_, parts)) if !parts.contains(&part) => parts.push(part),
            Some(_) => {}
            None => by_file.push((file, vec![part])),
        }
    }
    (by_file.into_iter())
        .map(|(file, parts)| {
            format!(
                "{}: {} {} shape: a receiver, shadowed by the rest and casting in the split-off \
                 lights' shadow maps, but with no grid or self-shadow FIVs from the map (those \
                 are baked in one shape)",
                file.display(),
                parts.join(", "),
                if parts.len() == 1 {
                    "changes"
                } else {
                    "change"
                }
            )
        })
        .collect()
}

/// Each object whose mesh file moves in parts (`import::read_mesh_parts`) made one object a
/// part: the part's mesh, and its motion under the object's clip. A file of one part that does
/// not move keeps its mesh index, so a still scene is as it was. The scene's time range, where
/// the scene file sets none, grows to cover the parts' keys, and the scene is posed at its
/// start.
fn place_parts(
    mut scene: ResolvedScene,
    files: Vec<MeshParts>,
) -> Result<(ResolvedScene, Vec<Arc<Mesh>>), Error> {
    // Per file, the mesh index of each of its parts: the first keeps the file's.
    let mut meshes: Vec<Arc<Mesh>> = Vec::with_capacity(files.len());
    let mut extra: Vec<Arc<Mesh>> = Vec::new();
    let mut part_meshes: Vec<Vec<usize>> = Vec::with_capacity(files.len());
    let mut motions = Vec::with_capacity(files.len());
    let first_extra = files.len();
    scene.mesh_parts = vec![String::new(); files.len()];
    for (k, file) in files.into_iter().enumerate() {
        let mut indices = Vec::new();
        let mut file_motions = Vec::new();
        let several = file.parts.len() > 1
            || (file.parts.iter()).any(|p| !p.motion.is_empty() || !p.deform.is_empty());
        for (i, part) in file.parts.into_iter().enumerate() {
            let label = if several {
                part.name.clone()
            } else {
                String::new()
            };
            if i == 0 {
                scene.mesh_parts[k] = label;
                meshes.push(Arc::new(part.mesh));
                indices.push(k);
            } else {
                indices.push(first_extra + extra.len());
                extra.push(Arc::new(part.mesh));
                scene.meshes.push(scene.meshes[k].clone());
                scene.mesh_locations.push(scene.mesh_locations[k]);
                scene.mesh_fields.push(scene.mesh_fields[k].clone());
                scene.mesh_parts.push(label);
            }
            file_motions.push((part.name, part.motion, part.deform));
        }
        part_meshes.push(indices);
        motions.push((file_motions, file.clips));
    }
    meshes.extend(extra);
    // The deforming parts' meshes that an object already poses: a second object posing one
    // (under another clip, say) gets a mesh of its own.
    let mut posed_meshes: Vec<usize> = Vec::new();
    let mut objects = Vec::with_capacity(scene.objects.len());
    let mut split = false;
    for o in std::mem::take(&mut scene.objects) {
        let (parts, clips) = &motions[o.mesh];
        let object_error = |message: String| SceneError::Object {
            path: scene.path.clone(),
            object: format!("{} ({})", o.name, scene.meshes[o.mesh].display()),
            message,
        };
        let clip = match &o.clip {
            None => 0,
            Some(choice) => {
                let found = match choice {
                    crate::scene::Clip::Index(i) => (*i as usize) < clips.len(),
                    crate::scene::Clip::Name(n) => clips.iter().any(|c| c == n),
                };
                if !found {
                    let have = if clips.is_empty() {
                        "the file has no animations".to_string()
                    } else {
                        format!(
                            "expected one of its animations: {} (or their indices 0 to {})",
                            clips
                                .iter()
                                .map(|c| format!("\"{c}\""))
                                .collect::<Vec<_>>()
                                .join(", "),
                            clips.len() - 1
                        )
                    };
                    return Err(object_error(format!("clip: {choice}: {have}")).into());
                }
                match choice {
                    crate::scene::Clip::Index(i) => *i as usize,
                    crate::scene::Clip::Name(n) => clips.iter().position(|c| c == n).unwrap_or(0),
                }
            }
        };
        if parts.len() == 1 && parts[0].1.is_empty() && parts[0].2.is_empty() {
            objects.push(o);
            continue;
        }
        split = true;
        for ((name, motion, deform), &mesh) in parts.iter().zip(&part_meshes[o.mesh]) {
            let mut part = o.clone();
            part.mesh = mesh;
            part.name = format!("{} {name}", o.name);
            part.part = motion.get(clip).cloned();
            part.deform = deform.get(clip).cloned();
            if part.deform.is_some() {
                if posed_meshes.contains(&mesh) {
                    part.mesh = meshes.len();
                    meshes.push(meshes[mesh].clone());
                    scene.meshes.push(scene.meshes[mesh].clone());
                    scene.mesh_locations.push(scene.mesh_locations[mesh]);
                    scene.mesh_fields.push(scene.mesh_fields[mesh].clone());
                    scene.mesh_parts.push(scene.mesh_parts[mesh].clone());
                }
                posed_meshes.push(part.mesh);
            }
            objects.push(part);
        }
    }
    scene.objects = objects;
    if !split {
        return Ok((scene, meshes));
    }
    if scene.desc.time.is_none() {
        scene.time = scene
            .key_span()
            .map(|(start, end)| crate::scene::animation::TimeRange {
                start,
                end,
                fps: 24.0,
            });
    }
    let start = scene.time.map_or(0.0, |r| r.start);
    let mut scene = scene.objects_at(start);
    super::animate::pose_shapes(&scene, &mut meshes, start);
    for o in &mut scene.objects {
        // A clip that keys nothing of its shape leaves it as posed: a rigid mesh.
        if o.deform.as_ref().is_some_and(|d| d.span().is_none()) {
            o.deform = None;
        }
    }
    Ok((scene, meshes))
}

/// The longest edge a self-shadowed mesh keeps, in bounding radii: self-shadow FIVs are baked
/// per vertex and interpolated across triangles, so a coarse mesh's long triangles would smear
/// one vertex's occlusion over a whole face, and a wall of another part crossing a triangle
/// blends its two sides over the triangle's width (docs/accuracy.md, fixes 1, 10 and 14).
///
/// 0.05: against 0.1 (with crossed edges refined to 0.05 at walls), every cell of the matrix
/// is as good or better (the assembly × studio's FLIP 0.0246 → 0.0179) for 2.4–3.5× the
/// vertices of the coarse meshes; 0.025 at walls on top of it made the assembly worse.
pub const SELF_SHADOW_MAX_EDGE: f32 = 0.05;

/// Then split where a wall of another part stands on a vertex ([`crate::bake::walls`]) and at
/// creases ([`crate::import::CREASE_ANGLE_DEG`]), so each vertex's FIV is baked for one side.
fn refined_for_self_shadows(mesh: Mesh) -> Mesh {
    let (lo, hi) = mesh.bounds();
    let radius = (hi - lo).length() * 0.5;
    let (refined, added) = mesh.refined(SELF_SHADOW_MAX_EDGE * radius);
    let mesh = if added == 0 { mesh } else { refined };
    let (split, added) = crate::bake::walls::split_at_walls(&mesh);
    let mesh = if added == 0 { mesh } else { split };
    let (split, added) = mesh.split_at_creases(crate::import::CREASE_ANGLE_DEG);
    if added == 0 {
        mesh
    } else {
        split
    }
}

/// `e` said of the scene posed at `t` seconds.
fn at_time(e: Error, t: f64) -> Error {
    match e {
        Error::Scene(SceneError::Object {
            path,
            object,
            message,
        }) => SceneError::Object {
            path,
            object,
            message: format!("at {t} s, {message}"),
        }
        .into(),
        other => other,
    }
}

/// Every placed vertex within ±[`MAX_COORDINATE`](crate::import::MAX_COORDINATE): beyond it
/// squared distances and BVH quantisation overflow f32 (a 1e30 scale crashed the BVH builder).
fn check_world_extent(
    scene: &ResolvedScene,
    bounds: impl Fn(&ObjectInstance) -> (glam::Vec3, glam::Vec3),
) -> Result<(), Error> {
    let limit = crate::import::MAX_COORDINATE;
    for o in &scene.objects {
        let (lo, hi) = bounds(o);
        let corners = (0..8).map(|c| {
            let pick = |bit: u32, a: f32, b: f32| if c & bit == 0 { a } else { b };
            o.transform.transform_point3(glam::Vec3::new(
                pick(1, lo.x, hi.x),
                pick(2, lo.y, hi.y),
                pick(4, lo.z, hi.z),
            ))
        });
        for p in corners {
            if !p.is_finite() || p.abs().max_element() > limit {
                return Err(SceneError::Object {
                    path: scene.path.clone(),
                    object: format!("{} ({})", o.name, scene.meshes[o.mesh].display()),
                    message: format!(
                        "placed by its scale, rotation and translation it reaches ({:e}, {:e}, {:e}); \
                         expected every coordinate within ±{limit:e} scene units",
                        p.x, p.y, p.z
                    ),
                }
                .into());
            }
        }
    }
    Ok(())
}

impl ImportedScene {
    pub fn placement(&self) -> EnvPlacement {
        let e = &self.scene.desc.environment;
        EnvPlacement {
            rotation_y_deg: e.rotation_y,
            intensity: e.intensity,
        }
    }

    /// The environment products, through the cache when one is given.
    pub fn lighting(
        &self,
        assets: Option<&AssetCache>,
    ) -> Result<(EnvLighting, Option<AssetReport>), Error> {
        let n = self.scene.desc.environment.cube_size as usize;
        let split = self.split();
        match assets {
            None => Ok((
                EnvLighting::split(self.map.clone(), &split, self.placement(), n),
                None,
            )),
            Some(cache) => {
                let env_job = cache.env_job(&self.scene)?;
                let (env, report) =
                    cache.env_products(&env_job, self.map.clone(), &split, self.placement(), n)?;
                Ok((env, Some(report)))
            }
        }
    }

    /// The map as the FIV path sees it and the lights taken out of it.
    pub fn split(&self) -> LightSplit {
        let mut split = LightSplit::from_extraction(&self.sky, &self.extraction);
        split.below_horizon_cut = self.scene.ground().is_some();
        split
    }
}

/// How far from one plane a ground's vertices may lie, as a share of its width: a floor
/// exported in single precision, or a terrain flattened to it, still is one plane.
pub const GROUND_FLATNESS: f32 = 1e-4;

/// The object that is the scene's ground, if one is: of the still shadow casters whose
/// vertices all lie in one horizontal plane (to [`GROUND_FLATNESS`] of their width), the
/// lowest, provided no other object lies wholly below its plane at any sampled time and the
/// camera never goes below it. A receiver on the far side of a plane would otherwise lose
/// the sky the plane's top side cuts away.
fn find_ground(scene: &ResolvedScene, meshes: &[Arc<Mesh>]) -> Option<usize> {
    let flat_height = |o: &crate::scene::ObjectInstance| -> Option<f32> {
        if !o.casts_shadows || o.moves() {
            return None;
        }
        let mesh = &meshes[o.mesh];
        let (mut lo, mut hi) = (glam::Vec3::INFINITY, glam::Vec3::NEG_INFINITY);
        for &p in &mesh.positions {
            let q = o.transform.transform_point3(p);
            (lo, hi) = (lo.min(q), hi.max(q));
        }
        let width = (hi.x - lo.x).min(hi.z - lo.z);
        (width > 0.0 && width.is_finite() && hi.y - lo.y <= GROUND_FLATNESS * width)
            .then_some(0.5 * (lo.y + hi.y))
    };
    let (k, height) = (scene.objects.iter().enumerate())
        .filter_map(|(k, o)| flat_height(o).map(|h| (k, h)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let times = if scene.is_animated() {
        scene.sampled_times()
    } else {
        vec![0.0]
    };
    for t in times {
        // A camera its keys make degenerate at `t` is refused when the frame is posed.
        let Ok(at) = scene.at(t) else { continue };
        if at.desc.camera.origin[1] <= height {
            return None;
        }
        for (j, o) in at.objects.iter().enumerate() {
            if j != k && top_of(o, &meshes[o.mesh]) <= height {
                return None;
            }
        }
    }
    Some(k)
}

/// The highest world `y` of `o`'s mesh box placed (its eight corners): an object whose top is
/// below a plane lies wholly below it.
fn top_of(o: &crate::scene::ObjectInstance, mesh: &Mesh) -> f32 {
    let (lo, hi) = mesh.bounds();
    (0..8)
        .map(|c| {
            let corner = glam::Vec3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            );
            o.transform.transform_point3(corner).y
        })
        .fold(f32::NEG_INFINITY, f32::max)
}

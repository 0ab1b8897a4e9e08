//! [`SceneDesc`] → [`ResolvedScene`]: paths resolved against the scene file's folder and checked
//! (all missing files reported together), transforms built, shared meshes deduplicated.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Affine3A, Vec3};

use super::animation::{euler_degrees, ObjectAnimation, Placement, TimeRange};
use super::parse::{find_field, find_nth_field, find_string_literal};
use super::schema::SceneDesc;
use super::{MissingFile, SceneError};

/// A scene ready for import: every path absolute-or-relative-to-cwd and known to exist.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedScene {
    /// The scene file.
    pub path: PathBuf,
    pub desc: SceneDesc,
    pub environment: PathBuf,
    /// Distinct mesh files; objects refer to them by index, so instances share one import.
    pub meshes: Vec<PathBuf>,
    /// Per mesh, where the scene first names it (line, column), for errors about files the
    /// mesh itself names (its textures).
    pub mesh_locations: Vec<(usize, usize)>,
    /// Per mesh, the field that first names it (`objects[2].mesh`).
    pub mesh_fields: Vec<String>,
    pub objects: Vec<ObjectInstance>,
    /// Non-fatal remarks (exact duplicate objects merged).
    pub warnings: Vec<String>,
    /// The seconds the scene's animation is rendered over: `time`, or the span of its keys at
    /// 24 fps; `None` for a still scene.
    pub time: Option<TimeRange>,
    /// The environment's intensity at the time the scene is posed at, as a factor on
    /// `desc.environment.intensity` (which a keyed intensity sets to 1): the frame is the
    /// frame at that intensity scaled, everything being linear in the map's radiance.
    pub intensity_factor: f32,
    /// Where `camera.animation` is written, for errors found when the camera is posed.
    pub camera_keys_location: (usize, usize),
    /// The camera as written, which a pose starts from (`desc.camera` is the posed one).
    pub camera_rest: super::schema::CameraDesc,
    /// Per mesh, the part of its file it is where the file moves in parts (`node 3 "arm"`,
    /// a USD prim's path); empty for a whole file. Meshes of one file share its path.
    pub mesh_parts: Vec<String>,
}

/// One placed object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectInstance {
    pub name: String,
    /// Index into [`ResolvedScene::meshes`].
    pub mesh: usize,
    /// Object → world.
    pub transform: Affine3A,
    /// The scale part of `transform`, per axis.
    pub scale: Vec3,
    /// The scene's albedo override (`None`: the mesh file's materials).
    pub albedo: Option<Vec3>,
    pub two_sided: bool,
    pub casts_shadows: bool,
    pub self_shadows: bool,
    /// Its keyed placement, if it moves; `transform` is then the placement at the time the
    /// scene is posed at ([`ResolvedScene::at`]).
    pub animation: Option<Arc<ObjectAnimation>>,
    /// Its placement as written, which the animation's keyed parts replace.
    pub rest: Placement,
    /// The mesh file's animation it plays (`None`: the first).
    pub clip: Option<super::schema::Clip>,
    /// For one rigid part of an animated mesh file (`import::read_mesh_parts`): how the part
    /// moves in the file's frame, under the object's placement.
    pub part: Option<Arc<crate::keyframes::NodeChain>>,
    /// For a part of a mesh file that changes shape (a glTF skin or morph targets): how its
    /// vertices move in its frame. Its mesh is its own (no other object shares it), posed at
    /// the time the scene is posed at by the pipeline (`PreparedScene::set_time`).
    pub deform: Option<Arc<crate::deform::Deformer>>,
    /// The scene's keyed `rotation_y`, which turns every object the other way under the map
    /// ([`super::animation::MapTurn`]); `None` where the map's rotation is not keyed.
    pub map_turn: Option<Arc<super::animation::MapTurn>>,
    /// Whether it is the scene's ground: a still, horizontal, planar shadow caster with every
    /// other object and the camera above it (`pipeline::import` finds it). The FIV path blocks
    /// the sky below its plane for every receiver (`env::horizon`) instead of baking it a grid;
    /// the ground truth traces it like any surface.
    pub ground: bool,
}

pub fn resolve_scene(
    path: &Path,
    text: &str,
    desc: SceneDesc,
) -> Result<ResolvedScene, SceneError> {
    check_camera(path, text, &desc)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut missing = Vec::new();
    let mut occurrences: Vec<(String, usize)> = Vec::new();
    let mut check = |field: String, written: &str| -> PathBuf {
        let joined = dir.join(written);
        let resolved = std::path::absolute(&joined).unwrap_or(joined);
        // Locate the n-th occurrence of this literal, so repeated paths point at the right line.
        let nth = occurrences.iter().filter(|(w, _)| w == written).count();
        occurrences.push((written.to_string(), nth));
        if !resolved.is_file() {
            // A literal written with escapes differs from its value: then the field it was
            // given in locates it.
            let (line, col) = find_string_literal(text, written, nth)
                .or_else(|| field_location(text, &field))
                .unwrap_or((1, 1));
            missing.push(MissingFile {
                field,
                written: written.to_string(),
                resolved: resolved.clone(),
                line,
                col,
                instead: crate::input::not_a_file(&resolved),
            });
        }
        resolved
    };
    let environment = check("environment.path".to_string(), &desc.environment.path);
    let mut meshes: Vec<PathBuf> = Vec::new();
    let mut mesh_fields: Vec<String> = Vec::new();
    let mut keys: Vec<PathBuf> = Vec::new();
    let mut objects = Vec::with_capacity(desc.objects.len());
    let mut duplicates: Vec<(usize, usize)> = Vec::new();
    let mut seen = std::collections::HashMap::new();
    let map_turn = (desc.environment.animation.as_ref())
        .and_then(|a| a.map_turn(desc.environment.rotation_y))
        .map(Arc::new);
    for (i, o) in desc.objects.iter().enumerate() {
        let resolved = check(format!("objects[{i}].mesh"), &o.mesh);
        // The same file reached by two spellings is one mesh.
        let key = std::fs::canonicalize(&resolved).unwrap_or_else(|_| resolved.clone());
        let mesh = match keys.iter().position(|k| *k == key) {
            Some(m) => m,
            None => {
                keys.push(key);
                meshes.push(resolved);
                mesh_fields.push(format!("objects[{i}].mesh"));
                meshes.len() - 1
            }
        };
        let rest = Placement {
            translation: Vec3::from(o.translation),
            rotation: euler_degrees(o.rotation),
            scale: o.scale.as_vec3(),
        };
        let animation = o.animation.clone().map(Arc::new);
        let placement = animation.as_ref().map_or(rest, |a| a.at(0.0, rest));
        let instance = ObjectInstance {
            name: o.name.clone().unwrap_or_else(|| format!("objects[{i}]")),
            mesh,
            transform: placement.matrix(),
            scale: placement.scale,
            albedo: o.albedo.map(Vec3::from),
            two_sided: o.two_sided,
            casts_shadows: o.casts_shadows,
            self_shadows: o.self_shadows,
            animation,
            rest,
            clip: o.clip.clone(),
            part: None,
            deform: None,
            map_turn: map_turn.clone(),
            ground: false,
        };
        // An exact copy adds nothing to the picture (the surfaces coincide) but costs every
        // stage: thousands of copies made the BVH build and the bakes quadratic. (Objects
        // that move are kept: two may part.)
        if instance.animation.is_some() {
            objects.push(instance);
            continue;
        }
        match seen.entry(instance.surfaces_key()) {
            std::collections::hash_map::Entry::Occupied(k) => duplicates.push((i, *k.get())),
            std::collections::hash_map::Entry::Vacant(v) => {
                v.insert(objects.len());
                objects.push(instance);
            }
        }
    }
    let mut warnings = Vec::new();
    if let Some(&(first, kept)) = duplicates.first() {
        warnings.push(format!(
            "{}: {} object{} exactly duplicate{} an earlier one (same mesh, transform, albedo and flags; \
             objects[{first}] repeats {}) and {} merged into it",
            path.display(),
            duplicates.len(),
            if duplicates.len() == 1 { "" } else { "s" },
            if duplicates.len() == 1 { "s" } else { "" },
            objects[kept].name,
            if duplicates.len() == 1 { "was" } else { "were" },
        ));
    }
    if !missing.is_empty() {
        return Err(SceneError::MissingFiles {
            path: path.to_path_buf(),
            files: missing,
        });
    }
    let mesh_locations = mesh_fields
        .iter()
        .map(|f| field_location(text, f).unwrap_or((1, 1)))
        .collect();
    let time = desc.time.or_else(|| {
        key_span(&desc).map(|(start, end)| TimeRange {
            start,
            end,
            fps: 24.0,
        })
    });
    let mut desc = desc;
    let keyed_intensity =
        (desc.environment.animation.as_ref()).is_some_and(|a| a.intensity.is_some());
    if keyed_intensity {
        desc.environment.intensity = 1.0;
    }
    let camera_rest = desc.camera.clone();
    let scene = ResolvedScene {
        path: path.to_path_buf(),
        desc,
        environment,
        meshes,
        mesh_locations,
        mesh_fields,
        objects,
        warnings,
        time,
        intensity_factor: 1.0,
        camera_keys_location: section_field_location(text, "camera", "animation").unwrap_or((1, 1)),
        camera_rest,
        mesh_parts: Vec::new(),
    };
    // Posed at the start of its time, so that a scene read is the scene of its first frame.
    match time {
        Some(range) => scene.at(range.start),
        None => Ok(scene),
    }
}

/// `s` made uniform where its components agree to a few ulps (a product of a file's scales
/// may round differently per axis): a grid factors a uniform scale out, so the part keeps
/// one grid.
fn uniform_if_close(s: Vec3) -> Vec3 {
    let (lo, hi) = (s.min_element(), s.max_element());
    if lo > 0.0 && (hi - lo) <= 4.0 * f32::EPSILON * hi {
        Vec3::splat(hi)
    } else {
        s
    }
}

/// The most frames [`ResolvedScene::sampled_times`] takes.
pub const MAX_SAMPLED_FRAMES: u64 = 240;

/// The span of every key in the scene, if any is keyed.
fn key_span(desc: &SceneDesc) -> Option<(f64, f64)> {
    let objects = desc
        .objects
        .iter()
        .filter_map(|o| o.animation.as_ref()?.span());
    let camera = desc.camera.animation.as_ref().and_then(|a| a.span());
    let env = desc.environment.animation.as_ref().and_then(|a| a.span());
    crate::keyframes::union(objects.chain(camera).chain(env))
}

impl Placement {
    /// Object → world: scale, then rotation, then translation.
    pub fn matrix(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

impl ResolvedScene {
    /// ` (part NAME)` for mesh `k` where it is one part of its file, else nothing: what tells
    /// the parts of one file apart in names and cache identities.
    pub fn part_label(&self, k: usize) -> String {
        match self.mesh_parts.get(k) {
            Some(p) if !p.is_empty() => format!(" (part {p})"),
            _ => String::new(),
        }
    }

    /// The scene with only its objects posed at `t` (the camera and the map as they are).
    pub fn objects_at(&self, t: f64) -> ResolvedScene {
        let mut posed = self.clone();
        for o in &mut posed.objects {
            o.pose(t);
        }
        posed
    }

    /// The span of every key in the scene and its objects' parts, if any is keyed.
    pub fn key_span(&self) -> Option<(f64, f64)> {
        let parts = self.objects.iter().filter_map(|o| o.part.as_ref()?.span());
        let shapes = self
            .objects
            .iter()
            .filter_map(|o| o.deform.as_ref()?.span());
        crate::keyframes::union(key_span(&self.desc).into_iter().chain(parts).chain(shapes))
    }

    /// The times a plan looks at to cover the scene's motion: every frame where there are up to
    /// `MAX_SAMPLED_FRAMES` (240), else that many spread evenly, and every key of every object.
    pub fn sampled_times(&self) -> Vec<f64> {
        let Some(range) = self.time else {
            return Vec::new();
        };
        let frames = range.last_frame() + 1;
        let step = frames.div_ceil(MAX_SAMPLED_FRAMES).max(1);
        let mut times: Vec<f64> = (0..frames)
            .step_by(step as usize)
            .map(|k| range.time_of(k))
            .collect();
        times.push(range.end);
        for o in &self.objects {
            let parts = o.part.iter().flat_map(|p| p.key_times());
            let keys = o.animation.iter().flat_map(|a| a.key_times());
            let shapes = o.deform.iter().flat_map(|d| d.key_times());
            times.extend(
                parts
                    .chain(keys)
                    .chain(shapes)
                    .filter(|t| (range.start..=range.end).contains(t)),
            );
        }
        let map_keys = (self.desc.environment.animation.iter())
            .flat_map(|a| crate::keyframes::times_of(&a.rotation_y))
            .filter(|t| (range.start..=range.end).contains(t));
        times.extend(map_keys);
        times.sort_by(f64::total_cmp);
        times.dedup();
        times
    }

    /// The index of the object that is the scene's ground ([`ObjectInstance::ground`]).
    pub fn ground(&self) -> Option<usize> {
        self.objects.iter().position(|o| o.ground)
    }

    /// Whether anything in the scene is keyed.
    pub fn is_animated(&self) -> bool {
        let d = &self.desc;
        self.objects.iter().any(|o| o.moves())
            || d.camera.animation.is_some()
            || d.environment.animation.is_some()
    }

    /// The scene posed at `t` seconds: every keyed object placed, the camera moved and the
    /// intensity set as they are then. Meshes, paths and settings are those of `self`, so the
    /// posed scene needs nothing imported or baked that `self` did not. Refuses a camera
    /// whose keys make it degenerate at `t`.
    pub fn at(&self, t: f64) -> Result<ResolvedScene, SceneError> {
        let mut posed = self.objects_at(t);
        let c = &mut posed.desc.camera;
        let turn = (self.desc.environment.animation.as_ref())
            .and_then(|a| a.map_turn(self.desc.environment.rotation_y));
        if turn.is_some() {
            // Turned from the camera as written, not from the last pose's turn.
            let rest = &self.camera_rest;
            (c.origin, c.target, c.up, c.fov) = (rest.origin, rest.target, rest.up, rest.fov);
        }
        if let Some(a) = &c.animation {
            let (origin, target, fov) = a.at(t, (c.origin, c.target, c.fov));
            (c.origin, c.target) = (origin, target);
            c.fov = fov.clamp(1e-3, 179.999);
        }
        // The map's keyed turn: the camera turns with the objects, the other way.
        if let Some(turn) = turn {
            let r = turn.at(t);
            let turned = |v: [f32; 3]| (r * Vec3::from(v)).to_array();
            (c.origin, c.target, c.up) = (turned(c.origin), turned(c.target), turned(c.up));
        }
        if let Some(a) = &posed.desc.environment.animation {
            posed.intensity_factor = a.intensity_at(t, 1.0);
        }
        if let (Some(_), Some((_, message))) =
            (&self.desc.camera.animation, camera_problem(&posed.desc))
        {
            let (line, col) = self.camera_keys_location;
            return Err(SceneError::Parse {
                path: self.path.clone(),
                line,
                col,
                message: format!("field `camera.animation`: at {t} s, {message}"),
            });
        }
        Ok(posed)
    }
}

impl ObjectInstance {
    /// Whether it moves: keyed in the scene file, or a moving or deforming part of its mesh
    /// file.
    pub fn moves(&self) -> bool {
        self.animation.is_some() || self.part.is_some() || self.deform.is_some()
    }

    /// Whether the FIV path bakes it an occluder grid: a caster other than the ground, whose
    /// shadow is the sky cut below its plane (it stays in the lights' shadow maps), and rigid
    /// (a grid is baked in one shape; a deforming mesh casts in the lights' shadow maps only).
    pub fn casts_by_grid(&self) -> bool {
        self.casts_shadows && !self.ground && self.deform.is_none()
    }

    /// Whether the FIV path bakes it self-shadow FIVs: per vertex, in one shape, so never for
    /// a deforming mesh (the lights' shadow maps still shadow it by itself).
    pub fn self_shadowed_by_fivs(&self) -> bool {
        self.self_shadows && self.deform.is_none()
    }

    /// Whether its rotation relative to the map changes over time (it is then baked at several
    /// orientations, `assets::orientations`): keyed, or under a keyed turn of the map.
    pub fn turns(&self) -> bool {
        self.animation.as_ref().is_some_and(|a| a.rotates())
            || self.part.as_ref().is_some_and(|p| p.rotates())
            || self.map_turn.is_some()
    }

    /// Places it as it is at `t`: its keyed placement, then its part's motion under it, then
    /// the map's keyed turn about the world's Y axis.
    pub fn pose(&mut self, t: f64) {
        if !self.moves() && self.map_turn.is_none() {
            return;
        }
        let p = (self.animation.as_ref()).map_or(self.rest, |a| a.at(t, self.rest));
        (self.transform, self.scale) = match &self.part {
            None => (p.matrix(), p.scale),
            Some(part) => {
                let (frame, scale) = part.at(t);
                (p.matrix() * frame, uniform_if_close(p.scale * scale))
            }
        };
        if let Some(turn) = &self.map_turn {
            self.transform = Affine3A::from_quat(turn.at(t)) * self.transform;
        }
    }

    /// Equal for the same surfaces shaded the same way (names may differ): the mesh, the
    /// transform's and albedo's bits, and the flags.
    fn surfaces_key(&self) -> (usize, Vec<u32>, [bool; 3]) {
        let bits = self
            .transform
            .to_cols_array()
            .into_iter()
            .chain(self.albedo.map_or([f32::NAN; 3], |a| a.to_array()))
            .map(f32::to_bits)
            .collect();
        (
            self.mesh,
            bits,
            [self.two_sided, self.casts_shadows, self.self_shadows],
        )
    }
}

/// Where `environment.path` or `objects[i].mesh` is written: the first `path:` after
/// `environment:`, or the i-th `mesh:` (every object has one).
fn field_location(text: &str, field: &str) -> Option<(usize, usize)> {
    if let Some(i) = field
        .strip_prefix("objects[")
        .and_then(|r| r.strip_suffix("].mesh"))
    {
        return find_nth_field(text, "mesh", i.parse().ok()?);
    }
    section_field_location(text, "environment", "path")
}

/// Where the first `field:` after `section:` is written.
fn section_field_location(text: &str, section: &str, field: &str) -> Option<(usize, usize)> {
    let (line, _) = find_field(text, section)?;
    let start: usize = text
        .split_inclusive('\n')
        .take(line - 1)
        .map(str::len)
        .sum();
    let (l, c) = find_field(&text[start..], field)?;
    Some((line + l - 1, c))
}

/// What makes the scene's camera degenerate, with the field to point at.
fn camera_problem(desc: &SceneDesc) -> Option<(&'static str, &'static str)> {
    let c = &desc.camera;
    let forward = Vec3::from(c.target) - Vec3::from(c.origin);
    if forward.length_squared() == 0.0 {
        Some(("target", "`target` must differ from `origin`"))
    } else if forward.normalize().cross(Vec3::from(c.up)).length() < 1e-6 {
        Some((
            "up",
            "`up` (default (0, 1, 0)) must not be zero or parallel to the view direction",
        ))
    } else {
        None
    }
}

fn check_camera(path: &Path, text: &str, desc: &SceneDesc) -> Result<(), SceneError> {
    match camera_problem(desc) {
        None => Ok(()),
        Some((field, message)) => {
            // A defaulted field is not in the text: point at the camera section instead.
            let (line, col) = find_field(text, field)
                .or_else(|| find_field(text, "camera"))
                .unwrap_or((1, 1));
            Err(SceneError::Parse {
                path: path.to_path_buf(),
                line,
                col,
                message: format!("field `camera.{field}`: {message}"),
            })
        }
    }
}

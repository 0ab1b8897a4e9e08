//! A glTF file's node animations (glTF 2.0 §3.11): each animation is a clip, each channel keys
//! one node's translation, rotation or scale. A node a channel keys, with the nodes under it
//! that are not keyed themselves, moves as one rigid part (`super::read_gltf_parts`); how a part
//! moves is the chain of its ancestors' keys ([`NodeChain`]).

use std::collections::{HashMap, HashSet};

use glam::{Quat, Vec3};
use gltf::animation::util::ReadOutputs;

use crate::keyframes::{Extend, Interpolation, NodeChain, NodeKeys, Track};

/// One node's keys in one clip.
#[derive(Debug, Clone, Default)]
struct NodeTracks {
    translation: Option<Track<[f32; 3]>>,
    rotation: Option<Track<[f32; 4]>>,
    scale: Option<Track<[f32; 3]>>,
    /// Per morph target of the node's mesh, its weight's keys (empty: none keyed).
    weights: Vec<Track<f32>>,
}

/// The file's clips, read and checked.
#[derive(Debug, Default)]
pub(super) struct Clips {
    /// Per clip: its name (`animation N` where the file gives none) and its nodes' keys.
    clips: Vec<(String, HashMap<usize, NodeTracks>)>,
    /// Every node some clip keys the translation, rotation or scale of.
    pub(super) keyed: HashSet<usize>,
    /// Every node some clip keys the morph-target weights of.
    pub(super) weighted: HashSet<usize>,
}

impl Clips {
    /// Reads every animation's channels; what fiv does not play is said in `warnings`, once.
    pub(super) fn read(
        document: &gltf::Document,
        buffers: &[gltf::buffer::Data],
        warnings: &mut Vec<String>,
    ) -> Result<Clips, String> {
        let mut clips = Clips::default();
        for animation in document.animations() {
            let name = animation.name().map_or_else(
                || format!("animation {}", animation.index()),
                str::to_string,
            );
            let mut nodes: HashMap<usize, NodeTracks> = HashMap::new();
            for channel in animation.channels() {
                let at = |m: String| {
                    format!(
                        "animation {} (\"{name}\") channel {}: {m}",
                        animation.index(),
                        channel.index()
                    )
                };
                let sampler = channel.sampler();
                let interpolation = match sampler.interpolation() {
                    gltf::animation::Interpolation::Linear => Interpolation::Linear,
                    gltf::animation::Interpolation::Step => Interpolation::Step,
                    gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
                };
                super::checks::check_accessor(&sampler.input(), buffers, "animation input")
                    .map_err(at)?;
                super::checks::check_accessor(&sampler.output(), buffers, "animation output")
                    .map_err(at)?;
                let reader = channel.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
                let times: Vec<f64> = reader
                    .read_inputs()
                    .ok_or_else(|| at("its input accessor cannot be read".into()))?
                    .map(f64::from)
                    .collect();
                let outputs = reader
                    .read_outputs()
                    .ok_or_else(|| at("its output accessor cannot be read".into()))?;
                let node = channel.target().node().index();
                let tracks = nodes.entry(node).or_default();
                let what = |p: &str| format!("node {node}'s {p}");
                match outputs {
                    ReadOutputs::Translations(v) => {
                        tracks.translation = Some(
                            Track::new(times, v.collect(), interpolation)
                                .map_err(|m| at(format!("{}: {m}", what("translation"))))?,
                        )
                    }
                    ReadOutputs::Rotations(v) => {
                        tracks.rotation = Some(
                            Track::new(times, v.into_f32().collect(), interpolation)
                                .map_err(|m| at(format!("{}: {m}", what("rotation"))))?,
                        )
                    }
                    ReadOutputs::Scales(v) => {
                        tracks.scale = Some(
                            Track::new(times, v.collect(), interpolation)
                                .map_err(|m| at(format!("{}: {m}", what("scale"))))?,
                        )
                    }
                    ReadOutputs::MorphTargetWeights(v) => {
                        let targets = (channel.target().node().mesh())
                            .and_then(|m| m.primitives().next())
                            .map_or(0, |p| p.morph_targets().len());
                        tracks.weights =
                            weight_tracks(times, v.into_f32().collect(), targets, interpolation)
                                .map_err(|m| at(format!("{}: {m}", what("weights"))))?;
                        clips.weighted.insert(node);
                        continue;
                    }
                }
                clips.keyed.insert(node);
            }
            clips.clips.push((name, nodes));
        }
        if document
            .extensions_used()
            .any(|e| e == "KHR_animation_pointer")
        {
            warnings
                .push("KHR_animation_pointer is not supported: its channels are not played".into());
        }
        Ok(clips)
    }

    /// The clips' names, in the file's order.
    pub(super) fn names(&self) -> Vec<String> {
        self.clips.iter().map(|(n, _)| n.clone()).collect()
    }

    /// How many clips the file has.
    pub(super) fn len(&self) -> usize {
        self.clips.len()
    }

    /// Per clip, the keys of node `node`'s morph-target weights (empty: not keyed).
    pub(super) fn weights(&self, node: usize) -> Vec<Vec<Track<f32>>> {
        (self.clips.iter())
            .map(|(_, keyed)| {
                keyed
                    .get(&node)
                    .map_or_else(Vec::new, |t| t.weights.clone())
            })
            .collect()
    }

    /// Per clip, how the part whose node is `path.last()` moves: `path` is the chain of nodes
    /// from the root down to it. A file without clips has one: the nodes as they rest.
    pub(super) fn chains_or_rest(
        &self,
        document: &gltf::Document,
        path: &[usize],
    ) -> Vec<NodeChain> {
        if self.clips.is_empty() {
            let rest = Clips {
                clips: vec![(String::new(), HashMap::new())],
                ..Default::default()
            };
            return rest.chains(document, path);
        }
        self.chains(document, path)
    }

    /// Per clip, how the part whose node is `path.last()` moves: `path` is the chain of nodes
    /// from the root down to it.
    pub(super) fn chains(&self, document: &gltf::Document, path: &[usize]) -> Vec<NodeChain> {
        let nodes: Vec<gltf::Node> = document.nodes().collect();
        self.clips
            .iter()
            .map(|(_, keyed)| NodeChain {
                nodes: path
                    .iter()
                    .map(|&n| {
                        let (t, r, s) = nodes[n].transform().decomposed();
                        let tracks = keyed.get(&n).cloned().unwrap_or_default();
                        NodeKeys {
                            translation: Vec3::from(t),
                            rotation: Quat::from_array(r).normalize(),
                            scale: Vec3::from(s),
                            translation_keys: tracks.translation,
                            rotation_keys: tracks.rotation,
                            scale_keys: tracks.scale,
                        }
                    })
                    .collect(),
                extend: Extend::Hold,
            })
            .collect()
    }
}

/// A weights channel's flat outputs (glTF 2.0 §3.11: each key holds one weight a target, and
/// a spline's key its targets' in-tangents, then values, then out-tangents) as one track a
/// target.
fn weight_tracks(
    times: Vec<f64>,
    flat: Vec<f32>,
    targets: usize,
    interpolation: Interpolation,
) -> Result<Vec<Track<f32>>, String> {
    if targets == 0 {
        return Err("keyed, but the node's mesh has no morph targets".into());
    }
    let per_key = if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    if flat.len() != per_key * targets * times.len() {
        return Err(format!(
            "{} values for {} key times and {targets} morph targets; expected {}",
            flat.len(),
            times.len(),
            per_key * targets * times.len()
        ));
    }
    (0..targets)
        .map(|i| {
            let values = (0..times.len() * per_key)
                .map(|k| flat[k * targets + i])
                .collect();
            Track::new(times.clone(), values, interpolation).map_err(|m| format!("target {i}: {m}"))
        })
        .collect()
}

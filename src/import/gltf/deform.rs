//! A glTF node's skin (§3.7.3) and morph targets (§3.6.2.2), read alongside its primitives'
//! vertices into a [`Shape`], and how it moves under each clip ([`Deformer`]).

use std::sync::Arc;

use glam::{Affine3A, Mat3, Mat4, Vec3};
use gltf::accessor::Dimensions;

use super::animation::Clips;
use super::checks::{
    check_accessor, check_accessor_type, check_sparse_indices, FLOAT, FLOAT_OR_NORMALIZED,
    JOINT_INDICES,
};
use crate::deform::{Deformer, Morph, Shape, Skin};

/// The most `JOINTS_n`/`WEIGHTS_n` sets read (16 influences a vertex).
const MAX_SETS: u32 = 4;

/// Whether a node's mesh changes shape: it is skinned, or its morph targets are weighted (by a
/// clip's keys or by weights that are not all 0).
pub(super) fn deforms(node: &gltf::Node, clips: &Clips) -> bool {
    let Some(mesh) = node.mesh() else {
        return false;
    };
    let targets = mesh.primitives().any(|p| p.morph_targets().len() > 0);
    node.skin().is_some()
        || (targets
            && (clips.weighted.contains(&node.index())
                || rest_weights(node).iter().any(|&w| w != 0.0)))
}

/// The weights where none is keyed: the node's, else its mesh's, else none.
fn rest_weights(node: &gltf::Node) -> Vec<f32> {
    let mesh = node.mesh();
    let weights = node.weights().or_else(|| mesh.as_ref()?.weights());
    weights.map_or_else(Vec::new, <[f32]>::to_vec)
}

/// The file a deforming node is read from: what its joints' chains and keys come from.
pub(super) struct File<'a> {
    pub document: &'a gltf::Document,
    pub buffers: &'a [gltf::buffer::Data],
    pub clips: &'a Clips,
    /// Each node's parent.
    pub parents: &'a [Option<usize>],
}

/// What a deforming node's primitives add to its shape, primitive after primitive, in the
/// order their vertices were appended to the part's mesh.
#[derive(Default)]
pub(super) struct ShapeReader {
    sets: usize,
    influences: Vec<[(u16, f32); 4]>,
    targets: usize,
    position_offsets: Vec<Vec<Vec3>>,
    normal_offsets: Vec<Vec<Vec3>>,
    vertices: usize,
    /// Joints a skinned primitive's vertices name: checked against the skin's count.
    joints: usize,
}

impl ShapeReader {
    /// Ready for `node`'s primitives: its `JOINTS_n` sets and morph-target count.
    pub(super) fn new(node: &gltf::Node) -> Result<ShapeReader, String> {
        let mesh = node.mesh().ok_or("has no mesh")?;
        let mut reader = ShapeReader {
            joints: node.skin().map_or(0, |s| s.joints().len()),
            ..Default::default()
        };
        if node.skin().is_some() {
            let sets = (0..MAX_SETS)
                .take_while(|&s| {
                    mesh.primitives()
                        .any(|p| p.get(&gltf::Semantic::Joints(s)).is_some())
                })
                .count();
            reader.sets = sets.max(1);
        }
        reader.targets = mesh
            .primitives()
            .next()
            .map_or(0, |p| p.morph_targets().len());
        reader.position_offsets = vec![Vec::new(); reader.targets];
        reader.normal_offsets = vec![Vec::new(); reader.targets];
        Ok(reader)
    }

    /// Reads the skin and morph attributes of `primitive`, whose `count` vertices were just
    /// appended to the part's mesh through `frame`.
    pub(super) fn read(
        &mut self,
        primitive: &gltf::Primitive,
        buffers: &[gltf::buffer::Data],
        frame: Mat4,
        count: usize,
    ) -> Result<(), String> {
        let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
        let first = self.vertices;
        self.vertices += count;
        if self.sets > 0 {
            self.influences
                .resize(self.vertices * self.sets, [(0, 0.0); 4]);
            for set in 0..self.sets as u32 {
                let (joints, weights) = (
                    primitive.get(&gltf::Semantic::Joints(set)),
                    primitive.get(&gltf::Semantic::Weights(set)),
                );
                let (Some(ja), Some(wa)) = (joints, weights) else {
                    continue;
                };
                let what = |s: &str| format!("{s}_{set}");
                check_accessor(&ja, buffers, &what("JOINTS"))?;
                check_accessor_type(&ja, &what("JOINTS"), &[Dimensions::Vec4], JOINT_INDICES)?;
                check_accessor(&wa, buffers, &what("WEIGHTS"))?;
                check_accessor_type(
                    &wa,
                    &what("WEIGHTS"),
                    &[Dimensions::Vec4],
                    FLOAT_OR_NORMALIZED,
                )?;
                for (name, a) in [("JOINTS", &ja), ("WEIGHTS", &wa)] {
                    check_sparse_indices(a, buffers)?;
                    if a.count() != count {
                        return Err(format!(
                            "accessor {} ({}): {} elements for the primitive's {count} vertices",
                            a.index(),
                            what(name),
                            a.count()
                        ));
                    }
                }
                let joints = reader
                    .read_joints(set)
                    .ok_or("JOINTS cannot be read")?
                    .into_u16();
                let weights = reader
                    .read_weights(set)
                    .ok_or("WEIGHTS cannot be read")?
                    .into_f32();
                for (v, (j, w)) in joints.zip(weights).enumerate() {
                    let bad_weight = w.iter().any(|x| !x.is_finite() || *x < 0.0);
                    if bad_weight {
                        return Err(format!(
                            "{} of vertex {v} is {w:?}; expected finite weights ≥ 0",
                            what("WEIGHTS")
                        ));
                    }
                    if let Some(k) = (0..4).find(|&k| w[k] != 0.0 && j[k] as usize >= self.joints) {
                        return Err(format!(
                            "{} of vertex {v} names joint {}, but the node's skin has {} joints",
                            what("JOINTS"),
                            j[k],
                            self.joints
                        ));
                    }
                    self.influences[(first + v) * self.sets + set as usize] =
                        std::array::from_fn(|k| (j[k], w[k]));
                }
            }
        }
        let targets = primitive.morph_targets().len();
        if targets != self.targets {
            return Err(format!(
                "has {targets} morph targets where the mesh's first primitive has {}; glTF \
                 requires every primitive of a mesh to have the same targets",
                self.targets
            ));
        }
        let linear = Mat3::from_mat4(frame);
        let normal_matrix = linear.inverse().transpose();
        for (i, target) in primitive.morph_targets().enumerate() {
            for (what, accessor) in [
                ("POSITION", target.positions()),
                ("NORMAL", target.normals()),
            ] {
                if let Some(a) = accessor {
                    let name = format!("morph target {i} {what}");
                    check_accessor(&a, buffers, &name)?;
                    check_accessor_type(&a, &name, &[Dimensions::Vec3], FLOAT)?;
                    check_sparse_indices(&a, buffers)?;
                    if a.count() != count {
                        return Err(format!(
                            "accessor {} ({name}): {} elements for the primitive's {count} vertices",
                            a.index(),
                            a.count()
                        ));
                    }
                }
            }
        }
        for (i, (positions, normals, _)) in reader.read_morph_targets().enumerate() {
            let p = &mut self.position_offsets[i];
            p.resize(first, Vec3::ZERO);
            if let Some(offsets) = positions {
                p.extend(offsets.map(|d| linear * Vec3::from(d)));
            }
            p.resize(self.vertices, Vec3::ZERO);
            let n = &mut self.normal_offsets[i];
            n.resize(first, Vec3::ZERO);
            if let Some(offsets) = normals {
                n.extend(offsets.map(|d| normal_matrix * Vec3::from(d)));
            }
            n.resize(self.vertices, Vec3::ZERO);
        }
        for (what, offsets) in [
            ("POSITION", &self.position_offsets),
            ("NORMAL", &self.normal_offsets),
        ] {
            for (i, target) in offsets.iter().enumerate() {
                if let Some((v, d)) = target[first..]
                    .iter()
                    .enumerate()
                    .find(|(_, d)| !d.is_finite())
                {
                    return Err(format!(
                        "morph target {i} {what} of vertex {v} is {d}; expected finite numbers"
                    ));
                }
            }
        }
        Ok(())
    }

    /// The node's shape (its vertices and normals as appended: `positions`, `normals`, empty
    /// where some primitive had none) and a deformer per clip of `clips` (one where it has
    /// none).
    pub(super) fn finish(
        self,
        node: &gltf::Node,
        file: &File,
        positions: Vec<Vec3>,
        normals: Vec<Vec3>,
    ) -> Result<Vec<Deformer>, String> {
        let File {
            document,
            buffers,
            clips,
            parents,
        } = *file;
        let (skin, joint_chains) = match node.skin() {
            None => (None, Vec::new()),
            Some(skin) => {
                let joints: Vec<gltf::Node> = skin.joints().collect();
                let inverse_binds = inverse_binds(&skin, buffers, joints.len())?;
                let chains: Vec<_> = (joints.iter())
                    .map(|j| clips.chains_or_rest(document, &path_to(j.index(), parents)))
                    .collect();
                (
                    Some(Skin {
                        influences: self.influences,
                        sets: self.sets,
                        inverse_binds,
                    }),
                    chains,
                )
            }
        };
        let morph = (self.targets > 0).then(|| {
            let mut rest_weights = rest_weights(node);
            rest_weights.resize(self.targets, 0.0);
            let normals = (self.normal_offsets.into_iter())
                .map(|n| {
                    if n.iter().all(|d| *d == Vec3::ZERO) {
                        Vec::new()
                    } else {
                        n
                    }
                })
                .collect();
            Morph {
                positions: self.position_offsets,
                normals,
                rest_weights,
            }
        });
        let n = positions.len();
        let shape = Arc::new(Shape {
            positions,
            normals: (normals.len() == n).then_some(normals),
            skin,
            morph,
        });
        let clip_count = clips.len().max(1);
        let weights = clips.weights(node.index());
        Ok((0..clip_count)
            .map(|c| Deformer {
                shape: shape.clone(),
                joints: joint_chains
                    .iter()
                    .map(|per_clip| per_clip[c].clone())
                    .collect(),
                weights: weights.get(c).cloned().unwrap_or_default(),
            })
            .collect())
    }
}

/// The nodes from the root down to `node`.
fn path_to(node: usize, parents: &[Option<usize>]) -> Vec<usize> {
    let mut path = vec![node];
    while let Some(p) = parents[*path.last().unwrap_or(&node)] {
        path.push(p);
    }
    path.reverse();
    path
}

/// A skin's inverse bind matrices, one a joint (the identity where the skin gives none).
fn inverse_binds(
    skin: &gltf::Skin,
    buffers: &[gltf::buffer::Data],
    joints: usize,
) -> Result<Vec<Affine3A>, String> {
    let Some(accessor) = skin.inverse_bind_matrices() else {
        return Ok(vec![Affine3A::IDENTITY; joints]);
    };
    let what = format!("skin {} inverseBindMatrices", skin.index());
    check_accessor(&accessor, buffers, &what)?;
    check_accessor_type(&accessor, &what, &[Dimensions::Mat4], FLOAT)?;
    if accessor.count() < joints {
        return Err(format!(
            "accessor {} ({what}): {} matrices for {joints} joints",
            accessor.index(),
            accessor.count()
        ));
    }
    let reader = skin.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
    let matrices = reader
        .read_inverse_bind_matrices()
        .ok_or_else(|| format!("{what} cannot be read"))?;
    matrices
        .take(joints)
        .enumerate()
        .map(|(k, m)| {
            let m = Mat4::from_cols_array_2d(&m);
            if !m.is_finite() {
                return Err(format!("{what}[{k}] holds a non-finite number"));
            }
            Ok(Affine3A::from_mat4(m))
        })
        .collect()
}

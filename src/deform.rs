//! Meshes that change shape over time: a glTF skin's linear blend skinning (glTF 2.0 §3.7.3)
//! and morph targets (§3.6.2.2), posed at a time from their keys.
//!
//! Plain data and math beside [`crate::keyframes`], below the importer that reads them and the
//! scene that poses them. FIV's occluders are rigid, so a deforming mesh is a *receiver*: the
//! pipeline re-poses its vertices each frame (and rebuilds that mesh's BVH), bakes it no grid
//! and no self-shadow FIVs, and says so (docs/animation.md, "Deforming meshes").

use std::sync::Arc;

use glam::{Affine3A, Mat3, Vec3};

use crate::keyframes::{union, NodeChain, Track};

/// Joints and weights per vertex, and each joint's inverse bind matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Skin {
    /// `sets` groups of four (joint, weight) per vertex, vertex after vertex (`JOINTS_n` /
    /// `WEIGHTS_n`); a joint indexes `inverse_binds`.
    pub influences: Vec<[(u16, f32); 4]>,
    pub sets: usize,
    /// Mesh space → each joint's space at bind time.
    pub inverse_binds: Vec<Affine3A>,
}

/// Offsets of the vertices (and their normals) that weights blend in.
#[derive(Debug, Clone, PartialEq)]
pub struct Morph {
    /// Per target, one offset a vertex.
    pub positions: Vec<Vec<Vec3>>,
    /// Per target, one offset a vertex, or empty where the target moves no normal.
    pub normals: Vec<Vec<Vec3>>,
    /// The weights where none is keyed (the node's or the mesh's `weights`, else 0).
    pub rest_weights: Vec<f32>,
}

/// A deforming mesh's vertices before any pose, and what moves them.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    pub positions: Vec<Vec3>,
    /// The file's normals, or `None`: the posed mesh's normals are computed from its triangles.
    pub normals: Option<Vec<Vec3>>,
    pub skin: Option<Skin>,
    pub morph: Option<Morph>,
}

/// How one shape moves under one clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Deformer {
    pub shape: Arc<Shape>,
    /// Per joint of the skin, the chain of nodes from the file's root down to it.
    pub joints: Vec<NodeChain>,
    /// Per morph target, its weight's keys; empty where the clip keys no weight.
    pub weights: Vec<Track<f32>>,
}

/// Vertices and normals at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    pub positions: Vec<Vec3>,
    /// Unit normals, or `None` where the shape has none (compute them from the triangles).
    pub normals: Option<Vec<Vec3>>,
}

impl Deformer {
    /// The span of its keys (`None`: nothing is keyed, the shape holds one pose).
    pub fn span(&self) -> Option<(f64, f64)> {
        let joints = self.joints.iter().filter_map(NodeChain::span);
        union(joints.chain(self.weights.iter().map(Track::span)))
    }

    /// Every key time of its joints and weights.
    pub fn key_times(&self) -> impl Iterator<Item = f64> + '_ {
        let joints = self.joints.iter().flat_map(NodeChain::key_times);
        joints.chain(self.weights.iter().flat_map(|w| w.times.iter().copied()))
    }

    /// The shape at `t` seconds: morph targets blended by their weights, then skinned by the
    /// joints where they are then.
    pub fn pose(&self, t: f64) -> Pose {
        let shape = &self.shape;
        let mut positions = shape.positions.clone();
        let mut normals = shape.normals.clone();
        if let Some(morph) = &shape.morph {
            let weights: Vec<f32> = if self.weights.len() == morph.positions.len() {
                self.weights.iter().map(|w| w.at(t)).collect()
            } else {
                morph.rest_weights.clone()
            };
            for (k, &w) in weights.iter().enumerate() {
                if w == 0.0 {
                    continue;
                }
                for (p, d) in positions.iter_mut().zip(&morph.positions[k]) {
                    *p += w * *d;
                }
                if let (Some(normals), Some(deltas)) = (&mut normals, morph.normals.get(k)) {
                    for (n, d) in normals.iter_mut().zip(deltas) {
                        *n += w * *d;
                    }
                }
            }
        }
        if let Some(skin) = &shape.skin {
            let matrices: Vec<Affine3A> = (self.joints.iter().zip(&skin.inverse_binds))
                .map(|(chain, inverse_bind)| chain.at(t).0 * *inverse_bind)
                .collect();
            for (v, p) in positions.iter_mut().enumerate() {
                let influences = &skin.influences[v * skin.sets..(v + 1) * skin.sets];
                let m = blend(&matrices, influences);
                *p = m.transform_point3(*p);
                if let Some(normals) = &mut normals {
                    normals[v] = cofactor(m.matrix3.into()) * normals[v];
                }
            }
        }
        if let Some(normals) = &mut normals {
            for n in normals {
                *n = n.normalize_or(Vec3::Y);
            }
        }
        Pose { positions, normals }
    }
}

/// `Σ wᵢ Mᵢ` over a vertex's influences, the weights scaled to sum to 1 (a file's may drift);
/// the identity where they sum to 0.
fn blend(matrices: &[Affine3A], influences: &[[(u16, f32); 4]]) -> Affine3A {
    let total: f32 = influences.iter().flatten().map(|&(_, w)| w).sum();
    if total <= 0.0 {
        return Affine3A::IDENTITY;
    }
    let mut m = Affine3A::ZERO;
    for &(joint, w) in influences.iter().flatten() {
        if w != 0.0 {
            let j = matrices[joint as usize];
            let s = w / total;
            m.matrix3 += j.matrix3 * s;
            m.translation += j.translation * s;
        }
    }
    m
}

/// The cofactor matrix of `m`: the inverse transpose times `det m`, which carries normals
/// through `m` (up to length) without dividing by a determinant that may be near 0.
fn cofactor(m: Mat3) -> Mat3 {
    Mat3::from_cols(
        m.y_axis.cross(m.z_axis),
        m.z_axis.cross(m.x_axis),
        m.x_axis.cross(m.y_axis),
    )
}

#[cfg(test)]
mod tests {
    use glam::Quat;

    use super::*;
    use crate::keyframes::{Interpolation, NodeKeys};

    /// A joint at `at`, turning about Z from 0 to `degrees` over one second.
    fn joint(at: Vec3, degrees: f32) -> NodeChain {
        let half = (degrees.to_radians() / 2.0, 0.0f32);
        let rotation = Track::new(
            vec![0.0, 1.0],
            vec![
                [0.0, 0.0, half.1.sin(), half.1.cos()],
                [0.0, 0.0, half.0.sin(), half.0.cos()],
            ],
            Interpolation::Linear,
        )
        .unwrap();
        NodeChain {
            nodes: vec![NodeKeys {
                translation: at,
                rotation: Quat::IDENTITY,
                scale: Vec3::ONE,
                rotation_keys: Some(rotation),
                ..Default::default()
            }],
            extend: Default::default(),
        }
    }

    /// Two joints, the second at x = 1 turning 90° about Z; a vertex bound to each, and one
    /// shared half and half.
    fn bar() -> Deformer {
        let positions = vec![Vec3::new(0.5, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::X];
        let skin = Skin {
            influences: vec![
                [(0, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)],
                [(1, 1.0), (0, 0.0), (0, 0.0), (0, 0.0)],
                // Weights that sum to 2: scaled to ½ and ½.
                [(0, 1.0), (1, 1.0), (0, 0.0), (0, 0.0)],
            ],
            sets: 1,
            inverse_binds: vec![Affine3A::IDENTITY, Affine3A::from_translation(-Vec3::X)],
        };
        Deformer {
            shape: Arc::new(Shape {
                positions,
                normals: Some(vec![Vec3::Y; 3]),
                skin: Some(skin),
                morph: None,
            }),
            joints: vec![joint(Vec3::ZERO, 0.0), joint(Vec3::X, 90.0)],
            weights: Vec::new(),
        }
    }

    #[test]
    fn skinning_against_hand_values() {
        let bar = bar();
        assert_eq!(bar.span(), Some((0.0, 1.0)));
        let rest = bar.pose(0.0);
        for (p, q) in rest.positions.iter().zip(&bar.shape.positions) {
            assert!(
                p.abs_diff_eq(*q, 1e-6),
                "at bind time the mesh is as written"
            );
        }
        let end = bar.pose(1.0);
        let [a, b, c] = [end.positions[0], end.positions[1], end.positions[2]];
        assert!(a.abs_diff_eq(Vec3::new(0.5, 0.0, 0.0), 1e-6), "{a}");
        // One past the turned joint: (1, 0) + R(90°)·(1, 0) = (1, 1).
        assert!(b.abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6), "{b}");
        // At the joint itself both matrices agree.
        assert!(c.abs_diff_eq(Vec3::X, 1e-6), "{c}");
        let n = end.normals.unwrap();
        assert!(n[0].abs_diff_eq(Vec3::Y, 1e-6));
        assert!(n[1].abs_diff_eq(-Vec3::X, 1e-6), "{}", n[1]);
        // Half way (45°) the shared vertex would be at the joint under either matrix; a
        // vertex bound to both at x = 2 is at the mean of (2, 0) and (1 + cos 45°, sin 45°).
        let mut both = bar.clone();
        Arc::make_mut(&mut both.shape).positions[2] = Vec3::new(2.0, 0.0, 0.0);
        let mid = both.pose(0.5).positions[2];
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let expected = (Vec3::new(2.0, 0.0, 0.0) + Vec3::new(1.0 + h, h, 0.0)) / 2.0;
        assert!(mid.abs_diff_eq(expected, 1e-5), "{mid} against {expected}");
    }

    #[test]
    fn morph_weights_blend_their_offsets() {
        let weights = Track::new(vec![0.0, 2.0], vec![0.0f32, 1.0], Interpolation::Linear);
        let morph = Deformer {
            shape: Arc::new(Shape {
                positions: vec![Vec3::ZERO, Vec3::X],
                normals: Some(vec![Vec3::Z; 2]),
                skin: None,
                morph: Some(Morph {
                    positions: vec![vec![Vec3::Y, Vec3::ZERO], vec![Vec3::Z, Vec3::Z]],
                    normals: vec![vec![Vec3::X, Vec3::ZERO], Vec::new()],
                    rest_weights: vec![0.25, 0.5],
                }),
            }),
            joints: Vec::new(),
            weights: vec![weights.clone().unwrap(), weights.unwrap()],
        };
        let p = morph.pose(1.0);
        assert!(p.positions[0].abs_diff_eq(Vec3::new(0.0, 0.5, 0.5), 1e-6));
        assert!(p.positions[1].abs_diff_eq(Vec3::new(1.0, 0.0, 0.5), 1e-6));
        let n = p.normals.unwrap();
        let expected = (Vec3::Z + 0.5 * Vec3::X).normalize();
        assert!(n[0].abs_diff_eq(expected, 1e-6) && n[1] == Vec3::Z);
        // No keys: the rest weights.
        let still = Deformer {
            weights: Vec::new(),
            ..morph
        };
        assert_eq!(still.span(), None);
        let p = still.pose(5.0);
        assert!(p.positions[0].abs_diff_eq(Vec3::new(0.0, 0.25, 0.5), 1e-6));
    }
}

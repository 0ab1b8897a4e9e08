//! A prepared scene moved through its time range: what a frame of an animation changes, and
//! nothing else. Meshes, the environment's products, every grid and self-shadow FIV, and each
//! mesh's BVH are the scene's, made once; a frame places the objects that move, re-poses the
//! meshes that change shape (a new mesh and BVH for each of those alone), fits the lights'
//! shadow maps to the casters where they now are, and scales the radiance by a keyed
//! intensity.

use std::sync::Arc;

use super::{Error, FivAssets, PreparedScene};
use crate::hdr::HdrImage;
use crate::import::Mesh;
use crate::raycast::RayScene;
use crate::render::cpu::PlacedGrid;
use crate::render::gpu::GpuFivRenderer;
use crate::render::{Camera, FivDevice, RenderStats};
use crate::scene::{ObjectInstance, ResolvedScene};

/// Places `grid` where its object `o` is: the rotation and translation of its transform, and
/// the uniform part of its scale (the rest is baked into the grid). The one placement of a
/// still scene's grids and of every frame's, so that a frame equals the still scene of its
/// transforms.
pub(super) fn place(grid: &mut PlacedGrid, o: &ObjectInstance) {
    let (_, rotation, translation) = o.transform.to_scale_rotation_translation();
    grid.rotation = rotation;
    grid.translation = translation;
    grid.scale = o.scale.abs().max_element();
}

fn same_bits(a: &glam::Affine3A, b: &glam::Affine3A) -> bool {
    let bits = |m: &glam::Affine3A| m.to_cols_array().map(f32::to_bits);
    bits(a) == bits(b)
}

/// Poses each deforming object's mesh (`scene` posed at `t`): a new mesh with the shape's
/// vertices and normals then, its triangles, materials and textures shared. A mesh whose pose
/// is what it holds already (the same time again, a clip holding still) is kept, so that
/// nothing built from it is built again. Returns whether any mesh was replaced.
pub(super) fn pose_shapes(scene: &ResolvedScene, meshes: &mut [Arc<Mesh>], t: f64) -> bool {
    let mut replaced = false;
    for o in &scene.objects {
        if let Some(d) = &o.deform {
            let pose = d.pose(t);
            let mesh = &meshes[o.mesh];
            let same = pose.positions == mesh.positions
                && pose.normals.as_ref().is_none_or(|n| *n == mesh.normals);
            if !same {
                meshes[o.mesh] = Arc::new(mesh.reshaped(pose.positions, pose.normals));
                replaced = true;
            }
        }
    }
    replaced
}

/// Where each object of a posed scene is, and its mesh then (a deforming object's is another
/// each frame): what the FIV data and a GPU upload were made for.
#[derive(Clone, Default)]
pub struct Placements {
    pub transforms: Vec<glam::Affine3A>,
    pub meshes: Vec<Arc<Mesh>>,
}

impl Placements {
    pub fn of(prepared: &PreparedScene) -> Placements {
        let objects = &prepared.scene.objects;
        Placements {
            transforms: objects.iter().map(|o| o.transform).collect(),
            meshes: objects
                .iter()
                .map(|o| prepared.meshes[o.mesh].clone())
                .collect(),
        }
    }

    /// The same transforms to the bit and the same meshes (the same `Arc`s).
    pub fn same(&self, other: &Placements) -> bool {
        self.transforms.len() == other.transforms.len()
            && (self.transforms.iter().zip(&other.transforms)).all(|(a, b)| same_bits(a, b))
            && self.meshes.len() == other.meshes.len()
            && (self.meshes.iter().zip(&other.meshes)).all(|(a, b)| Arc::ptr_eq(a, b))
    }
}

impl PreparedScene {
    /// Poses the scene at `t` seconds (`scene::ResolvedScene::at`): objects placed, deforming
    /// meshes posed, the camera moved, the intensity set. Nothing is imported or baked; the ray
    /// caster keeps its world where no object moved, and every mesh BVH but a deformed one's.
    pub fn set_time(&mut self, t: f64) -> Result<(), Error> {
        let posed = self.scene.at(t)?;
        let reshaped = pose_shapes(&posed, &mut self.meshes, t);
        let moved = reshaped
            || (posed.objects.iter().zip(&self.scene.objects))
                .any(|(a, b)| !same_bits(&a.transform, &b.transform));
        if moved {
            let instances = crate::raycast::scene_instances(&posed, &self.meshes);
            let geometry = RayScene::reusing(instances, Some(self.geometry.world().clone()));
            self.geometry = geometry;
        }
        self.scene = posed;
        Ok(())
    }

    /// The radiance of a frame rendered at the scene's base intensity, at the intensity of the
    /// time it is posed at (exact: every term is linear in the map's radiance).
    pub fn apply_intensity(&self, image: &mut HdrImage) {
        let k = self.scene.intensity_factor;
        if k != 1.0 {
            for p in &mut image.pixels {
                *p *= k;
            }
        }
    }
}

impl FivAssets {
    /// Moves the grids with their objects and fits the lights to `prepared` as it is now posed
    /// ([`PreparedScene::set_time`]); the CPU shadow maps are cast again only where an object
    /// moved. Returns whether anything moved.
    pub fn follow(&mut self, prepared: &PreparedScene) -> bool {
        let objects = &prepared.scene.objects;
        let now = Placements::of(prepared);
        if now.same(&self.cast_from) {
            return false;
        }
        for g in &mut self.grids {
            place(g, &objects[g.instance]);
        }
        for t in &mut self.turning {
            let r = objects[t.instance]
                .transform
                .to_scale_rotation_translation()
                .1;
            t.blend(r, &mut self.grids, &mut self.self_fivs);
        }
        self.lights = prepared.shadowed_lights();
        self.light_maps = Default::default();
        self.cast_from = now;
        true
    }
}

/// Renders the frames of a sequence on one device: on the GPU with one renderer whose scene is
/// uploaded once and moved each frame ([`GpuFivRenderer::follow`]), on the CPU with the twin
/// over the frame's scene.
#[derive(Default)]
pub struct SequenceRenderer<'c> {
    gpu: Option<GpuFivRenderer<'c>>,
    /// The placements the GPU's scene holds (`FivAssets::cast_from` when it was last moved).
    placed: Placements,
    uploads: usize,
}

impl<'c> SequenceRenderer<'c> {
    /// How many times the scene was uploaded to the GPU: once, unless a light's shadow map
    /// appeared or went away between frames.
    pub fn uploads(&self) -> usize {
        self.uploads
    }

    /// The FIV frame of `prepared` as now posed ([`PreparedScene::set_time`], with `fiv`
    /// following it: [`FivAssets::follow`]).
    pub fn render(
        &mut self,
        prepared: &PreparedScene,
        device: &'c FivDevice,
        camera: &Camera,
        fiv: &FivAssets,
    ) -> Result<(HdrImage, RenderStats), Error> {
        let cpu = prepared.fiv_renderer(fiv);
        let (mut image, stats) = match &device.gpu {
            Some(ctx) => {
                let same = self.placed.same(&fiv.cast_from);
                let moved = match self.gpu.take() {
                    // Nothing moved (a camera's or an intensity's key): all is as uploaded,
                    // the shadow maps included.
                    Some(gpu) if same => Some(gpu),
                    Some(mut gpu) => gpu.follow(&cpu)?.then_some(gpu),
                    None => None,
                };
                self.placed.clone_from(&fiv.cast_from);
                let mut gpu = match moved {
                    Some(gpu) => gpu,
                    None => {
                        self.uploads += 1;
                        GpuFivRenderer::new(ctx, &cpu)?
                    }
                };
                let frame = gpu.render(camera)?;
                self.gpu = Some(gpu);
                frame
            }
            None => cpu.render(camera, &|_| {}),
        };
        prepared.apply_intensity(&mut image);
        Ok((image, stats))
    }
}

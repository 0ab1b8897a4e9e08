//! A prepared scene moved through its time range: what a frame of an animation changes, and
//! nothing else. Meshes, the environment's products, every grid and self-shadow FIV, and each
//! mesh's BVH are the scene's, made once; a frame places the objects that move, fits the
//! lights' shadow maps to the casters where they now are, and scales the radiance by a keyed
//! intensity.

use super::{Error, FivAssets, PreparedScene};
use crate::hdr::HdrImage;
use crate::raycast::RayScene;
use crate::render::cpu::PlacedGrid;
use crate::render::gpu::GpuFivRenderer;
use crate::render::{Camera, FivDevice, RenderStats};
use crate::scene::ObjectInstance;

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

impl PreparedScene {
    /// Poses the scene at `t` seconds (`scene::ResolvedScene::at`): objects placed, the camera
    /// moved, the intensity set. Nothing is imported or baked; the ray caster keeps its world
    /// where no object moved.
    pub fn set_time(&mut self, t: f64) -> Result<(), Error> {
        let posed = self.scene.at(t)?;
        let moved = (posed.objects.iter().zip(&self.scene.objects))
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
        let moved = self.cast_from.len() != objects.len()
            || (objects.iter().zip(&self.cast_from)).any(|(o, m)| !same_bits(&o.transform, m));
        if !moved {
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
        self.cast_from = objects.iter().map(|o| o.transform).collect();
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
    placed: Vec<glam::Affine3A>,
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
                let same = self.placed.len() == fiv.cast_from.len()
                    && (self.placed.iter().zip(&fiv.cast_from)).all(|(a, b)| same_bits(a, b));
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

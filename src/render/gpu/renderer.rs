//! The GPU FIV renderer: a scene uploaded once, then per frame a G-buffer pass and a tile-culled
//! shading pass into an Rgba32Float image, read back on request.

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;

use super::gbuffer_pass::{GBufferBindings, GBufferPass};
use super::layout::{scene_uniforms, Draw, FrameUniforms, LightRecord, PackedScene};
use super::resources::{FrameTargets, SceneResources};
use super::shade_pass::ShadePass;
use super::shadow_pass::{ShadowBindings, ShadowPass};
use super::shadow_pyramid::{PyramidBindings, ShadowPyramidPass};
use crate::gpu::shaders::{self, ShaderModule};
use crate::gpu::timing::{PassTimer, PassTimes};
use crate::gpu::{GpuContext, GpuError};
use crate::hdr::HdrImage;
use crate::render::cpu::FivRenderer;
use crate::render::{Camera, RenderStats};

/// The validated shaders of a FIV frame.
pub struct FivShaders {
    pub gbuffer: ShaderModule,
    pub shade: ShaderModule,
    pub shadow: ShaderModule,
}

impl FivShaders {
    /// The copies built into the binary.
    pub fn builtin() -> Result<FivShaders, GpuError> {
        Ok(FivShaders {
            gbuffer: super::constants::compile(shaders::GBUFFER)?,
            shade: super::constants::compile(shaders::SHADE)?,
            shadow: super::constants::compile(shaders::SHADOW)?,
        })
    }

    /// The entry files of `dir` (each with its `fiv_common.wgsl`).
    pub fn from_dir(dir: &std::path::Path) -> Result<FivShaders, GpuError> {
        Ok(FivShaders {
            gbuffer: super::constants::compile_from_dir(dir, shaders::GBUFFER)?,
            shade: super::constants::compile_from_dir(dir, shaders::SHADE)?,
            shadow: super::constants::compile_from_dir(dir, shaders::SHADOW)?,
        })
    }
}

struct SizedTargets {
    targets: FrameTargets,
    gbuffer_bindings: wgpu::BindGroup,
    shade_bindings: wgpu::BindGroup,
}

pub struct GpuFivRenderer<'c> {
    ctx: &'c GpuContext,
    gbuffer: GBufferPass,
    shade: ShadePass,
    shadow: ShadowPass,
    scene: SceneResources,
    material_bindings: Vec<wgpu::BindGroup>,
    shadow_bindings: ShadowBindings,
    draws: Vec<Draw>,
    shadow_draws: Vec<Draw>,
    shadow_past_draws: Vec<Vec<Draw>>,
    /// Whether the lights' shadow maps have been drawn. They depend on the scene and its
    /// lights, never on the camera, so they are drawn with the first frame and kept (as the
    /// CPU twin keeps its ray-cast ones); a changed scene gets a new renderer.
    shadow_maps_drawn: bool,
    /// The maps' min/max pyramids, built with the second frame: a renderer that draws one
    /// frame (`fiv render`, `fiv watch`, a batch) does not pay for their pipeline, and every
    /// frame after the second answers most lit pixels from them.
    pyramid: Option<(ShadowPyramidPass, PyramidBindings)>,
    /// The shadow shader's source, for the pyramid's pipeline.
    shadow_source: String,
    uniforms: FrameUniforms,
    /// The instances' and occluders' records as uploaded, and where each occluder's grid is
    /// packed: what [`GpuFivRenderer::follow`] moves.
    instances: Vec<super::layout::InstanceRecord>,
    occluder_grids: Vec<u32>,
    /// Per instance, the mesh whose vertices were uploaded for it: a deforming mesh posed
    /// again is written over them in place.
    meshes: Vec<Arc<crate::import::Mesh>>,
    /// Which grids and self-shadow sets were uploaded and the words they packed to: a turning
    /// instance's blend is a new one each time it changes, written over the old in place.
    blocked_from: BlockedLight,
    /// The lights' map sizes (`None`: no map), which the shadow textures were made for.
    light_maps: Vec<Option<u32>>,
    sized: Option<SizedTargets>,
    timer: Option<PassTimer>,
    /// Bytes of scene data on the device.
    pub scene_bytes: u64,
}

impl<'c> GpuFivRenderer<'c> {
    /// Uploads what `cpu` renders from (the same instances, grids, self-shadow FIVs and
    /// settings) with the built-in shaders.
    pub fn new(ctx: &'c GpuContext, cpu: &FivRenderer<'_>) -> Result<GpuFivRenderer<'c>, GpuError> {
        Self::with_shaders(ctx, cpu, &FivShaders::builtin()?)
    }

    pub fn with_shaders(
        ctx: &'c GpuContext,
        cpu: &FivRenderer<'_>,
        shaders: &FivShaders,
    ) -> Result<GpuFivRenderer<'c>, GpuError> {
        let packed = PackedScene::from_renderer(cpu);
        let scene = SceneResources::upload(ctx, &packed)?;
        let gbuffer = GBufferPass::new(ctx, &shaders.gbuffer)?;
        let shadow = ShadowPass::new(ctx, &shaders.shadow)?;
        Ok(GpuFivRenderer {
            ctx,
            material_bindings: gbuffer.bind_materials(ctx, &scene),
            shadow_bindings: shadow.bind(ctx, &scene),
            shadow,
            shadow_draws: packed.shadow_draws.clone(),
            shadow_past_draws: packed.shadow_past_draws.clone(),
            shadow_maps_drawn: false,
            pyramid: None,
            shadow_source: shaders.shadow.source.clone(),
            gbuffer,
            shade: ShadePass::new(ctx, &shaders.shade, cpu.settings.shadow_step)?,
            uniforms: scene_uniforms(cpu, scene.occluder_count),
            instances: packed.instances.clone(),
            meshes: (cpu.geometry.instances.iter())
                .map(|i| i.mesh.clone())
                .collect(),
            occluder_grids: packed.occluders.iter().map(|o| o.grid).collect(),
            blocked_from: BlockedLight::of(cpu, &packed),
            light_maps: light_maps(cpu),
            scene,
            draws: packed.draws.clone(),
            sized: None,
            timer: PassTimer::new(ctx),
            scene_bytes: packed.device_bytes(),
        })
    }

    fn ensure_targets(&mut self, camera: &Camera) -> Result<(), GpuError> {
        let (w, h) = (camera.width as u32, camera.height as u32);
        let stale = self
            .sized
            .as_ref()
            .is_none_or(|s| (s.targets.width, s.targets.height) != (w, h));
        if stale {
            let targets = FrameTargets::new(self.ctx, w, h)?;
            let gbuffer_bindings = self.gbuffer.bind(self.ctx, &self.scene);
            let shade_bindings = self.shade.bind(self.ctx, &self.scene, &targets);
            self.sized = Some(SizedTargets {
                targets,
                gbuffer_bindings,
                shade_bindings,
            });
        }
        Ok(())
    }

    /// Whether the next frame draws the shadow maps (the first one does, if there are any).
    fn draws_shadow_maps(&self) -> bool {
        !self.shadow_maps_drawn && self.shadow_bindings.passes() > 0
    }

    /// Encodes and submits one frame: the first with the lights' shadow maps, the second with
    /// their pyramids.
    fn submit(&mut self, camera: &Camera) -> Result<(), GpuError> {
        self.submit_counting(camera, false)
    }

    /// [`GpuFivRenderer::submit`], counting the points the shading pass looks the occluders up
    /// at if `count` (cleared first; [`ShadePass::read_count`] reads them).
    fn submit_counting(&mut self, camera: &Camera, count: bool) -> Result<(), GpuError> {
        if count {
            self.shade.reset_count(self.ctx);
        }
        let builds_pyramid = self.shadow_maps_drawn && self.pyramid.is_none();
        if builds_pyramid && self.shadow_bindings.passes() > 0 {
            let pass = ShadowPyramidPass::new(self.ctx, &self.shadow_source)?;
            let bindings = pass.bind(self.ctx, &self.scene);
            self.pyramid = Some((pass, bindings));
        }
        let uniforms = FrameUniforms {
            shadow_pyramid: u32::from(self.pyramid.is_some()),
            shadow_step: self
                .shade
                .film_step(camera.width as u32, camera.height as u32),
            count_shaded: u32::from(count),
            ..self.uniforms.with_camera(camera)
        };
        self.ctx
            .queue
            .write_buffer(&self.scene.frame, 0, bytemuck::bytes_of(&uniforms));
        self.ensure_targets(camera)?;
        let (ctx, this) = (self.ctx, &*self);
        let sized = this.sized.as_ref().expect("ensure_targets made them");
        let shadow_maps = this.draws_shadow_maps();
        ctx.checked("frame", || {
            let mut encoder = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("frame"),
                });
            if let (true, Some((pass, bindings))) = (builds_pyramid, &this.pyramid) {
                pass.encode(&mut encoder, bindings);
            }
            if shadow_maps {
                this.shadow.encode(
                    &mut encoder,
                    &this.scene,
                    &this.shadow_bindings,
                    (&this.shadow_draws, &this.shadow_past_draws),
                    this.timer.as_ref(),
                );
            }
            this.gbuffer.encode(
                &mut encoder,
                &sized.targets,
                &this.scene,
                GBufferBindings {
                    scene: &sized.gbuffer_bindings,
                    materials: &this.material_bindings,
                },
                &this.draws,
                this.timer.as_ref().map(PassTimer::render_writes),
            );
            this.shade.encode(
                &mut encoder,
                &sized.targets,
                &sized.shade_bindings,
                this.timer.as_ref().map(PassTimer::compute_writes),
            );
            if let Some(timer) = &this.timer {
                timer.resolve(&mut encoder, shadow_maps);
            }
            ctx.queue.submit([encoder.finish()]);
        })?;
        self.shadow_maps_drawn = true;
        Ok(())
    }

    fn wait(&self) -> Result<(), GpuError> {
        self.ctx
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Readback(e.to_string()))
    }

    /// Copies an Rgba32Float target of the last frame to the host, row-major.
    fn read_back(
        &self,
        pick: impl Fn(&FrameTargets) -> &wgpu::Texture,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        let t = &self
            .sized
            .as_ref()
            .ok_or_else(|| GpuError::Readback("no frame has been rendered".into()))?
            .targets;
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("readback"),
            });
        encoder.copy_texture_to_buffer(
            pick(t).as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &t.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(t.padded_row_bytes),
                    rows_per_image: Some(t.height),
                },
            },
            wgpu::Extent3d {
                width: t.width,
                height: t.height,
                depth_or_array_layers: 1,
            },
        );
        self.ctx.queue.submit([encoder.finish()]);
        let bytes = self.ctx.read_buffer(&t.readback)?;
        let (w, h) = (t.width as usize, t.height as usize);
        let mut texels = Vec::with_capacity(w * h);
        for y in 0..h {
            let start = y * t.padded_row_bytes as usize;
            texels.extend_from_slice(bytemuck::cast_slice::<u8, [f32; 4]>(
                &bytes[start..start + w * 16],
            ));
        }
        Ok(texels)
    }

    /// Moves the uploaded scene to where `cpu` (the same scene, another frame of its
    /// animation: the same instances, grids and lights) places its instances, occluders and
    /// lights, and draws the lights' shadow maps again with the next frame. Nothing else is
    /// uploaded again. Returns `false`, changing nothing, where the lights' maps changed in
    /// number or size (a light whose casters all left its view): a new renderer is needed.
    pub fn follow(&mut self, cpu: &FivRenderer<'_>) -> Result<bool, GpuError> {
        use super::packing::{occluder_record, past_owner_draws, place_instance};
        let same_shape = self.instances.len() == cpu.geometry.instances.len()
            && self.occluder_grids.len() == cpu.grids.len()
            && self.light_maps == light_maps(cpu);
        if !same_shape {
            return Ok(false);
        }
        for (record, inst) in self.instances.iter_mut().zip(&cpu.geometry.instances) {
            place_instance(record, inst);
        }
        if !self.write_blocked_light(cpu)? || !self.write_posed_vertices(cpu)? {
            return Ok(false);
        }
        let occluders: Vec<_> = (cpu.grids.iter().zip(&self.occluder_grids))
            .map(|(g, &grid)| occluder_record(g, grid))
            .collect();
        let lights: Vec<LightRecord> = cpu.lights.iter().map(LightRecord::new).collect();
        let queue = &self.ctx.queue;
        self.ctx.checked("moving the scene", || {
            if !self.instances.is_empty() {
                let records = bytemuck::cast_slice(&self.instances);
                queue.write_buffer(&self.scene.instances, 0, records);
            }
            if !occluders.is_empty() {
                queue.write_buffer(&self.scene.occluders, 0, bytemuck::cast_slice(&occluders));
            }
            if !lights.is_empty() {
                queue.write_buffer(&self.scene.lights, 0, bytemuck::cast_slice(&lights));
            }
            for (buffer, light) in self.scene.light_uniforms.iter().zip(&lights) {
                queue.write_buffer(buffer, 0, bytemuck::bytes_of(light));
            }
        })?;
        if !self.shadow_past_draws.is_empty() {
            self.shadow_past_draws = past_owner_draws(&self.shadow_draws, &cpu.lights);
        }
        self.uniforms = FrameUniforms {
            terms: self.uniforms.terms,
            ..scene_uniforms(cpu, self.scene.occluder_count)
        };
        // As a new renderer's first frame: the maps drawn, their pyramids built after.
        self.shadow_maps_drawn = false;
        self.pyramid = None;
        Ok(true)
    }

    /// Writes the grids and self-shadow FIVs of `cpu` over those uploaded where they are new
    /// data of the same layout (a turning instance blended again); `false` where the layout
    /// changed, which needs a new renderer.
    fn write_blocked_light(&mut self, cpu: &FivRenderer<'_>) -> Result<bool, GpuError> {
        if self.blocked_from.uploaded(cpu) {
            return Ok(true);
        }
        let (records, data, indices) = super::packing::pack_grids(cpu);
        let (fivs, offsets) = super::packing::pack_self_fivs(cpu);
        let same_layout = indices == self.occluder_grids
            && data.len() == self.blocked_from.grid_words
            && fivs.len() == self.blocked_from.self_fiv_len
            && (offsets.iter().zip(&self.instances)).all(|(&o, r)| o == r.self_offset);
        if !same_layout {
            return Ok(false);
        }
        let queue = &self.ctx.queue;
        self.ctx.checked("blending turned grids", || {
            if !records.is_empty() {
                queue.write_buffer(&self.scene.grids, 0, bytemuck::cast_slice(&records));
                queue.write_buffer(&self.scene.grid_data, 0, bytemuck::cast_slice(&data));
            }
            if !fivs.is_empty() {
                queue.write_buffer(&self.scene.self_fivs, 0, bytemuck::cast_slice(&fivs));
            }
        })?;
        self.blocked_from.grids = cpu.grids.iter().map(|g| g.grid.clone()).collect();
        self.blocked_from.self_fivs = cpu.self_fivs.clone();
        Ok(true)
    }

    /// Writes the vertices of each instance's mesh that is not the one uploaded for it (a
    /// deforming mesh posed again) over the old; `false` where its vertex count changed, which
    /// needs a new renderer.
    fn write_posed_vertices(&mut self, cpu: &FivRenderer<'_>) -> Result<bool, GpuError> {
        let mut writes: Vec<(u64, Vec<super::layout::Vertex>)> = Vec::new();
        for (k, inst) in cpu.geometry.instances.iter().enumerate() {
            let uploaded = &self.meshes[k];
            if Arc::ptr_eq(uploaded, &inst.mesh) {
                continue;
            }
            if uploaded.positions.len() != inst.mesh.positions.len() {
                return Ok(false);
            }
            let at = u64::from(self.instances[k].base_vertex);
            if !writes.iter().any(|(a, _)| *a == at) {
                writes.push((at, super::packing::vertex_records(&inst.mesh).collect()));
            }
        }
        if writes.is_empty() {
            return Ok(true);
        }
        let queue = &self.ctx.queue;
        let size = std::mem::size_of::<super::layout::Vertex>() as u64;
        self.ctx.checked("posing deformed meshes", || {
            for (at, vertices) in &writes {
                queue.write_buffer(
                    &self.scene.vertices,
                    at * size,
                    bytemuck::cast_slice(vertices),
                );
            }
        })?;
        for (k, inst) in cpu.geometry.instances.iter().enumerate() {
            self.meshes[k] = inst.mesh.clone();
        }
        Ok(true)
    }

    /// Shows all of the frame's irradiance, or one side of the light split, from the next frame.
    pub fn set_terms(&mut self, terms: crate::render::LightTerms) {
        self.uniforms.terms = terms.code();
    }

    /// Renders one frame and reads it back.
    pub fn render(&mut self, camera: &Camera) -> Result<(HdrImage, RenderStats), GpuError> {
        let start = Instant::now();
        self.submit_counting(camera, true)?;
        let texels = self.read_back(|t| &t.image)?;
        let seconds = start.elapsed().as_secs_f64();
        let shaded_shadows = self.shade.read_count(self.ctx)?;
        let image = HdrImage {
            width: camera.width,
            height: camera.height,
            pixels: texels.iter().map(|t| Vec3::new(t[0], t[1], t[2])).collect(),
        };
        let stats = RenderStats {
            seconds,
            primary_rays: 0,
            shadow_rays: 0,
            shaded_shadows,
        };
        Ok((image, stats))
    }

    /// Which instance the last frame's rasterizer saw at each pixel (`None`: the sky). Ray casting
    /// and rasterization disagree on a few silhouette pixels (sub-pixel vertex snapping against a
    /// sliver triangle); this says which, so the twins can be compared where they see the same
    /// surface.
    pub fn visible_instances(&self) -> Result<Vec<Option<usize>>, GpuError> {
        Ok(self
            .read_back(|t| &t.position_texture)?
            .iter()
            .map(|t| (t[3] > 0.5).then(|| t[3] as usize - 1))
            .collect())
    }

    /// Mean wall-clock time of `frames` frames, each submitted and waited for (no readback),
    /// after two warm-up frames (a new renderer's first draws the shadow maps, its second their
    /// pyramids); with timestamps, the mean device time of each pass too, and of the shadow
    /// maps the time they took once (with the first frame this renderer drew).
    pub fn frame_time(&mut self, camera: &Camera, frames: u32) -> Result<FrameTime, GpuError> {
        let first_draws_maps = self.draws_shadow_maps();
        self.submit(camera)?;
        self.wait()?;
        let shadow_maps = match &self.timer {
            Some(timer) if first_draws_maps => timer.read(self.ctx, true)?.shadow,
            _ => Duration::ZERO,
        };
        // And the one that builds their pyramids.
        self.submit(camera)?;
        self.wait()?;
        let frames = frames.max(1);
        let mut passes = self.timer.as_ref().map(|_| PassTimes {
            shadow: shadow_maps,
            ..PassTimes::default()
        });
        let mut wall = Duration::ZERO;
        for _ in 0..frames {
            let start = Instant::now();
            self.submit(camera)?;
            self.wait()?;
            wall += start.elapsed();
            if let (Some(timer), Some(sum)) = (&self.timer, passes.as_mut()) {
                let t = timer.read(self.ctx, false)?;
                sum.gbuffer += t.gbuffer / frames;
                sum.shade += t.shade / frames;
            }
        }
        Ok(FrameTime {
            wall: wall / frames,
            passes,
        })
    }
}

/// Per light, the size of its shadow map (`None`: nothing casts into it).
fn light_maps(cpu: &FivRenderer<'_>) -> Vec<Option<u32>> {
    cpu.lights.iter().map(|l| l.frame.map(|f| f.size)).collect()
}

/// What [`GpuFivRenderer::frame_time`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTime {
    pub wall: Duration,
    pub passes: Option<PassTimes>,
}

/// What grids and self-shadow FIVs a renderer uploaded, held so that no other allocation can
/// take their addresses, and the lengths they packed to.
struct BlockedLight {
    grids: Vec<Arc<crate::bake::FivGrid>>,
    self_fivs: Vec<Option<Arc<Vec<crate::env::Fiv>>>>,
    grid_words: usize,
    self_fiv_len: usize,
}

impl BlockedLight {
    fn of(cpu: &FivRenderer<'_>, packed: &PackedScene) -> BlockedLight {
        BlockedLight {
            grids: cpu.grids.iter().map(|g| g.grid.clone()).collect(),
            self_fivs: cpu.self_fivs.clone(),
            grid_words: packed.grid_data.len(),
            self_fiv_len: packed.self_fivs.len(),
        }
    }

    /// Whether `cpu` shades with the very grids and sets uploaded.
    fn uploaded(&self, cpu: &FivRenderer<'_>) -> bool {
        let same_grids = (self.grids.len() == cpu.grids.len())
            && (self.grids.iter().zip(&cpu.grids)).all(|(a, b)| Arc::ptr_eq(a, &b.grid));
        let same_sets = (self.self_fivs.len() == cpu.self_fivs.len())
            && (self.self_fivs.iter().zip(&cpu.self_fivs)).all(|(a, b)| match (a, b) {
                (Some(a), Some(b)) => Arc::ptr_eq(a, b),
                (a, b) => a.is_none() && b.is_none(),
            });
        same_grids && same_sets
    }
}

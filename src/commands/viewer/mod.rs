//! `fiv watch SCENE`'s window: the FIV frame (GPU) tone mapped, an orbit/zoom camera, keys for
//! the method and the tone mapper (`fiv::viewer::KEYS`), frame time and errors in the title bar,
//! and the same hot reload as the headless loop: a watcher thread reports saves, the scene and
//! shaders reload, and a bad edit keeps the last good frame on screen.
//!
//! The ground truth takes seconds, so it renders on a worker thread for the current camera and
//! shows when it arrives; a stale one (the camera moved, the scene changed) is dropped. Reloads
//! (and the bakes they need) run on a worker too (`loader`): the last frame stays up and the
//! camera keeps moving until the new scene is ready, and `reload` swaps it in.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Sender, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event_loop::{ActiveEventLoop, EventLoop, EventLoopProxy};
use winit::window::Window;

mod events;
mod loader;
mod reload;

use crate::commands::live::{LoadedScene, ShaderSet, ShaderSource};
use crate::commands::live::{WatchArgs, DEBOUNCE};
use fiv::assets::AssetCache;
use fiv::gpu::GpuContext;
use fiv::hdr::HdrImage;
use fiv::metrics::difference_image;
use fiv::render::cpu::FrameScratch;
use fiv::render::gpu::GpuFivRenderer;
use fiv::render::{Backend, Camera};
use fiv::tonemap::gpu::GpuTonemapper;
use fiv::tonemap::temporal::{Adaptation, AdaptiveExposure};
use fiv::tonemap::{Operator, TonemapParams};
use fiv::viewer::playback::Playback;
use fiv::viewer::present::Presenter;
use fiv::viewer::{operator_label, Action, OrbitCamera, ViewMode};
use fiv::watch::{FileWatch, Snapshot};
use loader::{scene_load, Loaded, SceneLoader};

/// Window size before any scene has loaded (a scene broken from the start).
const FALLBACK_SIZE: (u32, u32) = (512, 512);

enum ViewerEvent {
    /// Watched files whose content changed.
    Changed(Vec<PathBuf>),
    /// A scene load finished on the loader's thread.
    Loaded(Box<Loaded>),
    GroundTruth {
        key: FrameKey,
        image: HdrImage,
        seconds: f64,
    },
}

/// What a ground-truth frame was rendered for.
#[derive(Debug, Clone, PartialEq)]
struct FrameKey {
    generation: u64,
    origin: [u32; 3],
    size: (usize, usize),
    /// The animation's time the scene was posed at, by its bits.
    time: Option<u64>,
}

/// Per-frame times of the last frame rendered afresh, in seconds.
#[derive(Debug, Clone, Copy, Default)]
struct FrameTimes {
    fiv: f64,
    tonemap: f64,
    total: f64,
}

/// What renders the window's FIV frames.
enum FrameRenderer<'c> {
    Gpu(Box<GpuFivRenderer<'c>>),
    /// The CPU twin, over the loaded scene: on a software adapter it is the faster of the two
    /// (docs/measurements.md), and the window only presents and tone-maps on the adapter.
    CpuTwin,
}

pub(crate) fn run(
    args: &WatchArgs,
    assets: AssetCache,
    shaders: ShaderSource,
    backend: Backend,
) -> Result<()> {
    let event_loop = EventLoop::<ViewerEvent>::with_user_event()
        .build()
        .map_err(|e| {
            anyhow!("cannot open a window ({e}); set DISPLAY or WAYLAND_DISPLAY, or use --headless -o OUT")
        })?;
    let ctx = GpuContext::with_display(event_loop.owned_display_handle())?;
    let cpu_twin = match backend {
        Backend::Cpu => true,
        Backend::Gpu => false,
        Backend::Auto => ctx.is_software(),
    };
    if cpu_twin {
        println!(
            "viewer on {}; FIV frames on the CPU twin{}",
            ctx.describe(),
            if backend == Backend::Auto {
                " (a software adapter: the twin is faster; --backend gpu to use it)"
            } else {
                ""
            }
        );
    } else {
        println!("viewer on {}", ctx.describe());
    }
    let tonemapper = GpuTonemapper::new(&ctx)?;
    let good_shaders = shaders.load_initial()?;
    let proxy = event_loop.create_proxy();
    let watcher = spawn_watcher(proxy.clone())?;
    let to_window = proxy.clone();
    let loader = SceneLoader::new(
        scene_load(args.scene, assets),
        Arc::new(move |l: Loaded| {
            // The window may be gone (quit during a load): nothing to deliver to.
            let _ = to_window.send_event(ViewerEvent::Loaded(Box::new(l)));
        }),
    );
    let mut viewer = Viewer {
        ctx: &ctx,
        tonemapper,
        scene_path: args.scene.to_path_buf(),
        output: args.output.map(Path::to_path_buf),
        frames_wanted: args.frames,
        loader,
        shaders,
        good_shaders,
        proxy,
        watcher,
        window: None,
        presenter: None,
        scene: None,
        renderer: None,
        cpu_twin,
        orbit: None,
        mode: args.show,
        operator: Operator::Global,
        exposure: AdaptiveExposure::new(Adaptation::default()),
        settling: false,
        generation: 0,
        scene_error: None,
        shader_error: None,
        dirty: true,
        fiv_frame: None,
        twin_scratch: FrameScratch::default(),
        ground_truth: None,
        gt_in_flight: None,
        drag: None,
        cursor: PhysicalPosition::new(0.0, 0.0),
        last: FrameTimes::default(),
        fresh_frames: 0,
        fresh_sum: FrameTimes::default(),
        screenshot: None,
        playback: Playback::new(None, Instant::now()),
        posed_at: None,
        fatal: None,
    };
    // The first load runs here, before the window opens (its size is the scene camera's).
    viewer.reload_shaders();
    let first = viewer.loader.load_now(&viewer.watched());
    viewer.apply(first);
    event_loop.run_app(&mut viewer)?;
    viewer.finish()
}

/// A thread that owns the file watch: it takes new file lists from the returned sender and
/// posts changes to the event loop.
fn spawn_watcher(proxy: EventLoopProxy<ViewerEvent>) -> Result<Sender<(Vec<PathBuf>, Snapshot)>> {
    let mut watch = FileWatch::new()?;
    let (tx, rx) = channel::<(Vec<PathBuf>, Snapshot)>();
    std::thread::spawn(move || loop {
        loop {
            match rx.try_recv() {
                Ok((files, seen)) => {
                    if let Err(e) = watch.set_files(files, Some(&seen)) {
                        eprintln!("error: {e}");
                    }
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return,
            }
        }
        if let Some(changed) = watch.next_change(DEBOUNCE, Some(Duration::from_millis(100))) {
            if proxy.send_event(ViewerEvent::Changed(changed)).is_err() {
                return;
            }
        }
    });
    Ok(tx)
}

/// Tone-maps `image` with the adapted exposure and moves the exposure on by this frame;
/// `settling` says whether it has yet to reach the frame's own.
fn expose(
    tonemapper: &GpuTonemapper,
    exposure: &mut AdaptiveExposure,
    settling: &mut bool,
    mut params: TonemapParams,
    image: &HdrImage,
) -> Result<HdrImage> {
    params.log_average = exposure.current();
    let out = tonemapper.tonemap(image, &params)?;
    *settling = exposure.observe(out.log_average);
    Ok(out.display)
}

struct Viewer<'c> {
    ctx: &'c GpuContext,
    tonemapper: GpuTonemapper<'c>,
    scene_path: PathBuf,
    output: Option<PathBuf>,
    frames_wanted: Option<u32>,
    loader: SceneLoader,
    shaders: ShaderSource,
    good_shaders: ShaderSet,
    proxy: EventLoopProxy<ViewerEvent>,
    watcher: Sender<(Vec<PathBuf>, Snapshot)>,
    window: Option<Arc<Window>>,
    presenter: Option<Presenter<'static>>,
    /// The last scene that loaded, and its renderer.
    scene: Option<Arc<LoadedScene>>,
    renderer: Option<FrameRenderer<'c>>,
    /// FIV frames on the CPU twin instead of the adapter (said in the title).
    cpu_twin: bool,
    orbit: Option<OrbitCamera>,
    mode: ViewMode,
    operator: Operator,
    /// The exposure adapts over frames, as a camera's does, so orbiting does not make the
    /// image pump; while it is still moving towards the frame's own, frames are tone-mapped
    /// again (without re-rendering).
    exposure: AdaptiveExposure,
    settling: bool,
    /// Counts scene loads, so a ground truth of an older scene is recognised.
    generation: u64,
    scene_error: Option<String>,
    shader_error: Option<String>,
    /// The frame must be rendered again (camera, scene, mode, size or tone mapper changed).
    dirty: bool,
    fiv_frame: Option<HdrImage>,
    /// What the CPU twin works in, kept between frames.
    twin_scratch: FrameScratch,
    ground_truth: Option<(FrameKey, HdrImage)>,
    gt_in_flight: Option<FrameKey>,
    drag: Option<PhysicalPosition<f64>>,
    cursor: PhysicalPosition<f64>,
    last: FrameTimes,
    /// Frames rendered afresh showing what was asked (not a ground truth still on its way), and
    /// the sum of their times.
    fresh_frames: u32,
    fresh_sum: FrameTimes,
    /// The last frame shown: width, height, RGBA8.
    screenshot: Option<(u32, u32, Vec<u8>)>,
    /// The animation's clock, and the time the scene was last posed at.
    playback: Playback,
    posed_at: Option<f64>,
    fatal: Option<anyhow::Error>,
}

impl Viewer<'_> {
    fn frame_size(&self) -> (usize, usize) {
        match &self.presenter {
            Some(p) => {
                let (w, h) = p.size();
                (w as usize, h as usize)
            }
            None => (FALLBACK_SIZE.0 as usize, FALLBACK_SIZE.1 as usize),
        }
    }

    /// The orbit camera, turned with the scene where the map's turn is keyed (the scene is
    /// turned the other way under the map: `scene::animation::MapTurn`), so that the map turns
    /// behind what the user orbits.
    fn camera(&self) -> Option<Camera> {
        let (w, h) = self.frame_size();
        let mut camera = self.orbit.as_ref().map(|o| o.camera(w, h))?;
        let turn = self.scene.as_ref().and_then(|s| {
            let env = &s.prepared.scene.desc.environment;
            (env.animation.as_ref()).and_then(|a| a.map_turn(env.rotation_y))
        });
        if let (Some(turn), Some(t)) = (turn, self.posed_at) {
            let r = turn.at(t);
            camera.origin = r * camera.origin;
            camera.forward = r * camera.forward;
            camera.right = r * camera.right;
            camera.up = r * camera.up;
        }
        Some(camera)
    }

    fn frame_key(&self, camera: &Camera) -> FrameKey {
        FrameKey {
            generation: self.generation,
            origin: camera.origin.to_array().map(f32::to_bits),
            size: (camera.width, camera.height),
            time: self.posed_at.map(f64::to_bits),
        }
    }

    /// Starts a ground truth for `key` unless one is on its way (a stale one is replaced when
    /// it arrives).
    fn request_ground_truth(&mut self, key: FrameKey, camera: Camera) {
        if self.gt_in_flight.is_some() {
            return;
        }
        let Some(scene) = self.scene.clone() else {
            return;
        };
        self.gt_in_flight = Some(key.clone());
        let proxy = self.proxy.clone();
        std::thread::spawn(move || {
            let start = Instant::now();
            let (image, _) =
                scene
                    .prepared
                    .render_ground_truth(&camera, Default::default(), &|_| {});
            let _ = proxy.send_event(ViewerEvent::GroundTruth {
                key,
                image,
                seconds: start.elapsed().as_secs_f64(),
            });
        });
    }

    /// Poses the scene at the clock's time where it moved: objects placed, grids and lights
    /// following, the GPU's records written (nothing imported, baked or uploaded again). A
    /// scene a ground truth still renders from is shared, and waits for it.
    fn follow_clock(&mut self) -> Result<()> {
        let t = self.playback.time(Instant::now());
        if self.posed_at == Some(t) {
            return Ok(());
        }
        let Some(scene) = self.scene.as_mut().and_then(Arc::get_mut) else {
            return Ok(());
        };
        scene.prepared.set_time(t)?;
        let moved = scene.fiv.follow(&scene.prepared);
        if let (true, Some(FrameRenderer::Gpu(gpu))) = (moved, self.renderer.as_mut()) {
            let cpu = scene.prepared.fiv_renderer(&scene.fiv);
            if !gpu.follow(&cpu)? {
                **gpu = GpuFivRenderer::with_shaders(self.ctx, &cpu, &self.good_shaders)?;
            }
        }
        self.posed_at = Some(t);
        self.dirty = true;
        Ok(())
    }

    /// Renders (when something changed) and presents one frame.
    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        if self.frames_wanted.is_some() {
            self.dirty = true;
        }
        self.follow_clock()?;
        let mut shows_what_was_asked = true;
        let mut rendered = false;
        if self.dirty {
            if let (Some(camera), Some(_), Some(scene)) =
                (self.camera(), &self.renderer, self.scene.clone())
            {
                let start = Instant::now();
                let fiv = match self.renderer.as_mut().expect("checked above") {
                    FrameRenderer::Gpu(renderer) => {
                        renderer.set_terms(self.mode.terms());
                        renderer.render(&camera)?.0
                    }
                    FrameRenderer::CpuTwin => {
                        let mut twin = scene.prepared.fiv_renderer(&scene.fiv);
                        twin.terms = self.mode.terms();
                        // Into the last frame's image and buffers: nothing to allocate.
                        let mut image =
                            self.fiv_frame.take().unwrap_or_else(|| HdrImage::new(0, 0));
                        twin.render_into(&camera, &mut image, &mut self.twin_scratch, &|_| {});
                        image
                    }
                };
                let mut fiv = fiv;
                scene.prepared.apply_intensity(&mut fiv);
                let fiv_done = Instant::now();
                let key = self.frame_key(&camera);
                let have_gt = self.ground_truth.as_ref().is_some_and(|(k, _)| *k == key);
                if self.mode.needs_ground_truth() && !have_gt {
                    shows_what_was_asked = false;
                    self.request_ground_truth(key, camera);
                }
                let gt = self
                    .ground_truth
                    .as_ref()
                    .filter(|_| have_gt)
                    .map(|(_, g)| g);
                let params = self.tonemap_params();
                let (tm, exposure) = (&self.tonemapper, &mut self.exposure);
                let display = match (self.mode, gt) {
                    (ViewMode::GroundTruth, Some(gt)) => {
                        expose(tm, exposure, &mut self.settling, params, gt)?
                    }
                    (ViewMode::Difference, Some(gt)) => difference_image(gt, &fiv, None),
                    _ => expose(tm, exposure, &mut self.settling, params, &fiv)?,
                };
                let presenter = self
                    .presenter
                    .as_mut()
                    .ok_or_else(|| anyhow!("no window"))?;
                let bytes = presenter.set_frame(self.ctx, &display);
                self.screenshot = Some((display.width as u32, display.height as u32, bytes));
                let done = Instant::now();
                self.last = FrameTimes {
                    fiv: (fiv_done - start).as_secs_f64(),
                    tonemap: (done - fiv_done).as_secs_f64(),
                    total: (done - start).as_secs_f64(),
                };
                self.fiv_frame = Some(fiv);
                rendered = true;
                self.dirty = !shows_what_was_asked && self.frames_wanted.is_some();
            }
        } else if self.settling {
            self.retone()?;
        }
        if let Some(p) = self.presenter.as_mut() {
            let start = Instant::now();
            p.present(self.ctx)?;
            self.last.total += start.elapsed().as_secs_f64();
        }
        if rendered && shows_what_was_asked {
            self.fresh_frames += 1;
            self.fresh_sum.fiv += self.last.fiv;
            self.fresh_sum.tonemap += self.last.tonemap;
            self.fresh_sum.total += self.last.total;
        }
        self.update_title();
        if let Some(n) = self.frames_wanted {
            if self.fresh_frames >= n {
                event_loop.exit();
            }
        }
        if self.settling || self.playback.playing() {
            if let Some(w) = &self.window {
                w.request_redraw();
            }
        }
        Ok(())
    }

    /// The last frame tone-mapped again with the exposure one step further on.
    fn retone(&mut self) -> Result<()> {
        let params = self.tonemap_params();
        let image = match self.mode {
            ViewMode::Fiv | ViewMode::Residual | ViewMode::Lights => self.fiv_frame.as_ref(),
            ViewMode::GroundTruth => self.ground_truth.as_ref().map(|(_, g)| g),
            ViewMode::Difference => None,
        };
        let (Some(image), Some(presenter)) = (image, self.presenter.as_mut()) else {
            self.settling = false;
            return Ok(());
        };
        let display = expose(
            &self.tonemapper,
            &mut self.exposure,
            &mut self.settling,
            params,
            image,
        )?;
        let bytes = presenter.set_frame(self.ctx, &display);
        self.screenshot = Some((display.width as u32, display.height as u32, bytes));
        Ok(())
    }

    fn tonemap_params(&self) -> TonemapParams {
        let mut p = match &self.scene {
            Some(s) => TonemapParams::from_desc(&s.prepared.scene.desc.tonemap),
            None => TonemapParams::default(),
        };
        p.operator = self.operator;
        p
    }

    fn update_title(&self) {
        let Some(window) = &self.window else { return };
        let name = self
            .scene_path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let mut title = format!(
            "fiv watch — {name} — {} · {} — {:.1} ms (FIV {:.1} on the {} + tone map {:.1})",
            self.mode.label(),
            operator_label(self.operator),
            self.last.total * 1e3,
            self.last.fiv * 1e3,
            if self.cpu_twin { "CPU twin" } else { "GPU" },
            self.last.tonemap * 1e3,
        );
        title.push_str(&self.playback.label(Instant::now()));
        if self.gt_in_flight.is_some() && self.mode.needs_ground_truth() {
            title.push_str(" — ground truth rendering…");
        }
        if self.loader.busy() {
            title.push_str(" — loading the scene…");
        }
        if let Some(e) = self.scene_error.as_ref().or(self.shader_error.as_ref()) {
            let first = e.lines().next().unwrap_or_default();
            title.push_str(&format!(" — ERROR (last good kept): {first}"));
        }
        window.set_title(&title);
    }

    fn act(&mut self, action: Action, event_loop: &ActiveEventLoop) {
        match action {
            Action::Show(mode) => self.mode = mode,
            Action::ToneMap(op) => self.operator = op,
            Action::ResetCamera => {
                if let Some(o) = self.orbit.as_mut() {
                    o.reset();
                }
                self.playback.restart(Instant::now());
            }
            Action::TogglePlay => self.playback.toggle(Instant::now()),
            Action::Step(by) => self.playback.step(by, Instant::now()),
            Action::Quit => event_loop.exit(),
        }
        self.dirty = true;
    }

    /// What the run ends with: the first fatal error, else a summary and the screenshot.
    fn finish(self) -> Result<()> {
        if let Some(e) = self.fatal {
            return Err(e);
        }
        if self.fresh_frames > 0 {
            let n = self.fresh_frames as f64;
            let (w, h) = self.frame_size();
            println!(
                "presented {} frames at {w}x{h}: mean {:.1} ms (FIV {:.1} ms, tone map {:.1} ms)",
                self.fresh_frames,
                self.fresh_sum.total / n * 1e3,
                self.fresh_sum.fiv / n * 1e3,
                self.fresh_sum.tonemap / n * 1e3,
            );
        }
        if let (Some(out), Some((w, h, bytes))) = (&self.output, &self.screenshot) {
            let png = fiv::output::naming::png_file(out);
            let encoded = fiv::output::encode_png_pixels(
                &png,
                (*w, *h),
                bytes,
                image::ExtendedColorType::Rgba8,
            )?;
            let inputs = self.watched();
            fiv::output::naming::refuse_inputs(&[&png], &inputs)?;
            super::progress::report_replaced(&fiv::output::write_files(&[(&png, &encoded)])?);
            println!("last frame -> {}", png.display());
        }
        Ok(())
    }

    fn open_window(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (w, h) = match &self.scene {
            Some(s) => {
                let c = &s.prepared.scene.desc.camera;
                (c.width, c.height)
            }
            None => FALLBACK_SIZE,
        };
        let attributes = Window::default_attributes()
            .with_title("fiv watch")
            .with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(event_loop.create_window(attributes)?);
        let surface = self
            .ctx
            .instance
            .create_surface(window.clone())
            .context("creating the window's surface")?;
        let size = window.inner_size();
        self.presenter = Some(Presenter::new(self.ctx, surface, size.width, size.height)?);
        self.window = Some(window.clone());
        self.dirty = true;
        self.update_title();
        window.request_redraw();
        Ok(())
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.fatal.get_or_insert(e);
        event_loop.exit();
    }
}

//! The window's reloads: the shaders re-read at once, the scene loaded on the loader's thread
//! and swapped in with its renderer when it arrives, and the files it read watched; a bad edit
//! keeps the last good scene and shaders, and says why in the title.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{anyhow, Result};

use super::loader::Loaded;
use super::{FrameRenderer, Viewer};
use crate::commands::live::{watch_list, LoadedScene};
use fiv::render::gpu::GpuFivRenderer;
use fiv::tonemap::TonemapParams;
use fiv::viewer::OrbitCamera;

impl Viewer<'_> {
    /// Re-reads the shaders now and asks for the scene to be loaded again (on the loader's
    /// thread); whatever fails keeps its last good version and is reported.
    pub(super) fn reload(&mut self) {
        self.reload_shaders();
        let watched = self.watched();
        self.loader.request(watched);
        self.update_title();
    }

    pub(super) fn reload_shaders(&mut self) {
        match self.shaders.load() {
            Ok(s) => {
                self.good_shaders = s;
                self.shader_error = None;
            }
            Err(e) => {
                eprintln!("error: {e:#} (keeping the last good shaders)");
                self.shader_error = Some(format!("{e:#}"));
            }
        }
    }

    /// The files to watch now: the last good scene's (or just the scene file) and the shaders.
    pub(super) fn watched(&self) -> Vec<PathBuf> {
        let files = self
            .scene
            .as_ref()
            .map(|s| s.files.clone())
            .unwrap_or_default();
        watch_list(&self.scene_path, &files, &self.shaders)
    }

    /// Takes a finished load: the new scene and its renderer, or its error beside the last good
    /// frame; then watches the files it read.
    pub(super) fn apply(&mut self, loaded: Loaded) {
        let mut files = self
            .scene
            .as_ref()
            .map(|s| s.files.clone())
            .unwrap_or_default();
        match loaded
            .scene
            .map_err(|e| anyhow!(e))
            .and_then(|s| self.install(s))
        {
            Ok(scene) => {
                files = scene.files.clone();
                self.scene_error = None;
                println!(
                    "loaded {} in {:.2} s{}",
                    self.scene_path.display(),
                    loaded.seconds,
                    scene.kept_note()
                );
            }
            Err(e) => {
                eprintln!("error: {e:#} (keeping the last good scene)");
                self.scene_error = Some(format!("{e:#}"));
            }
        }
        let list = watch_list(&self.scene_path, &files, &self.shaders);
        if self.watcher.send((list, loaded.seen)).is_err() {
            self.fatal = Some(anyhow!("the file watcher stopped"));
        }
        self.dirty = true;
        self.update_title();
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }

    /// Builds the loaded scene's renderer; swaps both in only when it succeeds.
    pub(super) fn install(&mut self, loaded: LoadedScene) -> Result<Arc<LoadedScene>> {
        let loaded = Arc::new(loaded);
        let renderer = if self.cpu_twin {
            FrameRenderer::CpuTwin
        } else {
            let cpu = loaded.prepared.fiv_renderer(&loaded.fiv);
            FrameRenderer::Gpu(Box::new(GpuFivRenderer::with_shaders(
                self.ctx,
                &cpu,
                &self.good_shaders,
            )?))
        };
        let desc = &loaded.prepared.scene.desc;
        // A user's orbit survives edits that leave the scene's camera alone.
        let camera_changed = self
            .scene
            .as_ref()
            .is_none_or(|old| old.prepared.scene.desc.camera != desc.camera);
        if camera_changed {
            self.orbit = Some(OrbitCamera::new(&desc.camera));
            self.exposure.reset();
        }
        if self.scene.is_none() {
            self.operator = TonemapParams::from_desc(&desc.tonemap).operator;
        }
        // The clock plays on across a reload; the new scene is posed at its time.
        let range = loaded.prepared.scene.time;
        self.playback.set_range(range, std::time::Instant::now());
        self.posed_at = None;
        self.renderer = Some(renderer);
        self.scene = Some(loaded.clone());
        self.generation += 1;
        self.ground_truth = None;
        Ok(loaded)
    }
}

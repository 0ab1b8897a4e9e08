//! The window's events: keys, mouse, resizes and redraws from winit; saves and finished ground
//! truths from the viewer's own threads.

use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::keyboard::{Key, NamedKey};
use winit::window::WindowId;

use super::{Viewer, ViewerEvent};
use fiv::viewer::{action_for_key, Action};

impl ApplicationHandler<ViewerEvent> for Viewer<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.open_window(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn user_event(&mut self, event_loop: &ActiveEventLoop, event: ViewerEvent) {
        match event {
            ViewerEvent::Changed(files) => {
                let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
                println!("changed: {}", names.join(", "));
                self.reload();
            }
            ViewerEvent::Loaded(loaded) => {
                self.loader.finished();
                self.apply(*loaded);
            }
            ViewerEvent::GroundTruth {
                key,
                image,
                seconds,
            } => {
                self.gt_in_flight = None;
                if key.generation == self.generation {
                    println!("ground truth in {seconds:.2} s");
                    self.ground_truth = Some((key, image));
                }
                self.dirty = true;
            }
        }
        if self.fatal.is_some() {
            event_loop.exit();
        }
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let redraw = match event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                false
            }
            WindowEvent::Resized(size) => {
                if let Some(p) = self.presenter.as_mut() {
                    p.resize(self.ctx, size.width, size.height);
                }
                self.dirty = true;
                true
            }
            WindowEvent::KeyboardInput {
                event:
                    KeyEvent {
                        logical_key,
                        state: ElementState::Pressed,
                        ..
                    },
                ..
            } => {
                let action = match &logical_key {
                    Key::Named(NamedKey::Escape) => Some(Action::Quit),
                    Key::Named(NamedKey::Space) => action_for_key(" "),
                    Key::Character(s) => action_for_key(s),
                    _ => None,
                };
                if let Some(a) = action {
                    self.act(a, event_loop);
                }
                action.is_some()
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.drag = (state == ElementState::Pressed).then_some(self.cursor);
                false
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = position;
                match (self.drag, self.orbit.as_mut()) {
                    (Some(from), Some(orbit)) => {
                        orbit.drag((position.x - from.x) as f32, (position.y - from.y) as f32);
                        self.drag = Some(position);
                        self.dirty = true;
                        true
                    }
                    _ => false,
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                if let Some(orbit) = self.orbit.as_mut() {
                    orbit.zoom(lines);
                    self.dirty = true;
                }
                true
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fail(event_loop, e);
                }
                false
            }
            _ => false,
        };
        if redraw {
            if let Some(w) = &self.window {
                w.request_redraw();
            }
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        // Counting frames: keep drawing. Otherwise sleep until an event.
        if self.frames_wanted.is_some() {
            if let Some(w) = &self.window {
                w.request_redraw();
            }
        }
        event_loop.set_control_flow(ControlFlow::Wait);
    }
}

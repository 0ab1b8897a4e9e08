//! The pieces of `fiv watch`'s window that are not event plumbing: the orbit camera, what a key
//! does, and presenting a tone-mapped frame to a window surface ([`present`]).
//!
//! Kept apart from winit's event loop (in the binary) so each piece is plain data and can be
//! tested without a display.

pub mod playback;
pub mod present;

use glam::Vec3;

use crate::render::Camera;
use crate::scene::CameraDesc;
use crate::tonemap::Operator;

/// What the window shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewMode {
    /// The FIV frame (GPU), tone mapped.
    Fiv,
    /// The brute-force ground truth (CPU, rendered in the background), tone mapped.
    GroundTruth,
    /// Per-pixel |FIV − ground truth|, false colour scaled to the largest error.
    Difference,
    /// The FIV path alone: the map without the lights split off it.
    Residual,
    /// The lights split off the map alone, with their shadows.
    Lights,
}

impl ViewMode {
    pub fn label(self) -> &'static str {
        match self {
            ViewMode::Fiv => "FIV",
            ViewMode::GroundTruth => "ground truth",
            ViewMode::Difference => "difference",
            ViewMode::Residual => "FIV without the lights",
            ViewMode::Lights => "lights only",
        }
    }

    pub fn needs_ground_truth(self) -> bool {
        matches!(self, ViewMode::GroundTruth | ViewMode::Difference)
    }

    /// What the FIV frame shows in this mode.
    pub fn terms(self) -> crate::render::LightTerms {
        match self {
            ViewMode::Residual => crate::render::LightTerms::Residual,
            ViewMode::Lights => crate::render::LightTerms::Lights,
            _ => crate::render::LightTerms::All,
        }
    }
}

/// What a key press asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    Show(ViewMode),
    ToneMap(Operator),
    ResetCamera,
    /// Pause the animation, or play on.
    TogglePlay,
    /// Pause on the frame this many frames away.
    Step(i64),
    Quit,
}

/// The viewer's keys (by the character they type, case-insensitive). Printed by `--help` and
/// in docs/cli.md from this one table.
pub const KEYS: &[(char, Action, &str)] = &[
    ('f', Action::Show(ViewMode::Fiv), "show the FIV frame"),
    (
        't',
        Action::Show(ViewMode::GroundTruth),
        "show the ground truth",
    ),
    (
        'd',
        Action::Show(ViewMode::Difference),
        "show |FIV − ground truth|",
    ),
    (
        'e',
        Action::Show(ViewMode::Residual),
        "show the FIV path alone (the map without its lights)",
    ),
    (
        'o',
        Action::Show(ViewMode::Lights),
        "show only the lights split off the map",
    ),
    ('g', Action::ToneMap(Operator::Global), "global tone mapper"),
    ('l', Action::ToneMap(Operator::Local), "local tone mapper"),
    (
        's',
        Action::ToneMap(Operator::Selective),
        "selective tone mapper",
    ),
    (
        'r',
        Action::ResetCamera,
        "back to the scene's camera and the animation's first frame",
    ),
    (' ', Action::TogglePlay, "pause the animation, or play on"),
    (',', Action::Step(-1), "pause on the frame before"),
    ('.', Action::Step(1), "pause on the frame after"),
    ('q', Action::Quit, "quit (also Escape)"),
];

pub fn action_for_key(key: &str) -> Option<Action> {
    let mut chars = key.chars();
    let c = chars.next()?.to_ascii_lowercase();
    if chars.next().is_some() {
        return None;
    }
    KEYS.iter().find(|(k, _, _)| *k == c).map(|(_, a, _)| *a)
}

pub fn operator_label(op: Operator) -> &'static str {
    match op {
        Operator::Global => "global",
        Operator::Local => "local",
        Operator::Selective => "selective",
    }
}

/// Orbits the scene camera's target: dragging turns about the scene's up axis and tilts towards
/// it, scrolling moves in and out. Until the first move the camera is exactly the scene's, so the
/// window's first frame is the one `fiv render` writes.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitCamera {
    desc: CameraDesc,
    target: Vec3,
    up: Vec3,
    /// Two unit vectors perpendicular to `up` and to each other: yaw 0 points along the first.
    east: Vec3,
    north: Vec3,
    yaw: f32,
    pitch: f32,
    distance: f32,
    home_distance: f32,
    origin: Vec3,
}

/// Radians of turn per pixel dragged.
const TURN_PER_PIXEL: f32 = 0.008;
/// Distance factor per scroll line.
const ZOOM_PER_LINE: f32 = 0.9;
/// Keeps the view off the poles, where `up` and the view direction would be parallel.
const MAX_PITCH: f32 = 1.55;

impl OrbitCamera {
    pub fn new(desc: &CameraDesc) -> OrbitCamera {
        let target = Vec3::from(desc.target);
        let origin = Vec3::from(desc.origin);
        let up = Vec3::from(desc.up).normalize();
        let offset = origin - target;
        let distance = offset.length();
        let dir = offset / distance;
        // The scene resolver guarantees the view direction is not parallel to `up`.
        let east = (dir - up * dir.dot(up)).normalize();
        let north = up.cross(east);
        OrbitCamera {
            desc: desc.clone(),
            target,
            up,
            east,
            north,
            yaw: 0.0,
            pitch: dir.dot(up).clamp(-1.0, 1.0).asin(),
            distance,
            home_distance: distance,
            origin,
        }
    }

    pub fn reset(&mut self) {
        *self = OrbitCamera::new(&self.desc);
    }

    /// A drag of `(dx, dy)` pixels (right, down).
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * TURN_PER_PIXEL;
        self.pitch = (self.pitch + dy * TURN_PER_PIXEL).clamp(-MAX_PITCH, MAX_PITCH);
        self.place();
    }

    /// `lines` scroll lines (positive: towards the target).
    pub fn zoom(&mut self, lines: f32) {
        let d = self.distance * ZOOM_PER_LINE.powf(lines);
        self.distance = d.clamp(self.home_distance * 1e-3, self.home_distance * 1e3);
        self.place();
    }

    fn place(&mut self) {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let dir = cp * (cy * self.east + sy * self.north) + sp * self.up;
        self.origin = self.target + self.distance * dir;
    }

    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The camera for a `width × height` frame (the scene's field of view, across).
    pub fn camera(&self, width: usize, height: usize) -> Camera {
        // The scene's own `up` (not normalised): bit for bit the scene camera until moved.
        Camera::look_at(
            self.origin,
            self.target,
            Vec3::from(self.desc.up),
            self.desc.fov,
            width,
            height,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc() -> CameraDesc {
        CameraDesc {
            origin: [0.0, 1.0, 4.0],
            target: [0.0, 0.5, 0.0],
            up: [0.0, 1.0, 0.0],
            fov: 40.0,
            width: 64,
            height: 48,
            animation: None,
        }
    }

    #[test]
    fn unmoved_orbit_is_the_scene_camera() {
        let d = desc();
        let orbit = OrbitCamera::new(&d);
        let a = orbit.camera(64, 48);
        let b = Camera::from_desc(&d, 64, 48);
        assert_eq!(
            (a.origin, a.forward, a.right, a.up),
            (b.origin, b.forward, b.right, b.up)
        );
    }

    #[test]
    fn orbiting_keeps_the_distance_and_a_full_turn_comes_back() {
        let d = desc();
        let mut orbit = OrbitCamera::new(&d);
        let target = Vec3::from(d.target);
        let r = (Vec3::from(d.origin) - target).length();
        orbit.drag(100.0, 0.0);
        assert!(((orbit.origin() - target).length() - r).abs() < 1e-5);
        assert!((orbit.origin() - Vec3::from(d.origin)).length() > 0.5);
        // The rest of a full turn (2π / TURN_PER_PIXEL pixels in all).
        orbit.drag(std::f32::consts::TAU / TURN_PER_PIXEL - 100.0, 0.0);
        assert!((orbit.origin() - Vec3::from(d.origin)).length() < 1e-3);
        // Height above the target stays: yaw turns about +Y.
        orbit.drag(37.0, 0.0);
        assert!((orbit.origin().y - d.origin[1]).abs() < 1e-5);
    }

    #[test]
    fn tilting_stops_short_of_the_pole_and_zoom_scales_the_distance() {
        let d = desc();
        let mut orbit = OrbitCamera::new(&d);
        orbit.drag(0.0, 1e6);
        let cam = orbit.camera(64, 48);
        assert!(cam.forward.is_finite() && cam.forward.dot(Vec3::Y) < -0.99);
        let target = Vec3::from(d.target);
        let before = (orbit.origin() - target).length();
        orbit.zoom(2.0);
        let after = (orbit.origin() - target).length();
        assert!((after / before - ZOOM_PER_LINE * ZOOM_PER_LINE).abs() < 1e-5);
        orbit.reset();
        assert_eq!(orbit, OrbitCamera::new(&d));
    }

    #[test]
    fn keys_map_to_actions() {
        assert_eq!(
            action_for_key("t"),
            Some(Action::Show(ViewMode::GroundTruth))
        );
        assert_eq!(
            action_for_key("S"),
            Some(Action::ToneMap(Operator::Selective))
        );
        assert_eq!(action_for_key("x"), None);
        assert_eq!(action_for_key("ft"), None);
        assert_eq!(action_for_key(""), None);
    }
}

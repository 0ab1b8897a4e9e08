//! The pinhole `look_at` camera of conventions.md.

use glam::Vec3;

use crate::scene::CameraDesc;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub origin: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    /// `tan(fx/2)` and `tan(fy/2) = tan(fx/2)·H/W`.
    pub tan_half_x: f32,
    pub tan_half_y: f32,
    pub width: usize,
    pub height: usize,
}

impl Camera {
    /// `fov_deg` is the full horizontal angle. The caller guarantees `target ≠ origin` and `up`
    /// not parallel to the view direction (the scene resolver checks both).
    pub fn look_at(
        origin: Vec3,
        target: Vec3,
        up: Vec3,
        fov_deg: f32,
        width: usize,
        height: usize,
    ) -> Camera {
        let forward = (target - origin).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        let tan_half_x = (fov_deg.to_radians() * 0.5).tan();
        Camera {
            origin,
            forward,
            right,
            up,
            tan_half_x,
            tan_half_y: tan_half_x * height as f32 / width as f32,
            width,
            height,
        }
    }

    /// The scene's camera, at `width × height` (which may override the scene's own size).
    pub fn from_desc(desc: &CameraDesc, width: usize, height: usize) -> Camera {
        Camera::look_at(
            Vec3::from(desc.origin),
            Vec3::from(desc.target),
            Vec3::from(desc.up),
            desc.fov,
            width,
            height,
        )
    }

    /// Unit direction through film point `(x, y)` in pixels (pixel `(i, j)` covers `[i, i+1] × [j, j+1]`).
    pub fn ray_direction(&self, x: f32, y: f32) -> Vec3 {
        let sx = (2.0 * x / self.width as f32 - 1.0) * self.tan_half_x;
        let sy = (1.0 - 2.0 * y / self.height as f32) * self.tan_half_y;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }

    /// The direction through film point `(x, y)`, and those through the points `step` pixels
    /// away along x and along y: a ray and its differentials, from which a texture lookup takes
    /// its footprint (as a GPU takes it from neighbouring fragments).
    pub fn ray_with_neighbours(&self, x: f32, y: f32, step: [f32; 2]) -> (Vec3, [Vec3; 2]) {
        (
            self.ray_direction(x, y),
            [
                self.ray_direction(x + step[0], y),
                self.ray_direction(x, y + step[1]),
            ],
        )
    }

    /// The steps to pixel `(x, y)`'s neighbours within its 2×2 quad: a GPU's fine derivatives
    /// difference a fragment with the other one of its quad (to the right in even columns, to
    /// the left in odd ones), so a footprint taken this way matches the GPU's.
    pub fn quad_neighbour_steps(x: usize, y: usize) -> [f32; 2] {
        let step = |i: usize| if i.is_multiple_of(2) { 1.0 } else { -1.0 };
        [step(x), step(y)]
    }

    /// Film point `(x, y)` in pixels where a world point projects, if it is in front.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        let v = p - self.origin;
        let z = v.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let sx = v.dot(self.right) / z / self.tan_half_x;
        let sy = v.dot(self.up) / z / self.tan_half_y;
        Some((
            (sx + 1.0) * 0.5 * self.width as f32,
            (1.0 - sy) * 0.5 * self.height as f32,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_conventions() {
        let cam = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 90.0, 200, 100);
        assert!(
            cam.right.abs_diff_eq(Vec3::X, 1e-6),
            "+r is +X when looking down -Z"
        );
        // The centre of the film looks straight ahead.
        assert!(cam.ray_direction(100.0, 50.0).abs_diff_eq(-Vec3::Z, 1e-6));
        // Right edge at 45° (fov is horizontal), top edge at atan(0.5).
        let right_edge = cam.ray_direction(200.0, 50.0);
        assert!(right_edge.abs_diff_eq(Vec3::new(1.0, 0.0, -1.0).normalize(), 1e-6));
        let top = cam.ray_direction(100.0, 0.0);
        assert!(top.abs_diff_eq(Vec3::new(0.0, 0.5, -1.0).normalize(), 1e-6));
        // A point up and to the right lands in the top-right quadrant (row 0 is the top).
        let (x, y) = cam.project(Vec3::new(1.0, 0.2, -4.0)).unwrap();
        assert!(x > 100.0 && y < 50.0);
        let d = cam.ray_direction(x, y);
        assert!(d.abs_diff_eq(Vec3::new(1.0, 0.2, -4.0).normalize(), 1e-5));
    }
}

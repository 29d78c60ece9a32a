use glam::DVec3;

use super::Scene;

/// The camera of SPEC "Camera", in f64: the reference traces from it directly, and the
/// GPU backends get it rounded once to f32 (so every backend shares one basis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    pub origin: DVec3,
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub tan_half_fov: f64,
    pub aspect: f64,
    pub width: u32,
    pub height: u32,
}

impl CameraBasis {
    pub fn new(scene: &Scene) -> Self {
        let c = &scene.camera;
        let forward = (c.look_at - c.position).normalize();
        let right = forward.cross(c.up).normalize();
        let up = right.cross(forward);
        CameraBasis {
            origin: c.position,
            forward,
            right,
            up,
            tan_half_fov: (c.fov_y_deg.to_radians() / 2.0).tan(),
            aspect: scene.width as f64 / scene.height as f64,
            width: scene.width,
            height: scene.height,
        }
    }

    /// Unit direction of the ray through the centre of pixel (px, py), row 0 at the top.
    pub fn direction(&self, px: u32, py: u32) -> DVec3 {
        let sx =
            (2.0 * (px as f64 + 0.5) / self.width as f64 - 1.0) * self.aspect * self.tan_half_fov;
        let sy = (1.0 - 2.0 * (py as f64 + 0.5) / self.height as f64) * self.tan_half_fov;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }
}

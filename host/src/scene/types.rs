use glam::DVec3;

/// A validated scene (every rule of SPEC.md holds), in f64.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    /// Reflections traced after the primary hit.
    pub max_bounces: u32,
    pub background: DVec3,
    pub ambient: DVec3,
    pub lights: Vec<Light>,
    pub spheres: Vec<Sphere>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: DVec3,
    pub look_at: DVec3,
    pub up: DVec3,
    pub fov_y_deg: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub position: DVec3,
    pub color: DVec3,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: DVec3,
    pub radius: f64,
    pub color: DVec3,
    pub alpha: f64,
    pub specular: f64,
    pub shininess: f64,
}

/// Limits of SPEC.md, shared by validation and the CLI's overrides.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// The largest |coordinate| of a position (camera, light, sphere centre) and the largest
/// radius: where the f32 backends' intersection and shading stay finite (docs/spec.md,
/// "Representable range").
pub const MAX_EXTENT: f64 = 1e18;
pub const MAX_BOUNCES: u32 = 1024;
pub const DEFAULT_AMBIENT: [f64; 3] = [0.1, 0.1, 0.1];
pub const DEFAULT_SHININESS: f64 = 32.0;

impl Scene {
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

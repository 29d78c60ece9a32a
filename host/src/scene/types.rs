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
    /// Weight of the transmitted colour, kt in [0, 1] with alpha + kt <= 1 (docs/spec.md,
    /// "Transmission"); 0 for an opaque sphere.
    pub transmission: f64,
    /// Index of refraction of the sphere's medium (against vacuum outside it).
    pub ior: f64,
}

impl Sphere {
    /// Whether a ray can pass through it (transmission > 0): its hits split in a tree.
    pub fn is_glass(&self) -> bool {
        self.transmission > 0.0
    }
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
pub const DEFAULT_IOR: f64 = 1.5;

impl Scene {
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// How many spheres transmit (transmission > 0), and the first of them.
    pub fn glass(&self) -> Option<(usize, usize)> {
        let first = self.spheres.iter().position(Sphere::is_glass)?;
        let count = self.spheres[first..]
            .iter()
            .filter(|s| s.is_glass())
            .count();
        Some((count, first))
    }
}

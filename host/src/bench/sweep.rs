//! The scenes of the scaling sweeps: one scene at other resolutions, and random sphere
//! fields of a given size.

use glam::DVec3;

use crate::scene::{Camera, Light, Scene, Sphere};

/// The bounce counts of `--sweep bounces`.
pub const BOUNCES: [u32; 20] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 24, 32, 64,
];
/// The converged image the bounce sweep measures against.
pub const CONVERGED_BOUNCES: u32 = 256;
/// Image widths of `--sweep resolution`.
pub const RESOLUTIONS: [u32; 6] = [256, 512, 1024, 2048, 4096, 8192];
/// Sphere counts of `--sweep spheres`.
pub const SPHERES: [usize; 10] = [8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096];

/// Size factors of `--sweep balls` (SPD's sphereflake).
pub const BALLS_SIZES: [u32; 6] = [1, 2, 3, 4, 5, 6];

/// SPD's sphereflake of size factor `size` (without its floor, as `strata scene balls`
/// writes it by default) at width x height pixels and `bounces` bounces.
pub fn balls(size: u32, width: u32, height: u32, bounces: u32) -> Scene {
    Scene {
        width,
        height,
        max_bounces: bounces,
        ..crate::scene::balls::generate(size, false)
    }
}

/// `scene` at `width` pixels across, the height scaled to keep the aspect ratio.
pub fn at_width(scene: &Scene, width: u32) -> Scene {
    let height = ((scene.height as u64 * width as u64) / scene.width.max(1) as u64).max(1) as u32;
    Scene {
        width,
        height,
        ..scene.clone()
    }
}

/// splitmix64: a fixed stream, so a sweep's scenes are the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// `n` random spheres in a box in front of the camera, sized so that the field covers
/// the view about equally at every `n` (radius ~ n^(-1/3)), with paper51's lights and a
/// mix of matte and reflective spheres; width x height pixels, `bounces` bounces.
pub fn spheres(n: usize, width: u32, height: u32, bounces: u32, seed: u64) -> Scene {
    let mut rng = Rng(seed ^ (n as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
    let radius = 1.6 * (50.0 / n.max(1) as f64).cbrt();
    let spheres = (0..n)
        .map(|i| {
            let alpha = [0.0, 0.0, 0.2, 0.5, 0.8, 0.95][i % 6];
            Sphere {
                center: DVec3::new(
                    rng.range(-6.0, 6.0),
                    rng.range(-6.0, 6.0),
                    rng.range(-1.0, 6.0),
                ),
                radius: radius * rng.range(0.6, 1.0),
                color: DVec3::new(
                    rng.range(0.2, 1.0),
                    rng.range(0.2, 1.0),
                    rng.range(0.2, 1.0),
                ),
                alpha,
                specular: if i % 2 == 0 { 0.6 } else { 0.0 },
                shininess: 32.0,
                transmission: 0.0,
                ior: crate::scene::DEFAULT_IOR,
            }
        })
        .collect();
    Scene {
        width,
        height,
        camera: Camera {
            position: DVec3::new(0.0, 0.6, -11.0),
            look_at: DVec3::new(0.0, 0.2, 1.5),
            up: DVec3::Y,
            fov_y_deg: 50.0,
        },
        max_bounces: bounces,
        background: DVec3::new(0.05, 0.05, 0.08),
        ambient: DVec3::splat(0.1),
        lights: vec![
            Light {
                position: DVec3::new(-6.0, 8.0, -10.0),
                color: DVec3::splat(0.9),
            },
            Light {
                position: DVec3::new(8.0, 4.0, -6.0),
                color: DVec3::new(0.6, 0.5, 0.3),
            },
        ],
        spheres,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_scenes_are_fixed_and_sized() {
        let a = spheres(64, 16, 16, 3, 1);
        assert_eq!(a.spheres.len(), 64);
        assert_eq!(a, spheres(64, 16, 16, 3, 1));
        assert_ne!(a.spheres[0], spheres(64, 16, 16, 3, 2).spheres[0]);
        let s = at_width(&a, 32);
        assert_eq!((s.width, s.height), (32, 32));
        let b = balls(2, 24, 16, 5);
        assert_eq!((b.width, b.height, b.max_bounces), (24, 16, 5));
        assert_eq!(b.spheres.len(), 91);
    }
}

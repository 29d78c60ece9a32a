//! The next bounce's rays (SPEC "Algorithm 1": reflect).

use crate::math::Vec3;
use crate::shadows::offset_origin;
use crate::types::{Hit, Ray, Sphere, NO_HIT};

/// The mirror ray at the hit, from the offset origin; a missed ray dies.
#[inline(always)]
pub fn reflect(ray: &Ray, hit: &Hit) -> Ray {
    if ray.alive == 0 || hit.sphere == NO_HIT {
        return Ray { alive: 0, ..*ray };
    }
    let d = Vec3::from_array(ray.dir);
    let n = Vec3::from_array(hit.normal);
    // Renormalised: exact arithmetic keeps |r| = 1, and over many bounces f32 would not.
    let r = (d - n * (2.0 * d.dot(n))).normalize();
    Ray {
        origin: offset_origin(Vec3::from_array(hit.point), n).to_array(),
        alive: 1,
        dir: r.to_array(),
        weight: 0.0,
    }
}

/// The layered pipeline's next ray: [`reflect`], except that a ray also dies at a matte
/// sphere (alpha 0). That layer weighs the later ones by alpha = 0, so the unwind gives
/// exactly the same image (0 times the zeros a dead ray writes, instead of 0 times the
/// colour it would have traced), and the later bounces skip the pixel. Algorithm 2 keeps
/// plain [`reflect`]: its naive loop does use the later hits.
#[inline(always)]
pub fn bounce(ray: &Ray, hit: &Hit, spheres: &[Sphere]) -> Ray {
    match spheres.get(hit.sphere as usize) {
        Some(s) if s.alpha > 0.0 => reflect(ray, hit),
        _ => Ray { alive: 0, ..*ray },
    }
}

//! calculateLighting (SPEC "Lighting"): the layer texel of one pixel at one bounce.

use crate::math::{fmax, pow_nonneg, Vec3};
use crate::shadows::is_visible;
use crate::types::{Hit, Light, Params, Ray, Sphere, Texel, NO_HIT};

/// rgb = local colour and a = alpha of the sphere hit; a missed ray gives the background
/// with a = 0 (it dies); a ray already dead gives all zeros, so later layers add nothing
/// and no NaN can reach the unwind.
#[inline(always)]
pub fn shade(
    p: &Params,
    ray: &Ray,
    hit: &Hit,
    spheres: &[Sphere],
    lights: &[Light],
    mask: &[u32],
) -> Texel {
    shade_with(p, ray, hit, spheres, lights, |k| is_visible(mask, k))
}

/// [`shade`] specialised at compile time: `SPECULAR = false` leaves out the highlight
/// term, which adds nothing to a scene without a sphere of specular > 0 (the branch it
/// removes could not be taken), so the texel is the same bit for bit.
#[inline(always)]
pub fn shade_spec<const SPECULAR: bool>(
    p: &Params,
    ray: &Ray,
    hit: &Hit,
    spheres: &[Sphere],
    lights: &[Light],
    mask: &[u32],
) -> Texel {
    shade_with_spec::<SPECULAR>(p, ray, hit, spheres, lights, |k| is_visible(mask, k))
}

/// [`shade`] with light k's visibility from `visible(k)`: the shadow stage's mask, or a
/// shadow ray traced on the spot (the fused pipeline), asked only for lights that count.
#[inline(always)]
pub fn shade_with(
    p: &Params,
    ray: &Ray,
    hit: &Hit,
    spheres: &[Sphere],
    lights: &[Light],
    visible: impl Fn(usize) -> bool,
) -> Texel {
    shade_with_spec::<true>(p, ray, hit, spheres, lights, visible)
}

/// [`shade_with`], with the highlight term only where `SPECULAR` (see [`shade_spec`]).
#[inline(always)]
pub fn shade_with_spec<const SPECULAR: bool>(
    p: &Params,
    ray: &Ray,
    hit: &Hit,
    spheres: &[Sphere],
    lights: &[Light],
    visible: impl Fn(usize) -> bool,
) -> Texel {
    if ray.alive == 0 {
        return [0.0; 4];
    }
    let s = match spheres.get(hit.sphere as usize) {
        Some(s) if hit.sphere != NO_HIT => s,
        _ => {
            let bg = p.background;
            return [bg[0], bg[1], bg[2], 0.0];
        }
    };
    let color = Vec3::from_array(s.color);
    let point = Vec3::from_array(hit.point);
    let n = Vec3::from_array(hit.normal);
    let v = -Vec3::from_array(ray.dir);
    let mut local = color.mul_elem(Vec3::from_array(p.ambient));
    for (k, light) in lights.iter().enumerate() {
        if !visible(k) {
            continue;
        }
        let lc = Vec3::from_array(light.color);
        let l = (Vec3::from_array(light.position) - point).normalize();
        local = local + color.mul_elem(lc) * fmax(0.0, n.dot(l));
        if SPECULAR && s.specular > 0.0 {
            let half = l + v;
            // L = -v leaves no half vector; the lobe is then 0 (as in the reference).
            if half.length_squared() > 0.0 {
                let h = half.normalize();
                local = local + lc * (s.specular * pow_nonneg(n.dot(h), s.shininess));
            }
        }
    }
    [local.x, local.y, local.z, s.alpha]
}

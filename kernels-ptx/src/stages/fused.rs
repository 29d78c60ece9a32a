//! The fused pipeline's one stage: intersect, shadows, lighting and reflect of one bounce
//! of one pixel in a single pass (`--pipeline fused`). It still writes one layer per
//! bounce, unwound by lerp as in the split pipeline; only the hit record and the shadow
//! mask stay in registers instead of going through memory between four launches.

use crate::intersect::{closest_hit_by, SphereTest};
use crate::lighting::shade_with_spec;
use crate::math::Vec3;
use crate::packet::{self, Lanes};
use crate::reflect;
use crate::shadows::{light_occluded_by, offset_origin, visibility_word_by};
use crate::spread::{self, Group};
use crate::types::{Hit, Light, Params, Ray, Sphere, Texel};

/// The bounce's layer texel of `ray`, which becomes the next bounce's ray, with the sphere
/// test `test`.
#[inline(always)]
pub fn bounce(
    test: SphereTest,
    p: &Params,
    ray: &mut Ray,
    spheres: &[Sphere],
    lights: &[Light],
) -> Texel {
    bounce_spec::<true>(test, p, ray, spheres, lights)
}

/// [`bounce`] with the highlight term only where `SPECULAR` (`lighting::shade_spec`).
#[inline(always)]
pub fn bounce_spec<const SPECULAR: bool>(
    test: SphereTest,
    p: &Params,
    ray: &mut Ray,
    spheres: &[Sphere],
    lights: &[Light],
) -> Texel {
    let hit = closest_hit_by(test, ray, spheres);
    // The first 32 lights' shadow rays all run before any shading, as the split
    // pipeline's shadows kernel runs them, so that the lanes of a warp part at the
    // early exits of one stretch of shadow loops and meet again before the shading,
    // instead of parting again in every light's shading.
    let word = visibility_word_by(test, &hit, spheres, lights);
    shade_and_reflect::<SPECULAR>(test, p, ray, &hit, word, spheres, lights)
}

/// [`bounce_spec`] for a packet of rays (the CUDA fused bounce, one warp): the hit and
/// the shadow word by `packet`'s culled scans, which give the same bits.
#[inline(always)]
pub fn bounce_packet_spec<const SPECULAR: bool, L: Lanes>(
    lanes: L,
    test: SphereTest,
    p: &Params,
    ray: &mut Ray,
    spheres: &[Sphere],
    lights: &[Light],
) -> Texel {
    let hit = packet::closest_hit(lanes, test, ray, spheres);
    let word = packet::visibility_word(lanes, test, &hit, spheres, lights);
    shade_and_reflect::<SPECULAR>(test, p, ray, &hit, word, spheres, lights)
}

/// [`bounce_spec`] for a ray spread over a group of lanes (the CUDA fused bounce over a
/// short work list): the hit and the shadow word by `spread`'s shared scans.
#[inline(always)]
pub fn bounce_spread_spec<const SPECULAR: bool, G: Group>(
    group: G,
    test: SphereTest,
    p: &Params,
    ray: &mut Ray,
    spheres: &[Sphere],
    lights: &[Light],
) -> Texel {
    let hit = spread::closest_hit(group, test, ray, spheres);
    let word = spread::visibility_word(group, test, &hit, spheres, lights);
    shade_and_reflect::<SPECULAR>(test, p, ray, &hit, word, spheres, lights)
}

/// The layer texel of `hit` shaded with the visibility word `word` of its first 32
/// lights (a light past the 32nd is traced here), and `ray` turned into the next
/// bounce's ray.
#[inline(always)]
fn shade_and_reflect<const SPECULAR: bool>(
    test: SphereTest,
    p: &Params,
    ray: &mut Ray,
    hit: &Hit,
    word: u32,
    spheres: &[Sphere],
    lights: &[Light],
) -> Texel {
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    let texel = shade_with_spec::<SPECULAR>(p, ray, hit, spheres, lights, |k| match k < 32 {
        true => word >> k & 1 == 1,
        false => !light_occluded_by(test, hit, origin, &lights[k], spheres),
    });
    *ray = reflect::bounce(ray, hit, spheres);
    texel
}

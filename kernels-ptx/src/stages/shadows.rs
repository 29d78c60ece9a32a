//! Shadow rays (SPEC "Lighting": visibility), one bit per light.

use crate::intersect::{blocks_by, SphereTest};
use crate::math::{fmax, Vec3};
use crate::types::{Hit, Light, Sphere, NO_HIT};

/// Where a secondary ray starts: p + n eps, eps relative to the point's magnitude so the
/// offset stays above f32 rounding of p far from the origin.
#[inline(always)]
pub fn offset_origin(p: Vec3, n: Vec3) -> Vec3 {
    let eps = 1e-4 * fmax(1.0, p.max_abs_component());
    p + n * eps
}

/// [`occluded_by`] with the robust roots.
#[inline(always)]
pub fn occluded(o: Vec3, target: Vec3, spheres: &[Sphere]) -> bool {
    occluded_by(SphereTest::ROBUST, o, target, spheres)
}

/// Whether any sphere blocks the segment from `o` to `target`, with the sphere test
/// `test`.
#[inline(always)]
pub fn occluded_by(test: SphereTest, o: Vec3, target: Vec3, spheres: &[Sphere]) -> bool {
    occluded_first_by(test, o, target, None, spheres)
}

/// The sphere a shadow ray from `hit` (leaving at `origin`) towards `target` is likely to
/// meet first: the hit's own sphere when the target lies behind its tangent plane, where
/// the segment dives into that sphere; otherwise none.
#[inline(always)]
pub fn likely_occluder<'a>(
    hit: &Hit,
    origin: Vec3,
    target: Vec3,
    spheres: &'a [Sphere],
) -> Option<&'a Sphere> {
    if Vec3::from_array(hit.normal).dot(target - origin) < 0.0 {
        spheres.get(hit.sphere as usize)
    } else {
        None
    }
}

/// [`occluded_by`], testing `first` (a [`likely_occluder`]) before the list. Whether any
/// sphere blocks does not depend on the order the spheres are tested in, so the answer is
/// the same bit as without it; a self-shadowed point is settled by one test instead of a
/// scan up to its own sphere.
#[inline(always)]
pub fn occluded_first_by(
    test: SphereTest,
    o: Vec3,
    target: Vec3,
    first: Option<&Sphere>,
    spheres: &[Sphere],
) -> bool {
    let to = target - o;
    let dist = to.length();
    let d = to * (1.0 / dist);
    if let Some(s) = first {
        if blocks_by(test, o, d, s, dist) {
            return true;
        }
    }
    spheres.iter().any(|s| blocks_by(test, o, d, s, dist))
}

/// [`visibility_word_by`] with the robust roots.
#[inline(always)]
pub fn visibility_word(hit: &Hit, spheres: &[Sphere], lights: &[Light]) -> u32 {
    visibility_word_by(SphereTest::ROBUST, hit, spheres, lights)
}

/// Bit k set when light k of `lights` (at most 32: one word of the mask) is visible from
/// the hit, with the sphere test `test`. A missed or dead ray gets 0.
#[inline(always)]
pub fn visibility_word_by(
    test: SphereTest,
    hit: &Hit,
    spheres: &[Sphere],
    lights: &[Light],
) -> u32 {
    if hit.sphere == NO_HIT {
        return 0;
    }
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    let mut word = 0u32;
    for (k, light) in lights.iter().take(32).enumerate() {
        let target = Vec3::from_array(light.position);
        let first = likely_occluder(hit, origin, target, spheres);
        if !occluded_first_by(test, origin, target, first, spheres) {
            word |= 1 << k;
        }
    }
    word
}

/// Whether light `k` is marked visible in a pixel's mask words.
#[inline(always)]
pub fn is_visible(mask: &[u32], k: usize) -> bool {
    match mask.get(k / 32) {
        Some(w) => (w >> (k % 32)) & 1 != 0,
        None => false,
    }
}

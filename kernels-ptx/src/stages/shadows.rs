//! Shadow rays (SPEC "Lighting": visibility), one bit per light.

use crate::intersect::{blocks_by, SphereTest};
use crate::math::{fmax, Vec3};
use crate::types::{Hit, Light, Sphere, NO_HIT, OCCLUDERS_OWN};

/// Where a secondary ray starts: p + n eps, eps relative to the point's magnitude so the
/// offset stays above f32 rounding of p far from the origin.
#[inline(always)]
pub fn offset_origin(p: Vec3, n: Vec3) -> Vec3 {
    let eps = 1e-4 * fmax(1.0, p.max_abs_component());
    p + n * eps
}

/// The shadow ray from `o` towards `target`: its unit direction and the distance to
/// cover, as every shadow test (flat list, hierarchy, own sphere) computes them.
#[inline(always)]
pub fn segment(o: Vec3, target: Vec3) -> (Vec3, f32) {
    let to = target - o;
    let dist = to.length();
    (to * (1.0 / dist), dist)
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
    let (d, dist) = segment(o, target);
    if let Some(s) = first {
        if blocks_by(test, o, d, s, dist) {
            return true;
        }
    }
    spheres.iter().any(|s| blocks_by(test, o, d, s, dist))
}

/// Whether `light` is blocked from `hit` (its shadow ray leaving at `origin`): by the hit's
/// own sphere alone where the plan proved that no other sphere can block the light
/// (`Light::occluders` = [`OCCLUDERS_OWN`]), else by any sphere ([`occluded_first_by`]
/// from the [`likely_occluder`]). The own sphere is tested whatever side the light is on,
/// as the full scan would, so the answer is the full scan's bit.
#[inline(always)]
pub fn light_occluded_by(
    test: SphereTest,
    hit: &Hit,
    origin: Vec3,
    light: &Light,
    spheres: &[Sphere],
) -> bool {
    let target = Vec3::from_array(light.position);
    if light.occluders == OCCLUDERS_OWN {
        return match spheres.get(hit.sphere as usize) {
            Some(own) => occluded_first_by(test, origin, target, None, core::slice::from_ref(own)),
            None => false,
        };
    }
    let first = likely_occluder(hit, origin, target, spheres);
    occluded_first_by(test, origin, target, first, spheres)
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
        if !light_occluded_by(test, hit, origin, light, spheres) {
            word |= 1 << k;
        }
    }
    word
}

/// The word a shadow scan split over parts of the sphere list starts from (the
/// shared-memory layouts): bit k set when light k of `lights` (at most 32) is not blocked
/// by what [`light_occluded_by`] tests before the list, the hit's own sphere for an
/// own-sphere-only light (that bit is then final) and the [`likely_occluder`] for the
/// others. [`clear_blocked_by`] over parts that cover `spheres` then leaves the
/// [`visibility_word_by`] bits: whether any sphere blocks does not depend on the order or
/// grouping the spheres are tested in. A missed or dead ray gets 0.
#[inline(always)]
pub fn first_word_by(test: SphereTest, hit: &Hit, spheres: &[Sphere], lights: &[Light]) -> u32 {
    if hit.sphere == NO_HIT {
        return 0;
    }
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    let mut word = 0u32;
    for (k, light) in lights.iter().take(32).enumerate() {
        let target = Vec3::from_array(light.position);
        let first = match light.occluders == OCCLUDERS_OWN {
            true => spheres.get(hit.sphere as usize),
            false => likely_occluder(hit, origin, target, spheres),
        };
        let blocked = match first {
            Some(s) => occluded_first_by(test, origin, target, None, core::slice::from_ref(s)),
            None => false,
        };
        if !blocked {
            word |= 1 << k;
        }
    }
    word
}

/// `word` (from [`first_word_by`]) with the bit of each light cleared that a sphere of
/// `part` blocks; bits already clear and own-sphere-only lights are not tested again.
#[inline(always)]
pub fn clear_blocked_by(
    test: SphereTest,
    hit: &Hit,
    part: &[Sphere],
    lights: &[Light],
    mut word: u32,
) -> u32 {
    if word == 0 {
        return 0;
    }
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    for (k, light) in lights.iter().take(32).enumerate() {
        if word & (1 << k) == 0 || light.occluders == OCCLUDERS_OWN {
            continue;
        }
        let target = Vec3::from_array(light.position);
        if occluded_first_by(test, origin, target, None, part) {
            word &= !(1 << k);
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

#[cfg(all(test, not(target_os = "cuda")))]
mod tests {
    use super::*;
    use crate::intersect::closest_hit;
    use crate::testing::Lcg;
    use crate::types::{Ray, OCCLUDERS_ALL};
    use std::vec::Vec;

    /// The word of a scan split at `cuts` (shared batches, a hybrid prefix and its rest)
    /// is the full scan's, for hits on a crowd of spheres under lights of both kinds.
    #[test]
    fn split_scans_give_the_full_scans_word() {
        let mut r = Lcg(7);
        let spheres: Vec<Sphere> = (0..40)
            .map(|_| Sphere {
                center: [
                    r.next() * 8.0 - 4.0,
                    r.next() * 8.0 - 4.0,
                    r.next() * 8.0 - 12.0,
                ],
                radius: 0.3 + r.next(),
                ..Sphere::default()
            })
            .collect();
        let lights: Vec<Light> = (0..5)
            .map(|k| Light {
                position: [
                    r.next() * 20.0 - 10.0,
                    6.0 + r.next() * 4.0,
                    r.next() * 10.0 - 8.0,
                ],
                occluders: if k % 2 == 1 {
                    OCCLUDERS_OWN
                } else {
                    OCCLUDERS_ALL
                },
                ..Light::default()
            })
            .collect();
        let (mut hits, mut cleared, mut kept) = (0, 0, 0);
        for _ in 0..400 {
            let d = Vec3::new(r.next() - 0.5, r.next() - 0.5, -1.0);
            let ray = Ray {
                origin: [0.0; 3],
                alive: 1,
                dir: (d * (1.0 / d.length())).to_array(),
                weight: 0.0,
            };
            let hit = closest_hit(&ray, &spheres);
            let full = visibility_word(&hit, &spheres, &lights);
            hits += (hit.sphere != NO_HIT) as u32;
            cleared += (lights.len() as u32) - full.count_ones();
            kept += full.count_ones();
            for cuts in [
                &[][..],
                &[1][..],
                &[7, 8, 20][..],
                &[3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 33, 36, 39][..],
            ] {
                let mut word = first_word_by(SphereTest::ROBUST, &hit, &spheres, &lights);
                let mut start = 0;
                for &end in cuts.iter().chain([spheres.len()].iter()) {
                    word = clear_blocked_by(
                        SphereTest::ROBUST,
                        &hit,
                        &spheres[start..end],
                        &lights,
                        word,
                    );
                    start = end;
                }
                assert_eq!(word, full, "cuts {cuts:?}, hit {hit:?}");
            }
        }
        // Not a vacuous scene: rays hit, and some lights are blocked, some seen.
        assert!(
            hits > 100 && cleared > 100 && kept > 100,
            "{hits} {cleared} {kept}"
        );
    }
}

//! The plan's occluder proof: per light, whether no sphere other than the one a shadow ray
//! leaves from can block it. Such a light's shadow rays test the hit's own sphere only
//! (`Light::occluders` = `OCCLUDERS_OWN`), which gives the full scan's bit: any-hit does
//! not depend on the spheres it skips when each of them could only answer "not blocked".
//!
//! A shadow ray of a hit on sphere A leaves from p + n eps_A (p within rounding of A's
//! surface, eps_A = 1e-4 max(1, max |p_i|), shadows::offset_origin) towards the light L,
//! so it lies in the capsule of radius r_A + eps_A around the segment [c_A, L] (the set
//! of such segments is convex in its start). Sphere B != A can block it only if B reaches
//! into that capsule; the proof asks, for every ordered pair, that
//! `dist(c_B, [c_A, L]) > r_A + eps_A + r_B + margin`, and that L lies outside every
//! sphere by the margin too (a light inside a sphere is never proved).
//!
//! The margin covers what f32 does to that exact clearance. A clearance m >= margin
//! makes the exact occluder quantities wrong-signed by at least m^2: the discriminant
//! r^2 - |f - (f.d) d|^2 is below -((r+m)^2 - r^2) <= -m^2, and where the line does meet
//! B beyond the segment, the root comparison c - dist q = (t0 - dist) q and the sign of b
//! are off by m q >= m^2 and m. The f32 discriminant, c and the root comparison round by
//! a few ulps of |f|^2 + r^2, with |f| <= 2 S and r <= S for S the scene's scale (the
//! largest |c| + r, |L| or |camera|, at least 1); the textbook roots' square root of a
//! rounded discriminant moves t by about 2^-11 S, and the hit point (where the shadow
//! ray starts) sits off its sphere by no more. [`MARGIN`] x S, with m^2 = 1e-4 S^2, is
//! over 300 times 2^-24 (|f|^2 + r^2) and about 5 times those square-root errors.

use glam::DVec3;
use rayon::prelude::*;
use strata_kernels::{Light, Sphere};

/// The clearance asked for, relative to the scene's scale S (module docs).
pub const MARGIN: f64 = 1e-2;

/// Spheres above which the proof is not tried: it tests every ordered pair per light.
pub const MAX_SPHERES: usize = 1024;

/// What the proof found for a scene's lights.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Occluders {
    /// Per light: true where it is blocked only by the hit's own sphere.
    Proved(Vec<bool>),
    /// Not tried: more spheres than [`MAX_SPHERES`] (the count); every light scans.
    TooManySpheres(usize),
}

fn v(a: [f32; 3]) -> DVec3 {
    DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// The squared distance from `p` to the segment [a, b].
fn segment_distance_squared(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t).distance_squared(p)
}

/// The scene's scale S of the module docs.
pub fn scale(spheres: &[Sphere], lights: &[Light], camera: [f32; 3]) -> f64 {
    let s = spheres
        .iter()
        .map(|s| v(s.center).length() + s.radius.abs() as f64);
    let l = lights.iter().map(|l| v(l.position).length());
    s.chain(l).fold(v(camera).length().max(1.0), f64::max)
}

/// The largest shadow-origin offset of a point of sphere `s` (shadows::offset_origin).
fn offset_of(s: &Sphere) -> f64 {
    let c = v(s.center);
    let max_abs = c.x.abs().max(c.y.abs()).max(c.z.abs()) + s.radius as f64;
    1e-4 * max_abs.max(1.0)
}

/// Whether `light` is blocked only by the hit's own sphere, with clearance `margin`.
pub fn own_sphere_only(spheres: &[Sphere], light: &Light, margin: f64) -> bool {
    let l = v(light.position);
    let outside = spheres.iter().all(|b| {
        let reach = b.radius as f64 + margin;
        v(b.center).distance_squared(l) > reach * reach
    });
    outside
        && spheres.par_iter().enumerate().all(|(a, sa)| {
            let (ca, reach_a) = (v(sa.center), sa.radius as f64 + offset_of(sa) + margin);
            spheres.iter().enumerate().all(|(b, sb)| {
                let reach = reach_a + sb.radius as f64;
                a == b || segment_distance_squared(v(sb.center), ca, l) > reach * reach
            })
        })
}

impl Occluders {
    /// The proof for every light of a scene seen from `camera`.
    pub fn of(spheres: &[Sphere], lights: &[Light], camera: [f32; 3]) -> Occluders {
        if spheres.len() > MAX_SPHERES {
            return Occluders::TooManySpheres(spheres.len());
        }
        let margin = MARGIN * scale(spheres, lights, camera);
        Occluders::Proved(
            lights
                .iter()
                .map(|l| own_sphere_only(spheres, l, margin))
                .collect(),
        )
    }

    /// Whether light `k` is blocked only by the hit's own sphere.
    pub fn own_only(&self, k: usize) -> bool {
        match self {
            Occluders::Proved(own) => own.get(k).copied().unwrap_or(false),
            Occluders::TooManySpheres(_) => false,
        }
    }

    /// Lights blocked only by the hit's own sphere.
    pub fn own_only_count(&self) -> usize {
        match self {
            Occluders::Proved(own) => own.iter().filter(|&&o| o).count(),
            Occluders::TooManySpheres(_) => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(c: [f32; 3], r: f32) -> Sphere {
        Sphere {
            center: c,
            radius: r,
            ..Sphere::default()
        }
    }

    fn light(p: [f32; 3]) -> Light {
        Light {
            position: p,
            ..Light::default()
        }
    }

    const CAMERA: [f32; 3] = [0.0, 0.0, -10.0];

    fn proved(spheres: &[Sphere], lights: &[Light]) -> Vec<bool> {
        match Occluders::of(spheres, lights, CAMERA) {
            Occluders::Proved(p) => p,
            other => panic!("not proved: {other:?}"),
        }
    }

    #[test]
    fn a_light_another_sphere_shadows_is_never_own_only() {
        // A small sphere between a big one and the light above: it shadows the big one.
        let s = [sphere([0.0, 0.0, 0.0], 1.0), sphere([0.0, 3.0, 0.0], 0.5)];
        assert_eq!(proved(&s, &[light([0.0, 6.0, 0.0])]), [false]);
        // Off to the side, the small sphere still lies in the big one's capsule.
        assert_eq!(proved(&s, &[light([0.5, 8.0, 0.0])]), [false]);
    }

    #[test]
    fn far_apart_spheres_with_a_light_between_or_above_are_own_only() {
        let s = [sphere([-4.0, 0.0, 0.0], 1.0), sphere([4.0, 0.0, 0.0], 1.0)];
        let lights = [light([0.0, 0.0, 0.0]), light([0.0, 6.0, 0.0])];
        assert_eq!(proved(&s, &lights), [true, true]);
        // On the line through both centres beyond one of them, the nearer one shadows the
        // other.
        assert_eq!(proved(&s, &[light([8.0, 0.0, 0.0])]), [false]);
        // One sphere: nothing else can block, wherever the light is (outside it).
        assert_eq!(proved(&s[..1], &[light([3.0, 0.0, 0.0])]), [true]);
    }

    #[test]
    fn a_light_inside_a_sphere_is_never_own_only() {
        let s = [sphere([0.0, 0.0, 0.0], 2.0)];
        assert_eq!(proved(&s, &[light([0.5, 0.0, 0.0])]), [false]);
        let s = [sphere([-4.0, 0.0, 0.0], 1.0), sphere([4.0, 0.0, 0.0], 1.0)];
        assert_eq!(proved(&s, &[light([4.2, 0.3, 0.0])]), [false]);
    }

    #[test]
    fn a_clearance_just_inside_the_margin_is_not_proved() {
        // Sphere B (radius 0.25) beside the segment from A's centre to the light, moved
        // towards it: clear of A's capsule by x - reach.
        let a = sphere([0.0, 0.0, 0.0], 1.0);
        let l = light([0.0, 5.0, 0.0]);
        let camera_scale = scale(&[a], &[l], CAMERA);
        assert_eq!(camera_scale, 10.0);
        let margin = MARGIN * camera_scale;
        let reach = 1.0 + offset_of(&a) + 0.25;
        let b_at = |x: f64| sphere([x as f32, 2.5, 0.0], 0.25);
        let scale_b = |x: f64| scale(&[a, b_at(x)], &[l], CAMERA);
        assert_eq!(scale_b(reach + 2.0 * margin), 10.0);
        assert_eq!(proved(&[a, b_at(reach + 2.0 * margin)], &[l]), [true]);
        assert_eq!(proved(&[a, b_at(reach + 0.5 * margin)], &[l]), [false]);
        // Exactly clear of the capsule, but inside the margin: not proved.
        assert_eq!(proved(&[a, b_at(reach + 1e-6)], &[l]), [false]);
    }

    /// A uniform value in [0, 1).
    fn next(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn no_other_sphere_blocks_a_proved_light_in_any_sphere_test() {
        use strata_kernels::intersect::{blocks_by, SphereTest};
        use strata_kernels::math::Vec3;
        use strata_kernels::shadows::offset_origin;
        use strata_kernels::{INTERSECT_ROBUST, INTERSECT_TEXTBOOK, PRECISION_F64};
        let tests = [
            SphereTest::f32(INTERSECT_ROBUST),
            SphereTest::f32(INTERSECT_TEXTBOOK),
            SphereTest {
                intersect: INTERSECT_ROBUST,
                precision: PRECISION_F64,
            },
        ];
        let (mut state, mut proved_lights) = (7u64, 0);
        for scene in 0..40 {
            // Sparse spheres over a range of scales, some far from the origin.
            let (scale, shift) = (10f64.powi(scene % 4 - 1), 50.0 * (scene % 3) as f64);
            let mut r = || next(&mut state);
            let spheres: Vec<Sphere> = (0..8)
                .map(|_| {
                    let c = [r(), r(), r()].map(|x| ((x * 40.0 - 20.0 + shift) * scale) as f32);
                    sphere(c, ((0.3 + 2.0 * r()) * scale) as f32)
                })
                .collect();
            let lights: Vec<Light> = (0..6)
                .map(|_| light([r(), r(), r()].map(|x| ((x * 60.0 - 30.0 + shift) * scale) as f32)))
                .collect();
            let camera = [0.0, 0.0, (-60.0 * scale) as f32];
            let Occluders::Proved(own) = Occluders::of(&spheres, &lights, camera) else {
                panic!("8 spheres are always tried");
            };
            for (l, _) in lights.iter().zip(&own).filter(|(_, &o)| o) {
                proved_lights += 1;
                for (a, sa) in spheres.iter().enumerate() {
                    for _ in 0..200 {
                        // A point of A (rounded to f32) and its shadow ray's origin.
                        let n = Vec3::new(r() as f32 - 0.5, r() as f32 - 0.5, r() as f32 - 0.5);
                        let n = n * (1.0 / n.length());
                        let p = Vec3::from_array(sa.center) + n * sa.radius;
                        let o = offset_origin(p, n);
                        let to = Vec3::from_array(l.position) - o;
                        let dist = to.length();
                        let d = to * (1.0 / dist);
                        for (b, sb) in spheres.iter().enumerate().filter(|&(b, _)| b != a) {
                            for t in tests {
                                assert!(
                                    !blocks_by(t, o, d, sb, dist),
                                    "scene {scene}: sphere {b} blocks a proved light from {a}"
                                );
                            }
                        }
                    }
                }
            }
        }
        // Not vacuous: some lights of these sparse scenes are proved.
        assert!(proved_lights > 20, "{proved_lights} proved lights");
    }

    #[test]
    fn too_many_spheres_are_not_tried() {
        let s: Vec<Sphere> = (0..=MAX_SPHERES)
            .map(|i| sphere([i as f32 * 10.0, 0.0, 0.0], 1.0))
            .collect();
        let o = Occluders::of(&s, &[light([0.0, 100.0, 0.0])], CAMERA);
        assert_eq!(o, Occluders::TooManySpheres(MAX_SPHERES + 1));
        assert!(!o.own_only(0));
    }
}

//! Packets: the rays of a warp culled together (the CUDA fused bounce).
//!
//! Before each sphere scan of a bounce, the lanes bound their live rays by one [`Cone`]
//! (an apex ball, an axis, a half-angle and a reach), each lane tests a different sphere
//! of the list against that bound, and a ballot gives the spheres that any ray of the
//! packet may meet. Every lane then runs its own exact test on those spheres alone, in
//! index order. The spheres left out are ones every lane's exact test would miss, so the
//! closest hit (strictly closer wins, the lower index on ties) and each shadow bit are
//! those of the full scan: the image does not change, only the number of exact tests.
//!
//! Camera rays share an origin and a warp takes an 8x4 block of pixels
//! ([`packet_pixel`]), so its cone is narrow; shadow rays towards one point light share
//! the light as apex; mirror rays of later bounces give wider cones, which cull less.
//! Each bound costs a few butterfly reductions and one bound test per lane for each
//! [`Lanes::WIDTH`] spheres, against one exact test per sphere in every lane without it.
//!
//! Every lane of the packet must make the same calls in the same order (the reductions
//! and ballots are collective): the functions here keep their control flow uniform
//! across the packet, and a lane without a live ray takes part with identity values.

use crate::intersect::{blocks_by, finish, sphere_t_below_by, Nearest, SphereTest};
use crate::math::{fmax, sqrt, Vec3};
use crate::shadows::{first_word_by, offset_origin, segment};
use crate::types::{Hit, Light, Params, Ray, Sphere, NO_HIT, OCCLUDERS_OWN};

/// The lanes that cull together, and the collective operations they cull with. Every
/// result is the same, bit for bit, in every lane.
pub trait Lanes: Copy {
    /// Lanes in a packet: also how many spheres one round of bound tests covers.
    const WIDTH: u32;
    /// This lane's place in the packet, below [`Lanes::WIDTH`].
    fn lane(self) -> u32;
    /// Bit `l` set when lane `l` passes `pred`.
    fn ballot(self, pred: bool) -> u32;
    fn sum(self, x: f32) -> f32;
    fn max(self, x: f32) -> f32;
    fn min(self, x: f32) -> f32;
}

/// A packet of one lane: the bound is the ray itself. What a CPU thread would use; the
/// unit tests run the packet functions with it and with a simulated warp.
#[derive(Clone, Copy, Debug, Default)]
pub struct Alone;

impl Lanes for Alone {
    const WIDTH: u32 = 1;
    #[inline(always)]
    fn lane(self) -> u32 {
        0
    }
    #[inline(always)]
    fn ballot(self, pred: bool) -> u32 {
        pred as u32
    }
    #[inline(always)]
    fn sum(self, x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn max(self, x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn min(self, x: f32) -> f32 {
        x
    }
}

/// The 32 lanes of a CUDA warp, through `shfl.sync` and `vote.sync` with the full mask.
/// A launch using it must have blocks of whole warps in which no lane has returned
/// before the last collective call, except lanes whose whole warp has.
#[cfg(target_os = "cuda")]
#[derive(Clone, Copy, Debug, Default)]
pub struct Warp;

#[cfg(target_os = "cuda")]
mod warp {
    extern "C" {
        #[link_name = "llvm.nvvm.shfl.sync.bfly.f32"]
        pub fn shfl_bfly(mask: u32, x: f32, lane_mask: u32, clamp: u32) -> f32;
        #[link_name = "llvm.nvvm.vote.ballot.sync"]
        pub fn ballot(mask: u32, pred: bool) -> u32;
    }
    pub const FULL: u32 = u32::MAX;

    /// `op` over the warp by butterfly: both lanes of each exchange combine the same two
    /// operands, so every lane ends with the same bits.
    #[inline(always)]
    pub fn reduce(mut x: f32, op: impl Fn(f32, f32) -> f32) -> f32 {
        let mut m = 16;
        while m > 0 {
            // SAFETY: every lane of the warp makes this call (see `Warp`).
            x = op(x, unsafe { shfl_bfly(FULL, x, m, 0x1f) });
            m >>= 1;
        }
        x
    }
}

#[cfg(target_os = "cuda")]
impl Lanes for Warp {
    const WIDTH: u32 = 32;
    #[inline(always)]
    fn lane(self) -> u32 {
        // SAFETY: reads a special register. Blocks are whole warps (see `Warp`).
        unsafe { core::arch::nvptx::_thread_idx_x() % 32 }
    }
    #[inline(always)]
    fn ballot(self, pred: bool) -> u32 {
        // SAFETY: every lane of the warp makes this call (see `Warp`).
        unsafe { warp::ballot(warp::FULL, pred) }
    }
    #[inline(always)]
    fn sum(self, x: f32) -> f32 {
        warp::reduce(x, |a, b| a + b)
    }
    #[inline(always)]
    fn max(self, x: f32) -> f32 {
        warp::reduce(x, crate::math::fmax)
    }
    #[inline(always)]
    fn min(self, x: f32) -> f32 {
        warp::reduce(x, crate::math::fmin)
    }
}

/// The tile pixel of thread `t` of a packet launch: each warp (32 consecutive threads)
/// takes an 8x4 block of the tile, blocks row by row, where the tile's width is a
/// multiple of 8 and its height of 4; row-major otherwise. A bijection on the tile's
/// pixels either way, so every per-pixel buffer stays indexed by pixel.
#[inline(always)]
pub fn packet_pixel(p: &Params, t: u32) -> u32 {
    let (w, h) = (p.tile_width, p.tile_height);
    if w % 8 != 0 || h % 4 != 0 || t >= w * h {
        return t;
    }
    let (warp, lane) = (t / 32, t % 32);
    let (bx, by) = (warp % (w / 8), warp / (w / 8));
    (by * 4 + lane / 8) * w + bx * 8 + lane % 8
}

/// The margin of [`Cone::may_meet`] for `test`, relative to the distances involved (the
/// sphere's from the apex, and the rays' starts' from it). The exact tests can report a
/// hit for a ray that passes a sphere by a little: by rounding, a few 2^-24 of the
/// distance from the ray's start to the sphere for the robust roots (in f32 or f64), and
/// up to about 2^-10.5 of it for the textbook quadratic's cancellation (`--intersect
/// textbook`). Each margin is 4 times or more what the unit tests find is needed.
#[inline(always)]
fn margin(test: SphereTest) -> f32 {
    match test.textbook() {
        true => 1.0 / 256.0,
        false => 1.0 / 65536.0,
    }
}

/// A bound on the rays of a packet: every ray starts within `reach` of `apex`, heads
/// within angle asin(`sin`) of `axis` (all within 90 degrees of it, or the cone is
/// `wide`), and the part of it that is tested lies within `far` of `apex`; each exact
/// test measures from a point within `span` of `apex` (the ray's start, or for a shadow
/// ray bounded from its light, the far end).
#[derive(Clone, Copy, Debug)]
pub struct Cone {
    apex: Vec3,
    reach: f32,
    axis: Vec3,
    cos: f32,
    sin: f32,
    far: f32,
    span: f32,
    /// [`margin`] of the exact test the bound stands in for.
    margin: f32,
    /// Some ray is more than 90 degrees from the axis (or the bound is not finite): the
    /// cone culls nothing.
    wide: bool,
}

impl Cone {
    /// The bound of the live lanes' rays `o + t d` for t in [0, `far`]; None when no lane
    /// is live. `d` is of unit length.
    #[inline(always)]
    pub fn of<L: Lanes>(
        lanes: L,
        test: SphereTest,
        live: bool,
        o: Vec3,
        d: Vec3,
        far: f32,
    ) -> Option<Cone> {
        let n = lanes.ballot(live).count_ones();
        if n == 0 {
            return None;
        }
        let pick = |x: f32, none: f32| if live { x } else { none };
        let inv = 1.0 / n as f32;
        let apex = Vec3::new(
            lanes.sum(pick(o.x, 0.0)),
            lanes.sum(pick(o.y, 0.0)),
            lanes.sum(pick(o.z, 0.0)),
        ) * inv;
        // Measured from the apex as rounded, so the rounding of the mean costs nothing.
        let reach = lanes.max(pick((o - apex).length(), 0.0));
        let sum = Vec3::new(
            lanes.sum(pick(d.x, 0.0)),
            lanes.sum(pick(d.y, 0.0)),
            lanes.sum(pick(d.z, 0.0)),
        );
        let axis = sum * (1.0 / sum.length());
        // The sine by the cross product, which holds small angles to full precision
        // where 1 - cos would not.
        let sin = lanes.max(pick(d.cross(axis).length(), 0.0));
        let least_cos = lanes.min(pick(d.dot(axis), 1.0));
        let far = lanes.max(pick(far, 0.0));
        let wide = !(least_cos > 0.0 && sin < 1.0 && reach < f32::INFINITY);
        Some(Cone {
            apex,
            reach,
            axis,
            cos: sqrt(1.0 - sin * sin),
            sin,
            far,
            span: match far < f32::INFINITY {
                true => fmax(reach, far),
                false => reach,
            },
            margin: margin(test),
            wide,
        })
    }

    /// False only when no ray of the bound comes within the sphere (widened by the
    /// [`margin`]). A NaN anywhere gives true.
    #[inline(always)]
    pub fn may_meet(&self, s: &Sphere) -> bool {
        if self.wide {
            return true;
        }
        let v = Vec3::from_array(s.center) - self.apex;
        let dist = v.length();
        let r = s.radius + self.reach + self.margin * (dist + self.span + s.radius);
        if dist - r > self.far {
            return false;
        }
        // The distance from the centre to the cone's surface (an underestimate where the
        // nearest point is the apex); not above r wherever the sphere meets the cone.
        let h = v.dot(self.axis);
        let q = (v - self.axis * h).length();
        let gap = q * self.cos - h * self.sin;
        gap <= r || gap.is_nan()
    }
}

/// Calls `f(index, sphere)` for every sphere of `spheres` that `cone` may meet, in index
/// order, until a round of [`Lanes::WIDTH`] spheres ends with `f`'s last answer false in
/// every lane (a lane with nothing left to test answers false). Where the bound culls
/// little (a wide cone, or a round in which it keeps most spheres), every sphere there
/// is tested as the plain scan would: the candidates' loop costs more per sphere than
/// the plain one, which reads the spheres in order.
#[inline(always)]
fn scan<L: Lanes>(
    lanes: L,
    cone: &Cone,
    spheres: &[Sphere],
    mut busy: bool,
    mut f: impl FnMut(u32, &Sphere) -> bool,
) {
    if cone.wide {
        for (k, s) in (0..).zip(spheres) {
            if !busy {
                break;
            }
            busy = f(k, s);
        }
        return;
    }
    let n = spheres.len() as u32;
    let mut first = 0;
    while first < n {
        let near = match spheres.get((first + lanes.lane()) as usize) {
            Some(s) => cone.may_meet(s),
            None => false,
        };
        let mut mask = lanes.ballot(near);
        let round = &spheres[first as usize..n.min(first + L::WIDTH) as usize];
        if 2 * mask.count_ones() > round.len() as u32 {
            for (k, s) in (first..).zip(round) {
                if busy {
                    busy = f(k, s);
                }
            }
        } else {
            while mask != 0 {
                let k = first + mask.trailing_zeros();
                mask &= mask - 1;
                if let Some(s) = spheres.get(k as usize) {
                    if busy {
                        busy = f(k, s);
                    }
                }
            }
        }
        if lanes.ballot(busy) == 0 {
            break;
        }
        first += L::WIDTH;
    }
}

/// `intersect::closest_hit_by` for the packet's rays: the same record, from the exact
/// tests of the spheres the packet's bound may meet.
#[inline(always)]
pub fn closest_hit<L: Lanes>(lanes: L, test: SphereTest, ray: &Ray, spheres: &[Sphere]) -> Hit {
    let live = ray.alive != 0;
    let o = Vec3::from_array(ray.origin);
    let d = Vec3::from_array(ray.dir);
    let mut best = Nearest::NONE;
    if let Some(cone) = Cone::of(lanes, test, live, o, d, f32::INFINITY) {
        scan(lanes, &cone, spheres, live, |index, s| {
            let t = sphere_t_below_by(test, o, d, s, best.t);
            if t < best.t {
                best.t = t;
                best.sphere = index;
            }
            true
        });
    }
    // A dead ray's `best` is empty, and `finish` records it as no hit.
    finish(test, ray, best, spheres)
}

/// `shadows::visibility_word_by` for the packet's hits: the same bits. Each light's
/// shadow rays are bounded by a cone from the light over the packet's shadow-ray
/// origins, and a light's scan ends once every lane's ray is blocked.
#[inline(always)]
pub fn visibility_word<L: Lanes>(
    lanes: L,
    test: SphereTest,
    hit: &Hit,
    spheres: &[Sphere],
    lights: &[Light],
) -> u32 {
    // The hit's own sphere (own-sphere-only lights: final) and the likely occluder first.
    let mut word = first_word_by(test, hit, spheres, lights);
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    for (k, light) in lights.iter().take(32).enumerate() {
        if light.occluders == OCCLUDERS_OWN {
            continue;
        }
        let bit = 1u32 << k;
        let mut open = hit.sphere != NO_HIT && word & bit != 0;
        let target = Vec3::from_array(light.position);
        let (d, dist) = segment(origin, target);
        // The bound from the light back along each lane's segment.
        let Some(cone) = Cone::of(lanes, test, open, target, -d, dist) else {
            continue;
        };
        scan(lanes, &cone, spheres, open, |_, s| {
            open = !blocks_by(test, origin, d, s, dist);
            open
        });
        if !open {
            word &= !bit;
        }
    }
    word
}

#[cfg(all(test, not(target_os = "cuda")))]
mod tests {
    use super::*;
    use crate::intersect::closest_hit_by;
    use crate::shadows::visibility_word_by;
    use crate::testing::{field, on_lanes, sphere, Lcg, SimLanes};
    use std::sync::Arc;
    use std::vec::Vec;

    /// A simulated warp: 32 lanes on their own threads.
    type SimWarp = SimLanes;

    // The trait takes `self` by value; a simulated lane is cheap to clone but not Copy,
    // so the tests use a reference to it.
    impl Lanes for &SimLanes {
        const WIDTH: u32 = 32;
        fn lane(self) -> u32 {
            self.lane
        }
        fn ballot(self, pred: bool) -> u32 {
            SimLanes::ballot(self, pred)
        }
        fn sum(self, x: f32) -> f32 {
            self.all(x).iter().sum()
        }
        fn max(self, x: f32) -> f32 {
            self.all(x)
                .iter()
                .copied()
                .fold(f32::NEG_INFINITY, f32::max)
        }
        fn min(self, x: f32) -> f32 {
            self.all(x).iter().copied().fold(f32::INFINITY, f32::min)
        }
    }

    /// Runs `f(lane)` on 32 threads that share one simulated warp.
    fn on_warp<T: Send + 'static>(f: impl Fn(&SimWarp) -> T + Send + Sync + 'static) -> Vec<T> {
        on_lanes(32, f)
    }

    /// [`Cone::of`] over 32 lanes' (origin, direction, far) on a simulated warp, for
    /// each of `tests`.
    fn cones_over(lanes: &[(Vec3, Vec3, f32)], tests: [SphereTest; 2]) -> [Cone; 2] {
        let lanes: Arc<Vec<(Vec3, Vec3, f32)>> = Arc::new(lanes.to_vec());
        let cones = on_warp(move |w| {
            let (o, d, far) = lanes[w.lane as usize];
            tests.map(|test| Cone::of(w, test, true, o, d, far).expect("every lane is live"))
        });
        cones[0]
    }

    /// A cone's bound test never leaves out a sphere that one of its rays' exact tests
    /// hits or that blocks one of its shadow rays (robust roots and the textbook
    /// quadratic): packets of rays from near one point in near one direction (the
    /// narrow cones of camera rays and the wide ones of mirror rays), and shadow rays
    /// bounded from their light, against spheres of every size and distance, many of
    /// them grazed.
    #[test]
    fn a_cone_keeps_every_sphere_its_rays_meet() {
        let tests = [
            SphereTest::ROBUST,
            SphereTest::f32(crate::types::INTERSECT_TEXTBOOK),
        ];
        let mut rng = Lcg(7);
        let (mut kept, mut culled) = (0, 0);
        for case in 0..240 {
            let spread = [1e-3, 1e-2, 0.2, 1.0][case % 4];
            let scale = [1e-9, 1.0, 1e2, 1e5][case / 4 % 4];
            let shadow = case / 16 % 2 == 1;
            let at = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            let apex = at * scale;
            let axis = rng.unit();
            let reach = [0.0, 1e-3, 0.3][case / 32 % 3] * scale;
            let light = apex + axis * (rng.range(0.01, 100.0) * scale);
            // (start, unit direction, length) of each lane's tested segment: camera or
            // mirror rays, or shadow rays from points near `apex` to `light`.
            let rays: Vec<(Vec3, Vec3, f32)> = (0..32)
                .map(|_| match shadow {
                    true => {
                        let o = apex + rng.unit() * (reach * rng.next() + spread * scale);
                        let (d, dist) = segment(o, light);
                        (o, d, dist)
                    }
                    false => {
                        let o = apex + rng.unit() * (reach * rng.next());
                        (o, (axis + rng.unit() * spread).normalize(), f32::INFINITY)
                    }
                })
                .collect();
            let cones = match shadow {
                // As visibility_word bounds them: from the light back along each segment.
                true => cones_over(
                    &rays
                        .iter()
                        .map(|&(_, d, dist)| (light, -d, dist))
                        .collect::<Vec<_>>(),
                    tests,
                ),
                false => cones_over(&rays, tests),
            };
            for _ in 0..40 {
                // A sphere a segment of the packet grazes, or one at random nearby.
                let (o, d, len) = rays[(rng.next() * 32.0) as usize % 32];
                // Along the segment, or near its far end (a shadow ray's light).
                let t = match rng.next() < 0.3 && len < f32::INFINITY {
                    true => len * (1.0 - rng.range(0.0, 1e-3)),
                    false => rng.range(0.0, len.min(50.0 * scale)),
                };
                let r = [1e-4, 1e-2, 1.0, 30.0][(rng.next() * 4.0) as usize % 4] * scale;
                let off = rng.unit().cross(d).normalize();
                let graze =
                    [1.0 - 1e-6, 1.0, 1.0 + 1e-6, 0.5, 3.0][(rng.next() * 5.0) as usize % 5];
                // Passed by a sliver of the distance: where the textbook quadratic's
                // cancellation reports hits.
                let sliver = [0.0, 1e-4, 3e-4, 1e-3][(rng.next() * 4.0) as usize % 4] * t;
                let s = match rng.next() < 0.2 {
                    true => sphere(apex + rng.unit() * (rng.range(0.0, 60.0) * scale), r),
                    false => sphere(o + d * t + off * (r * graze + sliver), r),
                };
                for (test, cone) in tests.into_iter().zip(&cones) {
                    let met = rays.iter().any(|&(o, d, len)| match shadow {
                        true => blocks_by(test, o, d, &s, len),
                        false => {
                            let ray = Ray {
                                origin: o.to_array(),
                                alive: 1,
                                dir: d.to_array(),
                                weight: 0.0,
                            };
                            closest_hit_by(test, &ray, core::slice::from_ref(&s)).sphere != NO_HIT
                        }
                    });
                    let meets = cone.may_meet(&s);
                    assert!(
                        meets || !met,
                        "case {case}: a sphere {s:?} some ray meets was culled by {cone:?}"
                    );
                    match meets {
                        true => kept += 1,
                        false => culled += 1,
                    }
                }
            }
        }
        // The bound must also leave spheres out, or it is no bound.
        assert!(culled > kept / 4, "culled {culled}, kept {kept}");
    }

    /// The packet functions on a simulated warp of 32 lanes, and alone, give each lane
    /// the hit and the shadow word of the full scans, bit for bit, over camera rays and
    /// the mirror rays after them, with an own-sphere-only light among the others.
    #[test]
    fn a_packet_gives_the_full_scans_bits() {
        for seed in 1..6 {
            let (spheres, lights, rays) = field(seed, 3 + seed as usize);
            let (spheres, lights) = (Arc::new(spheres), Arc::new(lights));
            let mut rays = rays;
            for _bounce in 0..3 {
                let expect: Vec<(Hit, u32)> = rays
                    .iter()
                    .map(|r| {
                        let hit = closest_hit_by(SphereTest::ROBUST, r, &spheres);
                        (
                            hit,
                            visibility_word_by(SphereTest::ROBUST, &hit, &spheres, &lights),
                        )
                    })
                    .collect();
                let alone: Vec<(Hit, u32)> = rays
                    .iter()
                    .map(|r| {
                        let hit = closest_hit(Alone, SphereTest::ROBUST, r, &spheres);
                        (
                            hit,
                            visibility_word(Alone, SphereTest::ROBUST, &hit, &spheres, &lights),
                        )
                    })
                    .collect();
                assert_eq!(alone, expect, "seed {seed}: alone");
                let (s, l, r) = (spheres.clone(), lights.clone(), Arc::new(rays.clone()));
                let warp = on_warp(move |w| {
                    let hit = closest_hit(w, SphereTest::ROBUST, &r[w.lane as usize], &s);
                    (hit, visibility_word(w, SphereTest::ROBUST, &hit, &s, &l))
                });
                assert_eq!(warp, expect, "seed {seed}: warp");
                rays = rays
                    .iter()
                    .zip(&expect)
                    .map(|(r, (h, _))| crate::reflect::reflect(r, h))
                    .collect();
            }
        }
    }

    /// Every tile pixel has one thread, for tiles the blocks fit and tiles they do not.
    #[test]
    fn packet_pixels_are_a_bijection() {
        for (w, h) in [(64, 48), (8, 4), (40, 30), (13, 7), (512, 512)] {
            let p = Params {
                tile_width: w,
                tile_height: h,
                ..Params::default()
            };
            let mut seen: Vec<u32> = (0..w * h).map(|t| packet_pixel(&p, t)).collect();
            seen.sort_unstable();
            assert!(seen.iter().copied().eq(0..w * h), "{w}x{h}");
        }
        let p = Params {
            tile_width: 16,
            tile_height: 8,
            ..Params::default()
        };
        // The second warp takes the block right of the first.
        assert_eq!(packet_pixel(&p, 32), 8);
        assert_eq!(packet_pixel(&p, 40), 16 + 8);
    }
}

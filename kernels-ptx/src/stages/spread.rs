//! Spread: one ray's exact tests shared by a group of lanes (the CUDA fused bounce over a
//! short work list).
//!
//! After the first bounces the work list holds a fraction of the tile's rays. At one lane
//! a ray, a short list fills a few warps an SM, and each lane runs its chain of
//! closest-hit tests and each light's shadow tests one after another: the launch lasts
//! as long as its longest chains, however few rays there are. Spread over a group of G
//! lanes (lane j of the group tests spheres j, j + G, ...), the chains are G times
//! shorter and G times as many warps share the work ([`group_size`] says which lists).
//!
//! The closest hit is the least (t, index) over the lanes' own nearest hits: strictly
//! closer wins and the lower index on ties, as in the full scan. It is the full scan's
//! hit except where two spheres' roots lie within a rounding of each other: a lane's
//! early rejection (`intersect::out_of_reach`) is judged against the nearest hit of its
//! own spheres, not of every sphere before. Each light's bit is the full scan's: it is
//! cleared when any lane of the group finds a blocker, which does not depend on the
//! order the spheres are tested in, and the group stops a light's scan at the end of the
//! round of G spheres in which one lane found one.
//!
//! There is no warp-wide bound here (stages/packet.rs culls for rays of one lane each):
//! the rays of a short list are mirror rays, whose cones keep most spheres.

use crate::intersect::{blocks_by, finish, sphere_t_below_by, Nearest, SphereTest};
use crate::math::Vec3;
use crate::shadows::{first_word_by, offset_origin, segment};
use crate::types::{Hit, Light, Ray, Sphere, NO_HIT, OCCLUDERS_OWN};

/// The lanes a ray of a short work list is spread over.
pub const GROUP: u32 = 8;

/// The longest work list that is spread: about 8 warps an SM of an H100 or H200 at one
/// lane a ray. Longer lists keep one lane a ray and the culling per warp
/// (stages/packet.rs), which spreading gives up: a list of a few warps an SM is bound by
/// one lane's chain of tests and gains from spreading, a longer one loses more culling
/// than it gains (docs/performance.md, "The thresholds", has the measurement).
pub const MAX_SPREAD_RAYS: u32 = 1 << 15;

/// The lanes each ray of a work list of `rays` rays is spread over, in a launch of one
/// thread per tile pixel (`pixels`): [`GROUP`] for a list of at most [`MAX_SPREAD_RAYS`]
/// that the launch has room for at that width, else 1 (an empty list too).
#[inline(always)]
pub fn group_size(pixels: u32, rays: u32) -> u32 {
    let fits = GROUP as u64 * rays as u64 <= pixels as u64;
    match rays != 0 && rays <= MAX_SPREAD_RAYS && fits {
        true => GROUP,
        false => 1,
    }
}

/// The lanes that share one ray, and the collective operations they share it with. Every
/// lane of a group must make the same calls in the same order; every result is the same,
/// bit for bit, in each of them.
pub trait Group: Copy {
    /// Lanes in the group (a power of two).
    fn size(self) -> u32;
    /// This lane's place in the group, below [`Group::size`].
    fn rank(self) -> u32;
    /// Whether any lane of the group passes `pred`.
    fn any(self, pred: bool) -> bool;
    /// The least of the lanes' `(t, index)`, t first (NaN never least).
    fn least(self, t: f32, index: u32) -> (f32, u32);
}

/// A group of one lane: the plain scan. What a CPU thread would use.
#[derive(Clone, Copy, Debug, Default)]
pub struct Single;

impl Group for Single {
    #[inline(always)]
    fn size(self) -> u32 {
        1
    }
    #[inline(always)]
    fn rank(self) -> u32 {
        0
    }
    #[inline(always)]
    fn any(self, pred: bool) -> bool {
        pred
    }
    #[inline(always)]
    fn least(self, t: f32, index: u32) -> (f32, u32) {
        (t, index)
    }
}

/// Whether `(t, i)` comes before `(u, j)` in [`Group::least`]: the closer, the lower index
/// on ties.
#[inline(always)]
pub fn before(t: f32, i: u32, u: f32, j: u32) -> bool {
    t < u || (t == u && i < j)
}

/// An aligned group of `size` consecutive lanes of a CUDA warp (a power of two up to 32),
/// through `shfl.sync` and `vote.sync` with the group's mask: a group's lanes must reach
/// each collective call together; the rest of the warp need not.
#[cfg(target_os = "cuda")]
#[derive(Clone, Copy, Debug)]
pub struct WarpGroup {
    size: u32,
    lane: u32,
    mask: u32,
}

#[cfg(target_os = "cuda")]
impl WarpGroup {
    #[inline(always)]
    pub fn new(size: u32) -> WarpGroup {
        // SAFETY: reads a special register. Blocks are whole warps.
        let lane = unsafe { core::arch::nvptx::_thread_idx_x() } % 32;
        let mask = match size >= 32 {
            true => u32::MAX,
            false => ((1u32 << size) - 1) << (lane & !(size - 1)),
        };
        WarpGroup { size, lane, mask }
    }
}

#[cfg(target_os = "cuda")]
mod warp {
    extern "C" {
        #[link_name = "llvm.nvvm.shfl.sync.bfly.f32"]
        pub fn shfl_bfly_f32(mask: u32, x: f32, lane_mask: u32, clamp: u32) -> f32;
        #[link_name = "llvm.nvvm.shfl.sync.bfly.i32"]
        pub fn shfl_bfly_i32(mask: u32, x: u32, lane_mask: u32, clamp: u32) -> u32;
        #[link_name = "llvm.nvvm.vote.ballot.sync"]
        pub fn ballot(mask: u32, pred: bool) -> u32;
    }
}

#[cfg(target_os = "cuda")]
impl Group for WarpGroup {
    #[inline(always)]
    fn size(self) -> u32 {
        self.size
    }
    #[inline(always)]
    fn rank(self) -> u32 {
        self.lane & (self.size - 1)
    }
    #[inline(always)]
    fn any(self, pred: bool) -> bool {
        // SAFETY: every lane of the group makes this call (see `WarpGroup`).
        unsafe { warp::ballot(self.mask, pred) != 0 }
    }
    #[inline(always)]
    fn least(self, mut t: f32, mut index: u32) -> (f32, u32) {
        // A butterfly within the group: both lanes of each exchange compare the same two
        // pairs, so every lane ends with the same one.
        let mut m = self.size >> 1;
        while m > 0 {
            // SAFETY: every lane of the group makes these calls (see `WarpGroup`).
            let (u, j) = unsafe {
                (
                    warp::shfl_bfly_f32(self.mask, t, m, 0x1f),
                    warp::shfl_bfly_i32(self.mask, index, m, 0x1f),
                )
            };
            if before(u, j, t, index) {
                (t, index) = (u, j);
            }
            m >>= 1;
        }
        (t, index)
    }
}

/// `intersect::closest_hit_by` for a ray spread over `group`: the same record, but where
/// two spheres' roots are within a rounding of each other (see the module docs).
#[inline(always)]
pub fn closest_hit<G: Group>(group: G, test: SphereTest, ray: &Ray, spheres: &[Sphere]) -> Hit {
    let live = ray.alive != 0;
    let o = Vec3::from_array(ray.origin);
    let d = Vec3::from_array(ray.dir);
    let mut best = Nearest::NONE;
    if live {
        let mut k = group.rank() as usize;
        while let Some(s) = spheres.get(k) {
            let t = sphere_t_below_by(test, o, d, s, best.t);
            if t < best.t {
                best.t = t;
                best.sphere = k as u32;
            }
            k += group.size() as usize;
        }
    }
    (best.t, best.sphere) = group.least(best.t, best.sphere);
    // A dead ray's `best` is empty, and `finish` records it as no hit.
    finish(test, ray, best, spheres)
}

/// `shadows::visibility_word_by` for a hit spread over `group`: the same bits.
#[inline(always)]
pub fn visibility_word<G: Group>(
    group: G,
    test: SphereTest,
    hit: &Hit,
    spheres: &[Sphere],
    lights: &[Light],
) -> u32 {
    // The hit's own sphere (own-sphere-only lights: final) and the likely occluder first.
    let mut word = first_word_by(test, hit, spheres, lights);
    if hit.sphere == NO_HIT {
        return word;
    }
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    let (size, rank) = (group.size() as usize, group.rank() as usize);
    for (k, light) in lights.iter().take(32).enumerate() {
        let bit = 1u32 << k;
        if light.occluders == OCCLUDERS_OWN || word & bit == 0 {
            continue;
        }
        let (d, dist) = segment(origin, Vec3::from_array(light.position));
        let mut first = 0;
        while first < spheres.len() {
            let blocked = match spheres.get(first + rank) {
                Some(s) => blocks_by(test, origin, d, s, dist),
                None => false,
            };
            if group.any(blocked) {
                word &= !bit;
                break;
            }
            first += size;
        }
    }
    word
}

#[cfg(all(test, not(target_os = "cuda")))]
mod tests {
    use super::*;
    use crate::intersect::closest_hit_by;
    use crate::shadows::visibility_word_by;
    use crate::testing::{field, on_lanes, SimLanes};
    use std::sync::Arc;
    use std::vec::Vec;

    // A simulated lane is cheap to clone but not Copy, so the tests use a reference.
    impl Group for &SimLanes {
        fn size(self) -> u32 {
            self.lanes
        }
        fn rank(self) -> u32 {
            self.lane
        }
        fn any(self, pred: bool) -> bool {
            self.ballot(pred) != 0
        }
        fn least(self, t: f32, index: u32) -> (f32, u32) {
            let (ts, ks) = (self.all(t), self.all(f32::from_bits(index)));
            (0..self.lanes as usize)
                .map(|l| (ts[l], ks[l].to_bits()))
                .fold((t, index), |a, b| match before(b.0, b.1, a.0, a.1) {
                    true => b,
                    false => a,
                })
        }
    }

    /// Each ray spread over simulated groups of 1 to 32 lanes gets the hit and the shadow
    /// word of the full scans, bit for bit, in every lane: camera rays and the mirror
    /// rays after them, with an own-sphere-only light among the others.
    #[test]
    fn a_spread_ray_gets_the_full_scans_bits() {
        let (mut hits, mut shadowed) = (0, 0);
        for seed in 1..5 {
            let (spheres, lights, mut rays) = field(seed, 3 + seed as usize);
            let (spheres, lights) = (Arc::new(spheres), Arc::new(lights));
            for _bounce in 0..3 {
                let expect: Vec<(Hit, u32)> = rays
                    .iter()
                    .map(|r| {
                        let hit = closest_hit_by(SphereTest::ROBUST, r, &spheres);
                        let word = visibility_word_by(SphereTest::ROBUST, &hit, &spheres, &lights);
                        (hit, word)
                    })
                    .collect();
                hits += expect.iter().filter(|(h, _)| h.sphere != NO_HIT).count();
                shadowed += expect
                    .iter()
                    .filter(|(h, w)| h.sphere != NO_HIT && *w != (1 << lights.len()) - 1)
                    .count();
                for (ray, want) in rays.iter().zip(&expect) {
                    let hit = closest_hit(Single, SphereTest::ROBUST, ray, &spheres);
                    let word = visibility_word(Single, SphereTest::ROBUST, &hit, &spheres, &lights);
                    assert_eq!((hit, word), *want, "seed {seed}: one lane");
                }
                // Every lane of a group ends with the same bits; a few rays a seed.
                for (ray, want) in rays.iter().zip(&expect).step_by(5) {
                    for size in [2, 4, 8, 32] {
                        let (s, l, r) = (spheres.clone(), lights.clone(), *ray);
                        let got = on_lanes(size, move |g| {
                            let hit = closest_hit(g, SphereTest::ROBUST, &r, &s);
                            (hit, visibility_word(g, SphereTest::ROBUST, &hit, &s, &l))
                        });
                        assert!(
                            got.iter().all(|g| g == want),
                            "seed {seed}, {size} lanes: {got:?} against {want:?}"
                        );
                    }
                }
                rays = rays
                    .iter()
                    .zip(&expect)
                    .map(|(r, (h, _))| crate::reflect::reflect(r, h))
                    .collect();
            }
        }
        // The cases must hit spheres and find blockers, or they show nothing.
        assert!(
            hits > 100 && shadowed > 20,
            "{hits} hits, {shadowed} shadowed"
        );
    }

    /// Short lists are spread when the launch has room, long ones and empty ones not.
    #[test]
    fn short_lists_are_spread_where_they_fit() {
        let tile = 512 * 512;
        assert_eq!(group_size(tile, 0), 1);
        assert_eq!(group_size(tile, 1), GROUP);
        assert_eq!(group_size(tile, MAX_SPREAD_RAYS), GROUP);
        assert_eq!(group_size(tile, MAX_SPREAD_RAYS + 1), 1);
        assert_eq!(group_size(tile, tile), 1);
        assert_eq!(group_size(1024, 128), GROUP);
        assert_eq!(group_size(1024, 129), 1);
        assert_eq!(group_size(u32::MAX, u32::MAX), 1);
        for rays in 0..3000 {
            let g = group_size(8 * 1000, rays);
            assert_eq!(g == GROUP, rays != 0 && rays <= 1000, "{rays} rays: {g}");
        }
    }
}

//! The bvh layout's closest hit and shadow rays: the same sphere tests as the other
//! layouts ([`sphere_t_by`] and, for shadow rays, [`blocks_by`]: the robust roots, in the
//! launch's precision), over only the spheres whose boxes a ray enters. Iterative, with
//! a fixed stack of [`BVH_STACK`] entries (the host builds no deeper tree).
//!
//! Ties: the other layouts visit spheres in index order and keep the strictly closer, so
//! equal t goes to the lower index. Here leaves come in any order, so a hit replaces the
//! best when (t, original index) is lexicographically smaller, and a box is culled only
//! when it starts strictly beyond the best t. The result is the very sphere and t of the
//! naive loop, hence the same image bit for bit.
//!
//! Two walks of the same tree: the ordered one with a stack ([`closest_hit`],
//! [`visibility_word`]), and a stackless one ([`closest_hit_stackless`],
//! [`visibility_word_stackless`]) that follows each node's escape index (built on the
//! host with the nodes): where to go when a node's box is missed or its subtree is done.
//! It visits in depth-first order, never nearer child first, and keeps no per-thread
//! array (no local memory on the GPU). Ties need no order: the leaf fold is the
//! lexicographic minimum and a box is culled only when it starts strictly beyond the best
//! t, so the leaf holding the answer is always visited and both walks find the same
//! sphere and t.

use core::mem::MaybeUninit;

use crate::intersect::{blocks_by, hit_from_by, sphere_t_by, Nearest, SphereTest, NO_HIT_RECORD};
use crate::math::{fmax, fmin, Vec3};
use crate::shadows::{offset_origin, segment};
use crate::types::{BvhNode, BvhSphere, Hit, Light, Ray, Sphere, NO_HIT, OCCLUDERS_OWN};

/// The escape index of the root: the walk is over.
pub const BVH_END: u32 = u32::MAX;

/// Entries of the traversal stack; the host caps the tree's depth to fit it.
pub const BVH_STACK: usize = 32;

/// A fixed-size stack of (node, entry t), left uninitialised: on the GPU it lives in
/// local memory, and zeroing it would cost every ray 2 x 32 stores.
struct Stack {
    node: [MaybeUninit<u32>; BVH_STACK],
    t: [MaybeUninit<f32>; BVH_STACK],
    top: usize,
}

impl Stack {
    #[inline(always)]
    fn new() -> Self {
        Stack {
            node: [MaybeUninit::uninit(); BVH_STACK],
            t: [MaybeUninit::uninit(); BVH_STACK],
            top: 0,
        }
    }

    /// Pushes unless full (the host's depth cap keeps it from filling up).
    #[inline(always)]
    fn push(&mut self, node: usize, t: f32) {
        if self.top < BVH_STACK {
            self.node[self.top] = MaybeUninit::new(node as u32);
            self.t[self.top] = MaybeUninit::new(t);
            self.top += 1;
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<(usize, f32)> {
        if self.top == 0 {
            return None;
        }
        self.top -= 1;
        // SAFETY: every slot below the old top was written by `push`.
        unsafe {
            Some((
                self.node[self.top].assume_init() as usize,
                self.t[self.top].assume_init(),
            ))
        }
    }
}

/// The leaf-ordered sphere as the sphere test takes it (only centre and radius are read).
#[inline(always)]
fn geometry(s: &BvhSphere) -> Sphere {
    Sphere {
        center: s.center,
        radius: s.radius,
        ..Sphere::default()
    }
}

/// Where the ray (origin `o`, reciprocal direction `inv`) enters the node's box, clamped
/// to t >= 0, or +inf when it misses the box or the box lies behind it.
#[inline(always)]
pub fn box_entry(node: &BvhNode, o: Vec3, inv: Vec3) -> f32 {
    let tx0 = (node.min[0] - o.x) * inv.x;
    let tx1 = (node.max[0] - o.x) * inv.x;
    let ty0 = (node.min[1] - o.y) * inv.y;
    let ty1 = (node.max[1] - o.y) * inv.y;
    let tz0 = (node.min[2] - o.z) * inv.z;
    let tz1 = (node.max[2] - o.z) * inv.z;
    let near = fmax(
        fmax(fmin(tx0, tx1), fmin(ty0, ty1)),
        fmax(fmin(tz0, tz1), 0.0),
    );
    let far = fmin(fmin(fmax(tx0, tx1), fmax(ty0, ty1)), fmax(tz0, tz1));
    if near <= far {
        near
    } else {
        f32::INFINITY
    }
}

/// The bvh layout's sphere test: the robust roots in `precision`.
#[inline(always)]
fn robust_in(precision: u32) -> SphereTest {
    SphereTest {
        precision,
        ..SphereTest::ROBUST
    }
}

#[inline(always)]
fn reciprocal(d: Vec3) -> Vec3 {
    Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z)
}

/// Folds the spheres of a leaf into `best`, (t, original index) lexicographically.
#[inline(always)]
fn nearest_in_leaf(
    test: SphereTest,
    o: Vec3,
    d: Vec3,
    node: &BvhNode,
    spheres: &[BvhSphere],
    ids: &[u32],
    best: &mut Nearest,
) {
    let first = node.index as usize;
    let last = first + node.count as usize;
    for k in first..last {
        let (Some(s), Some(&id)) = (spheres.get(k), ids.get(k)) else {
            return;
        };
        let t = sphere_t_by(test, o, d, &geometry(s));
        // best.t is finite once best.sphere is set, so a miss (t = inf) never wins a tie.
        if t < best.t || (t == best.t && best.sphere != NO_HIT && id < best.sphere) {
            best.t = t;
            best.sphere = id;
        }
    }
}

/// The closest hit of `ray` (SPEC "Closest intersection") through the hierarchy; the hit
/// record reads the sphere from `all` by its original index, as the other layouts do.
/// `precision` is `Params::test_precision` (the roots are always the robust ones).
#[inline(always)]
pub fn closest_hit(
    precision: u32,
    ray: &Ray,
    nodes: &[BvhNode],
    spheres: &[BvhSphere],
    ids: &[u32],
    all: &[Sphere],
) -> Hit {
    if ray.alive == 0 {
        return NO_HIT_RECORD;
    }
    let test = robust_in(precision);
    let o = Vec3::from_array(ray.origin);
    let d = Vec3::from_array(ray.dir);
    let inv = reciprocal(d);
    let mut best = Nearest::NONE;
    let mut stack = Stack::new();
    let mut current = match nodes.first() {
        Some(root) if box_entry(root, o, inv) < f32::INFINITY => Some(0usize),
        _ => None,
    };
    while let Some(i) = current {
        current = None;
        let Some(node) = nodes.get(i) else { break };
        if node.count > 0 {
            nearest_in_leaf(test, o, d, node, spheres, ids, &mut best);
        } else {
            let (a, b) = (i + 1, node.index as usize);
            let (Some(na), Some(nb)) = (nodes.get(a), nodes.get(b)) else {
                break;
            };
            let (ta, tb) = (box_entry(na, o, inv), box_entry(nb, o, inv));
            let (near, t_near, far, t_far) = if tb < ta {
                (b, tb, a, ta)
            } else {
                (a, ta, b, tb)
            };
            // A missed box enters at +inf, which is no visit even before any hit.
            if t_far < f32::INFINITY && t_far <= best.t {
                stack.push(far, t_far);
            }
            if t_near < f32::INFINITY && t_near <= best.t {
                current = Some(near);
                continue;
            }
        }
        // Next: the nearest-pushed box that still starts no later than the best hit.
        while let Some((node, t)) = stack.pop() {
            if t <= best.t {
                current = Some(node);
                break;
            }
        }
    }
    match all.get(best.sphere as usize) {
        Some(s) => hit_from_by(test, ray, best, s),
        None => NO_HIT_RECORD,
    }
}

/// Whether any sphere blocks the segment from `o` to `target` (any hit: the first found
/// ends the walk). Direction and length as [`crate::shadows::occluded`] computes them.
#[inline(always)]
pub fn occluded(
    precision: u32,
    o: Vec3,
    target: Vec3,
    nodes: &[BvhNode],
    spheres: &[BvhSphere],
) -> bool {
    let test = robust_in(precision);
    let (d, dist) = segment(o, target);
    let inv = reciprocal(d);
    let mut stack = Stack::new();
    let mut current = match nodes.first() {
        Some(root) if box_entry(root, o, inv) <= dist => Some(0usize),
        _ => None,
    };
    while let Some(i) = current {
        let Some(node) = nodes.get(i) else { break };
        if node.count > 0 {
            let first = node.index as usize;
            let last = first + node.count as usize;
            for k in first..last {
                match spheres.get(k) {
                    Some(s) if blocks_by(test, o, d, &geometry(s), dist) => return true,
                    _ => {}
                }
            }
        } else {
            let (a, b) = (i + 1, node.index as usize);
            let (Some(na), Some(nb)) = (nodes.get(a), nodes.get(b)) else {
                break;
            };
            let hit_a = box_entry(na, o, inv) <= dist;
            if box_entry(nb, o, inv) <= dist {
                if hit_a {
                    stack.push(b, 0.0);
                    current = Some(a);
                } else {
                    current = Some(b);
                }
                continue;
            } else if hit_a {
                current = Some(a);
                continue;
            }
        }
        current = stack.pop().map(|(node, _)| node);
    }
    false
}

/// [`closest_hit`] by the stackless walk: `escape[i]` is the node after node `i`'s
/// subtree (the host's `escapes`), [`BVH_END`] past the root's.
#[inline(always)]
pub fn closest_hit_stackless(
    precision: u32,
    ray: &Ray,
    nodes: &[BvhNode],
    escape: &[u32],
    spheres: &[BvhSphere],
    ids: &[u32],
    all: &[Sphere],
) -> Hit {
    if ray.alive == 0 {
        return NO_HIT_RECORD;
    }
    let test = robust_in(precision);
    let o = Vec3::from_array(ray.origin);
    let d = Vec3::from_array(ray.dir);
    let inv = reciprocal(d);
    let mut best = Nearest::NONE;
    let mut i = 0usize;
    while let Some(node) = nodes.get(i) {
        let t = box_entry(node, o, inv);
        // A missed box enters at +inf, which is no visit even before any hit.
        if t < f32::INFINITY && t <= best.t {
            if node.count == 0 {
                i += 1;
                continue;
            }
            nearest_in_leaf(test, o, d, node, spheres, ids, &mut best);
        }
        i = match escape.get(i) {
            Some(&e) => e as usize,
            None => break,
        };
    }
    match all.get(best.sphere as usize) {
        Some(s) => hit_from_by(test, ray, best, s),
        None => NO_HIT_RECORD,
    }
}

/// [`occluded`] by the stackless walk (any hit needs no order).
#[inline(always)]
pub fn occluded_stackless(
    precision: u32,
    o: Vec3,
    target: Vec3,
    nodes: &[BvhNode],
    escape: &[u32],
    spheres: &[BvhSphere],
) -> bool {
    let test = robust_in(precision);
    let (d, dist) = segment(o, target);
    let inv = reciprocal(d);
    let mut i = 0usize;
    while let Some(node) = nodes.get(i) {
        if box_entry(node, o, inv) <= dist {
            if node.count == 0 {
                i += 1;
                continue;
            }
            let first = node.index as usize;
            let last = first + node.count as usize;
            for k in first..last {
                match spheres.get(k) {
                    Some(s) if blocks_by(test, o, d, &geometry(s), dist) => return true,
                    _ => {}
                }
            }
        }
        i = match escape.get(i) {
            Some(&e) => e as usize,
            None => break,
        };
    }
    false
}

/// Whether the hit's own sphere `own` (of the original list) blocks the segment from `o`
/// to `target`: the one test of a light the plan proved blocked by no other sphere
/// (`Light::occluders`), with the walk's direction, length and sphere test. The walk
/// would reach that sphere where it blocks (the padded boxes cull no sphere the test
/// reports), so the answer is the walk's.
#[inline(always)]
pub fn own_blocks(precision: u32, o: Vec3, target: Vec3, own: Option<&Sphere>) -> bool {
    let (d, dist) = segment(o, target);
    match own {
        Some(s) => blocks_by(robust_in(precision), o, d, s, dist),
        None => false,
    }
}

/// [`crate::shadows::visibility_word`] through the hierarchy; `all` is the original
/// sphere list, where a light proved blocked only by the hit's own sphere finds it.
#[inline(always)]
pub fn visibility_word(
    precision: u32,
    hit: &Hit,
    nodes: &[BvhNode],
    spheres: &[BvhSphere],
    all: &[Sphere],
    lights: &[Light],
) -> u32 {
    if hit.sphere == NO_HIT {
        return 0;
    }
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    let mut word = 0u32;
    for (k, light) in lights.iter().take(32).enumerate() {
        let target = Vec3::from_array(light.position);
        let blocked = match light.occluders == OCCLUDERS_OWN {
            true => own_blocks(precision, origin, target, all.get(hit.sphere as usize)),
            false => occluded(precision, origin, target, nodes, spheres),
        };
        if !blocked {
            word |= 1 << k;
        }
    }
    word
}

/// [`visibility_word`] by the stackless walk (`escape` as [`closest_hit_stackless`]'s).
/// Its loop, like the leaf loops of the two walks, is a copy: folding the shadow loops
/// into one function over a closure compiles every shadow kernel differently (other
/// register counts) from the PTX that was measured and checked on the GPU.
#[inline(always)]
pub fn visibility_word_stackless(
    precision: u32,
    hit: &Hit,
    nodes: &[BvhNode],
    escape: &[u32],
    spheres: &[BvhSphere],
    all: &[Sphere],
    lights: &[Light],
) -> u32 {
    if hit.sphere == NO_HIT {
        return 0;
    }
    let origin = offset_origin(Vec3::from_array(hit.point), Vec3::from_array(hit.normal));
    let mut word = 0u32;
    for (k, light) in lights.iter().take(32).enumerate() {
        let target = Vec3::from_array(light.position);
        let blocked = match light.occluders == OCCLUDERS_OWN {
            true => own_blocks(precision, origin, target, all.get(hit.sphere as usize)),
            false => occluded_stackless(precision, origin, target, nodes, escape, spheres),
        };
        if !blocked {
            word |= 1 << k;
        }
    }
    word
}

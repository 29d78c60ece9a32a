//! The tree of rays of a scene with transparent spheres (docs/spec.md "Transmission"):
//! Algorithm 3 with a queue of rays per depth instead of one ray per pixel.
//!
//! At each depth the chain's intersect, shadows and lighting run over the queue (one
//! entry per ray, the layer holding each ray's local colour); then [`split`] gives each
//! entry its [`Node`] (the weights of its local colour and of its reflected and
//! transmitted children, a child's weight 0 where it is not spawned), the queue's
//! children are counted per chunk of [`TREE_CHUNK`] entries, [`scan`] turns the counts
//! into each chunk's first child, and [`spawn`] writes the children in entry order (the
//! reflected child before the transmitted): the next depth's queue, in an order that
//! depends on nothing but the scene. The unwind runs from the deepest depth up:
//! [`unwind`] is the lerp of two children, value = w_l local + w_r reflected + w_t
//! transmitted, each entry reading its children's values at the depth below.

use crate::math::{sqrt, Vec3};
use crate::shadows::offset_origin;
use crate::types::{Hit, Node, Params, Ray, Sphere, Texel, NO_HIT, TREE_FIRST, TREE_LAST};

/// Queue entries per chunk of the count, scan and spawn: a chunk's children are written
/// by one thread, in entry order.
pub const TREE_CHUNK: u32 = 64;

/// Chunks of a queue of `entries` entries.
#[inline(always)]
pub const fn chunks(entries: u32) -> u32 {
    entries.div_ceil(TREE_CHUNK)
}

/// The Fresnel split at a transparent hit: (local, reflected, transmitted) weights and
/// the transmitted direction (None under total internal reflection).
#[inline(always)]
fn fresnel(s: &Sphere, d: Vec3, n: Vec3, inside: bool) -> ([f32; 3], Option<Vec3>) {
    let kt = s.transmission;
    let local = 1.0 - s.alpha - kt;
    let eta = if inside { s.ior } else { 1.0 / s.ior };
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return ([local, s.alpha + kt, 0.0], None);
    }
    let r0 = (s.ior - 1.0) / (s.ior + 1.0);
    let r0 = r0 * r0;
    let root = sqrt(k);
    // Schlick's cosine is the one on the less dense side.
    let c = if eta > 1.0 { root } else { cos_i };
    let m = 1.0 - c;
    let f = r0 + (1.0 - r0) * (m * m * m * m * m);
    let t = (d * eta + n * (eta * cos_i - root)).normalize();
    ([local, s.alpha + kt * f, kt * (1.0 - f)], Some(t))
}

/// Whether the ray leaves the sphere at this hit: the outward normal faces along it.
#[inline(always)]
fn leaving(s: &Sphere, ray: &Ray, hit: &Hit) -> bool {
    (Vec3::from_array(hit.point) - Vec3::from_array(s.center)).dot(Vec3::from_array(ray.dir)) > 0.0
}

/// The ray's path weight: 1 for the camera's rays, else what spawn gave it.
#[inline(always)]
fn path_weight(p: &Params, ray: &Ray) -> f32 {
    if p.tree_step & TREE_FIRST != 0 {
        1.0
    } else {
        ray.weight
    }
}

/// The weights at `ray`'s hit and the transmitted direction, before the cut-off: a miss
/// (or a dead ray) is its local colour alone, an opaque sphere the chain's (1 - alpha,
/// alpha), a transparent one the Fresnel split.
#[inline(always)]
fn weights(ray: &Ray, hit: &Hit, spheres: &[Sphere]) -> ([f32; 3], Option<Vec3>) {
    let s = match spheres.get(hit.sphere as usize) {
        Some(s) if hit.sphere != NO_HIT && ray.alive != 0 => s,
        _ => return ([1.0, 0.0, 0.0], None),
    };
    if s.transmission > 0.0 {
        let d = Vec3::from_array(ray.dir);
        fresnel(s, d, Vec3::from_array(hit.normal), leaving(s, ray, hit))
    } else {
        ([1.0 - s.alpha, s.alpha, 0.0], None)
    }
}

/// The node of `ray` at `hit`: its weights, a child's set to 0 at the deepest depth and
/// where the child's path weight is at most `p.tree_prune` (a weight of 0 is never
/// spawned). `child` is left 0 for [`spawn`] to set.
#[inline(always)]
pub fn split(p: &Params, ray: &Ray, hit: &Hit, spheres: &[Sphere]) -> Node {
    let ([local, mut r, mut t], _) = weights(ray, hit, spheres);
    let w = path_weight(p, ray);
    if p.tree_step & TREE_LAST != 0 || w * r <= p.tree_prune {
        r = 0.0;
    }
    if p.tree_step & TREE_LAST != 0 || w * t <= p.tree_prune {
        t = 0.0;
    }
    Node {
        weights: [local, r, t],
        child: 0,
    }
}

/// Children `node` spawns: 0, 1 or 2.
#[inline(always)]
pub fn children(node: &Node) -> u32 {
    (node.weights[1] > 0.0) as u32 + (node.weights[2] > 0.0) as u32
}

/// Exclusive prefix sum of the chunk counts `sums[..chunks]` in place, the total into
/// `sums[chunks]`: each chunk's first child.
#[inline(always)]
pub fn scan(sums: &mut [u32], chunks: usize) {
    let mut total = 0u32;
    for s in sums.iter_mut().take(chunks) {
        let c = *s;
        *s = total;
        total += c;
    }
    sums[chunks] = total;
}

/// The children of `ray` at `hit` whose weights `node` keeps: the reflected one first,
/// each from the offset origin on its side of the surface, with its path weight.
#[inline(always)]
pub fn spawn(
    p: &Params,
    ray: &Ray,
    hit: &Hit,
    spheres: &[Sphere],
    node: &Node,
) -> (Option<Ray>, Option<Ray>) {
    let w = path_weight(p, ray);
    let d = Vec3::from_array(ray.dir);
    let n = Vec3::from_array(hit.normal);
    let point = Vec3::from_array(hit.point);
    let child = |origin: Vec3, dir: Vec3, weight: f32| Ray {
        origin: origin.to_array(),
        alive: 1,
        dir: dir.to_array(),
        weight,
    };
    let reflected = (node.weights[1] > 0.0).then(|| {
        // Renormalised, as the chain's reflect.
        let r = (d - n * (2.0 * d.dot(n))).normalize();
        child(offset_origin(point, n), r, w * node.weights[1])
    });
    // Spawned wherever split counted it (a dead ray, which adds 0, were the direction
    // ever missing), so the queue holds exactly the children the scan counted.
    let transmitted = (node.weights[2] > 0.0).then(|| match weights(ray, hit, spheres).1 {
        Some(t) => child(offset_origin(point, -n), t, w * node.weights[2]),
        None => Ray {
            alive: 0,
            ..child(point, d, 0.0)
        },
    });
    (reflected, transmitted)
}

/// One step of the unwind: the entry's value from its local colour (the layer's rgb)
/// and its children's values (`reflected`, `transmitted`: zeros where not spawned).
#[inline(always)]
pub fn unwind(node: &Node, local: Texel, reflected: Texel, transmitted: Texel) -> Texel {
    let [wl, wr, wt] = node.weights;
    let mut out = [0.0; 4];
    for c in 0..3 {
        out[c] = wl * local[c] + wr * reflected[c] + wt * transmitted[c];
    }
    out[3] = 1.0;
    out
}

/// The queue indices at the depth below of `node`'s reflected and transmitted children.
#[inline(always)]
pub fn child_slots(node: &Node) -> (Option<u32>, Option<u32>) {
    let r = node.weights[1] > 0.0;
    let t = node.weights[2] > 0.0;
    (r.then_some(node.child), t.then_some(node.child + r as u32))
}

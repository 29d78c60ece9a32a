//! The hierarchy in the f64 reference: the same [`Bvh`] the bvh layout traverses
//! (host/src/bvh.rs), walked in f64 to leave out only spheres a ray cannot hit. Its boxes
//! are padded far beyond f64 rounding, so every sphere with a root is visited, and the
//! closest hit is the smallest (t, index) over them: the sphere and t of the plain loop
//! over all spheres (a test compares the two), so Algorithm 1's result is unchanged.

use glam::DVec3;
use strata_kernels::BvhNode;

use super::recursive::sphere_t;
use crate::bvh::Bvh;
use crate::scene::Sphere;

/// Entry t (>= 0) of the ray into the node's box, or None when it misses it.
fn entry(node: &BvhNode, o: DVec3, inv: DVec3) -> Option<f64> {
    let lo = DVec3::from_array(node.min.map(f64::from));
    let hi = DVec3::from_array(node.max.map(f64::from));
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    // NaN (0 * inf: an origin on a box face, parallel to it) counts as inside the slab.
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element();
    (near <= far || far.is_nan()).then_some(near)
}

/// Visits the leaves whose boxes the ray enters at t <= `limit()`, nearer child first;
/// `leaf` sees each leaf's (original) sphere indices and returns false to stop the walk.
fn walk(
    bvh: &Bvh,
    o: DVec3,
    d: DVec3,
    limit: &dyn Fn() -> f64,
    leaf: &mut dyn FnMut(&[u32]) -> bool,
) {
    let inv = DVec3::ONE / d;
    let Some(root) = bvh.nodes.first() else {
        return;
    };
    let mut stack: Vec<(usize, f64)> = Vec::with_capacity(64);
    if let Some(t) = entry(root, o, inv) {
        stack.push((0, t));
    }
    while let Some((i, t)) = stack.pop() {
        if t > limit() {
            continue;
        }
        let node = &bvh.nodes[i];
        if node.count > 0 {
            let first = node.index as usize;
            if !leaf(&bvh.ids[first..first + node.count as usize]) {
                return;
            }
            continue;
        }
        let (a, b) = (i + 1, node.index as usize);
        let ta = entry(&bvh.nodes[a], o, inv);
        let tb = entry(&bvh.nodes[b], o, inv);
        // Pushed far first, so the near child is popped next.
        let mut kids = [(a, ta), (b, tb)];
        if tb < ta && tb.is_some() || ta.is_none() {
            kids.swap(0, 1);
        }
        for (k, t) in kids.into_iter().rev() {
            if let Some(t) = t {
                stack.push((k, t));
            }
        }
    }
}

/// The closest hit (t, index) among `spheres` through `bvh`; ties to the lower index.
pub fn closest(o: DVec3, d: DVec3, bvh: &Bvh, spheres: &[Sphere]) -> Option<(f64, usize)> {
    let best = std::cell::Cell::new(None::<(f64, usize)>);
    let limit = || best.get().map_or(f64::INFINITY, |(t, _)| t);
    walk(bvh, o, d, &limit, &mut |ids| {
        for &id in ids {
            let i = id as usize;
            if let Some(t) = sphere_t(o, d, &spheres[i]) {
                if best
                    .get()
                    .is_none_or(|(bt, bi)| t < bt || (t == bt && i < bi))
                {
                    best.set(Some((t, i)));
                }
            }
        }
        true
    });
    best.get()
}

/// Whether no sphere is hit at 0 < t < `dist` along (o, d): any hit ends the walk.
pub fn clear(o: DVec3, d: DVec3, dist: f64, bvh: &Bvh, spheres: &[Sphere]) -> bool {
    let mut blocked = false;
    walk(bvh, o, d, &|| dist, &mut |ids| {
        blocked = ids
            .iter()
            .any(|&id| sphere_t(o, d, &spheres[id as usize]).is_some_and(|t| t < dist));
        !blocked
    });
    !blocked
}

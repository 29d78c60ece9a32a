//! The bounding volume hierarchy of the bvh layout: binned SAH, built in parallel with
//! rayon, stored as the flat depth-first arrays every backend traverses
//! ([`BvhNode`], [`BvhSphere`] and each slot's original sphere index).
//!
//! Boxes are padded by [`PAD`] times the scene's scale (the largest coordinate of any
//! sphere's bounds or the camera, which bounds every ray origin): the f32 sphere test of
//! a ray from up to that far away is off by a few ulps of the scale, so a sphere it
//! reports hit always lies inside its padded box and the traversal never culls a hit the
//! naive loop would find. The f64 reference walks the same boxes (conservative for it a
//! fortiori).

use std::time::{Duration, Instant};

use rayon::prelude::*;
use strata_kernels::bvh::{BVH_END, BVH_STACK};
use strata_kernels::{BvhNode, BvhSphere, Sphere};

/// Box padding relative to the scene's scale (about 80 ulps of f32).
pub const PAD: f32 = 1e-5;
/// Deepest level of a leaf: the traversal stack holds one entry per level.
pub const MAX_DEPTH: usize = BVH_STACK - 1;
/// Largest leaf the SAH may choose; a larger set is always split (unless the depth cap
/// or identical centroids leave no split).
const MAX_LEAF: usize = 8;
/// Cost of visiting a node relative to one sphere test.
const TRAVERSAL_COST: f32 = 2.0;
const BINS: usize = 16;
/// Below this many spheres a subtree is built on the current thread.
const PARALLEL_MIN: usize = 4096;
/// Below this many spheres a node's bounds and bins are computed on the current thread
/// (the subtrees already run in parallel by then).
const PARALLEL_BIN_MIN: usize = 1 << 16;

pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    /// Leaf order: the spheres of node n are `spheres[n.index..n.index + n.count]`.
    pub spheres: Vec<BvhSphere>,
    /// The original index (in the scene) of each leaf-ordered sphere.
    pub ids: Vec<u32>,
    /// Each node's escape index for the stackless walk ([`escapes`]); uploaded only where
    /// that walk runs, so not in [`Bvh::bytes`].
    pub escape: Vec<u32>,
    pub build_time: Duration,
    /// The padding added to every box (PAD times the scene's scale).
    pub pad: f32,
}

impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Bvh {{ {} nodes, {} spheres, depth {} }}",
            self.nodes.len(),
            self.spheres.len(),
            self.depth()
        )
    }
}

#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: [f32::INFINITY; 3],
        hi: [f32::NEG_INFINITY; 3],
    };
    fn grow(&mut self, o: &Aabb) {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(o.lo[k]);
            self.hi[k] = self.hi[k].max(o.hi[k]);
        }
    }
    fn grow_point(&mut self, p: [f32; 3]) {
        self.grow(&Aabb { lo: p, hi: p });
    }
    fn half_area(&self) -> f32 {
        let e = [
            self.hi[0] - self.lo[0],
            self.hi[1] - self.lo[1],
            self.hi[2] - self.lo[2],
        ];
        if e[0] < 0.0 {
            0.0
        } else {
            e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
        }
    }
}

#[derive(Clone, Copy)]
struct Item {
    bounds: Aabb,
    centroid: [f32; 3],
    id: u32,
}

enum Build {
    Leaf {
        bounds: Aabb,
        first: usize,
        count: usize,
    },
    Inner {
        bounds: Aabb,
        children: Box<(Build, Build)>,
    },
}

/// Bounds and centroid bounds of `items`, on all cores when there are many.
fn bounds_of(items: &[Item]) -> (Aabb, Aabb) {
    let fold = |(mut b, mut c): (Aabb, Aabb), it: &Item| {
        b.grow(&it.bounds);
        c.grow_point(it.centroid);
        (b, c)
    };
    let merge = |(mut b, mut c): (Aabb, Aabb), (b2, c2): (Aabb, Aabb)| {
        b.grow(&b2);
        c.grow(&c2);
        (b, c)
    };
    if items.len() >= PARALLEL_BIN_MIN {
        items
            .par_chunks(PARALLEL_MIN)
            .map(|ch| ch.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold))
            .reduce(|| (Aabb::EMPTY, Aabb::EMPTY), merge)
    } else {
        items.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold)
    }
}

fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    (((c - lo) * scale) as usize).min(BINS - 1)
}

/// Per-bin boxes and counts of one axis.
type Bins = ([Aabb; BINS], [usize; BINS]);

fn bin_items(items: &[Item], axis: usize, lo: f32, scale: f32) -> Bins {
    let mut boxes = [Aabb::EMPTY; BINS];
    let mut counts = [0usize; BINS];
    for it in items {
        let b = bin_of(it.centroid[axis], lo, scale);
        boxes[b].grow(&it.bounds);
        counts[b] += 1;
    }
    (boxes, counts)
}

/// [`bin_items`], on all cores when there are many.
fn bins(items: &[Item], axis: usize, lo: f32, scale: f32) -> Bins {
    if items.len() < PARALLEL_BIN_MIN {
        return bin_items(items, axis, lo, scale);
    }
    items
        .par_chunks(PARALLEL_MIN)
        .map(|ch| bin_items(ch, axis, lo, scale))
        .reduce(
            || ([Aabb::EMPTY; BINS], [0; BINS]),
            |(mut b, mut c), (b2, c2)| {
                for i in 0..BINS {
                    b[i].grow(&b2[i]);
                    c[i] += c2[i];
                }
                (b, c)
            },
        )
}

/// The best SAH split: (axis, bin boundary, cost), or None when every centroid is equal.
fn best_split(items: &[Item], cent: &Aabb) -> Option<(usize, usize, f32)> {
    let mut best: Option<(usize, usize, f32)> = None;
    for axis in 0..3 {
        let extent = cent.hi[axis] - cent.lo[axis];
        if extent <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / extent;
        let (boxes, counts) = bins(items, axis, cent.lo[axis], scale);
        // Sweep from the right, then from the left: cost of splitting before bin i.
        let mut right_area = [0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for i in (1..BINS).rev() {
            acc.grow(&boxes[i]);
            n += counts[i];
            right_area[i] = acc.half_area();
            right_count[i] = n;
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for i in 1..BINS {
            acc.grow(&boxes[i - 1]);
            n += counts[i - 1];
            if n == 0 || right_count[i] == 0 {
                continue;
            }
            let cost = acc.half_area() * n as f32 + right_area[i] * right_count[i] as f32;
            if best.is_none_or(|(_, _, c)| cost < c) {
                best = Some((axis, i, cost));
            }
        }
    }
    best
}

/// In-place partition: items for which `left` holds first; returns their count.
fn partition(items: &mut [Item], left: impl Fn(&Item) -> bool) -> usize {
    let mut i = 0;
    for j in 0..items.len() {
        if left(&items[j]) {
            items.swap(i, j);
            i += 1;
        }
    }
    i
}

fn build(items: &mut [Item], first: usize, depth: usize) -> Build {
    let (bounds, cent) = bounds_of(items);
    let n = items.len();
    let leaf = Build::Leaf {
        bounds,
        first,
        count: n,
    };
    if n <= 1 || depth >= MAX_DEPTH {
        return leaf;
    }
    let mid = match best_split(items, &cent) {
        Some((axis, bin, cost)) => {
            let sah = TRAVERSAL_COST + cost / bounds.half_area().max(f32::MIN_POSITIVE);
            if n <= MAX_LEAF && sah >= n as f32 {
                return leaf;
            }
            let scale = BINS as f32 / (cent.hi[axis] - cent.lo[axis]);
            let lo = cent.lo[axis];
            partition(items, |it| bin_of(it.centroid[axis], lo, scale) < bin)
        }
        // Identical centroids (concentric spheres): halves in index order.
        None if n > MAX_LEAF => n / 2,
        None => return leaf,
    };
    let (l, r) = items.split_at_mut(mid);
    let children = if n >= PARALLEL_MIN {
        rayon::join(
            || build(l, first, depth + 1),
            || build(r, first + mid, depth + 1),
        )
    } else {
        (build(l, first, depth + 1), build(r, first + mid, depth + 1))
    };
    Build::Inner {
        bounds,
        children: Box::new(children),
    }
}

fn flatten(b: &Build, out: &mut Vec<BvhNode>) {
    let at = out.len();
    let node = |a: &Aabb, index: usize, count: usize| BvhNode {
        min: a.lo,
        index: index as u32,
        max: a.hi,
        count: count as u32,
    };
    match b {
        Build::Leaf {
            bounds,
            first,
            count,
        } => out.push(node(bounds, *first, *count)),
        Build::Inner { bounds, children } => {
            out.push(node(bounds, 0, 0));
            flatten(&children.0, out);
            out[at].index = out.len() as u32;
            flatten(&children.1, out);
        }
    }
}

/// The escape index of every node of a depth-first tree: the node to visit when its box
/// is missed or its subtree is done. A first child escapes to its sibling, a second child
/// to its parent's escape, the root to [`BVH_END`]. Parents precede their children, so
/// one pass in index order sets each node's after its parent's.
pub fn escapes(nodes: &[BvhNode]) -> Vec<u32> {
    let mut escape = vec![BVH_END; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        if n.count == 0 {
            escape[i + 1] = n.index;
            escape[n.index as usize] = escape[i];
        }
    }
    escape
}

impl Bvh {
    /// The hierarchy over `spheres`, for rays from `eye` or from the spheres' surfaces.
    pub fn build(spheres: &[Sphere], eye: [f32; 3]) -> Bvh {
        let start = Instant::now();
        let mut scale = eye.iter().fold(1f32, |m, x| m.max(x.abs()));
        for s in spheres {
            for k in 0..3 {
                scale = scale.max(s.center[k].abs() + s.radius);
            }
        }
        let pad = PAD * scale;
        let mut items: Vec<Item> = spheres
            .par_iter()
            .enumerate()
            .map(|(i, s)| {
                let r = s.radius + pad;
                let c = s.center;
                Item {
                    bounds: Aabb {
                        lo: [c[0] - r, c[1] - r, c[2] - r],
                        hi: [c[0] + r, c[1] + r, c[2] + r],
                    },
                    centroid: c,
                    id: i as u32,
                }
            })
            .collect();
        let mut nodes = Vec::new();
        if !items.is_empty() {
            let tree = build(&mut items, 0, 0);
            nodes.reserve(2 * items.len() / 2 + 1);
            flatten(&tree, &mut nodes);
        }
        let ids: Vec<u32> = items.iter().map(|it| it.id).collect();
        let leaf_spheres = ids
            .par_iter()
            .map(|&i| {
                let s = &spheres[i as usize];
                BvhSphere {
                    center: s.center,
                    radius: s.radius,
                }
            })
            .collect();
        let escape = escapes(&nodes);
        Bvh {
            nodes,
            escape,
            spheres: leaf_spheres,
            ids,
            build_time: start.elapsed(),
            pad,
        }
    }

    /// Bytes of the three arrays the traversal reads.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.nodes.as_slice())
            + std::mem::size_of_val(self.spheres.as_slice())
            + std::mem::size_of_val(self.ids.as_slice())
    }

    pub fn leaves(&self) -> usize {
        self.nodes.iter().filter(|n| n.count > 0).count()
    }

    /// Levels below the root of the deepest leaf.
    pub fn depth(&self) -> usize {
        fn walk(nodes: &[BvhNode], i: usize) -> usize {
            let n = &nodes[i];
            if n.count > 0 {
                0
            } else {
                1 + walk(nodes, i + 1).max(walk(nodes, n.index as usize))
            }
        }
        if self.nodes.is_empty() {
            0
        } else {
            walk(&self.nodes, 0)
        }
    }
}

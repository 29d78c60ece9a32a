//! The `extern "ptx-kernel"` entry points of the CUDA backend (host/src/backend/cuda/).
//!
//! Each entry does the bounds check and index math of one launch and then calls the same
//! stage function the layered CPU backend calls, so the GPU and the CPU run one body of
//! code. The host looks every kernel up by the names below at start (kernels.rs there).
//!
//! # Thread Mapping
//!
//! All kernels: a 1-D grid of 1-D blocks, one thread per pixel of the current tile:
//! `i = blockIdx.x * blockDim.x + threadIdx.x` is the tile pixel (row-major over the
//! tile), and threads with `i >= params.tile_pixels()` do no work of their own. The
//! per-pixel buffers (rays, hits, masks, layers) are indexed by `i`; shadow masks hold
//! `params.mask_words` words per pixel.
//!
//! # Safety
//!
//! Every kernel is `unsafe` to launch. The host must pass: `params` pointing at one
//! [`Params`] in device memory; per-pixel buffers of at least `params.tile_pixels()`
//! elements (masks: `tile_pixels * mask_words` words); `spheres` of `params.num_spheres`
//! and `lights` of `params.num_lights` elements. Buffers written by a kernel must not
//! alias buffers it reads (the image and layer of `lerp` are distinct). The incremental
//! and hybrid intersect and shadows kernels need `params.shared_spheres >= 1` (incremental) and
//! `params.shared_spheres * size_of::<Sphere>()` bytes of dynamic shared memory.
//!
//! # Work lists (`--compact on`)
//!
//! The `*_listed` kernels are the stages above over a work list (stages/compact.rs):
//! `list` points at its count, then its entries. Thread `j` of the same full-tile grid
//! takes entry `j` as its tile pixel `i`; threads past the count take `u32::MAX`, which
//! the usual `i >= tile_pixels` check leaves out, and a block wholly past the count
//! returns at once. The host passes lists of `tile_pixels + 1` words whose entries are
//! distinct tile pixels (written by `compact_all` / `compact_listed`).

use core::arch::nvptx::{_block_dim_x, _block_idx_x, _thread_idx_x};

use crate::intersect::SphereTest;
use crate::types::{BvhNode, BvhSphere, Hit, Light, Node, Params, Ray, Sphere, Texel};

/// The sphere test of this launch (the root formulation and the arithmetic). The default
/// module is built for the robust roots in f32 alone, so that its kernels carry none of the
/// registers of the textbook and f64 forms, which they never run; the module built with the
/// `any-sphere-test` feature reads the test from `Params` (`--intersect textbook`,
/// `--precision f64`) and is loaded only for a scene that asks for one of those.
#[inline(always)]
fn sphere_test(p: &Params) -> SphereTest {
    if cfg!(feature = "any-sphere-test") {
        SphereTest::of(p)
    } else {
        SphereTest::ROBUST
    }
}

/// The tile pixel of this thread.
#[inline(always)]
unsafe fn pixel_index() -> u32 {
    _block_idx_x() * _block_dim_x() + _thread_idx_x()
}

/// A dead ray: what out-of-range threads of the shared-memory layouts carry through the
/// batch loop (they load spheres and meet the barriers, but test nothing).
const DEAD_RAY: Ray = Ray {
    origin: [0.0; 3],
    alive: 0,
    dir: [0.0; 3],
    weight: 0.0,
};

/// Declares a PTX entry and, where the stage has one, its work-list twin, from the body
/// `$at(p, i, buffers...)` that does the work of tile pixel `i`:
///
/// - `name = at(buffers)`: `name(params, buffers)` runs `at` for this thread's pixel.
/// - `name, listed = at(buffers)`: also `listed(params, list, buffers)`, which runs `at`
///   for this thread's list entry (`u32::MAX` past the count); `if block_past` first
///   returns from a block wholly past the count (uniformly, before any barrier).
/// - `name, listed = at / listed_at(buffers)`: the twin runs `listed_at(p, list, buffers)`
///   (a body that reads the list itself).
/// - `name, listed = |p, i| { body } (buffers)`: both run `body` with `p` and `i` bound
///   (a body that regroups the buffers before the call, as the stackless walk's tree).
///
/// `at::<SPEC>` monomorphises a generic body (an `extern "ptx-kernel"` function cannot be
/// generic): one entry per specialisation, which the host picks by its plan
/// (host/src/plan.rs, the registry's `Kernel::specular`). Each entry's parameters are
/// `params`, the work list for a twin, then the buffers in the order given here, the
/// order of the registry's `KERNELS` row.
mod bodies;
use bodies::*;

macro_rules! kernel {
    ($(#[$doc:meta])* $name:ident = $at:ident $(::<$spec:literal>)? ($($arg:ident: $ty:ty),* $(,)?)) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// See the module docs.
        #[no_mangle]
        pub unsafe extern "ptx-kernel" fn $name(params: *const Params, $($arg: $ty),*) {
            $at $(::<$spec>)? (&*params, pixel_index(), $($arg),*)
        }
    };
    ($(#[$doc:meta])* $name:ident, $listed:ident $(if $guard:ident)? = $at:ident $(::<$spec:literal>)? ($($arg:ident: $ty:ty),* $(,)?)) => {
        kernel!($(#[$doc])* $name = $at $(::<$spec>)? ($($arg: $ty),*));
        #[doc = concat!("[`", stringify!($name), "`] over a work list: one thread per list entry.")]
        ///
        /// # Safety
        /// See the module docs.
        #[no_mangle]
        pub unsafe extern "ptx-kernel" fn $listed(params: *const Params, list: *const u32, $($arg: $ty),*) {
            $(if $guard(list) {
                return;
            })?
            $at $(::<$spec>)? (&*params, listed_pixel(list), $($arg),*)
        }
    };
    ($(#[$doc:meta])* $name:ident, $listed:ident = |$p:ident, $i:ident| { $($body:tt)* } ($($arg:ident: $ty:ty),* $(,)?)) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// See the module docs.
        #[no_mangle]
        pub unsafe extern "ptx-kernel" fn $name(params: *const Params, $($arg: $ty),*) {
            let ($p, $i) = (&*params, pixel_index());
            $($body)*
        }
        #[doc = concat!("[`", stringify!($name), "`] over a work list: one thread per list entry.")]
        ///
        /// # Safety
        /// See the module docs.
        #[no_mangle]
        pub unsafe extern "ptx-kernel" fn $listed(params: *const Params, list: *const u32, $($arg: $ty),*) {
            let ($p, $i) = (&*params, listed_pixel(list));
            $($body)*
        }
    };
    ($(#[$doc:meta])* $name:ident, $listed:ident = $at:ident / $listed_at:ident $(::<$spec:literal>)? ($($arg:ident: $ty:ty),* $(,)?)) => {
        kernel!($(#[$doc])* $name = $at $(::<$spec>)? ($($arg: $ty),*));
        #[doc = concat!("[`", stringify!($name), "`] over a work list.")]
        ///
        /// # Safety
        /// See the module docs.
        #[no_mangle]
        pub unsafe extern "ptx-kernel" fn $listed(params: *const Params, list: *const u32, $($arg: $ty),*) {
            $listed_at $(::<$spec>)? (&*params, list, $($arg),*)
        }
    };
}

// ---- The entries: one row per kernel and its work-list twin -------------------------

kernel!(
    /// Primary rays: `rays[i]` = the camera ray of tile pixel `i`.
    camera = camera_at(rays: *mut Ray)
);
kernel!(
    /// Closest hit with every sphere read from global memory (the paper's naive layout).
    /// Each thread walks the whole sphere list.
    intersect_naive, intersect_naive_listed =
        intersect_naive_at(rays: *const Ray, spheres: *const Sphere, hits: *mut Hit)
);
kernel!(
    /// Closest hit with the spheres staged through shared memory in batches of
    /// `params.shared_spheres` (the paper's incremental layout): any sphere count, bounded
    /// shared memory. Needs `shared_spheres >= 1` and `shared_spheres * 48` bytes of
    /// dynamic shared memory. Every thread of the block, in range or not, takes part in
    /// each batch's load and both barriers (a thread that skipped a barrier would hang or
    /// corrupt the block); only threads with a live ray in range test the batch.
    intersect_incremental, intersect_incremental_listed if block_past =
        intersect_incremental_at(rays: *const Ray, spheres: *const Sphere, hits: *mut Hit)
);
kernel!(
    /// Closest hit with the first `min(params.shared_spheres, num_spheres)` spheres held in
    /// shared memory (that many times 48 bytes of dynamic shared memory) and the rest read
    /// from global memory (the paper's hybrid layout). All threads of the block load the
    /// prefix and meet the barrier, then live in-range threads test the prefix (shared)
    /// and the rest (global), in index order so ties still go to the lower index.
    intersect_hybrid, intersect_hybrid_listed if block_past =
        intersect_hybrid_at(rays: *const Ray, spheres: *const Sphere, hits: *mut Hit)
);
kernel!(
    /// Closest hit through the bounding volume hierarchy (the bvh layout): `nodes` (of
    /// `*node_count` entries), `leaf_spheres` and `ids` (of `params.num_spheres` entries,
    /// in leaf order) are built on the host (host/src/bvh.rs); `spheres` is the scene's
    /// list, read for the hit record by original index. Each thread walks the tree with
    /// its own fixed-size stack (`bvh::BVH_STACK` entries, in local memory).
    intersect_bvh, intersect_bvh_listed = intersect_bvh_at(
        rays: *const Ray,
        nodes: *const BvhNode,
        node_count: *const u32,
        leaf_spheres: *const BvhSphere,
        ids: *const u32,
        spheres: *const Sphere,
        hits: *mut Hit,
    )
);
kernel!(
    /// [`intersect_bvh`] by the stackless walk: `escape` (`*node_count` entries, built on
    /// the host with the nodes) is each node's escape index (`bvh::closest_hit_stackless`).
    /// No per-thread stack (no local memory).
    intersect_bvh_stackless, intersect_bvh_stackless_listed = |p, i| {
        let tree = (nodes, node_count, escape, leaf_spheres);
        intersect_stackless_at(p, i, rays, tree, ids, spheres, hits)
    } (
        rays: *const Ray,
        nodes: *const BvhNode,
        node_count: *const u32,
        escape: *const u32,
        leaf_spheres: *const BvhSphere,
        ids: *const u32,
        spheres: *const Sphere,
        hits: *mut Hit,
    )
);
kernel!(
    /// Shadow masks: bit k of word w of pixel i is set when light 32 w + k is visible,
    /// every sphere read from global memory (the paper's naive layout). Writes
    /// `mask[i * mask_words .. (i + 1) * mask_words]`.
    shadows_naive, shadows_naive_listed = shadows_naive_at(
        hits: *const Hit,
        spheres: *const Sphere,
        lights: *const Light,
        mask: *mut u32,
    )
);
kernel!(
    /// Shadow masks with the spheres staged through shared memory in batches of
    /// `params.shared_spheres` (the paper's incremental layout, as
    /// [`intersect_incremental`], whose barrier rules it follows). The pixel's mask words
    /// in global memory carry each light's answer from batch to batch: first the tests
    /// before any list ([`shadows::first_word_by`]), then each batch clears the bits of
    /// the lights it blocks; the any-hit answer is the full scan's.
    shadows_incremental, shadows_incremental_listed if block_past = shadows_incremental_at(
        hits: *const Hit,
        spheres: *const Sphere,
        lights: *const Light,
        mask: *mut u32,
    )
);
kernel!(
    /// Shadow masks with the first `min(params.shared_spheres, num_spheres)` spheres held
    /// in shared memory and the rest read from global memory (the paper's hybrid layout,
    /// as [`intersect_hybrid`]); the any-hit answer over both parts is the full scan's.
    shadows_hybrid, shadows_hybrid_listed if block_past = shadows_hybrid_at(
        hits: *const Hit,
        spheres: *const Sphere,
        lights: *const Light,
        mask: *mut u32,
    )
);
kernel!(
    /// Shadow masks through the hierarchy (any hit ends a shadow ray's walk), the buffers
    /// as [`intersect_bvh`]'s.
    shadows_bvh, shadows_bvh_listed = shadows_bvh_at(
        hits: *const Hit,
        nodes: *const BvhNode,
        node_count: *const u32,
        leaf_spheres: *const BvhSphere,
        lights: *const Light,
        spheres: *const Sphere,
        mask: *mut u32,
    )
);
kernel!(
    /// [`shadows_bvh`] by the stackless walk (`escape` as [`intersect_bvh_stackless`]'s).
    shadows_bvh_stackless, shadows_bvh_stackless_listed = |p, i| {
        let tree = (nodes, node_count, escape, leaf_spheres);
        shadows_stackless_at(p, i, hits, tree, lights, spheres, mask)
    } (
        hits: *const Hit,
        nodes: *const BvhNode,
        node_count: *const u32,
        escape: *const u32,
        leaf_spheres: *const BvhSphere,
        lights: *const Light,
        spheres: *const Sphere,
        mask: *mut u32,
    )
);
kernel!(
    /// calculateLighting with the highlight term (any scene): this bounce's layer texel.
    lighting, lighting_listed = lighting_at::<true>(
        rays: *const Ray,
        hits: *const Hit,
        spheres: *const Sphere,
        lights: *const Light,
        mask: *const u32,
        layer: *mut Texel,
    )
);
kernel!(
    /// [`lighting`] without the highlight term (no sphere with specular > 0).
    lighting_nospec, lighting_listed_nospec = lighting_at::<false>(
        rays: *const Ray,
        hits: *const Hit,
        spheres: *const Sphere,
        lights: *const Light,
        mask: *const u32,
        layer: *mut Texel,
    )
);
kernel!(
    /// The next bounce's rays, in place: the mirror ray, or a dead ray after a miss or a
    /// matte sphere (alpha 0: the unwind weighs every later layer by 0). Each thread reads
    /// and writes only its own ray.
    reflect, reflect_listed =
        reflect_at(rays: *mut Ray, hits: *const Hit, spheres: *const Sphere)
);
kernel!(
    /// One step of the unwind: `image[i] = lerp(image[i], layer[i])`; `image` and `layer`
    /// are distinct buffers. Over a work list it touches only the texels its bounce wrote.
    lerp, lerp_listed = lerp_at(image: *mut Texel, layer: *const Texel)
);
kernel!(
    /// One bounce of forward accumulation: `image[i]` = `layer[i]` composited under it.
    accumulate = accumulate_at(image: *mut Texel, layer: *const Texel)
);
kernel!(
    /// The unwound image as packed 8-bit rgb words, for a read-back of 3 bytes a pixel:
    /// one thread per output word (launched over the tile's pixels; the last quarter idle).
    quantize = quantize_at(image: *const Texel, rgb8: *mut u32)
);
kernel!(
    /// The 8-bit image's exposure and encoding, in place (stages/encode.rs), before
    /// quantize; launched only where it changes a texel.
    encode = encode_at(image: *mut Texel)
);
kernel!(
    /// The tree's split, one thread per chunk of `tree::TREE_CHUNK` queue entries (the
    /// tile's entries): `tree[i]` = entry i's node, `sums[j]` = chunk j's children.
    tree_split = tree_split_at(
        rays: *const Ray,
        hits: *const Hit,
        spheres: *const Sphere,
        tree: *mut Node,
        sums: *mut u32,
    )
);
kernel!(
    /// The tree's scan, one thread: `sums` (`chunks + 1` words) into each chunk's first
    /// child, the total last.
    tree_scan = tree_scan_at(sums: *mut u32)
);
kernel!(
    /// The tree's spawn, one thread per chunk: entry i's children into `spawned` from its
    /// chunk's first child on, in entry order, and `tree[i].child` their first index.
    tree_spawn = tree_spawn_at(
        rays: *const Ray,
        hits: *const Hit,
        spheres: *const Sphere,
        tree: *mut Node,
        sums: *const u32,
        spawned: *mut Ray,
    )
);
kernel!(
    /// The tree's unwind of one depth, in place: `layer[i]` = entry i's value from its
    /// local colour and its children's values in `deeper` (the depth below).
    tree_unwind = tree_unwind_at(tree: *const Node, layer: *mut Texel, deeper: *const Texel)
);
kernel!(
    /// One bounce of the fused pipeline with the highlight term: closest hit, shadow rays,
    /// the layer texel and the next ray, with the spheres read from global memory and
    /// culled per warp (stages/packet.rs). Over a work list, one lane a ray culled per
    /// warp, or for a short list each ray spread over a group of lanes (stages/spread.rs).
    bounce_fused, bounce_fused_listed = bounce_fused_packet_at / bounce_fused_listed_at::<true>(
        rays: *mut Ray,
        spheres: *const Sphere,
        lights: *const Light,
        layer: *mut Texel,
    )
);
kernel!(
    /// [`bounce_fused`] without the highlight term (no sphere with specular > 0).
    bounce_fused_nospec, bounce_fused_listed_nospec =
        bounce_fused_packet_at / bounce_fused_listed_at::<false>(
            rays: *mut Ray,
            spheres: *const Sphere,
            lights: *const Light,
            layer: *mut Texel,
        )
);
kernel!(
    /// The whole frame of a pixel in one launch (`--pipeline mega`): the camera ray, then
    /// `*bounces` fused bounces composited forward into `image`, spheres read from global
    /// memory. No rays, hits, masks or layers in memory; a thread's loop ends when its ray
    /// dies.
    mega = mega_at(
        bounces: *const u32,
        spheres: *const Sphere,
        lights: *const Light,
        image: *mut Texel,
    )
);
kernel!(
    /// `--compact on`: list `next` (count zeroed by the host; `tile_pixels + 1` words) gets
    /// every pixel of the active work whose ray lives after reflect: over every tile pixel
    /// in packet order (`packet::packet_pixel`, so that the list's runs of 32 entries hold
    /// neighbouring pixels, as the fused bounce's packets over every pixel do), or the
    /// entries of `list` (distinct from `next`). Needs `(blockDim.x + 1) * 4` bytes of
    /// dynamic shared memory; every thread of a block meets its barriers.
    compact_all, compact_listed = compact_all_at / compact_listed_at(rays: *const Ray, next: *mut u32)
);

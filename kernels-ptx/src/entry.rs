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

use core::arch::nvptx::{_block_dim_x, _block_idx_x, _syncthreads, _thread_idx_x};
use core::intrinsics::gpu::gpu_launch_sized_workgroup_mem;
use core::slice;

use crate::intersect::{finish, nearest_in_by, Nearest, SphereTest, NO_HIT_RECORD};
use crate::types::{BvhNode, BvhSphere, Hit, Light, Params, Ray, Sphere, Texel};
use crate::{
    accumulate, bvh, camera, compact, fused, intersect, lerp, lighting, mega, packet, quantize,
    reflect, shadows, spread,
};
use packet::Warp;
use spread::{Group, WarpGroup};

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
    _pad: 0,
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

// ---- The bodies: the work of tile pixel `i` -------------------------------------------
//
// A work-list twin passes `u32::MAX` past the list's count: no work, though the
// shared-memory layouts still meet their barriers and the fused bounce its warp's
// collective calls.

#[inline(always)]
unsafe fn camera_at(p: &Params, i: u32, rays: *mut Ray) {
    if i >= p.tile_pixels() {
        return;
    }
    let (px, py) = camera::tile_pixel(p, i);
    *rays.add(i as usize) = camera::primary_ray(p, px, py);
}

#[inline(always)]
unsafe fn intersect_naive_at(
    p: &Params,
    i: u32,
    rays: *const Ray,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    *hits.add(i as usize) =
        intersect::closest_hit_by(sphere_test(p), &*rays.add(i as usize), spheres);
}

/// The block's threads copy `count` spheres from `src` into shared memory `dst`, strided
/// by the block size. Callers put a barrier after it.
#[inline(always)]
unsafe fn load_block(dst: *mut Sphere, src: *const Sphere, count: u32) {
    let mut j = _thread_idx_x();
    let stride = _block_dim_x();
    while j < count {
        *dst.add(j as usize) = *src.add(j as usize);
        j += stride;
    }
}

/// This thread's ray, or a dead one past the end of the tile.
#[inline(always)]
unsafe fn ray_or_dead(p: &Params, rays: *const Ray, i: u32) -> Ray {
    if i < p.tile_pixels() {
        *rays.add(i as usize)
    } else {
        DEAD_RAY
    }
}

#[inline(always)]
unsafe fn intersect_incremental_at(
    p: &Params,
    i: u32,
    rays: *const Ray,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    let shared = gpu_launch_sized_workgroup_mem::<Sphere>();
    let ray = ray_or_dead(p, rays, i);
    let n = p.num_spheres;
    let batch = p.shared_spheres;
    let mut best = Nearest::NONE;
    let mut base = 0u32;
    while base < n {
        let count = if n - base < batch { n - base } else { batch };
        load_block(shared, spheres.add(base as usize), count);
        _syncthreads();
        if ray.alive != 0 {
            nearest_in_by(
                sphere_test(p),
                &ray,
                slice::from_raw_parts(shared, count as usize),
                base,
                &mut best,
            );
        }
        // The next batch overwrites shared memory: wait until every thread is done here.
        _syncthreads();
        base += count;
    }
    if i < p.tile_pixels() {
        let all = slice::from_raw_parts(spheres, n as usize);
        *hits.add(i as usize) = if ray.alive != 0 {
            finish(sphere_test(p), &ray, best, all)
        } else {
            NO_HIT_RECORD
        };
    }
}

#[inline(always)]
unsafe fn intersect_hybrid_at(
    p: &Params,
    i: u32,
    rays: *const Ray,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    let shared = gpu_launch_sized_workgroup_mem::<Sphere>();
    let n = p.num_spheres;
    let prefix = if p.shared_spheres < n {
        p.shared_spheres
    } else {
        n
    };
    load_block(shared, spheres, prefix);
    _syncthreads();
    if i >= p.tile_pixels() {
        return;
    }
    let ray = *rays.add(i as usize);
    let all = slice::from_raw_parts(spheres, n as usize);
    *hits.add(i as usize) = if ray.alive != 0 {
        let mut best = Nearest::NONE;
        nearest_in_by(
            sphere_test(p),
            &ray,
            slice::from_raw_parts(shared, prefix as usize),
            0,
            &mut best,
        );
        nearest_in_by(
            sphere_test(p),
            &ray,
            &all[prefix as usize..],
            prefix,
            &mut best,
        );
        finish(sphere_test(p), &ray, best, all)
    } else {
        NO_HIT_RECORD
    };
}

#[inline(always)]
unsafe fn shadows_naive_at(
    p: &Params,
    i: u32,
    hits: *const Hit,
    spheres: *const Sphere,
    lights: *const Light,
    mask: *mut u32,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let hit = &*hits.add(i as usize);
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let words = p.mask_words as usize;
    let out = mask.add(i as usize * words);
    for (w, chunk) in lights.chunks(32).enumerate().take(words) {
        *out.add(w) = shadows::visibility_word_by(sphere_test(p), hit, spheres, chunk);
    }
}

/// This thread's hit, or None past the end of the tile.
#[inline(always)]
unsafe fn hit_in_tile<'a>(p: &Params, hits: *const Hit, i: u32) -> Option<&'a Hit> {
    match i < p.tile_pixels() {
        true => Some(&*hits.add(i as usize)),
        false => None,
    }
}

#[inline(always)]
unsafe fn shadows_incremental_at(
    p: &Params,
    i: u32,
    hits: *const Hit,
    spheres: *const Sphere,
    lights: *const Light,
    mask: *mut u32,
) {
    let shared = gpu_launch_sized_workgroup_mem::<Sphere>();
    let hit = hit_in_tile(p, hits, i);
    let n = p.num_spheres;
    let all = slice::from_raw_parts(spheres, n as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let words = p.mask_words as usize;
    let out = mask.wrapping_add(i as usize * words);
    let test = sphere_test(p);
    if let Some(hit) = hit {
        for (w, chunk) in lights.chunks(32).enumerate().take(words) {
            *out.add(w) = shadows::first_word_by(test, hit, all, chunk);
        }
    }
    let batch = p.shared_spheres;
    let mut base = 0u32;
    while base < n {
        let count = if n - base < batch { n - base } else { batch };
        load_block(shared, spheres.add(base as usize), count);
        _syncthreads();
        if let Some(hit) = hit {
            let part = slice::from_raw_parts(shared, count as usize);
            for (w, chunk) in lights.chunks(32).enumerate().take(words) {
                *out.add(w) = shadows::clear_blocked_by(test, hit, part, chunk, *out.add(w));
            }
        }
        // The next batch overwrites shared memory: wait until every thread is done here.
        _syncthreads();
        base += count;
    }
}

#[inline(always)]
unsafe fn shadows_hybrid_at(
    p: &Params,
    i: u32,
    hits: *const Hit,
    spheres: *const Sphere,
    lights: *const Light,
    mask: *mut u32,
) {
    let shared = gpu_launch_sized_workgroup_mem::<Sphere>();
    let n = p.num_spheres;
    let prefix = if p.shared_spheres < n {
        p.shared_spheres
    } else {
        n
    };
    load_block(shared, spheres, prefix);
    _syncthreads();
    if i >= p.tile_pixels() {
        return;
    }
    let hit = &*hits.add(i as usize);
    let all = slice::from_raw_parts(spheres, n as usize);
    let held = slice::from_raw_parts(shared, prefix as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let words = p.mask_words as usize;
    let out = mask.add(i as usize * words);
    let test = sphere_test(p);
    for (w, chunk) in lights.chunks(32).enumerate().take(words) {
        let word = shadows::first_word_by(test, hit, all, chunk);
        let word = shadows::clear_blocked_by(test, hit, held, chunk, word);
        *out.add(w) = shadows::clear_blocked_by(test, hit, &all[prefix as usize..], chunk, word);
    }
}

#[inline(always)]
unsafe fn lighting_at<const SPECULAR: bool>(
    p: &Params,
    i: u32,
    rays: *const Ray,
    hits: *const Hit,
    spheres: *const Sphere,
    lights: *const Light,
    mask: *const u32,
    layer: *mut Texel,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let words = p.mask_words as usize;
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let m = slice::from_raw_parts(mask.add(i as usize * words), words);
    let (ray, hit) = (&*rays.add(i as usize), &*hits.add(i as usize));
    *layer.add(i as usize) = lighting::shade_spec::<SPECULAR>(p, ray, hit, spheres, lights, m);
}

#[inline(always)]
unsafe fn reflect_at(p: &Params, i: u32, rays: *mut Ray, hits: *const Hit, spheres: *const Sphere) {
    if i >= p.tile_pixels() {
        return;
    }
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let ray = rays.add(i as usize);
    *ray = reflect::bounce(&*ray, &*hits.add(i as usize), spheres);
}

#[inline(always)]
unsafe fn lerp_at(p: &Params, i: u32, image: *mut Texel, layer: *const Texel) {
    if i >= p.tile_pixels() {
        return;
    }
    let px = image.add(i as usize);
    *px = lerp::lerp(*px, *layer.add(i as usize));
}

#[inline(always)]
unsafe fn accumulate_at(p: &Params, i: u32, image: *mut Texel, layer: *const Texel) {
    if i >= p.tile_pixels() {
        return;
    }
    let px = image.add(i as usize);
    *px = accumulate::accumulate(*px, *layer.add(i as usize));
}

#[inline(always)]
unsafe fn encode_at(p: &Params, i: u32, image: *mut Texel) {
    if i >= p.tile_pixels() {
        return;
    }
    let px = image.add(i as usize);
    *px = crate::stages::encode::encode(p, *px);
}

/// `i` is an output word here, not a pixel.
#[inline(always)]
unsafe fn quantize_at(p: &Params, i: u32, image: *const Texel, rgb8: *mut u32) {
    let pixels = p.tile_pixels();
    if i >= quantize::rgb8_words(pixels) {
        return;
    }
    let image = slice::from_raw_parts(image, pixels as usize);
    *rgb8.add(i as usize) = quantize::rgb8_word(image, i);
}

#[inline(always)]
unsafe fn mega_at(
    p: &Params,
    i: u32,
    bounces: *const u32,
    spheres: *const Sphere,
    lights: *const Light,
    image: *mut Texel,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    *image.add(i as usize) = mega::pixel(sphere_test(p), p, i, *bounces, spheres, lights);
}

/// The fused bounce over every pixel: thread `t` takes the pixels in packet order
/// (`packet::packet_pixel`: a warp takes an 8x4 block of the tile). No thread returns
/// before the warp's last collective call: a thread past the tile carries a dead ray
/// through them.
#[inline(always)]
unsafe fn bounce_fused_packet_at<const SPECULAR: bool>(
    p: &Params,
    t: u32,
    rays: *mut Ray,
    spheres: *const Sphere,
    lights: *const Light,
    layer: *mut Texel,
) {
    let i = packet::packet_pixel(p, t);
    bounce_fused_at::<SPECULAR>(p, i, rays, spheres, lights, layer)
}

/// The fused bounce over work list `list`: one thread per entry, or
/// `spread::group_size` consecutive threads per entry. No thread returns before its
/// warp's (or group's) last collective call.
#[inline(always)]
unsafe fn bounce_fused_listed_at<const SPECULAR: bool>(
    p: &Params,
    list: *const u32,
    rays: *mut Ray,
    spheres: *const Sphere,
    lights: *const Light,
    layer: *mut Texel,
) {
    let size = spread::group_size(p.tile_pixels(), *list);
    if size == 1 {
        return bounce_fused_at::<SPECULAR>(p, listed_pixel(list), rays, spheres, lights, layer);
    }
    let i = list_entry(list, pixel_index() / size);
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let mut ray = fused_ray(p, i, rays);
    let group = WarpGroup::new(size);
    let test = sphere_test(p);
    let texel = fused::bounce_spread_spec::<SPECULAR, _>(group, test, p, &mut ray, spheres, lights);
    if group.rank() == 0 {
        fused_write(p, i, rays, layer, ray, texel);
    }
}

#[inline(always)]
unsafe fn bounce_fused_at<const SPECULAR: bool>(
    p: &Params,
    i: u32,
    rays: *mut Ray,
    spheres: *const Sphere,
    lights: *const Light,
    layer: *mut Texel,
) {
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let mut ray = fused_ray(p, i, rays);
    let test = sphere_test(p);
    let texel = fused::bounce_packet_spec::<SPECULAR, _>(Warp, test, p, &mut ray, spheres, lights);
    fused_write(p, i, rays, layer, ray, texel);
}

/// The ray of tile pixel `i` for a fused bounce: a dead ray past the tile, so that the
/// thread still meets its collective calls.
#[inline(always)]
unsafe fn fused_ray(p: &Params, i: u32, rays: *const Ray) -> Ray {
    match i < p.tile_pixels() {
        true => *rays.add(i as usize),
        false => DEAD_RAY,
    }
}

/// A fused bounce's next ray and layer texel for tile pixel `i` (none past the tile).
#[inline(always)]
unsafe fn fused_write(
    p: &Params,
    i: u32,
    rays: *mut Ray,
    layer: *mut Texel,
    ray: Ray,
    texel: Texel,
) {
    if i < p.tile_pixels() {
        *rays.add(i as usize) = ray;
        *layer.add(i as usize) = texel;
    }
}

#[inline(always)]
unsafe fn intersect_bvh_at(
    p: &Params,
    i: u32,
    rays: *const Ray,
    nodes: *const BvhNode,
    node_count: *const u32,
    leaf_spheres: *const BvhSphere,
    ids: *const u32,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let n = p.num_spheres as usize;
    let nodes = slice::from_raw_parts(nodes, *node_count as usize);
    let leaf = slice::from_raw_parts(leaf_spheres, n);
    let ids = slice::from_raw_parts(ids, n);
    let all = slice::from_raw_parts(spheres, n);
    *hits.add(i as usize) = bvh::closest_hit(
        sphere_test(p).precision,
        &*rays.add(i as usize),
        nodes,
        leaf,
        ids,
        all,
    );
}

#[inline(always)]
unsafe fn shadows_bvh_at(
    p: &Params,
    i: u32,
    hits: *const Hit,
    nodes: *const BvhNode,
    node_count: *const u32,
    leaf_spheres: *const BvhSphere,
    lights: *const Light,
    spheres: *const Sphere,
    mask: *mut u32,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let hit = &*hits.add(i as usize);
    let nodes = slice::from_raw_parts(nodes, *node_count as usize);
    let leaf = slice::from_raw_parts(leaf_spheres, p.num_spheres as usize);
    let all = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let words = p.mask_words as usize;
    let out = mask.add(i as usize * words);
    for (w, chunk) in lights.chunks(32).enumerate().take(words) {
        *out.add(w) = bvh::visibility_word(sphere_test(p).precision, hit, nodes, leaf, all, chunk);
    }
}

/// This thread's tile pixel in work list `list` (count, then entries), or `u32::MAX` past
/// the count.
#[inline(always)]
unsafe fn listed_pixel(list: *const u32) -> u32 {
    list_entry(list, pixel_index())
}

/// Entry `j` of the work list: a tile pixel, or `u32::MAX` past the list's count.
#[inline(always)]
unsafe fn list_entry(list: *const u32, j: u32) -> u32 {
    if j >= *list {
        u32::MAX
    } else {
        *list.add(compact::LIST_HEADER + j as usize)
    }
}

/// Whether the whole block is past the list's count (the same answer for every thread of
/// the block, so it may return before a barrier).
#[inline(always)]
unsafe fn block_past(list: *const u32) -> bool {
    _block_idx_x() * _block_dim_x() >= *list
}

/// Appends tile pixel `i` (when its ray lives; `u32::MAX` never does) to list `next`:
/// an inclusive scan of the block's flags in shared memory gives each live thread its
/// place, and one atomic add per block reserves the block's run, so a block's pixels
/// stay in order and neighbouring threads of the next bounce trace neighbouring rays.
/// Every thread of the block must call it (it meets the barriers).
#[inline(always)]
unsafe fn append_live(p: &Params, rays: *const Ray, i: u32, next: *mut u32) {
    use core::sync::atomic::{AtomicU32, Ordering};
    let scan = gpu_launch_sized_workgroup_mem::<u32>();
    let (t, n) = (_thread_idx_x(), _block_dim_x());
    let live = (i < p.tile_pixels() && compact::lives(&*rays.add(i as usize))) as u32;
    *scan.add(t as usize) = live;
    _syncthreads();
    let mut offset = 1;
    while offset < n {
        let add = if t >= offset {
            *scan.add((t - offset) as usize)
        } else {
            0
        };
        _syncthreads();
        *scan.add(t as usize) += add;
        _syncthreads();
        offset <<= 1;
    }
    if t == n - 1 {
        let total = *scan.add(t as usize);
        *scan.add(n as usize) = if total > 0 {
            AtomicU32::from_ptr(next).fetch_add(total, Ordering::Relaxed)
        } else {
            0
        };
    }
    _syncthreads();
    if live != 0 {
        let slot = *scan.add(n as usize) + *scan.add(t as usize) - 1;
        *next.add(compact::LIST_HEADER + slot as usize) = i;
    }
}

#[inline(always)]
unsafe fn compact_all_at(p: &Params, t: u32, rays: *const Ray, next: *mut u32) {
    append_live(p, rays, packet::packet_pixel(p, t), next);
}

#[inline(always)]
unsafe fn compact_listed_at(p: &Params, list: *const u32, rays: *const Ray, next: *mut u32) {
    if block_past(list) {
        return;
    }
    append_live(p, rays, listed_pixel(list), next);
}

/// The hierarchy as the stackless kernels take it: nodes, node count, escape, spheres.
type StacklessTree = (*const BvhNode, *const u32, *const u32, *const BvhSphere);

/// The stackless kernels' slices of `tree` over `n` leaf spheres.
#[inline(always)]
unsafe fn stackless_tree<'a>(
    tree: StacklessTree,
    n: usize,
) -> (&'a [BvhNode], &'a [u32], &'a [BvhSphere]) {
    let (nodes, count, escape, spheres) = tree;
    let count = *count as usize;
    (
        slice::from_raw_parts(nodes, count),
        slice::from_raw_parts(escape, count),
        slice::from_raw_parts(spheres, n),
    )
}

#[inline(always)]
unsafe fn intersect_stackless_at(
    p: &Params,
    i: u32,
    rays: *const Ray,
    tree: StacklessTree,
    ids: *const u32,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let n = p.num_spheres as usize;
    let (nodes, escape, leaf) = stackless_tree(tree, n);
    *hits.add(i as usize) = bvh::closest_hit_stackless(
        sphere_test(p).precision,
        &*rays.add(i as usize),
        nodes,
        escape,
        leaf,
        slice::from_raw_parts(ids, n),
        slice::from_raw_parts(spheres, n),
    );
}

#[inline(always)]
unsafe fn shadows_stackless_at(
    p: &Params,
    i: u32,
    hits: *const Hit,
    tree: StacklessTree,
    lights: *const Light,
    spheres: *const Sphere,
    mask: *mut u32,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let hit = &*hits.add(i as usize);
    let n = p.num_spheres as usize;
    let (nodes, escape, leaf) = stackless_tree(tree, n);
    let all = slice::from_raw_parts(spheres, n);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let words = p.mask_words as usize;
    let out = mask.add(i as usize * words);
    for (w, chunk) in lights.chunks(32).enumerate().take(words) {
        *out.add(w) = bvh::visibility_word_stackless(
            sphere_test(p).precision,
            hit,
            nodes,
            escape,
            leaf,
            all,
            chunk,
        );
    }
}

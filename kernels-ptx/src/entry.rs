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
//! and hybrid intersect kernels need `params.shared_spheres >= 1` (incremental) and
//! `params.shared_spheres * size_of::<Sphere>()` bytes of dynamic shared memory.

use core::arch::nvptx::{_block_dim_x, _block_idx_x, _syncthreads, _thread_idx_x};
use core::intrinsics::gpu::gpu_launch_sized_workgroup_mem;
use core::slice;

use crate::intersect::{finish, nearest_in_by, Nearest, NO_HIT_RECORD};
use crate::types::{BvhNode, BvhSphere, Hit, Light, Params, Ray, Sphere, Texel};
use crate::{bvh, camera, fused, intersect, lerp, lighting, quantize, reflect, shadows};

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

/// Primary rays: `rays[i]` = the camera ray of tile pixel `i`.
///
/// # Safety
/// See the module docs; writes `rays[0..tile_pixels]`.
///
/// # Thread Mapping
/// One thread per tile pixel.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn camera(params: *const Params, rays: *mut Ray) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let (px, py) = camera::tile_pixel(p, i);
    *rays.add(i as usize) = camera::primary_ray(p, px, py);
}

/// Closest hit with every sphere read from global memory (the paper's naive layout).
///
/// # Safety
/// See the module docs; reads `rays`, `spheres`, writes `hits[0..tile_pixels]`.
///
/// # Thread Mapping
/// One thread per tile pixel; each thread walks the whole sphere list.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn intersect_naive(
    params: *const Params,
    rays: *const Ray,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    *hits.add(i as usize) = intersect::closest_hit_by(p.intersect, &*rays.add(i as usize), spheres);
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

/// Closest hit with the spheres staged through shared memory in batches of
/// `params.shared_spheres` (the paper's incremental layout): any sphere count, bounded
/// shared memory.
///
/// # Safety
/// See the module docs; needs `shared_spheres >= 1` and `shared_spheres * 48` bytes of
/// dynamic shared memory.
///
/// # Thread Mapping
/// One thread per tile pixel. Every thread of the block, in range or not, takes part in
/// each batch's load and both barriers (a thread that skipped a barrier would hang or
/// corrupt the block); only threads with a live ray in range test the batch.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn intersect_incremental(
    params: *const Params,
    rays: *const Ray,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    let p = &*params;
    let shared = gpu_launch_sized_workgroup_mem::<Sphere>();
    let i = pixel_index();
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
                p.intersect,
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
            finish(&ray, best, all)
        } else {
            NO_HIT_RECORD
        };
    }
}

/// Closest hit with the first `min(params.shared_spheres, num_spheres)` spheres held in
/// shared memory and the rest read from global memory (the paper's hybrid layout).
///
/// # Safety
/// See the module docs; needs `min(shared_spheres, num_spheres) * 48` bytes of dynamic
/// shared memory.
///
/// # Thread Mapping
/// One thread per tile pixel; all threads of the block load the prefix and meet the
/// barrier, then live in-range threads test the prefix (shared) and the rest (global), in
/// index order so ties still go to the lower index.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn intersect_hybrid(
    params: *const Params,
    rays: *const Ray,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    let p = &*params;
    let shared = gpu_launch_sized_workgroup_mem::<Sphere>();
    let i = pixel_index();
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
            p.intersect,
            &ray,
            slice::from_raw_parts(shared, prefix as usize),
            0,
            &mut best,
        );
        nearest_in_by(
            p.intersect,
            &ray,
            &all[prefix as usize..],
            prefix,
            &mut best,
        );
        finish(&ray, best, all)
    } else {
        NO_HIT_RECORD
    };
}

/// Shadow masks: bit k of word w of pixel i is set when light 32 w + k is visible.
///
/// # Safety
/// See the module docs; writes `mask[i * mask_words .. (i + 1) * mask_words]`.
///
/// # Thread Mapping
/// One thread per tile pixel; the thread writes all of its pixel's mask words.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn shadows(
    params: *const Params,
    hits: *const Hit,
    spheres: *const Sphere,
    lights: *const Light,
    mask: *mut u32,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let hit = &*hits.add(i as usize);
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let words = p.mask_words as usize;
    let out = mask.add(i as usize * words);
    for (w, chunk) in lights.chunks(32).enumerate().take(words) {
        *out.add(w) = shadows::visibility_word_by(p.intersect, hit, spheres, chunk);
    }
}

/// calculateLighting: writes this bounce's layer texel of every tile pixel.
///
/// # Safety
/// See the module docs; reads rays, hits, masks, writes `layer[0..tile_pixels]`.
///
/// # Thread Mapping
/// One thread per tile pixel.
#[inline(always)]
unsafe fn lighting_spec<const SPECULAR: bool>(
    params: *const Params,
    rays: *const Ray,
    hits: *const Hit,
    spheres: *const Sphere,
    lights: *const Light,
    mask: *const u32,
    layer: *mut Texel,
) {
    let p = &*params;
    let i = pixel_index();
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

/// One monomorphised entry per specialisation (an `extern "ptx-kernel"` function cannot
/// be generic): `$name` calls `$body::<$spec>` with the same parameters. The host picks
/// the entry of its plan (host/src/plan.rs, backend/cuda/kernels.rs).
macro_rules! specialised_entry {
    ($(#[$doc:meta])* $name:ident = $body:ident::<$spec:literal>($($arg:ident: $ty:ty),* $(,)?)) => {
        $(#[$doc])*
        /// # Safety
        /// As the general entry.
        #[no_mangle]
        pub unsafe extern "ptx-kernel" fn $name($($arg: $ty),*) {
            $body::<$spec>($($arg),*)
        }
    };
}

specialised_entry!(
    /// [`lighting_spec`] with the highlight term (any scene).
    lighting = lighting_spec::<true>(
        params: *const Params,
        rays: *const Ray,
        hits: *const Hit,
        spheres: *const Sphere,
        lights: *const Light,
        mask: *const u32,
        layer: *mut Texel,
    )
);
specialised_entry!(
    /// [`lighting_spec`] without the highlight term (no sphere with specular > 0).
    lighting_nospec = lighting_spec::<false>(
        params: *const Params,
        rays: *const Ray,
        hits: *const Hit,
        spheres: *const Sphere,
        lights: *const Light,
        mask: *const u32,
        layer: *mut Texel,
    )
);

/// The next bounce's rays, in place: the mirror ray, or a dead ray after a miss or a
/// matte sphere (alpha 0: the unwind weighs every later layer by 0).
///
/// # Safety
/// See the module docs; reads hits and spheres, rewrites `rays[0..tile_pixels]`.
///
/// # Thread Mapping
/// One thread per tile pixel; each thread reads and writes only its own ray.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn reflect(
    params: *const Params,
    rays: *mut Ray,
    hits: *const Hit,
    spheres: *const Sphere,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let ray = rays.add(i as usize);
    *ray = reflect::bounce(&*ray, &*hits.add(i as usize), spheres);
}

/// One step of the unwind: `image[i] = lerp(image[i], layer[i])`.
///
/// # Safety
/// See the module docs; `image` and `layer` are distinct buffers of `tile_pixels` texels.
///
/// # Thread Mapping
/// One thread per tile pixel (texel).
#[no_mangle]
pub unsafe extern "ptx-kernel" fn lerp(
    params: *const Params,
    image: *mut Texel,
    layer: *const Texel,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let px = image.add(i as usize);
    *px = lerp::lerp(*px, *layer.add(i as usize));
}

/// The unwound image as 8-bit rgba words, for a read-back of a quarter of the bytes.
///
/// # Safety
/// See the module docs; reads `image`, writes `out[0..tile_pixels]`.
///
/// # Thread Mapping
/// One thread per tile pixel.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn quantize(
    params: *const Params,
    image: *const Texel,
    out: *mut u32,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    *out.add(i as usize) = quantize::rgba8(*image.add(i as usize));
}

/// One bounce of the fused pipeline: closest hit, shadow rays, the layer texel and the
/// next ray, with the spheres read from global memory.
///
/// # Safety
/// See the module docs; reads and rewrites `rays[0..tile_pixels]`, writes
/// `layer[0..tile_pixels]`.
///
/// # Thread Mapping
/// One thread per tile pixel.
#[inline(always)]
unsafe fn bounce_fused_spec<const SPECULAR: bool>(
    params: *const Params,
    rays: *mut Ray,
    spheres: *const Sphere,
    lights: *const Light,
    layer: *mut Texel,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let ray = &mut *rays.add(i as usize);
    *layer.add(i as usize) = fused::bounce_spec::<SPECULAR>(p, ray, spheres, lights);
}

specialised_entry!(
    /// [`bounce_fused_spec`] with the highlight term (any scene).
    bounce_fused = bounce_fused_spec::<true>(
        params: *const Params,
        rays: *mut Ray,
        spheres: *const Sphere,
        lights: *const Light,
        layer: *mut Texel,
    )
);
specialised_entry!(
    /// [`bounce_fused_spec`] without the highlight term (no sphere with specular > 0).
    bounce_fused_nospec = bounce_fused_spec::<false>(
        params: *const Params,
        rays: *mut Ray,
        spheres: *const Sphere,
        lights: *const Light,
        layer: *mut Texel,
    )
);

/// Closest hit through the bounding volume hierarchy (the bvh layout): `nodes` (of
/// `*node_count` entries), `bvh_spheres` and `ids` (of `params.num_spheres` entries, in
/// leaf order) are built on the host (host/src/bvh.rs); `spheres` is the scene's list,
/// read for the hit record by original index.
///
/// # Safety
/// See the module docs; `node_count` points at one u32; reads rays and the hierarchy,
/// writes `hits[0..tile_pixels]`.
///
/// # Thread Mapping
/// One thread per tile pixel; each thread walks the tree with its own fixed-size stack
/// (`bvh::BVH_STACK` entries, in local memory).
#[no_mangle]
pub unsafe extern "ptx-kernel" fn intersect_bvh(
    params: *const Params,
    rays: *const Ray,
    nodes: *const BvhNode,
    node_count: *const u32,
    bvh_spheres: *const BvhSphere,
    ids: *const u32,
    spheres: *const Sphere,
    hits: *mut Hit,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let n = p.num_spheres as usize;
    let nodes = slice::from_raw_parts(nodes, *node_count as usize);
    let leaf = slice::from_raw_parts(bvh_spheres, n);
    let ids = slice::from_raw_parts(ids, n);
    let all = slice::from_raw_parts(spheres, n);
    *hits.add(i as usize) = bvh::closest_hit(&*rays.add(i as usize), nodes, leaf, ids, all);
}

/// Shadow masks through the hierarchy (any hit ends a shadow ray's walk).
///
/// # Safety
/// See the module docs and [`intersect_bvh`]; writes
/// `mask[i * mask_words .. (i + 1) * mask_words]`.
///
/// # Thread Mapping
/// One thread per tile pixel; the thread writes all of its pixel's mask words.
#[no_mangle]
pub unsafe extern "ptx-kernel" fn shadows_bvh(
    params: *const Params,
    hits: *const Hit,
    nodes: *const BvhNode,
    node_count: *const u32,
    bvh_spheres: *const BvhSphere,
    lights: *const Light,
    mask: *mut u32,
) {
    let p = &*params;
    let i = pixel_index();
    if i >= p.tile_pixels() {
        return;
    }
    let hit = &*hits.add(i as usize);
    let nodes = slice::from_raw_parts(nodes, *node_count as usize);
    let leaf = slice::from_raw_parts(bvh_spheres, p.num_spheres as usize);
    let lights = slice::from_raw_parts(lights, p.num_lights as usize);
    let words = p.mask_words as usize;
    let out = mask.add(i as usize * words);
    for (w, chunk) in lights.chunks(32).enumerate().take(words) {
        *out.add(w) = bvh::visibility_word(hit, nodes, leaf, chunk);
    }
}

//! The bodies of the PTX entries (entry.rs): the work of tile pixel `i` (or of chunk `j`
//! of the tree's queue), each calling the stage functions the CPU backend calls.
//!
//! A work-list twin passes `u32::MAX` past the list's count: no work, though the
//! shared-memory layouts still meet their barriers and the fused bounce its warp's
//! collective calls.

use core::arch::nvptx::{_block_dim_x, _block_idx_x, _syncthreads, _thread_idx_x};
use core::intrinsics::gpu::gpu_launch_sized_workgroup_mem;
use core::slice;

use crate::intersect::{finish, nearest_in_by, Nearest, NO_HIT_RECORD};
use crate::types::{BvhNode, BvhSphere, Hit, Light, Node, Params, Ray, Sphere, Texel};
use crate::{
    accumulate, bvh, camera, compact, fused, intersect, lerp, lighting, mega, packet, quantize,
    reflect, shadows, spread, tree,
};
use packet::Warp;
use spread::{Group, WarpGroup};

use super::{pixel_index, sphere_test, DEAD_RAY};

#[inline(always)]
pub(super) unsafe fn camera_at(p: &Params, i: u32, rays: *mut Ray) {
    if i >= p.tile_pixels() {
        return;
    }
    let (px, py) = camera::tile_pixel(p, i);
    *rays.add(i as usize) = camera::primary_ray(p, px, py);
}

#[inline(always)]
pub(super) unsafe fn intersect_naive_at(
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
pub(super) unsafe fn load_block(dst: *mut Sphere, src: *const Sphere, count: u32) {
    let mut j = _thread_idx_x();
    let stride = _block_dim_x();
    while j < count {
        *dst.add(j as usize) = *src.add(j as usize);
        j += stride;
    }
}

/// This thread's ray, or a dead one past the end of the tile.
#[inline(always)]
pub(super) unsafe fn ray_or_dead(p: &Params, rays: *const Ray, i: u32) -> Ray {
    if i < p.tile_pixels() {
        *rays.add(i as usize)
    } else {
        DEAD_RAY
    }
}

#[inline(always)]
pub(super) unsafe fn intersect_incremental_at(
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
pub(super) unsafe fn intersect_hybrid_at(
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
pub(super) unsafe fn shadows_naive_at(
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
pub(super) unsafe fn hit_in_tile<'a>(p: &Params, hits: *const Hit, i: u32) -> Option<&'a Hit> {
    match i < p.tile_pixels() {
        true => Some(&*hits.add(i as usize)),
        false => None,
    }
}

#[inline(always)]
pub(super) unsafe fn shadows_incremental_at(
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
pub(super) unsafe fn shadows_hybrid_at(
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
pub(super) unsafe fn lighting_at<const SPECULAR: bool>(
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
pub(super) unsafe fn reflect_at(
    p: &Params,
    i: u32,
    rays: *mut Ray,
    hits: *const Hit,
    spheres: *const Sphere,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let ray = rays.add(i as usize);
    *ray = reflect::bounce(&*ray, &*hits.add(i as usize), spheres);
}

#[inline(always)]
pub(super) unsafe fn lerp_at(p: &Params, i: u32, image: *mut Texel, layer: *const Texel) {
    if i >= p.tile_pixels() {
        return;
    }
    let px = image.add(i as usize);
    *px = lerp::lerp(*px, *layer.add(i as usize));
}

#[inline(always)]
pub(super) unsafe fn accumulate_at(p: &Params, i: u32, image: *mut Texel, layer: *const Texel) {
    if i >= p.tile_pixels() {
        return;
    }
    let px = image.add(i as usize);
    *px = accumulate::accumulate(*px, *layer.add(i as usize));
}

#[inline(always)]
pub(super) unsafe fn encode_at(p: &Params, i: u32, image: *mut Texel) {
    if i >= p.tile_pixels() {
        return;
    }
    let px = image.add(i as usize);
    *px = crate::stages::encode::encode(p, *px);
}

/// `i` is an output word here, not a pixel.
/// The queue entries of chunk `j` of the tile's, if it has any.
#[inline(always)]
pub(super) fn chunk(p: &Params, j: u32) -> Option<core::ops::Range<usize>> {
    let n = p.tile_pixels();
    let start = j.checked_mul(tree::TREE_CHUNK).filter(|&s| s < n)?;
    Some(start as usize..(start + tree::TREE_CHUNK).min(n) as usize)
}

#[inline(always)]
pub(super) unsafe fn tree_split_at(
    p: &Params,
    j: u32,
    rays: *const Ray,
    hits: *const Hit,
    spheres: *const Sphere,
    tree: *mut Node,
    sums: *mut u32,
) {
    let Some(entries) = chunk(p, j) else {
        return;
    };
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let mut count = 0;
    for i in entries {
        let node = tree::split(p, &*rays.add(i), &*hits.add(i), spheres);
        count += tree::children(&node);
        *tree.add(i) = node;
    }
    *sums.add(j as usize) = count;
}

#[inline(always)]
pub(super) unsafe fn tree_scan_at(p: &Params, i: u32, sums: *mut u32) {
    if i != 0 {
        return;
    }
    let chunks = tree::chunks(p.tile_pixels()) as usize;
    tree::scan(slice::from_raw_parts_mut(sums, chunks + 1), chunks);
}

#[inline(always)]
pub(super) unsafe fn tree_spawn_at(
    p: &Params,
    j: u32,
    rays: *const Ray,
    hits: *const Hit,
    spheres: *const Sphere,
    tree: *mut Node,
    sums: *const u32,
    spawned: *mut Ray,
) {
    let Some(entries) = chunk(p, j) else {
        return;
    };
    let spheres = slice::from_raw_parts(spheres, p.num_spheres as usize);
    let mut next = *sums.add(j as usize);
    for i in entries {
        let node = &mut *tree.add(i);
        node.child = next;
        // Two writes, not a loop over the pair: an array of rays would live in local
        // memory.
        let (reflected, transmitted) = tree::spawn(p, &*rays.add(i), &*hits.add(i), spheres, node);
        if let Some(ray) = reflected {
            *spawned.add(next as usize) = ray;
            next += 1;
        }
        if let Some(ray) = transmitted {
            *spawned.add(next as usize) = ray;
            next += 1;
        }
    }
}

#[inline(always)]
pub(super) unsafe fn tree_unwind_at(
    p: &Params,
    i: u32,
    tree: *const Node,
    layer: *mut Texel,
    deeper: *const Texel,
) {
    if i >= p.tile_pixels() {
        return;
    }
    let node = &*tree.add(i as usize);
    let (r, t) = tree::child_slots(node);
    let value = |slot: Option<u32>| slot.map_or([0.0; 4], |c| *deeper.add(c as usize));
    let texel = layer.add(i as usize);
    *texel = tree::unwind(node, *texel, value(r), value(t));
}

#[inline(always)]
pub(super) unsafe fn quantize_at(p: &Params, i: u32, image: *const Texel, rgb8: *mut u32) {
    let pixels = p.tile_pixels();
    if i >= quantize::rgb8_words(pixels) {
        return;
    }
    let image = slice::from_raw_parts(image, pixels as usize);
    *rgb8.add(i as usize) = quantize::rgb8_word(image, i);
}

#[inline(always)]
pub(super) unsafe fn mega_at(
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
pub(super) unsafe fn bounce_fused_packet_at<const SPECULAR: bool>(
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
pub(super) unsafe fn bounce_fused_listed_at<const SPECULAR: bool>(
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
pub(super) unsafe fn bounce_fused_at<const SPECULAR: bool>(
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
pub(super) unsafe fn fused_ray(p: &Params, i: u32, rays: *const Ray) -> Ray {
    match i < p.tile_pixels() {
        true => *rays.add(i as usize),
        false => DEAD_RAY,
    }
}

/// A fused bounce's next ray and layer texel for tile pixel `i` (none past the tile).
#[inline(always)]
pub(super) unsafe fn fused_write(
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
pub(super) unsafe fn intersect_bvh_at(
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
pub(super) unsafe fn shadows_bvh_at(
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
pub(super) unsafe fn listed_pixel(list: *const u32) -> u32 {
    list_entry(list, pixel_index())
}

/// Entry `j` of the work list: a tile pixel, or `u32::MAX` past the list's count.
#[inline(always)]
pub(super) unsafe fn list_entry(list: *const u32, j: u32) -> u32 {
    if j >= *list {
        u32::MAX
    } else {
        *list.add(compact::LIST_HEADER + j as usize)
    }
}

/// Whether the whole block is past the list's count (the same answer for every thread of
/// the block, so it may return before a barrier).
#[inline(always)]
pub(super) unsafe fn block_past(list: *const u32) -> bool {
    _block_idx_x() * _block_dim_x() >= *list
}

/// Appends tile pixel `i` (when its ray lives; `u32::MAX` never does) to list `next`:
/// an inclusive scan of the block's flags in shared memory gives each live thread its
/// place, and one atomic add per block reserves the block's run, so a block's pixels
/// stay in order and neighbouring threads of the next bounce trace neighbouring rays.
/// Every thread of the block must call it (it meets the barriers).
#[inline(always)]
pub(super) unsafe fn append_live(p: &Params, rays: *const Ray, i: u32, next: *mut u32) {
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
pub(super) unsafe fn compact_all_at(p: &Params, t: u32, rays: *const Ray, next: *mut u32) {
    append_live(p, rays, packet::packet_pixel(p, t), next);
}

#[inline(always)]
pub(super) unsafe fn compact_listed_at(
    p: &Params,
    list: *const u32,
    rays: *const Ray,
    next: *mut u32,
) {
    if block_past(list) {
        return;
    }
    append_live(p, rays, listed_pixel(list), next);
}

/// The hierarchy as the stackless kernels take it: nodes, node count, escape, spheres.
type StacklessTree = (*const BvhNode, *const u32, *const u32, *const BvhSphere);

/// The stackless kernels' slices of `tree` over `n` leaf spheres.
#[inline(always)]
pub(super) unsafe fn stackless_tree<'a>(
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
pub(super) unsafe fn intersect_stackless_at(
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
pub(super) unsafe fn shadows_stackless_at(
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

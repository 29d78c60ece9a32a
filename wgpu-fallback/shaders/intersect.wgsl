// Closest intersection (SPEC "Closest intersection"), as kernels-ptx/src/stages/
// intersect.rs, in the paper's three sphere layouts (one entry point each):
//
// - intersect_naive: every thread reads the sphere list from global (storage) memory.
// - intersect_incremental: the workgroup stages the list through workgroup memory in
//   batches of params.shared_spheres; each thread folds a batch, then the next is loaded.
// - intersect_hybrid: the first params.shared_spheres spheres (of the dispatch's range)
//   are loaded into workgroup memory once, the rest are read from storage.
//
// Batches are folded in index order and only a strictly closer root wins, so ties go to
// the lower sphere index in every layout, as in kernels-ptx.
//
// Thread mapping: one thread per tile pixel. In the workgroup layouts threads past the
// tile still help load and reach every barrier (the loop bounds are uniform: they come
// from the uniform params), and only skip the folding and the store.
//
// Sphere ranges: each dispatch folds the spheres [range.begin, range.end) (the whole list
// unless the engine split it, see types.wgsl's SphereRange), starting from the best of the
// previous ranges, read back from hits. Ranges run in index order and only a strictly
// closer root wins, so the split gives the very hit the whole list gives.
//
// SHARED_CAPACITY (spheres that fit the workgroup array) is a const the host prepends,
// chosen from the adapter's max_compute_workgroup_storage_size; the host keeps
// params.shared_spheres in 1 ..= SHARED_CAPACITY.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(1) var<storage, read> rays: array<Ray>;
@group(0) @binding(3) var<storage, read_write> hits: array<Hit>;
@group(0) @binding(4) var<uniform> range: SphereRange;

var<workgroup> cache: array<Sphere, SHARED_CAPACITY>;

// The running best: nearest_in's Nearest { t, sphere }.
struct Nearest {
    t: f32,
    sphere: u32,
}

fn consider(best: ptr<function, Nearest>, o: vec3<f32>, d: vec3<f32>, s: Sphere, index: u32) {
    let t = candidate_t(params.intersect, o, d, s, (*best).t);
    if t < (*best).t {
        (*best).t = t;
        (*best).sphere = index;
    }
}

// intersect::finish / hit_from: point, and the normal facing the ray.
fn finish(ray: Ray, best: Nearest) -> Hit {
    if ray.alive == 0u || best.sphere >= params.num_spheres {
        return Hit(vec3<f32>(0.0), T_NONE, vec3<f32>(0.0), NO_HIT);
    }
    return hit_record(ray, best.t, best.sphere, spheres[best.sphere]);
}

// The best hit of the earlier ranges (none before the first) for tile pixel i.
fn best_so_far(i: u32) -> Nearest {
    if range.begin == 0u || i >= params.tile_width * params.tile_height {
        return Nearest(T_NONE, NO_HIT);
    }
    let h = hits[i];
    return Nearest(h.t, h.sphere);
}

// The ray of thread i, or a dead one for threads past the tile.
fn ray_of(i: u32) -> Ray {
    if i < params.tile_width * params.tile_height {
        return rays[i];
    }
    return Ray(vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0.0);
}

@compute @workgroup_size(WG_SIZE)
fn intersect_naive(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let ray = rays[i];
    var best = best_so_far(i);
    if ray.alive != 0u {
        for (var k = range.begin; k < range.end; k++) {
            consider(&best, ray.origin, ray.dir, spheres[k], k);
        }
    }
    hits[i] = finish(ray, best);
}

@compute @workgroup_size(WG_SIZE)
fn intersect_incremental(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    let ray = ray_of(i);
    var best = best_so_far(i);
    let batch = params.shared_spheres;
    for (var start = range.begin; start < range.end; start += batch) {
        let count = min(batch, range.end - start);
        for (var k = lid; k < count; k += WG_SIZE) {
            cache[k] = spheres[start + k];
        }
        workgroupBarrier();
        if ray.alive != 0u {
            for (var k = 0u; k < count; k++) {
                consider(&best, ray.origin, ray.dir, cache[k], start + k);
            }
        }
        // The next batch overwrites the cache only after every thread has read this one.
        workgroupBarrier();
    }
    if i < params.tile_width * params.tile_height {
        hits[i] = finish(ray, best);
    }
}

@compute @workgroup_size(WG_SIZE)
fn intersect_hybrid(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    let ray = ray_of(i);
    // The prefix is the first spheres of this dispatch's range.
    let prefix = min(params.shared_spheres, range.end - range.begin);
    for (var k = lid; k < prefix; k += WG_SIZE) {
        cache[k] = spheres[range.begin + k];
    }
    workgroupBarrier();
    if i >= params.tile_width * params.tile_height {
        return;
    }
    var best = best_so_far(i);
    if ray.alive != 0u {
        for (var k = 0u; k < prefix; k++) {
            consider(&best, ray.origin, ray.dir, cache[k], range.begin + k);
        }
        for (var k = range.begin + prefix; k < range.end; k++) {
            consider(&best, ray.origin, ray.dir, spheres[k], k);
        }
    }
    hits[i] = finish(ray, best);
}

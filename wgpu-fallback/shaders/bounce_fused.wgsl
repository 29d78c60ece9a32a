// The fused pipeline's one stage (`--pipeline fused`), as kernels-ptx/src/stages/fused.rs:
// intersect, shadows, lighting and reflect of one bounce of one pixel in a single
// dispatch (bounce.wgsl). It writes the bounce's layer texel as lighting.wgsl does and
// the next bounce's ray as reflect.wgsl does, so the layers are unwound by lerp as in the
// split pipeline; only the hit record and the shadow bits stay in registers instead of
// going through storage between four dispatches.
//
// One entry point per sphere layout, the closest hit folded as intersect.wgsl's entry of
// that layout folds it (the same spheres in the same order: the same hit); shadow rays
// read the list from storage, as shadows.wgsl does. The sphere list is never split into
// ranges: the engine refuses a scene whose loops would pass the driver's budget
// (loops.rs).
//
// Thread mapping: one thread per tile pixel (or work list entry, `--compact on`). In the
// workgroup layouts threads past the tile still help load and reach every barrier, and
// only skip the folding and the stores.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(3) var<storage, read> lights: array<Light>;
@group(0) @binding(1) var<storage, read_write> rays: array<Ray>;
@group(0) @binding(4) var<storage, read_write> layer: array<vec4<f32>>;

var<workgroup> cache: array<Sphere, SHARED_CAPACITY>;

// bounce.wgsl's shadow rays walk the sphere list.
fn occluded(o: vec3<f32>, light: Light, hit: Hit) -> bool {
    return list_occluded(o, light, hit);
}

// The ray of thread i, or a dead one for threads past the tile.
fn ray_of(i: u32) -> Ray {
    if i < params.tile_width * params.tile_height {
        return rays[i];
    }
    return Ray(vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0.0);
}

// The rest of tile pixel i's bounce once its closest hit is known: the layer texel
// (zeros for a dead ray, so later layers add nothing to the unwind) and the next ray.
fn finish_bounce(i: u32, ray: Ray, hit: Hit) {
    if ray.alive == 0u {
        layer[i] = vec4<f32>(0.0);
        return;
    }
    layer[i] = shade(ray, hit);
    rays[i] = next_ray(ray, hit);
}

@compute @workgroup_size(WG_SIZE)
fn bounce_fused_naive(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let ray = rays[i];
    var hit = Hit(vec3<f32>(0.0), T_NONE, vec3<f32>(0.0), NO_HIT);
    if ray.alive != 0u {
        hit = list_closest(ray);
    }
    finish_bounce(i, ray, hit);
}

@compute @workgroup_size(WG_SIZE)
fn bounce_fused_incremental(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    let ray = ray_of(i);
    var best_t = T_NONE;
    var best = NO_HIT;
    let batch = params.shared_spheres;
    for (var start = 0u; start < params.num_spheres; start += batch) {
        let count = min(batch, params.num_spheres - start);
        for (var k = lid; k < count; k += WG_SIZE) {
            cache[k] = spheres[start + k];
        }
        workgroupBarrier();
        if ray.alive != 0u {
            for (var k = 0u; k < count; k++) {
                consider_sphere(&best_t, &best, ray, cache[k], start + k);
            }
        }
        // The next batch overwrites the cache only after every thread has read this one.
        workgroupBarrier();
    }
    if i < params.tile_width * params.tile_height {
        finish_bounce(i, ray, hit_of(ray, best_t, best));
    }
}

@compute @workgroup_size(WG_SIZE)
fn bounce_fused_hybrid(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    let ray = ray_of(i);
    let prefix = min(params.shared_spheres, params.num_spheres);
    for (var k = lid; k < prefix; k += WG_SIZE) {
        cache[k] = spheres[k];
    }
    workgroupBarrier();
    if i >= params.tile_width * params.tile_height {
        return;
    }
    var best_t = T_NONE;
    var best = NO_HIT;
    if ray.alive != 0u {
        for (var k = 0u; k < prefix; k++) {
            consider_sphere(&best_t, &best, ray, cache[k], k);
        }
        for (var k = prefix; k < params.num_spheres; k++) {
            consider_sphere(&best_t, &best, ray, spheres[k], k);
        }
    }
    finish_bounce(i, ray, hit_of(ray, best_t, best));
}

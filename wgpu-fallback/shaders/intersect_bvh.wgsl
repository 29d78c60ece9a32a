// Closest intersection through the bounding volume hierarchy (the bvh layout), as
// kernels-ptx/src/stages/bvh.rs closest_hit: bvh.wgsl's bvh_closest, whose hit is the
// naive layout's. Thread mapping: one thread per tile pixel, each with its own stack.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(5) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(1) var<storage, read> rays: array<Ray>;
@group(0) @binding(6) var<storage, read_write> hits: array<Hit>;
@group(0) @binding(2) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(3) var<storage, read> leaf_spheres: array<BvhSphere>;
@group(0) @binding(4) var<storage, read> ids: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn intersect_bvh(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let ray = rays[i];
    var best = Nearest(T_NONE, NO_HIT);
    if ray.alive != 0u {
        best = bvh_closest(ray.origin, ray.dir);
    }
    // intersect::finish / hit_from, the sphere read by its original index.
    if ray.alive == 0u || best.sphere >= params.num_spheres {
        hits[i] = Hit(vec3<f32>(0.0), T_NONE, vec3<f32>(0.0), NO_HIT);
        return;
    }
    hits[i] = hit_record(ray, best.t, best.sphere, spheres[best.sphere]);
}

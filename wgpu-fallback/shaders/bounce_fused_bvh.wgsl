// The fused pipeline's stage in the bvh layout (`--pipeline fused --layout bvh`): one
// bounce of one pixel as bounce_fused.wgsl, its closest hit and its shadow rays walking
// the hierarchy as intersect_bvh.wgsl and shadows_bvh.wgsl do (bvh.wgsl), so the bounce
// is the split bvh stages' bounce. Thread mapping: one thread per tile pixel (or work
// list entry), each with its own stacks.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(3) var<storage, read> lights: array<Light>;
@group(0) @binding(1) var<storage, read_write> rays: array<Ray>;
@group(0) @binding(4) var<storage, read_write> layer: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(6) var<storage, read> leaf_spheres: array<BvhSphere>;
@group(0) @binding(7) var<storage, read> ids: array<u32>;

// bounce.wgsl's shadow rays walk the hierarchy (as shadows_bvh.wgsl, in its order), or
// test the hit's own sphere alone for a proved light.
fn occluded(o: vec3<f32>, light: Light, hit: Hit) -> bool {
    if light.occluders == OCCLUDERS_OWN {
        return bvh_own_blocks(o, light.position, hit.sphere);
    }
    return bvh_occluded(o, light.position);
}

@compute @workgroup_size(WG_SIZE)
fn bounce_fused_bvh(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let ray = rays[i];
    if ray.alive == 0u {
        layer[i] = vec4<f32>(0.0);
        return;
    }
    let best = bvh_closest(ray.origin, ray.dir);
    // intersect_bvh.wgsl's record, the sphere read by its original index.
    let hit = hit_of(ray, best.t, best.sphere);
    layer[i] = shade(ray, hit);
    rays[i] = next_ray(ray, hit);
}

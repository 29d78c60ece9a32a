// Shadow rays through the bounding volume hierarchy (the bvh layout), as kernels-ptx
// bvh::occluded / visibility_word: bvh.wgsl's bvh_occluded, where any hit ends the walk;
// a light the plan proved blocked only by the hit's own sphere (OCCLUDERS_OWN) tests that
// sphere of the original list alone (bvh.wgsl's bvh_own_blocks). Thread mapping as
// shadows.wgsl.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(4) var<storage, read> lights: array<Light>;
@group(0) @binding(1) var<storage, read> hits: array<Hit>;
@group(0) @binding(6) var<storage, read_write> mask: array<u32>;
@group(0) @binding(2) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(3) var<storage, read> leaf_spheres: array<BvhSphere>;
// The original list, where a proved light finds the hit's own sphere.
@group(0) @binding(5) var<storage, read> spheres: array<Sphere>;
// Read by bvh.wgsl's bvh_closest only, which this entry point does not call (so the ids
// are not in its layout).
@group(0) @binding(7) var<storage, read> ids: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn shadows_bvh(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let hit = hits[i];
    let origin = offset_origin(hit.point, hit.normal);
    for (var w = 0u; w < params.mask_words; w++) {
        var word = 0u;
        if hit.sphere != NO_HIT {
            let first = w * 32u;
            let end = min(first + 32u, params.num_lights);
            for (var k = first; k < end; k++) {
                var blocked: bool;
                if lights[k].occluders == OCCLUDERS_OWN {
                    blocked = bvh_own_blocks(origin, lights[k].position, hit.sphere);
                } else {
                    blocked = bvh_occluded(origin, lights[k].position);
                }
                if !blocked {
                    word |= 1u << (k - first);
                }
            }
        }
        mask[i * params.mask_words + w] = word;
    }
}

// Shadow rays through the bounding volume hierarchy (the bvh layout), as kernels-ptx
// bvh::occluded / visibility_word: any hit ends the walk; a light the plan proved blocked
// only by the hit's own sphere (OCCLUDERS_OWN) tests that sphere of the original list
// alone (bvh::own_blocks). Thread mapping as shadows.wgsl.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
@group(0) @binding(2) var<storage, read> hits: array<Hit>;
@group(0) @binding(3) var<storage, read_write> mask: array<u32>;
@group(0) @binding(4) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(5) var<storage, read> leaf_spheres: array<BvhSphere>;
@group(0) @binding(6) var<storage, read> spheres: array<Sphere>;

// bvh::own_blocks: the walk's direction, length and sphere test, on the own sphere only.
fn own_blocks(o: vec3<f32>, target_point: vec3<f32>, own: u32) -> bool {
    let to = target_point - o;
    let dist = sqrt(dot(to, to));
    let d = to * (1.0 / dist);
    return sphere_t(o, d, spheres[own]) < dist;
}

fn occluded(o: vec3<f32>, target_point: vec3<f32>) -> bool {
    let to = target_point - o;
    let dist = sqrt(dot(to, to));
    let d = to * (1.0 / dist);
    let inv = vec3<f32>(1.0) / d;
    var stack: array<u32, BVH_STACK>;
    var top = 0u;
    if arrayLength(&nodes) == 0u || !(box_entry(nodes[0], o, inv) <= dist) {
        return false;
    }
    var current = 0u;
    loop {
        let node = nodes[current];
        if node.count > 0u {
            for (var k = node.index; k < node.index + node.count; k++) {
                if sphere_t(o, d, bvh_geometry(leaf_spheres[k])) < dist {
                    return true;
                }
            }
        } else {
            let a = current + 1u;
            let b = node.index;
            let hit_a = box_entry(nodes[a], o, inv) <= dist;
            let hit_b = box_entry(nodes[b], o, inv) <= dist;
            if hit_a && hit_b && top < BVH_STACK {
                stack[top] = b;
                top++;
                current = a;
                continue;
            }
            if hit_a {
                current = a;
                continue;
            }
            if hit_b {
                current = b;
                continue;
            }
        }
        if top == 0u {
            return false;
        }
        top--;
        current = stack[top];
    }
    return false;
}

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
                    blocked = own_blocks(origin, lights[k].position, hit.sphere);
                } else {
                    blocked = occluded(origin, lights[k].position);
                }
                if !blocked {
                    word |= 1u << (k - first);
                }
            }
        }
        mask[i * params.mask_words + w] = word;
    }
}

// Shadow rays (SPEC "Lighting": visibility), as kernels-ptx/src/stages/shadows.rs: one
// bit per light, params.mask_words words per pixel (word w holds lights 32w .. 32w + 31).
// Thread mapping: one thread per tile pixel, all of its words.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(2) var<storage, read> lights: array<Light>;
@group(0) @binding(3) var<storage, read> hits: array<Hit>;
@group(0) @binding(4) var<storage, read_write> mask: array<u32>;

// shadows::occluded: whether a sphere blocks the segment from o to target.
fn occluded(o: vec3<f32>, target_point: vec3<f32>) -> bool {
    let to = target_point - o;
    let dist = sqrt(dot(to, to));
    let d = to * (1.0 / dist);
    for (var k = 0u; k < params.num_spheres; k++) {
        if sphere_t_by(params.intersect, o, d, spheres[k]) < dist {
            return true;
        }
    }
    return false;
}

@compute @workgroup_size(WG_SIZE)
fn shadows(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = thread_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let hit = hits[i];
    let origin = offset_origin(hit.point, hit.normal);
    for (var w = 0u; w < params.mask_words; w++) {
        // shadows::visibility_word: a missed or dead ray sees no light.
        var word = 0u;
        if hit.sphere != NO_HIT {
            let first = w * 32u;
            let end = min(first + 32u, params.num_lights);
            for (var k = first; k < end; k++) {
                if !occluded(origin, lights[k].position) {
                    word |= 1u << (k - first);
                }
            }
        }
        mask[i * params.mask_words + w] = word;
    }
}

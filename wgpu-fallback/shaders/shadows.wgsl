// Shadow rays (SPEC "Lighting": visibility), as kernels-ptx/src/stages/shadows.rs: one
// bit per light, params.mask_words words per pixel (word w holds lights 32w .. 32w + 31).
// Thread mapping: one thread per tile pixel, all of its words.
//
// Sphere ranges (types.wgsl's SphereRange): the first dispatch (range.begin = 0) starts
// from every light visible and clears the bits of the lights a sphere of its range blocks;
// later dispatches start from the mask and test only the lights still visible. A light is
// visible at the end when no sphere of any range blocks it, as with the whole list.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(3) var<storage, read> lights: array<Light>;
@group(0) @binding(1) var<storage, read> hits: array<Hit>;
@group(0) @binding(4) var<storage, read_write> mask: array<u32>;
@group(0) @binding(5) var<uniform> range: SphereRange;

// shadows::light_occluded_by: whether a sphere of the range blocks the segment from o to
// the light, the hit's own sphere tested first where the light lies behind its tangent
// plane (shadows::likely_occluder; the first range only). The answer does not depend on
// the order. A light the plan proved blocked only by the hit's own sphere (OCCLUDERS_OWN)
// has that sphere tested, in the first range, and no other.
fn occluded(o: vec3<f32>, light: Light, hit: Hit) -> bool {
    let to = light.position - o;
    let dist = sqrt(dot(to, to));
    let d = to * (1.0 / dist);
    if light.occluders == OCCLUDERS_OWN {
        return range.begin == 0u && blocks_by(params.intersect, o, d, spheres[hit.sphere], dist);
    }
    if range.begin == 0u && dot(hit.normal, to) < 0.0
        && blocks_by(params.intersect, o, d, spheres[hit.sphere], dist) {
        return true;
    }
    for (var k = range.begin; k < range.end; k++) {
        if blocks_by(params.intersect, o, d, spheres[k], dist) {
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
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let hit = hits[i];
    let origin = offset_origin(hit.point, hit.normal);
    for (var w = 0u; w < params.mask_words; w++) {
        // shadows::visibility_word: a missed or dead ray sees no light.
        let first = w * 32u;
        let end = min(first + 32u, params.num_lights);
        var word = 0u;
        if range.begin != 0u {
            word = mask[i * params.mask_words + w];
        } else if hit.sphere != NO_HIT {
            // Bits 0 .. end - first (end - first is 1 ..= 32).
            word = 0xffffffffu >> (32u - (end - first));
        }
        for (var k = first; k < end; k++) {
            let bit = 1u << (k - first);
            if (word & bit) != 0u && occluded(origin, lights[k], hit) {
                word &= ~bit;
            }
        }
        mask[i * params.mask_words + w] = word;
    }
}

// Closest intersection through the bounding volume hierarchy (the bvh layout), as
// kernels-ptx/src/stages/bvh.rs closest_hit: nearer child first, the farther pushed with
// its entry t; a hit wins when (t, original index) is lexicographically smaller, and a box
// is skipped only when it starts strictly beyond the best t, so the hit is the naive
// layout's. Thread mapping: one thread per tile pixel, each with its own stack.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(2) var<storage, read> rays: array<Ray>;
@group(0) @binding(3) var<storage, read_write> hits: array<Hit>;
@group(0) @binding(4) var<storage, read> nodes: array<BvhNode>;
@group(0) @binding(5) var<storage, read> leaf_spheres: array<BvhSphere>;
@group(0) @binding(6) var<storage, read> ids: array<u32>;

struct Nearest {
    t: f32,
    sphere: u32,
}

fn closest(o: vec3<f32>, d: vec3<f32>) -> Nearest {
    let inv = vec3<f32>(1.0) / d;
    var best = Nearest(T_NONE, NO_HIT);
    var stack_node: array<u32, BVH_STACK>;
    var stack_t: array<f32, BVH_STACK>;
    var top = 0u;
    let count = arrayLength(&nodes);
    if count == 0u || box_entry(nodes[0], o, inv) >= T_NONE {
        return best;
    }
    var current = 0u;
    var going = true;
    while going {
        let node = nodes[current];
        var next_found = false;
        if node.count > 0u {
            for (var k = node.index; k < node.index + node.count; k++) {
                let t = sphere_t(o, d, bvh_geometry(leaf_spheres[k]));
                let id = ids[k];
                if t < best.t || (t == best.t && best.sphere != NO_HIT && id < best.sphere) {
                    best = Nearest(t, id);
                }
            }
        } else {
            let a = current + 1u;
            let b = node.index;
            let ta = box_entry(nodes[a], o, inv);
            let tb = box_entry(nodes[b], o, inv);
            var near = a;
            var t_near = ta;
            var far = b;
            var t_far = tb;
            if tb < ta {
                near = b;
                t_near = tb;
                far = a;
                t_far = ta;
            }
            if t_far < T_NONE && t_far <= best.t && top < BVH_STACK {
                stack_node[top] = far;
                stack_t[top] = t_far;
                top++;
            }
            if t_near < T_NONE && t_near <= best.t {
                current = near;
                next_found = true;
            }
        }
        while !next_found && top > 0u {
            top--;
            if stack_t[top] <= best.t {
                current = stack_node[top];
                next_found = true;
            }
        }
        going = next_found;
    }
    return best;
}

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
        best = closest(ray.origin, ray.dir);
    }
    // intersect::finish / hit_from, the sphere read by its original index.
    if ray.alive == 0u || best.sphere >= params.num_spheres {
        hits[i] = Hit(vec3<f32>(0.0), T_NONE, vec3<f32>(0.0), NO_HIT);
        return;
    }
    hits[i] = hit_record(ray, best.t, best.sphere, spheres[best.sphere]);
}

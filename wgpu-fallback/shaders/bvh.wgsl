// The bvh layout's walks, as kernels-ptx/src/stages/bvh.rs: prepended to the modules of
// its stages only (intersect_bvh.wgsl, shadows_bvh.wgsl, bounce_fused_bvh.wgsl), each of
// which declares the hierarchy's `nodes`, `leaf_spheres` and `ids` and the original
// `spheres` (those of its entry point's walks bound).

const BVH_STACK: u32 = 32u;

// The leaf-ordered sphere as sphere_t takes it (only centre and radius are read).
fn bvh_geometry(s: BvhSphere) -> Sphere {
    return Sphere(s.center, s.radius, vec3<f32>(0.0), 0.0, 0.0, 0.0, 0.0, 0.0);
}

// bvh::box_entry: where the ray enters the node's box (t >= 0), or T_NONE for a miss.
fn box_entry(node: BvhNode, o: vec3<f32>, inv: vec3<f32>) -> f32 {
    let t0 = (node.min - o) * inv;
    let t1 = (node.max - o) * inv;
    let lo = min(t0, t1);
    let hi = max(t0, t1);
    let near = max(max(lo.x, lo.y), max(lo.z, 0.0));
    let far = min(min(hi.x, hi.y), hi.z);
    if near <= far {
        return near;
    }
    return T_NONE;
}

// The running best: intersect::Nearest { t, sphere }.
struct Nearest {
    t: f32,
    sphere: u32,
}

// The closest hit of the ray (o, d) through the hierarchy: nearer child first, the
// farther pushed with its entry t; a hit wins when (t, original index) is
// lexicographically smaller, and a box is skipped only when it starts strictly beyond the
// best t, so the hit is the naive layout's.
fn bvh_closest(o: vec3<f32>, d: vec3<f32>) -> Nearest {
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

// bvh::occluded: whether a sphere blocks the segment from o to target_point; any hit ends
// the walk.
fn bvh_occluded(o: vec3<f32>, target_point: vec3<f32>) -> bool {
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
                if blocks(o, d, bvh_geometry(leaf_spheres[k]), dist) {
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

// bvh::own_blocks: the one test of a light the plan proved blocked only by the hit's own
// sphere `own` (of the original list), with bvh_occluded's direction, length and test.
fn bvh_own_blocks(o: vec3<f32>, target_point: vec3<f32>, own: u32) -> bool {
    let to = target_point - o;
    let dist = sqrt(dot(to, to));
    let d = to * (1.0 / dist);
    return blocks(o, d, spheres[own], dist);
}

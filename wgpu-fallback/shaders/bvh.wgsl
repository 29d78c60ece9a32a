// Helpers of the bvh layout's two stages (intersect_bvh.wgsl, shadows_bvh.wgsl), as
// kernels-ptx/src/stages/bvh.rs; prepended to those two modules only.

const BVH_STACK: u32 = 32u;

// The leaf-ordered sphere as sphere_t takes it (only centre and radius are read).
fn bvh_geometry(s: BvhSphere) -> Sphere {
    return Sphere(s.center, s.radius, vec3<f32>(0.0), 0.0, 0.0, 0.0, vec2<f32>(0.0));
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

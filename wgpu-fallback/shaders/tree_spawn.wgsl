// The tree's spawn (kernels-ptx/src/stages/tree.rs `spawn`): each entry's children into
// the next queue from its chunk's first child on, the reflected child first, each from the
// offset origin on its side of the surface with its path weight; each node gets the index
// of its first child.
// Thread mapping: one thread per chunk of TREE_CHUNK entries of the tile (the queue).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> rays: array<Ray>;
@group(0) @binding(2) var<storage, read> hits: array<Hit>;
@group(0) @binding(3) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(4) var<storage, read_write> tree: array<Node>;
@group(0) @binding(5) var<storage, read> sums: array<u32>;
@group(0) @binding(6) var<storage, read_write> spawned: array<Ray>;

@compute @workgroup_size(WG_SIZE)
fn tree_spawn(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let j = pixel_index(wg, groups, lid);
    let n = params.tile_width * params.tile_height;
    if j >= tree_chunks(n) {
        return;
    }
    var next = sums[j];
    let end = min(n, (j + 1u) * TREE_CHUNK);
    for (var i = j * TREE_CHUNK; i < end; i++) {
        tree[i].child = next;
        let node = tree[i];
        let ray = rays[i];
        let hit = hits[i];
        let w = tree_path_weight(ray);
        let d = ray.dir;
        let n = hit.normal;
        if node.weights.y > 0.0 {
            let r = unit(d - n * (2.0 * dot(d, n)));
            spawned[next] = Ray(offset_origin(hit.point, n), 1u, r, w * node.weights.y);
            next += 1u;
        }
        if node.weights.z > 0.0 {
            let split = tree_weights(ray, hit);
            if split.refracts {
                spawned[next] = Ray(offset_origin(hit.point, -n), 1u, split.t, w * node.weights.z);
            } else {
                spawned[next] = Ray(hit.point, 0u, d, 0.0);
            }
            next += 1u;
        }
    }
}

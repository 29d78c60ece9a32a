// The tree's split (kernels-ptx/src/stages/tree.rs `split`): each queue entry's node and
// each chunk's children. A child's weight is 0 at the deepest depth and where its path
// weight is at most the cut-off.
// Thread mapping: one thread per chunk of TREE_CHUNK entries of the tile (the queue).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> rays: array<Ray>;
@group(0) @binding(2) var<storage, read> hits: array<Hit>;
@group(0) @binding(3) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(4) var<storage, read_write> tree: array<Node>;
@group(0) @binding(5) var<storage, read_write> sums: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn tree_split(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let j = pixel_index(wg, groups, lid);
    let n = params.tile_width * params.tile_height;
    if j >= tree_chunks(n) {
        return;
    }
    let last = (params.tree_step & TREE_LAST) != 0u;
    var count = 0u;
    let end = min(n, (j + 1u) * TREE_CHUNK);
    for (var i = j * TREE_CHUNK; i < end; i++) {
        let ray = rays[i];
        let split = tree_weights(ray, hits[i]);
        let w = tree_path_weight(ray);
        var weights = split.w;
        if last || w * weights.y <= params.tree_prune {
            weights.y = 0.0;
        }
        if last || w * weights.z <= params.tree_prune {
            weights.z = 0.0;
        }
        count += u32(weights.y > 0.0) + u32(weights.z > 0.0);
        tree[i] = Node(weights, 0u);
    }
    sums[j] = count;
}

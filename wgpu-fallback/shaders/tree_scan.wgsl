// The tree's scan (kernels-ptx/src/stages/tree.rs `scan`): the chunks' children into each
// chunk's first child, the total after the last chunk.
// Thread mapping: one thread.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sums: array<u32>;

@compute @workgroup_size(WG_SIZE)
fn tree_scan(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    if pixel_index(wg, groups, lid) != 0u {
        return;
    }
    let chunks = tree_chunks(params.tile_width * params.tile_height);
    var total = 0u;
    for (var j = 0u; j < chunks; j++) {
        let c = sums[j];
        sums[j] = total;
        total += c;
    }
    sums[chunks] = total;
}

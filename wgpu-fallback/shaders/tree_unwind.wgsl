// The tree's unwind of one depth (kernels-ptx/src/stages/tree.rs `unwind`), in place:
// layer[i] = w_l layer[i] + w_r deeper[reflected] + w_t deeper[transmitted], a child
// read only where its weight is > 0.
// Thread mapping: one thread per queue entry.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> tree: array<Node>;
@group(0) @binding(2) var<storage, read_write> layer: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> deeper: array<vec4<f32>>;

@compute @workgroup_size(WG_SIZE)
fn tree_unwind(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let node = tree[i];
    let w = node.weights;
    var r = vec3<f32>(0.0);
    var t = vec3<f32>(0.0);
    var c = node.child;
    if w.y > 0.0 {
        r = deeper[c].xyz;
        c += 1u;
    }
    if w.z > 0.0 {
        t = deeper[c].xyz;
    }
    let local = layer[i].xyz;
    layer[i] = vec4<f32>(w.x * local + w.y * r + w.z * t, 1.0);
}

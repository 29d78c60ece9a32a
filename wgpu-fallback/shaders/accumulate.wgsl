// Forward accumulation (`--accumulate forward`), as kernels-ptx/src/stages/accumulate.rs:
// the layer composited under the image, whose alpha holds the coverage 1 - w:
// rgb += (1 - cover) (1 - a) layer.rgb, cover += (1 - cover) (1 - a).
// Thread mapping: one thread per tile texel.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read> layer: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> image: array<vec4<f32>>;

@compute @workgroup_size(WG_SIZE)
fn accumulate(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = thread_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let l = layer[i];
    let img = image[i];
    let w = (1.0 - img.w) * (1.0 - l.w);
    image[i] = vec4<f32>(img.x + w * l.x, img.y + w * l.y, img.z + w * l.z, img.w + w);
}

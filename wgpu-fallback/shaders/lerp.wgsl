// Unwinding the layer stack (SPEC "Algorithm 3"), as kernels-ptx/src/stages/lerp.rs:
// image = (1 - a) layer.rgb + a image, alpha of the result 1.
// Thread mapping: one thread per tile texel.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read> layer: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> image: array<vec4<f32>>;

@compute @workgroup_size(WG_SIZE)
fn lerp(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let l = layer[i];
    let img = image[i];
    let a = l.w;
    let b = 1.0 - a;
    image[i] = vec4<f32>(b * l.x + a * img.x, b * l.y + a * img.y, b * l.z + a * img.z, 1.0);
}

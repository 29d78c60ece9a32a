// The 8-bit image (SPEC "Output"), as kernels-ptx/src/stages/quantize.rs: round(clamp(c,
// 0, 1) * 255) per channel, halves away from zero, NaN to 0; r, g, b and an opaque alpha
// packed little-endian into one word, so a quarter of the float image's bytes come back.
// Thread mapping: one thread per tile texel.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> image: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> rgba8: array<u32>;

fn to_u8(c: f32) -> u32 {
    // Comparisons rather than clamp, so that a NaN falls to 0.
    var x = 0.0;
    if c > 0.0 {
        x = 255.0;
        if c < 1.0 {
            x = c * 255.0;
        }
    }
    let whole = u32(x);
    // x >= whole + 1/2 rather than x - whole >= 1/2: the same test (whole + 0.5 is exact
    // below 256), with no subtraction a driver could contract into a fused multiply-add
    // with the product above.
    return whole + select(0u, 1u, x >= f32(whole) + 0.5);
}

@compute @workgroup_size(WG_SIZE)
fn quantize(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = thread_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let t = image[i];
    rgba8[i] = to_u8(t.x) | (to_u8(t.y) << 8u) | (to_u8(t.z) << 16u) | (255u << 24u);
}

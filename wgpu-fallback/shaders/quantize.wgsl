// The 8-bit image (SPEC "Output"), as kernels-ptx/src/stages/quantize.rs: round(clamp(c,
// 0, 1) * 255) per channel, halves away from zero, NaN to 0; r, g, b packed three bytes a
// pixel into little-endian words (`rgb8_word`), the layout of the host's 8-bit image.
// Thread mapping: one thread per output word (dispatched over the tile's texels).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> image: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> rgb8: array<u32>;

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
    let pixels = params.tile_width * params.tile_height;
    if i >= (3u * pixels + 3u) / 4u {
        return;
    }
    var word = 0u;
    for (var k = 0u; k < 4u; k++) {
        let byte = 4u * i + k;
        let pixel = byte / 3u;
        if pixel < pixels {
            let t = image[pixel];
            var c = t.z;
            if byte % 3u == 0u {
                c = t.x;
            } else if byte % 3u == 1u {
                c = t.y;
            }
            word |= to_u8(c) << (8u * k);
        }
    }
    rgb8[i] = word;
}

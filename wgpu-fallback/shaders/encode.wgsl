// The output encoding (`render --encode`, `--exposure`), as kernels-ptx/src/stages/encode.rs:
// each channel times params.exposure, then the sRGB transfer function (IEC 61966-2-1)
// where params.encode is ENCODE_SRGB, in place, before quantize. Not dispatched for the
// default (linear, exposure 1).
// Thread mapping: one thread per tile texel.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> image: array<vec4<f32>>;

const ENCODE_SRGB: u32 = 1u;
// encode::INV_GAMMA, the same f32 literal.
const INV_GAMMA: f32 = 0.41666666;

fn srgb(c: f32) -> f32 {
    if c <= 0.0031308 {
        return 12.92 * c;
    }
    return 1.055 * pow_nonneg(c, INV_GAMMA) - 0.055;
}

fn encode_channel(c: f32) -> f32 {
    let e = c * params.exposure;
    if params.encode == ENCODE_SRGB {
        return srgb(e);
    }
    return e;
}

@compute @workgroup_size(WG_SIZE)
fn encode(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = thread_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let t = image[i];
    image[i] = vec4<f32>(encode_channel(t.x), encode_channel(t.y), encode_channel(t.z), t.w);
}

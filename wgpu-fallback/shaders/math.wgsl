// The helpers more than one stage needs, each a transcription of the kernels-ptx function
// named beside it. WGSL has no imports, so the host prepends this file (after types.wgsl)
// to every stage's module, as kernels-ptx's stages share math.rs and one another's
// functions.

// The tile pixel of a thread. The host dispatches ceil(pixels / WG_SIZE) workgroups as a
// 2-D grid (x at most the adapter's per-dimension limit), read here row by row.
fn thread_index(wg: vec3<u32>, groups: vec3<u32>, lid: u32) -> u32 {
    return (wg.y * groups.x + wg.x) * WG_SIZE + lid;
}

// math::Vec3::normalize: v * (1 / |v|), rather than WGSL's normalize, whose rounding is
// the driver's.
fn unit(v: vec3<f32>) -> vec3<f32> {
    return v * (1.0 / sqrt(dot(v, v)));
}

// math::pow_nonneg: x <= 0 gives 0, where WGSL leaves pow(0, y) undefined.
fn pow_nonneg(x: f32, y: f32) -> f32 {
    if x <= 0.0 {
        return 0.0;
    }
    return pow(x, y);
}

// shadows::offset_origin: p + n eps, eps = 1e-4 max(1, max |p_i|) (SPEC).
fn offset_origin(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let m = max(max(abs(p.x), abs(p.y)), abs(p.z));
    let eps = 1e-4 * max(1.0, m);
    return p + n * eps;
}

// The tree's chunks of a queue of `entries` (kernels-ptx tree::chunks; TREE_CHUNK is set
// from the Rust constant in every module's header, shaders.rs).
fn tree_chunks(entries: u32) -> u32 {
    return (entries + TREE_CHUNK - 1u) / TREE_CHUNK;
}

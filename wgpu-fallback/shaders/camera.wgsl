// Primary rays (SPEC "Camera"), as kernels-ptx/src/stages/camera.rs.
// Thread mapping: one thread per tile pixel, row-major over the tile.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> rays: array<Ray>;

@compute @workgroup_size(WG_SIZE)
fn camera(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = thread_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let px = params.tile_x + i % params.tile_width;
    let py = params.tile_y + i / params.tile_width;
    let sx = (2.0 * (f32(px) + 0.5) / f32(params.width) - 1.0) * params.aspect * params.tan_half_fov;
    let sy = (1.0 - 2.0 * (f32(py) + 0.5) / f32(params.height)) * params.tan_half_fov;
    let dir = unit(params.cam_forward + params.cam_right * sx + params.cam_up * sy);
    rays[i] = Ray(params.cam_origin, 1u, dir, 0.0);
}

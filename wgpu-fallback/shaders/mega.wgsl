// The megakernel (`--pipeline mega`), as kernels-ptx/src/stages/mega.rs: a pixel's whole
// frame in one invocation, the camera ray and every bounce's closest hit, shadow rays,
// lighting and reflection (bounce.wgsl, as kernels-ptx's fused::bounce), composited
// forward as accumulate.wgsl does. The design the paper argues against, kept as a
// comparator. The sphere list is read from storage (the naive layout) and never split into
// ranges: the engine refuses a scene whose loops would pass the driver's budget (loops.rs).
// Thread mapping: one thread per tile pixel; its loop ends when its ray dies.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(2) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(3) var<storage, read> lights: array<Light>;
@group(0) @binding(4) var<storage, read_write> image: array<vec4<f32>>;
// One u32: the bounces (layers) of the frame.
@group(0) @binding(1) var<storage, read> bounces: array<u32>;

// bounce.wgsl's shadow rays walk the sphere list.
fn occluded(o: vec3<f32>, light: Light, hit: Hit) -> bool {
    return list_occluded(o, light, hit);
}

@compute @workgroup_size(WG_SIZE)
fn mega(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = thread_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    // camera.wgsl
    let px = params.tile_x + i % params.tile_width;
    let py = params.tile_y + i / params.tile_width;
    let sx = (2.0 * (f32(px) + 0.5) / f32(params.width) - 1.0) * params.aspect * params.tan_half_fov;
    let sy = (1.0 - 2.0 * (f32(py) + 0.5) / f32(params.height)) * params.tan_half_fov;
    var ray = Ray(params.cam_origin, 1u, unit(params.cam_forward + params.cam_right * sx + params.cam_up * sy), 0.0);
    var img = vec4<f32>(0.0);
    let n = bounces[0];
    for (var b = 0u; b < n; b++) {
        let hit = list_closest(ray);
        let l = shade(ray, hit);
        // accumulate.wgsl
        let w = (1.0 - img.w) * (1.0 - l.w);
        img = vec4<f32>(img.x + w * l.x, img.y + w * l.y, img.z + w * l.z, img.w + w);
        // A miss or a matte sphere ends the ray (every later layer is 0).
        ray = next_ray(ray, hit);
        if ray.alive == 0u {
            break;
        }
    }
    image[i] = img;
}

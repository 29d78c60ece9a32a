// The megakernel (`--pipeline mega`), as kernels-ptx/src/stages/mega.rs: a pixel's whole
// frame in one invocation, the camera ray and every bounce's closest hit, shadow rays,
// lighting and reflection (kernels-ptx's fused::bounce), composited forward as
// accumulate.wgsl does. The design the paper argues against, kept as a comparator. The
// sphere list is read from storage (the naive layout) and never split into ranges: the
// engine refuses a scene whose loops would pass the driver's budget (loops.rs).
// Thread mapping: one thread per tile pixel; its loop ends when its ray dies.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(2) var<storage, read> lights: array<Light>;
@group(0) @binding(3) var<storage, read_write> image: array<vec4<f32>>;
// One u32: the bounces (layers) of the frame.
@group(0) @binding(4) var<storage, read> bounces: array<u32>;

// intersect.wgsl's closest hit over the whole list, ties to the lower index.
fn closest(ray: Ray) -> Hit {
    var best_t = T_NONE;
    var best = NO_HIT;
    for (var k = 0u; k < params.num_spheres; k++) {
        let t = candidate_t(params.intersect, ray.origin, ray.dir, spheres[k], best_t);
        if t < best_t {
            best_t = t;
            best = k;
        }
    }
    if best >= params.num_spheres {
        return Hit(vec3<f32>(0.0), T_NONE, vec3<f32>(0.0), NO_HIT);
    }
    let s = spheres[best];
    let point = ray.origin + ray.dir * best_t;
    var normal = (point - s.center) * (1.0 / s.radius);
    if dot(normal, ray.dir) > 0.0 {
        normal = -normal;
    }
    return Hit(point, best_t, normal, best);
}

// shadows.wgsl's occlusion test over the whole list.
fn occluded(o: vec3<f32>, target_point: vec3<f32>) -> bool {
    let to = target_point - o;
    let dist = sqrt(dot(to, to));
    let d = to * (1.0 / dist);
    for (var k = 0u; k < params.num_spheres; k++) {
        if blocks_by(params.intersect, o, d, spheres[k], dist) {
            return true;
        }
    }
    return false;
}

// lighting.wgsl's texel of a live ray's hit, with each light's shadow ray traced here.
fn shade(ray: Ray, hit: Hit) -> vec4<f32> {
    if hit.sphere >= params.num_spheres {
        return vec4<f32>(params.background, 0.0);
    }
    let s = spheres[hit.sphere];
    let n = hit.normal;
    let v = -ray.dir;
    let origin = offset_origin(hit.point, n);
    var local = s.color * params.ambient;
    for (var k = 0u; k < params.num_lights; k++) {
        let light = lights[k];
        if occluded(origin, light.position) {
            continue;
        }
        let l = unit(light.position - hit.point);
        local += (s.color * light.color) * max(0.0, dot(n, l));
        if s.specular > 0.0 {
            let half_vector = l + v;
            if dot(half_vector, half_vector) > 0.0 {
                let h = unit(half_vector);
                local += light.color * (s.specular * pow_nonneg(dot(n, h), s.shininess));
            }
        }
    }
    return vec4<f32>(local, s.alpha);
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
    var ray = Ray(params.cam_origin, 1u, unit(params.cam_forward + params.cam_right * sx + params.cam_up * sy), 0u);
    var img = vec4<f32>(0.0);
    let n = bounces[0];
    for (var b = 0u; b < n; b++) {
        let hit = closest(ray);
        let l = shade(ray, hit);
        // accumulate.wgsl
        let w = (1.0 - img.w) * (1.0 - l.w);
        img = vec4<f32>(img.x + w * l.x, img.y + w * l.y, img.z + w * l.z, img.w + w);
        // reflect.wgsl: a miss or a matte sphere ends the ray (every later layer is 0).
        if hit.sphere >= params.num_spheres || !(spheres[hit.sphere].alpha > 0.0) {
            break;
        }
        let d = ray.dir;
        let r = unit(d - hit.normal * (2.0 * dot(d, hit.normal)));
        ray = Ray(offset_origin(hit.point, hit.normal), 1u, r, 0u);
    }
    image[i] = img;
}

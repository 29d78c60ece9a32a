// calculateLighting (SPEC "Lighting"), as kernels-ptx/src/stages/lighting.rs: this
// bounce's layer texel, rgb = local colour and a = alpha. A missed ray writes
// [background, 0] (it dies in reflect); a dead ray writes zeros, so later layers add
// nothing to the unwind.
// Thread mapping: one thread per tile pixel.

// false leaves the highlight term out (a pipeline-overridable constant, set where the
// engine makes the pipeline): exact for a scene without a sphere of specular > 0.
override SPECULAR: bool = true;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(3) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(4) var<storage, read> lights: array<Light>;
@group(0) @binding(1) var<storage, read> rays: array<Ray>;
@group(0) @binding(2) var<storage, read> hits: array<Hit>;
@group(0) @binding(5) var<storage, read> mask: array<u32>;
@group(0) @binding(6) var<storage, read_write> layer: array<vec4<f32>>;

@compute @workgroup_size(WG_SIZE)
fn lighting(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let ray = rays[i];
    if ray.alive == 0u {
        layer[i] = vec4<f32>(0.0);
        return;
    }
    let hit = hits[i];
    if hit.sphere >= params.num_spheres {
        layer[i] = vec4<f32>(params.background, 0.0);
        return;
    }
    let s = spheres[hit.sphere];
    let n = hit.normal;
    let v = -ray.dir;
    var local = s.color * params.ambient;
    for (var k = 0u; k < params.num_lights; k++) {
        // shadows::is_visible
        let word = mask[i * params.mask_words + k / 32u];
        if ((word >> (k % 32u)) & 1u) == 0u {
            continue;
        }
        let light = lights[k];
        let l = unit(light.position - hit.point);
        local += (s.color * light.color) * max(0.0, dot(n, l));
        if SPECULAR && s.specular > 0.0 {
            let half_vector = l + v;
            // L = -v leaves no half vector; the lobe is then 0 (as in the reference).
            if dot(half_vector, half_vector) > 0.0 {
                let h = unit(half_vector);
                local += light.color * (s.specular * pow_nonneg(dot(n, h), s.shininess));
            }
        }
    }
    layer[i] = vec4<f32>(local, s.alpha);
}

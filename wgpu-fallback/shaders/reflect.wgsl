// The next bounce's rays (SPEC "Algorithm 1": reflect), as kernels-ptx/src/stages/
// reflect.rs `bounce`: the mirror ray from the offset hit point; a missed or dead ray
// dies, and so does a ray at a matte sphere (alpha 0: its layer weighs the later ones by
// 0, so the image is the same and the later bounces skip the pixel).
// Thread mapping: one thread per tile pixel.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(3) var<storage, read> spheres: array<Sphere>;
@group(0) @binding(2) var<storage, read> hits: array<Hit>;
@group(0) @binding(1) var<storage, read_write> rays: array<Ray>;

@compute @workgroup_size(WG_SIZE)
fn reflect(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    if i >= params.tile_width * params.tile_height {
        return;
    }
    let ray = rays[i];
    let hit = hits[i];
    if ray.alive == 0u || hit.sphere >= params.num_spheres {
        rays[i].alive = 0u;
        return;
    }
    if !(spheres[hit.sphere].alpha > 0.0) {
        rays[i].alive = 0u;
        return;
    }
    let d = ray.dir;
    let n = hit.normal;
    // Renormalised: over many bounces f32 would drift from |r| = 1.
    let r = unit(d - n * (2.0 * dot(d, n)));
    rays[i] = Ray(offset_origin(hit.point, n), 1u, r, 0.0);
}

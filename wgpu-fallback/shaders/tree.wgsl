// The tree's split (kernels-ptx/src/stages/tree.rs), shared by tree_split.wgsl and
// tree_spawn.wgsl: a hit's weights (local, reflected, transmitted) before the cut-off,
// and the transmitted direction.

struct Split {
    w: vec3<f32>,
    // The transmitted direction; `refracts` false under total internal reflection.
    t: vec3<f32>,
    refracts: bool,
}

fn tree_weights(ray: Ray, hit: Hit) -> Split {
    if ray.alive == 0u || hit.sphere >= params.num_spheres {
        return Split(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0), false);
    }
    let s = spheres[hit.sphere];
    if !(s.transmission > 0.0) {
        return Split(vec3<f32>(1.0 - s.alpha, s.alpha, 0.0), vec3<f32>(0.0), false);
    }
    let d = ray.dir;
    let n = hit.normal;
    let kt = s.transmission;
    let local = 1.0 - s.alpha - kt;
    let inside = dot(hit.point - s.center, d) > 0.0;
    var eta = 1.0 / s.ior;
    if inside {
        eta = s.ior;
    }
    let cos_i = -dot(d, n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return Split(vec3<f32>(local, s.alpha + kt, 0.0), vec3<f32>(0.0), false);
    }
    var r0 = (s.ior - 1.0) / (s.ior + 1.0);
    r0 = r0 * r0;
    let root = sqrt(k);
    var c = cos_i;
    if eta > 1.0 {
        c = root;
    }
    let m = 1.0 - c;
    let f = r0 + (1.0 - r0) * (m * m * m * m * m);
    let t = unit(d * eta + n * (eta * cos_i - root));
    return Split(vec3<f32>(local, s.alpha + kt * f, kt * (1.0 - f)), t, true);
}

fn tree_path_weight(ray: Ray) -> f32 {
    if (params.tree_step & TREE_FIRST) != 0u {
        return 1.0;
    }
    return ray.weight;
}

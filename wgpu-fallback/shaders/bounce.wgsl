// One bounce of one pixel, as kernels-ptx/src/stages/fused.rs is over intersect.rs,
// shadows.rs, lighting.rs and reflect.rs: written once for the fused stage
// (bounce_fused.wgsl, bounce_fused_bvh.wgsl) and the megakernel (mega.wgsl), and
// prepended to those modules only. Each of them declares `params`, `spheres` and
// `lights`, and `occluded(o, light, hit)`: the sphere list's walk (list_occluded) or the
// hierarchy's, each testing the hit's own sphere alone for a light the plan proved
// blocked by no other (Light::occluders = OCCLUDERS_OWN). Every function here is the split stage's arithmetic, in its order,
// so a fused bounce computes what intersect, shadows, lighting and reflect compute.

// false leaves the highlight term out, as lighting.wgsl's SPECULAR (set where the engine
// makes the pipeline): exact for a scene without a sphere of specular > 0.
override SPECULAR: bool = true;

// intersect.wgsl's `consider`: the running best (t, sphere) of one ray, ties to the
// lower index (spheres come in index order and only a strictly closer root wins).
fn consider_sphere(best_t: ptr<function, f32>, best: ptr<function, u32>, ray: Ray, s: Sphere, index: u32) {
    let t = candidate_t(params.intersect, ray.origin, ray.dir, s, *best_t);
    if t < *best_t {
        *best_t = t;
        *best = index;
    }
}

// intersect.wgsl's `finish` for a live ray: the hit record, or the miss record.
fn hit_of(ray: Ray, t: f32, sphere: u32) -> Hit {
    if sphere >= params.num_spheres {
        return Hit(vec3<f32>(0.0), T_NONE, vec3<f32>(0.0), NO_HIT);
    }
    return hit_record(ray, t, sphere, spheres[sphere]);
}

// intersect_naive's closest hit over the whole list, read from storage.
fn list_closest(ray: Ray) -> Hit {
    var best_t = T_NONE;
    var best = NO_HIT;
    for (var k = 0u; k < params.num_spheres; k++) {
        consider_sphere(&best_t, &best, ray, spheres[k], k);
    }
    return hit_of(ray, best_t, best);
}

// shadows.wgsl's occlusion test over the whole list, read from storage: the hit's own
// sphere first where the light lies behind its tangent plane (shadows::likely_occluder),
// or alone for a proved light (shadows::light_occluded_by). The answer does not depend on
// the order.
fn list_occluded(o: vec3<f32>, light: Light, hit: Hit) -> bool {
    let to = light.position - o;
    let dist = sqrt(dot(to, to));
    let d = to * (1.0 / dist);
    if light.occluders == OCCLUDERS_OWN {
        return blocks_by(params.intersect, o, d, spheres[hit.sphere], dist);
    }
    if dot(hit.normal, to) < 0.0
        && blocks_by(params.intersect, o, d, spheres[hit.sphere], dist) {
        return true;
    }
    for (var k = 0u; k < params.num_spheres; k++) {
        if blocks_by(params.intersect, o, d, spheres[k], dist) {
            return true;
        }
    }
    return false;
}

// lighting.wgsl's texel of a live ray's hit, each light's visibility bit (shadows.wgsl)
// found here by its shadow ray instead of read from the mask. The first 32 lights' shadow
// rays all run before any shading, as the split pipeline's shadows stage runs them
// (kernels-ptx fused.rs), so that the invocations of a subgroup part at the early exits
// of one stretch of shadow loops instead of again in every light's shading; a light past
// the 32nd is traced when shaded.
fn shade(ray: Ray, hit: Hit) -> vec4<f32> {
    if hit.sphere >= params.num_spheres {
        return vec4<f32>(params.background, 0.0);
    }
    let origin = offset_origin(hit.point, hit.normal);
    var word = 0u;
    for (var k = 0u; k < min(params.num_lights, 32u); k++) {
        if !occluded(origin, lights[k], hit) {
            word |= 1u << k;
        }
    }
    return shade_with_word(ray, hit, word);
}

// `shade` with the first 32 lights' visibility bits given (packet.wgsl finds them).
fn shade_with_word(ray: Ray, hit: Hit, word: u32) -> vec4<f32> {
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
        if k < 32u {
            if ((word >> k) & 1u) == 0u {
                continue;
            }
        } else if occluded(origin, light, hit) {
            continue;
        }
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
    return vec4<f32>(local, s.alpha);
}

// reflect.wgsl: the next bounce's ray, the mirror ray from the offset hit point; a miss
// or a matte sphere (alpha 0) ends the ray.
fn next_ray(ray: Ray, hit: Hit) -> Ray {
    if hit.sphere >= params.num_spheres || !(spheres[hit.sphere].alpha > 0.0) {
        return Ray(ray.origin, 0u, ray.dir, 0.0);
    }
    let d = ray.dir;
    let n = hit.normal;
    // Renormalised: over many bounces f32 would drift from |r| = 1.
    let r = unit(d - n * (2.0 * dot(d, n)));
    return Ray(offset_origin(hit.point, n), 1u, r, 0.0);
}

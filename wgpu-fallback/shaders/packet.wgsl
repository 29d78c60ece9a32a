// Packets: kernels-ptx/src/stages/packet.rs over a subgroup, for the fused bounce over
// the sphere list read from storage (the naive layout's). Prepended to bounce_fused.wgsl's
// module only where the adapter has subgroups (wgpu's SUBGROUP feature).
//
// Before each sphere scan the subgroup bounds its live rays by one cone (camera and
// mirror rays from their origins, shadow rays from the light), each invocation tests one
// sphere against the bound, and a ballot leaves out the spheres every invocation's exact
// test would miss; each invocation then runs its exact test on the rest in index order,
// so the hit and the shadow bits are the full scans'. A subgroup covers 32 spheres a
// round at most (a ballot's first word), whatever its size. packet.rs's plain scan where
// the cone culls little is not here: it was measured on CUDA only.
//
// Every invocation of a subgroup makes the same subgroup calls in the same order: the
// control flow here is uniform across it, and an invocation past the work carries a dead
// ray through them.

// packet.rs `margin`: the bound's slack, relative to the distances involved, for the
// sphere test of params.intersect.
fn packet_margin() -> f32 {
    if params.intersect == INTERSECT_TEXTBOOK {
        return 1.0 / 256.0;
    }
    return 1.0 / 65536.0;
}
// Beyond this a distance's square would leave f32: the bound culls nothing there.
const PACKET_FAR: f32 = 1e18;

struct Cone {
    apex: vec3<f32>,
    reach: f32,
    axis: vec3<f32>,
    cos_t: f32,
    sin_t: f32,
    far: f32,
    span: f32,
    margin: f32,
    wide: bool,
}

// packet::Cone::of: the bound of the live invocations' rays o + t d, t in [0, far]
// (callers make sure one is live).
fn cone_of(live: bool, o: vec3<f32>, d: vec3<f32>, far: f32) -> Cone {
    let b = subgroupBallot(live);
    let n = countOneBits(b.x) + countOneBits(b.y) + countOneBits(b.z) + countOneBits(b.w);
    let apex = subgroupAdd(select(vec3<f32>(0.0), o, live)) * (1.0 / f32(n));
    let reach = subgroupMax(select(0.0, length(o - apex), live));
    let sum = subgroupAdd(select(vec3<f32>(0.0), d, live));
    let axis = sum * (1.0 / sqrt(dot(sum, sum)));
    let sin_t = subgroupMax(select(0.0, length(cross(d, axis)), live));
    let least = subgroupMin(select(1.0, dot(d, axis), live));
    let far_all = subgroupMax(select(0.0, far, live));
    let wide = !(least > 0.0 && sin_t < 1.0 && reach < PACKET_FAR);
    // Where each exact test measures from: the ray's start, or a shadow ray's far end.
    var span = reach;
    if far_all < T_NONE {
        span = max(reach, far_all);
    }
    return Cone(apex, reach, axis, sqrt(max(0.0, 1.0 - sin_t * sin_t)), sin_t, far_all, span, packet_margin(), wide);
}

// packet::Cone::may_meet: false only when no ray of the bound comes within the sphere.
fn may_meet(c: Cone, s: Sphere) -> bool {
    if c.wide {
        return true;
    }
    let v = s.center - c.apex;
    let dist = length(v);
    if !(dist < PACKET_FAR) {
        return true;
    }
    let r = s.radius + c.reach + c.margin * (dist + c.span + s.radius);
    if dist - r > c.far {
        return false;
    }
    let h = dot(v, c.axis);
    let q = length(v - c.axis * h);
    return !(q * c.cos_t - h * c.sin_t > r);
}

// The spheres of this round that the bound may meet, as a mask over the round.
fn round_mask(c: Cone, first: u32, lane: u32, width: u32) -> u32 {
    let k = first + lane;
    var near = false;
    if lane < width && k < params.num_spheres {
        near = may_meet(c, spheres[k]);
    }
    return subgroupBallot(near).x;
}

// packet::closest_hit: list_closest's hit from the spheres the bound may meet.
fn packet_closest(ray: Ray, lane: u32, width: u32) -> Hit {
    let live = ray.alive != 0u;
    var best_t = T_NONE;
    var best = NO_HIT;
    if subgroupAny(live) {
        let c = cone_of(live, ray.origin, ray.dir, T_NONE);
        for (var first = 0u; first < params.num_spheres; first += width) {
            var mask = round_mask(c, first, lane, width);
            while mask != 0u {
                let k = first + countTrailingZeros(mask);
                mask &= mask - 1u;
                if live {
                    consider_sphere(&best_t, &best, ray, spheres[k], k);
                }
            }
        }
    }
    if !live {
        return Hit(vec3<f32>(0.0), T_NONE, vec3<f32>(0.0), NO_HIT);
    }
    return hit_of(ray, best_t, best);
}

// packet::visibility_word: the first 32 lights' bits shade() would find. The hit's own
// sphere (alone for an own-sphere-only light) first, as list_occluded tests it, then each
// light's scan, which ends once every invocation's ray is blocked.
fn packet_word(hit: Hit, lane: u32, width: u32) -> u32 {
    let has = hit.sphere < params.num_spheres;
    let origin = offset_origin(hit.point, hit.normal);
    var word = 0u;
    for (var k = 0u; k < min(params.num_lights, 32u); k++) {
        let light = lights[k];
        let to = light.position - origin;
        let dist = sqrt(dot(to, to));
        let d = to * (1.0 / dist);
        var open = has;
        if has && (light.occluders == OCCLUDERS_OWN || dot(hit.normal, to) < 0.0) {
            open = !blocks_by(params.intersect, origin, d, spheres[hit.sphere], dist);
        }
        if light.occluders != OCCLUDERS_OWN && subgroupAny(open) {
            let c = cone_of(open, light.position, -d, dist);
            for (var first = 0u; first < params.num_spheres; first += width) {
                var mask = round_mask(c, first, lane, width);
                while mask != 0u {
                    let j = first + countTrailingZeros(mask);
                    mask &= mask - 1u;
                    if open {
                        open = !blocks_by(params.intersect, origin, d, spheres[j], dist);
                    }
                }
                if !subgroupAny(open) {
                    break;
                }
            }
        }
        if open {
            word |= 1u << k;
        }
    }
    return word;
}

// packet::packet_pixel: each 32 invocations take an 8x4 block of the tile, blocks row by
// row, where the tile's sides allow; row-major otherwise.
fn packet_pixel(t: u32) -> u32 {
    let w = params.tile_width;
    let h = params.tile_height;
    if w % 8u != 0u || h % 4u != 0u || t >= w * h {
        return t;
    }
    let block = t / 32u;
    let lane = t % 32u;
    let bx = block % (w / 8u);
    let by = block / (w / 8u);
    return (by * 4u + lane / 8u) * w + bx * 8u + lane % 8u;
}

// bounce_fused_naive with the packet's culled scans. Over every pixel in packet order,
// or over the work list's entries (`--compact on`) in their order.
@compute @workgroup_size(WG_SIZE)
fn bounce_fused_packet(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(subgroup_invocation_id) lane: u32,
    @builtin(subgroup_size) size: u32,
) {
    var i = pixel_index(wg, groups, lid);
    if !LISTED_WORK {
        i = packet_pixel(i);
    }
    let ray = ray_of(i);
    let width = min(size, 32u);
    let hit = packet_closest(ray, lane, width);
    let word = packet_word(hit, lane, width);
    if i < params.tile_width * params.tile_height {
        if ray.alive == 0u {
            layer[i] = vec4<f32>(0.0);
        } else {
            layer[i] = shade_with_word(ray, hit, word);
            rays[i] = next_ray(ray, hit);
        }
    }
}

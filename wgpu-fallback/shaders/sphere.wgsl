// The sphere test of --precision f32 (kernels-ptx/src/stages/intersect.rs), each a
// transcription of the Rust function named beside it. The host prepends this file or
// sphere_f64.wgsl (the same functions, widened) to the modules, by Params::test_precision.

// intersect::Setup: f = o - c, b = f.d, c = |f|^2 - r^2, r^2 (before any sqrt or division).
struct Setup {
    f: vec3<f32>,
    b: f32,
    c: f32,
    r2: f32,
}

fn setup(o: vec3<f32>, d: vec3<f32>, s: Sphere) -> Setup {
    let f = o - s.center;
    let r2 = s.radius * s.radius;
    return Setup(f, dot(f, d), dot(f, f) - r2, r2);
}

// intersect::behind: outside and not moving towards the centre, so no root t > 0.
fn behind(k: Setup) -> bool {
    return k.c > 0.0 && k.b >= 0.0;
}

// intersect::root: Ray Tracing Gems ch. 7's discriminant r^2 - |f - (f.d) d|^2; a
// negative (or NaN) discriminant misses, returned as -1.
fn disc_root(d: vec3<f32>, k: Setup) -> f32 {
    let g = k.f - d * k.b;
    let disc = k.r2 - dot(g, g);
    if !(disc >= 0.0) {
        return -1.0;
    }
    return sqrt(disc);
}

// intersect::smallest_positive: the roots c / q and q, the smallest positive, or T_NONE.
fn smallest_positive(k: Setup, root: f32) -> f32 {
    var q: f32;
    if k.b >= 0.0 {
        q = -(k.b + root);
    } else {
        q = -(k.b - root);
    }
    let t0 = k.c / q;
    let t1 = q;
    // Ordered by comparison, not min/max, so a NaN t0 (q = 0) falls out as in Rust.
    var lo = t1;
    var hi = t0;
    if t0 < t1 {
        lo = t0;
        hi = t1;
    }
    if lo > 0.0 {
        return lo;
    }
    if hi > 0.0 {
        return hi;
    }
    return T_NONE;
}

// intersect::sphere_t: the smallest root t > 0, or T_NONE.
fn sphere_t(o: vec3<f32>, d: vec3<f32>, s: Sphere) -> f32 {
    let k = setup(o, d, s);
    if behind(k) {
        return T_NONE;
    }
    return nearest_root(d, k);
}

// intersect::nearest_root: the smallest root t > 0 of a sphere not passed over, or T_NONE.
fn nearest_root(d: vec3<f32>, k: Setup) -> f32 {
    let root = disc_root(d, k);
    if root < 0.0 {
        return T_NONE;
    }
    return smallest_positive(k, root);
}

// intersect::out_of_reach: behind the ray, or its nearest possible root (-b - r, outside)
// no closer than t_max; decided before the discriminant.
fn out_of_reach(k: Setup, radius: f32, t_max: f32) -> bool {
    return behind(k) || (k.c > 0.0 && -k.b - radius >= t_max);
}

// intersect::sphere_t_below: T_NONE early for a sphere out_of_reach of t_max.
fn sphere_t_below(o: vec3<f32>, d: vec3<f32>, s: Sphere, t_max: f32) -> f32 {
    let k = setup(o, d, s);
    if out_of_reach(k, s.radius, t_max) {
        return T_NONE;
    }
    return nearest_root(d, k);
}

// intersect::blocks: a root in 0 < t < dist, the near root compared without dividing.
fn blocks(o: vec3<f32>, d: vec3<f32>, s: Sphere, dist: f32) -> bool {
    let k = setup(o, d, s);
    if out_of_reach(k, s.radius, dist) {
        return false;
    }
    let root = disc_root(d, k);
    if root < 0.0 {
        return false;
    }
    if k.c > 0.0 {
        return k.c < dist * (root - k.b);
    }
    return smallest_positive(k, root) < dist;
}

// intersect::sphere_t_textbook: the textbook quadratic, b^2 - 4ac and (-b -+ sqrt) / 2a,
// kept (--intersect textbook) to show what the robust form buys.
fn sphere_t_textbook(o: vec3<f32>, d: vec3<f32>, s: Sphere) -> f32 {
    let f = o - s.center;
    let a = dot(d, d);
    let b = 2.0 * dot(f, d);
    let c = dot(f, f) - s.radius * s.radius;
    let disc = b * b - 4.0 * a * c;
    if !(disc >= 0.0) {
        return T_NONE;
    }
    let root = sqrt(disc);
    let t0 = (-b - root) / (2.0 * a);
    let t1 = (-b + root) / (2.0 * a);
    if t0 > 0.0 {
        return t0;
    }
    if t1 > 0.0 {
        return t1;
    }
    return T_NONE;
}

// intersect::sphere_t_by: the formulation params.intersect selects (uniform, so the
// branch does not diverge).
fn sphere_t_by(intersect: u32, o: vec3<f32>, d: vec3<f32>, s: Sphere) -> f32 {
    if intersect == INTERSECT_TEXTBOOK {
        return sphere_t_textbook(o, d, s);
    }
    return sphere_t(o, d, s);
}

// intersect::nearest_in_by's candidate: the textbook roots, or sphere_t_below.
fn candidate_t(intersect: u32, o: vec3<f32>, d: vec3<f32>, s: Sphere, t_max: f32) -> f32 {
    if intersect == INTERSECT_TEXTBOOK {
        return sphere_t_textbook(o, d, s);
    }
    return sphere_t_below(o, d, s, t_max);
}

// intersect::blocks_by: blocks, or the textbook root below dist.
fn blocks_by(intersect: u32, o: vec3<f32>, d: vec3<f32>, s: Sphere, dist: f32) -> bool {
    if intersect == INTERSECT_TEXTBOOK {
        return sphere_t_textbook(o, d, s) < dist;
    }
    return blocks(o, d, s, dist);
}

// intersect::hit_from: point, and the normal facing the ray.
fn hit_record(ray: Ray, t: f32, index: u32, s: Sphere) -> Hit {
    let point = ray.origin + ray.dir * t;
    var normal = (point - s.center) * (1.0 / s.radius);
    if dot(normal, ray.dir) > 0.0 {
        normal = -normal;
    }
    return Hit(point, t, normal, index);
}

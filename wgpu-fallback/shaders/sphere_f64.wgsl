// The sphere test of --precision f64: sphere.wgsl's functions under the same names, with
// f = o - c, b, c = |f|^2 - r^2, the roots, the hit point and normal computed in f64
// from the f32 buffers and rounded back (kernels-ptx intersect.rs, the `*_f64`
// functions). The host prepends this file instead of sphere.wgsl by Params::test_precision,
// on adapters with SHADER_F64 only.

fn w3(v: vec3<f32>) -> vec3<f64> {
    return vec3<f64>(f64(v.x), f64(v.y), f64(v.z));
}

// intersect::Setup64.
struct Setup {
    f: vec3<f64>,
    b: f64,
    c: f64,
    r2: f64,
}

fn setup(o: vec3<f32>, d: vec3<f64>, s: Sphere) -> Setup {
    let f = w3(o) - w3(s.center);
    let r = f64(s.radius);
    let r2 = r * r;
    return Setup(f, dot(f, d), dot(f, f) - r2, r2);
}

// intersect::root_f64; a negative (or NaN) discriminant misses, returned as -1.
fn disc_root(d: vec3<f64>, k: Setup) -> f64 {
    let g = k.f - d * k.b;
    let disc = k.r2 - dot(g, g);
    if !(disc >= f64(0.0)) {
        return f64(-1.0);
    }
    return sqrt(disc);
}

// intersect::smallest_positive_f64, rounded to f32 (T_NONE for none).
fn smallest_positive(k: Setup, root: f64) -> f32 {
    var q: f64;
    if k.b >= f64(0.0) {
        q = -(k.b + root);
    } else {
        q = -(k.b - root);
    }
    let t0 = k.c / q;
    let t1 = q;
    var lo = t1;
    var hi = t0;
    if t0 < t1 {
        lo = t0;
        hi = t1;
    }
    if lo > f64(0.0) {
        return f32(lo);
    }
    if hi > f64(0.0) {
        return f32(hi);
    }
    return T_NONE;
}

// intersect::out_of_reach_f64.
fn out_of_reach(k: Setup, radius: f32, t_max: f32) -> bool {
    return k.c > f64(0.0) && (k.b >= f64(0.0) || -k.b - f64(radius) >= f64(t_max));
}

// intersect::sphere_t_below_f64.
fn sphere_t_below(o: vec3<f32>, d32: vec3<f32>, s: Sphere, t_max: f32) -> f32 {
    let d = w3(d32);
    let k = setup(o, d, s);
    if out_of_reach(k, s.radius, t_max) {
        return T_NONE;
    }
    let root = disc_root(d, k);
    if root < f64(0.0) {
        return T_NONE;
    }
    return smallest_positive(k, root);
}

// intersect::sphere_t_by's robust f64 form: no cut-off.
fn sphere_t(o: vec3<f32>, d: vec3<f32>, s: Sphere) -> f32 {
    return sphere_t_below(o, d, s, T_NONE);
}

// intersect::blocks_f64.
fn blocks(o: vec3<f32>, d32: vec3<f32>, s: Sphere, dist32: f32) -> bool {
    let d = w3(d32);
    let k = setup(o, d, s);
    if out_of_reach(k, s.radius, dist32) {
        return false;
    }
    let root = disc_root(d, k);
    if root < f64(0.0) {
        return false;
    }
    let dist = f64(dist32);
    if k.c > f64(0.0) {
        return k.c < dist * (root - k.b);
    }
    var q: f64;
    if k.b >= f64(0.0) {
        q = -(k.b + root);
    } else {
        q = -(k.b - root);
    }
    let t0 = k.c / q;
    let t1 = q;
    var lo = t1;
    var hi = t0;
    if t0 < t1 {
        lo = t0;
        hi = t1;
    }
    if lo > f64(0.0) {
        return lo < dist;
    }
    return hi > f64(0.0) && hi < dist;
}

// intersect::sphere_t_textbook_f64.
fn sphere_t_textbook(o: vec3<f32>, d32: vec3<f32>, s: Sphere) -> f32 {
    let d = w3(d32);
    let f = w3(o) - w3(s.center);
    let a = dot(d, d);
    let b = f64(2.0) * dot(f, d);
    let r = f64(s.radius);
    let c = dot(f, f) - r * r;
    let disc = b * b - f64(4.0) * a * c;
    if !(disc >= f64(0.0)) {
        return T_NONE;
    }
    let root = sqrt(disc);
    let t0 = (-b - root) / (f64(2.0) * a);
    let t1 = (-b + root) / (f64(2.0) * a);
    if t0 > f64(0.0) {
        return f32(t0);
    }
    if t1 > f64(0.0) {
        return f32(t1);
    }
    return T_NONE;
}

fn sphere_t_by(intersect: u32, o: vec3<f32>, d: vec3<f32>, s: Sphere) -> f32 {
    if intersect == INTERSECT_TEXTBOOK {
        return sphere_t_textbook(o, d, s);
    }
    return sphere_t(o, d, s);
}

fn candidate_t(intersect: u32, o: vec3<f32>, d: vec3<f32>, s: Sphere, t_max: f32) -> f32 {
    if intersect == INTERSECT_TEXTBOOK {
        return sphere_t_textbook(o, d, s);
    }
    return sphere_t_below(o, d, s, t_max);
}

fn blocks_by(intersect: u32, o: vec3<f32>, d: vec3<f32>, s: Sphere, dist: f32) -> bool {
    if intersect == INTERSECT_TEXTBOOK {
        return sphere_t_textbook(o, d, s) < dist;
    }
    return blocks(o, d, s, dist);
}

// intersect::hit_from_f64.
fn hit_record(ray: Ray, t: f32, index: u32, s: Sphere) -> Hit {
    let d = w3(ray.dir);
    let point = w3(ray.origin) + d * f64(t);
    var normal = (point - w3(s.center)) * (f64(1.0) / f64(s.radius));
    if dot(normal, d) > f64(0.0) {
        normal = -normal;
    }
    return Hit(vec3<f32>(point), t, vec3<f32>(normal), index);
}

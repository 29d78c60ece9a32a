//! Closest intersection (SPEC "Closest intersection"). The sphere loop is split from the
//! hit record so that the GPU layouts (naive, incremental, hybrid) can feed it spheres
//! from global or shared memory in batches: [`nearest_in`] over each batch, in index
//! order, then [`hit_from`] once.

use crate::math::{sqrt, sqrt_f64, DVec3, Vec3};
use crate::types::{
    Hit, Params, Ray, Sphere, INTERSECT_ROBUST, INTERSECT_TEXTBOOK, NO_HIT, PRECISION_F32,
    PRECISION_F64,
};

/// How a launch tests a ray against a sphere: the root formulation (`Params::intersect`)
/// and the arithmetic (`Params::test_precision`). Every closest-hit and shadow test goes
/// through the `*_by` functions below, which are the one place the two are dispatched
/// on; both are uniform across a launch, so the branches do not diverge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SphereTest {
    pub intersect: u32,
    pub precision: u32,
}

impl SphereTest {
    /// The default: robust roots in f32.
    pub const ROBUST: SphereTest = SphereTest {
        intersect: INTERSECT_ROBUST,
        precision: PRECISION_F32,
    };

    #[inline(always)]
    pub fn of(p: &Params) -> SphereTest {
        SphereTest {
            intersect: p.intersect,
            precision: p.test_precision,
        }
    }

    /// `intersect` in f32.
    #[inline(always)]
    pub const fn f32(intersect: u32) -> SphereTest {
        SphereTest {
            intersect,
            precision: PRECISION_F32,
        }
    }

    #[inline(always)]
    pub fn textbook(self) -> bool {
        self.intersect == INTERSECT_TEXTBOOK
    }

    #[inline(always)]
    fn wide(self) -> bool {
        self.precision == PRECISION_F64
    }
}

/// The best hit so far: ray parameter and sphere index (`NO_HIT`, t = +inf before any).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    pub t: f32,
    pub sphere: u32,
}

impl Nearest {
    pub const NONE: Nearest = Nearest {
        t: f32::INFINITY,
        sphere: NO_HIT,
    };
}

/// The quantities every sphere test starts from, before any square root or division:
/// f = o - c, b = f.d, c = |f|^2 - r^2 (the sign says outside or inside), r^2.
#[derive(Clone, Copy)]
struct Setup {
    f: Vec3,
    b: f32,
    c: f32,
    r2: f32,
}

#[inline(always)]
fn setup(o: Vec3, d: Vec3, s: &Sphere) -> Setup {
    let f = o - Vec3::from_array(s.center);
    let r2 = s.radius * s.radius;
    Setup {
        f,
        b: f.dot(d),
        c: f.length_squared() - r2,
        r2,
    }
}

/// Outside the sphere and not moving towards its centre: no root t > 0. Decided before
/// the discriminant, so most spheres of a scene cost a dozen instructions.
#[inline(always)]
fn behind(k: &Setup) -> bool {
    k.c > 0.0 && k.b >= 0.0
}

/// Ray Tracing Gems ch. 7 (Haines et al.): the discriminant as r^2 - |f - (f.d) d|^2
/// avoids the cancellation of b^2 - c for distant or small spheres. None when the ray
/// misses (a NaN discriminant misses too); else sqrt(disc).
#[inline(always)]
fn root(d: Vec3, k: &Setup) -> Option<f32> {
    let disc = k.r2 - k.f.mul_add(d, -k.b).length_squared();
    if disc >= 0.0 {
        Some(sqrt(disc))
    } else {
        None
    }
}

/// The roots as c / q and q with q = -(b + sign(b) sqrt(disc)), which avoids the
/// cancellation between -b and sqrt(disc); the smallest positive one, or +inf.
#[inline(always)]
fn smallest_positive(k: &Setup, root: f32) -> f32 {
    let q = if k.b >= 0.0 {
        -(k.b + root)
    } else {
        -(k.b - root)
    };
    let t0 = k.c / q;
    let t1 = q;
    let (lo, hi) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
    if lo > 0.0 {
        lo
    } else if hi > 0.0 {
        hi
    } else {
        f32::INFINITY
    }
}

/// Smallest root t > 0 of |o + t d - c|^2 = r^2 (|d| = 1), or +inf when there is none.
#[inline(always)]
pub fn sphere_t(o: Vec3, d: Vec3, s: &Sphere) -> f32 {
    let k = setup(o, d, s);
    match behind(&k) {
        true => f32::INFINITY,
        false => nearest_root(d, &k),
    }
}

/// The smallest root t > 0 of a sphere not passed over, or +inf.
#[inline(always)]
fn nearest_root(d: Vec3, k: &Setup) -> f32 {
    match root(d, k) {
        Some(root) => smallest_positive(k, root),
        None => f32::INFINITY,
    }
}

/// Whether a sphere has no root in 0 < t < `t_max`, decided before its discriminant: it
/// is behind the ray, or its nearest possible root, -b - r from outside, is no closer.
#[inline(always)]
fn out_of_reach(k: &Setup, radius: f32, t_max: f32) -> bool {
    behind(k) || (k.c > 0.0 && -k.b - radius >= t_max)
}

/// [`sphere_t`], or +inf early for a sphere [`out_of_reach`] of `t_max`.
#[inline(always)]
pub fn sphere_t_below(o: Vec3, d: Vec3, s: &Sphere, t_max: f32) -> f32 {
    let k = setup(o, d, s);
    match out_of_reach(&k, s.radius, t_max) {
        true => f32::INFINITY,
        false => nearest_root(d, &k),
    }
}

/// Whether the sphere has a root in 0 < t < `dist` (a shadow ray's occluder test).
/// Outside the sphere the near root c / q (q = sqrt(disc) - b > 0) is compared as
/// c < dist q, so an occluder test never divides; inside, the far root is the one.
#[inline(always)]
pub fn blocks(o: Vec3, d: Vec3, s: &Sphere, dist: f32) -> bool {
    let k = setup(o, d, s);
    if out_of_reach(&k, s.radius, dist) {
        return false;
    }
    let Some(root) = root(d, &k) else {
        return false;
    };
    if k.c > 0.0 {
        return k.c < dist * (root - k.b);
    }
    smallest_positive(&k, root) < dist
}

/// [`nearest_in_by`] with the robust roots.
#[inline(always)]
pub fn nearest_in(ray: &Ray, spheres: &[Sphere], first: u32, best: &mut Nearest) {
    nearest_in_by(SphereTest::ROBUST, ray, spheres, first, best)
}

/// Folds `spheres` (whose first element has index `first`) into `best`, with the sphere
/// test `test`. Strictly closer wins, so visiting batches in index order resolves ties
/// to the lower index.
#[inline(always)]
pub fn nearest_in_by(
    test: SphereTest,
    ray: &Ray,
    spheres: &[Sphere],
    first: u32,
    best: &mut Nearest,
) {
    let o = Vec3::from_array(ray.origin);
    let d = Vec3::from_array(ray.dir);
    for (index, s) in (first..).zip(spheres) {
        let t = sphere_t_below_by(test, o, d, s, best.t);
        if t < best.t {
            best.t = t;
            best.sphere = index;
        }
    }
}

/// The hit record of `best`: point, and the normal facing the ray.
#[inline(always)]
pub fn hit_from(ray: &Ray, best: Nearest, s: &Sphere) -> Hit {
    let o = Vec3::from_array(ray.origin);
    let d = Vec3::from_array(ray.dir);
    let point = o + d * best.t;
    let mut normal = (point - Vec3::from_array(s.center)) * (1.0 / s.radius);
    if normal.dot(d) > 0.0 {
        normal = -normal;
    }
    Hit {
        point: point.to_array(),
        t: best.t,
        normal: normal.to_array(),
        sphere: best.sphere,
    }
}

/// [`hit_from`] with the point and normal computed in f64 and rounded back.
#[inline(always)]
pub fn hit_from_f64(ray: &Ray, best: Nearest, s: &Sphere) -> Hit {
    let o = DVec3::from_f32(ray.origin);
    let d = DVec3::from_f32(ray.dir);
    let point = o.mul_add(d, best.t as f64);
    let mut normal = (point - DVec3::from_f32(s.center)).scale(1.0 / s.radius as f64);
    if normal.dot(d) > 0.0 {
        normal = normal.scale(-1.0);
    }
    Hit {
        point: point.to_f32(),
        t: best.t,
        normal: normal.to_f32(),
        sphere: best.sphere,
    }
}

/// [`hit_from`] or [`hit_from_f64`], as `test` says.
#[inline(always)]
pub fn hit_from_by(test: SphereTest, ray: &Ray, best: Nearest, s: &Sphere) -> Hit {
    if test.wide() {
        hit_from_f64(ray, best, s)
    } else {
        hit_from(ray, best, s)
    }
}

/// What a dead or missing ray records.
pub const NO_HIT_RECORD: Hit = Hit {
    point: [0.0; 3],
    t: f32::INFINITY,
    normal: [0.0; 3],
    sphere: NO_HIT,
};

/// The finished hit of a ray after all spheres were folded into `best`.
#[inline(always)]
pub fn finish(test: SphereTest, ray: &Ray, best: Nearest, spheres: &[Sphere]) -> Hit {
    match spheres.get(best.sphere as usize) {
        Some(s) if ray.alive != 0 => hit_from_by(test, ray, best, s),
        _ => NO_HIT_RECORD,
    }
}

/// [`closest_hit_by`] with the robust roots.
#[inline(always)]
pub fn closest_hit(ray: &Ray, spheres: &[Sphere]) -> Hit {
    closest_hit_by(SphereTest::ROBUST, ray, spheres)
}

/// Closest hit over the whole sphere list (the naive layout, and the CPU backend), with
/// the sphere test `test`.
#[inline(always)]
pub fn closest_hit_by(test: SphereTest, ray: &Ray, spheres: &[Sphere]) -> Hit {
    if ray.alive == 0 {
        return NO_HIT_RECORD;
    }
    let mut best = Nearest::NONE;
    nearest_in_by(test, ray, spheres, 0, &mut best);
    finish(test, ray, best, spheres)
}

/// [`sphere_t`] by the textbook quadratic: disc = b^2 - 4ac, t = (-b -+ sqrt(disc)) / 2a.
/// Kept (`--intersect textbook`) so that the stress suite shows what the robust form
/// buys: here b^2 - 4c cancels for a sphere small against its distance, and -b + sqrt
/// cancels for the far root.
#[inline(always)]
pub fn sphere_t_textbook(o: Vec3, d: Vec3, s: &Sphere) -> f32 {
    let f = o - Vec3::from_array(s.center);
    let a = d.dot(d);
    let b = 2.0 * f.dot(d);
    let c = f.length_squared() - s.radius * s.radius;
    let disc = b * b - 4.0 * a * c;
    if disc.is_nan() || disc < 0.0 {
        return f32::INFINITY;
    }
    let root = sqrt(disc);
    let t0 = (-b - root) / (2.0 * a);
    let t1 = (-b + root) / (2.0 * a);
    if t0 > 0.0 {
        t0
    } else if t1 > 0.0 {
        t1
    } else {
        f32::INFINITY
    }
}

/// [`sphere_t`], [`sphere_t_textbook`] or their f64 forms, as `test` says.
#[inline(always)]
pub fn sphere_t_by(test: SphereTest, o: Vec3, d: Vec3, s: &Sphere) -> f32 {
    match (test.textbook(), test.wide()) {
        (true, false) => sphere_t_textbook(o, d, s),
        (true, true) => sphere_t_textbook_f64(o, d, s),
        (false, false) => sphere_t(o, d, s),
        (false, true) => sphere_t_below_f64(o, d, s, f32::INFINITY),
    }
}

/// The closest-hit loop's candidate: the textbook roots, or [`sphere_t_below`] (each in
/// the precision `test` says).
#[inline(always)]
pub fn sphere_t_below_by(test: SphereTest, o: Vec3, d: Vec3, s: &Sphere, t_max: f32) -> f32 {
    match (test.textbook(), test.wide()) {
        (true, false) => sphere_t_textbook(o, d, s),
        (true, true) => sphere_t_textbook_f64(o, d, s),
        (false, false) => sphere_t_below(o, d, s, t_max),
        (false, true) => sphere_t_below_f64(o, d, s, t_max),
    }
}

/// [`blocks`], its textbook counterpart, or their f64 forms, as `test` says.
#[inline(always)]
pub fn blocks_by(test: SphereTest, o: Vec3, d: Vec3, s: &Sphere, dist: f32) -> bool {
    match (test.textbook(), test.wide()) {
        (true, false) => sphere_t_textbook(o, d, s) < dist,
        (true, true) => sphere_t_textbook_f64(o, d, s) < dist,
        (false, false) => blocks(o, d, s, dist),
        (false, true) => blocks_f64(o, d, s, dist),
    }
}

// The f64 sphere test (`--precision f64`): the same steps as the f32 one above, on f64
// copies of the f32 ray and sphere. What f32 cannot hold is c = |f|^2 - r^2 of a large
// sphere near its surface: |f|^2 and r^2 are both about r^2, and their f32 rounding
// (r^2 2^-24) is far larger than their difference; in f64 it is 2^-29 of that.

/// [`Setup`] in f64.
#[derive(Clone, Copy)]
struct Setup64 {
    f: DVec3,
    b: f64,
    c: f64,
    r2: f64,
}

#[inline(always)]
fn setup_f64(o: Vec3, d: DVec3, s: &Sphere) -> Setup64 {
    let f = DVec3::from_f32(o.to_array()) - DVec3::from_f32(s.center);
    let r = s.radius as f64;
    let r2 = r * r;
    Setup64 {
        f,
        b: f.dot(d),
        c: f.length_squared() - r2,
        r2,
    }
}

/// [`root`] in f64.
#[inline(always)]
fn root_f64(d: DVec3, k: &Setup64) -> Option<f64> {
    let disc = k.r2 - k.f.mul_add(d, -k.b).length_squared();
    if disc >= 0.0 {
        Some(sqrt_f64(disc))
    } else {
        None
    }
}

/// [`smallest_positive`] in f64.
#[inline(always)]
fn smallest_positive_f64(k: &Setup64, root: f64) -> f64 {
    let q = if k.b >= 0.0 {
        -(k.b + root)
    } else {
        -(k.b - root)
    };
    let t0 = k.c / q;
    let t1 = q;
    let (lo, hi) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
    if lo > 0.0 {
        lo
    } else if hi > 0.0 {
        hi
    } else {
        f64::INFINITY
    }
}

/// [`out_of_reach`] in f64.
#[inline(always)]
fn out_of_reach_f64(k: &Setup64, radius: f32, t_max: f32) -> bool {
    k.c > 0.0 && (k.b >= 0.0 || -k.b - radius as f64 >= t_max as f64)
}

/// [`sphere_t_below`] in f64; the root is rounded to f32 (+inf for none).
#[inline(always)]
pub fn sphere_t_below_f64(o: Vec3, d: Vec3, s: &Sphere, t_max: f32) -> f32 {
    let d = DVec3::from_f32(d.to_array());
    let k = setup_f64(o, d, s);
    if out_of_reach_f64(&k, s.radius, t_max) {
        return f32::INFINITY;
    }
    match root_f64(d, &k) {
        Some(root) => smallest_positive_f64(&k, root) as f32,
        None => f32::INFINITY,
    }
}

/// [`blocks`] in f64.
#[inline(always)]
pub fn blocks_f64(o: Vec3, d: Vec3, s: &Sphere, dist: f32) -> bool {
    let d = DVec3::from_f32(d.to_array());
    let k = setup_f64(o, d, s);
    if out_of_reach_f64(&k, s.radius, dist) {
        return false;
    }
    let Some(root) = root_f64(d, &k) else {
        return false;
    };
    let dist = dist as f64;
    if k.c > 0.0 {
        return k.c < dist * (root - k.b);
    }
    smallest_positive_f64(&k, root) < dist
}

/// [`sphere_t_textbook`] in f64.
#[inline(always)]
pub fn sphere_t_textbook_f64(o: Vec3, d: Vec3, s: &Sphere) -> f32 {
    let d = DVec3::from_f32(d.to_array());
    let f = DVec3::from_f32(o.to_array()) - DVec3::from_f32(s.center);
    let a = d.dot(d);
    let b = 2.0 * f.dot(d);
    let r = s.radius as f64;
    let c = f.length_squared() - r * r;
    let disc = b * b - 4.0 * a * c;
    if disc.is_nan() || disc < 0.0 {
        return f32::INFINITY;
    }
    let root = sqrt_f64(disc);
    let t0 = (-b - root) / (2.0 * a);
    let t1 = (-b + root) / (2.0 * a);
    if t0 > 0.0 {
        t0 as f32
    } else if t1 > 0.0 {
        t1 as f32
    } else {
        f32::INFINITY
    }
}

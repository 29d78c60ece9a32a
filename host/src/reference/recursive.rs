//! Algorithm 1 (SPEC.md): the recursive raytracer in f64, single-threaded. It is the oracle
//! every backend is measured against and the paper's sequential baseline.
//!
//! Written on purpose without the strata-kernels stage code (only the host's f64 camera
//! basis is shared), so that a mistake in either shows up as a difference between them.
//! [`render`] finds hits through the bvh layout's hierarchy ([`super::cull`]), which
//! leaves out only spheres a ray cannot hit; [`Search::All`] tests every sphere.

use glam::DVec3;

use crate::bvh::Bvh;
use crate::image_io::Image;
use crate::scene::{gpu::GpuScene, CameraBasis, Scene, Sphere};

/// How hits are found: every sphere tested, or through the hierarchy (same result).
#[derive(Clone, Copy, Debug)]
pub enum Search<'a> {
    All,
    Bvh(&'a Bvh),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    /// Unit length.
    pub dir: DVec3,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub point: DVec3,
    /// Facing normal: points against the ray (flipped for a ray leaving a sphere).
    pub normal: DVec3,
    pub sphere: usize,
}

/// The camera ray through the centre of pixel (px, py), row 0 at the top.
pub fn primary_ray(cam: &CameraBasis, px: u32, py: u32) -> Ray {
    Ray {
        origin: cam.origin,
        dir: cam.direction(px, py),
    }
}

/// Smallest root t > 0 of |o + t d - c|^2 = r^2 for unit `d`, if any.
///
/// Ray Tracing Gems ch. 7: r^2 - |f - (f.d) d|^2 is the discriminant without the
/// cancellation of b^2 - c (which loses every digit for a small sphere far away), and
/// c / q, q pair the roots so neither comes from subtracting nearly equal numbers.
pub fn sphere_t(o: DVec3, d: DVec3, s: &Sphere) -> Option<f64> {
    let f = o - s.center;
    let b = f.dot(d);
    let r2 = s.radius * s.radius;
    let perp = f - b * d;
    let disc = r2 - perp.length_squared();
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let q = -(b + b.signum() * disc.sqrt());
    let c = f.length_squared() - r2;
    // q = 0 only when b = 0 and disc = 0: a grazing ray from the sphere's own surface,
    // whose only root is t = 0, which is not > 0.
    if q == 0.0 {
        return None;
    }
    let (t0, t1) = (c / q, q);
    let (lo, hi) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    if lo > 0.0 {
        Some(lo)
    } else if hi > 0.0 {
        Some(hi)
    } else {
        None
    }
}

/// The closest hit over all spheres; on equal t the lower index wins.
pub fn closest_hit(ray: &Ray, spheres: &[Sphere]) -> Option<Hit> {
    closest_hit_in(ray, spheres, Search::All)
}

/// [`closest_hit`], the spheres searched as `search` says.
pub fn closest_hit_in(ray: &Ray, spheres: &[Sphere], search: Search) -> Option<Hit> {
    let best = match search {
        Search::All => {
            let mut best: Option<(f64, usize)> = None;
            for (i, s) in spheres.iter().enumerate() {
                if let Some(t) = sphere_t(ray.origin, ray.dir, s) {
                    if best.is_none_or(|(bt, _)| t < bt) {
                        best = Some((t, i));
                    }
                }
            }
            best
        }
        Search::Bvh(bvh) => super::cull::closest(ray.origin, ray.dir, bvh, spheres),
    };
    let (t, i) = best?;
    let s = &spheres[i];
    let point = ray.origin + t * ray.dir;
    let mut normal = unit_normal(point, s);
    if normal.dot(ray.dir) > 0.0 {
        normal = -normal;
    }
    Some(Hit {
        t,
        point,
        normal,
        sphere: i,
    })
}

/// The outward unit normal at `point`, a hit on `s`. (p - c) / r is that to within
/// rounding while p lies on the sphere to within rounding of r, and is kept there so the
/// images stay as they were; a hit computed from far away lies off a small sphere by more
/// than its radius (a ray from 1e18 reaches a radius-1e-3 sphere 100 units off in f64),
/// and (p - c) / r is then far from unit length, which lets the shading leave its bound:
/// there the vector is normalised.
pub fn unit_normal(point: DVec3, s: &Sphere) -> DVec3 {
    let n = (point - s.center) / s.radius;
    let len2 = n.length_squared();
    if (len2 - 1.0).abs() <= UNIT_SLACK {
        n
    } else {
        n / len2.sqrt()
    }
}

/// How far |(p - c) / r|^2 may stray from 1 before [`unit_normal`] normalises: far above
/// the rounding of a hit on the sphere (about 2^-52 (|p| / r)), far below a visible error.
const UNIT_SLACK: f64 = 1.0 / (1u64 << 30) as f64;

/// SPEC's secondary-ray origin: p + n eps with eps relative to the point's magnitude.
pub fn offset_origin(p: DVec3, n: DVec3) -> DVec3 {
    let eps = 1e-4 * p.abs().max_element().max(1.0);
    p + n * eps
}

/// Whether the light at `light` is seen from the offset origin `from`: no sphere hit at
/// 0 < t < |light - from|.
pub fn light_visible(from: DVec3, light: DVec3, spheres: &[Sphere]) -> bool {
    light_visible_in(from, light, spheres, Search::All)
}

/// [`light_visible`], the spheres searched as `search` says.
pub fn light_visible_in(from: DVec3, light: DVec3, spheres: &[Sphere], search: Search) -> bool {
    let to = light - from;
    let dist = to.length();
    let d = to / dist;
    match search {
        Search::All => spheres
            .iter()
            .all(|s| sphere_t(from, d, s).is_none_or(|t| t >= dist)),
        Search::Bvh(bvh) => super::cull::clear(from, d, dist, bvh, spheres),
    }
}

/// Blinn-Phong specular factor max(0, n.h)^shininess, with the conventions the kernels
/// share: a base <= 0 gives 0 (whatever pow(0, y) would say), and so does a missing half
/// vector (L = -v).
pub fn specular_lobe(n: DVec3, l: DVec3, v: DVec3, shininess: f64) -> f64 {
    let half = l + v;
    if half.length_squared() == 0.0 {
        return 0.0;
    }
    let nh = n.dot(half.normalize());
    if nh <= 0.0 {
        0.0
    } else {
        nh.powf(shininess)
    }
}

/// calculateLighting (SPEC "Lighting"): the local colour at `hit` seen along `ray`.
pub fn local_color(scene: &Scene, ray: &Ray, hit: &Hit) -> DVec3 {
    local_color_in(scene, Search::All, ray, hit)
}

fn local_color_in(scene: &Scene, search: Search, ray: &Ray, hit: &Hit) -> DVec3 {
    let s = &scene.spheres[hit.sphere];
    let (p, n, v) = (hit.point, hit.normal, -ray.dir);
    let from = offset_origin(p, n);
    let mut local = s.color * scene.ambient;
    for light in &scene.lights {
        if !light_visible_in(from, light.position, &scene.spheres, search) {
            continue;
        }
        let l = (light.position - p).normalize();
        local += s.color * light.color * n.dot(l).max(0.0);
        local += s.specular * light.color * specular_lobe(n, l, v, s.shininess);
    }
    local
}

/// The mirror ray at `hit`, from the offset origin.
pub fn reflect(ray: &Ray, hit: &Hit) -> Ray {
    let d = ray.dir;
    let n = hit.normal;
    Ray {
        origin: offset_origin(hit.point, n),
        // Renormalised so a long chain of bounces keeps |d| = 1 (exact arithmetic would).
        dir: (d - 2.0 * d.dot(n) * n).normalize(),
    }
}

/// trace(ray, b) of Algorithm 1: `bounces_left` reflections (or transmissions) may still
/// follow this ray; a transparent sphere's hit traces both children, a tree of depth b.
pub fn trace(scene: &Scene, ray: &Ray, bounces_left: i64) -> DVec3 {
    trace_in(scene, Search::All, ray, bounces_left)
}

/// [`trace`], the spheres searched as `search` says.
pub fn trace_in(scene: &Scene, search: Search, ray: &Ray, bounces_left: i64) -> DVec3 {
    if bounces_left <= -1 {
        return DVec3::ZERO;
    }
    let Some(hit) = closest_hit_in(ray, &scene.spheres, search) else {
        return scene.background;
    };
    let s = &scene.spheres[hit.sphere];
    let local = local_color_in(scene, search, ray, &hit);
    if s.is_glass() {
        // The tree (docs/spec.md, "Transmission"): each child only where it weighs > 0.
        let w = super::refract::split_at(s, ray, &hit);
        let mut c = w.local * local;
        if w.reflect > 0.0 {
            c += w.reflect * trace_in(scene, search, &reflect(ray, &hit), bounces_left - 1);
        }
        if let Some(dir) = w.refracted.filter(|_| w.transmit > 0.0) {
            let through = super::refract::transmitted(&hit, dir);
            c += w.transmit * trace_in(scene, search, &through, bounces_left - 1);
        }
        return c;
    }
    // An opaque sphere: the chain of SPEC's Algorithm 1, exactly as without transmission.
    let a = s.alpha;
    // A mirror-free sphere needs no reflected ray: its weight is exactly 0 (and skipping it
    // keeps a 1024-bounce scene of matte spheres cheap).
    if a == 0.0 {
        return local;
    }
    let reflected = trace_in(scene, search, &reflect(ray, &hit), bounces_left - 1);
    (1.0 - a) * local + a * reflected
}

/// The whole image, `bounces` reflections after the primary hit (the scene's max_bounces
/// or the CLI's override), hits found through the hierarchy.
pub fn render(scene: &Scene, bounces: u32) -> Image {
    let bvh = GpuScene::new(scene, bounces).bvh();
    render_in(scene, bounces, Search::Bvh(&bvh))
}

/// [`render`], the spheres searched as `search` says.
pub fn render_in(scene: &Scene, bounces: u32, search: Search) -> Image {
    let cam = CameraBasis::new(scene);
    let mut image = Image::new(scene.width, scene.height);
    for py in 0..scene.height {
        for px in 0..scene.width {
            let c = trace_in(scene, search, &primary_ray(&cam, px, py), bounces as i64);
            image.set(px, py, [c.x as f32, c.y as f32, c.z as f32]);
        }
    }
    image
}

//! Camera, intersection, lighting and reflection against hand-computed values, each case
//! run on both the f64 reference functions and the f32 kernel stages.
mod common;

use common::*;
use glam::DVec3;
use strata::reference::recursive as rf;
use strata::scene::{gpu::GpuScene, CameraBasis, Scene, Sphere};
use strata_kernels::math::Vec3;
use strata_kernels::{camera, intersect, lighting, reflect, shadows, Ray, NO_HIT};

fn k3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn kray(o: DVec3, d: DVec3) -> Ray {
    Ray {
        origin: k3(o),
        alive: 1,
        dir: k3(d.normalize()),
        weight: 0.0,
    }
}

fn rray(o: DVec3, d: DVec3) -> rf::Ray {
    rf::Ray {
        origin: o,
        dir: d.normalize(),
    }
}

fn close64(a: DVec3, b: DVec3, tol: f64) {
    assert!((a - b).abs().max_element() <= tol, "{a} vs {b}");
}

fn close32(a: [f32; 3], b: DVec3, tol: f64) {
    let a = DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    assert!((a - b).abs().max_element() <= tol, "{a} vs {b}");
}

/// Both paths: (t, sphere, point, normal) of the closest hit, or None.
type Found = Option<(f64, usize, DVec3, DVec3)>;

fn hit_both(o: DVec3, d: DVec3, spheres: &[Sphere]) -> (Found, Found) {
    let r = rf::closest_hit(&rray(o, d), spheres).map(|h| (h.t, h.sphere, h.point, h.normal));
    let gpu = GpuScene::new(&axis_scene(1, 1, spheres.to_vec(), vec![]), 0);
    let h = intersect::closest_hit(&kray(o, d), &gpu.spheres);
    let k = (h.sphere != NO_HIT).then(|| {
        let f = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        (h.t as f64, h.sphere as usize, f(h.point), f(h.normal))
    });
    (r, k)
}

fn expect_hit(found: (Found, Found), t: f64, index: usize, normal: DVec3) {
    for (name, f, tol) in [("f64", found.0, 1e-12), ("f32", found.1, 1e-5)] {
        let (ht, hi, _, hn) = f.unwrap_or_else(|| panic!("{name}: expected a hit"));
        assert!((ht - t).abs() <= tol * t.max(1.0), "{name}: t {ht} vs {t}");
        assert_eq!(hi, index, "{name}: sphere");
        assert!(
            (hn - normal).abs().max_element() <= tol,
            "{name}: n {hn} vs {normal}"
        );
    }
}

fn expect_miss(found: (Found, Found)) {
    assert_eq!(found.0, None, "f64");
    assert_eq!(found.1, None, "f32");
}

fn grey(c: DVec3, r: f64) -> Sphere {
    sphere(c, r, v(0.5, 0.5, 0.5), 0.0)
}

// ---- camera ----

#[test]
fn camera_corners_and_centre_non_square() {
    // 5x3 image, fov 90 (tan = 1), aspect 5/3, looking +z with y up: right = f x up =
    // (-1, 0, 0), up = (0, 1, 0). Pixel (0, 0): sx = (1/5 - 1) 5/3 = -4/3, sy = 2/3, so
    // d = (4, 2, 3) / sqrt(29); pixel (4, 2) mirrors it; pixel (2, 1) is f itself.
    let scene = axis_scene(5, 3, vec![grey(v(0.0, 0.0, 5.0), 1.0)], vec![]);
    let s29 = 29f64.sqrt();
    let cases = [
        (0, 0, v(4.0, 2.0, 3.0) / s29),
        (4, 0, v(-4.0, 2.0, 3.0) / s29),
        (0, 2, v(4.0, -2.0, 3.0) / s29),
        (4, 2, v(-4.0, -2.0, 3.0) / s29),
        (2, 1, v(0.0, 0.0, 1.0)),
    ];
    let cam = CameraBasis::new(&scene);
    let p = GpuScene::new(&scene, 0).params;
    for (px, py, want) in cases {
        let r = rf::primary_ray(&cam, px, py);
        close64(r.dir, want, 1e-15);
        assert_eq!(r.origin, DVec3::ZERO);
        let k = camera::primary_ray(&p, px, py);
        close32(k.dir, want, 1e-6);
        assert_eq!(k.alive, 1);
    }
}

#[test]
fn camera_basis_from_an_oblique_position() {
    // Looking from (0, 3, -4) at the origin: f = (0, -0.6, 0.8), f x up = (-0.8, 0, 0), so
    // r = (-1, 0, 0) and u = r x f = (0, 0.8, 0.6): up is tilted, not (0, 1, 0). The
    // centre pixel of a 3x3 image is f; its right neighbour has sx = 2/3 tan(30 deg), and
    // the pixel above it sy = 2/3 tan(30 deg).
    let mut scene = axis_scene(3, 3, vec![grey(v(0.0, 0.0, 0.0), 1.0)], vec![]);
    scene.camera.position = v(0.0, 3.0, -4.0);
    scene.camera.look_at = v(0.0, 0.0, 0.0);
    scene.camera.fov_y_deg = 60.0;
    let f = v(0.0, -0.6, 0.8);
    let (r, u) = (v(-1.0, 0.0, 0.0), v(0.0, 0.8, 0.6));
    let s = 2.0 / 3.0 * (30f64).to_radians().tan();
    let right = (f + s * r).normalize();
    let above = (f + s * u).normalize();
    let cam = CameraBasis::new(&scene);
    let p = GpuScene::new(&scene, 0).params;
    close64(rf::primary_ray(&cam, 1, 1).dir, f, 1e-15);
    close64(rf::primary_ray(&cam, 2, 1).dir, right, 1e-15);
    close32(camera::primary_ray(&p, 1, 1).dir, f, 1e-6);
    close32(camera::primary_ray(&p, 2, 1).dir, right, 1e-6);
    close64(rf::primary_ray(&cam, 1, 0).dir, above, 1e-15);
    close32(camera::primary_ray(&p, 1, 0).dir, above, 1e-6);
}

// ---- intersection ----

#[test]
fn hit_from_outside() {
    let s = [grey(v(0.0, 0.0, 5.0), 1.0)];
    expect_hit(
        hit_both(v(0.0, 0.0, 0.0), v(0.0, 0.0, 1.0), &s),
        4.0,
        0,
        v(0.0, 0.0, -1.0),
    );
}

#[test]
fn hit_from_inside_has_flipped_normal() {
    // Origin inside (0.5 off the centre of a radius-2 sphere): only the far root is > 0,
    // and the outward normal there faces along the ray, so it is flipped.
    let s = [grey(v(0.0, 0.0, 0.0), 2.0)];
    let t = 3.75f64.sqrt();
    let outward = v(0.5, 0.0, t) / 2.0;
    expect_hit(
        hit_both(v(0.5, 0.0, 0.0), v(0.0, 0.0, 1.0), &s),
        t,
        0,
        -outward,
    );
}

#[test]
fn tangent_hits_and_near_misses() {
    // Every number here is exact in f32 and f64: the discriminant is exactly 0.
    let o = v(0.0, 0.0, 0.0);
    let d = v(0.0, 0.0, 1.0);
    expect_hit(
        hit_both(o, d, &[grey(v(0.0, 1.0, 5.0), 1.0)]),
        5.0,
        0,
        v(0.0, -1.0, 0.0),
    );
    expect_miss(hit_both(o, d, &[grey(v(0.0, 1.0, 5.0), 0.999)]));
    expect_miss(hit_both(o, d, &[grey(v(3.0, 0.0, 5.0), 1.0)]));
}

#[test]
fn sphere_behind_the_ray_is_missed() {
    let d = v(0.0, 0.0, 1.0);
    expect_miss(hit_both(
        v(0.0, 0.0, 0.0),
        d,
        &[grey(v(0.0, 0.0, -5.0), 1.0)],
    ));
    // Just past the far side: both roots negative.
    expect_miss(hit_both(
        v(0.0, 0.0, 1.5),
        d,
        &[grey(v(0.0, 0.0, 0.0), 1.0)],
    ));
}

#[test]
fn tie_goes_to_the_lower_index() {
    // Two different spheres whose near roots are both exactly t = 4.
    let a = grey(v(0.0, 0.0, 5.0), 1.0);
    let b = grey(v(0.0, 0.0, 6.0), 2.0);
    let (o, d) = (v(0.0, 0.0, 0.0), v(0.0, 0.0, 1.0));
    expect_hit(hit_both(o, d, &[a, b]), 4.0, 0, v(0.0, 0.0, -1.0));
    expect_hit(hit_both(o, d, &[b, a]), 4.0, 0, v(0.0, 0.0, -1.0));
    // And the nearer sphere wins whatever its index.
    let c = grey(v(0.0, 0.0, 3.0), 1.0);
    expect_hit(hit_both(o, d, &[a, c]), 2.0, 1, v(0.0, 0.0, -1.0));
}

/// The textbook quadratic: disc = b^2 - c, t = -b -+ sqrt(disc).
fn naive_quadratic_f64(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    let f = o - c;
    let b = f.dot(d);
    let disc = b * b - (f.dot(f) - r * r);
    (disc >= 0.0).then(|| -b - disc.sqrt())
}

fn naive_quadratic_f32(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let f = o - c;
    let b = f.dot(d);
    let disc = b * b - (f.dot(f) - r * r);
    (disc >= 0.0).then(|| -b - disc.sqrt())
}

#[test]
fn far_small_sphere_is_robust() {
    // A radius-0.1 sphere at distance D seen by rays offset h from its centre: the true
    // discriminant r^2 - h^2 is far below the rounding of D^2 (f64: D = 1e8, ulp(D^2) = 2;
    // f32: D = 1e3, ulp(D^2) = 0.0625), so b^2 - c says "tangent" to every ray, hit or
    // miss; r^2 - |f - (f.d) d|^2 does not.
    let r: f64 = 0.1;
    for h in [0.0, 0.03, 0.05, 0.09, 0.11, 0.15, 0.2, 0.5] {
        let truth = (h < r).then(|| (r * r - h * h).sqrt());
        // f64 reference
        let (d64, o64) = (1e8, v(h, 0.0, 0.0));
        let s = grey(v(0.0, 0.0, d64), r);
        let got = rf::sphere_t(o64, v(0.0, 0.0, 1.0), &s);
        match truth {
            Some(half) => {
                let t = got.unwrap_or_else(|| panic!("f64 h={h}: missed"));
                assert!((t - (d64 - half)).abs() <= 1e-7, "f64 h={h}: {t}");
            }
            None => assert_eq!(got, None, "f64 h={h}"),
        }
        // f32 kernel
        let d32 = 1e3f32;
        let ks = GpuScene::new(
            &axis_scene(1, 1, vec![grey(v(0.0, 0.0, 1e3), r)], vec![]),
            0,
        )
        .spheres[0];
        let got = intersect::sphere_t(Vec3::new(h as f32, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0), &ks);
        match truth {
            Some(half) => {
                let want = d32 as f64 - half;
                assert!(
                    (got as f64 - want).abs() <= 1e-3,
                    "f32 h={h}: {got} vs {want}"
                );
            }
            None => assert_eq!(got, f32::INFINITY, "f32 h={h}"),
        }
    }
    // The case is genuinely hard: the textbook formula calls clear misses hits (f32: h =
    // 0.15, as 1e6 + 0.0225 - 0.01 rounds to 1e6 = b^2).
    assert!(naive_quadratic_f64(v(0.2, 0.0, 0.0), v(0.0, 0.0, 1.0), v(0.0, 0.0, 1e8), r).is_some());
    assert!(naive_quadratic_f32(
        Vec3::new(0.15, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.0, 0.0, 1e3),
        0.1
    )
    .is_some());
}

// ---- lighting ----

/// Unit sphere at the origin, colour (0.5, 0.25, 1), specular 0.5, shininess 2, seen
/// along +z from (0, 0, -5): p = (0, 0, -1), n = v = (0, 0, -1). Light at (0, 4, -4) with
/// colour (1, 0.5, 2): L = (0, 0.8, -0.6), n.L = 0.6, H = (0, 1, -2) / sqrt 5,
/// (n.H)^2 = 0.8. Ambient (0.1, 0.2, 0.3):
///   ambient  (0.05, 0.05, 0.3)
///   diffuse  (0.5, 0.25, 1) (1, 0.5, 2) 0.6 = (0.3, 0.075, 1.2)
///   specular 0.5 (1, 0.5, 2) 0.8            = (0.4, 0.2, 0.8)
fn lit_scene(extra: Vec<Sphere>) -> Scene {
    let mut spheres = vec![shiny(
        sphere(v(0.0, 0.0, 0.0), 1.0, v(0.5, 0.25, 1.0), 0.0),
        0.5,
        2.0,
    )];
    spheres.extend(extra);
    let mut scene = axis_scene(
        1,
        1,
        spheres,
        vec![light(v(0.0, 4.0, -4.0), v(1.0, 0.5, 2.0))],
    );
    scene.ambient = v(0.1, 0.2, 0.3);
    scene
}

const AMBIENT: DVec3 = DVec3::new(0.05, 0.05, 0.3);
const FULL: DVec3 = DVec3::new(0.75, 0.325, 2.3);

fn shade_both(scene: &Scene) -> (DVec3, [f32; 3]) {
    let (o, d) = (v(0.0, 0.0, -5.0), v(0.0, 0.0, 1.0));
    let ray = rray(o, d);
    let hit = rf::closest_hit(&ray, &scene.spheres).expect("f64 hit");
    assert_eq!(hit.sphere, 0);
    let r = rf::local_color(scene, &ray, &hit);

    let gpu = GpuScene::new(scene, 0);
    let kr = kray(o, d);
    let kh = intersect::closest_hit(&kr, &gpu.spheres);
    assert_eq!(kh.sphere, 0);
    let mask = [shadows::visibility_word(&kh, &gpu.spheres, &gpu.lights)];
    let t = lighting::shade(&gpu.params, &kr, &kh, &gpu.spheres, &gpu.lights, &mask);
    assert_eq!(t[3], 0.0, "alpha");
    (r, [t[0], t[1], t[2]])
}

#[test]
fn lighting_diffuse_ambient_specular() {
    let (r, k) = shade_both(&lit_scene(vec![]));
    close64(r, FULL, 1e-12);
    close32(k, FULL, 1e-6);
}

#[test]
fn lighting_shadowed_light() {
    // A blocker halfway along the segment from p to the light.
    let (r, k) = shade_both(&lit_scene(vec![grey(v(0.0, 2.0, -2.5), 0.5)]));
    close64(r, AMBIENT, 1e-12);
    close32(k, AMBIENT, 1e-6);
}

#[test]
fn lighting_sphere_beyond_the_light_casts_no_shadow() {
    // On the same line but past the light: only 0 < t < distance counts.
    let (r, k) = shade_both(&lit_scene(vec![grey(v(0.0, 8.0, -7.0), 0.5)]));
    close64(r, FULL, 1e-12);
    close32(k, FULL, 1e-6);
}

#[test]
fn lighting_light_behind_the_surface() {
    // The light behind the sphere: its own body blocks the shadow ray, and n.L < 0 and
    // n.H < 0 would give 0 anyway.
    let mut scene = lit_scene(vec![]);
    scene.lights[0].position = v(0.0, 0.0, 5.0);
    let (r, k) = shade_both(&scene);
    close64(r, AMBIENT, 1e-12);
    close32(k, AMBIENT, 1e-6);
}

#[test]
fn specular_edge_conventions() {
    let n = v(0.0, 0.0, -1.0);
    // L = -v: no half vector, no lobe (a NaN otherwise).
    assert_eq!(
        rf::specular_lobe(n, v(0.0, 0.0, -1.0), v(0.0, 0.0, 1.0), 8.0),
        0.0
    );
    // n.h <= 0: 0, even for a shininess where pow(negative, y) would be NaN.
    assert_eq!(
        rf::specular_lobe(n, v(0.0, 0.0, 1.0), v(0.6, 0.0, 0.8), 2.5),
        0.0
    );
    assert!((rf::specular_lobe(n, v(0.0, 0.0, -1.0), v(0.0, 0.0, -1.0), 7.0) - 1.0).abs() < 1e-15);
    assert_eq!(strata_kernels::math::pow_nonneg(0.0, 2.5), 0.0);
    assert_eq!(strata_kernels::math::pow_nonneg(-0.5, 2.5), 0.0);
}

// ---- reflection ----

#[test]
fn reflection_direction_and_offset_origin() {
    // Unit sphere at the origin hit at p = (0.6, 0, -0.8) by a +z ray: n = p, d.n = -0.8,
    // r = d + 1.6 n = (0.96, 0, -0.28); eps = 1e-4 (|p| components < 1), p' = p + 1e-4 n.
    let s = [grey(v(0.0, 0.0, 0.0), 1.0)];
    let (o, d) = (v(0.6, 0.0, -5.0), v(0.0, 0.0, 1.0));
    let want_dir = v(0.96, 0.0, -0.28);
    let want_origin = v(0.6, 0.0, -0.8) * (1.0 + 1e-4);

    let ray = rray(o, d);
    let hit = rf::closest_hit(&ray, &s).unwrap();
    let r = rf::reflect(&ray, &hit);
    close64(r.dir, want_dir, 1e-12);
    close64(r.origin, want_origin, 1e-12);

    let gpu = GpuScene::new(&axis_scene(1, 1, s.to_vec(), vec![]), 0);
    let kr = kray(o, d);
    let kh = intersect::closest_hit(&kr, &gpu.spheres);
    let k = reflect::reflect(&kr, &kh);
    assert_eq!(k.alive, 1);
    close32(k.dir, want_dir, 1e-6);
    close32(k.origin, want_origin, 1e-6);
}

#[test]
fn offset_scales_with_the_point() {
    // At p = (0, 0, 999) the eps is 1e-4 * 999: p' = (0, 0, 999 - 0.0999).
    let s = [grey(v(0.0, 0.0, 1000.0), 1.0)];
    let (o, d) = (v(0.0, 0.0, 0.0), v(0.0, 0.0, 1.0));
    let want = v(0.0, 0.0, 999.0 - 0.0999);
    let ray = rray(o, d);
    let r = rf::reflect(&ray, &rf::closest_hit(&ray, &s).unwrap());
    close64(r.origin, want, 1e-9);
    close64(r.dir, v(0.0, 0.0, -1.0), 1e-15);
    close64(
        rf::offset_origin(v(0.5, -0.2, 0.1), v(0.0, 1.0, 0.0)),
        v(0.5, -0.1999, 0.1),
        1e-15,
    );

    let gpu = GpuScene::new(&axis_scene(1, 1, s.to_vec(), vec![]), 0);
    let kr = kray(o, d);
    let k = reflect::reflect(&kr, &intersect::closest_hit(&kr, &gpu.spheres));
    close32(k.origin, want, 1e-4);
    close32(k.dir, v(0.0, 0.0, -1.0), 1e-7);
}

#[test]
fn missed_ray_dies_in_reflect() {
    let gpu = GpuScene::new(
        &axis_scene(1, 1, vec![grey(v(0.0, 0.0, -5.0), 1.0)], vec![]),
        0,
    );
    let kr = kray(v(0.0, 0.0, 0.0), v(0.0, 0.0, 1.0));
    let kh = intersect::closest_hit(&kr, &gpu.spheres);
    assert_eq!(kh.sphere, NO_HIT);
    assert_eq!(reflect::reflect(&kr, &kh).alive, 0);
}

#[test]
fn likely_occluder_first_leaves_every_visibility_bit_unchanged() {
    // The shadow stage tests the hit's own sphere first where the light is behind it; an
    // any-hit answer does not depend on the order, so every bit of every bounce must be
    // the plain scan's. The scenes have lights behind most spheres' far sides.
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/");
    let (mut tested, mut first_used) = (0usize, 0usize);
    for name in ["paper51", "mirrors", "specular", "inside"] {
        let scene =
            strata::scene::load(std::path::Path::new(&format!("{root}{name}.toml"))).unwrap();
        let gpu = GpuScene::new(&scene, 0);
        let p = gpu.params;
        for py in (0..p.height).step_by(3) {
            for px in (0..p.width).step_by(3) {
                let mut ray = camera::primary_ray(&p, px, py);
                for _ in 0..gpu.traced_layers() {
                    let hit = intersect::closest_hit(&ray, &gpu.spheres);
                    if hit.sphere == NO_HIT {
                        break;
                    }
                    let o = shadows::offset_origin(
                        Vec3::from_array(hit.point),
                        Vec3::from_array(hit.normal),
                    );
                    let mut plain = 0u32;
                    for (k, l) in gpu.lights.iter().enumerate() {
                        let target = Vec3::from_array(l.position);
                        first_used += shadows::likely_occluder(&hit, o, target, &gpu.spheres)
                            .is_some() as usize;
                        if !shadows::occluded(o, target, &gpu.spheres) {
                            plain |= 1 << k;
                        }
                    }
                    tested += gpu.lights.len();
                    assert_eq!(
                        shadows::visibility_word(&hit, &gpu.spheres, &gpu.lights),
                        plain,
                        "{name} pixel ({px}, {py})"
                    );
                    ray = reflect::reflect(&ray, &hit);
                    if ray.alive == 0 {
                        break;
                    }
                }
            }
        }
    }
    // The test means something only if the first-tested path was taken often.
    assert!(
        first_used * 10 > tested,
        "likely occluder used {first_used} of {tested}"
    );
}

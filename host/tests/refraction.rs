//! Transmission in the f64 reference (docs/spec.md, "Transmission"): the Fresnel split
//! and the transmitted direction checked against Snell's law and their limits, the tree
//! of Algorithm 1 against a hand-computed pixel, and ior 1 against no surface at all.

mod common;

use common::{axis_scene, sphere, v};
use glam::DVec3;
use strata::reference::recursive::{self, closest_hit, primary_ray};
use strata::reference::refract::{split, split_at};
use strata::scene::{CameraBasis, Scene, Sphere};

/// A unit incident direction at `deg` degrees from the facing normal +y, in the xy plane.
fn incident(deg: f64) -> DVec3 {
    let a = deg.to_radians();
    v(a.sin(), -a.cos(), 0.0)
}

const N: DVec3 = DVec3::Y;

#[test]
fn snell_law_holds() {
    for ior in [1.000001, 1.33, 1.5, 2.42, 1.0 / 1.5, 0.5] {
        for inside in [false, true] {
            let eta = if inside { ior } else { 1.0 / ior };
            for step in 0..=180 {
                let deg = step as f64 * 0.5;
                let d = incident(deg);
                let sin_i = d.x;
                let w = split(0.0, 1.0, ior, d, N, inside);
                if eta * sin_i > 1.0 {
                    assert_eq!(w.refracted, None, "ior {ior} inside {inside} at {deg}");
                    continue;
                }
                // Below the critical angle by more than rounding: refracted.
                if eta * sin_i < 1.0 - 1e-12 {
                    let t = w.refracted.unwrap_or_else(|| {
                        panic!("ior {ior} inside {inside} at {deg}: no refracted ray")
                    });
                    assert!((t.length() - 1.0).abs() < 1e-14, "not unit: {t}");
                    assert!(t.z.abs() < 1e-15, "out of the plane of d and n: {t}");
                    assert!(t.y < 0.0 || deg == 90.0, "does not cross the surface: {t}");
                    assert!(t.x >= 0.0, "bent past the normal: {t}");
                    // n1 sin(i) = n2 sin(t), with eta = n1 / n2.
                    assert!(
                        (t.x - eta * sin_i).abs() < 1e-12,
                        "ior {ior} inside {inside} at {deg}: sin t = {}, eta sin i = {}",
                        t.x,
                        eta * sin_i
                    );
                }
            }
        }
    }
}

#[test]
fn total_internal_reflection_starts_at_the_critical_angle() {
    // Leaving glass (eta = 1.5), and entering a sphere of ior 1/1.5 (eta = 1.5 too).
    for (ior, inside) in [(1.5, true), (1.0 / 1.5, false), (2.42, true)] {
        let eta: f64 = if inside { ior } else { 1.0 / ior };
        let critical = (1.0 / eta).asin().to_degrees();
        let (alpha, kt) = (0.1, 0.7);
        let past = split(alpha, kt, ior, incident(critical * (1.0 + 1e-9)), N, inside);
        assert_eq!(
            past.refracted, None,
            "ior {ior}: refracted past the critical angle"
        );
        assert_eq!(past.transmit, 0.0);
        assert_eq!(past.reflect, alpha + kt);
        assert!((past.local - 0.2).abs() < 1e-15);
        let before = split(alpha, kt, ior, incident(critical * (1.0 - 1e-9)), N, inside);
        assert!(
            before.refracted.is_some(),
            "ior {ior}: TIR before the critical angle"
        );
        // Schlick's cosine (the transmitted side's) goes to 0: F goes to 1, continuously.
        assert!(before.fresnel > 0.999 && before.fresnel < 1.0, "{before:?}");
        assert!(
            before.transmit > 0.0 && before.transmit < 1e-3,
            "{before:?}"
        );
    }
    // Into the denser medium there is no total internal reflection, even at grazing.
    let grazing = split(0.0, 1.0, 1.5, incident(89.999), N, false);
    assert!(grazing.refracted.is_some());
}

#[test]
fn normal_incidence_reflects_r0_and_goes_straight() {
    for ior in [1.5, 2.42, 1.0 / 1.5] {
        for inside in [false, true] {
            let w = split(0.0, 1.0, ior, -N, N, inside);
            let r0 = ((ior - 1.0) / (ior + 1.0)).powi(2);
            assert!(
                (w.fresnel - r0).abs() < 1e-15,
                "ior {ior}: F {} != R0 {r0}",
                w.fresnel
            );
            assert_eq!(w.refracted, Some(-N));
        }
    }
}

#[test]
fn the_three_weights_sum_to_one() {
    for (alpha, kt) in [(0.0, 1.0), (0.3, 0.7), (0.5, 0.5), (0.2, 0.3), (0.0, 0.25)] {
        for ior in [1.5, 2.42, 1.0 / 1.5] {
            for inside in [false, true] {
                for step in 0..90 {
                    let w = split(alpha, kt, ior, incident(step as f64), N, inside);
                    for x in [w.local, w.reflect, w.transmit] {
                        assert!(x >= -1e-16, "negative weight: {w:?}");
                    }
                    let sum = w.local + w.reflect + w.transmit;
                    assert!((sum - 1.0).abs() < 4e-16, "sum {sum}: {w:?}");
                    if alpha + kt == 1.0 {
                        assert!(w.local.abs() < 1e-16, "local weight {}", w.local);
                        assert!((w.reflect + w.transmit - 1.0).abs() < 4e-16, "{w:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn ior_1_passes_straight_through() {
    for step in 0..90 {
        let d = incident(step as f64);
        for inside in [false, true] {
            let t = split(0.0, 1.0, 1.0, d, N, inside).refracted.unwrap();
            // k = 1 - (1 - cos^2) rounds away a little of cos^2 near grazing.
            assert!((t - d).length() < 1e-13, "at {step} degrees: {t} != {d}");
        }
    }
}

/// Coloured matte spheres on a grid behind z = 6, ambient light only (no shadow rays, so
/// a sphere in front changes nothing but what is seen through it).
fn backdrop(size: u32) -> Scene {
    let mut spheres = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            let c = v(
                0.2 + 0.15 * i as f64,
                0.9 - 0.15 * j as f64,
                0.1 * (i + j) as f64,
            );
            spheres.push(sphere(
                v(i as f64 * 1.2 - 2.4, j as f64 * 1.2 - 2.4, 8.0),
                0.55,
                c,
                0.0,
            ));
        }
    }
    let mut s = axis_scene(size, size, spheres, Vec::new());
    s.ambient = v(1.0, 1.0, 1.0);
    s.background = v(0.05, 0.1, 0.3);
    s.max_bounces = 4;
    s
}

fn glass(center: DVec3, radius: f64, alpha: f64, kt: f64, ior: f64) -> Sphere {
    Sphere {
        transmission: kt,
        ior,
        ..sphere(center, radius, v(1.0, 1.0, 1.0), alpha)
    }
}

#[test]
fn ior_1_is_no_surface_where_its_weights_say_so() {
    let size = 96;
    let plain = backdrop(size);
    let mut with = plain.clone();
    with.spheres
        .push(glass(v(0.0, 0.0, 4.0), 1.5, 0.0, 1.0, 1.0));
    let a = recursive::render_in(&plain, plain.max_bounces, recursive::Search::All);
    let b = recursive::render_in(&with, with.max_bounces, recursive::Search::All);
    let cam = CameraBasis::new(&with);
    let glass_index = with.spheres.len() - 1;
    let (mut missed, mut compared, mut on_glass) = (0, 0, 0);
    for py in 0..size {
        for px in 0..size {
            let ray = primary_ray(&cam, px, py);
            let hit = closest_hit(&ray, &with.spheres).filter(|h| h.sphere == glass_index);
            let Some(hit) = hit else {
                assert_eq!(
                    a.get(px, py),
                    b.get(px, py),
                    "({px}, {py}) misses the glass"
                );
                missed += 1;
                continue;
            };
            on_glass += 1;
            // Straight through, the exit meets the surface at the entry's angle: both
            // transmit this weight, and F of what the reflections see is all that is lost.
            let w = split_at(&with.spheres[glass_index], &ray, &hit);
            if w.transmit < 1.0 - 1e-6 {
                continue;
            }
            compared += 1;
            let (x, y) = (a.get(px, py), b.get(px, py));
            for c in 0..3 {
                assert!(
                    (x[c] - y[c]).abs() <= 4e-6 * x[c].max(1.0),
                    "({px}, {py}): {x:?} without the glass, {y:?} through it"
                );
            }
        }
    }
    assert!(missed > 0 && on_glass > 0);
    assert!(
        compared * 10 >= on_glass,
        "only {compared} of {on_glass} glass pixels compared"
    );
}

#[test]
fn the_tree_adds_both_children_to_the_depth_of_max_bounces() {
    // One pixel looking through the centre of a clear sphere at the background: normal
    // incidence at both surfaces, so F = R0 at each, and every path ends in the
    // background or, past the last bounce, in black.
    let mut s = axis_scene(
        1,
        1,
        vec![glass(v(0.0, 0.0, 5.0), 1.0, 0.0, 1.0, 1.5)],
        Vec::new(),
    );
    s.background = v(0.2, 0.5, 1.0);
    let r0 = ((1.5f64 - 1.0) / (1.5 + 1.0)).powi(2);
    let t = 1.0 - r0;
    // A ray with b bounces left: out of the sphere it reaches the background (a miss
    // returns it even at b = 0); inside, it meets a wall, through which T of it leaves and
    // off which R0 of it stays inside. Below b = 0 every ray is black.
    fn inside(b: i32, r0: f64, t: f64) -> f64 {
        if b < 0 {
            return 0.0;
        }
        t * out(b - 1) + r0 * inside(b - 1, r0, t)
    }
    fn out(b: i32) -> f64 {
        if b < 0 {
            0.0
        } else {
            1.0
        }
    }
    let pixel = |b: i32| r0 * out(b - 1) + t * inside(b - 1, r0, t);
    assert_eq!(pixel(0), 0.0);
    assert_eq!(pixel(1), r0);
    assert_eq!(pixel(2), r0 + t * t);
    let expect: Vec<f64> = (0..12).map(pixel).collect();
    for (b, e) in expect.into_iter().enumerate() {
        let image = recursive::render_in(&s, b as u32, recursive::Search::All);
        let got = image.get(0, 0);
        for c in 0..3 {
            let want = e * s.background[c];
            assert!(
                (got[c] as f64 - want).abs() <= 1e-6 * want.max(1e-3),
                "b = {b}: {got:?}, expected {want} in channel {c}"
            );
        }
    }
}

#[test]
fn opaque_spheres_take_the_chain_bit_for_bit() {
    // transmission = 0 written out, at any ior, is the sphere without the keys.
    let plain = common::mirrors(64, 48, 4);
    let mut keyed = plain.clone();
    for s in &mut keyed.spheres {
        s.transmission = 0.0;
        s.ior = 2.0;
    }
    let a = recursive::render(&plain, 4);
    let b = recursive::render(&keyed, 4);
    assert!(a.pixels == b.pixels);
}

#[test]
fn written_glass_reads_back() {
    // `strata scene`'s writer keeps the two keys (as their f32 values, like every number).
    let mut s = backdrop(8);
    s.spheres
        .push(glass(v(0.0, 0.0, 4.0), 1.5, 0.25, 0.75, 2.42));
    let text = strata::scene::write::to_toml(&s, "glass");
    assert!(text.contains("transmission = 0.75\nior = 2.42\n"), "{text}");
    let back = strata::scene::parse(&text, "written.toml").unwrap();
    let g = back.spheres.last().unwrap();
    assert_eq!(
        (g.alpha, g.transmission, g.ior as f32),
        (0.25, 0.75, 2.42f32)
    );
    assert!(back.spheres[..25]
        .iter()
        .all(|s| s.transmission == 0.0 && s.ior == 1.5));
    assert!(!back.spheres[0].is_glass() && g.is_glass());
}

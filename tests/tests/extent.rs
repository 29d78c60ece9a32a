//! A scene at the edge of the representable range (docs/spec.md: positions and radii up
//! to 1e18): the camera and a light inside a sphere of radius 1e18, a reflective sphere
//! and a bounce. Every backend renders it finite and as the f64 reference does; before
//! the range was enforced, radius 1e30 spheres vanished on the f32 backends.

use glam::DVec3;
use strata::scene::gpu::GpuScene;
use strata::scene::{Camera, Light, Scene, Sphere, MAX_EXTENT};
use strata_tests::backend_test;

fn at_the_limit() -> Scene {
    let e = MAX_EXTENT;
    Scene {
        width: 24,
        height: 16,
        camera: Camera {
            position: DVec3::new(0.0, 0.0, -0.5 * e),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 60.0,
        },
        max_bounces: 1,
        background: DVec3::new(0.25, 0.5, 0.75),
        ambient: DVec3::splat(0.2),
        lights: vec![Light {
            position: DVec3::new(0.3 * e, 0.5 * e, -0.5 * e),
            color: DVec3::splat(0.8),
        }],
        spheres: vec![
            Sphere {
                center: DVec3::ZERO,
                radius: e,
                color: DVec3::new(0.3, 0.6, 0.3),
                alpha: 0.0,
                specular: 0.0,
                shininess: 32.0,
                transmission: 0.0,
                ior: 1.5,
            },
            Sphere {
                center: DVec3::new(0.0, 0.0, 0.3 * e),
                radius: 0.25 * e,
                color: DVec3::new(0.9, 0.3, 0.2),
                alpha: 0.5,
                specular: 0.5,
                shininess: 16.0,
                transmission: 0.0,
                ior: 1.5,
            },
        ],
    }
}

/// The scene passes the validator as a file would (every value at or inside the range).
#[test]
fn the_scene_is_valid() {
    let s = at_the_limit();
    for p in [s.camera.position, s.lights[0].position]
        .into_iter()
        .chain(s.spheres.iter().map(|s| s.center))
    {
        assert!(p.abs().max_element() <= MAX_EXTENT);
    }
    assert!(s.spheres.iter().all(|s| s.radius <= MAX_EXTENT));
    assert_eq!(
        strata::scene::stats::spheres_containing(&s, s.camera.position),
        vec![0],
        "the camera is inside the big sphere"
    );
    assert_eq!(strata::scene::stats::primary_hits(&s).hit_fraction(), 1.0);
}

backend_test!(renders_finite_at_the_limit, |b| {
    let scene = at_the_limit();
    let image = b.render(&GpuScene::new(&scene, scene.max_bounces)).unwrap();
    let reference = strata::reference::recursive::render(&scene, scene.max_bounces);
    for (what, img) in [("backend", &image), ("f64 reference", &reference)] {
        let bad = img
            .pixels
            .iter()
            .flatten()
            .filter(|x| !x.is_finite())
            .count();
        assert_eq!(bad, 0, "{what}: {bad} non-finite values");
    }
    strata_tests::assert_close("at the limit", &image, &reference, 0.98, 4.0 / 255.0);
});

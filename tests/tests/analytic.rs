//! Scenes whose right answer is known in closed form,
//! run on every backend.

use glam::DVec3;
use strata::scene::gpu::GpuScene;
use strata::scene::{Camera, Scene, Sphere};
use strata_tests::backend_test;

/// One matte sphere filling the centre of the view, no lights: a hit pixel is exactly
/// colour * ambient, a missed one the background.
fn ambient_only() -> Scene {
    Scene {
        width: 33,
        height: 21,
        camera: Camera {
            position: DVec3::new(0.0, 0.0, -5.0),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 40.0,
        },
        max_bounces: 2,
        background: DVec3::new(0.25, 0.5, 0.75),
        ambient: DVec3::new(0.5, 0.25, 1.0),
        lights: vec![],
        spheres: vec![Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
            color: DVec3::new(0.8, 0.4, 0.2),
            alpha: 0.0,
            specular: 0.0,
            shininess: 32.0,
            transmission: 0.0,
            ior: 1.5,
        }],
    }
}

backend_test!(ambient_only_sphere, |backend| {
    let scene = ambient_only();
    let image = backend
        .render(&GpuScene::new(&scene, scene.max_bounces))
        .unwrap();
    let hit = [0.8f32 * 0.5, 0.4 * 0.25, 0.2 * 1.0];
    let centre = image.get(16, 10);
    let corner = image.get(0, 0);
    for c in 0..3 {
        assert!(
            (centre[c] - hit[c]).abs() < 1e-6,
            "centre {centre:?} != {hit:?}"
        );
        assert_eq!(corner[c], [0.25, 0.5, 0.75][c], "corner {corner:?}");
    }
});

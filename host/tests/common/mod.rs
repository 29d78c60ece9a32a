//! Scenes built in code for the tests (the TOML loader is tested on its own).
#![allow(dead_code)]

pub mod cli;

use glam::DVec3;
use strata::scene::{Camera, Light, Scene, Sphere};

pub fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

pub fn sphere(center: DVec3, radius: f64, color: DVec3, alpha: f64) -> Sphere {
    Sphere {
        center,
        radius,
        color,
        alpha,
        specular: 0.0,
        shininess: 32.0,
        transmission: 0.0,
        ior: 1.5,
    }
}

pub fn shiny(mut s: Sphere, specular: f64, shininess: f64) -> Sphere {
    s.specular = specular;
    s.shininess = shininess;
    s
}

pub fn light(position: DVec3, color: DVec3) -> Light {
    Light { position, color }
}

/// A scene of `spheres` seen from the origin along +z (90 degree fov, so tan = 1).
pub fn axis_scene(width: u32, height: u32, spheres: Vec<Sphere>, lights: Vec<Light>) -> Scene {
    Scene {
        width,
        height,
        camera: Camera {
            position: v(0.0, 0.0, 0.0),
            look_at: v(0.0, 0.0, 1.0),
            up: v(0.0, 1.0, 0.0),
            fov_y_deg: 90.0,
        },
        max_bounces: 0,
        background: v(0.0, 0.0, 0.0),
        ambient: v(0.1, 0.1, 0.1),
        lights,
        spheres,
    }
}

/// Reflective spheres on a huge reflective floor sphere, two coloured lights, a blue
/// background: silhouettes, shadow edges, mirror chains and misses all in one image.
pub fn mirrors(width: u32, height: u32, bounces: u32) -> Scene {
    Scene {
        width,
        height,
        camera: Camera {
            position: v(0.0, 2.0, -12.0),
            look_at: v(0.0, 0.0, 0.0),
            up: v(0.0, 1.0, 0.0),
            fov_y_deg: 50.0,
        },
        max_bounces: bounces,
        background: v(0.1, 0.2, 0.4),
        ambient: v(0.1, 0.1, 0.1),
        lights: vec![
            light(v(5.0, 10.0, -5.0), v(1.0, 1.0, 1.0)),
            light(v(-6.0, 4.0, -3.0), v(0.4, 0.3, 0.2)),
        ],
        spheres: vec![
            sphere(v(0.0, -1001.0, 0.0), 1000.0, v(0.5, 0.5, 0.5), 0.3),
            shiny(
                sphere(v(0.0, 0.0, 0.0), 1.0, v(0.8, 0.2, 0.2), 0.5),
                0.6,
                64.0,
            ),
            shiny(
                sphere(v(-2.2, 0.0, 0.5), 1.0, v(0.2, 0.8, 0.2), 0.8),
                0.3,
                16.0,
            ),
            sphere(v(2.2, 0.0, 0.5), 1.0, v(0.2, 0.2, 0.8), 0.2),
            shiny(
                sphere(v(0.9, -0.6, -1.8), 0.4, v(0.9, 0.9, 0.2), 0.6),
                1.0,
                128.0,
            ),
            sphere(v(-0.8, 1.6, 1.5), 0.6, v(0.9, 0.5, 0.1), 0.9),
        ],
    }
}

/// The camera inside a large half-mirrored sphere with a light and spheres inside: every
/// ray hits, and the enclosing sphere is always hit from inside (flipped normals).
pub fn inside(width: u32, height: u32, bounces: u32) -> Scene {
    Scene {
        width,
        height,
        camera: Camera {
            position: v(0.0, 0.0, -8.0),
            look_at: v(0.0, 0.0, 0.0),
            up: v(0.0, 1.0, 0.0),
            fov_y_deg: 70.0,
        },
        max_bounces: bounces,
        background: v(1.0, 0.0, 1.0),
        ambient: v(0.2, 0.2, 0.2),
        lights: vec![light(v(0.0, 6.0, -4.0), v(0.9, 0.9, 0.9))],
        spheres: vec![
            shiny(
                sphere(v(0.0, 0.0, 0.0), 20.0, v(0.6, 0.6, 0.7), 0.5),
                0.2,
                8.0,
            ),
            shiny(
                sphere(v(0.0, 0.0, 2.0), 2.0, v(0.9, 0.3, 0.3), 0.7),
                0.8,
                32.0,
            ),
            sphere(v(4.0, -2.0, 0.0), 1.5, v(0.3, 0.9, 0.3), 0.4),
            sphere(v(-4.0, 2.0, 0.0), 1.5, v(0.3, 0.3, 0.9), 0.0),
        ],
    }
}

/// `scene` moved by `offset`: the same picture at large coordinates, where f32 keeps only
/// a few digits of every point and the relative eps matters.
pub fn translated(mut scene: Scene, offset: DVec3) -> Scene {
    scene.camera.position += offset;
    scene.camera.look_at += offset;
    for s in &mut scene.spheres {
        s.center += offset;
    }
    for l in &mut scene.lights {
        l.position += offset;
    }
    scene
}

/// Every alpha set to `alpha`.
pub fn with_alpha(mut scene: Scene, alpha: f64) -> Scene {
    for s in &mut scene.spheres {
        s.alpha = alpha;
    }
    scene
}

//! The "balls" scene (the sphereflake) of Eric Haines' Standard Procedural Databases,
//! following SPD's balls.c: a sphere of radius 0.5 at the origin carries 9 spheres of a
//! third its radius on its surface (6 around its equator, 3 on its upper hemisphere,
//! pointing away from its parent), each of which carries 9 more, `size` levels deep:
//! sum over k = 0..=size of 9^k spheres (10, 91, 820, 7381, 66430, 597871 for sizes 1..6).
//!
//! SPD's view, lights and materials in strata's model:
//! - camera from (2.1, 1.3, 1.7) at the origin, up +z, 45 degree field of view, 512x512;
//!   background SPD's "UNC sky blue" (0.078, 0.361, 0.753);
//! - its three lights at (4, 3, 2), (1, -4, 4), (-3, 1, 5), each of intensity 1/sqrt(3)
//!   (what balls.c writes for renderers that do not scale lights themselves);
//! - the spheres' surface (colour (1, 0.9, 0.7), Kd 0.5, Ks 0.5, highlight half-angle 37
//!   degrees, no transmission) as color = Kd * colour, specular = Ks, alpha = Ks (SPD's
//!   Ks also weighs the mirror reflection), shininess = the Phong exponent SPD's lib
//!   derives from the half-angle, ln(1/2) / ln(cos 37 deg); SPD's ambient (Ka 0) as
//!   ambient 0;
//! - its floor, a 24 x 24 square at z = -0.5, is left out by default (strata renders
//!   spheres only); `with_floor` stands it in by a sphere of radius 1000 whose top touches
//!   z = -0.5 (beige, Kd 0.8: color (0.8, 0.6, 0.264), matte);
//! - 3 bounces (SPD leaves the depth to the renderer; 3 is the paper's).

use glam::{DMat3, DVec3};

use super::{Camera, Light, Scene, Sphere};

/// The largest size factor SPD lists (597,871 spheres).
pub const MAX_SIZE: u32 = 6;

/// Spheres of a sphereflake of size factor `size`: sum of 9^k, k = 0..=size.
pub const fn sphere_count(size: u32) -> usize {
    let mut n = 0;
    let mut p = 1;
    let mut k = 0;
    while k <= size {
        n += p;
        p *= 9;
        k += 1;
    }
    n
}

/// The 9 unit directions of the children around a parent pointing up +z (balls.c's
/// create_objset): a trio tilted by asin(2 / sqrt 6) about (1, -1, 0), turned by 0, 120
/// and 240 degrees about z.
fn child_directions() -> [DVec3; 9] {
    let d = 1.0 / 2f64.sqrt();
    let trio = [
        DVec3::new(d, d, 0.0),
        DVec3::new(d, 0.0, -d),
        DVec3::new(0.0, d, -d),
    ];
    let tilt = DMat3::from_axis_angle(
        DVec3::new(1.0, -1.0, 0.0).normalize(),
        (2.0 / 6f64.sqrt()).asin(),
    );
    let mut out = [DVec3::ZERO; 9];
    for set in 0..3 {
        let turn = DMat3::from_rotation_z(set as f64 * 2.0 * std::f64::consts::PI / 3.0);
        for v in 0..3 {
            out[set * 3 + v] = turn * (tilt * trio[v]);
        }
    }
    out
}

/// The rotation taking +z to `dir` (balls.c: identity, a half turn about y, or about
/// z x dir by acos(z . dir)).
fn rotation_to(dir: DVec3) -> DMat3 {
    if dir.z >= 1.0 {
        DMat3::IDENTITY
    } else if dir.z <= -1.0 {
        DMat3::from_rotation_y(std::f64::consts::PI)
    } else {
        let axis = DVec3::Z.cross(dir).normalize();
        DMat3::from_axis_angle(axis, dir.z.clamp(-1.0, 1.0).acos())
    }
}

/// Phong exponent at which the highlight falls to half at `deg` degrees off the mirror
/// direction (SPD's lib: shine = ln 0.5 / ln cos(ang)).
fn phong_exponent(deg: f64) -> f64 {
    0.5f64.ln() / deg.to_radians().cos().ln()
}

/// The sphereflake of size factor `size` (0 ..= [`MAX_SIZE`]), spheres in balls.c's
/// output order (each parent before its children, depth first).
pub fn generate(size: u32, with_floor: bool) -> Scene {
    let kd = 0.5;
    let ks = 0.5;
    let surface = Sphere {
        center: DVec3::ZERO,
        radius: 0.5,
        color: kd * DVec3::new(1.0, 0.9, 0.7),
        alpha: ks,
        specular: ks,
        shininess: phong_exponent(37.0),
        transmission: 0.0,
        ior: super::DEFAULT_IOR,
    };
    let dirs = child_directions();
    let mut spheres = Vec::with_capacity(sphere_count(size) + 1);
    // (depth left, center, radius, direction): balls.c's output_object, with an explicit
    // stack in place of recursion, children pushed in reverse so they come out in order.
    let mut stack = vec![(size, DVec3::ZERO, 0.5, DVec3::Z)];
    while let Some((depth, center, radius, dir)) = stack.pop() {
        spheres.push(Sphere {
            center,
            radius,
            ..surface
        });
        if depth == 0 {
            continue;
        }
        let mx = rotation_to(dir);
        let scale = radius * (1.0 + 1.0 / 3.0);
        for d in dirs.iter().rev() {
            let offset = mx * *d;
            stack.push((depth - 1, center + offset * scale, radius / 3.0, offset));
        }
    }
    if with_floor {
        let r = 1000.0;
        spheres.push(Sphere {
            center: DVec3::new(0.0, 0.0, -0.5 - r),
            radius: r,
            color: 0.8 * DVec3::new(1.0, 0.75, 0.33),
            alpha: 0.0,
            specular: 0.0,
            shininess: super::DEFAULT_SHININESS,
            transmission: 0.0,
            ior: super::DEFAULT_IOR,
        });
    }
    let light = 1.0 / 3f64.sqrt();
    let lights = [[4.0, 3.0, 2.0], [1.0, -4.0, 4.0], [-3.0, 1.0, 5.0]]
        .map(|p| Light {
            position: DVec3::from_array(p),
            color: DVec3::splat(light),
        })
        .to_vec();
    Scene {
        width: 512,
        height: 512,
        camera: Camera {
            position: DVec3::new(2.1, 1.3, 1.7),
            look_at: DVec3::ZERO,
            up: DVec3::Z,
            fov_y_deg: 45.0,
        },
        max_bounces: 3,
        background: DVec3::new(0.078, 0.361, 0.753),
        ambient: DVec3::ZERO,
        lights,
        spheres,
    }
}

/// The comment at the top of a generated file.
pub fn header(size: u32, with_floor: bool) -> String {
    format!(
        "SPD \"balls\" (sphereflake), size factor {size}: {} spheres{}.\n\
         Generated by `strata scene balls --size {size}{}` (host/src/scene/balls.rs, after\n\
         Eric Haines' Standard Procedural Databases, balls.c); do not edit by hand.\n\
         SPD's floor polygon is {}.\n\
         Materials: color = Kd * SPD colour, specular = alpha = Ks, shininess from SPD's\n\
         37 degree highlight; lights 1/sqrt(3) each; ambient 0; 3 bounces.",
        sphere_count(size),
        if with_floor { " + 1 floor sphere" } else { "" },
        if with_floor { " --floor" } else { "" },
        if with_floor {
            "stood in by a sphere of radius 1000 touching z = -0.5 (the last sphere)"
        } else {
            "left out"
        }
    )
}

//! The plain-text scene the peers (bench/peers/) read: the kernel structs of a
//! [`GpuScene`] in f32, the camera basis already computed, so a peer needs no TOML parser
//! and starts from exactly the primary rays strata traces.
//!
//! ```text
//! strata-scene 1
//! image W H
//! bounces B
//! camera ox oy oz fx fy fz rx ry rz ux uy uz tan_half_fov aspect
//! background r g b
//! ambient r g b
//! lights N          then N lines: x y z r g b
//! spheres M         then M lines: cx cy cz radius r g b alpha specular shininess
//! ```
//!
//! Floats are written with Rust's shortest round-trip form, so parsing them as f32 gives
//! the very values strata uses.

use std::fmt::Write;

use crate::scene::gpu::GpuScene;

fn v(out: &mut String, xs: &[f32]) {
    for x in xs {
        let _ = write!(out, " {x:?}");
    }
}

pub fn text(scene: &GpuScene) -> String {
    let p = &scene.params;
    let mut out = String::from("strata-scene 1\n");
    let _ = writeln!(out, "image {} {}", p.width, p.height);
    let _ = writeln!(out, "bounces {}", scene.bounces);
    out.push_str("camera");
    v(&mut out, &p.cam_origin);
    v(&mut out, &p.cam_forward);
    v(&mut out, &p.cam_right);
    v(&mut out, &p.cam_up);
    v(&mut out, &[p.tan_half_fov, p.aspect]);
    out.push_str("\nbackground");
    v(&mut out, &p.background);
    out.push_str("\nambient");
    v(&mut out, &p.ambient);
    let _ = writeln!(out, "\nlights {}", scene.lights.len());
    for l in &scene.lights {
        let mut line = String::new();
        v(&mut line, &l.position);
        v(&mut line, &l.color);
        let _ = writeln!(out, "{}", line.trim_start());
    }
    let _ = writeln!(out, "spheres {}", scene.spheres.len());
    for s in &scene.spheres {
        let mut line = String::new();
        v(&mut line, &s.center);
        v(&mut line, &[s.radius]);
        v(&mut line, &s.color);
        v(&mut line, &[s.alpha, s.specular, s.shininess]);
        let _ = writeln!(out, "{}", line.trim_start());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_float_reads_back_exactly() {
        let scene = crate::bench::sweep::spheres(5, 8, 6, 2, 3);
        let gpu = GpuScene::new(&scene, 2);
        let t = text(&gpu);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0], "strata-scene 1");
        assert_eq!(lines[1], "image 8 6");
        assert_eq!(lines[2], "bounces 2");
        let cam: Vec<f32> = lines[3]
            .split(' ')
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(cam.len(), 14);
        assert_eq!(cam[12], gpu.params.tan_half_fov);
        let at = lines.iter().position(|l| l.starts_with("spheres")).unwrap();
        assert_eq!(lines[at], "spheres 5");
        let s0: Vec<f32> = lines[at + 1]
            .split(' ')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(s0.len(), 10);
        assert_eq!(s0[3], gpu.spheres[0].radius);
        assert_eq!(lines.len(), at + 6);
    }
}

//! `--precision auto`: whether a scene needs the f64 sphere test, by a rule computed from
//! the scene's scales and bounces (`strata info` prints it; tests/tests/precision.rs and
//! the stress suite test it).
//!
//! In f32 the test's c = |f|^2 - r^2 rounds by about 2^-24 (|f|^2 + r^2), and the root
//! t = c / q (|q| about 2 |b|) by that over 2 |b|: for a sphere whose centre is D from
//! the camera, the hit's error along the ray is about
//!
//!   dt = 2^-24 (r^2 + D^2) / (2 max(r, D)),
//!
//! the f32 spacing of the larger of r and D, whatever the distance to the surface. That
//! is harmless where the hit point itself is as coarse (a far sphere: SPEC's offset eps =
//! 1e-4 max(1, |p|) of its points is larger still), and ruinous where a huge sphere's
//! surface passes near the origin (radius-1e4 walls: dt 6e-4 against eps 1e-4), where
//! every secondary ray starts within dt of the surface it left. Mirror bounces carry the
//! error on, one dt per bounce. So the figure is
//!
//!   ratio = max over spheres of dt (1 + mirror bounces) / eps(nearest point to the camera)
//!
//! and f64 is chosen when it reaches [`F64_FROM`].

use glam::DVec3;

use super::Scene;

/// The ratio from which `auto` takes f64: where the carried f32 error reaches the offset,
/// so that a secondary ray may start on the wrong side of the surface it left.
pub const F64_FROM: f64 = 1.0;

/// f32's unit roundoff.
const EPS32: f64 = 1.0 / (1u64 << 24) as f64;

/// What the rule found for a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Need {
    /// The sphere that sets the ratio (None for a scene without spheres).
    pub sphere: Option<usize>,
    /// Its f32 root error dt, as above.
    pub dt: f64,
    /// SPEC's offset eps at its point nearest the camera.
    pub offset: f64,
    /// 1 + the bounces that can reflect (0 when no sphere reflects).
    pub carried: f64,
    /// dt carried / offset: the largest over the spheres.
    pub ratio: f64,
}

impl Need {
    pub fn of(scene: &Scene, bounces: u32) -> Need {
        let mirrors = scene.spheres.iter().any(|s| s.alpha > 0.0);
        let carried = 1.0 + if mirrors { bounces as f64 } else { 0.0 };
        let cam = scene.camera.position;
        let mut need = Need {
            sphere: None,
            dt: 0.0,
            offset: 1e-4,
            carried,
            ratio: 0.0,
        };
        for (i, s) in scene.spheres.iter().enumerate() {
            let to_cam = cam - s.center;
            let d = to_cam.length();
            let dt = EPS32 * (s.radius * s.radius + d * d) / (2.0 * s.radius.max(d));
            let offset = 1e-4
                * nearest_point(s.center, s.radius, to_cam)
                    .abs()
                    .max_element()
                    .max(1.0);
            let ratio = dt * carried / offset;
            // A NaN (an overflowing square) counts as needing f64.
            if need.sphere.is_none() || ratio.is_nan() || ratio > need.ratio {
                need = Need {
                    sphere: Some(i),
                    dt,
                    offset,
                    carried,
                    ratio,
                };
            }
        }
        need
    }

    pub fn wants_f64(&self) -> bool {
        self.ratio.is_nan() || self.ratio >= F64_FROM
    }

    /// The line `strata info` prints.
    pub fn describe(&self) -> String {
        let choice = if self.wants_f64() { "f64" } else { "f32" };
        match self.sphere {
            None => "f32 (no spheres)".into(),
            Some(i) => format!(
                "{choice}: sphere[{i}]'s f32 root error {:.2e} x {} bounces carried = {:.3} of the offset {:.2e} (f64 from {F64_FROM})",
                self.dt, self.carried, self.ratio, self.offset
            ),
        }
    }
}

/// The sphere's surface point nearest the camera (`to_cam` = camera - centre).
fn nearest_point(center: DVec3, radius: f64, to_cam: DVec3) -> DVec3 {
    let dir = to_cam.try_normalize().unwrap_or(DVec3::X);
    center + dir * radius
}

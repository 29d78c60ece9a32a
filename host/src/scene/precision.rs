//! `--precision auto`: whether a scene needs the f64 sphere test, by a rule computed from
//! the scene's scales and bounces (`strata info` prints it; tests/tests/precision.rs and
//! the stress suite test it). The rule bounds two f32 errors of the sphere test, each
//! against the scale at which it shows, and takes f64 when either reaches that scale.
//!
//! **The root against the offset.** In f32 the test's c = |f|^2 - r^2 rounds by about
//! 2^-24 (|f|^2 + r^2), and the root t = c / q (|q| about 2 |b|) by that over 2 |b|: for
//! a sphere whose centre is D from the camera, the hit's error along the ray is about
//!
//!   dt = 2^-24 (r^2 + D^2) / (2 max(r, D)),
//!
//! the f32 spacing of the larger of r and D, whatever the distance to the surface. That
//! is harmless where the hit point itself is as coarse (a far sphere: SPEC's offset eps =
//! 1e-4 max(1, |p|) of its points is larger still), and ruinous where a huge sphere's
//! surface passes near the origin (radius-1e4 walls: dt 6e-4 against eps 1e-4), where
//! every secondary ray starts within dt of the surface it left. Mirror bounces carry the
//! error on, one dt per bounce:
//!
//!   root = max over spheres of dt (1 + mirror bounces) / eps(nearest point to the camera).
//!
//! **The point against the radius.** Every point the test starts from or returns is an
//! f32 vector: the camera, and each hit point, which is where the next ray (shadow or
//! reflected) starts and from which the f32 hit record takes the normal (p - c) / r. A
//! point P from the origin is known to about 2^-24 P, so a ray from it passes a sphere of
//! radius r off by that much, and a normal from it points off by that over r: the ray
//! misses or hits a band 2^-24 P / r of the sphere's silhouette that it should not, and
//! the shading moves by about that fraction of the light. For sphere j, with P the
//! farthest point a ray that tests it may start from (the camera; any sphere's far side
//! when a shadow or reflected ray follows the hit; j's own far side):
//!
//!   point = max over spheres of (2^-24 P / r_j) / 2^-8,
//!
//! against an 8-bit level (2^-8, the resolution `strata check` compares at). A tiny sphere
//! seen from the far wall of a room of radius 1e9 (its rays start 1e9 from the origin,
//! where f32 keeps 64 units: 6e4 of its radii) takes f64 by it; a scene moved 5e4 from
//! the origin (its radius-0.5 spheres' normals off by 0.006) does too. The f64 test
//! computes the point, the normal and f = o - c in f64 from the same f32 inputs, which
//! removes both errors but the inputs' own rounding (docs/stability.md).
//!
//! f64 is chosen when either ratio reaches [`F64_FROM`].

use glam::DVec3;

use super::Scene;

/// The ratio from which `auto` takes f64: where the carried f32 root error reaches the
/// offset (a secondary ray may start on the wrong side of the surface it left), or where
/// the f32 point error moves a ray or a normal by an 8-bit level of the sphere's radius.
pub const F64_FROM: f64 = 1.0;

/// f32's unit roundoff.
const EPS32: f64 = 1.0 / (1u64 << 24) as f64;

/// The fraction of a sphere's radius at which the point error is measured: an 8-bit level.
const POINT_SCALE: f64 = 1.0 / 256.0;

/// Which of the rule's two errors sets the ratio.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Term {
    /// The carried root error dt against SPEC's offset.
    Root,
    /// The f32 error of the points rays start from against the sphere's radius.
    Point,
}

/// What the rule found for a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Need {
    /// The sphere that sets the ratio (None for a scene without spheres).
    pub sphere: Option<usize>,
    /// The term that sets it.
    pub term: Term,
    /// The error: dt x carried (root), or 2^-24 P (point).
    pub error: f64,
    /// The scale it is measured against: the offset eps (root), or r_j 2^-8 (point).
    pub scale: f64,
    /// 1 + the bounces that can reflect (0 when no sphere reflects).
    pub carried: f64,
    /// error / scale: the largest over the spheres and the two terms.
    pub ratio: f64,
}

impl Need {
    pub fn of(scene: &Scene, bounces: u32) -> Need {
        let mirrors = scene.spheres.iter().any(|s| s.alpha > 0.0);
        let carried = 1.0 + if mirrors { bounces as f64 } else { 0.0 };
        let cam = scene.camera.position;
        // The farthest point a secondary ray may start from: any sphere's far side, when
        // the hits are followed by shadow or reflected rays.
        let secondary = !scene.lights.is_empty() || (mirrors && bounces > 0);
        let far_side = |s: &super::Sphere| s.center.length() + s.radius;
        let origins = scene
            .spheres
            .iter()
            .filter(|_| secondary)
            .map(far_side)
            .fold(cam.length(), f64::max);
        let mut need = Need {
            sphere: None,
            term: Term::Root,
            error: 0.0,
            scale: 1e-4,
            carried,
            ratio: 0.0,
        };
        let mut consider = |candidate: Need| {
            // A NaN (an overflowing square) counts as needing f64.
            if need.sphere.is_none() || candidate.ratio.is_nan() || candidate.ratio > need.ratio {
                need = candidate;
            }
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
            consider(Need {
                sphere: Some(i),
                term: Term::Root,
                error: dt * carried,
                scale: offset,
                carried,
                ratio: dt * carried / offset,
            });
            let point = EPS32 * origins.max(far_side(s));
            let scale = s.radius * POINT_SCALE;
            consider(Need {
                sphere: Some(i),
                term: Term::Point,
                error: point,
                scale,
                carried,
                ratio: point / scale,
            });
        }
        need
    }

    pub fn wants_f64(&self) -> bool {
        self.ratio.is_nan() || self.ratio >= F64_FROM
    }

    /// The ratio as printed: three decimals, or three digits for the huge ones.
    fn ratio_text(&self) -> String {
        match self.ratio < 1e4 {
            true => format!("{:.3}", self.ratio),
            false => format!("{:.2e}", self.ratio),
        }
    }

    /// The line `strata info` prints.
    pub fn describe(&self) -> String {
        let choice = if self.wants_f64() { "f64" } else { "f32" };
        let Some(i) = self.sphere else {
            return "f32 (no spheres)".into();
        };
        match self.term {
            Term::Root => format!(
                "{choice}: sphere[{i}]'s f32 root error {:.2e} x {} bounces carried = {} of the offset {:.2e} (f64 from {F64_FROM})",
                self.error / self.carried,
                self.carried,
                self.ratio_text(),
                self.scale
            ),
            Term::Point => format!(
                "{choice}: the f32 error {:.2e} of the points rays to sphere[{i}] start from = {} of an 8-bit level of its radius ({:.2e}) (f64 from {F64_FROM})",
                self.error,
                self.ratio_text(),
                self.scale
            ),
        }
    }
}

/// The sphere's surface point nearest the camera (`to_cam` = camera - centre).
fn nearest_point(center: DVec3, radius: f64, to_cam: DVec3) -> DVec3 {
    let dir = to_cam.try_normalize().unwrap_or(DVec3::X);
    center + dir * radius
}

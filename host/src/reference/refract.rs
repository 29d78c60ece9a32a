//! Transmission at a hit (docs/spec.md, "Transmission"), in f64: the Fresnel split of a
//! transparent sphere's hit into its local, reflected and transmitted weights, and the
//! transmitted ray. Spheres are surfaces between their medium and vacuum (no media stack),
//! so which side the ray is on is all that decides the ratio of indices.

use glam::DVec3;

use super::recursive::{offset_origin, Hit, Ray};
use crate::scene::Sphere;

/// The weights of a hit's three terms, and the transmitted direction where there is one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// 1 - alpha - kt.
    pub local: f64,
    /// alpha + kt F (alpha + kt under total internal reflection).
    pub reflect: f64,
    /// kt (1 - F) (0 under total internal reflection).
    pub transmit: f64,
    /// Schlick's reflectance F (1 under total internal reflection).
    pub fresnel: f64,
    /// The unit transmitted direction; None under total internal reflection.
    pub refracted: Option<DVec3>,
}

/// The split at a hit with unit incident direction `d` and facing normal `n` (against
/// `d`) on a sphere of reflectivity `alpha`, transmission `kt` and index `ior`; `inside`
/// when the ray leaves the sphere.
pub fn split(alpha: f64, kt: f64, ior: f64, d: DVec3, n: DVec3, inside: bool) -> Split {
    let eta = if inside { ior } else { 1.0 / ior };
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    let local = 1.0 - alpha - kt;
    if k < 0.0 {
        return Split {
            local,
            reflect: alpha + kt,
            transmit: 0.0,
            fresnel: 1.0,
            refracted: None,
        };
    }
    let r0 = ((ior - 1.0) / (ior + 1.0)).powi(2);
    // Schlick's cosine is the one on the less dense side: the transmitted angle when the
    // ray goes from the denser medium into the lighter (eta > 1), else the incident one.
    let c = if eta > 1.0 { k.sqrt() } else { cos_i };
    let fresnel = r0 + (1.0 - r0) * (1.0 - c).powi(5);
    Split {
        local,
        reflect: alpha + kt * fresnel,
        transmit: kt * (1.0 - fresnel),
        fresnel,
        refracted: Some((eta * d + (eta * cos_i - k.sqrt()) * n).normalize()),
    }
}

/// Whether `ray`'s hit on `s` leaves the sphere: the unflipped normal faced along the ray
/// (the same test as the flip of [`super::recursive::closest_hit_in`]).
pub fn leaving(s: &Sphere, ray: &Ray, hit: &Hit) -> bool {
    ((hit.point - s.center) / s.radius).dot(ray.dir) > 0.0
}

/// The split of `ray`'s hit on the transparent sphere `s`.
pub fn split_at(s: &Sphere, ray: &Ray, hit: &Hit) -> Split {
    split(
        s.alpha,
        s.transmission,
        s.ior,
        ray.dir,
        hit.normal,
        leaving(s, ray, hit),
    )
}

/// The transmitted ray of direction `dir` at `hit`: from the offset origin on the far
/// side of the surface, p - n eps.
pub fn transmitted(hit: &Hit, dir: DVec3) -> Ray {
    Ray {
        origin: offset_origin(hit.point, -hit.normal),
        dir,
    }
}

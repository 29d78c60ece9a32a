//! The megakernel (`--pipeline mega`): a pixel's whole frame in one pass, the camera ray
//! and every bounce's intersect, shadows, lighting and reflect ([`fused::bounce`]),
//! composited forward ([`accumulate`]). This is the design the paper argues against (one
//! long, divergent kernel holding every stage's registers), kept as a comparator.

use crate::accumulate::accumulate;
use crate::camera;
use crate::fused;
use crate::intersect::SphereTest;
use crate::types::{Light, Params, Sphere, Texel};

/// The image texel of tile pixel `i` after `bounces` bounces, with the sphere test `test`. A
/// dead ray ends the loop: every later layer of it is all zeros and adds nothing.
#[inline(always)]
pub fn pixel(
    test: SphereTest,
    p: &Params,
    i: u32,
    bounces: u32,
    spheres: &[Sphere],
    lights: &[Light],
) -> Texel {
    let (px, py) = camera::tile_pixel(p, i);
    let mut ray = camera::primary_ray(p, px, py);
    let mut image = [0.0; 4];
    let mut b = 0;
    while b < bounces && ray.alive != 0 {
        let layer = fused::bounce(test, p, &mut ray, spheres, lights);
        image = accumulate(image, layer);
        b += 1;
    }
    image
}

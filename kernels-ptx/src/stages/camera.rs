//! Primary rays (SPEC "Camera"), from the basis the host computed in f64.

use crate::math::Vec3;
use crate::types::{Params, Ray};

/// The image pixel of thread (tile pixel) `i`.
#[inline(always)]
pub fn tile_pixel(p: &Params, i: u32) -> (u32, u32) {
    (p.tile_x + i % p.tile_width, p.tile_y + i / p.tile_width)
}

/// The camera ray through the centre of pixel (px, py), row 0 at the top.
#[inline(always)]
pub fn primary_ray(p: &Params, px: u32, py: u32) -> Ray {
    let sx = (2.0 * (px as f32 + 0.5) / p.width as f32 - 1.0) * p.aspect * p.tan_half_fov;
    let sy = (1.0 - 2.0 * (py as f32 + 0.5) / p.height as f32) * p.tan_half_fov;
    let dir = (Vec3::from_array(p.cam_forward)
        + Vec3::from_array(p.cam_right) * sx
        + Vec3::from_array(p.cam_up) * sy)
        .normalize();
    Ray {
        origin: p.cam_origin,
        alive: 1,
        dir: dir.to_array(),
        weight: 0.0,
    }
}

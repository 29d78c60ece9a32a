//! Algorithm 2 (SPEC.md): the naive iteration, kept to show the error it makes.
//!
//! It folds each bounce into the pixel as soon as it is found, so a deeper hit weighs the
//! colour found before it instead of the other way round. To show that the difference
//! lies in the algorithm and not in the arithmetic, it runs the very f32 stage functions
//! of the layered backends, one pixel at a time.

use rayon::prelude::*;
use strata_kernels::{camera, intersect, lerp, lighting, reflect, shadows, Params, NO_HIT};

use crate::image_io::Image;
use crate::scene::gpu::GpuScene;

/// One pixel of Algorithm 2: pixel = (1 - a) local + a pixel, primary hit first.
fn pixel(scene: &GpuScene, params: &Params, px: u32, py: u32, mask: &mut [u32]) -> [f32; 3] {
    let mut ray = camera::primary_ray(params, px, py);
    let mut pixel = [0.0f32; 4];
    for _ in 0..=scene.bounces {
        let hit = intersect::closest_hit(&ray, &scene.spheres);
        if hit.sphere == NO_HIT {
            break;
        }
        for (word, chunk) in mask.iter_mut().zip(scene.lights.chunks(32)) {
            *word = shadows::visibility_word(&hit, &scene.spheres, chunk);
        }
        let texel = lighting::shade(params, &ray, &hit, &scene.spheres, &scene.lights, mask);
        // lerp(image, layer) = (1 - a) layer.rgb + a image: the naive update itself, and
        // the same arithmetic as the layered unwind, so the two agree bit for bit wherever
        // the algorithms do.
        pixel = lerp::lerp(pixel, texel);
        ray = reflect::reflect(&ray, &hit);
    }
    [pixel[0], pixel[1], pixel[2]]
}

pub fn render(scene: &GpuScene) -> Image {
    let p = scene.params;
    let words = p.mask_words as usize;
    let mut image = Image::new(p.width, p.height);
    image
        .pixels
        .par_chunks_mut(p.width as usize)
        .enumerate()
        .for_each(|(py, row)| {
            let mut mask = vec![0u32; words];
            for (px, out) in row.iter_mut().enumerate() {
                *out = pixel(scene, &p, px as u32, py as u32, &mut mask);
            }
        });
    image
}

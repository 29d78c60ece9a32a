//! The layered CPU backend: each stage of kernels-ptx over all live pixels with rayon.
//! The layout matters only as bvh (the hierarchy's traversal for intersect and shadows);
//! the paper's three layouts are one sphere loop on the CPU.
//!
//! Memory is planned as on the GPUs: the tile is the most pixels whose buffers (ray, hit,
//! shadow mask, the stack of layers and the image being unwound) fit a budget taken from
//! what the process may still allocate (memory.rs), after the output image, which cannot
//! be split. What cannot fit at all is refused before any work, naming the bytes; the
//! buffers are allocated fallibly, so a failure that the plan did not foresee (another
//! process taking the memory meanwhile) is an error too, never an abort.

use std::mem::size_of;
use std::sync::Arc;

use rayon::prelude::*;
use strata_kernels::{
    bvh, camera, fused, intersect, lerp, lighting, reflect, shadows, Hit, Light, Params, Ray,
    Sphere, Texel,
};

use super::memory::{self, Available};
use super::Backend;
use crate::bvh::Bvh;
use crate::plan::Features;
use crate::scene::gpu::GpuScene;

#[derive(Debug, Default)]
pub struct CpuBackend {
    /// Intersect and shadows walk the scene's hierarchy (the bvh layout).
    pub bvh: bool,
}

/// The most bytes of tile buffers a frame takes, however much memory is free: larger
/// tiles buy the CPU nothing (a tile of a million pixels keeps every core busy).
pub const MAX_TILE_BYTES: u64 = 1 << 30;

/// Bytes per image pixel outside the tiles: the f32 output image and the 8-bit copy the
/// PNG writer makes of it.
pub const IMAGE_BYTES_PER_PIXEL: u64 = 12 + 3;

#[derive(Debug, thiserror::Error)]
pub enum CpuError {
    #[error(
        "a {width}x{height} render needs at least {needed} bytes ({image} for the image, \
         {per_pixel} per pixel of tile buffers), and {available}"
    )]
    TooLarge {
        width: u32,
        height: u32,
        needed: u64,
        image: u64,
        per_pixel: u64,
        available: Available,
    },
    #[error("allocating the {what} ({bytes} bytes) failed: out of memory")]
    Allocation { what: &'static str, bytes: u64 },
}

/// Bytes per pixel of a frame with `layers` layers: ray, hit, mask, the layers and the
/// image being unwound.
pub fn tile_bytes_per_pixel(scene: &GpuScene, layers: u32) -> u64 {
    (size_of::<Ray>() + size_of::<Hit>() + 4 * scene.params.mask_words as usize) as u64
        + size_of::<Texel>() as u64 * (layers as u64 + 1)
}

/// The most pixels per tile with `available` memory (None: unbounded but for
/// MAX_TILE_BYTES); half of what is left after the image goes to the tiles, the rest is
/// headroom for everything else the process holds.
pub fn plan_tile(
    scene: &GpuScene,
    layers: u32,
    available: Option<Available>,
) -> Result<u64, CpuError> {
    let (w, h) = (scene.params.width, scene.params.height);
    let pixels = w as u64 * h as u64;
    let per_pixel = tile_bytes_per_pixel(scene, layers);
    let image = pixels * IMAGE_BYTES_PER_PIXEL;
    let budget = match available {
        Some(a) => a.bytes.saturating_sub(image) / 2,
        None => u64::MAX,
    }
    .min(MAX_TILE_BYTES);
    let tile = budget / per_pixel;
    match available {
        Some(available) if tile == 0 => Err(CpuError::TooLarge {
            width: w,
            height: h,
            needed: image + 2 * per_pixel,
            image,
            per_pixel,
            available,
        }),
        // At least a pixel: MAX_TILE_BYTES alone never refuses a scene.
        _ => Ok(tile.clamp(1, pixels.max(1))),
    }
}

/// `n` copies of `value`, or an error naming `what` where the memory is not there.
fn try_vec<T: Clone>(what: &'static str, n: usize, value: T) -> Result<Vec<T>, CpuError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| CpuError::Allocation {
        what,
        bytes: (n as u64).saturating_mul(size_of::<T>() as u64),
    })?;
    v.resize(n, value);
    Ok(v)
}

pub struct CpuFrame {
    params: Params,
    spheres: Vec<Sphere>,
    lights: Vec<Light>,
    rays: Vec<Ray>,
    hits: Vec<Hit>,
    /// `params.mask_words` words per pixel.
    mask: Vec<u32>,
    /// The scene's hierarchy, for the bvh layout.
    bvh: Option<Arc<Bvh>>,
    /// What the scene's plan needs: the stage functions are monomorphised for it.
    features: Features,
}

impl CpuFrame {
    fn pixels(&self) -> usize {
        self.params.tile_pixels() as usize
    }
}

impl Backend for CpuBackend {
    type Frame = CpuFrame;
    type Layer = Vec<Texel>;
    type Error = CpuError;

    fn describe(&self) -> String {
        format!(
            "cpu (layered, f32, {}{} threads)",
            if self.bvh { "bvh, " } else { "" },
            rayon::current_num_threads()
        )
    }

    fn max_tile_pixels(&self, scene: &GpuScene, layers: u32) -> Result<u64, CpuError> {
        plan_tile(scene, layers, memory::available())
    }

    fn begin(&mut self, scene: &GpuScene, tile_pixels: u64) -> Result<CpuFrame, CpuError> {
        let n = tile_pixels as usize;
        Ok(CpuFrame {
            params: scene.params,
            spheres: scene.spheres.clone(),
            lights: scene.lights.clone(),
            rays: try_vec("rays", n, Ray::default())?,
            hits: try_vec("hits", n, Hit::default())?,
            mask: try_vec("shadow mask", n * scene.params.mask_words as usize, 0)?,
            bvh: self.bvh.then(|| scene.bvh()),
            features: scene.features(),
        })
    }

    fn update(&mut self, frame: &mut CpuFrame, scene: &GpuScene) -> Result<bool, CpuError> {
        frame.params = scene.params;
        frame.spheres.copy_from_slice(&scene.spheres);
        frame.lights.copy_from_slice(&scene.lights);
        if self.bvh {
            frame.bvh = Some(scene.bvh());
        }
        Ok(true)
    }

    fn new_layer(&mut self, frame: &CpuFrame) -> Result<Vec<Texel>, CpuError> {
        try_vec("layer", frame.rays.len(), [0.0; 4])
    }

    fn set_tile(&mut self, frame: &mut CpuFrame, params: &Params) -> Result<(), CpuError> {
        frame.params = *params;
        Ok(())
    }

    fn camera(&mut self, f: &mut CpuFrame) -> Result<(), CpuError> {
        let (p, n) = (f.params, f.pixels());
        f.rays[..n].par_iter_mut().enumerate().for_each(|(i, ray)| {
            let (px, py) = camera::tile_pixel(&p, i as u32);
            *ray = camera::primary_ray(&p, px, py);
        });
        Ok(())
    }

    fn intersect(&mut self, f: &mut CpuFrame) -> Result<(), CpuError> {
        let n = f.pixels();
        let (spheres, mode) = (&f.spheres, f.params.intersect);
        let hits = f.hits[..n].par_iter_mut().zip(&f.rays[..n]);
        match &f.bvh {
            Some(b) => hits.for_each(|(hit, ray)| {
                *hit = bvh::closest_hit(ray, &b.nodes, &b.spheres, &b.ids, spheres)
            }),
            None => {
                hits.for_each(|(hit, ray)| *hit = intersect::closest_hit_by(mode, ray, spheres))
            }
        }
        Ok(())
    }

    fn shadows(&mut self, f: &mut CpuFrame) -> Result<(), CpuError> {
        let (n, words) = (f.pixels(), f.params.mask_words as usize);
        let (spheres, lights, mode, tree) = (&f.spheres, &f.lights, f.params.intersect, &f.bvh);
        f.mask[..n * words]
            .par_chunks_mut(words)
            .zip(&f.hits[..n])
            .for_each(|(mask, hit)| {
                for (word, chunk) in mask.iter_mut().zip(lights.chunks(32)) {
                    *word = match tree {
                        Some(b) => bvh::visibility_word(hit, &b.nodes, &b.spheres, chunk),
                        None => shadows::visibility_word_by(mode, hit, spheres, chunk),
                    };
                }
            });
        Ok(())
    }

    fn lighting(&mut self, f: &mut CpuFrame, layer: &mut Vec<Texel>) -> Result<(), CpuError> {
        let (n, words, p) = (f.pixels(), f.params.mask_words as usize, f.params);
        let (spheres, lights, rays, hits, mask) =
            (&f.spheres, &f.lights, &f.rays, &f.hits, &f.mask);
        let specular = f.features.specular;
        layer[..n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, texel)| {
                let m = &mask[i * words..(i + 1) * words];
                let (ray, hit) = (&rays[i], &hits[i]);
                *texel = match specular {
                    true => lighting::shade_spec::<true>(&p, ray, hit, spheres, lights, m),
                    false => lighting::shade_spec::<false>(&p, ray, hit, spheres, lights, m),
                };
            });
        Ok(())
    }

    fn reflect(&mut self, f: &mut CpuFrame) -> Result<(), CpuError> {
        let n = f.pixels();
        let spheres = &f.spheres;
        f.rays[..n]
            .par_iter_mut()
            .zip(&f.hits[..n])
            .for_each(|(ray, hit)| *ray = reflect::bounce(ray, hit, spheres));
        Ok(())
    }

    fn fused_bounce(&mut self, f: &mut CpuFrame, layer: &mut Vec<Texel>) -> Result<(), CpuError> {
        let (p, n) = (f.params, f.pixels());
        let (spheres, lights, specular) = (&f.spheres, &f.lights, f.features.specular);
        f.rays[..n]
            .par_iter_mut()
            .zip(&mut layer[..n])
            .for_each(|(ray, t)| {
                *t = match specular {
                    true => fused::bounce_spec::<true>(&p, ray, spheres, lights),
                    false => fused::bounce_spec::<false>(&p, ray, spheres, lights),
                }
            });
        Ok(())
    }

    fn lerp(
        &mut self,
        f: &mut CpuFrame,
        image: &mut Vec<Texel>,
        layer: &Vec<Texel>,
    ) -> Result<(), CpuError> {
        let n = f.pixels();
        image[..n]
            .par_iter_mut()
            .zip(&layer[..n])
            .for_each(|(px, l)| *px = lerp::lerp(*px, *l));
        Ok(())
    }

    fn clear(&mut self, _f: &mut CpuFrame, image: &mut Vec<Texel>) -> Result<(), CpuError> {
        image.fill([0.0; 4]);
        Ok(())
    }

    fn read(
        &mut self,
        f: &mut CpuFrame,
        image: &Vec<Texel>,
        out: &mut [[f32; 3]],
    ) -> Result<(), CpuError> {
        super::copy_rgb(&image[..f.pixels()], out);
        Ok(())
    }

    fn read_rgb8(
        &mut self,
        f: &mut CpuFrame,
        image: &Vec<Texel>,
        out: &mut [[u8; 3]],
    ) -> Result<(), CpuError> {
        super::quantize_rgb(&image[..f.pixels()], out);
        Ok(())
    }

    fn write_layer(
        &mut self,
        _frame: &mut CpuFrame,
        layer: &mut Vec<Texel>,
        texels: &[Texel],
    ) -> Result<(), CpuError> {
        layer[..texels.len()].copy_from_slice(texels);
        Ok(())
    }
}

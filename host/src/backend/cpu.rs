//! The layered CPU backend: each stage of kernels-ptx over all live pixels with rayon.
//! The layout matters only as bvh (the hierarchy's traversal for intersect and shadows);
//! the paper's three layouts are one sphere loop on the CPU.

use std::convert::Infallible;
use std::sync::Arc;

use rayon::prelude::*;
use strata_kernels::{
    bvh, camera, intersect, lerp, lighting, reflect, shadows, Hit, Light, Params, Ray, Sphere,
    Texel,
};

use super::Backend;
use crate::bvh::Bvh;
use crate::scene::gpu::GpuScene;

/// The paper's layouts on the CPU (one sphere loop for all three).
#[derive(Debug, Default)]
pub struct CpuBackend;

/// The bvh layout on the CPU: [`CpuBackend`]'s stages, with intersect and shadows
/// walking the scene's hierarchy.
#[derive(Debug, Default)]
pub struct CpuBvhBackend;

pub struct CpuFrame {
    params: Params,
    spheres: Vec<Sphere>,
    lights: Vec<Light>,
    rays: Vec<Ray>,
    hits: Vec<Hit>,
    /// `params.mask_words` words per pixel.
    mask: Vec<u32>,
    /// The hierarchy, for the bvh layout ([`CpuBvhBackend`]): intersect and shadows walk
    /// it when it is there.
    bvh: Option<Arc<Bvh>>,
}

impl CpuFrame {
    fn pixels(&self) -> usize {
        self.params.tile_pixels() as usize
    }
}

impl Backend for CpuBackend {
    type Frame = CpuFrame;
    type Layer = Vec<Texel>;
    type Error = Infallible;

    fn describe(&self) -> String {
        format!(
            "cpu (layered, f32, {} threads)",
            rayon::current_num_threads()
        )
    }

    fn max_tile_pixels(&self, scene: &GpuScene, _layers: u32) -> Result<u64, Infallible> {
        Ok(scene.params.width as u64 * scene.params.height as u64)
    }

    fn begin(&mut self, scene: &GpuScene, tile_pixels: u64) -> Result<CpuFrame, Infallible> {
        let n = tile_pixels as usize;
        Ok(CpuFrame {
            params: scene.params,
            spheres: scene.spheres.clone(),
            lights: scene.lights.clone(),
            rays: vec![Ray::default(); n],
            hits: vec![Hit::default(); n],
            mask: vec![0; n * scene.params.mask_words as usize],
            bvh: None,
        })
    }

    fn new_layer(&mut self, frame: &CpuFrame) -> Result<Vec<Texel>, Infallible> {
        Ok(vec![[0.0; 4]; frame.rays.len()])
    }

    fn set_tile(&mut self, frame: &mut CpuFrame, params: &Params) -> Result<(), Infallible> {
        frame.params = *params;
        Ok(())
    }

    fn camera(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        let (p, n) = (f.params, f.pixels());
        f.rays[..n].par_iter_mut().enumerate().for_each(|(i, ray)| {
            let (px, py) = camera::tile_pixel(&p, i as u32);
            *ray = camera::primary_ray(&p, px, py);
        });
        Ok(())
    }

    fn intersect(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        let n = f.pixels();
        let spheres = &f.spheres;
        let hits = f.hits[..n].par_iter_mut().zip(&f.rays[..n]);
        match &f.bvh {
            Some(b) => hits.for_each(|(hit, ray)| {
                *hit = bvh::closest_hit(ray, &b.nodes, &b.spheres, &b.ids, spheres)
            }),
            None => hits.for_each(|(hit, ray)| *hit = intersect::closest_hit(ray, spheres)),
        }
        Ok(())
    }

    fn shadows(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        let (n, words) = (f.pixels(), f.params.mask_words as usize);
        let (spheres, lights, tree) = (&f.spheres, &f.lights, &f.bvh);
        f.mask[..n * words]
            .par_chunks_mut(words)
            .zip(&f.hits[..n])
            .for_each(|(mask, hit)| {
                for (word, chunk) in mask.iter_mut().zip(lights.chunks(32)) {
                    *word = match tree {
                        Some(b) => bvh::visibility_word(hit, &b.nodes, &b.spheres, chunk),
                        None => shadows::visibility_word(hit, spheres, chunk),
                    };
                }
            });
        Ok(())
    }

    fn lighting(&mut self, f: &mut CpuFrame, layer: &mut Vec<Texel>) -> Result<(), Infallible> {
        let (n, words, p) = (f.pixels(), f.params.mask_words as usize, f.params);
        let (spheres, lights, rays, hits, mask) =
            (&f.spheres, &f.lights, &f.rays, &f.hits, &f.mask);
        layer[..n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, texel)| {
                let m = &mask[i * words..(i + 1) * words];
                *texel = lighting::shade(&p, &rays[i], &hits[i], spheres, lights, m);
            });
        Ok(())
    }

    fn reflect(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        let n = f.pixels();
        let spheres = &f.spheres;
        f.rays[..n]
            .par_iter_mut()
            .zip(&f.hits[..n])
            .for_each(|(ray, hit)| *ray = reflect::bounce(ray, hit, spheres));
        Ok(())
    }

    fn lerp(
        &mut self,
        f: &mut CpuFrame,
        image: &mut Vec<Texel>,
        layer: &Vec<Texel>,
    ) -> Result<(), Infallible> {
        let n = f.pixels();
        image[..n]
            .par_iter_mut()
            .zip(&layer[..n])
            .for_each(|(px, l)| *px = lerp::lerp(*px, *l));
        Ok(())
    }

    fn clear(&mut self, _f: &mut CpuFrame, image: &mut Vec<Texel>) -> Result<(), Infallible> {
        image.fill([0.0; 4]);
        Ok(())
    }

    fn read(
        &mut self,
        f: &mut CpuFrame,
        image: &Vec<Texel>,
        out: &mut [[f32; 3]],
    ) -> Result<(), Infallible> {
        super::copy_rgb(&image[..f.pixels()], out);
        Ok(())
    }
}

impl Backend for CpuBvhBackend {
    type Frame = CpuFrame;
    type Layer = Vec<Texel>;
    type Error = Infallible;

    fn describe(&self) -> String {
        format!(
            "cpu (layered, f32, bvh, {} threads)",
            rayon::current_num_threads()
        )
    }

    fn max_tile_pixels(&self, scene: &GpuScene, layers: u32) -> Result<u64, Infallible> {
        CpuBackend.max_tile_pixels(scene, layers)
    }

    fn begin(&mut self, scene: &GpuScene, tile_pixels: u64) -> Result<CpuFrame, Infallible> {
        let mut frame = CpuBackend.begin(scene, tile_pixels)?;
        frame.bvh = Some(scene.bvh());
        Ok(frame)
    }

    fn new_layer(&mut self, frame: &CpuFrame) -> Result<Vec<Texel>, Infallible> {
        CpuBackend.new_layer(frame)
    }

    fn set_tile(&mut self, frame: &mut CpuFrame, params: &Params) -> Result<(), Infallible> {
        CpuBackend.set_tile(frame, params)
    }

    fn camera(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        CpuBackend.camera(f)
    }

    fn intersect(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        CpuBackend.intersect(f)
    }

    fn shadows(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        CpuBackend.shadows(f)
    }

    fn lighting(&mut self, f: &mut CpuFrame, layer: &mut Vec<Texel>) -> Result<(), Infallible> {
        CpuBackend.lighting(f, layer)
    }

    fn reflect(&mut self, f: &mut CpuFrame) -> Result<(), Infallible> {
        CpuBackend.reflect(f)
    }

    fn lerp(
        &mut self,
        f: &mut CpuFrame,
        image: &mut Vec<Texel>,
        layer: &Vec<Texel>,
    ) -> Result<(), Infallible> {
        CpuBackend.lerp(f, image, layer)
    }

    fn clear(&mut self, f: &mut CpuFrame, image: &mut Vec<Texel>) -> Result<(), Infallible> {
        CpuBackend.clear(f, image)
    }

    fn read(
        &mut self,
        f: &mut CpuFrame,
        image: &Vec<Texel>,
        out: &mut [[f32; 3]],
    ) -> Result<(), Infallible> {
        CpuBackend.read(f, image, out)
    }
}

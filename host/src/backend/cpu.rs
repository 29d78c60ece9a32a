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
use strata_kernels::intersect::SphereTest;
use strata_kernels::tree::{self, TREE_CHUNK};
use strata_kernels::{
    accumulate, bvh, camera, fused, intersect, lerp, lighting, mega, reflect, shadows, Hit, Light,
    Node, Params, Ray, Sphere, Texel,
};

use super::memory::{self, Available};
use super::{Backend, BackendKind, Stage};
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
    #[error(
        "the tree of one pixel has {entries} rays at one depth, over the {capacity} the \
         frame holds: render with fewer bounces or a larger --tolerance"
    )]
    TreeTooWide { entries: u64, capacity: u64 },
}

/// Bytes per pixel of a frame with `layers` layers: ray, hit, mask, the layers and the
/// image being unwound.
pub fn tile_bytes_per_pixel(scene: &GpuScene, layers: u32) -> u64 {
    strata_kernels::frame_bytes::PixelBytes::new(scene.params.mask_words).total(layers)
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
        // At least a pixel: MAX_TILE_BYTES alone never refuses a scene. Not capped at the
        // image: a tree's queues hold several times its pixels (the driver takes what it
        // needs of this).
        _ => Ok(tile.max(1)),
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
    /// `--compact on`: the work list of each bounce after the first (tile pixels in
    /// increasing order), and the one the stages run over now.
    lists: Vec<Vec<u32>>,
    active: Option<usize>,
    /// The tree (a scene with glass): the next depth's queue as spawn writes it, and the
    /// children per chunk (then each chunk's first child, the total last).
    spawned: Vec<Ray>,
    sums: Vec<u32>,
    /// What the scene's plan needs: the stage functions are monomorphised for it.
    features: Features,
}

impl CpuFrame {
    fn pixels(&self) -> usize {
        self.params.tile_pixels() as usize
    }

    /// Runs `body` for each pixel of the active work, in parallel: every tile pixel, or
    /// the entries of the active work list. Either way each pixel comes once, so a body
    /// may write that pixel's elements through a [`Scatter`].
    fn for_each_active(&self, body: impl Fn(usize) + Send + Sync) {
        match self.active {
            None => (0..self.pixels()).into_par_iter().for_each(body),
            Some(k) => self.lists[k].par_iter().for_each(|&i| body(i as usize)),
        }
    }
}

/// Writes to distinct elements of a slice from rayon's threads: the stages over a work
/// list, whose entries are distinct pixels, write each pixel's own ray, hit, mask and
/// texel.
#[derive(Clone, Copy)]
struct Scatter<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: a Scatter only hands out elements through `at`, whose callers write distinct
// indices from different threads (see there).
unsafe impl<T: Send> Send for Scatter<T> {}
unsafe impl<T: Send> Sync for Scatter<T> {}

impl<T> Scatter<T> {
    fn new(slice: &mut [T]) -> Self {
        Scatter {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
        }
    }

    /// Element `i`, bounds-checked.
    ///
    /// # Safety
    /// No other reference to element `i` may live while the returned one does: callers
    /// pass each pixel of the active work once ([`CpuFrame::for_each_active`]: the tile's
    /// pixels, or a work list's, distinct by construction, [`compact_into`]).
    #[allow(clippy::mut_from_ref)]
    unsafe fn at(&self, i: usize) -> &mut T {
        assert!(i < self.len, "work list entry {i} past {} pixels", self.len);
        &mut *self.ptr.add(i)
    }
}

/// `next` = the entries of `work` (all of 0..n for None) whose ray is alive, in the
/// same (increasing) order, so every entry is a distinct pixel.
fn compact_into(next: &mut Vec<u32>, work: Option<&[u32]>, rays: &[Ray]) {
    next.clear();
    match work {
        None => next.par_extend(
            (0..rays.len() as u32)
                .into_par_iter()
                .filter(|&i| rays[i as usize].alive != 0),
        ),
        Some(list) => next.par_extend(
            list.par_iter()
                .copied()
                .filter(|&i| rays[i as usize].alive != 0),
        ),
    }
}

impl Backend for CpuBackend {
    type Frame = CpuFrame;
    type Layer = Vec<Texel>;
    type Error = CpuError;
    const KIND: BackendKind = BackendKind::Cpu;

    fn describe(&self) -> String {
        format!(
            "cpu (layered, f32, {}{})",
            if self.bvh { "bvh, " } else { "" },
            crate::words::plural(rayon::current_num_threads(), "thread")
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
            lights: scene.kernel_lights(),
            rays: try_vec("rays", n, Ray::default())?,
            hits: try_vec("hits", n, Hit::default())?,
            mask: try_vec("shadow mask", n * scene.params.mask_words as usize, 0)?,
            bvh: self.bvh.then(|| scene.bvh()),
            lists: Vec::new(),
            active: None,
            spawned: Vec::new(),
            sums: Vec::new(),
            features: scene.features(),
        })
    }

    fn update(&mut self, frame: &mut CpuFrame, scene: &GpuScene) -> Result<bool, CpuError> {
        frame.params = scene.params;
        frame.spheres.copy_from_slice(&scene.spheres);
        frame.lights.copy_from_slice(&scene.kernel_lights());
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
        let hits = Scatter::new(&mut f.hits);
        let (spheres, tree, rays) = (&f.spheres, &f.bvh, &f.rays);
        let mode = SphereTest::of(&f.params);
        f.for_each_active(|i| {
            let ray = &rays[i];
            // SAFETY: each pixel of the active work comes once.
            let hit = unsafe { hits.at(i) };
            *hit = match tree {
                Some(b) => {
                    bvh::closest_hit(mode.precision, ray, &b.nodes, &b.spheres, &b.ids, spheres)
                }
                None => intersect::closest_hit_by(mode, ray, spheres),
            };
        });
        Ok(())
    }

    fn shadows(&mut self, f: &mut CpuFrame) -> Result<(), CpuError> {
        let words = f.params.mask_words as usize;
        let mask = Scatter::new(&mut f.mask);
        let (spheres, lights, tree, hits) = (&f.spheres, &f.lights, &f.bvh, &f.hits);
        let mode = SphereTest::of(&f.params);
        f.for_each_active(|i| {
            let hit = &hits[i];
            for (w, chunk) in lights.chunks(32).enumerate().take(words) {
                // SAFETY: distinct pixels own distinct mask words.
                let word = unsafe { mask.at(i * words + w) };
                *word = match tree {
                    Some(b) => bvh::visibility_word(
                        mode.precision,
                        hit,
                        &b.nodes,
                        &b.spheres,
                        spheres,
                        chunk,
                    ),
                    None => shadows::visibility_word_by(mode, hit, spheres, chunk),
                };
            }
        });
        Ok(())
    }

    fn lighting(&mut self, f: &mut CpuFrame, layer: &mut Vec<Texel>) -> Result<(), CpuError> {
        let (words, p) = (f.params.mask_words as usize, f.params);
        let (spheres, lights, rays, hits, mask) =
            (&f.spheres, &f.lights, &f.rays, &f.hits, &f.mask);
        let specular = f.features.specular;
        let texels = Scatter::new(layer);
        f.for_each_active(|i| {
            let m = &mask[i * words..(i + 1) * words];
            let (ray, hit) = (&rays[i], &hits[i]);
            // SAFETY: each pixel of the active work comes once.
            let texel = unsafe { texels.at(i) };
            *texel = match specular {
                true => lighting::shade_spec::<true>(&p, ray, hit, spheres, lights, m),
                false => lighting::shade_spec::<false>(&p, ray, hit, spheres, lights, m),
            };
        });
        Ok(())
    }

    fn reflect(&mut self, f: &mut CpuFrame) -> Result<(), CpuError> {
        let rays = Scatter::new(&mut f.rays);
        let (hits, spheres) = (&f.hits, &f.spheres);
        f.for_each_active(|i| {
            // SAFETY: each pixel of the active work comes once.
            let ray = unsafe { rays.at(i) };
            *ray = reflect::bounce(ray, &hits[i], spheres);
        });
        Ok(())
    }

    fn fused_bounce(&mut self, f: &mut CpuFrame, layer: &mut Vec<Texel>) -> Result<(), CpuError> {
        let (p, test) = (f.params, SphereTest::of(&f.params));
        let (rays, texels) = (Scatter::new(&mut f.rays), Scatter::new(layer));
        let (spheres, lights, specular) = (&f.spheres, &f.lights, f.features.specular);
        f.for_each_active(|i| {
            // SAFETY: each pixel of the active work comes once.
            let (ray, t) = unsafe { (rays.at(i), texels.at(i)) };
            *t = match specular {
                true => fused::bounce_spec::<true>(test, &p, ray, spheres, lights),
                false => fused::bounce_spec::<false>(test, &p, ray, spheres, lights),
            };
        });
        Ok(())
    }

    fn lerp(
        &mut self,
        f: &mut CpuFrame,
        image: &mut Vec<Texel>,
        layer: &Vec<Texel>,
    ) -> Result<(), CpuError> {
        let px = Scatter::new(image);
        f.for_each_active(|i| {
            // SAFETY: each pixel of the active work comes once.
            let px = unsafe { px.at(i) };
            *px = lerp::lerp(*px, layer[i]);
        });
        Ok(())
    }

    fn texel_stage(
        &mut self,
        f: &mut CpuFrame,
        stage: Stage,
        image: &mut Vec<Texel>,
    ) -> Result<(), CpuError> {
        let at = stage
            .texel()
            .unwrap_or_else(|| panic!("{} is not a stage over the image alone", stage.name()));
        let (p, n) = (f.params, f.pixels());
        image[..n].par_iter_mut().for_each(|px| *px = at(&p, *px));
        Ok(())
    }

    fn accumulate(
        &mut self,
        f: &mut CpuFrame,
        image: &mut Vec<Texel>,
        layer: &Vec<Texel>,
    ) -> Result<(), CpuError> {
        let n = f.pixels();
        image[..n]
            .par_iter_mut()
            .zip(&layer[..n])
            .for_each(|(px, l)| *px = accumulate::accumulate(*px, *l));
        Ok(())
    }

    fn mega(
        &mut self,
        f: &mut CpuFrame,
        image: &mut Vec<Texel>,
        bounces: u32,
    ) -> Result<(), CpuError> {
        let (p, n, test) = (f.params, f.pixels(), SphereTest::of(&f.params));
        let (spheres, lights) = (&f.spheres, &f.lights);
        image[..n]
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, px)| *px = mega::pixel(test, &p, i as u32, bounces, spheres, lights));
        Ok(())
    }

    fn frame_bytes(&self, f: &CpuFrame) -> Option<u64> {
        fn bytes<T>(v: &Vec<T>) -> u64 {
            (v.capacity() * size_of::<T>()) as u64
        }
        Some(
            bytes(&f.spheres)
                + bytes(&f.lights)
                + bytes(&f.rays)
                + bytes(&f.hits)
                + bytes(&f.mask)
                + bytes(&f.spawned)
                + bytes(&f.sums),
        )
    }

    fn layer_bytes(&self, layer: &Vec<Texel>) -> Option<u64> {
        Some((layer.capacity() * size_of::<Texel>()) as u64)
    }

    fn clear(&mut self, _f: &mut CpuFrame, image: &mut Vec<Texel>) -> Result<(), CpuError> {
        image.fill([0.0; 4]);
        Ok(())
    }

    fn open_lists(&mut self, f: &mut CpuFrame, lists: usize) -> Result<(), CpuError> {
        let n = f.rays.len();
        f.lists.clear();
        for _ in 0..lists {
            // Sized for the whole tile now, so no frame allocates (the plan counted it).
            let mut list = Vec::new();
            list.try_reserve_exact(n)
                .map_err(|_| CpuError::Allocation {
                    what: "work list",
                    bytes: 4 * n as u64,
                })?;
            f.lists.push(list);
        }
        Ok(())
    }

    fn use_list(&mut self, f: &mut CpuFrame, list: Option<usize>) -> Result<(), CpuError> {
        assert!(
            list.is_none_or(|k| k < f.lists.len()),
            "no work list {list:?}"
        );
        f.active = list;
        Ok(())
    }

    fn compact(&mut self, f: &mut CpuFrame, list: usize) -> Result<(), CpuError> {
        let n = f.pixels();
        let mut next = std::mem::take(&mut f.lists[list]);
        let work = f.active.map(|k| f.lists[k].as_slice());
        compact_into(&mut next, work, &f.rays[..n]);
        f.lists[list] = next;
        Ok(())
    }

    fn queue_full(entries: u64, capacity: u64) -> CpuError {
        CpuError::TreeTooWide { entries, capacity }
    }

    fn open_tree(&mut self, f: &mut CpuFrame) -> Result<(), CpuError> {
        let n = f.rays.len();
        f.spawned = try_vec("tree queue", n, Ray::default())?;
        f.sums = try_vec("tree counts", tree::chunks(n as u32) as usize + 1, 0)?;
        Ok(())
    }

    fn tree_split(&mut self, f: &mut CpuFrame, nodes: &mut Vec<Texel>) -> Result<(), CpuError> {
        let (p, n) = (f.params, f.pixels());
        let chunks = tree::chunks(n as u32) as usize;
        let (rays, hits, spheres) = (&f.rays, &f.hits, &f.spheres);
        nodes[..n]
            .par_chunks_mut(TREE_CHUNK as usize)
            .zip(f.sums[..chunks].par_iter_mut())
            .enumerate()
            .for_each(|(j, (nodes, sum))| {
                let mut count = 0;
                for (k, t) in nodes.iter_mut().enumerate() {
                    let i = j * TREE_CHUNK as usize + k;
                    let node = tree::split(&p, &rays[i], &hits[i], spheres);
                    count += tree::children(&node);
                    *t = node.to_texel();
                }
                *sum = count;
            });
        Ok(())
    }

    fn tree_scan(&mut self, f: &mut CpuFrame) -> Result<u32, CpuError> {
        let chunks = tree::chunks(f.params.tile_pixels()) as usize;
        tree::scan(&mut f.sums[..chunks + 1], chunks);
        Ok(f.sums[chunks])
    }

    fn tree_spawn(&mut self, f: &mut CpuFrame, nodes: &mut Vec<Texel>) -> Result<(), CpuError> {
        let (p, n) = (f.params, f.pixels());
        let chunks = tree::chunks(n as u32) as usize;
        let spawned = Scatter::new(&mut f.spawned);
        let (rays, hits, spheres, sums) = (&f.rays, &f.hits, &f.spheres, &f.sums);
        nodes[..n]
            .par_chunks_mut(TREE_CHUNK as usize)
            .enumerate()
            .for_each(|(j, nodes)| {
                let mut next = sums[j];
                for (k, t) in nodes.iter_mut().enumerate() {
                    let i = j * TREE_CHUNK as usize + k;
                    let mut node = Node::from_texel(*t);
                    node.child = next;
                    *t = node.to_texel();
                    let (reflected, transmitted) =
                        tree::spawn(&p, &rays[i], &hits[i], spheres, &node);
                    for ray in [reflected, transmitted].into_iter().flatten() {
                        // SAFETY: the scan gave each chunk its own run of the queue, and
                        // each entry its own slots in it.
                        unsafe { *spawned.at(next as usize) = ray };
                        next += 1;
                    }
                }
            });
        let total = f.sums[chunks] as usize;
        f.rays[..total].copy_from_slice(&f.spawned[..total]);
        Ok(())
    }

    fn tree_unwind(
        &mut self,
        f: &mut CpuFrame,
        nodes: &Vec<Texel>,
        layer: &mut Vec<Texel>,
        deeper: &Vec<Texel>,
    ) -> Result<(), CpuError> {
        let n = f.pixels();
        layer[..n]
            .par_iter_mut()
            .zip(&nodes[..n])
            .for_each(|(texel, t)| {
                let node = Node::from_texel(*t);
                let (r, t) = tree::child_slots(&node);
                let value = |slot: Option<u32>| slot.map_or([0.0; 4], |c| deeper[c as usize]);
                *texel = tree::unwind(&node, *texel, value(r), value(t));
            });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::gpu::GpuScene;

    /// After each bounce the next work list holds exactly the pixels whose ray is alive,
    /// in increasing order (the Scatter writes rely on it), and each list is a subset of
    /// the one before.
    #[test]
    fn lists_hold_exactly_the_live_rays() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/matte.toml");
        let mut scene = crate::scene::load(std::path::Path::new(path)).unwrap();
        (scene.width, scene.height) = (64, 48);
        let gpu = GpuScene::new(&scene, 4);
        let mut b = CpuBackend::default();
        let n = 64 * 48;
        let mut f = b.begin(&gpu, n).unwrap();
        b.open_lists(&mut f, 4).unwrap();
        let mut layer = b.new_layer(&f).unwrap();
        b.set_tile(&mut f, &gpu.params).unwrap();
        b.camera(&mut f).unwrap();
        let mut before: Vec<u32> = (0..n as u32).collect();
        for bounce in 0..4usize {
            b.use_list(&mut f, bounce.checked_sub(1)).unwrap();
            b.intersect(&mut f).unwrap();
            b.shadows(&mut f).unwrap();
            b.lighting(&mut f, &mut layer).unwrap();
            b.reflect(&mut f).unwrap();
            b.compact(&mut f, bounce).unwrap();
            let live: Vec<u32> = before
                .iter()
                .copied()
                .filter(|&i| f.rays[i as usize].alive != 0)
                .collect();
            assert_eq!(f.lists[bounce], live, "list after bounce {bounce}");
            before = live;
        }
        // Mostly matte: few rays live past the first hit.
        assert!(
            f.lists[0].len() < n as usize / 4,
            "{} live",
            f.lists[0].len()
        );
        assert!(!f.lists[0].is_empty());
    }
}

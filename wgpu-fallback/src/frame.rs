//! A frame on the engine: the scene and one tile's buffers, the layers, the bind groups
//! of the stages that read only these, and the memory plan that sizes the tile.

use strata_kernels::frame_bytes::{PixelBytes, RGB8_BYTES};
use strata_kernels::registry::{Buf, Stage};
use strata_kernels::{BvhNode, BvhSphere, Light, Params, Sphere, Texel};

use crate::device::Gpu;
use crate::engine::{Engine, Layout};
use crate::error::WgpuError;
use crate::loops;
use crate::pipelines::bind;
use crate::shaders::{Module, WORKGROUP_SIZE};

/// The bvh layout's arrays (built on the host; see kernels-ptx's BvhNode).
#[derive(Clone, Copy, Debug)]
pub struct BvhArrays<'a> {
    pub nodes: &'a [BvhNode],
    pub spheres: &'a [BvhSphere],
    pub ids: &'a [u32],
}

/// One bounce's work list: the count and the tile pixels (written by compact), the
/// indirect dispatch over them (written by list_dispatch), and the bind groups that read
/// or write them.
pub struct WorkList {
    pub(crate) entries: wgpu::Buffer,
    pub(crate) args: wgpu::Buffer,
    /// Group 1 of each listed pipeline, reading this list: intersect, shadows, lighting,
    /// reflect, lerp, compact.
    pub(crate) work: [wgpu::BindGroup; 6],
    /// Group 0 of compact_all and of compact, appending to this list.
    pub(crate) into: [wgpu::BindGroup; 2],
    /// Group 0 of list_dispatch for this list.
    pub(crate) dispatch: wgpu::BindGroup,
    /// Group 1 of the listed fused stage, made with its first dispatch over this list.
    pub(crate) fused: std::cell::OnceCell<wgpu::BindGroup>,
}

/// One tile's buffers and the scene, with the bind groups of the stages that use only
/// these.
pub struct Frame {
    pub(crate) params: Params,
    /// `Params::test_precision` of the pipelines its bind groups were made for.
    pub(crate) precision: u32,
    pub(crate) capacity: u64,
    pub(crate) params_buf: wgpu::Buffer,
    pub(crate) spheres: wgpu::Buffer,
    pub(crate) lights: wgpu::Buffer,
    pub(crate) staging: wgpu::Buffer,
    /// The 8-bit image, packed r, g, b ([`strata_kernels::quantize::rgb8_words`]), and its
    /// readback.
    pub(crate) rgb8: wgpu::Buffer,
    pub(crate) staging8: wgpu::Buffer,
    pub(crate) camera: wgpu::BindGroup,
    /// One bind group per sphere range (loops.rs), dispatched in order.
    pub(crate) intersect: Vec<wgpu::BindGroup>,
    pub(crate) shadows: Vec<wgpu::BindGroup>,
    pub(crate) reflect: wgpu::BindGroup,
    /// The megakernel's bounce count (one u32) and the value it holds, once one ran.
    pub(crate) mega_bounces: Option<(u32, wgpu::Buffer)>,
    /// Whether lighting runs with the highlight term (see [`Engine::specialise`]).
    pub(crate) specular: bool,
    /// What intersect's, shadows' and reflect's bind groups are made of, to make them
    /// again for the listed pipelines (a derived layout serves its own pipeline only).
    pub(crate) sources: Box<GroupSources>,
    /// `--compact on`: intersect's, shadows' and reflect's bind groups for the listed
    /// pipelines.
    pub(crate) listed_groups: Option<Box<StageGroups>>,
    /// `--compact on`: one work list per bounce after the first, and the one the stages
    /// run over now.
    pub(crate) lists: Vec<WorkList>,
    pub(crate) active: Option<usize>,
    /// A scene with glass: the tree's buffers (tree.rs), made by `open_tree`.
    pub(crate) tree: Option<TreeBuffers>,
}

/// The tree's queue of spawned rays, its chunk counts and the read-back of their total.
pub(crate) struct TreeBuffers {
    pub(crate) spawned: wgpu::Buffer,
    pub(crate) sums: wgpu::Buffer,
    pub(crate) total: wgpu::Buffer,
    /// The total the last scan read back: the next queue's length.
    pub(crate) entries: u32,
}

/// Intersect's bind groups (one per sphere range), shadows' (likewise) and reflect's.
pub(crate) type StageGroups = (Vec<wgpu::BindGroup>, Vec<wgpu::BindGroup>, wgpu::BindGroup);

/// The buffers of a frame's intersect, shadows and reflect bind groups.
pub(crate) struct GroupSources {
    pub(crate) params: wgpu::Buffer,
    pub(crate) spheres: wgpu::Buffer,
    pub(crate) lights: wgpu::Buffer,
    pub(crate) rays: wgpu::Buffer,
    pub(crate) hits: wgpu::Buffer,
    pub(crate) mask: wgpu::Buffer,
    /// Every sphere range, a uniform slot each: the intersect ranges, then the shadows.
    pub(crate) ranges: wgpu::Buffer,
    pub(crate) slot: u64,
    pub(crate) intersect_ranges: usize,
    pub(crate) shadows_ranges: usize,
    /// The bvh layout's nodes, leaf spheres and ids.
    pub(crate) bvh: Option<[wgpu::Buffer; 3]>,
}

impl GroupSources {
    /// The frame's own buffer `b` (the scene's, the tile's, the hierarchy's), if it holds
    /// one; a layer, the image, a work list and a sphere range are a dispatch's.
    pub(crate) fn get(&self, b: Buf) -> Option<wgpu::BindingResource<'_>> {
        let bvh = |k: usize| self.bvh.as_ref().map(|t| t[k].as_entire_binding());
        Some(match b {
            Buf::Params => self.params.as_entire_binding(),
            Buf::Spheres => self.spheres.as_entire_binding(),
            Buf::Lights => self.lights.as_entire_binding(),
            Buf::Rays => self.rays.as_entire_binding(),
            Buf::Hits => self.hits.as_entire_binding(),
            Buf::Mask => self.mask.as_entire_binding(),
            Buf::Nodes => bvh(0)?,
            Buf::LeafSpheres => bvh(1)?,
            Buf::Ids => bvh(2)?,
            _ => return None,
        })
    }

    /// The bind groups of `[intersect, shadows, reflect]` (of the modules `modules`).
    pub(crate) fn groups(
        &self,
        g: &Gpu,
        pipelines: [(&wgpu::ComputePipeline, Module); 3],
    ) -> StageGroups {
        let [intersect, shadows, reflect] = pipelines;
        let ranged = |(pipeline, module): (&wgpu::ComputePipeline, Module), k: usize| {
            let range = wgpu::BufferBinding {
                buffer: &self.ranges,
                offset: k as u64 * self.slot,
                size: wgpu::BufferSize::new(16),
            };
            bind(g, pipeline, module, |b| match b {
                Buf::Range => Some(wgpu::BindingResource::Buffer(range.clone())),
                b => self.get(b),
            })
        };
        let (i, s) = match &self.bvh {
            None => (
                (0..self.intersect_ranges)
                    .map(|k| ranged(intersect, k))
                    .collect(),
                (0..self.shadows_ranges)
                    .map(|k| ranged(shadows, self.intersect_ranges + k))
                    .collect(),
            ),
            Some(_) => (
                vec![bind(g, intersect.0, intersect.1, |b| self.get(b))],
                vec![bind(g, shadows.0, shadows.1, |b| self.get(b))],
            ),
        };
        let r = bind(g, reflect.0, reflect.1, |b| self.get(b));
        (i, s, r)
    }
}

/// One layer of the stack (or the image being unwound): a texel per tile pixel.
pub struct Layer {
    pub(crate) texels: wgpu::Buffer,
    /// lighting's bind group writing this layer.
    pub(crate) lighting: wgpu::BindGroup,
    /// The same for the listed pipeline (`--compact on`).
    pub(crate) lighting_listed: Option<wgpu::BindGroup>,
    /// lerp's bind group folding this layer into an image (the session's one image, so
    /// made once), and quantize's reading this layer as the image.
    pub(crate) lerp: std::cell::RefCell<Option<(wgpu::Buffer, wgpu::BindGroup)>>,
    pub(crate) quantize: std::cell::OnceCell<wgpu::BindGroup>,
    /// accumulate's bind group compositing this layer (the scratch layer) into an image
    /// (the session's one image, so made once).
    pub(crate) accumulate: std::cell::RefCell<Option<(wgpu::Buffer, wgpu::BindGroup)>>,
    /// lerp's bind group for the listed pipeline, made once likewise.
    pub(crate) lerp_listed: std::cell::RefCell<Option<(wgpu::Buffer, wgpu::BindGroup)>>,
    /// The fused stage's bind group writing this layer, over every pixel and over a work
    /// list, made with its first fused bounce.
    pub(crate) fused: std::cell::OnceCell<wgpu::BindGroup>,
    pub(crate) fused_listed: std::cell::OnceCell<wgpu::BindGroup>,
}

/// The one memory plan (strata_kernels::frame_bytes) with wgpu's own: the image's
/// read-back staging (a texel a pixel) and the 8-bit image with its staging (a word each).
pub(crate) fn pixel_bytes(mask_words: u32) -> PixelBytes {
    let px = PixelBytes::new(mask_words);
    px.with_extra(px.texel + 2 * RGB8_BYTES)
}

/// lerp's and accumulate's own buffers: the image folded into and the layer folded.
pub(crate) fn folding<'a>(
    image: &'a Layer,
    layer: &'a Layer,
    b: Buf,
) -> Option<wgpu::BindingResource<'a>> {
    match b {
        Buf::Image => Some(image.texels.as_entire_binding()),
        Buf::Layer => Some(layer.texels.as_entire_binding()),
        _ => None,
    }
}

impl Frame {
    /// Intersect's, shadows' and reflect's bind groups for the active work.
    pub(crate) fn stage_groups(
        &self,
    ) -> (&[wgpu::BindGroup], &[wgpu::BindGroup], &wgpu::BindGroup) {
        match (self.listed_groups.as_deref(), self.active) {
            (Some((i, s, r)), Some(_)) => (i, s, r),
            _ => (&self.intersect, &self.shadows, &self.reflect),
        }
    }
}

impl Engine {
    /// Writes `texels` into the start of `layer`.
    pub fn write_layer(&self, layer: &Layer, texels: &[Texel]) -> Result<(), WgpuError> {
        self.gpu
            .queue
            .write_buffer(&layer.texels, 0, bytemuck::cast_slice(texels));
        self.gpu.check("writing a layer")
    }

    /// The largest tile whose buffers fit the adapter's limits and the memory budget.
    pub fn max_tile_pixels(
        &self,
        num_spheres: usize,
        num_lights: usize,
        mask_words: u32,
        layers: u32,
    ) -> Result<u64, WgpuError> {
        let l = &self.gpu.limits;
        let storage = l.max_storage_buffer_binding_size.min(l.max_buffer_size);
        // Scene buffers cannot be split: they must fit as they are.
        for (name, bytes) in [
            (
                "spheres",
                num_spheres.max(1) as u64 * size_of::<Sphere>() as u64,
            ),
            (
                "lights",
                num_lights.max(1) as u64 * size_of::<Light>() as u64,
            ),
        ] {
            if bytes > storage {
                return Err(WgpuError::BufferTooLarge {
                    buffer: name,
                    bytes,
                    limit_name: "max_storage_buffer_binding_size",
                    limit: storage,
                });
            }
        }
        // A scene the loop budget cannot light is refused here, before any work.
        self.split(num_spheres as u32, num_lights as u32, mask_words)?;
        let px = pixel_bytes(mask_words);
        let per_buffer = storage / px.ray.max(px.hit).max(px.mask).max(px.texel);
        let total = px.total(layers);
        let budget = self.memory_budget / total;
        let dispatch =
            WORKGROUP_SIZE as u64 * (l.max_compute_workgroups_per_dimension as u64).pow(2);
        let mut tile = per_buffer.min(budget).min(dispatch);
        if let Some(cap) = self.max_tile_override {
            tile = tile.min(cap);
        }
        if tile == 0 {
            let (available, limit_name) = if per_buffer == 0 {
                (storage, "max_storage_buffer_binding_size")
            } else {
                (self.memory_budget, "memory budget")
            };
            return Err(WgpuError::TileTooSmall {
                bytes_per_pixel: total,
                available,
                limit_name,
            });
        }
        Ok(tile)
    }

    /// The sphere ranges of the intersect and shadows dispatches (loops.rs).
    pub(crate) fn split(
        &self,
        spheres: u32,
        lights: u32,
        mask_words: u32,
    ) -> Result<loops::Split, WgpuError> {
        let batch = match self.layout {
            Layout::Naive | Layout::Bvh => 1,
            Layout::Incremental | Layout::Hybrid => self.shared_capacity,
        };
        loops::split(
            self.layout,
            batch,
            spheres,
            lights,
            mask_words,
            self.loop_budget,
        )
    }

    /// Uploads the scene and allocates a frame for tiles of up to `tile_pixels` pixels.
    pub fn begin(
        &mut self,
        spheres: &[Sphere],
        lights: &[Light],
        params: &Params,
        tile_pixels: u64,
    ) -> Result<Frame, WgpuError> {
        self.begin_with(spheres, lights, None, params, tile_pixels)
    }

    /// [`Engine::begin`] for the bvh layout: also uploads the hierarchy, which its
    /// intersect and shadows stages read.
    pub fn begin_bvh(
        &mut self,
        spheres: &[Sphere],
        lights: &[Light],
        bvh: BvhArrays,
        params: &Params,
        tile_pixels: u64,
    ) -> Result<Frame, WgpuError> {
        self.begin_with(spheres, lights, Some(bvh), params, tile_pixels)
    }

    pub(crate) fn begin_with(
        &mut self,
        spheres: &[Sphere],
        lights: &[Light],
        bvh: Option<BvhArrays>,
        params: &Params,
        tile_pixels: u64,
    ) -> Result<Frame, WgpuError> {
        if (self.layout == Layout::Bvh) != bvh.is_some() {
            return Err(WgpuError::Pipeline {
                stage: "intersect",
                message: "the bvh layout needs the hierarchy (begin_bvh), and only it".into(),
            });
        }
        self.use_precision(params.test_precision)?;
        use wgpu::BufferUsages as U;
        let g = &self.gpu;
        let n = tile_pixels.max(1);
        let px = pixel_bytes(params.mask_words);
        let storage = U::STORAGE | U::COPY_DST;
        let params_buf = g.buffer(
            "params",
            size_of::<Params>() as u64,
            U::UNIFORM | U::COPY_DST,
        )?;
        let sphere_buf = g.buffer(
            "spheres",
            (spheres.len().max(1) * size_of::<Sphere>()) as u64,
            storage,
        )?;
        let light_buf = g.buffer(
            "lights",
            (lights.len().max(1) * size_of::<Light>()) as u64,
            storage,
        )?;
        let rays = g.buffer("rays", n * px.ray, storage)?;
        let hits = g.buffer("hits", n * px.hit, storage)?;
        let mask = g.buffer("shadow mask", n * px.mask, storage)?;
        let staging = g.buffer("image readback", n * px.texel, U::MAP_READ | U::COPY_DST)?;
        let rgb8_bytes = 4 * strata_kernels::quantize::rgb8_words(n as u32) as u64;
        let rgb8 = g.buffer("8-bit image", rgb8_bytes, U::STORAGE | U::COPY_SRC)?;
        let staging8 = g.buffer(
            "8-bit image readback",
            rgb8_bytes,
            U::MAP_READ | U::COPY_DST,
        )?;
        g.queue
            .write_buffer(&sphere_buf, 0, bytemuck::cast_slice(spheres));
        g.queue
            .write_buffer(&light_buf, 0, bytemuck::cast_slice(lights));

        let split = self.split(params.num_spheres, params.num_lights, params.mask_words)?;
        // Every range in one uniform buffer, a slot each at the adapter's offset alignment:
        // the intersect ranges, then the shadows ranges.
        let slot = (self.gpu.limits.min_uniform_buffer_offset_alignment as u64).max(16);
        let all: Vec<(u32, u32)> = split
            .intersect
            .iter()
            .chain(&split.shadows)
            .copied()
            .collect();
        let range_buf = g.buffer(
            "sphere ranges",
            all.len() as u64 * slot,
            U::UNIFORM | U::COPY_DST,
        )?;
        for (k, &(begin, end)) in all.iter().enumerate() {
            g.queue.write_buffer(
                &range_buf,
                k as u64 * slot,
                bytemuck::cast_slice(&[begin, end, 0, 0]),
            );
        }
        let bvh = match bvh {
            None => None,
            Some(b) => {
                let upload =
                    |name: &'static str, bytes: &[u8]| -> Result<wgpu::Buffer, WgpuError> {
                        let buf = g.buffer(name, bytes.len().max(4) as u64, storage)?;
                        g.queue.write_buffer(&buf, 0, bytes);
                        Ok(buf)
                    };
                Some([
                    upload("bvh nodes", bytemuck::cast_slice(b.nodes))?,
                    upload("bvh spheres", bytemuck::cast_slice(b.spheres))?,
                    upload("bvh ids", bytemuck::cast_slice(b.ids))?,
                ])
            }
        };
        let sources = GroupSources {
            params: params_buf.clone(),
            spheres: sphere_buf.clone(),
            lights: light_buf.clone(),
            rays,
            hits,
            mask,
            ranges: range_buf,
            slot,
            intersect_ranges: split.intersect.len(),
            shadows_ranges: split.shadows.len(),
            bvh,
        };
        let p = &self.pipelines;
        let camera = bind(g, &p.camera, Module::of(Stage::Camera, self.layout), |b| {
            sources.get(b)
        });
        let (intersect, shadows, reflect) =
            sources.groups(g, self.groups_of([&p.intersect, &p.shadows, &p.reflect]));
        g.check("allocating the frame")?;
        Ok(Frame {
            params: *params,
            precision: params.test_precision,
            capacity: n,
            params_buf,
            spheres: sphere_buf,
            lights: light_buf,
            staging,
            rgb8,
            staging8,
            camera,
            intersect,
            shadows,
            reflect,
            mega_bounces: None,
            sources: Box::new(sources),
            listed_groups: None,
            lists: Vec::new(),
            active: None,
            tree: None,
            specular: true,
        })
    }

    /// Uploads new spheres and lights (the counts `begin` was given) into the frame.
    pub fn update(
        &mut self,
        frame: &mut Frame,
        spheres: &[Sphere],
        lights: &[Light],
    ) -> Result<(), WgpuError> {
        let q = &self.gpu.queue;
        q.write_buffer(&frame.spheres, 0, bytemuck::cast_slice(spheres));
        q.write_buffer(&frame.lights, 0, bytemuck::cast_slice(lights));
        self.gpu.check("uploading the scene")
    }

    /// Chooses the frame's specialised pipelines, before its layers are made: without
    /// `specular` lighting leaves out the highlight term (exact where no sphere has
    /// specular > 0: the branch it removes could not be taken).
    pub fn specialise(&mut self, frame: &mut Frame, specular: bool) {
        frame.specular = specular;
    }

    pub fn new_layer(&mut self, frame: &Frame) -> Result<Layer, WgpuError> {
        use wgpu::BufferUsages as U;
        let g = &self.gpu;
        let texels = g.buffer(
            "layer",
            frame.capacity * size_of::<Texel>() as u64,
            U::STORAGE | U::COPY_SRC | U::COPY_DST,
        )?;
        let module = Module::of(Stage::Lighting, self.layout);
        let get = |b| match b {
            Buf::Layer => Some(texels.as_entire_binding()),
            b => frame.sources.get(b),
        };
        let lighting = bind(g, self.pipelines.lighting_for(frame.specular), module, get);
        let lighting_listed = match (&self.listed, frame.lists.is_empty()) {
            (Some(p), false) => Some(bind(g, p.lighting_for(frame.specular), module, get)),
            _ => None,
        };
        Ok(Layer {
            texels,
            lighting,
            lighting_listed,
            lerp: Default::default(),
            lerp_listed: Default::default(),
            quantize: Default::default(),
            accumulate: Default::default(),
            fused: Default::default(),
            fused_listed: Default::default(),
        })
    }

    /// Points the frame at a tile: the Params every stage of the tile reads.
    pub fn set_tile(&mut self, frame: &mut Frame, params: &Params) -> Result<(), WgpuError> {
        // The previous tile's commands must run with the previous Params.
        self.submit("finishing the previous tile")?;
        if params.test_precision != frame.precision {
            return Err(WgpuError::Pipeline {
                stage: "set_tile",
                message: "a frame renders in the precision it began with (begin a new one)".into(),
            });
        }
        let mut p = *params;
        p.shared_spheres = match self.layout {
            Layout::Naive | Layout::Bvh => 0,
            Layout::Incremental | Layout::Hybrid => self.shared_capacity.min(p.num_spheres).max(1),
        };
        assert!(
            p.tile_pixels() as u64 <= frame.capacity,
            "tile larger than the frame"
        );
        frame.params = p;
        self.gpu
            .queue
            .write_buffer(&frame.params_buf, 0, bytemuck::bytes_of(&p));
        Ok(())
    }

    /// `[intersect, shadows, reflect]` with their modules on the engine's layout.
    pub(crate) fn groups_of<'p>(
        &self,
        [i, s, r]: [&'p wgpu::ComputePipeline; 3],
    ) -> [(&'p wgpu::ComputePipeline, Module); 3] {
        let m = |stage| Module::of(stage, self.layout);
        [
            (i, m(Stage::Intersect)),
            (s, m(Stage::Shadows)),
            (r, m(Stage::Reflect)),
        ]
    }
}

//! The device side of Algorithm 3 on wgpu: the pipelines of the six stages, the buffers
//! of a frame (one tile's rays, hits, shadow masks, the scene), the layers, and one
//! compute pass per stage launch. The host loop and the layer stack are the layered
//! driver's (crate strata); this is what its `Backend` impl forwards to.
//!
//! Commands of a tile are recorded into one encoder and submitted when the tile is read
//! back (or when the timestamp query set fills), so a tile costs one round trip, not one
//! per launch; the per-tile Params are written with `Queue::write_buffer`, which lands
//! before the tile's submission.

use std::time::{Duration, Instant};

use strata_kernels::registry::{self, Arg, Buf, Stage};
use strata_kernels::{BvhNode, BvhSphere, Hit, Light, Params, Ray, Sphere, Texel};

use crate::device::{AdapterChoice, Gpu};
use crate::error::WgpuError;
use crate::loops;
use crate::shaders::{module_source_for, Module, LIST_DISPATCH};
use crate::timing::Timer;

/// How intersect holds the sphere list (the paper's three layouts), or the bvh layout
/// (intersect and shadows through the host's hierarchy: [`Engine::begin_bvh`]).
pub use strata_kernels::registry::Layout;

/// The module and entry point of the registry's intersect or shadows on `layout`: its
/// file ([`Module::of`]) and the name of its CUDA kernel over every pixel
/// (`intersect_hybrid`, `shadows_bvh`, ...), but for shadows over the flat list:
/// shadows.wgsl has one entry, `shadows`, for the paper's three layouts (the engine
/// dispatches it over sphere ranges), where CUDA has one kernel per layout.
fn on_layout(stage: Stage, layout: Layout) -> (Module, &'static str) {
    let module = Module::of(stage, layout);
    if stage == Stage::Shadows && layout.is_paper() {
        return (module, "shadows");
    }
    let kernel = registry::kernel(stage, registry::Variant::of(layout));
    (
        module,
        kernel.expect("in the registry on every layout").name,
    )
}

/// The fused stage's file ([`Module::of`]) and entry point (bounce_fused.wgsl has one
/// entry per layout of the sphere list; CUDA's one kernel serves them all). The naive
/// layout's is culled per subgroup (packet.wgsl) where the adapter has `subgroups`.
fn fused_stage(layout: Layout, subgroups: bool) -> (Module, &'static str) {
    let module = Module::of(Stage::BounceFused, layout);
    let entry = match layout {
        Layout::Naive if subgroups => "bounce_fused_packet",
        Layout::Naive => "bounce_fused_naive",
        Layout::Incremental => "bounce_fused_incremental",
        Layout::Hybrid => "bounce_fused_hybrid",
        Layout::Bvh => "bounce_fused_bvh",
    };
    (module, entry)
}

/// The bvh layout's arrays (built on the host; see kernels-ptx's BvhNode).
#[derive(Clone, Copy, Debug)]
pub struct BvhArrays<'a> {
    pub nodes: &'a [BvhNode],
    pub spheres: &'a [BvhSphere],
    pub ids: &'a [u32],
}

/// Threads per workgroup: WG_SIZE in types.wgsl.
pub const WORKGROUP_SIZE: u32 = 64;

/// Largest workgroup sphere cache, whatever the adapter allows (256 spheres = 12 KiB):
/// more would cut the workgroups a GPU core can hold for little gain.
pub const MAX_SHARED_SPHERES: u32 = 256;

/// Default bound on the bytes of one frame's tile buffers (rays, hits, masks, layers,
/// readback): images needing more are split into tiles.
pub const DEFAULT_MEMORY_BUDGET: u64 = 1 << 30;

#[derive(Clone, Debug)]
pub struct Options {
    pub layout: Layout,
    pub adapter: AdapterChoice,
    /// Use timestamp queries where the adapter has them (else wall time).
    pub timestamps: bool,
    /// Caps the tile size (tests of the tile split; the host sets it from
    /// STRATA_WGPU_MAX_TILE_PIXELS).
    pub max_tile_pixels: Option<u64>,
    pub memory_budget: u64,
    /// Caps the workgroup sphere cache below what the adapter allows (tests of the
    /// incremental layout's batch loop on small scenes).
    pub max_shared_spheres: Option<u32>,
    /// Bounds the loop iterations of a shader invocation, as llvmpipe does (tests of the
    /// sphere split on adapters without such a bound); the adapter's own bound, if any,
    /// still applies (loops.rs).
    pub max_loop_iterations: Option<u32>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            layout: Layout::Naive,
            adapter: AdapterChoice::default(),
            timestamps: true,
            max_tile_pixels: None,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            max_shared_spheres: None,
            max_loop_iterations: None,
        }
    }
}

struct Pipelines {
    camera: wgpu::ComputePipeline,
    intersect: wgpu::ComputePipeline,
    shadows: wgpu::ComputePipeline,
    lighting: wgpu::ComputePipeline,
    /// lighting.wgsl with the override constant SPECULAR = false: no highlight term, for
    /// a scene without a sphere of specular > 0 ([`Engine::specialise`]).
    lighting_nospec: wgpu::ComputePipeline,
    reflect: wgpu::ComputePipeline,
    lerp: wgpu::ComputePipeline,
    accumulate: wgpu::ComputePipeline,
    /// Made on the first `--pipeline mega` frame (most engines never run it).
    mega: Option<wgpu::ComputePipeline>,
    /// The fused stage of the engine's layout without and with the highlight term
    /// (indexed by `specular`), each made on the first fused bounce that needs it.
    fused: [Option<wgpu::ComputePipeline>; 2],
    quantize: wgpu::ComputePipeline,
}

pub struct Engine {
    gpu: Gpu,
    layout: Layout,
    /// Spheres the workgroup cache holds (SHARED_CAPACITY of intersect.wgsl).
    shared_capacity: u32,
    /// The pipelines of `precision` (`Params::test_precision`), and those of the other
    /// precision once a frame has asked for it.
    pipelines: Pipelines,
    precision: u32,
    other_pipelines: Option<Pipelines>,
    timer: Timer,
    max_tile_override: Option<u64>,
    memory_budget: u64,
    /// Loop iterations an invocation may run (None: unbounded); see loops.rs.
    loop_budget: Option<u32>,
    encoder: Option<wgpu::CommandEncoder>,
    rendered: bool,
    /// `--compact on`: the stages over a work list, made with the first lists.
    listed: Option<Box<Listed>>,
}

/// The pipelines of `--compact on` (shaders/compact.wgsl and each stage's module over
/// the work list at group 1, shaders.rs).
struct Listed {
    intersect: wgpu::ComputePipeline,
    shadows: wgpu::ComputePipeline,
    lighting: wgpu::ComputePipeline,
    /// With SPECULAR = false, as `Pipelines::lighting_nospec`.
    lighting_nospec: wgpu::ComputePipeline,
    reflect: wgpu::ComputePipeline,
    lerp: wgpu::ComputePipeline,
    /// The first bounce's compaction, over every pixel.
    compact_all: wgpu::ComputePipeline,
    /// A later bounce's, over a work list.
    compact: wgpu::ComputePipeline,
    list_dispatch: wgpu::ComputePipeline,
    /// As `Pipelines::fused`, over a work list.
    fused: [Option<wgpu::ComputePipeline>; 2],
}

/// One bounce's work list: the count and the tile pixels (written by compact), the
/// indirect dispatch over them (written by list_dispatch), and the bind groups that read
/// or write them.
pub struct WorkList {
    entries: wgpu::Buffer,
    args: wgpu::Buffer,
    /// Group 1 of each listed pipeline, reading this list: intersect, shadows, lighting,
    /// reflect, lerp, compact.
    work: [wgpu::BindGroup; 6],
    /// Group 0 of compact_all and of compact, appending to this list.
    into: [wgpu::BindGroup; 2],
    /// Group 0 of list_dispatch for this list.
    dispatch: wgpu::BindGroup,
    /// Group 1 of the listed fused stage, made with its first dispatch over this list.
    fused: std::cell::OnceCell<wgpu::BindGroup>,
}

/// How many threads a dispatch has: `pixels` of them, or what a work list's indirect
/// arguments say.
enum Size<'a> {
    Direct(u32),
    Indirect(&'a wgpu::Buffer),
}

/// One tile's buffers and the scene, with the bind groups of the stages that use only
/// these.
pub struct Frame {
    params: Params,
    /// `Params::test_precision` of the pipelines its bind groups were made for.
    precision: u32,
    capacity: u64,
    params_buf: wgpu::Buffer,
    spheres: wgpu::Buffer,
    lights: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// The 8-bit image, packed r, g, b ([`strata_kernels::quantize::rgb8_words`]), and its
    /// readback.
    rgb8: wgpu::Buffer,
    staging8: wgpu::Buffer,
    camera: wgpu::BindGroup,
    /// One bind group per sphere range (loops.rs), dispatched in order.
    intersect: Vec<wgpu::BindGroup>,
    shadows: Vec<wgpu::BindGroup>,
    reflect: wgpu::BindGroup,
    /// The megakernel's bounce count (one u32) and the value it holds, once one ran.
    mega_bounces: Option<(u32, wgpu::Buffer)>,
    /// Whether lighting runs with the highlight term (see [`Engine::specialise`]).
    specular: bool,
    /// What intersect's, shadows' and reflect's bind groups are made of, to make them
    /// again for the listed pipelines (a derived layout serves its own pipeline only).
    sources: Box<GroupSources>,
    /// `--compact on`: intersect's, shadows' and reflect's bind groups for the listed
    /// pipelines.
    listed_groups: Option<Box<StageGroups>>,
    /// `--compact on`: one work list per bounce after the first, and the one the stages
    /// run over now.
    lists: Vec<WorkList>,
    active: Option<usize>,
}

/// Intersect's bind groups (one per sphere range), shadows' (likewise) and reflect's.
type StageGroups = (Vec<wgpu::BindGroup>, Vec<wgpu::BindGroup>, wgpu::BindGroup);

/// The buffers of a frame's intersect, shadows and reflect bind groups.
struct GroupSources {
    params: wgpu::Buffer,
    spheres: wgpu::Buffer,
    lights: wgpu::Buffer,
    rays: wgpu::Buffer,
    hits: wgpu::Buffer,
    mask: wgpu::Buffer,
    /// Every sphere range, a uniform slot each: the intersect ranges, then the shadows.
    ranges: wgpu::Buffer,
    slot: u64,
    intersect_ranges: usize,
    shadows_ranges: usize,
    /// The bvh layout's nodes, leaf spheres and ids.
    bvh: Option<[wgpu::Buffer; 3]>,
}

impl GroupSources {
    /// The frame's own buffer `b` (the scene's, the tile's, the hierarchy's), if it holds
    /// one; a layer, the image, a work list and a sphere range are a dispatch's.
    fn get(&self, b: Buf) -> Option<wgpu::BindingResource<'_>> {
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
    fn groups(&self, g: &Gpu, pipelines: [(&wgpu::ComputePipeline, Module); 3]) -> StageGroups {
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
    texels: wgpu::Buffer,
    /// lighting's bind group writing this layer.
    lighting: wgpu::BindGroup,
    /// The same for the listed pipeline (`--compact on`).
    lighting_listed: Option<wgpu::BindGroup>,
    /// lerp's bind group folding this layer into an image (the session's one image, so
    /// made once), and quantize's reading this layer as the image.
    lerp: std::cell::RefCell<Option<(wgpu::Buffer, wgpu::BindGroup)>>,
    quantize: std::cell::OnceCell<wgpu::BindGroup>,
    /// accumulate's bind group compositing this layer (the scratch layer) into an image
    /// (the session's one image, so made once).
    accumulate: std::cell::RefCell<Option<(wgpu::Buffer, wgpu::BindGroup)>>,
    /// lerp's bind group for the listed pipeline, made once likewise.
    lerp_listed: std::cell::RefCell<Option<(wgpu::Buffer, wgpu::BindGroup)>>,
    /// The fused stage's bind group writing this layer, over every pixel and over a work
    /// list, made with its first fused bounce.
    fused: std::cell::OnceCell<wgpu::BindGroup>,
    fused_listed: std::cell::OnceCell<wgpu::BindGroup>,
}

/// Bytes per pixel of each tile buffer.
struct PixelBytes {
    ray: u64,
    hit: u64,
    mask: u64,
    texel: u64,
    /// The 8-bit image and its readback: 3 bytes a pixel rounded up to whole words fit in
    /// a word a pixel, so the plan holds for any tile.
    rgb8: u64,
}

impl PixelBytes {
    fn new(mask_words: u32) -> Self {
        PixelBytes {
            ray: size_of::<Ray>() as u64,
            hit: size_of::<Hit>() as u64,
            // At least a word: wgpu refuses zero-sized bindings (a scene without lights).
            mask: 4 * mask_words.max(1) as u64,
            texel: size_of::<Texel>() as u64,
            rgb8: 2 * size_of::<u32>() as u64,
        }
    }
    /// All of a frame's per-pixel bytes with `layers` layers, the image and the readbacks.
    fn total(&self, layers: u32) -> u64 {
        self.ray + self.hit + self.mask + self.texel * (layers as u64 + 2) + self.rgb8
    }
}

impl Engine {
    pub fn open(options: &Options) -> Result<Engine, WgpuError> {
        let gpu = Gpu::open(&options.adapter, options.timestamps)?;
        let sphere_bytes = size_of::<Sphere>() as u32;
        let shared_capacity = (gpu.limits.max_compute_workgroup_storage_size / sphere_bytes)
            .clamp(1, MAX_SHARED_SPHERES)
            .min(options.max_shared_spheres.unwrap_or(u32::MAX).max(1));
        let precision = strata_kernels::PRECISION_F32;
        let pipelines = Pipelines::new(&gpu, options.layout, shared_capacity, precision)?;
        let timer = Timer::new(&gpu)?;
        let max_tile_override = options.max_tile_pixels;
        let loop_budget = match (options.max_loop_iterations, loops::budget_of(&gpu.info)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        Ok(Engine {
            gpu,
            layout: options.layout,
            shared_capacity,
            pipelines,
            precision,
            other_pipelines: None,
            timer,
            max_tile_override,
            memory_budget: options.memory_budget,
            loop_budget,
            encoder: None,
            rendered: false,
            listed: None,
        })
    }

    pub fn adapter(&self) -> &crate::AdapterSummary {
        &self.gpu.info
    }

    /// Destroys the device, as a driver reset would lose it (tests of the lost-device
    /// error path; nothing else should call this).
    #[doc(hidden)]
    pub fn destroy_device_for_test(&self) {
        self.gpu.device.destroy();
    }

    /// Writes `texels` into the start of `layer`.
    pub fn write_layer(&self, layer: &Layer, texels: &[Texel]) -> Result<(), WgpuError> {
        self.gpu
            .queue
            .write_buffer(&layer.texels, 0, bytemuck::cast_slice(texels));
        self.gpu.check("writing a layer")
    }

    pub fn limits(&self) -> &wgpu::Limits {
        &self.gpu.limits
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    pub fn describe(&self) -> String {
        let name = self.layout.name();
        let layout = match self.layout.shared_spheres() {
            registry::SharedSpheres::None => name.to_string(),
            registry::SharedSpheres::Batches => {
                format!("{name}, batches of {}", self.shared_capacity)
            }
            registry::SharedSpheres::Prefix => {
                format!("{name}, prefix of {}", self.shared_capacity)
            }
        };
        let loops = match self.loop_budget {
            Some(n) => format!("; loops bounded at {n} per invocation"),
            None => String::new(),
        };
        format!(
            "wgpu {} [{layout}{loops}; device time: {}]",
            self.gpu.info,
            self.timer.source()
        )
    }

    /// Device time of the stages of the last render.
    pub fn device_time(&self) -> Option<Duration> {
        self.rendered.then(|| self.timer.total())
    }

    /// Device time per stage of the last render, from timestamp queries (empty where the
    /// adapter has none).
    pub fn stage_times(&self) -> Vec<(&'static str, Duration)> {
        self.timer.stages().to_vec()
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
        let px = PixelBytes::new(mask_words);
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
    fn split(&self, spheres: u32, lights: u32, mask_words: u32) -> Result<loops::Split, WgpuError> {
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

    fn begin_with(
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
        let px = PixelBytes::new(params.mask_words);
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

    /// Forgets the last frame's timings: a new frame of a session begins.
    pub fn start_frame(&mut self) {
        self.timer.reset();
        self.rendered = true;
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

    pub fn camera(&mut self, f: &Frame) -> Result<(), WgpuError> {
        self.dispatch(Stage::Camera, &f.camera, f.params.tile_pixels())
    }
    pub fn intersect(&mut self, f: &Frame) -> Result<(), WgpuError> {
        for group in f.stage_groups().0 {
            self.dispatch_work(f, Stage::Intersect, group)?;
        }
        Ok(())
    }
    pub fn shadows(&mut self, f: &Frame) -> Result<(), WgpuError> {
        for group in f.stage_groups().1 {
            self.dispatch_work(f, Stage::Shadows, group)?;
        }
        Ok(())
    }
    pub fn lighting(&mut self, f: &Frame, layer: &Layer) -> Result<(), WgpuError> {
        let group = match f.active {
            None => &layer.lighting,
            Some(_) => layer
                .lighting_listed
                .as_ref()
                .expect("a frame with work lists makes its layers' listed groups"),
        };
        self.dispatch_work(f, Stage::Lighting, group)
    }
    pub fn reflect(&mut self, f: &Frame) -> Result<(), WgpuError> {
        self.dispatch_work(f, Stage::Reflect, f.stage_groups().2)
    }

    /// Allocates `count` work lists for the frame's tile size (`--compact on`), making
    /// the listed pipelines on first use.
    pub fn open_lists(&mut self, f: &mut Frame, count: usize) -> Result<(), WgpuError> {
        if self.listed.is_none() {
            self.listed = Some(Box::new(Listed::new(
                &self.gpu,
                self.layout,
                self.shared_capacity,
                self.precision,
            )?));
        }
        let (g, p) = (&self.gpu, self.listed.as_ref().expect("made above"));
        use wgpu::BufferUsages as U;
        let groups = self.groups_of([&p.intersect, &p.shadows, &p.reflect]);
        f.listed_groups = Some(Box::new(f.sources.groups(g, groups)));
        let compact = Module::of(Stage::Compact, self.layout);
        f.lists.clear();
        for _ in 0..count {
            let entries = g.buffer("work list", (f.capacity + 1) * 4, U::STORAGE | U::COPY_DST)?;
            let args = g.buffer(
                "work list dispatch",
                12,
                U::STORAGE | U::INDIRECT | U::COPY_DST,
            )?;
            let work = |pipeline: &wgpu::ComputePipeline| {
                g.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("work list"),
                    layout: &pipeline.get_bind_group_layout(1),
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: entries.as_entire_binding(),
                    }],
                })
            };
            let into = |pipeline: &wgpu::ComputePipeline| {
                bind(g, pipeline, compact, |b| match b {
                    Buf::Next => Some(entries.as_entire_binding()),
                    b => f.sources.get(b),
                })
            };
            let dispatch = bind_at(
                g,
                &p.list_dispatch,
                "list_dispatch",
                list_dispatch_bindings(compact),
                |b| match b {
                    Buf::List => Some(entries.as_entire_binding()),
                    Buf::DispatchArgs => Some(args.as_entire_binding()),
                    _ => None,
                },
            );
            f.lists.push(WorkList {
                work: [
                    work(&p.intersect),
                    work(&p.shadows),
                    work(p.lighting_for(f.specular)),
                    work(&p.reflect),
                    work(&p.lerp),
                    work(&p.compact),
                ],
                into: [into(&p.compact_all), into(&p.compact)],
                dispatch,
                fused: Default::default(),
                entries,
                args,
            });
        }
        g.check("allocating the work lists")
    }

    /// The stages recorded from now on run over work list `list`, or every tile pixel.
    pub fn use_list(&mut self, f: &mut Frame, list: Option<usize>) -> Result<(), WgpuError> {
        assert!(
            list.is_none_or(|k| k < f.lists.len()),
            "no work list {list:?}"
        );
        f.active = list;
        Ok(())
    }

    /// Work list `list` = the pixels of the active work whose ray is alive, and its
    /// indirect dispatch, all on the device.
    pub fn compact(&mut self, f: &Frame, list: usize) -> Result<(), WgpuError> {
        let next = &f.lists[list];
        self.encoder().clear_buffer(&next.entries, 0, Some(4));
        let p = self.listed.as_ref().expect("open_lists made the pipelines");
        let (compact_all, compact, list_dispatch) = (
            p.compact_all.clone(),
            p.compact.clone(),
            p.list_dispatch.clone(),
        );
        let label = Stage::Compact.name();
        match f.active {
            None => self.pass(
                label,
                &compact_all,
                &[&next.into[0]],
                Size::Direct(f.params.tile_pixels()),
            )?,
            Some(k) => {
                let from = &f.lists[k];
                self.pass(
                    label,
                    &compact,
                    &[&next.into[1], &from.work[5]],
                    Size::Indirect(&from.args),
                )?
            }
        }
        self.pass(label, &list_dispatch, &[&next.dispatch], Size::Direct(1))
    }

    /// Records `stage` with `group` over the frame's active work: every tile pixel, or
    /// the active list (its listed pipeline, the list at group 1, dispatched indirectly).
    fn dispatch_work(
        &mut self,
        f: &Frame,
        stage: Stage,
        group: &wgpu::BindGroup,
    ) -> Result<(), WgpuError> {
        let Some(k) = f.active else {
            return self.dispatch_spec(stage, f.specular, group, f.params.tile_pixels());
        };
        let list = &f.lists[k];
        let p = self.listed.as_ref().expect("open_lists made the pipelines");
        let (pipeline, slot) = match stage {
            Stage::Intersect => (&p.intersect, 0),
            Stage::Shadows => (&p.shadows, 1),
            Stage::Lighting => (p.lighting_for(f.specular), 2),
            Stage::Reflect => (&p.reflect, 3),
            Stage::Lerp => (&p.lerp, 4),
            Stage::Camera
            | Stage::Quantize
            | Stage::Compact
            | Stage::Accumulate
            | Stage::Mega
            | Stage::BounceFused => unreachable!("{} is not dispatched here", stage.name()),
        };
        let pipeline = pipeline.clone();
        self.pass(
            stage.name(),
            &pipeline,
            &[group, &list.work[slot]],
            Size::Indirect(&list.args),
        )
    }

    pub fn lerp(&mut self, f: &Frame, image: &Layer, layer: &Layer) -> Result<(), WgpuError> {
        let listed = match f.active {
            Some(_) => Some(self.listed.as_ref().expect("open_lists made the pipelines")),
            None => None,
        };
        let (mut cached, pipeline) = match listed {
            None => (layer.lerp.borrow_mut(), &self.pipelines.lerp),
            Some(p) => (layer.lerp_listed.borrow_mut(), &p.lerp),
        };
        if cached
            .as_ref()
            .is_none_or(|(into, _)| *into != image.texels)
        {
            let group = bind(
                &self.gpu,
                pipeline,
                Module::of(Stage::Lerp, self.layout),
                |b| folding(image, layer, b).or_else(|| f.sources.get(b)),
            );
            *cached = Some((image.texels.clone(), group));
        }
        let (_, group) = cached.as_ref().expect("set above");
        self.dispatch_work(f, Stage::Lerp, group)
    }

    /// Forward accumulation: `layer` composited under `image` (accumulate.wgsl).
    pub fn accumulate(&mut self, f: &Frame, image: &Layer, layer: &Layer) -> Result<(), WgpuError> {
        let mut cached = layer.accumulate.borrow_mut();
        if cached
            .as_ref()
            .is_none_or(|(into, _)| *into != image.texels)
        {
            let module = Module::of(Stage::Accumulate, self.layout);
            let group = bind(&self.gpu, &self.pipelines.accumulate, module, |b| {
                folding(image, layer, b).or_else(|| f.sources.get(b))
            });
            *cached = Some((image.texels.clone(), group));
        }
        let (_, group) = cached.as_ref().expect("set above");
        self.dispatch(Stage::Accumulate, group, f.params.tile_pixels())
    }

    /// The megakernel: the camera and `bounces` bounces of every tile pixel composited
    /// forward into `image` in one dispatch (mega.wgsl).
    pub fn mega(&mut self, f: &mut Frame, image: &Layer, bounces: u32) -> Result<(), WgpuError> {
        if let Some(budget) = self.loop_budget {
            let p = &f.params;
            let iterations = loops::mega_iterations(p.num_spheres, p.num_lights, bounces);
            if iterations > budget as u64 {
                return Err(WgpuError::PipelineLoopBudget {
                    pipeline: "mega",
                    iterations,
                    budget,
                });
            }
        }
        if self.pipelines.mega.is_none() {
            self.pipelines.mega = Some(Pipelines::make(
                &self.gpu,
                Module::of(Stage::Mega, self.layout),
                "mega",
                self.shared_capacity,
                self.precision,
                &[],
            )?);
        }
        if f.mega_bounces.as_ref().map(|(n, _)| *n) != Some(bounces) {
            use wgpu::BufferUsages as U;
            let buf = self
                .gpu
                .buffer("mega bounces", 16, U::STORAGE | U::COPY_DST)?;
            self.gpu
                .queue
                .write_buffer(&buf, 0, bytemuck::bytes_of(&bounces));
            f.mega_bounces = Some((bounces, buf));
        }
        let (_, count) = f.mega_bounces.as_ref().expect("set above");
        let pipeline = self.pipelines.mega.as_ref().expect("made above");
        let group = bind(
            &self.gpu,
            pipeline,
            Module::of(Stage::Mega, self.layout),
            |b| match b {
                Buf::Image => Some(image.texels.as_entire_binding()),
                Buf::Bounces => Some(count.as_entire_binding()),
                b => f.sources.get(b),
            },
        );
        self.dispatch(Stage::Mega, &group, f.params.tile_pixels())
    }

    /// The fused pipeline's bounce (bounce_fused.wgsl, or bounce_fused_bvh.wgsl): the
    /// closest hit, the shadow rays, the texel into `layer` and the next ray of the
    /// active work in one dispatch, writing what intersect, shadows, lighting and reflect
    /// write of the layer and the rays.
    pub fn fused_bounce(&mut self, f: &Frame, layer: &Layer) -> Result<(), WgpuError> {
        if let Some(budget) = self.loop_budget {
            let p = &f.params;
            let iterations =
                loops::fused_iterations(self.layout, p.shared_spheres, p.num_spheres, p.num_lights);
            if iterations > budget as u64 {
                return Err(WgpuError::PipelineLoopBudget {
                    pipeline: "fused",
                    iterations,
                    budget,
                });
            }
        }
        let (stage, entry) = fused_stage(self.layout, self.gpu.subgroups);
        let listed = f.active.is_some();
        let slot = match listed {
            false => &mut self.pipelines.fused[f.specular as usize],
            true => {
                let p = self.listed.as_mut().expect("open_lists made the pipelines");
                &mut p.fused[f.specular as usize]
            }
        };
        if slot.is_none() {
            let constants: &[(&str, f64)] = match f.specular {
                true => &[],
                false => &[("SPECULAR", 0.0)],
            };
            *slot = Some(make_pipeline(
                &self.gpu,
                self.shared_capacity,
                listed,
                stage,
                entry,
                constants,
                self.precision,
            )?);
        }
        let pipeline = slot.clone().expect("made above");
        let cell = match listed {
            false => &layer.fused,
            true => &layer.fused_listed,
        };
        let group = cell.get_or_init(|| {
            bind(&self.gpu, &pipeline, stage, |b| match b {
                Buf::Layer => Some(layer.texels.as_entire_binding()),
                b => f.sources.get(b),
            })
        });
        let label = Stage::BounceFused.name();
        let Some(k) = f.active else {
            let pixels = f.params.tile_pixels();
            return self.pass(label, &pipeline, &[group], Size::Direct(pixels));
        };
        let list = &f.lists[k];
        let work = list.fused.get_or_init(|| {
            self.gpu
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("work list"),
                    layout: &pipeline.get_bind_group_layout(1),
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: list.entries.as_entire_binding(),
                    }],
                })
        });
        self.pass(label, &pipeline, &[group, work], Size::Indirect(&list.args))
    }

    pub fn clear(&mut self, _f: &Frame, image: &Layer) -> Result<(), WgpuError> {
        self.encoder().clear_buffer(&image.texels, 0, None);
        Ok(())
    }

    /// Runs the tile's commands and returns its texels, row-major over the tile.
    /// Submits the tile and hands its texels, while mapped, to `use_texels`.
    pub fn read_with<R>(
        &mut self,
        f: &Frame,
        image: &Layer,
        use_texels: impl FnOnce(&[Texel]) -> R,
    ) -> Result<R, WgpuError> {
        let bytes = f.params.tile_pixels() as u64 * size_of::<Texel>() as u64;
        self.encoder()
            .copy_buffer_to_buffer(&image.texels, 0, &f.staging, 0, bytes);
        self.submit_and_map("rendering a tile", &f.staging, bytes, "image readback")?
            .read(|view| use_texels(bytemuck::cast_slice(view)))
    }

    /// [`Engine::read_with`] of the 8-bit image: quantised on the device and packed r, g,
    /// b (`quantize::rgb8_word`), so 3 bytes a pixel come back.
    pub fn read_rgb8_with<R>(
        &mut self,
        f: &Frame,
        image: &Layer,
        use_bytes: impl FnOnce(&[u8]) -> R,
    ) -> Result<R, WgpuError> {
        let group = image.quantize.get_or_init(|| {
            let module = Module::of(Stage::Quantize, self.layout);
            bind(&self.gpu, &self.pipelines.quantize, module, |b| match b {
                Buf::Image => Some(image.texels.as_entire_binding()),
                Buf::Rgb8 => Some(f.rgb8.as_entire_binding()),
                b => f.sources.get(b),
            })
        });
        let pixels = f.params.tile_pixels();
        self.dispatch(Stage::Quantize, group, pixels)?;
        let bytes = strata_kernels::quantize::rgb8_words(pixels) as u64 * 4;
        self.encoder()
            .copy_buffer_to_buffer(&f.rgb8, 0, &f.staging8, 0, bytes);
        self.submit_and_map(
            "rendering a tile",
            &f.staging8,
            bytes,
            "8-bit image readback",
        )?
        .read(use_bytes)
    }

    fn encoder(&mut self) -> &mut wgpu::CommandEncoder {
        let device = &self.gpu.device;
        self.encoder.get_or_insert_with(|| {
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("strata tile"),
            })
        })
    }

    /// Records one launch of `stage`: ceil(pixels / WORKGROUP_SIZE) workgroups, timed
    /// under the stage's name.
    fn dispatch(
        &mut self,
        stage: Stage,
        group: &wgpu::BindGroup,
        pixels: u32,
    ) -> Result<(), WgpuError> {
        self.dispatch_spec(stage, true, group, pixels)
    }

    /// [`Engine::dispatch`] of the stage's pipeline specialised for `specular`.
    fn dispatch_spec(
        &mut self,
        stage: Stage,
        specular: bool,
        group: &wgpu::BindGroup,
        pixels: u32,
    ) -> Result<(), WgpuError> {
        let p = &self.pipelines;
        let pipeline = match stage {
            Stage::Lighting => p.lighting_for(specular),
            _ => p.get(stage),
        }
        .clone();
        self.pass(stage.name(), &pipeline, &[group], Size::Direct(pixels))
    }

    /// Records one compute pass of `pipeline` with `groups` at groups 0, 1, ...
    fn pass(
        &mut self,
        label: &'static str,
        pipeline: &wgpu::ComputePipeline,
        groups: &[&wgpu::BindGroup],
        size: Size,
    ) -> Result<(), WgpuError> {
        if self.timer.full() {
            self.submit(label)?;
        }
        let max_per_dim = self.gpu.limits.max_compute_workgroups_per_dimension;
        self.encoder();
        let (Some(encoder), timer) = (self.encoder.as_mut(), &mut self.timer) else {
            unreachable!("encoder() just made one");
        };
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(label),
            timestamp_writes: timer.next_pass(label),
        });
        pass.set_pipeline(pipeline);
        for (k, group) in groups.iter().enumerate() {
            pass.set_bind_group(k as u32, *group, &[]);
        }
        match size {
            Size::Direct(pixels) => {
                let (x, y) = grid(pixels, max_per_dim);
                pass.dispatch_workgroups(x, y, 1);
            }
            Size::Indirect(args) => pass.dispatch_workgroups_indirect(args, 0),
        }
        Ok(())
    }

    /// Submits what was recorded, waits for it, and checks for device faults.
    fn submit(&mut self, during: &'static str) -> Result<(), WgpuError> {
        let Some(encoder) = self.encoder.take() else {
            return Ok(());
        };
        self.submit_encoder(encoder, during, || ())
    }

    /// [`Engine::submit`] of a tile whose last command copies into `buffer`, mapped for
    /// reading in the same wait.
    fn submit_and_map<'b>(
        &mut self,
        during: &'static str,
        buffer: &'b wgpu::Buffer,
        bytes: u64,
        name: &'static str,
    ) -> Result<Mapping<'b>, WgpuError> {
        let encoder = self
            .encoder
            .take()
            .expect("the copy into the buffer was just recorded");
        self.submit_encoder(encoder, during, || Mapping::request(buffer, bytes, name))
    }

    /// Submits `encoder`, then asks for `map()`'s mappings and the timestamps' (a buffer
    /// may be mapped only once the submission that writes it is made), and waits once for
    /// all of it.
    fn submit_encoder<M>(
        &mut self,
        mut encoder: wgpu::CommandEncoder,
        during: &'static str,
        map: impl FnOnce() -> M,
    ) -> Result<M, WgpuError> {
        self.timer.before_submit(&mut encoder);
        let start = Instant::now();
        self.gpu.queue.submit([encoder.finish()]);
        let mapped = map();
        let ticks = self.timer.request_map();
        self.gpu.wait(during)?;
        let wall = start.elapsed();
        let ticks = ticks
            .map(|m| m.read(bytemuck::pod_collect_to_vec))
            .transpose()?;
        self.timer.record(ticks.as_deref(), wall);
        Ok(mapped)
    }
}

/// The workgroup grid of `pixels` threads: x up to the per-dimension limit, then rows.
fn grid(pixels: u32, max_per_dim: u32) -> (u32, u32) {
    let groups = pixels.div_ceil(WORKGROUP_SIZE).max(1);
    let x = groups.min(max_per_dim.max(1));
    (x, groups.div_ceil(x))
}

/// lerp's and accumulate's own buffers: the image folded into and the layer folded.
fn folding<'a>(image: &'a Layer, layer: &'a Layer, b: Buf) -> Option<wgpu::BindingResource<'a>> {
    match b {
        Buf::Image => Some(image.texels.as_entire_binding()),
        Buf::Layer => Some(layer.texels.as_entire_binding()),
        _ => None,
    }
}

/// Group 0 of `module`'s pipelines: binding k the k-th of the registry's arguments that
/// wgpu passes ([`Module::args`]).
fn bindings(module: Module) -> impl Iterator<Item = (u32, Arg)> {
    module.args().enumerate().map(|(k, a)| (k as u32, a))
}

/// compact.wgsl's `list_dispatch`: its bindings follow compact's.
fn list_dispatch_bindings(compact: Module) -> impl Iterator<Item = (u32, Arg)> {
    let after = compact.args().count() as u32;
    (after..).zip(LIST_DISPATCH)
}

/// A bind group of `pipeline`'s group 0 for `module`: each binding the buffer `get` gives
/// for its argument.
fn bind<'a>(
    gpu: &Gpu,
    pipeline: &wgpu::ComputePipeline,
    module: Module,
    get: impl Fn(Buf) -> Option<wgpu::BindingResource<'a>>,
) -> wgpu::BindGroup {
    bind_at(gpu, pipeline, module.name(), bindings(module), get)
}

fn bind_at<'a>(
    gpu: &Gpu,
    pipeline: &wgpu::ComputePipeline,
    label: &'static str,
    bindings: impl Iterator<Item = (u32, Arg)>,
    get: impl Fn(Buf) -> Option<wgpu::BindingResource<'a>>,
) -> wgpu::BindGroup {
    let entries: Vec<_> = bindings
        .map(|(binding, a)| wgpu::BindGroupEntry {
            binding,
            resource: get(a.buf)
                .unwrap_or_else(|| panic!("{label}: no {} buffer to bind", a.buf.name())),
        })
        .collect();
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    })
}

/// The bind group layout of `bindings`, as the registry declares them.
fn group_layout(
    gpu: &Gpu,
    label: &'static str,
    bindings: impl Iterator<Item = (u32, Arg)>,
) -> wgpu::BindGroupLayout {
    let entries: Vec<_> = bindings
        .map(|(binding, a)| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match a.buf.uniform() {
                    true => wgpu::BufferBindingType::Uniform,
                    false => wgpu::BufferBindingType::Storage {
                        read_only: !a.write,
                    },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    gpu.device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        })
}

/// A read mapping of the first `bytes` of a MAP_READ buffer, asked for before the wait
/// that completes it: one wait then serves the image and the timestamps. Dropping it
/// unmaps the buffer, read or not: a mapping left behind by a failed wait would otherwise
/// stay pending, and every later frame's map of that buffer would fail.
pub(crate) struct Mapping<'a> {
    buffer: &'a wgpu::Buffer,
    bytes: u64,
    name: &'static str,
    done: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    /// False once the map is known to have failed: the buffer is then not mapped by this
    /// request (it may be by another), so it must not be unmapped.
    held: bool,
}

impl Drop for Mapping<'_> {
    fn drop(&mut self) {
        // A map refused before it was read holds nothing either; unmapping a pending map
        // cancels it.
        let refused = matches!(self.done.try_recv(), Ok(Err(_)));
        if self.held && !refused {
            self.buffer.unmap();
        }
    }
}

impl<'a> Mapping<'a> {
    pub(crate) fn request(buffer: &'a wgpu::Buffer, bytes: u64, name: &'static str) -> Self {
        let (tx, done) = std::sync::mpsc::channel();
        buffer
            .slice(0..bytes)
            .map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        Mapping {
            buffer,
            bytes,
            name,
            done,
            held: true,
        }
    }

    /// After a wait: hands the mapped bytes to `use_view` (the drop then unmaps).
    pub(crate) fn read<R>(mut self, use_view: impl FnOnce(&[u8]) -> R) -> Result<R, WgpuError> {
        let name = self.name;
        let readback = |message: String| WgpuError::Readback {
            buffer: name,
            message,
        };
        match self.done.try_recv() {
            Err(_) => return Err(readback("the map callback did not run in the wait".into())),
            Ok(Err(e)) => {
                self.held = false;
                return Err(readback(e.to_string()));
            }
            Ok(Ok(())) => {}
        }
        let view = self
            .buffer
            .slice(0..self.bytes)
            .get_mapped_range()
            .map_err(|e| readback(e.to_string()))?;
        Ok(use_view(&view))
    }
}

impl Engine {
    /// `[intersect, shadows, reflect]` with their modules on the engine's layout.
    fn groups_of<'p>(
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

    /// Makes the pipelines of `precision` current (built on first use; f64 needs the
    /// adapter's SHADER_F64). A frame's bind groups belong to the pipelines current when
    /// it began.
    fn use_precision(&mut self, precision: u32) -> Result<(), WgpuError> {
        if precision == self.precision {
            return Ok(());
        }
        if precision == strata_kernels::PRECISION_F64 && !self.gpu.shader_f64 {
            return Err(WgpuError::NoShaderF64(self.gpu.info.to_string()));
        }
        let other = match self.other_pipelines.take() {
            Some(p) => p,
            None => Pipelines::new(&self.gpu, self.layout, self.shared_capacity, precision)?,
        };
        self.other_pipelines = Some(std::mem::replace(&mut self.pipelines, other));
        self.precision = precision;
        // The listed pipelines are made again in this precision when a frame opens lists.
        self.listed = None;
        Ok(())
    }
}

/// The compute pipeline of `entry` in `module` (over the work list at group 1 when
/// `listed`), its bind group layouts the registry's ([`group_layout`]), or the validation
/// error that refused it.
#[allow(clippy::too_many_arguments)]
fn make_pipeline(
    gpu: &Gpu,
    shared_capacity: u32,
    listed: bool,
    module: Module,
    entry: &str,
    constants: &[(&str, f64)],
    precision: u32,
) -> Result<wgpu::ComputePipeline, WgpuError> {
    let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let name = module.name();
    let source = module_source_for(module, shared_capacity, listed, precision, gpu.subgroups);
    let shader = gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(name),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
    let group0 = match entry {
        "list_dispatch" => group_layout(gpu, name, list_dispatch_bindings(module)),
        _ => group_layout(gpu, name, bindings(module)),
    };
    // The work list a listed module reads (shaders.rs, LISTED).
    let work = [(0, LIST_DISPATCH[0])];
    let group1 = listed.then(|| group_layout(gpu, "work list", work.into_iter()));
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = [Some(&group0), group1.as_ref()]
        .into_iter()
        .take(1 + listed as usize)
        .collect();
    let layout = gpu
        .device
        .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(name),
            bind_group_layouts: &groups,
            immediate_size: 0,
        });
    let pipeline = gpu
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(name),
            layout: Some(&layout),
            module: &shader,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            cache: None,
        });
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(WgpuError::Pipeline {
            stage: name,
            message: e.to_string(),
        }),
        None => Ok(pipeline),
    }
}

impl Listed {
    fn lighting_for(&self, specular: bool) -> &wgpu::ComputePipeline {
        match specular {
            true => &self.lighting,
            false => &self.lighting_nospec,
        }
    }
}

impl Frame {
    /// Intersect's, shadows' and reflect's bind groups for the active work.
    fn stage_groups(&self) -> (&[wgpu::BindGroup], &[wgpu::BindGroup], &wgpu::BindGroup) {
        match (self.listed_groups.as_deref(), self.active) {
            (Some((i, s, r)), Some(_)) => (i, s, r),
            _ => (&self.intersect, &self.shadows, &self.reflect),
        }
    }
}

impl Listed {
    fn new(
        gpu: &Gpu,
        layout: Layout,
        shared_capacity: u32,
        precision: u32,
    ) -> Result<Self, WgpuError> {
        let make = |listed, module, entry| {
            make_pipeline(gpu, shared_capacity, listed, module, entry, &[], precision)
        };
        let m = |stage| Module::of(stage, layout);
        Ok(Listed {
            intersect: {
                let (module, entry) = on_layout(Stage::Intersect, layout);
                make(true, module, entry)?
            },
            shadows: {
                let (module, entry) = on_layout(Stage::Shadows, layout);
                make(true, module, entry)?
            },
            lighting: make(true, m(Stage::Lighting), "lighting")?,
            lighting_nospec: make_pipeline(
                gpu,
                shared_capacity,
                true,
                m(Stage::Lighting),
                "lighting",
                &[("SPECULAR", 0.0)],
                precision,
            )?,
            reflect: make(true, m(Stage::Reflect), "reflect")?,
            lerp: make(true, m(Stage::Lerp), "lerp")?,
            compact_all: make(false, m(Stage::Compact), "compact")?,
            compact: make(true, m(Stage::Compact), "compact")?,
            list_dispatch: make(false, m(Stage::Compact), "list_dispatch")?,
            fused: [None, None],
        })
    }
}

impl Pipelines {
    /// The pipeline of `stage`'s entry point `entry`, its module built behind the shared
    /// declarations.
    fn make(
        gpu: &Gpu,
        module: Module,
        entry: &str,
        shared_capacity: u32,
        precision: u32,
        constants: &[(&str, f64)],
    ) -> Result<wgpu::ComputePipeline, WgpuError> {
        make_pipeline(
            gpu,
            shared_capacity,
            false,
            module,
            entry,
            constants,
            precision,
        )
    }

    fn new(
        gpu: &Gpu,
        layout: Layout,
        shared_capacity: u32,
        precision: u32,
    ) -> Result<Self, WgpuError> {
        let make_with = |stage: Stage, entry: &str, constants: &[(&str, f64)]| {
            let module = Module::of(stage, layout);
            Self::make(gpu, module, entry, shared_capacity, precision, constants)
        };
        let make = |stage: Stage| make_with(stage, stage.name(), &[]);
        let on = |stage| {
            let (module, entry) = on_layout(stage, layout);
            Self::make(gpu, module, entry, shared_capacity, precision, &[])
        };
        Ok(Pipelines {
            camera: make(Stage::Camera)?,
            intersect: on(Stage::Intersect)?,
            shadows: on(Stage::Shadows)?,
            lighting: make(Stage::Lighting)?,
            lighting_nospec: make_with(Stage::Lighting, "lighting", &[("SPECULAR", 0.0)])?,
            reflect: make(Stage::Reflect)?,
            lerp: make(Stage::Lerp)?,
            accumulate: make(Stage::Accumulate)?,
            mega: None,
            fused: [None, None],
            quantize: make(Stage::Quantize)?,
        })
    }

    fn lighting_for(&self, specular: bool) -> &wgpu::ComputePipeline {
        match specular {
            true => &self.lighting,
            false => &self.lighting_nospec,
        }
    }

    fn get(&self, stage: Stage) -> &wgpu::ComputePipeline {
        match stage {
            Stage::Camera => &self.camera,
            // On the bvh layout, its own modules' pipelines.
            Stage::Intersect => &self.intersect,
            Stage::Shadows => &self.shadows,
            Stage::Lighting => &self.lighting,
            Stage::Reflect => &self.reflect,
            Stage::Lerp => &self.lerp,
            Stage::Accumulate => &self.accumulate,
            Stage::Mega => self.mega.as_ref().expect("made before its first dispatch"),
            Stage::Quantize => &self.quantize,
            Stage::Compact => unreachable!("compact's pipelines are the listed ones"),
            Stage::BounceFused => unreachable!("the fused stage is dispatched by fused_bounce"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn staging(gpu: &Gpu) -> wgpu::Buffer {
        gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("test staging"),
            size: 256,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// A frame whose wait failed drops its mapping unread; the next frame must still be
    /// able to map the same staging buffer.
    #[test]
    fn an_unread_mapping_frees_its_buffer() {
        let gpu = Gpu::open(&AdapterChoice::default(), false)
            .unwrap_or_else(|e| panic!("this test needs a wgpu adapter (lavapipe on CI): {e}"));
        let buffer = staging(&gpu);
        drop(Mapping::request(&buffer, 256, "abandoned"));
        let next = Mapping::request(&buffer, 256, "next");
        gpu.wait("mapping again").unwrap();
        assert_eq!(next.read(|view| view.len()).unwrap(), 256);
        gpu.check("after the read").unwrap();
    }

    /// A map refused because the buffer is already mapped leaves that mapping alone.
    #[test]
    fn a_refused_mapping_leaves_the_other_mapped() {
        let gpu = Gpu::open(&AdapterChoice::default(), false)
            .unwrap_or_else(|e| panic!("this test needs a wgpu adapter (lavapipe on CI): {e}"));
        let buffer = staging(&gpu);
        let first = Mapping::request(&buffer, 256, "first");
        let refused = Mapping::request(&buffer, 256, "refused");
        gpu.wait("mapping twice").unwrap();
        assert!(matches!(
            refused.read(|_| ()),
            Err(WgpuError::Readback {
                buffer: "refused",
                ..
            })
        ));
        let dropped = Mapping::request(&buffer, 256, "refused, dropped unread");
        gpu.wait("mapping a third time").unwrap();
        drop(dropped);
        assert_eq!(first.read(|view| view.len()).unwrap(), 256);
        gpu.check("after both").unwrap();
    }
}

//! The CUDA backend: the stages of kernels-ptx (src/entry.rs, shipped as PTX) launched
//! through the driver API with cudarc, which loads libcuda at run time, so one binary
//! runs with or without a GPU.
//!
//! Per render the device holds the scene, one tile's rays, hits and shadow masks, and the
//! whole layer stack (one buffer per bounce plus the image being unwound); the host holds
//! the stack as a `Vec` of those buffers ([`crate::layered`]), unwinds it with the `lerp`
//! kernel on the device, and copies each tile's final image back once.

mod devices;
mod error;
mod frame;
mod kernels;
mod launch;
mod memory;
mod options;
mod tree;

use std::sync::Arc;
use std::time::Duration;

use cudarc::driver::sys::{self, CUfunction_attribute};
use cudarc::driver::{
    CudaContext, CudaFunction, CudaSlice, CudaStream, PinnedHostSlice, PushKernelArg,
};
use strata_kernels::registry::{Buf, Kernel, Shared, SharedSpheres, Stage, Variant, Walk};
use strata_kernels::{Params, Sphere, Texel};

use devices::driver_version;
pub use devices::{list_devices, DeviceInfo};
use error::Context;
pub use error::CudaError;
pub use frame::{CudaBvh, CudaFrame, CudaLayer, CudaTree};
pub use kernels::{ptx_isa, PTX};
use kernels::{Kernels, Module};
use launch::{DeviceLimits, StageTimer};
use memory::DeviceBuffer;
pub use memory::MemoryPlan;
pub use options::CudaOptions;

use super::{Backend, BackendKind, Layout};
use crate::scene::gpu::GpuScene;

/// Memory left to the driver, the module and the events: out of the free memory, never
/// planned for layers.
fn headroom(total: u64) -> u64 {
    (total / 20).clamp(64 << 20, 512 << 20)
}

/// Tiles larger than this are split: Params counts tile pixels in u32, and a tile of 2^30
/// pixels already fills the GPU many times over.
const MAX_TILE_PIXELS: u64 = 1 << 30;

pub struct CudaBackend {
    ctx: Arc<CudaContext>,
    stream: Arc<CudaStream>,
    /// The default module's kernels (robust roots in f32), loaded when the backend opens.
    kernels: Kernels,
    /// The any-test module's, loaded for the first session whose scene asks for another
    /// sphere test.
    any_test: Option<Kernels>,
    limits: DeviceLimits,
    layout: Layout,
    opts: CudaOptions,
    name: String,
    compute: (i32, i32),
    driver: String,
    timer: StageTimer,
    /// Page-locked host buffer the image is copied into: a DMA straight from the GPU,
    /// several times faster than a copy into fresh pageable memory. Kept between renders
    /// of the same tile size.
    staging: Option<PinnedHostSlice<u8>>,
    /// Between start_recording and end_recording: launches go into a graph, untimed.
    recording: bool,
}

/// Larger tiles are read back through pageable memory rather than pinning this much.
const MAX_STAGING_BYTES: usize = 512 << 20;

impl CudaBackend {
    /// The bvh layout's walk (`open` refused a bad STRATA_CUDA_BVH_WALK).
    fn walk(&self) -> Walk {
        self.opts.bvh_walk.as_ref().copied().unwrap_or_default()
    }

    /// Opens GPU `opts.device`: finds libcuda, loads the PTX module and every kernel.
    /// Fails with a clear [`CudaError`] (never a panic) when there is no driver, no GPU, a
    /// GPU older than Volta, or a driver too old for the PTX.
    pub fn open(layout: Layout, opts: CudaOptions) -> Result<CudaBackend, CudaError> {
        if let Err(v) = &opts.bvh_walk {
            return Err(CudaError::BadWalk(v.clone()));
        }
        // cudarc panics on the first driver call when libcuda is missing: look first.
        // SAFETY: only tries to dlopen the library (and closes it again).
        if !unsafe { sys::is_culib_present() } {
            return Err(CudaError::NoDriver);
        }
        cudarc::driver::result::init().map_err(|e| CudaError::NoDevice(format!("cuInit: {e}")))?;
        let count = cudarc::driver::result::device::get_count().ctx("cuDeviceGetCount")?;
        if count <= opts.device as i32 {
            return Err(CudaError::NoDevice(format!(
                "{count} CUDA devices, device {} asked for",
                opts.device
            )));
        }
        let driver = driver_version()?;
        let ctx = CudaContext::new(opts.device)
            .ctx(format!("creating a context on GPU {}", opts.device))?;
        // SAFETY: the backend uses one stream for everything, so cudarc's per-buffer
        // events (for ordering across streams) would only add work.
        unsafe { ctx.disable_event_tracking() };
        let name = ctx.name().ctx("cuDeviceGetName")?;
        let compute = ctx
            .compute_capability()
            .ctx("reading the compute capability")?;
        if compute.0 < 7 {
            return Err(CudaError::DeviceTooOld {
                name,
                major: compute.0,
                minor: compute.1,
            });
        }
        let kernels = Kernels::load(&ctx, &driver, Module::Robust)?;
        let limits = DeviceLimits::query(&ctx)?;
        let stream = ctx.new_stream().ctx("creating a stream")?;
        let timer = StageTimer::new(&ctx);
        Ok(CudaBackend {
            ctx,
            stream,
            kernels,
            any_test: None,
            limits,
            layout,
            opts,
            name,
            compute,
            driver,
            timer,
            staging: None,
            recording: false,
        })
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Copies the first `bytes` of `src` to the host, waits for it and hands them to
    /// `use_bytes`: through the pinned staging buffer (grown when too small, kept between
    /// renders: a DMA straight from the GPU), or pageable memory above MAX_STAGING_BYTES.
    /// Timed as its own stage, outside the kernel time (`device_time`).
    fn read_back(
        &mut self,
        src: &CudaSlice<u8>,
        bytes: usize,
        buffer: &'static str,
        use_bytes: impl FnOnce(&[u8]),
    ) -> Result<(), CudaError> {
        let copy_error = |source| CudaError::Copy {
            buffer,
            bytes: bytes as u64,
            source,
        };
        let sync_error = |source| CudaError::Async {
            at: "the image read-back",
            source,
        };
        if bytes > MAX_STAGING_BYTES {
            let mut host = vec![0u8; bytes];
            let slot = self.timer.start(launch::READ_BACK, &self.stream)?;
            self.stream
                .memcpy_dtoh(&src.slice(..bytes), &mut host)
                .map_err(copy_error)?;
            self.timer.end(slot, &self.stream)?;
            self.stream.synchronize().map_err(sync_error)?;
            use_bytes(&host);
            return Ok(());
        }
        if self.staging.as_ref().is_none_or(|s| s.len() < bytes) {
            self.staging = None;
            // SAFETY: the buffer is only read after a copy below has filled it; flags 0
            // (not write-combined) because the host reads it.
            let buf = unsafe { self.ctx.alloc_pinned_with_flags::<u8>(bytes, 0) };
            self.staging = Some(buf.map_err(|source| CudaError::Alloc {
                buffer: "pinned read-back staging",
                bytes: bytes as u64,
                source,
            })?);
        }
        let staging = self.staging.as_mut().expect("allocated above");
        // cudarc copies the destination's whole length: hand it exactly `bytes` of the
        // (pinned, so still DMA'd) staging memory.
        let dst = &mut staging.as_mut_slice().map_err(sync_error)?[..bytes];
        let slot = self.timer.start(launch::READ_BACK, &self.stream)?;
        self.stream
            .memcpy_dtoh(&src.slice(..bytes), dst)
            .map_err(copy_error)?;
        self.timer.end(slot, &self.stream)?;
        self.stream.synchronize().map_err(sync_error)?;
        use_bytes(
            &self
                .staging
                .as_ref()
                .expect("allocated above")
                .as_slice()
                .map_err(sync_error)?[..bytes],
        );
        Ok(())
    }

    /// The dynamic shared memory of the layout's intersect and shadows kernels over the flat
    /// sphere list: one incremental batch, or the hybrid prefix (none for naive).
    fn sphere_shared_bytes(&self, f: &CudaFrame) -> u32 {
        let sphere = size_of::<Sphere>() as u32;
        match self.layout.shared_spheres() {
            SharedSpheres::None => 0,
            SharedSpheres::Batches => f.shared_spheres * sphere,
            SharedSpheres::Prefix => f.shared_spheres.min(f.params_host.num_spheres) * sphere,
        }
    }

    /// The kernels of `module`, loading (JIT-compiling) the any-test module on its first
    /// use, which is a session's `begin`: never inside a graph's capture.
    fn kernels(&mut self, module: Module) -> Result<&Kernels, CudaError> {
        match module {
            Module::Robust => Ok(&self.kernels),
            Module::AnyTest => {
                let k = match self.any_test.take() {
                    Some(k) => k,
                    None => Kernels::load(&self.ctx, &self.driver, Module::AnyTest)?,
                };
                Ok(self.any_test.insert(k))
            }
        }
    }

    /// Launches `stage`'s kernel for the frame's variant (the layout, the active work list,
    /// the plan's features: the registry's choice) over the tile's pixels, its arguments
    /// named by the registry ([`CudaFrame::args`]: the launch's `own` buffers, else the
    /// frame's) and its shared memory by the stage's launch shape, timed under the
    /// stage's name.
    fn run(
        &mut self,
        stage: Stage,
        f: &CudaFrame,
        own: &[(Buf, &CudaSlice<u8>)],
    ) -> Result<(), CudaError> {
        let v = Variant {
            layout: self.layout,
            listed: f.active.is_some(),
            specular: f.features.specular,
            walk: self.walk(),
        };
        let (kernel, function) = self.kernels(f.module)?.get(stage, v)?;
        let args = f.args(kernel, own)?;
        let shared = match (stage.launch().shared, kernel.walk) {
            (Shared::None, _) | (Shared::Spheres, Some(_)) => 0,
            (Shared::Spheres, None) => self.sphere_shared_bytes(f),
            // The block scan's flags and the block's run start.
            (Shared::Scan, _) => (launch::BLOCK_THREADS + 1) * 4,
        };
        let threads = stage.launch().threads.count(f.params_host.tile_pixels()) as u64;
        self.launch(stage.name(), kernel, &function, threads, shared, &args)
    }

    /// Launches `f` over `pixels` threads with `args` (device pointers, in the order of
    /// the kernel's parameters), timed as `stage`; syncs after it in debug mode.
    fn launch(
        &mut self,
        stage: &'static str,
        kernel: &'static Kernel,
        f: &CudaFunction,
        pixels: u64,
        shared: u32,
        args: &[&CudaSlice<u8>],
    ) -> Result<(), CudaError> {
        // The driver cannot see a kernel's parameter list: a host that passes too few
        // buffers would let the kernel read garbage pointers.
        // (The PTX was checked against the same table when the module loaded.)
        if kernel.params() != args.len() {
            return Err(CudaError::Arity {
                kernel: kernel.name,
                passed: args.len(),
                expected: Some(kernel.params()),
            });
        }
        let kernel = kernel.name;
        let cfg = launch::config(pixels, shared);
        // A recorded launch is timed as part of its replay.
        let slot = match self.recording {
            false => Some(self.timer.start(stage, &self.stream)?),
            true => None,
        };
        let mut b = self.stream.launch_builder(f);
        for a in args {
            b.arg(*a);
        }
        // SAFETY: each caller passes the buffers in the order and of the element types
        // that the kernel's `# Safety` section in kernels-ptx/src/entry.rs asks for, sized
        // for `frame.capacity >= pixels` and the scene counts in the frame's Params; the
        // dynamic shared memory is what that kernel's Params ask for.
        unsafe { b.launch(cfg) }.map_err(|source| CudaError::Launch {
            kernel,
            blocks: cfg.grid_dim.0,
            threads: cfg.block_dim.0,
            shared,
            source,
        })?;
        if let Some(slot) = slot {
            self.timer.end(slot, &self.stream)?;
        }
        if self.opts.sync {
            self.stream
                .synchronize()
                .map_err(|source| CudaError::Kernel { kernel, source })?;
        }
        Ok(())
    }
}

impl Backend for CudaBackend {
    type Frame = CudaFrame;
    type Layer = CudaLayer;
    type Error = CudaError;
    const KIND: BackendKind = BackendKind::Cuda;

    fn describe(&self) -> String {
        format!(
            "cuda {} layout{} on {} (sm_{}{}, driver CUDA {}, PTX ISA {}, {} KB shared per block, {} KB opt-in){}",
            self.layout.name(),
            match (self.layout.hierarchy(), self.walk()) {
                (true, Walk::Stackless) => " (stackless walk)",
                _ => "",
            },
            self.name,
            self.compute.0,
            self.compute.1,
            self.driver,
            ptx_isa(),
            self.limits.shared_per_block / 1024,
            self.limits.shared_per_block_optin / 1024,
            if self.opts.sync { ", synced after every launch" } else { "" }
        )
    }

    fn max_tile_pixels(&self, scene: &GpuScene, layers: u32) -> Result<u64, CudaError> {
        let mut plan = MemoryPlan::new(scene, layers);
        if self.layout == Layout::Bvh {
            let b = scene.bvh();
            plan.fixed += b.bytes() as u64 + 4;
            if self.walk() == Walk::Stackless {
                plan.fixed += size_of_val(b.escape.as_slice()) as u64;
            }
        }
        let (free, total) = self.ctx.mem_get_info().ctx("cuMemGetInfo")?;
        let (free, total) = (free as u64, total as u64);
        let mut available = free.saturating_sub(headroom(total));
        let mut limit = format!(", less {} bytes of headroom", headroom(total));
        if let Some(cap) = self.opts.memory_limit.filter(|&cap| cap < available) {
            available = cap;
            limit = format!(", capped at {cap} bytes by the memory limit");
        }
        let (w, h) = (scene.params.width as u64, scene.params.height as u64);
        let whole = w * h;
        // The layered driver tiles by whole rows: one row is the least that must fit.
        let row = w.min(whole).max(1);
        let grid = self.limits.max_grid_x as u64 * launch::BLOCK_THREADS as u64;
        // Not capped at the image: a tree's queues hold several times its pixels (the
        // driver takes what it needs of this).
        let fits = plan.pixels_in(available).min(MAX_TILE_PIXELS).min(grid);
        if fits < row {
            return Err(CudaError::OutOfMemory {
                layers,
                width: scene.params.width,
                height: scene.params.height,
                tile_pixels: row,
                needed: plan.bytes(row),
                per_pixel: plan.per_pixel,
                fixed: plan.fixed,
                available,
                free,
                total,
                limit,
                whole: plan.bytes(whole),
            });
        }
        Ok(fits)
    }

    fn begin(&mut self, scene: &GpuScene, tile_pixels: u64) -> Result<CudaFrame, CudaError> {
        // The module is loaded here, before any frame is recorded.
        let module = Module::for_params(&scene.params);
        self.kernels(module)?;
        let n = scene.spheres.len() as u32;
        let shared_spheres = self
            .limits
            .shared_spheres(self.layout, n, self.opts.shared_spheres);
        if self.layout.shared_spheres() == SharedSpheres::Prefix {
            // Above 48 KB a kernel must opt in to its dynamic shared memory.
            let bytes = shared_spheres.min(n) * size_of::<Sphere>() as u32;
            if bytes > self.limits.shared_per_block {
                let kernels = self.kernels(module)?;
                let stages = [Stage::Intersect, Stage::Shadows];
                let hybrid = stages
                    .into_iter()
                    .flat_map(|stage| kernels.of_layout(stage, Layout::Hybrid));
                for (k, f) in hybrid {
                    let name = k.name;
                    f.set_attribute(
                        CUfunction_attribute::CU_FUNC_ATTRIBUTE_MAX_DYNAMIC_SHARED_SIZE_BYTES,
                        bytes as i32,
                    )
                    .ctx(format!(
                        "raising {name}'s dynamic shared memory to {bytes} bytes"
                    ))?;
                }
            }
        }
        let s = &self.stream;
        let pixels = tile_pixels as usize;
        let words = scene.params.mask_words as usize;
        let params_host = Params {
            shared_spheres,
            ..scene.params
        };
        Ok(CudaFrame {
            params: DeviceBuffer::from_slice(s, "params", &[params_host])?,
            spheres: DeviceBuffer::from_slice(s, "spheres", &scene.spheres)?,
            lights: DeviceBuffer::from_slice(s, "lights", &scene.kernel_lights())?,
            rays: DeviceBuffer::zeroed(s, "rays", pixels)?,
            hits: DeviceBuffer::zeroed(s, "hits", pixels)?,
            mask: DeviceBuffer::zeroed(s, "shadow masks", pixels * words)?,
            rgb8: None,
            params_host,
            capacity: tile_pixels,
            shared_spheres,
            graph: None,
            bounces: DeviceBuffer::from_slice(s, "bounce count", &[scene.traced_layers()])?,
            bounces_host: scene.traced_layers(),
            lists: Vec::new(),
            active: None,
            tree: None,
            features: scene.features(),
            module,
            bvh: match self.layout {
                Layout::Bvh => {
                    let b = scene.bvh();
                    Some(CudaBvh {
                        nodes: DeviceBuffer::from_slice(s, "bvh nodes", &b.nodes)?,
                        node_count: DeviceBuffer::from_slice(
                            s,
                            "bvh node count",
                            &[b.nodes.len() as u32],
                        )?,
                        spheres: DeviceBuffer::from_slice(s, "bvh spheres", &b.spheres)?,
                        ids: DeviceBuffer::from_slice(s, "bvh ids", &b.ids)?,
                        escape: match self.walk() {
                            Walk::Stack => None,
                            Walk::Stackless => {
                                Some(DeviceBuffer::from_slice(s, "bvh escape", &b.escape)?)
                            }
                        },
                    })
                }
                _ => None,
            },
        })
    }

    fn update(&mut self, frame: &mut CudaFrame, scene: &GpuScene) -> Result<bool, CudaError> {
        if frame.bvh.is_some() {
            return Ok(false);
        }
        // Params are uploaded per tile (set_tile); the counts are the frame's own.
        frame.spheres.upload(&self.stream, &scene.spheres)?;
        frame.lights.upload(&self.stream, &scene.kernel_lights())?;
        Ok(true)
    }

    fn start_frame(&mut self, _frame: &mut CudaFrame) -> Result<(), CudaError> {
        self.timer.reset();
        Ok(())
    }

    fn new_layer(&mut self, frame: &CudaFrame) -> Result<CudaLayer, CudaError> {
        Ok(CudaLayer {
            texels: DeviceBuffer::zeroed(&self.stream, "layer", frame.capacity as usize)?,
        })
    }

    fn set_tile(&mut self, frame: &mut CudaFrame, params: &Params) -> Result<(), CudaError> {
        let pixels = params.tile_pixels() as u64;
        if pixels > frame.capacity {
            return Err(CudaError::TileTooLarge(pixels, frame.capacity));
        }
        let params = Params {
            shared_spheres: frame.shared_spheres,
            ..*params
        };
        // A session's next frame mostly has the same params: no copy then.
        if params == frame.params_host {
            return Ok(());
        }
        frame.params_host = params;
        frame.params.upload(&self.stream, &[params])
    }

    fn camera(&mut self, f: &mut CudaFrame) -> Result<(), CudaError> {
        self.run(Stage::Camera, f, &[])
    }

    fn intersect(&mut self, f: &mut CudaFrame) -> Result<(), CudaError> {
        self.run(Stage::Intersect, f, &[])
    }

    fn shadows(&mut self, f: &mut CudaFrame) -> Result<(), CudaError> {
        self.run(Stage::Shadows, f, &[])
    }

    fn lighting(&mut self, f: &mut CudaFrame, layer: &mut CudaLayer) -> Result<(), CudaError> {
        self.run(Stage::Lighting, f, &[(Buf::Layer, &layer.texels.bytes)])
    }

    fn reflect(&mut self, f: &mut CudaFrame) -> Result<(), CudaError> {
        self.run(Stage::Reflect, f, &[])
    }

    fn fused_bounce(&mut self, f: &mut CudaFrame, layer: &mut CudaLayer) -> Result<(), CudaError> {
        self.run(Stage::BounceFused, f, &[(Buf::Layer, &layer.texels.bytes)])
    }

    fn lerp(
        &mut self,
        f: &mut CudaFrame,
        image: &mut CudaLayer,
        layer: &CudaLayer,
    ) -> Result<(), CudaError> {
        let own = [
            (Buf::Image, &image.texels.bytes),
            (Buf::Layer, &layer.texels.bytes),
        ];
        self.run(Stage::Lerp, f, &own)
    }

    fn texel_stage(
        &mut self,
        f: &mut CudaFrame,
        stage: Stage,
        image: &mut CudaLayer,
    ) -> Result<(), CudaError> {
        self.run(stage, f, &[(Buf::Image, &image.texels.bytes)])
    }

    fn accumulate(
        &mut self,
        f: &mut CudaFrame,
        image: &mut CudaLayer,
        layer: &CudaLayer,
    ) -> Result<(), CudaError> {
        let own = [
            (Buf::Image, &image.texels.bytes),
            (Buf::Layer, &layer.texels.bytes),
        ];
        self.run(Stage::Accumulate, f, &own)
    }

    fn mega(
        &mut self,
        f: &mut CudaFrame,
        image: &mut CudaLayer,
        bounces: u32,
    ) -> Result<(), CudaError> {
        if bounces != f.bounces_host {
            f.bounces.upload(&self.stream, &[bounces])?;
            f.bounces_host = bounces;
        }
        self.run(Stage::Mega, f, &[(Buf::Image, &image.texels.bytes)])
    }

    fn frame_bytes(&self, f: &CudaFrame) -> Option<u64> {
        fn b<T: bytemuck::Pod>(d: &DeviceBuffer<T>) -> u64 {
            (d.len() * size_of::<T>()) as u64
        }
        let mut bytes = b(&f.params)
            + b(&f.spheres)
            + b(&f.lights)
            + b(&f.rays)
            + b(&f.hits)
            + b(&f.mask)
            + b(&f.bounces);
        if let Some(r) = &f.rgb8 {
            bytes += b(r);
        }
        if let Some(t) = &f.bvh {
            bytes += b(&t.nodes) + b(&t.node_count) + b(&t.spheres) + b(&t.ids);
            if let Some(e) = &t.escape {
                bytes += b(e);
            }
        }
        Some(bytes)
    }

    fn layer_bytes(&self, layer: &CudaLayer) -> Option<u64> {
        Some((layer.texels.len() * size_of::<Texel>()) as u64)
    }

    fn clear(&mut self, _f: &mut CudaFrame, image: &mut CudaLayer) -> Result<(), CudaError> {
        if self.recording {
            return image.texels.clear(&self.stream);
        }
        let slot = self.timer.start("clear", &self.stream)?;
        image.texels.clear(&self.stream)?;
        self.timer.end(slot, &self.stream)
    }

    fn open_tree(&mut self, f: &mut CudaFrame) -> Result<(), CudaError> {
        self.tree_buffers(f)
    }

    fn queue_full(entries: u64, capacity: u64) -> CudaError {
        CudaError::TreeTooWide { entries, capacity }
    }

    fn tree_split(&mut self, f: &mut CudaFrame, tree: &mut CudaLayer) -> Result<(), CudaError> {
        self.run(Stage::TreeSplit, f, &[(Buf::Tree, &tree.texels.bytes)])
    }

    fn tree_scan(&mut self, f: &mut CudaFrame) -> Result<u32, CudaError> {
        self.scan_and_read(f)
    }

    fn tree_spawn(&mut self, f: &mut CudaFrame, tree: &mut CudaLayer) -> Result<(), CudaError> {
        self.spawn_into_rays(f, tree)
    }

    fn tree_unwind(
        &mut self,
        f: &mut CudaFrame,
        tree: &CudaLayer,
        layer: &mut CudaLayer,
        deeper: &CudaLayer,
    ) -> Result<(), CudaError> {
        let own = [
            (Buf::Tree, &tree.texels.bytes),
            (Buf::Layer, &layer.texels.bytes),
            (Buf::Deeper, &deeper.texels.bytes),
        ];
        self.run(Stage::TreeUnwind, f, &own)
    }

    fn open_lists(&mut self, f: &mut CudaFrame, lists: usize) -> Result<(), CudaError> {
        let words = strata_kernels::compact::LIST_HEADER + f.capacity as usize;
        f.lists.clear();
        for _ in 0..lists {
            f.lists
                .push(DeviceBuffer::zeroed(&self.stream, "work list", words)?);
        }
        Ok(())
    }

    fn use_list(&mut self, f: &mut CudaFrame, list: Option<usize>) -> Result<(), CudaError> {
        assert!(
            list.is_none_or(|k| k < f.lists.len()),
            "no work list {list:?}"
        );
        f.active = list;
        Ok(())
    }

    fn compact(&mut self, f: &mut CudaFrame, list: usize) -> Result<(), CudaError> {
        // The count is zeroed on the stream, before the appends: inside a recorded frame
        // too, so a replay starts every list empty.
        let slot = match self.recording {
            false => Some(self.timer.start("compact", &self.stream)?),
            true => None,
        };
        f.lists[list].clear_first(&self.stream, strata_kernels::compact::LIST_HEADER)?;
        if let Some(slot) = slot {
            self.timer.end(slot, &self.stream)?;
        }
        // Over every pixel (compact_all) or the active list (compact_listed).
        self.run(Stage::Compact, f, &[(Buf::Next, &f.lists[list].bytes)])
    }

    fn start_recording(&mut self, f: &mut CudaFrame) -> Result<bool, CudaError> {
        // Sync mode waits after every launch, which a capture cannot.
        if !self.opts.graph || self.opts.sync {
            return Ok(false);
        }
        f.graph = None;
        self.stream
            .begin_capture(sys::CUstreamCaptureMode::CU_STREAM_CAPTURE_MODE_THREAD_LOCAL)
            .ctx("starting the capture of a frame's CUDA graph")?;
        self.recording = true;
        Ok(true)
    }

    fn end_recording(&mut self, f: &mut CudaFrame) -> Result<(), CudaError> {
        self.recording = false;
        f.graph = self
            .stream
            .end_capture(sys::CUgraphInstantiate_flags(0))
            .ctx("instantiating a frame's CUDA graph")?;
        Ok(())
    }

    fn replay(&mut self, f: &mut CudaFrame) -> Result<bool, CudaError> {
        let Some(graph) = &f.graph else {
            return Ok(false);
        };
        let slot = self.timer.start(launch::GRAPH, &self.stream)?;
        graph.launch().ctx("launching a frame's CUDA graph")?;
        self.timer.end(slot, &self.stream)?;
        Ok(true)
    }

    fn read(
        &mut self,
        f: &mut CudaFrame,
        image: &CudaLayer,
        out: &mut [[f32; 3]],
    ) -> Result<(), CudaError> {
        let px = f.params_host.tile_pixels() as usize;
        debug_assert!(px <= image.texels.len());
        // Straight from the read-back memory into the image: no intermediate copy.
        self.read_back(
            &image.texels.bytes,
            px * size_of::<Texel>(),
            "image",
            |bytes| super::copy_rgb(bytemuck::cast_slice(bytes), out),
        )
    }

    fn read_rgb8(
        &mut self,
        f: &mut CudaFrame,
        image: &CudaLayer,
        out: &mut [[u8; 3]],
    ) -> Result<(), CudaError> {
        let px = f.params_host.tile_pixels() as usize;
        if f.rgb8.is_none() {
            // The packed words of the largest tile (whose pixel count is a u32, as in Params).
            let words = strata_kernels::quantize::rgb8_words(f.capacity as u32);
            f.rgb8 = Some(DeviceBuffer::zeroed(
                &self.stream,
                "8-bit image",
                words as usize,
            )?);
        }
        let rgb8 = f.rgb8.take().expect("allocated above");
        let own = [(Buf::Image, &image.texels.bytes), (Buf::Rgb8, &rgb8.bytes)];
        let launched = self.run(Stage::Quantize, f, &own);
        let result = launched.and_then(|()| {
            let words = strata_kernels::quantize::rgb8_words(px as u32) as usize;
            self.read_back(&rgb8.bytes, words * 4, "8-bit image", |bytes| {
                super::copy_rgb8(bytes, out)
            })
        });
        f.rgb8 = Some(rgb8);
        result
    }

    fn write_layer(
        &mut self,
        _frame: &mut CudaFrame,
        layer: &mut CudaLayer,
        texels: &[Texel],
    ) -> Result<(), CudaError> {
        layer.texels.upload(&self.stream, texels)
    }

    /// Device time per stage of the last render (sums over its launches).
    fn stage_times(&self) -> Vec<(&'static str, Duration)> {
        self.timer.per_stage().unwrap_or_default()
    }

    fn device_time(&self) -> Option<Duration> {
        self.timer.total()
    }
}

//! The wgpu backend's device side: the [`Engine`] (adapter, pipelines, timer, the tile's
//! command encoder) and how a tile's commands are recorded and submitted. The host loop
//! and the layer stack are the layered driver's (crate strata); its `Backend` impl drives
//! the engine. The parts, by job (each imports only the ones above it, and this module):
//!
//! - pipelines.rs: the compute pipelines of the registry's stages, their bind group
//!   layouts and bind groups, made from the registry's stage table;
//! - frame.rs: a frame's buffers (the scene, one tile's rays, hits, masks), its layers and
//!   its memory plan;
//! - stages.rs: one compute pass per stage launch;
//! - lists.rs: the work lists of `--compact on`;
//! - readback.rs: the tile's image back to the host (mapping.rs: one buffer's mapping);
//! - timing.rs: the passes' timestamps;
//! - target.rs: the engine on a caller's device, its frames written into a texture there.
//!
//! Commands of a tile are recorded into one encoder and submitted when the tile is read
//! back (or when the timestamp query set fills), so a tile costs one round trip, not one
//! per launch; the per-tile Params are written with `Queue::write_buffer`, which lands
//! before the tile's submission.

use std::time::{Duration, Instant};

use strata_kernels::registry;
use strata_kernels::Sphere;

use crate::device::{AdapterChoice, Gpu};
use crate::error::WgpuError;
use crate::loops;
use crate::pipelines::{Listed, Pipelines};
pub use crate::shaders::WORKGROUP_SIZE;
use crate::timing::Timer;

/// How intersect holds the sphere list (the paper's three layouts), or the bvh layout
/// (intersect and shadows through the host's hierarchy: [`Engine::begin_bvh`]).
pub use strata_kernels::registry::Layout;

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

pub struct Engine {
    pub(crate) gpu: Gpu,
    pub(crate) layout: Layout,
    /// Spheres the workgroup cache holds (SHARED_CAPACITY of intersect.wgsl).
    pub(crate) shared_capacity: u32,
    /// The pipelines of `precision` (`Params::test_precision`), and those of the other
    /// precision once a frame has asked for it.
    pub(crate) pipelines: Pipelines,
    pub(crate) precision: u32,
    pub(crate) other_pipelines: Option<Pipelines>,
    pub(crate) timer: Timer,
    pub(crate) max_tile_override: Option<u64>,
    pub(crate) memory_budget: u64,
    /// Loop iterations an invocation may run (None: unbounded); see loops.rs.
    pub(crate) loop_budget: Option<u32>,
    pub(crate) encoder: Option<wgpu::CommandEncoder>,
    pub(crate) rendered: bool,
    /// `--compact on`: the stages over a work list, made with the first lists.
    pub(crate) listed: Option<Box<Listed>>,
    /// Where a tile's 8-bit image goes instead of back to the host (target.rs).
    pub(crate) target: Option<crate::target::Target>,
}

/// How many threads a dispatch has: `pixels` of them, or what a work list's indirect
/// arguments say.
pub(crate) enum Size<'a> {
    Direct(u32),
    Indirect(&'a wgpu::Buffer),
}

/// The workgroup grid of `pixels` threads: x up to the per-dimension limit, then rows.
pub(crate) fn grid(pixels: u32, max_per_dim: u32) -> (u32, u32) {
    let groups = pixels.div_ceil(WORKGROUP_SIZE).max(1);
    let x = groups.min(max_per_dim.max(1));
    (x, groups.div_ceil(x))
}

impl Engine {
    pub fn open(options: &Options) -> Result<Engine, WgpuError> {
        Self::with_gpu(Gpu::open(&options.adapter, options.timestamps)?, options)
    }

    /// The engine on `gpu` (its own device, or a caller's: target.rs).
    pub(crate) fn with_gpu(gpu: Gpu, options: &Options) -> Result<Engine, WgpuError> {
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
            target: None,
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

    /// Forgets the last frame's timings: a new frame of a session begins.
    pub fn start_frame(&mut self) {
        self.timer.reset();
        self.rendered = true;
    }

    pub(crate) fn encoder(&mut self) -> &mut wgpu::CommandEncoder {
        let device = &self.gpu.device;
        self.encoder.get_or_insert_with(|| {
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("strata tile"),
            })
        })
    }

    /// Records one compute pass of `pipeline` with `groups` at groups 0, 1, ...
    pub(crate) fn pass(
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
    pub(crate) fn submit(&mut self, during: &'static str) -> Result<(), WgpuError> {
        let Some(encoder) = self.encoder.take() else {
            return Ok(());
        };
        self.submit_encoder(encoder, during, || ())
    }

    /// Submits `encoder`, then asks for `map()`'s mappings and the timestamps' (a buffer
    /// may be mapped only once the submission that writes it is made), and waits once for
    /// all of it.
    pub(crate) fn submit_encoder<M>(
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

    /// Makes the pipelines of `precision` current (built on first use; f64 needs the
    /// adapter's SHADER_F64). A frame's bind groups belong to the pipelines current when
    /// it began.
    pub(crate) fn use_precision(&mut self, precision: u32) -> Result<(), WgpuError> {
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

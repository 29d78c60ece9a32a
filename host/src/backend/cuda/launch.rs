//! Launch configuration from the device's properties, and per-stage timing with CUDA
//! events named after the stage.

use std::sync::Arc;
use std::time::Duration;

use cudarc::driver::sys::{CUdevice_attribute, CUevent_flags};
use cudarc::driver::{CudaContext, CudaEvent, CudaStream, LaunchConfig};
use strata_kernels::registry::SharedSpheres;
use strata_kernels::Sphere;

use super::error::{Context, CudaError};
use crate::backend::Layout;

/// Threads per block for every kernel: a multiple of the warp, small enough that the
/// intersect kernels' register use leaves several blocks per multiprocessor.
pub const BLOCK_THREADS: u32 = 256;

/// The device properties the launches depend on.
#[derive(Clone, Debug)]
pub struct DeviceLimits {
    /// Shared memory a block may use without opting in (48 KB on every GPU since Volta).
    pub shared_per_block: u32,
    /// Shared memory a block may use after raising the kernel's attribute (227 KB on H100).
    pub shared_per_block_optin: u32,
    pub max_grid_x: u32,
}

impl DeviceLimits {
    pub fn query(ctx: &Arc<CudaContext>) -> Result<DeviceLimits, CudaError> {
        let attr = |a: CUdevice_attribute, what: &str| {
            ctx.attribute(a)
                .ctx(format!("reading device attribute {what}"))
        };
        Ok(DeviceLimits {
            shared_per_block: attr(
                CUdevice_attribute::CU_DEVICE_ATTRIBUTE_MAX_SHARED_MEMORY_PER_BLOCK,
                "MAX_SHARED_MEMORY_PER_BLOCK",
            )? as u32,
            shared_per_block_optin: attr(
                CUdevice_attribute::CU_DEVICE_ATTRIBUTE_MAX_SHARED_MEMORY_PER_BLOCK_OPTIN,
                "MAX_SHARED_MEMORY_PER_BLOCK_OPTIN",
            )? as u32,
            max_grid_x: attr(
                CUdevice_attribute::CU_DEVICE_ATTRIBUTE_MAX_GRID_DIM_X,
                "MAX_GRID_DIM_X",
            )? as u32,
        })
    }

    /// `Params::shared_spheres` for `layout` and a scene of `spheres` spheres:
    /// - incremental: the batch, as many spheres as fit the default 48 KB per block (so
    ///   the kernel needs no opt-in and any sphere count runs in bounded shared memory);
    /// - hybrid: the prefix, as many spheres as fit the opt-in maximum (the rest come
    ///   from global memory);
    /// - naive: 0.
    ///
    /// `forced` (tests, STRATA_CUDA_SHARED_SPHERES) overrides the size, within the same
    /// bound, so small scenes can exercise several batches.
    pub fn shared_spheres(&self, layout: Layout, spheres: u32, forced: Option<u32>) -> u32 {
        let per = size_of::<Sphere>() as u32;
        let cap = match layout.shared_spheres() {
            SharedSpheres::None => return 0,
            SharedSpheres::Batches => self.shared_per_block / per,
            SharedSpheres::Prefix => self.shared_per_block_optin / per,
        };
        let want = forced.unwrap_or(spheres).min(cap).min(spheres.max(1));
        want.max(1)
    }
}

/// A 1-D launch over `pixels` threads with `shared` bytes of dynamic shared memory.
pub fn config(pixels: u64, shared: u32) -> LaunchConfig {
    LaunchConfig {
        grid_dim: ((pixels.div_ceil(BLOCK_THREADS as u64)).max(1) as u32, 1, 1),
        block_dim: (BLOCK_THREADS, 1, 1),
        shared_mem_bytes: shared,
    }
}

/// The stage name of the image's copy to the host: listed per stage, left out of the
/// kernel time.
pub const READ_BACK: &str = "read-back";

/// The stage name of a replayed frame graph: every stage of a tile in one launch.
pub const GRAPH: &str = "frame graph";

/// Start and end events of every launch of a render, reused across renders. Elapsed
/// times are read only after the render's read-back synchronised the stream.
pub struct StageTimer {
    ctx: Arc<CudaContext>,
    pairs: Vec<(&'static str, CudaEvent, CudaEvent)>,
    used: usize,
}

impl StageTimer {
    pub fn new(ctx: &Arc<CudaContext>) -> Self {
        StageTimer {
            ctx: ctx.clone(),
            pairs: Vec::new(),
            used: 0,
        }
    }

    /// Forget the last render's launches.
    pub fn reset(&mut self) {
        self.used = 0;
    }

    /// Records the start event of a launch of `stage`; returns its slot for [`end`].
    pub fn start(&mut self, stage: &'static str, stream: &CudaStream) -> Result<usize, CudaError> {
        if self.used == self.pairs.len() {
            let new = || {
                self.ctx
                    .new_event(Some(CUevent_flags::CU_EVENT_DEFAULT))
                    .ctx("creating a timing event")
            };
            let pair = (stage, new()?, new()?);
            self.pairs.push(pair);
        }
        let slot = self.used;
        self.used += 1;
        let pair = &mut self.pairs[slot];
        pair.0 = stage;
        pair.1.record(stream).ctx("recording a timing event")?;
        Ok(slot)
    }

    pub fn end(&mut self, slot: usize, stream: &CudaStream) -> Result<(), CudaError> {
        self.pairs[slot]
            .2
            .record(stream)
            .ctx("recording a timing event")
    }

    /// Device time per stage of the last render (sum over its launches), in first-launch
    /// order; None when the events are not complete.
    pub fn per_stage(&self) -> Option<Vec<(&'static str, Duration)>> {
        let mut out: Vec<(&'static str, Duration)> = Vec::new();
        for (stage, start, end) in &self.pairs[..self.used] {
            let ms = start.elapsed_ms(end).ok()?;
            let d = Duration::from_secs_f64(ms.max(0.0) as f64 / 1e3);
            match out.iter_mut().find(|(s, _)| s == stage) {
                Some((_, t)) => *t += d,
                None => out.push((stage, d)),
            }
        }
        Some(out)
    }

    /// Total device time of the last render's kernels (and the image clear), without
    /// the copy back to the host.
    pub fn total(&self) -> Option<Duration> {
        if self.used == 0 {
            return None;
        }
        let stages = self.per_stage()?;
        Some(
            stages
                .iter()
                .filter(|(s, _)| *s != READ_BACK)
                .map(|(_, d)| *d)
                .sum(),
        )
    }
}

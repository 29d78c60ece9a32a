//! Where the stages of Algorithm 3 run. Each backend implements [`Backend`]: buffers, one
//! launch per stage, and the read-back; the host loop and the layer stack are written once
//! in [`crate::layered`]. [`AnyBackend`] picks one at run time (`--backend`).

pub mod cpu;
#[cfg(feature = "cuda")]
pub mod cuda;
#[cfg(feature = "wgpu")]
pub mod wgpu;

use strata_kernels::{Params, Texel};

use crate::image_io::Image;
use crate::layered::HostTimes;
use crate::scene::gpu::GpuScene;

/// `--backend`: where the layered algorithm runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// CUDA when a GPU is present, else a wgpu discrete or integrated GPU, else the CPU.
    Auto,
    Cpu,
    Cuda,
    /// WGSL on wgpu (Vulkan): any GPU, or Mesa's lavapipe on a CPU-only machine.
    Wgpu,
}

/// `--layout`: how the GPU intersect kernel holds the sphere list (the paper's three).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Layout {
    /// Every thread reads the sphere list from global memory.
    #[default]
    Naive,
    /// Spheres staged through shared memory in fixed-size batches.
    Incremental,
    /// A prefix of the spheres held in shared memory, the rest read from global memory.
    Hybrid,
    /// A bounding volume hierarchy built on the host (host/src/bvh.rs): each ray tests
    /// only the spheres whose boxes it enters (the paper's future work).
    Bvh,
    /// One of the others, chosen by the scene's sphere count and the backend
    /// ([`Layout::choose`]); the command says which.
    Auto,
}

/// Fewest spheres at which the CPU takes the bvh layout under `--layout auto`: measured
/// between 10 (naive faster) and 51 spheres (bvh faster) on SPD's sphereflake and
/// paper51, see docs/bvh.md.
pub const CPU_BVH_MIN_SPHERES: usize = 32;
/// The same for CUDA: not measured yet (no GPU where the bvh layout was written), set
/// high enough that the paper's 51-sphere scene keeps the paper's naive layout; see
/// docs/bvh.md for the measurement that is to replace it.
pub const CUDA_BVH_MIN_SPHERES: usize = 256;
/// The same for wgpu: measured on lavapipe (even with naive at 51 spheres, bvh faster at
/// 91), not yet on a GPU adapter; docs/bvh.md.
pub const WGPU_BVH_MIN_SPHERES: usize = 64;

impl Layout {
    /// The paper's three layouts.
    pub const ALL: [Layout; 3] = [Layout::Naive, Layout::Incremental, Layout::Hybrid];
    pub fn name(self) -> &'static str {
        match self {
            Layout::Naive => "naive",
            Layout::Incremental => "incremental",
            Layout::Hybrid => "hybrid",
            Layout::Bvh => "bvh",
            Layout::Auto => "auto",
        }
    }

    /// The layout `--layout auto` takes for `spheres` spheres on `backend` (an opened
    /// backend's kind), and why. Below the bvh thresholds the naive layout, within a few
    /// percent of the other two at paper51 on the H100 (docs/benchmarks.md).
    pub fn choose(backend: BackendKind, spheres: usize) -> (Layout, String) {
        match backend {
            BackendKind::Cuda if spheres >= CUDA_BVH_MIN_SPHERES => (
                Layout::Bvh,
                format!("{spheres} spheres >= {CUDA_BVH_MIN_SPHERES} on CUDA"),
            ),
            BackendKind::Cuda => (
                Layout::Naive,
                format!("{spheres} spheres < {CUDA_BVH_MIN_SPHERES} on CUDA"),
            ),
            BackendKind::Wgpu if spheres >= WGPU_BVH_MIN_SPHERES => (
                Layout::Bvh,
                format!("{spheres} spheres >= {WGPU_BVH_MIN_SPHERES} on wgpu"),
            ),
            BackendKind::Wgpu => (
                Layout::Naive,
                format!("{spheres} spheres < {WGPU_BVH_MIN_SPHERES} on wgpu"),
            ),
            BackendKind::Cpu if spheres >= CPU_BVH_MIN_SPHERES => (
                Layout::Bvh,
                format!("{spheres} spheres >= {CPU_BVH_MIN_SPHERES} on the CPU"),
            ),
            BackendKind::Cpu => (
                Layout::Naive,
                format!("{spheres} spheres < {CPU_BVH_MIN_SPHERES} on the CPU"),
            ),
            BackendKind::Auto => (Layout::Naive, "no backend opened".to_string()),
        }
    }
}

/// A backend failed to open or to render.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error("backend {0} is not available: {1}")]
    Unavailable(&'static str, String),
    #[cfg(feature = "cuda")]
    #[error(transparent)]
    Cuda(#[from] cuda::CudaError),
    #[cfg(feature = "wgpu")]
    #[error(transparent)]
    Wgpu(#[from] strata_wgpu::WgpuError),
}

/// A backend chosen at run time.
pub enum AnyBackend {
    Cpu(cpu::CpuBackend),
    CpuBvh(cpu::CpuBvhBackend),
    /// Boxed: the CUDA backend holds its kernel registry and events inline.
    #[cfg(feature = "cuda")]
    Cuda(Box<cuda::CudaBackend>),
    #[cfg(feature = "wgpu")]
    Wgpu(wgpu::WgpuBackend),
}

impl AnyBackend {
    /// Opens the backend `kind` asks for. `auto` takes CUDA, then a wgpu discrete or integrated GPU (a CPU adapter such as
    /// lavapipe is no faster than the CPU backend), then the CPU, saying on stderr why it
    /// passed over each.
    pub fn open(kind: BackendKind, layout: Layout) -> Result<AnyBackend, BackendError> {
        if layout == Layout::Auto {
            return Err(BackendError::Unavailable(
                "any",
                "--layout auto is resolved against a scene: use AnyBackend::open_for".into(),
            ));
        }
        match kind {
            BackendKind::Cpu => Ok(Self::cpu(layout)),
            BackendKind::Cuda => Self::open_cuda(layout),
            BackendKind::Wgpu => Self::open_wgpu(layout, false),
            BackendKind::Auto => Self::open_cuda(layout)
                .inspect_err(|e| eprintln!("strata: CUDA is off ({e})"))
                .or_else(|_| Self::open_wgpu(layout, true))
                .or_else(|e| {
                    eprintln!("strata: no wgpu GPU ({e}); rendering on the CPU");
                    Ok(Self::cpu(layout))
                }),
        }
    }

    fn cpu(layout: Layout) -> AnyBackend {
        match layout {
            Layout::Bvh => AnyBackend::CpuBvh(cpu::CpuBvhBackend),
            _ => AnyBackend::Cpu(cpu::CpuBackend),
        }
    }

    /// [`AnyBackend::open`] for a scene of `spheres` spheres, resolving `--layout auto`
    /// ([`Layout::choose`]) on the backend that opened; returns the backend and, for auto,
    /// what it chose and why.
    pub fn open_for(
        kind: BackendKind,
        layout: Layout,
        spheres: usize,
    ) -> Result<(AnyBackend, Option<String>), BackendError> {
        if layout != Layout::Auto {
            return Ok((Self::open(kind, layout)?, None));
        }
        let b = Self::open(kind, Layout::Naive)?;
        let (chosen, why) = Layout::choose(b.kind(), spheres);
        let b = if chosen == Layout::Naive {
            b
        } else {
            let opened = b.kind();
            drop(b);
            Self::open(opened, chosen)?
        };
        Ok((b, Some(format!("--layout auto: {} ({why})", chosen.name()))))
    }

    /// The CUDA backend with the options of the environment (STRATA_CUDA_SYNC=1, ...).
    #[cfg(feature = "cuda")]
    pub fn open_cuda(layout: Layout) -> Result<AnyBackend, BackendError> {
        let opts = cuda::CudaOptions::from_env();
        Ok(AnyBackend::Cuda(Box::new(cuda::CudaBackend::open(
            layout, opts,
        )?)))
    }

    #[cfg(not(feature = "cuda"))]
    pub fn open_cuda(_layout: Layout) -> Result<AnyBackend, BackendError> {
        Err(BackendError::Unavailable(
            "cuda",
            "strata was built without the `cuda` feature".into(),
        ))
    }

    /// The wgpu backend on the best adapter (`gpu_only`: discrete or integrated GPUs only),
    /// STRATA_WGPU_ADAPTER and STRATA_WGPU_MAX_TILE_PIXELS read from the environment.
    #[cfg(feature = "wgpu")]
    pub fn open_wgpu(layout: Layout, gpu_only: bool) -> Result<AnyBackend, BackendError> {
        if layout == Layout::Auto {
            return Err(BackendError::Unavailable(
                "wgpu",
                "--layout auto is resolved against a scene: use AnyBackend::open_for".into(),
            ));
        }
        let mut options = wgpu::WgpuBackend::options(layout);
        options.adapter.gpu_only = gpu_only;
        Ok(AnyBackend::Wgpu(wgpu::WgpuBackend::open(&options)?))
    }

    #[cfg(not(feature = "wgpu"))]
    pub fn open_wgpu(_layout: Layout, _gpu_only: bool) -> Result<AnyBackend, BackendError> {
        Err(BackendError::Unavailable(
            "wgpu",
            "strata was built without the `wgpu` feature".into(),
        ))
    }

    pub fn describe(&self) -> String {
        match self {
            AnyBackend::Cpu(b) => b.describe(),
            AnyBackend::CpuBvh(b) => b.describe(),
            #[cfg(feature = "cuda")]
            AnyBackend::Cuda(b) => b.describe(),
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu(b) => b.describe(),
        }
    }

    /// Which backend this is (for `strata check`'s labels).
    pub fn kind(&self) -> BackendKind {
        match self {
            AnyBackend::Cpu(_) | AnyBackend::CpuBvh(_) => BackendKind::Cpu,
            #[cfg(feature = "cuda")]
            AnyBackend::Cuda(_) => BackendKind::Cuda,
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu(_) => BackendKind::Wgpu,
        }
    }

    pub fn device_time(&self) -> Option<std::time::Duration> {
        match self {
            AnyBackend::Cpu(b) => b.device_time(),
            AnyBackend::CpuBvh(b) => b.device_time(),
            #[cfg(feature = "cuda")]
            AnyBackend::Cuda(b) => b.device_time(),
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu(b) => b.device_time(),
        }
    }

    /// Device time per stage of the last render, where the backend measures it.
    pub fn stage_times(&self) -> Vec<(&'static str, std::time::Duration)> {
        match self {
            AnyBackend::Cpu(_) | AnyBackend::CpuBvh(_) => Vec::new(),
            #[cfg(feature = "cuda")]
            AnyBackend::Cuda(b) => b.stage_times(),
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu(b) => b.stage_times(),
        }
    }

    /// Renders with Algorithm 3 on this backend.
    pub fn render(&mut self, scene: &GpuScene) -> Result<Image, BackendError> {
        self.render_timed(scene).map(|(image, _)| image)
    }

    /// [`Self::render`], with the host time of each phase of the driver.
    pub fn render_timed(&mut self, scene: &GpuScene) -> Result<(Image, HostTimes), BackendError> {
        use crate::layered::render_timed;
        match self {
            AnyBackend::Cpu(b) => match render_timed(b, scene) {
                Ok(out) => Ok(out),
                Err(never) => match never {},
            },
            AnyBackend::CpuBvh(b) => match render_timed(b, scene) {
                Ok(out) => Ok(out),
                Err(never) => match never {},
            },
            #[cfg(feature = "cuda")]
            AnyBackend::Cuda(b) => Ok(render_timed(b.as_mut(), scene)?),
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu(b) => Ok(render_timed(b, scene)?),
        }
    }
}

/// The rgb of `texels` into `out` (the alpha of the unwound image carries nothing). On
/// all cores: `out` is usually fresh memory, and first touching its pages costs more
/// than the copy itself.
pub fn copy_rgb(texels: &[Texel], out: &mut [[f32; 3]]) {
    use rayon::prelude::*;
    const CHUNK: usize = 1 << 15;
    out.par_chunks_mut(CHUNK)
        .zip(texels.par_chunks(CHUNK))
        .for_each(|(out, texels)| {
            for (px, t) in out.iter_mut().zip(texels) {
                *px = [t[0], t[1], t[2]];
            }
        });
}

/// The device side of Algorithm 3. A frame holds one tile's rays, hits and shadow masks
/// and the scene's spheres and lights; a layer is one tile of texels. The driver calls
/// `begin` once per render, then per tile `set_tile` and the stages in SPEC order.
pub trait Backend {
    type Frame;
    type Layer;
    type Error: std::error::Error + Send + Sync + 'static;

    /// A short description of the device, for logs and `strata check`.
    fn describe(&self) -> String;

    /// The largest tile (in pixels) whose buffers fit this device with `layers` layers on
    /// the stack, or an error naming the bytes needed and available when not even one row
    /// fits. The CPU has no such limit.
    fn max_tile_pixels(&self, scene: &GpuScene, layers: u32) -> Result<u64, Self::Error>;

    /// Uploads the scene and allocates a frame for tiles of up to `tile_pixels` pixels.
    fn begin(&mut self, scene: &GpuScene, tile_pixels: u64) -> Result<Self::Frame, Self::Error>;
    /// Allocates one layer (or the image being unwound) for the frame's tile size.
    fn new_layer(&mut self, frame: &Self::Frame) -> Result<Self::Layer, Self::Error>;
    /// Points the frame at the tile described by `params` (tile fields set).
    fn set_tile(&mut self, frame: &mut Self::Frame, params: &Params) -> Result<(), Self::Error>;

    /// Primary rays of the tile.
    fn camera(&mut self, frame: &mut Self::Frame) -> Result<(), Self::Error>;
    fn intersect(&mut self, frame: &mut Self::Frame) -> Result<(), Self::Error>;
    fn shadows(&mut self, frame: &mut Self::Frame) -> Result<(), Self::Error>;
    /// Writes this bounce's layer.
    fn lighting(
        &mut self,
        frame: &mut Self::Frame,
        layer: &mut Self::Layer,
    ) -> Result<(), Self::Error>;
    fn reflect(&mut self, frame: &mut Self::Frame) -> Result<(), Self::Error>;
    /// image = lerp(image, layer), every texel of the tile.
    fn lerp(
        &mut self,
        frame: &mut Self::Frame,
        image: &mut Self::Layer,
        layer: &Self::Layer,
    ) -> Result<(), Self::Error>;
    /// Clears `image` to zero before the unwind.
    fn clear(
        &mut self,
        frame: &mut Self::Frame,
        image: &mut Self::Layer,
    ) -> Result<(), Self::Error>;
    /// Writes the rgb of the tile's texels (row-major over the tile) into `out`, which is
    /// `tile_pixels` long: straight from the backend's read-back memory, so the host makes
    /// no intermediate copy of the image (fresh host memory is slow to touch).
    fn read(
        &mut self,
        frame: &mut Self::Frame,
        image: &Self::Layer,
        out: &mut [[f32; 3]],
    ) -> Result<(), Self::Error>;

    /// Device time of the stages of the last render (GPU events), where the backend can
    /// measure it; `strata bench` reports it beside the wall time.
    fn device_time(&self) -> Option<std::time::Duration> {
        None
    }
}

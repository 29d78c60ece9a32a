//! Where the stages of Algorithm 3 run. Each backend implements [`Backend`]: buffers, one
//! launch per stage, and the read-back; the host loop and the layer stack are written once
//! in [`crate::layered`]. [`AnyBackend`] picks one at run time (`--backend`).

pub mod cpu;
#[cfg(feature = "cuda")]
pub mod cuda;
pub mod devices;
pub mod memory;
mod options;
mod pipeline_choice;
#[cfg(feature = "wgpu")]
pub mod wgpu;

#[cfg(feature = "wgpu")]
pub use self::wgpu::WgpuDevice;
pub use pipeline_choice::{choose_pipeline, PipelineChoice, FUSED_MAX_WORK};
use strata_kernels::{Params, Texel};

use crate::image_io::{Image, Image8};
use crate::layered::{HostTimes, Launch, Pixels, Session};
use crate::scene::gpu::GpuScene;

pub use options::*;

/// A backend failed to open or to render.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error("backend {0} is not available: {1}")]
    Unavailable(&'static str, String),
    #[error(transparent)]
    Cpu(#[from] cpu::CpuError),
    #[error(
        "--pipeline mega cannot use --accumulate stack: the megakernel composites every \
         bounce forward and keeps no layers (use --accumulate forward or auto)"
    )]
    MegaStack,
    #[cfg(feature = "cuda")]
    #[error(transparent)]
    Cuda(#[from] cuda::CudaError),
    #[cfg(feature = "wgpu")]
    #[error(transparent)]
    Wgpu(#[from] strata_wgpu::WgpuError),
}

/// A backend with the render session of the last scene it rendered, reused by the next
/// render of a scene of the same shape (steady-state frames: no allocation, no plan).
pub struct Served<B: Backend> {
    pub backend: B,
    launch: Launch,
    /// Boxed: a session holds its frame and layers inline.
    session: Option<Box<Session<B>>>,
}

/// `$body` with `$b` bound to the [`Served`] backend of `$any` (an [`AnyBackend`]),
/// whichever backends are built in: the one dispatch of AnyBackend's methods.
macro_rules! with_served {
    ($any:expr, $b:ident => $body:expr) => {
        match $any {
            AnyBackend::Cpu($b) => $body,
            #[cfg(feature = "cuda")]
            AnyBackend::Cuda($b) => $body,
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu($b) => $body,
        }
    };
}

impl<B: Backend> Served<B> {
    fn new(backend: B) -> Self {
        Served {
            backend,
            launch: Launch::default(),
            session: None,
        }
    }

    /// The kept session (the last render's), if any.
    pub fn session(&self) -> Option<&Session<B>> {
        self.session.as_deref()
    }

    /// Renders `scene` into `out` in the kept session, or in a new one (which is then
    /// kept) when the scene's shape changed.
    fn render_into(
        &mut self,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        out: Pixels<'_>,
        progress: &dyn Fn(u64, u64),
    ) -> Result<HostTimes, B::Error> {
        let start = std::time::Instant::now();
        let session = match &mut self.session {
            Some(s) if s.fits(scene, self.launch) => s,
            slot => {
                // The old session's buffers go before the new ones are allocated.
                *slot = None;
                slot.insert(Box::new(Session::open(
                    &mut self.backend,
                    scene,
                    self.launch,
                )?))
            }
        };
        let opened = start.elapsed();
        let mut times = session.render_rows(&mut self.backend, scene, rows, out, progress)?;
        times.setup += opened;
        Ok(times)
    }
}

impl<B: Backend> std::ops::Deref for Served<B> {
    type Target = B;
    fn deref(&self) -> &B {
        &self.backend
    }
}

impl<B: Backend> std::ops::DerefMut for Served<B> {
    fn deref_mut(&mut self) -> &mut B {
        &mut self.backend
    }
}

/// A backend chosen at run time.
pub enum AnyBackend {
    Cpu(Served<cpu::CpuBackend>),
    /// Boxed: the CUDA backend holds its kernel registry and events inline.
    #[cfg(feature = "cuda")]
    Cuda(Box<Served<cuda::CudaBackend>>),
    #[cfg(feature = "wgpu")]
    Wgpu(Served<wgpu::WgpuBackend>),
}

impl AnyBackend {
    /// Opens the backend `kind` asks for. `auto` takes CUDA, then a wgpu discrete or integrated GPU (a CPU adapter such as
    /// lavapipe is no faster than the CPU backend), then the CPU, saying on stderr why it
    /// passed over each.
    pub fn open(kind: BackendKind, layout: Layout) -> Result<AnyBackend, BackendError> {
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

    /// The CPU backend (opening it allocates nothing until a render).
    pub fn open_cpu(layout: Layout) -> AnyBackend {
        Self::cpu(layout)
    }

    fn cpu(layout: Layout) -> AnyBackend {
        let bvh = layout == Layout::Bvh;
        AnyBackend::Cpu(Served::new(cpu::CpuBackend { bvh }))
    }

    /// [`AnyBackend::open`] for a scene of `spheres` spheres, resolving `--layout auto`
    /// ([`choose_layout`]) on the backend that opened; returns the backend and, for auto,
    /// what it chose and why.
    pub fn open_for(
        kind: BackendKind,
        layout: LayoutChoice,
        spheres: usize,
    ) -> Result<(AnyBackend, Option<String>), BackendError> {
        Self::open_for_on(kind, layout, spheres, &|kind, layout| {
            Self::open(kind, layout)
        })
    }

    /// [`Self::open_for`], each backend opened by `open` (the viewer's opens wgpu on
    /// its own device).
    pub fn open_for_on(
        kind: BackendKind,
        layout: LayoutChoice,
        spheres: usize,
        open: &dyn Fn(BackendKind, Layout) -> Result<AnyBackend, BackendError>,
    ) -> Result<(AnyBackend, Option<String>), BackendError> {
        let LayoutChoice::Auto = layout else {
            return Ok((open(kind, layout.resolve(kind, spheres))?, None));
        };
        let b = open(kind, Layout::Naive)?;
        let (chosen, why) = choose_layout(b.kind(), spheres);
        let b = if chosen == Layout::Naive {
            b
        } else {
            let opened = b.kind();
            drop(b);
            open(opened, chosen)?
        };
        Ok((b, Some(format!("--layout auto: {} ({why})", chosen.name()))))
    }

    /// The CUDA backend with the options of the environment (STRATA_CUDA_SYNC=1, ...).
    #[cfg(feature = "cuda")]
    pub fn open_cuda(layout: Layout) -> Result<AnyBackend, BackendError> {
        Self::open_cuda_with(layout, cuda::CudaOptions::from_env())
    }

    /// The CUDA backend with `opts` (tests of one switch whatever the environment says).
    #[cfg(feature = "cuda")]
    pub fn open_cuda_with(
        layout: Layout,
        opts: cuda::CudaOptions,
    ) -> Result<AnyBackend, BackendError> {
        Ok(Self::from_cuda(cuda::CudaBackend::open(layout, opts)?))
    }

    /// A CUDA backend opened with options of its own (tests: a forced shared-memory size).
    #[cfg(feature = "cuda")]
    pub fn from_cuda(backend: cuda::CudaBackend) -> AnyBackend {
        AnyBackend::Cuda(Box::new(Served::new(backend)))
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
        let mut options = wgpu::WgpuBackend::options(layout);
        options.adapter.gpu_only = gpu_only;
        let backend = wgpu::WgpuBackend::open(&options)?;
        Ok(AnyBackend::Wgpu(Served::new(backend)))
    }

    /// The wgpu backend on a device the caller opened on `adapter` (with
    /// [`strata_wgpu::device_descriptor`]): the viewer's, so frames stay on the device it
    /// presents with. STRATA_WGPU_MAX_TILE_PIXELS is read as for [`Self::open_wgpu`].
    #[cfg(feature = "wgpu")]
    pub fn open_wgpu_on(layout: Layout, device: &WgpuDevice) -> Result<AnyBackend, BackendError> {
        let options = wgpu::WgpuBackend::options(layout);
        Self::open_wgpu_on_with(device, &options)
    }

    /// [`Self::open_wgpu_on`] with `options` (tests of the tile split).
    #[cfg(feature = "wgpu")]
    pub fn open_wgpu_on_with(
        device: &WgpuDevice,
        options: &strata_wgpu::Options,
    ) -> Result<AnyBackend, BackendError> {
        let backend = wgpu::WgpuBackend::on_device(
            &device.adapter,
            device.device.clone(),
            device.queue.clone(),
            options,
        )?;
        Ok(AnyBackend::Wgpu(Served::new(backend)))
    }

    /// On the wgpu backend, from the next render on: the 8-bit image written into
    /// `texture` (None: read back into the caller's image again). Returns whether this
    /// backend does so (the others always read back).
    #[cfg(feature = "wgpu")]
    pub fn set_wgpu_target(
        &mut self,
        texture: Option<&strata_wgpu::wgpu::Texture>,
    ) -> Result<bool, BackendError> {
        match self {
            AnyBackend::Wgpu(b) => {
                b.backend.set_target(texture)?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }

    #[cfg(not(feature = "wgpu"))]
    pub fn open_wgpu(_layout: Layout, _gpu_only: bool) -> Result<AnyBackend, BackendError> {
        Err(BackendError::Unavailable(
            "wgpu",
            "strata was built without the `wgpu` feature".into(),
        ))
    }

    /// Launches the bounces with `pipeline` from the next render on (every backend has
    /// every pipeline; kept fallible for a backend that would not).
    pub fn set_pipeline(&mut self, pipeline: Pipeline) -> Result<(), BackendError> {
        with_served!(self, b => b.launch.pipeline = pipeline);
        Ok(())
    }

    /// Composites the bounces as `accumulate` from the next render on (`auto` is
    /// resolved when the session opens: [`Self::accumulate_chosen`]).
    pub fn set_accumulate(&mut self, accumulate: Accumulate) {
        with_served!(self, b => b.launch.accumulate = accumulate)
    }

    /// How the last render composited its bounces (never `auto`), and why where `auto`
    /// chose it; None before any render.
    pub fn accumulate_chosen(&self) -> Option<(Accumulate, Option<String>)> {
        fn of<B: Backend>(b: &Served<B>) -> Option<(Accumulate, Option<String>)> {
            b.session()
                .map(|s| (s.accumulate(), s.accumulate_reason().map(str::to_string)))
        }
        with_served!(self, b => of(b))
    }

    /// Whether the last render traced only the live rays (never `auto`), and why where
    /// `auto` chose it; None before any render.
    pub fn compact_chosen(&self) -> Option<(Compact, Option<String>)> {
        fn of<B: Backend>(b: &Served<B>) -> Option<(Compact, Option<String>)> {
            b.session()
                .map(|s| (s.compact(), s.compact_reason().map(str::to_string)))
        }
        with_served!(self, b => of(b))
    }

    /// What a render of `scene` would take for `--compact` (never `auto`), and why where
    /// `auto` chooses it, by the rule the session follows when it opens (for the plan).
    pub fn compact_for(&self, scene: &GpuScene) -> (Compact, Option<String>) {
        fn of<B: Backend>(b: &Served<B>, scene: &GpuScene) -> (Compact, Option<String>) {
            crate::layered::resolve(&b.backend, scene, b.launch).compact
        }
        with_served!(self, b => of(b, scene))
    }

    /// A scene with glass: the rays the last render traced at each depth of its tree
    /// (None for the chain, or before any render).
    pub fn tree_rays(&self) -> Option<Vec<u64>> {
        fn of<B: Backend>(b: &Served<B>) -> Option<Vec<u64>> {
            b.session()?.tree_rays().map(<[u64]>::to_vec)
        }
        with_served!(self, b => of(b))
    }

    /// Bytes the kept session allocated (frame and layers), where the backend counts
    /// them (the CPU and CUDA backends do).
    pub fn session_bytes(&self) -> Option<u64> {
        fn of<B: Backend>(b: &Served<B>) -> Option<u64> {
            b.session()?.allocated_bytes(&b.backend)
        }
        with_served!(self, b => of(b))
    }

    /// Traces only the live rays (`--compact on`) or every pixel at every bounce, from
    /// the next render on; every backend has both.
    pub fn set_compact(&mut self, compact: Compact) {
        with_served!(self, b => b.launch.compact = compact)
    }

    pub fn describe(&self) -> String {
        with_served!(self, b => b.describe())
    }

    /// Which backend this is (for `strata check`'s labels).
    pub fn kind(&self) -> BackendKind {
        fn of<B: Backend>(_: &Served<B>) -> BackendKind {
            B::KIND
        }
        with_served!(self, b => of(b))
    }

    pub fn device_time(&self) -> Option<std::time::Duration> {
        with_served!(self, b => b.device_time())
    }

    /// Device time per stage of the last render, where the backend measures it.
    pub fn stage_times(&self) -> Vec<(&'static str, std::time::Duration)> {
        with_served!(self, b => b.stage_times())
    }

    /// Renders with Algorithm 3 on this backend, reusing the session of the previous
    /// render when the scene has the same shape.
    pub fn render(&mut self, scene: &GpuScene) -> Result<Image, BackendError> {
        self.render_timed(scene).map(|(image, _)| image)
    }

    /// [`Self::render`], with the host time of each phase of the driver.
    pub fn render_timed(&mut self, scene: &GpuScene) -> Result<(Image, HostTimes), BackendError> {
        self.render_progress(scene, &|_, _| {})
    }

    /// [`Self::render_timed`], reporting progress as [`crate::layered::render_progress`].
    pub fn render_progress(
        &mut self,
        scene: &GpuScene,
        progress: &dyn Fn(u64, u64),
    ) -> Result<(Image, HostTimes), BackendError> {
        self.render_rows_progress(scene, 0..scene.params.height, progress)
    }

    /// [`Self::render_progress`] of the band `rows` only: an image of width x rows.len()
    /// pixels, bit for bit those rows of the whole render (`strata render --tile`).
    pub fn render_rows_progress(
        &mut self,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        progress: &dyn Fn(u64, u64),
    ) -> Result<(Image, HostTimes), BackendError> {
        let mut out = Image::new(scene.params.width, rows.end - rows.start);
        let times = self.render_into(scene, rows, Pixels::Float(&mut out.pixels), progress)?;
        Ok((out, times))
    }

    /// The 8-bit image of `scene` (what a PNG holds), quantised on the device by the GPU
    /// backends, with the host time of each phase.
    pub fn render_rgb8_timed(
        &mut self,
        scene: &GpuScene,
    ) -> Result<(Image8, HostTimes), BackendError> {
        self.render_rgb8_progress(scene, &|_, _| {})
    }

    /// [`Self::render_rgb8_timed`], reporting progress.
    pub fn render_rgb8_progress(
        &mut self,
        scene: &GpuScene,
        progress: &dyn Fn(u64, u64),
    ) -> Result<(Image8, HostTimes), BackendError> {
        let mut out = Image8::new(scene.params.width, scene.params.height);
        let times = self.render_rgb8_reusing(scene, &mut out, progress)?;
        Ok((out, times))
    }

    /// [`Self::render_rgb8_progress`] into `out`, an image the caller keeps from frame to
    /// frame (resized where the scene's size differs): steady-state frames then touch no
    /// fresh host memory, whose first touch of each page costs more than the conversion
    /// into it.
    pub fn render_rgb8_reusing(
        &mut self,
        scene: &GpuScene,
        out: &mut Image8,
        progress: &dyn Fn(u64, u64),
    ) -> Result<HostTimes, BackendError> {
        let (width, height) = (scene.params.width, scene.params.height);
        if (out.width, out.height) != (width, height) {
            *out = Image8::new(width, height);
        }
        self.render_into(scene, 0..height, Pixels::Rgb8(&mut out.pixels), progress)
    }

    fn render_into(
        &mut self,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        out: Pixels<'_>,
        progress: &dyn Fn(u64, u64),
    ) -> Result<HostTimes, BackendError> {
        with_served!(self, b => Ok(b.render_into(scene, rows, out, progress)?))
    }
}

/// The rgb of `texels` into `out` (the alpha of the unwound image carries nothing).
pub fn copy_rgb(texels: &[Texel], out: &mut [[f32; 3]]) {
    each_texel(texels, out, |t| [t[0], t[1], t[2]]);
}

/// The 8-bit rgb of `texels` into `out` (SPEC "Output").
pub fn quantize_rgb(texels: &[Texel], out: &mut [[u8; 3]]) {
    each_texel(texels, out, |t| {
        [t[0], t[1], t[2]].map(crate::image_io::to_u8)
    });
}

/// The 8-bit rgb of `bytes`, read r, g, b per pixel (the GPU backends' quantised image,
/// `quantize::rgb8_word`), copied into `out` as it is.
pub fn copy_rgb8(bytes: &[u8], out: &mut [[u8; 3]]) {
    // Chunked by pixels, as the float conversions are (chunks of bytes would hold a third
    // of the pixels: three times the tasks for the same image).
    let pixels: &[[u8; 3]] = bytemuck::cast_slice(&bytes[..3 * out.len()]);
    each_chunk(pixels, out, |from, to| to.copy_from_slice(from));
}

/// `out[i] = pixel(texels[i])` on all cores: `out` is usually fresh memory, and first
/// touching its pages costs more than the conversion itself.
fn each_texel<S: Sync, T: Send>(texels: &[S], out: &mut [T], pixel: impl Fn(&S) -> T + Sync) {
    each_chunk(texels, out, |texels, out| {
        for (px, t) in out.iter_mut().zip(texels) {
            *px = pixel(t);
        }
    });
}

/// `chunk(from, to)` over matching chunks of `from` and `out`, on all cores.
fn each_chunk<S: Sync, T: Send>(from: &[S], out: &mut [T], chunk: impl Fn(&[S], &mut [T]) + Sync) {
    use rayon::prelude::*;
    const CHUNK: usize = 1 << 15;
    out.par_chunks_mut(CHUNK)
        .zip(from.par_chunks(CHUNK))
        .for_each(|(out, from)| chunk(from, out));
}

/// The device side of Algorithm 3. A frame holds one tile's rays, hits and shadow masks
/// and the scene's spheres and lights; a layer is one tile of texels. The driver calls
/// `begin` once per render, then per tile `set_tile` and the stages in SPEC order.
pub trait Backend {
    type Frame;
    type Layer;
    type Error: std::error::Error + Send + Sync + 'static;
    /// Which backend this is (the auto rules differ by backend).
    const KIND: BackendKind;

    /// A short description of the device, for logs and `strata check`.
    fn describe(&self) -> String;

    /// The largest tile (in pixels, or tree queue entries) whose buffers fit this device
    /// with `layers` layers on the stack, whatever the image's size (the driver takes what
    /// it needs of it), or an error naming the bytes needed and available when not even
    /// one row fits.
    fn max_tile_pixels(&self, scene: &GpuScene, layers: u32) -> Result<u64, Self::Error>;

    /// Uploads the scene and allocates a frame for tiles of up to `tile_pixels` pixels.
    fn begin(&mut self, scene: &GpuScene, tile_pixels: u64) -> Result<Self::Frame, Self::Error>;
    /// Uploads `scene` (of the shape the frame was begun with: the same counts and size)
    /// into the frame's buffers in place: a session's next frame after the camera or the
    /// materials moved. Ok(false) where the frame cannot take it in place (a GPU frame's
    /// hierarchy is built for the old spheres): the session is then opened anew.
    fn update(&mut self, frame: &mut Self::Frame, scene: &GpuScene) -> Result<bool, Self::Error>;
    /// Called before each frame of a session (timers are per frame).
    fn start_frame(&mut self, _frame: &mut Self::Frame) -> Result<(), Self::Error> {
        Ok(())
    }
    /// Starts recording the stages issued next on `frame` for replay (a CUDA graph), and
    /// returns whether this backend records at all; [`Backend::end_recording`] ends it.
    /// The stages of a recording are not run until [`Backend::replay`].
    fn start_recording(&mut self, _frame: &mut Self::Frame) -> Result<bool, Self::Error> {
        Ok(false)
    }
    fn end_recording(&mut self, _frame: &mut Self::Frame) -> Result<(), Self::Error> {
        Ok(())
    }
    /// Runs the frame's recording, if it has one: the stages of a whole tile in one
    /// launch from the host. Returns whether it did.
    fn replay(&mut self, _frame: &mut Self::Frame) -> Result<bool, Self::Error> {
        Ok(false)
    }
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
    /// The fused pipeline's bounce: intersect, shadows, lighting (writing `layer`) and
    /// reflect in one launch.
    fn fused_bounce(
        &mut self,
        frame: &mut Self::Frame,
        layer: &mut Self::Layer,
    ) -> Result<(), Self::Error>;
    /// Forward accumulation: `layer` composited under `image`, every texel of the tile
    /// (kernels-ptx/src/stages/accumulate.rs).
    fn accumulate(
        &mut self,
        frame: &mut Self::Frame,
        image: &mut Self::Layer,
        layer: &Self::Layer,
    ) -> Result<(), Self::Error>;
    /// The megakernel: the camera and `bounces` bounces of every tile pixel composited
    /// forward into `image` in one launch (kernels-ptx/src/stages/mega.rs).
    fn mega(
        &mut self,
        frame: &mut Self::Frame,
        image: &mut Self::Layer,
        bounces: u32,
    ) -> Result<(), Self::Error>;
    /// Bytes of device (or host) memory `frame` holds, where the backend counts them.
    fn frame_bytes(&self, _frame: &Self::Frame) -> Option<u64> {
        None
    }
    /// Bytes `layer` holds, where the backend counts them.
    fn layer_bytes(&self, _layer: &Self::Layer) -> Option<u64> {
        None
    }
    /// image = lerp(image, layer), every texel of the tile.
    fn lerp(
        &mut self,
        frame: &mut Self::Frame,
        image: &mut Self::Layer,
        layer: &Self::Layer,
    ) -> Result<(), Self::Error>;
    /// A stage over the image alone, rewritten in place over every tile pixel: any stage
    /// with a [`Stage::texel`] function (kernels-ptx/src/registry.rs), so that such a stage
    /// needs no method of its own in any backend.
    fn texel_stage(
        &mut self,
        frame: &mut Self::Frame,
        stage: Stage,
        image: &mut Self::Layer,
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

    /// [`Backend::read`] as the 8-bit image (SPEC "Output"): quantised on the device by
    /// the GPU backends (3 bytes a pixel read back, against 16 for the floats, and copied
    /// into `out` as they are), on the host by the CPU backend.
    fn read_rgb8(
        &mut self,
        frame: &mut Self::Frame,
        image: &Self::Layer,
        out: &mut [[u8; 3]],
    ) -> Result<(), Self::Error>;

    /// Writes `texels` (at most the frame's tile size) into the start of `layer`: tests of
    /// the read-back on values no render is sure to produce.
    fn write_layer(
        &mut self,
        frame: &mut Self::Frame,
        layer: &mut Self::Layer,
        texels: &[Texel],
    ) -> Result<(), Self::Error>;

    /// Allocates the frame's `lists` work lists (`--compact on`): list k holds the tile
    /// pixels whose ray is alive at bounce k + 1 (bounce 0 runs over every pixel), with
    /// its count kept on the device.
    fn open_lists(&mut self, frame: &mut Self::Frame, lists: usize) -> Result<(), Self::Error>;
    /// The stages issued from now on (intersect, shadows, lighting, reflect, the fused
    /// bounce, lerp and compact; a stage added later, such as a forward accumulation, the
    /// same way) run over list `list` only, or over every tile pixel for None. Each
    /// entry owns one pixel: the per-pixel buffers stay indexed by pixel, so the order of
    /// a list changes nothing in the image.
    fn use_list(&mut self, frame: &mut Self::Frame, list: Option<usize>)
        -> Result<(), Self::Error>;
    /// Writes list `list` (its count first zeroed) with the pixels of the active work
    /// (see [`Backend::use_list`]) whose ray is still alive after reflect.
    fn compact(&mut self, frame: &mut Self::Frame, list: usize) -> Result<(), Self::Error>;

    /// The tree of a scene with glass (kernels-ptx/src/stages/tree.rs): allocates the
    /// frame's queue of spawned rays and its chunk counts, for queues of up to the frame's
    /// tile size. The stages then run over a queue whose length is the tile's
    /// (`set_tile` with a tile of one row of that many entries).
    fn open_tree(&mut self, frame: &mut Self::Frame) -> Result<(), Self::Error>;
    /// The error of a tree whose queue of one pixel's rays at some depth (`entries`)
    /// outgrows the frame's `capacity` entries.
    fn queue_full(entries: u64, capacity: u64) -> Self::Error;
    /// Each queue entry's node into `tree` (a layer read as [`strata_kernels::Node`]s),
    /// and each chunk's children counted.
    fn tree_split(
        &mut self,
        frame: &mut Self::Frame,
        tree: &mut Self::Layer,
    ) -> Result<(), Self::Error>;
    /// The chunks' counts into their first children; returns the children in all, the
    /// next depth's queue (read back: the host sizes the next depth's launches by it).
    fn tree_scan(&mut self, frame: &mut Self::Frame) -> Result<u32, Self::Error>;
    /// The next depth's queue into the frame's rays: each entry's children in entry
    /// order, the reflected one first; `tree`'s entries get their first child's index.
    fn tree_spawn(
        &mut self,
        frame: &mut Self::Frame,
        tree: &mut Self::Layer,
    ) -> Result<(), Self::Error>;
    /// One depth of the unwind, in place: `layer` (the depth's local colours) becomes the
    /// depth's values, from `tree`'s weights and the children's values in `deeper`.
    fn tree_unwind(
        &mut self,
        frame: &mut Self::Frame,
        tree: &Self::Layer,
        layer: &mut Self::Layer,
        deeper: &Self::Layer,
    ) -> Result<(), Self::Error>;

    /// Device time of the stages of the last render (GPU events), where the backend can
    /// measure it; `strata bench` reports it beside the wall time.
    fn device_time(&self) -> Option<std::time::Duration> {
        None
    }

    /// Device time per stage of the last render, by the registry's stage names (and the
    /// backend's own phases), where the backend measures it.
    fn stage_times(&self) -> Vec<(&'static str, std::time::Duration)> {
        Vec::new()
    }
}

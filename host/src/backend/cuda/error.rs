//! The CUDA backend's one error type: every driver error carries what was being done
//! (which kernel, which buffer, how many bytes), so a failure reads without a debugger.

use cudarc::driver::DriverError;

#[derive(Debug, thiserror::Error)]
pub enum CudaError {
    #[error(
        "cuda: the tree of one pixel has {entries} rays at one depth, over the {capacity} \
         the frame holds: render with fewer bounces or a larger --tolerance"
    )]
    TreeTooWide { entries: u64, capacity: u64 },
    #[error(
        "cuda: the CUDA driver library (libcuda.so) was not found: no NVIDIA driver is \
         installed or it is not on the loader path"
    )]
    NoDriver,
    #[error("cuda: the driver found no CUDA GPU ({0})")]
    NoDevice(String),
    #[error("cuda: STRATA_CUDA_BVH_WALK={0:?} is neither `stack` nor `stackless`")]
    BadWalk(String),
    #[error("cuda: {what}: {source}")]
    Driver {
        what: String,
        #[source]
        source: DriverError,
    },
    #[error(
        "cuda: GPU {name} has compute capability {major}.{minor}; the strata kernels need \
         7.0 (Volta) or newer"
    )]
    DeviceTooOld {
        name: String,
        major: i32,
        minor: i32,
    },
    #[error(
        "cuda: the driver (CUDA {driver}) is too old for the shipped PTX (ISA {ptx_isa}, \
         needs a CUDA {needs} driver or newer): update the NVIDIA driver ({source})"
    )]
    DriverTooOld {
        driver: String,
        ptx_isa: String,
        needs: String,
        #[source]
        source: DriverError,
    },
    #[error("cuda: loading the strata PTX module failed: {source}")]
    PtxLoad {
        #[source]
        source: DriverError,
    },
    #[error("cuda: kernel `{kernel}` is missing from the PTX module: {source}")]
    MissingKernel {
        kernel: &'static str,
        #[source]
        source: DriverError,
    },
    #[error(
        "cuda: not enough device memory for {layers} layers of a {width}x{height} image: \
         even one tile of {tile_pixels} pixels needs {needed} bytes ({per_pixel} bytes per \
         pixel + {fixed} bytes of scene); {available} bytes are available ({free} free of \
         {total} on the device{limit}); the whole image at once would need {whole} bytes. \
         Lower --bounces or the image size"
    )]
    OutOfMemory {
        layers: u32,
        width: u32,
        height: u32,
        tile_pixels: u64,
        needed: u64,
        per_pixel: u64,
        fixed: u64,
        available: u64,
        free: u64,
        total: u64,
        /// ", capped at N by ..." when a limit below the free memory applies.
        limit: String,
        whole: u64,
    },
    #[error("cuda: allocating buffer `{buffer}` ({bytes} bytes) failed: {source}")]
    Alloc {
        buffer: &'static str,
        bytes: u64,
        #[source]
        source: DriverError,
    },
    #[error("cuda: copying buffer `{buffer}` ({bytes} bytes) failed: {source}")]
    Copy {
        buffer: &'static str,
        bytes: u64,
        #[source]
        source: DriverError,
    },
    #[error("cuda: launching kernel `{kernel}` ({blocks} blocks of {threads} threads, {shared} bytes of shared memory) failed: {source}")]
    Launch {
        kernel: &'static str,
        blocks: u32,
        threads: u32,
        shared: u32,
        #[source]
        source: DriverError,
    },
    #[error("cuda: kernel `{kernel}` failed while running: {source}")]
    Kernel {
        kernel: &'static str,
        #[source]
        source: DriverError,
    },
    #[error(
        "cuda: a kernel of this render failed (seen at {at}); rerun with STRATA_CUDA_SYNC=1 \
         to find which: {source}"
    )]
    Async {
        at: &'static str,
        #[source]
        source: DriverError,
    },
    #[error("cuda: kernel `{kernel}` takes {expected:?} parameters in the PTX, the host passed {passed}")]
    Arity {
        kernel: &'static str,
        passed: usize,
        expected: Option<usize>,
    },
    #[error("cuda: the registry has no {stage} kernel for {variant}")]
    NoKernel {
        stage: &'static str,
        variant: String,
    },
    #[error("cuda: tile of {0} pixels is larger than the frame allocated for {1}")]
    TileTooLarge(u64, u64),
}

/// `result.ctx("what was being done")` for driver calls without a more specific variant.
pub(crate) trait Context<T> {
    fn ctx(self, what: impl Into<String>) -> Result<T, CudaError>;
}

impl<T> Context<T> for Result<T, DriverError> {
    fn ctx(self, what: impl Into<String>) -> Result<T, CudaError> {
        self.map_err(|source| CudaError::Driver {
            what: what.into(),
            source,
        })
    }
}

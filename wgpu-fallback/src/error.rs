//! One error enum for the wgpu backend, each variant naming what failed and with what
//! (which stage, which buffer, how many bytes against which limit).

/// The wgpu backend failed to open or to render.
#[derive(Debug, thiserror::Error)]
pub enum WgpuError {
    #[error(
        "the tree of one pixel has {entries} rays at one depth, over the {capacity} the \
         frame holds: render with fewer bounces or a larger --tolerance"
    )]
    TreeTooWide { entries: u64, capacity: u64 },

    /// The text says which adapters were looked for, and what to install when none was.
    #[error("no wgpu adapter found{0}")]
    NoAdapter(String),

    #[error("--precision f64 needs f64 in shaders (SHADER_F64), which adapter {0} lacks; use --precision f32, or the CPU or CUDA backend")]
    NoShaderF64(String),

    #[error("could not open a device on adapter {adapter}: {source}")]
    RequestDevice {
        adapter: String,
        source: wgpu::RequestDeviceError,
    },

    #[error("building the {stage} pipeline failed: {message}")]
    Pipeline {
        stage: &'static str,
        message: String,
    },

    #[error(
        "buffer {buffer} needs {bytes} bytes, over the adapter's {limit_name} of {limit} bytes"
    )]
    BufferTooLarge {
        buffer: &'static str,
        bytes: u64,
        limit_name: &'static str,
        limit: u64,
    },

    #[error(
        "not even one pixel fits the adapter: {bytes_per_pixel} bytes of buffers per pixel, \
         {available} bytes available ({limit_name})"
    )]
    TileTooSmall {
        bytes_per_pixel: u64,
        available: u64,
        limit_name: &'static str,
    },

    #[error(
        "{lights} lights are more than this adapter can light: its driver stops every shader \
         loop after {budget} iterations per invocation (llvmpipe's limit), which allows at \
         most {most} lights"
    )]
    LoopBudget { lights: u32, budget: u32, most: u32 },

    /// A stage that cannot split its sphere loops into ranges (the megakernel, the fused
    /// bounce) past the driver's loop budget.
    #[error(
        "--pipeline {pipeline}: one invocation would run {iterations} loop iterations, and \
         this adapter's driver stops every shader loop after {budget} (llvmpipe's limit); \
         use --pipeline split"
    )]
    PipelineLoopBudget {
        pipeline: &'static str,
        iterations: u64,
        budget: u32,
    },

    #[error("creating buffer {buffer} ({bytes} bytes) failed: {message}")]
    Allocation {
        buffer: &'static str,
        bytes: u64,
        message: String,
    },

    #[error("the device was lost ({reason}): {message}")]
    DeviceLost { reason: String, message: String },

    #[error("the device reported an error during {during}: {message}")]
    Device {
        during: &'static str,
        message: String,
    },

    #[error("waiting for the device failed during {during}: {source}")]
    Poll {
        during: &'static str,
        source: wgpu::PollError,
    },

    #[error("reading buffer {buffer} back failed: {message}")]
    Readback {
        buffer: &'static str,
        message: String,
    },
}

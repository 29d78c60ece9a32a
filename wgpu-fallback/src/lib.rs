//! strata's layered raytracing stages in WGSL, run through wgpu: the fallback for machines
//! without CUDA (Vulkan on any GPU, Mesa's lavapipe on a CPU-only machine).
//!
//! The shaders (shaders/*.wgsl, one per stage, named as in kernels-ptx/src/stages) use the
//! buffer layouts of kernels-ptx's Pod structs, declared in shaders/types.wgsl and checked
//! against the Rust structs by tests/layout.rs. [`Engine`] is the device side (adapter,
//! pipelines, buffers, one compute pass per stage launch); the host crate drives it
//! through its layered driver, so the loop and the layer stack stay written once.

mod device;
mod engine;
mod error;
mod frame;
mod lists;
mod loops;
mod mapping;
mod pipelines;
mod readback;
pub mod shaders;
mod stages;
mod target;
mod timing;
mod tree;

pub use device::{device_descriptor, list_adapters, AdapterChoice, AdapterSummary};
pub use engine::{
    Engine, Layout, Options, DEFAULT_MEMORY_BUDGET, MAX_SHARED_SPHERES, WORKGROUP_SIZE,
};
pub use error::WgpuError;
pub use frame::{BvhArrays, Frame, Layer};
pub use loops::LLVMPIPE_LOOP_LIMIT;
pub use target::TARGET_FORMAT;
pub use wgpu;
pub use wgpu::{Backend as WgpuApi, DeviceType};

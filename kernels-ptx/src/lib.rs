//! strata's layered raytracing stages, written once.
//!
//! Every stage of Algorithm 3 (SPEC.md) is a plain function here: the layered CPU backend
//! calls them over all pixels with rayon, and the PTX entry points in [`entry`] call the
//! same functions one pixel per thread. The `#[repr(C)]` structs in [`types`] are the
//! buffer layouts every backend shares (the WGSL shaders declare them too, and a test
//! checks that they agree).
#![no_std]
#![cfg_attr(
    target_os = "cuda",
    feature(
        abi_ptx,
        stdarch_nvptx,
        core_intrinsics,
        link_llvm_intrinsics,
        gpu_intrinsics,
        gpu_launch_sized_workgroup_mem
    )
)]
#![cfg_attr(target_os = "cuda", allow(internal_features))]

#[cfg(not(target_os = "cuda"))]
extern crate std;

#[cfg(target_os = "cuda")]
pub mod entry;
#[cfg(not(target_os = "cuda"))]
pub mod frame_bytes;
pub mod math;
#[cfg(not(target_os = "cuda"))]
pub mod registry;
pub mod stages;
#[cfg(all(test, not(target_os = "cuda")))]
mod testing;
pub mod types;

pub use stages::{
    accumulate, bvh, camera, compact, fused, intersect, lerp, lighting, mega, packet, quantize,
    reflect, shadows, spread, tree,
};

pub use types::*;

//! strata: the raytracer of "Iterative Layer-Based Raytracing on CUDA" (Segovia, Li, Gao).
//!
//! - [`scene`]: the TOML scene format of SPEC.md, loaded and validated.
//! - [`reference`]: the recursive f64 oracle (Algorithm 1) and the naive loop (Algorithm 2).
//! - [`layered`]: Algorithm 3, the host loop and layer stack, written once over [`backend`].
//! - [`backend`]: where the stages run: CPU (rayon), CUDA (cudarc), wgpu.
//! - [`metrics`], [`image_io`], [`outputs`]: image comparison, files, and the guard every
//!   write goes through; [`conditioning`]: the f64 reference's own sensitivity, the
//!   yardstick for chaotic scenes.
//! - `bench` and `stress` (the default-on `bench` feature): the paper's benchmark, its
//!   reports and plots, and the stress suite; the renderer builds without them.

pub mod backend;
#[cfg(feature = "bench")]
pub mod bench;
pub mod bvh;
pub mod conditioning;
pub mod exr;
pub mod image_io;
pub mod image_stream;
pub mod layered;
pub mod metrics;
pub mod occluders;
pub mod outputs;
pub mod plan;
pub mod reference;
pub mod scene;
#[cfg(feature = "bench")]
pub mod stress;
pub mod words;

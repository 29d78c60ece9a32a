//! The stages of Algorithm 3 (SPEC.md), one file each, named the same in every backend
//! (kernels-ptx/src/stages/X.rs, wgpu-fallback/shaders/X.wgsl). Each takes one pixel's
//! data and returns that pixel's result; looping over pixels is the caller's business.

pub mod accumulate;
pub mod bvh;
pub mod camera;
pub mod compact;
pub mod encode;
pub mod fused;
pub mod intersect;
pub mod lerp;
pub mod lighting;
pub mod mega;
pub mod packet;
pub mod quantize;
pub mod reflect;
pub mod shadows;
pub mod spread;
pub mod tree;

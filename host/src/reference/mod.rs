//! The CPU reference renderers: Algorithm 1 ([`recursive`], f64: the oracle) and
//! Algorithm 2 ([`naive`], f32: the iteration the paper shows to be wrong).

pub mod cull;
pub mod naive;
pub mod recursive;

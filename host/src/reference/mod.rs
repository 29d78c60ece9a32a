//! The CPU reference renderers: Algorithm 1 ([`recursive`], f64: the oracle) and
//! Algorithm 2 ([`naive`], f32: the iteration the paper shows to be wrong), and the
//! transmission split of Algorithm 1's tree ([`refract`]).

pub mod cull;
pub mod naive;
pub mod recursive;
pub mod refract;

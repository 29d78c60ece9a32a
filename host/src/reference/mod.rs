//! The CPU reference renderers: Algorithm 1 (recursive, f64: the oracle) and Algorithm 2
//! (naive iteration, f32). (Filled in by the reference work.)

//! The stress suite (`strata stress`): stiff and extreme scenes (scenes/stress, made by
//! [`suite`]), each with criteria against the f64 recursive reference ([`criteria`]), run
//! on every backend and intersect formulation ([`run`]). docs/stability.md holds the
//! results and the limits found.

pub mod criteria;
pub mod run;
pub mod suite;

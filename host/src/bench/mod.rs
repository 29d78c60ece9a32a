//! The benchmark behind `strata bench` and `strata report`: configurations
//! ([`config`]), timing summaries ([`stats`]), error against a reference ([`error`]),
//! the rows written as JSON ([`record`]), the runs themselves ([`run`]), the scenes of the
//! sweeps ([`sweep`]), and the markdown tables ([`report`]) and plots ([`plot`]) made
//! from the rows.

pub mod config;
pub mod devices;
pub mod error;
pub mod peer;
pub mod peer_scene;
pub mod plot;
pub mod record;
pub mod report;
pub mod run;
pub mod stats;
pub mod sweep;

pub use config::{Algo, Config};
pub use error::ErrorStats;
pub use record::{Machine, Row, Sweep};
pub use stats::Summary;

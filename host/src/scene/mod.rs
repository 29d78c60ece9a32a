//! Scenes: the TOML format of SPEC.md ([`load`]), validated into [`Scene`], the f64 form
//! the reference renders, and converted by [`gpu`] into the shared kernel structs.

pub mod balls;
pub mod camera;
pub mod gpu;
pub mod load;
mod locate;
pub mod memory;
pub mod paper51;
pub mod path;
pub mod precision;
pub mod random;
mod raw;
pub mod stats;
mod stream;
mod types;
mod validate;
pub mod write;

pub use camera::CameraBasis;
pub use load::{
    load, load_with_path, parse, parse_streamed, parse_whole, parse_with_path, SceneError,
};
pub use types::*;

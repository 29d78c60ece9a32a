//! Algorithm 3 (SPEC.md): the paper's layered iteration, written once over [`Backend`].

mod driver;
mod tree;

pub use driver::{
    render, render_progress, resolve, tiles, HostTimes, Launch, Pixels, Resolved, Session,
};

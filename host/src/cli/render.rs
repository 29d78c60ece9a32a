use std::path::PathBuf;

use strata::backend::{BackendKind, Layout};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Algorithm {
    /// Algorithm 1: recursive, f64, single-threaded (the oracle).
    Recursive,
    /// Algorithm 2: naive iteration (f32), kept to show its error.
    Naive,
    /// Algorithm 3: the paper's layered iteration.
    Layered,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    pub scene: PathBuf,
    /// Output PNG (8-bit, clamped, no gamma).
    #[arg(short, long)]
    pub output: PathBuf,
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    #[arg(long, value_enum, default_value_t = Algorithm::Layered)]
    pub algorithm: Algorithm,
    #[arg(long, value_enum, default_value_t = Layout::Naive)]
    pub layout: Layout,
    /// Override the scene's max_bounces.
    #[arg(long)]
    pub bounces: Option<u32>,
    /// Also write the unclamped linear image as PFM.
    #[arg(long)]
    pub float_out: Option<PathBuf>,
}

pub fn run(_a: RenderArgs) -> anyhow::Result<()> {
    anyhow::bail!("render: not written yet")
}

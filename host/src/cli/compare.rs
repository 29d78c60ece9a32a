use std::path::PathBuf;

use anyhow::Context;
use strata::image_io;
use strata::metrics::{clamp01, Comparison};

#[derive(clap::Args)]
pub struct CompareArgs {
    pub a: PathBuf,
    pub b: PathBuf,
    /// Clamp both images to [0, 1] first (the error a viewer of the 8-bit image sees);
    /// by default the unclamped linear values are compared.
    #[arg(long)]
    pub clamp: bool,
}

pub fn run(a: CompareArgs) -> anyhow::Result<()> {
    let mut ia = image_io::read(&a.a)?;
    let mut ib = image_io::read(&a.b)?;
    if a.clamp {
        ia = clamp01(&ia);
        ib = clamp01(&ib);
    }
    let cmp = Comparison::new(&ia, &ib)
        .with_context(|| format!("comparing {} with {}", a.a.display(), a.b.display()))?;
    println!("{cmp}");
    Ok(())
}

//! `strata compare A B`: the error figures of two images, and a pass/fail verdict when
//! thresholds are given (exit 1 on fail). Non-finite pixels always fail.

use std::path::PathBuf;

use anyhow::Context;
use strata::image_io::{self, Format};
use strata::metrics::{clamp01, Comparison, Tolerance};

#[derive(clap::Args)]
pub struct CompareArgs {
    /// First image (PNG or PFM, told apart by their first bytes).
    pub a: PathBuf,
    /// Second image (PNG or PFM), the same size.
    pub b: PathBuf,
    /// Clamp both images to [0, 1] first (the error a viewer of the 8-bit image sees);
    /// by default the unclamped linear values are compared.
    #[arg(long)]
    pub clamp: bool,
    /// Fail unless at least this fraction of pixels is within 1/255 (e.g. 0.999).
    #[arg(long, value_parser = super::fraction)]
    pub min_within: Option<f64>,
    /// Fail when the largest channel difference is above this.
    #[arg(long, value_parser = super::non_negative)]
    pub max_abs: Option<f64>,
}

pub fn run(a: CompareArgs) -> anyhow::Result<()> {
    let (mut ia, fa) = image_io::read_with_format(&a.a)?;
    let (mut ib, fb) = image_io::read_with_format(&a.b)?;
    if fa != fb && !a.clamp {
        let (png, pfm) = if fa == Format::Png {
            (&a.a, &a.b)
        } else {
            (&a.b, &a.a)
        };
        eprintln!(
            "note: {} is an 8-bit PNG (clamped to [0, 1], rounded to 1/255) and {} holds \
             unclamped floats, so its values outside [0, 1] count as error; --clamp \
             compares what the 8-bit image shows",
            png.display(),
            pfm.display()
        );
    }
    if a.clamp {
        ia = clamp01(&ia);
        ib = clamp01(&ib);
    }
    let cmp = Comparison::new(&ia, &ib)
        .with_context(|| format!("comparing {} with {}", a.a.display(), a.b.display()))?;
    println!("{cmp}");
    let tolerance = Tolerance {
        min_within: a.min_within,
        max_abs: a.max_abs,
    };
    let failures = tolerance.failures(&cmp);
    if !failures.is_empty() {
        anyhow::bail!(
            "{} vs {}: FAIL: {}",
            a.a.display(),
            a.b.display(),
            failures.join("; ")
        );
    }
    Ok(())
}

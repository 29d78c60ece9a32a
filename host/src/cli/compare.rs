//! `strata compare A B`: the error figures of two images and a pass/fail verdict (exit 1
//! on fail): at least 99.9% of pixels within 1/255 unless `--min-within` says otherwise;
//! `--report-only` prints the figures with no threshold. A non-finite pixel fails
//! whatever the options. PNG and PFM files are read a row at a time, so memory does not
//! grow with the image.

use std::path::PathBuf;

use anyhow::Context;
use strata::image_io::Format;
use strata::image_stream::Rows;
use strata::metrics::{Accumulator, Tolerance};

/// The fraction of pixels within 1/255 that passes when no threshold is given.
pub const DEFAULT_MIN_WITHIN: f64 = 0.999;

#[derive(clap::Args)]
pub struct CompareArgs {
    /// First image (PNG, PFM or OpenEXR, told apart by their first bytes).
    pub a: PathBuf,
    /// Second image (PNG, PFM or OpenEXR), the same size.
    pub b: PathBuf,
    /// Clamp both images to [0, 1] first (the error a viewer of the 8-bit image sees);
    /// by default the unclamped linear values are compared.
    #[arg(long)]
    pub clamp: bool,
    /// Fail unless at least this fraction of pixels is within 1/255 [default: 0.999].
    #[arg(long, value_parser = super::fraction)]
    pub min_within: Option<f64>,
    /// Fail when the largest channel difference is above this (as well as below
    /// --min-within).
    #[arg(long, value_parser = super::non_negative)]
    pub max_abs: Option<f64>,
    /// Print the figures and pass whatever they are, with no threshold (a NaN or
    /// infinite pixel still fails).
    #[arg(long, conflicts_with_all = ["min_within", "max_abs"])]
    pub report_only: bool,
}

impl CompareArgs {
    fn tolerance(&self) -> Tolerance {
        Tolerance {
            min_within: self
                .min_within
                .or((!self.report_only).then_some(DEFAULT_MIN_WITHIN)),
            max_abs: self.max_abs,
        }
    }
}

pub fn run(a: CompareArgs) -> anyhow::Result<()> {
    let mut ra = Rows::open(&a.a)?;
    let mut rb = Rows::open(&a.b)?;
    if (ra.format == Format::Png) != (rb.format == Format::Png) && !a.clamp {
        let (png, float) = if ra.format == Format::Png {
            (&a.a, &a.b)
        } else {
            (&a.b, &a.a)
        };
        eprintln!(
            "note: {} is an 8-bit PNG (clamped to [0, 1], rounded to 1/255) and {} holds \
             unclamped floats, so its values outside [0, 1] count as error; --clamp \
             compares what the 8-bit image shows",
            png.display(),
            float.display()
        );
    }
    let context = || format!("comparing {} with {}", a.a.display(), a.b.display());
    let mut acc =
        Accumulator::new((ra.width, ra.height), (rb.width, rb.height)).with_context(context)?;
    let (mut row_a, mut row_b) = (Vec::new(), Vec::new());
    for _ in 0..ra.height {
        ra.next_row(&mut row_a)?;
        rb.next_row(&mut row_b)?;
        acc.add(&row_a, &row_b, a.clamp);
    }
    let cmp = acc.finish().with_context(context)?;
    println!("{cmp}");
    let failures = a.tolerance().failures(&cmp);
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

/// `println!` with the progress line of `check` or `stress` (if any) out of its way.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::cli::progress::say(|| println!($($arg)*))
    };
}

pub mod assemble;
#[cfg(feature = "bench")]
pub mod bench;
pub mod check;
pub mod compare;
pub mod devices;
#[cfg(feature = "bench")]
pub mod export;
pub mod frames;
pub mod glass;
pub mod info;
pub mod jobs;
pub mod multi_device;
pub mod options;
pub mod progress;
pub mod render;
#[cfg(feature = "bench")]
pub mod report;
pub mod scene;
pub mod signals;
#[cfg(feature = "bench")]
pub mod stress;
#[cfg(feature = "view")]
pub mod view;

pub use strata::words::plural;

/// clap value parser: a fraction in [0, 1].
pub fn fraction(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{s} is not a fraction in [0, 1] (0.999 means 99.9% of pixels)"
        ))
    }
}

/// clap value parser: a finite number >= 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{s} is not a finite number >= 0"))
    }
}

/// Refuses a `--float-out` path that names no float format (.pfm or .exr).
pub fn check_float_out(path: &std::path::Path) -> anyhow::Result<()> {
    if !strata::image_io::Format::from_extension(path)?.is_float() {
        anyhow::bail!(
            "--float-out {}: the float image is written as PFM or OpenEXR; name a .pfm or .exr file",
            path.display()
        );
    }
    Ok(())
}

pub mod bench;
pub mod check;
pub mod compare;
pub mod devices;
pub mod export;
pub mod frames;
pub mod info;
pub mod jobs;
pub mod multi_device;
pub mod options;
pub mod progress;
pub mod render;
pub mod report;
pub mod scene;
pub mod stress;
#[cfg(feature = "view")]
pub mod view;

/// "1 sphere", "2 spheres".
pub fn plural(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("{n} {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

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

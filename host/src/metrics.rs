//! Image comparison: max abs diff, RMSE, PSNR and the fractions of pixels within 1/255 and
//! 2/255, as `strata compare` and `strata check` print them.
//!
//! Every figure is computed on the values as given, unclamped: the error of a renderer is
//! measured in linear radiance, where a highlight of 3.0 against 2.0 is a real difference.
//! A caller that wants the error a viewer would see (display space) clamps both images
//! with [`clamp01`] first. A NaN in either image makes max abs diff and RMSE NaN, and its
//! pixel counts as outside every tolerance; every pixel with a NaN or infinite channel in
//! either image is counted ([`Comparison::non_finite`]) and fails [`Tolerance`], so a
//! non-finite value can never pass as agreement.

use std::fmt;

use crate::image_io::Image;

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum MetricsError {
    #[error("image sizes differ: {}x{} against {}x{}", .a.0, .a.1, .b.0, .b.1)]
    SizeMismatch { a: (u32, u32), b: (u32, u32) },
    #[error("the images are empty (0 pixels): nothing to compare")]
    Empty,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    pub pixels: usize,
    /// Largest |a - b| over every channel of every pixel.
    pub max_abs: f64,
    /// Root mean square of a - b over every channel.
    pub rmse: f64,
    /// 10 log10(1 / MSE) dB (peak 1.0); +inf for identical images.
    pub psnr: f64,
    /// Fraction of pixels whose largest channel difference is <= 1/255.
    pub within_1: f64,
    /// Fraction of pixels whose largest channel difference is <= 2/255.
    pub within_2: f64,
    /// Pixels with a NaN or infinite channel in either image.
    pub non_finite: usize,
}

impl Comparison {
    pub fn new(a: &Image, b: &Image) -> Result<Comparison, MetricsError> {
        let mut acc = Accumulator::new((a.width, a.height), (b.width, b.height))?;
        if a.pixels.len() != b.pixels.len() {
            return Err(MetricsError::SizeMismatch {
                a: (a.width, a.height),
                b: (b.width, b.height),
            });
        }
        acc.add(&a.pixels, &b.pixels, false);
        acc.finish()
    }
}

/// A [`Comparison`] built a run of pixels at a time (`strata compare` streams its files
/// by rows, so that memory does not grow with the image).
#[derive(Clone, Debug)]
pub struct Accumulator {
    pixels: usize,
    max_abs: f64,
    sum_sq: f64,
    within_1: usize,
    within_2: usize,
    non_finite: usize,
}

impl Accumulator {
    /// For images of sizes `a` and `b`, which must be equal and not empty.
    pub fn new(a: (u32, u32), b: (u32, u32)) -> Result<Accumulator, MetricsError> {
        if a != b {
            return Err(MetricsError::SizeMismatch { a, b });
        }
        if a.0 as u64 * a.1 as u64 == 0 {
            return Err(MetricsError::Empty);
        }
        Ok(Accumulator {
            pixels: 0,
            max_abs: 0.0,
            sum_sq: 0.0,
            within_1: 0,
            within_2: 0,
            non_finite: 0,
        })
    }

    /// Adds the pixels of `a` against those of `b` (the same count). With `clamp`, both
    /// are clamped to [0, 1] first; a non-finite channel is counted before that, so that
    /// clamping never turns an infinity into agreement.
    pub fn add(&mut self, a: &[[f32; 3]], b: &[[f32; 3]], clamp: bool) {
        debug_assert_eq!(a.len(), b.len());
        let (one, two) = (1.0 / 255.0, 2.0 / 255.0);
        for (pa, pb) in a.iter().zip(b) {
            self.non_finite += pa.iter().chain(pb).any(|c| !c.is_finite()) as usize;
            let (pa, pb) = if clamp {
                (pa.map(clamp_channel), pb.map(clamp_channel))
            } else {
                (*pa, *pb)
            };
            // f32 - f32 in f64 is exact, so tiny differences are not rounded away.
            let mut worst = 0.0f64;
            for c in 0..3 {
                let d = (pa[c] as f64 - pb[c] as f64).abs();
                // NaN.max(x) would drop the NaN; keep it visible instead.
                worst = if d.is_nan() || worst.is_nan() {
                    f64::NAN
                } else {
                    worst.max(d)
                };
                self.sum_sq += d * d;
            }
            self.max_abs = if worst.is_nan() || self.max_abs.is_nan() {
                f64::NAN
            } else {
                self.max_abs.max(worst)
            };
            self.within_1 += (worst <= one) as usize;
            self.within_2 += (worst <= two) as usize;
        }
        self.pixels += a.len();
    }

    pub fn finish(&self) -> Result<Comparison, MetricsError> {
        let n = self.pixels;
        if n == 0 {
            return Err(MetricsError::Empty);
        }
        let mse = self.sum_sq / (3 * n) as f64;
        let fraction = |k: usize| k as f64 / n as f64;
        Ok(Comparison {
            pixels: n,
            max_abs: self.max_abs,
            rmse: mse.sqrt(),
            psnr: if mse == 0.0 {
                f64::INFINITY
            } else {
                -10.0 * mse.log10()
            },
            within_1: fraction(self.within_1),
            within_2: fraction(self.within_2),
            non_finite: self.non_finite,
        })
    }
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let psnr = if self.psnr.is_infinite() && self.psnr > 0.0 {
            "inf".to_string()
        } else {
            format!("{:.2}", self.psnr)
        };
        write!(
            f,
            "max abs {:.3e}  rmse {:.3e}  psnr {} dB  within 1/255 {:.4}%  within 2/255 {:.4}%  ({} px)",
            self.max_abs,
            self.rmse,
            psnr,
            self.within_1 * 100.0,
            self.within_2 * 100.0,
            self.pixels
        )?;
        if self.non_finite > 0 {
            write!(f, "  NON-FINITE {} px", self.non_finite)?;
        }
        Ok(())
    }
}

/// What a comparison must meet to pass: no non-finite pixel ever, and the thresholds set.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tolerance {
    /// Least fraction of pixels within 1/255.
    pub min_within: Option<f64>,
    /// Largest max abs diff allowed.
    pub max_abs: Option<f64>,
}

impl Tolerance {
    /// Why `c` fails, one reason a line; empty when it passes.
    pub fn failures(&self, c: &Comparison) -> Vec<String> {
        let mut out = Vec::new();
        if c.non_finite > 0 {
            out.push(format!(
                "{} of {} pixels {} not finite (NaN or infinite) in one image or both",
                c.non_finite,
                c.pixels,
                if c.non_finite == 1 { "is" } else { "are" }
            ));
        }
        if let Some(min) = self.min_within {
            if c.within_1 < min {
                out.push(format!(
                    "{:.4}% of pixels within 1/255, below the {:.4}% required",
                    c.within_1 * 100.0,
                    min * 100.0
                ));
            }
        }
        if let Some(max) = self.max_abs {
            if c.max_abs.is_nan() || c.max_abs > max {
                out.push(format!(
                    "max abs {:.3e} is above the {max:.3e} allowed",
                    c.max_abs
                ));
            }
        }
        out
    }
}

/// Per pixel, whether every channel of `a` is within 1/255 of `b`'s, as
/// [`Comparison::within_1`] counts them (a NaN or infinite channel never is).
pub fn within_1_mask(a: &Image, b: &Image) -> Result<Vec<bool>, MetricsError> {
    if (a.width, a.height) != (b.width, b.height) || a.pixels.len() != b.pixels.len() {
        return Err(MetricsError::SizeMismatch {
            a: (a.width, a.height),
            b: (b.width, b.height),
        });
    }
    if a.pixels.is_empty() {
        return Err(MetricsError::Empty);
    }
    let one = 1.0 / 255.0;
    Ok(a.pixels
        .iter()
        .zip(&b.pixels)
        .map(|(pa, pb)| (0..3).all(|c| (pa[c] as f64 - pb[c] as f64).abs() <= one))
        .collect())
}

/// `image` in display space: every channel clamped to [0, 1], as an 8-bit file stores it
/// before rounding. A NaN or an infinity stays as it is, so that a comparison still
/// counts it as non-finite (clamping +inf to 1 would make it agree with a white pixel).
pub fn clamp01(image: &Image) -> Image {
    Image {
        width: image.width,
        height: image.height,
        pixels: image.pixels.iter().map(|p| p.map(clamp_channel)).collect(),
    }
}

/// One channel of [`clamp01`].
fn clamp_channel(c: f32) -> f32 {
    if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        c
    }
}

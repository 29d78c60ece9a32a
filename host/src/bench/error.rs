//! A row's error against a reference image: the figures of [`crate::metrics`] on linear
//! radiance, and the mean ꟻLIP (NVIDIA's perceptual difference, the `nv-flip` crate) on
//! what a viewer sees: both images clamped to [0, 1] and stored as 8 bits, as the PNG
//! files are (strata writes no gamma, so the 8-bit values go to ꟻLIP as they are).

use serde::{Deserialize, Serialize};

use crate::image_io::Image;
use crate::metrics::{Comparison, MetricsError};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// None (JSON null) where the error is not finite (a NaN in the image).
    pub rmse: Option<f64>,
    pub max_abs: Option<f64>,
    /// None for identical images (infinite PSNR) or a NaN.
    pub psnr: Option<f64>,
    /// Fraction of pixels whose largest channel difference is <= 1/255.
    pub within_1_255: f64,
    pub flip_mean: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// 8-bit rgb as the PNG writer stores it (clamped, rounded); NaN becomes 0.
fn rgb8(image: &Image) -> Vec<u8> {
    image
        .pixels
        .iter()
        .flat_map(|p| p.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8))
        .collect()
}

/// The mean ꟻLIP of `test` against `reference` (same size, at least 1x1).
pub fn flip_mean(test: &Image, reference: &Image) -> f64 {
    let r = nv_flip::FlipImageRgb8::with_data(reference.width, reference.height, &rgb8(reference));
    let t = nv_flip::FlipImageRgb8::with_data(test.width, test.height, &rgb8(test));
    let map = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&map).mean() as f64
}

impl ErrorStats {
    pub fn new(test: &Image, reference: &Image) -> Result<ErrorStats, MetricsError> {
        let c = Comparison::new(test, reference)?;
        let flip = if test.pixels.is_empty() {
            None
        } else {
            finite(flip_mean(test, reference))
        };
        Ok(ErrorStats {
            rmse: finite(c.rmse),
            max_abs: finite(c.max_abs),
            psnr: finite(c.psnr),
            within_1_255: c.within_1,
            flip_mean: flip,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 3]) -> Image {
        let mut im = Image::new(w, h);
        for y in 0..h {
            for x in 0..w {
                im.set(x, y, f(x, y));
            }
        }
        im
    }

    #[test]
    fn identical_images_have_no_error_and_a_different_one_has_some() {
        let a = image(16, 16, |x, y| [x as f32 / 16.0, y as f32 / 16.0, 0.5]);
        let e = ErrorStats::new(&a, &a).unwrap();
        assert_eq!(e.rmse, Some(0.0));
        assert_eq!(e.psnr, None);
        assert_eq!(e.within_1_255, 1.0);
        assert_eq!(e.flip_mean, Some(0.0));
        let b = image(
            16,
            16,
            |x, y| if (x + y) % 2 == 0 { [1.0; 3] } else { [0.0; 3] },
        );
        let e = ErrorStats::new(&b, &a).unwrap();
        assert!(e.rmse.unwrap() > 0.1);
        assert!(e.flip_mean.unwrap() > 0.1, "{e:?}");
        assert!(e.within_1_255 < 0.1);
    }

    #[test]
    fn a_nan_is_null_not_zero() {
        let a = image(4, 4, |_, _| [0.5; 3]);
        let mut b = a.clone();
        b.set(1, 1, [f32::NAN, 0.5, 0.5]);
        let e = ErrorStats::new(&b, &a).unwrap();
        assert_eq!(e.rmse, None);
        assert_eq!(e.max_abs, None);
        assert!(e.within_1_255 < 1.0);
    }
}
